"""The dense re-check of a sweep point: the registry's checks and both objectives, without the curves.

A sweep needs of each point what ``synth solve`` re-checks (every requirement of the registry on
the dense grids, :func:`synth.requirements.evaluate_checks`, on the same number of points,
:func:`synth.optimise.solve.dense_points`) and the two objectives of the front,
the largest |force error| and the largest spring energy over the dense stroke grid, with the built
unit's force error beside them (the hinge friction of ``[hinges]``: the largest |FE| + H over the
stroke and both directions of motion, and the largest hysteresis H): the objective measures of the
registry (:data:`synth.requirements.MEASURES`) mapped over the same grid that :func:`synth.evaluate`
uses, through one compiled function. The curves, figures and adjustment of a full evaluation are
left out (``synth.evaluate`` gives them for a point picked from the table).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.explore import cam as cam_sweep
from synth.jit import call_buffered, mapped
from synth.model.design import Design, design_from_vector, design_values, groups_of, vector_size
from synth.optimise.solve import dense_points
from synth.requirements import DEFAULT, MEASURES, Context, Registry, evaluate_checks, grid

#: The objectives of a sweep: column name -> (measure, absolute value).
OBJECTIVES = {"max_force_error": ("force_error", True), "spring_energy_max": ("spring_energy", False)}
#: The built unit's columns (N): the largest |FE| + H over the stroke and both directions of motion (the size
#: of the registry's measure ``force_error_built``, (FE + H, FE - H)), and the largest hysteresis H, half the
#: spread of its two sides. Without [hinges] (or with ideal ones) H = 0: they are ``max_force_error`` and 0.
BUILT = ("max_force_error_built", "hysteresis_max")
#: The measures of the one compiled function, in its output order (a measure with ``sides`` gives two rows).
MEASURED = ("force_error", "spring_energy", "force_error_built")


@dataclass(frozen=True)
class Recheck:
    """A design checked on the dense grids.

    Attributes
    ----------
    design : the design, SI
    checks : every requirement the problem asks for (:class:`synth.checks.Check`)
    metrics : ``max_force_error`` (N) and ``spring_energy_max`` (J) over the dense stroke grid, and the built
        unit's ``max_force_error_built`` and ``hysteresis_max`` (N, :data:`BUILT`)
    """

    design: Design
    checks: tuple
    metrics: dict

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


@functools.lru_cache(maxsize=8)
def _measures_function(n: int, n_groups: int = 1) -> ca.Function:
    """The measures over ``n`` angles of a design of ``n_groups`` spring groups (its design vector's size)."""
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", vector_size(n_groups))
    c = ca.SX.sym("c", len(Context.FIELDS))
    d, ctx = design_from_vector(p, n_groups), Context.symbolic(c)
    outs = []
    for name in MEASURED:
        value = MEASURES[name].value(d, q, ctx)
        outs += list(value) if MEASURES[name].sides else [value]

    return mapped(ca.Function("sweep_objectives", [q, p, c], [ca.vertcat(*outs)]), n)


def objectives(problem, design: Design, points: int) -> dict:
    """Both objectives of a design over ``points`` angles of the stroke, and the built unit's columns
    (:data:`BUILT`), SI."""

    q = grid(problem, "stroke", points)
    p = np.array(design_values(design), float)
    f = _measures_function(points, groups_of(design))
    out = call_buffered(f, [q.reshape(1, -1), p, Context.of(problem).vector()])[0]
    rows = dict(zip(MEASURED[:2], out[:2], strict=True))
    metrics = {
        name: float(np.max(np.abs(rows[measure]) if absolute else rows[measure]))
        for name, (measure, absolute) in OBJECTIVES.items()
    }
    plus, minus = out[2], out[3]  # FE + H and FE - H, N
    metrics["max_force_error_built"] = float(max(np.max(np.abs(plus)), np.max(np.abs(minus))))
    metrics["hysteresis_max"] = float(np.max(0.5 * (plus - minus)))
    return metrics


def recheck(problem, design: Design, registry: Registry = DEFAULT) -> Recheck:
    """The dense re-check of a design, on as many points as ``synth solve``'s
    (:func:`synth.optimise.solve.dense_points`: never the NLP's own samples)."""
    design = problem.fitted(design)
    points = dense_points(problem)
    return Recheck(design, evaluate_checks(problem, design, points, registry), objectives(problem, design, points))


def design_marks(problem, error: str) -> dict:
    """The problem's own design on a front figure, ``{label: (spring energy J, force error N)}`` (the force error of
    the table's error column ``error``); {} without a design. A cam problem's by :func:`synth.explore.cam.marks`."""
    if cam_sweep.is_cam(problem):
        return cam_sweep.marks(problem, error)
    if problem.design is None:
        return {}
    m = objectives(problem, problem.design, dense_points(problem))
    return {f"{problem.name} [design]": (m["spring_energy_max"], m[error])}
