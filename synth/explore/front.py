"""Choosing a point of a front: the knee, or the best point within a limit of the other objective.

The force error a sweep minimises is its table's *error column* (:func:`error_column`):
``max_force_error`` (|FE|, the frictionless force law), or ``max_force_error_built`` (|FE| + H, what a
built unit with the hinges of ``[hinges]`` shows) when the problem's ``[objective] force_error_measure``
is ``"built"``. The knee, the non-dominated points and the figures use that column.

A cam sweep's point is picked alike: its problem is the cam problem with the row's inputs and its design as
``[cam]``'s design values and ``[design]``'s torsion bar (:func:`synth.explore.cam.problem_values`).
"""

from __future__ import annotations

import numpy as np

from synth.errors import ProblemError
from synth.explore import cam as cam_sweep
from synth.explore.point import design_of_row
from synth.problem.axes import layout_of, layout_values, sweepable_keys
from synth.problem.loader import load
from synth.problem.schema import DESIGN_PARAMETERS
from synth.problem.serialise import design_table
from synth.problem.types import Problem
from synth.units import UnitParseError, si_text, to_si

#: The column of the frictionless force error |FE| (N) and of the built unit's |FE| + H (N).
ERROR = "max_force_error"
BUILT = "max_force_error_built"
#: How each error column is named in figures and reports.
LABELS = {ERROR: "max force error", BUILT: "built force error |FE| + H"}


def error_column_of(problem) -> str:
    """The error column of a sweep of ``problem`` (a Problem, or its tables as a dict): :data:`BUILT`
    when its ``[objective] force_error_measure`` is ``"built"``, else :data:`ERROR`."""
    if isinstance(problem, dict):
        measure = (problem.get("objective") or {}).get("force_error_measure")
    else:
        measure = problem.objective.force_error_measure
    return BUILT if measure == "built" else ERROR


def error_column(df) -> str:
    """The error column of a sweep table: the one its ``attrs["synth"]`` names (``force_error_column``), else
    the one of the swept problem it keeps there, else :data:`ERROR` (a table without them)."""
    meta = df.attrs.get("synth") or {}
    column = meta.get("force_error_column")
    if column is None and isinstance(meta.get("problem"), dict):
        column = error_column_of(meta["problem"])
    return column if column in (ERROR, BUILT) and column in df.columns else ERROR


def knee_index(energy, error) -> int:
    """Index of the knee of a front: the point farthest below the line joining its two ends, both
    objectives scaled to 0..1 over the front."""
    x, y = np.asarray(energy, float), np.asarray(error, float)
    span_x, span_y = np.ptp(x) or 1.0, np.ptp(y) or 1.0
    xs, ys = (x - x.min()) / span_x, (y - y.min()) / span_y
    return int(np.argmax(1.0 - xs - ys))


def _candidates(df):
    if "pareto" not in df.columns:
        raise ProblemError("<python>", "df", "a table of synth.sweep (with its pareto column)", "other columns")
    cand = df[df["pareto"]]
    if cand.empty:
        raise ProblemError("<python>", "df", "a table with at least one optimal, non-dominated point", "none")
    return cand


def _quantity(value, kind: str, key: str) -> float:

    try:
        return to_si(value, kind)
    except UnitParseError as err:
        raise ProblemError("<python>", key, err.expected, err.found) from None


def choose(df, knee: bool = False, max_force_error=None, spring_energy_max=None, max_force_error_built=None):
    """The row chosen by one criterion (see :func:`pick`)."""
    given = [
        knee is True,
        max_force_error is not None,
        spring_energy_max is not None,
        max_force_error_built is not None,
    ]
    if sum(given) != 1:
        raise ProblemError(
            "<python>",
            "pick",
            "exactly one of knee=True, max_force_error=..., max_force_error_built=..., spring_energy_max=...",
            f"{sum(given)} criteria",
        )
    cand = _candidates(df)
    error = error_column(df)
    if knee:
        if CAP not in df.columns:
            raise ProblemError(
                "<python>",
                "pick",
                "a table with a front for the knee (synth.sweep(..., front=N), or an axis of spring_energy_max)",
                "a grid without a cap on the spring energy",
            )
        found = knees(df)
        if len(found) > 1:
            raise ProblemError(
                "<python>",
                "pick",
                "the rows of one front for the knee (select one grid point first)",
                f"{len(found)} fronts",
            )
        return df.loc[found[0]]
    for column, value in ((ERROR, max_force_error), (BUILT, max_force_error_built)):
        if value is None:
            continue
        if column not in cand.columns:
            raise ProblemError("<python>", column, f"a table with the column {column} (synth.sweep)", "none")
        limit = _quantity(value, "force", column)
        ok = cand[cand[column] <= limit]
        if ok.empty:
            raise ProblemError(
                "<python>",
                column,
                f"a limit the front reaches (its least is {cand[column].min():.4g} N)",
                f"{limit:.4g} N",
            )
        return ok.loc[ok["spring_energy_max"].idxmin()]
    limit = _quantity(spring_energy_max, "energy", "spring_energy_max")
    ok = cand[cand["spring_energy_max"] <= limit * (1 + 1e-9)]
    if ok.empty:
        raise ProblemError(
            "<python>",
            "spring_energy_max",
            f"a limit the front reaches (its least is {cand['spring_energy_max'].min():.4g} J)",
            f"{limit:.4g} J",
        )
    return ok.loc[ok[error].idxmin()]


