"""Controller tuning beyond the paper, over P, D, N, tau_z, tau_p (log-scaled): the search.

This module searches; :func:`synth.tuning.tune` (what ``synth tune`` and ``synth.tune`` run) judges
the search's answer by ``synth verify`` and keeps the best controller that passes it.

The search screens each candidate on the cheap, frequency-domain requirements (:class:`Screen`): on
every loop verify checks, closed-loop stability, the gain and phase margins, bandwidth_min and the
settling time of ``[verification]`` (python-control's ``stability_margins`` and the closed-loop roots,
the numerics of :func:`synth.frequency.margins.analyse`); the static error of the model loop at each
fixed-end scenario, F_ref / (1 + L(0)) <= steady_state_error_max (the steady state of Fig. 24 without
friction); and a bound on the controller's high-frequency gain (P + D N) tau_z / tau_p, which sets how
much sensor noise reaches the speed command (default: that of the file's controller). N stays below a
quarter of the servo's Nyquist frequency.

- ``"crossover"`` (the default): the largest gain-crossover frequency (the smallest over the loops)
  of L = C Gc G; seeded differential evolution started from the file's controller, then a
  Nelder-Mead polish of the best.
- ``"grid"``: the smallest worst simulated force error over the ``excitation_grid`` scenario (the
  paper's Fig. 27 test: what the rig is judged by) on the model. Each candidate that passes the screen
  is judged (``judge``: by default the grid's peak_q_max and the fixed ends' steady_state_error_max;
  :func:`synth.tuning.tune` judges by the whole of ``synth verify``); the controller is a parameter of
  the compiled step, so nothing is recompiled. A seeded Nelder-Mead search in the log-parameters from
  the better of the file's controller and the crossover-tuned one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import control as ct
import numpy as np
import tomli_w
from scipy.optimize import differential_evolution, minimize

from synth import loop
from synth.dynamics.controller import controller_polynomials
from synth.dynamics.simulate import FORCE_TOLERANCE, Simulator
from synth.errors import InfeasibleError, ProblemError
from synth.frequency.margins import BandwidthResult, bandwidth_check, controller_hf_gain, loops
from synth.problem.cost import about, scenario_cost
from synth.problem.schema import MAX_SIMULATION_SECONDS
from synth.problem.types import ControllerSpec, Problem
from synth.report import fmt, table
from synth.result import ResultMixin, json_result, pick_frame

FIELDS = ("P", "D", "N", "correction_zero_time", "correction_pole_time")

#: Cost tiers of a candidate (minimised): a candidate that passes the screen costs minus its crossover
#: (Hz) or its grid error (N); one that fails the margins, settling or bandwidth costs FAILS_MARGINS plus
#: its violation; one that fails the cheap checks (unstable, HF gain, static error) FAILS_CHEAP plus its
#: violation. Any candidate that passes beats any that does not (Deb's rule).
FAILS_MARGINS, FAILS_CHEAP = 1e4, 1e7
#: The screen's limits sit this much inside verify's (dB, deg, or relative): a candidate on the screen's
#: boundary passes verify, whose loop polynomials differ from the screen's in the last digits.
ROUND_OFF = 1e-6


def log_params(c: ControllerSpec) -> list:
    """The search coordinates of a controller: log of each parameter (a zero gain, e.g. D = 0 for a plain
    P controller, sits at the bottom of its range)."""
    return [math.log(max(getattr(c, k), 1e-300)) for k in FIELDS]


def _g(x, unit: str) -> str:
    """A loop figure for reports: 'none' where it does not exist (no crossover, infinite margin)."""
    return "none" if x is None else f"{x:.4g} {unit}"


OBJECTIVES = ("crossover", "grid")


def _cell(c) -> str:
    """A check's value in a report cell, in engineering units."""
    return c.cells()[1]


