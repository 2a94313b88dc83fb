"""The sweep table: one row per point, its columns and units, the non-dominated points.

Columns, in order: the swept inputs (dotted problem-file keys, SI), ``status``, the two objectives
``max_force_error`` (N) and ``spring_energy_max`` (J) of the dense re-check, the built unit's
``max_force_error_built`` (|FE| + H over the stroke and both directions, N) and ``hysteresis_max`` (the
largest hysteresis H of the hinges of ``[hinges]``, N; without them the two are ``max_force_error`` and 0),
the design
(``T_prime, q_st, k, l0, l_st, e, r, d, L_tor, phi, n_springs, R``, SI; when a point has more than one
spring group, the flat spring columns are the first group's and each group's follow,
``n_springs_<g>, k_<g>, l0_<g>, l_st_<g>, e_<g>, r_<g>, phi_<g>``, NaN for a group a point does not have,
:func:`synth.explore.point.design_columns`), the margin of every
requirement of the registry (``margin.<name>``, SI, NaN where the problem does not ask for it),
``iterations`` and ``solve_time_s``; then ``passed`` (every dense check holds), ``pareto`` (not
dominated in both objectives within its group: the points of one front, or of the whole grid; the force
error of the error column, :func:`synth.explore.front.error_column`: ``max_force_error_built`` when the
problem's ``[objective] force_error_measure`` is ``"built"``, else ``max_force_error``),
``knee`` (the knee of its front, :func:`synth.explore.front.knees`, the rule of ``synth.pick(..., knee=True)``: a
front sweep's, or a grid's with ``spring_energy_max`` as an axis; False without a cap on the spring energy),
``warm_started``, ``refinements``, ``ipopt_status`` and ``point`` (the point's id).

A layout axis (``springs.groups``) is a column of text, each point's layout as ``[4,4]``.

A cam sweep's table (:mod:`synth.explore.cam`) has the cam's design columns in place of the springs' (the torsion
bar's, ``base_radius``, ``roller_radius``, ``roller_width``, ``follower_rate``, ``follower_preload``, ``followers``
and the lift at each knot ``lift_0`` .., NaN for a knot a point does not have), the cam's figures after the built
unit's columns (``energy_ratio``, ``pressure_angle_max``, ``contact_stress_max``, .., :data:`synth.explore.cam.METRICS`;
the built unit's are the force law's and 0: the cam has no hinges) and the margins of the cam's requirements.

A point *holds* when its status is ``optimal`` and its dense re-check passes; only such points are
non-dominated, knees, or drawn as answers (the others are marked as infeasible or failed).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from synth.explore import cam as cam_sweep
from synth.explore.front import error_column_of, knees
from synth.explore.plan import Plan
from synth.explore.point import GROUP_COLUMNS, design_cells, design_columns, design_of_row
from synth.problem.axes import layout_of, sweepable_keys
from synth.problem.groups import MAX_GROUPS
from synth.problem.loader import load
from synth.problem.schema import DESIGN_UNITS
from synth.requirements import CAM, DEFAULT
from synth.units import KINDS

OBJECTIVES = ("max_force_error", "spring_energy_max")
#: The built unit's columns (:data:`synth.explore.recheck.BUILT`), N.
BUILT_COLUMNS = ("max_force_error_built", "hysteresis_max")
#: Values that differ by less than this fraction of their magnitude are one value: the solver's and the
#: dense re-check's round-off (a cap that binds is met within about 1e-11 of it), far below the five
#: digits a report shows.
ROUND_OFF = 1e-6


def constant(values) -> bool:
    """True when the finite values (at least one) differ by no more than :data:`ROUND_OFF` of their
    largest magnitude: one value up to round-off."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return bool(v.size) and float(np.ptp(v)) <= ROUND_OFF * float(np.max(np.abs(v)))


