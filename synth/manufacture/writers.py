"""Writers of the parameter sheet: JSON (the contract), Markdown, CSV, XLSX (openpyxl) and PDF (matplotlib).

JSON, CSV and the XLSX "values" worksheet carry the SI numbers (XLSX through openpyxl keeps 16
significant digits, JSON all 17); Markdown, the PDF and the other XLSX
worksheets show engineering units (mm, N, N/mm, MPa, deg, N/deg, N*m/deg) and say so.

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

from synth.report import DISPLAY, fmt, table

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
    "surge_frequency": "Hz",
    "density": "kg/m^3",
    "max_torque": "N*m",
    "polar_moment": "m^4",
    "section_modulus": "m^3",
}
#: The torsion-bar rate is N*m/rad wherever "rate" sits under torsion_bar.
_PATH_UNITS = {"torsion_bar.rate": "N*m/rad"}


def unit_of(path: str) -> str:
    if path in _PATH_UNITS:
        return _PATH_UNITS[path]
    parts = [p for p in path.split(".") if not p.isdigit()]
    return KEY_UNITS.get(parts[-1], "") if parts else ""


def flatten(obj, prefix="") -> list:
    """(path, value) of every number, string and bool of the sheet; lists by index."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += flatten(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += flatten(v, f"{prefix}.{i}")
    else:
        out.append((prefix, obj))
    return out


def _display(value, unit):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value is None:
        return value, ""
    shown, dunit = DISPLAY.get(unit, (unit, 1.0))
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
    """A Markdown table cell: ``\\`` and ``|`` escaped, line breaks joined by a space; non-text as it is."""
    if not isinstance(value, str):
        return value
    return " ".join(value.replace("\\", "\\\\").replace("|", "\\|").splitlines())


def md_line(value) -> str:
    """Free text on one Markdown line (its line breaks joined by a space)."""
    return " ".join(str(value).splitlines())


def _table(headers, rows) -> str:
    """:func:`synth.report.table` with every text cell made safe for Markdown (:func:`md_cell`)."""
    return table([md_cell(h) for h in headers], [[md_cell(c) for c in r] for r in rows])


def write_json(sheet: dict) -> bytes:
    return (json.dumps(sheet, indent=2, allow_nan=False) + "\n").encode("utf-8")


