"""The cam LSM made for manufacture (issue 22): ``synth export`` of a cam problem with a design.

From a cam design (a hand design in ``[cam]``, or the ``solution.json`` of ``synth solve``) export makes what a
workshop needs to cut the cam and assemble the unit, writes nothing itself (:func:`synth.outputs.write_export`
writes the files) and passes only when every check passes (:data:`VERDICT_RULE`).

**The outline** (:func:`outline`). The cam has one lobe per follower, the lobes evenly spaced (lobe k centred on
the angle 2 pi (k - 1) / N of the cam's frame, lobe 1 on +x; at q = 0 follower k sits on the axis of lobe k).
Over the stroke a lobe is the cam-surface points (the roller's contact points) of
:func:`synth.model.cam.profile`, ``points`` of them from q = +q_H to q = -q_H: counter-clockwise in the cam's
frame (the follower's angle against the cam is -q). Lobe k's end (q = -q_H) is joined to lobe k+1's start
(q = +q_H) by a circular arc about the shaft at the lobe-end radius: both ends of a lobe have the same radius
because the lift is even in q. **The follower never touches these dwell arcs**: it works on the lobes only, and
the stroke must be limited (end stops) to +-q_H. At each join the outline's slope changes (a corner of
:attr:`Outline.join_slope_change`, the angle between the lobe's surface normal at its end and the arc's radial
normal): harmless where no roller runs, to be blended or left by the machinist. The lobes are polylines through
their points; their largest deviation from the true surface (measured at the mid-angles between the points) is
:attr:`Outline.chord_deviation`.

**The drawing** (:func:`drawing`): ``cam.dxf``, DXF R2010 through ezdxf, millimetres (``$INSUNITS`` = 4), on
named layers (:data:`LAYERS`): the closed outline as one LWPOLYLINE (the lobes' points as vertices, each dwell
arc as the bulge of the lobe's last vertex, an exact arc), the pitch curves (the roller centre's path over each
lobe), the base circle, the shaft's centre mark, each follower's roller at q = 0 and its line of travel (the
roller centre's radial travel over the stroke) with its centre line, and a title. No bore is drawn: the shaft
is not part of the design (bore, key or clamp: to the shaft).

**The profile table** (:func:`profile_rows`): ``cam_profile.csv``, the outline's lobe vertices in the drawing's
order (lobe 1 from q = +q_H to -q_H, then lobe 2, ...), SI and full precision: the lobe, the cam angle q at
which that point is the follower's contact, the lift, the pitch radius, the cam-surface point (x, y in the cam's
frame, its polar radius and angle) and the pitch point; the dwell arcs are in the sheet (``outline.dwell_arcs``).
Over the stroke of every lobe, not the full revolution (the arcs are no profile). The file's header names each
column with its SI unit (``lobe, angle_rad, lift_m, pitch_radius_m, cam_x_m, cam_y_m, cam_radius_m, cam_angle_rad,
pitch_x_m, pitch_y_m``: :func:`synth.optimise.cam.csv_name`); :func:`profile_rows` and ``to_pandas("profile")``
keep the bare names.

**The follower spring** (:func:`choose_spring`), designed to EN 13906-1 with the machinery of the LSM's spring
(:mod:`synth.manufacture.springs`): every spring of the wire series for the follower rate k_f
(:func:`~synth.manufacture.springs.wire_series_candidates`, the mean diameter rounded to 0.1 mm), each with the
free length L0 = L_n + x_max rounded up to 0.5 mm (L_n the least working length, with the dynamic sum of gaps
under a cyclic ``[duty]``; x_max the largest compression over the stroke), its own checks in its working state
(:func:`~synth.manufacture.springs.part_checks`: index, coils, pitch, corrected stress, buckling; the least
working length; the block stress under a ``[duty]``), ranked as the LSM's are
(:func:`~synth.manufacture.springs.rank_key`, the wire chosen by
:func:`~synth.manufacture.springs.preferred_wire`). The cam is realised with each of the best: its profile as
given, the spring's own rate, and the preload c0 (the installed length, the unit's adjuster) set for the given
design's K_ACFS(0), raised where needed to meet ``requirements.min_stiffness`` over the control window (K is
affine in c0: :func:`preload_for`); every cam requirement is re-checked on the dense grids with the spring's
F_max as ``cam.follower_max_load`` (the follower load window holds). The first whose every check passes is
chosen (:data:`RANK_RULE`). A closed-form profile (``profile = "closed_form"``) depends on k_f and c0 itself:
it is realised as the spline through the fewest knots of it (9, 17, 33 or 65) within 1e-8 m of it (its
deviation stated): the profile that is cut.

**The moving parts** (:func:`cam_inertia`, the sheet's ``inertia``): the followers' rollers and springs, whose
guides are on the output frame with the reel, add their inertia about the LSM axis at q = 0 to ``[dynamics] J2``;
the followers' radial motion m_f s'(q)^2 is a term in q' alone, zero at q = 0, and adds nothing to either row
(:attr:`CamInertia.RULE`, as the springs' assemblies: :mod:`synth.model.assembly`). The cam disc (its outline x the
roller width, steel, no bore) turns with the input shaft: it is part of the LSM input terminal, ``J_in`` of Eq. 44,
which the file's ``J1`` holds as given (liu2018's is calibrated to the identified plant); the sheet reports it.
``buildable.json`` carries the J2 with the followers (their share in ``J2_assemblies``), so that ``synth verify
buildable.json`` verifies the built unit; the reel's inertia does not enter the loop's G1 (the reel held), so
the sheet's requirements, checked with the file's ``[dynamics]``, are those of the buildable file too.

Not for the cam yet: a spring catalogue, ``redesign``, the tolerance analysis, the springs' fatigue under
``[duty]`` (:func:`synth.manufacture.fatigue.spring_fatigue` takes the LSM's spring forces), a stock torsion bar
(the bar is ground to the given diameter: rounding it changes T', which the profile cancels) and the closed-loop
verification within export (``synth verify buildable.json`` does it); the sheet's notes say so.
"""

from __future__ import annotations

import dataclasses
import datetime
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

import synth
from synth.checks import Check
from synth.errors import ProblemError
from synth.manufacture import stock
from synth.manufacture.buildable import ExportInfeasible
from synth.manufacture.buildable import _without_caps as without_caps
from synth.manufacture.sheet import HEAT_TREATMENT, file_content, sha256, spring_section
from synth.manufacture.springs import (
    SpringDesign,
    SpringService,
    block_check,
    is_cyclic,
    part_checks,
    preferred_wire,
    rank_key,
    sheet_keys,
    wire_series_candidates,
)
from synth.manufacture.writers import _table as md_table
from synth.manufacture.writers import md_line, spring_table
from synth.materials import SPRING_WIRES
from synth.model import assembly
from synth.model import cam as cam_model
from synth.model import spring as en13906
from synth.optimise import cam as cam_opt
from synth.problem.cam import CAM_KEYS, CONTACT_MATERIALS, CamProblem
from synth.report import fmt
from synth.requirements import CAM, DENSE_POINTS, grid
from synth.result import ResultMixin, json_result, pick_frame