def verdict(df):
    """Each row's verdict: ``"holds"`` (optimal, dense re-check passed), ``"infeasible"``, or ``"failed"``
    (the solver failed, or an optimum's dense re-check fails)."""
    holds = (df["status"] == "optimal") & df["passed"].astype(bool)
    return np.where(holds, "holds", np.where(df["status"] == "infeasible", "infeasible", "failed"))


def status_text(row) -> str:
    """A row's status as the reports show it: the status, with an optimum whose dense re-check fails
    said so."""
    if row["status"] == "optimal" and not bool(row["passed"]):
        return "optimal, re-check fails"
    return str(row["status"])


@functools.lru_cache(maxsize=1)
def column_units() -> dict:
    """SI units of the columns that have one (inputs by their key, margins by their requirement)."""

    out = {"max_force_error": "N", "spring_energy_max": "J", "solve_time_s": "s", **DESIGN_UNITS}
    out.update({f"{c}_{g}": DESIGN_UNITS[c] for c in GROUP_COLUMNS for g in range(1, MAX_GROUPS + 1)})
    out.update({c: "N" for c in BUILT_COLUMNS})
    for key, kind in sweepable_keys().items():
        out[key] = KINDS[kind].si if kind in KINDS else "1"
    for r in (*DEFAULT, *CAM):
        out[f"margin.{r.name}"] = r.unit
    # a cam sweep's: its inputs, its design columns and figures (the knots' lifts: m)
    out.update({key: KINDS[kind].si if kind in KINDS else "1" for key, kind in cam_sweep.cam_keys().items()})
    out.update(cam_sweep.UNITS)
    out.update({f"lift_{j}": "m" for j in range(cam_sweep.MAX_KNOTS)})
    return out


def non_dominated(energy, error, ok) -> np.ndarray:
    """Mask of the points (among ``ok``) that no other point beats in both objectives (lower is
    better; a tie in one and better in the other dominates)."""
    energy, error, ok = np.asarray(energy, float), np.asarray(error, float), np.asarray(ok, bool)
    out = np.zeros(len(energy), bool)
    idx = np.flatnonzero(ok & np.isfinite(energy) & np.isfinite(error))
    for i in idx:
        e, f = energy[i], error[i]
        others = idx[idx != i]
        dominated = np.any((energy[others] <= e) & (error[others] <= f) & ((energy[others] < e) | (error[others] < f)))
        out[i] = not dominated
    return out


def filled(row: dict, problem) -> dict:
    """A journalled row with the built unit's columns (:data:`BUILT_COLUMNS`): a row written before they
    were columns gets them from its design, by the dense re-check's own function (the solve is kept);
    NaN where its design is not finite (a point that did not solve)."""
    if all(c in row for c in BUILT_COLUMNS):
        return row
    columns = design_columns(len(problem.springs.group_counts))
    design = [row.get(c, math.nan) for c in columns]
    values = dict.fromkeys(BUILT_COLUMNS, math.nan)
    if all(isinstance(v, (int, float)) and math.isfinite(v) for v in design):
        from synth.explore.recheck import objectives  # lazy: the dense re-check (casadi)
        from synth.optimise.solve import dense_points  # lazy: the solver's grid (casadi)

        m = objectives(problem, design_of_row(row, len(problem.springs.group_counts)), dense_points(problem))
        values = {c: m[c] for c in BUILT_COLUMNS}
    return {**row, **values}