@dataclass(frozen=True, repr=False)
class Tuning(ResultMixin):
    """The tuned controller and its loop, beside the file's.

    ``grid_error`` / ``baseline_grid_error``: the worst simulated grid force error (N) of the tuned and
    the file's controller (objective "grid" only). ``verdict`` / ``baseline_verdict``: ``synth verify``'s
    verdict of the tuned and of the file's controller (:func:`synth.tuning.tune`; None from the bare
    search); ``verifications`` of at most ``max_verifications`` candidates were judged by verify beyond
    the search's own, in ``seconds`` for the whole tuning; ``how`` says how the answer was reached.

    Examples
    --------
    >>> import synth
    >>> tuning = synth.tune("problems/liu2018_example.toml", maxiter=2)  # doctest: +SKIP
    >>> tuning.passed, tuning.controller.P  # doctest: +SKIP
    (True, 4.5)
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
    verdict: Any = None
    baseline_verdict: Any = None
    verifications: int = 0
    max_verifications: int = 0
    seconds: float | None = None
    how: str = ""

    @property
    def passed(self) -> bool | None:
        """Whether ``synth verify`` passes the tuned controller (None: not judged).

        Examples
        --------
        >>> tuning.passed  # doctest: +SKIP
        True
        """
        return None if self.verdict is None else bool(self.verdict.passed)

    def __repr__(self) -> str:
        b, b0 = self.result, self.baseline
        grid = f", worst grid error {self.grid_error:.4g} N" if self.grid_error is not None else ""
        judged = "not judged" if self.verdict is None else ("verify passes" if self.passed else "verify FAILS")
        return (
            f"<Tuning ({self.objective}): {judged}; crossover {_g(b.crossover_hz, 'Hz')} "
            f"(file's {_g(b0.crossover_hz, 'Hz')}), GM {_g(b.gain_margin_db, 'dB')}, "
            f"PM {_g(b.phase_margin_deg, 'deg')}{grid}; P {self.controller.P:.4g}>"
        )

    def _summary(self) -> tuple:
        b, b0, c = self.result, self.baseline, self.controller
        figures = [
            ("crossover", f"{_g(b.crossover_hz, 'Hz')} (file's controller {_g(b0.crossover_hz, 'Hz')})"),
            ("gain margin", f"{_g(b.gain_margin_db, 'dB')} (at least {self.gain_margin_min_db:.4g} dB)"),
            ("phase margin", f"{_g(b.phase_margin_deg, 'deg')} (at least {self.phase_margin_min_deg:.4g} deg)"),
            (
                "controller",
                f"P {c.P:.4g}, D {c.D:.4g}, N {c.N:.4g} rad/s, tau_z {c.correction_zero_time:.4g} s, "
                f"tau_p {c.correction_pole_time:.4g} s",
            ),
        ]
        if self.grid_error is not None:
            figures.append(("worst grid force error", f"{self.grid_error:.4g} N"))
        failing = (
            [] if self.verdict is None else [(f"{r.where}: {r.name}", r.describe()) for r in self.verdict.failures]
        )
        status = "not judged" if self.passed is None else ("verify passes" if self.passed else "verify FAILS")
        return f"Tuning ({self.objective})", status, self.passed, figures, failing

    def to_pandas(self, what: str = "controller"):
        """The tuning as a table.

        Parameters
        ----------
        what : {"controller", "requirements"}
            ``"controller"``: the tuned controller, one row per parameter (SI); ``"requirements"``: every
            requirement verify checks for the tuned controller (empty when not judged).

        Returns
        -------
        pandas.DataFrame
            The table.

        Raises
        ------
        ValueError
            For any other ``what``.

        Examples
        --------
        >>> tuning.to_pandas().loc["P", "tuned"]  # doctest: +SKIP
        4.5
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def requirements():
            return pd.DataFrame([] if self.verdict is None else [r.to_json() for r in self.verdict.requirements])

        return pick_frame(
            what,
            {
                "controller": lambda: pd.DataFrame({"tuned": {k: getattr(self.controller, k) for k in FIELDS}}),
                "requirements": requirements,
            },
        )

    def plot(self) -> dict:
        """The Bode plots of the tuned open loop and of the file's controller's.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``bode`` (tuned) and ``bode_baseline`` (the file's controller); figures of their own.

        Examples
        --------
        >>> sorted(tuning.plot())  # doctest: +SKIP
        ['bode', 'bode_baseline']
        """
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        return {
            "bode": bode_loop(self.result, "tuned open loop"),
            "bode_baseline": bode_loop(self.baseline, "open loop with the file's controller"),
        }

    def controller_section(self) -> dict:
        """The tuned controller as problem-file tables: ``{"controller": {...}}`` (written with tomli-w).

        Returns
        -------
        dict
            ``{"controller": {P, D, N, correction_zero_time, correction_pole_time}}``, values with units, and
            ``designed_at_stiffness`` (the K_ACFS(0) of the design it was judged on) when it has one.

        Examples
        --------
        >>> tuning.controller_section()["controller"]["P"]  # doctest: +SKIP
        4.5
        """
        c = self.controller
        table = {
            "P": c.P,
            "D": c.D,
            "N": f"{c.N!r} rad/s",
            "correction_zero_time": f"{c.correction_zero_time!r} s",
            "correction_pole_time": f"{c.correction_pole_time!r} s",
        }
        if c.designed_at_stiffness is not None:  # the model loop's window holds it (synth.loop)
            table["designed_at_stiffness"] = f"{c.designed_at_stiffness!r} N/rad"
        return {"controller": table}

    def toml(self) -> str:
        """The [controller] section as TOML text, behind a comment with the loop's figures.

        Returns
        -------
        str
            TOML to paste into the problem file.

        Examples
        --------
        >>> print(tuning.toml())  # doctest: +SKIP
        # synth tune (crossover): ...
        """
        head = (
            f"# synth tune ({self.objective}): crossover {_g(self.result.crossover_hz, 'Hz')}, GM "
            f"{_g(self.result.gain_margin_db, 'dB')}, PM {_g(self.result.phase_margin_deg, 'deg')}"
        )
        if self.grid_error is not None:
            head += f", worst grid force error {self.grid_error:.3g} N"
        if self.verdict is not None:
            head += ", synth verify: " + ("every requirement passes" if self.passed else "FAILS")
        return head + "\n" + tomli_w.dumps(self.controller_section())

    def requirements_table(self) -> str:
        """Every requirement verify checks: its limit, the tuned controller's value and the file's.

        Returns
        -------
        str
            A Markdown table.

        Raises
        ------
        AssertionError
            When the tuning was not judged by verify (``verdict`` None).

        Examples
        --------
        >>> print(tuning.requirements_table())  # doctest: +SKIP
        | where | requirement | ...
        """
        assert self.verdict is not None  # only a judged tuning has one
        before = {}
        if self.baseline_verdict is not None:
            before = {(c.where, c.name): c for c in self.baseline_verdict.requirements}
        rows = []
        for c in self.verdict.requirements:
            b = before.get((c.where, c.name))
            rows.append(
                [c.where, c.name.split(":")[0], c.cells()[2], _cell(c), c.status, "-" if b is None else _cell(b)]
            )
        return table(["where", "requirement", "limit", "tuned", "result", "file's controller"], rows)

    def report(self) -> str:
        """The tuned loop beside the file's own controller and every requirement verify checks.

        Returns
        -------
        str
            Text whose tables are Markdown, ending with the Result line when judged.

        Examples
        --------
        >>> print(tuning.report())  # doctest: +SKIP
        synth tune (identified plant, objective crossover) ...
        """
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
            f"searched at: GM >= {self.gain_margin_min_db:.4g} dB, PM >= {self.phase_margin_min_deg:.4g} deg, "
            f"controller HF gain <= {self.hf_gain_max:.4g} (rad/s)/N (now {controller_hf_gain(c):.4g})"
            + (f", settling <= {self.settling_time_max:.4g} s" if self.settling_time_max else ""),
            f"tuned controller: P = {c.P:.6g}, D = {c.D:.6g}, N = {c.N:.6g} rad/s, tau_z = "
            f"{c.correction_zero_time:.6g} s, tau_p = {c.correction_pole_time:.6g} s",
        ]
        if self.verdict is not None:
            lines += [
                "",
                "every requirement synth verify checks, for the tuned controller and the file's:",
                self.requirements_table(),
                "",
                f"judged by synth verify: {self.verifications} controllers (budget {self.max_verifications})"
                + (f"; {self.how}" if self.how else "")
                + (f"; tuning took {fmt(self.seconds, 's', 3)}" if self.seconds is not None else ""),
                f"Result: {self.verdict.summary()}",
            ]
        return "\n".join(lines)

    @json_result
    def to_json(self) -> dict:
        """The ``synth tune --json`` object.

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null): controller, bandwidth, baseline, limits, counts, passed,
            requirements.

        Examples
        --------
        >>> tuning.to_json()["controller"]["P"]  # doctest: +SKIP
        4.5
        """
        c = self.controller
        out = {
            "controller": {**{k: getattr(c, k) for k in FIELDS}, "designed_at_stiffness": c.designed_at_stiffness},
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
            "passed": self.passed,
            "requirements": None if self.verdict is None else [r.to_json() for r in self.verdict.requirements],
            "baseline_requirements": (
                None if self.baseline_verdict is None else [r.to_json() for r in self.baseline_verdict.requirements]
            ),
            "verifications": self.verifications,
            "max_verifications": self.max_verifications,
            "seconds": self.seconds,
            "how": self.how,
        }
        return out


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


