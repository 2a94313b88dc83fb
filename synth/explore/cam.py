"""The sweep of a cam problem (``[mechanism] kind = "cam"``, issue 22): its axes, its table's columns and a point's
solve by the cam's own program (:mod:`synth.optimise.cam`).

**Axes** (:func:`cam_keys`): the keys of ``[requirements]``, ``[envelope]``, ``[torsion_bar]``, ``[objective]`` and
``[solver]`` that a springs' sweep varies (those the cam reads: not the hinges', the built error's or the values
given at the sling), ``[cam]``'s :data:`CAM_AXES` (``followers``, ``profile_points``, ``pressure_angle_max``, ..;
a whole number of followers 2 to 12, as ``[cam]`` takes), and each variable of the cam's NLP that ``[variables]``
may fix (``variables.base_radius``, ``variables.roller_radius``, ``variables.follower_rate``, ..: fixed at each
value, as a springs' sweep fixes ``phi``). A short name is looked up in the order of :data:`ORDER`
(``followers`` is ``cam.followers``, ``base_radius`` ``variables.base_radius``).

**A point** is solved as ``synth solve`` solves the file with the point's values (:func:`synth.optimise.cam.solve`:
the closed-form multistart, the dense re-check, the refinement), except where a chain's neighbour has finished: a
point of the same program structure (the same ``followers`` and ``profile_points``: the same variables, the
same knots) then starts from the neighbour's design alone, and is re-checked and refined as the solve does
(:func:`solve_from`); when that start does not end optimal, the point is solved afresh. A point of another
structure never starts from it (the chains are cut there). The NLP's samples hold the lift's knots, where the
spline's stiffness peaks (:func:`synth.problem.cam.nlp_points`): a front's least-energy anchor is then optimal
as solved (liu2018_cam's 5.28 J, where samples between the knots broke ``loop_stiffness_stable`` at one).

**The table** of a cam sweep has the cam's design columns (:func:`design_columns`: the torsion bar's, the
followers', and the lift at every knot, ``lift_0`` .., NaN for a knot a point does not have), the cam's figures
(:data:`METRICS`: the energy over the ideal bound, the largest pressure angle and contact stress, ..) and the
margins of the cam's requirements (:data:`synth.requirements.CAM`), beside the columns every sweep has.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from synth.errors import ARGUMENT, ProblemError
from synth.explore.cells import anchor_of, finite_cell, finite_run, margins_and_run
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from synth.problem import axes
from synth.problem.axes import Axis, sling_keys, sweepable_keys
from synth.problem.cam import BAR_VARIABLES, CAM_KEYS, CAM_VARIABLES, VARIABLE_KINDS, CamProblem
from synth.problem.schema import SECTIONS
from synth.problem.values import shown, suggest
from synth.requirements import CAM
from synth.units import si_text

#: ``[cam]``'s keys a sweep may vary (the design's own values, the material's name and the load window are not).
CAM_AXES = (
    "followers",
    "profile_points",
    "roller_width",
    "pressure_angle_max",
    "min_radius",
    "contact_stress_max",
    "follower_max_load",
    "energy_ratio_max",  # the followers' spring energy over the ideal bound (where [cam] has the key)
)
#: The sections of a cam sweep's keys, in the order a short name is looked up.
ORDER = ("requirements", "envelope", "torsion_bar", "cam", "objective", "variables", "solver")
#: Keys of those sections that the cam does not read (the hinges', the built unit's error's), never axes.
NOT_READ = (
    "envelope.hinge_gap_min",
    "envelope.housing_radius",
    "requirements.max_force_error_built",
    "requirements.max_force_error_built_window",
)
_EXAMPLES = "spring_energy_max, min_stiffness, followers, pressure_angle_max, base_radius, or a dotted key"

#: The cam's design columns before the lift's knots, SI (followers a whole number).
DESIGN = (
    "T_prime",
    "q_st",
    "d",
    "L_tor",
    "R",
    "base_radius",
    "roller_radius",
    "roller_width",
    "follower_rate",
    "follower_preload",
    "followers",
)
#: The cam's figures of each point (:func:`synth.optimise.cam.metrics_of`, on the dense grid), SI.
METRICS = (
    "max_force_error_window",
    "ideal_spring_energy",
    "energy_ratio",
    "stiffness_at_zero",
    "pressure_angle_max",
    "contact_stress_max",
    "cam_radius_min",
    "follower_force_min",
    "follower_force_max",
    "lift_max",
)
#: The SI unit of each design column and figure (the lift's knots: m).
UNITS = {**cam_opt.DESIGN_UNITS, "followers": "1", **{k: cam_opt.METRIC_UNITS[k] for k in METRICS}}
#: The most knots of a lift (``cam.profile_points``' upper bound): the lift's columns any table may have.
MAX_KNOTS = int(CAM_KEYS["profile_points"].hi or 65)


def is_cam(problem) -> bool:
    """True for a problem of the cam LSM."""
    return isinstance(problem, CamProblem)


@dataclass(frozen=True)
class CamShape:
    """What a journalled record of a cam point must fit: the lift's knots of its problem (its design columns,
    :func:`design_columns`)."""

    profile_points: int


# -- axes ---------------------------------------------------------------------------------------------------
def cam_keys() -> dict:
    """Every key a cam sweep may vary (module docstring): dotted key -> units kind (``"int"`` for a whole number)."""
    shared, sling = sweepable_keys(), sling_keys()
    out: dict = {}
    for section in ORDER:
        if section == "cam":
            out.update({f"cam.{k}": CAM_KEYS[k].kind for k in CAM_AXES if k in CAM_KEYS})
        elif section == "variables":
            out.update({f"variables.{k}": VARIABLE_KINDS[k] for k in BAR_VARIABLES + CAM_VARIABLES})
        else:
            skip = set(sling) | set(NOT_READ)
            out.update({k: v for k, v in shared.items() if k.startswith(f"{section}.") and k not in skip})
    return out


def key_kind(key: str) -> str | None:
    """The units kind of a cam sweep's key (None: not one)."""
    return cam_keys().get(key)


