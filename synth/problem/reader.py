"""Read a problem's tables: a TOML (or JSON) file or TOML text into tables, the tables into the fields
of a :class:`~synth.problem.types.Problem` (:func:`sections_of`; :mod:`synth.problem.loader` makes the Problem).

The loader reads values (types, units, unknown keys) and completes the design; the ranges and the
rules between keys are checked by the Problem itself on construction (:mod:`synth.problem.validate`),
so a problem built or changed in Python is checked just as a file is.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from synth import materials
from synth.errors import ProblemError
from synth.io import read_text_file
from synth.model import lsm, torsion_bar
from synth.model.design import design_of, group_parameter, split_parameter
from synth.model.drive import INERTIA_PARTS, input_inertia
from synth.model.lsm import pretwist_for_force
from synth.problem import sections
from synth.problem import validate as checks
from synth.problem.axes import parse_axis
from synth.problem.groups import (
    SPRING_GROUP_KEYS,
    group_counts,
    normalised_keys,
    per_group_schema,
    spring_keys,
    spring_schema,
)
from synth.problem.schema import (
    DESIGN_PARAMETERS,
    OUTPUT_SECTIONS,
    RESERVED_SECTIONS,
    SCENARIO_KEYS,
    SCENARIO_KINDS,
    SECTIONS,
    SHEET_HINGES_KEYS,
    SHEET_SECTIONS,
    SHEET_TORSION_BAR_KEYS,
    SLING_TRAVEL,
    STIFFNESS_FORMS,
    TOLERANCE_KINDS,
    Key,
)
from synth.problem.validate import snap
from synth.problem.values import finite_number, shown, suggest, to_si, written
from synth.units import UnitParseError, factor, unit_of

#: Largest problem file read, bytes.
MAX_FILE_BYTES = 4 * 1024 * 1024


class _Reader:
    """Reads values of one source, raising ProblemError that name the file and the key, and notes how the
    source wrote each dimensional value (``written``: dotted key -> :class:`~synth.problem.values.Written`).

    ``hints``: earlier records of the same keys (of the problem a changed copy is made from), whose units
    a value written back in SI keeps. ``reel_radius``: R, once ``[envelope]`` is read, for the values
    given at the sling.
    """

    def __init__(self, path, hints=None):
        self.path = str(path)
        self.hints = hints if isinstance(hints, dict) else {}
        self.written: dict = {}
        self.reel_radius = None

    def fail(self, key, expected, found):
        raise ProblemError(self.path, key, expected, found)

    def note(self, full, v, kind, value, held=None, power=0):
        """Remember how ``full`` was written (nothing for a bare number, which is SI)."""
        record = written(v, kind, value, held, power, self.reel_radius if power else None, self.hints.get(full))
        if record is not None:
            self.written[full] = record

    def table(self, data, section) -> dict:
        value = data.get(section, {})
        if not isinstance(value, dict):
            self.fail(f"[{section}]", "a table", f"a {type(value).__name__}")
        return value

    def check_keys(self, table, section, schema):
        for key in table:
            if key not in schema:
                self.fail(
                    f"{section}.{key}",
                    f"one of the keys of [{section}]{_elsewhere(key, section) or suggest(key, schema)}",
                    f"the unknown key {str(key)[:64]!r}",
                )
        for key, spec in schema.items():
            if spec.required and key not in table:
                self.fail(f"{section}.{key}", f"the required key {key!r} in [{section}]", "nothing")

    def value(self, table, section, key, spec: Key):
        full = f"{section}.{key}"
        if key not in table:
            return spec.default
        v = table[key]
        kind = spec.kind
        if kind == "str":
            if not isinstance(v, str):
                self.fail(full, "a string", shown(v))
            return v
        if kind == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(full, "a whole number", shown(v))
            return v
        if kind == "float":
            if not finite_number(v):
                self.fail(full, "a finite number", shown(v))
            return float(v)
        if kind == "bool":
            if not isinstance(v, bool):
                self.fail(full, "true or false", shown(v))
            return v
        if kind == "table":
            if not isinstance(v, dict):
                self.fail(full, "a table", shown(v))
            return v
        if kind == "list":
            if not isinstance(v, list):
                self.fail(full, "a list", shown(v))
            return v
        if kind == "stiffness":
            return self.stiffness(v, full)
        if kind == "angle" and full in SLING_TRAVEL:
            return self.angle_or_travel(v, full)
        if kind in ("damping", "friction"):
            return self.either(
                v, full, *(("rotational_damping", "linear_damping") if kind == "damping" else ("torque", "force"))
            )
        if kind == "any":
            return v
        if kind == "decibel":
            return self.decibel(v, full)
        return self.quantity(v, kind, full)

    def decibel(self, v, full):
        """A gain in dB: a number, or a string like '11 dB'."""
        x = None
        if finite_number(v):
            x = float(v)
        elif isinstance(v, str) and len(v) < 40:
            text = v.strip()
            if text.lower().endswith("db"):
                text = text[:-2]
            try:
                x = float(text)
            except ValueError:
                pass
        if x is None or not math.isfinite(x):
            self.fail(full, "a finite gain in dB like '11 dB' (or a bare number of dB)", shown(v))
        return x

    def either(self, v, full, rotational, at_sling):
        """A rotational quantity, or its value at the sling: returns (which, SI value)."""
        try:
            return ("rotational", to_si(v, rotational))
        except UnitParseError as first:
            try:
                return ("sling", to_si(v, at_sling))
            except UnitParseError:
                self.fail(full, first.expected + f" or a {at_sling.replace('_', ' ')} at the sling", first.found)

    def quantity(self, v, kind, full, note=True):
        """A value of a units kind, SI (``note``: remember how it was written; not for a list's items)."""
        try:
            x = to_si(v, kind)
        except UnitParseError as err:
            self.fail(full, err.expected, err.found)
        if note:
            self.note(full, v, kind, x)
        return x

    def angle_or_travel(self, v, full):
        """An angle, or a sling travel (a length L: the angle is L / R)."""
        try:
            x = to_si(v, "angle")
        except UnitParseError as first:
            try:
                travel = to_si(v, "length")
            except UnitParseError as second:
                if _of_kind(v, "length"):  # a length, refused for its size
                    self.fail(full, "a sling travel: " + second.expected, second.found)
                self.fail(full, first.expected + " or a sling travel like '100 mm' (divided by R)", first.found)
            if self.reel_radius is None:  # not reached: [envelope] is read first
                self.fail(full, "an angle (a sling travel needs envelope.reel_radius)", shown(v))
            x = travel / self.reel_radius
            self.note(full, v, "length", travel, x, -1)
            return x
        self.note(full, v, "angle", x)
        return x

    def computed(self, v, kind, full, zero=False):
        """A value a computation wrote (a [design] value of a solve or a sweep): as :meth:`quantity`, but
        one that round-off put just outside its kind's span is snapped into it (:func:`snap`)."""
        try:
            return to_si(v, kind)
        except UnitParseError as err:
            x = _beyond_span(v, kind)
            if x is not None:
                try:
                    x = checks.check_si(snap(x, kind, zero), kind)
                except UnitParseError:
                    pass
                else:
                    self.note(full, v, kind, x)
                    return x
            self.fail(full, err.expected, err.found)

    def stiffness(self, v, full):
        """A stiffness of the sling force (N/rad), given per angle (N/deg), as a torque per angle (N*m/deg,
        divided by R) or as a sling force per sling travel (N/mm, times R: K = k R)."""
        try:
            x = to_si(v, "force_stiffness")
        except UnitParseError as first:
            for kind, power in STIFFNESS_FORMS:
                try:
                    given = to_si(v, kind)
                except UnitParseError as err:
                    if _of_kind(v, kind):  # of this form, refused for its size
                        self.fail(full, err.expected, err.found)
                    continue
                if self.reel_radius is None:  # not reached: [envelope] is read first
                    self.fail(full, "a stiffness per angle (other forms need envelope.reel_radius)", shown(v))
                x = given * self.reel_radius**power
                self.note(full, v, kind, given, x, power)
                return x
            self.fail(
                full,
                first.expected + ", a torsional stiffness like '0.2 N*m/deg' (divided by R) or a sling force per "
                "sling travel like '0.26 N/mm' (times R)",
                first.found,
            )
        self.note(full, v, "force_stiffness", x)
        return x


def _of_kind(v, kind) -> bool:
    """True when ``v`` is a text whose unit is one of ``kind`` (whatever its number)."""
    unit = unit_of(v)
    if unit is None:
        return False
    try:
        factor(unit, kind)
    except UnitParseError:
        return False
    return True


def _elsewhere(key, section) -> str:
    """`` (it is a key of [envelope])`` when ``key`` belongs to another section, else nothing."""
    others = [s for s, schema in SECTIONS.items() if s != section and key in schema]
    return f" ({key!r} is a key of [{others[0]}])" if others else ""


_LEADING_NUMBER = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?)(.*)", re.S)


