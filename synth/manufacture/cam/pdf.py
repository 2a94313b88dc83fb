"""``sheet.pdf`` of the cam: A4 pages drawn with matplotlib (PdfPages, as the springs' :mod:`synth.manufacture.pdf`),
engineering units; in the PDF's standard fonts (Helvetica, Courier) where every text of the sheet is in cp1252, else
in DejaVu (embedded: any Unicode text).

Pages: 1 the drawing of the cam at q = 0 (the outline to cut, the base circle, the pitch curve, the rollers and the
followers' centre lines; mm) and the lift over the stroke with the spline's knots; then the sheet of
:func:`~synth.manufacture.cam.sheet_md.document` (the one sheet.md and the XLSX are made of: parameters, the knots'
lift, the outline and its arcs, the follower spring, the assembly, the inertia, the torsion bar, the performance, the
checks with their results, fatigue, the tolerances and the yield, the spring candidates, the notes) as text; last the
profile table: points of cam_profile.csv (every k-th point of each lobe, its first and last always) in mm and deg.
"""

from __future__ import annotations

import math

import numpy as np

from synth.manufacture.cam.sheet_md import document
from synth.manufacture.pdf import (
    A4,
    CORE_FONTS,
    clean,
    core_fonts,
    head_lines,
    pdf_bytes,
    text_page,
    text_table,
)
from synth.manufacture.writers import Table
from synth.plots import subplots

#: The units of the PDF's pages.
UNITS_LINE = (
    "units: lengths mm, angles deg, forces N, spring rates N/mm, torsion-bar rate N*m/deg, stiffness N/deg, stresses "
    "and moduli MPa (sheet.json and cam_profile.csv are SI, cam.dxf mm)"
)
#: Most rows of a lobe in the PDF's profile table (every k-th point of cam_profile.csv).
PROFILE_ROWS_PER_LOBE = 73


def blocks(sheet: dict) -> list:
    """The text pages' blocks: the head, then each section of the document (its heading in capitals, its lines,
    its tables as aligned text)."""
    out = [[*head_lines(sheet["sheet"]), UNITS_LINE]]
    for x in document(sheet):
        if isinstance(x, str) and x.startswith("## "):
            out.append([x[3:].upper()])
        elif len(out) == 1:  # the Markdown's head: the head above says it
            continue
        elif isinstance(x, Table):
            out[-1] += text_table(x.headers, x.rows)
        elif x.strip() or (out[-1][-1] != "" and len(out[-1]) > 1):  # one blank line between paragraphs
            out[-1].append(x)
    return [b[:-1] if b[-1] == "" else b for b in out]


def _lobes(rows: list) -> dict:
    """The profile's rows by lobe, in their order."""
    lobes: dict = {}
    for r in rows:
        lobes.setdefault(r["lobe"], []).append(r)
    return lobes


def profile_table(rows: list, per_lobe: int = PROFILE_ROWS_PER_LOBE) -> tuple:
    """(step, points of the longest lobe, lines) of the profile table: of each lobe every ``step``-th point of
    cam_profile.csv (its last too), at most ``per_lobe`` a lobe, in mm and deg."""
    lobes = _lobes(rows)
    n = max(len(v) for v in lobes.values())
    step = max(1, math.ceil((n - 1) / (per_lobe - 1)))
    headers = ["lobe", "point", "q (deg)", "lift (mm)", "pitch r (mm)", "x (mm)", "y (mm)", "r (mm)", "angle (deg)"]
    body = []
    for lobe, pts in lobes.items():
        picked = sorted(set(range(0, len(pts), step)) | {len(pts) - 1})
        for i in picked:
            p = pts[i]
            body.append(
                [lobe, i + 1, f"{math.degrees(p['angle']):.4f}"]
                + [f"{p[k] * 1e3:.4f}" for k in ("lift", "pitch_radius", "cam_x", "cam_y", "cam_radius")]
                + [f"{math.degrees(p['cam_angle']):.4f}"]
            )
    return step, n, text_table(headers, body)


def _arc(a: dict, points: int = 60):
    t = a["start_angle"] + a["sweep"] * np.linspace(0.0, 1.0, points)
    return a["centre_x"] + a["radius"] * np.cos(t), a["centre_y"] + a["radius"] * np.sin(t)