#: Points of each lobe in the outline, the drawing and the profile table (as ``cam_profile.csv`` of evaluate).
POINTS = 721
#: Free lengths of a follower spring are rounded up to this, m.
LENGTH_STEP = 0.5e-3
#: Knots of the splines tried for a closed-form profile, the fewest first (up to the most ``cam.profile_points``
#: allows), and the largest deviation from the closed form the spline that realises it may have, m.
CLOSED_FORM_KNOTS = (9, 17, 33, int(CAM_KEYS["profile_points"].hi or 65))
KNOT_TOLERANCE = 1e-8
#: The spring wire of a follower spring unless another is asked for (as the LSM's, synth.manufacture).
DEFAULT_MATERIAL = "EN10270-1-SH"
#: Candidates realised in full (every cam requirement re-checked) after the ranking.
KEEP = 4
#: The drawing's layers: name -> (ACI colour, linetype, what it holds).
LAYERS = {
    "CAM_OUTLINE": (7, "CONTINUOUS", "the cam's outline to cut: the lobes' surface points, the dwell arcs as bulges"),
    "PITCH_CURVE": (3, "DASHED", "the roller centre's path over each lobe (reference)"),
    "BASE_CIRCLE": (8, "DASHED", "the base circle R_b (reference; the lift is measured from it)"),
    "ROLLER": (1, "CONTINUOUS", "each follower's roller at q = 0"),
    "FOLLOWER": (5, "CONTINUOUS", "each follower's line of travel: the roller centre's radial travel over the stroke"),
    "CENTER": (2, "CENTER", "the shaft's centre mark and the followers' centre lines"),
    "NOTES": (7, "CONTINUOUS", "title and units"),
}
#: How the follower spring is chosen (the sheet states it).
RANK_RULE = (
    "springs of the wire series for the follower rate whose own checks pass in their working state, ranked as the "
    "LSM's (under a [duty] a dynamic-duty wire first; an index in the practical range first, block-safe first, "
    f"then the lighter); the best {KEEP} realised in the cam (the spring's rate, the preload set for the given "
    "K_ACFS(0)) with every cam requirement re-checked: the first whose every check passes is chosen"
)
#: The rule of the export's exit code (the sheet's ``verdict``).
VERDICT_RULE = (
    "pass (exit 0) only when every check passes: the cam's requirements re-checked on the dense grids with the "
    "chosen follower spring's rate, preload and F_max, and the spring's own checks (EN 13906-1); otherwise exit 1, "
    "naming the failing checks"
)
#: What the cam's export does not do yet (the sheet's notes).
NOT_YET = (
    "not for the cam yet: a tolerance analysis, the follower springs' fatigue under [duty] (synth.manufacture."
    "fatigue.spring_fatigue takes the LSM's spring forces), a stock torsion bar (the bar is to be ground to the "
    "given diameter: a stock diameter changes T', which the profile cancels), a spring catalogue and --redesign"
)


# -- the outline ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Outline:
    """The cam's closed outline for manufacture (module docstring), SI.

    Attributes
    ----------
    lobes : per lobe, a dict of arrays in the outline's order (q from +q_H to -q_H): ``lobe`` (1-based),
        ``angle`` (q), ``lift``, ``pitch_radius``, ``cam_x``, ``cam_y``, ``cam_radius``, ``cam_angle``,
        ``pitch_x``, ``pitch_y`` (the cam's frame, lobe k turned by 2 pi (k - 1) / N)
    arcs : per join, a dict: ``from_lobe``, ``to_lobe``, ``radius``, ``start_angle``, ``end_angle``, ``span``
        (counter-clockwise, rad)
    join_slope_change : the corner at each join between a lobe and its dwell arc, rad
    chord_deviation : the lobes' polylines' largest distance from the true surface (at the mid-angles), m
    """

    lobes: tuple = field(repr=False)
    arcs: tuple
    join_slope_change: float
    chord_deviation: float

    @property
    def radius_min(self) -> float:
        return float(min(np.min(lobe["cam_radius"]) for lobe in self.lobes))

    @property
    def radius_max(self) -> float:
        return float(max(np.max(lobe["cam_radius"]) for lobe in self.lobes))


def _turned(x, y, phi: float) -> tuple:
    c, s = math.cos(phi), math.sin(phi)
    return c * x - s * y, s * x + c * y


def outline(design: cam_model.CamDesign, points: int = POINTS) -> Outline:
    """The cam's closed outline (module docstring) of a numeric design.

    Raises
    ------
    ValueError
        When the lobes leave no room for the dwell arcs between them (they would overlap).
    """
    q_h, n = float(design.stroke), int(design.followers)
    q = np.linspace(q_h, -q_h, points)  # counter-clockwise in the cam's frame
    prof = cam_model.profile(design, q)
    lobes = []
    for k in range(n):
        phi = 2 * math.pi * k / n
        x, y = _turned(prof["cam_x"], prof["cam_y"], phi)
        px, py = _turned(prof["pitch_x"], prof["pitch_y"], phi)
        lobes.append(
            {
                "lobe": np.full(points, k + 1),
                "angle": q,
                "lift": prof["lift"],
                "pitch_radius": prof["pitch_radius"],
                "cam_x": x,
                "cam_y": y,
                "cam_radius": prof["cam_radius"],
                "cam_angle": np.arctan2(y, x),
                "pitch_x": px,
                "pitch_y": py,
            }
        )
    start, end = float(prof["cam_angle"][0]), float(prof["cam_angle"][-1])  # lobe 1's, in the cam's frame
    span = 2 * math.pi / n - (end - start)
    if span <= 0:
        raise ValueError(
            f"{n} lobes of {math.degrees(end - start):.4g} deg each leave no room for the dwell arcs between them"
        )
    radius = float(prof["cam_radius"][-1])  # = prof["cam_radius"][0]: the lift is even in q
    arcs = tuple(
        {
            "from_lobe": k + 1,
            "to_lobe": (k + 1) % n + 1,
            "radius": radius,
            "start_angle": end + 2 * math.pi * k / n,
            "end_angle": end + 2 * math.pi * k / n + span,
            "span": span,
        }
        for k in range(n)
    )
    # the corner at a join: the lobe's outward surface normal (from the contact point to the roller centre)
    # against the arc's (radial) normal
    c = np.array([prof["cam_x"][-1], prof["cam_y"][-1]])
    normal = np.array([prof["pitch_x"][-1], prof["pitch_y"][-1]]) - c
    corner = math.atan2(abs(float(c[0] * normal[1] - c[1] * normal[0])), float(np.dot(c, normal)))
    # the polyline's chords against the surface at the mid-angles
    mid = cam_model.profile(design, 0.5 * (q[:-1] + q[1:]))
    a = np.stack([prof["cam_x"][:-1], prof["cam_y"][:-1]], -1)
    chord = np.stack([prof["cam_x"][1:], prof["cam_y"][1:]], -1) - a
    off = np.stack([mid["cam_x"], mid["cam_y"]], -1) - a
    cross = chord[:, 0] * off[:, 1] - chord[:, 1] * off[:, 0]
    deviation = np.abs(cross) / np.maximum(np.linalg.norm(chord, axis=1), 1e-300)
    return Outline(tuple(lobes), arcs, corner, float(np.max(deviation)))


#: The columns of the export's cam_profile.csv (SI: m, rad): the lobe, then evaluate's columns, then the pitch point.
PROFILE_COLUMNS = ("lobe",) + cam_opt.PROFILE_COLUMNS + ("pitch_x", "pitch_y")


def profile_rows(shape: Outline) -> list:
    """cam_profile.csv of the export: every lobe's vertices in the drawing's order (module docstring), SI."""
    rows = []
    for lobe in shape.lobes:
        for i in range(len(lobe["angle"])):
            row = {k: float(lobe[k][i]) for k in PROFILE_COLUMNS}
            row["lobe"] = int(lobe["lobe"][i])
            rows.append(row)
    return rows


