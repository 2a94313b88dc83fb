"""Controller tuning beyond the paper, over P, D, N, tau_z, tau_p (log-scaled).

Two objectives, each subject to the gain and phase margins and the settling time of
``[verification]``, closed-loop stability and a bound on the controller's high-frequency gain
(P + D N) tau_z / tau_p, which sets how much sensor noise reaches the speed command (default: that
of the file's controller). N stays below a quarter of the servo's Nyquist frequency.

- ``"crossover"`` (the default): the largest gain-crossover frequency of L = C Gc G on the file's
  plant (the identified [plant], else the model's G1); seeded differential evolution started from
  the file's controller.
- ``"grid"``: the smallest worst simulated force error over the ``excitation_grid`` scenario (the
  paper's Fig. 27 test: what the rig is judged by) on the model, with the constraints on every loop
  verify checks (identified and model), bandwidth_min included, and the scenario requirements the
  tuning can move: peak_q_max over the grid and steady_state_error_max at the fixed end. Each candidate that meets the
  constraints is simulated (the controller is a parameter of the compiled step: nothing is
  recompiled); a seeded Nelder-Mead search in the log-parameters from the better of the file's
  controller and the crossover-tuned one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control as ct
import numpy as np
import tomli_w
from scipy.optimize import differential_evolution, minimize

from synth.dynamics.controller import controller_polynomials, controller_tf
from synth.dynamics.simulate import Simulator
from synth.errors import InfeasibleError, ProblemError
from synth.frequency.margins import BandwidthResult, analyse, controller_hf_gain, plant_tf
from synth.frequency.transfer import g1
from synth.problem.cost import about, scenario_cost
from synth.problem.schema import MAX_SIMULATION_SECONDS
from synth.problem.types import ControllerSpec, Problem

_FIELDS = ("P", "D", "N", "correction_zero_time", "correction_pole_time")


def _log_params(c: ControllerSpec) -> list:
    """The search coordinates of a controller: log of each parameter (a zero gain, e.g. D = 0 for a plain
    P controller, sits at the bottom of its range)."""
    return [math.log(max(getattr(c, k), 1e-300)) for k in _FIELDS]


def _g(x, unit: str) -> str:
    """A loop figure for reports: 'none' where it does not exist (no crossover, infinite margin)."""
    return "none" if x is None else f"{x:.4g} {unit}"


OBJECTIVES = ("crossover", "grid")


@dataclass(frozen=True, repr=False)
class Tuning:
    """The tuned controller and its loop, beside the file's.

    ``grid_error`` / ``baseline_grid_error``: the worst simulated grid force error (N) of the tuned and
    the file's controller (objective "grid" only).
    """

    controller: ControllerSpec
    result: BandwidthResult
    baseline: BandwidthResult
    gain_margin_min_db: float
    phase_margin_min_deg: float
    hf_gain_max: float
    evaluations: int
    objective: str = "crossover"
    settling_time_max: float | None = None
    grid_error: float | None = None
    baseline_grid_error: float | None = None
    simulations: int = 0

    def __repr__(self) -> str:
        b, b0 = self.result, self.baseline
        grid = f", worst grid error {self.grid_error:.4g} N" if self.grid_error is not None else ""
        return (
            f"<Tuning ({self.objective}): crossover {_g(b.crossover_hz, 'Hz')} "
            f"(file's {_g(b0.crossover_hz, 'Hz')}), GM {_g(b.gain_margin_db, 'dB')}, "
            f"PM {_g(b.phase_margin_deg, 'deg')}{grid}; P {self.controller.P:.4g}>"
        )

    def to_pandas(self):
        """The tuned controller beside the file's, one row per parameter (SI)."""
        import pandas as pd  # lazy: pandas (start-up time)

        return pd.DataFrame({"tuned": {k: getattr(self.controller, k) for k in _FIELDS}})

    def plot(self):
        """The Bode plot of the tuned open loop."""
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        return bode_loop(self.result, "tuned open loop")

    def controller_section(self) -> dict:
        """The tuned controller as problem-file tables: ``{"controller": {...}}`` (written with tomli-w)."""
        c = self.controller
        table = {
            "P": c.P,
            "D": c.D,
            "N": f"{c.N!r} rad/s",
            "correction_zero_time": f"{c.correction_zero_time!r} s",
            "correction_pole_time": f"{c.correction_pole_time!r} s",
        }
        return {"controller": table}

    def toml(self) -> str:
        """The [controller] section as TOML text, behind a comment with the loop's figures."""
        head = (
            f"# synth tune ({self.objective}): crossover {_g(self.result.crossover_hz, 'Hz')}, GM "
            f"{_g(self.result.gain_margin_db, 'dB')}, PM {_g(self.result.phase_margin_deg, 'deg')}"
        )
        if self.grid_error is not None:
            head += f", worst grid force error {self.grid_error:.3g} N"
        return head + "\n" + tomli_w.dumps(self.controller_section())

    def report(self) -> str:
        """The tuned loop beside the file's own controller and the requirements."""
        b, b0 = self.result, self.baseline
        c = self.controller

        def loop(x):
            return (
                f"crossover {_g(x.crossover_hz, 'Hz')}, GM {_g(x.gain_margin_db, 'dB')}, "
                f"PM {_g(x.phase_margin_deg, 'deg')}"
            )

        lines = [
            f"synth tune ({b.plant} plant, objective {self.objective})",
            f"tuned:             {loop(b)}",
            f"file's controller: {loop(b0)}",
        ]
        if self.grid_error is not None:
            lines.append(
                f"worst simulated grid force error: tuned {self.grid_error:.4g} N, file's controller "
                f"{self.baseline_grid_error:.4g} N ({self.simulations} simulations)"
            )
        lines += [
            f"required: GM >= {self.gain_margin_min_db:.4g} dB, PM >= {self.phase_margin_min_deg:.4g} deg, "
            f"controller HF gain <= {self.hf_gain_max:.4g} (rad/s)/N"
            + (f", settling <= {self.settling_time_max:.4g} s" if self.settling_time_max else ""),
            f"tuned controller: P = {c.P:.6g}, D = {c.D:.6g}, N = {c.N:.6g} rad/s, tau_z = "
            f"{c.correction_zero_time:.6g} s, tau_p = {c.correction_pole_time:.6g} s",
        ]
        return "\n".join(lines)

    def to_json(self) -> dict:
        c = self.controller
        return {
            "controller": {k: getattr(c, k) for k in _FIELDS},
            "bandwidth": self.result.to_json(),
            "baseline": self.baseline.to_json(),
            "gain_margin_min_db": self.gain_margin_min_db,
            "phase_margin_min_deg": self.phase_margin_min_deg,
            "hf_gain_max": self.hf_gain_max,
            "hf_gain": controller_hf_gain(c),
            "evaluations": self.evaluations,
            "objective": self.objective,
            "settling_time_max": self.settling_time_max,
            "grid_error": self.grid_error,
            "baseline_grid_error": self.baseline_grid_error,
            "simulations": self.simulations,
        }


