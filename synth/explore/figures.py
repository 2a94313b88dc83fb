"""Figures and the report of a sweep table (engineering units: N, J, mm, deg).

Every point is on every figure: the points that hold (optimal, dense re-check passed) as answers, the
infeasible and failed ones marked along the bottom edge at their input (a front's point at its cap),
so a sweep with one answer among many infeasible points shows them all. An axis of whole numbers
(``springs.count``) has whole-number ticks; a quantity constant within round-off
(:data:`synth.explore.table.ROUND_OFF`) is drawn flat around its value and said to be constant,
never magnified into a trend by an offset ("1e-9+3.8e1").

A layout axis (``springs.groups``, a column of text such as ``[4,4]``) is drawn with one tick per layout, in
the order of the axis; the report lists each group's design columns (``e_1``, ``e_2``, ..) when a point has
more than one spring group.

The force error drawn and listed is the table's error column (:func:`synth.explore.front.error_column`):
the built unit's |FE| + H, labelled so, when the problem's ``[objective] force_error_measure`` is
``"built"``; the frictionless |FE| otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from synth.explore import cam as cam_sweep
from synth.explore.front import BUILT, CAP, ERROR, LABELS, error_column, grid_inputs, knees
from synth.explore.table import ROUND_OFF, column_units, constant, status_text, verdict
from synth.model.design import GROUP_PARAMETERS
from synth.problem.axes import sweepable_keys
from synth.report import display, fmt, table

#: How each kind of point that is no answer is marked (matplotlib marker, colour, legend label).
MARKS = {
    "infeasible": ("v", "tab:red", "infeasible"),
    "failed": ("X", "0.25", "failed (solver or dense re-check)"),
}
#: Where the marks sit: this fraction of the plot's height above its bottom edge.
MARK_HEIGHT = 0.03
#: Design values listed per point in the report, in this order.
DESIGN = ("T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi")
#: A cam sweep's (:mod:`synth.explore.cam`): the design, then the energy over the ideal bound and the cam's limits.
CAM_DESIGN = (
    "T_prime",
    "q_st",
    "d",
    "L_tor",
    "base_radius",
    "roller_radius",
    "follower_rate",
    "follower_preload",
    "followers",
    "energy_ratio",
    "pressure_angle_max",
    "contact_stress_max",
)
#: Most points the report lists one by one (the table has them all).
MAX_LISTED = 2000
#: The error columns' names in the report's tables (no "|": a Markdown table's cell).
IN_TABLES = {ERROR: "max force error", BUILT: "built force error"}


def _label(key: str, value) -> str:

    if isinstance(value, str):  # a layout: [4,4]
        return f"{key.rpartition('.')[2]} = {value}"
    v, unit = display(float(value), column_units().get(key, "1"))
    return f"{key.rpartition('.')[2]} = {v:.4g} {unit}".strip()


def _input(value, si_unit: str, digits: int = 5) -> str:
    """An input of the table as the report shows it: in its unit, a layout as its text."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):  # a layout of the metadata's axes
        return "[" + ",".join(str(int(n)) for n in value) + "]"
    return fmt(value, si_unit, digits)


def design_listed(df) -> tuple:
    """The design columns the report lists: :data:`DESIGN`, and with more than one spring group in the table each
    per-group parameter of every group in place of the flat (first group's) one, and each group's spring count; a
    cam sweep's :data:`CAM_DESIGN`."""
    if "base_radius" in df.columns and "k" not in df.columns:
        return CAM_DESIGN
    n = 1
    while f"n_springs_{n + 1}" in df.columns:
        n += 1
    if n == 1:
        return DESIGN
    out: list[str] = []
    for name in DESIGN:
        out += [f"{name}_{g}" for g in range(1, n + 1)] if name in GROUP_PARAMETERS else [name]
    return (*out, *(f"n_springs_{g}" for g in range(1, n + 1)))


def _text(column) -> bool:
    """True for a column of text (a layout axis), whatever pandas stores it as."""
    return len(column) > 0 and all(isinstance(v, str) for v in column)


def _categories(df, key: str):
    """A table with a text column ``key`` (a layout axis) as positions 0, 1, .. in the order the values first
    appear, and the values in that order; ``(df, None)`` for a numeric column."""
    if not _text(df[key]):
        return df, None
    order = list(dict.fromkeys(df[key]))
    return df.assign(**{key: df[key].map({v: float(i) for i, v in enumerate(order)})}), order


