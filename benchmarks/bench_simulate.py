"""Benchmark: the closed-loop ACFS simulation of problems/liu2018_example.toml.

In one run: 10 s of simulated time at the 1 ms servo period (sinusoidal excitation, nonlinear LSM,
the calibrated servo drive, Karnopp friction, noise; inputs, integration and metrics) with the
compiled loop, median of N; the same with CasADi's virtual machine instead of compiled C (the
baseline); the same with the paper's ideal speed-source drive (what issue 4 measured); the default
excitation grid (Fig. 27-28: 6 frequencies x 5 amplitudes), its cells on the cores (threads, as
``synth simulate`` runs it: grid_seconds, and the CPU seconds it took: grid_cpu_seconds, its work, which
depends little on other processes' load) and, interleaved with it, cell by cell in one thread (the way it ran
before: baseline_grid_sequential_seconds), median of max(3, N) each, with the ratio and whether both gave
the same cells; and synth calibrate against Eq. 60 (stage 1), median of N, beside
the MAP calibration of liu2018_physical.toml (priors, four structures, the posterior) and their ratio. Plant
construction and compilation are excluded (reported as build_s).

"verify" and "verify with bands" (issue 20): ``synth.verification.verify`` of problems/liu2018.toml (its
solved design; every loop and all seven scenarios) as it is and with an ``[uncertainty]`` of six
calibrated values (:data:`SPREAD`, 32 samples: every requirement on each sample's loop), its scenarios'
bands by each method: "linearised" (the default: the scenarios one standard deviation along each of the six
principal axes, a grid in the cells that can decide it, and the requirements near their limit again at their
band's two ends along their gradient, each stage one batch on the cores) and "samples" (every
scenario on each of the 32 samples, one batch), interleaved, median of 3 each after a warm-up round (one
run each without it, and 4 samples, for --repeat < 3), with their ratios to plain verify; and the samples
method with the scenarios of only the first 8 samples (the loops take all 32). Beside the times, how the
two methods' bands of the scenario requirements agree: the largest gap between their ends over the
sampled band's half-width (band_gap_*: over every requirement, and over those of scenarios that reach no
limit) and the requirements whose verdicts differ.

With --smoke (the tests' contract run): every case once, without the warm-ups, on the smallest workload that
runs the same code: the sines of 2 periods after 1 settling one (:func:`smoke_scenario`), the grid of the two
highest frequencies at the largest amplitude (two cells: on the cores and one by one, one round each), one
settling and one analysed cycle a cell, and verify with the scenarios of liu2018.toml shortened the same way
(the others 1 s at most), 4 samples, the samples method on the first 2; the same JSON keys, figures that are
not the benchmark's.

    python benchmarks/bench_simulate.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import dataclasses
import statistics
import time

from common import ROOT, arguments, emit, timed

from synth.api import design_for
from synth.dynamics.posterior import principal_directions
from synth.dynamics.simulate import Simulator, grid_workers
from synth.frequency.calibrate import calibrate
from synth.problem import load_problem
from synth.problem.sections import Uncertainty
from synth.verification import verify

#: The [uncertainty] of the "verify with bands" case: a spread like a calibration's, J1 and k_v correlated.
SPREAD = Uncertainty(
    ("J1", "mu2", "motor_time_constant", "motor_damping", "speed_loop_gain", "motor_gain"),
    (0.3, 0.2, 0.05, 0.1, 0.3, 0.05),
    tuple(tuple(0.9 if {i, j} == {0, 4} else float(i == j) for j in range(6)) for i in range(6)),
    32,
    0,
    (5.0, 95.0),
    "bench_simulate",
)
#: --smoke: the parameter samples of the banded verify, and the samples method's scenario samples of them
SMOKE_SAMPLES = 4
SMOKE_SCENARIO_SAMPLES = 2
#: --smoke: the longest simulated time of a scenario that is neither a sine nor a grid
SMOKE_SECONDS = 1.0


def smoke_scenario(sc):
    """``sc`` on the smallest workload that runs the same code (--smoke): a sine of 2 periods after 1 settling
    one; an excitation grid of its two highest frequencies at its largest amplitude (two cells, so they still
    go to the threads), 1 settling and 1 analysed cycle each; any other at most :data:`SMOKE_SECONDS`
    (settling a fifth of it at most)."""
    if sc.kind == "excitation_grid":
        return dataclasses.replace(
            sc, frequencies=sc.frequencies[-2:], amplitudes=sc.amplitudes[-1:], cycles=1, settle_cycles=1
        )
    if sc.kind == "sine_velocity":
        return dataclasses.replace(sc, duration=3.0 / sc.frequency, settle=1.0 / sc.frequency)
    duration = min(sc.duration, SMOKE_SECONDS)
    return dataclasses.replace(sc, duration=duration, settle=min(sc.settle, 0.2 * duration))


def median_s(fn, repeat):
    return timed(fn, repeat)[0] / 1e3


def grid_medians(sim, grid, repeat, smoke=False):
    """The grid on the cores and cell by cell, interleaved (a load that comes and goes hits both):
    (median s on the cores, median s cell by cell, the same cells both ways, median CPU s of the process
    for the grid on the cores: its work, which depends little on other processes' load); ``smoke``: one round."""
    times: dict = {1: [], None: []}
    cpu: list = []
    cells: dict = {}
    for _ in range(1 if smoke else max(3, repeat)):
        for workers in (1, None):
            t, c = time.perf_counter(), time.process_time()
            cells[workers] = sim.run(grid, workers=workers).grid
            times[workers].append(time.perf_counter() - t)
            if workers is None:
                cpu.append(time.process_time() - c)
    same = cells[1] == cells[None]
    return statistics.median(times[None]), statistics.median(times[1]), same, statistics.median(cpu)


def band_samples(repeat, smoke=False):
    """The parameter samples of the banded verify: SPREAD's, or 4 for a quick run (--repeat < 3) or --smoke."""
    return SMOKE_SAMPLES if smoke else SPREAD.samples if repeat >= 3 else 4


def band_agreement(linear, sampled) -> dict:
    """How the linearised and the sampled bands of the scenario requirements agree: the largest gap of an end
    over the sampled half-width (over all, and over the scenarios that reach no limit: near-linear ones),
    and the requirements whose verdicts differ."""
    sim = linear.simulation
    saturated = {r.scenario.name for j, r in enumerate(sim.results) if sim.saturated(j)}
    gaps, quiet, differ = [], [], []
    for a, b in zip(linear.simulation_checks, sampled.simulation_checks, strict=True):
        if a.verdict != b.verdict:
            differ.append(f"{a.where}: {a.name.split(':')[0]} {a.verdict} (samples: {b.verdict})")
        half = (b.band[1] - b.band[0]) / 2
        if a.key == "verification.limits" or half <= 0:
            continue
        gap = max(abs(a.band[0] - b.band[0]), abs(a.band[1] - b.band[1])) / half
        gaps.append(gap)
        if a.where not in saturated:
            quiet.append(gap)
    return {
        "band_gap_max": max(gaps, default=0.0),
        "band_gap_max_no_limit_reached": max(quiet, default=0.0),
        "band_verdicts_differ": differ,
        "band_scenarios_reaching_a_limit": sorted(saturated),
    }


def verify_medians(repeat, smoke=False):
    """(median s of verify, of verify with linearised bands, with sampled bands, with sampled bands on 8
    scenario samples), interleaved, and :func:`band_agreement` of the last two verdicts (``smoke``: once
    each, on the scenarios of :func:`smoke_scenario`, the samples method's on the first 2 samples)."""
    plain = load_problem(ROOT / "problems" / "liu2018.toml")
    design = design_for(plain)[0]
    if smoke:
        plain = dataclasses.replace(plain, scenarios=tuple(smoke_scenario(sc) for sc in plain.scenarios))
    # a quick run (--repeat < 3) or --smoke (the contract, not the figure) draws 4 samples instead of 32
    samples = band_samples(repeat, smoke)
    banded = dataclasses.replace(plain, uncertainty=dataclasses.replace(SPREAD, samples=samples))
    first = SMOKE_SCENARIO_SAMPLES if smoke else 8
    runs = {
        "plain": lambda: verify(plain, design),
        "bands": lambda: verify(banded, design),
        "bands_samples": lambda: verify(banded, design, band_method="samples"),
        "bands_8": lambda: verify(banded, design, scenario_samples=first),  # the samples method, on 8 (smoke 2)
    }
    rounds = 3 if repeat >= 3 and not smoke else 1
    if rounds > 1:  # plants built, libraries loaded (a quick run, as the tests' --repeat 2, skips it)
        for fn in runs.values():
            fn()
    times: dict = {k: [] for k in runs}
    last: dict = {}
    for _ in range(rounds):
        for k, fn in runs.items():
            t = time.perf_counter()
            last[k] = fn()
            times[k].append(time.perf_counter() - t)
    medians = tuple(statistics.median(times[k]) for k in runs)
    return medians, band_agreement(last["bands"], last["bands_samples"])


def main(argv=None):
    args = arguments(__doc__, 10, argv, smoke="short sines, a 2-cell grid, verify of short scenarios and 4 samples")
    repeat, warm_up = (1, False) if args.smoke else (args.repeat, True)
    problem = load_problem(ROOT / "problems" / "liu2018_example.toml")
    sine = dataclasses.replace(next(s for s in problem.scenarios if s.kind == "sine_velocity"), duration=10.0)
    grid = next(s for s in problem.scenarios if s.kind == "excitation_grid")
    if args.smoke:
        sine, grid = smoke_scenario(sine), smoke_scenario(grid)
    seconds = sine.duration  # simulated by each run of the sine (10 s)
    t0 = time.perf_counter()
    sim = Simulator(problem, problem.design)
    sim.run(sine)
    build_s = time.perf_counter() - t0
    compiled = sim.plant("prescribed", True).compiled
    run_s = median_s(lambda: sim.run(sine), repeat)
    vm_problem = dataclasses.replace(problem, dynamics=dataclasses.replace(problem.dynamics, jit=False))
    vm = Simulator(vm_problem, problem.design)
    if warm_up:
        vm.run(sine)
    vm_s = median_s(lambda: vm.run(sine), repeat)
    grid_s, grid_seq_s, grid_same, grid_cpu_s = grid_medians(sim, grid, repeat, args.smoke)
    ideal_problem = dataclasses.replace(
        problem,
        dynamics=dataclasses.replace(problem.dynamics, speed_loop_gain=None, J1=0.66565, mu2=0.05, motor_gain=2.0),
    )
    ideal = Simulator(ideal_problem, problem.design)
    if warm_up:
        ideal.run(sine)
    ideal_s = median_s(lambda: ideal.run(sine), repeat)
    calibrate_s = median_s(lambda: calibrate(problem), repeat)
    physical = load_problem(ROOT / "problems" / "liu2018_physical.toml")
    static = ROOT / "problems" / "liu2018_static.csv"
    if warm_up:
        calibrate(physical, errors=static)  # its compiled residuals loaded once, as a second run finds them
    calibrate_map_s = median_s(lambda: calibrate(physical, errors=static), repeat)
    (verify_s, verify_bands_s, verify_samples_s, verify_bands_8_s), agreement = verify_medians(repeat, args.smoke)
    out = {
        "realtime_factor": seconds / run_s,
        "grid_seconds": grid_s,
        "baseline_grid_sequential_seconds": grid_seq_s,
        "ratio_grid_sequential_over_parallel": grid_seq_s / grid_s,
        "grid_same_cells": grid_same,
        "grid_cpu_seconds": grid_cpu_s,
        "grid_workers": grid_workers(),
        "run_10s_ms": run_s * 1e3,
        "baseline_vm_10s_ms": vm_s * 1e3,
        "realtime_factor_vm": seconds / vm_s,
        "ratio_vm_over_compiled": vm_s / run_s,
        "realtime_factor_ideal_drive": seconds / ideal_s,
        "calibrate_ms": calibrate_s * 1e3,
        "calibrate_map_ms": calibrate_map_s * 1e3,
        "ratio_calibrate_map_over_calibrate": calibrate_map_s / calibrate_s,
        "verify_ms": verify_s * 1e3,
        "verify_bands_ms": verify_bands_s * 1e3,
        "ratio_verify_bands_over_verify": verify_bands_s / verify_s,
        "verify_bands_method": "linearised",
        "verify_bands_linearised_ms": verify_bands_s * 1e3,
        "ratio_verify_bands_linearised_over_verify": verify_bands_s / verify_s,
        "verify_bands_samples_ms": verify_samples_s * 1e3,
        "ratio_verify_bands_samples_over_verify": verify_samples_s / verify_s,
        "verify_bands_8_scenario_samples_ms": verify_bands_8_s * 1e3,
        "ratio_verify_bands_8_over_verify": verify_bands_8_s / verify_s,
        "verify_band_samples": band_samples(repeat, args.smoke),
        "verify_band_axes": len(principal_directions(SPREAD)),
        **agreement,
        "build_s": build_s,
        "compiled": compiled,
        "grid_cells": len(grid.frequencies) * len(grid.amplitudes),
        "repeat": repeat,
        "smoke": args.smoke,
    }
    emit(out, args.json)


if __name__ == "__main__":
    main()