# -- the drawing ---------------------------------------------------------------------------------------------
def drawing(design: cam_model.CamDesign, shape: Outline, title: str) -> bytes:
    """cam.dxf (module docstring): DXF R2010 text, millimetres."""
    import ezdxf  # lazy: ezdxf (start-up time)
    from ezdxf import units  # lazy: ezdxf (start-up time)

    mm = 1e3
    doc = ezdxf.new("R2010", setup=True)
    doc.units = units.MM
    doc.header["$INSUNITS"] = units.MM
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, (colour, linetype, description) in LAYERS.items():
        layer = doc.layers.add(name, color=colour, linetype=linetype)
        layer.description = description
    msp = doc.modelspace()
    vertices = []
    for lobe, arc in zip(shape.lobes, shape.arcs):
        xs, ys = lobe["cam_x"] * mm, lobe["cam_y"] * mm
        last = len(xs) - 1
        for i in range(len(xs)):  # the lobe's last vertex carries the dwell arc to the next lobe (its bulge)
            vertices.append((float(xs[i]), float(ys[i]), math.tan(arc["span"] / 4) if i == last else 0.0))
    msp.add_lwpolyline(vertices, format="xyb", close=True, dxfattribs={"layer": "CAM_OUTLINE"})
    for lobe in shape.lobes:
        pitch = [(float(x * mm), float(y * mm)) for x, y in zip(lobe["pitch_x"], lobe["pitch_y"])]
        msp.add_lwpolyline(pitch, format="xy", dxfattribs={"layer": "PITCH_CURVE"})
    r_b, r_r = float(design.base_radius) * mm, float(design.roller_radius) * mm
    msp.add_circle((0.0, 0.0), r_b, dxfattribs={"layer": "BASE_CIRCLE"})
    rho = np.concatenate([lobe["pitch_radius"] for lobe in shape.lobes]) * mm
    rho0 = float(cam_model.profile(design, [0.0])["pitch_radius"][0]) * mm
    n = int(design.followers)
    for k in range(n):
        c, s = math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)
        msp.add_circle((rho0 * c, rho0 * s), r_r, dxfattribs={"layer": "ROLLER"})
        lo, hi = float(rho.min()), float(rho.max())
        msp.add_line((lo * c, lo * s), (hi * c, hi * s), dxfattribs={"layer": "FOLLOWER"})
        far = hi + 3 * r_r
        msp.add_line((0.0, 0.0), (far * c, far * s), dxfattribs={"layer": "CENTER"})
    mark = 0.3 * r_b
    msp.add_line((-mark, 0.0), (mark, 0.0), dxfattribs={"layer": "CENTER"})
    msp.add_line((0.0, -mark), (0.0, mark), dxfattribs={"layer": "CENTER"})
    text = msp.add_text(title, height=2.5, dxfattribs={"layer": "NOTES"})
    text.set_placement((-shape.radius_max * mm, -shape.radius_max * mm - 3 * r_r - 5.0))
    stream = io.StringIO()
    doc.write(stream)
    return stream.getvalue().encode("utf-8")


# -- the moving parts' inertia -------------------------------------------------------------------------------
#: Density of the cam and the rollers (steel), kg/m^3.
STEEL_DENSITY = 7850.0
#: Points of each dwell arc in the cam's section (its area and polar moment).
ARC_POINTS = 181


@dataclass(frozen=True)
class CamInertia:
    """The cam unit's moving parts in the two-inertia model (model.md section 1e), SI.

    Which terminal carries which part, as for the springs' LSM (:mod:`synth.model.assembly`): the cam sits on the
    LSM's input shaft (theta1, where the springs' inner hinges sit; the torsion bar inside it), the followers'
    radial guides on the output frame with the reel (theta2, the outer hinges'). The parts enter by rows of their
    inertia matrix at q = 0 (:data:`RULE`): the followers add to J2; the cam disc is part of the LSM input
    terminal, ``[dynamics] J_in`` of Eq. 44, which the file's J1 holds (as given or calibrated): it is reported
    (``cam_inertia``), not added.

    Attributes
    ----------
    cam_mass, cam_inertia : the cam disc (its outline x the roller width, steel, no bore), kg; about the LSM axis,
        kg*m^2
    roller_mass, spring_mass : one follower's roller (a steel cylinder r_r x b) and spring, kg
    followers_inertia : every follower's roller and spring about the LSM axis at q = 0 (the spring along the
        follower's line from the roller outward, its installed length at q = 0), kg*m^2
    J2_added : the followers';  J2_held : what the reel sees with theta1 held (J2_added plus the followers' radial
        motion at q = 0, which is zero: s'(0) = 0), kg*m^2
    reflected_max : the followers' radial motion reflected to q, N m_f s'(q)^2 with m_f the roller and a third of
        the spring (Rayleigh), its largest over the stroke (0 at q = 0), kg*m^2
    roller_spin : the rollers' spin as they roll on the cam reflected to q, N m_r rho_c^2 / 4 (rho_c the cam
        surface's radius at q = 0; a solid roller), kg*m^2: not counted (:data:`NOT_COUNTED`)
    """

    cam_mass: float
    cam_inertia: float
    roller_mass: float
    spring_mass: float
    followers_inertia: float
    J2_added: float
    J2_held: float
    reflected_max: float
    roller_spin: float

    #: How the parts enter the two-inertia model, in words.
    RULE = (
        "lumped by rows of the parts' inertia matrix at q = 0, as the springs' assemblies (synth.model.assembly): "
        "J2 += the followers' rollers and springs about the LSM axis (their guides on the output frame with the reel, "
        "theta2); the cam disc turns with the input shaft (theta1): it is part of the LSM input terminal J_in of "
        "Eq. 44, which [dynamics] J1 holds as the file gives it (reported as cam_inertia, not added); a term in q' "
        "alone (the followers' radial motion m_f s'(q)^2, zero at q = 0) adds nothing to either row "
        "(M11 + M12 = M22 + M12 = 0)"
    )
    #: What is not counted (the sheet says so).
    NOT_COUNTED = (
        "not counted: the follower carriers, roller axles and bearings and the guides (not designed here; add their "
        "inertia about the LSM axis to [dynamics] J2), a shaft bore (it lessens the cam's) and the rollers' spin as "
        "they roll on the cam (roller_spin, a term in q' alone as the radial motion)"
    )

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.update(rule=self.RULE, not_counted=self.NOT_COUNTED, density=STEEL_DENSITY)
        return out


def section(shape: Outline) -> tuple:
    """(area, polar second moment about the shaft's axis) of the closed outline, the lobes' surface points and the
    dwell arcs (polygon formulas), m^2, m^4."""
    xs, ys = [], []
    for lobe, arc in zip(shape.lobes, shape.arcs):
        xs.append(lobe["cam_x"])
        ys.append(lobe["cam_y"])
        t = np.linspace(arc["start_angle"], arc["end_angle"], ARC_POINTS)[1:-1]
        xs.append(arc["radius"] * np.cos(t))
        ys.append(arc["radius"] * np.sin(t))
    x, y = np.concatenate(xs), np.concatenate(ys)
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * float(np.sum(cross))
    polar = float(np.sum(cross * (x * x + x * x1 + x1 * x1 + y * y + y * y1 + y1 * y1))) / 12
    return area, polar


def cam_disc(design: cam_model.CamDesign, shape: Outline) -> tuple:
    """(mass, polar inertia about the axis) of the cam disc: its outline x the roller's width, steel, kg, kg*m^2."""
    area, polar = section(shape)
    b = float(design.roller_width)
    return STEEL_DENSITY * b * area, STEEL_DENSITY * b * polar