def search_bounds(problem: Problem):
    """The log bounds of P, D, N, tau_z, tau_p searched (:func:`synth.loop.controller_bounds`, shared with the
    co-design of ``[objective] controller = "free"``)."""
    period = problem.dynamics.servo_period if problem.dynamics else 1e-3
    return [(math.log(lo), math.log(hi)) for lo, hi in loop.controller_bounds(period)]


def spec_at(base: ControllerSpec, x) -> ControllerSpec:
    """The controller at the search coordinates ``x`` (the log of each of :data:`FIELDS`, in order)."""
    P, D, N, tz, tp = (float(math.exp(v)) for v in x)
    return replace(base, P=P, D=D, N=N, correction_zero_time=tz, correction_pole_time=tp)


def polynomials(g) -> tuple:
    return tuple(np.asarray(v, float).ravel() for v in (g.num[0][0], g.den[0][0]))


@dataclass(frozen=True)
class Screen:
    """The cheap requirements a candidate is screened on (no simulation).

    ``plants``: (name, numerator, denominator) of each loop's plant (the loops verify checks);
    ``static``: (index of the model loop in ``plants``, least DC loop gain L(0)) per fixed-end
    requirement: F_ref / (1 + L(0)) <= steady_state_error_max, i.e. L(0) >= F_ref / e_max - 1.
    """

    plants: tuple
    gain_margin_min_db: float
    phase_margin_min_deg: float
    hf_gain_max: float
    settling_time_max: float | None = None
    bandwidth_min: float | None = None
    static: tuple = ()

    def __call__(self, c: ControllerSpec) -> tuple[float, float]:
        """The candidate's cost tier plus violation (0 when it passes), and the smallest crossover over
        the loops (Hz; 0 when it fails the cheap checks)."""
        c_num, c_den = controller_polynomials(c)
        cheap = 100 * max(0.0, controller_hf_gain(c) / self.hf_gain_max - 1)
        loops_ = []
        for _name, g_num, g_den in self.plants:
            num, den = np.convolve(c_num, g_num), np.convolve(c_den, g_den)
            roots = np.roots(np.polyadd(den, num))  # closed-loop characteristic polynomial
            worst = float(np.max(roots.real)) if len(roots) else -math.inf
            if not worst < 0:
                cheap += 1e3 + worst
            loops_.append((num, den, worst))
        for index, least in self.static:
            num, den, _ = loops_[index]
            d0 = float(np.polyval(den, 0.0))
            if d0 != 0.0:  # an integrator in the loop leaves no static error
                short = 1 - float(np.polyval(num, 0.0)) / d0 / least
                cheap += 100 * short if short > 1e-9 else 0.0  # within round-off of the limit: met
        if cheap > 0:
            return FAILS_CHEAP + cheap, 0.0
        total, crossover = 0.0, math.inf
        for num, den, worst in loops_:
            try:
                gm, pm, _, _, wgc, _ = ct.stability_margins(ct.tf(num, den))
            except (ValueError, np.linalg.LinAlgError):
                return FAILS_CHEAP + 1e3, 0.0
            if not np.isfinite(wgc) or wgc <= 0:
                return FAILS_CHEAP + 1e3, 0.0
            gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else 1e3
            pm = pm if np.isfinite(pm) else -180.0
            # each limit a round-off inside verify's (which computes the loop's polynomials its own way)
            total += max(0.0, self.gain_margin_min_db + ROUND_OFF - gm_db)
            total += max(0.0, self.phase_margin_min_deg + ROUND_OFF - pm)
            if self.settling_time_max is not None:
                total += max(0.0, 4.0 / -worst / self.settling_time_max - 1 + ROUND_OFF)
            if self.bandwidth_min is not None:
                total += 10.0 * max(0.0, 1.0 + ROUND_OFF - wgc / (2 * math.pi) / self.bandwidth_min)
            crossover = min(crossover, float(wgc) / (2 * math.pi))
        return (FAILS_MARGINS + total if total > 0 else 0.0), crossover

    def passes(self, c: ControllerSpec) -> bool:
        return self(c)[0] == 0.0


