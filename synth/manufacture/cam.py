"""The cam LSM made for manufacture (issue 22): ``synth export`` of a cam problem with a design.

From a cam design (a hand design in ``[cam]``, or the ``solution.json`` of ``synth solve``) export makes what a
workshop needs to cut the cam and assemble the unit, writes nothing itself (:func:`synth.outputs.write_export`
writes the files) and passes only when every check passes and the built units' yield is at least ``[tolerances]
yield_min`` (:data:`VERDICT_RULE`).

**The outline** (:func:`outline`). The cam has one lobe per follower, the lobes evenly spaced (lobe k centred on
the angle 2 pi (k - 1) / N of the cam's frame, lobe 1 on +x; at q = 0 follower k sits on the axis of lobe k).
Over the stroke a lobe is the cam-surface points (the roller's contact points) of
:func:`synth.model.cam.profile`, ``points`` of them from q = +q_H to q = -q_H: counter-clockwise in the cam's
frame (the follower's angle against the cam is -q). Between lobe k's end (q = -q_H) and lobe k+1's start
(q = +q_H) the outline is what the roller leaves at its end stops: from the lobe's last contact point the roller's
own circle at the end stop (a concave **fillet** of radius r_r centred at the roller's centre there, at the pitch
radius R_b + r_r on the follower's axis: the lift is 0 at the stroke's ends) down to the roller's lowest point on
the base circle R_b, then the **dwell arc** on the base circle about the shaft to the next lobe's fillet. The
fillet turns through the pressure angle at the stroke's end; the outline is tangent-continuous at every join (the
lobe's surface normal at its last contact point runs through the roller's centre, and the fillet meets the base
circle on the follower's axis): :attr:`Outline.join_slope_change` is the measured largest change of direction,
0 to round-off. No roller cuts the outline anywhere over the stroke (:attr:`Outline.roller_clearance`, every
follower at every angle of the lobes' points against every point of the outline, the arcs sampled densely: 0 at
the contact, the check ``outline_clearance``); at the end stops the roller seats in its fillet, and beyond them it
would run onto the dwell (the base circle: no lift, no torque). The stroke is to be limited to +-q_H by end stops:
the force law holds over the lobes only. The lobes are polylines through their points; their largest deviation
from the true surface (measured at the mid-angles between the points) is :attr:`Outline.chord_deviation`.

**The drawing** (:func:`drawing`): ``cam.dxf``, DXF R2010 through ezdxf, millimetres (``$INSUNITS`` = 4), on
named layers (:data:`LAYERS`): the closed outline as one LWPOLYLINE (the lobes' points as vertices; each fillet
and dwell arc an exact arc, the bulge of the vertex it starts at: :func:`polyline`), the pitch curves (the roller
centre's path over each lobe), the base circle, the shaft's centre mark, each follower's roller at q = 0 and its
line of travel (the roller centre's radial travel over the stroke) with its centre line, and a title. No bore is
drawn: the shaft is not part of the design (bore, key or clamp: to the shaft).

**The profile table** (:func:`profile_rows`): ``cam_profile.csv``, the outline's lobe vertices in the drawing's
order (lobe 1 from q = +q_H to -q_H, then lobe 2, ...), SI and full precision: the lobe, the cam angle q at
which that point is the follower's contact, the lift, the pitch radius, the cam-surface point (x, y in the cam's
frame, its polar radius and angle) and the pitch point; the fillets and dwell arcs are in the sheet
(``outline.fillets``, ``outline.dwell_arcs``: centres, radii, angles). Over the stroke of every lobe, not the full
revolution (the arcs are no profile). The file's header names each
column with its SI unit (``lobe, angle_rad, lift_m, pitch_radius_m, cam_x_m, cam_y_m, cam_radius_m, cam_angle_rad,
pitch_x_m, pitch_y_m``: :func:`synth.optimise.cam.csv_name`); :func:`profile_rows` and ``to_pandas("profile")``
keep the bare names.

**The follower spring** (:func:`choose_spring`), designed to EN 13906-1 with the machinery of the LSM's spring
(:mod:`synth.manufacture.springs`): every spring of the wire series for the follower rate k_f
(:func:`~synth.manufacture.springs.wire_series_candidates`, the mean diameter rounded to 0.1 mm), each with the
free length L0 = L_n + x_max / w_hi rounded up to 0.5 mm (L_n the least working length, with the dynamic sum of
gaps under a cyclic ``[duty]``; x_max the largest compression over the stroke; w_hi the high end of
``cam.follower_load_window``: the shortest spring whose largest working load is within the window of its force at
L_n), its F_max the load it can carry (:func:`usable_max_load`, :data:`MAX_LOAD_RULE`: the lesser of the
stress-limited load and the force at L_n), its own checks in its working state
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

**Fatigue under** ``[duty]`` (:func:`cam_fatigue`, the sheet's ``fatigue``, as the springs' export's:
:mod:`synth.manufacture.fatigue`): the follower springs by EN 13906-1, their force k_f (c0 + s(q)) over the duty's q
history counted by rainflow (:func:`~synth.manufacture.fatigue.force_fatigue`; every follower sees the same
history, its lobe the same lift), the stress range against the permissible stroke of the wire's Goodman-type line;
the torsion bar as the springs' LSM's (:func:`~synth.manufacture.fatigue.bar_fatigue`: the same part). A check
each (``follower_spring_fatigue``, ``torsion_bar_fatigue``) fails export when the part cannot survive the duty,
naming it, its safety factor and its life; the block stress is the follower spring's own check.

**Tolerances** (:func:`tolerance_spec`, :func:`analyse_tolerances`, the sheet's ``tolerances`` and
``tolerance_analysis``; :data:`TOLERANCE_MODEL`). A seeded Monte Carlo of built units (``[tolerances]`` samples,
seed, distribution, as the springs' analysis draws them), each a design matrix column evaluated by the cam
registry's own requirements in one mapped CasADi function (:func:`evaluate_units`): the profile's form error
(:data:`PROFILE_TOLERANCE`, a drawing requirement: an even deviation of the lift, the spline through independent
draws at :data:`FORM_POINTS` control angles, added to the knots, every lobe alike), the roller's radius (h6), the
follower springs' rate (+-5 %, drawing requirement), the setting of their installed length (the preload c0,
``[tolerances] l_st``, +-0.1 mm), the bar's d (h9), L_tor (js13) and G (+-2 %), ``[tolerances]``'s bands of
``G``, ``k``, ``d``, ``L_tor`` and ``l_st`` replacing the defaults. As built, adjusted (q_st for the rated force,
c0 for the sheet's K_ACFS(0) on the unit's own K, moved into the range that meets min_stiffness over the window and
the loop's window on K(0) aimed inside by the setting tolerance, as the springs' l_st; :func:`adjusted_designs`)
and relaxed (the follower springs' relaxation until the next re-adjustment). A unit is in spec when every active
requirement passes by its own test, those of :func:`set_aside` excepted; the verdict's yield is the units in spec
adjusted and relaxed, within the adjusters' range (:func:`adjuster_range`), against ``[tolerances] yield_min``
(:func:`synth.manufacture.sheet.export_verdict`, the springs' rule). Beside: the metrics' 5-95 % bands, a first-order
worst case (:func:`worst_case`), each band's variance share and the profile study (:func:`profile_study`: the yield
and the force error at finer form tolerances: what the cam must be ground to).

Not for the cam yet: a spring catalogue, ``redesign``, a stock torsion bar (the bar is ground to the given
diameter: rounding it changes T', which the profile cancels) and the closed-loop verification within export
(``synth verify buildable.json`` does it); the sheet's notes say so.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

import synth
from synth.checks import Check
from synth.errors import ProblemError
from synth.jit import call_buffered, compiled
from synth.jit import enabled as jit_enabled
from synth.manufacture import fatigue, stock
from synth.manufacture import relaxation as relax
from synth.manufacture import tolerances as tol
from synth.manufacture.buildable import ExportInfeasible
from synth.manufacture.buildable import _without_caps as without_caps
from synth.manufacture.fatigue import FatigueResult
from synth.manufacture.sheet import HEAT_TREATMENT, criterion, export_verdict, file_content, sha256, spring_section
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
from synth.manufacture.stock import iso286_it
from synth.manufacture.tolerances import _summary as summary_stats
from synth.manufacture.tolerances import _unit_draws as unit_draws
from synth.manufacture.tolerances import failure_shares
from synth.manufacture.writers import _table as md_table
from synth.manufacture.writers import md_line, spring_table
from synth.materials import SPRING_WIRES
from synth.model import assembly, mechanism, torsion_bar
from synth.model import cam as cam_model
from synth.model import spring as en13906
from synth.optimise import cam as cam_opt
from synth.problem.cam import CAM_KEYS, CONTACT_MATERIALS, CamProblem
from synth.report import fmt
from synth.requirements import CAM, DENSE_POINTS, CamContext, Registry, grid, population_passes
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
#: Candidates realised in full (every cam requirement re-checked) after the ranking; when none of them passes, the
#: next in rank order are realised until one does, at most :data:`REALISE_MAX` in all.
KEEP = 4
REALISE_MAX = 32
#: The drawing's layers: name -> (ACI colour, linetype, what it holds).
LAYERS = {
    "CAM_OUTLINE": (
        7,
        "CONTINUOUS",
        "the cam's outline to cut: the lobes' surface points; the fillets (r_r) and the dwell arcs on the base circle "
        "as bulges (exact arcs)",
    ),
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
    "K_ACFS(0)) with every cam requirement re-checked, and when none of them passes the next in rank order until "
    f"one does (at most {REALISE_MAX}): the first whose every check passes is chosen"
)
#: The rule of the export's exit code (the sheet's ``verdict``).
VERDICT_RULE = (
    "pass (exit 0) only when every check passes (the cam's requirements re-checked on the dense grids with the "
    "chosen follower spring's rate, preload and F_max, the spring's own checks (EN 13906-1) and, under a [duty], the "
    "follower springs' and the torsion bar's fatigue) and at least [tolerances] yield_min of the built units of the "
    "tolerance analysis are in spec after the adjustment of c0 and q_st, and stay in spec through the follower "
    "springs' relaxation until the next re-adjustment (with a [duty]), as the springs' export; otherwise exit 1, "
    "naming the failing checks and the most failed criterion"
)
#: What the cam's export does not do yet (the sheet's notes).
NOT_YET = (
    "not for the cam yet: a stock torsion bar (the bar is to be ground to the given diameter: a stock diameter "
    "changes T', which the profile cancels), a spring catalogue and --redesign"
)


# -- the outline ---------------------------------------------------------------------------------------------
#: Below this sweep (rad) an arc of the outline is a point: a fillet where the lift's slope at the stroke's end is 0.
NULL_SWEEP = 1e-12
#: The cam-angle step of the one-sided differences that give a lobe's tangent at its ends (the joins), rad.
TANGENT_STEP = 1e-5


@dataclass(frozen=True)
class Outline:
    """The cam's closed outline for manufacture (module docstring), SI.

    Attributes
    ----------
    lobes : per lobe, a dict of arrays in the outline's order (q from +q_H to -q_H): ``lobe`` (1-based),
        ``angle`` (q), ``lift``, ``pitch_radius``, ``cam_x``, ``cam_y``, ``cam_radius``, ``cam_angle``,
        ``pitch_x``, ``pitch_y`` (the cam's frame, lobe k turned by 2 pi (k - 1) / N)
    arcs : per join, the dwell arc on the base circle (about the shaft) from lobe k's end fillet to lobe k+1's
        start fillet, a dict (:func:`arc_dict`): ``from_lobe``, ``to_lobe``, ``centre_x``, ``centre_y``,
        ``radius``, ``start_angle``, ``end_angle`` (about the arc's centre, in the outline's direction),
        ``sweep`` (signed: > 0 counter-clockwise), ``span`` (= sweep), ``start_x``, ``start_y``, ``end_x``,
        ``end_y``
    join_slope_change : the largest change of the outline's direction at a join (lobe to fillet, fillet to dwell
        arc and back), rad: 0 to round-off, the outline tangent-continuous
    chord_deviation : the lobes' polylines' largest distance from the true surface (at the mid-angles), m
    fillets : per join, the two fillets (lobe k's end at q = -q_H, lobe k+1's start at q = +q_H), dicts as the
        arcs' plus ``lobe``, ``at`` ("end" or "start") and ``q``: the roller's circle at the end stop (centred at
        its centre there, radius r_r, clockwise: concave), from the lobe's last contact point to the roller's
        lowest point on the base circle; empty in an outline of lobes and dwell arcs alone
    roller_clearance : the least distance of the outline (the lobes' surface points and the arcs) from a roller's
        circle over the stroke, every follower at every angle of the lobes' points, m: 0 at the contact, below 0
        where the outline cuts into a roller (None: not computed)
    """

    lobes: tuple = field(repr=False)
    arcs: tuple
    join_slope_change: float
    chord_deviation: float
    fillets: tuple = ()
    roller_clearance: float | None = None

    @property
    def radius_min(self) -> float:
        """The outline's least radius about the shaft (the lobes' points and the dwell arcs), m."""
        return float(min([np.min(lobe["cam_radius"]) for lobe in self.lobes] + [a["radius"] for a in self.arcs]))

    @property
    def radius_max(self) -> float:
        return float(max(np.max(lobe["cam_radius"]) for lobe in self.lobes))

    @property
    def fillet_radius(self) -> float | None:
        """The fillets' radius (the roller's, r_r), m; None without fillets."""
        return float(self.fillets[0][0]["radius"]) if self.fillets else None

    @property
    def fillet_angle(self) -> float | None:
        """The angle each fillet turns through at its centre, rad: the pressure angle at the stroke's end."""
        return float(abs(self.fillets[0][0]["sweep"])) if self.fillets else None

    def joins(self) -> list:
        """Per lobe k: (lobe k, the arcs from its end to lobe k+1's start in the outline's order): the end
        fillet, the dwell arc and the next lobe's start fillet (the dwell arc alone without fillets)."""
        out = []
        for k, lobe in enumerate(self.lobes):
            arc = self.arcs[k]
            out.append((lobe, (self.fillets[k][0], arc, self.fillets[k][1]) if self.fillets else (arc,)))
        return out


