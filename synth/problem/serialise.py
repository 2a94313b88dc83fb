"""A Problem written back as a problem file's tables (the inverse of the loader).

A dimensional value is written as its file wrote it (``"15 deg"``, ``"100 mm"``; :attr:`Problem.as_written`)
while the problem still holds the value read from that text (a value given at the sling, such as a stroke
as a sling travel or a stiffness in N/mm: at the same reel radius), so it reads back exactly and a copy with
another reel radius converts it anew; any other value is written with its SI unit (``"0.4 m"``,
``"144.385 N*m/rad"``), which :func:`synth.units.to_si` reads back exactly. So the file a solve or a
calibration writes is made from the values the run used, never from a stale copy of the input's text.
"""

from __future__ import annotations

import dataclasses

from synth.model.design import GROUP_PARAMETERS, group_parameter, split_parameter
from synth.model.drive import INERTIA_PARTS
from synth.problem.axes import real_key
from synth.problem.schema import DESIGN_PARAMETERS, SCENARIO_KEYS, SECTIONS, TOLERANCE_KINDS
from synth.problem.sections import SweepSpec, Tolerances
from synth.problem.values import Written, suggest
from synth.units import si_text


def _value(spec, value):
    if spec.units_kind is not None:
        return si_text(value, spec.units_kind)
    if isinstance(value, tuple):
        return list(value)
    return value


def _section(obj, schema, problem=None, section: str = "") -> dict:
    names = {f.name for f in dataclasses.fields(obj)}
    out = {}
    for key, spec in schema.items():
        if key in names:
            value = getattr(obj, key)
            if value is not None:
                out[key] = _as_written(problem, f"{section}.{key}", value, lambda v, spec=spec: _value(spec, v))
    return out


def _as_written(problem, full: str, value, otherwise):
    """The text the problem's file gave ``full`` in (:attr:`Problem.as_written`) while the problem still holds
    the value read from it (a value given at the sling: at the same reel radius), else ``otherwise(value)``."""
    rec = (getattr(problem, "as_written", None) or {}).get(full)
    if isinstance(rec, Written) and isinstance(value, (int, float)) and not isinstance(value, bool):
        if rec.current(value, problem.envelope.reel_radius):
            return rec.text
    return otherwise(value)


def section_table(obj, section: str) -> dict:
    """A section's dataclass as its problem-file table: values with their SI units, None left out."""
    return _section(obj, SECTIONS[section])


def _scenario(sc, problem=None) -> dict:
    where = f"scenarios.{sc.name}"
    out = _section(sc, {k: v for k, v in SCENARIO_KEYS.items() if k not in ("amplitude", "amplitudes")}, problem, where)
    if sc.amplitude is not None:
        kind = "length" if sc.kind == "step" else "velocity"
        out["amplitude"] = _as_written(problem, f"{where}.amplitude", sc.amplitude, lambda v: si_text(v, kind))
    out["frequencies"] = [float(f) for f in sc.frequencies]
    out["amplitudes"] = [si_text(a, "velocity") for a in sc.amplitudes]
    return out


def _group_limits(springs) -> dict:
    """``[springs]``'s per-group keys (``max_load_2``, ..) where a group's differs from the section's."""
    out: dict = {}
    for g, (load, window, compression) in enumerate(springs.group_limits or (), start=1):
        if load != springs.max_load:
            out[f"max_load_{g}"] = si_text(load, "force")
        if tuple(window) != tuple(springs.load_window):
            out[f"load_window_{g}"] = list(window)
        if compression != springs.max_compression:
            out[f"max_compression_{g}"] = compression
    return out


def design_table(design, problem=None) -> dict:
    """``[design]`` of a design: each parameter with its SI unit; with more than one spring group, a per-group
    parameter whose groups differ as ``e_1``, ``e_2``, .. (one value where they agree)."""
    out = {}
    for k, kind in DESIGN_PARAMETERS.items():
        values = [getattr(g, k) for g in design.groups] if k in GROUP_PARAMETERS else [getattr(design, k)]
        if all(v == values[0] for v in values):
            out[k] = _as_written(problem, f"design.{k}", values[0], lambda v, kind=kind: si_text(v, kind))
            continue
        for g, v in enumerate(values, start=1):
            name = group_parameter(k, g)
            out[name] = _as_written(problem, f"design.{name}", v, lambda v, kind=kind: si_text(v, kind))
    return out