def _groups(df):
    inputs = grid_inputs(df)
    if not inputs:
        return [("", df)]
    return [
        (", ".join(_label(k, v) for k, v in zip(inputs, np.atleast_1d(key))), g)
        for key, g in df.groupby(inputs, sort=True)
    ]


def _mark(ax, kind: str, xs, labelled: set, suffix: str = "") -> None:
    """Points that are no answer, at their x along the bottom edge (x in data, y in the axes' height)."""
    xs = [float(x) for x in xs if math.isfinite(float(x))]
    if not xs:
        return
    marker, color, label = MARKS[kind]
    ax.plot(
        xs,
        [MARK_HEIGHT] * len(xs),
        linestyle="none",
        marker=marker,
        ms=7,
        color=color,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        zorder=4,
        label=None if kind in labelled else label + suffix,
    )
    labelled.add(kind)


def hold_constant(ax, values, unit: str = "") -> bool:
    """Draw the y axis of a linear plot without an offset; when ``values`` are one value within round-off,
    centre the axis on it (+-5 %) and say so on the plot. True when they are."""
    from matplotlib.ticker import ScalarFormatter  # lazy: matplotlib (start-up time)

    formatter = ScalarFormatter(useOffset=False)
    formatter.set_scientific(False)
    ax.yaxis.set_major_formatter(formatter)
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size < 2 or not constant(v):
        return False
    mid = float(np.mean(v))
    pad = 0.05 * abs(mid) or 1.0
    ax.set_ylim(mid - pad, mid + pad)
    ax.text(
        0.99,
        0.95,
        f"constant within round-off: {mid:.6g} {unit}".rstrip(),
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=8,
    )
    return True


def whole_ticks(ax, key: str, values) -> bool:
    """Whole-number ticks on the x axis of a key that takes whole numbers (the swept values themselves
    when there are at most 20). True when the key is one."""
    from matplotlib.ticker import FixedLocator, MaxNLocator  # lazy: matplotlib (start-up time)

    if (sweepable_keys().get(key) or cam_sweep.key_kind(key)) != "int":
        return False
    v = np.unique(np.asarray(values, float))
    v = v[np.isfinite(v)]
    if 0 < v.size <= 20:
        ax.xaxis.set_major_locator(FixedLocator(v))
    else:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    return True


def error_label(column: str) -> str:
    """The y label of an error column: ``"max force error over the stroke, N"``, or ``"built force error
    |FE| + H (N)"``."""
    return f"{LABELS[BUILT]} (N)" if column == BUILT else "max force error over the stroke, N"


def front_figure(df, marks=None, title: str = ""):
    """Max force error (the table's error column: the built unit's |FE| + H with the measure ``"built"``)
    against spring energy: the points that hold, the non-dominated ones joined (one line per grid point),
    each front's knee circled; the infeasible and failed points marked at their cap along the bottom; a
    grid point without a front (its ends infeasible or failed) named on the plot; and marked designs
    ``{label: (spring energy J, force error N)}`` (the force error of the error column)."""
    from synth.plots import subplots  # lazy: matplotlib (start-up time)

    error = error_column(df)
    fig, ax = subplots(figsize=(7, 4.5))
    kind = verdict(df)
    knee = set(knees(df))
    labelled: set = set()
    no_front = []
    for label, g in _groups(df):
        k = kind[df.index.get_indexer(g.index)]
        ok = g[k == "holds"]
        front = ok[ok["pareto"]].sort_values("spring_energy_max")
        color = None
        if len(ok):
            (line,) = ax.plot(
                front["spring_energy_max"],
                front[error],
                "-o",
                ms=3,
                label=f"non-dominated{': ' + label if label else ''}",
            )
            color = line.get_color()
        other = ok[~ok["pareto"]]
        if len(other):
            ax.plot(other["spring_energy_max"], other[error], "x", color=color, ms=4)
        at_knee = ok[ok.index.isin(knee)]
        if len(at_knee):
            ax.plot(
                at_knee["spring_energy_max"],
                at_knee[error],
                "o",
                ms=10,
                mfc="none",
                mec=color,
                mew=1.5,
                label="knee" + (f": {label}" if label else ""),
                zorder=5,
            )
        caps = g[CAP] if CAP in g.columns else None
        for bad in MARKS:
            rows = g[k == bad]
            if not len(rows):
                continue
            xs = caps[rows.index] if caps is not None else np.full(len(rows), np.nan)
            _mark(ax, bad, xs, labelled, " (at its cap)")
            if not np.isfinite(np.asarray(xs, float)).any():
                no_front.append((label or "the problem", bad))
    for label, bad in no_front:
        marker, color, text = MARKS[bad]
        ax.plot([], [], linestyle="none", marker=marker, color=color, label=f"no front at {label}: {text}")
    if no_front:
        ax.text(
            0.01,
            0.99,
            "\n".join(f"no front at {label}: {MARKS[bad][2]}" for label, bad in no_front[:8]),
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=7,
            color="tab:red",
        )
    for label, (energy, error) in (marks or {}).items():
        ax.plot([energy], [error], "*", ms=13, color="k", zorder=5)
        ax.annotate(label, (energy, error), textcoords="offset points", xytext=(8, 6))
    ax.set_xlabel("spring energy (largest over the stroke), J")
    ax.set_ylabel(error_label(error))
    if (kind == "holds").any() or marks:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "epsilon-constraint front")
    fig.tight_layout()
    return fig


