"""Sweep axes: a problem-file key and the values it takes, ``NAME=START:STOP:COUNT`` or ``NAME=V1,V2,...``.

NAME is a problem-file key, dotted (``envelope.torsion_bar_length_max``) or short
(``torsion_bar_length_max``, ``spring_energy_max``, ``min_stiffness``, ``count``, ``phi``): a short
name is looked up in the sections that shape the synthesis, in the order of :data:`SECTIONS_ORDER`
(so ``phi`` is the fixed variable ``variables.phi``). START and STOP may carry units (``20J``,
``350 mm``); a bare number is SI. COUNT points are spaced evenly from START to STOP; a whole-number
key (``count``) needs whole steps. Errors are :class:`~synth.errors.ProblemError` (one line).

A key that a problem file may give at the sling (:data:`~synth.problem.schema.SLING_TRAVEL`, a stiffness
in N/mm or N*m/deg) may be swept so too: ``stroke=50mm:100mm:3`` is the axis ``requirements.stroke_travel``
(a sling travel, m), each point's stroke its travel over that point's reel radius (so a sweep of
``reel_radius`` beside it converts the travel per point); ``min_stiffness=0.2N/mm,0.3N/mm`` is
``requirements.min_stiffness_linear`` (times R) and ``0.2N*m/deg,...`` ``requirements.min_stiffness_torsional``
(divided by R). These keys (:func:`sling_keys`) are set as the key itself in that form.

With spring groups (``[springs] groups``): a per-group design parameter is a key of its own
(``e_2=80mm:100mm:3`` is ``variables.e_2``, fixed at each value like any design parameter), and the
layout itself is the axis ``springs.groups`` (short ``groups``), its values lists of the springs of each
group in brackets, separated by ``;`` (or ``,``): ``groups=[8];[4,4];[2,2,4]`` (:data:`GROUPS`). A point of
a layout sets ``springs.groups`` and ``springs.count`` (their sum) and carries the problem's per-group keys
of ``[design]`` and ``[variables]`` over to its groups (:func:`layout_values`): a group the problem does not
have takes its last group's keys (``e_3`` as ``e_2``), the keys of groups beyond the point's are left out,
and a parameter the problem gives one value for every group (``e``) stays shared.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from synth.errors import ARGUMENT, ProblemError
from synth.model.design import GROUP_PARAMETERS, SHARED_PARAMETERS, group_parameter, split_parameter
from synth.problem.groups import MAX_GROUPS
from synth.problem.schema import DESIGN_PARAMETERS, SECTIONS, SLING_TRAVEL, STIFFNESS_FORMS
from synth.problem.values import shown, suggest
from synth.units import UnitParseError, si_text, text_in, to_si, unit_of

#: Sections whose keys a sweep may vary, in the order short names are looked up.
SECTIONS_ORDER = (
    "requirements",
    "envelope",
    "torsion_bar",
    "springs",
    "objective",
    "variables",
    "solver",
    "hinges",
    "duty",
)
#: Most values one axis may take.
MAX_COUNT = 10_000
_EXAMPLES = "spring_energy_max, torsion_bar_length_max, min_stiffness, count, phi, e_2, groups, or a dotted key"
#: The sweep key of the spring layout: each value the springs of every group, ``(4, 4)`` (units kind ``"groups"``).
GROUPS = "springs.groups"
#: How a layout axis is written.
LAYOUTS = "lists of the springs of each group in brackets, separated by ';', like [8];[4,4];[2,2,4]"


@dataclass(frozen=True)
class Axis:
    """One swept key.

    Attributes
    ----------
    key : the dotted problem-file key (``"envelope.torsion_bar_length_max"``)
    values : the values it takes, SI (ints for a whole-number key)
    kind : the units kind of the values (``"length"``), or ``"int"`` / ``"float"``
    origin : (file, key) where the axis was given, as errors name it: ``("<python>", "vary")`` (the
        command line shows it as ``--vary``), ``("<python>", "vary.count")`` or ``(problem file, "sweep.vary")``
    """

    key: str
    values: tuple
    kind: str
    origin: tuple = field(default=(ARGUMENT, "vary"), compare=False)

    @property
    def name(self) -> str:
        """The short name (the key's last part)."""
        return self.key.rpartition(".")[2]

    def text(self, value) -> str | int | float | list:
        """A value as a problem file writes it (with its SI unit; a layout as its list of springs)."""
        if self.kind == "groups":
            return [int(n) for n in value]
        if self.kind == "int":
            return int(value)
        if self.kind == "float":
            return float(value)
        return si_text(float(value), self.kind)

    def point(self, value) -> str:
        """One value of the axis as its origin names it: ``vary count=7``, ``sweep.vary count=7``,
        ``vary.count=7``."""
        where = self.origin[1]
        named = where.endswith(f".{self.name}") or where.endswith(f".{self.key}")
        return f"{where}={self.label(value)}" if named else f"{where} {self.name}={self.label(value)}"

    def label(self, value) -> str:
        """One value as text: ``0.45 m``, ``7``; a layout ``[4,4]`` (:func:`layout_text`)."""
        return layout_text(value) if self.kind == "groups" else str(self.text(value))

    def cell(self, value):
        """One value as the sweep table holds it: the value (SI), a layout as its text ``[4,4]``."""
        return layout_text(value) if self.kind == "groups" else value

    def refuse(self, value, err: ProblemError, others=()) -> ProblemError:
        """The one-line error of a sweep point that this value (with the ``others``' (axis, value) pairs)
        makes invalid: it names the axis and the value where they were given, then the problem's error ``err``."""
        point = "; ".join([self.point(value)] + [ax.point(v) for ax, v in others])
        return ProblemError(
            self.origin[0],
            point,
            f"a point that leaves a valid problem ({err.file}: {err.key}: {err.expected})"
            if err.key
            else f"a point that leaves a valid problem ({err.file}: {err.expected})",
            err.found,
        )

    def spec(self) -> str:
        """The axis as ``KEY=V1,V2,...`` (SI text; a layout axis ``KEY=[8];[4,4]``), which :func:`parse_axis`
        reads back."""
        return f"{self.key}=" + (";" if self.kind == "groups" else ",").join(self.label(v) for v in self.values)


#: The suffix of the sweep key of each form a value may be given in at the sling (units kind -> suffix).
_FORM_SUFFIX = {"length": "travel", "torsional_stiffness": "torsional", "spring_rate": "linear"}


def sling_keys() -> dict:
    """The sweep keys of the values given at the sling: ``"requirements.stroke_travel"`` -> (the key it
    sets, ``"requirements.stroke"``, and the units kind of its values, ``"length"``)."""
    out = {}
    for section in SECTIONS_ORDER:
        for key, spec in SECTIONS[section].items():
            full = f"{section}.{key}"
            forms = [k for k, _ in STIFFNESS_FORMS] if spec.kind == "stiffness" else []
            forms += ["length"] if full in SLING_TRAVEL else []
            for kind in forms:
                out[f"{full}_{_FORM_SUFFIX[kind]}"] = (full, kind)
    return out


def real_key(key: str) -> str:
    """The problem-file key a sweep key sets (``requirements.stroke_travel`` -> ``requirements.stroke``)."""
    return sling_keys().get(key, (key,))[0]


def sweepable_keys() -> dict:
    """Every key a sweep may vary: dotted key -> units kind (with the keys of :func:`sling_keys`, the layout
    :data:`GROUPS` and the per-group design parameters ``variables.e_2`` of up to
    :data:`~synth.problem.groups.MAX_GROUPS` groups)."""
    out = {}
    for section in SECTIONS_ORDER:
        for key, spec in SECTIONS[section].items():
            kind = _kind(key, spec)
            if kind is not None:
                out[f"{section}.{key}"] = kind
            if spec.kind == "variable" and key in GROUP_PARAMETERS:
                for g in range(1, MAX_GROUPS + 1):
                    out[f"{section}.{group_parameter(key, g)}"] = kind
    out[GROUPS] = "groups"
    out.update({key: kind for key, (_, kind) in sling_keys().items()})
    return out


def _spec_of(key: str):
    """The schema entry of a sweep key (a per-group key's is its base's)."""
    section, _, name = real_key(key).partition(".")
    table = SECTIONS[section]
    return table[name] if name in table else table[split_parameter(name)[0]]


def _kind(key, spec):
    if spec.kind == "variable":
        return DESIGN_PARAMETERS[key]
    if spec.kind in ("int", "float"):
        return spec.kind
    return spec.units_kind


def resolve(name: str, file=ARGUMENT, where="vary") -> tuple[str, str]:
    """(dotted key, units kind) of a short or dotted key name."""
    keys = sweepable_keys()
    if not isinstance(name, str) or not name:
        raise ProblemError(file, where, f"a problem-file key to vary ({_EXAMPLES})", shown(name))
    if "." in name:
        if name in keys:
            return name, keys[name]
    else:
        for section in SECTIONS_ORDER:
            if f"{section}.{name}" in keys:
                return f"{section}.{name}", keys[f"{section}.{name}"]
    section, _, short = name.rpartition(".")
    base, group = split_parameter(short) if section in ("", "variables") else (short, None)
    if group is not None and base in SHARED_PARAMETERS:
        raise ProblemError(
            file, where, f"{base} without a group number (the torsion bar's {base} is one value for every group)", name
        )
    if group is not None and base in GROUP_PARAMETERS:
        raise ProblemError(
            file, where, f"{base} of a spring group 1 to {MAX_GROUPS} ({base}_1, {base}_2, ..)", f"group {group}"
        )
    shorts = sorted({k.rpartition(".")[2] for k in keys})
    raise ProblemError(
        file,
        where,
        f"a problem-file key to vary ({_EXAMPLES}){suggest(name, shorts + list(keys))}",
        f"the unknown key {name[:64]!r}",
    )


def axis_value(text, kind, file, where, key):
    """One value of an axis: a number (SI) or a string with its unit (``kind``), finite; a whole number for an
    ``"int"`` key; else a ProblemError naming ``file``, ``where`` and ``key``."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        if isinstance(text, int) and abs(text) > 1.7e308:  # beyond a float
            raise ProblemError(file, where, f"a finite value for {key}", shown(text))
        value = float(text)
    elif isinstance(text, str):
        s = text.strip()
        try:
            value = float(s)
        except ValueError:
            if kind in ("int", "float"):
                raise ProblemError(file, where, f"a number for {key}", shown(text)) from None
            try:
                value = to_si(s, kind)
            except UnitParseError as err:
                raise ProblemError(file, where, f"{key}: {err.expected}", err.found) from None
    else:
        raise ProblemError(file, where, f"a value for {key}", shown(text))
    if not math.isfinite(value):
        raise ProblemError(file, where, f"a finite value for {key}", shown(text))
    if kind == "int":
        if value != int(value):
            raise ProblemError(file, where, f"a whole number for {key}", shown(text))
        return int(value)
    return value


def _check_range(key, values, file, where, kind, unit=None, spec_of=None):
    """Each value in its key's plain range (``spec_of(key)``, default the schema's; None: no plain range); the
    range and the value shown in ``unit`` (the one the axis was written in) where it has one."""
    spec = (spec_of or _spec_of)(key)
    if spec is None:
        return
    if key in sling_keys():  # converted with each point's reel radius: its range is checked at each point
        spec = type(spec)(spec.kind, lo=spec.lo if spec.lo == 0 else None, lo_open=spec.lo_open)
    for v in values:
        if not spec.admits(v):
            if unit is None or kind in ("int", "float"):
                raise ProblemError(file, where, f"values of {key} {spec.range_text()}".strip(), f"{v:g} (SI)")
            lo, hi = (None if b is None else text_in(b, unit, kind) for b in (spec.lo, spec.hi))
            if lo is not None and hi is not None:
                bounds = f"above {lo} and at most {hi}" if spec.lo_open else f"between {lo} and {hi}"
            else:
                bounds = f"{'above' if spec.lo_open else 'of at least'} {lo}" if lo is not None else f"of at most {hi}"
            raise ProblemError(file, where, f"values of {key} {bounds}", text_in(v, unit, kind))


def _read(key, kind, items, file, where, sling: bool = True):
    """(sweep key, kind, values) of an axis's value texts: of the key's own kind, or all of one form the key
    may be given in at the sling (``stroke`` in mm: the key ``requirements.stroke_travel``)."""
    try:
        return key, kind, tuple(axis_value(v, kind, file, where, key) for v in items)
    except ProblemError as first:
        forms = [(k, form) for k, (real, form) in sling_keys().items() if real == key] if sling else []
        if not forms:
            raise
        for sweep_key, form in forms:
            if any(not isinstance(v, str) or _bare(v) for v in items):  # a bare number is SI of the key's kind
                break
            try:
                return sweep_key, form, tuple(axis_value(v, form, file, where, sweep_key) for v in items)
            except ProblemError:
                continue
        named = " or ".join(_FORM_NAMES[form] for _, form in forms)
        raise ProblemError(
            first.file, first.key, f"{first.expected}; or every value {named} with its unit", first.found
        ) from None


#: The forms at the sling in words.
_FORM_NAMES = {
    "length": "a sling travel like '100 mm'",
    "torsional_stiffness": "a torsional stiffness like '0.2 N*m/deg'",
    "spring_rate": "a sling force per sling travel like '0.26 N/mm'",
}


def _bare(text: str) -> bool:
    try:
        float(text.strip())
    except ValueError:
        return False
    return True


def parse_axis(text, file=ARGUMENT, where="vary") -> Axis:
    """An axis from ``NAME=START:STOP:COUNT`` or ``NAME=V1,V2,...`` (see the module docstring)."""
    form = "NAME=START:STOP:COUNT or NAME=V1,V2,..."
    if not isinstance(text, str) or text.count("=") != 1:
        raise ProblemError(file, where, form, shown(text))
    name, _, rest = text.partition("=")
    key, kind = resolve(name.strip(), file, where)
    return axis(key, rest.strip(), file, where, kind)


def axis(
    key: str, values, file=ARGUMENT, where="vary", kind: str | None = None, spec_of=None, sling: bool = True
) -> Axis:
    """An axis of a resolved key from ``"START:STOP:COUNT"``, ``"V1,V2,..."`` or a list of values
    (numbers SI, or strings with units), each within its key's plain range: ``spec_of(key)``, the schema entry
    (None: checked with each point's problem; default: the problem file's schema); ``sling``: a length key may
    be given at the sling (False: only in its own kind)."""
    if kind is None:
        key, kind = resolve(key, file, where)
    if kind == "groups":
        return Axis(key, _layouts(values, file, where), kind, (str(file), where))
    vals: tuple[float, ...]  # ints for a whole-number key
    if isinstance(values, str) and ":" in values:
        parts = values.split(":")
        if len(parts) != 3:
            raise ProblemError(file, where, f"{key}: START:STOP:COUNT", shown(values))
        try:
            count = int(parts[2].strip())
        except ValueError:
            raise ProblemError(
                file, where, f"{key}: a whole COUNT of points in START:STOP:COUNT", shown(parts[2].strip(), 40)
            ) from None
        if not 1 <= count <= MAX_COUNT:
            raise ProblemError(file, where, f"{key}: a COUNT between 1 and {MAX_COUNT}", str(count))
        key, kind, (start, stop) = _read(key, kind, parts[:2], file, where, sling)
        if count == 1:
            if start != stop:
                raise ProblemError(file, where, f"{key}: START = STOP for one point (or COUNT >= 2)", shown(values))
            vals = (start,)
        elif start == stop:
            raise ProblemError(file, where, f"{key}: START different from STOP for {count} points", shown(values))
        elif kind == "int":
            step, rem = divmod(stop - start, count - 1)
            if rem:
                raise ProblemError(
                    file, where, f"{key}: whole-number steps (STOP - START divisible by COUNT - 1)", shown(values)
                )
            vals = tuple(start + i * step for i in range(count))
        else:
            vals = tuple(start + (stop - start) * i / (count - 1) for i in range(count))
            # the ends exactly, and a point that round-off left just beside zero (-0.3:0.3:5) at zero
            tiny = 1e-12 * max(abs(start), abs(stop))
            vals = tuple(0.0 if abs(v) < tiny else v for v in vals[:-1]) + (stop,)
    else:
        items = (
            values.split(",")
            if isinstance(values, str)
            else list(values)
            if isinstance(values, (list, tuple))
            else [values]
        )
        if not 1 <= len(items) <= MAX_COUNT or (isinstance(values, str) and not values.strip()):
            raise ProblemError(file, where, f"{key}: 1 to {MAX_COUNT} values", shown(values))
        key, kind, vals = _read(key, kind, items, file, where, sling)
        if len(set(vals)) != len(vals):
            raise ProblemError(file, where, f"{key}: distinct values", shown(values))
    _check_range(key, vals, file, where, kind, _unit(values), spec_of or _spec_of)
    return Axis(key, vals, kind, (str(file), where))


def _unit(values):
    """The unit an axis's values are written in (the first one that names one), or None."""
    texts = values.replace(":", ",").split(",") if isinstance(values, str) else values
    texts = texts if isinstance(texts, (list, tuple)) else [texts]
    return next((u for u in (unit_of(t.strip()) if isinstance(t, str) else None for t in texts) if u), None)


