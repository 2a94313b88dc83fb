"""``simulate(problem)``: every scenario of a problem through the compiled closed loop.

The one rule of a limit reached (the control window, the drive's speed or torque limit; a diverged
response is always a failure): ``[verification] limits`` says whether it fails the scenario
("fail", the default) or is a warning ("warn"), in ``synth simulate`` (:attr:`Simulation.passed`)
and ``synth verify`` (:func:`simulation_checks`) alike (:func:`failing_limits`).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from synth.checks import Check
from synth.dynamics import scenarios as scn
from synth.dynamics.analysis import damped_oscillation, first_harmonic
from synth.dynamics.plant import N_INPUTS, Plant, Structure, fastest_rate, parameters, plant_for
from synth.dynamics.posterior import (
    Posterior,
    banded,
    banded_linear,
    linear_band,
    posterior,
    quantiles,
    resolve_band_method,
    sample_dynamics,
)
from synth.errors import ARGUMENT, ProblemError
from synth.materials import HingeFriction, hinge_friction_of
from synth.model import mechanism
from synth.model.mechanism import Mechanism as Design  # a design of either mechanism: the springs' or a CamDesign
from synth.model.mechanism import hysteresis_curve
from synth.problem.schema import MAX_QUIET_SECONDS, MAX_SIMULATION_SECONDS
from synth.problem.types import Dynamics, Problem, Scenario
from synth.report import fmt, table
from synth.result import ResultMixin, json_result, pick_frame

#: Points of the q interval a run swept on which its hinge friction's range is reported.
HINGE_GRID = 101

#: The scenarios run when a file has none: the paper's fixed-end, self-recovery and 1 Hz tests.
DEFAULT_SCENARIOS = (  # the rest of each by its kind (synth.problem.schema.scenario_defaults)
    Scenario("fixed_end", "fixed_end", initial_q=math.radians(2)),
    Scenario("self_recovery", "impulse", settle=0.0),
    Scenario("sine_1hz", "sine_velocity", frequency=1.0),
)

#: What a scenario can reach (``metrics["limits_reached"]``), in this order.
LIMITS = ("control window", "speed limit", "torque limit", "diverged")
#: What ``[verification] limits`` may say; None means the first.
LIMIT_POLICIES = ("fail", "warn")


def grid_workers() -> int:
    """Threads that run the cells of an excitation grid: the cores this process may use, at most 4."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))


def limit_policy(problem: Problem) -> str:
    """``[verification] limits``: "fail" (the default) or "warn"."""
    return problem.verification.limits or LIMIT_POLICIES[0]


def failing_limits(metrics: dict, policy: str) -> list:
    """The limits a scenario reached that fail it under ``policy``: all of them under "fail", only a
    diverged response under "warn" (the one rule of simulate and verify)."""
    reached = list(metrics.get("limits_reached", ()))
    return reached if policy == "fail" else [x for x in reached if x == "diverged"]


def warned_limits(metrics: dict, policy: str) -> list:
    """The limits a scenario reached that are only a warning under ``policy``."""
    failing = failing_limits(metrics, policy)
    return [x for x in metrics.get("limits_reached", ()) if x not in failing]


#: The metrics whose band :meth:`Simulation.bands` gives.
BAND_KEYS = (
    "max_force_error",
    "rms_force_error",
    "steady_state_error",
    "peak_q",
    "peak_motor_speed",
    "peak_motor_torque",
)

#: The figures of an excitation grid's cells whose band :meth:`Simulation.bands` gives.
CELL_BAND_KEYS = ("force_error_max", "force_error_amplitude", "phase_lag_deg", "peak_q")

JSON_KEYS = (
    "name",
    "kind",
    "max_force_error",
    "rms_force_error",
    "steady_state_error",
    "peak_q",
    "natural_frequency_hz",
    "damping_ratio",
    "analytic_natural_frequency_hz",
    "analytic_damping_ratio",
)


@dataclass(frozen=True, repr=False)
class ScenarioResult:
    """One simulated scenario: time series (SI) and metrics after the transient.

    Attributes
    ----------
    scenario : the Scenario
    t : times, s
    series : force (sling, N), lsm_force (N), q (rad), omega1 (rad/s), motor_torque (N*m),
        command (rad/s), theta2 (rad), omega2 (rad/s), measured (N), reference (N)
    metrics : the JSON keys (null where they do not apply) and more
    grid : for excitation_grid, one dict per cell
    """

    scenario: Scenario
    t: np.ndarray = field(repr=False)
    series: dict = field(repr=False)
    metrics: dict
    grid: tuple = ()

    def __repr__(self) -> str:
        m = self.metrics
        state = "within limits" if m.get("within_limits", True) else "LIMIT"
        return (
            f"<ScenarioResult {self.scenario.name} ({self.scenario.kind}): {state}; max |F - F_ref| "
            f"{m['max_force_error']:.4g} N, peak q {math.degrees(m['peak_q']):.3g} deg>"
        )

    def to_pandas(self):
        """The time series as a DataFrame indexed by time (s), SI columns (N, rad, rad/s, N*m)."""
        import pandas as pd  # lazy: pandas (start-up time)

        columns = {k: np.asarray(v) for k, v in self.series.items() if np.ndim(v) == 1}
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))

    def plot(self, problem):
        """The scenario's figure (force, angle, input speed; or the grid's error and phase lag)."""
        from synth.plots import (  # lazy: matplotlib (start-up time)
            excitation_grid_figure,
            scenario_figure,
        )

        return (excitation_grid_figure if self.grid else scenario_figure)(self, problem)

    def to_json(self) -> dict:
        out = {k: self.metrics.get(k) for k in JSON_KEYS}
        out["name"], out["kind"] = self.scenario.name, self.scenario.kind
        out.update({k: v for k, v in self.metrics.items() if k not in out})
        if self.grid:
            out["grid"] = list(self.grid)
        return out


