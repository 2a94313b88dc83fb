"""The command line: one small runner per command; the library does the work (synth.api, synth.outputs).

Exit codes: 0 success; 1 a check failed; 2 bad input (or a result that cannot be written);
3 infeasible; 4 solver failure (or an internal error). With ``--json`` exactly one JSON object is
printed on stdout, also on failure: ``{"error": {"message", "file", "key", "exit_code"}}``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from synth.errors import ProblemError, SynthError

EXIT_CODES = """exit codes:
  0  success          1  a requirement or check failed          2  bad input, or results that cannot be written
  3  infeasible (solve: the conflicting requirements and what to change; export: no buildable design)
  4  solver failure, or an internal error          130  interrupted (Ctrl-C)"""


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as a ProblemError (one line, exit 2, JSON with --json)."""

    def error(self, message):
        raise ProblemError("<command line>", None, f"valid arguments (see {self.prog} --help)", message)


class Run:
    """One command run: arguments, the problem's results root, progress, printing."""

    def __init__(self, args):
        self.args = args
        self.quiet = getattr(args, "quiet", False)
        plots = getattr(args, "plots", None)
        self.plots = (not args.json) if plots is None else plots

    def output(self, name: str, sub: str | None):
        """The output folder ``<root>/<sub>`` (root: --out, else results/<name>), checked now."""
        from synth.io import Output, check_name

        root = Path(self.args.out) if self.args.out else Path("results") / check_name(name, key="name",
                                                                                        what="a results name")
        target = root / sub if sub else root
        return Output(target, force=self.args.force, root=root if sub else None)

    def progress(self, total: int, desc: str):
        """A tqdm bar on stderr when it is a terminal (not with --quiet); returns its update, or None."""
        if self.quiet or not sys.stderr.isatty() or total < 1:
            return None
        from tqdm import tqdm

        bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False, unit="")
        self._bar = bar
        return bar.update

    def close_progress(self):
        bar = getattr(self, "_bar", None)
        if bar is not None:
            bar.close()
            self._bar = None

    def emit(self, obj, text: str, out=None) -> None:
        from synth.io import dumps_json

        self.close_progress()
        self.args.emitted = True  # an interrupt from here on adds no error object
        if self.args.json:
            sys.stdout.write(dumps_json(obj) + "\n")
        else:
            sys.stdout.write(text + (f"\nwritten to {out.target}/" if out is not None else "") + "\n")

    def fail_line(self, message: str) -> None:
        """Why the run failed, one line on stderr (also with --quiet)."""
        self.close_progress()
        print(f"synth: {' '.join(message.split())}", file=sys.stderr)

    def note(self, message: str) -> None:
        """One line on stderr (not with --quiet)."""
        if not self.quiet:
            self.close_progress()
            print(f"synth: {message}", file=sys.stderr)


def _load(path):
    from synth.problem.loader import load_problem

    return load_problem(path)


def _design(run, problem):
    """The problem's [design], or the optimum of a solve (said on stderr)."""
    from synth.api import design_for

    if problem.design is None:
        run.note(f"{problem.path}: no [design]: using the optimum of synth solve")
    return design_for(problem)[0]


def _commit(out, write):
    """Write into the staged folder and swap it in; on any failure the previous result stays."""
    try:
        write()
    except BaseException:
        out.abort()
        raise
    return out.commit()


# -- the commands ---------------------------------------------------------------------------------

def cmd_evaluate(args) -> int:
    from synth.api import evaluate
    from synth.outputs import write_evaluation

    run = Run(args)
    problem = _load(args.file)
    if problem.design is None:
        raise ProblemError(args.file, "[design]", "a [design] section to evaluate (synth solve finds one)", "nothing")
    out = run.output(problem.name, "evaluation")
    ev = evaluate(problem)
    _commit(out, lambda: write_evaluation(out, ev, run.plots))
    run.emit(ev.to_json(), ev.report(), out)
    return 0 if ev.passed else 1