def _limits(problem: Problem):
    ver = problem.verification
    gm_min = ver.gain_margin_min if ver and ver.gain_margin_min is not None else 6.0
    pm_min = math.degrees(ver.phase_margin_min) if ver and ver.phase_margin_min is not None else 30.0
    hf_max = (
        ver.controller_hf_gain_max
        if ver and ver.controller_hf_gain_max is not None
        else controller_hf_gain(problem.controller)
    )
    settle = ver.settling_time_max if ver else None
    bw_min = ver.bandwidth_min if ver else None
    return gm_min, pm_min, hf_max, settle, bw_min


def _bounds(problem: Problem):
    period = problem.dynamics.servo_period if problem.dynamics else 1e-3
    n_max = 0.25 * math.pi / period
    return [
        (math.log(1e-3), math.log(1e3)),
        (math.log(1e-6), math.log(1.0)),
        (math.log(10.0), math.log(n_max)),
        (math.log(1e-4), math.log(10.0)),
        (math.log(1e-3), math.log(100.0)),
    ]


def _spec(base: ControllerSpec, x) -> ControllerSpec:
    """The controller at the search coordinates ``x`` (the log of each of :data:`_FIELDS`, in order)."""
    P, D, N, tz, tp = (float(math.exp(v)) for v in x)
    return replace(base, P=P, D=D, N=N, correction_zero_time=tz, correction_pole_time=tp)


