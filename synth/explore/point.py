"""One sweep point solved in a worker: the program of its structure (built once per worker and kept),
a warm re-solve from the neighbour, the dense re-check, a row of the table.

A :class:`Task` is what a worker receives; :func:`run_task` returns a plain dict (JSON-able), so
results travel between processes and into the journal unchanged. A point is solved warm from its
neighbour's primal-dual result when there is one; if that re-solve fails, or its dense re-check
still fails after refinement, the point is solved afresh like ``synth solve`` (multistart, or a
cold start from a given design).
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from synth.explore.recheck import BUILT, _measures_function, recheck
from synth.model.design import DESIGN_VECTOR_FIELDS
from synth.optimise.nlp import LSMProgram
from synth.optimise.solve import refine, repair, solve, start_points
from synth.optimise.variables import NAMES, variable_set
from synth.problem.types import Problem
from synth.requirements import DEFAULT, Registry, _mapped_values

#: Columns of the design in the table, SI (all of :class:`synth.model.design.Design`).
DESIGN_COLUMNS = DESIGN_VECTOR_FIELDS
#: Programs a worker keeps (one per structure it has met).
KEEP = 16
#: The fields of a raw IPOPT result a warm start needs.
WARM_FIELDS = ("x", "lam_x", "lam_g", "design_si")

_PROGRAMS: OrderedDict = OrderedDict()
_LOCK = threading.Lock()


@dataclass(frozen=True)
class Task:
    """A unit of work.

    Attributes
    ----------
    id : the point's id in the sweep
    kind : ``"point"`` (a row of the table) or ``"anchor"`` (an end of a front: its design and
        objectives only)
    problem : the point's problem
    build : the problem its structure's program is built from (the same for every point of the
        structure, so every worker builds the same program)
    build_key : a hash of ``build`` (the worker's cache key)
    warm : the neighbour's raw result (``WARM_FIELDS``), or None
    start : a design to start from (SI, :data:`NAMES` order) in place of the multistart, or None
    """

    id: str
    kind: str
    problem: Problem
    build: Problem
    build_key: str
    warm: dict | None = None
    start: tuple | None = None


def program_for(build: Problem, key: str, registry: Registry) -> LSMProgram:
    """The program of a structure in this process: built (or loaded compiled) once, then kept."""
    k = (key, "default" if registry is DEFAULT else id(registry))
    program = _PROGRAMS.get(k)
    if program is None:
        program = LSMProgram(build, registry=registry)
        _PROGRAMS[k] = program
        while len(_PROGRAMS) > KEEP:
            _PROGRAMS.popitem(last=False)
    else:
        _PROGRAMS.move_to_end(k)
    return program


def preload(builds, registry: Registry, dense_points) -> None:
    """Load the programs of these (build problem, key) pairs and the dense re-check's compiled
    functions in this process: local workers forked from it then start with them."""

    for build, key in builds:
        program_for(build, key, registry)
    for n in set(dense_points):
        _measures_function(n)
        for where in ("stroke", "window"):
            _mapped_values(registry, where, n)


def _lean(problem, program, raw):
    return recheck(problem, program.design(raw["design_si"], problem), program.registry)


def _warm_of(raw) -> dict:
    return {k: [float(v) for v in np.asarray(raw[k]).ravel()] for k in WARM_FIELDS}


def _row(problem, registry, status, design, metrics, checks, iterations, seconds, warm, refinements, ipopt) -> dict:
    by_name = {c.name: c for c in checks}
    row = {
        "status": status,
        "max_force_error": metrics["max_force_error"],
        "spring_energy_max": metrics["spring_energy_max"],
        **{name: float(metrics[name]) for name in BUILT},
    }
    d = problem.fitted(design).to_dict()
    row.update({name: d[name] for name in DESIGN_COLUMNS})
    for r in registry:
        c = by_name.get(r.name)
        row[f"margin.{r.name}"] = float(c.margin) if c is not None and math.isfinite(c.margin) else math.nan
    row.update(
        {
            "iterations": int(iterations),
            "solve_time_s": float(seconds),
            "passed": all(c.passed for c in checks),
            "warm_started": bool(warm),
            "refinements": int(refinements),
            "ipopt_status": ipopt,
        }
    )
    return row


def fits(program: LSMProgram, warm: dict) -> bool:
    """A warm start of this program's sizes with finite values (a journalled one may be of another)."""
    s = program.solver
    sizes = {
        "x": s.size1_in("x0"),
        "lam_x": s.size1_in("lam_x0"),
        "lam_g": s.size1_in("lam_g0"),
        "design_si": program.n_design,
    }
    try:
        return all(np.size(warm[k]) == n and np.all(np.isfinite(np.asarray(warm[k], float))) for k, n in sizes.items())
    except (KeyError, TypeError, ValueError):
        return False


def _lean_solve(problem, program, warm=None, starts=None):
    """A warm re-solve, or the best of cold solves from ``starts``, then the dense re-check with
    refinement: (final program, raw result, Recheck, refinements, iterations), or None with the
    iterations spent when no solve converged or the re-check still fails (then :func:`solve` decides)."""
    if warm is not None:
        results = [program.solve(None, problem, warm={k: np.asarray(v, float) for k, v in warm.items()})]
    else:
        results = [program.solve(x, problem) for x in starts]
    iterations = sum(r["iterations"] for r in results)
    ok = [r for r in results if r["success"]]
    if not ok:
        return None, iterations
    best = min(ok, key=lambda r: r["f"])
    final, best, rc, refinements, more = refine(problem, program, best, _lean)
    if not rc.passed:
        return None, iterations + more
    return (final, best, rc, refinements), iterations + more


def solve_point(
    problem: Problem, program: LSMProgram, warm: dict | None = None, start=None, registry: Registry = DEFAULT
) -> tuple[dict, dict | None]:
    """Solve one point: (its row, the raw result its neighbour may warm-start from, or None).

    Warm from ``warm`` (a neighbour's raw result), else cold from ``start`` (a design), else from
    the multistart points of ``synth solve``; what does not converge to a point that passes the
    dense re-check is solved by :func:`synth.optimise.solve.solve` itself (phase one and all)."""

    t0 = time.perf_counter()
    vs = variable_set(problem)
    starts = None
    if warm is not None and not fits(program, warm):
        warm = None  # a journalled neighbour of another program's shape: solved cold
    if warm is None:
        starts = start_points(problem, vs) if start is None else [repair(np.asarray(start, float), problem, vs)]
    done, iterations = _lean_solve(problem, program, warm, starts)
    if done is not None:
        final, best, rc, refinements = done
        row = _row(
            problem,
            registry,
            "optimal",
            rc.design,
            rc.metrics,
            rc.checks,
            iterations,
            time.perf_counter() - t0,
            warm is not None,
            refinements,
            best["status"],
        )
        return row, (_warm_of(best) if final is program else None)
    starts = None if start is None else [np.asarray(start, float)]
    sol = solve(problem, program=program, registry=registry, starts=starts)
    m = sol.evaluation.metrics
    row = _row(
        problem,
        registry,
        sol.status,
        sol.design,
        m,
        sol.checks,
        iterations + sol.iterations,
        time.perf_counter() - t0,
        False,
        sol.refinements,
        sol.ipopt_status,
    )
    raw = sol.internals.get("raw")
    compatible = sol.status == "optimal" and sol.internals.get("program") is program and raw is not None
    return row, (_warm_of(raw) if compatible else None)


def run_task(task: Task, registry: Registry | None = None) -> dict:
    """Run a task in this process: ``{"id", "row", "warm"}`` of a point, ``{"id", "anchor"}`` of an anchor.

    Tasks of one process run one at a time (a Dask worker with several threads shares its programs,
    whose solvers are not for concurrent calls)."""
    with _LOCK:
        return _run_task(task, DEFAULT if registry is None else registry)


def _run_task(task: Task, registry: Registry) -> dict:
    program = program_for(task.build, task.build_key, registry)
    if task.kind == "anchor":
        row, _ = solve_point(task.problem, program, None, None, registry)
        return {
            "id": task.id,
            "anchor": {
                "status": row["status"],
                "max_force_error": row["max_force_error"],
                "spring_energy_max": row["spring_energy_max"],
                "max_force_error_built": row["max_force_error_built"],
                "design": [float(row[n]) for n in NAMES],
                "iterations": row["iterations"],
                "solve_time_s": row["solve_time_s"],
            },
        }
    row, warm = solve_point(task.problem, program, task.warm, task.start, registry)
    return {"id": task.id, "row": row, "warm": warm}