def resolve(name, file=ARGUMENT, where="vary") -> tuple[str, str]:
    """(dotted key, units kind) of a short or dotted key of a cam sweep."""
    keys = cam_keys()
    if isinstance(name, str) and name:
        if name in keys:
            return name, keys[name]
        if "." not in name:
            for section in ORDER:
                if f"{section}.{name}" in keys:
                    return f"{section}.{name}", keys[f"{section}.{name}"]
    shorts = sorted({k.rpartition(".")[2] for k in keys})
    found = f"the unknown key {name[:64]!r}" if isinstance(name, str) and name else shown(name)
    hint = suggest(name, shorts + list(keys)) if isinstance(name, str) else ""
    raise ProblemError(file, where, f"a key of the cam problem to vary ({_EXAMPLES}){hint}", found)


def _spec(key: str):
    """The schema entry of a key (its plain range), or None (a variable: checked with each point's problem)."""
    section, _, name = key.partition(".")
    if section == "cam":
        return CAM_KEYS[name]
    return SECTIONS.get(section, {}).get(name) if section != "variables" else None


def axis(key: str, values, file=ARGUMENT, where="vary", kind: str | None = None) -> Axis:
    """An axis of a cam sweep from ``"START:STOP:COUNT"``, ``"V1,V2,..."`` or a list (numbers SI, or strings with
    units), each value within its key's range (a one-line ProblemError naming the axis otherwise): the springs'
    :func:`synth.problem.axes.axis` with the cam's keys and ranges."""
    if kind is None:
        key, kind = resolve(key, file, where)
    return axes.axis(key, values, file, where, kind, spec_of=_spec, sling=False)


def parse_axis(text, file=ARGUMENT, where="vary") -> Axis:
    """An axis of a cam sweep from ``NAME=START:STOP:COUNT`` or ``NAME=V1,V2,...``."""
    if not isinstance(text, str) or text.count("=") != 1:
        raise ProblemError(file, where, "NAME=START:STOP:COUNT or NAME=V1,V2,...", shown(text))
    name, _, rest = text.partition("=")
    key, kind = resolve(name.strip(), file, where)
    return axis(key, rest.strip(), file, where, kind)


# -- the table's design ---------------------------------------------------------------------------------------
def design_columns(profile_points: int) -> tuple:
    """The design columns of a cam point of ``profile_points`` knots: :data:`DESIGN`, then ``lift_0`` .."""
    return DESIGN + tuple(f"lift_{j}" for j in range(profile_points))


def design_cells(design: cam_model.CamDesign, profile_points: int | None = None) -> dict:
    """A numeric cam design's columns (:func:`design_columns` of ``profile_points``, default the design's knots;
    NaN for a knot beyond the design's)."""
    d = design.to_dict()
    out = {name: float(d[name]) for name in DESIGN}
    out["followers"] = int(d["followers"])
    lift = d["lift"]
    n = len(lift) if profile_points is None else profile_points
    for j in range(n):
        out[f"lift_{j}"] = float(lift[j]) if j < len(lift) else math.nan
    return out