def _violation(c: ControllerSpec, plants, gm_min, pm_min, hf_max, settle, bw_min=None) -> tuple[float, list]:
    """Sum of the constraint violations over the plants (0: feasible), and each loop's crossover (rad/s).

    An unstable or degenerate loop counts 1e3.
    """
    c_num, c_den = controller_polynomials(c)
    total, crossovers = 100 * max(0.0, controller_hf_gain(c) / hf_max - 1), []
    for g_num, g_den in plants:
        num, den = np.convolve(c_num, g_num), np.convolve(c_den, g_den)
        roots = np.roots(np.polyadd(den, num))  # closed-loop characteristic polynomial
        if not np.all(roots.real < 0):
            return 1e3, []
        try:
            gm, pm, _, _, wgc, _ = ct.stability_margins(ct.tf(num, den))
        except (ValueError, np.linalg.LinAlgError):
            return 1e3, []
        if not np.isfinite(wgc) or wgc <= 0:
            return 1e3, []
        gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else 1e3
        pm = pm if np.isfinite(pm) else -180.0
        total += max(0.0, gm_min - gm_db) + max(0.0, pm_min - pm)
        if settle is not None:
            total += max(0.0, 4.0 / -float(np.max(roots.real)) / settle - 1)
        if bw_min is not None:
            total += 10.0 * max(0.0, 1.0 - wgc / (2 * math.pi) / bw_min)
        crossovers.append(wgc)
    return total, crossovers


def _polynomials(g) -> tuple:
    return tuple(np.asarray(v, float).ravel() for v in (g.num[0][0], g.den[0][0]))


def check_arguments(problem: Problem, seed: int = 0, objective: str = "crossover") -> None:
    """What :func:`tune` needs, checked before any work: a known ``objective``, a ``seed`` from 0 to
    2**32 - 1, a plant to tune on ([plant] or [dynamics]) and, for the grid, [dynamics] and an
    excitation_grid scenario. A one-line ProblemError naming the argument or the file's section."""
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise ProblemError("<python>", "objective", " or ".join(repr(o) for o in OBJECTIVES), repr(objective)[:40])
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise ProblemError("<python>", "seed", "a whole number from 0 to 2**32 - 1", repr(seed)[:40])
    if problem.plant is None and problem.dynamics is None:
        raise ProblemError(
            problem.path, "[plant]", "an identified [plant] or a [dynamics] section to tune on", "neither"
        )
    if objective == "grid" and problem.dynamics is None:
        raise ProblemError(
            problem.path, "[dynamics]", 'a [dynamics] section to simulate the grid (objective="grid")', "nothing"
        )
    if objective == "grid" and not any(s.kind == "excitation_grid" for s in problem.scenarios):
        raise ProblemError(
            problem.path, "[[scenarios]]", 'an excitation_grid scenario to tune on (objective="grid")', "none"
        )