@dataclass(frozen=True, repr=False)
class Simulation(ResultMixin):
    """All scenarios of a problem, simulated in closed loop.

    Attributes
    ----------
    problem : Problem
        The problem simulated.
    design : Design
        The design simulated, SI.
    results : tuple of ScenarioResult
        One per scenario, in the problem's order.
    samples : tuple of tuple of ScenarioResult
        With ``[uncertainty]`` and sampled bands: per parameter sample, its results (metrics and grid cells,
        no time series) in the order of ``results``; () without.
    posterior : synth.dynamics.posterior.Posterior or None
        The parameter samples (None without ``[uncertainty]``).
    linear : LinearRuns or None
        With ``[uncertainty]`` and linearised bands (the default): the runs along the principal axes.

    Examples
    --------
    >>> import synth
    >>> sim = synth.simulate("problems/liu2018_example.toml", scenarios=["fixed_end"])  # doctest: +SKIP
    >>> sim.passed  # doctest: +SKIP
    True
    """

    problem: Problem
    design: Design
    results: tuple
    samples: tuple = ()
    posterior: Posterior | None = None
    linear: LinearRuns | None = None

    @property
    def band_method(self) -> str | None:
        """How the bands were computed: "linearised", "samples", or None without ``[uncertainty]``.

        Examples
        --------
        >>> sim.band_method  # doctest: +SKIP
        'linearised'
        """
        if self.posterior is None:
            return None
        return "linearised" if self.linear is not None else "samples"

    def limit_ends(self, j: int) -> tuple[list, list]:
        """The limits (:data:`LIMITS`) a scenario reaches at the favourable and at the adverse end of a
        linearised band.

        A drive limit or the control window is reached at an end where the band of the run's peak over it
        (:func:`peaks`) reaches 1; "diverged" at the adverse end when a run diverged (at the favourable end
        when all did).

        Parameters
        ----------
        j : int
            The scenario's index in :attr:`results`.

        Returns
        -------
        tuple of list
            (favourable, adverse), each a list of limits; ([], []) without a linearised band.

        Examples
        --------
        >>> sim.limit_ends(3)  # doctest: +SKIP
        ([], ['torque limit'])
        """
        lin, post = self.linear, self.posterior
        if lin is None or post is None:
            return [], []
        runs = [p[j] for p in lin.peaks]
        favourable, adverse = [], []
        for kind in LIMITS[:3]:
            band = linear_band(runs[0][kind], [p[kind] for p in runs[1:]], post.percentiles, "<=")
            assert band is not None  # a ratio, never None

            def reached(x, kind=kind):
                return x > 1.0 if kind == "control window" else x >= 1 - 1e-9  # the rule of Simulator._metrics

            favourable += [kind] if reached(band[0]) else []
            adverse += [kind] if reached(band[1]) else []
        finite = [p["finite"] for p in runs]
        favourable += [] if any(finite) else ["diverged"]
        adverse += [] if all(finite) else ["diverged"]
        return favourable, adverse

    def saturated(self, j: int) -> list:
        """The limits a scenario reaches at the nominal or along an axis of a linearised band (a grid: in any
        cell): there the response saturates, and its figures need not be linear in the parameters.

        Parameters
        ----------
        j : int
            The scenario's index in :attr:`results`.

        Returns
        -------
        list of str
            The limits (:data:`LIMITS`), [] without a linearised band.

        Examples
        --------
        >>> sim.saturated(3)  # doctest: +SKIP
        ['torque limit']
        """
        if self.linear is None:
            return []
        runs = [self.results[j]] + [results[j] for results in self.linear.results]
        return [x for x in LIMITS if any(x in r.metrics.get("limits_reached", ()) for r in runs)]

    def band_caveat(self, j: int, monotone: bool = True) -> str:
        """Why a linearised band of a scenario may be poor: a limit reached (:meth:`saturated`), or a
        requirement not monotone along its gradient (:func:`refine`).

        Parameters
        ----------
        j : int
            The scenario's index in :attr:`results`.
        monotone : bool
            False for a requirement whose ends along its gradient do not bracket its nominal.

        Returns
        -------
        str
            The reason, or "" when nothing says so.

        Examples
        --------
        >>> sim.band_caveat(3)  # doctest: +SKIP
        "torque limit reached: not linear, band_method='samples' checks it"
        """
        parts = [f"{', '.join(self.saturated(j))} reached"] if self.saturated(j) else []
        if not monotone:
            parts.append("not monotone along its gradient (the hull of its linear band and its ends' runs)")
        return ", ".join(parts) + ": not linear, band_method='samples' checks it" if parts else ""

    def _linear_bands(self) -> dict:
        """:meth:`bands` of a linearised band."""
        lin, post = self.linear, self.posterior
        assert lin is not None and post is not None
        pct = post.percentiles
        out = {}
        for j, r in enumerate(self.results):
            axes = [results[j] for results in lin.results]
            b: dict = {}
            for key in BAND_KEYS:
                band = linear_band(r.metrics.get(key), [a.metrics.get(key) for a in axes], pct, "<=", floor=0.0)
                b[key] = None if band is None else [band[0], band[1]]
            if b["peak_motor_torque"] is not None and "torque_limit" not in post.uncertainty.parameters:
                cap = post.centre.torque_limit  # the drive's torque saturates there: no run passes it
                b["peak_motor_torque"] = [min(x, cap) for x in b["peak_motor_torque"]]
            favourable, adverse = self.limit_ends(j)
            b.update(
                samples=0,
                samples_reaching={},
                samples_failing_limits=0,
                band_method="linearised",
                axes=lin.axes,
                saturated=self.saturated(j),
                refined={n: v["band"] for n, v in lin.refined.items() if n.split(":", 1)[-1] == r.scenario.name},
                limits_reached_band={"favourable": favourable, "adverse": adverse},
                limits_failing_band={
                    "favourable": failing_limits({"limits_reached": favourable}, self.policy),
                    "adverse": failing_limits({"limits_reached": adverse}, self.policy),
                },
            )
            if r.grid:  # the cells run along the axes have their band; the others none
                run = set(lin.cells.get(r.scenario.name, ()))
                b["grid"] = [
                    {
                        "frequency_hz": cell["frequency_hz"],
                        "amplitude": cell["amplitude"],
                        **{
                            key: list(
                                linear_band(
                                    cell[key],
                                    [a.grid[i][key] for a in axes],
                                    pct,
                                    "<=",
                                    floor=None if key == "phase_lag_deg" else 0.0,
                                    period=360.0 if key == "phase_lag_deg" else None,
                                )
                                or ()
                            )
                            if i in run
                            else []
                            for key in CELL_BAND_KEYS
                        },
                    }
                    for i, cell in enumerate(r.grid)
                ]
                b["grid_cells_run"] = sorted(run)
            out[r.scenario.name] = b
        return out

    def bands(self) -> dict:
        """Per scenario, the bands of its figures over the parameter samples of ``[uncertainty]``.

        Returns
        -------
        dict
            Scenario name -> ``max_force_error``, ``rms_force_error``, ``steady_state_error``, ``peak_q``,
            ``peak_motor_speed``, ``peak_motor_torque``: each [low, high] at the band's percentiles (SI as the
            metric: N, rad, rad/s, N*m; None where the metric does not apply), ``samples``,
            ``samples_reaching`` (limit -> how many samples reached it) and ``samples_failing_limits`` (how
            many a limit fails under ``[verification] limits``); an excitation grid's ``grid`` too, per cell its
            frequency_hz, amplitude and the bands of ``CELL_BAND_KEYS`` (the phase lag's in 0-360 deg as the
            cells give it). {} without ``[uncertainty]``. Each has ``band_method``: "samples", or
            "linearised" (:func:`synth.dynamics.posterior.linear_band`), where ``samples`` is 0, ``axes`` the
            principal axes run, ``limits_reached_band`` and ``limits_failing_band`` the limits reached (and
            failing under ``[verification] limits``) at the band's favourable and adverse ends
            (:meth:`limit_ends`), and a grid's cells have a band where they were run along the axes
            (``grid_cells_run``, :func:`band_cells`; [] for the others, which keep their nominal figures).

        Examples
        --------
        >>> sim.bands()["sine_2hz"]["max_force_error"]  # doctest: +SKIP
        [18.7, 20.9]
        """
        post = self.posterior
        if post is not None and self.linear is not None:
            return self._linear_bands()
        if post is None or not self.samples:
            return {}
        out = {}
        for j, r in enumerate(self.results):
            ms = [results[j].metrics for results in self.samples]
            b: dict = {"band_method": "samples"}
            for key in BAND_KEYS:
                values = [m.get(key) for m in ms]
                band = None if all(v is None for v in values) else post.band(values, "<=")
                b[key] = None if band is None else [band[0], band[1]]
            b["samples"] = len(ms)
            reached = {x: sum(x in m.get("limits_reached", ()) for m in ms) for x in LIMITS}
            b["samples_reaching"] = {x: n for x, n in reached.items() if n}
            b["samples_failing_limits"] = sum(bool(failing_limits(m, self.policy)) for m in ms)
            if r.grid:  # each cell's figures
                b["grid"] = [
                    {
                        "frequency_hz": cell["frequency_hz"],
                        "amplitude": cell["amplitude"],
                        **{
                            key: list(post.band([results[j].grid[i][key] for results in self.samples], "<=") or ())
                            for key in CELL_BAND_KEYS
                        },
                    }
                    for i, cell in enumerate(r.grid)
                ]
            out[r.scenario.name] = b
        return out

    def _bands_text(self) -> str:
        """The bands in words for the summary ("" without [uncertainty]): the worst band of the force error
        and the samples a limit fails."""
        bands, post = self.bands(), self.posterior
        if not bands or post is None:
            return ""
        worst = max(bands, key=lambda n: bands[n]["max_force_error"][1])
        lo, hi = bands[worst]["max_force_error"]
        text = f"{self.describe_bands()}: max |F - F_ref| {lo:.4g}-{hi:.4g} N in {worst} (the highest)"
        if self.linear is not None:
            adverse = [n for n, b in bands.items() if b["limits_failing_band"]["adverse"]]
            if adverse:
                text += "; a limit fails at the band's adverse end in " + ", ".join(adverse)
            return text
        failing = {n: b["samples_failing_limits"] for n, b in bands.items() if b["samples_failing_limits"]}
        if failing:
            text += "; a limit fails in " + ", ".join(
                f"{k} of {len(self.samples)} samples of {n}" for n, k in failing.items()
            )
        return text

    def describe_bands(self) -> str:
        """One line on how the bands were computed.

        Returns
        -------
        str
            The method, percentiles and parameters ("" without ``[uncertainty]``).

        Examples
        --------
        >>> sim.describe_bands()  # doctest: +SKIP
        '5-95 % to first order: the nominal +- 1.645 sd from 6 runs one sd along the principal axes of ...'
        """
        post = self.posterior
        if post is None:
            return ""
        return post.describe_linear() if self.linear is not None else post.describe()

    def _summary(self) -> tuple:
        figures = []
        for r in self.results:
            m = r.metrics
            text = f"max |F - F_ref| {fmt(m['max_force_error'], 'N', 4)}, peak |q| {fmt(m['peak_q'], 'rad', 4)}"
            figures.append((f"{r.scenario.name} ({r.scenario.kind})", text))
        if self.posterior is not None:
            figures.append(("bands", self._bands_text()))
        failing = [
            (r.scenario.name, "LIMIT reached: " + ", ".join(failing_limits(r.metrics, self.policy)))
            for r in self.results
            if failing_limits(r.metrics, self.policy)
        ]
        status = ("passed" if self.passed else "FAILED: LIMIT reached") + (" (limits warned)" if self.warned else "")
        return f"Simulation {self.problem.name}", status, self.passed, figures, failing

    @json_result
    def to_json(self) -> dict:
        """The ``synth simulate --json`` object.

        Returns
        -------
        dict
            JSON-able: problem, design, scenarios (metrics, limits failed and warned; hinge_bearing and the
            T_f range over the q each visited), passed, limits, failed, warnings, hinges (the hinge friction
            used, :meth:`hinges`); with ``[uncertainty]`` each scenario's ``band`` (:meth:`bands`) and
            ``uncertainty`` (the samples: :meth:`synth.dynamics.posterior.Posterior.to_json`).

        Examples
        --------
        >>> sim.to_json()["passed"]  # doctest: +SKIP
        True
        """
        scenarios = []
        bands = self.bands()
        for r in self.results:
            out = r.to_json()
            out["limits_failed"] = failing_limits(r.metrics, self.policy)
            out["limits_warned"] = warned_limits(r.metrics, self.policy)
            if bands:
                out["band"] = bands[r.scenario.name]
            scenarios.append(out)
        extra = {} if self.posterior is None else {"uncertainty": self._uncertainty_json()}
        return {
            "problem": self.problem.name,
            "design": self.design.to_dict(),
            "scenarios": scenarios,
            "passed": self.passed,
            "limits": self.policy,
            "failed": self.failed,
            "warnings": self.warned,
            "hinges": self.hinges(),
            **extra,
        }

    def _uncertainty_json(self) -> dict:
        """:meth:`~synth.dynamics.posterior.Posterior.to_json` with ``band_method`` and, for a linearised band,
        ``axes`` (the principal axes run) and ``axis_logs`` (each axis's point, ln(value / centre) per
        parameter)."""
        post = self.posterior
        assert post is not None
        out = dict(post.to_json(), band_method=self.band_method, describe=self.describe_bands())
        if self.linear is not None:
            out.update(axes=self.linear.axes, axis_logs=[[float(x) for x in row] for row in self.linear.logs])
        return out

    def hinges(self) -> dict | None:
        """The hinge friction the simulation used (the ``hinges`` of :meth:`to_json`).

        The relative Coulomb friction between the terminals is T_f(q) of these numbers
        (:func:`synth.model.friction.friction_torque`) plus ``[dynamics] coulomb_relative``.

        Returns
        -------
        dict or None
            None without ``[hinges]``; else bearing, pin_diameter (m), friction_coefficient, guide,
            pin_friction (mu r_p, m), guide_friction (mu_g c_t), sources, and friction_torque_min /
            friction_torque_max (T_f, N*m) and hysteresis_max (H = T_f / R, N) over the q that the
            scenarios with Coulomb friction visited (None when none had it; 0 for frictionless hinges).

        Examples
        --------
        >>> sim.hinges()["bearing"]  # doctest: +SKIP
        'plain'
        """
        h = hinge_friction_of(self.problem)
        if h is None:
            return None
        ran = [r.metrics for r in self.results if r.metrics.get("coulomb_friction")]
        ran = [m for m in ran if m.get("hinge_friction_torque_min") is not None]
        return {
            **h.to_json(),
            "friction_torque_min": min((m["hinge_friction_torque_min"] for m in ran), default=None),
            "friction_torque_max": max((m["hinge_friction_torque_max"] for m in ran), default=None),
            "hysteresis_max": max((m["hinge_hysteresis_max"] for m in ran), default=None),
        }

    def _hinges_text(self) -> str:
        """One line on the hinge friction used ("" without [hinges])."""
        h = self.hinges()
        if h is None:
            return ""
        pins = f"{h['pin_diameter'] * 1e3:.3g} mm pins, mu {h['friction_coefficient']:.3g}"
        guide = f", guide rods (mu_g c_t {h['guide_friction']:.3g})" if h["guide"] == "rod" else ""
        text = f"hinge friction ([hinges]): {h['bearing']} bearings, {pins}{guide}"
        if h["friction_torque_max"] is None:
            return text + "; no scenario with Coulomb friction"
        dyn = self.problem.dynamics
        other = dyn.coulomb_relative if dyn is not None else 0.0
        return (
            f"{text}; T_f {h['friction_torque_min']:.4g}..{h['friction_torque_max']:.4g} N*m between the terminals "
            f"over the q visited (H up to {h['hysteresis_max']:.4g} N at the sling)"
            + (f", plus coulomb_relative {other:.4g} N*m" if other else "")
        )

    @property
    def policy(self) -> str:
        """``[verification] limits`` of the problem: "fail" or "warn".

        Examples
        --------
        >>> sim.policy  # doctest: +SKIP
        'fail'
        """
        return limit_policy(self.problem)

    @property
    def failed(self) -> list:
        """The scenarios a limit reached fails (:func:`failing_limits`), by name.

        Examples
        --------
        >>> sim.failed  # doctest: +SKIP
        []
        """
        return [r.scenario.name for r in self.results if failing_limits(r.metrics, self.policy)]

    @property
    def warned(self) -> list:
        """The scenarios that reached a limit that is only a warning, by name.

        Examples
        --------
        >>> sim.warned  # doctest: +SKIP
        []
        """
        return [r.scenario.name for r in self.results if warned_limits(r.metrics, self.policy)]

    @property
    def passed(self) -> bool:
        """No scenario failed by a limit reached (under ``[verification] limits``).

        Examples
        --------
        >>> sim.passed  # doctest: +SKIP
        True
        """
        return not self.failed

    def __repr__(self) -> str:
        worst = max(self.results, key=lambda r: r.metrics["max_force_error"], default=None)
        tail = (
            f"; worst max |F - F_ref| {worst.metrics['max_force_error']:.4g} N ({worst.scenario.name})" if worst else ""
        )
        return (
            f"<Simulation {self.problem.name}: {'passed' if self.passed else 'FAILED: LIMIT reached'}"
            f"{'' if not self.warned else ' (limits warned)'}; "
            f"{len(self.results)} scenarios{tail}>"
        )

    def to_pandas(self, what: str = "series"):
        """The simulation as a table.

        Parameters
        ----------
        what : {"series", "metrics"}
            ``"series"``: every scenario's time series in one long DataFrame (columns scenario, t and the
            series, SI); ``"metrics"``: one row per scenario, the JSON metrics (SI).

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
        >>> sim.to_pandas("metrics").loc["fixed_end", "max_force_error"]  # doctest: +SKIP
        0.5
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def series():
            frames = [r.to_pandas().reset_index().assign(scenario=r.scenario.name) for r in self.results]
            return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

        def metrics():
            rows = [{k: v for k, v in s.items() if k != "grid"} for s in self.to_json()["scenarios"]]
            return pd.DataFrame(rows).set_index("name") if rows else pd.DataFrame()

        return pick_frame(what, {"series": series, "metrics": metrics})

    def plot(self) -> dict:
        """One figure per scenario, by scenario name.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            Force, angle and input speed over time (the excitation grid: its error and phase lag);
            figures of their own (not pyplot's).

        Examples
        --------
        >>> list(sim.plot())  # doctest: +SKIP
        ['fixed_end']
        """
        return {r.scenario.name: r.plot(self.problem) for r in self.results}

    def limits_text(self, warned: bool = False) -> str:
        """ "LIMIT reached in <scenario> (<limits>), ..." for the scenarios a limit fails (``warned``: those
        it only warns of), each with those limits; "" when there are none.

        Parameters
        ----------
        warned : bool
            The limits only warned of, instead of those that fail.

        Returns
        -------
        str
            The text, or "".

        Examples
        --------
        >>> sim.limits_text()  # doctest: +SKIP
        ''
        """
        which = warned_limits if warned else failing_limits
        found = [(r.scenario.name, which(r.metrics, self.policy)) for r in self.results]
        found = [(name, limits) for name, limits in found if limits]
        if not found:
            return ""
        return "LIMIT reached in " + ", ".join(f"{name} ({', '.join(limits)})" for name, limits in found)

    def summary(self) -> str:
        """The verdict in words (the text of the Result line): the scenarios a limit reached fails, then
        those it only warns of.

        Returns
        -------
        str
            One line.

        Examples
        --------
        >>> sim.summary()  # doctest: +SKIP
        'every scenario within the control window and the drive\'s limits'
        """
        if self.failed:
            text = "FAILED: " + self.limits_text() + " (see the notes above)"
        else:
            text = "every scenario within the control window and the drive's limits"
        if self.warned:
            text += ("; warning: " if self.failed else " but for warnings: ") + self.limits_text(warned=True)
            text += ' ([verification] limits = "warn")'
        bands = self._bands_text()
        if bands:
            text += "; bands: " + bands
        return text

    def report(self, result: bool = True) -> str:
        """The table of the scenarios, their notes and (``result``) the Result line.

        Parameters
        ----------
        result : bool
            End with the Result line.

        Returns
        -------
        str
            Text whose table is Markdown (forces N, angles deg).

        Examples
        --------
        >>> print(sim.report())  # doctest: +SKIP
        synth simulate: liu2018_example ...
        """

        rows = []
        for r in self.results:
            m = r.metrics
            rows.append(
                [
                    r.scenario.name,
                    r.scenario.kind,
                    fmt(m["max_force_error"], "N"),
                    fmt(m["rms_force_error"], "N"),
                    fmt(m["steady_state_error"], "N"),
                    fmt(m["peak_q"], "rad"),
                    fmt(m["peak_motor_speed"], "rad/s") if m.get("peak_motor_speed") is not None else "-",
                    "-"
                    if m["natural_frequency_hz"] is None
                    else f"{m['natural_frequency_hz']:.4g} / {m['analytic_natural_frequency_hz']:.4g} Hz",
                    "-"
                    if m["damping_ratio"] is None
                    else f"{m['damping_ratio']:.4g} / {m['analytic_damping_ratio']:.4g}",
                    "ok"
                    if not m.get("limits_reached")
                    else ("LIMIT" if failing_limits(m, self.policy) else "LIMIT (warn)"),
                ]
            )
        lines = [
            f"synth simulate: {self.problem.name}",
            "units: forces N, angles deg, speeds rad/s at the LSM input; after each scenario's transient",
            "",
            table(
                [
                    "scenario",
                    "kind",
                    "max |F-F_ref|",
                    "RMS",
                    "steady state",
                    "peak |q|",
                    "peak speed",
                    "f_n sim / analytic",
                    "xi sim / analytic",
                    "limits",
                ],
                rows,
            ),
        ]
        for r in self.results:
            notes = r.metrics.get("notes")
            if notes:
                lines.append(f"{r.scenario.name}: {notes}")
        hinges = self._hinges_text()
        if hinges:
            lines.append(hinges)
        bands = self.bands()
        if bands and self.posterior is not None:
            span = lambda b, u: "-" if b is None else f"{fmt(b[0], u, 4)} .. {fmt(b[1], u, 4)}"  # noqa: E731
            rows = [
                [
                    name,
                    span(b["max_force_error"], "N"),
                    span(b["peak_q"], "rad"),
                    span(b["peak_motor_torque"], "N*m"),
                    (
                        ", ".join(b["limits_reached_band"]["adverse"])
                        if self.linear is not None
                        else ", ".join(f"{x} {n}" for x, n in b["samples_reaching"].items())
                    )
                    or "none",
                ]
                for name, b in bands.items()
            ]
            reaching = "limits reached at the adverse end" if self.linear is not None else "samples reaching a limit"
            lines += [
                "",
                f"bands: {self.describe_bands()}:",
                table(["scenario", "max |F-F_ref|", "peak |q|", "peak torque", reaching], rows),
            ]
            poor = [
                f"{r.scenario.name} ({', '.join(x)})" for j, r in enumerate(self.results) if (x := self.saturated(j))
            ]
            if poor:
                lines.append(
                    "a limit reached (the response saturates, not linear in the parameters): "
                    + ", ".join(poor)
                    + "; their first-order bands are the least sure (band_method='samples' checks them)"
                )
        if result:
            lines.append("Result: " + self.summary())
        return "\n".join(lines)


def analytic_recovery(
    design: Design, problem: Problem, mass: float = 0.0, dynamics: Dynamics | None = None
) -> tuple[float, float]:
    """omega_n = sqrt(K_t / J2), xi = (mu2 + mu3) / (2 sqrt(K_t J2)), K_t = R K_ACFS(0) (Eq. 56), of the
    problem's [dynamics] (or ``dynamics``: a parameter sample's)."""
    dyn = problem.dynamics if dynamics is None else dynamics
    if dyn is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section for J2, mu2 and mu3", "nothing")
    k_t = float(mechanism.torsional_stiffness_at_zero(design))
    j = dyn.J2 + mass * design.R**2
    if k_t <= 0:
        return float("nan"), float("nan")
    return math.sqrt(k_t / j), (dyn.mu2 + dyn.mu3) / (2 * math.sqrt(k_t * j))


class Simulator:
    """Runs scenarios of one problem and design through the compiled plants (built once per structure).

    ``controller`` overrides the problem's [controller] (tuning): the controller is a parameter of the
    compiled step, so changing it compiles nothing. ``dynamics`` overrides the problem's [dynamics] (a
    parameter sample of ``[uncertainty]``, :mod:`synth.dynamics.posterior`): its values are parameters of
    the same compiled step too.
    """

    def __init__(self, problem: Problem, design: Design, controller=None, dynamics: Dynamics | None = None):
        dyn = problem.dynamics if dynamics is None else dynamics
        if dyn is None:
            raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section to simulate", "nothing")
        rate, what = fastest_rate(dyn)
        # RK4 needs rate * h well below 2.8: at most 1 for the file's values, 2 for a parameter sample (stable,
        # with the accuracy of a step twice as long) so that a band's tail runs on the file's compiled plant
        limit = 1.0 if dynamics is None else SAMPLE_RATE_LIMIT
        if rate * dyn.servo_period / dyn.substeps > limit:
            need = int(np.ceil(rate * dyn.servo_period / limit))
            raise ProblemError(
                problem.path,
                "dynamics.substeps",
                f"at least {need} substeps for {what} = {rate:.4g} 1/s",
                str(dyn.substeps),
            )
        self.problem, self.design = problem, design
        self._dynamics: Dynamics = dyn
        self.controller = controller or problem.controller
        self._memo: dict = {}  # parameter vectors and initial states: the same for every cell of a grid
        #: fit the self-recovery's damped oscillation (natural_frequency_hz, damping_ratio); a parameter
        #: sample's run skips it (no band uses it: :func:`sample_simulators`)
        self.fit_recovery = True
        #: the hinges' friction numbers ([hinges]; None without): the relative pair's T_f(q) (synth.dynamics.plant)
        self.hinges: HingeFriction | None = hinge_friction_of(problem)

    @property
    def hinge_friction_on(self) -> bool:
        """The hinges add friction (a [hinges] bearing other than "ideal", or a guide rod); the cam's rollers and
        guides by the same rule (a coefficient of its design above 0, :func:`synth.model.mechanism.has_friction`)."""
        h = self.hinges
        if mechanism.is_cam(self.design):
            return mechanism.has_friction(self.design)
        return h is not None and (h.pin_friction > 0 or h.guide_friction > 0)

    @property
    def dynamics(self) -> Dynamics:
        """The problem's [dynamics], or the one given instead (``__init__`` refuses a problem without one)."""
        return self._dynamics

    def plant(self, mode: str, coulomb: bool) -> Plant:
        dyn = self.dynamics
        return plant_for(self.design, Structure.of(dyn, mode, coulomb, self.hinge_friction_on), jit=dyn.jit)

    def parameters(self, q_st: float, **kw) -> np.ndarray:
        """The compiled step's parameter vector for this problem's dynamics and controller."""
        key = ("p", q_st, tuple(sorted(kw.items())))
        if key not in self._memo:
            h = self.hinges
            if h is not None:
                kw = dict(kw, pin_friction=h.pin_friction, guide_friction=h.guide_friction)
            self._memo[key] = parameters(self.dynamics, self.controller, q_st, **kw)
        return self._memo[key].copy()

    def _initial_state(self, plant: Plant, params: np.ndarray, q0: float, **kw) -> np.ndarray:
        key = ("x0", id(plant), params.tobytes(), q0, tuple(sorted(kw.items())))
        if key not in self._memo:
            self._memo[key] = (plant, plant.initial_state(params, q0, **kw))  # the plant kept: its id stays unique
        return self._memo[key][1].copy()

    def run(self, sc: Scenario, workers: int | None = None) -> ScenarioResult:
        """One scenario; an excitation grid's cells on ``workers`` threads (default :func:`grid_workers`;
        1 runs them one by one, with the same numbers)."""
        if sc.kind == "excitation_grid":
            return self._grid(sc, workers)
        return self._run(sc)

    def _setpoint(self, sc: Scenario) -> float:
        if sc.setpoint is not None:
            return sc.setpoint
        if sc.kind == "payload":
            return scn.payload_setpoint(sc)
        return self.problem.requirements.rated_force

    def _run(
        self, sc: Scenario, amplitude=None, frequency=None, duration=None, settle=None, motion=None
    ) -> ScenarioResult:
        """One run of ``sc``; ``motion``: the end's (x, v, a) at the n + 1 times k T, when the caller has them."""
        dyn, d = self.dynamics, self.design
        T = dyn.servo_period
        duration = sc.duration if duration is None else duration
        settle = sc.settle if settle is None else settle
        n = scn.run_steps(duration, T)
        t = np.arange(n) * T
        f_ref = self._setpoint(sc)
        q_st = mechanism.pretwist_for_force(d, f_ref)  # the pre-twist set for the force (Fig. 10, section 2.3.2)
        mode = "prescribed" if sc.kind in scn.PRESCRIBED else "free"
        plant = self.plant(mode, sc.coulomb)
        rng = np.random.default_rng(sc.seed)
        noise = dyn.sensor_noise * rng.standard_normal(n)
        u = np.zeros((N_INPUTS, n))
        u[6] = f_ref
        u[7] = noise
        enabled = bool(sc.controller and self.controller.enabled)
        mass, kg, cg = 0.0, 0.0, 0.0
        if mode == "prescribed":
            x, v, a = scn.end_motion(sc, np.append(t, n * T), amplitude, frequency) if motion is None else motion
            th, w, al = x / d.R, v / d.R, a / d.R
            u[0], u[1], u[2], u[3], u[4] = th[:-1], w[:-1], al[:-1], th[1:], w[1:]
            params = self.parameters(q_st, enabled=enabled)
            x0 = self._initial_state(plant, params, sc.initial_q, f_ref=f_ref)
        elif sc.kind == "impulse":  # the brake holds the input terminal (Eq. 54-59: theta1 fixed)
            u[5] = f_ref
            params = self.parameters(q_st, enabled=enabled, brake=not enabled)
            x0 = self._initial_state(plant, params, sc.initial_q, omega2=-d.R * sc.impulse / dyn.J2, f_ref=f_ref)
        else:  # payload on the ground, optionally walking
            mass, kg, cg = sc.mass, scn.GROUND_STIFFNESS, scn.GROUND_DAMPING
            u[5] = mass * scn.G0 - scn.external_force(sc, t)
            y0 = -(mass * scn.G0 - f_ref) / kg
            params = self.parameters(q_st, mass=mass, enabled=enabled, ground_stiffness=kg, ground_damping=cg)
            x0 = self._initial_state(plant, params, sc.initial_q, theta2=y0 / d.R, f_ref=f_ref)
        out = plant.simulate(x0, u, params)
        out["reference"] = np.full(n, f_ref)
        return ScenarioResult(sc, t, out, self._metrics(sc, t, out, f_ref, settle, mass))

    def _metrics(self, sc, t, out, f_ref, settle, mass) -> dict:
        dyn, req = self.dynamics, self.problem.requirements
        force = out["lsm_force"] if sc.kind == "impulse" else out["force"]
        err = force - f_ref
        after = t >= settle
        tail = t >= t[0] + 0.8 * (t[-1] - t[0])
        peak_q = float(np.max(np.abs(out["q"])))
        speed, torque = float(np.max(np.abs(out["omega1"]))), float(np.max(np.abs(out["motor_torque"])))
        m = {
            "max_force_error": float(np.max(np.abs(err[after]))),
            "rms_force_error": float(np.sqrt(np.mean(err[after] ** 2))),
            "steady_state_error": float(np.mean(np.abs(err[tail]))),
            "peak_q": peak_q,
            "natural_frequency_hz": None,
            "damping_ratio": None,
            "analytic_natural_frequency_hz": None,
            "analytic_damping_ratio": None,
            "control_window": req.control_window,
            "peak_motor_speed": speed,
            "speed_limit": dyn.speed_limit,
            "peak_motor_torque": torque,
            "torque_limit": dyn.torque_limit,
            "setpoint": f_ref,
            "duration": float(t[-1] + dyn.servo_period),
            "settle": settle,
            "coulomb_friction": bool(
                sc.coulomb
                and (dyn.coulomb_input or dyn.coulomb_output or dyn.coulomb_relative or self.hinge_friction_on)
            ),
            "controller": bool(sc.controller and self.controller.enabled),
            "finite": bool(np.all(np.isfinite(force))),
        }
        m.update(self._hinge_metrics(sc, out["q"]))
        notes, reached = [], []
        if peak_q > req.control_window:
            reached.append("control window")
            notes.append(f"|q| reached {math.degrees(peak_q):.3g} deg, beyond the control window")
        lobes = lobe_limit(self.design)  # a cam's +-q_H (its lift is defined over the stroke only), None: the springs'
        m["lobe_limit"] = lobes
        m["beyond_lobes"] = None if lobes is None else bool(peak_q > lobes)
        if lobes is not None and peak_q > lobes:
            notes.append(lobes_note(peak_q, lobes))
        if speed >= dyn.speed_limit * (1 - 1e-9):
            reached.append("speed limit")
            notes.append("the drive reached its speed limit")
        if torque >= dyn.torque_limit * (1 - 1e-9):
            reached.append("torque limit")
            notes.append("the drive reached its torque limit")
        if not m["finite"]:
            reached.append("diverged")
            notes.append("the response diverged")
        m["limits_reached"] = reached
        m["within_limits"] = not reached
        if sc.kind == "impulse":
            wn, xi = analytic_recovery(self.design, self.problem, dynamics=dyn)
            m["analytic_natural_frequency_hz"], m["analytic_damping_ratio"] = wn / (2 * math.pi), xi
            try:
                if self.fit_recovery:
                    wn_s, xi_s = damped_oscillation(t, out["theta2"])
                    m["natural_frequency_hz"], m["damping_ratio"] = wn_s / (2 * math.pi), xi_s
            except ValueError as err_:
                notes.append(f"no natural frequency: {err_}")
        if sc.kind == "payload":
            m["gravity_error_max"] = m["max_force_error"] / mass
            m["gravity_target"] = sc.gravity_target
        m["notes"] = "; ".join(notes)
        return m

    def _hinge_metrics(self, sc: Scenario, q: np.ndarray) -> dict:
        """The hinge friction a run used: hinge_bearing (None without [hinges]) and, over the q it visited,
        hinge_friction_torque_min / _max (T_f, N*m; 0 where the run had no Coulomb friction) and
        hinge_hysteresis_max (H = T_f / R, N)."""
        h = self.hinges
        keys = ("hinge_friction_torque_min", "hinge_friction_torque_max", "hinge_hysteresis_max")
        cam = mechanism.is_cam(self.design) and self.hinge_friction_on  # the cam's rollers and guides
        if h is None and not cam:
            return {"hinge_bearing": None, **dict.fromkeys(keys)}
        bearing = h.bearing if h is not None else "cam rollers"
        q = np.asarray(q, float)
        q = q[np.isfinite(q)]
        if not (sc.coulomb and self.hinge_friction_on) or q.size == 0:
            return {"hinge_bearing": bearing, **dict.fromkeys(keys, 0.0)}
        # q moves continuously: T_f over the interval it swept (a fixed grid: one compiled map)
        grid = np.linspace(float(np.min(q)), float(np.max(q)), HINGE_GRID)
        hyst = hysteresis_curve(self.design, grid, *((h.pin_friction, h.guide_friction) if h is not None else (0, 0)))
        R = self.design.R
        return {
            "hinge_bearing": bearing,
            "hinge_friction_torque_min": float(np.min(hyst)) * R,
            "hinge_friction_torque_max": float(np.max(hyst)) * R,
            "hinge_hysteresis_max": float(np.max(hyst)),
        }

    def cell(self, sc: Scenario, frequency: float, amplitude: float, result: bool = False):
        """One cell of an excitation grid: a sine of the sling-end velocity (Fig. 26-28).

        ``sc.settle_cycles`` periods are discarded, ``sc.cycles`` analysed. Returns the cell's dict
        (force_error_max, force_error_amplitude of the first harmonic, phase_lag_deg, peak_q,
        within_limits), and the ScenarioResult too when ``result``.

        The phase lag is how far the first harmonic of the force error lags the end's velocity, in
        0-360 deg (Fig. 28), with the velocity counted positive when the end moves toward the reel
        (the sling shortens, a payload rises) and the error F - F_ref. With this sign the lag grows
        with frequency through the crossover as Fig. 28's does; the open LSM alone (input held)
        gives 180 deg from its damping and 270 deg from its stiffness.
        """
        f, a = frequency, amplitude
        r, v = self._cell_run(sc, f, a)
        # the cycles after the settling ones: t increases, so the times t >= settle are a tail (a slice, no copies)
        t, i0 = r.t, int(np.searchsorted(r.t, sc.settle_cycles / f - 1e-12))
        err = r.series["force"][i0:] - r.series["reference"][i0:]
        e1, v1 = first_harmonic(t[i0:], err, f), first_harmonic(t[i0:], v[i0:], f)
        lag = (math.degrees(np.angle(v1) - np.angle(e1))) % 360.0
        out = {
            "frequency_hz": f,
            "amplitude": a,
            "force_error_max": r.metrics["max_force_error"],
            "force_error_amplitude": float(abs(e1)),
            "phase_lag_deg": float(lag),
            "peak_q": r.metrics["peak_q"],
            "within_limits": r.metrics["within_limits"],
        }
        return (out, r) if result else out

    def _cell_run(self, sc: Scenario, frequency: float, amplitude: float) -> tuple[ScenarioResult, np.ndarray]:
        """A cell's run and the end's velocity at its times (m/s; the motion is computed once for both)."""
        f, sc = frequency, replace(sc, kind="excitation_grid")
        T = self.dynamics.servo_period
        duration = (sc.settle_cycles + sc.cycles) / f
        n = scn.run_steps(duration, T)
        motion = scn.end_motion(sc, np.append(np.arange(n) * T, n * T), amplitude, f)
        r = self._run(sc, amplitude, f, duration, sc.settle_cycles / f, motion)
        return r, motion[1][:n]

    def cell_error(self, sc: Scenario, frequency: float, amplitude: float) -> dict:
        """A cell's force_error_max alone (the same run and number as :meth:`cell`, without the harmonic
        analysis), with the drive torque it took: peak_motor_torque (max |tau|) and motor_torque_step
        (the largest change of tau between two servo periods). For fits that simulate many cells."""
        r = self._cell_run(sc, frequency, amplitude)[0]
        tau = np.asarray(r.series["motor_torque"], float)
        return {
            "force_error_max": r.metrics["max_force_error"],
            "peak_motor_torque": float(np.max(np.abs(tau))),
            "motor_torque_step": float(np.max(np.abs(np.diff(tau)))) if len(tau) > 1 else 0.0,
        }

    def _cells(self, sc: Scenario, keys: list, workers: int | None = None) -> tuple[list, ScenarioResult]:
        """The cells ``keys`` ((frequency, amplitude) pairs) of the excitation grid ``sc``: each cell's
        dict (:meth:`cell`) with its run's metrics, in the order of ``keys``, and the last cell's
        ScenarioResult (the one whose time series the grid keeps).

        The cells run on ``workers`` threads (default :func:`grid_workers`): the compiled loop runs
        without the GIL and each cell is independent (its own noise from the scenario's seed), so the
        numbers are those of the cells run one by one. The plant is built first, here, so it is built once."""
        workers = grid_workers() if workers is None else max(1, int(workers))
        self.plant("prescribed", sc.coulomb)
        last: list[ScenarioResult] = []

        def run(i):
            c, r = self.cell(sc, *keys[i], result=True)
            if i == len(keys) - 1:
                last.append(r)
            return c, r.metrics

        if workers < 2 or len(keys) < 2:
            ran = [run(i) for i in range(len(keys))]
        else:
            longest_first = sorted(range(len(keys)), key=lambda i: keys[i][0])  # low frequencies run longest
            pool = ThreadPoolExecutor(min(workers, len(keys)))
            try:
                done = dict(zip(longest_first, pool.map(run, longest_first), strict=True))
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            ran = [done[i] for i in range(len(keys))]
        return ran, last[0]

    def grid_run(self, sc: Scenario, workers: int | None = None) -> tuple[ScenarioResult, list]:
        """An excitation grid (:meth:`run`) and its cells' (cell dict, run metrics), in the order of
        :func:`grid_keys`."""
        keys = grid_keys(sc)
        ran, last = self._cells(sc, keys, workers)
        return grid_result(sc, keys, ran, last), ran

    def _grid(self, sc: Scenario, workers: int | None = None) -> ScenarioResult:
        return self.grid_run(sc, workers)[0]