def _beyond_span(v, kind):
    """The SI value of a value that :func:`to_si` refuses only for its size (outside the kind's span):
    its number times what one of its unit is; None when something else is wrong with it."""
    if finite_number(v):
        return float(v)
    if not isinstance(v, str) or len(v) > 80:
        return None
    m = _LEADING_NUMBER.fullmatch(v)
    if m is None:
        return None
    try:
        x = float(m.group(1)) * to_si("1" + m.group(2), kind)
    except (UnitParseError, ValueError, OverflowError):
        return None
    return x if math.isfinite(x) else None


def read_file(path) -> dict:
    """Parse a TOML (or JSON) file into tables; errors name the file and the line.

    Only a regular UTF-8 text file of at most 4 MiB is read (a FIFO, a device or a directory is
    refused before it is opened).
    """

    p = Path(path)
    text = read_text_file(p, "problem file", MAX_FILE_BYTES)
    return parse_text(text, p, as_json=p.suffix.lower() == ".json")


class _Repeated(dict):
    """A JSON object that repeats a key (``repeated``: the first such key)."""

    repeated = None


def _object(pairs):
    """A JSON object's pairs as a dict; one that repeats a key is marked (json keeps the last silently)."""
    out = dict(pairs)
    if len(out) == len(pairs):
        return out
    seen = set()
    marked = _Repeated(out)
    marked.repeated = next(k for k, _ in pairs if k in seen or seen.add(k))
    return marked