def _per_value(g, key: str, kind, knee_rows: set, error: str = ERROR):
    """A front's figures at each value of ``key``: (x, knee error, knee energy, least error, least
    energy) of the values with an answer, and (x, verdict) of those without one."""
    answers, none = [], []
    for x, h in g.groupby(key, sort=True):
        k = kind[h.index]
        ok = h[k == "holds"]
        if not len(ok):
            none.append((x, "infeasible" if (k == "infeasible").any() else "failed"))
            continue
        knee = ok[ok.index.isin(knee_rows)]
        kr = knee.iloc[0] if len(knee) else None
        answers.append(
            (
                x,
                kr[error] if kr is not None else math.nan,
                kr["spring_energy_max"] if kr is not None else math.nan,
                ok[error].min(),
                ok["spring_energy_max"].min(),
            )
        )
    return answers, none


def influence_figure(df, key: str, title: str = ""):
    """Both objectives against one swept key (the paper's Fig. 6-7 manner), one line per value of the
    other keys: the points that hold joined, the infeasible and failed ones marked along the bottom at
    their value. With a front at each grid point, the knee of each front (solid) and the front's ends
    (dotted: its least force error above, its least spring energy below)."""
    import pandas as pd  # lazy: pandas (start-up time)

    from synth.plots import subplots  # lazy: matplotlib (start-up time)

    df, categories = _categories(df, key)
    unit = column_units().get(key, "1")
    error = error_column(df)
    front = CAP in df.columns
    others = [c for c in df.columns if "." in c and not c.startswith("margin.") and c != key and c != CAP]
    fig, (a1, a2) = subplots(2, 1, figsize=(7, 6), sharex=True)
    kind = pd.Series(verdict(df), index=df.index)
    knee_rows = set(knees(df))
    groups = list(df.groupby(others, sort=True)) if others else [((), df)]
    labelled: set = set()
    drawn: dict = {error: [], "spring_energy_max": []}
    for val, g in groups:
        label = ", ".join(_label(k, v) for k, v in zip(others, np.atleast_1d(val))) if others else None
        if front:
            answers, none = _per_value(g, key, kind, knee_rows, error)
            x = display(np.array([a[0] for a in answers], float), unit)[0]
            (line,) = a1.plot(x, [a[1] for a in answers], "-o", ms=3, label=("knee" + (f": {label}" if label else "")))
            a1.plot(x, [a[3] for a in answers], ":", color=line.get_color())
            a2.plot(x, [a[2] for a in answers], "-o", ms=3, color=line.get_color())
            a2.plot(x, [a[4] for a in answers], ":", color=line.get_color())
            drawn[error] += [v for a in answers for v in (a[1], a[3])]
            drawn["spring_energy_max"] += [v for a in answers for v in (a[2], a[4])]
            bad = [(display(float(x0), unit)[0], v) for x0, v in none]
        else:
            ok = g[kind[g.index] == "holds"].sort_values(key)
            x = display(ok[key].to_numpy(float), unit)[0]
            a1.plot(x, ok[error], "-o", ms=3, label=label)
            a2.plot(x, ok["spring_energy_max"], "-o", ms=3)
            drawn[error] += list(ok[error])
            drawn["spring_energy_max"] += list(ok["spring_energy_max"])
            bad = [(display(float(r[key]), unit)[0], kind[i]) for i, r in g.iterrows() if kind[i] != "holds"]
        for which in MARKS:
            xs = [x0 for x0, v in bad if v == which]
            _mark(a1, which, xs, labelled)
            _mark(a2, which, xs, labelled | {which})
    if front:
        a1.plot([], [], ":", color="0.4", label="front's least force error (below: least spring energy)")
    a1.set_ylabel(f"{LABELS[BUILT]} (N)" if error == BUILT else "max force error, N")
    a2.set_ylabel("spring energy, J")
    a2.set_xlabel(f"{key} ({display(1.0, unit)[1] or '-'})")
    for a, col, what in ((a1, error, "N"), (a2, "spring_energy_max", "J")):
        hold_constant(a, drawn[col], what)
        if not np.isfinite(np.asarray(drawn[col], float)).any():  # nothing to draw but the marks
            a.set_yticks([])
            a.text(0.5, 0.5, "no point holds", transform=a.transAxes, ha="center", va="center", color="tab:red")
    if categories is not None:
        a2.set_xticks(range(len(categories)), categories)
        a2.set_xlim(-0.5, len(categories) - 0.5)
        a2.set_xlabel(key)
    else:
        whole_ticks(a2, key, display(df[key].to_numpy(float), unit)[0])
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    if (others and len(groups) <= 12) or labelled or front:
        a1.legend(fontsize=7, loc="best")
    a1.set_title(title or f"influence of {key.rpartition('.')[2]}")
    fig.tight_layout()
    return fig