def _variables(variables: dict, problem=None) -> dict:
    out: dict[str, str | dict[str, str]] = {}
    for name, (lo, hi, init) in variables.items():
        kind = DESIGN_PARAMETERS[split_parameter(name)[0]]

        def text(v, full, kind=kind):
            return _as_written(problem, full, v, lambda x: si_text(x, kind))

        if lo is not None and lo == hi == init:
            out[name] = text(lo, f"variables.{name}")
        else:
            out[name] = {
                part: text(v, f"variables.{name}.{part}")
                for part, v in (("min", lo), ("max", hi), ("init", init))
                if v is not None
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
        "requirements": _section(problem.requirements, SECTIONS["requirements"], problem, "requirements"),
        "envelope": _section(problem.envelope, SECTIONS["envelope"], problem, "envelope"),
        "torsion_bar": _section(problem.torsion_bar, SECTIONS["torsion_bar"], problem, "torsion_bar"),
        "springs": _section(problem.springs, SECTIONS["springs"], problem, "springs") | _group_limits(problem.springs),
    }
    if problem.design is not None:
        data["design"] = design_table(problem.design, problem)
    if problem.variables:
        data["variables"] = _variables(problem.variables, problem)
    obj = problem.objective
    objective = _section(obj, SECTIONS["objective"], problem, "objective")
    objective["weights"] = {"force_error": obj.weight_force_error, "spring_energy": obj.weight_spring_energy}
    data["objective"] = objective
    data["solver"] = _section(problem.solver, SECTIONS["solver"], problem, "solver")
    if problem.dynamics is not None:
        dynamics = _section(problem.dynamics, SECTIONS["dynamics"], problem, "dynamics")
        whole = problem.dynamics.inertia_parts is None  # J1 given (or changed) whole: its parts are not written
        for k in INERTIA_PARTS if whole else ("J1",):
            dynamics.pop(k, None)
        data["dynamics"] = dynamics
    data["controller"] = _section(problem.controller, SECTIONS["controller"], problem, "controller")
    if problem.plant is not None:
        data["plant"] = _section(problem.plant, SECTIONS["plant"], problem, "plant")
    verification = _section(problem.verification, SECTIONS["verification"], problem, "verification")
    if verification:
        data["verification"] = verification
    if problem.scenarios:
        data["scenarios"] = [_scenario(sc, problem) for sc in problem.scenarios]
    tolerances = _tolerances(problem.tolerances)
    if tolerances:
        data["tolerances"] = tolerances
    sweep = _sweep(problem.sweep)
    if sweep:
        data["sweep"] = sweep
    for name in ("hinges", "duty", "uncertainty"):
        part = getattr(problem, name)
        if part is not None:
            data[name] = _section(part, SECTIONS[name], problem, name)
    for name, table in problem.extras.items():
        data[name] = table
    return data


def set_key(data: dict, key: str, value) -> None:
    """Set (or, with None, remove) a dotted problem-file key such as ``"envelope.e_max"`` in tables;
    ``"scenarios.<name>.<key>"`` reaches a scenario by its name, a sweep key of a value given at the sling
    (``"requirements.stroke_travel"``, :func:`synth.problem.axes.sling_keys`) the key it sets."""
    if not isinstance(key, str):
        raise TypeError(f"{key!r} is not a dotted key like 'envelope.e_max'")
    key = real_key(key)
    section, _, name = key.partition(".")
    if not section or not name:
        raise KeyError(f"{key!r} is not a dotted key like 'envelope.e_max'")
    if section == "scenarios":
        scenario, _, name = name.partition(".")
        tables = [s for s in data.get("scenarios", []) if isinstance(s, dict)]
        table = next((s for s in tables if s.get("name") == scenario), None)
        if table is None or not name:
            names = [str(s.get("name")) for s in tables]
            raise KeyError(f"no scenario {scenario!r} with a key in {key!r}{suggest(scenario, names)}")
    else:
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise TypeError(f"[{section}] is not a table")
    if value is None:
        table.pop(name, None)
    else:
        table[name] = value
