"""Benchmark: the Monte Carlo tolerance analysis of synth export, 10,000 samples.

The design is the paper's hand design (problems/liu2018_example.toml) with the lightest wire-series
spring of its rate that passes its own checks and the registry's load window and least working length.
Timed (median of --repeat runs, after a warm-up that builds the CasADi functions once): the whole Monte
Carlo (sampling, the mapped CasADi evaluation of every sample at 31 stroke and 11 window angles, the
section 2.3.4 adjustment, the metrics and yields; mc_ms: the registry's requirements evaluated on the
two populations, as built and adjusted, by synth.requirements.evaluate_population, and accepted by each
requirement's own test), and the worst-case search (corners + local search; worst_case_ms). The
baseline, in the same run, evaluates samples one by one through lsm.curves and lsm.stiffness on the same
angles (the straightforward loop), timed on 200 samples and scaled to 10,000 (baseline_ms_per_10000).

With --smoke (the tests' contract run): the same three once, without the warm-up, on 200 Monte Carlo samples
(:data:`SMOKE_SAMPLES`) and a baseline of 5 (:data:`SMOKE_BASELINE_SAMPLES`, still scaled to 10,000); the
same JSON keys, figures that are not the benchmark's.

    python benchmarks/bench_tolerances.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import dataclasses

import numpy as np
from common import ROOT, arguments, emit, timed

from synth.manufacture import tolerances as tol
from synth.manufacture.springs import (
    PRECHECK,
    export_registry,
    rank_key,
    spring_checks,
    springs_with,
    wire_series_candidates,
)
from synth.manufacture.stock import WIRE_DIAMETERS
from synth.materials import SPRING_WIRES
from synth.model import lsm, torsion_bar
from synth.problem import load_problem
from synth.problem.types import TOLERANCED
from synth.requirements import evaluate_population

SAMPLES = 10_000
BASELINE_SAMPLES = 200
#: --smoke: the Monte Carlo's samples and the baseline's
SMOKE_SAMPLES = 200
SMOKE_BASELINE_SAMPLES = 5


def setup():
    problem = load_problem(ROOT / "problems" / "liu2018_example.toml")
    design = problem.design
    pool = wire_series_candidates(SPRING_WIRES["EN10270-1-SH"], design.k, design.l0, WIRE_DIAMETERS)
    stroke = problem.requirements.stroke

    def passes(s):  # its own checks and the registry's load window and least working length
        dz = design.replace(k=s.rate)
        if not all(c.passed for c in spring_checks(s, dz, stroke, points=201)):
            return False
        registry, p = export_registry(s), problem.replace(springs=springs_with(problem.springs, s))
        values = evaluate_population(p, dz, 201, registry)
        return all(registry[name].passes(p, values[name])[0] for name in PRECHECK)

    spring = next(s for s in sorted(pool, key=rank_key) if passes(s))
    spec = tol.spec_for(problem, design.replace(k=spring.rate), spring)
    return design.replace(k=spring.rate), spec


def baseline(design, spec, x):
    """The same per-sample quantities through the model functions, one sample at a time."""
    q = np.linspace(0, spec.stroke, tol.STROKE_POINTS)
    w = np.linspace(0, spec.window, tol.WINDOW_POINTS)
    out = []
    for j in range(x.shape[1]):
        dev = dict(zip(TOLERANCED, x[:, j]))
        T = torsion_bar.rate_from_geometry(
            spec.shear_modulus + dev["G"], design.d + dev["d"], design.L_tor + dev["L_tor"]
        )
        dz = design.replace(
            T_prime=T,
            k=design.k + dev["k"],
            l0=design.l0 + dev["l0"],
            l_st=design.l_st + dev["l_st"],
            e=design.e + dev["e"],
            r=design.r + dev["r"],
            phi=design.phi + dev["phi"],
        )
        c = lsm.curves(dz, q)
        out.append((np.max(np.abs(c["force_error"])), np.min(lsm.stiffness(dz, w))))
    return out


def main(argv=None):
    args = arguments(__doc__, 7, argv, smoke=f"{SMOKE_SAMPLES} samples, a baseline of {SMOKE_BASELINE_SAMPLES}")
    repeat = 1 if args.smoke else args.repeat
    design, spec = setup()
    if args.smoke:
        spec = dataclasses.replace(spec, samples=SMOKE_SAMPLES)
    baseline_samples = SMOKE_BASELINE_SAMPLES if args.smoke else BASELINE_SAMPLES
    x = tol.sample_deviations(spec, baseline_samples)
    if not args.smoke:
        tol.analyse(design, spec, worst=False), baseline(design, spec, x[:, :2])  # warm-up: builds the functions
    mc_ms, result = timed(lambda: tol.analyse(design, spec, worst=False), repeat)
    wc_ms, _ = timed(lambda: tol.worst_case(design, spec), max(1, repeat // 3))
    base_ms, _ = timed(lambda: baseline(design, spec, x), max(1, repeat // 3))
    base_10k = base_ms * SAMPLES / baseline_samples
    out = {
        "samples": spec.samples,
        "mc_ms": mc_ms,
        "worst_case_ms": wc_ms,
        "baseline_ms_per_10000": base_10k,
        "ratio_baseline_over_mc": base_10k / mc_ms,
        "within_500_ms": mc_ms <= 500.0,
        "median_max_force_error_adjusted": result.summary["max_force_error_adjusted"]["median"],
        "repeat": repeat,
        "smoke": args.smoke,
    }
    emit(out, args.json)


if __name__ == "__main__":
    main()
