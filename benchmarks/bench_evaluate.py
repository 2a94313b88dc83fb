"""Benchmark: one full evaluation of liu2018_example (dense curves, all metrics and checks).

Process start-up and the one-off CasADi function construction are excluded (a warm-up run);
the baseline, in the same run, computes the same dense curves by calling the model functions
on numpy arrays directly (uncompiled CasADi DM arithmetic), without the compiled map.

    python benchmarks/bench_evaluate.py [--json] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from synth.evaluate import evaluate, stroke_grid, window_grid
from synth.model import lsm
from synth.problem import load_problem

ROOT = Path(__file__).resolve().parents[1]


def _median_ms(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def baseline(problem):
    """The same dense curves, straight through the model functions on arrays."""
    d = problem.design
    for q in (stroke_grid(problem), window_grid(problem)):
        np.asarray(lsm.force(d, q)), np.asarray(lsm.force_error(d, q)), lsm.stiffness(d, q)
        np.asarray(lsm.spring_energy(d, q)), np.asarray(lsm.torsion_energy(d, q))
        [np.asarray(f) for f in lsm.spring_forces(d, q)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args(argv)
    problem = load_problem(ROOT / "problems" / "liu2018_example.toml")
    evaluate(problem), baseline(problem)  # warm-up: builds the CasADi functions once
    ev_ms = _median_ms(lambda: evaluate(problem), args.repeat)
    base_ms = _median_ms(lambda: baseline(problem), args.repeat)
    out = {"evaluate_ms": ev_ms, "baseline_curves_ms": base_ms, "ratio_baseline_over_evaluate": base_ms / ev_ms,
           "repeat": args.repeat}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"evaluate (dense 2001-point curves, metrics, checks): median {ev_ms:.2f} ms over {args.repeat}")
        print(f"baseline (curves only, uncompiled model calls):      median {base_ms:.2f} ms")
        print(f"ratio baseline / evaluate: {base_ms / ev_ms:.2f}")


if __name__ == "__main__":
    main()
