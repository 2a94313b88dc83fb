"""``sheet.md`` of the cam: the parameter sheet (:mod:`synth.manufacture.cam.sheet`) in engineering units, in the
format of the LSM's sheet (:mod:`synth.manufacture.writers`).

:func:`document` is the sheet once, as Markdown lines and tables (:class:`~synth.manufacture.writers.Table`): sheet.md
(:func:`markdown`), the PDF (:mod:`synth.manufacture.cam.pdf`) and the XLSX (:mod:`synth.manufacture.cam.xlsx`) are
each a rendering of it, so that the three say the same."""

from __future__ import annotations

from synth.manufacture import fatigue
from synth.manufacture.sheet import criterion
from synth.manufacture.writers import (
    MATERIALS_HEADING,
    Q,
    Table,
    _f,
    document_markdown,
    md_line,
    metric_cells,
    parts_table,
    sheet_head,
    spring_rows,
)

#: The numbers of an arc of the outline (sheet.json's outline.fillets, outline.dwell_arcs) on the Arcs worksheet.
ARC_KEYS = (
    "centre_x",
    "centre_y",
    "radius",
    "start_angle",
    "end_angle",
    "sweep",
    "start_x",
    "start_y",
    "end_x",
    "end_y",
)
#: The keys of the followers' inertias of sheet.md's inertia table, in its order (after the masses).
INERTIA_KEYS = ("followers_inertia", "J2_added", "reflected_max")
#: The rows of sheet.md's tables of a sheet section (:func:`_rows`): (label, key, unit; "" for text).
CAM_ROWS = (
    ("followers (lobes), evenly spaced", "followers", ""),
    ("base radius R_b", "base_radius", "m"),
    ("roller radius r_r", "roller_radius", "m"),
    ("roller width b", "roller_width", "m"),
    ("half stroke q_H", "stroke", "rad"),
    ("follower rate (the spring's)", "follower_rate", "N/m"),
    ("follower rate of the given design k_f", "follower_rate_given", "N/m"),
    ("follower preload c0 (re-adjusted)", "follower_preload", "m"),
    ("follower preload of the given design", "follower_preload_given", "m"),
    ("profile given", "profile_given", ""),
    ("contact material", "material", ""),
    ("allowable contact pressure", "contact_stress_max", "Pa"),
    ("contact material's source", "contact_source", ""),
    ("largest pressure angle allowed", "pressure_angle_max", "rad"),
    ("least cam-surface radius allowed (cutter)", "min_radius", "m"),
)
TORSION_BAR_ROWS = (
    ("diameter d", "diameter", "m"),
    ("effective length L_tor", "length", "m"),
    ("rate T'", "rate", "N*m/rad"),
    ("largest shear stress", "max_shear_stress", "Pa"),
    ("allowable shear stress", "allowable_shear_stress", "Pa"),
    ("source", "source", ""),
    ("heat treatment", "heat_treatment", ""),
    ("note", "note", ""),
)
PERFORMANCE_ROWS = (
    ("max force error over the stroke", "max_force_error", "N"),
    ("max force error over the control window", "max_force_error_window", "N"),
    ("K_ACFS(0)", "stiffness_at_zero", "N/rad"),
    ("follower springs' energy, largest", "spring_energy_max", "J"),
    ("over the ideal T' q_H^2 / 2", "energy_ratio", "1"),
    ("largest pressure angle", "pressure_angle_max", "rad"),
    ("largest Hertz contact pressure", "contact_stress_max", "Pa"),
    ("least radius of curvature of the cam surface", "cam_radius_min", "m"),
    ("follower force, least", "follower_force_min", "N"),
    ("follower force, largest", "follower_force_max", "N"),
)
ASSEMBLY_ROWS = (
    ("roller centre at q = 0", "roller_centre", "m"),
    ("spring's inner seat (the roller's outer edge)", "roller_outer", "m"),
    ("spring's installed length at q = 0", "installed_length", "m"),
    ("spring's outer seat (fixed over the stroke)", "spring_seat", "m"),
    ("the seat's outer corner, hypot(seat, D_e / 2)", "spring_corner", "m"),
    ("guide's outer end", "guide_end", "m"),
    ("assembly's outer end on its axis", "outer_end", "m"),
    ("housing radius needed", "housing_radius_needed", "m"),
)


