"""The NLP's design variables: bounds (from ``[variables]`` or documented defaults) and scales.

Default bounds (SI), with Q_C = design_force * R and q_H the half stroke:

=========  ==============================================  =================================
T_prime    0.01 .. 1 x Q_C / q_H                            N*m/rad
q_st       0 .. pi                                          rad
k          100 .. 1e6                                       N/m
l0         10 mm .. 2 e_max (the envelope's diameter)         m
l_st       1 mm .. 2 e_max                                  m
e          r_min + hinge_gap_min .. e_max                   m
r          r_min .. e_max - hinge_gap_min                   m
d          0.5 mm .. 200 mm                                 m
L_tor      1 mm .. torsion_bar_length_max                   m
phi        fixed at 0 unless listed                         rad
=========  ==============================================  =================================

With more than one spring group (``[springs] groups``), a per-group parameter that ``[variables]`` names with
a group number (``e_1``, ``e_2``) is one variable per group, with the default bounds of its base; the others
are one variable every group shares (:func:`names_of`).

The envelope limits (e_max, r_min, hinge gap, torsion_bar_length_max) are also NLP constraints,
so they are reported with their multipliers. Each variable is scaled by a reference value so the
NLP sees numbers of order one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from synth.errors import ProblemError
from synth.model import lsm
from synth.model.design import Design, design_of, group_parameter, split_parameter
from synth.problem.groups import per_group_parameters
from synth.problem.schema import DESIGN_PARAMETERS
from synth.problem.types import Problem

#: The variable order of the NLP of one spring group.
NAMES = tuple(DESIGN_PARAMETERS)


def names_of(problem: Problem) -> tuple:
    """The NLP's variables of a problem, in order: :data:`NAMES`, each per-group parameter that ``[variables]``
    names with a group number (``e_1``) expanded in place to one per group (``e_1``, ``e_2``, ..)."""
    counts = problem.springs.group_counts
    own = per_group_parameters(problem.variables) if len(counts) > 1 else ()
    out: list[str] = []
    for name in NAMES:
        if name in own:
            out.extend(group_parameter(name, g) for g in range(1, len(counts) + 1))
        else:
            out.append(name)
    return tuple(out)


def design_of_values(names, values, problem: Problem, R=None) -> Design:
    """The design of the NLP variables ``names`` at ``values`` (floats or symbols) for a problem's spring
    groups; ``R`` defaults to the problem's reel radius."""
    return design_of(
        dict(zip(names, values)), problem.springs.group_counts, problem.envelope.reel_radius if R is None else R
    )


def values_of_design(names, design: Design) -> np.ndarray:
    """The NLP variables ``names`` of a numeric design (a shared variable from the first group)."""
    out = []
    for name in names:
        base, group = split_parameter(name)
        if group is None:
            out.append(float(getattr(design, name)))
        else:
            out.append(float(getattr(design.groups[group - 1], base)))
    return np.array(out, float)


def default_bounds(problem: Problem) -> dict:
    """The documented default bounds of each parameter, SI: name -> (lo, hi)."""
    env, req = problem.envelope, problem.requirements
    q_c = lsm.design_torque(req.design_force, env.reel_radius)
    gap = env.hinge_gap_min
    return {
        "T_prime": (0.01 * q_c / req.stroke, q_c / req.stroke),
        "q_st": (0.0, math.pi),
        "k": (100.0, 1e6),
        "l0": (0.01, 2 * env.e_max),
        "l_st": (0.001, 2 * env.e_max),
        "e": (env.r_min + gap, env.e_max),
        "r": (env.r_min, env.e_max - gap),
        "d": (0.5e-3, 0.2),
        "L_tor": (1e-3, env.torsion_bar_length_max),
        "phi": (0.0, 0.0),
    }


@dataclass(frozen=True)
class VariableSet:
    """Bounds, initial values and scales of the ten design parameters (SI, in :data:`NAMES` order).

    Attributes
    ----------
    lower, upper : bounds
    init : initial value given in the file (NaN where none)
    scale : reference magnitude; the NLP variable is value / scale
    names : the variables (:func:`names_of`)
    """

    lower: np.ndarray
    upper: np.ndarray
    init: np.ndarray
    scale: np.ndarray
    names: tuple = NAMES

    @property
    def free(self) -> np.ndarray:
        """Mask of the parameters that are not fixed."""
        return self.upper > self.lower

    def index(self, name: str) -> int:
        return self.names.index(name)

    def indices(self, base: str) -> list:
        """The indices of a parameter's variables: the shared one, or every group's."""
        return [i for i, n in enumerate(self.names) if split_parameter(n)[0] == base]


def variable_set(problem: Problem) -> VariableSet:
    """Resolve ``[variables]`` against the defaults; see the module docstring."""
    defaults = default_bounds(problem)
    names = names_of(problem)
    lo_list: list[float] = []
    hi_list: list[float] = []
    init: list[float] = []
    for name in names:
        base = split_parameter(name)[0]
        d_lo, d_hi = defaults[base]
        given = problem.variables.get(name)
        if given is None:
            a, b, x0 = d_lo, d_hi, None
        else:
            a, b, x0 = given
            a = d_lo if a is None else a
            b = d_hi if b is None else b
            if base == "phi" and given[0] is None and given[1] is None and x0 is not None:
                a = b = x0
        if a > b:
            raise ProblemError(
                problem.path,
                f"variables.{name}",
                f"bounds that leave room (the default is {d_lo:g} .. {d_hi:g} SI)",
                f"min {a:g} > max {b:g}",
            )
        lo_list.append(a)
        hi_list.append(b)
        init.append(np.nan if x0 is None else x0)
    lo, hi = np.array(lo_list), np.array(hi_list)
    scale = np.where((lo > 0) & (hi > 0), np.sqrt(np.abs(lo * hi)), np.maximum(np.abs(lo), np.abs(hi)))
    scale = np.where(scale > 0, scale, 1.0)
    return VariableSet(lo, hi, np.array(init, dtype=float), scale, names)
