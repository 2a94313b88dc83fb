"""Benchmark: whole command-line processes, start-up included, against the import floor.

In one run, the median of ``--repeat`` (default 5) whole processes of each: the floor
``python -c "import casadi, numpy"``, ``synth evaluate problems/liu2018_example.toml --json``,
``synth solve problems/liu2018.toml --json`` and ``synth simulate problems/liu2018_example.toml
--scenario fixed_end --json`` (each writing into a fresh temporary folder); the ratios of evaluate
and solve to the floor. One unmeasured run of each first fills the caches a user's second run has
(compiled code, the unit memo).

With --smoke (a contract run): each process once, without the unmeasured first run (a first run may fill the
caches: its figures are not the benchmark's), the same JSON keys.

    python benchmarks/bench_cli.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import ROOT, arguments, emit


def _wall(cmd, cwd) -> float:
    t = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t
    if proc.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {proc.returncode}: {proc.stderr.strip()}")
    return elapsed


def main(argv=None):
    args = arguments(__doc__, 5, argv, smoke="each process once, no unmeasured first run")
    repeat = 1 if args.smoke else max(1, args.repeat)
    py = sys.executable
    problems = ROOT / "problems"
    commands = {
        "import_floor_s": [py, "-c", "import casadi, numpy"],
        "evaluate_s": [py, "-m", "synth", "evaluate", problems / "liu2018_example.toml", "--json"],
        "solve_s": [py, "-m", "synth", "solve", problems / "liu2018.toml", "--json"],
        "simulate_s": [
            py,
            "-m",
            "synth",
            "simulate",
            problems / "liu2018_example.toml",
            "--scenario",
            "fixed_end",
            "--json",
        ],
    }
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, cmd in commands.items():

            def run(i, name=name, cmd=cmd):
                extra = [] if name == "import_floor_s" else ["--out", str(Path(tmp) / f"{name}{i}")]
                return _wall([*map(str, cmd), *extra], tmp)

            if not args.smoke:
                run("warm")
            out[name] = statistics.median(run(i) for i in range(repeat))
    out["ratio_evaluate"] = out["evaluate_s"] / out["import_floor_s"]
    out["ratio_solve"] = out["solve_s"] / out["import_floor_s"]
    out["repeat"] = 1 if args.smoke else args.repeat
    out["smoke"] = args.smoke
    emit(out, args.json)


if __name__ == "__main__":
    main()
