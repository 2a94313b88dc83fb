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
    from synth.io import atomic_write_json, atomic_write_text
    from synth.optimise.files import EXIT, solution_file
    from synth.optimise.solve import solve
    from synth.plots import write_evaluation_plots
    from synth.problem import load_problem

    problem = load_problem(args.file)
    solution = solve(problem)
    out = _results_dir(args, problem)
    obj = solution.to_json()
    atomic_write_json(out / "solve.json", obj)
    atomic_write_json(out / "solution.json", solution_file(problem, solution))
    atomic_write_text(out / "report.md", solution.report() + "\n")
    write_evaluation_plots(solution.evaluation, out)
    _emit(args, obj, solution.report() + f"\nwritten to {out}/")
    if solution.status != "optimal":
        print(f"synth: {problem.path}: {solution.message}", file=sys.stderr)
    return EXIT[solution.status]


def _design_for(problem):
    """The problem's [design], or the optimum of ``synth solve`` when the file has none."""
    if problem.design is not None:
        return problem.design, None
    from synth.optimise.solve import solve

    print(f"synth: {problem.path}: no [design]: using the optimum of synth solve", file=sys.stderr)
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
    out = _results_dir(args, problem, "simulation")

    def save(result):  # each finished scenario is on disk at once
        atomic_write_json(out / f"{result.scenario.name}.json", result.to_json())

    sim = simulate(problem, design, args.scenario, on_result=save)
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


def cmd_verify(args) -> int:
    from synth.io import atomic_write_json, atomic_write_text, save_figure
    from synth.plots import bode_loop, write_simulation_plots
    from synth.problem import load_problem
    from synth.verify import verify

    problem = load_problem(args.file)
    needs_design = not args.skip_simulation or problem.plant is None or problem.dynamics is not None  # model loop
    design = _design_for(problem)[0] if needs_design else problem.design
    verdict = verify(problem, design, skip_simulation=args.skip_simulation)
    out = _results_dir(args, problem, "verification")
    obj = verdict.to_json()
    atomic_write_json(out / "verification.json", obj)
    atomic_write_text(out / "report.md", verdict.report() + "\n")
    for name, loop in verdict.loops.items():
        save_figure(bode_loop(loop.bandwidth, f"{problem.name}: open loop L = C Gc G ({name} plant)"),
                    out / ("bode.png" if loop.bandwidth is verdict.bandwidth else f"bode_{name}.png"))
    if verdict.simulation is not None:
        write_simulation_plots(verdict.simulation, out)
    _emit(args, obj, verdict.report() + f"\nwritten to {out}/")
    if not verdict.passed:
        print(f"synth: {problem.path}: {verdict.summary()}", file=sys.stderr)
    return 0 if verdict.passed else 1


def cmd_tune(args) -> int:
    from synth.frequency.tune import tune
    from synth.io import atomic_write_json, atomic_write_text, save_figure
    from synth.plots import bode_loop
    from synth.problem import load_problem

    problem = load_problem(args.file)
    needs_design = problem.plant is None or args.objective == "grid"
    design = _design_for(problem)[0] if needs_design else problem.design
    result = tune(problem, design, seed=args.seed, objective=args.objective)
    out = _results_dir(args, problem, "tuning")
    obj = result.to_json()
    atomic_write_json(out / "tuning.json", obj)
    atomic_write_text(out / "controller.toml", result.toml())
    save_figure(bode_loop(result.result, f"{problem.name}: tuned open loop"), out / "bode.png")
    b, b0 = result.result, result.baseline
    text = (f"synth tune: {problem.name} ({b.plant} plant)\n"
            f"tuned:    crossover {b.crossover_hz:.4g} Hz, GM {b.gain_margin_db:.4g} dB, PM {b.phase_margin_deg:.4g} deg\n"
            f"file's:   crossover {b0.crossover_hz:.4g} Hz, GM {b0.gain_margin_db:.4g} dB, PM {b0.phase_margin_deg:.4g} deg\n"
            f"required: GM >= {result.gain_margin_min_db:.4g} dB, PM >= {result.phase_margin_min_deg:.4g} deg, "
            f"controller HF gain <= {result.hf_gain_max:.4g} (rad/s)/N; the paper's bandwidth is 3 Hz\n"
            + (f"worst grid force error: tuned {result.grid_error:.4g} N, file's {result.baseline_grid_error:.4g} N "
               f"({result.simulations} grid simulations)\n" if result.grid_error is not None else "")
            + "\n" + result.toml() + f"\nwritten to {out}/")
    _emit(args, obj, text)
    return 0