def _turned(x, y, phi: float) -> tuple:
    c, s = math.cos(phi), math.sin(phi)
    return c * x - s * y, s * x + c * y


def _wrapped(angle: float) -> float:
    """The angle in (-pi, pi], rad."""
    return math.atan2(math.sin(angle), math.cos(angle))


def arc_dict(centre: tuple, radius: float, start_angle: float, sweep: float, **extra) -> dict:
    """An arc of the outline: its centre, radius, start angle about its centre (in [0, 2 pi)), end angle (the start
    plus the sweep) and signed sweep (> 0 counter-clockwise), its end points, SI; ``extra`` keys added first."""
    cx, cy = float(centre[0]), float(centre[1])
    start_angle = start_angle % (2 * math.pi)  # in [0, 2 pi): the end may leave it by the sweep
    end = start_angle + sweep
    return {
        **extra,
        "centre_x": cx,
        "centre_y": cy,
        "radius": float(radius),
        "start_angle": float(start_angle),
        "end_angle": float(end),
        "sweep": float(sweep),
        "start_x": cx + radius * math.cos(start_angle),
        "start_y": cy + radius * math.sin(start_angle),
        "end_x": cx + radius * math.cos(end),
        "end_y": cy + radius * math.sin(end),
    }


def arc_points(arc: dict, n: int) -> tuple:
    """``n`` points of an arc from its start to its end (both included), (x, y) arrays, m."""
    t = np.linspace(arc["start_angle"], arc["end_angle"], n)
    cx, cy = arc.get("centre_x", 0.0), arc.get("centre_y", 0.0)
    return cx + arc["radius"] * np.cos(t), cy + arc["radius"] * np.sin(t)


def _arc_tangent(arc: dict, at_end: bool) -> np.ndarray:
    """The unit tangent of an arc in the outline's direction at its start or end."""
    t = arc["end_angle"] if at_end else arc["start_angle"]
    return math.copysign(1.0, arc["sweep"]) * np.array([-math.sin(t), math.cos(t)])


def _angle_between(u: np.ndarray, v: np.ndarray) -> float:
    return math.atan2(abs(float(u[0] * v[1] - u[1] * v[0])), float(np.dot(u, v)))


def _surface_tangent(design: cam_model.CamDesign, q: float, towards: float) -> np.ndarray:
    """The cam surface's unit tangent at the contact point of q, pointing to the contact points of q + towards
    (a one-sided second-order difference of :func:`synth.model.cam.profile`, lobe 1)."""
    p = cam_model.profile(design, [q, q + towards, q + 2 * towards])
    x, y = p["cam_x"], p["cam_y"]
    t = np.array([-3 * x[0] + 4 * x[1] - x[2], -3 * y[0] + 4 * y[1] - y[2]])
    return t / np.linalg.norm(t)


def outline_samples(shape: Outline, arc_points_each: int = 2001) -> tuple:
    """The closed outline as points in its order (x, y arrays, m): every lobe's surface points and every arc
    sampled by ``arc_points_each`` points (its ends included: a point may repeat)."""
    xs, ys = [], []
    for lobe, arcs in shape.joins():
        xs.append(lobe["cam_x"])
        ys.append(lobe["cam_y"])
        for arc in arcs:
            x, y = arc_points(arc, arc_points_each)
            xs.append(x)
            ys.append(y)
    return np.concatenate(xs), np.concatenate(ys)


def roller_clearance(design: cam_model.CamDesign, shape: Outline, arc_points_each: int = 2001) -> float:
    """The least distance of the outline's points (:func:`outline_samples`) from a roller's circle, every follower
    at every angle of the lobes' points (the contact points among them), m: 0 at the contact, < 0 where the
    outline cuts into a roller."""
    x, y = outline_samples(shape, arc_points_each)
    n = int(design.followers)
    lobe = shape.lobes[0]
    least = math.inf
    for k in range(n):
        cx, cy = _turned(lobe["pitch_x"], lobe["pitch_y"], 2 * math.pi * k / n)
        for i in range(0, len(cx), 64):  # in blocks: rows of roller centres x the outline's points
            d = np.hypot(cx[i : i + 64, None] - x[None, :], cy[i : i + 64, None] - y[None, :])
            least = min(least, float(d.min()))
    return least - float(design.roller_radius)


def outline(design: cam_model.CamDesign, points: int = POINTS) -> Outline:
    """The cam's closed outline (module docstring) of a numeric design.

    Raises
    ------
    ValueError
        When the lobes leave no room for the dwell arcs between them (they would overlap).
    """
    q_h, n = float(design.stroke), int(design.followers)
    r_r = float(design.roller_radius)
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
    span = 2 * math.pi / n - 2 * q_h  # the dwell between the rollers' lowest points at the stroke's ends
    if span <= 0 or 2 * math.pi / n - (end - start) <= 0:
        raise ValueError(
            f"{n} lobes of {math.degrees(2 * q_h):.4g} deg each (the stroke) leave no room for the dwell arcs "
            "between them"
        )
    # lobe 1's ends (lobe k's turned): the roller at the end stop, its centre at the pitch radius on the follower's
    # axis (theta = -q), the base circle R_b = rho - r_r below it (the lift is 0 there)
    rho_end, rho_start = float(prof["pitch_radius"][-1]), float(prof["pitch_radius"][0])
    c_end = np.array([prof["cam_x"][-1], prof["cam_y"][-1]])
    c_start = np.array([prof["cam_x"][0], prof["cam_y"][0]])
    arcs, fillets = [], []
    for k in range(n):
        phi, phi_next = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        theta_end, theta_start = q_h + phi, -q_h + phi_next  # the rollers' centres' angles at the end stops
        # lobe k's end: its last contact point around the roller's circle (clockwise) to the roller's lowest point
        centre = (rho_end * math.cos(theta_end), rho_end * math.sin(theta_end))
        c = _turned(c_end[0], c_end[1], phi)
        a0 = math.atan2(c[1] - centre[1], c[0] - centre[0])
        out_fillet = arc_dict(centre, r_r, a0, _wrapped(theta_end + math.pi - a0), lobe=k + 1, at="end", q=-q_h)
        dwell = arc_dict((0.0, 0.0), rho_end - r_r, theta_end, span, from_lobe=k + 1, to_lobe=(k + 1) % n + 1)
        dwell["span"] = dwell["sweep"]
        # lobe k+1's start: from the roller's lowest point around its circle (clockwise) to the first contact point
        centre = (rho_start * math.cos(theta_start), rho_start * math.sin(theta_start))
        c = _turned(c_start[0], c_start[1], phi_next)
        a1 = math.atan2(c[1] - centre[1], c[0] - centre[0])
        in_fillet = arc_dict(
            centre,
            r_r,
            theta_start + math.pi,
            _wrapped(a1 - theta_start - math.pi),
            lobe=(k + 1) % n + 1,
            at="start",
            q=q_h,
        )
        arcs.append(dwell)
        fillets.append((out_fillet, in_fillet))
    # the direction's change at the joins of lobe 1's end and lobe 2's start (every join alike by symmetry)
    fo, dwell, fi = fillets[0][0], arcs[0], fillets[0][1]
    # the lobes' tangents in the outline's order (q falling), from differences inside the stroke
    t_end = -_surface_tangent(design, -q_h, TANGENT_STEP)
    t_start = _surface_tangent(design, q_h, -TANGENT_STEP)
    t_start = np.array(_turned(t_start[0], t_start[1], 2 * math.pi / n))
    corner = max(
        _angle_between(t_end, _arc_tangent(fo, False)) if abs(fo["sweep"]) > NULL_SWEEP else 0.0,
        _angle_between(_arc_tangent(fo, True), _arc_tangent(dwell, False)),
        _angle_between(_arc_tangent(dwell, True), _arc_tangent(fi, False)),
        _angle_between(_arc_tangent(fi, True), t_start) if abs(fi["sweep"]) > NULL_SWEEP else 0.0,
    )
    # the polyline's chords against the surface at the mid-angles
    mid = cam_model.profile(design, 0.5 * (q[:-1] + q[1:]))
    a = np.stack([prof["cam_x"][:-1], prof["cam_y"][:-1]], -1)
    chord = np.stack([prof["cam_x"][1:], prof["cam_y"][1:]], -1) - a
    off = np.stack([mid["cam_x"], mid["cam_y"]], -1) - a
    cross = chord[:, 0] * off[:, 1] - chord[:, 1] * off[:, 0]
    deviation = np.abs(cross) / np.maximum(np.linalg.norm(chord, axis=1), 1e-300)
    shape = Outline(tuple(lobes), tuple(arcs), corner, float(np.max(deviation)), tuple(fillets))
    return dataclasses.replace(shape, roller_clearance=roller_clearance(design, shape))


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
def polyline(shape: Outline, scale: float = 1.0) -> list:
    """The closed outline as LWPOLYLINE vertices (x, y, bulge), lengths times ``scale``: every lobe's surface
    points, the bulge 0 between them; the lobe's last point carries its end fillet (bulge tan(sweep / 4), an
    exact arc), the fillet's end (the roller's lowest point on the base circle) the dwell arc, the dwell arc's end
    the next lobe's start fillet, which ends on that lobe's first point. An arc of no sweep is left out."""
    vertices = []
    for lobe, arcs in shape.joins():
        xs, ys = lobe["cam_x"] * scale, lobe["cam_y"] * scale
        vertices += [(float(x), float(y), 0.0) for x, y in zip(xs[:-1], ys[:-1])]
        start = (float(xs[-1]), float(ys[-1]))
        for arc in arcs:
            if abs(arc["sweep"]) <= NULL_SWEEP:
                continue
            vertices.append((*start, math.tan(arc["sweep"] / 4)))
            start = (arc["end_x"] * scale, arc["end_y"] * scale)
    return vertices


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
    msp.add_lwpolyline(polyline(shape, mm), format="xyb", close=True, dxfattribs={"layer": "CAM_OUTLINE"})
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
#: Points of each arc (fillets and dwell arcs) in the cam's section (its area and polar moment).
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
    """(area, polar second moment about the shaft's axis) of the closed outline, the lobes' surface points, the
    fillets and the dwell arcs (polygon formulas), m^2, m^4."""
    x, y = outline_samples(shape, ARC_POINTS)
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