def cam_inertia(design: cam_model.CamDesign, shape: Outline, spring: SpringDesign) -> CamInertia:
    """The moving parts of a realised cam (:class:`CamInertia`) with its follower spring."""
    b, r_r, n = float(design.roller_width), float(design.roller_radius), int(design.followers)
    cam_mass, cam_polar = cam_disc(design, shape)
    q = grid_stroke(design)
    _, ds, _ = (_column(v) for v in cam_model.lift_at(design, q))
    rho0 = float(_column(cam_model.pitch_radius(design, [0.0]))[0])
    x0 = float(_column(cam_model.compression(design, [0.0]))[0])
    m_r = STEEL_DENSITY * math.pi * r_r * r_r * b
    m_s = float(spring.mass)
    a, length = rho0 + r_r, spring.free_length - x0  # the spring from the roller outward, installed at q = 0
    roller = m_r * (rho0 * rho0 + r_r * r_r / 2)
    coil = m_s * (
        a * a + a * length + length * length / 3 + assembly.coil_spread(spring.wire_diameter, spring.mean_diameter)
    )
    followers = n * (roller + coil)
    return CamInertia(
        cam_mass=cam_mass,
        cam_inertia=cam_polar,
        roller_mass=m_r,
        spring_mass=m_s,
        followers_inertia=followers,
        J2_added=followers,
        J2_held=followers,
        reflected_max=float(n * (m_r + m_s / 3) * np.max(ds * ds)),
        roller_spin=n * m_r * (rho0 - r_r) ** 2 / 4,
    )


def grid_stroke(design: cam_model.CamDesign) -> np.ndarray:
    """The dense grid over 0..q_H (the profile is even), rad."""
    return np.linspace(0.0, float(design.stroke), DENSE_POINTS)


def with_cam_inertia(dynamics, inertia: CamInertia):
    """``[dynamics]`` with the followers in J2 (:attr:`CamInertia.RULE`): a share the file already holds
    (``J2_assemblies``: a buildable file exported again) replaced, not added twice, as the springs'
    (:func:`synth.manufacture.hinges.with_inertia`)."""
    return dataclasses.replace(
        dynamics, J2=dynamics.J2 - dynamics.J2_assemblies + inertia.J2_added, J2_assemblies=inertia.J2_added
    )


# -- the follower spring -------------------------------------------------------------------------------------
def with_knots(design: cam_model.CamDesign) -> tuple:
    """The design with its profile as knot values: a closed-form profile (it depends on k_f and c0 itself) as
    the spline through the fewest knots of it of :data:`CLOSED_FORM_KNOTS` within :data:`KNOT_TOLERANCE` of it
    on the dense grid (else the most); and that spline's largest deviation from the closed form, m (0 for a
    spline)."""
    if not isinstance(design.lift, str):
        return design, 0.0
    q = np.linspace(0.0, float(design.stroke), DENSE_POINTS)
    exact = _column(cam_model.lift_at(design, q)[0])
    for n in CLOSED_FORM_KNOTS:
        lift = cam_model.closed_form_lift(
            float(design.T_prime),
            int(design.followers),
            float(design.follower_rate),
            float(design.follower_preload),
            float(design.stroke),
            cam_model.knots(n) * float(design.stroke),
        )
        out = design.replace(lift=tuple(float(v) for v in lift))
        deviation = float(np.max(np.abs(_column(cam_model.lift_at(out, q)[0]) - exact)))
        if deviation <= KNOT_TOLERANCE:
            break
    return out, deviation


def _column(x) -> np.ndarray:
    return np.asarray(ca.evalf(ca.DM(x)), float).ravel()


@dataclass(frozen=True)
class Terms:
    """What the realisation of a fixed profile with another spring needs, from the model once (SI): the lift s
    over the stroke (the compression is x = c0 + s, :func:`synth.model.cam.compression`) and K_ACFS's terms at
    q = 0 and over the control window. K = [T' + N k (s'^2 + (c0 + s) s'')] / R is affine in k and in k c0:
    K = base + k (u + c0 v), the three terms from :func:`synth.model.cam.stiffness` at k = 0, at (k_f, 0) and at
    (k_f, 1 mm).

    Attributes
    ----------
    q : the stroke's dense grid, rad;  lift : s at ``q``, m
    base, u, v : K's terms at q = 0 (first) and over the window, N/rad, 1/m, 1/m^2
    target : the given design's K_ACFS(0), N/rad;  limit : requirements.min_stiffness, N/rad (None: none)
    """

    q: np.ndarray = field(repr=False)
    lift: np.ndarray = field(repr=False)
    base: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    target: float
    limit: float | None

    @classmethod
    def of(cls, problem: CamProblem, given: cam_model.CamDesign) -> Terms:
        stroke = float(given.stroke)
        q = np.linspace(-stroke, stroke, DENSE_POINTS)
        lift = _column(cam_model.compression(given.replace(follower_preload=0.0), q))
        at = np.concatenate([[0.0], grid(problem, "window", DENSE_POINTS)])
        h, k_f = 1e-3, float(given.follower_rate)
        base = _column(cam_model.stiffness(given.replace(follower_rate=0.0, follower_preload=0.0), at))
        at0 = _column(cam_model.stiffness(given.replace(follower_preload=0.0), at))
        at_h = _column(cam_model.stiffness(given.replace(follower_preload=h), at))
        target = float(_column(cam_model.stiffness(given, [0.0]))[0])
        return cls(q, lift, base, (at0 - base) / k_f, (at_h - at0) / (k_f * h), target, CAM["stability"].limit(problem))

    def preload(self, rate: float, fallback: float) -> float:
        """The preload c0 with which a spring of ``rate`` keeps the given K_ACFS(0), raised where needed to meet
        ``requirements.min_stiffness`` over the control window (``fallback`` where K does not depend on c0), m."""
        base, u, v = self.base, self.u, self.v
        c0 = (self.target - base[0] - rate * u[0]) / (rate * v[0]) if v[0] != 0 else fallback
        if self.limit is None:
            return float(c0)
        slope, need = rate * v[1:], self.limit - base[1:] - rate * u[1:]  # slope c0 >= need over the window
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = need / slope
        lo = np.max(bound[slope > 0], initial=-math.inf)
        hi = np.min(bound[slope < 0], initial=math.inf)
        return float(np.clip(c0, lo, hi)) if lo <= hi else float(c0)


def preload_for(problem: CamProblem, given: cam_model.CamDesign, rate: float) -> float:
    """The preload c0 with which the cam (its profile as given) and a follower spring of ``rate`` keep the given
    design's K_ACFS(0), raised where needed to meet ``requirements.min_stiffness`` over the control window, m
    (:class:`Terms`)."""
    return Terms.of(problem, given).preload(rate, float(given.follower_preload))


def service_of(spring: SpringDesign, compression: np.ndarray) -> SpringService:
    """The follower spring's loads and lengths at its compressions x over the stroke, SI."""
    forces = spring.rate * compression
    f_max = float(forces.max())
    return SpringService(
        force_min=float(forces.min()),
        force_max=f_max,
        length_min=float(spring.free_length - compression.max()),
        length_max=float(spring.free_length - compression.min()),
        deflection_max=float(compression.max()),
        corrected_stress_max=float(en13906.corrected_stress(f_max, spring.wire_diameter, spring.mean_diameter)),
        shear_stress_max=float(en13906.shear_stress(f_max, spring.wire_diameter, spring.mean_diameter)),
    )


def least_working_length(spring: SpringDesign, cyclic: bool) -> float:
    """L_n of the spring: L_c,max + S_a, the dynamic sum of gaps under a cyclic ``[duty]`` (EN 13906-1), m."""
    return spring.least_working_length_dynamic if cyclic else spring.least_working_length


def spring_own_checks(spring: SpringDesign, service: SpringService, cyclic: bool) -> tuple:
    """The follower spring's checks as a part: those of the LSM's spring (index, coils, pitch, corrected stress,
    buckling; no neighbours), the least working length, and the block stress under a cyclic ``[duty]``."""
    limit = least_working_length(spring, cyclic)
    checks = part_checks(spring, service) + (
        Check(
            "follower_least_working_length",
            service.length_min,
            limit,
            ">=",
            "m",
            "EN 13906-1",
            "the follower spring's shortest length over the stroke >= L_n = L_c,max + "
            + ("1.5 S_a (cyclic [duty])" if cyclic else "S_a"),
        ),
    )
    return checks + ((block_check(spring),) if cyclic else ())