def tune(
    problem: Problem,
    design=None,
    seed: int = 0,
    maxiter: int = 60,
    objective: str = "crossover",
    max_simulations: int = 100,
    progress=None,
) -> Tuning:
    """Tune the controller of a problem (margins from [verification], default 6 dB and 30 deg).

    Parameters
    ----------
    objective : "crossover" (largest crossover, the default) or "grid" (smallest worst simulated
        force error over the excitation_grid scenario, on the model; needs [dynamics], a design and
        an excitation_grid scenario)
    max_simulations : grid objective: the Nelder-Mead budget (candidates that meet the constraints are
        simulated; each costs one run of the excitation_grid scenario)
    progress : called with 1 after each generation (crossover) or simulation (grid)
    """
    check_arguments(problem, seed, objective)
    if objective == "grid":
        return _tune_grid(problem, design, seed, maxiter, max_simulations, progress)
    g, kind = plant_tf(problem, design)
    gm_min, pm_min, hf_max, settle, _ = _limits(problem)  # the crossover is maximised anyway
    base = problem.controller
    bounds = _bounds(problem)
    count = [0]
    plants = [_polynomials(g)]

    def cost(x):
        count[0] += 1
        v, wgc = _violation(_spec(base, x), plants, gm_min, pm_min, hf_max, settle)
        if v >= 1e3:
            return 1e3
        return -wgc[0] / (2 * math.pi) + 10.0 * v

    x0 = np.clip(_log_params(base), [b[0] for b in bounds], [b[1] for b in bounds])
    res = differential_evolution(
        cost,
        bounds,
        x0=x0,
        seed=seed,
        maxiter=maxiter,
        popsize=12,
        tol=1e-8,
        polish=False,
        init="latinhypercube",
        callback=(lambda *a, **k: progress(1)) if progress else None,
    )
    best = _spec(base, res.x)
    result = analyse(controller_tf(best) * g, kind, g)
    baseline = analyse(controller_tf(base) * g, kind, g)
    if cost(res.x) > cost(x0):  # never return worse than the file's controller
        best, result = base, baseline
    violation, _ = _violation(best, plants, gm_min, pm_min, hf_max, settle)
    if violation > 0:
        raise InfeasibleError(
            f"{problem.path}: no controller found meets the margins (GM >= {gm_min:.4g} dB, "
            f"PM >= {pm_min:.4g} deg), the settling time and the high-frequency gain bound on this "
            f"plant; the best has GM {_g(result.gain_margin_db, 'dB')}, PM "
            f"{_g(result.phase_margin_deg, 'deg')}"
        )
    return Tuning(best, result, baseline, gm_min, pm_min, hf_max, count[0], "crossover", settle)


