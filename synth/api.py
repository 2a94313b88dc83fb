"""The Python API of synth, for notebooks and scripts (exported from :mod:`synth`).

Each function takes a :class:`~synth.problem.Problem` (from :func:`load`) or data and returns a
result object: short repr (status first), ``to_json()``, ``to_pandas()``, ``plot()`` (matplotlib
figures), ``report()`` (text in engineering units), and the raw solver data it came from.

Every function checks its own arguments before any work: a bad one is a one-line
:class:`~synth.errors.ProblemError` naming the argument (``<python>: band_hz: expected ...``), or the
problem file and its key when the problem lacks what the call needs (``p.toml: [dynamics]: ...``).
The command line calls these same functions and shows an argument as its option (``--band``).

>>> import synth
>>> problem = synth.load("problems/liu2018.toml")
>>> solution = synth.solve(problem)                    # doctest: +SKIP
>>> synth.evaluate(problem, solution.design)           # doctest: +SKIP
>>> synth.verify(problem, solution.design)             # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
from pathlib import Path

import numpy as np

from synth.errors import ARGUMENT, ProblemError
from synth.evaluation import DENSE_POINTS
from synth.evaluation import evaluate as _evaluate
from synth.explore import folder_name, plan_for, run, spec_for
from synth.explore.front import pick as _pick
from synth.explore.plan import Plan
from synth.io import Output, check_name
from synth.manufacture import FORMATS, check_formats, check_material, problem_of
from synth.manufacture import cam as _cam_export
from synth.manufacture import export as _export
from synth.model.design import Design
from synth.optimise import cam as _cam
from synth.optimise import cam_suggest
from synth.optimise.nlp import LSMProgram
from synth.optimise.solution import Solution
from synth.optimise.solve import cost_note
from synth.optimise.solve import solve as _solve
from synth.optimise.suggest import suggestions
from synth.outputs import commit, write_export
from synth.problem.cam import CamProblem, check_cam, checked_design
from synth.problem.loader import load as _load
from synth.problem.loader import load_problem
from synth.problem.reader import read_file
from synth.problem.schema import MAX_POINTS, MAX_QUIET_SECONDS
from synth.requirements import DEFAULT, Registry


def _argument(name, expected, found) -> ProblemError:
    return ProblemError(ARGUMENT, name, expected, found)


def load(source):
    """A validated Problem from a file path, TOML text or a dict of tables.

    Parameters
    ----------
    source : str, path, dict or Problem
        A problem file's path, TOML text (a string holding a newline or starting with ``[``), a dict of
        tables, or a Problem (returned as it is).

    Returns
    -------
    Problem
        Validated, all values SI.

    Raises
    ------
    ProblemError
        One line naming the file and the key, exactly as the command line reports it, on bad input.

    Examples
    --------
    >>> import synth
    >>> problem = synth.load("problems/liu2018.toml")
    >>> problem.name
    'liu2018'
    """

    try:
        return _load(source)
    except ProblemError as err:
        better = _cam_sheet(source, err)
        if better is err:
            raise
        raise better from None


def load_file(path):
    """A validated Problem from a file, whatever its name (a path is never taken as TOML text)."""

    try:
        return load_problem(path)
    except ProblemError as err:
        better = _cam_sheet(path, err)
        if better is err:
            raise
        raise better from None


def _cam_sheet(source, err: ProblemError) -> ProblemError:
    """``err`` (a file that is no problem), or, when the file is the parameter sheet of a cam's export
    (sheet.json: ``"mechanism": "cam"`` and a ``"sheet"`` header), the one line naming the problem file that
    export wrote beside it, buildable.json (the realised cam: what ``synth evaluate`` takes)."""
    data = source
    if isinstance(source, (str, os.PathLike)) and not (isinstance(source, str) and "\n" in source):
        try:
            data = read_file(source)  # again, on this error's path only
        except ProblemError:
            return err
    if not (isinstance(data, dict) and data.get("mechanism") == "cam" and isinstance(data.get("sheet"), dict)):
        return err
    beside = Path(source).with_name("buildable.json") if isinstance(source, (str, os.PathLike)) else "buildable.json"
    return ProblemError(
        err.file,
        None,
        f"a problem file: a cam's export writes its realised cam as buildable.json beside its sheet "
        f"(synth evaluate {beside})",
        "the parameter sheet of a cam's export",
    )


def _springs(problem):
    """The problem loaded, refused in one line when it is of the cam LSM (a command that does not take it yet)."""
    problem = load(problem)
    check_cam(problem)
    return problem


def _registry(registry):
    """The requirements given as ``registry=`` (None: the default ones); a TypeError naming the argument otherwise."""

    if registry is None:
        return DEFAULT
    if not isinstance(registry, Registry):
        raise TypeError(
            f"registry: expected a synth.requirements.Registry (e.g. synth.requirements.DEFAULT."
            f"extended(...)) or None, found {type(registry).__name__}"
        )
    return registry


def _callable(name, value):
    if value is not None and not callable(value):
        raise TypeError(f"{name}: expected a callable or None, found {type(value).__name__}")
    return value


def _started(progress):
    """``progress`` (checked), told with 0 that the work starts (after the checks and the design)."""
    if _callable("progress", progress) is not None:
        progress(0)
    return progress


def _flag(name, value) -> bool:
    if not isinstance(value, bool):
        raise _argument(name, "True or False", repr(value)[:40])
    return value


def _whole(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _checked_design(problem, design):
    """A design given as an argument, validated as a file's [design] is (one-line ProblemError otherwise)."""

    if design is None:
        return None
    if isinstance(problem, CamProblem):  # a cam's design: checked as [cam]'s, with the problem's followers and contact
        return checked_design(problem, design)
    if not isinstance(design, Design):
        raise ProblemError(problem.path, "design", "a synth.Design", type(design).__name__)
    return problem.replace(design=design).design


