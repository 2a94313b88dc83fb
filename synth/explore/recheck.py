"""The dense re-check of a sweep point: the registry's checks and both objectives, without the curves.

A sweep needs of each point what ``synth solve`` re-checks (every requirement of the registry on
the dense grids, :func:`synth.requirements.evaluate_checks`, on the same number of points,
:func:`synth.optimise.solve.dense_points`) and the two objectives of the front,
the largest |force error| and the largest spring energy over the dense stroke grid: the objective
measures of the registry (:data:`synth.requirements.MEASURES`) mapped over the same grid that
:func:`synth.evaluate` uses, through one compiled function. The curves, figures and adjustment of
a full evaluation are left out (``synth.evaluate`` gives them for a point picked from the table).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.jit import call_buffered, mapped
from synth.model.design import DESIGN_VECTOR_FIELDS, Design, design_from_vector
from synth.optimise.solve import dense_points
from synth.requirements import DEFAULT, MEASURES, Context, Registry, evaluate_checks, grid

#: The objectives of a sweep: column name -> (measure, absolute value).
OBJECTIVES = {"max_force_error": ("force_error", True), "spring_energy_max": ("spring_energy", False)}


@dataclass(frozen=True)
class Recheck:
    """A design checked on the dense grids.

    Attributes
    ----------
    design : the design, SI
    checks : every requirement the problem asks for (:class:`synth.checks.Check`)
    metrics : ``max_force_error`` (N) and ``spring_energy_max`` (J) over the dense stroke grid
    """

    design: Design
    checks: tuple
    metrics: dict

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


@functools.lru_cache(maxsize=8)
def _measures_function(n: int) -> ca.Function:
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", len(DESIGN_VECTOR_FIELDS))
    c = ca.SX.sym("c", len(Context.FIELDS))
    d, ctx = design_from_vector(p), Context.symbolic(c)
    outs = [MEASURES[m].value(d, q, ctx) for m, _ in OBJECTIVES.values()]

    return mapped(ca.Function("sweep_objectives", [q, p, c], [ca.vertcat(*outs)]), n)


def objectives(problem, design: Design, points: int) -> dict:
    """Both objectives of a design over ``points`` angles of the stroke, SI."""

    q = grid(problem, "stroke", points)
    p = np.array([getattr(design, name) for name in DESIGN_VECTOR_FIELDS], float)
    out = call_buffered(_measures_function(points), [q.reshape(1, -1), p, Context.of(problem).vector()])[0]
    return {
        name: float(np.max(np.abs(out[i]) if absolute else out[i]))
        for i, (name, (_, absolute)) in enumerate(OBJECTIVES.items())
    }


def recheck(problem, design: Design, registry: Registry = DEFAULT) -> Recheck:
    """The dense re-check of a design, on as many points as ``synth solve``'s
    (:func:`synth.optimise.solve.dense_points`: never the NLP's own samples)."""
    design = design.replace(n_springs=problem.springs.count, R=problem.envelope.reel_radius)
    points = dense_points(problem)
    return Recheck(design, evaluate_checks(problem, design, points, registry), objectives(problem, design, points))
