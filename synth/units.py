"""Units at the edges: one pint registry, parsing of problem-file values to SI floats.

A dimensional value in a problem file is either a string with its unit (``"100 mm"``,
``"2.52 N*m/deg"``) or a bare number meaning SI (m, N, N*m, rad, Pa, ...). Angles are
dimensionless in pint; quantities *per angle* (stiffnesses) must name an angle unit when
they carry a unit, so that ``"500 N"`` is not silently read as ``500 N/rad``.

Safety: a unit string is checked against a small grammar before pint sees it (a number or a
fraction such as ``1/6``, then unit names joined by ``*``, ``/`` and one-digit powers), so no
expression of arbitrary size is ever evaluated (``"9**9**9 mm"`` is refused at once). Every value
must be finite and, unless zero, of a plausible size for its kind (:attr:`Kind.span`).
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
import re
from dataclasses import dataclass

from synth.cache import cache_root, read_private_json, write_private_json


@functools.cache
def registry():
    """The one pint registry, made on first use (0.4 to 0.9 s; a run whose units are all in the memo
    never makes it). pint's own disk cache is off: it would load pickles from ``~/.cache/pint``, a
    folder outside synth's private cache that nobody checks, and a pickle runs code when loaded."""
    import pint  # lazy: pint (start-up time)

    return pint.UnitRegistry(cache_folder=None)


@dataclass(frozen=True)
class Kind:
    """A physical kind of value.

    Attributes
    ----------
    name : the kind's name (a key of :data:`KINDS`)
    si : the SI unit (pint spelling)
    example : an example for error messages
    span : (smallest, largest) magnitude a nonzero value may have, SI; beyond it a value is refused
    per_angle : a stiffness per angle: a value with units must name an angle unit
    """

    name: str
    si: str
    example: str
    span: tuple[float, float]
    per_angle: bool = False


KINDS = {
    k.name: k
    for k in [
        Kind("length", "m", "'100 mm'", (1e-6, 100.0)),
        Kind("angle", "rad", "'15 deg'", (1e-9, 1e3)),
        Kind("force", "N", "'500 N'", (1e-9, 1e9)),
        Kind("torque", "N*m", "'100 N*m'", (1e-9, 1e8)),
        Kind("torsional_stiffness", "N*m/rad", "'2.52 N*m/deg'", (1e-6, 1e9), True),
        Kind("force_stiffness", "N/rad", "'0.45 N/deg'", (1e-6, 1e10), True),
        Kind("spring_rate", "N/m", "'18 N/mm'", (1e-3, 1e10)),
        Kind("pressure", "Pa", "'845 MPa'", (1.0, 1e13)),
        Kind("energy", "J", "'38 J'", (1e-9, 1e9)),
        Kind("time", "s", "'1 ms'", (1e-7, 1e6)),
        Kind("frequency", "Hz", "'2 Hz'", (1e-6, 1e6)),
        Kind("angular_speed", "rad/s", "'3000 rpm'", (1e-9, 1e6)),
        Kind("velocity", "m/s", "'17.3 mm/s'", (1e-9, 1e3)),
        Kind("mass", "kg", "'50 kg'", (1e-9, 1e6)),
        Kind("acceleration", "m/s**2", "'1.62 m/s^2'", (1e-9, 1e4)),
        Kind("inertia", "kg*m**2", "'12 kg*cm^2'", (1e-12, 1e6)),
        Kind("rotational_damping", "N*m*s/rad", "'0.01 N*m*s/rad'", (1e-12, 1e9)),
        Kind("linear_damping", "N*s/m", "'0.5 N*s/mm'", (1e-12, 1e10)),
        Kind("momentum", "N*s", "'2 N*s'", (1e-9, 1e6)),
        Kind("dimensionless", "", "0.5", (1e-12, 1e12)),
    ]
}

_ANGLE_UNITS = {"radian", "degree", "arcminute", "arcsecond", "turn", "revolution", "gradian"}

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?"
_NAME = r"[A-Za-z_][A-Za-z0-9_]{0,30}"
_POWER = r"(?:\s*(?:\*\*|\^)\s*-?[1-9])?"
_FACTOR = rf"(?:{_NAME}|\(\s*{_NAME}(?:\s*[*/]\s*{_NAME})*\s*\)){_POWER}"
_UNIT_EXPR = rf"{_FACTOR}(?:\s*(?:[*/]\s*)?{_FACTOR})*"
_QUANTITY = re.compile(rf"\s*(?:{_NUMBER}(?:\s*/\s*{_NUMBER})?)?\s*(?:/?\s*{_UNIT_EXPR})?\s*")
#: The longest unit string accepted.
MAX_TEXT = 80


class UnitParseError(ValueError):
    """A value could not be read as the kind asked for; ``expected`` and ``found`` say why."""

    def __init__(self, expected, found):
        super().__init__(f"expected {expected}, found {found}")
        self.expected = expected
        self.found = found