def _rows(spec: tuple, *sections: dict) -> list:
    """Table rows of sheet sections: per (label, key, unit) of ``spec`` the label, then each section's value at
    ``key`` in engineering units (:class:`~synth.manufacture.writers.Q`; unit "": as text)."""
    return [[label, *(Q(s[key], unit) if unit else str(s[key]) for s in sections)] for label, key, unit in spec]


def markdown(sheet: dict) -> str:
    """sheet.md of the cam: the sheet in engineering units (the LSM's sheet's format): :func:`document` as Markdown."""
    return document_markdown(document(sheet))


def document(sheet: dict) -> list:
    """The cam's sheet in engineering units as a list of Markdown lines (headings ``## ..``, paragraphs, bullets,
    blank lines) and tables (:class:`~synth.manufacture.writers.Table`, each named for its XLSX worksheet)."""
    s, c, o, tb = sheet["sheet"], sheet["cam"], sheet["outline"], sheet["torsion_bar"]
    v, perf = sheet["verdict"], sheet["performance"]
    lines = [
        *sheet_head(s, " (cam LSM)"),
        "- units: lengths mm, angles deg, forces N, spring rates N/mm, torsion-bar rate N*m/deg, stiffness N/deg, "
        "stresses and moduli MPa (this sheet; sheet.json and cam_profile.csv are SI, cam.dxf mm)",
        "",
        "## Verdict",
        "",
        ("PASSED: every check passes" if v["passed"] else "FAILED: " + md_line("; ".join(v["reasons"]))),
        "",
        md_line(v["rule"]) + ".",
        "",
        "## Parts",
        "",
        parts_table(sheet["parts"]),
        "",
        MATERIALS_HEADING,
        "",
        Table(
            "Materials",
            ["part", "material", "E or G", "allowable", "source"],
            [
                [
                    m["part"],
                    m["name"],
                    Q(m.get("youngs_modulus", m.get("shear_modulus")), "Pa"),
                    Q(
                        m.get("allowable_contact_stress", m.get("allowable_stress", m.get("allowable_shear_stress"))),
                        "Pa",
                    ),
                    m["source"],
                ]
                for m in sheet["materials"]
            ],
        ),
        "",
        "## Cam",
        "",
        Table("Cam", ["quantity", "value"], _rows(CAM_ROWS, c)),
        "",
        "Lift over the base circle at the spline's knots:",
        "",
        Table(
            "Knots",
            ["q", "lift"],
            [[Q(a, "rad"), Q(b, "m", 7)] for a, b in zip(c["knots"]["angle"], c["knots"]["lift"])],
        ),
        "",
        "## Outline (cam.dxf, cam_profile.csv)",
        "",
        md_line(o["order"]) + ".",
        "",
        _outline_table(o),
        "",
        md_line(o["note"]) + ".",
        "",
        *_arc_lines(o),
        Table("DXF layers", ["layer", "holds"], [[k, t] for k, t in o["dxf_layers"].items()]),
        "",
        f"## Follower spring (EN 13906-1), {sheet['follower_spring']['count']} off",
        "",
        Table("Follower spring", ["quantity", "value"], spring_rows(sheet["follower_spring"])),
        "",
        f"Installed length at q = 0 (the assembly position, the roller on the lobe's crest): "
        f"{_f(sheet['follower_spring']['installed_length_at_zero'], 'm', 6)}, the force "
        f"{_f(sheet['follower_spring']['force_at_zero'], 'N')}; it would be "
        f"{_f(sheet['follower_spring']['installed_length_base_circle'], 'm', 6)} with the roller on the base circle "
        f"(the preload c0, the force {_f(sheet['follower_spring']['preload_force'], 'N')}).",
        "",
        *_max_load_lines(sheet["follower_spring"]),
        *_assembly_lines(sheet.get("follower_assembly")),
    ]
    lines += _inertia_lines(sheet.get("inertia"))
    lines += [
        "## Torsion bar",
        "",
        Table(
            "Torsion bar",
            ["quantity", "value"],
            [["material", tb.get("material") or "-"], *_rows(TORSION_BAR_ROWS, tb)],
        ),
        "",
        "## Predicted performance (realised against the given design)",
        "",
        Table("Performance", ["metric", "given", "realised"], _rows(PERFORMANCE_ROWS, perf["given"], perf["realised"])),
        "",
        "## Checks",
        "",
        _checks_table(sheet["checks"]),
        "",
        "## Fatigue ([duty])",
        "",
        Table("Fatigue", ["part", "quantity", "value"], fatigue.table_rows(sheet.get("fatigue"))),
        "",
    ]
    lines += tolerance_lines(sheet.get("tolerance_analysis"))
    lines += [
        "## Follower spring candidates",
        "",
        f"Ranked: {md_line(sheet['spring_ranking'])}.",
        "",
        Table(
            "Spring candidates",
            ["rank", "spring", "k", "L0", "c0", "index", "mass", "passed"],
            [
                [
                    x["rank"],
                    x["spring"],
                    Q(x["rate"], "N/m"),
                    Q(x["free_length"], "m"),
                    Q(x["follower_preload"], "m"),
                    f"{x['index']:.3g}",
                    f"{x['mass'] * 1e3:.1f} g",
                    "yes" if x["passed"] else "no: " + ", ".join(x["failed_checks"]),
                ]
                for x in sheet["spring_selection"]
            ],
        ),
        "",
        "## Notes",
        "",
    ]
    lines += [f"- {md_line(n)}" for n in sheet["notes"]] + [""]
    return lines