def _duplicate(data):
    """(dotted key, key) of the first repeated key in parsed JSON, or None (walked without recursion)."""
    stack = [("", data)]
    while stack:
        where, node = stack.pop()
        if isinstance(node, _Repeated):
            return (f"{where}.{node.repeated}" if where else node.repeated), node.repeated
        if isinstance(node, dict):
            stack += [(f"{where}.{k}" if where else k, v) for k, v in reversed(node.items())]
        elif isinstance(node, list):
            stack += [(f"{where}[{i}]", v) for i, v in reversed(list(enumerate(node)))]
    return None


def parse_text(text: str, path="<text>", as_json: bool = False) -> dict:
    """Parse TOML (or JSON) text into tables."""
    if as_json:
        try:
            data = json.loads(text, object_pairs_hook=_object)
        except (ValueError, RecursionError) as err:  # JSONDecodeError, or an integer of thousands of digits
            line = f"line {err.lineno}" if isinstance(err, json.JSONDecodeError) else None
            raise ProblemError(path, line, "valid JSON", getattr(err, "msg", None) or str(err)[:80]) from None
        if not isinstance(data, dict):
            raise ProblemError(path, None, "a JSON object", type(data).__name__)
        where = _duplicate(data)
        if where is not None:
            raise ProblemError(
                path,
                where[0][:120],
                "each key once in its object (a JSON file may not repeat one)",
                f"{shown(where[1])} twice",
            )
        return data
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"line (\d+)", msg)
        where = f"line {m.group(1)}" if m else None
        raise ProblemError(path, where, "valid TOML", f"a syntax error: {msg}") from None
    except (RecursionError, ValueError) as err:  # deep nesting, or an integer of thousands of digits
        raise ProblemError(path, None, "valid TOML", str(err)[:80] or "nesting too deep") from None