def cmd_solve(args) -> int:
    from synth.api import solve
    from synth.optimise.files import EXIT
    from synth.outputs import write_solution

    run = Run(args)
    problem = _load(args.file)
    out = run.output(problem.name, None)
    solution = solve(problem, progress=run.progress(problem.solver.multistart, "multistart"))
    obj = solution.to_json()
    if solution.status == "infeasible" and not args.no_suggestions:
        from synth.optimise.suggest import suggestions

        found = suggestions(problem, solution, progress=run.progress(6, "what to change"))
        obj["solver"]["suggestions"] = found
        solution.extra["suggestions"] = found
    _commit(out, lambda: write_solution(out, problem, solution, run.plots, obj))
    text = solution.report()
    found = obj["solver"].get("suggestions") or []
    if found:
        text += "\nTo make it feasible, change one of (each verified by a solve):\n" + "\n".join(
            f"  {s['key']} = \"{s['value']}\"  (max force error then {s['max_force_error']:.4g} N)"
            + (f"; {s['note']}" if s.get("note") else "") for s in found)
    if solution.status != "optimal":
        hint = f"; try {found[0]['key']} = \"{found[0]['value']}\"" if found else ""
        obj["error"] = {"message": solution.message + hint, "file": str(args.file), "key": None,
                        "exit_code": EXIT[solution.status]}
        run.fail_line(f"{args.file}: {solution.message}{hint}")
    run.emit(obj, text, out)
    return EXIT[solution.status]


def _scenario_names(problem, names):
    from synth.dynamics.simulate import DEFAULT_SCENARIOS

    known = {s.name for s in (problem.scenarios or DEFAULT_SCENARIOS)}
    for n in names or ():
        if n not in known:
            raise ProblemError(problem.path, "--scenario", f"one of {', '.join(sorted(known))}", repr(n)[:80])
    return len(names) if names else len(known)


def cmd_simulate(args) -> int:
    from synth.api import simulate
    from synth.outputs import write_scenario, write_simulation

    run = Run(args)
    problem = _load(args.file)
    if problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    count = _scenario_names(problem, args.scenario)
    out = run.output(problem.name, "simulation")
    design = _design(run, problem)
    update = run.progress(count, "scenarios")

    def finished(result):  # each finished scenario is in the stage at once
        write_scenario(out, result)
        if update:
            update(1)

    try:
        sim = simulate(problem, design, args.scenario, on_result=finished)
    except KeyboardInterrupt:
        kept = out.keep_partial()
        if kept is not None:
            before = f"{out.target}/ keeps the previous result" if out.target.exists() else "nothing else was written"
            run.note(f"interrupted: the finished scenarios are in {kept}/; {before}")
        raise
    except BaseException:
        out.abort()
        raise
    _commit(out, lambda: write_simulation(out, sim, run.plots))
    run.emit(sim.to_json(), sim.report(), out)
    return 0 if sim.passed else 1


def cmd_verify(args) -> int:
    from synth.api import verify
    from synth.outputs import write_verdict

    run = Run(args)
    problem = _load(args.file)
    if problem.plant is None and problem.dynamics is None:
        raise ProblemError(args.file, "[plant]", "an identified [plant] or a [dynamics] section for the loop", "neither")
    if not args.skip_simulation and problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section for the scenarios (or --skip-simulation)",
                           "nothing")
    count = 0 if args.skip_simulation else _scenario_names(problem, None)
    out = run.output(problem.name, "verification")
    needs_design = not args.skip_simulation or problem.plant is None or problem.dynamics is not None  # model loop
    design = _design(run, problem) if needs_design else problem.design
    update = run.progress(count, "scenarios")
    verdict = verify(problem, design, skip_simulation=args.skip_simulation,
                     on_result=(lambda r: update(1)) if update else None)
    _commit(out, lambda: write_verdict(out, verdict, run.plots))
    if not verdict.passed:
        run.fail_line(f"{args.file}: {verdict.summary()}")
    run.emit(verdict.to_json(), verdict.report(), out)
    return 0 if verdict.passed else 1


