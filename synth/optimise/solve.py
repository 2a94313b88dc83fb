"""Synthesis driver: multi-start, dense re-check with sample refinement, phase one.

``solve(problem)`` is what ``synth solve`` and the sweeps call. The dense re-check of both is
:func:`dense_points` angles (never the NLP's own samples) with a close look between them
(:func:`between_points`); :func:`estimate_seconds` and :func:`cost_note` say before a solve how
long it may take.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from synth import loop
from synth.evaluation import evaluate
from synth.model import lsm, torsion_bar
from synth.model.design import Design
from synth.optimise.nlp import LSMProgram
from synth.optimise.solution import Solution
from synth.optimise.variables import VariableSet, design_of_values, values_of_design, variable_set
from synth.problem.types import Problem
from synth.report import fmt
from synth.requirements import DEFAULT, Context, Registry, _dense_values, _label, counts_for, grid


# -- starting points -----------------------------------------------------------------------------
def latin_hypercube(n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points of a scrambled Latin hypercube in [0, 1)^d, the points of
    ``scipy.stats.qmc.LatinHypercube(d, rng=numpy.random.default_rng(seed)).random(n)`` (the
    engine draws from a child of the seed's generator: uniform offsets in the cells, then one
    permutation of the cells per dimension). Written out so that a solve does not import
    scipy.stats (about a second of start-up)."""
    parent = np.random.default_rng(seed)
    bits = parent.bit_generator
    seq = bits.seed_seq
    assert isinstance(seq, np.random.SeedSequence)  # default_rng(int) seeds from a SeedSequence
    rng = np.random.Generator(type(bits)(seq.spawn(1)[0]))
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
    at = {name: i for i, name in enumerate(vs.names)}

    def design():
        return design_of_values(vs.names, [float(v) for v in x], problem)

    if free[at["q_st"]]:
        x[at["q_st"]] = lsm.pretwist_for_force(design(), req.rated_force)
    T = x[at["T_prime"]]
    if free[at["d"]]:
        x[at["d"]] = torsion_bar.min_diameter(
            torsion_bar.peak_torque(lsm.design_torque(req.design_force, env.reel_radius), T, req.stroke),
            bar.allowable_shear_stress,
        )
    if free[at["L_tor"]]:
        x[at["L_tor"]] = torsion_bar.length_for_rate(bar.shear_modulus, x[at["d"]], T)
    es, rs = vs.indices("e"), vs.indices("r")
    for i_e, i_r in zip(es * len(rs) if len(es) == 1 else es, rs * len(es) if len(rs) == 1 else rs):
        if free[i_e] or free[i_r]:  # each group's hinges (a shared radius with every group's other one)
            gap = max(env.hinge_gap_min, 1e-3)
            if x[i_e] - x[i_r] < gap:
                x[i_r] = max(vs.lower[i_r], x[i_e] - gap)
    l_sts = [i for i in vs.indices("l_st") if free[i]]
    if l_sts and len(l_sts) == len(vs.indices("l_st")):
        try:
            shift = lsm.installed_shift_for_stiffness(design(), grid(problem, "window", 21), req.min_stiffness)
            if math.isfinite(shift):
                for i in l_sts:
                    x[i] += shift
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
        starts.append(values_of_design(vs.names, problem.design))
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
def solve(
    problem: Problem,
    program: LSMProgram | None = None,
    warm: dict | None = None,
    registry: Registry | None = None,
    progress=None,
    starts=None,
) -> Solution:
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
    refined = _refine_best(problem, program, ok, iterations)
    solution = _finish(problem, *refined, starts, len(ok), t0)
    if problem.objective.controller == "free" and solution.status == "optimal":
        solution = _with_codesigned_controller(problem, solution)
    return solution


#: Most converged starts a solve refines when the refinement of a better one leaves its optimum.
REFINE_CANDIDATES = 3
#: A refined re-solve whose objective is worse than its start's by more than this share left its optimum.
LEFT_OPTIMUM = 0.01


