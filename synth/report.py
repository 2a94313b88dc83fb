"""Engineering units for reports: SI inside, these outside (each report says which)."""

from __future__ import annotations

import math
from typing import Any, overload

#: SI unit -> (display unit, factor to multiply the SI value by).
DISPLAY = {
    "N": ("N", 1.0),
    "N/rad": ("N/deg", math.pi / 180),
    "N*m/rad": ("N*m/deg", math.pi / 180),
    "N/m": ("N/mm", 1e-3),
    "m": ("mm", 1e3),
    "Pa": ("MPa", 1e-6),
    "J": ("J", 1.0),
    "rad": ("deg", 180 / math.pi),
    "N*m": ("N*m", 1.0),
    "1": ("", 1.0),
    "s": ("s", 1.0),
    "Hz": ("Hz", 1.0),
    "dB": ("dB", 1.0),
    "deg": ("deg", 1.0),
}


@overload
def display(value: None, si_unit: str) -> tuple[None, str]: ...
@overload
def display(value: Any, si_unit: str) -> tuple[Any, str]: ...
def display(value, si_unit: str) -> tuple[Any, str]:
    """Convert an SI value (float or array; None passes through) to its display unit: returns (value, unit)."""
    unit, factor = DISPLAY.get(si_unit, (si_unit, 1.0))
    return (None if value is None else value * factor), unit


def fmt(value, si_unit: str, digits: int = 5) -> str:
    """Format an SI value in its engineering unit, e.g. ``fmt(0.1, 'm') == '100 mm'``."""
    if value is None:
        return "-"
    v, unit = display(value, si_unit)
    return f"{v:.{digits}g} {unit}".strip()


def table(headers, rows) -> str:
    """A plain text table with aligned columns (also valid Markdown)."""
    cols = [headers] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cols) for i in range(len(headers))]
    line = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"  # noqa: E731
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(headers), sep] + [line(r) for r in cols[1:]])