def cmd_tune(args) -> int:
    from synth.api import tune
    from synth.outputs import write_tuning

    run = Run(args)
    problem = _load(args.file)
    if problem.plant is None and problem.dynamics is None:
        raise ProblemError(args.file, "[plant]", "an identified [plant] or a [dynamics] section to tune on", "neither")
    if args.objective == "grid" and problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to simulate the grid (--objective grid)",
                           "nothing")
    if args.objective == "grid" and not any(s.kind == "excitation_grid" for s in problem.scenarios):
        raise ProblemError(args.file, "[[scenarios]]", "an excitation_grid scenario to tune on (--objective grid)",
                           "none")
    out = run.output(problem.name, "tuning")
    needs_design = problem.plant is None or args.objective == "grid"
    design = _design(run, problem) if needs_design else problem.design
    result = tune(problem, design, seed=args.seed, objective=args.objective,
                  progress=run.progress(61 if args.objective == "crossover" else 100, "tuning"))
    _commit(out, lambda: write_tuning(out, problem, result, run.plots))
    run.emit(result.to_json(), result.report(), out)
    return 0


def cmd_identify(args) -> int:
    from synth.api import identify
    from synth.frequency.identify import read_frequency_response
    from synth.io import check_name
    from synth.outputs import write_identification

    run = Run(args)
    if not 0 <= args.zeros <= args.poles or not 1 <= args.poles <= 12:
        raise ProblemError("<command line>", "--zeros/--poles", "0 <= zeros <= poles and 1 <= poles <= 12",
                           f"{args.zeros} zeros, {args.poles} poles")
    from synth.frequency.identify import check_response

    f, h = check_response(*read_frequency_response(args.data), args.zeros, args.poles, args.data)
    name = Path(args.data).stem if args.out else check_name(Path(args.data).stem, args.data, None,
                                                             "a data file name (or pass --out)")
    out = run.output(name, "identify")
    ident = identify((f, h), args.zeros, args.poles)
    _commit(out, lambda: write_identification(out, ident, f, h, f"synth identify {args.data}", run.plots))
    run.emit(ident.to_json(), ident.report(), out)
    return 0


def cmd_swept_sine(args) -> int:
    import numpy as np

    from synth.frequency.sweep import virtual_sweep
    from synth.outputs import write_frequency_response

    run = Run(args)
    for name in ("fmin", "fmax", "amplitude"):
        v = getattr(args, name)
        if not math.isfinite(v) or v <= 0:
            raise ProblemError("<command line>", f"--{name}", "a finite positive number", repr(v))
    if not args.fmin < args.fmax <= 1e3:
        raise ProblemError("<command line>", "--fmin/--fmax", "0 < fmin < fmax <= 1000 Hz", f"{args.fmin}, {args.fmax}")
    if not 1 <= args.cycles <= 1000 or not 2 <= args.points <= 1000 or not args.amplitude <= 10:
        raise ProblemError("<command line>", "--cycles/--points/--amplitude",
                           "1 to 1000 cycles, 2 to 1000 points, an amplitude of at most 10 deg",
                           f"{args.cycles}, {args.points}, {args.amplitude}")
    problem = _load(args.file)
    if problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    steps = (args.cycles + 2) * args.points / args.fmin / problem.dynamics.servo_period
    if steps > 1e8:
        raise ProblemError("<command line>", "--fmin/--cycles/--points", "a sweep of at most 1e8 servo periods",
                           f"{steps:.3g}")
    out = run.output(problem.name, "swept_sine")
    design = _design(run, problem)
    freqs = np.logspace(math.log10(args.fmin), math.log10(args.fmax), args.points)
    data = virtual_sweep(problem, design, freqs, math.radians(args.amplitude), cycles=args.cycles, coulomb=args.coulomb)
    _commit(out, lambda: write_frequency_response(out, data, f"{problem.name}: swept sine on the simulator", run.plots))
    run.emit({k: [float(x) for x in data[k]] for k in ("frequency_hz", "gain", "phase_deg", "real", "imag")},
             f"synth swept-sine: {problem.name}: {args.points} frequencies {args.fmin:g}-{args.fmax:g} Hz\n"
             "frequency_response.csv: frequency (Hz), gain (N per rad/s), phase (deg), real, imag", out)
    return 0


