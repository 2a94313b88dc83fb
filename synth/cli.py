"""The command line: parses arguments, calls the library, prints, maps errors to exit codes.

Exit codes: 0 success; 1 a check failed; 2 bad input; 3 infeasible; 4 solver failure.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from synth.errors import ProblemError, SynthError


def _results_dir(args, problem, sub=None) -> Path:
    from synth.io import prepare_output_dir

    base = Path(args.out) if args.out else Path("results") / problem.name
    return prepare_output_dir(base / sub if sub else base, force=args.force)


def _emit(args, obj, text):
    if args.json:
        sys.stdout.write(json.dumps(obj, allow_nan=False) + "\n")
    else:
        sys.stdout.write(text + "\n")


def cmd_evaluate(args) -> int:
    from synth.evaluate import evaluate
    from synth.io import atomic_write_json, atomic_write_text
    from synth.plots import write_evaluation_plots
    from synth.problem import load_problem

    problem = load_problem(args.file)
    if problem.design is None:
        raise ProblemError(args.file, "[design]", "a [design] section to evaluate", "nothing")
    ev = evaluate(problem)
    out = _results_dir(args, problem)
    obj = ev.to_json()
    atomic_write_json(out / "evaluation.json", obj)
    atomic_write_text(out / "evaluation.md", ev.report() + "\n")
    write_evaluation_plots(ev, out)
    _emit(args, obj, ev.report() + f"\nwritten to {out}/")
    return 0 if ev.passed else 1


def cmd_solve(args) -> int:
    from synth.optimise.cli import run_solve

    return run_solve(args)


def _design_for(problem):
    """The problem's [design], or the optimum of ``synth solve`` when the file has none."""
    if problem.design is not None:
        return problem.design, None
    from synth.optimise.solve import solve

    sol = solve(problem)
    if sol.status != "optimal":
        raise ProblemError(problem.path, "[design]", "a [design], or a problem that solves to optimal",
                           f"no [design] and solve {sol.status}: {sol.message}")
    return sol.design, sol


def cmd_simulate(args) -> int:
    import csv
    import io

    from synth.dynamics import simulate
    from synth.io import atomic_write_json, atomic_write_text
    from synth.plots import write_simulation_plots
    from synth.problem import load_problem

    problem = load_problem(args.file)
    if problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    design, _ = _design_for(problem)
    sim = simulate(problem, design, args.scenario)
    out = _results_dir(args, problem, "simulation")
    obj = sim.to_json()
    atomic_write_json(out / "simulation.json", obj)
    atomic_write_text(out / "report.md", sim.report() + "\n")
    for r in sim.results:
        if r.grid:
            buf = io.StringIO()
            w = csv.DictWriter(buf, fieldnames=list(r.grid[0]))
            w.writeheader()
            w.writerows(r.grid)
            atomic_write_text(out / f"{r.scenario.name}.csv", buf.getvalue())
    write_simulation_plots(sim, out)
    _emit(args, obj, sim.report() + f"\nwritten to {out}/")
    return 0 if sim.passed else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="synth", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    def common(p):
        p.add_argument("file", help="problem file (TOML, or a solution.json)")
        p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
        p.add_argument("--out", metavar="DIR", help="results folder (default results/<name>)")
        p.add_argument("--force", action="store_true", help="write into a folder synth did not make")

    p = sub.add_parser("evaluate", help="static analysis of the [design] of a problem file")
    common(p)
    p.set_defaults(func=cmd_evaluate)
    p = sub.add_parser("solve", help="synthesise the LSM parameters as a CasADi NLP")
    common(p)
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("simulate", help="closed-loop time-domain simulation of the ACFS scenarios")
    common(p)
    p.add_argument("--scenario", action="append", metavar="NAME", help="run only this scenario (repeatable)")
    p.set_defaults(func=cmd_simulate)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``synth`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except SynthError as err:
        print(f"synth: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("synth: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
