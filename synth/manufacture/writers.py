"""Writers of the parameter sheet: JSON (the contract), Markdown, CSV, XLSX (openpyxl) and PDF (matplotlib).

JSON, CSV and the XLSX "values" worksheet carry the SI numbers (every number with all its digits: XLSX
cells as Python's ``repr``, :func:`add_worksheet`, where openpyxl's own writer keeps 16); Markdown, the PDF and the
other XLSX worksheets show engineering units (mm, N, N/mm, MPa, deg, N/deg, N*m/deg) and say so.

A sheet's tables are :class:`Table` of cells that are text, numbers or :class:`Q` (a number and its SI unit), so that
one table is the Markdown's (and the PDF's) in engineering units with their units in the cells, and an XLSX
worksheet with its numbers as numbers and their units in the headers (:func:`worksheet_table`).

Text is written as text in every format: XLSX cells from strings are typed as strings (never formulas
or error values, whatever they begin with), a CSV text cell beginning with ``=``, ``+``, ``-``, ``@``,
a tab or a carriage return gets a leading ``'`` (OWASP, CSV injection; numbers stay numbers), and a
Markdown table cell has its ``|`` escaped and its line breaks joined.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass
from typing import Any

from synth.manufacture.fatigue import SHEET_UNITS as FATIGUE_UNITS
from synth.manufacture.fatigue import table_rows as fatigue_rows
from synth.manufacture.tolerances import METRICS
from synth.model.design import split_parameter
from synth.problem.schema import DESIGN_PARAMETERS, SCENARIO_KEYS, SECTIONS, TOLERANCE_KINDS
from synth.report import DISPLAY, fmt, table
from synth.units import KINDS

#: The units every sheet but the SI ones (JSON, the CSV's value_si column, the XLSX Values worksheet) shows.
DISPLAY_UNITS_LINE = (
    "lengths mm, angles deg, forces N, spring rates N/mm, torsion-bar rate N*m/deg, stiffness N/deg, stresses "
    "and moduli MPa, torques N*m, energies J, masses kg (g in the candidates), inertias kg*cm^2, frequencies Hz"
)

#: SI unit of the sheet's keys (by the last name of the path); keys not listed are dimensionless or text.
KEY_UNITS = {
    **{
        k: "m"
        for k in (
            "wire_diameter",
            "mean_diameter",
            "outer_diameter",
            "inner_diameter",
            "free_length",
            "solid_length",
            "gap_sum",
            "least_working_length",
            "pitch",
            "installed_length_min",
            "installed_length_max",
            "buckling_deflection",
            "deflection_max",
            "diameter",
            "length",
            "e",
            "r",
            "l_st",
            "l0",
            "d",
            "L_tor",
            "sling_travel",
            "outer_x",
            "outer_y",
            "inner_x",
            "inner_y",
            "free_length_tolerance",
            "l_st_zero_stiffness",
            "l_st_for_min_stiffness",
            "spring_length_min",
            "spring_length_min_adjusted",
            "l_st_adjustment",
            "R",
            "least_working_length_limit",
            "diameter_tolerance",
            # the spring assemblies (hinges.seats, hinges.geometry)
            "pin_diameter",
            "face_offset",
            "cup_bore",
            "cup_outer_diameter",
            "cup_depth",
            "bottom_thickness",
            "wall_thickness",
            "trunnion_diameter",
            "trunnion_length",
            "plate_diameter",
            "eye_outer_diameter",
            "eye_lug_length",
            "pin_distance_at_zero",
            "installed_length",
            "coil_excess",
            "overhang",
            "overhang_limit",
            "coil_length_min",
            "clearance",
            "outer_radius",
            "outer_radius_beyond_e_max",
            "inner_radius",
        )
    },
    **{
        k: "rad"
        for k in (
            "q_st",
            "phi",
            "outer_angle",
            "inner_angle",
            "q",
            "q_st_for_rated",
            "q_st_for_min",
            "q_st_for_design",
            "q_st_adjustment",
            "swing",
            "swing_amplitude",
            "clearance_q",
        )
    },
    **{
        k: "N"
        for k in (
            "force",
            "max_working_load",
            "working_load_min",
            "max_load",
            "max_force_error",
            "max_force_error_window",
            "spring_force_min",
            "spring_force_max",
            "required_force",
            "spring_preload",
            "spring_force",
            "spring_force_max",
            "force_error",
            "force_setting_error",
            "max_force_error_adjusted",
            "spring_force_min_adjusted",
            "spring_force_max_adjusted",
            "rms_force_error",
            "spring_load_window",
            "working_load",
            "rated_force",
        )
    },
    **{k: "N/m" for k in ("rate", "target_rate", "k")},
    **{
        k: "Pa"
        for k in (
            "shear_modulus",
            "youngs_modulus",
            "tensile_strength",
            "allowable_stress",
            "shear_stress_max",
            "corrected_stress_max",
            "solid_stress",
            "max_shear_stress",
            "allowable_shear_stress",
            "shear_stress",
        )
    },
    **{
        k: "N/rad"
        for k in (
            "stiffness_at_zero",
            "min_stiffness_window",
            "stiffness",
            "stiffness_window_min",
            "stiffness_at_zero_adjusted",
            "min_stiffness",
        )
    },
    **{k: "N*m/rad" for k in ("T_prime", "rate_from_geometry", "torsion_bar_rate_from_geometry")},
    **{k: "J" for k in ("spring_energy_at_zero", "spring_energy_max", "ideal_spring_energy")},
    "mass": "kg",
    **{k: "kg" for k in ("guide_rod_mass", "spring_mass", "assembly_mass", "total_mass")},
    **{
        k: "kg*m^2"
        for k in (
            "inertia_matrix",
            "axis_inertia",
            "J1_added",
            "J2_added",
            "J2_added_input_held",
            "J1_file",
            "J2_file",
            "J1_used",
            "J2_used",
        )
    },
    "surge_frequency": "Hz",
    "density": "kg/m^3",
    "max_torque": "N*m",
    "polar_moment": "m^4",
    "section_modulus": "m^3",
    **FATIGUE_UNITS,
    # the tolerance analysis's spring specification, hinge holes, bar, relaxation and adjuster range (issue 19)
    **{
        k: "m" for k in ("test_length", "rate_test_lengths", "diameter_band", "diameter_deviation_mean", "l_st_nominal")
    },
    **{k: "rad" for k in ("outer_angle_tolerance", "inner_angle_tolerance", "phi_band", "q_st_nominal")},
    **{k: "N" for k in ("force_tolerance", "force_max", "force_loss_interval", "force_loss_life")},
    "corrected_stress": "Pa",
    **{k: "h" for k in ("interval_hours", "life_hours")},
    # the built unit's friction ([hinges])
    **{k: "N" for k in ("hysteresis_max", "max_force_error_built", "max_force_error_built_window", "pin_design_load")},
}
#: The torsion-bar rate is N*m/rad wherever "rate" sits under torsion_bar.
_PATH_UNITS = {"torsion_bar.rate": "N*m/rad"}
#: Display units beyond :data:`synth.report.DISPLAY` that the sheets use.
SHEET_DISPLAY = {**DISPLAY, "m^4": ("mm^4", 1e12), "m^3": ("mm^3", 1e9), "kg*m^2": ("kg*cm^2", 1e4)}
#: Keys of a row that carries its own ``unit`` (a check, a metric, a change) whose numbers are in that unit.
ROW_VALUE_KEYS = frozenset(
    (
        "value",
        "limit",
        "lower",
        "upper",
        "margin",
        "given",
        "realised",
        "change",
        "nominal",
        "mean",
        "std",
        "median",
        "p05",
        "p95",
        "min",
        "max",
        "worst_low",
        "worst_high",
    )
)
#: Units of the objective of a candidate by its kind.
OBJECTIVE_UNITS = {"force_error_max": "N", "force_error_rms": "N", "spring_energy": "J"}
#: Key endings that name their unit (the verify JSON's ``crossover_hz``, ``gain_margin_db``, ``phase_margin_deg``).
_SUFFIX_UNITS = {"_hz": "Hz", "_db": "dB", "_deg": "deg", "_s": "s"}


def unit_of(path: str) -> str:
    if path in _PATH_UNITS:
        return _PATH_UNITS[path]
    parts = [p for p in path.split(".") if not p.isdigit()]
    if not parts or "sources" in parts[:-1]:  # a source is text, whatever its key's name
        return ""
    if parts[-1] in KEY_UNITS:
        return KEY_UNITS[parts[-1]]
    return next((u for end, u in _SUFFIX_UNITS.items() if parts[-1].endswith(end)), "")


def _kind_unit(kind: str) -> str:
    return KINDS[kind].si


def _problem_kind(parts: list) -> str | None:
    """The units kind of a problem-file key of the sheet (its schema's; "" for a key without one), None when
    ``parts`` is no such key."""
    section = parts[0]
    names = [p for p in parts[1:] if not p.isdigit()]
    if (section not in SECTIONS and section != "scenarios") or not names:
        return None
    if section in ("design", "variables") and split_parameter(names[0])[0] in DESIGN_PARAMETERS:
        return DESIGN_PARAMETERS[split_parameter(names[0])[0]]  # a spring group's (e_2) as its parameter's
    if section == "tolerances" and names[0] in TOLERANCE_KINDS:
        return TOLERANCE_KINDS[names[0]]
    if section == "scenarios":
        key = SCENARIO_KEYS.get(names[0])
        return None if key is None else key.units_kind or ""
    if section == "torsion_bar" and names[0] not in SECTIONS["torsion_bar"]:
        return None  # a sheet key of the torsion bar
    key = SECTIONS[section].get(names[0])
    return None if key is None else key.units_kind or ""


def _problem_unit(parts: list) -> str | None:
    """The SI unit of a problem-file key of the sheet (its schema's), None when ``parts`` is no such key."""
    kind = _problem_kind(parts)
    return None if kind is None else (_kind_unit(kind) if kind else "")


def si_value(path: str, value, unit: str) -> tuple:
    """(value, unit) in SI: a problem-file value written with its unit ("0.45 N/deg") as the SI number of its
    key's kind (the problem's ``to_dict`` keeps the units the user wrote); anything else as it is."""
    kind = _problem_kind([p for p in path.split(".")]) if isinstance(value, str) else None
    if not kind or not _QUANTITY.match(value):
        return value, quantity_unit(value) or unit
    from synth.units import to_si  # lazy: pint, on the first conversion only (start-up time)

    try:
        return to_si(value, kind), _kind_unit(kind)
    except Exception:  # a value the kind does not read (a torsional stiffness bound): kept as written
        return value, quantity_unit(value) or unit


def _row_unit(path: str, key: str, row: dict, band: str | None) -> str:
    """The SI unit of the number ``row[key]`` at ``path`` (see :func:`sheet_rows`)."""
    parts = [p for p in path.split(".") if not p.isdigit()]
    unit = row.get("unit")
    if isinstance(unit, str) and key in ROW_VALUE_KEYS:
        return unit
    if isinstance(unit, str) and key == "at":
        return "rad"
    if band is not None and key in ("nominal", "lower", "upper"):
        return "Pa" if band == "G" else _kind_unit(TOLERANCE_KINDS[band])
    if parts[:2] == ["performance", "loss_against_optimum"] and len(parts) == 4:
        return unit_of(parts[2])
    if parts[:2] == ["tolerance_analysis", "shares"]:
        metric = _metric_base(parts[2])
        return METRICS[metric][0] if key == "swing" and metric in METRICS else ""
    if parts[0] == "spring_selection" and key == "objective":
        return OBJECTIVE_UNITS.get(str(row.get("objective_kind")), "")
    problem = _problem_unit(parts)
    if problem is not None:
        return problem
    return unit_of(path)


def _metric_base(name: str) -> str:
    """The metric of :data:`synth.manufacture.tolerances.METRICS` a spring group's metric is (``spring_force_min_2``:
    ``spring_force_min``)."""
    return name if name in METRICS else split_parameter(name)[0]


def _band_base(name) -> str | None:
    """The ``[tolerances]`` kind of a band's name (a spring group's, ``k_2``, as ``k``), None for another name."""
    if not isinstance(name, str):
        return None
    base = name if name in TOLERANCE_KINDS else split_parameter(name)[0]
    return base if base in TOLERANCE_KINDS else None


def sheet_rows(sheet: dict) -> list:
    """(path, value, SI unit) of every number, string and bool of the sheet (lists by index): the unit from
    the row's own ``unit`` where it has one (checks, metrics, changes), the schema for the problem-file
    keys, else by the key's name (:data:`KEY_UNITS`)."""
    out: list = []

    def walk(obj, path, band):
        if isinstance(obj, dict):
            name = obj.get("name")
            here = _band_base(name) if path.startswith("tolerance_analysis.bands.") else None
            for k, v in obj.items():
                p = f"{path}.{k}" if path else str(k)
                if isinstance(v, (dict, list, tuple)):
                    walk(v, p, None)
                else:
                    out.append((p, v, _row_unit(p, str(k), obj, here)))
        elif isinstance(obj, (list, tuple)):  # a tuple too: a problem section's matrix ([uncertainty] correlations)
            for i, v in enumerate(obj):
                p = f"{path}.{i}"
                if isinstance(v, (dict, list, tuple)):
                    walk(v, p, None)
                else:
                    out.append((p, v, _row_unit(p, str(i), {}, None)))

    walk(sheet, "", None)
    return out


def flatten(obj, prefix="") -> list:
    """(path, value) of every number, string and bool of the sheet; lists by index."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += flatten(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            out += flatten(v, f"{prefix}.{i}")
    else:
        out.append((prefix, obj))
    return out


#: A problem-file value as the problem's ``to_dict`` writes it: an SI number and its unit.
_QUANTITY = re.compile(r"^(-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?) (\S+)$")


def quantity_unit(value) -> str | None:
    """The unit of a value written as "<number> <unit>" (a problem-file value), None otherwise."""
    m = _QUANTITY.match(value) if isinstance(value, str) else None
    return m.group(2) if m else None


def _display(value, unit):
    """The value and its unit in the display system (:data:`SHEET_DISPLAY`); text "<number> <SI unit>"
    converted the same way; other text and bools as they are."""
    if isinstance(value, str):
        m = _QUANTITY.match(value)
        if m:
            shown, factor = SHEET_DISPLAY.get(m.group(2), (m.group(2), 1.0))
            return f"{float(m.group(1)) * factor:.10g} {shown}".strip(), shown
        return value, ""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value is None:
        return value, ""
    shown, dunit = SHEET_DISPLAY.get(unit, (unit, 1.0))
    return value * dunit, shown


#: First characters that make a spreadsheet read a CSV cell as a formula (OWASP, CSV injection).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(value):
    """A CSV cell: text beginning with one of :data:`FORMULA_START` gets a leading ``'``; numbers,
    bools and empty cells are kept as they are (a negative number stays a number)."""
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value


def md_cell(value):
    """A Markdown table cell: ``\\`` and ``|`` escaped, as :func:`md_line` otherwise; non-text as it is."""
    if not isinstance(value, str):
        return value
    return md_line(value.replace("\\", "\\\\").replace("|", "\\|"))


#: Control characters (C0 but tab, DEL, C1): never written into a sheet's text.
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
#: The start of an HTML tag, comment or declaration: a Markdown viewer would render it.
_TAG = re.compile(r"<(?=[A-Za-z/!?])")


def md_line(value) -> str:
    """Free text on one Markdown line: its line breaks joined by a space, control characters shown as U+FFFD and a
    tag's ``<`` as ``&lt;`` (a title ``<script>`` is text in every viewer; ``<=`` stays as written)."""
    text = _CONTROL.sub("\ufffd", " ".join(str(value).splitlines()).replace("\t", " "))
    return _TAG.sub("&lt;", text)


def _table(headers, rows) -> str:
    """:func:`synth.report.table` with every text cell made safe for Markdown (:func:`md_cell`)."""
    return table([md_cell(h) for h in headers], [[md_cell(c) for c in r] for r in rows])


def write_json(sheet: dict) -> bytes:
    return (json.dumps(sheet, indent=2, allow_nan=False) + "\n").encode("utf-8")


def write_csv(sheet: dict) -> bytes:
    """Every value as a row: path, value (SI), SI unit, value in engineering units, that unit (each column in
    one system: value_si and unit_si SI, value_display and unit_display those of :data:`DISPLAY_UNITS_LINE`)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["path", "value_si", "unit_si", "value_display", "unit_display"])
    for path, value, unit in sheet_rows(sheet):
        if path.startswith(("performance.curve", "performance.optimum_curve")):
            continue
        value, unit = si_value(path, value, unit)
        shown, dunit = _display(value, unit)
        w.writerow(
            [csv_cell(x) for x in (path, "" if value is None else value, unit, "" if shown is None else shown, dunit)]
        )
    return buf.getvalue().encode("utf-8")


# -- Markdown ------------------------------------------------------------------------------------
def _f(value, unit, digits=5):
    return "-" if value is None else fmt(value, unit, digits)


@dataclass(frozen=True)
class Q:
    """A number of a sheet's table and its SI unit: ``fmt(value, unit, digits)`` as text (Markdown, PDF; "-" for
    None), the number in its display unit (:data:`SHEET_DISPLAY`) under a header naming the unit in XLSX."""

    value: Any
    unit: str
    digits: int = 5

    def __str__(self) -> str:
        return _f(self.value, self.unit, self.digits)

    def shown(self) -> tuple:
        """(the value in the display unit, or None; the display unit)."""
        return _display(self.value, self.unit) if self.value is not None else (None, _shown_unit(self.unit))


@dataclass(frozen=True)
class Table:
    """A table of a sheet: ``name`` (its XLSX worksheet's title, at most 31 characters), headers and rows (cells:
    text, numbers, :class:`Q`); ``worksheet``: the (headers, rows) of the worksheet where they differ from the
    Markdown's (numbers a Markdown cell joins, such as "x .. y", in columns of their own)."""

    name: str
    headers: list
    rows: list
    worksheet: tuple | None = None

    def markdown(self) -> str:
        return _table(self.headers, self.rows)

    def cells(self) -> tuple:
        """The worksheet's (headers, rows), the units in the headers (:func:`worksheet_table`)."""
        return worksheet_table(*(self.worksheet or (self.headers, self.rows)))


def document_markdown(items: list) -> str:
    """A sheet as a list of Markdown lines and :class:`Table`, as Markdown."""
    return "\n".join(x.markdown() if isinstance(x, Table) else x for x in items)


#: A cell's text that is a number and nothing else ("0.612", "8e+06", "2"): the worksheet holds it as a number.
_PLAIN_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")


def _as_number(cell):
    """A text cell that is a plain finite number (:data:`_PLAIN_NUMBER`) as that number (an int where it is written
    as one), every other cell as it is: a number a table formats as text is still a number in the worksheet."""
    if not isinstance(cell, str) or not _PLAIN_NUMBER.fullmatch(cell.strip()):
        return cell
    text = cell.strip()
    value = float(text)
    if not math.isfinite(value):
        return cell
    return int(text) if re.fullmatch(r"[-+]?\d+", text) else value


def worksheet_table(headers: list, rows: list) -> tuple:
    """(headers, rows) of an XLSX worksheet of a table whose cells may be :class:`Q`: a column whose numbers share
    one display unit holds them as numbers under "header (unit)"; columns of numbers in several units (a unit a row:
    "quantity, value") get one ``unit`` column after the last of them that share each row's unit; a text cell that is
    a plain number is that number (:func:`_as_number`); other text stays text."""
    columns = [[r[j] if j < len(r) else "" for r in rows] for j in range(len(headers))]

    def units(col):
        return [c.shown()[1] if isinstance(c, Q) else None for c in col]

    out_headers: list = []
    out_columns: list = []
    for j, (h, col) in enumerate(zip(headers, columns)):
        values = [c.shown()[0] if isinstance(c, Q) else _as_number(c) for c in col]
        mine = units(col)
        shown = {u for u in mine if u is not None}
        if len(shown) <= 1:
            unit = next(iter(shown), "")
            out_headers.append(f"{h} ({unit})" if unit else h)
            out_columns.append(values)
            continue
        out_headers.append(h)
        out_columns.append(values)
        following = units(columns[j + 1]) if j + 1 < len(columns) else None
        if following != mine:  # the last column of this row-wise unit: its unit column
            out_headers.append("unit")
            out_columns.append(["" if u is None else u for u in mine])
    return out_headers, [list(r) for r in zip(*out_columns)]


def sheet_head(s: dict, what: str = "") -> list:
    """sheet.md's first lines, of the sheet's ``sheet`` section: the heading (``what`` after the problem's name), the
    title, the date, the tool and the problem file with its SHA-256."""
    return [
        f"# Parameter sheet: {s['problem']}{what}",
        "",
        md_line(s.get("title", "")),
        "",
        f"- date: {s['date']}",
        f"- tool: {s['tool']} {s['tool_version']}",
        f"- problem file: `{s['problem_file']}` (SHA-256 `{s['problem_sha256']}`)",
    ]


#: sheet.md's heading of the materials, after the parts list.
MATERIALS_HEADING = "## Materials (values and sources; (check) marks values to confirm before relying on them)"


def parts_table(parts: list) -> Table:
    """The parts list: the item, part, quantity and description of each row of the sheet's ``parts``."""
    rows = [[p["item"], p["part"], p["quantity"], p["description"]] for p in parts]
    return Table("Parts", ["item", "part", "qty", "description"], rows)


def parts_lines(parts: list) -> list:
    """sheet.md's parts list (:func:`parts_table`)."""
    return ["## Parts", "", parts_table(parts).markdown(), ""]


def metric_cells(m: dict, stats: tuple = ("nominal", "median", "p05", "p95")) -> list:
    """A metric of a tolerance analysis (its ``metrics`` entry) as table cells in engineering units: ``stats`` in
    their order, then the samples' range and the worst case (low .. high)."""
    u = m["unit"]
    return [
        *(Q(m[k], u) for k in stats),
        _f(m["min"], u) + " .. " + _f(m["max"], u),
        _f(m["worst_low"], u) + " .. " + _f(m["worst_high"], u),
    ]


def tolerance_text(value, source, unit) -> str:
    """A spring tolerance as the sheet states it: "+-10 % (catalogue)", or where the band comes from."""
    if source == "catalogue" and value is not None:
        return f"+-{value * 100:g} % (catalogue)" if unit == "1" else f"+-{_f(value, unit)} (catalogue)"
    return source or "-"


def _bearing_lines(f: dict) -> list:
    """The Markdown of the hinges' bearings and the built unit's friction (the sheet's hinges.friction)."""
    if not f.get("bearing"):
        return [md_line(f.get("note", "no [hinges]: frictionless hinges assumed")), ""]
    sources = f.get("sources", {})
    rows = [
        ["bearing", f["bearing"], md_cell(sources.get("friction_coefficient", ""))],
        ["pin diameter", _f(f["pin_diameter"], "m", 4), md_cell(sources.get("pin_diameter", ""))],
        ["friction coefficient (at the pin radius)", f"{f['friction_coefficient']:g}", ""],
        ["guide", f["guide"], md_cell(sources.get("guide", "") if f["guide"] == "rod" else "")],
        ["hysteresis H (max, half width at the sling)", _f(f["hysteresis_max"], "N", 4), ""],
        ["force error, frictionless model", _f(f["max_force_error"], "N", 4), ""],
        ["force error of the built unit, |FE| + H (stroke)", _f(f["max_force_error_built"], "N", 4), ""],
        ["force error of the built unit, |FE| + H (window)", _f(f["max_force_error_built_window"], "N", 4), ""],
    ]
    lines = ["### Bearings and friction", "", _table(["item", "value", "source"], rows), "", md_line(f["note"]), ""]
    if f.get("source"):
        lines += [md_line(f"[hinges] source: {f['source']}"), ""]
    return lines


def assemblies_markdown(h: dict) -> list:
    """The Markdown of the spring assemblies (the sheet's hinges.seats and hinges.geometry; of spring groups, each
    group's seats, pins and swing, then the whole unit's clearance, envelope, mass and inertia)."""
    s, g = h["seats"], h["geometry"]
    rows = []
    if s.get("groups"):
        for gs, gg in zip(s["groups"], g["groups"], strict=True):
            rows += [[f"group {gs['group']}: {k}", v] for k, v in _seat_rows(gs, gg)]
            rows.append([f"group {gs['group']}: mass of a spring / an assembly", _mass_text(gs)])
    else:
        rows += _seat_rows(s, g)
    return _assembly_tail(s, g, rows)


def _mass_text(s: dict) -> str:
    return f"{s['spring_mass']:.4g} kg / {s['assembly_mass']:.4g} kg ({s['count']})"


def _seat_rows(s: dict, g: dict) -> list:
    """The rows of one spring's seats, pins and swing (of the assemblies' Markdown)."""
    sw = g["seat_swing"]

    def seat(end):
        e = s[end]
        size = (
            f"cup bore {_f(e['cup_bore'], 'm', 4)}, outside {_f(e['cup_outer_diameter'], 'm', 4)}, depth "
            f"{_f(e['cup_depth'], 'm', 4)}, bottom {_f(e['bottom_thickness'], 'm', 3)}, trunnions "
            f"{_f(e['trunnion_diameter'], 'm', 3)}"
            if e["kind"] == "trunnion cup"
            else f"plate {_f(e['plate_diameter'], 'm', 4)} x {_f(e['bottom_thickness'], 'm', 3)}, eye "
            f"{_f(e['eye_outer_diameter'], 'm', 3)}"
        )
        return (
            f"{e['kind']}, coil face {_f(e['face_offset'], 'm', 4)} beyond the pivot; {size}; {e['mass'] * 1e3:.1f} g"
        )

    return [
        [
            "pin distance at q = 0 / installed length l_st",
            f"{_f(g['pin_distance_at_zero'], 'm')} / {_f(g['installed_length'], 'm')}",
        ],
        ["coil overhang beyond each pivot (limit)", f"{_f(g['overhang'], 'm', 4)} ({_f(g['overhang_limit'], 'm', 4)})"],
        ["outer seat (on the frame)", seat("outer")],
        ["inner seat (on the disc)", seat("inner")],
        ["pins", f"{_f(s['pin_diameter'], 'm', 3)}: {s['pin_source']}"],
        [
            "seat swing against the frame (outer) / the disc (inner)",
            f"+-{_f(sw['outer']['swing_amplitude'], 'rad', 3)} ({_f(sw['outer']['swing'], 'rad', 3)}) / "
            f"+-{_f(sw['inner']['swing_amplitude'], 'rad', 3)} ({_f(sw['inner']['swing'], 'rad', 3)})",
        ],
    ]


def _assembly_tail(s: dict, g: dict, rows: list) -> list:
    """The assemblies' Markdown: ``rows`` of the seats, then the clearance, envelope, mass and inertia."""
    rows = rows + [
        [
            "least clearance between neighbours",
            "no neighbours"
            if g["clearance"] is None
            else f"{_f(g['clearance'], 'm', 4)} ({g['clearance_springs']}, q = {_f(g['clearance_q'], 'rad', 3)})",
        ],
        [
            "outermost / innermost radius of coils and seats",
            f"{_f(g['outer_radius'], 'm', 4)} / {_f(g['inner_radius'], 'm', 4)}",
        ],
        [
            "mass: spring / assembly / all",
            f"{s['spring_mass']:.4g} kg / {s['assembly_mass']:.4g} kg / {s['total_mass']:.4g} kg ({s['count']})",
        ]
        if not s.get("groups")
        else ["mass of every group's assemblies", f"{s['total_mass']:.4g} kg ({s['count']})"],
        [
            "inertia about the LSM axis / added to J1 / added to J2",
            f"{s['axis_inertia'] * 1e4:.4g} / {s['J1_added'] * 1e4:.4g} / {s['J2_added'] * 1e4:.4g} kg*cm^2",
        ],
    ]
    if "J2_used" in s:
        rows.append(
            ["J2 of the verification", f"{s['J2_used'] * 1e4:.4g} kg*cm^2 ([dynamics] J2 {s['J2_file'] * 1e4:.4g})"]
        )
    return [
        "### Spring assemblies (seats, swing, clearance, mass)",
        "",
        _table(["item", "value"], [[k, md_cell(v)] for k, v in rows]),
        "",
        md_line("Drawing requirement: " + g["seat_requirement"] + "."),
        "",
        md_line(g["envelope"] + ". " + g["planes"] + "; " + s["inertia_rule"] + "."),
        "",
    ]


def spring_table(sp: dict) -> str:
    """The Markdown datasheet of one spring (the sheet's ``spring``, or one of its ``groups``)."""
    return _table(["quantity", "value"], spring_rows(sp))


def spring_rows(sp: dict) -> list:
    """The rows (quantity, value: text or :class:`Q`) of one spring's datasheet (:func:`spring_table`)."""
    spec = [
        ("origin", sp["origin"] + (f" {sp['part']} ({sp['supplier']})" if sp["part"] else ""), ""),
        ("material", sp["material"], ""),
        ("wire diameter d", sp["wire_diameter"], "m"),
        ("mean diameter D", sp["mean_diameter"], "m"),
        ("outside diameter D_e", sp["outer_diameter"], "m"),
        ("inside diameter D_i", sp["inner_diameter"], "m"),
        ("spring index w", sp["index"], "1"),
        ("active coils n", sp["active_coils"], "1"),
        ("total coils n_t (ends closed and ground)", sp["total_coils"], "1"),
        ("rate k", sp["rate"], "N/m"),
        ("free length L0", sp["free_length"], "m"),
        ("solid length L_c (nominal d)", sp["solid_length"], "m"),
        ("solid length L_c,max = n_t d_max (d_max = d + EN 10270 deviation)", sp.get("solid_length_max"), "m"),
        ("sum of gaps S_a", sp["gap_sum"], "m"),
        ("least working length L_n", sp["least_working_length"], "m"),
        ("pitch", sp["pitch"], "m"),
        ("installed length over the stroke, min", sp["installed_length_min"], "m"),
        ("installed length over the stroke, max", sp["installed_length_max"], "m"),
        ("working load min", sp["working_load_min"], "N"),
        ("working load max", sp["max_working_load"], "N"),
        ("maximum load F_max", sp["max_load"], "N"),
        ("R_m", sp["tensile_strength"], "Pa"),
        ("allowable stress", sp["allowable_stress"], "Pa"),
        ("stress correction factor k_B", sp["stress_correction_factor"], "1"),
        ("corrected stress at max working load", sp["corrected_stress_max"], "Pa"),
        (
            "critical buckling deflection (hinged)",
            "none: it cannot buckle (L0/D below the critical slenderness)"
            if sp["buckling_deflection"] is None
            else sp["buckling_deflection"],
            "m",
        ),
        ("largest deflection", sp["deflection_max"], "m"),
        ("surge frequency", sp["surge_frequency"], "Hz"),
        ("stress at solid length", sp["solid_stress"], "Pa"),
        ("block safe", sp["block_safe"], ""),
        ("mass", sp["mass"], "kg"),
        ("rate tolerance", tolerance_text(sp.get("rate_tolerance"), sp.get("rate_tolerance_source"), "1"), ""),
        (
            "free-length tolerance",
            tolerance_text(sp.get("free_length_tolerance"), sp.get("free_length_tolerance_source"), "m"),
            "",
        ),
    ]
    if sp.get("target_rate"):
        spec.insert(10, ("rate designed for, before the rounding of D", sp["target_rate"], "N/m"))
        spec.insert(11, ("rate rounding bound (D to 0.1 mm)", sp["rate_rounding"] * 100, "%"))
    return [[k, _cell(v, u)] for k, v, u in spec]


def markdown(sheet: dict) -> str:
    s, sp, tb = sheet["sheet"], sheet["spring"], sheet["torsion_bar"]
    dz, perf = sheet["design"], sheet["performance"]
    lines = sheet_head(s)
    if s.get("source_problem_file"):
        lines.append(f"- source problem: `{s['source_problem_file']}` (SHA-256 `{s.get('source_problem_sha256')}`)")
    lines += [
        f"- units: {DISPLAY_UNITS_LINE} (this sheet throughout; the JSON and the CSV's value_si column are SI)",
        "",
    ]
    lines += verdict_markdown(sheet)
    lines += realisation_markdown(sheet)
    lines += [*parts_lines(sheet["parts"]), MATERIALS_HEADING, ""]
    rows = []
    for m in sheet["materials"]:
        rows.append(
            [
                m["part"],
                m["name"],
                _f(m["shear_modulus"], "Pa"),
                _f(m.get("allowable_stress", m.get("allowable_shear_stress")), "Pa"),
                _f(m.get("tensile_strength"), "Pa"),
                m["source"],
            ]
        )
    lines += [_table(["part", "material", "G", "tau allowable", "R_m", "source"], rows), ""]
    if sp.get("groups"):  # one spring type per group
        lines += ["## Compression springs (EN 13906-1), one type per group", ""]
        for grp in sp["groups"]:
            lines += [f"### Spring group {grp['group']} ({grp['count']} springs)", "", spring_table(grp), ""]
    else:
        lines += ["## Compression spring (EN 13906-1)", ""]
        lines += [spring_table(sp), ""]
    lines += [
        "## Torsion bar",
        "",
        _table(
            ["quantity", "value"],
            [
                ["material", tb.get("material") or "-"],
                ["diameter d (h9)", _f(tb["diameter"], "m")],
                ["effective length L_tor", _f(tb["length"], "m")],
                ["rate T'", _f(tb["rate"], "N*m/rad")],
                ["largest torque Q_C + T' q_H", _f(tb["max_torque"], "N*m")],
                ["largest shear stress", _f(tb["max_shear_stress"], "Pa")],
                ["allowable shear stress", _f(tb["allowable_shear_stress"], "Pa")],
                ["G", _f(tb["shear_modulus"], "Pa")],
                ["source", tb.get("source", "")],
                ["stock", tb["stock"]],
                ["heat treatment", tb["heat_treatment"]],
                ["note", tb["note"]],
            ],
        ),
        "",
        "## Fatigue ([duty])",
        "",
        _table(["part", "quantity", "value"], fatigue_rows(sheet.get("fatigue"))),
        "",
    ]
    h = sheet["hinges"]
    planes = any("plane" in p for p in h["positions"])  # spring groups: each spring's group and plane
    lines += [
        "## Hinges",
        "",
        hinge_radii_text(sheet) + " " + h["layout"] + ".",
        "",
        _table(
            ["spring", "group"]
            + (["plane"] if planes else [])
            + ["offset", "outer angle", "inner angle", "outer x, y", "inner x, y"],
            [
                [
                    p["spring"],
                    p["group"],
                    *([p["plane"]] if planes else []),
                    {1: "+phi", -1: "-phi", 0: "0"}[p["offset_sign"]],
                    _f(p["outer_angle"], "rad"),
                    _f(p["inner_angle"], "rad"),
                    f"{p['outer_x'] * 1e3:.3f}, {p['outer_y'] * 1e3:.3f} mm",
                    f"{p['inner_x'] * 1e3:.3f}, {p['inner_y'] * 1e3:.3f} mm",
                ]
                for p in h["positions"]
            ],
        ),
        "",
    ]
    lines += _bearing_lines(h.get("friction") or {})
    if "geometry" in h:  # the spring assemblies: seats, seat swing, overhang, clearance, envelope, mass
        lines += assemblies_markdown(h)
    lines += [
        "## Installation and adjustment",
        "",
        f"Installed spring length at q = 0: {installed_text(sheet)}; pre-twist for the rated force "
        f"{_f(perf['metrics']['required_force'], 'N')}: q_st = {_f(dz['q_st'], 'rad')}.",
        "",
        "Force settings (worm gear, section 2.3.2; the force error is the same at every setting):",
        "",
        _table(
            ["force", "pre-twist q_st", "sling travel R q_st"],
            [[_f(a["force"], "N"), _f(a["q_st"], "rad"), _f(a["sling_travel"], "m")] for a in sheet["adjustment"]],
        ),
        "",
        "Stiffness settings (installed length, section 2.3.3):",
        "",
        _table(
            ["K_ACFS", "l_st", "note"],
            [
                [
                    _f(a.get("stiffness_at_zero", a.get("stiffness_window_min")), "N/rad"),
                    " / ".join(_f(x, "m", 6) for x in a.get("l_st_groups", [a["l_st"]])),
                    a.get("note", "at q = 0"),
                ]
                for a in sheet["stiffness_adjustment"]
            ],
        ),
        "",
    ]
    loss = perf["loss_against_optimum"]
    keep = sheet.get("realisation", {}).get("mode") == "keep"
    lines += [
        "## Predicted performance (buildable design against the "
        + ("given design)" if keep else "continuous optimum)"),
        "",
        _table(
            ["metric", "given" if keep else "optimum", "buildable", "change"],
            [
                [k, _f(v["optimum"], unit_of(k)), _f(v["buildable"], unit_of(k)), _f(v["change"], unit_of(k))]
                for k, v in loss.items()
            ],
        ),
        "",
    ]
    lines += tolerance_markdown(sheet["tolerance_analysis"])
    lines += [
        "## Checks",
        "",
        _table(
            ["requirement", "value", "limit", "margin", "result"],
            [
                [
                    c["name"],
                    _f(c["value"], c["unit"]),
                    f"{c['sense']} {_f(c['limit'], c['unit'])}",
                    _f(c["margin"], c["unit"]),
                    "ok" if c["ok"] else "FAIL",
                ]
                for c in sheet["checks"]
            ],
        ),
        "",
    ]
    v = sheet.get("verification_result")
    if v is not None:
        lines += [
            "## Verification (synth verify)",
            "",
            _table(
                ["loop or scenario", "requirement", "value", "limit", "result"],
                [verification_cells(r) for r in v["requirements"]],
            ),
            "",
        ]
        if not v["simulated"]:
            lines += ["(bandwidth check only: the scenarios were not simulated)", ""]
    ranking = sheet.get("realisation", {}).get("ranking")
    lines += [
        "## Spring candidates (" + ("realised in the given design" if keep else "re-optimised") + ")",
        "",
        f"Ranked: {md_line(ranking)}." if ranking else "",
        "",
        _table(
            ["rank", "spring", "status", "objective", "max force error", "index", "mass", "passed"],
            [
                [
                    c.get("rank", i + 1),
                    c["spring"],
                    c["status"],
                    _f(c["objective"], OBJECTIVE_UNITS.get(str(c.get("objective_kind")), "N")),
                    _f(c.get("max_force_error"), "N"),
                    "-" if c.get("index") is None else f"{c['index']:.3g}",
                    f"{c['mass'] * 1e3:.1f} g",
                    "yes" if c["passed"] else "no: " + ", ".join(c["failed_checks"]),
                ]
                for i, c in enumerate(sheet["spring_selection"])
            ],
        ),
        "",
    ]
    lines += ["## Notes", ""] + [f"- {md_line(n)}" for n in sheet["notes"]] + [""]
    return "\n".join(lines)


def hinge_radii_text(sheet: dict) -> str:
    """``e = .., r = .., phi = ..`` of the design (of each spring group), display units, ending in a full stop."""
    d, h = sheet["design"], sheet["hinges"]
    groups = sorted({p["group"] for p in h["positions"] if isinstance(p["group"], int)})
    if not groups:
        return f"e = {_f(h['e'], 'm', 6)}, r = {_f(h['r'], 'm', 6)}, phi = {_f(h['phi'], 'rad')}."
    return (
        "; ".join(
            f"group {g}: e_{g} = {_f(d[f'e_{g}'], 'm', 6)}, r_{g} = {_f(d[f'r_{g}'], 'm', 6)}, phi_{g} = "
            f"{_f(d[f'phi_{g}'], 'rad')}"
            for g in groups
        )
        + "."
    )


def installed_text(sheet: dict) -> str:
    """``l_st = ..`` of the design (of each spring group: ``l_st_1 = .., l_st_2 = ..``), display units."""
    d = sheet["design"]
    if "l_st" in d:
        return f"l_st = {_f(d['l_st'], 'm', 6)}"
    names = sorted((k for k in d if split_parameter(k)[0] == "l_st"), key=lambda k: split_parameter(k)[1])
    return ", ".join(f"{k} = {_f(d[k], 'm', 6)}" for k in names)


def _cell(value, unit):
    """A value of a datasheet table in the display units: "-" for none, yes/no for a bool."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)) and unit:
        return Q(value, unit)
    return value


def verification_cells(r: dict) -> list:
    """A row of the verification table: where (the loop or the scenario), requirement, value and limit in the
    display units, result."""
    if r["value"] is None:
        value = "inf" if r["sense"] == ">=" else "none"
    else:
        value = _f(r["value"], r["unit"], 4)
    limit = "-" if r["limit"] is None else f"{r['sense']} {_f(r['limit'], r['unit'], 4)}"
    return [r.get("where") or "-", r["name"], value, limit, "ok" if r["ok"] else "FAIL"]


def verdict_markdown(sheet: dict) -> list:
    """The export's verdict: the result, the rule, the yield against yield_min and each criterion's failure
    share after the adjustment (the worst first)."""
    v = sheet.get("verdict")
    if not v:
        return []
    lines = [
        "## Verdict",
        "",
        "Result: " + ("all checks pass" if v["passed"] else "FAILED: " + md_line("; ".join(v["reasons"]))),
        "",
        f"Rule: {v['rule']}.",
        "",
        f"In spec after the adjustment: {v['yield_adjusted']:.1%} of the samples (at least {v['yield_min']:.1%} "
        f"required); as built {v['yield_as_built']:.1%}.",
        "",
    ]
    if v["failure_shares_adjusted"]:
        lines += [
            _table(
                ["criterion (after the adjustment, the worst first)", "samples failing it"],
                [[f["name"], f"{f['share']:.2%}"] for f in v["failure_shares_adjusted"]],
            ),
            "",
        ]
    return lines


def realisation_markdown(sheet: dict) -> list:
    """How the buildable design was reached and each change to the given design."""
    r = sheet.get("realisation")
    if not r:
        return []
    lines = ["## Realisation", "", md_line(r["meaning"]) + ".", ""]
    if r["changes"]:
        lines += [
            _table(
                ["parameter", "given", "buildable", "why"],
                [
                    [c["name"], _f(c["given"], c["unit"], 6), _f(c["realised"], c["unit"], 6), c["reason"]]
                    for c in r["changes"]
                ],
            ),
            "",
        ]
    else:
        lines += ["No parameter changed.", ""]
    return lines


def tolerance_markdown(t: dict) -> list:
    lines = [
        "## Tolerances and their effect",
        "",
        f"Monte Carlo: {t['samples']} samples, {t['distribution']} (seed {t['seed']}); {t['common_mode']}; "
        f"worst case over the corners of the bands plus a local search. Angles: {t['stroke_points']} over "
        f"0..q_H, {t['window_points']} over the control window.",
        "",
        _table(
            ["parameter", "nominal", "lower", "upper", "source"],
            [
                [
                    b["name"],
                    _f(b["nominal"], _band_unit(b["name"])),
                    _f(b["lower"], _band_unit(b["name"])),
                    _f(b["upper"], _band_unit(b["name"])),
                    b["source"],
                ]
                for b in t["bands"]
            ],
        ),
        "",
        f"In spec (every active requirement of the registry passes, by its own test; those set aside below "
        f"excepted) as built: {t['yield_as_built']:.1%}; after the adjustment of q_st and l_st (section 2.3.4): "
        f"{t['yield_adjusted']:.1%}.",
        "",
    ]
    lines += [f"- {line}" for line in tolerance_life_lines(t)] + [""]
    options = assembly_rows(t)
    if options:
        lines += [
            "Assembly options (yields of the same samples):",
            "",
            _table(["option", "in spec adjusted", "over the life", "what it costs"], options),
            "",
        ]
    lines += failure_markdown(t)
    rows = [[name, *metric_cells(m)] for name, m in t["metrics"].items()]
    lines += [_table(["metric", "nominal", "median", "5 %", "95 %", "sample range", "worst case"], rows), ""]
    top = []
    for name in [n for n in t["shares"] if _metric_base(n) in ("max_force_error", "max_force_error_adjusted")] + [
        n for n in t["shares"] if _metric_base(n) in ("stiffness_at_zero", "l_st_adjustment")
    ]:
        sh = t["shares"][name]
        parts = sorted(sh["by_parameter"].items(), key=lambda kv: -kv[1]["variance_share"])
        top.append(
            [
                name,
                f"{sh['r2']:.3f}",
                ", ".join(f"{k} {v['variance_share']:.0%}" for k, v in parts if v["variance_share"] >= 0.005),
            ]
        )
    lines += [
        "Share of each tolerance in the variance (linear regression on the samples, R^2 given):",
        "",
        _table(["metric", "R^2", "shares"], top),
        "",
    ]
    return lines


def _band_unit(name: str) -> str:
    """The unit of a band's numbers (a spring group's band as its quantity's)."""
    base = split_parameter(name)[0]
    return unit_of("shear_modulus" if base == "G" else base)


def tolerance_life_lines(t: dict) -> list:
    """The spring's specification, the bar's one-sided diameter, the relaxation and the adjuster range of the
    tolerance analysis, one line each (display units)."""
    lines = []
    spec = t.get("spring_specification")
    for g, one in [(None, spec)] if not (spec and spec.get("groups")) else [(x["group"], x) for x in spec["groups"]]:
        if one:
            kind = "a force at a length (EN 15800)" if one["kind"] == "force_at_length" else "its free length"
            whose = "Spring" if g is None else f"Spring of group {g}"
            lines.append(f"{whose} specified by {kind}; drawing: " + "; ".join(one["drawing_requirements"]))
    bar = t.get("bar_diameter")
    if bar:
        lines.append(
            f"Bar h9, one-sided: mean diameter {_f(bar['diameter_deviation_mean'], 'm')} from the nominal, T' "
            f"{bar['rate_change_mean']:+.2%} on average (the adjustment of l_st restores K(0))"
        )
    hinges = t.get("hinge_positions")
    each = [(None, hinges)] if not (hinges and hinges.get("groups")) else [(x["group"], x) for x in hinges["groups"]]
    for g, h in each:
        if h:
            lines.append(
                ("Hinge holes" if g is None else f"Hinge holes of group {g}")
                + f" on their own: outer +-{_f(h['outer_angle_tolerance'][1], 'rad')}, inner "
                f"+-{_f(h['inner_angle_tolerance'][1], 'rad')}; the halves' mean gives phi within "
                f"+-{_f(h['phi_band'][1], 'rad')}"
            )
    rel = t.get("relaxation")
    if rel:
        when = (
            f"{rel['interval_cycles']:.3g} cycles between re-adjustments, {rel['relaxation_life']:.2%} over the life"
            if rel["readjusted"]
            else f"the life of {rel['life_cycles']:.3g} cycles, no re-adjustment"
        )
        lines.append(
            f"Relaxation ({rel['family']} wire, tau_k {_f(rel['corrected_stress'], 'Pa')}, "
            f"{rel['temperature_celsius']:g} deg C): {rel['relaxation_interval']:.2%} of F_max = "
            f"{_f(rel['force_loss_interval'], 'N')} over {when} (check); in spec adjusted and then relaxed: "
            f"{t.get('yield_life', t['yield_adjusted']):.1%}"
        )
    else:
        lines.append("Relaxation: none (no [duty])")
    rng = t.get("adjuster_range")
    if rng:
        lengths = (
            ", ".join(f"l_st_{x['group']} {_f(x['l_st'][0], 'm')} .. {_f(x['l_st'][1], 'm')}" for x in rng["groups"])
            if rng.get("groups")
            else f"l_st {_f(rng['l_st'][0], 'm')} .. {_f(rng['l_st'][1], 'm')}"
        )
        lines.append(
            f"Adjuster range for {rng['coverage']:.1%} of the builds over the life: {lengths}, q_st "
            f"{_f(rng['q_st'][0], 'rad')} .. {_f(rng['q_st'][1], 'rad')} (force settings min .. design); in spec "
            f"with it: {rng['yield']:.1%}"
        )
    return lines


def assembly_rows(t: dict) -> list:
    """[option, yield adjusted, yield over the life, what it costs] of the assembly options."""
    return [
        [
            o["option"] + (" (chosen)" if o.get("chosen") else ""),
            f"{o['yield_adjusted']:.1%}",
            f"{o['yield_life']:.1%}",
            o["cost"] + (f"; {o['note']}" if o.get("note") else ""),
        ]
        for o in t.get("assembly_options") or []
    ]


def failure_markdown(t: dict) -> list:
    """The share of the samples failing each acceptance requirement, the worst first, and what is set aside."""
    shares = t.get("failure_shares") or {}
    built = {f["name"]: f["share"] for f in shares.get("as_built", [])}
    adjusted = {f["name"]: f["share"] for f in shares.get("adjusted", [])}
    names = sorted(dict.fromkeys([*built, *adjusted]), key=lambda n: (-built.get(n, -1.0), -adjusted.get(n, -1.0)))
    if not names:
        return []
    limits = {r["name"]: r for r in t["acceptance"].get("requirements", [])}
    rows = [
        [
            n,
            f"{limits[n]['sense']} {_f(limits[n]['limit'], limits[n]['unit'])}" if n in limits else "-",
            f"{built[n]:.2%}" if n in built else "set aside",
            f"{adjusted[n]:.2%}" if n in adjusted else "set aside",
        ]
        for n in names
    ]
    lines = [
        "Samples failing each requirement (the worst first):",
        "",
        _table(["requirement", "limit", "fail as built", "fail adjusted"], rows),
        "",
    ]
    aside = t["acceptance"].get("set_aside", {})
    both = {n: why for n, why in aside.get("adjusted", {}).items()}
    only_built = {n: why for n, why in aside.get("as_built", {}).items() if n not in both}
    lines += [
        "Set aside: "
        + "; ".join(
            [f"{n} ({why})" for n, why in both.items()]
            + [f"{n}, as built only ({why})" for n, why in only_built.items()]
        )
        + ".",
        "",
    ]
    return lines


# -- XLSX ------------------------------------------------------------------------------------------
#: Control characters that an XLSX cell cannot hold (those of openpyxl's ILLEGAL_CHARACTERS_RE).
_XLSX_ILLEGAL = re.compile(r"[\000-\010\013\014\016-\037]")


def xlsx_value(value):
    """A cell's value: None as empty, text with its control characters shown as U+FFFD (a worksheet
    cannot hold them); :func:`write_xlsx` types every text cell as a string."""
    if value is None:
        return ""
    if isinstance(value, str):
        return _XLSX_ILLEGAL.sub("\ufffd", value)
    return value


def add_worksheet(wb, title: str, headers: list, rows) -> Any:
    """A worksheet of the openpyxl workbook ``wb``: the headers in bold, then the rows (:func:`xlsx_value`). Every
    text cell is typed as a string, never a formula or an error value whatever it begins with (``=HYPERLINK(..)``,
    ``=cmd|' /C calc'!A0``, ``#N/A``); every finite float is written with all its digits (Python's repr: openpyxl's
    own writer keeps 16 significant digits) as a number. Each column as wide as its text (10 to 80 characters)."""
    from openpyxl.styles import Font  # lazy: openpyxl (start-up time)
    from openpyxl.utils import get_column_letter  # lazy: openpyxl (start-up time)

    ws = wb.create_sheet(title)
    bold = Font(bold=True)
    table = [[xlsx_value(x) for x in r] for r in [headers] + list(rows)]
    for i, r in enumerate(table, start=1):
        for j, x in enumerate(r, start=1):
            c = ws.cell(row=i, column=j, value=x)
            if isinstance(x, str):
                c.data_type = "s"  # text, never a formula ("==", "=HYPERLINK(..)") nor an error ("#N/A")
            elif isinstance(x, float) and math.isfinite(x):
                c.value = float.__repr__(x)  # the shortest text that reads back as this float (17 digits at most)
                c.data_type = "n"  # ... written as a number: <c t="n"><v>repr</v></c>
            if i == 1:
                c.font = bold
    for j in range(max((len(r) for r in table), default=0)):
        shown = [len(str(r[j])) for r in table if j < len(r) and r[j] not in (None, "")]
        width = max(shown) if shown else 8
        ws.column_dimensions[get_column_letter(j + 1)].width = min(max(10, width + 2), 80)
    return ws


def _shown(value, unit):
    """The value in the display system (a number, or the value as it is)."""
    return _display(value, unit)[0]


def _shown_unit(unit: str) -> str:
    return SHEET_DISPLAY.get(unit, (unit, 1.0))[0]


def write_xlsx(sheet: dict) -> bytes:
    """Worksheets: Sheet, Verdict, Changes, Parts, Spring, Torsion bar, Materials, Hinges, Adjustment, Checks,
    Verification (with dynamics), Tolerances, Curve in the display units (:data:`DISPLAY_UNITS_LINE`, each
    column's unit in its header or in a unit column), and Values: every number of the JSON sheet in SI."""
    from openpyxl import Workbook  # lazy: openpyxl (start-up time)

    wb = Workbook()

    def sheet_of(title, headers, rows):
        return add_worksheet(wb, title, headers, rows)

    def col(name, unit):
        shown = _shown_unit(unit)
        return f"{name} ({shown})" if shown else name

    wb.remove(wb.active)
    head = [[k, v] for k, v in sheet["sheet"].items()]
    head.append(["worksheet units", f"{DISPLAY_UNITS_LINE}; the Values worksheet SI"])
    sheet_of("Sheet", ["key", "value"], head)
    v = sheet.get("verdict")
    if v:
        rows = [
            ["result", "pass" if v["passed"] else "FAILED"],
            ["rule", v["rule"]],
            ["in spec after the adjustment (%)", v["yield_adjusted"] * 100],
            ["required: at least (%)", v["yield_min"] * 100],
            ["in spec as built (%)", v["yield_as_built"] * 100],
        ]
        rows += [
            [f"fails after the adjustment (%): {f['name']}", f["share"] * 100] for f in v["failure_shares_adjusted"]
        ]
        rows += [["reason", r] for r in v["reasons"]]
        sheet_of("Verdict", ["item", "value"], rows)
    r = sheet.get("realisation")
    if r:
        sheet_of(
            "Changes",
            ["parameter", "given", "buildable", "unit", "why"],
            [
                [
                    c["name"],
                    _shown(c["given"], c["unit"]),
                    _shown(c["realised"], c["unit"]),
                    _shown_unit(c["unit"]),
                    c["reason"],
                ]
                for c in r["changes"]
            ]
            + [["(ranking of the candidates)", "", "", "", r["ranking"]]],
        )
    sheet_of(
        "Parts",
        ["item", "part", "quantity", "description"],
        [[p["item"], p["part"], p["quantity"], p["description"]] for p in sheet["parts"]],
    )

    def shown_rows(section, prefix):
        rows = []
        for k, value in section.items():
            if isinstance(value, (dict, list)):
                continue
            u = unit_of(f"{prefix}.{k}")
            shown, du = _display(value, u)
            rows.append([k, "-" if shown is None else shown, du])
        return rows

    headers = ["key", "value", "unit"]
    if sheet["spring"].get("groups"):  # one worksheet per spring group
        for grp in sheet["spring"]["groups"]:
            sheet_of(f"Spring {grp['group']}", headers, shown_rows(grp, "spring"))
    else:
        sheet_of("Spring", headers, shown_rows(sheet["spring"], "spring"))
    sheet_of("Torsion bar", headers, shown_rows(sheet["torsion_bar"], "torsion_bar"))
    sheet_of("Fatigue", ["part", "quantity", "value"], fatigue_rows(sheet.get("fatigue")))
    sheet_of(
        "Materials",
        ["part", "material", "G (MPa)", "allowable stress (MPa)", "R_m (MPa)", "source", "check"],
        [
            [
                m["part"],
                m["name"],
                _shown(m["shear_modulus"], "Pa"),
                _shown(m.get("allowable_stress", m.get("allowable_shear_stress")), "Pa"),
                "-" if m.get("tensile_strength") is None else _shown(m["tensile_strength"], "Pa"),
                m["source"],
                m["check"],
            ]
            for m in sheet["materials"]
        ],
    )
    pos = sheet["hinges"]["positions"]
    keys = list(pos[0])
    sheet_of(
        "Hinges",
        [col(k, unit_of(f"hinges.positions.0.{k}")) for k in keys],
        [[_shown(p[k], unit_of(f"hinges.positions.0.{k}")) for k in keys] for p in pos],
    )
    sheet_of(
        "Adjustment",
        ["force (N)", "q_st (deg)", "sling travel (mm)"],
        [[a["force"], math.degrees(a["q_st"]), a["sling_travel"] * 1e3] for a in sheet["adjustment"]],
    )
    sheet_of(
        "Checks",
        ["name", "where", "value", "sense", "limit", "unit", "margin", "ok", "equation", "note"],
        [
            [
                c["name"],
                c.get("where") or "-",
                "-" if c["value"] is None else _shown(c["value"], c["unit"]),
                c["sense"],
                "-" if c["limit"] is None else _shown(c["limit"], c["unit"]),
                _shown_unit(c["unit"]),
                "-" if c["margin"] is None else _shown(c["margin"], c["unit"]),
                c["ok"],
                c["equation"],
                c["note"],
            ]
            for c in sheet["checks"]
        ],
    )
    verification = sheet.get("verification_result")
    if verification is not None:
        sheet_of(
            "Verification",
            ["loop or scenario", "requirement", "value", "limit", "result"],
            [verification_cells(r) for r in verification["requirements"]],
        )
    t = sheet["tolerance_analysis"]
    keys = ["nominal", "mean", "std", "median", "p05", "p95", "min", "max", "worst_low", "worst_high"]
    sheet_of(
        "Tolerances",
        ["metric", "unit"] + keys,
        [
            [k, _shown_unit(m["unit"])] + ["-" if m[x] is None else _shown(m[x], m["unit"]) for x in keys]
            for k, m in t["metrics"].items()
        ],
    )
    c = sheet["performance"]["curve"]
    sheet_of(
        "Curve",
        ["q (deg)", "force (N)", "force_error (N)", "stiffness (N/deg)", "spring_force (N)"],
        [
            [_shown(q, "rad"), f, fe, _shown(k, "N/rad"), sf]
            for q, f, fe, k, sf in zip(c["q"], c["force"], c["force_error"], c["stiffness"], c["spring_force"])
        ],
    )
    sheet_of(
        "Values",
        ["path", "value (SI)", "SI unit"],
        [
            [p, *si_value(p, value, unit)]
            for p, value, unit in sheet_rows(sheet)
            if not p.startswith(("performance.curve", "performance.optimum_curve"))
        ],
    )
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()