def cmd_calibrate(args) -> int:
    from synth.frequency.calibrate import calibrate
    from synth.outputs import write_calibration

    run = Run(args)
    problem = _load(args.file)
    if problem.dynamics is None:
        raise ProblemError(args.file, "[dynamics]", "a [dynamics] section to calibrate", "nothing")
    if args.data is None and problem.plant is None:
        raise ProblemError(args.file, "[plant]", "an identified [plant] to fit (or --data CSV)", "nothing")
    if args.band is not None and not (math.isfinite(args.band[0]) and math.isfinite(args.band[1])
                                      and 0 < args.band[0] < args.band[1] <= 1e3):
        raise ProblemError("<command line>", "--band", "0 < LOW < HIGH <= 1000 Hz", repr(args.band))
    out = run.output(problem.name, "calibration")
    design = _design(run, problem)
    cal = calibrate(problem, design, data=args.data, errors=args.errors, band_hz=args.band)
    _commit(out, lambda: write_calibration(out, problem, cal, run.plots))
    obj = cal.to_json((out.target / "calibrated.toml").resolve())
    if cal.max_gain_error > 0.05 or cal.max_phase_error_deg > 5.0:
        run.fail_line(f"{problem.path}: the model misses the data by {cal.max_gain_error:.1%} in gain and "
                      f"{cal.max_phase_error_deg:.3g} deg in phase")
    run.emit(obj, cal.report() + "\n(calibrated.toml: the problem with these [dynamics])", out)
    return 0


def cmd_export(args) -> int:
    from synth.manufacture import export

    run = Run(args)
    formats = [f.strip() for f in args.format.split(",") if f.strip()]
    target = Path(args.out) / "export" if args.out else None
    result = export(args.file, formats=formats, out=target, catalogue=args.catalogue, material=args.material,
                    simulate=not args.skip_simulation, force=args.force, root=Path(args.out) if args.out else None)
    run.emit(result.sheet, result.report())
    return 0 if result.passed else 1


def cmd_sweep(args) -> int:
    from synth.explore import plan_for, run, spec_for
    from synth.explore.table import pareto_points
    from synth.io import Output
    from synth.outputs import write_sweep

    run_ = Run(args)
    problem = _load(args.file)
    spec = spec_for(problem, vary=args.vary, front=args.front, workers=args.workers, scheduler=args.scheduler,
                    file="<command line>")
    out = run_.output(problem.name, "sweep")
    root = Path(args.out) if args.out else Path("results") / problem.name
    store = root / "sweep-journal"
    Output(store, force=args.force, root=root)  # the journal's folder checked too (made with the first point)
    plan = plan_for(problem, spec)
    try:
        result = run(problem, spec, store=store, progress=run_.progress(plan.total, "sweep"), plan=plan, root=root)
    except KeyboardInterrupt:
        run_.note(f"interrupted: the finished points are kept in {store}/; run the same command again to resume")
        raise
    _commit(out, lambda: write_sweep(out, result, run_.plots))
    df = result.frame
    table_path = out.target / "sweep.parquet"
    obj = {"rows": len(df), "table": str(table_path), "pareto": pareto_points(df),
           "metadata": str(out.target / "sweep.json"), "computed": result.computed, "resumed": result.resumed,
           "journal": str(result.journal.path)}
    failed = int((df["status"] == "failed").sum() + ((df["status"] == "optimal") & ~df["passed"]).sum())
    text = (out.target / "report.md").read_text().rstrip()
    text += f"\n{result.computed} tasks solved, {result.resumed} taken from the journal {result.journal.path}"
    if failed:
        run_.note(f"{args.file}: {failed} of {len(df)} points did not solve (status failed); see {out.target}/report.md")
    run_.emit(obj, text, out)
    return 1 if failed else 0


# -- the parser -----------------------------------------------------------------------------------

