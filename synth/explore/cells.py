"""The cells of a sweep's table as its readers meet them: numbers or NaN (a column a point lacks)."""

from __future__ import annotations

import math

import numpy as np


def finite_cell(v) -> bool:
    """True for a finite number (not a bool, not NaN or infinite)."""
    return isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and math.isfinite(float(v))


def finite_run(row, column: str, first: int) -> int:
    """How many of the columns ``column.format(first)``, ``column.format(first + 1)``, .. the row holds, each a
    finite number, from ``first`` on: a row's spring groups or lift knots."""
    n = 0
    while column.format(first + n) in row and finite_cell(row[column.format(first + n)]):
        n += 1
    return n


def margins_and_run(registry, checks, iterations, seconds, warm, refinements, ipopt: str) -> dict:
    """A point's row after its design: each requirement's ``margin.<name>`` (NaN where not checked or not
    finite), then how the point was solved (iterations, solve_time_s, passed, warm_started, refinements,
    ipopt_status)."""
    by_name = {c.name: c for c in checks}
    row: dict = {}
    for r in registry:
        c = by_name.get(r.name)
        row[f"margin.{r.name}"] = float(c.margin) if c is not None and math.isfinite(c.margin) else math.nan
    row.update(
        {
            "iterations": int(iterations),
            "solve_time_s": float(seconds),
            "passed": all(c.passed for c in checks),
            "warm_started": bool(warm),
            "refinements": int(refinements),
            "ipopt_status": ipopt,
        }
    )
    return row


#: The figures of a point's row that an anchor of a front keeps (with its design).
ANCHOR_FIGURES = (
    "status",
    "max_force_error",
    "spring_energy_max",
    "max_force_error_built",
    "iterations",
    "solve_time_s",
)


def anchor_of(task_id, row, design) -> dict:
    """The record of a front's anchor point: its :data:`ANCHOR_FIGURES` and its design (the NLP's variables, SI)."""
    return {"id": task_id, "anchor": {**{k: row[k] for k in ANCHOR_FIGURES}, "design": design}}
