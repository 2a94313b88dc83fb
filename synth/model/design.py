"""The design parameters of one LSM, in SI."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

_DEG = 180 / math.pi
#: How :class:`Design` shows its fields: display unit and factor from SI.
_DISPLAY = {
    "T_prime": ("N*m/deg", 1 / _DEG),
    "q_st": ("deg", _DEG),
    "k": ("N/mm", 1e-3),
    "l0": ("mm", 1e3),
    "l_st": ("mm", 1e3),
    "e": ("mm", 1e3),
    "r": ("mm", 1e3),
    "d": ("mm", 1e3),
    "L_tor": ("mm", 1e3),
    "phi": ("deg", _DEG),
    "R": ("mm", 1e3),
}


@dataclass(frozen=True)
class Design:
    """One low-stiffness mechanism (paper section 2.2; model.md sections 1-1b).

    Fields may be floats or CasADi symbols (the NLP builds a symbolic Design); the problem
    loader validates numeric designs.

    Attributes
    ----------
    T_prime : torsional stiffness of the torsion bar, N*m/rad
    q_st : pre-twist of the torsion bar at the working point, rad
    k : rate of one compression spring, N/m
    l0 : free length of one spring, m
    l_st : installed spring length at q = 0, m
    e : outer hinge to LSM axis, m
    r : inner hinge to LSM axis, m
    d : torsion bar diameter, m
    L_tor : torsion bar active length, m
    phi : angular offset of the inner hinges (half the springs +phi, half -phi), rad
    n_springs : number of springs
    R : reel radius, m

    Examples
    --------
    >>> import math
    >>> Design(T_prime=2.52 / (math.pi / 180), q_st=0.35, k=18e3, l0=0.1, l_st=0.077, e=0.1, r=0.03,
    ...        d=9.4e-3, L_tor=0.4).k
    18000.0
    """

    T_prime: Any
    q_st: Any
    k: Any
    l0: Any
    l_st: Any
    e: Any
    r: Any
    d: Any
    L_tor: Any
    phi: Any = 0.0
    n_springs: Any = 8
    R: Any = 0.1

    def __repr__(self) -> str:
        """The design in engineering units (N*m/deg, deg, N/mm, mm), e.g. ``Design(T_prime=2.52 N*m/deg, ...)``;
        a symbolic field (of the NLP) shows as CasADi prints it."""
        parts = []
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            unit, factor = _DISPLAY.get(f.name, ("", 1.0))
            if isinstance(value, (ca.SX, ca.MX)):  # a CasADi expression (of the NLP)
                text = str(value)
            else:
                text = f"{float(value) * factor:.6g}" + (f" {unit}" if unit else "")
            parts.append(f"{f.name}={text}")
        return f"Design({', '.join(parts)})"

    def replace(self, **changes) -> Design:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The fields as a dict of floats (n_springs as int), in SI."""
        out = {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}
        out["n_springs"] = int(round(out["n_springs"]))
        return out


#: The fields packed by :func:`design_vector`, in order (all of Design).
DESIGN_VECTOR_FIELDS = tuple(f.name for f in dataclasses.fields(Design))


def design_vector(design: Design):
    """Pack a design into a CasADi column (SX if any field is symbolic, else DM)."""
    return ca.vertcat(*[getattr(design, name) for name in DESIGN_VECTOR_FIELDS])


def design_from_vector(p) -> Design:
    """Unpack a column made by :func:`design_vector` (symbolic or numeric)."""
    return Design(**{name: p[i] for i, name in enumerate(DESIGN_VECTOR_FIELDS)})
