"""``tune(problem)``: the controller search of :mod:`synth.frequency.tune`, judged by ``synth verify``.

A tuned controller is an answer only when ``synth verify`` passes it: every requirement verify checks
(the loops that decide, settling, the steady state at the fixed end, peak q, the dynamic errors and the
limits of the scenarios). Simulating every scenario for every candidate would be slow, so:

1. the search screens candidates on the cheap frequency-domain requirements
   (:class:`synth.frequency.tune.Screen`) of the loops verify decides on, and the static error of the
   model loop at each fixed end (F_ref / (1 + L(0)) within steady_state_error_max and verify's force
   tolerance). The crossover search (:func:`synth.frequency.tune.search_crossover`) stops there; the
   grid search (``search_grid``) judges each candidate that passes the screen by
   :func:`synth.verification.verify` on the scenarios it moves (the excitation grid and the fixed ends)
   and ranks those that pass by their grid error;
2. the search's best (and, for the grid, the runners-up) are judged by the whole of
   :func:`synth.verification.verify` (the same function: nothing re-implemented), in order, until one
   passes. If none does, the answer backtracks along the line (in the log-parameters) toward the file's
   controller when that passes, bisecting for the passing point nearest the search's best; when the
   file's fails too, a Nelder-Mead search on verify's shortfall (the sum of each failed requirement's
   shortfall relative to its limit) looks for a controller that passes;
3. of the controllers the whole of verify judged, the best that passes is the answer (the largest
   crossover over the deciding loops, or the smallest grid error); when none passes within
   ``max_verifications`` judgements, :class:`synth.errors.InfeasibleError` (exit 3) names what the
   nearest fails.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.optimize import minimize

from synth.errors import InfeasibleError, ProblemError
from synth.frequency.tune import (
    FIELDS,
    OBJECTIVES,
    Tuning,
    check_grid_budget,
    log_params,
    polynomials,
    screen_for,
    search_bounds,
    search_crossover,
    search_grid,
    spec_at,
)
from synth.frequency.tune import check_arguments as check_search_arguments
from synth.model import mechanism
from synth.problem.cost import about, estimate_seconds
from synth.problem.schema import MAX_SIMULATION_SECONDS
from synth.problem.types import ControllerSpec, Problem
from synth.verification import FORCE_TOLERANCE, Verdict, verify

__all__ = ["OBJECTIVES", "Tuning", "check_arguments", "tune"]

#: Bisection steps toward the file's controller when the search's best fails verify (1/64 of the line).
BACKTRACK_STEPS = 6
#: A failed requirement's shortfall counts at most this much (relative to its limit) in the repair search.
MAX_SHORTFALL = 100.0


def shortfall(verdict: Verdict) -> float:
    """How far a verdict is from passing: the sum over the failed requirements of each one's shortfall
    relative to its limit (0 when it passes; a limit of 0 counts in its unit)."""
    total = 0.0
    for c in verdict.failures:
        short = -c.margin
        scale = abs(c.limit) if c.limit else 1.0
        total += min(MAX_SHORTFALL, short / scale if math.isfinite(short) else MAX_SHORTFALL)
    return total


def _deciding(verdict: Verdict) -> tuple:
    """The loops that decide the verdict (every loop of a verdict that does not say)."""
    names = tuple(getattr(verdict, "deciding", ()) or ())
    return names or tuple(verdict.loops)


def crossover_of(verdict: Verdict) -> float:
    """The smallest crossover over the deciding loops, Hz (0 without one)."""
    return min((verdict.loops[n].bandwidth.crossover_hz or 0.0) for n in _deciding(verdict))


def grid_error_of(verdict: Verdict) -> float | None:
    """The worst force error of the (first) excitation grid simulated, N (None without one)."""
    sim = verdict.simulation
    if sim is None:
        return None
    return next(
        (float(r.metrics["max_force_error"]) for r in sim.results if r.scenario.kind == "excitation_grid"), None
    )


class _Judge:
    """``synth verify``'s verdict of each controller judged (remembered), counted against a budget."""

    def __init__(self, problem: Problem, design, simulate: bool, budget: int, progress=None):
        self.problem, self.design, self.simulate = problem, design, simulate
        self.budget, self.progress = budget, progress
        self.verdicts: dict = {}  # controller parameters -> (controller, verdict), in the order judged

    @staticmethod
    def key(c: ControllerSpec) -> tuple:
        return tuple(float(getattr(c, k)) for k in FIELDS)

    @property
    def count(self) -> int:
        return len(self.verdicts)

    @property
    def exhausted(self) -> bool:
        return self.count >= self.budget

    def __call__(self, c: ControllerSpec) -> Verdict:
        key = self.key(c)
        if key not in self.verdicts:
            candidate = self.problem.replace(controller=c)
            self.verdicts[key] = (c, verify(candidate, self.design, skip_simulation=not self.simulate))
            if self.progress is not None:
                self.progress(1)
        return self.verdicts[key][1]

    def passing(self) -> list:
        return [(c, v) for c, v in self.verdicts.values() if v.passed]

    def nearest(self) -> tuple:
        """The judged controller closest to passing (the least :func:`shortfall`)."""
        return min(self.verdicts.values(), key=lambda cv: shortfall(cv[1]))