def evaluate(problem, design=None, points: int | None = None, registry=None):
    """Static analysis of a design (the problem's ``[design]`` by default).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem (anything :func:`load` takes).
    design : Design, optional
        The design to analyse (default: the problem's ``[design]``), validated as a file's is.
    points : int, optional
        Angles of the dense grids (11 to 200001, default 2001).
    registry : Registry, optional
        The requirements to check (default: :data:`synth.requirements.DEFAULT`).

    Returns
    -------
    Evaluation
        Curves, metrics, checks and adjustment settings (:class:`~synth.evaluation.Evaluation`).

    Raises
    ------
    ProblemError
        On a bad argument, or when there is neither a ``design`` nor a ``[design]``.

    Examples
    --------
    >>> import synth
    >>> ev = synth.evaluate("problems/liu2018_example.toml")
    >>> ev.passed  # doctest: +SKIP
    True
    """

    problem = load(problem)
    if isinstance(problem, CamProblem):
        _cam_registry(registry)
        return _evaluate_cam(problem, design, points)
    registry = _registry(registry)
    if points is not None and (not _whole(points) or not 11 <= points <= MAX_POINTS):
        raise _argument("points", f"a whole number from 11 to {MAX_POINTS}", repr(points)[:40])
    design = _checked_design(problem, design)
    if design is None and problem.design is None:
        raise ProblemError(
            problem.path, "[design]", "a [design] section to evaluate (synth solve finds one)", "nothing"
        )
    return _evaluate(problem, design, int(points or DENSE_POINTS), registry)


def _evaluate_cam(problem, design, points):
    """A cam problem's design checked on the dense grids (a CamSolution of status "optimal" when it passes)."""
    design = design if design is not None else problem.design
    if design is None:
        raise ProblemError(
            problem.path, "cam.base_radius", "a cam design in [cam] to evaluate (synth solve finds one)", "nothing"
        )
    design = checked_design(problem, design)  # as the file's [cam] is, with the problem's followers and contact
    if points is not None and (not _whole(points) or not 11 <= points <= MAX_POINTS):
        raise _argument("points", f"a whole number from 11 to {MAX_POINTS}", repr(points)[:40])
    return _cam.evaluate(problem, design, int(points or DENSE_POINTS))


def _cam_registry(registry) -> None:
    """A cam problem's ``registry=``: None (its own requirements, synth.requirements.CAM); another type is a
    TypeError as the springs' (:func:`_registry`), a Registry a one-line ProblemError naming it."""
    if registry is not None:
        _registry(registry)
        raise _argument("registry", "None for a cam problem (its own requirements, synth.requirements.CAM)", "given")


def solve(problem, registry=None, program=None, warm=None, progress=None, note=None):
    """Synthesise the LSM parameters (CasADi/IPOPT).

    An infeasible problem does not raise: it returns a Solution with ``status`` "infeasible", its
    ``conflicts`` (phase one's least violation) and, on first access of ``solution.suggestions``, the verified
    changes that make it solve (as ``synth solve`` shows unless ``--no-suggestions``). A solver failure returns
    ``status`` "failed".

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem (anything :func:`load` takes), with its ``[variables]``, ``[objective]`` and ``[solver]``.
    registry : Registry, optional
        The requirements made constraints (default: :data:`synth.requirements.DEFAULT`).
    program : synth.optimise.nlp.LSMProgram, optional
        A compiled NLP of the same problem structure to reuse (saves the compile; sweeps pass theirs).
    warm : dict, optional
        The raw IPOPT result of an earlier solve (``solution.internals["raw"]``): its point starts this
        solve (a warm start) instead of the multistart.
    progress : callable, optional
        Called with 0 when the solve starts and with 1 after each start of the multistart.
    note : callable, optional
        Called with one line before a solve estimated above 30 s.

    Returns
    -------
    Solution
        ``status`` "optimal", "infeasible" or "failed" (:class:`~synth.optimise.Solution`).

    Raises
    ------
    ProblemError
        On a bad problem (one line naming the file and the key) or registry.
    TypeError
        When ``program`` is not an LSMProgram or ``warm`` not a dict.

    Examples
    --------
    >>> import synth
    >>> sol = synth.solve("problems/liu2018.toml")
    >>> sol.status, round(sol.objective, 1)  # doctest: +SKIP
    ('optimal', 41.1)
    """

    problem = load(problem)
    if isinstance(problem, CamProblem):
        if registry is not None and not isinstance(registry, Registry):
            _registry(registry)  # a TypeError, as the springs'
        if registry is not None or program is not None or warm is not None:
            raise _argument("registry, program, warm", "None for a cam problem (its own NLP)", "given")
        return _cam.solve(problem, progress=_started(progress))
    registry = None if registry is None else _registry(registry)
    if program is not None and not isinstance(program, LSMProgram):
        raise TypeError(f"program: expected a synth.optimise.nlp.LSMProgram or None, found {type(program).__name__}")
    if warm is not None and not isinstance(warm, dict):
        raise TypeError(
            f"warm: expected the raw result (a dict) of an earlier solve or None, found {type(warm).__name__}"
        )
    line = cost_note(problem) if note is not None else None
    if line:
        note(line)
    solution = _solve(problem, program=program, warm=warm, registry=registry, progress=_started(progress))
    # run by solution.suggestions on first access, given the solution (no reference cycle: the program and its
    # compiled library are freed with the solution)
    solution.internals["suggest"] = functools.partial(suggest, problem)
    return solution


