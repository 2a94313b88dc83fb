"""Figures and the report of a sweep table (engineering units: N, J, mm, deg)."""

from __future__ import annotations

import numpy as np

from synth.explore.table import column_units
from synth.report import display, fmt, table


def _label(key: str, value) -> str:

    v, unit = display(float(value), column_units().get(key, "1"))
    return f"{key.rpartition('.')[2]} = {v:.4g} {unit}".strip()


def _groups(df):
    inputs = [c for c in df.columns if "." in c and not c.startswith("margin.") and c != "objective.spring_energy_max"]
    if not inputs:
        return [("", df)]
    return [
        (", ".join(_label(k, v) for k, v in zip(inputs, np.atleast_1d(key))), g)
        for key, g in df.groupby(inputs, sort=True)
    ]


def front_figure(df, marks=None, title: str = ""):
    """Max force error against spring energy: every point, the non-dominated ones joined (one line
    per grid point), and marked designs ``{label: (spring energy J, max force error N)}``."""
    from synth.plots import subplots  # lazy: matplotlib (start-up time)

    fig, ax = subplots(figsize=(7, 4.5))
    for label, g in _groups(df):
        ok = g[g["status"] == "optimal"]
        front = ok[ok["pareto"]].sort_values("spring_energy_max")
        (line,) = ax.plot(
            front["spring_energy_max"],
            front["max_force_error"],
            "-o",
            ms=3,
            label=f"non-dominated{': ' + label if label else ''}",
        )
        other = ok[~ok["pareto"]]
        if len(other):
            ax.plot(other["spring_energy_max"], other["max_force_error"], "x", color=line.get_color(), ms=4)
    for label, (energy, error) in (marks or {}).items():
        ax.plot([energy], [error], "*", ms=13, color="k", zorder=5)
        ax.annotate(label, (energy, error), textcoords="offset points", xytext=(8, 6))
    ax.set_xlabel("spring energy (largest over the stroke), J")
    ax.set_ylabel("max force error over the stroke, N")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "epsilon-constraint front")
    fig.tight_layout()
    return fig


def influence_figure(df, key: str, title: str = ""):
    """Both objectives against one swept key (the paper's Fig. 6-7 manner), one line per value of
    the other keys (and per cap of a front)."""
    from synth.plots import subplots  # lazy: matplotlib (start-up time)

    unit = column_units().get(key, "1")
    others = [c for c in df.columns if "." in c and not c.startswith("margin.") and c != key]
    fig, (a1, a2) = subplots(2, 1, figsize=(7, 6), sharex=True)
    groups = df.groupby(others, sort=True) if others else [((), df)]
    for val, g in groups:
        g = g[g["status"] == "optimal"].sort_values(key)
        x = display(g[key].to_numpy(float), unit)[0]
        label = ", ".join(_label(k, v) for k, v in zip(others, np.atleast_1d(val))) if others else None
        a1.plot(x, g["max_force_error"], "-o", ms=3, label=label)
        a2.plot(x, g["spring_energy_max"], "-o", ms=3)
    a1.set_ylabel("max force error, N")
    a2.set_ylabel("spring energy, J")
    a2.set_xlabel(f"{key} ({display(1.0, unit)[1] or '-'})")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    if others and len(groups) <= 12:
        a1.legend(fontsize=7, loc="best")
    a1.set_title(title or f"influence of {key.rpartition('.')[2]}")
    fig.tight_layout()
    return fig


def report(df, meta: dict) -> str:
    """The sweep as text: what was swept, how the points ended, the non-dominated points."""

    units = column_units()
    lines = [
        f"synth sweep: {meta['problem']}: {len(df)} points",
        "units: energies J, forces N, lengths mm, angles deg",
        "",
    ]
    for ax in meta["axes"]:
        shown = ", ".join(fmt(v, units.get(ax["key"], "1"), 4) for v in ax["values"])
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
    inputs = [c for c in df.columns if "." in c and not c.startswith("margin.")]
    rows = []
    for _, r in df[df["pareto"]].iterrows():
        rows.append(
            [fmt(r[k], units.get(k, "1"), 5) for k in inputs]
            + [fmt(r["spring_energy_max"], "J"), fmt(r["max_force_error"], "N"), r["status"]]
        )
    lines += ["", "Non-dominated points", table([*inputs, "spring energy", "max force error", "status"], rows)]
    grid = [ax["key"] for ax in meta["axes"]]
    if grid and not meta["front"]:
        lines += ["", "What each step of the last axis changes (max force error)"]
        key = grid[-1]
        steps = []
        others = [k for k in grid if k != key]
        groups = df.groupby(others, sort=True) if others else [((), df)]
        for _, g in groups:
            g = g.sort_values(key)
            for (_, a), (_, b) in zip(g.iloc[:-1].iterrows(), g.iloc[1:].iterrows()):
                steps.append(
                    [
                        *(fmt(a[k], units.get(k, "1"), 4) for k in others),
                        f"{fmt(a[key], units.get(key, '1'), 4)} -> {fmt(b[key], units.get(key, '1'), 4)}",
                        fmt(b["max_force_error"] - a["max_force_error"], "N", 4),
                        fmt(b["spring_energy_max"] - a["spring_energy_max"], "J", 4),
                    ]
                )
        lines.append(table([*others, key, "change of max force error", "change of spring energy"], steps))
    return "\n".join(lines)