class _Stop(Exception):
    """A repair search found a controller that passes, or spent its budget."""


def _backtrack(judge: _Judge, base: ControllerSpec, tuned: ControllerSpec, steps: int) -> str:
    """Bisect the line from the file's controller (passes) to the search's best (fails) in the
    log-parameters for the passing point nearest the best; returns how far it got, in words."""
    x0, x1 = np.array(log_params(base)), np.array(log_params(tuned))
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        if judge.exhausted:
            break
        mid = 0.5 * (lo + hi)
        if judge(spec_at(base, x0 + mid * (x1 - x0))).passed:
            lo = mid
        else:
            hi = mid
    return f"backtracked to {lo:.3g} of the way from the file's controller toward it (log-parameters)"


def _repair(judge: _Judge, problem: Problem, start: ControllerSpec, seed: int) -> None:
    """Nelder-Mead on verify's shortfall from ``start`` until a controller passes or the budget is spent."""
    base = problem.controller
    bounds = search_bounds(problem)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])

    def cost(x):
        if judge.exhausted:
            raise _Stop
        verdict = judge(spec_at(base, np.clip(x, lo, hi)))
        if verdict.passed:
            raise _Stop
        return shortfall(verdict)

    x0 = np.clip(log_params(start), lo, hi)
    rng = np.random.default_rng(seed)
    simplex = np.vstack([x0] + [x0 + 0.2 * rng.choice((-1, 1)) * np.eye(len(x0))[i] for i in range(len(x0))])
    try:
        minimize(cost, x0, method="Nelder-Mead", options={"initial_simplex": simplex, "maxfev": judge.budget})
    except _Stop:
        pass


def _names(verdict: Verdict) -> str:
    return ", ".join(f"{c.where}: {c.name}" for c in verdict.failures)


def _verify_seconds(problem: Problem, simulate: bool) -> float:
    """Estimated seconds of one ``synth verify`` of the problem (its scenarios; the loops are cheap)."""
    dyn = problem.dynamics
    if not simulate or dyn is None:
        return 0.05
    return 0.05 + estimate_seconds(problem.scenarios, dyn.servo_period, dyn.substeps, vm=not dyn.jit)


def _settle(judge: _Judge, problem: Problem, shortlist: list, seed: int, notes: list, baseline: Verdict) -> None:
    """Judge the search's short list (best first) by verify until one passes; when none does, backtrack from
    the first toward the file's controller (when that passes) or search on verify's shortfall."""
    for c in shortlist:
        if judge.exhausted:
            break
        verdict = judge(c)
        if verdict.passed:
            notes.insert(0, "the search's best passes verify" if c is shortlist[0] else "a runner-up passes verify")
            return
    best = shortlist[0]
    if judge.key(best) not in judge.verdicts:  # the budget was spent before it: no more judgements
        notes.insert(0, f"verify's budget ({judge.budget}) was spent before the search's best was judged")
        return
    notes.insert(0, f"the search's best fails verify ({_names(judge(best))})")
    if baseline.passed:
        notes.insert(1, _backtrack(judge, problem.controller, best, BACKTRACK_STEPS))
    else:
        _repair(judge, problem, best, seed)
        notes.insert(1, f"so does the file's ({_names(baseline)}): searched on verify's shortfall")


def check_arguments(
    problem: Problem,
    seed: int = 0,
    objective: str = "crossover",
    max_simulations: int = 100,
    max_verifications: int = 12,
    maxiter: int = 30,
) -> None:
    """What :func:`tune` needs, checked before any work (the search's
    :func:`synth.frequency.tune.check_arguments`, and each budget a whole number from 1 to 10000): a
    one-line ProblemError naming the argument or the file's section."""
    check_search_arguments(problem, seed, objective)
    budgets = (("max_simulations", max_simulations), ("max_verifications", max_verifications), ("maxiter", maxiter))
    for name, value in budgets:
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 10_000:
            raise ProblemError("<python>", name, "a whole number from 1 to 10000", repr(value)[:40])