@dataclass(frozen=True)
class Candidate:
    """A follower spring realised in the cam: the spring (its free length chosen), the realised design, its
    service, its own checks and, when realised in full, the realised cam's evaluation (every cam requirement
    re-checked with the spring's F_max as ``cam.follower_max_load``)."""

    spring: SpringDesign
    design: cam_model.CamDesign
    service: SpringService
    spring_checks: tuple
    evaluation: cam_opt.CamSolution | None = None

    @property
    def checks(self) -> tuple:
        return (tuple(self.evaluation.checks) if self.evaluation is not None else ()) + tuple(self.spring_checks)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_json(self) -> dict:
        return {
            "spring": self.spring.label(),
            "rate": self.spring.rate,
            "free_length": self.spring.free_length,
            "follower_preload": float(self.design.follower_preload),
            "index": self.spring.index,
            "mass": self.spring.mass,
            "max_working_load": self.service.force_max,
            "realised_in_full": self.evaluation is not None,
            "passed": self.passed,
            "failed_checks": [c.name for c in self.checks if not c.passed],
        }


def cam_problem_with(problem: CamProblem, spring: SpringDesign) -> CamProblem:
    """The problem with the spring's F_max as ``cam.follower_max_load`` (the load window then holds)."""
    return problem.replace(cam=dataclasses.replace(problem.cam, follower_max_load=float(spring.max_load)))


def choose_spring(
    problem: CamProblem, given: cam_model.CamDesign, material: str, wire_series=stock.WIRE_DIAMETERS
) -> tuple:
    """The follower spring and the realised cam (module docstring); ``given`` with its profile as knot values
    (:func:`with_knots`).

    Returns
    -------
    (best, candidates, source) : the chosen :class:`Candidate`, every candidate realised in full (ranked) and
        where the springs come from

    Raises
    ------
    ExportInfeasible
        When no spring of the series passes its own checks and the load window in the cam: what fails most
        often and what spring would.
    """
    wire = SPRING_WIRES[material]
    cyclic = is_cyclic(problem.base)
    terms = Terms.of(problem, given)
    low, high = problem.cam.follower_load_window
    pool = wire_series_candidates(wire, float(given.follower_rate), 1.0, wire_series)  # L0 chosen below
    source = f"{wire.name} wire ({stock.WIRE_SOURCE})"
    trials: list = []
    failing: dict = {}
    for sp in pool:
        c0 = terms.preload(sp.rate, float(given.follower_preload))
        x = c0 + terms.lift
        free = math.ceil((least_working_length(sp, cyclic) + float(x.max())) / LENGTH_STEP - 1e-9) * LENGTH_STEP
        sp = dataclasses.replace(sp, free_length=free)
        service = service_of(sp, x)
        own = spring_own_checks(sp, service, cyclic)
        bad = [c.name for c in own if not c.passed]
        held = problem.replace(cam=dataclasses.replace(problem.cam, follower_max_load=sp.max_load))
        if not (
            CAM["follower_load_min"].passes(held, service.force_min)
            and CAM["follower_load_max"].passes(held, service.force_max)
        ):  # the registry's window, with this spring's F_max
            bad.append("follower_load_window")
        for name in bad:
            failing[name] = failing.get(name, 0) + 1
        if not bad:
            trials.append(Candidate(sp, given.replace(follower_rate=sp.rate, follower_preload=c0), service, own))
    if not trials:
        most = ", ".join(f"{k} ({v} of {len(pool)})" for k, v in sorted(failing.items(), key=lambda kv: -kv[1])[:3])
        f = float(given.follower_rate) * (float(given.follower_preload) + terms.lift)
        raise ExportInfeasible(
            f"{problem.path}: no follower spring of {source} for k_f = {fmt(given.follower_rate, 'N/m')}: "
            f"{len(pool)} candidates, most often failed: {most or 'none'}; a spring that would: F_max from "
            f"{fmt(f.max() / high, 'N')} to {fmt(f.min() / low if low > 0 else math.inf, 'N')} (the working loads "
            f"{fmt(f.min(), 'N')} to {fmt(f.max(), 'N')} within cam.follower_load_window), a deflection of "
            f"{fmt(f.max() / float(given.follower_rate), 'm')} without buckling (or a guide rod); or another "
            "material=..., or a design of another cam.follower_rate"
        )
    trials.sort(key=lambda c: rank_key(c.spring, cyclic))
    realised = [
        dataclasses.replace(c, evaluation=cam_opt.evaluate(cam_problem_with(problem, c.spring), c.design))
        for c in trials[:KEEP]
    ]
    realised.sort(key=lambda c: (not c.passed, *rank_key(c.spring, cyclic)))
    return realised[0], tuple(realised), source


# -- the export --------------------------------------------------------------------------------------------
def problem_of(source) -> CamProblem | None:
    """The cam problem to export of a CamSolution (its design) or a CamProblem; None for anything else."""
    if isinstance(source, cam_opt.CamSolution):
        return source.problem.replace(design=source.design)
    return source if isinstance(source, CamProblem) else None