def suggest(problem, solution, count: int = 3, progress=None) -> list:
    """Verified changes of the limits that make an infeasible solve solve, smallest first.

    Up to ``count`` single changes of one limit ([{"key", "value", "requirement", "change",
    "max_force_error", "objective", "changes", ...}]), or, when no single change suffices, verified pairs
    (``kind`` "pair", both keys in ``changes``). They are also kept in ``solution.extra`` with
    ``single_change_suffices`` and ``suggestions_note`` (``solution.suggestions`` searches the same on first
    access).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem solved.
    solution : Solution
        Its Solution of :func:`solve`.
    count : int
        How many changes to find (1 to 10).
    progress : callable, optional
        Called with 0, then with 1 after each trial solve.

    Returns
    -------
    list of dict
        The changes, each verified by a solve ([] for a solution that is not infeasible).

    Raises
    ------
    ProblemError
        When ``solution`` is not a Solution or ``count`` is out of range.

    Examples
    --------
    >>> sol = synth.solve(problem)  # doctest: +SKIP
    >>> [s["key"] for s in synth.suggest(problem, sol, count=1)]  # doctest: +SKIP
    ['requirements.stroke']
    """

    problem = load(problem)
    cam = getattr(problem, "kind", None) == "cam"
    if not isinstance(solution, _cam.CamSolution if cam else Solution):
        raise _argument("solution", "the Solution of synth.solve", type(solution).__name__)
    if not _whole(count) or not 1 <= count <= 10:
        raise _argument("count", "a whole number from 1 to 10", repr(count)[:40])
    if cam:  # one limit at a time, each verified by the cam's solve (synth.optimise.cam_suggest)
        if solution.status != "infeasible":
            return []
        return cam_suggest.search(problem, solution, int(count), _started(progress))["suggestions"]
    found = suggestions(problem, solution, count=int(count), progress=_started(progress))
    solution.extra["suggestions"] = found
    return found


def design_for(problem, note=None):
    """The design to simulate or verify: the problem's ``[design]``, else the optimum of a solve.

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem.
    note : callable, optional
        Told (one line) when the design is the optimum of a solve.

    Returns
    -------
    tuple
        ``(design, solution)``: the Design and the Solution it came from (None for the file's [design]).

    Raises
    ------
    ProblemError
        When there is no [design] and the problem does not solve to optimal.

    Examples
    --------
    >>> design, solution = synth.design_for("problems/liu2018_example.toml")
    >>> solution is None
    True
    """
    problem = load(problem)  # the springs' LSM or the cam's (its optimum: a CamSolution's design)
    if problem.design is not None:
        return problem.design, None
    if _callable("note", note) is not None:
        note(f"{problem.path}: no [design]: using the optimum of synth solve")
    sol = solve(problem)
    if sol.status != "optimal":
        raise ProblemError(
            problem.path,
            "[design]",
            "a [design], or a problem that solves to optimal",
            f"no [design] and solve {sol.status}: {sol.message}",
        )
    return sol.design, sol


def scenarios_of(problem, scenarios=None) -> tuple:
    """The scenarios a simulation runs: the problem's (or the default ones), all or those named in
    ``scenarios`` (a list of names; a name it lacks is a ProblemError naming ``scenarios``)."""
    from synth.dynamics.simulate import (  # lazy: python-control, scipy (start-up time)
        scenarios_of as _scenarios_of,  # lazy: python-control, scipy (start-up time)
    )

    return _scenarios_of(load(problem), scenarios)


def _each(on_result, progress):
    """``on_result`` and then ``progress(1)`` for each finished scenario (None when neither is given)."""
    _callable("on_result", on_result)
    progress = _callable("progress", progress)
    if progress is None:
        return on_result

    def finished(result):
        if on_result is not None:
            on_result(result)
        progress(1)

    return finished