def _left(new: dict, start: dict) -> bool:
    """True when a refined re-solve ``new`` left the local optimum of ``start`` (:data:`LEFT_OPTIMUM`)."""
    return new["f"] > start["f"] + LEFT_OPTIMUM * abs(start["f"])


def _refine_best(problem, program, ok: list, iterations: int) -> tuple[LSMProgram, dict, Any, int, int]:
    """:func:`_refine` of the best converged start; where the refined optimum is more than 1 % worse than
    the start's (the re-solve of the refined program left for another local optimum), the next best starts
    too (at most :data:`REFINE_CANDIDATES`, those not within 0.1 % of a start refined already: distinct local
    optima), keeping the best that passes the dense re-check."""
    ranked = sorted(ok, key=lambda r: r["f"])
    tried: list = []
    for raw in ranked:
        if len(tried) == REFINE_CANDIDATES:
            break
        if any(np.allclose(raw["design_si"], t[0]["design_si"], rtol=1e-3, atol=0) for t in tried):
            continue  # a start that converged to an optimum refined already
        out = _refine(problem, program, raw, iterations)
        iterations = out[4]
        tried.append((raw, out[1], out))
        if not _left(out[1], raw):
            break
    passing = [t for t in tried if all(c.passed for c in t[2][2].checks)]
    program, raw, ev, refinements, _ = min(passing or tried, key=lambda t: t[1]["f"])[2]
    return program, raw, ev, refinements, iterations


def _with_codesigned_controller(problem: Problem, solution: Solution) -> Solution:
    """The co-designed controller ([objective] controller = "free", :mod:`synth.loop`) at the optimum's
    K_ACFS(0), and the dense re-check repeated with it as a fixed [controller]: the solution's problem then
    holds the controller the design was checked with (its solution.json passes verify's model loop)."""
    spec = problem.controller
    found = loop.controller_for(problem, float(lsm.stiffness(solution.design, 0.0)))  # N/rad
    if found is None:
        return dataclasses.replace(
            solution, status="failed", message="no controller meets the loop limits at the optimum's K(0)"
        )
    P, D, N, tz, tp = found
    K = float(lsm.stiffness(solution.design, 0.0))
    designed = dataclasses.replace(
        spec, P=P, D=D, N=N, correction_zero_time=tz, correction_pole_time=tp, designed_at_stiffness=K
    )
    fixed = problem.replace(
        controller=designed,
        objective=dataclasses.replace(problem.objective, controller="fixed"),
    )
    registry = solution.internals["program"].registry
    ev = evaluate(fixed, solution.design, points=dense_points(problem), registry=registry)
    multipliers = {c.name: c.multiplier for c in solution.checks}
    checks = tuple(c.replace(multiplier=multipliers.get(c.name)) for c in ev.checks)
    failed = [c for c in checks if not c.passed]
    file_c = (spec.P, spec.D, spec.N, spec.correction_zero_time, spec.correction_pole_time)
    names = ("P", "D", "N", "correction_zero_time", "correction_pole_time")
    return dataclasses.replace(
        solution,
        status="optimal" if not failed else "failed",
        evaluation=ev,
        checks=checks,
        message="" if not failed else "with the co-designed controller: " + "; ".join(c.describe() for c in failed),
        extra={
            **solution.extra,
            "controller": {
                "codesigned": True,
                "file": dict(zip(names, file_c)),
                "designed": dict(zip(names, found)),
            },
        },
    )


# -- the dense re-check ----------------------------------------------------------------------
#: Least points of the dense re-check, and its least number of points per NLP sample.
MIN_DENSE_POINTS = 2001
DENSE_PER_SAMPLE = 10


def dense_points(problem: Problem) -> int:
    """Points of the dense re-check of a solve or a sweep point (over the stroke, and as many over the
    control window): ``max(dense_points, 2001, 10 x samples)``, made odd so that q = 0 is one of them.

    The NLP constrains ``(samples + 1) // 2`` angles over 0..q_H and at most as many over the window,
    so this grid puts at least 9 points strictly between any two neighbouring samples (a requirement
    that dips between samples is seen, whatever ``[solver] dense_points`` says): a re-check on the
    sample angles themselves, which the NLP holds by construction, cannot pass a design."""
    s = problem.solver
    return max(s.dense_points, MIN_DENSE_POINTS, DENSE_PER_SAMPLE * s.samples) | 1