#: How the follower spring's F_max is found (the sheet states it).
MAX_LOAD_RULE = (
    "F_max = min(F_tau, F_n) (EN 13906-1): F_tau = pi d^3 tau_zul / (8 D), the load at the allowable uncorrected "
    "stress, and F_n = k (L0 - L_n), the force at the least working length L_n (with the dynamic sum of gaps under a "
    "cyclic [duty], as the least-working-length check): the spring is never to be worked beyond L_n, so no load "
    "above F_n is usable whatever the stress allows; the load window cam.follower_load_window is taken of it"
)


def stress_max_load(spring: SpringDesign) -> float:
    """F_tau = pi d^3 tau_zul / (8 D): the load at the wire's allowable uncorrected stress, N (EN 13906-1)."""
    return float(en13906.max_load(spring.wire_diameter, spring.mean_diameter, spring.allowable_stress))


def usable_max_load(spring: SpringDesign, cyclic: bool) -> float:
    """F_max of a follower spring (:data:`MAX_LOAD_RULE`): the lesser of the stress-limited load and the force at
    the least working length, N."""
    return min(
        stress_max_load(spring), float(spring.rate * (spring.free_length - least_working_length(spring, cyclic)))
    )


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
        # the shortest spring whose largest working load is within the window of its force at L_n (F_max <= F_n)
        room = least_working_length(sp, cyclic) + float(x.max()) / high
        free = math.ceil(room / LENGTH_STEP - 1e-9) * LENGTH_STEP
        sp = dataclasses.replace(sp, free_length=free)
        sp = dataclasses.replace(sp, max_load=usable_max_load(sp, cyclic))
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
    realised: list = []
    for c in trials[:REALISE_MAX]:
        if len(realised) >= KEEP and any(r.passed for r in realised):
            break
        realised.append(
            dataclasses.replace(c, evaluation=cam_opt.evaluate(cam_problem_with(problem, c.spring), c.design))
        )
    realised.sort(key=lambda c: (not c.passed, *rank_key(c.spring, cyclic)))
    return realised[0], tuple(realised), source


# -- the follower assembly's envelope -------------------------------------------------------------------------
#: What the follower assembly's envelope models (the sheet states it).
FOLLOWER_ASSEMBLY_MODEL = (
    "each follower along its radial line, at q = 0: the roller, its centre at the pitch radius rho(0); the follower "
    "spring from the roller's outer edge rho + r_r (the carrier's seat taken as thin, as the moving parts' inertia "
    "takes it) outward over its installed length L(q) = L0 - c0 - s(q) to its seat on the housing, at rho(q) + r_r + "
    "L(q) = R_b + 2 r_r + L0 - c0 whatever q (the seat is fixed); the follower's plunger guided over cam.guide_length "
    "from cam.guide_overhang beyond the roller's centre, inside the spring's coils, so the guide ends at rho(0) + "
    "guide_overhang + guide_length; the housing needs the farther of the guide's end and the spring seat's outer "
    "corner, hypot(seat radius, D_e / 2). Not counted: the seat's, the carrier's and the cap's thickness, the guide's "
    "own diameter (add them)"
)


@dataclass(frozen=True)
class FollowerAssembly:
    """A follower's roller, spring and guide along its radial line (:data:`FOLLOWER_ASSEMBLY_MODEL`), SI.

    Attributes
    ----------
    roller_centre : rho(0), m;  roller_outer : rho(0) + r_r, the spring's inner seat, m
    installed_length : the spring's length at q = 0, m;  spring_seat : its outer seat's radius, m (fixed over the
        stroke);  spring_corner : the seat's outer corner's distance from the axis, hypot(spring_seat, D_e / 2), m
    guide_end : rho(0) + guide_overhang + guide_length, m;  outer_end : the assembly's outer end on its axis, the
        farther of the spring seat and the guide's end, m
    housing_radius_needed : the farthest point from the axis, m;  housing_radius : ``[envelope] housing_radius``
        (None: not given, not checked)
    """

    roller_centre: float
    roller_outer: float
    installed_length: float
    spring_seat: float
    spring_corner: float
    guide_end: float
    outer_end: float
    housing_radius_needed: float
    housing_radius: float | None

    @classmethod
    def of(cls, problem: CamProblem, design: cam_model.CamDesign, spring: SpringDesign) -> FollowerAssembly:
        rho0 = float(_column(cam_model.pitch_radius(design, [0.0]))[0])
        x0 = float(_column(cam_model.compression(design, [0.0]))[0])
        r_r, length = float(design.roller_radius), float(spring.free_length - x0)
        seat = rho0 + r_r + length
        corner = math.hypot(seat, spring.outer_diameter / 2)
        guide = rho0 + float(problem.cam.guide_overhang) + float(problem.cam.guide_length)
        return cls(
            roller_centre=rho0,
            roller_outer=rho0 + r_r,
            installed_length=length,
            spring_seat=seat,
            spring_corner=corner,
            guide_end=guide,
            outer_end=max(seat, guide),
            housing_radius_needed=max(corner, guide),
            housing_radius=problem.envelope.housing_radius,
        )

    def check(self) -> Check:
        """``follower_envelope``: the farthest point within ``[envelope] housing_radius``; without one the radius the
        housing needs, passing (a limit of inf)."""
        given = self.housing_radius is not None
        return Check(
            "follower_envelope",
            self.housing_radius_needed,
            math.inf if self.housing_radius is None else float(self.housing_radius),
            "<=",
            "m",
            "",
            "the follower assemblies' farthest point from the LSM axis (the spring seat's outer corner or the guide's "
            "end, sheet follower_assembly) "
            + ("inside the housing" if given else "not checked: no [envelope] housing_radius; the housing needs it"),
            key="envelope.housing_radius",
        )

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["model"] = FOLLOWER_ASSEMBLY_MODEL
        return out


# -- the built unit: fatigue under [duty] ------------------------------------------------------------------
#: How a follower spring counts its load cycles (the sheet's ``fatigue.springs.spring_cycles_per``).
FOLLOWER_CYCLES_PER = (
    "per repetition of the duty (a q cycle is two load cycles of a follower spring: its compression is largest at "
    "q = 0, on the lobe's crest, and least at the cycle's ends)"
)


def cam_fatigue(problem: CamProblem, design: cam_model.CamDesign, spring: SpringDesign) -> FatigueResult:
    """The built cam's fatigue under the problem's ``[duty]`` (:mod:`synth.manufacture.fatigue`; an empty result
    without one): the follower springs by EN 13906-1, their force k_f (c0 + s(q)) over the duty's q history counted
    by rainflow (:func:`~synth.manufacture.fatigue.force_fatigue`: every follower sees the same history, its lobe
    the same lift), and the torsion bar as the springs' LSM's (:func:`~synth.manufacture.fatigue.bar_fatigue`: the
    same part, T'(q + q_st) at the design force, the smallest h9 diameter, K_f at the heads)."""
    base = problem.base
    if not is_cyclic(base):
        return FatigueResult()
    history = fatigue.duty_history(problem, design, duty=base.duty)
    forces = float(spring.rate) * _column(cam_model.compression(design, history.q))
    springs = fatigue.force_fatigue(
        base.duty,
        spring,
        (("every follower", forces),),
        history,
        part="follower springs",
        name="follower_spring_fatigue",
        cycles_per=FOLLOWER_CYCLES_PER,
    )
    return FatigueResult(springs, fatigue.bar_fatigue(base, design, history), block_check(spring), history)


# -- the built unit: tolerances ----------------------------------------------------------------------------
#: Control angles of the profile's form error over 0..q_H, evenly spaced (the even spline of synth.model.cam through
#: them): its shortest half-wave is q_H / (FORM_POINTS - 1), whatever the design's knots.
FORM_POINTS = 5
#: The profile's form tolerance on radius unless another is asked for, +-m, and what it is.
PROFILE_TOLERANCE = 10e-6
PROFILE_SOURCE = (
    "drawing requirement: the cam surface within +-0.01 mm of cam_profile.csv on radius over each lobe's stroke "
    "(a line-profile tolerance of 0.02 mm, ISO 1101; a ground cam, check with the grinder)"
)
#: The roller's diameter tolerance (ISO 286-1 h6, below the nominal), and what it is.
ROLLER_SOURCE = (
    "drawing requirement: the roller's diameter ground h6 (ISO 286-1; IT6 = IT9 / 4, the standard's 10 i against "
    "40 i), the radius band half of it; a track roller's outer ring is made to a tolerance of this order (check the "
    "maker's catalogue)"
)


def roller_it(diameter: float) -> float:
    """IT6 of ISO 286-1 for a diameter (m): IT9 / 4 (the standard tolerance factor's 10 i against 40 i), m."""
    return iso286_it(diameter, 9) / 4


SETTING_SOURCE = (
    "+-0.1 mm setting of the follower spring's installed length at q = 0 (the preload c0: shims, as the springs' "
    "l_st setting of section 2.3.3; estimate, check)"
)
#: The drawn quantities besides the form error, in order, and the [tolerances] key each takes its band from.
SCALARS = ("roller_radius", "k", "preload_setting", "d", "L_tor", "G")
TOLERANCE_KEYS = {"k": "k", "preload_setting": "l_st", "d": "d", "L_tor": "L_tor", "G": "G"}
#: The [tolerances] bands of the springs' LSM that a cam has no part for.
NOT_CAM_BANDS = ("l0", "e", "r", "phi", "preload", "hinge_position")
#: Angles of the analysis: over 0..q_H and over 0..control window (the form error is even in q, as the lift).
STROKE_POINTS = 61
WINDOW_POINTS = 21
#: Shares of the form tolerance of the profile study (the yield and the force error at each), on the first samples.
STUDY_SCALES = (1.0, 0.3, 0.1, 0.03, 0.01, 0.0)
STUDY_SAMPLES = 2000
#: Share of the builds the stated adjuster ranges (the preload's shims, the pre-twist) cover, and the most of the
#: builds in spec over the life they may leave out (as the springs' :mod:`synth.manufacture.tolerances`).
ADJUSTER_COVERAGE = tol.ADJUSTER_COVERAGE
ADJUSTER_LOSS = tol.ADJUSTER_LOSS
#: Requirements no sample is accepted by, and why (as the springs' :func:`synth.manufacture.tolerances.set_aside`).
ASIDE = {
    "torsion_bar_length": "a bound on a toleranced dimension itself (L_tor): met by the nominal on the drawing",
    "spring_energy_cap": "an epsilon cap of [objective] that shapes the optimum (a point of the front), no "
    "requirement of the built mechanism",
    "cam_lift": "the parametrisation's (the base circle is the cam's least radius): a form error below it at the "
    "stroke's end moves the base circle, no requirement of the built cam",
}
AS_BUILT_ASIDE = {
    "required_force": "the force setting is made at installation (the worm gear, section 2.3.2); its as-built "
    "error is the metric force_setting_error",
}
#: Metrics of each sample, with their SI unit and the side that is worse.
METRICS = {
    "max_force_error": ("N", "high"),
    "stiffness_at_zero": ("N/rad", "both"),
    "force_setting_error": ("N", "both"),
    "max_force_error_adjusted": ("N", "high"),
    "max_force_error_window_adjusted": ("N", "high"),
    "stiffness_at_zero_adjusted": ("N/rad", "both"),
    "min_stiffness_window_adjusted": ("N/rad", "low"),
    "follower_force_min_adjusted": ("N", "low"),
    "follower_force_max_adjusted": ("N", "high"),
    "contact_stress_adjusted": ("Pa", "high"),
    "pressure_angle_adjusted": ("rad", "high"),
    "T_prime": ("N*m/rad", "both"),
    "preload_adjustment": ("m", "both"),
    "q_st_adjustment": ("rad", "both"),
}
#: The metrics after the follower springs' relaxation (with a [duty] or [tolerances] relaxation).
RELAXED_METRICS = {"max_force_error_relaxed": ("N", "high"), "stiffness_at_zero_relaxed": ("N/rad", "both")}
#: The registry value behind a metric: metric -> (population, requirement), "max_force_error" as |worst|.
MEASURED = {
    "max_force_error": ("as_built", "max_force_error"),
    "stiffness_at_zero": ("as_built", "loop_stiffness_max"),
    "max_force_error_adjusted": ("adjusted", "max_force_error"),
    "max_force_error_window_adjusted": ("adjusted", "max_force_error_window"),
    "stiffness_at_zero_adjusted": ("adjusted", "loop_stiffness_max"),
    "min_stiffness_window_adjusted": ("adjusted", "stability"),
    "follower_force_min_adjusted": ("adjusted", "follower_load_min"),
    "follower_force_max_adjusted": ("adjusted", "follower_load_max"),
    "contact_stress_adjusted": ("adjusted", "contact_stress"),
    "pressure_angle_adjusted": ("adjusted", "pressure_angle"),
    "max_force_error_relaxed": ("relaxed", "max_force_error"),
    "stiffness_at_zero_relaxed": ("relaxed", "loop_stiffness_max"),
}
#: The model of the analysis, in words (the sheet's ``tolerance_analysis.model``).
TOLERANCE_MODEL = (
    "each sample a built unit: the profile's form error an even deviation of the lift, the spline through "
    f"independent draws at {FORM_POINTS} control angles over 0..q_H (each within the form tolerance), added to the "
    "lift's knots, every lobe alike (one grinding setup: conservative, as the springs' one lot); the roller's radius "
    "r_r + dr, which moves the roller centre by dr / cos(alpha) (the lift's knots by dr (1/cos(alpha) - 1), the "
    "compression by dr; first order); the follower springs' rate (all alike); the setting of their installed length "
    "at q = 0; the torsion bar's d (h9), L_tor (js13) and G, which give T'. As built: the preload as the sheet "
    "sets it plus the setting error, q_st as designed. Adjusted (section 2.3.4, as the springs' LSM's l_st): q_st "
    "set for the rated force, and c0 set for the design's K_ACFS(0) on the unit's own K (affine in c0: exact), "
    "moved where needed into the range that meets min_stiffness over the window and the loop's window on K(0) "
    "aimed inside by the setting tolerance (half way where there is no room), then the setting error. Relaxed: the "
    "adjusted unit after the follower springs' relaxation until the next re-adjustment (a loss of force at every "
    "length, c0 shorter by the loss / k)"
)