def simulate(problem, design=None, scenarios=None, on_result=None, note=None, progress=None, band_method="linearised"):
    """Closed-loop time-domain simulation of the scenarios (all, or those named).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem, with ``[dynamics]``.
    design : Design or CamDesign, optional
        The design (default: :func:`design_for`); of a cam problem a :class:`synth.model.cam.CamDesign`.
    scenarios : list of str, optional
        The names of the scenarios to run (default: all of the problem's, or the default ones).
    on_result : callable, optional
        Called with each finished ScenarioResult.
    note : callable, optional
        Told (one line) when the design is the optimum of a solve, or a simulation will take long.
    progress : callable, optional
        Called with 0 when the scenarios start, then with 1 after each.
    band_method : {"linearised", "samples"}
        With ``[uncertainty]``: the scenarios' bands to first order from runs along the posterior's principal
        axes (the default), or from every parameter sample (the check of the first).

    Returns
    -------
    Simulation
        Every scenario's time series and metrics (:class:`~synth.dynamics.simulate.Simulation`).

    Raises
    ------
    ProblemError
        On a bad argument, a problem without ``[dynamics]`` or an unknown scenario name.

    Examples
    --------
    >>> sim = synth.simulate("problems/liu2018_example.toml", scenarios=["fixed_end"])  # doctest: +SKIP
    >>> sim.passed  # doctest: +SKIP
    True
    """
    from synth.dynamics import simulate as _simulate  # lazy: python-control, scipy (start-up time)

    problem = load(problem)  # the springs' LSM or the cam's
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    scenarios_of(problem, scenarios)
    finished = _each(on_result, progress)
    design = _checked_design(problem, design) if design is not None else design_for(problem, note)[0]
    _started(progress)
    return _simulate(problem, design, scenarios, on_result=finished, note=note, band_method=band_method)


def verify(
    problem,
    design=None,
    skip_simulation: bool = False,
    on_result=None,
    note=None,
    progress=None,
    controller=None,
    band_method="linearised",
):
    """The bandwidth check and the scenarios against ``[verification]``: one verdict.

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem, with a ``[plant]`` or ``[dynamics]``.
    design : Design or CamDesign, optional
        The design (default: :func:`design_for`); of a cam problem a :class:`synth.model.cam.CamDesign`.
    skip_simulation : bool
        Check the loops only, without the scenarios.
    on_result : callable, optional
        As for :func:`simulate`.
    note : callable, optional
        As for :func:`simulate`.
    progress : callable, optional
        As for :func:`simulate`.
    controller : synth.problem.types.ControllerSpec, optional
        Replaces the file's [controller].
    band_method : {"linearised", "samples"}
        As for :func:`simulate` (the loops' bands are always of every parameter sample).

    Returns
    -------
    Verdict
        ``.passed`` is the verdict (:class:`~synth.verification.Verdict`).

    Raises
    ------
    ProblemError
        On a bad argument or a problem without a loop to check.

    Examples
    --------
    >>> verdict = synth.verify("problems/liu2018_example.toml", skip_simulation=True)  # doctest: +SKIP
    >>> verdict.passed  # doctest: +SKIP
    True
    """
    from synth.verification import check_arguments  # lazy: python-control (start-up time)
    from synth.verification import verify as _verify  # lazy: python-control (start-up time)

    problem = load(problem)  # the springs' LSM or the cam's
    check_arguments(problem, skip_simulation)
    if controller is not None:
        problem = problem.replace(controller=controller)  # validated as a file's [controller] is
    finished = _each(on_result, progress)
    design = _checked_design(problem, design)
    if design is None and (not skip_simulation or problem.plant is None or problem.dynamics is not None):
        design = design_for(problem, note)[0]
    _started(progress)
    return _verify(
        problem, design, skip_simulation=skip_simulation, on_result=finished, note=note, band_method=band_method
    )