def knots_of_row(row) -> int:
    """The lift's knots of a table's row (its finite ``lift_j`` from 0)."""
    return finite_run(row, "lift_{}", 0)


def design_of_row(row, problem: CamProblem) -> cam_model.CamDesign:
    """The cam design of a table's row (a dict or a pandas row) for ``problem`` (its followers, roller width and
    contact; the row's torsion bar, radii, rate, preload and lift), SI."""
    names = cam_opt.names_of(problem)
    return cam_opt.design_of(problem, names, [float(row[n]) for n in names])


def names_of(problem) -> tuple:
    """The variables of a cam problem's NLP (:func:`synth.optimise.cam.names_of`)."""
    return cam_opt.names_of(problem)


def knots_of(problem) -> int:
    """The lift's knots of a cam problem (``cam.profile_points``)."""
    return int(problem.cam.profile_points)


def start_of_row(row, problem) -> tuple | None:
    """The design of a row as a start of ``problem``'s NLP (SI, in the order of its variables,
    :func:`synth.optimise.cam.names_of`), or None when the row is of another structure (other followers or
    knots: a start from it is never used)."""
    if not finite_cell(row.get("followers")) or int(row["followers"]) != problem.cam.followers:
        return None
    if knots_of_row(row) != problem.cam.profile_points:
        return None
    names = cam_opt.names_of(problem)
    values = [row[n] for n in names]
    return tuple(float(v) for v in values) if all(finite_cell(v) for v in values) else None


def start_of_design(design: cam_model.CamDesign, problem: CamProblem) -> tuple:
    """A cam design as a start of ``problem``'s NLP (an anchor's record keeps it so)."""
    return tuple(float(v) for v in cam_opt.values_of(cam_opt.names_of(problem), design))


def structure_of(problem) -> tuple:
    """What makes two cam points one program's: the followers, the knots and the NLP's samples."""
    return ("cam", problem.cam.followers, problem.cam.profile_points, problem.solver.samples)


# -- a point's solve ---------------------------------------------------------------------------------------
def solve_from(problem: CamProblem, start) -> tuple[cam_opt.CamSolution | None, int]:
    """A point solved from one design (a neighbour's), then re-checked and refined as :func:`synth.optimise.cam.solve`
    does its multistart's best; (the solution, iterations), the solution None when the start does not converge or
    its re-check still fails after the refinement."""
    solution = cam_opt.solve(problem, starts=[start])
    return (solution if solution.status == "optimal" else None), solution.iterations


def row_of(problem: CamProblem, solution: cam_opt.CamSolution, iterations: int, seconds: float, warm: bool) -> dict:
    """A cam point's row of the table (module docstring), SI."""
    m = solution.metrics
    row: dict = {
        "status": solution.status,
        "max_force_error": float(m["max_force_error"]),
        "spring_energy_max": float(m["spring_energy_max"]),
        "max_force_error_built": float(m["max_force_error_built"]),  # |FE| + H of the rollers' and guides' friction
        "hysteresis_max": float(m["hysteresis_max"]),
        **{k: float(m[k]) for k in METRICS},
    }
    if solution.design is not None:
        row.update(design_cells(solution.design))
    else:  # pragma: no cover - the cam's solve always gives its best iterate
        row.update(dict.fromkeys(design_columns(problem.cam.profile_points), math.nan))
    extra = solution.extra
    ipopt = str(extra.get("ipopt_status", ""))[:200]
    row.update(margins_and_run(CAM, solution.checks, iterations, seconds, warm, extra.get("refinements", 0), ipopt))
    return row


def solve_point(problem: CamProblem, start=None) -> dict:
    """Solve one cam point (module docstring): its row. From ``start`` (a neighbour's design, in the order of the
    NLP's variables) when it fits the problem's variables, else (or when that solve does not end optimal) as
    ``synth solve`` solves it."""
    t0 = time.perf_counter()
    iterations = 0
    if start is not None and np.size(start) == len(cam_opt.names_of(problem)):
        solution, iterations = solve_from(problem, start)
        if solution is not None:
            return row_of(problem, solution, iterations, time.perf_counter() - t0, True)
    solution = cam_opt.solve(problem)
    return row_of(problem, solution, iterations + solution.iterations, time.perf_counter() - t0, False)