def article(words: str) -> str:
    """``words`` with its indefinite article: "an angle", "a length"."""
    return f"{'an' if words[:1].lower() in 'aeiou' else 'a'} {words}"


def describe(kind: str) -> str:
    """What a value of this kind looks like, for error messages."""
    k = KINDS[kind]
    return f"{article(k.name.replace('_', ' '))} like {k.example} (or a bare number in {k.si or 'SI'})"


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "...'"


def _quantity(text: str, k: Kind):
    """Parse a unit string safely; returns a pint Quantity."""
    if len(text) > MAX_TEXT or not _QUANTITY.fullmatch(text):
        raise UnitParseError(describe(k.name), f"{_short(text)}, which is not a number with a unit")
    ureg = registry()
    try:
        q = ureg.Quantity(text.strip())
    except Exception:  # pint's parser raises many types on malformed text
        raise UnitParseError(describe(k.name), f"{_short(text)}, which is not a quantity pint can read") from None
    if not hasattr(q, "dimensionality"):  # a plain number in a string
        q = ureg.Quantity(float(q), "")
    return q


# -- what pint said about a unit, remembered across runs (so a run need not import pint) ----------

_SPLIT = re.compile(rf"\s*(?P<num>{_NUMBER})(?:\s*/\s*(?P<den>{_NUMBER}))?\s*(?P<unit>.*?)\s*")


@functools.cache
def _memo_path():
    """``<cache root>/units.json`` (:func:`synth.cache.cache_root`), or None when there is no usable cache."""

    root = cache_root()
    return None if root is None else root / "units.json"


def _entry_ok(key, value) -> bool:
    if key.startswith("unit:"):
        return (
            isinstance(value, list)
            and len(value) == 3
            and isinstance(value[0], float)
            and math.isfinite(value[0])
            and isinstance(value[1], str)
            and isinstance(value[2], bool)
        )
    return key == "pint" or (key.startswith("kind:") and isinstance(value, str))


#: Largest unit memo read, bytes (a few hundred entries take a few kB).
MEMO_BYTES = 1 << 20


@functools.cache
def _memo() -> dict:
    """What pint said about units, remembered: trusted only when private, small, well-formed and from the
    installed pint."""
    data = read_private_json(_memo_path(), MEMO_BYTES)  # a memo another user could have written is not trusted
    if data.get("pint") != _pint_version():  # another pint read units otherwise
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and _entry_ok(k, v)}


@functools.lru_cache(maxsize=1)
def _pint_version() -> str | None:
    """The installed pint's version, from its metadata (without importing it)."""
    try:
        return importlib.metadata.version("pint")
    except importlib.metadata.PackageNotFoundError:
        return None


def _remember(key: str, entry) -> None:

    memo = _memo()
    memo[key] = entry
    if "pint" not in memo:
        memo["pint"] = _pint_version()
    path = _memo_path()  # the root exists and is private (no folder is made here)
    if path is None:
        return
    try:
        write_private_json(path, memo)
    except OSError:
        pass


def _unit_facts(unit: str, k: Kind):
    """(factor to SI, dimensionality text, per-angle) of a unit expression, from pint or the memo."""
    key = "unit:" + unit
    if key not in _memo():
        q = _quantity("1 " + unit if unit else "1", k)
        base = q.to_base_units()
        if not math.isfinite(float(base.magnitude)):
            raise UnitParseError(describe(k.name), f"{_short(unit)}, which is not finite")
        per_angle = bool({registry().get_name(u) for u, p in q.unit_items() if p < 0} & _ANGLE_UNITS)
        _remember(key, [float(base.magnitude), str(q.dimensionality), per_angle])
    return _memo()[key]


def _kind_dimensionality(k: Kind) -> str:
    key = "kind:" + k.name
    if key not in _memo():
        _remember(key, str(registry().Quantity(1, k.si).dimensionality))
    return _memo()[key]