def screen_for(problem: Problem, plants: dict, static_tolerance: float = FORCE_TOLERANCE) -> Screen:
    """The screen of a problem on ``plants`` (name -> (numerator, denominator)): the margins of
    [verification] (default 6 dB and 30 deg), and the static error of the "model" loop at each fixed-end
    scenario's setpoint within steady_state_error_max + ``static_tolerance`` (N; default: the tolerance
    verify checks simulated forces within)."""
    gm_min, pm_min, hf_max, settle, bw_min = _limits(problem)
    names = list(plants)
    ver = problem.verification
    static = []
    if "model" in plants and ver is not None and ver.steady_state_error_max is not None:
        allowed = ver.steady_state_error_max + static_tolerance
        for sc in problem.scenarios:
            if sc.kind == "fixed_end" and sc.controller:
                f_ref = sc.setpoint if sc.setpoint is not None else problem.requirements.rated_force
                static.append((names.index("model"), abs(f_ref) / allowed - 1))
    return Screen(
        tuple((n, *(np.asarray(v, float).ravel() for v in plants[n])) for n in names),
        gm_min,
        pm_min,
        hf_max,
        settle,
        bw_min,
        tuple(static),
    )


def default_plants(problem: Problem, design=None) -> dict:
    """Every loop that can be checked (:func:`synth.frequency.margins.loops`): name -> plant polynomials."""
    return {n: polynomials(bw.plant_tf) for n, bw in loops(problem, design).items()}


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