def cmd_identify(args) -> int:
    from synth.frequency.identify import fit, read_frequency_response
    from synth.io import atomic_write_json, atomic_write_text, prepare_output_dir, save_figure
    from synth.plots import bode_fit

    f, h = read_frequency_response(args.data)
    if args.zeros < 0 or args.poles < 1 or args.zeros > args.poles:
        raise ProblemError("<command line>", "--zeros/--poles", "0 <= zeros <= poles and poles >= 1",
                           f"{args.zeros} zeros, {args.poles} poles")
    if len(f) < args.zeros + args.poles + 1:
        raise ProblemError(args.data, None, f"at least {args.zeros + args.poles + 1} frequencies", str(len(f)))
    ident = fit(f, h, args.zeros, args.poles)
    out = prepare_output_dir(Path(args.out) if args.out else Path("results") / "identify" / Path(args.data).stem,
                             force=args.force)
    obj = ident.to_json()
    atomic_write_json(out / "identification.json", obj)
    atomic_write_text(out / "plant.toml", ident.toml(f"synth identify {args.data}"))
    save_figure(bode_fit(f, h, ident, f"{Path(args.data).name}: data and fit"), out / "bode.png")
    text = (f"synth identify: {args.data}: {args.zeros} zeros, {args.poles} poles, fit error {ident.fit_error:.3%}\n"
            + ident.toml() + "zeros: " + ", ".join(f"{z:.5g}" for z in ident.zeros)
            + "\npoles: " + ", ".join(f"{p:.5g}" for p in ident.poles) + f"\nwritten to {out}/")
    _emit(args, obj, text)
    return 0


def cmd_swept_sine(args) -> int:
    import csv
    import io
    import math

    import numpy as np

    from synth.frequency.sweep import virtual_sweep
    from synth.io import atomic_write_json, atomic_write_text
    from synth.problem import load_problem

    problem = load_problem(args.file)
    if problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    if not 0 < args.fmin < args.fmax:
        raise ProblemError("<command line>", "--fmin/--fmax", "0 < fmin < fmax", f"{args.fmin}, {args.fmax}")
    design, _ = _design_for(problem)
    freqs = np.logspace(math.log10(args.fmin), math.log10(args.fmax), args.points)
    data = virtual_sweep(problem, design, freqs, math.radians(args.amplitude), cycles=args.cycles,
                         coulomb=args.coulomb)
    out = _results_dir(args, problem, "swept_sine")
    buf = io.StringIO()
    w = csv.writer(buf)
    keys = ["frequency_hz", "gain", "phase_deg", "real", "imag"]
    w.writerow(["frequency", "gain", "phase", "real", "imag"])
    w.writerows(zip(*[data[k] for k in keys]))
    atomic_write_text(out / "frequency_response.csv", buf.getvalue())
    obj = {k: [float(x) for x in data[k]] for k in keys}
    atomic_write_json(out / "frequency_response.json", obj)
    _emit(args, obj, f"synth swept-sine: {problem.name}: {args.points} frequencies {args.fmin:g}-{args.fmax:g} Hz\n"
          f"written to {out}/frequency_response.csv (frequency Hz, gain N/(rad/s), phase deg)")
    return 0