def _tune_grid(problem: Problem, design, seed: int, maxiter: int, max_simulations: int, progress=None) -> Tuning:

    design = design if design is not None else problem.design
    if problem.dynamics is None or design is None:
        raise ProblemError(problem.path, "[dynamics]", "[dynamics] and a design to simulate the grid", "not both")
    grid = next((s for s in problem.scenarios if s.kind == "excitation_grid"), None)
    if grid is None:
        raise ProblemError(problem.path, "[[scenarios]]", "an excitation_grid scenario to tune on", "none")
    dyn = problem.dynamics
    each = scenario_cost(grid, dyn.servo_period, dyn.substeps, vm=not dyn.jit)[1]
    if max_simulations * each > MAX_SIMULATION_SECONDS:  # a budget of grid simulations a user can wait for
        raise ProblemError(
            problem.path,
            f"scenarios.{grid.name}",
            f"a grid that the tuner can simulate "
            f"{max_simulations} times in {about(MAX_SIMULATION_SECONDS)} (fewer cells or cycles)",
            f"{about(each)} per simulation, {about(max_simulations * each)} in all",
        )
    gm_min, pm_min, hf_max, settle, bw_min = _limits(problem)
    base = problem.controller
    bounds = _bounds(problem)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    model = g1(design, problem.dynamics)
    plants = [_polynomials(model)]
    if problem.plant is not None:
        plants.insert(0, (np.asarray(problem.plant.numerator, float), np.asarray(problem.plant.denominator, float)))
    counts = {"evaluations": 0, "simulations": 0}
    cache = {}

    ver = problem.verification
    fixed = [s for s in problem.scenarios if s.kind == "fixed_end"] if ver.steady_state_error_max else []
    errors: dict = {}  # the worst grid error of each simulated candidate (the cost adds penalties)

    def worst_error(c: ControllerSpec) -> tuple[float, float]:
        """The worst grid force error and the scenario requirements' violation (peak q over the grid,
        the steady-state error at the fixed end), each relative to its limit."""
        counts["simulations"] += 1
        if progress is not None:
            progress(1)
        sim = Simulator(problem, design, controller=c)
        m = sim.run(grid).metrics
        violation = max(0.0, m["peak_q"] / ver.peak_q_max - 1) if ver.peak_q_max else 0.0
        for sc in fixed:
            e = sim.run(sc).metrics["steady_state_error"]
            violation += max(0.0, e / ver.steady_state_error_max - 1)
        return float(m["max_force_error"]), violation

    def cost(x):
        counts["evaluations"] += 1
        x = np.clip(x, lo, hi)
        key = tuple(np.round(x, 12))
        if key not in cache:
            c = _spec(base, x)
            v, _ = _violation(c, plants, gm_min, pm_min, hf_max, settle, bw_min)
            if v > 0:
                cache[key] = 1e4 + 100 * v  # infeasible: never better than feasible
            else:
                error, scenario_violation = worst_error(c)
                errors[key] = error
                cache[key] = 1e4 + 100 * scenario_violation if scenario_violation > 0 else error
        return cache[key]

    starts = [np.clip(_log_params(base), lo, hi)]
    crossover = tune(problem, design, seed=seed, maxiter=min(maxiter, 20)).controller  # a start: roughly will do
    starts.append(np.clip(_log_params(crossover), lo, hi))
    starts = [min(starts, key=cost)]  # search from the better of the two
    rng = np.random.default_rng(seed)
    best_x: np.ndarray | None = None
    best_f = math.inf
    for x0 in starts:
        # a seeded initial simplex around the start: 10 % steps in each log-parameter, in random directions
        simplex = np.vstack(
            [x0] + [x0 + 0.1 * np.sign(rng.standard_normal()) * np.eye(len(x0))[i] for i in range(len(x0))]
        )
        res = minimize(
            cost,
            x0,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "maxfev": max_simulations, "xatol": 1e-3, "fatol": 1e-3},
        )
        if res.fun < best_f:
            best_x, best_f = np.clip(res.x, lo, hi), float(res.fun)
    x_file = np.clip(_log_params(base), lo, hi)
    baseline_cost = cost(x_file)
    if best_f >= baseline_cost:  # never return worse than the file's controller
        best_x, best_f = x_file, baseline_cost
    feasible = best_f < 1e4  # a penalty otherwise: no candidate met the loops' and the scenarios' requirements
    if not feasible:
        raise InfeasibleError(
            f"{problem.path}: no controller found meets the margins on every loop and the "
            "scenario limits (peak_q_max, steady_state_error_max) within the search budget"
        )
    assert best_x is not None  # a finite best_f came with its x (a start's or the file's)
    baseline_error = errors.get(tuple(np.round(np.clip(x_file, lo, hi), 12)), baseline_cost)
    best_f = errors.get(tuple(np.round(np.clip(best_x, lo, hi), 12)), best_f)
    best = base if best_x is x_file else _spec(base, best_x)
    g, kind = plant_tf(problem, design)
    result = analyse(controller_tf(best) * g, kind, g)
    baseline = analyse(controller_tf(base) * g, kind, g)
    return Tuning(
        best,
        result,
        baseline,
        gm_min,
        pm_min,
        hf_max,
        counts["evaluations"],
        "grid",
        settle,
        best_f,
        baseline_error,
        counts["simulations"],
    )