#: Angles of the close look between two dense points around a local worst value; most local worst
#: values looked at per requirement.
ZOOM_POINTS = 41
ZOOM_PEAKS = 8


def _excess(sense: str, values: np.ndarray, limit: float) -> np.ndarray:
    """How far values lie beyond their limit (positive: violated), for the worst-sample senses."""
    return {"<=": values - limit, ">=": limit - values, "|<=|": np.abs(values) - limit}[sense]


def _column(limit):
    """A limit against an (entries x points) array: one per entry as a column."""
    return limit.reshape(-1, 1) if isinstance(limit, np.ndarray) else limit


def _target(problem: Problem, requirement, limit) -> float:
    """What a refinement aims at: within the requirement's round-off of the limit itself (1 ppm of
    it), or its check's allowance when that is smaller (a check allows round-off of its scale, which
    for a small limit is far more than the limit's 1 ppm)."""
    tol = requirement.tolerance(problem, limit)
    size = float(np.min(np.abs(limit))) if isinstance(limit, np.ndarray) else abs(limit)
    return min(tol, requirement.rtol * size) if size else tol


def _peaks(excess: np.ndarray) -> list:
    """The dense points (row, index) around which a requirement may exceed its limit between the
    points: local maxima of the excess (row by row) that a parabola through the neighbours could lift
    above zero, twice over (a local maximum rises at most (2 b_j - b_j-1 - b_j+1) / 8 between its
    neighbours); the ends count with their one neighbour. At most :data:`ZOOM_PEAKS`, the highest."""
    out: list = []
    n = excess.shape[1]
    if n < 3:
        return out
    mid, left, right = excess[:, 1:-1], excess[:, :-2], excess[:, 2:]
    lift = np.maximum(2 * mid - left - right, 0.0) / 4
    peak = (mid >= left) & (mid >= right) & (mid + lift > 0)
    rows, cols = np.nonzero(peak)
    cand = [(float(mid[i, j] + lift[i, j]), int(i), int(j) + 1) for i, j in zip(rows, cols, strict=True)]
    for end, nxt, nxt2 in ((0, 1, 2), (n - 1, n - 2, n - 3)):
        e = excess[:, end]
        lift_end = np.maximum(2 * excess[:, nxt] - e - excess[:, nxt2], 0.0) / 4
        for i in np.flatnonzero((e >= excess[:, nxt]) & (e + lift_end > 0)):
            cand.append((float(e[i] + lift_end[i]), int(i), end))
    cand.sort(reverse=True)
    return [(i, j) for _, i, j in cand[:ZOOM_PEAKS]]