def tune(
    problem,
    design=None,
    seed: int = 0,
    objective: str = "crossover",
    progress=None,
    note=None,
    max_simulations: int = 100,
    max_verifications: int = 12,
    maxiter: int = 30,
):
    """Controller tuning at the requirements of [verification], judged by ``synth verify``.

    The largest crossover (``objective="crossover"``) or the smallest worst simulated force error over the
    excitation grid (``"grid"``) (:func:`synth.tuning.tune`).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem, with [controller] and [verification].
    design : Design or CamDesign, optional
        The design of the model loop and the scenarios (default: :func:`design_for`; a cam's: a CamDesign).
    seed : int
        Seed of the searches.
    objective : {"crossover", "grid"}
        What the search optimises.
    progress : callable, optional
        Called with 0 when the search starts, then with 1 after each generation (crossover) and each
        controller verified.
    note : callable, optional
        Told (one line) when the design is the optimum of a solve.
    max_simulations : int
        Grid objective: the search's budget of simulated candidates.
    max_verifications : int
        How many controllers the whole of verify may judge.
    maxiter : int
        Generations of the crossover search (the grid's start: at most 20).

    Returns
    -------
    Tuning
        Its controller passes verify (:class:`~synth.frequency.tune.Tuning`).

    Raises
    ------
    InfeasibleError
        When no controller judged passes verify; the message names what the nearest fails.
    ProblemError
        On a bad argument.

    Examples
    --------
    >>> tuning = synth.tune("problems/liu2018_example.toml", maxiter=2)  # doctest: +SKIP
    >>> print(tuning.toml())  # doctest: +SKIP
    """
    from synth.tuning import check_arguments  # lazy: python-control, scipy (start-up time)
    from synth.tuning import tune as _tune  # lazy: python-control, scipy (start-up time)

    problem = load(problem)  # the springs' LSM or the cam's
    check_arguments(problem, seed, objective, max_simulations, max_verifications, maxiter)
    _callable("progress", progress)
    design = _checked_design(problem, design)
    if design is None and (problem.plant is None or problem.dynamics is not None):
        design = design_for(problem, note)[0]  # verify's design: the model loop and the scenarios
    return _tune(
        problem,
        design if design is not None else problem.design,
        seed=seed,
        objective=objective,
        max_simulations=max_simulations,
        max_verifications=max_verifications,
        maxiter=maxiter,
        progress=_started(progress),
    )


def calibrate(problem, design=None, data=None, errors=None, band_hz=None, note=None, structure=None):
    """``[dynamics]`` fitted to the identified ``[plant]`` (or to frequency-response ``data``).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem, with [dynamics] (and a [plant] unless ``data`` is given).
    design : Design, optional
        The design whose K_t is used, as given (default: :func:`design_for`, re-installed for
        ``plant.identified_at_stiffness`` when the [plant] was identified at another stiffness).
    data : str, path or tuple, optional
        A frequency-response CSV, or (frequencies in Hz, complex response), to fit instead of the [plant].
    errors : str or path, optional
        A CSV of measured force errors (stage 2: one [dynamics] value fitted to them).
    band_hz : tuple of float, optional
        (low, high), the band fitted and checked (default 0.1-15 Hz for a [plant], the data's range for
        data); 0.01 Hz <= low, high <= 1000 Hz, high at least twice low.
    note : callable, optional
        Told (one line) when the design is the optimum of a solve, or the fit will take long.
    structure : str, optional
        With ``[priors]``: the one structure to fit ("rigid", "rigid+sensor", "two_mass",
        "two_mass+sensor"; default: all, compared).

    Returns
    -------
    Calibration
        Its ``problem`` is the calibrated problem (:class:`~synth.frequency.calibrate.Calibration`).

    Raises
    ------
    ProblemError
        On a bad argument or data.

    Examples
    --------
    >>> cal = synth.calibrate("problems/liu2018_example.toml")  # doctest: +SKIP
    >>> cal.max_gain_error < 0.01  # doctest: +SKIP
    True
    """
    from synth.frequency.calibrate import (  # lazy: a process pool, python-control, scipy (start-up time)
        calibrate as _calibrate,  # lazy: a process pool, python-control, scipy (start-up time)
    )
    from synth.frequency.calibrate import (  # lazy: a process pool, python-control, scipy (start-up time)
        check_arguments,  # lazy: a process pool, python-control, scipy (start-up time)
    )

    problem = _springs(problem)
    band_hz = check_arguments(problem, data, band_hz)
    design = _checked_design(problem, design)
    given = design is not None
    if design is None:
        design = design_for(problem, note)[0]
    # a design given is fitted to as it is; the file's (or the optimum) is the rig of its [plant] only when it
    # was identified at its stiffness (plant.identified_at_stiffness): calibrate re-installs it otherwise
    return _calibrate(
        problem, design, data=data, errors=errors, band_hz=band_hz, note=note, design_given=given, structure=structure
    )


def identify_data(data, zeros: int, poles: int) -> tuple:
    """The frequency response :func:`identify` fits, read and checked for the orders: (frequencies in Hz,
    complex response) of a CSV path (errors name the file) or of a pair."""
    from synth.frequency.identify import (  # lazy: scipy (start-up time)
        check_orders,
        check_response,
        read_frequency_response,
    )

    check_orders(zeros, poles)
    if isinstance(data, (str, os.PathLike)):
        return check_response(*read_frequency_response(data), zeros, poles, str(data))
    try:
        f, h = data
    except (TypeError, ValueError):
        raise _argument(
            "data", "a CSV path or a pair (frequencies in Hz, complex response)", type(data).__name__
        ) from None
    return check_response(f, h, zeros, poles)


