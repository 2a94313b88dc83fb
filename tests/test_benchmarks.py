"""The benchmarks run and print their JSON contracts (speed itself is measured by them, not here).

Each script runs as ``python benchmarks/<script> --json --smoke --repeat 1`` would run it (``runpy`` as
``__main__``, its folder first on sys.path, in this process: the libraries are imported once for all of them):
every case of the benchmark once on its smallest workload, printing the JSON keys of the real run.
"""

from __future__ import annotations

import json
import runpy
import sys

import pytest

from tests.conftest import ROOT

BENCHMARKS = ROOT / "benchmarks"

#: The contract of each benchmark the tests run: its keys and their JSON types (a smoke run prints the keys
#: and types of the real run, with its own figures).
CASES = {
    "bench_evaluate.py": {
        "evaluate_ms": float,
        "evaluate_with_friction_ms": float,
        "ratio_friction_over_frictionless": float,
        "baseline_curves_ms": float,
        "ratio_baseline_over_evaluate": float,
    },
    "bench_solve.py": {
        "cold_ms": float,
        "warm_ms": float,
        "build_ms": float,
        "slsqp_ms": float,
        "ratio_slsqp_over_warm": float,
        "objective": float,
        "objective_slsqp": float,
    },
    "bench_simulate.py": {"realtime_factor": float, "grid_seconds": float},
    "bench_tolerances.py": {
        "samples": int,
        "mc_ms": float,
        "worst_case_ms": float,
        "baseline_ms_per_10000": float,
        "ratio_baseline_over_mc": float,
    },
    "bench_sweep.py": {
        "points": int,
        "seconds": float,
        "seconds_one_process": float,
        "hypervolume": float,
        "pymoo_seconds": float,
        "pymoo_hypervolume": float,
    },
}


def run_script(script, monkeypatch, capfd, *argv):
    """Run ``benchmarks/<script>`` as a script with ``argv``: (its JSON output, its module globals)."""
    path = BENCHMARKS / script
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # as python puts a script's folder first
    monkeypatch.setattr(sys, "argv", [str(path), *argv])
    monkeypatch.chdir(ROOT)
    capfd.readouterr()
    module = runpy.run_path(str(path), run_name="__main__")
    return json.loads(capfd.readouterr().out), module


@pytest.mark.parametrize("script", sorted(CASES))
def test_benchmark_prints_its_contract(script, monkeypatch, capfd):
    obj, module = run_script(script, monkeypatch, capfd, "--json", "--smoke", "--repeat", "1")
    assert obj["smoke"] is True
    assert set(CASES[script]) <= set(obj)
    assert {k: type(obj[k]) for k in CASES[script]} == CASES[script]
    if script == "bench_solve.py":
        assert obj["objective_slsqp"] == pytest.approx(obj["objective"], rel=1e-3)
    if script == "bench_sweep.py":
        points = module["SMOKE_POINTS"]
        assert obj["points"] == points and obj["points_passed"] == points and obj["same_table_one_process"]


@pytest.mark.parametrize("script", sorted(p.name for p in BENCHMARKS.glob("bench_*.py")))
def test_benchmark_documents_smoke(script, monkeypatch, capfd):
    """Every benchmark has --smoke, in its --help and its docstring."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    module = runpy.run_path(str(BENCHMARKS / script), run_name="bench")
    assert "--smoke" in module["__doc__"] and "[--smoke]" in module["__doc__"]
    capfd.readouterr()
    with pytest.raises(SystemExit) as exit_:
        module["main"](["--help"])
    assert exit_.value.code == 0
    assert "--smoke" in capfd.readouterr().out