def between_points(problem: Problem, design: Design, checks, points: int, registry: Registry = DEFAULT) -> tuple:
    """The checks with each sampled requirement's worst value between the dense points, and the angles
    of every local violation found.

    A requirement the NLP holds at its samples, re-checked on ``points`` angles, can still dip
    between two of them (by up to its curvature times the spacing squared over 8, more than the
    1 ppm round-off once a refinement has put samples on the dense points themselves). Around every
    local worst value that could cross the limit between its neighbours (:func:`_peaks`) the
    requirement is evaluated on :data:`ZOOM_POINTS` angles from one neighbour to the other; where
    that finds a worse value than the dense grid, the check carries it and its angle. Worst-sample
    requirements over the stroke and the control window only; the other checks are returned as
    they are.

    Returns (checks, {"stroke": [...], "window": [...]}): for each local excess over the limit beyond
    what a refinement aims at (:func:`_target`), (the angle of its worst value (rad), the excess over
    that target), for a refinement to treat all at once (a failure triggers it; then the excesses
    within the check's round-off go too, so that the refined optimum holds its limits to 1 ppm)."""

    design = problem.fitted(design)
    ctx = Context.of(problem)
    by_name = {c.name: i for i, c in enumerate(checks)}
    out = list(checks)
    violations: dict[str, list] = {"stroke": [], "window": []}
    active = [
        (r, limit)
        for r, limit in registry.active(problem)
        if r.where in violations
        and r.sense != "=="
        and r.aggregate_for(problem) == "worst"
        and r.name in by_name
        and checks[by_name[r.name]].value is not None
    ]
    for where in violations:
        mine = [(r, limit) for r, limit in active if r.where == where]
        if not mine:
            continue
        q = grid(problem, where, points)
        counts = counts_for(problem, design, registry)
        values, slices = _dense_values(registry, where, design, ctx, q, counts)
        zooms = {}
        for r, limit in mine:
            a, b = slices[r.name]
            zooms[r.name] = [
                np.linspace(q[max(j - 1, 0)], q[min(j + 1, q.size - 1)], ZOOM_POINTS)
                for _, j in _peaks(_excess(r.sense, values[a:b], _column(limit)))
            ]
        angles = [z for name in zooms for z in zooms[name]]
        if not angles:
            continue
        qz = np.concatenate(angles)
        zv, _ = _dense_values(registry, where, design, ctx, qz, counts)
        k = 0
        for r, limit in mine:
            a, b = slices[r.name]
            target = _target(problem, r, limit)
            for _ in zooms[r.name]:
                ex = _excess(r.sense, zv[a:b, k : k + ZOOM_POINTS], _column(limit))
                i, j = np.unravel_index(int(np.argmax(ex)), ex.shape)
                c = out[by_name[r.name]]
                if ex[i, j] > target:
                    violations[where].append((float(qz[k + j]), float(ex[i, j] / target)))
                if ex[i, j] > _excess(r.sense, np.array([c.value]), c.limit)[0]:
                    entry = _label(r, design, int(i), b - a, isinstance(limit, np.ndarray))
                    out[by_name[r.name]] = r.check(
                        problem, float(zv[a + i, k + j]), at=float(qz[k + j]), entry=entry, index=int(i)
                    )
                k += ZOOM_POINTS
    return tuple(out), violations


#: Most sub-intervals a refinement splits one sample interval into.
MAX_SPLIT = 32


def _refined(fractions: np.ndarray, violations) -> np.ndarray:
    """The sample fractions with a refinement's: each violation's angle, and its sample interval
    split into m = 2 sqrt(excess / target) equal parts (2 to :data:`MAX_SPLIT`): a dip between
    samples shrinks with the square of their spacing, so the next solve holds the requirement over
    the whole interval (to a quarter of the target) instead of moving the dip next to the one new
    sample. ``violations``: (fraction of the half domain, excess / target)."""
    fr = np.unique(np.asarray(fractions, float))
    extra = []
    for f, ratio in violations:
        f = min(1.0, max(0.0, f))
        i = min(max(int(np.searchsorted(fr, f)) - 1, 0), fr.size - 2)
        m = int(min(MAX_SPLIT, max(2, math.ceil(2 * math.sqrt(ratio)))))
        extra.append(f)
        extra.extend(np.linspace(fr[i], fr[i + 1], m + 1)[1:-1])
    out = np.sort(np.concatenate([fr, extra]))
    return out[np.concatenate([[True], np.diff(out) > 1e-9])]


# -- the cost of a solve ------------------------------------------------------------------------
#: Seconds of the parts of a solve on the reference machine (2 cores, gcc -O0 libraries), fitted to
#: measurements at 31..501 samples: one IPOPT start at S samples, building a program of S samples in
#: CasADi's virtual machine (each refinement does), compiling one to C (once per structure; cached),
#: and the dense re-check per point.
START_S = (0.02, 1.1e-4)  # a + b S^1.5
BUILD_S = (0.1, 2.5e-5)  # a + b S^2
COMPILE_S = (3.0, 6e-3)  # a + b S^1.5
RECHECK_S_PER_POINT = 1.4e-5
#: Above this estimate, say how long a solve will take before starting it.
NOTE_SECONDS = 30.0


