"""Standard sizes: spring-wire diameters, torsion-bar stock, ISO 286 tolerance grades, spring catalogues.

Every table says where it comes from; "(check)" marks the ones a sheet must confirm with the
supplier before it relies on them (../shared/design/components.md).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from synth.errors import ProblemError
from synth.io import read_text_file
from synth.materials import SPRING_WIRES

#: Nominal spring-wire diameters, m: the preferred sizes spring makers stock in EN 10270-1 wire
#: (1.0-10 mm). Source: common wire-stock lists of spring makers (check).
WIRE_DIAMETERS = tuple(
    x * 1e-3
    for x in (
        1.0,
        1.1,
        1.25,
        1.4,
        1.6,
        1.8,
        2.0,
        2.25,
        2.5,
        2.8,
        3.0,
        3.2,
        3.5,
        3.8,
        4.0,
        4.5,
        5.0,
        5.5,
        6.0,
        6.5,
        7.0,
        7.5,
        8.0,
        8.5,
        9.0,
        9.5,
        10.0,
    )
)
WIRE_SOURCE = "preferred EN 10270-1 wire diameters of spring makers' stock lists (check)"

#: Torsion-bar stock diameters, m: ground (h9) spring-steel bar in 0.5 mm steps up to 20 mm, then
#: 1-2 mm steps. Source: typical ground-bar stock lists (check).
BAR_DIAMETERS = tuple(
    x * 1e-3
    for x in (
        5.0,
        5.5,
        6.0,
        6.5,
        7.0,
        7.5,
        8.0,
        8.5,
        9.0,
        9.5,
        10.0,
        10.5,
        11.0,
        11.5,
        12.0,
        12.5,
        13.0,
        13.5,
        14.0,
        14.5,
        15.0,
        15.5,
        16.0,
        16.5,
        17.0,
        17.5,
        18.0,
        18.5,
        19.0,
        19.5,
        20.0,
        21.0,
        22.0,
        24.0,
        25.0,
        26.0,
        28.0,
        30.0,
        32.0,
        35.0,
        36.0,
        38.0,
        40.0,
    )
)
BAR_SOURCE = "ground spring-steel bar, h9, 0.5 mm steps to 20 mm (typical stock lists, check)"

#: ISO 286-1 standard tolerance grades IT9, IT11, IT13 in micrometres by nominal size range (mm, upper
#: limit inclusive).
_IT = (  # up to size, IT9, IT11, IT13
    (3, 25, 60, 140),
    (6, 30, 75, 180),
    (10, 36, 90, 220),
    (18, 43, 110, 270),
    (30, 52, 130, 330),
    (50, 62, 160, 390),
    (80, 74, 190, 460),
    (120, 87, 220, 540),
    (180, 100, 250, 630),
    (250, 115, 290, 720),
    (315, 130, 320, 810),
    (400, 140, 360, 890),
    (500, 155, 400, 970),
)
_GRADES = {9: 1, 11: 2, 13: 3}


def iso286_it(size: float, grade: int) -> float:
    """ISO 286-1 standard tolerance IT<grade> for a nominal size (both m), m."""
    mm = size * 1e3
    for upper, *values in _IT:
        if mm <= upper:
            return values[_GRADES[grade] - 1] * 1e-6
    raise ValueError(f"size {mm:g} mm beyond the ISO 286 table (500 mm)")


def next_stock(value: float, series) -> float:
    """The smallest size of ``series`` at or above ``value`` (1 ppm allowance), m."""
    for s in sorted(series):
        if s >= value * (1 - 1e-6):
            return s
    raise ValueError(f"{value * 1e3:g} mm is above the largest stock size {max(series) * 1e3:g} mm")


@dataclass(frozen=True)
class CatalogueSpring:
    """One stock compression spring of a catalogue CSV (SI).

    Attributes
    ----------
    part : part number;  supplier : who sells it (or "example data")
    wire_diameter, outer_diameter, free_length, solid_length : m
    rate : N/m;  max_load : the catalogue's F_n at the least working length, N
    total_coils : n_t (active coils n = n_t - 2, ends closed and ground)
    material : a key of :data:`synth.materials.SPRING_WIRES`
    rate_tolerance : relative, +-;  free_length_tolerance : +-m; None where the catalogue's cell is empty
        (the EN 15800 default then applies)
    """

    part: str
    supplier: str
    wire_diameter: float
    outer_diameter: float
    free_length: float
    solid_length: float
    rate: float
    max_load: float
    total_coils: float
    material: str
    rate_tolerance: float | None
    free_length_tolerance: float | None

    @property
    def mean_diameter(self) -> float:
        return self.outer_diameter - self.wire_diameter

    @property
    def active_coils(self) -> float:
        return self.total_coils - 2.0


#: Columns of a catalogue CSV and the factor to SI.
CATALOGUE_COLUMNS = {
    "part": None,
    "supplier": None,
    "wire_diameter_mm": 1e-3,
    "outer_diameter_mm": 1e-3,
    "free_length_mm": 1e-3,
    "solid_length_mm": 1e-3,
    "rate_N_per_mm": 1e3,
    "max_load_N": 1.0,
    "total_coils": 1.0,
    "material": None,
    "rate_tolerance_percent": 1e-2,
    "free_length_tolerance_mm": 1e-3,
}


#: Largest catalogue tolerances accepted: the rate within 50 % (the cap of ``[tolerances] k``; beyond it
#: the Monte Carlo would draw negative rates), the free length within 20 mm.
MAX_RATE_TOLERANCE_PERCENT = 50.0
MAX_FREE_LENGTH_TOLERANCE_MM = 20.0


def read_catalogue(path) -> tuple[CatalogueSpring, ...]:
    """Read a spring catalogue CSV (columns :data:`CATALOGUE_COLUMNS`; lines starting with # are notes).

    Raises
    ------
    ProblemError
        Naming the file, the row and the column.
    """

    p = Path(path)
    text = read_text_file(p, "spring catalogue CSV", 4 * 1024 * 1024)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.DictReader(lines))
    if not rows:
        raise ProblemError(p, None, "a header and at least one spring", "no rows")
    missing = [c for c in CATALOGUE_COLUMNS if c not in rows[0]]
    if missing:
        raise ProblemError(p, "header", f"the columns {', '.join(CATALOGUE_COLUMNS)}", f"no {', '.join(missing)}")
    out = []
    for i, row in enumerate(rows, start=1):
        texts: dict[str, str] = {}  # the columns without a factor (part, supplier, material)
        nums: dict[str, float] = {}
        tols: dict[str, float | None] = {}  # the two tolerance columns, None where empty
        for col, factor in CATALOGUE_COLUMNS.items():
            text = (row.get(col) or "").strip()
            if factor is None:
                texts[col] = text
                continue
            tolerance = col in ("rate_tolerance_percent", "free_length_tolerance_mm")
            if tolerance and not text:
                tols[col] = None  # the EN 15800 default
                continue
            try:
                x = float(text)
            except ValueError:
                raise ProblemError(p, f"row {i}, {col}", "a number", repr(text)) from None
            if not (math.isfinite(x) and x > 0):
                raise ProblemError(
                    p,
                    f"row {i}, {col}",
                    "a tolerance > 0 (an empty cell takes the EN 15800 default)" if tolerance else "a positive number",
                    repr(text)[:40],
                )
            if not (math.isfinite(x) and abs(x) <= 1e6):
                raise ProblemError(
                    p,
                    f"row {i}, {col}",
                    "a number of plausible size (at most 1e6 in its column's unit)",
                    repr(text)[:40],
                )
            if col == "rate_tolerance_percent" and x > MAX_RATE_TOLERANCE_PERCENT:
                raise ProblemError(
                    p,
                    f"row {i}, {col}",
                    f"a rate tolerance of at most {MAX_RATE_TOLERANCE_PERCENT:g} % (as [tolerances] k; EN 15800 "
                    "classes give 5-10 %)",
                    repr(text)[:40],
                )
            if col == "free_length_tolerance_mm" and x > MAX_FREE_LENGTH_TOLERANCE_MM:
                raise ProblemError(
                    p,
                    f"row {i}, {col}",
                    f"a free-length tolerance of at most {MAX_FREE_LENGTH_TOLERANCE_MM:g} mm",
                    repr(text)[:40],
                )
            if tolerance:
                tols[col] = x * factor
            else:
                nums[col] = x * factor
        if texts["material"] not in SPRING_WIRES:
            raise ProblemError(p, f"row {i}, material", f"one of {sorted(SPRING_WIRES)}", repr(texts["material"]))
        if nums["outer_diameter_mm"] <= nums["wire_diameter_mm"] or nums["total_coils"] <= 2:
            raise ProblemError(p, f"row {i}", "outer diameter > wire diameter and more than 2 total coils", f"{row}")
        out.append(
            CatalogueSpring(
                texts["part"],
                texts["supplier"],
                nums["wire_diameter_mm"],
                nums["outer_diameter_mm"],
                nums["free_length_mm"],
                nums["solid_length_mm"],
                nums["rate_N_per_mm"],
                nums["max_load_N"],
                nums["total_coils"],
                texts["material"],
                tols["rate_tolerance_percent"],
                tols["free_length_tolerance_mm"],
            )
        )
    return tuple(out)
