"""Synthesis driver: multi-start, dense re-check with sample refinement, phase one.

``solve(problem)`` is what ``synth solve`` and the sweeps call.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.stats import qmc

from synth.evaluate import Check, evaluate, installed_length_for_stiffness, window_grid
from synth.model import lsm, torsion_bar
from synth.optimise.nlp import RELAXABLE, LSMProgram
from synth.optimise.solution import ConstraintReport, Solution
from synth.optimise.variables import NAMES, VariableSet
from synth.problem.types import Problem

_I = {name: i for i, name in enumerate(NAMES)}


# -- starting points -----------------------------------------------------------------------------
def repair(x: np.ndarray, problem: Problem, vs: VariableSet) -> np.ndarray:
    """Make a start consistent with the equalities: q_st from the rated force, d from the stress
    limit and L_tor from the rate (where free), l_st for the stiffness bound (where free)."""
    x = np.clip(np.array(x, float), vs.lower, vs.upper)
    req, env, bar = problem.requirements, problem.envelope, problem.torsion_bar
    free = vs.free
    T = x[_I["T_prime"]]
    if free[_I["q_st"]]:
        x[_I["q_st"]] = req.rated_force * env.reel_radius / T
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
        from synth.model.design import Design

        d = Design(**{n: float(x[_I[n]]) for n in NAMES}, n_springs=problem.springs.count, R=env.reel_radius)
        try:
            l_st = installed_length_for_stiffness(d, window_grid(problem, 21), req.min_stiffness)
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
        u = qmc.LatinHypercube(d=free.size, rng=np.random.default_rng(problem.solver.seed)).random(n - len(starts))
        for row in u:
            x = centre.copy()
            for j, i in enumerate(free):
                if lo[i] > 0 and hi[i] > 10 * lo[i]:
                    x[i] = math.exp(math.log(lo[i]) + row[j] * (math.log(hi[i]) - math.log(lo[i])))
                else:
                    x[i] = lo[i] + row[j] * (hi[i] - lo[i])
            starts.append(x)
    return [repair(x, problem, vs) for x in starts]


# -- reports --------------------------------------------------------------------------------
def constraint_reports(program: LSMProgram, raw: dict, problem: Problem) -> tuple:
    """Per-family report of the NLP rows at a solution (worst row, summed multipliers), SI."""
    g = program.row_values(raw, problem)
    lbg, ubg = program.row_bounds(problem)
    lam = raw["lam_g"][: len(program.rows)]
    fams: dict = {}
    for j, r in enumerate(program.rows):
        lo, hi = lbg[j] * r.scale, ubg[j] * r.scale
        val = g[j] * r.scale
        margin = min(val - lo if np.isfinite(lo) else math.inf, hi - val if np.isfinite(hi) else math.inf)
        if not (np.isfinite(lo) or np.isfinite(hi)) or "_slack" in r.family:
            continue  # the minimax / energy slack rows define the objective, not a requirement
        f = fams.setdefault(r.family, {"rows": [], "mult": 0.0, "scale": r.scale})
        f["rows"].append((margin, val, lo, hi, r.unit))
        f["mult"] += float(lam[j]) / r.scale
    out = []
    for name, f in fams.items():
        margin, val, lo, hi, unit = min(f["rows"], key=lambda t: t[0])
        scale = f["scale"]
        active = bool(abs(margin) <= 1e-5 * scale or abs(f["mult"]) * scale > 1e-6)
        out.append(ConstraintReport(name, float(val), float(lo) if np.isfinite(lo) else None,
                                    float(hi) if np.isfinite(hi) else None, float(margin), active,
                                    float(f["mult"]), unit))
    return tuple(out)


def dense_checks(problem: Problem, evaluation) -> list:
    """The evaluate checks plus the epsilon caps, all on the dense grid."""
    checks = list(evaluation.checks)
    obj, m = problem.objective, evaluation.metrics
    if obj.spring_energy_max is not None:
        checks.append(Check("spring_energy_cap", m["spring_energy_max"], obj.spring_energy_max, "J", "<="))
    if obj.force_error_max is not None:
        value = m["max_force_error"] if obj.force_error_measure == "max" else rms_force_error(evaluation)
        checks.append(Check("force_error_cap", value, obj.force_error_max, "N", "<="))
    return checks


def rms_force_error(evaluation) -> float:
    return float(np.sqrt(np.mean(evaluation.curve["force_error"] ** 2)))


def _new_samples(problem, evaluation, failed) -> tuple[list, list]:
    """Fractions of q_H (and of the window) where the failed dense checks are worst."""
    q_h, w = problem.requirements.stroke, problem.requirements.control_window
    q = evaluation.curve["q"]
    c = lsm.curves(evaluation.design, q)  # both spring halves, not only the weaker one
    qw = window_grid(problem, len(q))
    cw = lsm.curves(evaluation.design, qw)
    spring_max = np.maximum(c["spring_force_plus"], c["spring_force_minus"])
    spring_min = np.minimum(c["spring_force_plus"], c["spring_force_minus"])
    worst_stroke = {"spring_load_min": np.argmin(spring_min), "spring_load_max": np.argmax(spring_max),
                    "spring_compression": np.argmax(spring_max), "spring_energy_cap": np.argmax(c["spring_energy"]),
                    "max_force_error": np.argmax(np.abs(c["force_error"])),
                    "force_error_cap": np.argmax(np.abs(c["force_error"]))}
    worst_window = {"stability": np.argmin(cw["stiffness"]),
                    "max_force_error_window": np.argmax(np.abs(cw["force_error"]))}
    stroke = [abs(q[int(worst_stroke[chk.name])]) / q_h for chk in failed if chk.name in worst_stroke]
    window = [abs(qw[int(worst_window[chk.name])]) / w for chk in failed if chk.name in worst_window]
    return stroke, window


def _objective_si(problem, evaluation, raw) -> tuple[float, str]:
    obj = problem.objective
    if obj.minimise == "force_error":
        if obj.force_error_measure == "max":
            return evaluation.metrics["max_force_error"], "force_error_max"
        return rms_force_error(evaluation), "force_error_rms"
    if obj.minimise == "spring_energy":
        return evaluation.metrics["spring_energy_max"], "spring_energy"
    return raw["f"], "weighted"


# -- the driver -----------------------------------------------------------------------------
def solve(problem: Problem, program: LSMProgram | None = None, warm: dict | None = None) -> Solution:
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

    Returns
    -------
    Solution
        status "optimal", "infeasible" (with the conflicting requirements) or "failed".
    """
    t0 = time.perf_counter()
    program = program or LSMProgram(problem)
    vs = program.variables
    iterations = 0
    if warm is not None:
        results = [program.solve(None, problem, warm=warm)]
        starts = 1
    else:
        pts = start_points(problem, vs)
        starts = len(pts)
        results = [program.solve(x, problem) for x in pts]
    iterations += sum(r["iterations"] for r in results)
    ok = [r for r in results if r["success"]]
    if not ok:
        return _no_feasible_start(problem, program, results, starts, iterations, t0)
    best = min(ok, key=lambda r: r["f"])
    return _finish(problem, *_refine(problem, program, best, iterations), starts, len(ok), t0)


