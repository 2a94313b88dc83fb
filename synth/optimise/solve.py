"""Synthesis driver: multi-start, dense re-check with sample refinement, phase one.

``solve(problem)`` is what ``synth solve`` and the sweeps call.
"""

from __future__ import annotations

import math
import time

import numpy as np

from synth.evaluation import evaluate
from synth.model import lsm, torsion_bar
from synth.model.design import Design
from synth.optimise.nlp import LSMProgram
from synth.optimise.solution import Solution
from synth.optimise.variables import NAMES, VariableSet, variable_set
from synth.problem.types import Problem
from synth.report import fmt
from synth.requirements import DEFAULT, Registry, grid

_I = {name: i for i, name in enumerate(NAMES)}


# -- starting points -----------------------------------------------------------------------------
def latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points of a scrambled Latin hypercube in [0, 1)^d, the points of
    ``scipy.stats.qmc.LatinHypercube(d, rng=numpy.random.default_rng(seed)).random(n)`` (the
    engine draws from a child of the seed's generator: uniform offsets in the cells, then one
    permutation of the cells per dimension). Written out so that a solve does not import
    scipy.stats (about a second of start-up)."""
    parent = np.random.default_rng(seed)
    bits = parent.bit_generator
    rng = np.random.Generator(type(bits)(bits.seed_seq.spawn(1)[0]))
    offsets = rng.uniform(size=(n, d))
    cells = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(cells[i, :])
    return (cells.T - offsets) / n


def repair(x: np.ndarray, problem: Problem, vs: VariableSet) -> np.ndarray:
    """Make a start consistent with the equalities: q_st from the rated force, d from the stress
    limit and L_tor from the rate (where free), l_st for the stiffness bound (where free)."""
    x = np.clip(np.array(x, float), vs.lower, vs.upper)
    req, env, bar = problem.requirements, problem.envelope, problem.torsion_bar
    free = vs.free

    def design():
        return Design(**{n: float(x[_I[n]]) for n in NAMES}, n_springs=problem.springs.count, R=env.reel_radius)

    if free[_I["q_st"]]:
        x[_I["q_st"]] = lsm.pretwist_for_force(design(), req.rated_force)
    T = x[_I["T_prime"]]
    if free[_I["d"]]:
        x[_I["d"]] = torsion_bar.min_diameter(
            torsion_bar.peak_torque(req.design_force * env.reel_radius, T, req.stroke), bar.allowable_shear_stress)
    if free[_I["L_tor"]]:
        x[_I["L_tor"]] = torsion_bar.length_for_rate(bar.shear_modulus, x[_I["d"]], T)
    if free[_I["e"]] or free[_I["r"]]:
        gap = max(env.hinge_gap_min, 1e-3)
        if x[_I["e"]] - x[_I["r"]] < gap:
            x[_I["r"]] = max(vs.lower[_I["r"]], x[_I["e"]] - gap)
    if free[_I["l_st"]]:
        try:
            l_st = lsm.installed_length_for_stiffness(design(), grid(problem, "window", 21), req.min_stiffness)
            if math.isfinite(l_st):
                x[_I["l_st"]] = l_st
        except (ZeroDivisionError, FloatingPointError):
            pass
    return np.clip(x, vs.lower, vs.upper)


def start_points(problem: Problem, vs: VariableSet) -> list:
    """The multistart points (SI): the [design] (if any), the [variables] inits, then a seeded
    Latin hypercube within the bounds (log-uniform where a bound spans more than a decade)."""
    n = problem.solver.multistart
    lo, hi = vs.lower, vs.upper
    centre = np.where((lo > 0) & (hi > 10 * lo), np.sqrt(np.abs(lo * hi)), 0.5 * (lo + hi))
    starts = []
    if problem.design is not None:
        starts.append(np.array([getattr(problem.design, k) for k in NAMES], float))
    starts.append(np.where(np.isnan(vs.init), centre, vs.init))
    starts = starts[:n]
    free = np.flatnonzero(vs.free)
    if len(starts) < n and free.size:
        u = latin_hypercube(n - len(starts), free.size, problem.solver.seed)
        for row in u:
            x = centre.copy()
            for j, i in enumerate(free):
                if lo[i] > 0 and hi[i] > 10 * lo[i]:
                    x[i] = math.exp(math.log(lo[i]) + row[j] * (math.log(hi[i]) - math.log(lo[i])))
                else:
                    x[i] = lo[i] + row[j] * (hi[i] - lo[i])
            starts.append(x)
    return [repair(x, problem, vs) for x in starts]


# -- the driver -----------------------------------------------------------------------------
def solve(problem: Problem, program: LSMProgram | None = None, warm: dict | None = None,
          registry: Registry | None = None, progress=None, starts=None) -> Solution:
    """Synthesise the LSM of a problem.

    Parameters
    ----------
    problem : Problem
    program : LSMProgram, optional
        A program already built for this problem's structure (sweeps pass theirs; the problem's
        values are applied at call time).
    warm : dict, optional
        A raw result of an earlier solve of the same program: one warm-started solve replaces
        the multistart.
    registry : Registry, optional
        The requirements (default: the program's, else :data:`synth.requirements.DEFAULT`).
    progress : callable, optional
        Called with 1 after each start (a progress bar's ``update``).
    starts : list of arrays, optional
        Start points (SI, in :data:`NAMES` order) in place of the multistart's (a sweep continues
        from a neighbour's design).

    Returns
    -------
    Solution
        status "optimal", "infeasible" (with the conflicting requirements) or "failed".
    """
    t0 = time.perf_counter()
    if program is None or not program.fits(problem):
        program = LSMProgram(problem, registry=registry or (program.registry if program else DEFAULT))
    vs = variable_set(problem)  # the problem's own bounds (the program may have been built for another)
    if warm is not None:
        results = [program.solve(None, problem, warm=warm)]
        starts = 1
    else:
        pts = start_points(problem, vs) if starts is None else [repair(x, problem, vs) for x in starts]
        starts = len(pts)
        results = []
        for x in pts:
            results.append(program.solve(x, problem))
            if progress is not None:
                progress(1)
    iterations = sum(r["iterations"] for r in results)
    ok = [r for r in results if r["success"]]
    if not ok:
        return _no_feasible_start(problem, program, results, starts, iterations, t0)
    best = min(ok, key=lambda r: r["f"])
    return _finish(problem, *_refine(problem, program, best, iterations), starts, len(ok), t0)


def _evaluate(problem, program, raw):
    return evaluate(problem, program.design(raw["design_si"], problem), points=problem.solver.dense_points,
                    registry=program.registry)


def _refine(problem, program, best, iterations, evaluator=None):
    """Dense re-check; where a requirement fails between samples, add the worst angles and re-solve.

    ``evaluator(problem, program, raw)`` gives the dense re-check (anything with ``checks``; default:
    the full evaluation). Returns (program, best raw result, its dense re-check, refinements,
    iterations)."""
    evaluator = evaluator or _evaluate
    refinements = 0
    q_h, w = problem.requirements.stroke, problem.requirements.control_window
    while True:
        ev = evaluator(problem, program, best)
        failed = [c for c in ev.checks if not c.passed]
        if not failed or refinements == problem.solver.max_refinements:
            return program, best, ev, refinements, iterations
        extra_s = [abs(c.at) / q_h for c in failed if c.where == "stroke" and c.at is not None]
        extra_w = [abs(c.at) / w for c in failed if c.where == "window" and c.at is not None]
        if not extra_s and not extra_w:
            return program, best, ev, refinements, iterations
        refined = LSMProgram(problem, np.concatenate([program.stroke_fractions, extra_s]),
                             np.concatenate([program.window_fractions, extra_w]), registry=program.registry)
        new = refined.solve(best["design_si"], problem)
        iterations += new["iterations"]
        refinements += 1
        if not new["success"]:
            return program, best, ev, refinements, iterations
        program, best = refined, new


def refine(problem, program, raw, evaluator=None):
    """The dense re-check of a converged raw result with sample refinement (what :func:`solve` does
    after its multistart; sweeps call it after a warm re-solve). Returns (program, raw result, dense
    re-check, refinements, IPOPT iterations of the refinements)."""
    return _refine(problem, program, raw, 0, evaluator)


def _objective_si(problem, evaluation, raw) -> tuple[float, str]:
    obj, m = problem.objective, evaluation.metrics
    if obj.minimise == "force_error":
        if obj.force_error_measure == "max":
            return m["max_force_error"], "force_error_max"
        return m["rms_force_error"], "force_error_rms"
    if obj.minimise == "spring_energy":
        return m["spring_energy_max"], "spring_energy"
    return raw["f"], "weighted"


def _finish(problem, program, best, ev, refinements, iterations, starts, converged, t0) -> Solution:
    """The Solution of a converged raw result: optimal when every dense check holds."""
    mult = program.multipliers(best, problem)
    checks = tuple(c.replace(multiplier=mult.get(c.name)) for c in ev.checks)
    failed = [c for c in checks if not c.passed]
    objective, kind = _objective_si(problem, ev, best)
    message = "" if not failed else ("the dense re-check still finds violations after "
                                     f"{refinements} refinements: " + "; ".join(c.describe() for c in failed))
    return Solution("optimal" if not failed else "failed", ev, float(objective), kind, best["status"], iterations,
                    time.perf_counter() - t0, starts, converged, refinements, checks, (), message,
                    internals={"raw": best, "program": program})


def phase_one(problem: Problem, program: LSMProgram, only=None) -> tuple:
    """The least-violation point: every relaxable requirement (or those named in ``only``) gets a
    slack and their sum is minimised. Returns (raw result, {name: violation SI}, the phase-one program)."""
    phase = LSMProgram(problem, program.stroke_fractions, program.window_fractions,
                       elastic=tuple(only) if only else True, registry=program.registry)
    pts = start_points(problem, variable_set(problem))
    p1 = [phase.solve(x, problem) for x in pts[: max(1, min(3, len(pts)))]]
    good = [r for r in p1 if r["success"]] or p1
    best = min(good, key=lambda r: r["f"])
    best["iterations_all"] = sum(r["iterations"] for r in p1)
    return best, phase.slacks(best), phase


def _no_feasible_start(problem, program, results, starts, iterations, t0) -> Solution:
    """No start converged: phase one either finds a feasible point (then re-solve from it) or
    names the requirements that cannot be met together."""
    best, slacks, phase = phase_one(problem, program)
    iterations += best["iterations_all"]
    scales = {r.name: r.scale for r in phase.rows}
    registry = program.registry
    conflicts = sorted(({"name": n, "violation": v, "unit": registry[n].unit, "key": registry[n].key}
                        for n, v in slacks.items() if v > 1e-7 * scales[n]),
                       key=lambda c: -c["violation"] / scales[c["name"]])
    if not conflicts and best["success"]:
        retry = program.solve(best["design_si"], problem)
        iterations += retry["iterations"]
        if retry["success"]:
            return _finish(problem, *_refine(problem, program, retry, iterations), starts, 1, t0)
    ev = _evaluate(problem, phase, best)
    if conflicts:
        names = {c["name"] for c in conflicts}
        binding = [c.name for c in ev.checks if c.active and c.passed and c.name not in names
                   and c.sense != "=="]
        msg = "infeasible: the requirements cannot be met together: " + ", ".join(
            f"{c['name']} by {fmt(c['violation'], c['unit'])}" for c in conflicts)
        if binding:
            msg += f" (while {', '.join(binding)} {'bind' if len(binding) > 1 else 'binds'})"
        return Solution("infeasible", ev, float(best["f"]), "phase_one_violation", results[0]["status"], iterations,
                        time.perf_counter() - t0, starts, 0, 0, ev.checks, tuple(conflicts), msg,
                        {"binding": binding}, internals={"raw": best, "program": program})
    statuses = sorted({r["status"] for r in results})
    return Solution("failed", ev, float("nan"), "none", statuses[0], iterations, time.perf_counter() - t0, starts, 0,
                    0, ev.checks, (), f"IPOPT failed from every start: {', '.join(statuses)}",
                    internals={"program": program})