def run_task(task) -> dict:
    """A cam task (:class:`synth.explore.point.Task`): ``{"id", "row", "warm"}`` of a point (no primal-dual warm
    start: the next point starts from this one's design), ``{"id", "anchor"}`` of an anchor."""
    row = solve_point(task.problem, task.start)
    if task.kind == "anchor":
        names = cam_opt.names_of(task.problem)
        finite = knots_of_row(row) == task.problem.cam.profile_points and all(finite_cell(row[n]) for n in names)
        design = [float(row[n]) for n in names] if finite else [math.nan] * len(names)
        return anchor_of(task.id, row, design)
    return {"id": task.id, "row": row, "warm": None}


# -- JSON of a point ------------------------------------------------------------------------------------------
def point_json(row, problem: CamProblem) -> dict:
    """A cam point's design as the JSON of designs gives it: ``design`` (:meth:`CamDesign.to_dict`) and ``cam``
    (base and roller radii, followers, follower rate and preload, the profile over the stroke: ``angle``,
    ``lift``, SI), from the row's columns; {} for a row without a finite design."""
    names = cam_opt.names_of(problem)
    if knots_of_row(row) != problem.cam.profile_points or not all(finite_cell(row[n]) for n in names):
        return {}
    design = design_of_row(row, problem)
    d = design.to_dict()
    q = np.linspace(-problem.requirements.stroke, problem.requirements.stroke, 181)
    prof = cam_model.profile(design, q)
    cam = {k: d[k] for k in ("base_radius", "roller_radius", "followers", "follower_rate", "follower_preload")}
    cam["profile"] = {"angle": [float(x) for x in prof["angle"]], "lift": [float(x) for x in prof["lift"]]}
    return {"design": d, "cam": cam}


def marks(problem: CamProblem, error: str) -> dict:
    """The problem's own design on a front figure: {label: (spring energy J, force error N)}; {} without one."""
    if problem.design is None:
        return {}
    m = cam_opt.metrics_of(problem, problem.design, problem.solver.dense_points)
    return {f"{problem.name} [cam]": (m["spring_energy_max"], m["max_force_error"])}


def input_values(row, inputs) -> dict:
    """The problem-file keys of a table row's inputs (the swept keys among ``inputs``), as a problem file writes
    them."""
    keys = cam_keys()
    values: dict = {}
    for key in inputs:
        kind = keys.get(key)
        if kind is not None:
            v = row[key]
            values[key] = int(v) if kind == "int" else float(v) if kind == "float" else si_text(float(v), kind)
    return values


def point_problem(problem, row, inputs):
    """The cam problem of a table row's point: the swept problem with the row's inputs."""
    values = input_values(row, inputs)
    return problem.with_values(values) if values else problem


def problem_values(row, base, inputs, front: bool) -> dict:
    """The problem-file keys that make ``base`` the problem of a table's row: its inputs, and its design as
    ``[cam]``'s design values and ``[design]``'s torsion bar (:func:`synth.optimise.cam.solution_file`'s keys)."""
    values = input_values(row, inputs)
    if front:
        values["objective.minimise"] = "force_error"
    n = knots_of_row(row)
    values["cam.profile_points"] = n
    values["cam.followers"] = int(row["followers"])
    for k in ("base_radius", "roller_radius", "follower_preload"):
        values[f"cam.{k}"] = si_text(float(row[k]), "length")
    values["cam.follower_rate"] = si_text(float(row["follower_rate"]), "spring_rate")
    values["cam.profile"] = [si_text(float(row[f"lift_{j}"]), "length") for j in range(n)]
    for k, kind in (("T_prime", "torsional_stiffness"), ("q_st", "angle"), ("d", "length"), ("L_tor", "length")):
        values[f"design.{k}"] = si_text(float(row[k]), kind)
    return values


def estimate_seconds(problem, total: int, heads: int, workers: int) -> float:
    """A cam sweep's wall time on this project's machines, s: a program built per point (and per refinement), each
    chain's first point with the multistart, every other point one start (measured: about 0.4 s a build, 1.2 s a
    refinement's, 0.2 s a start of liu2018_cam), times 2 for the spread."""
    build, refine, start = 0.4, 1.2, 0.2
    work = total * (build + refine) + heads * problem.solver.multistart * start + (total - heads) * start
    return 2.0 * work / max(1, workers)