@dataclass(frozen=True, eq=False)
class CamToleranceSpec:
    """What the cam's tolerance analysis takes (SI).

    Attributes
    ----------
    design : the realised design (the follower spring's rate, the preload as set, the profile's knots)
    problem : the acceptance problem (the realised problem: the spring's F_max as ``cam.follower_max_load``;
        ``requirements.max_force_error`` = ``[tolerances] max_force_error`` where that is given)
    form : the profile's form tolerance (a :class:`~synth.manufacture.tolerances.Band`, nominal 0), drawn at
        ``form_points`` control angles;  bands : one Band per :data:`SCALARS` quantity
    distribution, samples, seed : the Monte Carlo's;  yield_min : the verdict's
    relaxation : the follower springs' relaxation (:class:`synth.manufacture.relaxation.Relaxation`) or None
    registry : the requirements a sample is accepted by and measured with (:data:`synth.requirements.CAM`)
    """

    design: cam_model.CamDesign
    problem: CamProblem
    form: tol.Band
    bands: tuple
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0
    yield_min: float = 0.99
    relaxation: relax.Relaxation | None = None
    registry: Registry = CAM
    form_points: int = FORM_POINTS

    @property
    def names(self) -> tuple:
        """The drawn rows: ``form_1`` .. the form error's control values, then :data:`SCALARS`."""
        return tuple(f"form_{j + 1}" for j in range(self.form_points)) + SCALARS

    @property
    def draws(self) -> tuple:
        """One Band per drawn row."""
        return (self.form,) * self.form_points + tuple(self.bands)

    def band(self, name: str) -> tol.Band:
        return self.bands[SCALARS.index(name)] if name in SCALARS else self.form

    @property
    def lower(self) -> np.ndarray:
        return np.array([b.lower for b in self.draws])

    @property
    def upper(self) -> np.ndarray:
        return np.array([b.upper for b in self.draws])

    @functools.cached_property
    def variables(self) -> tuple:
        """The design vector's fields (the cam NLP's, :func:`synth.optimise.cam.names_of`)."""
        return cam_opt.names_of(
            self.problem.replace(cam=dataclasses.replace(self.problem.cam, profile_points=self.knots))
        )

    @property
    def knots(self) -> int:
        return len(self.design.lift)

    @functools.cached_property
    def angles(self) -> dict:
        req = self.problem.requirements
        return {
            "stroke": np.linspace(0.0, req.stroke, STROKE_POINTS),
            "window": np.linspace(0.0, req.control_window, WINDOW_POINTS),
        }

    @functools.cached_property
    def form_map(self) -> np.ndarray:
        """(knots x form_points): the form error at the design's knots of its values at the control angles."""
        return cam_model.spline_weights(self.form_points, cam_model.knots(self.knots))[0]

    @functools.cached_property
    def secant(self) -> np.ndarray:
        """1 / cos(alpha) - 1 at the design's knots: a roller larger by dr lifts them by dr times this."""
        alpha = _column(cam_model.pressure_angle(self.design, cam_model.knots(self.knots) * float(self.design.stroke)))
        return 1 / np.cos(alpha) - 1

    @functools.cached_property
    def target(self) -> float:
        """K_ACFS(0) the adjustment aims at: the realised design's (the sheet's), N/rad."""
        return float(_column(cam_model.stiffness(self.design, [0.0]))[0])

    def limit(self, name: str):
        """The limit of an active requirement of the registry (SI), None when not asked for."""
        r = self.registry[name] if name in self.registry else None
        value = None if r is None else r.limit(self.problem)
        return None if value is None else float(value)


def _band_from(problem, key: str, nominal: float, default: tuple) -> tuple:
    """(lower, upper, source) of a band: ``[tolerances] key`` where given, else ``default``."""
    band = problem.base.tolerances.bands.get(key)
    if band is None:
        return default
    lo, hi = band.absolute(nominal)
    return float(lo), float(hi), "problem file [tolerances]" + (" (relative)" if band.relative else "")


def tolerance_spec(
    problem: CamProblem,
    design: cam_model.CamDesign,
    spring: SpringDesign,
    service: SpringService,
    profile_tolerance: float | None = None,
    roller_tolerance: tuple | None = None,
    samples: int | None = None,
    seed: int | None = None,
    form_points: int = FORM_POINTS,
) -> CamToleranceSpec:
    """The tolerance analysis of a realised cam (its problem, design, follower spring and service): the bands of
    ``[tolerances]`` that apply to a cam (``G``, ``k``, ``d``, ``L_tor``, and ``l_st`` for the follower springs'
    installed length, the preload's setting; the springs' defaults otherwise: G +-2 %, d h9, L_tor js13, the rate
    +-5 % (drawing requirement), the setting +-0.1 mm), the profile's form tolerance (``profile_tolerance``, +-m;
    default :data:`PROFILE_TOLERANCE`) and the roller radius' band (``roller_tolerance``, (lower, upper) m; default
    half of h6 on the diameter), the Monte Carlo settings of ``[tolerances]`` (``samples``, ``seed``: overrides).

    Raises
    ------
    ProblemError
        When ``[tolerances]`` gives a band of the springs' LSM that a cam has no part for (l0, e, r, phi, preload,
        hinge_position).
    """
    t = problem.base.tolerances
    for key in NOT_CAM_BANDS:
        if key in t.bands:
            raise ProblemError(
                problem.path,
                f"tolerances.{key}",
                "a band of the cam's parts (G, k, d, L_tor; l_st: the follower springs' installed length)",
                f"{key}, a part of the springs' LSM",
            )
    g = problem.torsion_bar.shear_modulus
    form = PROFILE_TOLERANCE if profile_tolerance is None else float(profile_tolerance)
    form_source = PROFILE_SOURCE if profile_tolerance is None else "the analysis' argument profile_tolerance"
    r_r = float(design.roller_radius)
    if roller_tolerance is None:
        roller = (-roller_it(2 * r_r) / 2, 0.0, ROLLER_SOURCE)
    else:
        roller = (float(roller_tolerance[0]), float(roller_tolerance[1]), "the analysis' argument roller_tolerance")
    rate = float(spring.rate)
    defaults = {
        "k": (-tol.RATE_TOLERANCE * rate, tol.RATE_TOLERANCE * rate, tol.RATE_TOLERANCE_SOURCE),
        "preload_setting": (-0.1e-3, 0.1e-3, SETTING_SOURCE),
        "d": (-iso286_it(float(design.d), 9), 0.0, tol.DEFAULT_SOURCES["d"]),
        "L_tor": (
            -iso286_it(float(design.L_tor), 13) / 2,
            iso286_it(float(design.L_tor), 13) / 2,
            tol.DEFAULT_SOURCES["L_tor"],
        ),
        "G": (-0.02 * g, 0.02 * g, tol.DEFAULT_SOURCES["G"]),
    }
    nominal = {"roller_radius": r_r, "k": rate, "preload_setting": float(design.follower_preload)}
    nominal.update(d=float(design.d), L_tor=float(design.L_tor), G=g)
    bands = []
    for name in SCALARS:
        lo, hi, source = (
            roller
            if name == "roller_radius"
            else _band_from(problem, TOLERANCE_KEYS[name], nominal[name], defaults[name])
        )
        bands.append(tol.Band(name, nominal[name], float(lo), float(hi), source))
    accept = problem
    if t.max_force_error is not None:  # the acceptance limit of the yield
        accept = problem.replace(
            requirements=dataclasses.replace(problem.requirements, max_force_error=t.max_force_error)
        )
    tau_k = float(en13906.corrected_stress(service.force_max, spring.wire_diameter, spring.mean_diameter))
    duty = problem.base.duty
    return CamToleranceSpec(
        design=design,
        problem=accept,
        form=tol.Band("profile_form", 0.0, -form, form, form_source),
        bands=tuple(bands),
        distribution=t.distribution,
        samples=int(t.samples if samples is None else samples),
        seed=int(t.seed if seed is None else seed),
        yield_min=float(t.yield_min),
        relaxation=relax.spring_relaxation(spring.material.name, tau_k, service.force_max, duty, t.relaxation),
        form_points=int(form_points),
    )


def sample_drawn(spec: CamToleranceSpec, n: int | None = None, seed: int | None = None, scale=None) -> np.ndarray:
    """The drawn deviations, (rows of :attr:`CamToleranceSpec.names` x n), each within its band as the springs'
    analysis draws them ("normal": centred in the band, sigma = half band / 3, truncated at it; "uniform"),
    reproducible by ``seed``; ``scale`` (rows,): each row's deviation times it."""
    n = spec.samples if n is None else int(n)
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    lo, hi = spec.lower[:, None], spec.upper[:, None]
    u = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit_draws(rng, (len(lo), n), spec.distribution)
    return u if scale is None else u * np.asarray(scale, float)[:, None]


