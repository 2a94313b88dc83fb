"""``sheet.xlsx`` of the cam (openpyxl): the sheet of :func:`~synth.manufacture.cam.sheet_md.document`, the one
sheet.md and the PDF are made of, as worksheets.

- Sheet: the header (problem, title, date, tool, the problem file and its SHA-256), the worksheets' units, the verdict
- Text: every line of text of the sheet (the rule, the notes, what each table means) by its section
- one worksheet a table of the sheet (Parts, Materials, Cam, Knots, Outline, Arcs, DXF layers, Follower spring,
  Follower assembly, Inertia, Torsion bar, Performance, Checks, Fatigue, Tolerance bands, Tolerance metrics, Variance
  shares, Profile study, Spring candidates), engineering units, each column's unit in its header or in a ``unit``
  column (:func:`~synth.manufacture.writers.worksheet_table`)
- Profile: cam_profile.csv itself (every lobe's outline points; SI, the same column names, each number with all its
  digits)
- Values: every number of sheet.json in SI, with its unit (:data:`CAM_UNITS` for the cam's own keys)

Text is text (:func:`~synth.manufacture.writers.add_worksheet`): a name or a source beginning with ``=``, ``+``,
``-`` or ``@`` stays a string, never a formula.
"""

from __future__ import annotations

import io
import re

from synth.manufacture.cam.sheet_md import document
from synth.manufacture.writers import Table, add_worksheet, si_value
from synth.manufacture.writers import sheet_rows as si_rows
from synth.optimise.cam import DESIGN_UNITS, METRIC_UNITS, with_units

#: The worksheets' units (all but Profile and Values, which are SI).
UNITS_LINE = (
    "lengths mm, angles deg, forces N, spring rates N/mm, torsion-bar rate N*m/deg, stiffness N/deg, stresses and "
    "moduli MPa, masses kg, inertias kg*cm^2 (each column's unit in its header or its row's in a unit column); Profile "
    "(cam_profile.csv) and Values SI"
)

_ARC = {
    **{k: "m" for k in ("centre_x", "centre_y", "radius", "start_x", "start_y", "end_x", "end_y")},
    **{k: "rad" for k in ("start_angle", "end_angle", "sweep", "span")},
}
#: The SI unit of the cam's keys of sheet.json that the springs' sheet has not (path, list indices left out).
CAM_UNITS = {
    **{f"cam.{k}": u for k, u in DESIGN_UNITS.items()},
    "cam.follower_rate_given": "N/m",
    "cam.follower_preload_given": "m",
    "cam.stroke": "rad",
    "cam.knots.angle": "rad",
    "cam.knots.lift": "m",
    "cam.contact_modulus": "Pa",
    "cam.contact_stress_max": "Pa",
    "cam.pressure_angle_max": "rad",
    "cam.min_radius": "m",
    "cam.follower_max_load": "N",
    **{f"outline.{k}": "m" for k in ("radius_min", "radius_max", "fillet_radius", "roller_clearance")},
    "outline.chord_deviation": "m",
    **{f"outline.{k}": "rad" for k in ("fillet_angle", "join_slope_change")},
    **{f"outline.{arcs}.{k}": u for arcs in ("dwell_arcs", "fillets") for k, u in _ARC.items()},
    **{f"follower_spring.{k}": "N" for k in ("max_load_stress", "max_load_least_working_length", "preload_force")},
    "follower_spring.force_at_zero": "N",
    **{f"follower_spring.{k}": "m" for k in ("installed_length_base_circle", "installed_length_at_zero")},
    **{
        f"follower_assembly.{k}": "m"
        for k in (
            "roller_centre",
            "roller_outer",
            "installed_length",
            "spring_seat",
            "spring_corner",
            "guide_end",
            "outer_end",
            "housing_radius_needed",
            "housing_radius",
        )
    },
    **{f"inertia.{k}": "kg" for k in ("cam_mass", "roller_mass", "spring_mass")},
    **{
        f"inertia.{k}": "kg*m^2"
        for k in ("cam_inertia", "followers_inertia", "J2_added", "J2_held", "reflected_max", "roller_spin")
    },
    "spring_selection.follower_preload": "m",
    "materials.allowable_contact_stress": "Pa",
    **{f"performance.{w}.{k}": u for w in ("realised", "given") for k, u in METRIC_UNITS.items() if u != "1"},
    "tolerances.problem_keys.G": "Pa",
    **{f"tolerance_analysis.adjuster_range.{k}": "m" for k in ("follower_preload", "follower_preload_nominal")},
    "tolerance_analysis.profile_study.form_tolerance": "m",
    **{f"tolerance_analysis.profile_study.max_force_error_adjusted_{p}": "N" for p in ("p05", "p95")},
    **{f"tolerance_analysis.profile_study.stiffness_at_zero_adjusted_{p}": "N/rad" for p in ("p05", "p95")},
}
_INDEX = re.compile(r"\.\d+(?=\.|$)")
#: The verdict's yields on the Sheet worksheet, in %.
_YIELDS = {
    "yield_as_built": "in spec as built (%)",
    "yield_adjusted": "in spec after the adjustment (%)",
    "yield_life": "in spec over the life (%)",
    "yield_min": "required: at least (%)",
}


def value_rows(sheet: dict) -> list:
    """[path, value (SI), SI unit] of every number, text and bool of the cam's sheet (the springs' rule,
    :func:`~synth.manufacture.writers.sheet_rows`, with :data:`CAM_UNITS` for the keys it does not know)."""
    out = []
    for path, value, unit in si_rows(sheet):
        if not unit and isinstance(value, (int, float)) and not isinstance(value, bool):
            unit = CAM_UNITS.get(_INDEX.sub("", path), "")
        out.append([path, *si_value(path, value, unit)])
    return out


def text_rows(items: list) -> list:
    """[section, text] of every line of text of the document after its head (the head is the Sheet worksheet's)."""
    rows, section = [], None
    for x in items:
        if isinstance(x, Table) or not x.strip():
            continue
        if x.startswith("## "):
            section = x[3:]
        elif section is not None:
            rows.append([section, x[2:] if x.startswith("- ") else x])
    return rows


def write_xlsx(sheet: dict, profile: list) -> bytes:
    """sheet.xlsx of the cam's sheet and ``profile``, the outline's points (the rows of
    :func:`~synth.manufacture.cam.geometry.profile_rows`: cam_profile.csv's; the module docstring lists the
    worksheets)."""
    from openpyxl import Workbook  # lazy: openpyxl (start-up time)

    wb = Workbook()
    wb.remove(wb.active)
    v = sheet["verdict"]
    head = [[k, val] for k, val in sheet["sheet"].items()]
    head += [["worksheet units", UNITS_LINE], ["result", "pass" if v["passed"] else "FAILED"], ["rule", v["rule"]]]
    head += [["reason", r] for r in v["reasons"]]
    head += [[label, v[k] * 100] for k, label in _YIELDS.items() if v.get(k) is not None]
    add_worksheet(wb, "Sheet", ["key", "value"], head)
    items = document(sheet)
    add_worksheet(wb, "Text", ["section", "text"], text_rows(items))
    for table in (x for x in items if isinstance(x, Table)):
        add_worksheet(wb, table.name, *table.cells())
    points = with_units(profile)  # cam_profile.csv's header (synth.outputs.write_cam_export)
    add_worksheet(wb, "Profile", list(points[0]), [list(r.values()) for r in points])
    add_worksheet(wb, "Values", ["path", "value (SI)", "SI unit"], value_rows(sheet))
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()