@dataclass(frozen=True, repr=False)
class CamExport(ResultMixin):
    """What the cam's ``export`` made (the files are written by :func:`synth.outputs.write_export`).

    Attributes
    ----------
    sheet : the JSON sheet (dict, SI)
    problem : the CamProblem;  given : the design exported;  design : the realised design (the spring's rate,
        the preload re-adjusted, the profile as cut)
    spring : the follower spring (:class:`~synth.manufacture.springs.SpringDesign`);  service : its working state
    checks : every check of the sheet;  evaluation : the realised cam's evaluation (a CamSolution)
    outline : the :class:`Outline`;  files : name -> path written;  folder : where, or None
    """

    sheet: dict
    problem: CamProblem
    given: cam_model.CamDesign
    design: cam_model.CamDesign
    spring: SpringDesign
    service: SpringService
    checks: tuple
    evaluation: cam_opt.CamSolution
    outline: Outline
    files: dict = field(default_factory=dict)
    folder: Path | None = None

    @property
    def passed(self) -> bool:
        """Every check passes (the sheet's ``verdict``)."""
        return bool(self.sheet["verdict"]["passed"])

    def summary(self) -> str:
        """One line: "all checks pass", or what fails."""
        v = self.sheet["verdict"]
        return "all checks pass" if v["passed"] else "FAILED: " + "; ".join(v["reasons"])

    def __repr__(self) -> str:
        failed = [c.name for c in self.checks if not c.passed]
        return (
            f"<CamExport {self.problem.name}: {'passed' if not failed else 'FAILED ' + ', '.join(failed)}; "
            f"{self.problem.cam.followers} lobes, follower spring {self.spring.label()}; {len(self.files)} files>"
        )

    def _summary(self) -> tuple:
        m = self.evaluation.metrics
        figures = [
            ("follower spring", f"{self.spring.label()}, k {fmt(self.spring.rate, 'N/m', 4)}"),
            ("preload c0", fmt(self.design.follower_preload, "m", 4)),
            ("max force error", fmt(m["max_force_error"], "N", 4)),
            ("cam radius", f"{fmt(self.outline.radius_min, 'm', 4)} to {fmt(self.outline.radius_max, 'm', 4)}"),
            ("files", ", ".join(sorted(self.files)) or "none written"),
        ]
        failing = [(c.name, c.describe()) for c in self.checks if not c.passed]
        status = "passed" if self.passed else "FAILED"
        return f"CamExport {self.problem.name}", status, self.passed, figures, failing

    @json_result
    def to_json(self) -> dict:
        """The sheet as JSON (what ``sheet.json`` holds), the files written and their folder."""
        return {
            **self.sheet,
            "files": {k: str(v) for k, v in self.files.items()},
            "folder": None if self.folder is None else str(self.folder),
        }

    def to_pandas(self, what: str = "checks"):
        """``"checks"``: every check, one row each; ``"profile"``: cam_profile.csv's rows; SI."""
        import pandas as pd  # lazy: pandas (start-up time)

        return pick_frame(
            what,
            {
                "checks": lambda: pd.DataFrame([c.to_json() for c in self.checks]).set_index("name"),
                "profile": lambda: pd.DataFrame(profile_rows(self.outline)),
            },
        )

    def plot(self) -> dict:
        """``{"cam": figure}``: the realised cam's force error and outline (:func:`synth.plots.cam_figure`)."""
        from synth.plots import cam_figure  # lazy: matplotlib (start-up time)

        return {"cam": cam_figure(self.evaluation)}

    def report(self) -> str:
        """The cam, the follower spring, the realisation and the checks, in engineering units."""
        s, o, sp = self.sheet, self.sheet["outline"], self.sheet["follower_spring"]
        m, g = s["performance"]["realised"], s["performance"]["given"]
        lines = [
            f"synth export: {self.problem.name} (the cam LSM, {self.problem.cam.followers} lobes; the given design "
            "realised with the follower spring, the preload re-adjusted)",
            f"follower spring ({self.problem.cam.followers} off): {self.spring.label()}, k {fmt(sp['rate'], 'N/m')} "
            f"(given k_f {fmt(s['cam']['follower_rate_given'], 'N/m')}), F_max {fmt(sp['max_load'], 'N')}, working "
            f"loads {fmt(sp['working_load_min'], 'N')} to {fmt(sp['max_working_load'], 'N')}",
            f"preload c0 {fmt(s['cam']['follower_preload'], 'm')} (given {fmt(s['cam']['follower_preload_given'], 'm')}"
            f"): installed length at q = 0 {fmt(sp['installed_length_at_zero'], 'm')}, the force there "
            f"{fmt(sp['force_at_zero'], 'N')}",
            f"outline: radius {fmt(o['radius_min'], 'm')} to {fmt(o['radius_max'], 'm')}, dwell arcs at "
            f"{fmt(o['dwell_arcs'][0]['radius'], 'm')}, corner at the joins {fmt(o['join_slope_change'], 'rad')}, "
            f"chords within {fmt(o['chord_deviation'], 'm')} of the surface",
            f"max force error: given {fmt(g['max_force_error'], 'N')}, realised {fmt(m['max_force_error'], 'N')}; "
            f"K_ACFS(0) given {fmt(g['stiffness_at_zero'], 'N/rad')}, realised {fmt(m['stiffness_at_zero'], 'N/rad')}",
            "",
            "Checks",
            md_table(["check", "value", "limit", "margin", "result"], [c.cells() for c in self.checks]),
            "",
            "Result: " + self.summary(),
        ]
        if self.folder is not None:
            lines.append(f"written to {self.folder}/ ({', '.join(sorted(self.files))})")
        return "\n".join(lines)


def export(problem: CamProblem, material: str | None = None, wire_series=stock.WIRE_DIAMETERS) -> CamExport:
    """The cam made for manufacture (module docstring): outline, follower spring, realised design and sheet.

    Raises
    ------
    ProblemError
        When the problem has no cam design, or its lobes leave no room between them.
    ExportInfeasible
        When no follower spring of the wire series passes its own checks.
    """
    if problem.design is None:
        raise ProblemError(
            problem.path,
            "cam.base_radius",
            "a cam design in [cam] to export (a hand design, or the solution.json of synth solve)",
            "nothing",
        )
    given = problem.design
    material, wire_note = preferred_wire(problem.base, material, DEFAULT_MATERIAL)  # DH for a cyclic [duty]
    knotted, knot_deviation = with_knots(given)
    try:
        shape = outline(knotted)
    except ValueError as err:
        raise ProblemError(
            problem.path, "cam.followers", "lobes with room for the dwell arcs between them", str(err)
        ) from None
    base, cap_notes = without_caps(problem.base)  # epsilon caps shape an optimum; the given design is realised
    checked = problem.replace(base=base)
    if knotted is not given:  # the spline of the closed form: as many knots as it has
        checked = checked.replace(cam=dataclasses.replace(checked.cam, profile_points=len(knotted.lift)))
    best, candidates, source = choose_spring(checked, knotted, material, wire_series)
    assert best.evaluation is not None  # realised in full
    realised_problem, evaluation = best.evaluation.problem, best.evaluation
    given_evaluation = cam_opt.evaluate(problem, given)
    inertia = cam_inertia(best.design, shape, best.spring)
    if problem.dynamics is not None:  # J1, J2 with the cam's moving parts (buildable.json carries them)
        used = with_cam_inertia(problem.dynamics, inertia)
        realised_problem = realised_problem.replace(dynamics=used)
    checks = tuple(evaluation.checks) + tuple(best.spring_checks)
    notes = [f"follower spring from {source}: {len(candidates)} realised in the cam in full"]
    notes += [n.replace(": export redesign=True keeps them", "") for n in cap_notes]  # no redesign of a cam yet
    if wire_note:
        notes.append(wire_note)
    if knotted is not given:
        notes.append(
            f"the closed-form profile is cut as the spline through {len(knotted.lift)} knots of it (largest "
            f"deviation {fmt(knot_deviation, 'm')} over the stroke): the closed form depends on k_f and c0, which "
            "the realised spring changes"
        )
    notes += [
        "the follower never touches the dwell arcs between the lobes: limit the stroke to +-q_H by end stops; the "
        "outline's slope changes where a lobe meets its arc (outline.join_slope_change)",
        "set the preload on assembly by the installed length (shim) at q = 0: follower_spring."
        "installed_length_at_zero, or the follower force there, follower_spring.force_at_zero",
        "no shaft bore is drawn: bore, key or clamp to the LSM shaft",
        "closed loop not verified by export: synth verify buildable.json verifies it, its [dynamics] J2 with the "
        "followers (inertia.J2_used); the cam disc's inertia (inertia.cam_inertia) belongs to the LSM input terminal "
        "J_in that [dynamics] J1 holds"
        if problem.dynamics is not None
        else "closed loop not verified: the problem has no [dynamics]",
        CamInertia.NOT_COUNTED,
        NOT_YET,
    ]
    sheet = make_sheet(
        realised_problem,
        problem,
        given,
        best,
        candidates,
        evaluation,
        given_evaluation,
        shape,
        checks,
        notes,
        inertia=inertia,
    )
    return CamExport(sheet, realised_problem, given, best.design, best.spring, best.service, checks, evaluation, shape)


# -- the sheet -----------------------------------------------------------------------------------------------
def _contact_source(spec) -> str:
    source = spec.source
    return source if "(check)" in source else f"{source}; E and nu of {spec.material} (check)"


