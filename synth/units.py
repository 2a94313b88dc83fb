"""Units at the edges: one pint registry, parsing of problem-file values to SI floats.

A dimensional value in a problem file is either a string with its unit (``"100 mm"``,
``"2.52 N*m/deg"``) or a bare number meaning SI (m, N, N*m, rad, Pa, ...). Angles are
dimensionless in pint; quantities *per angle* (stiffnesses) must name an angle unit when
they carry a unit, so that ``"500 N"`` is not silently read as ``500 N/rad``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pint

UREG = pint.UnitRegistry()


@dataclass(frozen=True)
class Kind:
    """A physical kind of value: its pint dimensionality, SI unit and an example."""

    name: str
    dimensionality: str
    si: str
    example: str
    per_angle: bool = False


KINDS = {
    k.name: k
    for k in [
        Kind("length", "[length]", "m", "'100 mm'"),
        Kind("angle", "", "rad", "'15 deg'"),
        Kind("force", "[force]", "N", "'500 N'"),
        Kind("torque", "[force]*[length]", "N*m", "'100 N*m'"),
        Kind("torsional_stiffness", "[force]*[length]", "N*m/rad", "'2.52 N*m/deg'", True),
        Kind("force_stiffness", "[force]", "N/rad", "'0.45 N/deg'", True),
        Kind("spring_rate", "[force]/[length]", "N/m", "'18 N/mm'"),
        Kind("pressure", "[pressure]", "Pa", "'845 MPa'"),
        Kind("energy", "[energy]", "J", "'38 J'"),
        Kind("time", "[time]", "s", "'1 ms'"),
        Kind("frequency", "1/[time]", "Hz", "'2 Hz'"),
        Kind("angular_speed", "1/[time]", "rad/s", "'3000 rpm'"),
        Kind("velocity", "[length]/[time]", "m/s", "'17.3 mm/s'"),
        Kind("mass", "[mass]", "kg", "'50 kg'"),
        Kind("acceleration", "[length]/[time]**2", "m/s^2", "'1.62 m/s^2'"),
        Kind("inertia", "[mass]*[length]**2", "kg*m^2", "'12 kg*cm^2'"),
        Kind("rotational_damping", "[force]*[length]*[time]", "N*m*s/rad", "'0.01 N*m*s/rad'"),
        Kind("linear_damping", "[force]*[time]/[length]", "N*s/m", "'0.5 N*s/mm'"),
        Kind("momentum", "[force]*[time]", "N*s", "'2 N*s'"),
        Kind("dimensionless", "", "1", "0.5"),
    ]
}

_ANGLE_UNITS = {"radian", "degree", "arcminute", "arcsecond", "turn", "revolution", "gradian"}


class UnitParseError(ValueError):
    """A value could not be read as the kind asked for; ``expected`` and ``found`` say why."""

    def __init__(self, expected, found):
        super().__init__(f"expected {expected}, found {found}")
        self.expected = expected
        self.found = found


def _describe(kind: Kind) -> str:
    return f"a {kind.name.replace('_', ' ')} like {kind.example} (or a bare number in {kind.si})"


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
        On a wrong type, an unknown unit, or a unit of the wrong dimension.
    """
    k = KINDS[kind]
    if isinstance(value, bool):
        raise UnitParseError(_describe(k), f"the boolean {str(value).lower()}")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        try:
            q = UREG.Quantity(value.strip())
        except Exception:  # pint's parser raises many types on malformed text
            raise UnitParseError(_describe(k), f"{value!r}, which is not a quantity pint can read") from None
        if not isinstance(q, pint.Quantity):  # a plain number in a string
            q = UREG.Quantity(float(q), "")
        expected_dim = UREG.Quantity(1, _reference_unit(k)).dimensionality
        if q.dimensionality != expected_dim:
            found_dim = _dimension_name(q.dimensionality)
            raise UnitParseError(_describe(k), f"{value!r} ({found_dim})")
        if k.per_angle:
            names = {UREG.get_name(u) for u, p in q.unit_items() if p < 0}
            if not names & _ANGLE_UNITS:
                raise UnitParseError(_describe(k), f"{value!r}, which is not per angle")
        out = float(q.to(_reference_unit(k)).magnitude)
    else:
        raise UnitParseError(_describe(k), f"a {type(value).__name__} ({value!r})")
    if not math.isfinite(out):
        raise UnitParseError(_describe(k), f"{value!r}, which is not finite")
    return out


_REFERENCE = {
    "length": "m", "angle": "rad", "force": "N", "torque": "N*m", "torsional_stiffness": "N*m/rad",
    "force_stiffness": "N/rad", "spring_rate": "N/m", "pressure": "Pa", "energy": "J", "time": "s",
    "frequency": "Hz", "angular_speed": "rad/s", "velocity": "m/s", "mass": "kg",
    "acceleration": "m/s**2", "inertia": "kg*m**2", "rotational_damping": "N*m*s/rad",
    "linear_damping": "N*s/m", "momentum": "N*s", "dimensionless": "",
}


def _reference_unit(k: Kind) -> str:
    return _REFERENCE[k.name]


_NAMED_DIMENSIONS = ["length", "force", "torque", "pressure", "time", "frequency", "velocity", "mass",
                     "acceleration", "inertia", "spring_rate", "linear_damping", "momentum"]


def _dimension_name(dim) -> str:
    if not dim:
        return "dimensionless"
    for name in _NAMED_DIMENSIONS:
        if UREG.Quantity(1, _REFERENCE[name]).dimensionality == dim:
            return "a " + name.replace("_", " ").replace("frequency", "frequency or speed")
    return str(dim)


def from_si(value: float, unit: str) -> float:
    """Express an SI float in an engineering unit (for reports), e.g. ``from_si(0.1, 'mm')``."""
    q = UREG.Quantity(value, UREG.Quantity(1, unit).to_base_units().units)
    return float(q.to(unit).magnitude)