def identify(data, zeros: int, poles: int):
    """A transfer function fitted to frequency-response data.

    Parameters
    ----------
    data : str, path or tuple
        A CSV path (columns as ``synth identify`` reads them) or a pair (frequencies in Hz, complex response).
    zeros : int
        Zeros of the fit, 0 <= zeros <= poles.
    poles : int
        Poles of the fit, 1 <= poles <= 12.

    Returns
    -------
    Identification
        The fit (:class:`~synth.frequency.identify.Identification`).

    Raises
    ------
    ProblemError
        On bad data or orders (too few distinct frequencies, a span below an octave, ...).

    Examples
    --------
    >>> fit = synth.identify("response.csv", zeros=1, poles=4)  # doctest: +SKIP
    >>> fit.plant_section()["plant"]["denominator"][0]  # doctest: +SKIP
    1.0
    """
    from synth.frequency.identify import fit  # lazy: scipy (start-up time)

    f, h = identify_data(data, zeros, poles)
    return fit(f, h, int(zeros), int(poles))


def swept_sine(
    problem,
    design=None,
    fmin_hz: float = 0.1,
    fmax_hz: float = 15.0,
    points: int = 30,
    cycles: int = 10,
    amplitude_deg: float = 0.5,
    coulomb: bool = False,
    note=None,
) -> dict:
    """The paper's swept-sine experiment on the simulator (fixed end, controller off, Fourier analysis).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem, with [dynamics].
    design : Design or CamDesign, optional
        The design (default: :func:`design_for`); of a cam problem a :class:`synth.model.cam.CamDesign`.
    fmin_hz : float
        Lowest frequency, Hz.
    fmax_hz : float
        Highest frequency, Hz (at most 1000 Hz).
    points : int
        Log-spaced frequencies from ``fmin_hz`` to ``fmax_hz``.
    cycles : int
        Full periods analysed at each frequency (1 to 1000).
    amplitude_deg : float
        The LSM angle amplitude, deg (at most 10 deg).
    coulomb : bool
        Include Coulomb friction.
    note : callable, optional
        Told (one line) when the design is the optimum of a solve.

    Returns
    -------
    dict
        Arrays: frequency_hz, gain (N per rad/s), phase_deg, real, imag.

    Raises
    ------
    ProblemError
        On a bad argument or a problem without [dynamics].

    Examples
    --------
    >>> fr = synth.swept_sine("problems/liu2018_example.toml", points=5)  # doctest: +SKIP
    >>> len(fr["gain"])  # doctest: +SKIP
    5
    """

    from synth.frequency.sweep import virtual_sweep  # lazy: python-control, scipy (start-up time)

    for name, v in (("fmin_hz", fmin_hz), ("fmax_hz", fmax_hz), ("amplitude_deg", amplitude_deg)):
        if not isinstance(v, numbers.Real) or isinstance(v, bool) or not math.isfinite(v) or v <= 0:
            raise _argument(name, "a finite positive number", repr(v)[:40])
    if not fmin_hz < fmax_hz <= 1e3:
        raise _argument("fmin_hz/fmax_hz", "0 < fmin < fmax <= 1000 Hz", f"{fmin_hz}, {fmax_hz}")
    if not (_whole(cycles) and _whole(points) and 1 <= cycles <= 1000 and 2 <= points <= 1000 and amplitude_deg <= 10):
        raise _argument(
            "cycles/points/amplitude_deg",
            "1 to 1000 cycles, 2 to 1000 points, an amplitude of at most 10 deg",
            f"{str(cycles)[:20]}, {str(points)[:20]}, {amplitude_deg}",
        )
    _flag("coulomb", coulomb)
    problem = load(problem)  # the springs' LSM or the cam's
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    steps = (cycles + 2) * points / fmin_hz / problem.dynamics.servo_period
    if steps > 1e8:
        raise _argument("fmin_hz/cycles/points", "a sweep of at most 1e8 servo periods", f"{steps:.3g}")
    design = _checked_design(problem, design) if design is not None else design_for(problem, note)[0]
    freqs = np.logspace(math.log10(fmin_hz), math.log10(fmax_hz), int(points))
    return virtual_sweep(problem, design, freqs, math.radians(amplitude_deg), cycles=int(cycles), coulomb=coulomb)


