"""What running a problem's scenarios costs, estimated before anything runs (no compiled code needed).

The estimate counts the compiled loop's chunks of servo periods, the RK4 substeps, a set-up per run
(a scenario or a grid cell), the files and figure of each scenario and the rows of its trace CSV; the
coefficients are about twice what the compiled loop takes on an idle core of this project's machines.
:func:`check_budget` refuses work beyond the caps of :mod:`synth.problem.schema` with the estimate.
"""

from __future__ import annotations

from synth.errors import ProblemError
from synth.problem.schema import MAX_GRID_CELLS, MAX_SCENARIOS, MAX_SIMULATION_SECONDS
from synth.problem.sections import Scenario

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
#: How much slower the simulation loop runs in CasADi's virtual machine than compiled (measured 3.5-4.5).
VM_FACTOR = 4.5


def run_steps(duration: float, period: float) -> int:
    """Servo periods one run simulates (as :class:`synth.dynamics.simulate.Simulator` counts them)."""
    return max(2, int(round(duration / period)))


def chunked(steps: int) -> int:
    """Servo periods the compiled loop computes for a run of ``steps``: whole chunks."""
    return -(-int(steps) // CHUNK) * CHUNK


def step_seconds(substeps: int = 2, vm: bool = False) -> float:
    """Estimated seconds per simulated servo period with ``substeps`` RK4 steps each (``vm``: in CasADi's
    virtual machine, ``[dynamics] jit = false``, :data:`VM_FACTOR` times slower)."""
    return (SECONDS_PER_STEP[0] + SECONDS_PER_STEP[1] * substeps) * (VM_FACTOR if vm else 1.0)


def cell_seconds(steps: int, substeps: int = 2, vm: bool = False) -> float:
    """Estimated seconds of one run of ``steps`` servo periods (a scenario, or a cell of a grid)."""
    return chunked(steps) * step_seconds(substeps, vm) + SECONDS_PER_CELL


def scenario_cost(sc: Scenario, period: float, substeps: int = 2, vm: bool = False) -> tuple[int, float]:
    """(runs, estimated seconds) of one scenario: the cells of an excitation grid, or one run."""
    if sc.kind == "excitation_grid":
        steps = [run_steps((sc.settle_cycles + sc.cycles) / f, period) for f in sc.frequencies]
        runs = len(sc.frequencies) * len(sc.amplitudes)
        seconds = sum(cell_seconds(n, substeps, vm) for n in steps) * len(sc.amplitudes)
        last = steps[-1]
    else:
        runs, last = 1, run_steps(sc.duration, period)
        seconds = cell_seconds(last, substeps, vm)
    return runs, seconds + SECONDS_PER_SCENARIO + min(last, TRACE_ROWS) * SECONDS_PER_TRACE_ROW


def estimate_seconds(scenarios, period: float, substeps: int = 2, vm: bool = False) -> float:
    """Estimated seconds to simulate ``scenarios`` (and write their files) at a servo ``period``."""
    return sum(scenario_cost(sc, period, substeps, vm)[1] for sc in scenarios)


def about(seconds: float) -> str:
    """A duration in words: "about 40 s", "about 7.5 min", "about 44 min", "about 1.5 h"."""
    if seconds < 90:
        return f"about {max(1, round(seconds))} s"
    if seconds < 1200:
        return f"about {seconds / 60:.1f} min"
    if seconds < 5400:
        return f"about {round(seconds / 60)} min"
    return f"about {seconds / 3600:.2g} h"


def check_budget(problem, scenarios=None, total: bool = True) -> float:
    """Refuse (ProblemError naming the scenario key) a problem whose scenarios cost more than a user
    can be expected to wait for; returns the estimated seconds of ``scenarios`` (default: all).

    At most ``MAX_SCENARIOS`` scenarios, ``MAX_GRID_CELLS`` cells per excitation grid and (``total``) an
    estimate of ``MAX_SIMULATION_SECONDS`` for all of them together. A problem checks the first two on
    construction (a file is refused at load); the simulator checks the total of what it is asked to run."""

    every = tuple(problem.scenarios)
    dyn = problem.dynamics
    period, sub = (dyn.servo_period, dyn.substeps) if dyn is not None else (1e-3, 2)
    vm = dyn is not None and not dyn.jit
    if len(every) > MAX_SCENARIOS:
        raise ProblemError(
            problem.path,
            "[[scenarios]]",
            f"at most {MAX_SCENARIOS} scenarios (each writes its own files and figure)",
            f"{len(every)} ({about(estimate_seconds(every, period, sub, vm))} to simulate)",
        )
    spent = 0.0
    for sc in every:
        runs, seconds = scenario_cost(sc, period, sub, vm)
        spent += seconds
        if sc.kind == "excitation_grid" and runs > MAX_GRID_CELLS:
            raise ProblemError(
                problem.path,
                f"scenarios.{sc.name}.frequencies",
                f"an excitation grid of at most {MAX_GRID_CELLS} cells (frequencies x amplitudes)",
                f"{len(sc.frequencies)} x {len(sc.amplitudes)} = {runs} cells ({about(seconds)} to simulate)",
            )
        if total and spent > MAX_SIMULATION_SECONDS:
            raise ProblemError(
                problem.path,
                f"scenarios.{sc.name}",
                f"scenarios that simulate in at most "
                f"{about(MAX_SIMULATION_SECONDS)} all together (fewer or shorter scenarios, fewer grid "
                "cells or cycles)",
                f"{about(estimate_seconds(every, period, sub, vm))} for all "
                f"{len(every)} scenarios, over the limit from this one on",
            )
    return spent if scenarios is None else estimate_seconds(scenarios, period, sub, vm)