COMMANDS = {
    "evaluate": ("static analysis of the [design] of a problem file",
                 "Curves of force, force error, stiffness and energy over the stroke; torsion-bar stress; spring\n"
                 "loads; adjustment settings; every requirement checked on 2001 points.\n"
                 "Writes <out>/evaluation/: evaluation.json (the --json object), evaluation.md, force.png,\n"
                 "energy.png, force_settings.png, installed_lengths.png.\n"
                 "Exit: 0 every check passes, 1 a check fails, 2 bad input."),
    "solve": ("synthesise the LSM parameters (CasADi NLP, IPOPT, exact derivatives)",
              "Multistart, dense re-check with sample refinement, constraint report with multipliers; when\n"
              "infeasible, the conflicting requirements and up to three verified changes that make it solve.\n"
              "Writes <out>/: solve.json, solution.json (a valid problem file with the optimum), report.md,\n"
              "the evaluate figures.\n"
              "Exit: 0 optimal, 2 bad input, 3 infeasible, 4 solver failure."),
    "simulate": ("closed-loop time-domain simulation of the ACFS scenarios",
                 "Every [[scenarios]] table (or those named), for the [design] or the optimum when there is none.\n"
                 "Writes <out>/simulation/: simulation.json, report.md, <scenario>.json, .png and .trace.csv (the\n"
                 "time series, SI), and <scenario>.csv with the cells of an excitation grid.\n"
                 "Exit: 0 every scenario within the control window and the drive's limits, 1 otherwise, 2 bad input."),
    "verify": ("the bandwidth check and every scenario against [verification]",
               "Crossover, gain and phase margins, closed-loop bandwidth and poles of L = C Gc G, and the scenarios.\n"
               "Writes <out>/verification/: verification.json, report.md, bode.png, the scenarios' files.\n"
               "Exit: 0 every requirement passes, 1 one fails (named, with the shortfall), 2 bad input."),
    "tune": ("controller tuning: the largest crossover, or the smallest simulated grid error, at the margins",
             "P, D, N, tau_z, tau_p beside the file's own controller: --objective crossover (seeded differential\n"
             "evolution on the loop) or grid (the worst simulated force error over the excitation_grid scenario,\n"
             "at the [verification] margins on every loop).\n"
             "Writes <out>/tuning/: tuning.json, controller.toml (a [controller] section), bode.png.\n"
             "Exit: 0, 2 bad input, 3 no controller meets the requirements."),
    "calibrate": ("fit [dynamics] to the identified [plant] or to swept-sine data",
                  "The drive gain, time constant and damping, the speed loop, inertia and friction of the model's G1\n"
                  "fitted within physical bounds (and, with --errors, the friction to measured sinusoidal errors).\n"
                  "Writes <out>/calibration/: calibrated.toml (the complete problem with [dynamics] replaced, each\n"
                  "value's provenance in source), calibration.json, report.md, bode.png.\n"
                  "Exit: 0, 2 bad input."),
    "identify": ("fit a transfer function to frequency-response data (CSV)",
                 "Columns: frequency (Hz) with gain or gain_db and phase (deg), or real and imag.\n"
                 "Sanathanan-Koerner iterations, stable poles, nonlinear refinement.\n"
                 "Writes results/<data name>/identify/ (or <out>/identify/): identification.json, plant.toml, bode.png.\n"
                 "Exit: 0, 2 bad input."),
    "export": ("buildable design, tolerances and parameter sheets of a solution.json",
               "Spring to EN 13906-1 from a wire series (or a catalogue CSV), stock torsion bar, hinge positions,\n"
               "adjustment table, Monte Carlo and worst-case tolerance analysis, re-verification.\n"
               "Writes <out>/export/: sheet.json (re-evaluates with synth evaluate), sheet.md, sheet.csv,\n"
               "sheet.xlsx, sheet.pdf.\n"
               "Exit: 0 every check passes, 1 a check fails, 2 bad input, 3 no buildable design."),
    "sweep": ("Pareto fronts and parameter sweeps over the parametric NLP",
              "The epsilon-constraint front of max force error against spring energy (--front N: N caps from\n"
              "the least spring energy that meets the requirements to that of the least force error), and grids\n"
              "over any problem-file key (--vary NAME=START:STOP:COUNT, repeatable: their cartesian product;\n"
              "NAME short like spring_energy_max, torsion_bar_length_max, min_stiffness, count, phi, or dotted;\n"
              "START and STOP with units, e.g. --vary torsion_bar_length_max=350mm:500mm:4). The [sweep] section\n"
              "of the file says the same; options replace its keys. Each point warm-starts from its neighbour,\n"
              "every point is re-checked on the dense grids. Resumable: finished points are journalled in\n"
              "<out>/sweep-journal/ and a re-run of the same sweep solves only the rest. Local worker processes\n"
              "(--workers), or an existing Dask cluster (--scheduler tcp://HOST:PORT).\n"
              "Writes <out>/sweep/: sweep.parquet (one row per point: inputs, status, both objectives, the design,\n"
              "every requirement's margin, iterations, solve time; SI), sweep.json (metadata), report.md,\n"
              "front.png, influence_<key>.png.\n"
              "Exit: 0 every point solved (optimal or infeasible), 1 a point failed, 2 bad input."),
    "swept-sine": ("the paper's swept-sine experiment on the simulator (writes a CSV for identify)",
                   "Fixed end, controller off, Fourier analysis of the force at each frequency.\n"
                   "Writes <out>/swept_sine/: frequency_response.csv, .json and .png.\n"
                   "Exit: 0, 2 bad input."),
}