def export(
    solution,
    formats=FORMATS,
    out=None,
    catalogue=None,
    material: str | None = None,
    verify: bool = True,
    write: bool = True,
    simulate: bool = True,
    force: bool = False,
    root=None,
    redesign: bool = False,
):
    """The buildable design of a design and its parameter sheets.

    The design is kept, realised with stock parts with only l_st and q_st re-adjusted, each change stated,
    unless ``redesign=True`` (the LSM re-optimised around stock parts). The files are those of
    :func:`synth.outputs.write_export`.

    Parameters
    ----------
    solution : str, path, Problem or Solution
        A problem file with a [design] (a hand design, a solution.json), a Problem, or a Solution; or a cam's
        (a design in [cam]: a file, a CamProblem or a CamSolution), exported by :mod:`synth.manufacture.cam`.
    formats : list of str or str
        Any of md, csv, json, xlsx, pdf (a list, or one comma-separated string).
    out : str or path, optional
        The sheet's folder (default results/<name>/export).
    catalogue : str or path, optional
        A spring catalogue CSV (default: springs are designed).
    material : str, optional
        The spring wire of a designed spring (:data:`synth.materials.SPRING_WIRES`); default EN 10270-1 SH, or DH
        under a cyclic [duty] (EN 10270-1: a dynamic-duty grade for frequent dynamic loading).
    verify : bool
        Re-verify when the problem has dynamics.
    write : bool
        Write the files (False: compute the sheet only).
    simulate : bool
        Verify with the scenarios (False: the loops only).
    force : bool
        Write into a folder synth did not make.
    root : str or path, optional
        The results root ``out`` lies in (checked like ``out``).
    redesign : bool
        Re-optimise the LSM around stock parts.

    Returns
    -------
    ExportResult
        The sheet, the buildable design, its checks, tolerances and verdict, and the files written
        (:class:`~synth.manufacture.ExportResult`); of a cam a :class:`~synth.manufacture.cam.CamExport` (the
        outline, the follower spring, the realised cam and its checks; cam.dxf, cam_profile.csv, buildable.json
        and the sheets).

    Raises
    ------
    ProblemError
        On a bad argument or a problem without a [design].
    InfeasibleError
        When no buildable design exists (``ExportInfeasible``: why, and what would do).

    Examples
    --------
    >>> result = synth.export("problems/liu2018_example.toml", write=False)  # doctest: +SKIP
    >>> result.summary()  # doctest: +SKIP
    'all checks pass'
    """

    formats = check_formats(formats)
    if material is not None:
        check_material(material)
    for name, value in (
        ("verify", verify),
        ("write", write),
        ("simulate", simulate),
        ("force", force),
        ("redesign", redesign),
    ):
        _flag(name, value)
    problem = _export_problem(solution, catalogue, redesign)
    if not write:
        return _export_of(
            problem, catalogue=catalogue, material=material, verify=verify, simulate=simulate, redesign=redesign
        )

    if out is None:
        root = Path("results") / check_name(problem.name, problem.path, "problem.name")
        out = root / "export"
    output = Output(Path(out), force=force, root=root)  # checked before any work, written only at the end
    result = _export_of(
        problem, catalogue=catalogue, material=material, verify=verify, simulate=simulate, redesign=redesign
    )
    files = {}
    folder = commit(output, lambda: files.update(write_export(output, result, formats)))
    return dataclasses.replace(result, files=files, folder=folder)


def _export_problem(source, catalogue, redesign):
    """The problem export builds: a cam's (of a CamSolution, a CamProblem or a file of one) or the LSM's
    (:func:`synth.manufacture.problem_of`); a ProblemError naming ``catalogue`` or ``redesign`` for a cam (not yet)."""
    if isinstance(source, (str, os.PathLike)):
        source = load_problem(source)
    cam = _cam_export.problem_of(source)
    if cam is None:
        return problem_of(source)
    if cam.design is not None:  # a design put in the problem (or a solution's) checked as a file's [cam] is
        cam = cam.replace(design=checked_design(cam, cam.design))
    if catalogue is not None:
        raise _argument(
            "catalogue",
            "no catalogue=CSV for a cam problem (its follower spring is designed from wire)",
            repr(str(catalogue))[:80],
        )
    if redesign:
        raise _argument("redesign", "no redesign=True for a cam problem (its design is realised as given)", "True")
    return cam


def _export_of(problem, material=None, **options):
    """The export of a problem: the cam's (:func:`synth.manufacture.cam.export`; verify and simulate do not take
    the cam yet) or the LSM's (:func:`synth.manufacture.export`)."""
    if isinstance(problem, CamProblem):
        return _cam_export.export(problem, material=material)
    return _export(problem, material=material, **options)


def plan_sweep(
    problem, vary=None, front=None, front_range=None, chain=None, workers=None, scheduler=None, registry=None
):
    """The plan of a sweep (:func:`sweep`'s arguments), every point checked before anything is solved:
    ``plan.total`` tasks, ``plan.spec`` the sweep, ``plan.problem``. Run it with :func:`run_sweep`. A cam problem
    is swept over its own keys (:mod:`synth.explore.cam`) with its own requirements (no ``registry``)."""

    problem = load(problem)
    if isinstance(problem, CamProblem):
        _cam_registry(registry)
    registry = _registry(registry)
    given = {"front": front, "front_range": front_range, "chain": chain, "workers": workers, "scheduler": scheduler}
    try:
        spec = spec_for(problem, vary, front, front_range, chain, workers, scheduler)
    except ProblemError as err:  # the settings are checked as the file's [sweep] is: name the argument given
        name = err.key.partition(".")[2] if isinstance(err.key, str) and err.key.startswith("sweep.") else None
        if err.file == problem.path and given.get(name) is not None:
            raise _argument(name, err.expected, err.found) from None
        raise
    return plan_for(problem, spec, registry)


def sweep_seconds(plan) -> float:
    """An estimate of a sweep's wall time, s (:meth:`synth.explore.plan.Plan.estimate_seconds`)."""
    return plan.estimate_seconds()