def _refine(problem, program, best, iterations):
    """Dense re-check; where a constraint fails between samples, add those angles and re-solve.

    Returns (program, best raw result, its dense evaluation, refinements, iterations)."""
    refinements = 0
    while True:
        ev = evaluate(problem, program.design(best["design_si"], problem), points=problem.solver.dense_points)
        failed = [c for c in dense_checks(problem, ev) if not c.ok]
        if not failed or refinements == problem.solver.max_refinements:
            return program, best, ev, refinements, iterations
        extra_s, extra_w = _new_samples(problem, ev, failed)
        refined = LSMProgram(problem, np.concatenate([program.stroke_fractions, extra_s]),
                             np.concatenate([program.window_fractions, extra_w]))
        new = refined.solve(best["design_si"], problem)
        iterations += new["iterations"]
        refinements += 1
        if not new["success"]:
            return program, best, ev, refinements, iterations
        program, best = refined, new


def _finish(problem, program, best, ev, refinements, iterations, starts, converged, t0) -> Solution:
    """The Solution of a converged raw result: optimal when every dense check holds."""
    checks = dense_checks(problem, ev)
    failed = [c for c in checks if not c.ok]
    objective, kind = _objective_si(problem, ev, best)
    message = "" if not failed else ("the dense re-check still finds violations after "
                                     f"{refinements} refinements: " + ", ".join(c.name for c in failed))
    return Solution("optimal" if not failed else "failed", ev, float(objective), kind, best["status"], iterations,
                    time.perf_counter() - t0, starts, converged, refinements,
                    constraint_reports(program, best, problem), tuple((c.name, c.ok, c.margin, c.unit) for c in checks),
                    (), message, internals={"raw": best, "program": program})