def built_designs(spec: CamToleranceSpec, u: np.ndarray) -> tuple:
    """The as-built units of drawn deviations ``u``: the design matrix (:attr:`CamToleranceSpec.variables` x n,
    SI) and each unit's shear modulus G (n,) (:data:`TOLERANCE_MODEL`)."""
    u = np.atleast_2d(np.asarray(u, float))
    n, f = u.shape[1], spec.form_points
    d = spec.design
    names = spec.variables
    at = {k: i for i, k in enumerate(names)}
    P = np.tile(cam_opt.values_of(names, d)[:, None], (1, n))
    dev = dict(zip(SCALARS, u[f:]))
    first = at["lift_0"]
    P[first : first + spec.knots] += spec.form_map @ u[:f] + spec.secant[:, None] * dev["roller_radius"]
    P[at["roller_radius"]] += dev["roller_radius"]
    P[at["follower_rate"]] += dev["k"]
    P[at["follower_preload"]] += dev["roller_radius"] + dev["preload_setting"]
    g0 = spec.problem.torsion_bar.shear_modulus
    G = g0 + dev["G"]
    bar_d, bar_l = float(d.d) + dev["d"], float(d.L_tor) + dev["L_tor"]
    P[at["d"]], P[at["L_tor"]] = bar_d, bar_l
    # T' of the unit's bar: the design's scaled (exact at no deviation)
    P[at["T_prime"]] = float(d.T_prime) * (
        torsion_bar.rate_from_geometry(G, bar_d, bar_l) / torsion_bar.rate_from_geometry(g0, float(d.d), float(d.L_tor))
    )
    return P, G


@functools.lru_cache(maxsize=8)
def _population_function(key: tuple, registry: Registry) -> tuple:
    """Per unit (a column of the design matrix, with its context): every requirement of ``registry`` reduced over
    its domain (the worst by its sense; the RMS too where it may take one), and the curves the adjustment and the
    worst case read: K_ACFS and dK/dc0 over the window, the force error, one follower's force and the contact
    pressure over the stroke. ``key``: (the design vector's fields, the design's other fields as (name, value)
    pairs, the stroke's and the window's angles). Its body compiled (:func:`synth.jit.compiled`) where that works.
    Returns (function, {name: row of the worst}, {name: row of the RMS})."""
    names, fixed, q_s, q_w = key
    n_var = len(names)
    x = ca.SX.sym("p", n_var)
    c = ca.SX.sym("c", 5)
    v = dict(zip(names, [x[i] for i in range(n_var)]))
    lift = tuple(v[n] for n in names if n.startswith("lift_"))
    scalars = {k: val for k, val in v.items() if not k.startswith("lift_")}
    design = cam_model.CamDesign(**dict(fixed), **scalars, lift=lift)  # every other field the realised design's
    ctx = CamContext(c[0], c[1], c[2], c[3], c[4])
    where = {"stroke": np.array(q_s), "window": np.array(q_w), "point": np.zeros(1)}
    worst: list = []
    rms: list = []
    rows_worst: dict = {}
    rows_rms: dict = {}
    for r in registry:
        values = ca.vertcat(r.value(design, where[r.where], ctx))
        hi, lo = ca.mmax(values), ca.mmin(values)
        rows_worst[r.name] = len(worst)
        worst.append({"<=": hi, ">=": lo}.get(r.sense, ca.if_else(ca.fabs(hi) > ca.fabs(lo), hi, lo)))
        if r.where != "point" and r.aggregate != "worst":
            rows_rms[r.name] = len(rms)
            rms.append(ca.sqrt(ca.sumsqr(values) / values.numel()))
    K = ca.vertcat(cam_model.stiffness(design, where["window"]))
    curves = [
        ca.vertcat(*worst, *rms),
        K,
        ca.jacobian(K, v["follower_preload"]),
        ca.vertcat(cam_model.force_error(design, where["stroke"])),
        ca.vertcat(cam_model.follower_forces(design, where["stroke"])),
        ca.vertcat(cam_model.contact_stress(design, where["stroke"])),
    ]
    f = ca.Function(f"cam_population_{n_var}", [x, c], curves, {"cse": True})
    base = compiled(f) if jit_enabled() else None
    rows_rms = {k: len(worst) + i for k, i in rows_rms.items()}
    return base if base is not None else f, rows_worst, rows_rms


@dataclass(frozen=True)
class Population:
    """A population of units evaluated (SI): ``values`` {requirement: the registry's value per unit, (n,)} (the
    worst over its domain by its sense, or the RMS where the problem asks that aggregate), and the curves: ``K``,
    ``dK`` (K_ACFS and dK/dc0 over the window, (window x n)), ``force_error``, ``follower_force`` and
    ``contact_stress`` over the stroke, (stroke x n)."""

    values: dict = field(repr=False)
    K: np.ndarray = field(repr=False)
    dK: np.ndarray = field(repr=False)
    force_error: np.ndarray = field(repr=False)
    follower_force: np.ndarray = field(repr=False)
    contact_stress: np.ndarray = field(repr=False)


def evaluate_units(spec: CamToleranceSpec, P: np.ndarray, G: np.ndarray) -> Population:
    """The units of a design matrix (with each one's G) evaluated by the registry's requirements in one mapped
    CasADi call."""
    P = np.atleast_2d(np.asarray(P, float))
    n = P.shape[1]
    d = spec.design
    a = spec.angles
    fixed = tuple(
        (f.name, getattr(d, f.name)) for f in dataclasses.fields(d) if f.name != "lift" and f.name not in spec.variables
    )
    key = (spec.variables, fixed, tuple(float(x) for x in a["stroke"]), tuple(float(x) for x in a["window"]))
    f, rows_worst, rows_rms = _population_function(key, spec.registry)
    ctx = CamContext.of(spec.problem)
    C = np.array([[float(x)] for x in (ctx.q_H, ctx.window, ctx.Q_C, 0.0, ctx.min_radius)])  # type: ignore[arg-type]
    C = np.repeat(C, n, axis=1)
    C[3] = np.broadcast_to(np.asarray(G, float), (n,))
    V, K, dK, fe, ff, cs = call_buffered(f.map(n), [P, C])
    values = {}
    for r in spec.registry:
        rms = r.name in rows_rms and r.aggregate_for(spec.problem) == "rms"
        values[r.name] = np.array(V[rows_rms[r.name] if rms else rows_worst[r.name]])
    return Population(values, K, dK, fe, ff, cs)


def adjusted_designs(spec: CamToleranceSpec, P: np.ndarray, u: np.ndarray, built: Population) -> tuple:
    """The adjustment of the as-built units ``P`` (drawn deviations ``u``, their evaluation ``built``): q_st for the
    rated force and c0 for the design's K_ACFS(0) on each unit's own K (affine in c0), moved where needed into the
    range that meets the stability limit over the window and the loop's window on K(0), each aimed inside by the
    setting tolerance (half way where there is no room), then the unit's setting error (:data:`TOLERANCE_MODEL`).
    Returns the adjusted design matrix and K_ACFS(0) before and after (n,)."""
    K, dK = built.K, built.dK
    n = P.shape[1]
    at = {k: i for i, k in enumerate(spec.variables)}
    s = spec.band("preload_setting")
    setting = np.atleast_2d(np.asarray(u, float))[spec.form_points + SCALARS.index("preload_setting")]
    lower, upper = np.full(n, -math.inf), np.full(n, math.inf)

    def bound(slope, need):  # slope * shift >= need
        nonlocal lower, upper
        with np.errstate(divide="ignore", invalid="ignore"):
            b = need / slope
        lower = np.maximum(lower, np.where(slope > 0, b, -math.inf))
        upper = np.minimum(upper, np.where(slope < 0, b, math.inf))

    stability = spec.limit("stability")
    if stability is not None:  # K + dK shift + (the setting error's worst) >= the limit, at every window angle
        for j in range(K.shape[0]):
            bound(dK[j], stability - K[j] - np.minimum(dK[j] * s.lower, dK[j] * s.upper))
    low, high = spec.limit("loop_stiffness_min"), spec.limit("loop_stiffness_max")
    if low is not None:
        bound(dK[0], low - K[0] - np.minimum(dK[0] * s.lower, dK[0] * s.upper))
    if high is not None:
        bound(-dK[0], K[0] + np.maximum(dK[0] * s.lower, dK[0] * s.upper) - high)
    with np.errstate(divide="ignore", invalid="ignore"):
        aim = np.where(dK[0] != 0, (spec.target - K[0]) / np.where(dK[0] != 0, dK[0], 1.0), 0.0)
    shift = np.where(lower <= upper, np.clip(aim, lower, upper), 0.5 * (lower + upper))
    shift = np.where(np.isfinite(shift), shift, aim)
    c0 = P[at["follower_preload"]]
    final = c0 + shift + setting  # the aimed length, then this unit's setting error
    adjusted = P.copy()
    adjusted[at["follower_preload"]] = final
    force = spec.limit("required_force")
    if force is not None:
        adjusted[at["q_st"]] = force * float(spec.design.R) / P[at["T_prime"]]
    return adjusted, K[0], K[0] + dK[0] * (final - c0)


def relaxed_designs(spec: CamToleranceSpec, adjusted: np.ndarray) -> np.ndarray:
    """The adjusted units at the end of the follower springs' relaxation before a re-adjustment: c0 shorter by the
    loss of force / k (:attr:`synth.manufacture.relaxation.Relaxation.drift`, at every length)."""
    out = adjusted.copy()
    if spec.relaxation is not None and spec.relaxation.drift > 0:
        at = {k: i for i, k in enumerate(spec.variables)}
        out[at["follower_preload"]] -= spec.relaxation.drift / adjusted[at["follower_rate"]]
    return out


def set_aside(spec: CamToleranceSpec, adjusted: bool) -> dict:
    """The requirements the acceptance of a unit leaves aside, with the reason of each (:data:`ASIDE`; as built
    also :data:`AS_BUILT_ASIDE`)."""
    out = {k: v for k, v in ASIDE.items() if k in spec.registry}
    if not adjusted:
        out.update({k: v for k, v in AS_BUILT_ASIDE.items() if k in spec.registry})
    return out


def acceptance(spec: CamToleranceSpec, values: dict, adjusted: bool) -> dict:
    """{requirement: which units meet it (bool, (n,))}: every active requirement of the registry but those
    :func:`set_aside`, each by its own test (:meth:`~synth.requirements.Requirement.passes`)."""
    return population_passes(spec.problem, values, spec.registry, skip=set_aside(spec, adjusted))


def _every(passes: dict, n: int) -> np.ndarray:
    return np.logical_and.reduce(list(passes.values())) if passes else np.ones(n, bool)


@dataclass(frozen=True)
class Units:
    """One Monte Carlo (or one set of drawn deviations) through the three states of a unit: ``u`` the drawn
    deviations; ``built``, ``adjusted``, ``relaxed`` the design matrices; ``populations`` {state: Population};
    ``k0`` K_ACFS(0) before and after the adjustment; ``G`` each unit's shear modulus."""

    u: np.ndarray = field(repr=False)
    built: np.ndarray = field(repr=False)
    adjusted: np.ndarray = field(repr=False)
    relaxed: np.ndarray | None = field(repr=False)
    populations: dict = field(repr=False)
    k0: tuple = field(repr=False)
    G: np.ndarray = field(repr=False)


def run_units(spec: CamToleranceSpec, u: np.ndarray) -> Units:
    """The units of drawn deviations ``u``: as built, adjusted and (with a relaxation) relaxed, each evaluated."""
    P, G = built_designs(spec, u)
    built = evaluate_units(spec, P, G)
    adjusted, k0, k0_after = adjusted_designs(spec, P, u, built)
    drift = spec.relaxation is not None and spec.relaxation.drift > 0
    relaxed = relaxed_designs(spec, adjusted) if drift else None
    both = np.hstack([adjusted] + ([relaxed] if relaxed is not None else []))
    after = evaluate_units(spec, both, np.concatenate([G] * (2 if relaxed is not None else 1)))
    n = P.shape[1]

    def part(pop: Population, i: int) -> Population:
        cut = slice(i * n, (i + 1) * n)
        return Population(
            {k: v[cut] for k, v in pop.values.items()},
            pop.K[:, cut],
            pop.dK[:, cut],
            pop.force_error[:, cut],
            pop.follower_force[:, cut],
            pop.contact_stress[:, cut],
        )

    pops = {"as_built": built, "adjusted": part(after, 0)}
    if relaxed is not None:
        pops["relaxed"] = part(after, 1)
    return Units(np.asarray(u, float), P, adjusted, relaxed, pops, (k0, k0_after), G)