def _outline_table(o: dict) -> Table:
    """The outline's figures (sheet.md's table; the worksheet with the least and largest radius in rows of their
    own)."""
    radius = ["radius of the outline", f"{_f(o['radius_min'], 'm')} to {_f(o['radius_max'], 'm')}"]
    rows = [
        ["points per lobe", str(o["points_per_lobe"])],
        radius,
        *(
            [
                ["fillets: radius (the roller's)", Q(o["fillet_radius"], "m", 7)],
                ["fillets: angle each (the pressure angle at q = +-q_H)", Q(o["fillet_angle"], "rad")],
            ]
            if o.get("fillets")
            else []
        ),
        ["dwell arcs: radius (about the shaft)", Q(o["dwell_arcs"][0]["radius"], "m", 7)],
        ["dwell arcs: span each", Q(o["dwell_arcs"][0]["span"], "rad")],
        ["largest change of direction at a join", Q(o["join_slope_change"], "rad")],
        *(
            [["least clearance to the rollers over the stroke", Q(o["roller_clearance"], "m")]]
            if o.get("roller_clearance") is not None
            else []
        ),
        ["chords' largest deviation from the surface", Q(o["chord_deviation"], "m")],
        ["drawing", o["dxf_units"]],
    ]
    sheet_rows: list = [["points per lobe", o["points_per_lobe"]], ["lobes", o["lobes"]]]
    sheet_rows += [["radius of the outline, least", Q(o["radius_min"], "m")]]
    sheet_rows += [["radius of the outline, largest", Q(o["radius_max"], "m")]]
    sheet_rows += rows[2:]
    return Table("Outline", ["quantity", "value"], rows, (["quantity", "value"], sheet_rows))


def _checks_table(checks: list) -> Table:
    """Every check (sheet.md's columns; the worksheet's: the sense apart, the unit once, where, key, equation and
    note)."""
    rows = [
        [
            x["name"],
            Q(x["value"], x["unit"]),
            f"{x['sense']} {_f(x['limit'], x['unit'])}",
            Q(x["margin"], x["unit"]),
            Q(x["at"], "rad"),
            "ok" if x["ok"] else "FAIL",
        ]
        for x in checks
    ]
    sheet_rows = [
        [
            x["name"],
            x["sense"],
            Q(x["value"], x["unit"]),
            Q(x["limit"], x["unit"]),
            Q(x["margin"], x["unit"]),
            Q(x["at"], "rad"),
            "ok" if x["ok"] else "FAIL",
            x.get("where") or "-",
            x.get("key") or "-",
            x.get("equation") or "-",
            x.get("note") or "-",
        ]
        for x in checks
    ]
    headers = ["check", "sense", "value", "limit", "margin", "at", "result", "where", "key", "equation", "note"]
    return Table("Checks", ["check", "value", "limit", "margin", "at", "result"], rows, (headers, sheet_rows))