def make_sheet(
    problem: CamProblem,
    original: CamProblem,
    given: cam_model.CamDesign,
    best: Candidate,
    candidates: tuple,
    evaluation,
    given_evaluation,
    shape: Outline,
    checks: tuple,
    notes: list,
    now: datetime.datetime | None = None,
    inertia: CamInertia | None = None,
) -> dict:
    """The cam's parameter sheet (JSON-able, SI): header, torsion bar, cam, outline, follower spring, parts,
    materials, the moving parts' inertia (``inertia``: with ``[dynamics]`` the J1 and J2 of the file and those
    used, the problem's own with them), performance against the given design, checks, verdict, notes."""
    design, spring, service = best.design, best.spring, best.service
    spec, req = problem.cam, problem.requirements
    now = now or datetime.datetime.now(datetime.UTC)
    src = Path(original.path)
    d = design.to_dict()
    material = CONTACT_MATERIALS[spec.material]
    cyclic = is_cyclic(problem.base)
    x0 = float(_column(cam_model.compression(design, [0.0]))[0])  # at q = 0: the assembly position
    follower = {
        "count": spec.followers,
        **spring_section(spring, service),
        **sheet_keys(spring, problem.base),
        "least_working_length": least_working_length(spring, cyclic),
        "installed_length_base_circle": spring.free_length - float(design.follower_preload),
        "preload_force": spring.rate * float(design.follower_preload),
        "installed_length_at_zero": spring.free_length - x0,
        "force_at_zero": spring.rate * x0,
        "rate_tolerance_source": "drawing requirement (+-5 %): the preload is re-adjusted on assembly",
        "free_length_tolerance_source": "EN 15800 (the installed length is set on assembly)",
    }
    tb = problem.torsion_bar
    shear = next((c for c in checks if c.name == "shear_stress"), None)
    failed = [c for c in checks if not c.passed]
    prior = file_content(original).get("solution", {})
    moving = None if inertia is None else inertia.to_json()
    if moving is not None and problem.dynamics is not None:
        file_dynamics = original.dynamics
        moving.update(
            J1_file=file_dynamics.J1,
            J2_file=file_dynamics.J2,
            J2_used=problem.dynamics.J2,
        )
    return {
        "kind": "synth parameter sheet",
        "mechanism": "cam",
        "sheet": {
            "problem": problem.name,
            "title": problem.title,
            "date": now.isoformat(timespec="seconds"),
            "tool": "synth",
            "tool_version": synth.__version__,
            "problem_file": str(src.resolve()),
            "problem_sha256": sha256(src),
            "source_problem_file": prior.get("source") if isinstance(prior, dict) else None,
            "units": "SI: m, rad, N, N/m, N*m/rad, N/rad, Pa, J, kg, Hz (sheet.md: mm, deg, N, N/mm, N*m/deg, N/deg, "
            "MPa; cam.dxf: mm)",
        },
        "design": {k: d[k] for k in ("T_prime", "q_st", "d", "L_tor", "R")},
        "torsion_bar": {
            "material": tb.material,
            "diameter": d["d"],
            "length": d["L_tor"],
            "rate": d["T_prime"],
            "shear_modulus": tb.shear_modulus,
            "allowable_shear_stress": tb.allowable_shear_stress,
            "max_shear_stress": None if shear is None else shear.value,
            "source": tb.source,
            "heat_treatment": HEAT_TREATMENT.get(tb.material or "", "per the material's datasheet (check)"),
            "note": "ground to the given diameter (a stock diameter would change T', which the profile cancels); "
            "L_tor is the effective length between the clamps",
        },
        "cam": {
            "followers": spec.followers,
            "base_radius": d["base_radius"],
            "roller_radius": d["roller_radius"],
            "roller_width": d["roller_width"],
            "follower_rate": d["follower_rate"],
            "follower_rate_given": float(given.follower_rate),
            "follower_preload": d["follower_preload"],
            "follower_preload_given": float(given.follower_preload),
            "stroke": float(req.stroke),
            "knots": {
                "angle": [float(u * req.stroke) for u in cam_model.knots(len(d["lift"]))],
                "lift": d["lift"],
            },
            "profile_given": given.lift if isinstance(given.lift, str) else "spline",
            "material": spec.material,
            "youngs_modulus": material["E"],
            "poisson_ratio": material["nu"],
            "contact_modulus": spec.contact_modulus,
            "contact_stress_max": spec.contact_stress_max,
            "contact_source": _contact_source(spec),
            "pressure_angle_max": spec.pressure_angle_max,
            "min_radius": spec.min_radius,
            "follower_max_load": spec.follower_max_load,
            "follower_load_window": list(spec.follower_load_window),
        },
        "outline": {
            "points_per_lobe": len(shape.lobes[0]["angle"]),
            "lobes": len(shape.lobes),
            "order": "counter-clockwise in the cam's frame: lobe 1 (centred on +x) from q = +q_H to -q_H, its dwell "
            "arc, lobe 2, ...; at q = 0 follower k sits on lobe k's axis, at 2 pi (k - 1) / N",
            "radius_min": shape.radius_min,
            "radius_max": shape.radius_max,
            "dwell_arcs": [dict(a) for a in shape.arcs],
            "join_slope_change": shape.join_slope_change,
            "chord_deviation": shape.chord_deviation,
            "note": "the follower never touches the dwell arcs; the outline's slope changes at the joins "
            "(join_slope_change): no roller runs there",
            "files": {"drawing": "cam.dxf", "table": "cam_profile.csv"},
            "dxf_layers": {k: v[2] for k, v in LAYERS.items()},
            "dxf_units": "mm ($INSUNITS 4), DXF R2010",
        },
        "follower_spring": follower,
        "inertia": moving,
        "spring_selection": [{"rank": i + 1, **c.to_json()} for i, c in enumerate(candidates)],
        "spring_ranking": RANK_RULE,
        "parts": [
            {
                "item": 1,
                "part": "cam",
                "quantity": 1,
                "description": f"{spec.followers}-lobe cam, {spec.material}, "
                f"outline cam.dxf, width at least the roller's {fmt(d['roller_width'], 'm')}",
            },
            {
                "item": 2,
                "part": "roller follower",
                "quantity": spec.followers,
                "description": f"roller "
                f"{fmt(2 * d['roller_radius'], 'm')} diameter x {fmt(d['roller_width'], 'm')}, {spec.material}, "
                "radially guided",
            },
            {
                "item": 3,
                "part": "follower spring",
                "quantity": spec.followers,
                "description": spring.label() + f", {spring.material.name}, ends closed and ground",
            },
            {
                "item": 4,
                "part": "torsion bar",
                "quantity": 1,
                "description": f"d {fmt(d['d'], 'm')} x L_tor {fmt(d['L_tor'], 'm')}, {tb.material or 'problem file'}",
            },
        ],
        "materials": [
            {
                "part": "cam and rollers",
                "name": spec.material,
                "youngs_modulus": material["E"],
                "poisson_ratio": material["nu"],
                "allowable_contact_stress": spec.contact_stress_max,
                "source": _contact_source(spec),
                "check": True,
            },
            {
                "part": "follower springs",
                "name": spring.material.name,
                "shear_modulus": spring.material.shear_modulus,
                "tensile_strength": spring.tensile_strength,
                "allowable_stress": spring.allowable_stress,
                "source": spring.material.source,
                "check": "(check)" in spring.material.source,
            },
            {
                "part": "torsion bar",
                "name": tb.material or "problem file",
                "shear_modulus": tb.shear_modulus,
                "allowable_shear_stress": tb.allowable_shear_stress,
                "source": tb.source,
                "check": "(check)" in tb.source,
            },
        ],
        "performance": {
            "realised": dict(evaluation.metrics),
            "given": dict(given_evaluation.metrics),
        },
        "checks": [c.to_json() for c in checks],
        "verdict": {
            "passed": not failed,
            "rule": VERDICT_RULE,
            "failed_checks": [c.name for c in failed],
            "reasons": [c.describe() for c in failed],
        },
        "notes": list(notes),
    }


def _f(value, unit: str, digits: int = 5) -> str:
    return "-" if value is None else fmt(value, unit, digits)