def sections_of(data: dict, path="<dict>", hints=None) -> dict:
    """The fields of a Problem (its sections, read and completed) from the tables of a problem file
    (relative paths from ``path``'s folder); the Problem made of them validates them together.

    ``hints``: the ``as_written`` of a problem these tables were written from (``Problem.with_values``),
    so that a value written back in SI keeps the unit its file gave it in errors."""
    rd = _Reader(path, hints)
    ctx = SimpleNamespace(path=str(path), as_written=rd.written, envelope=None)
    if not isinstance(data, dict):
        rd.fail(None, "a table of sections", type(data).__name__)
    mechanism = data.get("mechanism")
    if isinstance(mechanism, dict) and mechanism.get("kind", "springs") not in ("springs", "cam"):
        kind = mechanism.get("kind")  # before the sections: a misspelt kind is not an unknown [cam]
        rd.fail("mechanism.kind", '"springs" or "cam"' + suggest(str(kind), ("springs", "cam")), shown(kind))
    is_sheet = isinstance(data.get("sheet"), dict)  # a parameter sheet of synth export
    known = (
        list(SECTIONS)
        + list(RESERVED_SECTIONS)
        + list(OUTPUT_SECTIONS)
        + ["scenarios"]
        + (list(SHEET_SECTIONS) if is_sheet else [])
    )
    for section in data:
        if section not in known:
            rd.fail(
                f"[{section}]",
                f"a known section{suggest(section, [*known, 'cam'])}",  # [cam]: the cam's reader takes it out
                f"the unknown section [{str(section)[:64]}]",
            )
    for required in ("problem", "requirements", "envelope", "torsion_bar", "springs"):
        if required not in data:
            rd.fail(f"[{required}]", f"the required section [{required}]", "nothing")
    tables = {s: rd.table(data, s) for s in SECTIONS}
    counts = group_counts(rd.fail, tables["springs"])
    if "springs" in data and "groups" in tables["springs"]:
        tables["springs"] = {"count": sum(counts), **tables["springs"]}
    for section in ("design", "variables"):
        tables[section] = normalised_keys(rd.fail, tables[section], section, len(counts))
    tables["springs"] = spring_keys(rd.fail, tables["springs"], len(counts))
    for section, schema in SECTIONS.items():
        if section in ("design", "variables"):
            schema = per_group_schema(schema, len(counts))
        if section == "springs":
            schema = spring_schema(schema, len(counts))
        if section in data:
            if is_sheet and section == "torsion_bar":
                schema = {**schema, **{k: Key("any") for k in SHEET_TORSION_BAR_KEYS}}
            if is_sheet and section == "hinges":
                schema = {**schema, **{k: Key("any") for k in SHEET_HINGES_KEYS}}
                if "bearing" not in tables[section]:  # a sheet of a problem without [hinges]: positions only
                    schema = {k: spec for k, spec in schema.items() if not spec.required}
            rd.check_keys(tables[section], section, schema)

    def values(section):
        return {k: rd.value(tables[section], section, k, spec) for k, spec in SECTIONS[section].items()}

    kind = values("mechanism")["kind"]
    if kind not in ("springs", "cam"):
        rd.fail("mechanism.kind", '"springs" or "cam"' + suggest(kind, ("springs", "cam")), shown(kind))
    prob = values("problem")
    envelope = sections.Envelope(**values("envelope"))
    checks.check_section(ctx, "envelope", envelope)
    ctx.envelope = envelope
    rd.reel_radius = envelope.reel_radius  # the values given at the sling are converted with it

    requirements = sections.Requirements(**values("requirements"))
    checks.check_section(ctx, "requirements", requirements)

    bar = _torsion_bar(rd, values("torsion_bar"), "shear_modulus" in tables["torsion_bar"])
    checks.check_section(ctx, "torsion_bar", bar)
    spr = values("springs")
    window = spr["load_window"]
    spr["load_window"] = tuple(window) if isinstance(window, list) else window
    spr["count"] = sum(counts)
    spr["groups"] = counts if len(counts) > 1 else None
    spr["group_limits"] = _group_limits(rd, tables["springs"], spr, len(counts))
    springs = sections.SpringSpec(**spr)
    checks.check_section(ctx, "springs", springs)

    design, given = None, ()
    if "design" in data:
        design, given = _complete_design(rd, ctx, tables["design"], requirements, envelope, bar, springs)
    if is_sheet:
        _cross_check_sheet(rd, data, design, springs)
    extras = {s: rd.table(data, s) for s in RESERVED_SECTIONS if s in data}
    dynamics = _dynamics(rd, tables["dynamics"], values("dynamics"), envelope) if "dynamics" in data else None
    # a sheet's [hinges] holds the hinge positions; it states the bearings only when the problem had them
    hinges_given = "hinges" in data and not (is_sheet and "bearing" not in tables["hinges"])
    hinges = sections.Hinges(**values("hinges")) if hinges_given else None
    duty = sections.Duty(**values("duty")) if "duty" in data else None
    plant = None
    if "plant" in data:
        plant_fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in values("plant").items()}
        plant = sections.IdentifiedPlant(**plant_fields)
    uncertainty = None
    if "uncertainty" in data:
        unc = values("uncertainty")
        for k in ("parameters", "log_standard_errors", "band"):
            unc[k] = tuple(unc[k]) if isinstance(unc[k], list) else unc[k]
        corr = unc["correlations"]
        if isinstance(corr, list):
            unc["correlations"] = tuple(tuple(r) if isinstance(r, list) else r for r in corr)
        uncertainty = sections.Uncertainty(**unc)
        names = uncertainty.parameters if isinstance(uncertainty.parameters, tuple) else ()
        absent = [n for n in names if isinstance(n, str) and dynamics is not None and not getattr(dynamics, n, 1.0)]
        if absent:  # a variant made in Python may drop a value (its samples skip it); a file may not
            rd.fail(
                "uncertainty.parameters",
                "names of [dynamics] values the file gives (a spread of nothing spreads nothing)",
                f"{', '.join(absent)} (0 or absent in [dynamics])",
            )
    return dict(
        path=str(path),
        name=prob["name"],
        title=prob["title"],
        requirements=requirements,
        envelope=envelope,
        torsion_bar=bar,
        springs=springs,
        design=design,
        design_given=given,
        variables=_variables(rd, tables["variables"]),
        objective=_objective(
            rd, values("objective"), hinges_given and "force_error_measure" not in tables["objective"]
        ),
        solver=sections.SolverOptions(**values("solver")),
        dynamics=dynamics,
        controller=sections.ControllerSpec(**values("controller")),
        scenarios=_scenarios(rd, data.get("scenarios", []), path),
        plant=plant,
        uncertainty=uncertainty,
        verification=sections.Verification(**values("verification")),
        tolerances=_tolerances(rd, tables["tolerances"], values("tolerances")),
        sweep=_sweep(rd, values("sweep")),
        hinges=hinges,
        duty=duty,
        extras=extras,
        as_written=rd.written,
    )