#: The metrics of the sheet.md's tolerance table, with their labels.
METRIC_LABELS = {
    "max_force_error": "max force error, as built",
    "max_force_error_adjusted": "max force error, adjusted",
    "max_force_error_window_adjusted": "max force error over the window, adjusted",
    "max_force_error_relaxed": "max force error, adjusted and relaxed",
    "stiffness_at_zero": "K_ACFS(0), as built",
    "stiffness_at_zero_adjusted": "K_ACFS(0), adjusted",
    "stiffness_at_zero_relaxed": "K_ACFS(0), adjusted and relaxed",
    "min_stiffness_window_adjusted": "least K_ACFS over the window, adjusted",
    "follower_force_min_adjusted": "follower force, least, adjusted",
    "follower_force_max_adjusted": "follower force, largest, adjusted",
    "contact_stress_adjusted": "Hertz contact pressure, adjusted",
    "pressure_angle_adjusted": "pressure angle, adjusted",
    "force_setting_error": "force setting error, as built",
    "T_prime": "T' of the bar",
    "preload_adjustment": "c0 adjusted less the sheet's",
    "q_st_adjustment": "q_st adjusted less the design's",
}


def tolerance_lines(t: dict | None) -> list:
    """sheet.md's section on the tolerance analysis (none without it)."""
    if not t:
        return []
    unit_of = {"N/m": "N/m", "Pa": "Pa", "m": "m"}
    lines = [
        "## Tolerances of the built cam",
        "",
        f"Monte Carlo: {t['samples']} built units, {t['distribution']} (seed {t['seed']}); angles: "
        f"{t['stroke_points']} over 0..q_H, {t['window_points']} over the control window. {md_line(t['model'])}.",
        "",
        Table(
            "Tolerance bands",
            ["quantity", "lower", "upper", "source"],
            [
                [
                    b["name"] + (f" ({t['form_points']} control angles)" if b["name"] == "profile_form" else ""),
                    Q(b["lower"], unit_of.get(b["unit"], "m")),
                    Q(b["upper"], unit_of.get(b["unit"], "m")),
                    b["source"],
                ]
                for b in t["bands"]
            ],
        ),
        "",
        f"In spec (every active requirement passes, by its own test; those set aside excepted): as built "
        f"{t['yield_as_built']:.1%}, adjusted {t['yield_adjusted']:.1%}, over the life (adjusted, then relaxed) "
        f"{t['yield_life']:.1%}; required at least {t['yield_min']:.1%} ([tolerances] yield_min).",
        "",
    ]
    for pop, label in (("adjusted", "adjusted"), ("relaxed", "after the relaxation"), ("as_built", "as built")):
        shares = [f for f in t["failure_shares"].get(pop, []) if f["share"] > 0]
        if shares:
            lines.append(
                f"- failing {label}: " + ", ".join(f"{criterion(f['name'])} {f['share']:.1%}" for f in shares[:6])
            )
    aside = t["acceptance"]["set_aside"]["adjusted"]
    lines += [f"- set aside: {k} ({md_line(v)})" for k, v in aside.items()] + [""]
    stats = ("nominal", "p05", "median", "p95")
    rows = [[METRIC_LABELS.get(name, name), *metric_cells(m, stats)] for name, m in t["metrics"].items()]
    columns = ("min", "max", "worst_low", "worst_high")
    sheet_rows = [[r[0], *r[1:5], *(Q(m[k], m["unit"]) for k in columns)] for r, m in zip(rows, t["metrics"].values())]
    headers = ["metric", "nominal", "5 %", "median", "95 %"]
    lines += [
        Table(
            "Tolerance metrics",
            [*headers, "sample range", "worst case (first order)"],
            rows,
            ([*headers, "least sample", "largest sample", "worst case low", "worst case high"], sheet_rows),
        ),
        "",
    ]
    shares = []
    for name in (
        "max_force_error_adjusted",
        "stiffness_at_zero",
        "stiffness_at_zero_adjusted",
        "min_stiffness_window_adjusted",
    ):
        sh = t["shares"].get(name)
        if sh:
            by = sorted(sh["variance_share"].items(), key=lambda kv: -kv[1])
            shares.append([name, f"{sh['r2']:.3f}", ", ".join(f"{k} {v:.0%}" for k, v in by if v >= 0.005)])
    if shares:
        lines += [
            "Share of each tolerance in the variance (linear regression on the samples, R^2 given):",
            "",
            Table("Variance shares", ["metric", "R^2", "shares"], shares),
            "",
        ]
    a = t.get("adjuster_range")
    if a:
        lines += [
            f"Adjusters ({a['coverage']:.1%} of the builds): preload c0 {_f(a['follower_preload'][0], 'm')} to "
            f"{_f(a['follower_preload'][1], 'm')} (the sheet's {_f(a['follower_preload_nominal'], 'm')}), pre-twist "
            f"q_st {_f(a['q_st'][0], 'rad')} to {_f(a['q_st'][1], 'rad')}; {md_line(a['rule'])}.",
            "",
        ]
    r = t.get("relaxation")
    if r:
        lines += [
            f"Relaxation of the follower springs: {r['relaxation_interval']:.2%} of F_max "
            f"({_f(r['force_loss_interval'], 'N')}) before a re-adjustment, {r['relaxation_life']:.2%} over the life "
            f"({'re-adjusted' if r['readjusted'] else 'never re-adjusted: [duty] readjust_interval'}); "
            f"{md_line(r['source'])}.",
            "",
        ]
    if t.get("profile_study"):
        lines += [
            "What the profile must be ground to (the same samples, the form tolerance scaled, the other bands as "
            "drawn):",
            "",
            Table(
                "Profile study",
                [
                    "form tolerance",
                    "samples",
                    "in spec adjusted",
                    "over the life",
                    "max force error 5-95 %",
                    "K_ACFS(0) 5-95 %",
                    "most failed",
                ],
                [
                    [
                        "+-" + _f(x["form_tolerance"], "m"),
                        str(x["samples"]),
                        f"{x['yield_adjusted']:.1%}",
                        f"{x['yield_life']:.1%}",
                        f"{_f(x['max_force_error_adjusted_p05'], 'N')} .. {_f(x['max_force_error_adjusted_p95'], 'N')}",
                        f"{_f(x['stiffness_at_zero_adjusted_p05'], 'N/rad')} .. "
                        f"{_f(x['stiffness_at_zero_adjusted_p95'], 'N/rad')}",
                        x["most_failed"] or "-",
                    ]
                    for x in t["profile_study"]
                ],
            ),
            "",
        ]
    return lines


