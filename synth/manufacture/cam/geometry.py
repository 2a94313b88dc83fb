"""The cam's outline for manufacture: the lobes, the fillets and dwell arcs between them, the profile table and
the outline's checks.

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

**The profile table** (:func:`profile_rows`): ``cam_profile.csv``, the outline's lobe vertices in the drawing's
order (lobe 1 from q = +q_H to -q_H, then lobe 2, ...), SI and full precision: the lobe, the cam angle q at
which that point is the follower's contact, the lift, the pitch radius, the cam-surface point (x, y in the cam's
frame, its polar radius and angle) and the pitch point; the fillets and dwell arcs are in the sheet
(``outline.fillets``, ``outline.dwell_arcs``: centres, radii, angles). Over the stroke of every lobe, not the full
revolution (the arcs are no profile). The file's header names each
column with its SI unit (``lobe, angle_rad, lift_m, pitch_radius_m, cam_x_m, cam_y_m, cam_radius_m, cam_angle_rad,
pitch_x_m, pitch_y_m``: :func:`synth.optimise.cam.csv_name`); :func:`profile_rows` and ``to_pandas("profile")``
keep the bare names.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from synth.checks import Check
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from synth.problem.cam import CamProblem

#: Points of each lobe in the outline, the drawing and the profile table (as ``cam_profile.csv`` of evaluate).
POINTS = 721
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


#: The least clearance of the outline from the rollers the check ``outline_clearance`` allows: round-off, m.
CLEARANCE_TOLERANCE = 1e-9


def outline_checks(problem: CamProblem, shape: Outline) -> tuple:
    """The outline's checks: no roller cuts it over the stroke (``outline_clearance``) and a cutter of
    ``cam.min_radius`` fits the fillets (``outline_fillet_radius``)."""
    out = []
    if shape.roller_clearance is not None:
        out.append(
            Check(
                name="outline_clearance",
                value=shape.roller_clearance,
                limit=0.0,
                sense=">=",
                unit="m",
                note="least distance of the outline (the lobes' surface points, the fillets and dwell arcs) from a "
                "roller's circle, every follower at every angle of cam_profile.csv over the stroke: 0 at the contact, "
                "below 0 the outline cuts into the roller",
                tolerance=CLEARANCE_TOLERANCE,
                where="stroke",
            )
        )
    if shape.fillet_radius is not None:
        out.append(
            Check(
                name="outline_fillet_radius",
                value=shape.fillet_radius,
                limit=float(problem.cam.min_radius),
                sense=">=",
                unit="m",
                note="the fillets' concave radius (the roller's, r_r) at least the cutter's",
                key="cam.min_radius",
            )
        )
    return tuple(out)