@dataclass(frozen=True)
class Found:
    """What a search found: the best controller, its cost (:data:`FAILS_MARGINS` and up: it fails the
    screen or the judge), the file's controller's cost, the candidates evaluated and judged, and the grid
    errors (objective "grid")."""

    controller: ControllerSpec
    cost: float
    baseline_cost: float
    evaluations: int
    simulations: int = 0
    grid_error: float | None = None
    baseline_grid_error: float | None = None


def search_crossover(problem: Problem, screen: Screen, seed: int = 0, maxiter: int = 60, progress=None) -> Found:
    """The largest crossover that passes the screen: seeded differential evolution from the file's
    controller, then a Nelder-Mead polish from the better of its best and the file's controller."""
    base = problem.controller
    bounds = search_bounds(problem)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    count = [0]

    def cost(x):
        count[0] += 1
        v, crossover = screen(spec_at(base, np.clip(x, lo, hi)))
        return v if v > 0 else -crossover

    x0 = np.clip(log_params(base), lo, hi)
    res = differential_evolution(
        cost,
        bounds,
        x0=x0,
        seed=seed,
        maxiter=maxiter,
        popsize=8,
        tol=1e-8,
        polish=False,
        init="latinhypercube",
        callback=(lambda *a, **k: progress(1)) if progress else None,
    )
    start, f_start = (res.x, float(res.fun))
    f0 = cost(x0)
    if f0 <= f_start:
        start, f_start = x0, f0
    rng = np.random.default_rng(seed)
    simplex = np.vstack([start] + [start + 0.05 * rng.choice((-1, 1)) * np.eye(len(start))[i] for i in range(5)])
    polish = minimize(
        cost, start, method="Nelder-Mead", options={"initial_simplex": simplex, "maxfev": 200, "xatol": 1e-4}
    )
    best, f_best = (np.clip(polish.x, lo, hi), float(polish.fun)) if polish.fun < f_start else (start, f_start)
    if f_best >= f0:  # never worse than the file's controller
        return Found(base, f0, f0, count[0])
    return Found(spec_at(base, best), f_best, f0, count[0])