def unit_metrics(spec: CamToleranceSpec, units: Units) -> dict:
    """The metrics of :data:`METRICS` (and :data:`RELAXED_METRICS` with a relaxation) of every unit, arrays."""
    at = {k: i for i, k in enumerate(spec.variables)}
    out = {}
    for name in {**METRICS, **RELAXED_METRICS}:
        if name in MEASURED:
            pop, requirement = MEASURED[name]
            if pop not in units.populations:
                continue
            v = units.populations[pop].values[requirement]
            out[name] = np.abs(v) if requirement.startswith("max_force_error") else v
    rated = spec.limit("required_force")
    out["stiffness_at_zero"] = units.k0[0]
    out["stiffness_at_zero_adjusted"] = units.k0[1]
    out["force_setting_error"] = units.populations["as_built"].values["required_force"] - (rated or 0.0)
    out["T_prime"] = units.built[at["T_prime"]]
    out["preload_adjustment"] = units.adjusted[at["follower_preload"]] - float(spec.design.follower_preload)
    out["q_st_adjustment"] = units.adjusted[at["q_st"]] - float(spec.design.q_st)
    names = list(METRICS) + (list(RELAXED_METRICS) if units.relaxed is not None else [])
    return {k: out[k] for k in names}


def _curves(units: Units) -> dict:
    """The curves of the first-order worst case: name -> (state, curve, reduction to the metric)."""
    p = units.populations
    return {
        "max_force_error": p["as_built"].force_error,
        "stiffness_at_zero": p["as_built"].K[:1],
        "max_force_error_adjusted": p["adjusted"].force_error,
        "stiffness_at_zero_adjusted": p["adjusted"].K[:1],
        "min_stiffness_window_adjusted": p["adjusted"].K,
        "follower_force_min_adjusted": p["adjusted"].follower_force,
        "follower_force_max_adjusted": p["adjusted"].follower_force,
        "contact_stress_adjusted": p["adjusted"].contact_stress,
    }


def worst_case(spec: CamToleranceSpec) -> dict:
    """The first-order worst case of the metrics read from curves (:func:`_curves`), {metric: (low, high)} (NaN on
    the side that is not worse, and for the other metrics): at each angle the nominal plus every drawn band's
    one-at-a-time change at its worse end (the form error's control values each on its own), summed; then the
    metric's reduction over the angles. The bound of every unit within the bands where the unit's curves are linear
    in the deviations (the sheet states whether the samples lie within it)."""
    rows = len(spec.names)
    lo, hi = spec.lower, spec.upper
    cols = [np.zeros(rows)]
    for i in range(rows):
        for end in (lo[i], hi[i]):
            x = np.zeros(rows)
            x[i] = end
            cols.append(x)
    curves = _curves(run_units(spec, np.array(cols).T))
    out = {}
    for name, (_unit, side) in {**METRICS, **RELAXED_METRICS}.items():
        if name not in curves:
            out[name] = (math.nan, math.nan)
            continue
        c = curves[name]
        base = c[:, 0]
        dev = c[:, 1:].reshape(c.shape[0], rows, 2) - base[:, None, None]
        up = base + np.sum(np.maximum(dev.max(axis=2), 0.0), axis=1)
        down = base + np.sum(np.minimum(dev.min(axis=2), 0.0), axis=1)
        if name.startswith("max_force_error"):  # the largest |FE|: the signed bounds' larger size
            up = np.maximum(np.abs(up), np.abs(down))
        low = float(np.min(down)) if side in ("low", "both") else math.nan
        high = float(np.max(up)) if side in ("high", "both") else math.nan
        out[name] = (low, high)
    return out


def _shares(spec: CamToleranceSpec, u: np.ndarray, metrics: dict) -> dict:
    """Each drawn band's variance share of each metric by a linear regression on the standardised deviations (the
    form error's control values summed into ``profile_form``), with R^2."""
    free = spec.upper > spec.lower
    x = u[free]
    x = (x - x.mean(axis=1, keepdims=True)) / np.maximum(x.std(axis=1, keepdims=True), 1e-300)
    A = np.vstack([x, np.ones(x.shape[1])]).T
    names = [("profile_form" if n.startswith("form_") else n) for n, f in zip(spec.names, free) if f]
    Y = np.column_stack([metrics[k] for k in metrics])
    try:  # the normal equations of standardised regressors, summed by einsum (as the springs' analysis)
        coefs = np.linalg.solve(np.einsum("si,sj->ij", A, A), np.einsum("si,sk->ik", A, Y))
    except np.linalg.LinAlgError:
        coefs = np.linalg.lstsq(A, Y, rcond=None)[0]
    out = {}
    for j, metric in enumerate(metrics):
        beta = coefs[:-1, j]
        var = float(np.var(metrics[metric]))
        explained = float(np.sum(beta**2))
        by: dict = {n: 0.0 for n in ("profile_form", *SCALARS)}
        for n, b in zip(names, beta):
            by[n] += float(b * b / explained) if explained > 0 else 0.0
        out[metric] = {"r2": float(min(explained / var, 1.0)) if var > 0 else 1.0, "variance_share": by}
    return out


@dataclass(frozen=True)
class CamToleranceResult:
    """The cam's tolerance analysis (SI), as :class:`synth.manufacture.tolerances.ToleranceResult` gives the
    springs' LSM's: the metrics' summary, the yields, the failure shares, the worst case, the shares, and beside
    them the relaxation, the adjuster ranges and the profile study.

    Attributes
    ----------
    spec : what was analysed;  units : the samples' units (:class:`Units`);  samples : the metric arrays
    nominal : the metrics of the undeviated unit on the same angles
    summary : metric -> {nominal, mean, std, median, p05, p95, min, max, worst_low, worst_high}
    yield_as_built, yield_adjusted, yield_life : shares of the samples in spec (life: adjusted and relaxed)
    failures : {population: {requirement: share failing}}, the worst first;  passes : {population: {requirement:
        bool per sample}}
    worst_case_bounds : metric -> every sample within the first-order worst case (None: none searched)
    shares : :func:`_shares`;  life : {"adjuster_range": ..}: the preload's and the pre-twist's range (no gate)
    study : the profile study (yields and the force error at shares of the form tolerance)
    nominal_failing : {population: the requirements the undeviated unit fails} (after the relaxation, the
        relaxation alone)
    """

    spec: CamToleranceSpec
    units: Units = field(repr=False)
    samples: dict = field(repr=False)
    nominal: dict
    summary: dict
    yield_as_built: float
    yield_adjusted: float
    yield_life: float
    failures: dict
    passes: dict = field(repr=False)
    worst_case_bounds: dict = field(default_factory=dict)
    shares: dict = field(default_factory=dict)
    life: dict = field(default_factory=dict)
    study: tuple = ()
    nominal_failing: dict = field(default_factory=dict)

    def unit(self, i: int, state: str = "adjusted") -> cam_model.CamDesign:
        """Sample ``i``'s unit as a design (its deviations applied; ``state`` "as_built", "adjusted" or
        "relaxed")."""
        matrix = {"as_built": self.units.built, "adjusted": self.units.adjusted, "relaxed": self.units.relaxed}[state]
        if matrix is None:
            raise ValueError(f"no {state} units (no relaxation)")
        values = matrix[:, i]
        return cam_opt.design_of(
            self.spec.problem.replace(cam=dataclasses.replace(self.spec.problem.cam, profile_points=self.spec.knots)),
            self.spec.variables,
            [float(v) for v in values],
        )

    def worst_failure(self, population: str = "adjusted") -> tuple[str, float] | None:
        """(requirement, share failing) of the most failed requirement, or None."""
        shares = self.failures.get(population, {})
        name = next(iter(shares), None)
        return None if name is None or shares[name] == 0 else (name, shares[name])

    def to_json(self) -> dict:
        s = self.spec
        tested = list(dict.fromkeys(n for pop in self.passes.values() for n in pop))
        return {
            "model": TOLERANCE_MODEL,
            "distribution": s.distribution,
            "samples": s.samples,
            "seed": s.seed,
            "stroke_points": STROKE_POINTS,
            "window_points": WINDOW_POINTS,
            "form_points": s.form_points,
            "bands": [dict(b.to_json(), unit=_unit_of(b.name)) for b in (s.form, *s.bands)],
            "acceptance": {
                "rule": "a unit is in spec when every active requirement of the registry passes for it (its own "
                "test, as the sheet's checks), those set aside excepted; the yield of the verdict: in spec adjusted "
                "and, with a relaxation, still after it",
                "requirements": [
                    {
                        "name": n,
                        "sense": s.registry[n].sense,
                        "limit": s.limit(n),
                        "unit": s.registry[n].unit,
                        "where": s.registry[n].where,
                        **{pop: n in self.passes[pop] for pop in self.passes},
                    }
                    for n in tested
                ],
                "set_aside": {"as_built": set_aside(s, False), "adjusted": set_aside(s, True)},
                "max_force_error": s.limit("max_force_error"),
            },
            "yield_as_built": self.yield_as_built,
            "yield_adjusted": self.yield_adjusted,
            "yield_life": self.yield_life,
            "yield_min": s.yield_min,
            "failure_shares": {
                pop: [{"name": k, "share": v} for k, v in shares.items()] for pop, shares in self.failures.items()
            },
            "metrics": {k: {"unit": {**METRICS, **RELAXED_METRICS}[k][0], **v} for k, v in self.summary.items()},
            "worst_case": "first order: at each angle the nominal plus every band's one-at-a-time change at its worse "
            "end, summed (the form error's control values each on its own); for the metrics read from curves",
            "worst_case_bounds_samples": self.worst_case_bounds,
            "shares": self.shares,
            "relaxation": None if s.relaxation is None else s.relaxation.to_json(),
            **self.life,
            "profile_study": list(self.study),
            "nominal_failing": {k: list(v) for k, v in self.nominal_failing.items()},
        }


def _unit_of(name: str) -> str:
    return {"k": "N/m", "G": "Pa"}.get(name, "m")


def adjuster_range(spec: CamToleranceSpec, units: Units, over_life) -> dict:
    """The preload's (the follower springs' installed length: c0, its shims) and the pre-twist's range that cover
    :data:`ADJUSTER_COVERAGE` of the builds, and the yield with them, SI (as the springs' l_st and q_st,
    :func:`synth.manufacture.tolerances.adjuster_range`): c0 each build's adjusted one and, where ``[duty]
    readjust_interval`` re-adjusts it, the one that makes up the relaxation of the life (c0 longer by the loss /
    k); q_st the pre-twists of min_force .. design_force for the build's T'. The range is widened until it covers
    the share stated and loses at most 0.1 % of the builds in spec over the life; a build outside it counts as
    failed in the yield with it."""
    at = {k: i for i, k in enumerate(spec.variables)}
    first = units.adjusted[at["follower_preload"]]
    rel = spec.relaxation
    readjusted = rel is not None and rel.readjusted and rel.drift_life > 0
    last = first + rel.drift_life / units.adjusted[at["follower_rate"]] if readjusted and rel is not None else first
    c_lo, c_hi = np.minimum(first, last), np.maximum(first, last)
    req = spec.problem.requirements
    bar = spec.design.replace(T_prime=units.built[at["T_prime"]])  # each build's T' (R is the design's)
    q_lo, q_hi = (mechanism.pretwist_for_force(bar, f) for f in (req.min_force, req.design_force))
    over_life = np.asarray(over_life, bool)
    inside = np.ones(len(first), bool)
    lengths, twists = (float(c_lo.min()), float(c_hi.max())), (float(q_lo.min()), float(q_hi.max()))
    for c in (ADJUSTER_COVERAGE, 0.995, 0.998, 0.999, 0.9995, 1.0):
        a = (1 - c) / 2
        lengths = (float(np.quantile(c_lo, a)), float(np.quantile(c_hi, 1 - a)))
        twists = (float(np.quantile(q_lo, a)), float(np.quantile(q_hi, 1 - a)))
        inside = (c_lo >= lengths[0]) & (c_hi <= lengths[1]) & (q_lo >= twists[0]) & (q_hi <= twists[1])
        if np.mean(inside) >= ADJUSTER_COVERAGE and float(np.mean(over_life & ~inside)) <= ADJUSTER_LOSS:
            break
    return {
        "adjuster_range": {
            "follower_preload": list(lengths),
            "follower_preload_nominal": float(spec.design.follower_preload),
            "q_st": list(twists),
            "q_st_nominal": float(spec.design.q_st),
            "coverage_target": ADJUSTER_COVERAGE,
            "coverage": float(np.mean(inside)),
            "readjusted": bool(readjusted),
            "yield": float(np.mean(over_life & inside)),
            "rule": "follower_preload: the adjusted preload c0 of each build (its installed length at q = 0 is the "
            "spring's free length less c0 and the crest's lift: the shims to provide) and, with re-adjustments, the "
            "one that makes up the relaxation of the life; q_st: the pre-twists of min_force .. design_force for "
            "each build's T'; the range covers the share stated; a build outside it counts as failed in the yield",
        }
    }