def build_parser() -> argparse.ArgumentParser:
    from synth import __version__

    fmt = argparse.RawDescriptionHelpFormatter
    parser = _Parser(prog="synth", formatter_class=fmt,
                     description="Optimisation-driven synthesis of low-stiffness mechanisms (torsion bar + radial\n"
                                 "springs) for active constant-force systems, after Liu et al. 2018.",
                     epilog="results go to results/<name>/ (or --out DIR); see 'synth COMMAND --help'.\n" + EXIT_CODES)
    parser.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    def command(name, func, file_help="problem file (TOML, or a solution.json)"):
        short, long = COMMANDS[name]
        p = sub.add_parser(name, help=short, description=f"{short}.\n\n{long}", formatter_class=fmt,
                           epilog=EXIT_CODES)
        if file_help:
            p.add_argument("file", help=file_help)
        p.add_argument("--json", action="store_true",
                       help="print exactly one JSON object on stdout, SI units (figures only with --plots)")
        p.add_argument("--out", metavar="DIR",
                       help="results root in place of results/<name> (results/<data name> for identify)")
        p.add_argument("--force", action="store_true",
                       help="write into a folder synth did not make (its files moved in at the end, replacing files "
                            "of the same names; nothing else touched)")
        p.add_argument("--quiet", action="store_true", help="no progress bar or notes on stderr")
        p.add_argument("--plots", action=argparse.BooleanOptionalAction, default=None,
                       help="draw the figures (default: yes, no with --json)")
        p.set_defaults(func=func)
        return p

    command("evaluate", cmd_evaluate)
    p = command("solve", cmd_solve)
    p.add_argument("--no-suggestions", action="store_true",
                   help="when infeasible, do not search for the changes that would make it solve")
    p = command("simulate", cmd_simulate)
    p.add_argument("--scenario", action="append", metavar="NAME",
                   help="run only this scenario (repeatable; default: all)")
    p = command("verify", cmd_verify)
    p.add_argument("--skip-simulation", action="store_true", help="only the bandwidth check")
    p = command("tune", cmd_tune)
    p.add_argument("--seed", type=int, default=0, help="seed of the search, 0 to 2**32 - 1 (default: %(default)s)")
    p.add_argument("--objective", choices=("crossover", "grid"), default="crossover",
                   help="crossover: the largest bandwidth; grid: the smallest worst simulated force error over the "
                        "excitation_grid scenario (default: %(default)s)")
    p = command("calibrate", cmd_calibrate)
    p.add_argument("--data", metavar="CSV", help="frequency response F/omega_cmd instead of [plant] (as identify reads)")
    p.add_argument("--errors", metavar="CSV", help="measured sinusoidal force errors: frequency (Hz), amplitude (m/s), "
                   "force_error (N), relation (= or <=); fits the reel's Coulomb friction")
    p.add_argument("--band", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   help="band fitted and checked, Hz (default: 0.1-15 for [plant], the data's range for --data)")
    p = command("identify", cmd_identify, None)
    p.add_argument("data", help="CSV: frequency (Hz) with gain/gain_db and phase (deg), or real and imag")
    p.add_argument("--zeros", type=int, required=True, help="numerator degree")
    p.add_argument("--poles", type=int, required=True, help="denominator degree (1 to 12)")
    p = command("export", cmd_export, "a solution.json of synth solve (or a file whose [design] is the optimum)")
    p.add_argument("--format", default="md,csv,json,xlsx,pdf", help="comma-separated: md,csv,json,xlsx,pdf "
                   "(default: %(default)s)")
    p.add_argument("--catalogue", metavar="CSV", help="choose the spring from a catalogue (problems/catalogues/)")
    p.add_argument("--material", default="EN10270-1-SH", help="spring wire of a designed spring (default: %(default)s)")
    p.add_argument("--skip-simulation", action="store_true", help="verify: only the bandwidth check")
    p = command("sweep", cmd_sweep)
    p.add_argument("--vary", action="append", metavar="NAME=START:STOP:COUNT",
                   help="a grid axis (repeatable): a problem-file key and its range, START and STOP with units "
                        "(or NAME=V1,V2,...)")
    p.add_argument("--front", type=int, metavar="N", help="points of the epsilon front at each grid point "
                   "(default: the file's [sweep], else 20 when nothing is varied)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster: its scheduler, tcp://HOST:PORT")
    p = command("swept-sine", cmd_swept_sine)
    p.add_argument("--fmin", type=float, default=0.1, help="lowest frequency, Hz (default: %(default)s)")
    p.add_argument("--fmax", type=float, default=15.0, help="highest frequency, Hz (default: %(default)s)")
    p.add_argument("--points", type=int, default=30, help="frequencies, log-spaced (default: %(default)s)")
    p.add_argument("--cycles", type=int, default=10, help="full periods analysed per frequency (default: %(default)s)")
    p.add_argument("--amplitude", type=float, default=0.5, help="LSM angle amplitude, deg (default: %(default)s)")
    p.add_argument("--coulomb", action="store_true", help="keep Coulomb friction (default: off, the linear regime)")
    return parser