# -- the report ------------------------------------------------------------------------------------


def _number(value, si_unit: str, digits: int = 5) -> str:
    v = float(value)
    if not math.isfinite(v):
        return "-"
    return f"{display(v, si_unit)[0]:.{digits}g}"


def _change(a: float, b: float, si_unit: str) -> str:
    """A change between two values, 0 when they are one value within round-off."""
    if constant([a, b]):
        return fmt(0.0, si_unit)
    return fmt(b - a, si_unit, 4)


def _header(key: str, si_unit: str) -> str:
    shown = display(1.0, si_unit)[1]
    return f"{key}, {shown}" if shown else key


def _points_table(df, units: dict, inputs: list) -> list:
    """Every point: its inputs, status, dense re-check, both objectives and its design (the ones that
    hold), and the mark of a non-dominated point and of its front's knee."""
    kind = verdict(df)
    front = CAP in df.columns
    knee = set(knees(df))
    built = error_column(df) == BUILT
    errors = [ERROR, "hysteresis_max", BUILT] if built else [ERROR]
    design = design_listed(df)
    headers = [
        *(_header(k, units.get(k, "1")) for k in inputs),
        "status",
        "re-check",
        "max force error, N",
        *(["hysteresis H, N", f"{IN_TABLES[BUILT]}, N"] if built else []),
        "spring energy, J",
        *(_header(n, units.get(n, "1")) for n in design),
        "mark",
    ]
    rows = []
    for n, (i, r) in enumerate(df.iterrows()):
        if n == MAX_LISTED:
            break
        holds = kind[n] == "holds"
        mark = "KNEE" if i in knee else ("non-dominated" if bool(r["pareto"]) else "")
        shown = r["status"] == "optimal"  # an optimum's values, also when its re-check fails
        rows.append(
            [
                *(r[k] if isinstance(r[k], str) else _number(r[k], units.get(k, "1")) for k in inputs),
                r["status"],
                "passes" if bool(r["passed"]) else ("FAILS" if r["status"] == "optimal" else "-"),
                *(_number(r[c], "N") if shown else "-" for c in errors),
                _number(r["spring_energy_max"], "J") if shown else "-",
                *(_number(r[c], units.get(c, "1")) if shown else "-" for c in design),
                mark if holds else "",
            ]
        )
    title = "Points (each point's design; "
    title += "KNEE: the knee of its front, synth.pick(..., knee=True); " if front else ""
    title += "non-dominated: no other point beats it in both objectives)"
    lines = ["", title, table(headers, rows)]
    if len(df) > MAX_LISTED:
        lines.append(f"(the first {MAX_LISTED} of {len(df)} points; every point is in sweep.parquet)")
    return lines