def _group_limits(rd, table: dict, shared: dict, n_groups: int):
    """Each group's (max_load, load_window, max_compression) when ``[springs]`` gives one of them per group
    (``max_load_2``), the section's values for the rest; None when it gives none."""
    if n_groups == 1 or not any(f"{b}_{g}" in table for b in SPRING_GROUP_KEYS for g in range(1, n_groups + 1)):
        return None
    schema = spring_schema(SECTIONS["springs"], n_groups)
    out = []
    for g in range(1, n_groups + 1):
        own = []
        for base in SPRING_GROUP_KEYS:
            key = f"{base}_{g}"
            v = rd.value(table, "springs", key, schema[key]) if key in table else shared[base]
            own.append(tuple(v) if isinstance(v, list) else v)
        out.append(tuple(own))
    return tuple(out)


def _torsion_bar(rd, tb, modulus_given) -> sections.TorsionBarSpec:
    material = None
    if tb["material"] is not None:
        if tb["material"] not in materials.MATERIALS:
            listed = "; ".join(
                f"{m.name} (G {m.shear_modulus / 1e9:g} GPa, tau_P {m.allowable_shear_stress / 1e6:g} MPa)"
                for m in materials.MATERIALS.values()
            )
            rd.fail(
                "torsion_bar.material",
                f"one of {listed}{suggest(tb['material'], materials.MATERIALS)}, "
                "or shear_modulus and allowable_shear_stress",
                shown(tb["material"]),
            )
        material = materials.MATERIALS[tb["material"]]
    for k in ("shear_modulus", "allowable_shear_stress"):
        if tb[k] is None:
            if material is None:
                rd.fail(f"torsion_bar.{k}", f"{k} or a material", "neither")
            tb[k] = getattr(material, k)
    source = tb["source"] or (material.source if material and not modulus_given else sections.TorsionBarSpec.source)
    return sections.TorsionBarSpec(tb["shear_modulus"], tb["allowable_shear_stress"], tb["material"], source)


