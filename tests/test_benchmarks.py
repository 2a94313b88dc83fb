"""The benchmarks run and print their JSON contracts (speed itself is measured by them, not here)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

CASES = {
    "bench_evaluate.py": {
        "evaluate_ms",
        "evaluate_with_friction_ms",
        "ratio_friction_over_frictionless",
        "baseline_curves_ms",
        "ratio_baseline_over_evaluate",
    },
    "bench_solve.py": {
        "cold_ms",
        "warm_ms",
        "build_ms",
        "slsqp_ms",
        "ratio_slsqp_over_warm",
        "objective",
        "objective_slsqp",
    },
    "bench_simulate.py": {"realtime_factor", "grid_seconds"},
    "bench_tolerances.py": {"samples", "mc_ms", "worst_case_ms", "baseline_ms_per_10000", "ratio_baseline_over_mc"},
    "bench_sweep.py": {"points", "seconds", "seconds_one_process", "hypervolume", "pymoo_seconds", "pymoo_hypervolume"},
}


@pytest.mark.parametrize("script", sorted(CASES))
def test_benchmark_prints_its_contract(script):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), "--json", "--repeat", "1"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout)
    assert CASES[script] <= set(obj)
    if script == "bench_solve.py":
        assert obj["objective_slsqp"] == pytest.approx(obj["objective"], rel=1e-3)
    if script == "bench_sweep.py":
        assert obj["points"] == 50 and obj["points_passed"] == 50 and obj["same_table_one_process"]