def tune(
    problem: Problem,
    design=None,
    seed: int = 0,
    maxiter: int = 30,
    objective: str = "crossover",
    max_simulations: int = 100,
    max_verifications: int = 12,
    progress=None,
) -> Tuning:
    """The controller of a problem tuned at the requirements of ``[verification]``, and passed by
    ``synth verify`` (see the module's description); a Tuning whose ``verdict`` is verify's.

    Parameters
    ----------
    design : the design of the model loop and the scenarios (default: the problem's); without [dynamics]
        or a design only the loops are verified (verify's ``skip_simulation``)
    objective : "crossover" (the largest crossover, the default) or "grid" (the smallest worst
        simulated force error over the excitation_grid scenario; needs [dynamics] and a design)
    maxiter : generations of the crossover search's differential evolution
    max_simulations : grid objective: the search's budget of evaluations (each candidate that passes the
        screen is judged by verify on the grid and the fixed-end scenarios)
    max_verifications : how many controllers the whole of verify may judge (the file's, the search's best
        and runners-up, the backtracking or the repair search); fewer when that many verifications would
        take more than MAX_SIMULATION_SECONDS
    progress : called with 1 after each generation (crossover), and each controller verify judges

    Raises
    ------
    InfeasibleError : no controller judged passes verify; the message names what the nearest fails
    """
    started = time.perf_counter()
    check_arguments(problem, seed, objective, max_simulations, max_verifications, maxiter)
    design = design if design is not None else problem.design
    if objective == "grid" and (problem.dynamics is None or design is None):
        raise ProblemError(problem.path, "[dynamics]", "[dynamics] and a design to simulate the grid", "not both")
    if objective == "grid":
        check_grid_budget(problem, max_simulations)
    simulate = problem.dynamics is not None and design is not None
    each = _verify_seconds(problem, simulate)
    notes = []
    budget = max_verifications
    if budget * each > MAX_SIMULATION_SECONDS:
        budget = max(2, int(MAX_SIMULATION_SECONDS // each))
        notes.append(f"verify's budget cut to {budget} ({about(each)} per verification)")
    judge = _Judge(problem, design, simulate, budget, progress)
    base = problem.controller
    baseline_verdict = judge(base)
    plants = {n: polynomials(baseline_verdict.loops[n].bandwidth.plant_tf) for n in _deciding(baseline_verdict)}
    screen = screen_for(problem, plants, static_tolerance=FORCE_TOLERANCE)

    if objective == "crossover":
        found = search_crossover(problem, screen, seed, maxiter, progress)
        evaluations, simulations = found.evaluations, 0
        shortlist = [found.controller]

        def score(v):
            return -crossover_of(v)
    else:
        start = search_crossover(problem, screen, seed, min(maxiter, 20))
        # the search judges by verify on the scenarios it moves: the grid and the fixed ends (the static error)
        moved = tuple(s for s in problem.scenarios if s.kind in ("excitation_grid", "fixed_end"))
        searched = _Judge(problem.replace(scenarios=moved), design, True, max_simulations + 3)

        def grid_judge(c):
            v = searched(c)
            error = grid_error_of(v)
            return (math.inf if error is None else error), (0.0 if v.passed else max(shortfall(v), 1e-9))

        found = search_grid(problem, screen, grid_judge, start.controller, seed, max_simulations, progress)
        evaluations, simulations = found.evaluations + start.evaluations, found.simulations
        ranked = sorted(searched.passing(), key=lambda cv: grid_error_of(cv[1]) or math.inf)
        shortlist = [c for c, _ in ranked[: max(1, budget // 2)]] or [found.controller]
        notes.append(
            f"{len(ranked)} of the {searched.count} candidates the search simulated pass verify on "
            f"{', '.join(s.name for s in moved)}"
        )

        def score(v):
            error = grid_error_of(v)
            return math.inf if error is None else error

    _settle(judge, problem, shortlist, seed, notes, baseline_verdict)
    passing = judge.passing()
    if not passing:
        c, v = judge.nearest()
        raise InfeasibleError(
            f"{problem.path}: no controller found passes synth verify ({judge.count} judged, budget {budget}): "
            f"the nearest (P = {c.P:.4g}, D = {c.D:.4g}, N = {c.N:.4g} rad/s, tau_z = "
            f"{c.correction_zero_time:.4g} s, tau_p = {c.correction_pole_time:.4g} s) fails "
            + "; ".join(f"{r.where}: {r.describe()}" for r in v.failures)
            + ("" if v is baseline_verdict else f"; the file's controller fails {_names(baseline_verdict)}")
        )
    best, verdict = min(passing, key=lambda cv: score(cv[1]))
    if best is base and found.controller is not base:
        notes.append("the file's controller is the best that passes")
    if design is not None:  # where it was judged: the model loop's window holds that stiffness (synth.loop)
        best = dataclasses.replace(best, designed_at_stiffness=mechanism.stiffness_at_zero(design))
    return Tuning(
        best,
        verdict.bandwidth,
        baseline_verdict.bandwidth,
        screen.gain_margin_min_db,
        screen.phase_margin_min_deg,
        screen.hf_gain_max,
        evaluations,
        objective,
        screen.settling_time_max,
        grid_error_of(verdict) if objective == "grid" else None,
        grid_error_of(baseline_verdict) if objective == "grid" else None,
        simulations,
        verdict,
        baseline_verdict,
        judge.count,
        budget,
        time.perf_counter() - started,
        "; ".join(
            [n for n in notes if n] + ([] if simulate else ["the loops only (no [dynamics] and design to simulate)"])
        ),
    )
