"""The design parameters of one LSM, in SI."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import casadi as ca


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