def estimate_seconds(problem: Problem, compile: bool = False) -> float:
    """An upper estimate of the wall time of :func:`solve` (the reference machine, an idle core): every
    start of the multistart, the dense re-check (:func:`dense_points`) once and after every
    refinement, and ``max_refinements`` refinements, each building a program with half as many samples
    again and re-solving; with ``compile``, compiling the program to C (a structure not yet in the
    cache). Phase one (no start converges) and the suggestions of ``synth solve`` come on top."""
    s = problem.solver
    n = s.samples
    start = START_S[0] + START_S[1] * n**1.5
    refined = 1.5 * n
    recheck = RECHECK_S_PER_POINT * dense_points(problem)
    seconds = s.multistart * start + (1 + s.max_refinements) * recheck
    seconds += s.max_refinements * (BUILD_S[0] + BUILD_S[1] * refined**2 + START_S[0] + START_S[1] * refined**1.5)
    if compile:
        seconds += COMPILE_S[0] + COMPILE_S[1] * n**1.5
    return float(seconds)


def cost_note(problem: Problem, compile: bool = False) -> str | None:
    """The line to show before a solve estimated above :data:`NOTE_SECONDS`, else None."""
    seconds = estimate_seconds(problem, compile)
    if seconds <= NOTE_SECONDS:
        return None
    s = problem.solver
    return (
        f"this solve will take up to about {max(1, round(seconds / 60))} min ({s.multistart} starts at "
        f"{s.samples} samples, {dense_points(problem)} dense points, up to {s.max_refinements} refinements); "
        "fewer [solver] samples, multistart or dense_points make it faster"
    )


def _evaluate(problem, program, raw):
    return evaluate(
        problem, program.design(raw["design_si"], problem), points=dense_points(problem), registry=program.registry
    )


def _refine(problem, program, best, iterations, evaluator=None) -> tuple[LSMProgram, dict, Any, int, int]:
    """Dense re-check (:func:`dense_points`, with the close look of :func:`between_points`); where a
    requirement fails between samples, add the worst angles (their sample intervals split) and
    re-solve, until no excess over the limits' 1 ppm is left (:func:`_target`) or ``max_refinements``
    rounds are done (a later round that fails gives back the last that passed).

    ``evaluator(problem, program, raw)`` gives the dense re-check (anything with ``checks``; default:
    the full evaluation). Returns (program, best raw result, its dense re-check, refinements,
    iterations)."""

    evaluator = evaluator or _evaluate
    refinements = 0
    q_h, w = problem.requirements.stroke, problem.requirements.control_window
    points = dense_points(problem)
    passing = None  # the last round that passed (a later one, aiming below round-off, may not)

    def done():
        kept = passing if failed and passing is not None else (program, best, ev)
        return (*kept, refinements, iterations)

    while True:
        ev = evaluator(problem, program, best)
        checks, between = between_points(problem, ev.design, ev.checks, points, program.registry)
        ev = dataclasses.replace(ev, checks=checks)
        failed = [c for c in ev.checks if not c.passed]
        if not failed:
            passing = program, best, ev
        # a failure starts the refinement; once started, it goes on while an excess within round-off is left
        if refinements == problem.solver.max_refinements or not (failed or (refinements and any(between.values()))):
            return done()
        for c in failed:  # the worst of each failure too (the close look keeps only the highest peaks)
            if c.where in between and c.at is not None:
                excess = _excess(c.sense, np.array([c.value]), c.limit)[0]
                target = _target(problem, program.registry[c.name], c.limit)
                between[c.where].append((c.at, excess / max(target, 1e-300)))
        if not between["stroke"] and not between["window"]:
            return done()
        refined = LSMProgram(
            problem,
            _refined(program.stroke_fractions, [(abs(a) / q_h, x) for a, x in between["stroke"]]),
            _refined(program.window_fractions, [(abs(a) / w, x) for a, x in between["window"]]),
            registry=program.registry,
        )
        new = refined.solve(None, problem, warm=carried_over(program, refined, best))
        iterations += new["iterations"]
        if not new["success"] or _left(new, best):
            # the warm start failed or left for another local optimum: cold from the design too, the better kept
            cold = refined.solve(best["design_si"], problem)
            iterations += cold["iterations"]
            if cold["success"] and (not new["success"] or cold["f"] < new["f"]):
                new = cold
        refinements += 1
        if not new["success"]:
            return done()
        program, best = refined, new