def lobe_limit(design) -> float | None:
    """The |q| up to which a cam's lift is defined, rad: its half stroke q_H (:class:`synth.model.cam.CamDesign`
    ``stroke``: the lobes span +-q_H; past them :mod:`synth.model.cam` continues the last cubic, a surface the built cam
    does not have); None for the springs' LSM (its force law holds at any q)."""
    return float(design.stroke) if mechanism.is_cam(design) else None


def lobes_note(peak_q: float, lobes: float, where: str = "") -> str:
    """The note of a run whose |q| went past a cam's lobes (``peak_q`` and ``lobes`` in rad; ``where``: the cells of a
    grid that did, after the lobes)."""
    return (
        f"|q| reached {math.degrees(peak_q):.3g} deg, beyond the cam's lobes (+-{math.degrees(lobes):.3g} deg)"
        f"{where}: the model past them is not the cam's"
    )


def grid_keys(sc: Scenario) -> list:
    """The (frequency, amplitude) cells of an excitation grid, in the order its results keep."""
    keys = [(f, a) for f in sc.frequencies for a in sc.amplitudes]
    assert keys  # the validation refuses an excitation_grid without frequencies or amplitudes
    return keys


def grid_result(sc: Scenario, keys: list, ran: list, last: ScenarioResult) -> ScenarioResult:
    """The grid's result from its cells ``ran`` (each (cell dict, run metrics), in the order of ``keys``)
    and the last cell's run ``last`` (whose time series it keeps): its metrics over every cell."""
    cells = [c for c, _ in ran]
    reached: dict[str, list] = {}  # limit -> the cells (Hz, m/s) that reached it
    torques: list[tuple] = []  # each cell's (T_f min, T_f max, H max) over the q it visited
    for (f, a), (_, lm) in zip(keys, ran, strict=True):
        for x in lm["limits_reached"]:
            reached.setdefault(x, []).append((f, a))
        torques.append((lm["hinge_friction_torque_min"], lm["hinge_friction_torque_max"], lm["hinge_hysteresis_max"]))
    m = dict(last.metrics)
    if m["hinge_friction_torque_min"] is not None:  # over every cell
        m["hinge_friction_torque_min"] = min(x[0] for x in torques)
        m["hinge_friction_torque_max"] = max(x[1] for x in torques)
        m["hinge_hysteresis_max"] = max(x[2] for x in torques)
    m["limits_reached"] = [x for x in LIMITS if x in reached]
    notes = [
        f"{x} reached in {len(at)} of {len(cells)} cells (first at {at[0][0]:g} Hz, {at[0][1] * 1e3:.3g} mm/s)"
        for x, at in ((x, reached[x]) for x in m["limits_reached"])
    ]
    past = [((f, a), lm) for (f, a), (_, lm) in zip(keys, ran, strict=True) if lm.get("beyond_lobes")]
    if past:  # a cam's: |q| past its lobes in some cells (the worst named)
        worst = max(lm["peak_q"] for _, lm in past)
        (f0, a0), _ = past[0]
        where = f" in {len(past)} of {len(cells)} cells (first at {f0:g} Hz, {a0 * 1e3:.3g} mm/s)"
        notes.append(lobes_note(worst, past[0][1]["lobe_limit"], where))
    m["beyond_lobes"] = None if m.get("beyond_lobes") is None else bool(past)
    m["notes"] = "; ".join(notes)
    m["max_force_error"] = max(c["force_error_max"] for c in cells)
    m["rms_force_error"] = None
    m["steady_state_error"] = None
    m["peak_q"] = max(c["peak_q"] for c in cells)
    m["within_limits"] = all(c["within_limits"] for c in cells)
    assert m["within_limits"] == (not m["limits_reached"])  # one rule, cell by cell and for the grid
    return ScenarioResult(sc, last.t, last.series, m, tuple(cells))