def report(df, meta: dict) -> str:
    """The sweep as text: what was swept, how the points ended, every point with its status and design
    (the knee of each front marked), the non-dominated points, and (a grid) what each step changes."""

    units = column_units()
    name = meta.get("name")
    lines = [
        f"synth sweep: {meta['problem']}{f' (sweep {name})' if name else ''}: {len(df)} points",
        "units: energies J, forces N, lengths mm, angles deg, spring rate N/mm, torsion-bar rate T' N*m/deg",
        "",
    ]
    for ax in meta["axes"]:
        shown = ", ".join(_input(v, units.get(ax["key"], "1"), 4) for v in ax["values"])
        lines.append(f"axis {ax['key']}: {shown}")
    if meta["front"]:
        lines.append(
            f"front: {meta['front']} caps of objective.spring_energy_max per grid point"
            + (
                ""
                if meta["front_range"] is None
                else f" over {meta['front_range'][0]:.4g}...{meta['front_range'][1]:.4g} J"
            )
        )
    counts = df["status"].value_counts().to_dict()
    lines.append(
        "status: "
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        + f"; dense re-check holds at {int(df['passed'].sum())} of {len(df)} points"
    )
    kind = verdict(df)
    held = df[kind == "holds"]
    error = error_column(df)
    if error == BUILT:
        lines.append(
            f"force error: {IN_TABLES[BUILT]} = |FE| + H, what the built unit shows ([objective] "
            "force_error_measure = built; H the hysteresis of the hinge friction of [hinges])"
        )
    if len(held) >= 2:
        for col, what, unit in (
            (error, LABELS[error], "N"),
            ("spring_energy_max", "spring energy", "J"),
        ):
            if constant(held[col]):
                lines.append(
                    f"{what}: {fmt(float(held[col].mean()), unit)} at every point that holds "
                    f"(constant within round-off, {ROUND_OFF:g} relative)"
                )
    inputs = [c for c in df.columns if "." in c and not c.startswith("margin.")]
    lines += _points_table(df, units, inputs)
    rows = []
    for _, r in df[df["pareto"]].iterrows():
        rows.append(
            [_input(r[k], units.get(k, "1"), 5) for k in inputs]
            + [
                fmt(r["spring_energy_max"], "J"),
                fmt(r[error], "N"),
                status_text(r),
                "KNEE" if "knee" in r.index and bool(r["knee"]) else "",
            ]
        )
    lines += [
        "",
        "Non-dominated points",
        table([*inputs, "spring energy", IN_TABLES[error], "status", "mark"], rows),
    ]
    grid = [ax["key"] for ax in meta["axes"]]
    if grid and not meta["front"]:
        lines += ["", "What each step of the last axis changes (between two points that hold; '-' otherwise)"]
        key = grid[-1]
        steps = []
        others = [k for k in grid if k != key]
        text = any(_text(df[k]) for k in others)  # a layout axis: its points in the axis's order, not the text's
        groups = df.groupby(others, sort=not text) if others else [((), df)]
        layouts: list = next((a["values"] for a in meta["axes"] if a["key"] == key), [])
        rank = {_input(v, "1"): i for i, v in enumerate(layouts)}  # a layout axis: in the axis's order
        for _, g in groups:
            g = g.sort_values(key, key=lambda c: c.map(rank)) if _text(g[key]) else g.sort_values(key)
            for (_, a), (_, b) in zip(g.iloc[:-1].iterrows(), g.iloc[1:].iterrows()):
                both = all(r["status"] == "optimal" and bool(r["passed"]) for r in (a, b))
                steps.append(
                    [
                        *(_input(a[k], units.get(k, "1"), 4) for k in others),
                        f"{_input(a[key], units.get(key, '1'), 4)} -> {_input(b[key], units.get(key, '1'), 4)}",
                        f"{status_text(a)} -> {status_text(b)}",
                        _change(a[error], b[error], "N") if both else "-",
                        _change(a["spring_energy_max"], b["spring_energy_max"], "J") if both else "-",
                    ]
                )
        lines.append(table([*others, key, "status", f"change of {IN_TABLES[error]}", "change of spring energy"], steps))
    return "\n".join(lines)