def drawing_page(sheet: dict, rows: list):
    """The cam at q = 0 (mm): the outline, the base circle, the pitch curve, the rollers and the followers' centre
    lines; under it the lift over the stroke with the spline's knots."""
    c, o = sheet["cam"], sheet["outline"]
    fig, (ax, lift) = subplots(2, 1, figsize=A4, gridspec_kw={"height_ratios": [2.3, 1]})
    mm = 1e3
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    lobes = _lobes(rows)
    for k, pts in lobes.items():
        ax.plot([p["cam_x"] * mm for p in pts], [p["cam_y"] * mm for p in pts], color="k", lw=1.4)
        ax.plot([p["pitch_x"] * mm for p in pts], [p["pitch_y"] * mm for p in pts], color="tab:blue", ls=":", lw=0.8)
        centre = min(pts, key=lambda p: abs(p["angle"]))  # the roller at q = 0, on lobe k's axis
        x, y = centre["pitch_x"] * mm, centre["pitch_y"] * mm
        ax.plot(x + c["roller_radius"] * mm * np.cos(t), y + c["roller_radius"] * mm * np.sin(t), color="tab:red")
        reach = 1.25 * o["radius_max"] * mm / math.hypot(x, y)
        ax.plot([0.0, x * reach], [0.0, y * reach], color="0.5", ls="-.", lw=0.6)
        ax.annotate(f"follower {k}", (x * reach, y * reach), fontsize=7, ha="center", va="bottom")
    for a in [*o["fillets"], *o["dwell_arcs"]]:
        ax.plot(*(v * mm for v in _arc(a)), color="k", lw=1.4)
    rb = c["base_radius"] * mm
    ax.plot(rb * np.cos(t), rb * np.sin(t), color="0.6", ls="--", lw=0.7, label=f"base circle R_b {rb:.4f} mm")
    ax.plot([], [], color="k", lw=1.4, label="outline to cut (cam.dxf CAM_OUTLINE)")
    ax.plot([], [], color="tab:blue", ls=":", lw=0.8, label="pitch curve (roller centre)")
    ax.plot([], [], color="tab:red", label=f"rollers at q = 0, r_r {c['roller_radius'] * mm:.4f} mm")
    ax.plot([-3, 3], [0, 0], color="k", lw=0.6)
    ax.plot([0, 0], [-3, 3], color="k", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    title = (
        f"{sheet['sheet']['problem']}: cam of {c['followers']} lobes at q = 0 (mm); outline radius "
        f"{o['radius_min'] * mm:.4f} to {o['radius_max'] * mm:.4f} mm, "
        + (f"fillets r {o['fillet_radius'] * mm:.4f} mm, " if o.get("fillets") else "")
        + f"stroke +-{math.degrees(c['stroke']):.4g} deg"
    )
    ax.set_title(clean(title), fontsize=8, parse_math=False)
    first = lobes[min(lobes)]
    lift.plot([math.degrees(p["angle"]) for p in first], [p["lift"] * mm for p in first], color="k", lw=1)
    knots = c["knots"]
    lift.plot(np.degrees(knots["angle"]), np.asarray(knots["lift"]) * mm, "o", color="tab:blue", ms=4)
    lift.plot(-np.degrees(knots["angle"]), np.asarray(knots["lift"]) * mm, "o", color="tab:blue", ms=4)
    lift.set_xlabel("LSM angle q (deg)")
    lift.set_ylabel("lift over the base circle s(q) (mm)")
    lift.set_title("lift of each lobe over the stroke; dots: the spline's knots (the Cam section)", fontsize=8)
    lift.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.1, right=0.96, top=0.95, bottom=0.06, hspace=0.18)  # no tight_layout: CORE_FONTS
    return fig


def write_pdf(sheet: dict, profile: list) -> bytes:
    """sheet.pdf of the cam's sheet and ``profile``, the outline's points (the rows of
    :func:`~synth.manufacture.cam.geometry.profile_rows`: cam_profile.csv's; the module docstring lists the
    pages)."""
    step, per, table = profile_table(profile)
    intro = [
        f"Points 1, {1 + step}, {1 + 2 * step}, ... of each lobe of cam_profile.csv ({per} a lobe; its last too), mm "
        "and deg: q the LSM angle, lift the lobe's over the base circle, pitch r the roller centre's radius, x, y, r "
        "and angle the cam surface's point in the cam's frame (cam_x, cam_y, cam_radius, cam_angle); the full "
        "table: cam_profile.csv (SI) and sheet.xlsx's Profile worksheet; cut the outline from cam.dxf.",
        "",
        *table,
    ]
    title = f"Parameter sheet: {sheet['sheet']['problem']} (cam LSM)"
    core = core_fonts(sheet)  # the standard fonts where they show every text (much the faster), else DejaVu
    return pdf_bytes(
        sheet,
        (
            lambda: drawing_page(sheet, profile),
            lambda: text_page(title, blocks(sheet), core),
            lambda: text_page(f"Cam profile: {sheet['sheet']['problem']}", [["PROFILE TABLE", *intro]], core),
        ),
        CORE_FONTS if core else None,
    )