#: The largest fastest-rate times substep of a parameter sample's run (the file's own values: 1).
SAMPLE_RATE_LIMIT = 2.0


def _metrics_only(r: ScenarioResult) -> ScenarioResult:
    """``r`` without its time series (a parameter sample keeps its metrics and grid cells only)."""
    return ScenarioResult(r.scenario, np.empty(0), {}, r.metrics, r.grid)


def sample_simulators(problem: Problem, design: Design, dynamics) -> list:
    """One :class:`Simulator` per parameter sample (``dynamics``: [dynamics] sets), without the self-recovery's
    fit (:attr:`Simulator.fit_recovery`: no band uses it); a sample the simulator refuses (too few substeps
    for its speed loop) is a ProblemError naming ``uncertainty.log_standard_errors``."""
    out = []
    for k, dyn in enumerate(dynamics):
        try:
            out.append(Simulator(problem, design, dynamics=dyn))
            out[-1].fit_recovery = False
        except ProblemError as err:
            raise ProblemError(
                problem.path,
                "uncertainty.log_standard_errors",
                f"parameter samples the simulation can run (sample {k + 1} of {len(dynamics)} needs "
                f"{err.expected} at {err.key}: a smaller spread, or more substeps)",
                err.found,
            ) from None
    return out


def _batch(
    problem: Problem, design: Design, sims, dynamics, cells=None, workers: int | None = None, pairs=None
) -> dict:
    """The runs of ``sims`` for every [dynamics] of ``dynamics`` as one batch on ``workers`` threads (default
    :func:`grid_workers`), the longest first: (sample, scenario, cell or None) -> the run's metrics-only
    ScenarioResult, or for a grid's cell (cell dict, metrics-only ScenarioResult). ``cells``: per scenario
    index of an excitation grid, the indices of the cells to run (default: all); ``pairs``: the (sample,
    scenario, cell or None) runs among those to run (default: all of them).

    Every sample of a structure shares its compiled plant (its values are the step's parameter vector),
    built here before the threads start, and the compiled loop runs without the GIL, as the grid's cells do
    (:meth:`Simulator._cells`). Each run's noise comes from its scenario's seed, the same for every sample."""
    sims = tuple(sims)
    cells = {} if cells is None else cells
    simulators = sample_simulators(problem, design, dynamics)
    workers = grid_workers() if workers is None else max(1, int(workers))
    period = problem.dynamics.servo_period if problem.dynamics is not None else 1e-3
    tasks: list[tuple[int, int, int, int | None]] = []  # (servo periods, sample, scenario, cell or None)
    keys = {}
    for j, sc in enumerate(sims):
        mode = "prescribed" if sc.kind in scn.PRESCRIBED else "free"
        for sim in simulators:
            sim.plant(mode, sc.coulomb)  # compiled once per structure, here, not by two threads at once
        if sc.kind == "excitation_grid":
            keys[j] = grid_keys(sc)
            for i in cells.get(j, range(len(keys[j]))):
                steps = scn.run_steps((sc.settle_cycles + sc.cycles) / keys[j][i][0], period)
                tasks += [(steps, k, j, i) for k in range(len(simulators))]
        else:
            tasks += [(scn.run_steps(sc.duration, period), k, j, None) for k in range(len(simulators))]
    if pairs is not None:
        tasks = [t for t in tasks if t[1:] in pairs]

    def run(task):
        _, k, j, i = task
        sim, sc = simulators[k], sims[j]
        if i is None:
            return _metrics_only(sim.run(sc, workers=1))
        c, r = sim.cell(sc, *keys[j][i], result=True)
        return c, _metrics_only(r)

    order = sorted(range(len(tasks)), key=lambda t: -tasks[t][0])
    if workers < 2 or len(tasks) < 2:
        done = {t: run(tasks[t]) for t in order}
    else:
        pool = ThreadPoolExecutor(min(workers, len(tasks)))
        try:
            done = dict(zip(order, pool.map(run, [tasks[t] for t in order]), strict=True))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return {tasks[t][1:]: done[t] for t in range(len(tasks))}