def cmd_calibrate(args) -> int:
    import tomli_w

    from synth.frequency.calibrate import calibrate, problem_file_table
    from synth.io import atomic_write_json, atomic_write_text, save_figure
    from synth.plots import bode_fit
    from synth.problem import load_problem

    problem = load_problem(args.file)
    design, _ = _design_for(problem)
    cal = calibrate(problem, design, data=args.data, errors=args.errors, band_hz=args.band)
    out = _results_dir(args, problem, "calibration")
    path = atomic_write_text(out / "calibrated.toml", tomli_w.dumps(problem_file_table(cal)))
    obj = cal.to_json(path.resolve())
    atomic_write_json(out / "calibration.json", obj)
    atomic_write_text(out / "report.md", cal.report() + "\n")
    save_figure(bode_fit(cal.frequency_hz, cal.target, cal, f"{problem.name}: G1 of the calibrated model and "
                         f"{cal.data_source}"), out / "bode.png")
    _emit(args, obj, cal.report() + f"\nwritten to {out}/ (calibrated.toml: the problem with these [dynamics])")
    if cal.max_gain_error > 0.05 or cal.max_phase_error_deg > 5.0:
        print(f"synth: {problem.path}: the model misses the data by {cal.max_gain_error:.1%} in gain and "
              f"{cal.max_phase_error_deg:.3g} deg in phase", file=sys.stderr)
    return 0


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
    p = sub.add_parser("verify", help="bandwidth check and every scenario against [verification]")
    common(p)
    p.add_argument("--skip-simulation", action="store_true", help="only the bandwidth check")
    p.set_defaults(func=cmd_verify)
    p = sub.add_parser("tune", help="P, D, N, tau_z, tau_p at the required margins: the largest crossover, or the "
                                    "smallest simulated grid error")
    common(p)
    p.add_argument("--seed", type=int, default=0, help="seed of the differential evolution")
    p.add_argument("--objective", choices=("crossover", "grid"), default="crossover",
                   help="crossover: the largest bandwidth (default); grid: the smallest worst simulated force "
                        "error over the excitation_grid scenario")
    p.set_defaults(func=cmd_tune)
    p = sub.add_parser("calibrate", help="fit [dynamics] to the identified [plant] or swept-sine data")
    common(p)
    p.add_argument("--data", metavar="CSV", help="frequency response F/omega_cmd instead of [plant] (as identify reads)")
    p.add_argument("--errors", metavar="CSV", help="measured sinusoidal force errors: frequency (Hz), amplitude "
                   "(m/s), force_error (N), relation (= or <=); fits the reel's Coulomb friction")
    p.add_argument("--band", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   help="band fitted and checked, Hz (default: 0.1-15 for [plant], the data's range for --data)")
    p.set_defaults(func=cmd_calibrate)
    p = sub.add_parser("identify", help="fit a transfer function to frequency-response data (CSV)")
    p.add_argument("data", help="CSV: frequency (Hz) with gain/gain_db and phase (deg), or real and imag")
    p.add_argument("--zeros", type=int, required=True)
    p.add_argument("--poles", type=int, required=True)
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", help="results folder (default results/identify/<data name>)")
    p.add_argument("--force", action="store_true", help="write into a folder synth did not make")
    p.set_defaults(func=cmd_identify)
    p = sub.add_parser("swept-sine", help="virtual swept-sine experiment on the simulator (writes a CSV)")
    common(p)
    p.add_argument("--fmin", type=float, default=0.1, help="Hz (default 0.1)")
    p.add_argument("--fmax", type=float, default=15.0, help="Hz (default 15)")
    p.add_argument("--points", type=int, default=30)
    p.add_argument("--cycles", type=int, default=10, help="full periods analysed per frequency")
    p.add_argument("--amplitude", type=float, default=0.5, help="LSM angle amplitude, deg (default 0.5)")
    p.add_argument("--coulomb", action="store_true", help="keep Coulomb friction (default off: linear regime)")
    p.set_defaults(func=cmd_swept_sine)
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
