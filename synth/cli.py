"""The command line: it translates options into the arguments of :mod:`synth.api`, and results into
files (:mod:`synth.outputs`), lines and exit codes. The library checks every argument itself.

Every command is one runner behind one prelude (:func:`runner`): read the input file, resolve the
results root (``--out``, else ``results/<name>`` with the name checked), set up ``--quiet``, ``--json``,
``--plots`` and the progress bars, and show the library's errors in the command line's terms: an
error in an argument (``<python>: band_hz: ...``) names its option (``<command line>: --band: ...``),
through :data:`FLAGS` and :data:`MENTIONS`.

Exit codes: 0 success; 1 a check failed; 2 bad input (or a result that cannot be written);
3 infeasible; 4 solver failure (or an internal error). With ``--json`` exactly one JSON object is
printed on stdout, also on failure: ``{"error": {"message", "file", "key", "exit_code"}}``.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import warnings
from pathlib import Path
from typing import Any

import synth.api as api
from synth import __version__
from synth.errors import InfeasibleError, ProblemError, SolverFailure, SynthError
from synth.io import Output, check_name, dumps_json
from synth.outputs import commit as _commit
from synth.outputs import (
    sweep_summary,
    unwritten_formats,
    write_calibration,
    write_evaluation,
    write_export,
    write_frequency_response,
    write_identification,
    write_scenario,
    write_simulation,
    write_solution,
    write_sweep,
    write_tuning,
    write_verdict,
)

EXIT_CODES = """exit codes:
  0  success          1  a requirement or check failed          2  bad input, or results that cannot be written
  3  infeasible (solve: the conflicting requirements and what to change; export: no buildable design)
  4  solver failure, or an internal error          130  interrupted (Ctrl-C)"""

#: The option that gives each argument of :mod:`synth.api`, as an error names it (``zeros/poles`` is
#: ``--zeros/--poles``; ``vary count=7`` is ``--vary count=7``).
FLAGS = {
    "band_hz": "--band",
    "structure": "--structure",
    "data": "--data",
    "errors": "--errors",
    "zeros": "--zeros",
    "poles": "--poles",
    "seed": "--seed",
    "objective": "--objective",
    "max_simulations": "--max-simulations",
    "max_verifications": "--max-verifications",
    "maxiter": "--generations",
    "scenarios": "--scenario",
    "skip_simulation": "--skip-simulation",
    "band_method": "--band-method",
    "out": "--out",
    "force": "--force",
    "formats": "--format",
    "material": "--material",
    "catalogue": "--catalogue",
    "vary": "--vary",
    "front": "--front",
    "workers": "--workers",
    "scheduler": "--scheduler",
    "name": "--name",
    "fmin_hz": "--fmin",
    "fmax_hz": "--fmax",
    "points": "--points",
    "cycles": "--cycles",
    "amplitude_deg": "--amplitude",
    "coulomb": "--coulomb",
}
#: How the library's messages mention an argument, and how the command line says it.
MENTIONS = {
    'objective="grid"': "--objective grid",
    "skip_simulation=True": "--skip-simulation",
    "force=True": "--force",
    "data=...": "--data CSV",
    "vary=...": "--vary NAME=START:STOP:COUNT",
    "front=N": "--front N",
    "catalogue=CSV": "--catalogue CSV",
    "material=...": "--material NAME",
    "redesign=True": "--redesign",
    "scheduler=...": "--scheduler ADDRESS",
}
#: The exit code of each status of a solve.
SOLVE_EXIT = {"optimal": 0, "infeasible": InfeasibleError.exit_code, "failed": SolverFailure.exit_code}


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as a ProblemError (one line, exit 2, JSON with --json)."""

    def error(self, message):
        raise ProblemError("<command line>", None, f"valid arguments (see {self.prog} --help)", message)


def _flag_key(key):
    """An error's key in the command line's terms: each argument named in it as its option."""
    if not key:
        return key
    parts = []
    for part in key.split("; "):  # "vary count=7; vary e_max=0.1 m": the points of several axes
        head, sep, rest = part.partition(" ")
        names = head.split("/")
        if not all(n in FLAGS for n in names):
            return key
        parts.append("/".join(FLAGS[n] for n in names) + sep + rest)
    return "; ".join(parts)


def _mentions(text):
    """A message with each mention of an argument (``skip_simulation=True``) said as its option."""
    if isinstance(text, str):
        for said, option in MENTIONS.items():
            text = text.replace(said, option)
    return text