def run_samples(problem: Problem, design: Design, sims, dynamics, workers: int | None = None) -> tuple:
    """Every scenario of ``sims`` for every [dynamics] of ``dynamics`` (the parameter samples of
    :mod:`synth.dynamics.posterior`), as one batch.

    The runs (a scenario's, or each cell of an excitation grid) of all samples go to ``workers`` threads
    (default :func:`grid_workers`), the longest first: every sample of a structure shares its compiled
    plant (its values are the step's parameter vector), built here before the threads start, and the
    compiled loop runs without the GIL, as the grid's cells do (:meth:`Simulator._cells`). Each run's noise
    comes from its scenario's seed, the same for every sample. Returns per sample a tuple of
    ScenarioResult in the order of ``sims``: metrics and grid cells, no time series.
    """
    sims = tuple(sims)
    done = _batch(problem, design, sims, dynamics, workers=workers)
    out = []
    for k in range(len(dynamics)):
        results = []
        for j, sc in enumerate(sims):
            if sc.kind != "excitation_grid":
                results.append(done[(k, j, None)])
                continue
            keys = grid_keys(sc)
            cells = [done[(k, j, i)] for i in range(len(keys))]
            results.append(grid_result(sc, keys, [(c, r.metrics) for c, r in cells], cells[-1][1]))
        out.append(tuple(results))
    return tuple(out)