# -- the spring layout as an axis ------------------------------------------------------------------

_LAYOUT_LIST = re.compile(r"\[([^\[\]]*)\]")
_LAYOUTS_TEXT = re.compile(r"\s*\[[^\[\]]*\]\s*(?:[;,]\s*\[[^\[\]]*\]\s*)*[;,]?\s*")


def layout_text(counts) -> str:
    """A layout as the sweep writes it: ``[4,4]``."""
    return "[" + ",".join(str(int(n)) for n in counts) + "]"


def _layout(item, file, where) -> tuple:
    """One layout (the springs of each group) from ``[4, 4]``, ``"[4,4]"`` or ``(4, 4)``."""
    if isinstance(item, str):
        m = _LAYOUT_LIST.fullmatch(item.strip())
        if m is None:
            raise ProblemError(file, where, f"{GROUPS}: {LAYOUTS}", shown(item, 40))
        parts = [p.strip() for p in m[1].split(",")]
        try:
            item = [int(p) for p in parts]
        except ValueError:
            raise ProblemError(
                file, where, f"{GROUPS}: whole numbers of springs in {LAYOUTS}", shown(m[0], 40)
            ) from None
    if (
        not isinstance(item, (list, tuple))
        or not 1 <= len(item) <= MAX_GROUPS
        or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 1000 for n in item)
    ):
        raise ProblemError(
            file,
            where,
            f"{GROUPS}: layouts of 1 to {MAX_GROUPS} groups of 1 to 1000 springs each, {LAYOUTS}",
            shown(item, 40),
        )
    return tuple(item)


