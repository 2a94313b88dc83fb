"""The Python API of synth, for notebooks and scripts (exported from :mod:`synth`).

Each function takes a :class:`~synth.problem.Problem` (from :func:`load`) or data and returns a
result object: short repr (status first), ``to_json()``, ``to_pandas()``, ``plot()`` (matplotlib
figures), ``report()`` (text in engineering units), and the raw solver data it came from.

>>> import synth
>>> problem = synth.load("problems/liu2018.toml")
>>> solution = synth.solve(problem)                    # doctest: +SKIP
>>> synth.evaluate(problem, solution.design)           # doctest: +SKIP
>>> synth.verify(problem, solution.design)             # doctest: +SKIP
"""

from __future__ import annotations

from synth.errors import ProblemError


def load(source):
    """A validated Problem from a file path, TOML text or a dict of tables.

    Raises :class:`~synth.errors.ProblemError` (one line naming the file and the key) on bad input,
    exactly as the command line reports it.
    """
    from synth.problem.loader import load as _load

    return _load(source)


def _registry(registry):
    """The requirements given as ``registry=`` (None: the default ones); a TypeError naming the argument otherwise."""
    from synth.requirements import DEFAULT, Registry

    if registry is None:
        return DEFAULT
    if not isinstance(registry, Registry):
        raise TypeError(f"registry: expected a synth.requirements.Registry (e.g. synth.requirements.DEFAULT."
                        f"extended(...)) or None, found {type(registry).__name__}")
    return registry


def _callable(name, value):
    if value is not None and not callable(value):
        raise TypeError(f"{name}: expected a callable or None, found {type(value).__name__}")
    return value


def _checked_design(problem, design):
    """A design given as an argument, validated as a file's [design] is (one-line ProblemError otherwise)."""
    from synth.model.design import Design

    if design is None:
        return None
    if not isinstance(design, Design):
        raise ProblemError(problem.path, "design", "a synth.Design", type(design).__name__)
    return problem.replace(design=design).design


def evaluate(problem, design=None, points: int | None = None, registry=None):
    """Static analysis of a design (the problem's ``[design]`` by default): an :class:`~synth.evaluation.Evaluation`.

    ``points``: angles of the dense grids (11 to 200001, default 2001).
    """
    from synth.evaluation import DENSE_POINTS, evaluate as _evaluate
    from synth.problem.schema import MAX_POINTS

    problem = load(problem)
    registry = _registry(registry)
    if points is not None and (isinstance(points, bool) or not isinstance(points, int) or not 11 <= points <= MAX_POINTS):
        raise ProblemError("<python>", "points", f"a whole number from 11 to {MAX_POINTS}", repr(points)[:40])
    return _evaluate(problem, _checked_design(problem, design), points or DENSE_POINTS, registry)


def solve(problem, registry=None, program=None, warm=None, progress=None):
    """Synthesise the LSM parameters (CasADi/IPOPT): a :class:`~synth.optimise.Solution`.

    ``progress``, if given, is called with 1 after each start of the multistart.
    """
    from synth.optimise.nlp import LSMProgram
    from synth.optimise.solve import solve as _solve

    problem = load(problem)
    registry = None if registry is None else _registry(registry)
    if program is not None and not isinstance(program, LSMProgram):
        raise TypeError(f"program: expected a synth.optimise.nlp.LSMProgram or None, found {type(program).__name__}")
    if warm is not None and not isinstance(warm, dict):
        raise TypeError(f"warm: expected the raw result (a dict) of an earlier solve or None, "
                        f"found {type(warm).__name__}")
    return _solve(problem, program=program, warm=warm, registry=registry, progress=_callable("progress", progress))


def design_for(problem):
    """The design to simulate or verify: the problem's ``[design]``, else the optimum of a solve.

    Returns (design, solution or None); raises ProblemError when there is no design and the
    problem does not solve to optimal.
    """
    problem = load(problem)
    if problem.design is not None:
        return problem.design, None
    sol = solve(problem)
    if sol.status != "optimal":
        raise ProblemError(problem.path, "[design]", "a [design], or a problem that solves to optimal",
                           f"no [design] and solve {sol.status}: {sol.message}")
    return sol.design, sol