def frame(plan: Plan, records: dict):
    """The table of a finished plan (see the module docstring)."""
    import pandas as pd  # lazy: pandas (start-up time)

    rows = []
    names = plan.registry.names
    n_groups = plan.n_groups
    columns = plan.design_columns()
    for pid, group, inputs in plan.rows():
        rec = records.get(pid)
        if rec is not None and plan.cam:
            row = {**dict.fromkeys(columns, math.nan), **rec["row"]}  # a knot this point does not have: NaN
        elif rec is not None:
            row = filled(dict(rec["row"]), group.problem)
            if n_groups > 1 and len(group.problem.springs.group_counts) < n_groups:  # every group's columns
                row.update(design_cells(design_of_row(row, len(group.problem.springs.group_counts)), n_groups))
        else:  # no front at this grid point: its anchors say why
            row = {
                "status": plan.anchor_status(group) or "failed",
                "passed": False,
                "warm_started": False,
                "refinements": 0,
                "ipopt_status": "",
                "iterations": 0,
                "solve_time_s": 0.0,
            }
            for c in (*OBJECTIVES, *BUILT_COLUMNS, *plan.metric_columns, *columns, *(f"margin.{n}" for n in names)):
                row[c] = math.nan
        rows.append({**inputs, **row, "point": pid, "_group": group.index})
    inputs = [ax.key for ax in plan.axes] + (["objective.spring_energy_max"] if plan.spec.front else [])
    order = inputs + [
        "status",
        *OBJECTIVES,
        *BUILT_COLUMNS,
        *plan.metric_columns,
        *columns,
        *(f"margin.{n}" for n in names),
        "iterations",
        "solve_time_s",
        "passed",
        "pareto",
        "knee",
        "warm_started",
        "refinements",
        "ipopt_status",
        "point",
    ]
    df = pd.DataFrame(rows)
    error = error_column_of(plan.problem)
    df.attrs["synth"] = {"force_error_column": error}
    df["pareto"] = False
    ok = (df["status"] == "optimal") & df["passed"].astype(bool)
    groups = df["_group"] if plan.spec.front else np.zeros(len(df), int)
    for gval in np.unique(groups):
        sel = np.asarray(groups == gval)
        mask = non_dominated(df.loc[sel, "spring_energy_max"], df.loc[sel, error], ok[sel])
        df.loc[sel, "pareto"] = mask
    df["knee"] = False  # each front's knee (a front sweep's, or a grid's over the spring energy cap): pick's rule
    df.loc[knees(df.drop(columns="_group")), "knee"] = True
    df = df[order]
    for c in ("passed", "pareto", "knee", "warm_started"):
        df[c] = df[c].astype(bool)
    for c in ("iterations", "refinements"):
        df[c] = df[c].astype(int)
    return df.reset_index(drop=True)


def input_value(value):
    """A table's input as the ``--json`` contract gives it: a float (SI), a layout as its list of springs."""
    return list(layout_of(value)) if isinstance(value, str) else float(value)


def pareto_points(df) -> list:
    """The non-dominated points as the ``--json`` contract lists them, lowest spring energy first; a cam sweep's
    with each point's ``design`` and ``cam`` (:func:`synth.explore.cam.point_json`)."""
    problem = cam_problem_of(df)
    inputs = [c for c in df.columns if "." in c and not c.startswith("margin.")]
    out = []
    for _, r in (
        df[df["pareto"]]
        .sort_values([c for c in inputs if c != "objective.spring_energy_max"] + ["spring_energy_max"])
        .iterrows()
    ):
        entry = {
            "spring_energy_max": float(r["spring_energy_max"]),
            "max_force_error": float(r["max_force_error"]),
            **{c: float(r[c]) for c in BUILT_COLUMNS if c in r.index},
            "status": r["status"],
            "passed": bool(r["passed"]),
            "knee": bool(r["knee"]) if "knee" in r.index else False,
            "point": str(r["point"]) if "point" in r.index else None,
        }
        entry.update({k: input_value(r[k]) for k in inputs})
        if problem is not None:
            entry.update(cam_sweep.point_json(r, cam_sweep.point_problem(problem, r, inputs)))
        out.append(entry)
    return out


def cam_problem_of(df):
    """The swept cam problem a table keeps in its ``attrs`` (:func:`synth.explore.run`), or None (a springs' table,
    or one without its problem)."""
    tables = (df.attrs.get("synth") or {}).get("problem")
    if not isinstance(tables, dict) or (tables.get("mechanism") or {}).get("kind") != "cam":
        return None
    return load(tables)