def carried_over(program, refined, raw) -> dict:
    """A raw result of ``program`` as a warm start of ``refined`` (the same variables, more sample rows):
    the primal point and the bound multipliers as they are, each row's multiplier carried to the row of
    the same requirement, sample and side (the new samples' rows start at 0). A refinement then stays at
    the optimum it refines instead of a cold start that may leave for another local optimum."""

    def keys(rows):
        seen: dict = {}
        out = []
        for row in rows:
            key = (row.name, None if row.q is None else round(row.q, 12), row.side)
            seen[key] = seen.get(key, 0) + 1
            out.append((*key, seen[key]))
        return out

    index = {key: i for i, key in enumerate(keys(program.rows))}
    lam = np.asarray(raw["lam_g"], float).ravel()
    lam_g = np.array([lam[index[key]] if key in index else 0.0 for key in keys(refined.rows)])
    return {**raw, "lam_g": lam_g}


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
        if obj.force_error_measure == "built":
            return m["max_force_error_built"], "force_error_built"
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
    message = (
        ""
        if not failed
        else (
            "the dense re-check still finds violations after "
            f"{refinements} refinements: " + "; ".join(c.describe() for c in failed)
        )
    )
    return Solution(
        "optimal" if not failed else "failed",
        ev,
        float(objective),
        kind,
        best["status"],
        iterations,
        time.perf_counter() - t0,
        starts,
        converged,
        refinements,
        checks,
        (),
        message,
        internals={"raw": best, "program": program},
    )


def phase_one(problem: Problem, program: LSMProgram, only=None) -> tuple:
    """The least-violation point: every relaxable requirement (or those named in ``only``) gets a
    slack and their sum is minimised. Returns (raw result, {name: violation SI}, the phase-one program)."""
    phase = LSMProgram(
        problem,
        program.stroke_fractions,
        program.window_fractions,
        elastic=tuple(only) if only else True,
        registry=program.registry,
    )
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
    conflicts = sorted(
        (
            {"name": n, "violation": v, "unit": registry[n].unit, "key": registry[n].key}
            for n, v in slacks.items()
            if v > 1e-7 * scales[n]
        ),
        key=lambda c: -c["violation"] / scales[c["name"]],
    )
    if not conflicts and best["success"]:
        retry = program.solve(best["design_si"], problem)
        iterations += retry["iterations"]
        if retry["success"]:
            return _finish(problem, *_refine(problem, program, retry, iterations), starts, 1, t0)
    ev = _evaluate(problem, phase, best)
    if conflicts:
        names = {c["name"] for c in conflicts}
        binding = [c.name for c in ev.checks if c.active and c.passed and c.name not in names and c.sense != "=="]
        msg = "infeasible: the requirements cannot be met together: " + ", ".join(
            f"{c['name']} by {fmt(c['violation'], c['unit'])}" for c in conflicts
        )
        if binding:
            msg += f" (while {', '.join(binding)} {'bind' if len(binding) > 1 else 'binds'})"
        return Solution(
            "infeasible",
            ev,
            float(best["f"]),
            "phase_one_violation",
            results[0]["status"],
            iterations,
            time.perf_counter() - t0,
            starts,
            0,
            0,
            ev.checks,
            tuple(conflicts),
            msg,
            {"binding": binding},
            internals={"raw": best, "program": program},
        )
    statuses = sorted({r["status"] for r in results})
    return Solution(
        "failed",
        ev,
        float("nan"),
        "none",
        statuses[0],
        iterations,
        time.perf_counter() - t0,
        starts,
        0,
        0,
        ev.checks,
        (),
        f"IPOPT failed from every start: {', '.join(statuses)}",
        internals={"program": program},
    )
