"""What hangs on the sling: the input sequences of each scenario kind (paper section 6), and what
running them costs.

Prescribed-end kinds give the reel angle theta2(t) = x_end(t) / R with its rate and
acceleration; free-reel kinds give the load on the sling.

Cost (:func:`estimate_seconds`, :func:`check_budget`): the compiled loop runs whole chunks of
:data:`CHUNK` servo periods, so a run of n periods costs ceil(n / CHUNK) chunks at
:func:`step_seconds` a period (more for more RK4 substeps), plus :data:`SECONDS_PER_CELL` for each
run's set-up and analysis (every cell of an excitation grid is a run), :data:`SECONDS_PER_SCENARIO`
for its files and figure and :data:`SECONDS_PER_TRACE_ROW` for each row of its trace CSV (the time
series of its last run, at most :data:`TRACE_ROWS` rows). The constants are this project's test
machine (2 cores, shared) rounded up: 900 grid cells at 40-50 Hz are estimated at 4 s and took 3.3 s,
100 at 0.5-5 Hz at 3 s and took 2.5 s (simulation and files, without figures). A problem whose scenarios are estimated above ``MAX_SIMULATION_SECONDS`` (10 min), holds more
than ``MAX_SCENARIOS`` scenarios or a grid of more than ``MAX_GRID_CELLS`` cells is refused before
anything runs (:func:`synth.dynamics.simulate.simulate` checks first).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from synth.errors import ProblemError
from synth.problem.types import Scenario

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

G0 = 9.80665
#: Servo periods per call of the compiled loop (``synth.dynamics.plant.Plant.CHUNK``; kept here so the
#: estimate needs no compiled code, e.g. when a problem is loaded).
CHUNK = 1000
#: Seconds per simulated servo period (a base and per RK4 substep), per run (set-up and analysis) and
#: per scenario (files, figure): about twice what the compiled loop takes on an idle core.
SECONDS_PER_STEP = (1.5e-6, 0.35e-6)
SECONDS_PER_CELL = 1.5e-3
SECONDS_PER_SCENARIO = 0.5
SECONDS_PER_TRACE_ROW = 5e-5
#: Most rows of a scenario's trace CSV (``synth.outputs.MAX_TRACE_ROWS``, a layer above this one).
TRACE_ROWS = 200_000
PRESCRIBED = ("fixed_end", "sine_velocity", "step", "motion_csv", "excitation_grid")
#: Ground contact under a payload (N/m, N*s/m): a stiff floor, documented defaults.
GROUND_STIFFNESS, GROUND_DAMPING = 2.0e4, 400.0


def end_motion(sc: Scenario, t: np.ndarray, amplitude=None, frequency=None):
    """Sling-end position, velocity and acceleration (m, m/s, m/s^2) at the times ``t``."""
    z = np.zeros_like(t)
    if sc.kind == "fixed_end":
        return z, z, z
    if sc.kind in ("sine_velocity", "excitation_grid"):
        a = sc.amplitude if amplitude is None else amplitude
        w = 2 * math.pi * (sc.frequency if frequency is None else frequency)
        return a / w * (1 - np.cos(w * t)), a * np.sin(w * t), a * w * np.cos(w * t)
    if sc.kind == "step":
        t0, tr, a = min(0.5, 0.25 * sc.duration), sc.rise_time, sc.amplitude
        s = np.clip((t - t0) / tr, 0, 1)
        inside = (t >= t0) & (t <= t0 + tr)
        x = a * (1 - np.cos(math.pi * s)) / 2
        v = np.where(inside, a * math.pi / (2 * tr) * np.sin(math.pi * s), 0)
        acc = np.where(inside, a * (math.pi / tr) ** 2 / 2 * np.cos(math.pi * s), 0)
        return x, v, acc
    if sc.kind == "motion_csv":
        spline = read_motion(sc.file)
        tc = np.clip(t, spline.x[0], spline.x[-1])
        x0 = float(spline(spline.x[0]))
        return spline(tc) - x0, spline(tc, 1), spline(tc, 2)
    raise ValueError(sc.kind)


def read_motion(path) -> CubicSpline:
    """Read a CSV of time (s) and position (m): an optional header row, then two numeric columns."""
    from scipy.interpolate import CubicSpline

    from synth.io import read_numeric_csv

    _, data = read_numeric_csv(path, min_columns=2, min_rows=4)
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ProblemError(path, "time", "increasing times", "a time that does not increase")
    if np.max(np.abs(data[:, 1])) > 100 or data[-1, 0] - data[0, 0] > 1e6:
        raise ProblemError(path, "position", "positions within 100 m over at most 1e6 s", "larger values")
    return CubicSpline(data[:, 0], data[:, 1])


def payload_setpoint(sc: Scenario) -> float:
    """The force that leaves a payload of mass m feeling g_target: m (g - g_target), N."""
    return sc.mass * (G0 - sc.gravity_target)


def external_force(sc: Scenario, t: np.ndarray) -> np.ndarray:
    """Walking pattern on the payload: F_ext (1 - cos 2 pi f t) / 2, N (a push each period)."""
    return sc.external_force * (1 - np.cos(2 * math.pi * sc.external_frequency * t)) / 2


# -- what running costs ----------------------------------------------------------------------------
def run_steps(duration: float, period: float) -> int:
    """Servo periods one run simulates (as :class:`synth.dynamics.simulate.Simulator` counts them)."""
    return max(2, int(round(duration / period)))


def chunked(steps: int) -> int:
    """Servo periods the compiled loop computes for a run of ``steps``: whole chunks."""
    return -(-int(steps) // CHUNK) * CHUNK


def step_seconds(substeps: int = 2) -> float:
    """Estimated seconds per simulated servo period with ``substeps`` RK4 steps each."""
    return SECONDS_PER_STEP[0] + SECONDS_PER_STEP[1] * substeps


def cell_seconds(steps: int, substeps: int = 2) -> float:
    """Estimated seconds of one run of ``steps`` servo periods (a scenario, or a cell of a grid)."""
    return chunked(steps) * step_seconds(substeps) + SECONDS_PER_CELL


def scenario_cost(sc: Scenario, period: float, substeps: int = 2) -> tuple[int, float]:
    """(runs, estimated seconds) of one scenario: the cells of an excitation grid, or one run."""
    if sc.kind == "excitation_grid":
        steps = [run_steps((sc.settle_cycles + sc.cycles) / f, period) for f in sc.frequencies]
        runs = len(sc.frequencies) * len(sc.amplitudes)
        seconds = sum(cell_seconds(n, substeps) for n in steps) * len(sc.amplitudes)
        last = steps[-1]
    else:
        runs, last = 1, run_steps(sc.duration, period)
        seconds = cell_seconds(last, substeps)
    return runs, seconds + SECONDS_PER_SCENARIO + min(last, TRACE_ROWS) * SECONDS_PER_TRACE_ROW


def estimate_seconds(scenarios, period: float, substeps: int = 2) -> float:
    """Estimated seconds to simulate ``scenarios`` (and write their files) at a servo ``period``."""
    return sum(scenario_cost(sc, period, substeps)[1] for sc in scenarios)


def about(seconds: float) -> str:
    """A duration in words: "about 40 s", "about 7.5 min", "about 44 min", "about 1.5 h"."""
    if seconds < 90:
        return f"about {max(1, round(seconds))} s"
    if seconds < 1200:
        return f"about {seconds / 60:.1f} min"
    if seconds < 5400:
        return f"about {round(seconds / 60)} min"
    return f"about {seconds / 3600:.2g} h"


def check_budget(problem, scenarios=None) -> float:
    """Refuse (ProblemError naming the scenario key) a problem whose scenarios cost more than a user
    can be expected to wait for; returns the estimated seconds of ``scenarios`` (default: all).

    At most ``MAX_SCENARIOS`` scenarios, ``MAX_GRID_CELLS`` cells per excitation grid and an estimate of
    ``MAX_SIMULATION_SECONDS`` for all of them together (see the module docstring)."""
    from synth.problem.schema import MAX_GRID_CELLS, MAX_SCENARIOS, MAX_SIMULATION_SECONDS

    every = tuple(problem.scenarios)
    dyn = problem.dynamics
    period, sub = (dyn.servo_period, dyn.substeps) if dyn is not None else (1e-3, 2)
    if len(every) > MAX_SCENARIOS:
        raise ProblemError(problem.path, "[[scenarios]]", f"at most {MAX_SCENARIOS} scenarios (each writes its own "
                           f"files and figure)", f"{len(every)} ({about(estimate_seconds(every, period, sub))} to "
                           "simulate)")
    total = 0.0
    for sc in every:
        runs, seconds = scenario_cost(sc, period, sub)
        total += seconds
        if sc.kind == "excitation_grid" and runs > MAX_GRID_CELLS:
            raise ProblemError(problem.path, f"scenarios.{sc.name}.frequencies", f"an excitation grid of at most "
                               f"{MAX_GRID_CELLS} cells (frequencies x amplitudes)",
                               f"{len(sc.frequencies)} x {len(sc.amplitudes)} = {runs} cells ({about(seconds)} to "
                               "simulate)")
        if total > MAX_SIMULATION_SECONDS:
            raise ProblemError(problem.path, f"scenarios.{sc.name}", f"scenarios that simulate in at most "
                               f"{about(MAX_SIMULATION_SECONDS)} all together (fewer or shorter scenarios, fewer grid "
                               "cells or cycles)", f"{about(estimate_seconds(every, period, sub))} for all "
                               f"{len(every)} scenarios, over the limit from this one on")
    return total if scenarios is None else estimate_seconds(scenarios, period, sub)