def _default_judge(problem: Problem, design):
    """The grid search's judge without verify: the worst grid force error, and the violation of the grid's
    peak_q_max and the fixed ends' steady_state_error_max, each relative to its limit."""
    ver = problem.verification
    grid = next(s for s in problem.scenarios if s.kind == "excitation_grid")
    fixed = [s for s in problem.scenarios if s.kind == "fixed_end"] if ver.steady_state_error_max else []

    def judge(c: ControllerSpec) -> tuple[float, float]:
        sim = Simulator(problem, design, controller=c)
        m = sim.run(grid).metrics
        violation = max(0.0, m["peak_q"] / ver.peak_q_max - 1) if ver.peak_q_max else 0.0
        for sc in fixed:
            e = sim.run(sc).metrics["steady_state_error"]
            violation += max(0.0, e / ver.steady_state_error_max - 1)
        return float(m["max_force_error"]), violation

    return judge


def check_grid_budget(problem: Problem, max_simulations: int) -> None:
    """Refuse (ProblemError naming the grid scenario) a grid the tuner cannot simulate ``max_simulations``
    times within MAX_SIMULATION_SECONDS."""
    grid = next(s for s in problem.scenarios if s.kind == "excitation_grid")
    dyn = problem.dynamics
    assert dyn is not None  # check_arguments asks for [dynamics] with the grid
    each = scenario_cost(grid, dyn.servo_period, dyn.substeps, vm=not dyn.jit)[1]
    if max_simulations * each > MAX_SIMULATION_SECONDS:  # a budget of grid simulations a user can wait for
        raise ProblemError(
            problem.path,
            f"scenarios.{grid.name}",
            f"a grid that the tuner can simulate "
            f"{max_simulations} times in {about(MAX_SIMULATION_SECONDS)} (fewer cells or cycles)",
            f"{about(each)} per simulation, {about(max_simulations * each)} in all",
        )