def write_csv(sheet: dict) -> bytes:
    """Every value as a row: path, value (SI), SI unit, value in engineering units, that unit."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["path", "value_si", "unit_si", "value_display", "unit_display"])
    for path, value in flatten(sheet):
        if path.startswith(("performance.curve", "performance.optimum_curve")):
            continue
        unit = unit_of(path)
        shown, dunit = _display(value, unit)
        w.writerow(
            [csv_cell(x) for x in (path, "" if value is None else value, unit, "" if shown is None else shown, dunit)]
        )
    return buf.getvalue().encode("utf-8")


# -- Markdown ------------------------------------------------------------------------------------
def _f(value, unit, digits=5):
    return "-" if value is None else fmt(value, unit, digits)


def tolerance_text(value, source, unit) -> str:
    """A spring tolerance as the sheet states it: "+-10 % (catalogue)", or where the band comes from."""
    if source == "catalogue" and value is not None:
        return f"+-{value * 100:g} % (catalogue)" if unit == "1" else f"+-{_f(value, unit)} (catalogue)"
    return source or "-"


def markdown(sheet: dict) -> str:
    s, sp, tb = sheet["sheet"], sheet["spring"], sheet["torsion_bar"]
    dz, perf = sheet["design"], sheet["performance"]
    lines = [
        f"# Parameter sheet: {s['problem']}",
        "",
        md_line(s.get("title", "")),
        "",
        f"- date: {s['date']}",
        f"- tool: {s['tool']} {s['tool_version']}",
        f"- problem file: `{s['problem_file']}` (SHA-256 `{s['problem_sha256']}`)",
    ]
    if s.get("source_problem_file"):
        lines.append(f"- source problem: `{s['source_problem_file']}` (SHA-256 `{s.get('source_problem_sha256')}`)")
    lines += [
        "- units: lengths mm, angles deg, forces N, rates N/mm and N*m/deg, stiffness N/deg, stresses MPa; "
        "the JSON and CSV sheets are SI",
        "",
        "## Parts",
        "",
        _table(
            ["item", "part", "qty", "description"],
            [[p["item"], p["part"], p["quantity"], p["description"]] for p in sheet["parts"]],
        ),
        "",
        "## Materials (values and sources; (check) marks values to confirm before relying on them)",
        "",
    ]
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
    lines += ["## Compression spring (EN 13906-1)", ""]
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
        ("solid length L_c", sp["solid_length"], "m"),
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
        ("critical buckling deflection (hinged)", sp["buckling_deflection"], "m"),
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
        spec.insert(10, ("rate wanted by the re-optimised LSM before rounding", sp["target_rate"], "N/m"))
        spec.insert(11, ("rate rounding bound (D to 0.1 mm)", sp["rate_rounding"] * 100, "%"))
    lines += [
        _table(
            ["quantity", "value"], [[k, v if not isinstance(v, float) or u == "" else _f(v, u)] for k, v, u in spec]
        ),
        "",
    ]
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
    ]
    h = sheet["hinges"]
    lines += [
        "## Hinges",
        "",
        f"e = {_f(h['e'], 'm', 6)}, r = {_f(h['r'], 'm', 6)}, phi = {_f(h['phi'], 'rad')}. " + h["layout"] + ".",
        "",
        _table(
            ["spring", "group", "offset", "outer angle", "inner angle", "outer x, y", "inner x, y"],
            [
                [
                    p["spring"],
                    p["group"],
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
    lines += [
        "## Installation and adjustment",
        "",
        f"Installed spring length at q = 0: l_st = {_f(dz['l_st'], 'm', 6)}; pre-twist for the rated force "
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
                    _f(a["l_st"], "m", 6),
                    a.get("note", "at q = 0"),
                ]
                for a in sheet["stiffness_adjustment"]
            ],
        ),
        "",
    ]
    loss = perf["loss_against_optimum"]
    lines += [
        "## Predicted performance (buildable design against the continuous optimum)",
        "",
        _table(
            ["metric", "optimum", "buildable", "change"],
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
                ["requirement", "value", "limit", "unit", "result"],
                [
                    [
                        r["name"],
                        "-" if r["value"] is None else f"{r['value']:.4g}",
                        f"{r['limit']:.4g}",
                        r["unit"],
                        "ok" if r["ok"] else "FAIL",
                    ]
                    for r in v["requirements"]
                ],
            ),
            "" if v["simulated"] else "(bandwidth check only: the scenarios were not simulated)",
            "",
        ]
    lines += [
        "## Spring candidates (re-optimised)",
        "",
        _table(
            ["spring", "status", "max force error", "mass", "passed"],
            [
                [
                    c["spring"],
                    c["status"],
                    _f(c["objective"], "N"),
                    f"{c['mass'] * 1e3:.1f} g",
                    "yes" if c["passed"] else "no: " + ", ".join(c["failed_checks"]),
                ]
                for c in sheet["spring_selection"]
            ],
        ),
        "",
    ]
    lines += ["## Notes", ""] + [f"- {md_line(n)}" for n in sheet["notes"]] + [""]
    return "\n".join(lines)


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
                    _f(b["nominal"], unit_of(b["name"] if b["name"] != "G" else "shear_modulus")),
                    _f(b["lower"], unit_of(b["name"] if b["name"] != "G" else "shear_modulus")),
                    _f(b["upper"], unit_of(b["name"] if b["name"] != "G" else "shear_modulus")),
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
    lines += failure_markdown(t)
    rows = []
    for name, m in t["metrics"].items():
        u = m["unit"]
        rows.append(
            [
                name,
                _f(m["nominal"], u),
                _f(m["median"], u),
                _f(m["p05"], u),
                _f(m["p95"], u),
                _f(m["min"], u) + " .. " + _f(m["max"], u),
                _f(m["worst_low"], u) + " .. " + _f(m["worst_high"], u),
            ]
        )
    lines += [_table(["metric", "nominal", "median", "5 %", "95 %", "sample range", "worst case"], rows), ""]
    top = []
    for name in ("max_force_error", "max_force_error_adjusted", "stiffness_at_zero", "l_st_adjustment"):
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


def write_xlsx(sheet: dict) -> bytes:
    """Worksheets: Sheet, Parts, Spring, Torsion bar, Hinges, Adjustment, Checks, Tolerances, Curve, Values."""
    from openpyxl import Workbook  # lazy: openpyxl (start-up time)
    from openpyxl.styles import Font  # lazy: openpyxl (start-up time)

    wb = Workbook()
    bold = Font(bold=True)

    def sheet_of(title, headers, rows):
        ws = wb.create_sheet(title)
        for r in [headers] + list(rows):
            ws.append([xlsx_value(x) for x in r])
            for c in ws[ws.max_row]:
                if isinstance(c.value, str):
                    c.data_type = "s"  # text, never a formula ("==", "=HYPERLINK(..)") nor an error ("#N/A")
        for c in ws[1]:
            c.font = bold
        for col in ws.columns:
            width = max(len(str(c.value)) for c in col if c.value is not None) if any(c.value for c in col) else 8
            ws.column_dimensions[col[0].column_letter].width = min(max(10, width + 2), 80)
        return ws

    wb.remove(wb.active)
    sheet_of("Sheet", ["key", "value"], [[k, v] for k, v in sheet["sheet"].items()])
    sheet_of(
        "Parts",
        ["item", "part", "quantity", "description"],
        [[p["item"], p["part"], p["quantity"], p["description"]] for p in sheet["parts"]],
    )

    def si_rows(section):
        rows = []
        for k, v in section.items():
            if isinstance(v, (dict, list)):
                continue
            u = unit_of(f"torsion_bar.{k}" if section is sheet["torsion_bar"] else k)
            shown, du = _display(v, u)
            rows.append([k, v, u, shown, du])
        return rows

    headers = ["key", "value (SI)", "SI unit", "value", "unit"]
    sheet_of("Spring", headers, si_rows(sheet["spring"]))
    sheet_of("Torsion bar", headers, si_rows(sheet["torsion_bar"]))
    sheet_of(
        "Materials",
        ["part", "material", "G (Pa)", "allowable stress (Pa)", "R_m (Pa)", "source", "check"],
        [
            [
                m["part"],
                m["name"],
                m["shear_modulus"],
                m.get("allowable_stress", m.get("allowable_shear_stress")),
                m.get("tensile_strength"),
                m["source"],
                m["check"],
            ]
            for m in sheet["materials"]
        ],
    )
    pos = sheet["hinges"]["positions"]
    sheet_of("Hinges", list(pos[0]), [list(p.values()) for p in pos])
    sheet_of(
        "Adjustment",
        ["force (N)", "q_st (rad)", "sling_travel (m)", "q_st (deg)", "sling travel (mm)"],
        [
            [a["force"], a["q_st"], a["sling_travel"], math.degrees(a["q_st"]), a["sling_travel"] * 1e3]
            for a in sheet["adjustment"]
        ],
    )
    sheet_of(
        "Checks",
        ["name", "value", "limit", "sense", "unit", "margin", "ok", "equation", "note"],
        [
            [c["name"], c["value"], c["limit"], c["sense"], c["unit"], c["margin"], c["ok"], c["equation"], c["note"]]
            for c in sheet["checks"]
        ],
    )
    t = sheet["tolerance_analysis"]
    keys = ["nominal", "mean", "std", "median", "p05", "p95", "min", "max", "worst_low", "worst_high"]
    sheet_of(
        "Tolerances",
        ["metric", "unit"] + keys,
        [[k, m["unit"]] + [m[x] for x in keys] for k, m in t["metrics"].items()],
    )
    c = sheet["performance"]["curve"]
    sheet_of(
        "Curve",
        ["q (rad)", "force (N)", "force_error (N)", "stiffness (N/rad)", "spring_force (N)"],
        list(zip(c["q"], c["force"], c["force_error"], c["stiffness"], c["spring_force"])),
    )
    sheet_of(
        "Values",
        ["path", "value (SI)", "SI unit"],
        [
            [p, v, unit_of(p)]
            for p, v in flatten(sheet)
            if not p.startswith(("performance.curve", "performance.optimum_curve"))
        ],
    )
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()
