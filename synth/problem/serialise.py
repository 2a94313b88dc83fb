"""A Problem written back as a problem file's tables (the inverse of the loader).

Dimensional values are written as strings with their SI unit (``"0.4 m"``, ``"144.385 N*m/rad"``),
which :func:`synth.units.to_si` reads back exactly; the file a solve or a calibration writes is
made from the values the run used, never from a stale copy of the input's text.
"""

from __future__ import annotations

import dataclasses

from synth.model.drive import INERTIA_PARTS
from synth.problem.schema import DESIGN_PARAMETERS, SCENARIO_KEYS, SECTIONS, TOLERANCE_KINDS
from synth.problem.sections import SweepSpec, Tolerances
from synth.units import si_text


def _value(spec, value):
    if spec.units_kind is not None:
        return si_text(value, spec.units_kind)
    if isinstance(value, tuple):
        return list(value)
    return value


def _section(obj, schema) -> dict:
    names = {f.name for f in dataclasses.fields(obj)}
    out = {}
    for key, spec in schema.items():
        if key in names:
            value = getattr(obj, key)
            if value is not None:
                out[key] = _value(spec, value)
    return out


def section_table(obj, section: str) -> dict:
    """A section's dataclass as its problem-file table: values with their SI units, None left out."""
    return _section(obj, SECTIONS[section])


def _scenario(sc) -> dict:
    out = _section(sc, {k: v for k, v in SCENARIO_KEYS.items() if k not in ("amplitude", "amplitudes")})
    if sc.amplitude is not None:
        out["amplitude"] = si_text(sc.amplitude, "length" if sc.kind == "step" else "velocity")
    out["frequencies"] = [float(f) for f in sc.frequencies]
    out["amplitudes"] = [si_text(a, "velocity") for a in sc.amplitudes]
    return out


def _variables(variables: dict) -> dict:
    out: dict[str, str | dict[str, str]] = {}
    for name, (lo, hi, init) in variables.items():
        kind = DESIGN_PARAMETERS[name]
        if lo is not None and lo == hi == init:
            out[name] = si_text(lo, kind)
        else:
            out[name] = {
                part: si_text(v, kind) for part, v in (("min", lo), ("max", hi), ("init", init)) if v is not None
            }
    return out


def _tolerances(tol) -> dict:
    out = {k: v for k, v in _section(tol, SECTIONS["tolerances"]).items() if k not in TOLERANCE_KINDS}
    for name, band in tol.bands.items():
        if band.relative:
            out[name] = (
                [f"{band.lower * 100!r} %", f"{band.upper * 100!r} %"]
                if band.lower != -band.upper
                else f"{band.upper * 100!r} %"
            )
        else:
            out[name] = [si_text(band.lower, TOLERANCE_KINDS[name]), si_text(band.upper, TOLERANCE_KINDS[name])]
    return {} if tol == Tolerances() else out


def _sweep(sw) -> dict:
    if sw == SweepSpec():
        return {}
    out = {k: v for k, v in _section(sw, SECTIONS["sweep"]).items() if k not in ("vary", "front_range")}
    out["vary"] = [ax.spec() for ax in sw.vary]
    if sw.front_range is not None:
        out["front_range"] = [si_text(v, "energy") for v in sw.front_range]
    return out


def to_dict(problem) -> dict:
    """The tables of a problem file that :func:`synth.problem.loader.parse` turns back into ``problem``."""
    data: dict[str, dict | list[dict]] = {
        "problem": {"name": problem.name, "title": problem.title},
        "requirements": _section(problem.requirements, SECTIONS["requirements"]),
        "envelope": _section(problem.envelope, SECTIONS["envelope"]),
        "torsion_bar": _section(problem.torsion_bar, SECTIONS["torsion_bar"]),
        "springs": _section(problem.springs, SECTIONS["springs"]),
    }
    if problem.design is not None:
        data["design"] = {k: si_text(getattr(problem.design, k), kind) for k, kind in DESIGN_PARAMETERS.items()}
    if problem.variables:
        data["variables"] = _variables(problem.variables)
    obj = problem.objective
    objective = _section(obj, SECTIONS["objective"])
    objective["weights"] = {"force_error": obj.weight_force_error, "spring_energy": obj.weight_spring_energy}
    data["objective"] = objective
    data["solver"] = _section(problem.solver, SECTIONS["solver"])
    if problem.dynamics is not None:
        dynamics = _section(problem.dynamics, SECTIONS["dynamics"])
        whole = problem.dynamics.inertia_parts is None  # J1 given (or changed) whole: its parts are not written
        for k in INERTIA_PARTS if whole else ("J1",):
            dynamics.pop(k, None)
        data["dynamics"] = dynamics
    data["controller"] = _section(problem.controller, SECTIONS["controller"])
    if problem.plant is not None:
        data["plant"] = _section(problem.plant, SECTIONS["plant"])
    verification = _section(problem.verification, SECTIONS["verification"])
    if verification:
        data["verification"] = verification
    if problem.scenarios:
        data["scenarios"] = [_scenario(sc) for sc in problem.scenarios]
    tolerances = _tolerances(problem.tolerances)
    if tolerances:
        data["tolerances"] = tolerances
    sweep = _sweep(problem.sweep)
    if sweep:
        data["sweep"] = sweep
    for name, table in problem.extras.items():
        data[name] = table
    return data


def set_key(data: dict, key: str, value) -> None:
    """Set (or, with None, remove) a dotted problem-file key such as ``"envelope.e_max"`` in tables;
    ``"scenarios.<name>.<key>"`` reaches a scenario by its name."""
    if not isinstance(key, str):
        raise TypeError(f"{key!r} is not a dotted key like 'envelope.e_max'")
    section, _, name = key.partition(".")
    if not section or not name:
        raise KeyError(f"{key!r} is not a dotted key like 'envelope.e_max'")
    if section == "scenarios":
        scenario, _, name = name.partition(".")
        table = next((s for s in data.get("scenarios", []) if s.get("name") == scenario), None)
        if table is None or not name:
            raise KeyError(f"no scenario {scenario!r} with a key in {key!r}")
    else:
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise TypeError(f"[{section}] is not a table")
    if value is None:
        table.pop(name, None)
    else:
        table[name] = value