def _layouts(values, file, where) -> tuple:
    """The layouts of a :data:`GROUPS` axis: ``"[8];[4,4]"`` (or with ``,`` between the lists), or a list of
    layouts (``[[8], [4, 4]]``, ``["[8]", "[4,4]"]``)."""
    if isinstance(values, str):
        if not _LAYOUTS_TEXT.fullmatch(values):
            raise ProblemError(file, where, f"{GROUPS}: {LAYOUTS}", shown(values, 60))
        items: list = [m[0] for m in _LAYOUT_LIST.finditer(values)]
    elif isinstance(values, (list, tuple)):
        items = list(values)
    else:
        items = [values]
    if not 1 <= len(items) <= MAX_COUNT:
        raise ProblemError(file, where, f"{GROUPS}: 1 to {MAX_COUNT} layouts, {LAYOUTS}", shown(values))
    out = tuple(_layout(item, file, where) for item in items)
    if len(set(out)) != len(out):
        raise ProblemError(file, where, f"{GROUPS}: distinct layouts", shown(values))
    return out


def layout_of(text) -> tuple:
    """The layout of a table's cell (``"[4,4]"``) or of a layout given as a list."""
    return _layout(text, ARGUMENT, GROUPS)


def layout_values(problem, counts) -> dict:
    """The problem-file keys that give ``problem`` the spring layout ``counts`` (see the module docstring):
    ``springs.groups`` (None for one group) and ``springs.count``, and the per-group keys of ``[design]`` and
    ``[variables]`` carried over to the layout's groups (None: a key left out)."""
    counts = tuple(int(n) for n in counts)
    have = len(problem.springs.group_counts)
    out: dict = {"springs.groups": list(counts) if len(counts) > 1 else None, "springs.count": sum(counts)}
    data = problem.to_dict()
    for section in ("design", "variables"):
        for key, value in (data.get(section) or {}).items():
            base, group = split_parameter(key)
            if group is None:
                continue
            if group > len(counts):
                out[f"{section}.{key}"] = None
            elif group == have:
                for g in range(have + 1, len(counts) + 1):
                    out[f"{section}.{group_parameter(base, g)}"] = value
    return out


def point_values(problem, axes, combo) -> dict:
    """The problem-file keys a sweep point sets (``problem.with_values`` takes them): each axis's key at its
    value, a layout's keys by :func:`layout_values` (the other axes' keys after them, so an axis ``e_3`` fixes
    the value a new group took over)."""
    out: dict = {}
    for ax, v in zip(axes, combo, strict=True):
        if ax.kind == "groups":
            out.update(layout_values(problem, v))
    for ax, v in zip(axes, combo, strict=True):
        if ax.kind != "groups":
            out[ax.key] = ax.text(v)
    return out