def simulate(problem, design=None, scenarios=None, on_result=None):
    """Closed-loop time-domain simulation of the scenarios (all, or those named): a Simulation."""
    from synth.dynamics import simulate as _simulate

    problem = load(problem)
    design = _checked_design(problem, design) if design is not None else design_for(problem)[0]
    return _simulate(problem, design, scenarios, on_result=on_result)


def verify(problem, design=None, skip_simulation: bool = False, on_result=None):
    """The bandwidth check and the scenarios against ``[verification]``: a Verdict."""
    from synth.verification import verify as _verify

    problem = load(problem)
    design = _checked_design(problem, design)
    if design is None and (not skip_simulation or problem.plant is None or problem.dynamics is not None):
        design = design_for(problem)[0]
    return _verify(problem, design, skip_simulation=skip_simulation, on_result=on_result)


def tune(problem, design=None, seed: int = 0, objective: str = "crossover", progress=None):
    """Controller tuning at the required margins: the largest crossover (``objective="crossover"``) or the
    smallest worst simulated force error over the excitation grid (``"grid"``): a Tuning."""
    from synth.frequency.tune import tune as _tune

    problem = load(problem)
    if design is None and (problem.plant is None or objective == "grid"):
        design = design_for(problem)[0]
    return _tune(problem, design if design is not None else problem.design, seed=seed, objective=objective,
                 progress=progress)


def calibrate(problem, design=None, data=None, errors=None, band_hz=None):
    """``[dynamics]`` fitted to the identified ``[plant]`` (or to frequency-response ``data``): a Calibration,
    whose ``problem`` is the calibrated problem."""
    from synth.frequency.calibrate import calibrate as _calibrate

    problem = load(problem)
    if design is None:
        design = design_for(problem)[0]
    return _calibrate(problem, design, data=data, errors=errors, band_hz=band_hz)


def identify(data, zeros: int, poles: int):
    """A transfer function fitted to frequency-response data: an Identification.

    ``data`` is a CSV path (columns as ``synth identify`` reads them) or a pair
    (frequencies in Hz, complex response).
    """
    import os

    from synth.frequency.identify import fit, read_frequency_response

    if isinstance(data, (str, os.PathLike)):
        f, h = read_frequency_response(data)
    else:
        f, h = data
    return fit(f, h, zeros, poles)


def export(solution, formats=("md", "csv", "json", "xlsx", "pdf"), out=None, catalogue=None,
           material: str = "EN10270-1-SH", verify: bool = True, write: bool = True):
    """The buildable design of a solved problem and its parameter sheets: an ExportResult.

    ``solution`` is a solution.json (or a Problem whose [design] is the optimum); ``out`` the sheet's
    folder (default results/<name>/export); ``write=False`` computes the sheet without files.
    """
    from synth.manufacture import export as _export

    return _export(solution, formats=formats, out=out, catalogue=catalogue, material=material, verify=verify,
                   write=write)


def sweep(problem, vary=None, front=None, **options):
    """Pareto fronts and parameter sweeps: a DataFrame, one row per point (:func:`synth.explore.sweep`).

    ``vary={"torsion_bar_length_max": "350mm:500mm:4"}`` sweeps a grid (the cartesian product of the
    axes); ``front=N`` adds the epsilon-constraint front of max force error against spring energy
    at each grid point. Options: ``front_range``, ``chain``, ``workers``, ``scheduler``, ``client``,
    ``registry``, ``store`` (a folder for the journal that makes it resumable), ``progress``.
    """
    from synth.explore import sweep as _sweep

    if options.get("registry") is not None:
        _registry(options["registry"])
    _callable("progress", options.get("progress"))
    return _sweep(load(problem), vary=vary, front=front, **options)


def pick(df, knee: bool = False, max_force_error=None, spring_energy_max=None, problem=None):
    """The Problem of one point of a sweep table with its design filled in (:func:`synth.explore.front.pick`):
    the knee of the front, or the best point within ``max_force_error`` or ``spring_energy_max``."""
    from synth.explore.front import pick as _pick

    return _pick(df, knee=knee, max_force_error=max_force_error, spring_energy_max=spring_energy_max, problem=problem)