#: A grid's cell more than this share below the grid's largest figure is never run along the axes of a
#: linearised band (:func:`band_cells`): it would have to rise by more than 40 % of its value to decide the
#: grid's figure, a change no first-order band describes.
CONTENTION = 0.3


def _ratio(value, limit) -> float:
    """value / limit, NaN for a non-finite value (read as reached)."""
    v = float(value)
    return v / limit if math.isfinite(v) and limit > 0 else math.nan


def peaks(result: ScenarioResult, dyn: Dynamics, window: float, ran=None) -> dict:
    """How near a run came to each limit of :data:`LIMITS`: peak |q| / control window, peak drive speed / speed
    limit, peak drive torque / torque limit (the largest over a grid's cells ``ran``, its (cell dict, run
    metrics)), and whether the force stayed finite."""
    runs = [result.metrics] if ran is None else [m for _, m in ran]
    out = {}
    for kind, key, limit in (
        ("control window", "peak_q", window),
        ("speed limit", "peak_motor_speed", dyn.speed_limit),
        ("torque limit", "peak_motor_torque", dyn.torque_limit),
    ):
        ratios = [_ratio(m[key], limit) for m in runs]
        out[kind] = math.nan if any(math.isnan(r) for r in ratios) else max(ratios)
    out["finite"] = all(bool(m["finite"]) for m in runs)
    return out


def cell_figures(ran: list, dyn: Dynamics) -> dict:
    """Per figure a grid's band depends on, each cell's value (``ran``: (cell dict, run metrics) per cell):
    force_error_max and peak_q, and for a drive limit no cell reaches (a reached one stays reached, see
    :meth:`Simulation.limit_ends`) the peak speed or torque over it. NaN for a diverged cell."""
    out = {key: [float(c[key]) for c, _ in ran] for key in ("force_error_max", "peak_q")}
    for key, limit in (("peak_motor_speed", dyn.speed_limit), ("peak_motor_torque", dyn.torque_limit)):
        ratios = [_ratio(m[key], limit) for _, m in ran]
        if not any(math.isnan(r) or r >= 1 - 1e-9 for r in ratios):
            out[key] = ratios
    return out


def band_cells(ran: list, dyn: Dynamics, along: dict | None = None, percentiles=(5.0, 95.0)) -> list:
    """The cells of an excitation grid (its nominal ``ran``: (cell dict, run metrics) in the order of
    :func:`grid_keys`) that a linearised band runs along the axes, so that the band of each of the grid's
    figures (:func:`cell_figures`), the largest over its cells, is that of the largest.

    To first order the largest's band is that of the cell at the largest; cells near it may overtake it
    within the band. So, without ``along``: the cell at the largest of each figure (and any that diverged).
    With ``along`` (cell index -> the (cell dict, run metrics) of that cell's runs along the axes, for those
    cells): besides them, for the force error and peak q each cell within twice the largest's half-width of
    it (as far as a cell with the same spread can come), but none more than :data:`CONTENTION` below it;
    for a drive's peak, which counts only where it reaches the limit, each cell within twice that of the
    limit. (Near-ties matter: liu2018_physical's peak q is 0.0332 rad at 0.5 Hz and 17.3 mm/s and within
    0.0013 rad of it in the other four cells at 0.5 Hz; the largest cell's band alone is about a sixth as
    wide as the grid's, with those cells or by the samples.)"""
    figures = cell_figures(ran, dyn)
    chosen = {i for i, (_, m) in enumerate(ran) if not m["finite"]}
    for key, values in figures.items():
        finite = [v for v in values if not math.isnan(v)]
        if not finite:
            continue
        top = max(finite)
        at = values.index(top)
        chosen.add(at)
        if along is None or at not in along:
            continue
        runs = cell_figures([ran[at]] + list(along[at]), dyn).get(key)
        if runs is None:
            continue  # the limit is reached along an axis: reached in the band's adverse end anyway
        band = linear_band(runs[0], runs[1:], percentiles, "<=")
        reach = 2 * (band[1] - top) if band is not None and math.isfinite(band[1]) else math.inf
        # a drive's figure is its peak over the limit: it decides only where it reaches 1
        floor = 1 - reach if key.startswith("peak_motor") else max(top - reach, (1 - CONTENTION) * top)
        chosen |= {i for i, v in enumerate(values) if math.isnan(v) or (v >= floor and v > 0)}
    return sorted(chosen)