def search_grid(
    problem: Problem,
    screen: Screen,
    judge: Callable[[ControllerSpec], tuple[float, float]],
    start: ControllerSpec,
    seed: int = 0,
    max_simulations: int = 100,
    progress=None,
) -> Found:
    """The smallest worst grid error among the candidates that pass the screen and the ``judge``
    (controller -> (grid error N, violation >= 0)): seeded Nelder-Mead from the better of the file's
    controller and ``start``, ``max_simulations`` evaluations at most."""
    base = problem.controller
    bounds = search_bounds(problem)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    counts = {"evaluations": 0, "simulations": 0}
    cache: dict = {}
    errors: dict = {}  # the worst grid error of each judged candidate (the cost adds penalties)

    def key_of(x):
        return tuple(np.round(np.clip(x, lo, hi), 12))

    def cost(x):
        counts["evaluations"] += 1
        x = np.clip(x, lo, hi)
        key = key_of(x)
        if key not in cache:
            c = spec_at(base, x)
            v, _ = screen(c)
            if v > 0:
                cache[key] = FAILS_MARGINS + 100 * v  # fails the screen: never better than a candidate that passes
            else:
                counts["simulations"] += 1
                if progress is not None:
                    progress(1)
                error, violation = judge(c)
                errors[key] = error
                cache[key] = FAILS_MARGINS + 100 * violation if violation > 0 else error
        return cache[key]

    x_file = np.clip(log_params(base), lo, hi)
    x0 = min([x_file, np.clip(log_params(start), lo, hi)], key=cost)  # search from the better of the two
    rng = np.random.default_rng(seed)
    # a seeded initial simplex around the start: 10 % steps in each log-parameter, in random directions
    simplex = np.vstack([x0] + [x0 + 0.1 * np.sign(rng.standard_normal()) * np.eye(len(x0))[i] for i in range(5)])
    res = minimize(
        cost,
        x0,
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "maxfev": max_simulations, "xatol": 1e-3, "fatol": 1e-3},
    )
    best_x, best_f = np.clip(res.x, lo, hi), float(res.fun)
    f_file = cost(x_file)
    if best_f >= f_file:  # never worse than the file's controller
        best_x, best_f = x_file, f_file
    best = base if best_x is x_file else spec_at(base, best_x)
    if key_of(x_file) not in errors:  # the file's controller fails the screen: its grid error all the same
        counts["simulations"] += 1
        errors[key_of(x_file)] = judge(base)[0]
    return Found(
        best,
        best_f,
        f_file,
        counts["evaluations"],
        counts["simulations"],
        errors.get(key_of(best_x)),
        errors[key_of(x_file)],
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
    """The search alone (not judged by verify: :func:`synth.tuning.tune` is), on every loop that can be
    checked: the identified [plant] and, with [dynamics] and a design, the model's G1.

    Parameters
    ----------
    objective : "crossover" (largest crossover, the default) or "grid" (smallest worst simulated
        force error over the excitation_grid scenario, on the model; needs [dynamics], a design and
        an excitation_grid scenario)
    max_simulations : grid objective: the Nelder-Mead budget (candidates that pass the screen are
        simulated; each costs one run of the excitation_grid scenario)
    progress : called with 1 after each generation (crossover) or simulation (grid)
    """
    check_arguments(problem, seed, objective)
    design = design if design is not None else problem.design
    if objective == "grid" and design is None:
        raise ProblemError(problem.path, "[dynamics]", "[dynamics] and a design to simulate the grid", "not both")
    screen = screen_for(problem, default_plants(problem, design))
    crossover = search_crossover(problem, screen, seed, maxiter if objective == "crossover" else min(maxiter, 20))
    if objective == "crossover":
        found = crossover
    else:
        check_grid_budget(problem, max_simulations)
        judge = _default_judge(problem, design)
        found = search_grid(problem, screen, judge, crossover.controller, seed, max_simulations, progress)
    if found.cost >= FAILS_MARGINS:
        raise InfeasibleError(
            f"{problem.path}: no controller found meets the margins on every loop (GM >= "
            f"{screen.gain_margin_min_db:.4g} dB, PM >= {screen.phase_margin_min_deg:.4g} deg), the settling "
            "time, the static error, the high-frequency gain bound"
            + (" and the scenario limits (peak_q_max, steady_state_error_max)" if objective == "grid" else "")
        )
    result = bandwidth_check(problem, design, found.controller)
    baseline = bandwidth_check(problem, design)
    return Tuning(
        found.controller,
        result,
        baseline,
        screen.gain_margin_min_db,
        screen.phase_margin_min_deg,
        screen.hf_gain_max,
        found.evaluations + (crossover.evaluations if objective == "grid" else 0),
        objective,
        screen.settling_time_max,
        found.grid_error,
        found.baseline_grid_error,
        found.simulations,
    )