def _arc_lines(o: dict) -> list:
    """sheet.md: every fillet and dwell arc of the outline, in its order (centre, radius, angles about the centre)."""
    if not o.get("fillets"):
        return []
    rows, sheet_rows = [], []
    fillets = o["fillets"]
    for k, dwell in enumerate(o["dwell_arcs"]):
        for arc, what in (
            (fillets[2 * k], f"fillet, end of lobe {fillets[2 * k]['lobe']} (q = -q_H)"),
            (dwell, f"dwell arc, lobe {dwell['from_lobe']} to lobe {dwell['to_lobe']}"),
            (fillets[2 * k + 1], f"fillet, start of lobe {fillets[2 * k + 1]['lobe']} (q = +q_H)"),
        ):
            rows.append(
                [
                    what,
                    f"({_f(arc['centre_x'], 'm', 7)}, {_f(arc['centre_y'], 'm', 7)})",
                    _f(arc["radius"], "m", 7),
                    _f(arc["start_angle"], "rad", 7),
                    _f(arc["end_angle"], "rad", 7),
                    f"({_f(arc['start_x'], 'm', 7)}, {_f(arc['start_y'], 'm', 7)})",
                ]
            )
            sheet_rows.append(
                [what, *(Q(arc[key], "rad" if "angle" in key or key == "sweep" else "m") for key in ARC_KEYS)]
            )
    headers = ["arc", "centre x", "centre y", "radius", "from angle", "to angle", "sweep", "from x", "from y"]
    headers += ["to x", "to y"]
    return [
        "The arcs of the outline in its order (angles about each arc's own centre, counter-clockwise positive; a "
        "fillet turns clockwise, concave: the roller's circle at the end stop):",
        "",
        Table(
            "Arcs",
            ["arc", "centre (x, y)", "radius", "from angle", "to angle", "from point (x, y)"],
            rows,
            (headers, sheet_rows),
        ),
        "",
    ]


