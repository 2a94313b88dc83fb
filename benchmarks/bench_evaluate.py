"""Benchmark: one full evaluation of liu2018_example (dense curves, all metrics and checks).

Process start-up and the one-off CasADi function construction are excluded (a warm-up run);
the baseline, in the same run, computes the same dense curves by calling the model functions
on numpy arrays directly (uncompiled CasADi DM arithmetic), without the compiled map.

With friction (issue "The built unit"): the same evaluation with plain-bushing hinges and guide rods
([hinges]: the hysteresis band and the built force error on the dense grids besides), and its ratio to
the evaluation without (goal: at most 1.5).

With --smoke (the tests' contract run): each of the three timed once, without the warm-up (the first call
builds the CasADi functions: its figures are not the benchmark's), the same JSON keys.

    python benchmarks/bench_evaluate.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import numpy as np
from common import ROOT, arguments, emit, timed

from synth.evaluation import evaluate
from synth.model import lsm
from synth.problem import load_problem
from synth.requirements import grid


def baseline(problem):
    """The same dense curves, straight through the model functions on arrays."""
    d = problem.design
    for q in (grid(problem, "stroke", 2001), grid(problem, "window", 2001)):
        np.asarray(lsm.force(d, q)), np.asarray(lsm.force_error(d, q)), lsm.stiffness(d, q)
        np.asarray(lsm.spring_energy(d, q)), np.asarray(lsm.torsion_energy(d, q))
        [np.asarray(f) for f in lsm.spring_forces(d, q)]


def main(argv=None):
    args = arguments(__doc__, 50, argv, smoke="each once, no warm-up")
    repeat = 1 if args.smoke else args.repeat
    problem = load_problem(ROOT / "problems" / "liu2018_example.toml")
    built = problem.with_values({"hinges.bearing": "plain", "hinges.guide": "rod"})
    if not args.smoke:
        evaluate(problem), evaluate(built), baseline(problem)  # warm-up: builds the CasADi functions once
    ev_ms, _ = timed(lambda: evaluate(problem), repeat)
    friction_ms, _ = timed(lambda: evaluate(built), repeat)
    base_ms, _ = timed(lambda: baseline(problem), repeat)
    out = {
        "evaluate_ms": ev_ms,
        "evaluate_with_friction_ms": friction_ms,
        "ratio_friction_over_frictionless": friction_ms / ev_ms,
        "baseline_curves_ms": base_ms,
        "ratio_baseline_over_evaluate": base_ms / ev_ms,
        "repeat": repeat,
        "smoke": args.smoke,
    }
    emit(out, args.json)


if __name__ == "__main__":
    main()
