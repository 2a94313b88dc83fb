"""One sweep point solved in a worker: the program of its structure (built once per worker and kept),
a warm re-solve from the neighbour, the dense re-check, a row of the table.

A :class:`Task` is what a worker receives; :func:`run_task` returns a plain dict (JSON-able), so
results travel between processes and into the journal unchanged. A point is solved warm from its
neighbour's primal-dual result when there is one; if that re-solve fails, or its dense re-check
still fails after refinement, the point is solved afresh like ``synth solve`` (multistart, or a
cold start from a given design). A cam problem's point is solved by the cam's program
(:mod:`synth.explore.cam`).
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

from synth.explore import cam as cam_sweep
from synth.explore.cells import anchor_of, finite_run, margins_and_run
from synth.explore.recheck import BUILT, _measures_function, recheck
from synth.model.design import DESIGN_VECTOR_FIELDS, GROUP_PARAMETERS, Design, SpringGroup
from synth.optimise.nlp import LSMProgram
from synth.optimise.solve import refine, repair, solve, start_points
from synth.optimise.variables import names_of, values_of_design, variable_set
from synth.problem.types import Problem
from synth.requirements import DEFAULT, Registry, _mapped_values

#: Columns of the design in the table, SI (all of :class:`synth.model.design.Design`; with spring groups the
#: flat spring fields are the first group's, as in the design's JSON).
DESIGN_COLUMNS = DESIGN_VECTOR_FIELDS
#: The columns of each spring group (suffixed ``_<g>``, g from 1) in a table of points of more than one group.
GROUP_COLUMNS = ("n_springs",) + GROUP_PARAMETERS


def design_columns(n_groups: int = 1) -> tuple:
    """The design's columns of a table whose points have up to ``n_groups`` spring groups: :data:`DESIGN_COLUMNS`,
    and with more than one group each group's :data:`GROUP_COLUMNS` (``n_springs_1, k_1, .. phi_1, n_springs_2,
    ..``; NaN for a group a point does not have)."""
    if n_groups <= 1:
        return DESIGN_COLUMNS
    return DESIGN_COLUMNS + tuple(f"{c}_{g}" for g in range(1, n_groups + 1) for c in GROUP_COLUMNS)


def design_cells(design: Design, n_groups: int | None = None) -> dict:
    """A numeric design's columns (:func:`design_columns` of ``n_groups``, default the design's groups): the flat
    fields, and each group's with more than one group (NaN for the groups beyond the design's)."""
    out = {name: float(getattr(design, name)) for name in DESIGN_COLUMNS}
    out["n_springs"] = _count(out["n_springs"])
    n = design.n_groups if n_groups is None else n_groups
    if n > 1:
        groups = design.groups
        for i in range(n):
            g = groups[i] if i < len(groups) else None
            out[f"n_springs_{i + 1}"] = _count(float(g.count)) if g is not None else math.nan
            for c in GROUP_PARAMETERS:
                out[f"{c}_{i + 1}"] = float(getattr(g, c)) if g is not None else math.nan
    return out


def _count(v: float):
    """A spring count as the table holds it: an int (NaN when not finite)."""
    return int(round(v)) if math.isfinite(v) else math.nan


def groups_of_row(row) -> int:
    """The spring groups of a table's row (the last group with a finite spring count; 1 without group columns)."""
    return 1 + finite_run(row, "n_springs_{}", 2)


def design_of_row(row, n_groups: int | None = None) -> Design:
    """The design of a table's row (a dict or a pandas row) of ``n_groups`` spring groups (default: the row's,
    :func:`groups_of_row`), SI."""
    n = groups_of_row(row) if n_groups is None else n_groups
    fields: dict[str, Any] = {name: float(row[name]) for name in DESIGN_COLUMNS}
    design = Design(**fields)
    if n > 1:
        design = design.with_groups(
            SpringGroup(float(row[f"n_springs_{g}"]), *(float(row[f"{c}_{g}"]) for c in GROUP_PARAMETERS))
            for g in range(1, n + 1)
        )
    return design


def start_of_row(row, problem: Problem) -> tuple | None:
    """The design of a row as a start of ``problem``'s NLP (SI, in the order of its variables,
    :func:`synth.optimise.variables.names_of`), or None when the row's spring layout is not the problem's (a start
    from a point of another layout is never used); a cam problem's by :func:`synth.explore.cam.start_of_row`."""
    if cam_sweep.is_cam(problem):
        return cam_sweep.start_of_row(row, problem)
    counts = tuple(problem.springs.group_counts)
    if groups_of_row(row) != len(counts):
        return None
    design = design_of_row(row, len(counts))
    if len(counts) > 1 and tuple(int(round(g.count)) for g in design.groups) != counts:
        return None
    return tuple(float(v) for v in values_of_design(names_of(problem), design))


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
    start : a design to start from (SI, in the order of the problem's NLP variables,
        :func:`synth.optimise.variables.names_of`) in place of the multistart, or None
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
    for n in set(dense_points):  # (points, spring groups), or points of one group
        n, groups = n if isinstance(n, tuple) else (n, 1)
        _measures_function(n, groups)
        for where in ("stroke", "window"):
            _mapped_values(registry, where, n)


def _lean(problem, program, raw):
    return recheck(problem, program.design(raw["design_si"], problem), program.registry)


def _warm_of(raw) -> dict:
    return {k: [float(v) for v in np.asarray(raw[k]).ravel()] for k in WARM_FIELDS}


def _row(problem, registry, status, design, metrics, checks, iterations, seconds, warm, refinements, ipopt) -> dict:
    row = {
        "status": status,
        "max_force_error": metrics["max_force_error"],
        "spring_energy_max": metrics["spring_energy_max"],
        **{name: float(metrics[name]) for name in BUILT},
    }
    row.update(design_cells(problem.fitted(design)))
    row.update(margins_and_run(registry, checks, iterations, seconds, warm, refinements, ipopt))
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
    if start is not None and np.size(start) != len(vs.names):
        start = None  # a design of another layout's variables: the multistart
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
    if cam_sweep.is_cam(task.problem):  # the cam's own program and requirements (synth.requirements.CAM)
        return cam_sweep.run_task(task)
    program = program_for(task.build, task.build_key, registry)
    if task.kind == "anchor":
        row, _ = solve_point(task.problem, program, None, None, registry)
        return anchor_of(task.id, row, [float(v) for v in values_of_design(names_of(task.problem), design_of_row(row))])
    row, warm = solve_point(task.problem, program, task.warm, task.start, registry)
    return {"id": task.id, "row": row, "warm": warm}