def _max_load_lines(sp: dict) -> list:
    """sheet.md: how the follower spring's F_max is found."""
    if "max_load_rule" not in sp:
        return []
    return [
        f"F_max {_f(sp['max_load'], 'N')}: the lesser of the load at the allowable stress "
        f"{_f(sp['max_load_stress'], 'N')} and the force at the least working length "
        f"{_f(sp['max_load_least_working_length'], 'N')} ({md_line(sp['max_load_rule'])}).",
        "",
    ]


def _assembly_lines(a: dict | None) -> list:
    """sheet.md: the follower assembly's envelope."""
    if a is None:
        return []
    housing = a["housing_radius"]
    return [
        "## Follower assembly (envelope)",
        "",
        Table(
            "Follower assembly",
            ["quantity", "value"],
            [
                *_rows(ASSEMBLY_ROWS, a),
                ["[envelope] housing_radius", "not given (not checked)" if housing is None else Q(housing, "m")],
            ],
        ),
        "",
        md_line(a["model"]) + ".",
        "",
    ]


def _inertia_lines(i: dict | None) -> list:
    """sheet.md's section on the moving parts' inertia (none without it)."""
    if i is None:
        return []

    def kgcm2(x):
        return f"{x * 1e4:.4g} kg*cm^2"

    rows = [
        ["cam disc (steel, no bore): mass, about the axis", f"{i['cam_mass']:.3f} kg, {kgcm2(i['cam_inertia'])}"],
        ["one roller, one follower spring: mass", f"{i['roller_mass'] * 1e3:.1f} g, {i['spring_mass'] * 1e3:.1f} g"],
        ["followers about the axis at q = 0", kgcm2(i["followers_inertia"])],
        ["added to J2 (the followers)", kgcm2(i["J2_added"])],
        ["followers' radial motion reflected to q, largest (0 at q = 0)", kgcm2(i["reflected_max"])],
    ]
    sheet_rows = [
        ["cam disc (steel, no bore): mass", Q(i["cam_mass"], "kg")],
        ["cam disc: inertia about the axis", Q(i["cam_inertia"], "kg*m^2")],
        ["one roller: mass", Q(i["roller_mass"], "kg")],
        ["one follower spring: mass", Q(i["spring_mass"], "kg")],
        *([r[0], Q(i[k], "kg*m^2")] for r, k in zip(rows[2:], INERTIA_KEYS)),
    ]
    if "J2_used" in i:
        rows.append(["J2 of buildable.json / of the problem file", f"{kgcm2(i['J2_used'])} / {kgcm2(i['J2_file'])}"])
        rows.append(["J1 of the problem file (holds the cam as J_in)", f"{i['J1_file']:.6g} kg*m^2"])
        sheet_rows += [["J2 of buildable.json", Q(i["J2_used"], "kg*m^2")]]
        sheet_rows += [["J2 of the problem file", Q(i["J2_file"], "kg*m^2")]]
        sheet_rows += [["J1 of the problem file (holds the cam as J_in)", Q(i["J1_file"], "kg*m^2")]]
    return [
        "## Moving parts in the two-inertia model",
        "",
        Table("Inertia", ["quantity", "value"], rows, (["quantity", "value"], sheet_rows)),
        "",
        md_line(i["rule"]) + "; " + md_line(i["not_counted"]) + ".",
        "",
    ]