def _error_json(message, file, key, code) -> None:
    from synth.io import dumps_json

    sys.stdout.write(dumps_json({"error": {"message": message, "file": file, "key": key, "exit_code": code}}) + "\n")


def main(argv=None) -> int:
    """Entry point of the ``synth`` console script; returns the exit code."""
    import warnings

    argv = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in argv
    if not os.environ.get("SYNTH_DEBUG"):  # numerical warnings of the libraries are noise to a user
        warnings.simplefilter("ignore", RuntimeWarning)
    args = None
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except SystemExit as err:  # --help, --version
        return int(err.code or 0)
    except SynthError as err:
        file, key = getattr(err, "file", None), getattr(err, "key", None)
        return _fail(str(err), file, key, err.exit_code, as_json)
    except OSError as err:
        where = err.filename or "the results folder"
        return _fail(f"{where}: cannot write the results: {err.strerror or err}", str(where), "--out", 2, as_json)
    except KeyboardInterrupt:
        print("synth: interrupted", file=sys.stderr)
        if as_json and not getattr(args, "emitted", False):  # never a second object after (part of) the result
            _error_json("interrupted", None, None, 130)
        return 130
    except Exception as err:  # a bug: still one line (SYNTH_DEBUG=1 shows the traceback)
        if os.environ.get("SYNTH_DEBUG"):
            raise
        return _fail(f"internal error: {type(err).__name__}: {' '.join(str(err).split())[:300]} "
                     "(please report it; SYNTH_DEBUG=1 shows the traceback)", None, None, 4, as_json)


def _fail(message, file, key, code, as_json) -> int:
    message = " ".join(str(message).split())
    print(f"synth: error: {message}", file=sys.stderr)
    if as_json:
        _error_json(message, file, key, code)
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