def on_command_line(err: SynthError) -> SynthError:
    """The library's error as the command line shows it: an argument (file ``<python>``) as its option,
    a key that is an argument (``errors`` of a CSV file's error) as its option, a mention such as
    ``skip_simulation=True`` as ``--skip-simulation``; anything else unchanged."""
    if not isinstance(err, ProblemError):
        message = _mentions(str(err))
        return err if message == str(err) else type(err)(message)
    file, key, expected = err.file, _flag_key(err.key), _mentions(err.expected)
    if file == api.ARGUMENT:
        file = "<command line>"
    if (file, key, expected) == (err.file, err.key, err.expected):
        return err
    return ProblemError(file, key, expected, err.found)


class Run:
    """One command run: its arguments, input, results root, progress and printing (see :func:`runner`)."""

    def __init__(self, args, sub: str | None):
        self.args = args
        self.sub = sub
        self.quiet = getattr(args, "quiet", False)
        plots = getattr(args, "plots", None)
        self.plots = (not args.json) if plots is None else plots
        self.problem: Any = None  # the problem file, loaded
        self.data: Any = None  # identify: the frequency response, read and checked
        self.root: Any = None  # the results root (a Path), once resolved
        self._bar: _Bar | None = None

    def resolve(self, name: str, file, key, what: str) -> Path:
        """The results root: --out, else results/<name> with the name checked."""

        self.root = Path(self.args.out) if self.args.out else Path("results") / check_name(name, file, key, what)
        return self.root

    def target(self, sub: str | None = None) -> Path:
        """``<root>/<sub>`` (default: the command's folder; solve's is the root itself)."""
        sub = sub or self.sub
        return self.root / sub if sub else self.root

    def output(self, sub: str | None = None):
        """The staged output folder ``<root>/<sub>`` (default: the command's folder), checked now."""

        sub = sub or self.sub
        return Output(self.target(sub), force=self.args.force, root=self.root if sub else None)

    def progress(self, total: int, desc: str):
        """A progress callable for the library: a tqdm bar on stderr when it is a terminal (not with
        --quiet), shown from its first call (the library calls it with 0 when the work starts); or None."""
        if self.quiet or not sys.stderr.isatty() or total < 1:
            return None
        return _Bar(self, total, desc)

    def close_progress(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def emit(self, obj, text: str, out=None) -> None:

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


class _Bar:
    """A tqdm bar made at its first update and closed for good by the next note or bar."""

    def __init__(self, run: Run, total: int, desc: str):
        self.run, self.total, self.desc = run, total, desc
        self.bar = None
        self.done = False

    def __call__(self, n: int = 1) -> None:
        if self.bar is None and not self.done:
            from tqdm import tqdm  # lazy: tqdm (start-up time)

            self.run.close_progress()
            self.bar = tqdm(total=self.total, desc=self.desc, file=sys.stderr, leave=False, unit="")
            self.run._bar = self
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        self.done = True


#: The commands that take a problem of the cam LSM ([mechanism] kind = "cam"); the others refuse it in one line.
CAM_COMMANDS = ("solve", "evaluate", "export", "simulate", "verify", "tune", "swept-sine", "sweep")


def _read_problem(run: Run) -> None:
    run.problem = api.load_file(run.args.file)
    if getattr(run.args, "command", None) not in CAM_COMMANDS:
        api.check_cam(run.problem)
    run.resolve(run.problem.name, run.problem.path, "problem.name", "a results name")


def _read_data(run: Run) -> None:
    args = run.args
    run.data = api.identify_data(args.data, args.zeros, args.poles)
    run.resolve(Path(args.data).stem, args.data, None, "a data file name (or pass --out)")


def runner(sub: str | None, read=_read_problem):
    """The prelude of every command: ``body(run, args)`` gets a :class:`Run` with the input read
    (``read``: the problem file, or identify's data), the results root resolved (``--out``, else
    ``results/<name>``, the name checked), quiet/json/plots/progress set up; ``run.output()`` checks the
    command's folder ``<root>/<sub>``. The library's errors leave in the command line's terms
    (:func:`on_command_line`), one line each, with their exit codes (:func:`_exit_code`)."""

    def wrap(body):
        @functools.wraps(body)
        def cmd(args) -> int:
            try:
                run = Run(args, sub)
                read(run)
                return body(run, args)
            except (Exception, KeyboardInterrupt) as err:
                return _exit_code(err, args, args.json)

        return cmd

    return wrap


# -- the commands ---------------------------------------------------------------------------------


@runner("evaluation")
def cmd_evaluate(run, args) -> int:

    out = run.output()
    ev = api.evaluate(run.problem)
    _commit(out, lambda: write_evaluation(out, ev, run.plots))
    run.emit(ev.to_json(), ev.report(), out)
    return 0 if ev.passed else 1


@runner(None)
def cmd_solve(run, args) -> int:

    problem = run.problem
    out = run.output()
    solution = api.solve(problem, progress=run.progress(problem.solver.multistart, "multistart"), note=run.note)
    # the verified changes (kept in solution.extra: JSON and report)
    if solution.status == "infeasible" and not args.no_suggestions:
        api.suggest(problem, solution, progress=run.progress(6, "what to change"))
    obj = solution.to_json()
    _commit(out, lambda: write_solution(out, problem, solution, run.plots, obj))
    text = solution.report()
    code = SOLVE_EXIT.get(solution.status, SolverFailure.exit_code)
    if solution.status != "optimal":
        hint = solution.suggestion_hint()
        obj["error"] = {"message": solution.message + hint, "file": str(args.file), "key": None, "exit_code": code}
        run.fail_line(f"{args.file}: {solution.message}{hint}")
    run.emit(obj, text, out)
    return code


@runner("simulation")
def cmd_simulate(run, args) -> int:

    problem = run.problem
    count = len(api.scenarios_of(problem, args.scenario))
    out = run.output()
    try:  # each finished scenario is in the stage at once
        sim = api.simulate(
            problem,
            None,
            args.scenario,
            on_result=lambda result: write_scenario(out, result),
            note=run.note,
            progress=run.progress(count, "scenarios"),
            band_method=args.band_method,
        )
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


@runner("verification")
def cmd_verify(run, args) -> int:

    problem = run.problem
    count = 0 if args.skip_simulation else len(api.scenarios_of(problem))
    out = run.output()
    verdict = api.verify(
        problem,
        None,
        skip_simulation=args.skip_simulation,
        note=run.note,
        progress=run.progress(count, "scenarios"),
        band_method=args.band_method,
    )
    _commit(out, lambda: write_verdict(out, verdict, run.plots))
    if not verdict.passed:
        run.fail_line(f"{args.file}: {verdict.summary()}")
    run.emit(verdict.to_json(), verdict.report(), out)
    return 0 if verdict.passed else 1


@runner("tuning")
def cmd_tune(run, args) -> int:

    problem = run.problem
    out = run.output()
    result = api.tune(
        problem,
        None,
        seed=args.seed,
        objective=args.objective,
        note=run.note,
        progress=run.progress(
            args.generations + 1 + args.max_verifications
            if args.objective == "crossover"
            else args.max_simulations + args.max_verifications,
            "tuning",
        ),
        max_simulations=args.max_simulations,
        max_verifications=args.max_verifications,
        maxiter=args.generations,
    )
    _commit(out, lambda: write_tuning(out, problem, result, run.plots))
    run.emit(result.to_json(), result.report(), out)
    return 0


@runner("identify", read=_read_data)
def cmd_identify(run, args) -> int:

    out = run.output()
    ident = api.identify(run.data, args.zeros, args.poles)
    for warning in ident.warnings:
        run.note(f"{args.data}: {warning}")
    f, h = run.data
    _commit(out, lambda: write_identification(out, ident, f, h, f"synth identify {args.data}", run.plots))
    run.emit(ident.to_json(), ident.report(), out)
    return 0


@runner("swept_sine")
def cmd_swept_sine(run, args) -> int:

    problem = run.problem
    out = run.output()
    data = api.swept_sine(
        problem,
        None,
        fmin_hz=args.fmin,
        fmax_hz=args.fmax,
        points=args.points,
        cycles=args.cycles,
        amplitude_deg=args.amplitude,
        coulomb=args.coulomb,
        note=run.note,
    )
    _commit(out, lambda: write_frequency_response(out, data, f"{problem.name}: swept sine on the simulator", run.plots))
    run.emit(
        {k: [float(x) for x in data[k]] for k in ("frequency_hz", "gain", "phase_deg", "real", "imag")},
        f"synth swept-sine: {problem.name}: {args.points} frequencies {args.fmin:g}-{args.fmax:g} Hz\n"
        "frequency_response.csv: frequency (Hz), gain (N per rad/s), phase (deg), real, imag",
        out,
    )
    return 0


@runner("calibration")
def cmd_calibrate(run, args) -> int:

    problem = run.problem
    out = run.output()
    cal = api.calibrate(
        problem, None, data=args.data, errors=args.errors, band_hz=args.band, note=run.note, structure=args.structure
    )
    _commit(out, lambda: write_calibration(out, problem, cal, run.plots))
    obj = cal.to_json((out.target / "calibrated.toml").resolve())
    if cal.max_gain_error > 0.05 or cal.max_phase_error_deg > 5.0:
        run.fail_line(
            f"{problem.path}: the model misses the data by {cal.max_gain_error:.1%} in gain and "
            f"{cal.max_phase_error_deg:.3g} deg in phase"
        )
    run.emit(obj, cal.report() + "\n(calibrated.toml: the problem with these [dynamics])", out)
    return 0


@runner("export")
def cmd_export(run, args) -> int:

    out = run.output()
    result = api.export(
        run.problem,
        formats=args.format,
        catalogue=args.catalogue,
        material=args.material,
        simulate=not args.skip_simulation,
        write=False,
        redesign=args.redesign,
    )
    _commit(out, lambda: write_export(out, result, args.format))
    skipped = unwritten_formats(result, args.format) if args.format != ",".join(api.FORMATS) else []
    if skipped:  # asked for by --format: a cam's export has no sheet.csv
        run.note(
            f"{args.file}: --format {','.join(skipped)}: a cam's export writes no "
            + ", ".join(f"sheet.{f}" for f in skipped)
            + " yet (its sheet is sheet.json, .md, .xlsx and .pdf, beside cam.dxf, cam_profile.csv and buildable.json)"
        )
    if not result.passed:  # the most failed criterion first
        run.fail_line(f"{args.file}: {result.summary()}")
    run.emit(result.sheet, result.report(), out)
    return 0 if result.passed else 1


@runner("sweep")
def cmd_sweep(run, args) -> int:

    problem = run.problem
    plan = api.plan_sweep(problem, vary=args.vary, front=args.front, workers=args.workers, scheduler=args.scheduler)
    folder = api.sweep_folder(plan, args.name, run.root)  # sweep/, or sweep-<name>/: another sweep's kept
    out = run.output(folder)
    store = run.target("sweep-journal")
    run.output("sweep-journal")  # the journal's folder checked too (made with the first point)
    try:
        result = api.run_sweep(
            plan,
            store=store,
            root=run.root,
            progress=run.progress(plan.total, "sweep"),
            note=run.note,
            name=None if folder == "sweep" else folder.removeprefix("sweep-"),
        )
    except KeyboardInterrupt:
        run.note(f"interrupted: the finished points are kept in {store}/; run the same command again to resume")
        raise
    _commit(out, lambda: write_sweep(out, result, run.plots))
    df = result.frame
    failed = int((df["status"] == "failed").sum() + ((df["status"] == "optimal") & ~df["passed"]).sum())
    text = (out.target / "report.md").read_text().rstrip()
    text += f"\n{result.computed} tasks solved, {result.resumed} taken from the journal {result.journal.path}"
    if failed:
        run.note(f"{args.file}: {failed} of {len(df)} points did not solve (status failed); see {out.target}/report.md")
    run.emit(sweep_summary(result, out.target), text, out)
    return 1 if failed else 0


# -- the parser -----------------------------------------------------------------------------------

COMMANDS = {
    "evaluate": (
        "static analysis of the [design] of a problem file",
        "Curves of force, force error, stiffness and energy over the stroke; torsion-bar stress; spring\n"
        "loads; adjustment settings; every requirement checked on 2001 points.\n"
        "Writes <out>/evaluation/: evaluation.json (the --json object), evaluation.md, force.png,\n"
        "energy.png, force_settings.png, installed_lengths.png.\n"
        'A cam problem ([mechanism] kind = "cam", its design in [cam]: a solve\'s solution.json, or the\n'
        "buildable.json of its export, not sheet.json): force error, spring energy against the ideal bound,\n"
        "pressure angle, undercut, contact stress, follower loads; writes evaluation.json, evaluation.md,\n"
        "cam.png (force error, the outline and every roller) and cam_profile.csv (SI, units in its header).\n"
        "Exit: 0 every check passes, 1 a check fails, 2 bad input.",
    ),
    "solve": (
        "synthesise the LSM parameters (CasADi NLP, IPOPT, exact derivatives)",
        "Multistart, dense re-check with sample refinement, constraint report with multipliers; when\n"
        "infeasible, the conflicting requirements and up to three verified changes that make it solve.\n"
        "Writes <out>/: solve.json, solution.json (a valid problem file with the optimum), report.md,\n"
        "the evaluate figures.\n"
        'A cam problem ([mechanism] kind = "cam"): the torsion bar, the followers and the lift\'s spline\n'
        "knots by the cam's own NLP (synth.optimise.cam), re-checked on the exact pitch-curve geometry; writes\n"
        "solve.json, solution.json (the design in [cam] and [design]), report.md, cam.png, cam_profile.csv.\n"
        "Exit: 0 optimal, 2 bad input, 3 infeasible, 4 solver failure.",
    ),
    "simulate": (
        "closed-loop time-domain simulation of the ACFS scenarios",
        "Every [[scenarios]] table (or those named), for the [design] or the optimum when there is none.\n"
        "Writes <out>/simulation/: simulation.json, report.md, <scenario>.json, .png and .trace.csv (the\n"
        "time series, SI), and <scenario>.csv with the cells of an excitation grid.\n"
        'A limit reached (control window, drive speed or torque) fails, or with [verification] limits = "warn"\n'
        "is a warning, as in verify; a diverged response always fails.\n"
        "With [uncertainty], each scenario's JSON gains band (5-95 % of its force errors, peak q, ...): to first\n"
        "order from runs along the posterior's principal axes, or (--band-method samples) from every parameter\n"
        "sample; the runs are one batch on the cores. The exit code is the nominal's.\n"
        "Exit: 0 every scenario within the control window and the drive's limits (or warned of), 1 otherwise,\n"
        "2 bad input.",
    ),
    "verify": (
        "the bandwidth check and every scenario against [verification]",
        "Crossover, gain and phase margins, closed-loop bandwidth and poles of L = C Gc G, and the scenarios.\n"
        "The model loop decides; the identified [plant] too, for a design within 5 % of the K_ACFS(0) it was\n"
        "identified at (plant.identified_at_stiffness); else it is reported not applicable. A limit reached\n"
        "in a scenario fails, or is a warning, as [verification] limits says (the rule of simulate).\n"
        "A cam problem's design is verified alike (its K_ACFS(0) and inertia in the loops, its spline in the\n"
        "simulator).\n"
        "With [uncertainty], each requirement is checked on a band too (the loops' of every parameter sample, the\n"
        "scenarios' to first order along the posterior's principal axes, or --band-method samples) and has a\n"
        "verdict: passed (the band's worst side passes), failed, or uncertain (the band straddles the limit).\n"
        "Writes <out>/verification/: verification.json, report.md, bode.png, the scenarios' files.\n"
        "Exit: 0 every requirement passes, 1 one fails or is uncertain (named, with the shortfall or the band),\n"
        "2 bad input.",
    ),
    "tune": (
        "controller tuning: the largest crossover, or the smallest simulated grid error, at the margins",
        "P, D, N, tau_z, tau_p beside the file's own controller: --objective crossover (seeded differential\n"
        "evolution on the loops) or grid (the worst simulated force error over the excitation_grid scenario,\n"
        "at the [verification] margins on every loop). The answer is judged by synth verify (every\n"
        "requirement it checks: loops, settling, steady state, peak q, dynamic errors) and kept only if it\n"
        "passes: otherwise the best that passes, backtracking toward the file's controller.\n"
        "Writes <out>/tuning/: tuning.json, controller.toml (a [controller] section), bode.png.\n"
        "Exit: 0 the tuned controller passes verify, 2 bad input, 3 no controller found passes verify\n"
        "(the message names what the nearest fails).",
    ),
    "calibrate": (
        "fit [dynamics] to the identified [plant] or to swept-sine data",
        "The drive gain, time constant and damping, the speed loop, inertia and friction of the model's G1\n"
        "fitted within physical bounds (and, with --errors, the friction to measured sinusoidal errors).\n"
        "Writes <out>/calibration/: calibrated.toml (the complete problem with [dynamics] replaced, each\n"
        "value's provenance in source), calibration.json, report.md, bode.png.\n"
        "Exit: 0, 2 bad input.",
    ),
    "identify": (
        "fit a transfer function to frequency-response data (CSV)",
        "Columns: frequency (Hz) with gain or gain_db and phase (deg), or real and imag.\n"
        "Sanathanan-Koerner iterations, stable poles, nonlinear refinement.\n"
        "Writes results/<data name>/identify/ (or <out>/identify/): identification.json, plant.toml, "
        "bode.png.\n"
        "Exit: 0, 2 bad input.",
    ),
    "export": (
        "buildable design, tolerances and parameter sheets of a [design] (a hand design or a solution.json)",
        "Keeps the given design: realises its k, l0, e, r, phi with a spring to EN 13906-1 from a wire series\n"
        "(or a catalogue CSV) and a stock torsion bar, re-adjusts only l_st and q_st and states each change\n"
        "(--redesign: re-optimises the LSM around stock parts instead); hinge positions, adjustment table,\n"
        "Monte Carlo and worst-case tolerance analysis (coil bind and K(0) > 0 in every sample's acceptance),\n"
        "re-verification.\n"
        "Writes <out>/export/: sheet.json (re-evaluates with synth evaluate), sheet.md, sheet.csv,\n"
        "sheet.xlsx, sheet.pdf.\n"
        "Exit: 0 every check passes and at least [tolerances] yield_min (0.99) of the samples are in spec\n"
        "after the adjustment (with a [duty]: over the life, adjusted within the stated adjuster range, then\n"
        "relaxed), 1 otherwise (the most failed criterion named; also when the design given fails one of its\n"
        "own checks, each named: 'the design given fails ...'), 2 bad input, 3 no buildable\n"
        "design (what would do, and the verified changes when the stock parts make it infeasible).\n"
        'A cam problem ([mechanism] kind = "cam", a design in [cam]): the follower spring to EN 13906-1, the\n'
        "preload re-adjusted for the given K_ACFS(0); writes cam.dxf (outline and followers, mm),\n"
        "cam_profile.csv (every lobe, SI, units in its header), buildable.json (synth evaluate reads it;\n"
        "sheet.json is not a problem file for a cam), sheet.json, sheet.md, sheet.xlsx (a worksheet a table,\n"
        "units in the headers, the profile table), sheet.pdf (the cam's drawing, the sheet, the profile\n"
        "table); no csv sheet yet: --format naming it says so on stderr.\n"
        "Exit: 0 every check passes, 1 one fails, 2 bad input, 3 no follower spring.",
    ),
    "sweep": (
        "Pareto fronts and parameter sweeps over the parametric NLP",
        "The epsilon-constraint front of max force error against spring energy (--front N: N caps from\n"
        "the least spring energy that meets the requirements to that of the least force error), and grids\n"
        "over any problem-file key (--vary NAME=START:STOP:COUNT, repeatable: their cartesian product;\n"
        "NAME short like spring_energy_max, torsion_bar_length_max, min_stiffness, count, phi, or dotted;\n"
        "START and STOP with units, e.g. --vary torsion_bar_length_max=350mm:500mm:4). With spring groups\n"
        "a group's design parameter is a key (--vary e_2=80mm:100mm:3), and the layout an axis of lists of\n"
        "the springs of each group, separated by ';' (--vary \"groups=[8];[4,4];[2,2,4]\": each layout its\n"
        "own program, the file's per-group keys carried over, a new group taking the last one's). The [sweep]\n"
        "section of the file says the same; options replace its keys. Each point warm-starts from its neighbour,\n"
        "every point is re-checked on the dense grids. Resumable: finished points are journalled in\n"
        "<out>/sweep-journal/ and a re-run of the same sweep solves only the rest. Local worker processes\n"
        "(--workers), or an existing Dask cluster (--scheduler tcp://HOST:PORT).\n"
        'A cam problem ([mechanism] kind = "cam") is swept over its own keys (followers, profile_points,\n'
        "pressure_angle_max, base_radius, .., spring_energy_max, min_stiffness), each point by the cam's program.\n"
        "Writes <out>/sweep/ (a front alone) or <out>/sweep-<name>/ (--name; default: the axes' names,\n"
        "e.g. sweep-count, sweep-torsion_bar_length_max-front), so a sweep of other axes keeps the earlier\n"
        "one: sweep.parquet (one row per point: inputs, status, both objectives, the design, every\n"
        "requirement's margin, iterations, solve time, non-dominated, knee; SI), sweep.json (metadata),\n"
        "report.md (every point with its status and design, each front's knee marked), front.png,\n"
        "influence_<key>.png (infeasible and failed points marked).\n"
        "Exit: 0 every point solved (optimal or infeasible), 1 a point failed, 2 bad input.",
    ),
    "swept-sine": (
        "the paper's swept-sine experiment on the simulator (writes a CSV for identify)",
        "Fixed end, controller off, Fourier analysis of the force at each frequency.\n"
        "Writes <out>/swept_sine/: frequency_response.csv, .json and .png.\n"
        "Exit: 0, 2 bad input.",
    ),
}


def build_parser() -> argparse.ArgumentParser:

    fmt = argparse.RawDescriptionHelpFormatter
    parser = _Parser(
        prog="synth",
        formatter_class=fmt,
        description="Optimisation-driven synthesis of low-stiffness mechanisms (torsion bar + radial\n"
        "springs) for active constant-force systems, after Liu et al. 2018.",
        epilog="results go to results/<name>/ (or --out DIR); see 'synth COMMAND --help'.\n" + EXIT_CODES,
    )
    parser.add_argument("--version", action="version", version=f"synth {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    def command(name, func, file_help="problem file (TOML, or a solution.json)"):
        short, long = COMMANDS[name]
        p = sub.add_parser(name, help=short, description=f"{short}.\n\n{long}", formatter_class=fmt, epilog=EXIT_CODES)
        if file_help:
            p.add_argument("file", help=file_help)
        p.add_argument(
            "--json",
            action="store_true",
            help="print exactly one JSON object on stdout, SI units (figures only with --plots)",
        )
        p.add_argument(
            "--out", metavar="DIR", help="results root in place of results/<name> (results/<data name> for identify)"
        )
        p.add_argument(
            "--force",
            action="store_true",
            help="write into a folder synth did not make (its files moved in at the end, replacing files "
            "of the same names; nothing else touched)",
        )
        p.add_argument("--quiet", action="store_true", help="no progress bar or notes on stderr")
        p.add_argument(
            "--plots",
            action=argparse.BooleanOptionalAction,
            default=None,
            help="draw the figures (default: yes, no with --json)",
        )
        p.set_defaults(func=func)
        return p

    command("evaluate", cmd_evaluate)
    p = command("solve", cmd_solve)
    p.add_argument(
        "--no-suggestions",
        action="store_true",
        help="when infeasible, do not search for the changes that would make it solve",
    )
    band_method = {
        "choices": ("linearised", "samples"),
        "default": "linearised",
        "help": "with [uncertainty]: the scenarios' bands to first order from runs along the posterior's "
        "principal axes, or from every parameter sample (the check of the first; default: %(default)s)",
    }
    p = command("simulate", cmd_simulate)
    p.add_argument(
        "--scenario", action="append", metavar="NAME", help="run only this scenario (repeatable; default: all)"
    )
    p.add_argument("--band-method", **band_method)
    p = command("verify", cmd_verify)
    p.add_argument("--skip-simulation", action="store_true", help="only the bandwidth check")
    p.add_argument("--band-method", **band_method)
    p = command("tune", cmd_tune)
    p.add_argument("--seed", type=int, default=0, help="seed of the search, 0 to 2**32 - 1 (default: %(default)s)")
    p.add_argument(
        "--objective",
        choices=("crossover", "grid"),
        default="crossover",
        help="crossover: the largest bandwidth; grid: the smallest worst simulated force error over the "
        "excitation_grid scenario (default: %(default)s)",
    )
    p.add_argument(
        "--max-simulations",
        type=int,
        default=100,
        metavar="N",
        help="grid: the search's budget of candidates, each verified (default: %(default)s)",
    )
    p.add_argument(
        "--max-verifications",
        type=int,
        default=12,
        metavar="N",
        help="crossover: how many controllers synth verify may judge (default: %(default)s)",
    )
    p.add_argument(
        "--generations",
        type=int,
        default=30,
        metavar="N",
        help="generations of the crossover search's differential evolution (the grid's start: at most 20; "
        "default: %(default)s)",
    )
    p = command("calibrate", cmd_calibrate)
    p.add_argument(
        "--data", metavar="CSV", help="frequency response F/omega_cmd instead of [plant] (as identify reads)"
    )
    p.add_argument(
        "--errors",
        metavar="CSV",
        help="measured sinusoidal force errors: frequency (Hz), amplitude (m/s), "
        "force_error (N), relation (= or <=); a frequency-0 row is the static error at the fixed end "
        "(it fixes G1(0)); the sinusoidal rows fit the drive's torque_limit",
    )
    p.add_argument(
        "--structure",
        choices=("rigid", "rigid+sensor", "two_mass", "two_mass+sensor"),
        help="with [priors]: fit this structure only (default: all four, the best score chosen)",
    )
    p.add_argument(
        "--band",
        nargs=2,
        type=float,
        metavar=("LOW", "HIGH"),
        help="band fitted and checked, Hz (default: 0.1-15 for [plant], the data's range for --data)",
    )
    p = command("identify", cmd_identify, None)
    p.add_argument("data", help="CSV: frequency (Hz) with gain/gain_db and phase (deg), or real and imag")
    p.add_argument("--zeros", type=int, required=True, help="numerator degree")
    p.add_argument("--poles", type=int, required=True, help="denominator degree (1 to 12)")
    p = command("export", cmd_export, "a problem file with a [design] (a hand design, or a solution.json)")
    p.add_argument(
        "--format",
        default=",".join(api.FORMATS),
        help=f"comma-separated: {','.join(api.FORMATS)} (default: %(default)s)",
    )
    p.add_argument("--catalogue", metavar="CSV", help="choose the spring from a catalogue (problems/catalogues/)")
    p.add_argument(
        "--material",
        default=None,
        help="spring wire of a designed spring (default: EN10270-1-SH, or its dynamic-duty grade "
        "EN10270-1-DH under a cyclic [duty])",
    )
    p.add_argument("--skip-simulation", action="store_true", help="verify: only the bandwidth check")
    p.add_argument(
        "--redesign",
        action="store_true",
        help="re-optimise the LSM around a stock bar and spring instead of keeping the given design",
    )
    p = command("sweep", cmd_sweep)
    p.add_argument(
        "--vary",
        action="append",
        metavar="NAME=START:STOP:COUNT",
        help="a grid axis (repeatable): a problem-file key and its range, START and STOP with units "
        '(or NAME=V1,V2,...; the spring layout: "groups=[8];[4,4]")',
    )
    p.add_argument(
        "--front",
        type=int,
        metavar="N",
        help="points of the epsilon front at each grid point "
        "(default: the file's [sweep], else 20 when nothing is varied)",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster: its scheduler, tcp://HOST:PORT")
    p.add_argument(
        "--name",
        metavar="NAME",
        help="the sweep's name: it writes <out>/sweep-NAME/ (letters, digits, - and _; default: the axes' "
        "names, a front alone <out>/sweep/)",
    )
    p = command("swept-sine", cmd_swept_sine)
    p.add_argument("--fmin", type=float, default=0.1, help="lowest frequency, Hz (default: %(default)s)")
    p.add_argument("--fmax", type=float, default=15.0, help="highest frequency, Hz (default: %(default)s)")
    p.add_argument("--points", type=int, default=30, help="frequencies, log-spaced (default: %(default)s)")
    p.add_argument("--cycles", type=int, default=10, help="full periods analysed per frequency (default: %(default)s)")
    p.add_argument("--amplitude", type=float, default=0.5, help="LSM angle amplitude, deg (default: %(default)s)")
    p.add_argument("--coulomb", action="store_true", help="keep Coulomb friction (default: off, the linear regime)")
    return parser


def _error_json(message, file, key, code) -> None:

    sys.stdout.write(dumps_json({"error": {"message": message, "file": file, "key": key, "exit_code": code}}) + "\n")


def _exit_code(err: BaseException, args, as_json: bool) -> int:
    """An error as the command line reports it, one line on stderr (and the error object with --json),
    and its exit code: a library error in the command line's terms, 2 for results that cannot be
    written, 130 for Ctrl-C, 4 for a bug (SYNTH_DEBUG=1 raises it with its traceback)."""
    if isinstance(err, SystemExit):  # --help, --version
        return int(err.code or 0)
    if isinstance(err, SynthError):
        err = on_command_line(err)
        return _fail(str(err), getattr(err, "file", None), getattr(err, "key", None), err.exit_code, as_json)
    if isinstance(err, OSError):
        where = err.filename or "the results folder"
        return _fail(f"{where}: cannot write the results: {err.strerror or err}", str(where), "--out", 2, as_json)
    if isinstance(err, KeyboardInterrupt):
        print("synth: interrupted", file=sys.stderr)
        if as_json and not getattr(args, "emitted", False):  # never a second object after (part of) the result
            _error_json("interrupted", None, None, 130)
        return 130
    if os.environ.get("SYNTH_DEBUG") or not isinstance(err, Exception):
        raise err
    return _fail(
        f"internal error: {type(err).__name__}: {' '.join(str(err).split())[:300]} "
        "(please report it; SYNTH_DEBUG=1 shows the traceback)",
        None,
        None,
        4,
        as_json,
    )


def main(argv=None) -> int:
    """Entry point of the ``synth`` console script; returns the exit code."""

    argv = list(sys.argv[1:] if argv is None else argv)
    if not os.environ.get("SYNTH_DEBUG"):  # numerical warnings of the libraries are noise to a user
        warnings.simplefilter("ignore", RuntimeWarning)
    try:
        args = build_parser().parse_args(argv)
    except (Exception, KeyboardInterrupt, SystemExit) as err:
        return _exit_code(err, None, "--json" in argv)
    return args.func(args)  # a runner: it reports its own errors (see runner)


def _fail(message, file, key, code, as_json) -> int:
    message = " ".join(str(message).split())
    print(f"synth: error: {message}", file=sys.stderr)
    if as_json:
        _error_json(message, file, key, code)
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
