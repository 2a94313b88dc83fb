"""The PDF parameter sheet: A4 pages drawn with matplotlib (PdfPages), engineering units.

Pages: 1 header (the result and the changes to the given design), parts, spring and torsion-bar data,
settings; 2 force and force error of the buildable design against the given design (or the continuous
optimum), spring loads with the load window, K_ACFS; 3 hinge layout; 4 tolerance distributions with the
worst case; 5 checks, verification, candidates and notes. A text page that does not fit continues on
the next.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import math
import re
import textwrap

import matplotlib
import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from synth.manufacture.fatigue import text_lines as fatigue_lines
from synth.manufacture.writers import (
    DISPLAY_UNITS_LINE,
    OBJECTIVE_UNITS,
    assembly_rows,
    hinge_radii_text,
    installed_text,
    tolerance_life_lines,
    tolerance_text,
    unit_of,
    verification_cells,
)
from synth.plots import subplots
from synth.report import fmt

A4 = (8.27, 11.69)
#: Height of a line of the text pages, as a fraction of the page, and the line spacing (of the 7 pt font) it is.
LINE = 0.0125
LINESPACING = 1.46  # DejaVu Sans Mono's line pitch is 1.025 x linespacing x the size: 7.2 pt x 1.46 = LINE of A4
#: Control characters other than the white space that textwrap turns into spaces.
_CONTROL = re.compile(r"[\000-\010\016-\037\177]")
#: Characters of a line of the text pages (:func:`text_page` wraps longer lines).
WIDTH = 105


#: matplotlib's settings for the PDF's 14 standard fonts (Helvetica, Courier: in every PDF reader, not embedded, drawn
#: from their AFM metrics, about eight times faster than embedding DejaVu glyph by glyph; text in cp1252 only): the
#: weight their AFM files give ("medium"), an ASCII minus sign. Pages made with them are laid out by the PDF's own
#: metrics (no ``tight_layout``, which measures with Agg's fonts).
CORE_FONTS = {
    "pdf.use14corefonts": True,
    **{k: "medium" for k in ("font.weight", "axes.titleweight", "axes.labelweight", "figure.titleweight")},
    "figure.labelweight": "medium",
    "axes.unicode_minus": False,
}


def core_fonts(sheet: dict) -> bool:
    """Whether the standard fonts (:data:`CORE_FONTS`) can show every text of the sheet (all of it in cp1252)."""
    try:
        json.dumps(sheet, ensure_ascii=False, default=str).encode("cp1252")
    except UnicodeEncodeError:
        return False
    return True


@contextlib.contextmanager
def _fonts_quiet(quiet: bool):
    """matplotlib's font manager without its warnings while ``quiet``: with :data:`CORE_FONTS` the ticks' formatter
    looks for a "medium" DejaVu (that none is, it says on stderr) as the standard fonts' lookups find "medium" for
    "normal" (which is what they are)."""
    log = logging.getLogger("matplotlib.font_manager")
    level = log.level
    if quiet:
        log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def clean(text: str) -> str:
    """Text a page can show: each control character (no font has a glyph for it) as U+FFFD."""
    return _CONTROL.sub("\ufffd", text)


def text_page(title: str, blocks: list, core: bool = False) -> list:
    """Pages of monospaced text blocks (list of lines), drawn as they are: a ``$`` of a title, a source or a
    part number is no mathtext (an invalid formula such as ``$\\frac$`` would stop the PDF), a control
    character is shown as U+FFFD (no font has a glyph for it). What does not fit goes on to a page
    "(continued)": nothing is cut. ``core``: for :data:`CORE_FONTS`, each line an artist of its own, LINE apart
    (Courier's line height is its glyphs': a line with a bracket would stand taller than one without)."""
    pages: list = []

    def new_page():
        page = Figure(figsize=A4)
        heading = title if not pages else f"{title} (continued)"
        page.text(0.06, 0.965, clean(heading), fontsize=13, weight="bold", va="top", parse_math=False)
        pages.append(page)
        return page, 0.935

    fig, y = new_page()
    for block in blocks:
        parts = []
        for line in block:
            parts += textwrap.wrap(clean(line), WIDTH, subsequent_indent="    ") or [""]
        while parts:
            room = int((y - 0.03) / LINE)
            if room < min(len(parts), 3):  # a block starts where at least three of its lines fit
                fig, y = new_page()
                continue
            here, parts = parts[:room], parts[room:]
            # one text per block and page, LINE apart (one artist: drawing hundreds of lines one by one is slow)
            for k, text in enumerate(here if core else ["\n".join(here)]):  # core: baselines LINE apart
                fig.text(
                    0.06,
                    y - (k + 0.75) * LINE if core else y,
                    text,
                    fontsize=7,
                    family="monospace",
                    va="baseline" if core else "top",
                    linespacing=LINESPACING,
                    parse_math=False,
                )
            y -= LINE * len(here) + 0.008
    return pages


def text_table(headers: list, rows: list, width: int = WIDTH) -> list:
    """A table as lines of monospaced text at most ``width`` long: the columns aligned two spaces apart, the header
    underlined; when the columns' text is wider, the widest columns are narrowed (each keeps at least the share of
    the width the others leave it) and their cells wrapped within them, rows then a blank line apart."""
    table = [[str(c) for c in headers]] + [[str(c) for c in r] for r in rows]
    n = len(headers)
    natural = [max(len(r[j]) if j < len(r) else 0 for r in table) for j in range(n)]
    room = max(width - 2 * (n - 1), n)
    widths = list(natural)
    if sum(natural) > room:  # water-filling: the narrow columns keep their width, the rest share what is left
        left, order = room, sorted(range(n), key=lambda j: natural[j])
        for i, j in enumerate(order):
            widths[j] = max(1, min(natural[j], left // (n - i)))
            left -= widths[j]
    wrapped = [[textwrap.wrap(r[j] if j < len(r) else "", widths[j]) or [""] for j in range(n)] for r in table]
    spaced = any(len(c) > 1 for cells in wrapped[1:] for c in cells)  # a row of several lines: rows apart
    out = []
    for i, cells in enumerate(wrapped):
        if i > 1 and spaced:
            out.append("")
        for k in range(max(len(c) for c in cells)):
            out.append("  ".join((c[k] if k < len(c) else "").ljust(w) for c, w in zip(cells, widths)).rstrip())
        if i == 0:
            out.append("  ".join("-" * w for w in widths))
    return out


def head_lines(s: dict) -> list:
    """The first lines of a PDF sheet, of the sheet's ``sheet`` section: the problem and its title, the date and the
    tool, the problem file and its SHA-256."""
    return [
        f"problem {s['problem']}: {s.get('title', '')}",
        f"date {s['date']}   tool {s['tool']} {s['tool_version']}",
        f"problem file {s['problem_file']}",
        f"SHA-256 {s['problem_sha256']}",
    ]


def _rows(pairs) -> list:
    w = max(len(k) for k, _ in pairs)
    return [f"{k:<{w}}  {v}" for k, v in pairs]


def _page_data(sheet):
    s, sp, tb = sheet["sheet"], sheet["spring"], sheet["torsion_bar"]
    head = [
        *head_lines(s),
        f"units: {DISPLAY_UNITS_LINE} (the JSON and the CSV's value_si column are SI)",
    ]
    v = sheet.get("verdict")
    if v:
        head.append(
            "RESULT: "
            + ("all checks pass" if v["passed"] else "FAILED: " + "; ".join(v["reasons"]))
            + f" (in spec after the adjustment {v['yield_adjusted']:.1%}, at least {v['yield_min']:.1%} required)"
        )
    r = sheet.get("realisation")
    changes = [r["meaning"]] if r else []
    if r:
        changes += [
            f"{c['name']}: {fmt(c['given'], c['unit'], 6)} -> {fmt(c['realised'], c['unit'], 6)} ({c['reason']})"
            for c in r["changes"]
        ]
    parts = [f"{p['item']}. {p['part']} x{p['quantity']}: {p['description']}" for p in sheet["parts"]]
    if sp.get("groups"):  # one spring type per group
        springs = [
            [f"COMPRESSION SPRING OF GROUP {g['group']} ({g['count']} springs, EN 13906-1)"] + _spring_rows(g)
            for g in sp["groups"]
        ]
    else:
        springs = [["COMPRESSION SPRING (EN 13906-1)"] + _spring_rows(sp)]
    bar = _rows(
        [
            ("diameter (h9) / effective length", f"{fmt(tb['diameter'], 'm')} / {fmt(tb['length'], 'm')}"),
            ("rate T'", fmt(tb["rate"], "N*m/rad")),
            (
                "largest stress / allowable",
                f"{fmt(tb['max_shear_stress'], 'Pa')} / {fmt(tb['allowable_shear_stress'], 'Pa')}",
            ),
            ("material / G", f"{tb.get('material') or '-'} / {fmt(tb['shear_modulus'], 'Pa')}"),
            ("heat treatment", tb["heat_treatment"]),
        ]
    )
    mats = [f"{m['part']}: {m['name']}: {m['source']}" for m in sheet["materials"]]
    settings = [
        f"installed spring length {installed_text(sheet)}; {hinge_radii_text(sheet)[:-1]}",
        "force setting    pre-twist q_st    sling travel R q_st",
    ]
    settings += [
        f"{fmt(a['force'], 'N'):>13}    {fmt(a['q_st'], 'rad'):>14}    {fmt(a['sling_travel'], 'm'):>12}"
        for a in sheet["adjustment"]
    ]
    return text_page(
        f"Parameter sheet: {s['problem']}",
        [
            head,
            ["CHANGES TO THE GIVEN DESIGN"] + changes,
            ["PARTS"] + parts,
            *springs,
            ["TORSION BAR"] + bar,
            ["FATIGUE ([duty])"] + fatigue_lines(sheet.get("fatigue")),
            ["MATERIALS ((check): confirm before relying on it)"] + mats,
            ["INSTALLATION AND ADJUSTMENT"] + settings,
            *_assembly_block(sheet["hinges"]),
        ],
    )


def _spring_rows(sp) -> list:
    """The text rows of one spring's datasheet (the sheet's ``spring``, or one of its ``groups``)."""
    return _rows(
        [
            (
                "wire d / mean D / outside D_e",
                f"{fmt(sp['wire_diameter'], 'm')} / {fmt(sp['mean_diameter'], 'm')} / {fmt(sp['outer_diameter'], 'm')}",
            ),
            ("active / total coils", f"{sp['active_coils']:g} / {sp['total_coils']:g} (ends closed and ground)"),
            ("rate k", fmt(sp["rate"], "N/m")),
            ("free length L0", fmt(sp["free_length"], "m")),
            (
                "solid length L_c / least working L_n",
                f"{fmt(sp['solid_length'], 'm')} / {fmt(sp['least_working_length'], 'm')}",
            ),
            (
                "installed length over the stroke",
                f"{fmt(sp['installed_length_min'], 'm')} .. {fmt(sp['installed_length_max'], 'm')}",
            ),
            (
                "working load / F_max",
                f"{fmt(sp['working_load_min'], 'N')} .. {fmt(sp['max_working_load'], 'N')} / "
                f"{fmt(sp['max_load'], 'N')}",
            ),
            (
                "corrected stress / allowable",
                f"{fmt(sp['corrected_stress_max'], 'Pa')} / {fmt(sp['allowable_stress'], 'Pa')}"
                f" (k_B {sp['stress_correction_factor']:.4f})",
            ),
            (
                "buckling s_K (hinged) / largest deflection",
                ("none (cannot buckle)" if sp["buckling_deflection"] is None else fmt(sp["buckling_deflection"], "m"))
                + f" / {fmt(sp['deflection_max'], 'm')}",
            ),
            ("surge frequency / mass", f"{sp['surge_frequency']:.4g} Hz / {sp['mass'] * 1e3:.1f} g"),
            (
                "rate / free-length tolerance",
                f"{tolerance_text(sp.get('rate_tolerance'), sp.get('rate_tolerance_source'), '1')} / "
                f"{tolerance_text(sp.get('free_length_tolerance'), sp.get('free_length_tolerance_source'), 'm')}",
            ),
            ("material", sp["material"]),
        ]
    )


def _assembly_block(h) -> list:
    """The text block of the spring assemblies (hinges.seats and hinges.geometry), none without them."""
    if "geometry" not in h:
        return []
    s, g = h["seats"], h["geometry"]
    sw = g["seat_swing"]
    rows = _rows(
        [
            ("coil overhang per pivot (limit)", f"{fmt(g['overhang'], 'm', 4)} ({fmt(g['overhang_limit'], 'm', 4)})"),
            (
                "seats outer / inner",
                f"{s['outer']['kind']} / {s['inner']['kind']}, pins {fmt(s['pin_diameter'], 'm', 3)}",
            ),
            (
                "seat swing frame (outer) / disc (inner)",
                " / ".join(f"+-{fmt(sw[end]['swing_amplitude'], 'rad', 3)}" for end in ("outer", "inner")),
            ),
            (
                "least clearance between neighbours",
                "no neighbours"
                if g["clearance"] is None
                else f"{fmt(g['clearance'], 'm', 4)} ({g['clearance_springs']}, q = {fmt(g['clearance_q'], 'rad', 3)})",
            ),
            ("outermost / innermost radius", f"{fmt(g['outer_radius'], 'm', 4)} / {fmt(g['inner_radius'], 'm', 4)}"),
            (
                "mass spring / assembly / all",
                f"{s['spring_mass']:.4g} / {s['assembly_mass']:.4g} / {s['total_mass']:.4g} kg",
            ),
            (
                "inertia axis / + J1 / + J2",
                f"{s['axis_inertia'] * 1e4:.4g} / {s['J1_added'] * 1e4:.4g} / {s['J2_added'] * 1e4:.4g} kg*cm^2"
                + (f"; J2 verified {s['J2_used'] * 1e4:.4g} kg*cm^2" if "J2_used" in s else ""),
            ),
        ]
    )
    return [["SPRING ASSEMBLIES (seats, swing, clearance, mass)"] + rows + [g["seat_requirement"], g["envelope"]]]


def _page_curves(sheet):
    c, c0 = sheet["performance"]["curve"], sheet["performance"]["optimum_curve"]
    q, q0 = np.degrees(c["q"]), np.degrees(c0["q"])
    fig, axes = subplots(3, 1, figsize=A4, sharex=True)
    a1, a2, a3 = axes
    a1.plot(q, c["force_error"], label="buildable")
    a1.plot(q0, c0["force_error"], "--", label="continuous optimum")
    a1.set_ylabel("force error F - F_st (N)")
    a1.set_title(f"{sheet['sheet']['problem']}: predicted performance")
    sp = sheet["spring"]
    lw = sheet["springs"].get("load_window", [0.2, 0.8])
    if c.get("groups"):  # each group's loads against its own spring's load window
        for grp, spg in zip(c["groups"], sp["groups"], strict=True):
            line = a2.plot(q, grp["spring_force"], label=f"group {grp['group']}: weaker half")[0]
            a2.plot(q, grp["spring_force_max"], color=line.get_color(), ls="--", label="stronger half")
            for frac in lw:
                a2.axhline(frac * spg["max_load"], color=line.get_color(), ls=":", lw=1)
        a2.plot([], [], color="0.5", ls=":", lw=1, label=f"each group's load window {lw[0]:g}..{lw[1]:g} F_max")
    else:
        a2.plot(q, c["spring_force"], label="spring load, weaker half")
        a2.plot(q, c["spring_force_max"], label="spring load, stronger half")
        for frac in lw:
            a2.axhline(frac * sp["max_load"], color="tab:red", ls=":", lw=1)
        a2.axhline(
            lw[1] * sp["max_load"], color="tab:red", ls=":", lw=1, label=f"load window {lw[0]:g}..{lw[1]:g} F_max"
        )
    a2.set_ylabel("spring load (N)")
    a3.plot(q, np.asarray(c["stiffness"]) * math.pi / 180, label="buildable")
    a3.plot(q0, np.asarray(c0["stiffness"]) * math.pi / 180, "--", label="continuous optimum")
    a3.set_ylabel("K_ACFS (N/deg)")
    a3.set_xlabel("LSM angle q (deg)")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _page_hinges(sheet):
    h = sheet["hinges"]
    if any("plane" in p for p in h["positions"]):
        return _page_group_hinges(sheet)
    groups = {}
    for p in h["positions"]:
        groups.setdefault(p["group"], []).append(p)
    fig, axes = subplots(len(groups), 1, figsize=A4, squeeze=False)
    colours = {"A": "tab:blue", "B": "tab:orange"}
    t = np.linspace(0, 2 * math.pi, 200)
    for ax, (g, rows) in zip(axes[:, 0], groups.items()):
        c = colours.get(g, "k")
        for p in rows:
            ax.plot([p["inner_x"] * 1e3, p["outer_x"] * 1e3], [p["inner_y"] * 1e3, p["outer_y"] * 1e3], color=c, lw=2)
            ax.plot(p["outer_x"] * 1e3, p["outer_y"] * 1e3, "o", color=c)
            ax.plot(p["inner_x"] * 1e3, p["inner_y"] * 1e3, "s", color=c)
            ax.annotate(
                f"spring {p['spring']}: outer {math.degrees(p['outer_angle']):.2f} deg, inner "
                f"{math.degrees(p['inner_angle']):.2f} deg",
                (p["outer_x"] * 1e3, p["outer_y"] * 1e3),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
            )
        for rad, ls in ((h["e"], "-"), (h["r"], "--")):
            ax.plot(rad * 1e3 * np.cos(t), rad * 1e3 * np.sin(t), color="0.6", ls=ls, lw=0.8)
        sign = {1: "+phi", -1: "-phi", 0: "no offset"}[rows[0]["offset_sign"]]
        ax.set_title(f"group {g}: inner hinges at {sign}", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(True, alpha=0.3)
    fig.suptitle(
        f"Hinges at q = 0: e = {h['e'] * 1e3:.3f} mm (circles), r = {h['r'] * 1e3:.3f} mm (squares), "
        f"phi = {math.degrees(h['phi']):.3f} deg; the groups sit axially apart",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def _page_group_hinges(sheet):
    """The hinges of a design of spring groups: one plot per plane (A: +phi_g, B: -phi_g), a colour per group,
    each group's hinge circles e_g and r_g."""
    h, d = sheet["hinges"], sheet["design"]
    planes: dict = {}
    for p in h["positions"]:
        planes.setdefault(p["plane"], []).append(p)
    fig, axes = subplots(len(planes), 1, figsize=A4, squeeze=False)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    groups = sorted({p["group"] for p in h["positions"]})
    t = np.linspace(0, 2 * math.pi, 200)
    for ax, (plane, rows) in zip(axes[:, 0], sorted(planes.items())):
        for p in rows:
            c = colours[(p["group"] - 1) % len(colours)]
            ax.plot([p["inner_x"] * 1e3, p["outer_x"] * 1e3], [p["inner_y"] * 1e3, p["outer_y"] * 1e3], color=c, lw=2)
            ax.plot(p["outer_x"] * 1e3, p["outer_y"] * 1e3, "o", color=c)
            ax.plot(p["inner_x"] * 1e3, p["inner_y"] * 1e3, "s", color=c)
            ax.annotate(
                f"spring {p['spring']} (group {p['group']}): outer {math.degrees(p['outer_angle']):.2f} deg, inner "
                f"{math.degrees(p['inner_angle']):.2f} deg",
                (p["outer_x"] * 1e3, p["outer_y"] * 1e3),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
            )
        for g in groups:
            c = colours[(g - 1) % len(colours)]
            for rad, ls in ((d[f"e_{g}"], "-"), (d[f"r_{g}"], "--")):
                ax.plot(rad * 1e3 * np.cos(t), rad * 1e3 * np.sin(t), color=c, ls=ls, lw=0.6, alpha=0.6)
        ax.set_title(f"plane {plane}: inner hinges at {'+' if plane == 'A' else '-'}phi_g of each group", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(True, alpha=0.3)
    title = f"Hinges at q = 0: {hinge_radii_text(sheet)} Circles e_g, dashed r_g; the planes sit axially apart"
    fig.suptitle(textwrap.fill(title, 130), fontsize=8)
    fig.tight_layout()
    return fig


def _page_tolerances(sheet, samples):
    t = sheet["tolerance_analysis"]
    fig, axes = subplots(3, 1, figsize=A4)
    spec = [
        ("max_force_error", "max_force_error_adjusted", "max force error over the stroke (N)", 1.0),
        ("stiffness_at_zero", "stiffness_at_zero_adjusted", "K_ACFS(0) (N/deg)", math.pi / 180),
    ]
    for ax, (built, adj, label, f) in zip(axes[:2], spec):
        for key, name, colour in ((built, "as built", "tab:red"), (adj, "after q_st, l_st adjustment", "tab:blue")):
            if samples is not None:
                ax.hist(np.asarray(samples[key]) * f, bins=80, alpha=0.5, color=colour, label=name)
            m = t["metrics"][key]
            for w in (m["worst_low"], m["worst_high"]):
                if w is not None:
                    ax.axvline(w * f, color=colour, ls="--", lw=1)
            ax.axvline(m["median"] * f, color=colour, lw=1)
        ax.set_xlabel(label + "   (solid: median, dashed: worst case)")
        ax.set_ylabel("samples")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    sh = t["shares"]["max_force_error_adjusted"]["by_parameter"]
    sh0 = t["shares"]["max_force_error"]["by_parameter"]
    names = list(sh)
    x = np.arange(len(names))
    axes[2].bar(x - 0.2, [sh0[n]["variance_share"] * 100 for n in names], 0.4, color="tab:red", label="as built")
    axes[2].bar(x + 0.2, [sh[n]["variance_share"] * 100 for n in names], 0.4, color="tab:blue", label="adjusted")
    axes[2].set_xticks(x, names)
    axes[2].set_ylabel("share of the variance of the max force error (%)")
    axes[2].legend(fontsize=8)
    axes[2].grid(True, alpha=0.3)
    axes[0].set_title(
        f"Tolerances: {t['samples']} samples ({t['distribution']}, seed {t['seed']}); in spec as built "
        f"{t['yield_as_built']:.1%}, adjusted {t['yield_adjusted']:.1%}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _page_checks(sheet):
    rows = [f"{'requirement':<26} {'value':>16} {'limit':>20} {'margin':>14}  result"]
    for c in sheet["checks"]:
        rows.append(
            f"{c['name']:<26} {fmt(c['value'], c['unit']):>16} {c['sense'] + ' ' + fmt(c['limit'], c['unit']):>20} "
            f"{fmt(c['margin'], c['unit']):>14}  {'ok' if c['ok'] else 'FAIL'}"
        )
    loss = sheet["performance"]["loss_against_optimum"]
    start = "given" if sheet.get("realisation", {}).get("mode") == "keep" else "optimum"
    perf = [
        f"{k:<24} {start} {fmt(v['optimum'], unit_of(k)):>12}   buildable {fmt(v['buildable'], unit_of(k)):>12}"
        for k, v in loss.items()
    ]
    t = sheet["tolerance_analysis"]["metrics"]
    tol = [
        f"{k:<28} median {fmt(m['median'], m['unit']):>12}  95 % {fmt(m['p95'], m['unit']):>12}  worst "
        f"{fmt(m['worst_low'], m['unit'])} .. {fmt(m['worst_high'], m['unit'])}"
        for k, m in t.items()
        if k
        in (
            "max_force_error",
            "max_force_error_adjusted",
            "stiffness_at_zero",
            "stiffness_at_zero_adjusted",
            "l_st_adjustment",
            "force_setting_error",
        )
    ]
    shares = sheet["tolerance_analysis"].get("failure_shares") or {}
    for pop, label in (("as_built", "as built"), ("adjusted", "adjusted")):
        failing = [f for f in shares.get(pop, []) if f["share"] > 0][:4]
        tol.append(f"failing {label}: " + (", ".join(f"{f['name']} {f['share']:.1%}" for f in failing) or "none"))
    tol += tolerance_life_lines(sheet["tolerance_analysis"])
    tol += [
        f"assembly {o}: adjusted {a}, over the life {b}" for o, a, b, _ in assembly_rows(sheet["tolerance_analysis"])
    ]
    v = sheet.get("verification_result")
    ver = (
        ["not run (the problem has no [dynamics])"]
        if v is None
        else [
            f"{where}: {name} {value} (limit {limit}) {result}"
            for where, name, value, limit, result in (verification_cells(r) for r in v["requirements"])
        ]
    )
    ranking = sheet.get("realisation", {}).get("ranking")
    candidates = ([f"ranked: {ranking}"] if ranking else []) + [
        f"{i + 1}. {c['spring']}: {c['status']}, objective "
        f"{fmt(c['objective'], OBJECTIVE_UNITS.get(str(c.get('objective_kind')), 'N'))}, "
        f"{c['mass'] * 1e3:.1f} g, {'passed' if c['passed'] else 'fails ' + ', '.join(c['failed_checks'])}"
        for i, c in enumerate(sheet["spring_selection"])
    ]
    return text_page(
        "Checks, performance, tolerances",
        [
            ["CHECKS"] + rows,
            [f"PERFORMANCE AGAINST THE {'GIVEN DESIGN' if start == 'given' else 'CONTINUOUS OPTIMUM'}"] + perf,
            ["TOLERANCE RESULT"] + tol,
            ["VERIFICATION"] + ver,
            ["SPRING CANDIDATES"] + candidates,
            ["NOTES"] + sheet["notes"],
        ],
    )


def write_pdf(sheet: dict, samples=None) -> bytes:
    """The PDF sheet; ``samples``: the Monte Carlo metric arrays for the histograms."""
    return pdf_bytes(
        sheet,
        (
            lambda: _page_data(sheet),
            lambda: _page_curves(sheet),
            lambda: _page_hinges(sheet),
            lambda: _page_tolerances(sheet, samples),
            lambda: _page_checks(sheet),
        ),
    )


def pdf_bytes(sheet: dict, pages, rc: dict | None = None) -> bytes:
    """The PDF of ``pages`` (callables, each making a page's figure or a list of them, drawn in this order), its title
    the sheet's problem and its creator the tool's version; ``rc``: matplotlib's settings to make and draw the pages
    with (:data:`CORE_FONTS`)."""
    buf = io.BytesIO()
    with matplotlib.rc_context(rc or {}), _fonts_quiet(bool(rc)), PdfPages(buf) as pdf:
        for make in pages:
            made = make()
            for fig in made if isinstance(made, list) else [made]:
                pdf.savefig(fig)
        info = pdf.infodict()
        info["Title"] = clean(f"synth parameter sheet: {sheet['sheet']['problem']}")
        info["Creator"] = f"synth {sheet['sheet']['tool_version']}"
    return buf.getvalue()