def to_si(value, kind: str) -> float:
    """Convert a problem-file value to an SI float.

    Parameters
    ----------
    value : str, int or float
        ``"100 mm"`` or a bare number (already SI).
    kind : str
        A key of :data:`KINDS`.

    Returns
    -------
    float
        The value in the SI unit of ``kind`` (angles in rad).

    Raises
    ------
    UnitParseError
        On a wrong type, an unknown unit, a unit of the wrong dimension, a non-finite value or
        one outside the kind's plausible span.
    """
    k = KINDS[kind]
    if isinstance(value, bool):
        raise UnitParseError(describe(kind), f"the boolean {str(value).lower()}")
    if isinstance(value, (int, float)):
        out = float(value) if abs(value) < 1e300 else math.inf
    elif isinstance(value, str):
        if len(value) > MAX_TEXT or not _QUANTITY.fullmatch(value):
            raise UnitParseError(describe(kind), f"{_short(value)}, which is not a number with a unit")
        m = _SPLIT.fullmatch(value)
        if m is None:  # a unit with no number: pint's reading
            _quantity(value, k)  # pint checks the unit
            number, unit = 1.0, value.strip()
        else:
            den = float(m.group("den")) if m.group("den") else 1.0
            if den == 0:
                raise UnitParseError(describe(kind), f"{_short(value)}, a division by zero")
            number = float(m.group("num")) / den
            unit = m.group("unit")
        try:
            factor, dim, per_angle = _unit_facts(unit, k)
        except UnitParseError:
            raise UnitParseError(describe(kind), f"{_short(value)}, which is not a quantity pint can read") from None
        if not math.isfinite(factor):
            raise UnitParseError(describe(kind), f"{_short(value)}, which is not finite")
        if dim != _kind_dimensionality(k):
            raise UnitParseError(
                describe(kind), f"{_short(value)} ({_dimension_name(_quantity(value, k).dimensionality)})"
            )
        if k.per_angle and not per_angle:
            raise UnitParseError(describe(kind), f"{_short(value)}, which is not per angle")
        out = number * factor
    else:
        raise UnitParseError(describe(kind), f"a {type(value).__name__} ({_short(value)})")
    if not math.isfinite(out):
        raise UnitParseError(describe(kind), f"{_short(value)}, which is not finite")
    lo, hi = k.span
    if out != 0 and not lo <= abs(out) <= hi:
        raise UnitParseError(
            f"{describe(kind)} of size {lo:g} to {hi:g} {k.si}".rstrip(), f"{_short(value)} = {out:.3g} {k.si}".rstrip()
        )
    return out


_NAMED_DIMENSIONS = [
    "length",
    "force",
    "torque",
    "pressure",
    "time",
    "frequency",
    "velocity",
    "mass",
    "acceleration",
    "inertia",
    "spring_rate",
    "linear_damping",
    "momentum",
]


def _dimension_name(dim) -> str:
    if not dim:
        return "dimensionless"
    for name in _NAMED_DIMENSIONS:
        if registry().Quantity(1, KINDS[name].si).dimensionality == dim:
            return "a " + name.replace("_", " ").replace("frequency", "frequency or speed")
    return str(dim)


def unit_of(text) -> str | None:
    """The unit a problem-file string is written in (``"100 mm"`` -> ``"mm"``, ``"0.45 N/deg"`` ->
    ``"N/deg"``); None for a bare number or a text that is not a number with a unit."""
    if not isinstance(text, str) or len(text) > MAX_TEXT:
        return None
    m = _SPLIT.fullmatch(text)
    unit = m.group("unit") if m is not None else None
    return unit or None


def factor(unit: str, kind: str) -> float:
    """What one ``unit`` is in the SI unit of ``kind`` (``factor("mm", "length")`` = 0.001).

    Raises
    ------
    UnitParseError
        When the unit is not one of that kind.
    """
    if not unit:
        return 1.0
    k = KINDS[kind]
    if len(unit) > MAX_TEXT or not _QUANTITY.fullmatch("1 " + unit):
        raise UnitParseError(describe(kind), f"{_short(unit)}, which is not a unit")
    try:
        f, dim, _ = _unit_facts(unit, k)
    except UnitParseError:
        raise UnitParseError(describe(kind), f"{_short(unit)}, which is not a unit pint can read") from None
    if dim != _kind_dimensionality(k) or not math.isfinite(f) or f == 0:
        raise UnitParseError(describe(kind), f"{_short(unit)}, which is not a unit of {k.name.replace('_', ' ')}")
    return f


def in_unit(value: float, unit: str | None, kind: str) -> float:
    """An SI value of ``kind`` expressed in ``unit`` (SI when ``unit`` is None or not of the kind)."""
    if not unit:
        return float(value)
    try:
        return float(value) / factor(unit, kind)
    except (UnitParseError, ZeroDivisionError):
        return float(value)


def text_in(value: float, unit: str | None, kind: str, digits: int = 6) -> str:
    """An SI value of ``kind`` as text in ``unit`` (``"95.4930 deg"``), in the SI unit when ``unit`` is None."""
    if not unit:
        return f"{float(value):.{digits}g} {KINDS[kind].si}".strip()
    try:
        x = float(value) / factor(unit, kind)
    except (UnitParseError, ZeroDivisionError):
        return f"{float(value):.{digits}g} {KINDS[kind].si}".strip()
    return f"{x:.{digits}g} {unit}"


def si_text(value: float, kind: str) -> str:
    """An SI value written as a problem-file string that :func:`to_si` reads back exactly (``"0.4 m"``)."""
    unit = KINDS[kind].si
    return f"{float(value)!r} {unit}".strip() if unit else repr(float(value))


def check_si(value, kind: str) -> float:
    """Check an SI number of a kind (finite, within the kind's span unless zero); returns it as float.

    Raises
    ------
    UnitParseError
        Naming what was expected and what was found.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UnitParseError(describe(kind), f"a {type(value).__name__} ({_short(value)})")
    return to_si(value, kind)