#: The column of a front's cap on the spring energy (an input of every front point).
CAP = "objective.spring_energy_max"


def grid_inputs(df) -> list:
    """The swept keys of a sweep table (its dotted columns), without a front's cap."""
    return [c for c in df.columns if "." in c and not c.startswith("margin.") and c != CAP]


def knees(df) -> list:
    """The index labels of the knee of each front in a sweep table: the one rule of the table's ``knee`` column
    and of ``pick(..., knee=True)`` (:func:`choose`). A front is the rows of one grid point (the same swept inputs
    but the cap, :func:`grid_inputs`) of a table with a cap on the spring energy (:data:`CAP`: a sweep's
    ``front=N``, or ``spring_energy_max`` swept as an axis); its knee is :func:`knee_index` of its non-dominated
    points (on the table's error column, :func:`error_column`). Empty for a table without a cap, and no knee for a
    grid point whose front has no non-dominated point."""
    if CAP not in df.columns or "pareto" not in df.columns:
        return []
    inputs = grid_inputs(df)
    error = error_column(df)
    groups = [g for _, g in df.groupby(inputs, sort=True)] if inputs else [df]
    out = []
    for g in groups:
        cand = g[g["pareto"].astype(bool)]
        if not cand.empty:
            out.append(cand.index[knee_index(cand["spring_energy_max"], cand[error])])
    return out


def problem_of(row, base, front: bool) -> Problem:
    """The problem of a row: the base problem with the row's inputs and its design (a row of a layout sweep,
    ``springs.groups``, with the layout's keys, :func:`synth.problem.axes.layout_values`, and every group's
    design); a cam problem's by :func:`synth.explore.cam.problem_values`."""

    if cam_sweep.is_cam(base):
        inputs = [key for key in row.index if "." in key and not key.startswith("margin.")]
        return base.with_values(cam_sweep.problem_values(row, base, inputs, front))
    kinds = sweepable_keys()
    values: dict = {}
    counts = tuple(base.springs.group_counts)
    inputs = [key for key in row.index if "." in key and not key.startswith("margin.")]
    for key in inputs:
        if kinds[key] == "groups":
            counts = layout_of(row[key])
            values.update(layout_values(base, counts))
    for key in inputs:
        kind = kinds[key]
        v = row[key]
        if kind != "groups":
            values[key] = int(v) if kind == "int" else float(v) if kind == "float" else si_text(float(v), kind)
    if front:
        values["objective.minimise"] = "force_error"
    if len(counts) == 1 and base.springs.groups is None:
        for name, kind in DESIGN_PARAMETERS.items():
            values[f"design.{name}"] = si_text(float(row[name]), kind)
    else:  # the base's [design] keys replaced by the row's design (per group where its groups differ)
        for name in base.to_dict().get("design") or {}:
            values[f"design.{name}"] = None
        for name, text in design_table(design_of_row(row, len(counts))).items():
            values[f"design.{name}"] = text
    return base.with_values(values)


def pick(
    df, knee: bool = False, max_force_error=None, spring_energy_max=None, problem=None, max_force_error_built=None
) -> Problem:
    """The Problem of one point of a sweep table, with its design filled in (a cam sweep's: the cam problem with
    the point's design in ``[cam]`` and ``[design]``).

    Parameters
    ----------
    df : DataFrame
        A table of :func:`synth.sweep` (or its rows of one front).
    knee : bool
        The knee of the front (the point farthest below the line joining its ends, both objectives
        scaled to 0..1; the force error of the table's error column, :func:`error_column`: the built
        unit's |FE| + H when the problem's measure is ``"built"``).
    max_force_error : float or str
        The least spring energy among the points within this max force error |FE| (N, or "30 N").
    spring_energy_max : float or str
        The least force error (the error column) among the points within this spring energy (J, or "40 J").
    problem : Problem, optional
        The swept problem (default: the one the table keeps in ``df.attrs["synth"]``).
    max_force_error_built : float or str
        The least spring energy among the points within this built force error |FE| + H (N, or "30 N";
        the column ``max_force_error_built``).

    Returns
    -------
    Problem
        The point's problem (its swept inputs set) with ``[design]`` the point's design, ready for
        ``synth.evaluate``, ``synth.verify`` and ``synth.export``.
    """

    meta = df.attrs.get("synth", {})
    base = load(problem if problem is not None else meta.get("problem"))
    row = choose(df, knee, max_force_error, spring_energy_max, max_force_error_built)
    return problem_of(row, base, bool(meta.get("front", "objective.spring_energy_max" in df.columns)))