def sweep_folder(plan, name=None, root=None) -> str:
    """The folder of a sweep under its results root (:func:`synth.explore.folder_name`): ``sweep`` for a
    front alone without a name, else ``sweep-<name>``, the name by default from the axes (``count``,
    ``torsion_bar_length_max-front``), so a sweep of other axes keeps the earlier one. A ``name`` must
    be 1-64 letters, digits, '-' and '_' and not ``journal``."""

    if not isinstance(plan, Plan):
        raise _argument("plan", "the plan of synth.api.plan_sweep", type(plan).__name__)
    return folder_name(plan.spec, name, root)


def run_sweep(plan, store=None, root=None, progress=None, client=None, note=None, name=None):
    """Run the plan of :func:`plan_sweep`: a SweepResult (``frame`` the table, ``computed`` and ``resumed``
    tasks, ``journal``). ``store``: a folder for the journal that makes it resumable (made, with the
    results ``root`` it lies in, when the first point finishes); ``progress`` is called with the number
    of tasks finished (first with 0); ``client``: a ``dask.distributed.Client``; ``note``: told (one line)
    how long a sweep estimated above 30 s will take (:func:`sweep_seconds`); ``name``: the sweep's name
    (:func:`sweep_folder`), kept in its table and metadata."""

    if not isinstance(plan, Plan):
        raise _argument("plan", "the plan of synth.api.plan_sweep", type(plan).__name__)
    seconds = sweep_seconds(plan)
    if note is not None and seconds > MAX_QUIET_SECONDS:  # the finished points are journalled: an interrupt loses none
        note(
            f"this sweep of {plan.total} solves will take about {max(1, round(seconds / 60))} min; the finished "
            "points are kept, so it can be stopped and resumed"
        )
    _started(progress)
    return run(
        plan.problem,
        plan.spec,
        plan.registry,
        store=store,
        progress=progress,
        client=client,
        plan=plan,
        root=root,
        name=name,
    )


def sweep(
    problem,
    vary=None,
    front=None,
    front_range=None,
    chain=None,
    workers=None,
    scheduler=None,
    client=None,
    registry=None,
    store=None,
    progress=None,
):
    """Pareto fronts and parameter sweeps: one row per point (:func:`plan_sweep`, :func:`run_sweep`).

    Parameters
    ----------
    problem : str, path, dict or Problem
        The problem to sweep (a cam problem too: its own keys, ``{"followers": "2,3"}``, :mod:`synth.explore.cam`).
    vary : dict or list of str, optional
        Grid axes: ``{"torsion_bar_length_max": "350mm:500mm:4"}`` or
        ``["torsion_bar_length_max=350mm:500mm:4"]`` (the cartesian product of the axes).
    front : int, optional
        Points of the epsilon-constraint front of max force error against spring energy at each grid point.
    front_range : tuple of str, optional
        The spring energies the front spans (e.g. ``("5 J", "60 J")``).
    chain : int, optional
        Points solved one after another, each warm-started from its neighbour (default 25).
    workers : int, optional
        Local worker processes.
    scheduler : str, optional
        A Dask scheduler address.
    client : dask.distributed.Client, optional
        A Dask client to run on.
    registry : Registry, optional
        The requirements (default: :data:`synth.requirements.DEFAULT`).
    store : str or path, optional
        A folder for the journal that makes the sweep resumable.
    progress : callable, optional
        Called with the number of tasks finished (first with 0).

    Returns
    -------
    pandas.DataFrame
        One row per point (status, objectives, design, margins, pareto, knee); the swept problem in
        ``df.attrs["synth"]`` for :func:`pick`.

    Raises
    ------
    ProblemError
        On a bad argument (naming it) or nothing to sweep.

    Examples
    --------
    >>> df = synth.sweep("problems/liu2018.toml", front=5)  # doctest: +SKIP
    >>> synth.pick(df, knee=True).design  # doctest: +SKIP
    """
    plan = plan_sweep(problem, vary, front, front_range, chain, workers, scheduler, registry)
    return run_sweep(plan, store=store, progress=progress, client=client).frame


def pick(
    df, knee: bool = False, max_force_error=None, spring_energy_max=None, problem=None, max_force_error_built=None
):
    """The Problem of one point of a sweep table, its design filled in (:func:`synth.explore.front.pick`).

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`sweep` (or ``synth.explore.read_table``).
    knee : bool
        The knee of the front.
    max_force_error : float or str, optional
        The point of least spring energy within this max force error.
    spring_energy_max : float or str, optional
        The point of least max force error within this spring energy.
    problem : Problem, optional
        The swept problem (default: the table's ``attrs``).
    max_force_error_built : float or str, optional
        The point of least spring energy within this built force error |FE| + H (a sweep with [hinges]).

    Returns
    -------
    Problem
        The swept problem with the point's design as its [design].

    Raises
    ------
    ProblemError
        When no point matches or the choice is ambiguous.

    Examples
    --------
    >>> knee = synth.pick(df, knee=True)  # doctest: +SKIP
    >>> synth.evaluate(knee).passed  # doctest: +SKIP
    True
    """

    return _pick(
        df,
        knee=knee,
        max_force_error=max_force_error,
        spring_energy_max=spring_energy_max,
        problem=problem,
        max_force_error_built=max_force_error_built,
    )