def _no_feasible_start(problem, program, results, starts, iterations, t0) -> Solution:
    """No start converged: phase one either finds a feasible point (then re-solve from it) or
    names the requirements that cannot be met together."""
    phase = LSMProgram(problem, program.stroke_fractions, program.window_fractions, elastic=True)
    pts = start_points(problem, program.variables)
    p1 = [phase.solve(x, problem) for x in pts[: max(1, min(3, len(pts)))]]
    iterations += sum(r["iterations"] for r in p1)
    good = [r for r in p1 if r["success"]] or p1
    best = min(good, key=lambda r: r["f"])
    slacks = best["x"][-len(phase.slack_families):] if phase.slack_families else np.zeros(0)
    row_scale = {r.family: r.scale for r in phase.rows}
    conflicts = sorted(({"name": f, "violation": float(s * row_scale[f]), "unit": next(
        r.unit for r in phase.rows if r.family == f)} for f, s in zip(phase.slack_families, slacks) if s > 1e-7),
        key=lambda c: -c["violation"] / max(row_scale[c["name"]], 1e-12))
    design = phase.design(best["design_si"], problem)
    if not conflicts and best["success"]:
        retry = program.solve(best["design_si"], problem)
        iterations += retry["iterations"]
        if retry["success"]:
            return _finish(problem, *_refine(problem, program, retry, iterations), starts, 1, t0)
    ev = evaluate(problem, design, points=problem.solver.dense_points)
    reports = constraint_reports(phase, best, problem)
    if conflicts:
        binding = [c.name for c in reports if c.active and c.name not in {x["name"] for x in conflicts}
                   and c.name in _REQUIREMENT_NAMES]
        names = ", ".join(f"{c['name']} by {_fmt(c)}" for c in conflicts)
        msg = f"infeasible: the requirements cannot be met together: {names}"
        if binding:
            msg += f" (while {', '.join(binding)} bind)"
        return Solution("infeasible", ev, float(best["f"]), "phase_one_violation", results[0]["status"], iterations,
                        time.perf_counter() - t0, starts, 0, 0, reports, (), tuple(conflicts), msg,
                        {"binding": binding})
    statuses = sorted({r["status"] for r in results})
    return Solution("failed", ev, float("nan"), "none", statuses[0], iterations, time.perf_counter() - t0, starts, 0,
                    0, reports, (), (), f"IPOPT failed from every start: {', '.join(statuses)}")


_REQUIREMENT_NAMES = set(RELAXABLE) | {"required_force", "torsion_bar_rate"}


def _fmt(conflict) -> str:
    from synth.report import fmt

    return fmt(conflict["violation"], conflict["unit"])