def _complete_design(rd, ctx, table, req, env, bar, springs):
    counts = springs.group_counts
    names = tuple(per_group_schema({k: k for k in DESIGN_PARAMETERS}, len(counts)))
    vals = {
        k: rd.computed(table[k], DESIGN_PARAMETERS[split_parameter(k)[0]], f"design.{k}", zero=k.startswith("phi"))
        if k in table
        else None
        for k in names
    }
    given = tuple(k for k in names if vals[k] is not None)
    for k in ("k", "l0", "l_st", "e", "r"):
        for g in range(1, len(counts) + 1):
            if vals[k] is None and vals.get(group_parameter(k, g)) is None:
                one = f"{k!r}" if len(counts) == 1 else f"{k!r} or {group_parameter(k, g)!r}"
                rd.fail(f"design.{k}", f"the key {one} (the design to evaluate)", "nothing")
    for k in names:
        if not k.startswith("phi") and vals[k] is not None and not vals[k] > 0:
            rd.fail(
                f"design.{k}", "a positive value", shown(table[k]) if isinstance(table[k], str) else f"{vals[k]:g} (SI)"
            )
    if vals["T_prime"] is None and (vals["d"] is None or vals["L_tor"] is None):
        rd.fail("design.T_prime", "T_prime, or both d and L_tor", "neither")
    T, d, L = torsion_bar.complete(
        bar.shear_modulus,
        bar.allowable_shear_stress,
        lsm.design_torque(req.design_force, env.reel_radius),
        req.stroke,
        vals["T_prime"],
        vals["d"],
        vals["L_tor"],
    )
    design = design_of(
        {**{k: v for k, v in vals.items() if v is not None}, "T_prime": T, "q_st": 1.0, "d": d, "L_tor": L},
        counts,
        env.reel_radius,
    )
    q_st = vals["q_st"]
    if q_st is None:
        q_st = pretwist_for_force(design, req.rated_force)
    return design.replace(q_st=q_st), given


def _variables(rd, table) -> dict:
    out = {}
    for name, v in table.items():
        full = f"variables.{name}"
        if isinstance(v, dict):
            for key in v:
                if key not in ("min", "max", "init"):
                    rd.fail(f"{full}.{key}", f"min, max or init{suggest(key, ['min', 'max', 'init'])}", shown(key))
            lo, hi, init = (
                _variable(rd, v[p], name, f"{full}.{p}") if p in v else None for p in ("min", "max", "init")
            )
            out[name] = (lo, hi, init)
        else:
            x = _variable(rd, v, name, full)
            out[name] = (x, x, x)
    return out


def _variable(rd, v, name, full):
    """A bound of a design parameter (``e`` or a group's ``e_2``): phi's of a size below any angle
    (``"1e-17 rad"``, round-off of 0, as a solve may write it) is 0, as in [design]."""
    base = split_parameter(name)[0]
    return (
        rd.computed(v, DESIGN_PARAMETERS[base], full, zero=True)
        if base == "phi"
        else rd.quantity(v, DESIGN_PARAMETERS[base], full)
    )


def _objective(rd, vals, built=False) -> sections.Objective:
    """``[objective]``; ``built``: the file gives [hinges] and no force_error_measure, which is then "built"."""
    weights = vals["weights"] or {}
    if built:
        vals["force_error_measure"] = "built"
    for key, w in weights.items():
        if key not in ("force_error", "spring_energy"):
            rd.fail(
                f"objective.weights.{key}",
                f"force_error or spring_energy{suggest(key, ['force_error', 'spring_energy'])}",
                shown(key),
            )
        if not finite_number(w):
            rd.fail(f"objective.weights.{key}", "a finite number >= 0", shown(w))
    default = sections.Objective
    return sections.Objective(
        **{k: v for k, v in vals.items() if k != "weights"},
        weight_force_error=float(weights.get("force_error", default.weight_force_error)),
        weight_spring_energy=float(weights.get("spring_energy", default.weight_spring_energy)),
    )