@dataclass(frozen=True, repr=False)
class LinearRuns:
    """The runs of a linearised band (:mod:`synth.dynamics.posterior`): each scenario one standard deviation
    along each principal axis of ``[uncertainty]``.

    Attributes
    ----------
    logs : ln(value / centre) of each axis's point, axes x parameters
    results : per axis, its results in the order of :attr:`Simulation.results` (metrics and grid cells, no
        time series; a grid's cells not run along the axes keep the nominal's)
    peaks : per run (the nominal first, then each axis), per scenario :func:`peaks`
    cells : per excitation grid's name, the indices of its cells run along the axes (:func:`band_cells`)
    refined : requirement name -> its band simulated at the band's ends along its gradient (:func:`refine`)
    """

    logs: np.ndarray
    results: tuple
    peaks: tuple
    cells: dict
    refined: dict = field(default_factory=dict)

    @property
    def axes(self) -> int:
        """How many principal axes were run."""
        return len(self.results)


def run_directions(problem: Problem, design: Design, sims, nominal: tuple, ran: dict, post: Posterior, workers=None):
    """The runs of a linearised band (:class:`LinearRuns`) of ``sims`` about their ``nominal`` results (``ran``:
    per grid scenario index, the nominal's cells as :meth:`Simulator.grid_run` gives them): every scenario
    along every axis of ``post``, but only the cells of a grid that can decide it (:func:`band_cells`: first
    the cells at its largest figures, with the other scenarios, then those within their reach), each stage
    one batch on the cores (:func:`_batch`)."""
    sims = tuple(sims)
    logs, dynamics = post.directions()
    centre, window, pct = post.centre, problem.requirements.control_window, post.percentiles
    grids = [j for j, sc in enumerate(sims) if sc.kind == "excitation_grid"]
    first = {j: band_cells(ran[j], centre) for j in grids}
    done = _batch(problem, design, sims, dynamics, cells=first, workers=workers)
    chosen = {}
    for j in grids:
        along = {i: [done[(k, j, i)] for k in range(len(dynamics))] for i in first[j]}
        along = {i: [(c, r.metrics) for c, r in runs] for i, runs in along.items()}
        chosen[j] = band_cells(ran[j], centre, along, pct)
    more = {j: [i for i in chosen[j] if i not in first[j]] for j in grids}
    if any(more.values()):
        grid_only = tuple(sims[j] for j in grids)
        extra = _batch(problem, design, grid_only, dynamics, cells={n: more[j] for n, j in enumerate(grids)})
        done.update({(k, grids[n], i): v for (k, n, i), v in extra.items()})
    runs = [tuple(peaks(r, centre, window, ran.get(j)) for j, r in enumerate(nominal))]
    results = []
    for k, dyn in enumerate(dynamics):
        out, top = [], []
        for j, sc in enumerate(sims):
            r, cells = _assembled(sc, done, k, j, ran.get(j), chosen.get(j))
            out.append(r)
            top.append(peaks(r, dyn, window, cells))
        results.append(tuple(out))
        runs.append(tuple(top))
    names = {sims[j].name: tuple(c) for j, c in chosen.items()}
    return LinearRuns(logs, tuple(results), tuple(runs), names)


def _assembled(sc: Scenario, done: dict, k: int, j: int, ran, chosen) -> tuple:
    """Scenario ``j``'s result of run ``k`` of a batch ``done`` (:func:`_batch`), and for a grid its cells
    ((cell dict, run metrics)): the nominal's ``ran`` but for the ``chosen`` cells, which were run."""
    if sc.kind != "excitation_grid":
        return done[(k, j, None)], None
    keys = grid_keys(sc)
    cells = list(ran)  # the nominal's, but for the cells run
    last = ScenarioResult(sc, np.empty(0), {}, cells[-1][1])
    for i in chosen:
        c, r = done[(k, j, i)]
        cells[i] = (c, r.metrics)
        last = r if i == len(keys) - 1 else last
    return grid_result(sc, keys, cells, last), cells


def refine(problem: Problem, design: Design, sim: Simulation, ran: dict, ver, workers=None) -> dict:
    """The requirements of a linearised band that come near their limit, each simulated at the ends of its band.

    A requirement (:func:`simulation_checks`, but ``limits_reached``) whose limit lies within its linear band
    widened by its half-width on either side (where the band's curvature could move the verdict) is run at
    the band's two ends along its gradient: x = z_p F u, u the unit vector of its changes along the axes
    (the gradient in the whitened logs), for z_p the band's two normal quantiles (the points
    Sigma g / sqrt(g^T Sigma g) times z_p of the posterior); a grid there in the :data:`REFINED_CELLS` of
    its cells run along the axes whose figure the axes' runs put highest at that point (and the nominal's
    highest), the others keeping their nominal figures. Where the response is monotone along the
    gradient (the low end's value <= the nominal <= the high end's) the simulated values are the band's
    ends: the same as the linear ends for a response linear in the logs, and the response's own where it
    curves along the gradient. Where it is not (a jump, as a drive that leaves its torque limit makes), the
    band is the hull of the linear band and the two values, and ``monotone`` is False. All of them are one
    batch on the cores (a grid's runs in the cells run along the axes). Returns requirement name ->
    {"band": [low, high], "values": the two ends' values, "monotone", "logs": the two points}."""
    lin, post = sim.linear, sim.posterior
    assert lin is not None and post is not None
    pct = post.percentiles
    z = quantiles(pct)
    nominal = _checks(sim.results, ver)
    per = [_checks(results, ver) for results in lin.results]
    index = {r.scenario.name: j for j, r in enumerate(sim.results)}
    names = tuple(post.uncertainty.parameters)
    todo: list = []
    points: list = []  # the dynamics of each end, two per requirement refined
    pairs: set = set()  # the runs of the batch: (point, scenario, cell or None)
    pick: dict = {}  # a grid's point -> the cells it runs
    for i, c in enumerate(nominal):
        if c.key == "verification.limits" or c.value is None:
            continue
        values = [p[i].value for p in per]
        band = linear_band(c.value, values, pct, c.sense, floor=0.0)
        if band is None or not all(math.isfinite(x) for x in band):
            continue
        half = (band[1] - band[0]) / 2
        if half <= 0 or not band[0] - half <= c.limit <= band[1] + half:
            continue
        u = np.array([v - c.value for v in values], float)
        u /= np.linalg.norm(u)
        ends = [zp * (u @ lin.logs) for zp in z]
        j = index[c.where]
        for zp in z:
            k = len(points)
            points.append(sample_dynamics(post.centre, names, zp * (u @ lin.logs))[0])
            grid = sim.results[j].grid
            if not grid:
                pairs.add((k, j, None))
                continue
            pick[k] = _refined_cells(grid, [res[j].grid for res in lin.results], lin.cells[c.where], c.name, zp * u)
            pairs |= {(k, j, i) for i in pick[k]}
        todo.append((c.name, j, ends, band, float(c.value)))
    if not todo:
        return {}
    sims = tuple(r.scenario for r in sim.results)
    cells = {index[name]: list(c) for name, c in lin.cells.items()}
    done = _batch(problem, design, sims, points, cells=cells, workers=workers, pairs=pairs)
    out = {}
    for n, (name, j, ends, band, m0) in enumerate(todo):
        got = []
        for e in (0, 1):
            r, _ = _assembled(sims[j], done, 2 * n + e, j, ran.get(j), pick.get(2 * n + e))
            got.append(float(next(c.value for c in _checks((r,), ver) if c.name == name)))
        monotone = got[0] <= m0 <= got[1]
        ends_band = got if monotone else [min(band[0], *got), max(band[1], *got)]
        out[name] = {
            "band": [max(0.0, x) for x in ends_band],
            "values": got,
            "monotone": monotone,
            "logs": [[float(x) for x in e] for e in ends],
        }
    return out


#: The cells of a grid :func:`refine` runs at each end of a requirement's band: those the runs along the axes
#: put highest there.
REFINED_CELLS = 3
#: The cell figure of each requirement of a grid (its figure is the largest over the cells).
CELL_FIGURE = {"dynamic_force_error": "force_error_max", "peak_q": "peak_q"}


def _refined_cells(nominal: tuple, axes: list, chosen, name: str, weights: np.ndarray) -> list:
    """The cells of a grid (``nominal``: its cells; ``axes``: their cells in each run along the axes) that
    :func:`refine` runs at the point ``weights`` (z_p u, in the whitened logs) for the requirement ``name``:
    of the ``chosen`` cells (run along the axes), the :data:`REFINED_CELLS` whose figure the axes' runs
    predict highest there (m_c(0) + sum_i w_i (m_c(axis i) - m_c(0))), and the nominal's highest."""
    key = CELL_FIGURE[name.split(":")[0]]
    chosen = list(chosen)
    at = {i: float(nominal[i][key]) for i in chosen}
    guess = {i: at[i] + float(weights @ [a[i][key] - at[i] for a in axes]) for i in chosen}
    guess = {i: (math.inf if math.isnan(v) else v) for i, v in guess.items()}
    top = sorted(chosen, key=lambda i: -guess[i])[:REFINED_CELLS]
    return sorted(set(top) | {max(chosen, key=lambda i: at[i])})


def scenarios_of(problem: Problem, scenarios=None) -> tuple:
    """The scenarios a simulation runs: the problem's (or :data:`DEFAULT_SCENARIOS`), all or those named in
    ``scenarios`` (a list of names; a name it lacks is a ProblemError naming ``scenarios``)."""
    known = tuple(problem.scenarios or DEFAULT_SCENARIOS)
    if not scenarios:
        return known
    if isinstance(scenarios, (str, bytes)) or not hasattr(scenarios, "__iter__"):
        raise ProblemError(ARGUMENT, "scenarios", "a list of scenario names, or None for all", repr(scenarios)[:80])
    scenarios = list(scenarios)
    names = {s.name for s in known}
    for n in scenarios:
        if not isinstance(n, str) or n not in names:
            raise ProblemError(
                ARGUMENT,
                "scenarios",
                f"one of {', '.join(sorted(names))} (the scenarios of {problem.path})",
                repr(n)[:80],
            )
    return tuple(s for s in known if s.name in set(scenarios))


