"""Shared helpers of the benchmark scripts: command line, medians, output."""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def arguments(doc: str, repeat: int, argv=None, smoke: str = ""):
    """``--json``, ``--repeat N`` and ``--smoke`` (the contract of every benchmark); ``smoke`` says what the
    benchmark's smoke run does (its ``--help``)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--repeat", type=int, default=repeat, help="timed runs (the median is reported)")
    ap.add_argument(
        "--smoke",
        action="store_true",
        help="every case once on the smallest workload that takes the same code path, the same JSON keys "
        "and types (the tests' contract run: its figures are not the benchmark's)" + (f"; {smoke}" if smoke else ""),
    )
    return ap.parse_args(argv)


def timed(fn, repeat: int):
    """Median wall time of ``fn()`` over ``repeat`` runs in ms, and the last result."""
    out, times = None, []
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times), out


def emit(out: dict, as_json: bool) -> None:
    """Print the figures: one JSON object, or an aligned table."""
    if as_json:
        print(json.dumps(out))
        return
    width = max(len(k) for k in out) + 2
    for k, v in out.items():
        print(f"{k:{width}s} {v:.4g}" if isinstance(v, float) else f"{k:{width}s} {v}")