def _dynamics(rd, table, vals, envelope) -> sections.Dynamics:
    R = envelope.reel_radius
    for k in ("mu1", "mu2", "mu3"):
        which, x = vals[k] if isinstance(vals[k], tuple) else ("rotational", vals[k])
        vals[k] = x if which == "rotational" else x * R * R
    for k in ("coulomb_input", "coulomb_output", "coulomb_relative"):
        which, x = vals[k] if isinstance(vals[k], tuple) else ("rotational", vals[k])
        vals[k] = x if which == "rotational" else x * R
    parts = [k for k in INERTIA_PARTS if k in table]
    if vals["J1"] is not None and parts:
        rd.fail(f"dynamics.{parts[0]}", "J1 given whole, or its parts (Eq. 44), not both", f"J1 and {parts[0]}")
    if vals["J1"] is None:
        if vals["J_motor"] is None:
            rd.fail("dynamics.J_motor", "the required key 'J_motor' (or J1 given whole) in [dynamics]", "nothing")
        vals["J1"] = input_inertia(*(vals[k] for k in INERTIA_PARTS))
    return sections.Dynamics(**vals)


def _scenarios(rd, items, path) -> tuple:
    folder = Path(path).parent if not str(path).startswith("<") else Path.cwd()
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        rd.fail("[[scenarios]]", "an array of tables", type(items).__name__)
    out = []
    for n, table in enumerate(items):
        sec = f"scenarios[{n}]"
        if not isinstance(table, dict):
            rd.fail(sec, "a table", shown(table))
        rd.check_keys(table, sec, SCENARIO_KEYS)
        v = {k: rd.value(table, sec, k, spec) for k, spec in SCENARIO_KEYS.items()}
        if not checks.NAME.fullmatch(v["name"]):
            rd.fail(f"{sec}.name", "letters, digits, '-' and '_' only (1 to 64 of them)", shown(v["name"]))
        for key in [k for k in rd.written if k.startswith(f"{sec}.")]:  # as the validation names them
            rd.written[f"scenarios.{v['name']}.{key[len(sec) + 1 :]}"] = rd.written.pop(key)
        sec = f"scenarios.{v['name']}"
        kind = v["kind"]
        if kind not in SCENARIO_KINDS:
            rd.fail(f"{sec}.kind", f"one of {', '.join(SCENARIO_KINDS)}{suggest(kind, SCENARIO_KINDS)}", shown(kind))
        if v["amplitude"] is not None:
            v["amplitude"] = rd.quantity(v["amplitude"], "length" if kind == "step" else "velocity", f"{sec}.amplitude")
        if kind == "motion_csv" and v["file"]:
            if "\x00" in v["file"] or len(v["file"]) > 4096:
                rd.fail(f"{sec}.file", "a file path (no NUL character, at most 4096 characters)", shown(v["file"]))
            p = Path(v["file"])
            v["file"] = str(p if p.is_absolute() else (folder / p).resolve())
        freqs = v["frequencies"]
        if not all(isinstance(f, (int, float)) and not isinstance(f, bool) for f in freqs):
            rd.fail(f"{sec}.frequencies", "a list of positive frequencies in Hz", shown(freqs))
        v["frequencies"] = tuple(rd.quantity(f, "frequency", f"{sec}.frequencies", False) for f in freqs)
        v["amplitudes"] = tuple(rd.quantity(a, "velocity", f"{sec}.amplitudes", False) for a in v["amplitudes"])
        for k in ("frequency", "cycles"):
            if not v[k] > 0:
                rd.fail(f"{sec}.{k}", "a positive value", shown(v[k]))
        out.append(sections.Scenario(**v))  # what the table leaves out by kind is the schema's (scenario_defaults)
    return tuple(out)


#: The marks of a tolerance applied both ways.
_PLUS_MINUS = ("+-", "+/-", "\u00b1")
_ONE_BAND = "a tolerance applied as +- ('5 %', '+-5 %', '0.1 mm') or deviations [lower, upper] like ['-5 %', '0 %']"


def _magnitude(rd, full, v) -> str:
    """The size of a +- tolerance text (``"+-0.1 mm"`` -> ``"0.1 mm"``); a lone sign is refused: ``"-5 %"``
    is no band (write ``["-5 %", "0 %"]`` for one below the nominal, or ``"5 %"`` for +-5 %)."""
    text = v.strip()
    for mark in _PLUS_MINUS:
        if text.startswith(mark):
            return text[len(mark) :].strip()
    if text[:1] in "+-":
        rd.fail(full, _ONE_BAND + " (a sign alone is no band)", shown(v))
    return text