def simulate(
    problem: Problem,
    design: Design | None = None,
    scenarios=None,
    on_result=None,
    note=None,
    bands: bool = True,
    scenario_samples: int | None = None,
    band_method: str | None = None,
) -> Simulation:
    """Simulate the scenarios of a problem (all, or those named in ``scenarios``) for a design.

    The design defaults to the problem's [design]; the pre-twist is set, as the paper's adjustment
    mechanism does before each experiment, for each scenario's force. ``on_result`` is called with
    each ScenarioResult as soon as it is done (the CLI saves it, so an interrupted run keeps it).
    Before anything runs, the scenarios' cost is estimated (:func:`synth.dynamics.scenarios.check_budget`):
    a problem over the budget is refused, and ``note`` (a callable taking one line) is told how long a
    run estimated above ``MAX_QUIET_SECONDS`` will take.

    With ``[uncertainty]`` (and ``bands``) every scenario gets a band (:meth:`Simulation.bands`), computed as
    ``band_method`` says (:mod:`synth.dynamics.posterior`): "linearised" (the default) runs the scenarios
    one standard deviation along each principal axis of the posterior (:func:`run_directions`, one batch on
    the cores; a grid only in the cells that can decide it), "samples" for every parameter sample
    (:func:`run_samples`, one batch: :attr:`Simulation.samples`), the check of the first. The runs are
    budgeted with the scenarios (too many is a ProblemError naming ``uncertainty.samples``);
    ``scenario_samples`` runs only the first so many samples (:meth:`~synth.dynamics.posterior.Posterior.first`),
    with ``band_method="samples"``, which it implies when ``band_method`` is not given (None).
    """
    band_method = resolve_band_method(band_method, scenario_samples)
    design = design if design is not None else problem.design
    if design is None:
        raise ProblemError(problem.path, "[design]", "a [design] to simulate (or run synth solve first)", "nothing")
    sims = scenarios_of(problem, scenarios)
    seconds = scn.check_budget(problem, sims)
    post = posterior(problem) if bands else None
    if post is not None:
        post = post.first(scenario_samples)
        runs = len(post.samples) if band_method == "samples" else len(post.directions()[0])
        seconds += sample_seconds(problem, sims, runs, seconds)

    if note is not None and seconds > MAX_QUIET_SECONDS:
        note(
            f"{problem.path}: simulating {len(sims)} scenario{'s' if len(sims) > 1 else ''} will take "
            f"{scn.about(seconds)} (estimate"
            + (
                ""
                if post is None
                else f", with {runs} {'parameter samples' if band_method == 'samples' else 'runs along the axes'}"
                " of [uncertainty]"
            )
            + ")"
        )
    for s in sims:  # recorded motions are read (and refused when bad) before anything runs
        if s.kind == "motion_csv":
            scn.read_motion(s.file)
    sim = Simulator(problem, design)
    results, ran = [], {}
    for j, s in enumerate(sims):
        if s.kind == "excitation_grid" and post is not None and band_method == "linearised":
            r, ran[j] = sim.grid_run(s)  # its cells' runs: which of them decide the band (band_cells)
        else:
            r = sim.run(s)
        results.append(r)
        if on_result is not None:
            on_result(r)
    if post is None:
        return Simulation(problem, design, tuple(results))
    if band_method == "linearised":
        linear = run_directions(problem, design, sims, tuple(results), ran, post)
        out = Simulation(problem, design, tuple(results), (), post, linear)
        refined = refine(problem, design, out, ran, problem.verification)
        return replace(out, linear=replace(linear, refined=refined)) if refined else out
    samples = run_samples(problem, design, sims, post.samples)
    return Simulation(problem, design, tuple(results), samples, post)


def sample_seconds(problem: Problem, sims, samples: int, spent: float = 0.0) -> float:
    """Estimated seconds of the runs of ``samples`` parameter samples (or the axes of a linearised band, an
    estimate from above: every cell of a grid) of ``sims`` on :func:`grid_workers` threads (no files); refused
    (ProblemError naming ``uncertainty.samples``) when, with the ``spent`` seconds of the nominal, it passes
    ``MAX_SIMULATION_SECONDS``."""
    dyn = problem.dynamics
    assert dyn is not None  # [uncertainty] needs [dynamics]
    period, sub, vm = dyn.servo_period, dyn.substeps, not dyn.jit
    one = 0.0
    for sc in sims:
        if sc.kind == "excitation_grid":
            steps = [scn.run_steps((sc.settle_cycles + sc.cycles) / f, period) for f in sc.frequencies]
            one += sum(scn.cell_seconds(n, sub, vm) for n in steps) * len(sc.amplitudes)
        else:
            one += scn.cell_seconds(scn.run_steps(sc.duration, period), sub, vm)
    workers = grid_workers()
    seconds = samples * one / workers
    if spent + seconds > MAX_SIMULATION_SECONDS:
        most = max(0, int((MAX_SIMULATION_SECONDS - spent) * workers / max(one, 1e-12)))
        raise ProblemError(
            problem.path,
            "uncertainty.samples",
            f"at most {most} parameter samples for these scenarios (all together within "
            f"{scn.about(MAX_SIMULATION_SECONDS)}: fewer samples, or fewer or shorter scenarios)",
            f"{samples} ({scn.about(spent + seconds)})",
        )
    return seconds


#: Simulated forces are checked within this (N): the simulation's own accuracy (2 to 8 RK4 substeps move
#: a force error by up to 2e-3 N through Karnopp's stick events) and the optimiser's round-off in a design.
FORCE_TOLERANCE = 0.01


def simulation_checks(sim: Simulation, ver) -> tuple:
    """The scenarios' requirements as Checks: steady_state_error_max on fixed-end scenarios;
    dynamic_force_error_max where the end moves or a payload hangs (not the controller-off
    self-recovery); peak_q_max on every scenario; and on every scenario ``limits_reached``, the number
    of limits it reached that fail it under ``[verification] limits`` (:func:`failing_limits`, the rule
    of :attr:`Simulation.passed`), required to be 0.

    With parameter samples (``[uncertainty]``: :attr:`Simulation.samples`) each is a
    :class:`~synth.dynamics.posterior.BandedCheck`: the nominal's value and the band of the samples' values
    of the same requirement, with its verdict (passed, failed or uncertain). With a linearised band
    (:attr:`Simulation.linear`) the band is :func:`~synth.dynamics.posterior.linear_band` of the requirement's
    values along the axes (or, near its limit, the values simulated at its ends: :func:`refine`), and that of
    ``limits_reached`` the number of limits failing at the favourable and at the adverse end
    (:meth:`Simulation.limit_ends`)."""
    out = _checks(sim.results, ver)
    lin, post = sim.linear, sim.posterior
    if lin is not None and post is not None:
        pct, policy = post.percentiles, ver.limits or LIMIT_POLICIES[0]
        per = [_checks(results, ver) for results in lin.results]
        index = {r.scenario.name: j for j, r in enumerate(sim.results)}
        checked = []
        for i, c in enumerate(out):
            band: tuple[float, float] | None
            if c.key == "verification.limits":
                favourable, adverse = (
                    failing_limits({"limits_reached": e}, policy) for e in sim.limit_ends(index[c.where])
                )
                band = float(len(favourable)), float(len(adverse))
            elif c.name in lin.refined:
                band = tuple(lin.refined[c.name]["band"])
            else:
                band = linear_band(c.value, [p[i].value for p in per], pct, c.sense, floor=0.0)
            got = lin.refined.get(c.name)
            refined = got is not None and got["monotone"]
            caveat = sim.band_caveat(index[c.where], got is None or got["monotone"])
            checked.append(banded_linear(c, band, lin.axes, pct, caveat, refined))
        return tuple(checked)
    if not sim.samples or post is None:
        return out
    per = [_checks(results, ver) for results in sim.samples]
    assert all([c.name for c in p] == [c.name for c in out] for p in per)  # the same scenarios, the same checks
    return tuple(banded(c, [p[i].value for p in per], post.percentiles) for i, c in enumerate(out))


def _checks(results, ver) -> tuple:
    """:func:`simulation_checks` of one set of scenario results (the nominal's, or a parameter sample's)."""
    out = []
    tol = FORCE_TOLERANCE
    policy = ver.limits or LIMIT_POLICIES[0]
    for r in results:
        m, kind, name = r.metrics, r.scenario.kind, r.scenario.name
        if kind == "fixed_end" and ver.steady_state_error_max is not None:
            out.append(
                Check(
                    f"steady_state_error:{name}",
                    m["steady_state_error"],
                    ver.steady_state_error_max,
                    "<=",
                    "N",
                    "Fig. 24",
                    tolerance=tol,
                    where=name,
                    key="verification.steady_state_error_max",
                )
            )
        if kind not in ("fixed_end", "impulse") and ver.dynamic_force_error_max is not None:
            out.append(
                Check(
                    f"dynamic_force_error:{name}",
                    m["max_force_error"],
                    ver.dynamic_force_error_max,
                    "<=",
                    "N",
                    "Fig. 27",
                    tolerance=tol,
                    where=name,
                    key="verification.dynamic_force_error_max",
                )
            )
        if ver.peak_q_max is not None:
            out.append(
                Check(
                    f"peak_q:{name}",
                    m["peak_q"],
                    ver.peak_q_max,
                    "<=",
                    "rad",
                    "Eq. 43: the linear window",
                    where=name,
                    key="verification.peak_q_max",
                )
            )
        if m.get("lobe_limit") is not None:  # a cam: its lift ends at +-q_H, where the built unit has its end stops
            out.append(
                Check(
                    f"within_lobes:{name}",
                    m["peak_q"],
                    m["lobe_limit"],
                    "<=",
                    "rad",
                    "the cam's lift over the stroke only",
                    "|q| within the cam's lobes (+-q_H): past them the model continues a surface the built cam has "
                    "not (its rollers meet the end stops), so a run there says nothing of the unit",
                    where=name,
                    key="requirements.stroke",
                )
            )
        failing, warned = failing_limits(m, policy), warned_limits(m, policy)
        parts = [", ".join(failing)] if failing else []
        if warned:
            parts.append('a warning ([verification] limits = "warn"): ' + ", ".join(warned))
        note = "; ".join(parts)
        out.append(
            Check(
                f"limits_reached:{name}",
                float(len(failing)),
                0.0,
                "==",
                "1",
                "the control window and the drive's speed and torque limits",
                note,
                where=name,
                key="verification.limits",
            )
        )
    return tuple(out)