def markdown(sheet: dict) -> str:
    """sheet.md of the cam: the sheet in engineering units (the LSM's sheet's format)."""
    s, c, o, tb = sheet["sheet"], sheet["cam"], sheet["outline"], sheet["torsion_bar"]
    v, perf = sheet["verdict"], sheet["performance"]
    lines = [
        f"# Parameter sheet: {s['problem']} (cam LSM)",
        "",
        md_line(s.get("title", "")),
        "",
        f"- date: {s['date']}",
        f"- tool: {s['tool']} {s['tool_version']}",
        f"- problem file: `{s['problem_file']}` (SHA-256 `{s['problem_sha256']}`)",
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
        md_table(
            ["item", "part", "qty", "description"],
            [[p["item"], p["part"], p["quantity"], p["description"]] for p in sheet["parts"]],
        ),
        "",
        "## Materials (values and sources; (check) marks values to confirm before relying on them)",
        "",
        md_table(
            ["part", "material", "E or G", "allowable", "source"],
            [
                [
                    m["part"],
                    m["name"],
                    _f(m.get("youngs_modulus", m.get("shear_modulus")), "Pa"),
                    _f(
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
        md_table(
            ["quantity", "value"],
            [
                ["followers (lobes), evenly spaced", str(c["followers"])],
                ["base radius R_b", _f(c["base_radius"], "m")],
                ["roller radius r_r", _f(c["roller_radius"], "m")],
                ["roller width b", _f(c["roller_width"], "m")],
                ["half stroke q_H", _f(c["stroke"], "rad")],
                ["follower rate (the spring's)", _f(c["follower_rate"], "N/m")],
                ["follower rate of the given design k_f", _f(c["follower_rate_given"], "N/m")],
                ["follower preload c0 (re-adjusted)", _f(c["follower_preload"], "m")],
                ["follower preload of the given design", _f(c["follower_preload_given"], "m")],
                ["profile given", c["profile_given"]],
                ["contact material", c["material"]],
                ["allowable contact pressure", _f(c["contact_stress_max"], "Pa")],
                ["contact material's source", c["contact_source"]],
                ["largest pressure angle allowed", _f(c["pressure_angle_max"], "rad")],
                ["least cam-surface radius allowed (cutter)", _f(c["min_radius"], "m")],
            ],
        ),
        "",
        "Lift over the base circle at the spline's knots:",
        "",
        md_table(
            ["q", "lift"],
            [[_f(a, "rad"), _f(b, "m", 7)] for a, b in zip(c["knots"]["angle"], c["knots"]["lift"])],
        ),
        "",
        "## Outline (cam.dxf, cam_profile.csv)",
        "",
        md_line(o["order"]) + ".",
        "",
        md_table(
            ["quantity", "value"],
            [
                ["points per lobe", str(o["points_per_lobe"])],
                ["radius of the outline", f"{_f(o['radius_min'], 'm')} to {_f(o['radius_max'], 'm')}"],
                ["dwell arcs: radius", _f(o["dwell_arcs"][0]["radius"], "m", 7)],
                ["dwell arcs: span each", _f(o["dwell_arcs"][0]["span"], "rad")],
                ["corner at each join (slope change)", _f(o["join_slope_change"], "rad")],
                ["chords' largest deviation from the surface", _f(o["chord_deviation"], "m")],
                ["drawing", o["dxf_units"]],
            ],
        ),
        "",
        md_line(o["note"]) + ".",
        "",
        md_table(["layer", "holds"], [[k, t] for k, t in o["dxf_layers"].items()]),
        "",
        f"## Follower spring (EN 13906-1), {sheet['follower_spring']['count']} off",
        "",
        spring_table(sheet["follower_spring"]),
        "",
        f"Installed length at q = 0 (the assembly position, the roller on the lobe's crest): "
        f"{_f(sheet['follower_spring']['installed_length_at_zero'], 'm', 6)}, the force "
        f"{_f(sheet['follower_spring']['force_at_zero'], 'N')}; it would be "
        f"{_f(sheet['follower_spring']['installed_length_base_circle'], 'm', 6)} with the roller on the base circle "
        f"(the preload c0, the force {_f(sheet['follower_spring']['preload_force'], 'N')}).",
        "",
    ]
    lines += _inertia_lines(sheet.get("inertia"))
    lines += [
        "## Torsion bar",
        "",
        md_table(
            ["quantity", "value"],
            [
                ["material", tb.get("material") or "-"],
                ["diameter d", _f(tb["diameter"], "m")],
                ["effective length L_tor", _f(tb["length"], "m")],
                ["rate T'", _f(tb["rate"], "N*m/rad")],
                ["largest shear stress", _f(tb["max_shear_stress"], "Pa")],
                ["allowable shear stress", _f(tb["allowable_shear_stress"], "Pa")],
                ["source", tb.get("source", "")],
                ["heat treatment", tb["heat_treatment"]],
                ["note", tb["note"]],
            ],
        ),
        "",
        "## Predicted performance (realised against the given design)",
        "",
        md_table(
            ["metric", "given", "realised"],
            [
                [label, _f(perf["given"][k], u), _f(perf["realised"][k], u)]
                for k, u, label in (
                    ("max_force_error", "N", "max force error over the stroke"),
                    ("max_force_error_window", "N", "max force error over the control window"),
                    ("stiffness_at_zero", "N/rad", "K_ACFS(0)"),
                    ("spring_energy_max", "J", "follower springs' energy, largest"),
                    ("energy_ratio", "1", "over the ideal T' q_H^2 / 2"),
                    ("pressure_angle_max", "rad", "largest pressure angle"),
                    ("contact_stress_max", "Pa", "largest Hertz contact pressure"),
                    ("cam_radius_min", "m", "least radius of curvature of the cam surface"),
                    ("follower_force_min", "N", "follower force, least"),
                    ("follower_force_max", "N", "follower force, largest"),
                )
            ],
        ),
        "",
        "## Checks",
        "",
        md_table(
            ["check", "value", "limit", "margin", "at", "result"],
            [
                [
                    x["name"],
                    _f(x["value"], x["unit"]),
                    f"{x['sense']} {_f(x['limit'], x['unit'])}",
                    _f(x["margin"], x["unit"]),
                    _f(x["at"], "rad"),
                    "ok" if x["ok"] else "FAIL",
                ]
                for x in sheet["checks"]
            ],
        ),
        "",
        "## Follower spring candidates",
        "",
        f"Ranked: {md_line(sheet['spring_ranking'])}.",
        "",
        md_table(
            ["rank", "spring", "k", "L0", "c0", "index", "mass", "passed"],
            [
                [
                    x["rank"],
                    x["spring"],
                    _f(x["rate"], "N/m"),
                    _f(x["free_length"], "m"),
                    _f(x["follower_preload"], "m"),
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
    return "\n".join(lines)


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
    if "J2_used" in i:
        rows.append(["J2 of buildable.json / of the problem file", f"{kgcm2(i['J2_used'])} / {kgcm2(i['J2_file'])}"])
        rows.append(["J1 of the problem file (holds the cam as J_in)", f"{i['J1_file']:.6g} kg*m^2"])
    return [
        "## Moving parts in the two-inertia model",
        "",
        md_table(["quantity", "value"], rows),
        "",
        md_line(i["rule"]) + "; " + md_line(i["not_counted"]) + ".",
        "",
    ]


def buildable_file(result: CamExport) -> dict:
    """A problem file of the realised cam (``[cam]`` with the spring's rate, the re-adjusted preload, the spring's
    F_max as ``follower_max_load``; the profile as cut; ``[dynamics]`` with the J1 and J2 of the cam's moving parts,
    :class:`CamInertia`): ``synth evaluate`` reproduces the sheet's cam checks, ``synth verify`` verifies its loop."""
    problem = result.problem
    data = dict(problem.data)
    table = dict(data.get("cam", {}))
    table["follower_max_load"] = f"{float(result.spring.max_load)!r} N"
    table["profile_points"] = int(problem.cam.profile_points)
    data["cam"] = table
    if problem.dynamics is not None:  # J1 and J2 with the cam's moving parts (CamInertia)
        data["dynamics"] = problem.base.to_dict()["dynamics"]
    return cam_opt.solution_file(problem.replace(data=data), result.evaluation)


__all__ = [
    "LAYERS",
    "PROFILE_COLUMNS",
    "CamExport",
    "Outline",
    "buildable_file",
    "choose_spring",
    "drawing",
    "export",
    "markdown",
    "outline",
    "problem_of",
    "profile_rows",
]