def _percent(rd, full, text, v) -> float:
    """A fraction from a percentage text (``"5 %"`` -> 0.05, ``"-5 %"`` -> -0.05)."""
    try:
        frac = float(text.strip()[:-1].strip()) / 100
    except ValueError:
        rd.fail(full, "a tolerance like '2 %'", shown(v))
    if not math.isfinite(frac) or abs(frac) > 0.5:
        rd.fail(full, "a relative tolerance of at most 50 %", shown(v))
    return frac


def _is_percent(v) -> bool:
    return isinstance(v, str) and v.strip().endswith("%")


def _tolerances(rd, table, vals) -> sections.Tolerances:
    """``[tolerances]``: each band "0.1 mm" (+-), "2 %" (+- of the nominal) or [lower, upper] deviations
    (lengths, or percentages of the nominal)."""
    bands = {}
    for name, kind in TOLERANCE_KINDS.items():
        if name not in table:
            continue
        full, v = f"tolerances.{name}", table[name]
        if _is_percent(v):
            frac = _percent(rd, full, _magnitude(rd, full, v), v)
            if frac < 0:
                rd.fail(full, _ONE_BAND, shown(v))
            bands[name] = sections.ToleranceBand(-frac, frac, relative=True)
        elif isinstance(v, list):
            if len(v) != 2:
                rd.fail(full, "two deviations [lower, upper]", shown(v))
            relative = [_is_percent(x) for x in v]
            if any(relative) and not all(relative):
                rd.fail(full, "deviations [lower, upper] both in % or both with units", shown(v))
            if all(relative):
                lo, hi = (_percent(rd, full, x, v) for x in v)
            else:
                lo, hi = (rd.quantity(x, kind, full, False) for x in v)
            if not lo <= 0 <= hi:
                rd.fail(full, "deviations [lower, upper] with lower <= 0 <= upper", shown(v))
            bands[name] = sections.ToleranceBand(lo, hi, relative=all(relative))
        else:
            t = rd.quantity(_magnitude(rd, full, v) if isinstance(v, str) else v, kind, full, False)
            if t < 0:
                rd.fail(full, "a tolerance >= 0 (it is applied as +-)", shown(v))
            bands[name] = sections.ToleranceBand(-t, t)
    return sections.Tolerances(bands=bands, **{k: v for k, v in vals.items() if k not in TOLERANCE_KINDS})


def _sweep(rd, vals) -> sections.SweepSpec:
    """``[sweep]``: the axes parsed (synth.problem.axes), the front range in J."""

    axes = tuple(parse_axis(text, rd.path, "sweep.vary") for text in vals["vary"])
    span = vals["front_range"]
    if span is not None:
        if len(span) != 2:
            rd.fail("sweep.front_range", 'two spring energies [lowest, highest], e.g. ["5 J", "60 J"]', shown(span))
        span = tuple(rd.quantity(v, "energy", "sweep.front_range", False) for v in span)
    return sections.SweepSpec(**{**vals, "vary": axes, "front_range": span})


def _cross_check_sheet(rd, data, design, springs):
    """A parameter sheet's spring and torsion-bar data must be those of its [design] and [springs]."""
    if design is None:
        rd.fail("[design]", "the buildable design in a parameter sheet", "nothing")
    tb, sp = data.get("torsion_bar", {}), data.get("spring", {})
    if not isinstance(sp, dict):
        rd.fail("spring", "a table", type(sp).__name__)
    pairs = [
        ("torsion_bar.diameter", tb.get("diameter"), design.d, "design.d"),
        ("torsion_bar.length", tb.get("length"), design.L_tor, "design.L_tor"),
        ("torsion_bar.rate", tb.get("rate"), design.T_prime, "design.T_prime"),
        ("spring.rate", sp.get("rate"), design.k, "design.k"),
        ("spring.free_length", sp.get("free_length"), design.l0, "design.l0"),
        ("spring.max_load", sp.get("max_load"), springs.max_load, "springs.max_load"),
    ]
    for key, value, ref, what in pairs:
        if value is None:
            continue
        if not finite_number(value):
            rd.fail(key, "a number (SI)", shown(value))
        if not math.isclose(value, ref, rel_tol=1e-9):
            rd.fail(key, f"the sheet's {what} ({ref:.10g} SI)", f"{value:.10g}")