def _yields(spec: CamToleranceSpec, units: Units) -> tuple:
    """({population: {requirement: passes}}, yield as built, adjusted, over the life (adjusted and relaxed), the
    units in spec over the life)."""
    n = units.u.shape[1]
    passes = {
        "as_built": acceptance(spec, units.populations["as_built"].values, False),
        "adjusted": acceptance(spec, units.populations["adjusted"].values, True),
    }
    life = _every(passes["adjusted"], n)
    if "relaxed" in units.populations:
        passes["relaxed"] = acceptance(spec, units.populations["relaxed"].values, True)
        life = life & _every(passes["relaxed"], n)
    return (
        passes,
        float(np.mean(_every(passes["as_built"], n))),
        float(np.mean(_every(passes["adjusted"], n))),
        float(np.mean(life)),
        life,
    )


def profile_study(spec: CamToleranceSpec, u: np.ndarray) -> tuple:
    """The yields and the force error's band at shares of the form tolerance (:data:`STUDY_SCALES`), the other bands
    as drawn, on the first :data:`STUDY_SAMPLES` samples: what the cam must be ground to."""
    u = u[:, :STUDY_SAMPLES]
    out = []
    for share in STUDY_SCALES:
        scale = np.ones(len(spec.names))
        scale[: spec.form_points] = share
        units = run_units(spec, u * scale[:, None])
        passes, _, y_adj, y_life, _ = _yields(spec, units)
        m = unit_metrics(spec, units)
        p05, p95 = np.percentile(m["max_force_error_adjusted"], [5, 95])
        k05, k95 = np.percentile(m["stiffness_at_zero_adjusted"], [5, 95])
        shares = failure_shares(passes["adjusted"])
        out.append(
            {
                "form_tolerance": share * spec.form.upper,
                "samples": int(u.shape[1]),
                "yield_adjusted": y_adj,
                "yield_life": y_life,
                "max_force_error_adjusted_p05": float(p05),
                "max_force_error_adjusted_p95": float(p95),
                "stiffness_at_zero_adjusted_p05": float(k05),
                "stiffness_at_zero_adjusted_p95": float(k95),
                "most_failed": next(iter(shares), None) if any(v > 0 for v in shares.values()) else None,
            }
        )
    return tuple(out)


def analyse_tolerances(spec: CamToleranceSpec, worst: bool = True, study: bool = True) -> CamToleranceResult:
    """The Monte Carlo of ``spec.samples`` built units (seeded), its summary against the nominal on the same angles,
    the yields, the failure shares, the first-order worst case, the shares, the adjuster ranges and the profile
    study (module docstring)."""
    u = sample_drawn(spec)
    units = run_units(spec, u)
    m = unit_metrics(spec, units)
    nominal_units = run_units(spec, np.zeros((len(spec.names), 1)))
    nominal = {k: float(v[0]) for k, v in unit_metrics(spec, nominal_units).items()}
    wc = worst_case(spec) if worst else {}
    summary: dict = {}
    bounds: dict[str, bool | None] = {}  # None: no worst case of the metric
    for k, v in m.items():
        lo, hi = wc.get(k, (math.nan, math.nan))
        summary[k] = summary_stats(v, nominal[k], (lo, hi))
        if not worst or (math.isnan(lo) and math.isnan(hi)):
            bounds[k] = None
            continue
        scale = max(abs(x) for x in (lo, hi, 1e-12) if math.isfinite(x))
        ok_lo = math.isnan(lo) or float(np.min(v)) >= lo - 1e-9 * scale
        ok_hi = math.isnan(hi) or float(np.max(v)) <= hi + 1e-9 * scale
        bounds[k] = bool(ok_lo and ok_hi)
    passes, y_built, y_adjusted, y_life, over_life = _yields(spec, units)
    return CamToleranceResult(
        spec,
        units,
        m,
        nominal,
        summary,
        y_built,
        y_adjusted,
        y_life,
        {pop: failure_shares(ok) for pop, ok in passes.items()},
        passes,
        bounds,
        _shares(spec, u, m),
        adjuster_range(spec, units, over_life),
        profile_study(spec, u) if study else (),
        {pop: tuple(k for k, ok in p.items() if not ok[0]) for pop, p in _yields(spec, nominal_units)[0].items()},
    )


# -- the export --------------------------------------------------------------------------------------------
#: The least clearance of the outline from the rollers the check ``outline_clearance`` allows: round-off, m.
CLEARANCE_TOLERANCE = 1e-9


def outline_checks(problem: CamProblem, shape: Outline) -> tuple:
    """The outline's checks: no roller cuts it over the stroke (``outline_clearance``) and a cutter of
    ``cam.min_radius`` fits the fillets (``outline_fillet_radius``)."""
    out = []
    if shape.roller_clearance is not None:
        out.append(
            Check(
                "outline_clearance",
                shape.roller_clearance,
                0.0,
                ">=",
                "m",
                "",
                "least distance of the outline (the lobes' surface points, the fillets and dwell arcs) from a roller's "
                "circle, every follower at every angle of cam_profile.csv over the stroke: 0 at the contact, below 0 "
                "the outline cuts into the roller",
                tolerance=CLEARANCE_TOLERANCE,
                where="stroke",
            )
        )
    if shape.fillet_radius is not None:
        out.append(
            Check(
                "outline_fillet_radius",
                shape.fillet_radius,
                float(problem.cam.min_radius),
                ">=",
                "m",
                "",
                "the fillets' concave radius (the roller's, r_r) at least the cutter's",
                key="cam.min_radius",
            )
        )
    return tuple(out)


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
    tolerance : the tolerance analysis (:class:`CamToleranceResult`);  fatigue : the parts' fatigue under
        ``[duty]`` (:class:`~synth.manufacture.fatigue.FatigueResult`, empty without one)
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
    tolerance: CamToleranceResult | None = None
    fatigue: FatigueResult | None = None

    @property
    def passed(self) -> bool:
        """Every check passes and the yield is at least ``[tolerances] yield_min`` (the sheet's ``verdict``)."""
        return bool(self.sheet["verdict"]["passed"])

    def summary(self) -> str:
        """One line: "all checks pass", or what fails."""
        v = self.sheet["verdict"]
        return "all checks pass" if v["passed"] else "FAILED: " + "; ".join(v["reasons"])

    def __repr__(self) -> str:
        failed = [c.name for c in self.checks if not c.passed]
        if not self.sheet["verdict"].get("yield_passed", True):
            failed.append(f"yield ({self.sheet['verdict']['worst_criterion']})")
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
            *(
                [
                    (
                        "in spec",
                        f"adjusted {self.tolerance.yield_adjusted:.1%}, over the life {self.tolerance.yield_life:.1%}",
                    )
                ]
                if self.tolerance is not None
                else []
            ),
            ("files", ", ".join(sorted(self.files)) or "none written"),
        ]
        failing = [(c.name, c.describe()) for c in self.checks if not c.passed]
        if not self.sheet["verdict"].get("yield_passed", True):
            failing.append(("yield", "; ".join(r for r in self.sheet["verdict"]["reasons"] if "yield_min" in r)))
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
        """``"checks"``: every check, one row each; ``"profile"``: cam_profile.csv's rows; ``"samples"``: the
        tolerance analysis' built units, one row each (the metrics); SI."""
        import pandas as pd  # lazy: pandas (start-up time)

        return pick_frame(
            what,
            {
                "checks": lambda: pd.DataFrame([c.to_json() for c in self.checks]).set_index("name"),
                "profile": lambda: pd.DataFrame(profile_rows(self.outline)),
                "samples": lambda: pd.DataFrame(
                    {k: list(v) for k, v in (self.tolerance.samples if self.tolerance is not None else {}).items()}
                ),
            },
        )

    def plot(self) -> dict:
        """``{"cam": figure}``: the realised cam's force error and outline (:func:`synth.plots.cam_figure`)."""
        from synth.plots import cam_figure  # lazy: matplotlib (start-up time)

        return {"cam": cam_figure(self.evaluation)}

    def _built_lines(self) -> list:
        """The report's lines on the built unit: the parts' fatigue under [duty], the tolerances' yields."""
        out = []
        f = self.sheet.get("fatigue") or {}
        for key in ("springs", "torsion_bar"):
            part = f.get(key) if f.get("checked") else None
            if part:
                life = "infinite" if part["life_infinite"] else f"{part['life']:.3g} {part['life_unit']}"
                sf = "inf" if part["safety_factor"] is None else f"{part['safety_factor']:.3g}"
                out.append(
                    f"fatigue ({f['repetitions']:.3g} x {f['cycle']}): the {part['part']} "
                    f"{_survives(part['part'], part['passed'])}: safety factor {sf}, life {life}"
                )
        t = self.sheet.get("tolerance_analysis")
        if t:
            fe = t["metrics"]["max_force_error_adjusted"]
            k0 = t["metrics"]["stiffness_at_zero_adjusted"]
            out += [
                f"under tolerances ({t['samples']} built units, seed {t['seed']}), adjusted: max force error "
                f"{fmt(fe['p05'], 'N')} .. {fmt(fe['p95'], 'N')} (5-95 %), median {fmt(fe['median'], 'N')}; K_ACFS(0) "
                f"{fmt(k0['p05'], 'N/rad')} .. {fmt(k0['p95'], 'N/rad')}",
                f"in spec as built {t['yield_as_built']:.1%}, adjusted {t['yield_adjusted']:.1%}, over the life "
                f"{self.sheet['verdict'].get('yield_life', t['yield_life']):.1%} (required: at least "
                f"{t['yield_min']:.1%}, [tolerances] yield_min)",
            ]
            shares = [x for x in t["failure_shares"].get("adjusted", []) if x["share"] > 0]
            if shares:
                out.append(
                    "failing after adjustment (share of the units, the worst first): "
                    + ", ".join(f"{criterion(x['name'])} {x['share']:.1%}" for x in shares[:4])
                )
        return out

    def report(self) -> str:
        """The cam, the follower spring, the realisation, the built unit (fatigue, tolerances) and the checks, in
        engineering units."""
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
            f"outline: radius {fmt(o['radius_min'], 'm')} to {fmt(o['radius_max'], 'm')}, fillets of "
            f"{fmt(o['fillet_radius'], 'm')} over {fmt(o['fillet_angle'], 'rad')} at the lobes' ends, dwell arcs on "
            f"the base circle {fmt(o['dwell_arcs'][0]['radius'], 'm')}, direction change at the joins "
            f"{fmt(o['join_slope_change'], 'rad')}, least clearance to the rollers {fmt(o['roller_clearance'], 'm')}, "
            f"chords within {fmt(o['chord_deviation'], 'm')} of the surface",
            *(
                [
                    f"follower assembly: reaches {fmt(a['housing_radius_needed'], 'm')} from the axis (spring seat "
                    f"{fmt(a['spring_seat'], 'm')}, guide's end {fmt(a['guide_end'], 'm')}), "
                    + (
                        "no [envelope] housing_radius given"
                        if a["housing_radius"] is None
                        else f"housing_radius {fmt(a['housing_radius'], 'm')}"
                    )
                ]
                if (a := s.get("follower_assembly"))
                else []
            ),
            f"max force error: given {fmt(g['max_force_error'], 'N')}, realised {fmt(m['max_force_error'], 'N')}; "
            f"K_ACFS(0) given {fmt(g['stiffness_at_zero'], 'N/rad')}, realised {fmt(m['stiffness_at_zero'], 'N/rad')}",
            *self._built_lines(),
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
    fat = cam_fatigue(problem, best.design, best.spring)  # the follower springs and the bar under [duty]
    assembly = FollowerAssembly.of(problem, best.design, best.spring)
    checks = tuple(evaluation.checks) + outline_checks(problem, shape) + tuple(best.spring_checks)
    checks += (assembly.check(),)
    checks += tuple(p.check for p in (fat.springs, fat.bar) if p is not None)  # block stress: a spring check
    spec = tolerance_spec(best.evaluation.problem, best.design, best.spring, best.service)
    tolerance = analyse_tolerances(spec)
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
        "limit the stroke to +-q_H by end stops: the force law holds over the lobes only; at the end stops each "
        "roller seats in its fillet (outline.fillets: the roller's own circle there, radius r_r), and the dwell arcs "
        "on the base circle join the fillets tangent-continuously (outline.join_slope_change)",
        "follower assembly: "
        + FOLLOWER_ASSEMBLY_MODEL
        + (
            f"; it reaches {fmt(assembly.housing_radius_needed, 'm')} from the axis: the housing radius it needs "
            "(no [envelope] housing_radius to check it against)"
            if assembly.housing_radius is None
            else ""
        ),
        "set the preload on assembly by the installed length (shim) at q = 0: follower_spring."
        "installed_length_at_zero, or the follower force there, follower_spring.force_at_zero",
        "no shaft bore is drawn: bore, key or clamp to the LSM shaft",
        "closed loop not verified by export: synth verify buildable.json verifies it, its [dynamics] J2 with the "
        "followers (inertia.J2_used); the cam disc's inertia (inertia.cam_inertia) belongs to the LSM input terminal "
        "J_in that [dynamics] J1 holds"
        if problem.dynamics is not None
        else "closed loop not verified: the problem has no [dynamics]",
        CamInertia.NOT_COUNTED,
        *tolerance_notes(tolerance),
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
        fatigue=fat,
        tolerance=tolerance,
        assembly=assembly,
    )
    return CamExport(
        sheet,
        realised_problem,
        given,
        best.design,
        best.spring,
        best.service,
        checks,
        evaluation,
        shape,
        tolerance=tolerance,
        fatigue=fat,
    )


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
    fatigue: FatigueResult | None = None,
    tolerance: CamToleranceResult | None = None,
    assembly: FollowerAssembly | None = None,
) -> dict:
    """The cam's parameter sheet (JSON-able, SI): header, torsion bar, cam, outline, follower spring, the follower
    assembly's envelope (``follower_assembly``), parts,
    materials, the moving parts' inertia (``inertia``: with ``[dynamics]`` the J1 and J2 of the file and those
    used, the problem's own with them), performance against the given design, the parts' fatigue under ``[duty]``
    (``fatigue``), the drawn tolerances (``tolerances``) and their analysis (``tolerance_analysis``), checks,
    verdict (:data:`VERDICT_RULE`: with a tolerance analysis the springs' export's rule on its yield), notes."""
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
        "max_load_stress": stress_max_load(spring),
        "max_load_least_working_length": float(
            spring.rate * (spring.free_length - least_working_length(spring, cyclic))
        ),
        "max_load_rule": MAX_LOAD_RULE,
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
            "order": "counter-clockwise in the cam's frame: lobe 1 (centred on +x) from q = +q_H to -q_H, its end "
            "fillet, the dwell arc, lobe 2's start fillet, lobe 2, ...; at q = 0 follower k sits on lobe k's axis, at "
            "2 pi (k - 1) / N",
            "radius_min": shape.radius_min,
            "radius_max": shape.radius_max,
            "dwell_arcs": [dict(a) for a in shape.arcs],
            "fillets": [dict(f) for pair in shape.fillets for f in pair],
            "fillet_radius": shape.fillet_radius,
            "fillet_angle": shape.fillet_angle,
            "join_slope_change": shape.join_slope_change,
            "roller_clearance": shape.roller_clearance,
            "chord_deviation": shape.chord_deviation,
            "note": "after each lobe's last contact point the roller's own circle at the end stop (a concave fillet of "
            "radius r_r about the roller's centre there, on the follower's axis at the pitch radius R_b + r_r) down "
            "to the base circle R_b, then the dwell arc on the base circle to the next lobe's fillet: "
            "tangent-continuous at every join (join_slope_change); no roller cuts the outline over the stroke "
            "(roller_clearance: 0 at the contact); at the end stops the roller seats in its fillet",
            "files": {"drawing": "cam.dxf", "table": "cam_profile.csv"},
            "dxf_layers": {k: v[2] for k, v in LAYERS.items()},
            "dxf_units": "mm ($INSUNITS 4), DXF R2010",
        },
        "follower_spring": follower,
        "follower_assembly": None if assembly is None else assembly.to_json(),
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
        "fatigue": (fatigue or FatigueResult()).to_json(),
        **({} if tolerance is None else {"tolerances": drawn_tolerances(tolerance.spec)}),
        "tolerance_analysis": None if tolerance is None else tolerance.to_json(),
        "verdict": (
            {
                "passed": not failed,
                "rule": VERDICT_RULE,
                "failed_checks": [c.name for c in failed],
                "reasons": [c.describe() for c in failed],
            }
            if tolerance is None
            else {**export_verdict(checks, tolerance, None, tolerance.spec.yield_min), "rule": VERDICT_RULE}
        ),
        "notes": list(notes),
    }


def drawn_tolerances(spec: CamToleranceSpec) -> dict:
    """The sheet's ``tolerances``: what the drawings state, each band (lower, upper; SI) with its source, and the
    Monte Carlo's settings; the keys of ``[tolerances]`` that give the same bands again (``l_st``: the preload's
    setting) in ``problem_keys``."""
    bands = {
        b.name: {"lower": b.lower, "upper": b.upper, "unit": _unit_of(b.name), "source": b.source}
        for b in (spec.form, *spec.bands)
    }
    bands["profile_form"]["control_points"] = spec.form_points
    return {
        "bands": bands,
        "problem_keys": {TOLERANCE_KEYS[b.name]: [b.lower, b.upper] for b in spec.bands if b.name in TOLERANCE_KEYS},
        "distribution": spec.distribution,
        "samples": spec.samples,
        "seed": spec.seed,
        "yield_min": spec.yield_min,
        "max_force_error": spec.limit("max_force_error"),
        "relaxation": None if spec.relaxation is None else spec.relaxation.interval,
    }


def tolerance_notes(result: CamToleranceResult) -> list:
    """What the sheet's notes say of the tolerance analysis: the yield's most failed requirement, and how much of
    the built force error and K_ACFS(0) the form tolerance makes (its variance share)."""
    out = []
    worst = result.worst_failure("adjusted")
    if worst is not None:
        out.append(
            f"tolerances: {worst[1]:.1%} of the adjusted units fail {criterion(worst[0])}; the profile study "
            "(tolerance_analysis.profile_study) gives the yield and the force error at finer form tolerances"
        )
    bar = result.failures.get("adjusted", {}).get("shear_stress", 0.0)
    if bar > 0.1 and result.spec.band("d").upper <= 0:
        out.append(
            f"{bar:.0%} of the units' bars are above tau_P: the design's bar is at its allowable stress and h9 puts "
            "every bar at or below the nominal d; grind it with its band above the nominal ([tolerances] d = "
            '["0 mm", "<IT9>"]) or choose a d with margin (T\' moves: the preload\'s adjustment restores K_ACFS(0))'
        )
    relaxed = result.nominal_failing.get("relaxed")
    if relaxed and result.spec.relaxation is not None:
        r = result.spec.relaxation
        out.append(
            f"the follower springs relax by {r.interval:.1%} of F_max ({fmt(r.drift, 'N')}) before a re-adjustment: "
            f"the nominal unit then fails {', '.join(relaxed)} (K_ACFS(0) moves with c0 by N k_f s''(0) / R); "
            "re-adjust the preload within the life ([duty] readjust_interval) or pre-set the springs"
        )
    for metric in ("max_force_error_adjusted", "stiffness_at_zero"):
        share = result.shares.get(metric, {}).get("variance_share", {}).get("profile_form")
        if share is not None and share > 0.5:
            out.append(
                f"the profile's form error makes {share:.0%} of the variance of {metric}: K_ACFS = [T' + N k_f (s'^2 "
                "+ x s'')] / R weighs the lift's curvature error by the follower's whole compression x"
            )
    return out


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
                *(
                    [
                        ["fillets: radius (the roller's)", _f(o["fillet_radius"], "m", 7)],
                        ["fillets: angle each (the pressure angle at q = +-q_H)", _f(o["fillet_angle"], "rad")],
                    ]
                    if o.get("fillets")
                    else []
                ),
                ["dwell arcs: radius (about the shaft)", _f(o["dwell_arcs"][0]["radius"], "m", 7)],
                ["dwell arcs: span each", _f(o["dwell_arcs"][0]["span"], "rad")],
                ["largest change of direction at a join", _f(o["join_slope_change"], "rad")],
                *(
                    [["least clearance to the rollers over the stroke", _f(o["roller_clearance"], "m")]]
                    if o.get("roller_clearance") is not None
                    else []
                ),
                ["chords' largest deviation from the surface", _f(o["chord_deviation"], "m")],
                ["drawing", o["dxf_units"]],
            ],
        ),
        "",
        md_line(o["note"]) + ".",
        "",
        *_arc_lines(o),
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
        *_max_load_lines(sheet["follower_spring"]),
        *_assembly_lines(sheet.get("follower_assembly")),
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
        "## Fatigue ([duty])",
        "",
        md_table(["part", "quantity", "value"], fatigue.table_rows(sheet.get("fatigue"))),
        "",
    ]
    lines += tolerance_lines(sheet.get("tolerance_analysis"))
    lines += [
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


def _survives(part: str, passed: bool) -> str:
    verb = "survive" if part.endswith("s") else "survives"
    return verb if passed else "cannot survive"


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
        md_table(
            ["quantity", "lower", "upper", "source"],
            [
                [
                    b["name"] + (f" ({t['form_points']} control angles)" if b["name"] == "profile_form" else ""),
                    _f(b["lower"], unit_of.get(b["unit"], "m")),
                    _f(b["upper"], unit_of.get(b["unit"], "m")),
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
    rows = []
    for name, m in t["metrics"].items():
        u = m["unit"]
        rows.append(
            [
                METRIC_LABELS.get(name, name),
                _f(m["nominal"], u),
                _f(m["p05"], u),
                _f(m["median"], u),
                _f(m["p95"], u),
                _f(m["min"], u) + " .. " + _f(m["max"], u),
                _f(m["worst_low"], u) + " .. " + _f(m["worst_high"], u),
            ]
        )
    lines += [
        md_table(["metric", "nominal", "5 %", "median", "95 %", "sample range", "worst case (first order)"], rows),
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
            md_table(["metric", "R^2", "shares"], shares),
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
            md_table(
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
    rows = []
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
    return [
        "The arcs of the outline in its order (angles about each arc's own centre, counter-clockwise positive; a "
        "fillet turns clockwise, concave: the roller's circle at the end stop):",
        "",
        md_table(["arc", "centre (x, y)", "radius", "from angle", "to angle", "from point (x, y)"], rows),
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
        md_table(
            ["quantity", "value"],
            [
                ["roller centre at q = 0", _f(a["roller_centre"], "m")],
                ["spring's inner seat (the roller's outer edge)", _f(a["roller_outer"], "m")],
                ["spring's installed length at q = 0", _f(a["installed_length"], "m")],
                ["spring's outer seat (fixed over the stroke)", _f(a["spring_seat"], "m")],
                ["the seat's outer corner, hypot(seat, D_e / 2)", _f(a["spring_corner"], "m")],
                ["guide's outer end", _f(a["guide_end"], "m")],
                ["assembly's outer end on its axis", _f(a["outer_end"], "m")],
                ["housing radius needed", _f(a["housing_radius_needed"], "m")],
                ["[envelope] housing_radius", "not given (not checked)" if housing is None else _f(housing, "m")],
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
