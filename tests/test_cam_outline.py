"""The cam's outline for manufacture (issue 22, item 3; synth.manufacture.cam.outline and drawing): after each lobe's
last contact point the roller's own circle at the end stop (a concave fillet of radius r_r) down to the base circle
R_b, the dwell arc on the base circle to the next lobe's fillet. Everything here is read back from the DXF (ezdxf)
and the profile table's rows and checked by geometry of its own: the arcs decoded from their bulges, the outline
sampled densely, each roller's circle over the stroke from the pitch radius R_b + r_r + s(q) on its axis.

The designs are fixed hand designs (the frictionless optima of liu2018_cam and liu2018_cam_ideal, written out), so
that the figures do not move with the solver: an outline of dwell arcs at the lobes' last contact radius (63.888 mm
and 67.831 mm) cuts 0.314 mm and 0.462 mm into the rollers at the end stops."""

from __future__ import annotations

import functools
import io
import math

import ezdxf
import numpy as np
import pytest

from synth.manufacture.cam import drawing, outline, profile_rows
from synth.model.cam import CamDesign

Q_H = math.radians(15)
BAR = {"T_prime": 144.5278, "q_st": 0.34595, "d": 9.4007e-3, "L_tor": 0.4, "R": 0.1, "stroke": Q_H}
DESIGNS = {
    "liu2018_cam": {
        "base_radius": 0.06357469112605618,
        "roller_radius": 0.004121301787518371,
        "follower_rate": 14534.597991833622,
        "follower_preload": 0.047701654588077756,
        "lift": tuple(
            1e-3 * s
            for s in (3.44027692, 3.38913625, 3.23547333, 2.97829381, 2.61273439, 2.12986567, 1.54307884, 0.83155818, 0)
        ),
        "followers": 2,
    },
    "liu2018_cam_ideal": {
        "base_radius": 0.06736884527235015,
        "roller_radius": 0.003799669129058665,
        "follower_rate": 51100.30339422504,
        "follower_preload": 0.009847009818841733,
        "lift": tuple(
            1e-3 * s
            for s in (4.07598311, 4.02157371, 3.85696577, 3.57821815, 3.17816133, 2.6450205, 1.95824824, 1.09386361, 0)
        ),
        "followers": 2,
    },
}
DESIGNS["three_followers"] = {**DESIGNS["liu2018_cam"], "followers": 3}
#: The old outline's intrusion into the roller at the end stops (the lobe-end contact radius less R_b), m.
OLD_INTRUSION = {"liu2018_cam": 0.3135e-3, "liu2018_cam_ideal": 0.4620e-3}


def _design(name: str) -> CamDesign:
    return CamDesign(**BAR, **DESIGNS[name], roller_width=0.012)


@functools.cache
def _drawn(name: str) -> tuple:
    """(name, design, the DXF's outline vertices (x, y, bulge) in m, the profile table's columns)."""
    design = _design(name)
    shape = outline(design)
    doc = ezdxf.read(io.StringIO(drawing(design, shape, name).decode("utf-8")))
    (poly,) = doc.modelspace().query('LWPOLYLINE[layer=="CAM_OUTLINE"]')
    assert poly.closed
    v = np.array(poly.get_points("xyb"), float)
    v[:, :2] *= 1e-3  # the drawing is in mm
    rows = profile_rows(shape)
    table = {k: np.array([r[k] for r in rows], float) for k in rows[0]}
    return name, design, v, table


@pytest.fixture(params=list(DESIGNS))
def drawn(request):
    return _drawn(request.param)


def _arc(a, b, bulge) -> tuple:
    """(centre, radius, start angle, sweep) of the bulge arc from a to b (the DXF's own definition)."""
    sweep = 4 * math.atan(bulge)
    chord = b - a
    c = float(np.linalg.norm(chord))
    radius = c / (2 * abs(math.sin(sweep / 2)))
    # the centre lies on the chord's bisector, to the left of a -> b for a counter-clockwise arc
    normal = np.array([-chord[1], chord[0]]) / c
    centre = (a + b) / 2 + normal * math.copysign(radius * math.cos(sweep / 2), bulge)
    start = math.atan2(a[1] - centre[1], a[0] - centre[0])
    return centre, radius, start, sweep


def _segments(v) -> list:
    """Every segment of the closed polyline: (a, b, bulge)."""
    return [(v[i, :2], v[(i + 1) % len(v), :2], v[i, 2]) for i in range(len(v))]


def _samples(v, per_arc: int = 801) -> np.ndarray:
    """The outline's points: every vertex (the lobes' surface points are the exact surface) and every arc sampled
    densely (exact arcs, not chords)."""
    pts = [v[:, :2]]
    for a, b, bulge in _segments(v):
        if bulge != 0:
            centre, radius, start, sweep = _arc(a, b, bulge)
            t = start + np.linspace(0.0, sweep, per_arc)
            pts.append(centre + radius * np.stack([np.cos(t), np.sin(t)], -1))
    return np.concatenate(pts)


def _rollers(design: CamDesign, table: dict, q) -> np.ndarray:
    """Every follower's roller centre at the cam angles q (q, follower, xy): on its axis at -q + 2 pi k / N, at
    the pitch radius R_b + r_r + s(q), s interpolated in the table's lift (exact at its angles)."""
    one = table["lobe"] == 1
    order = np.argsort(table["angle"][one])
    s = np.interp(q, table["angle"][one][order], table["lift"][one][order])
    rho = design.base_radius + design.roller_radius + s
    n = design.followers
    theta = -np.asarray(q)[:, None] + 2 * math.pi * np.arange(n)[None, :] / n
    return np.stack([rho[:, None] * np.cos(theta), rho[:, None] * np.sin(theta)], -1)


def _distances(centres: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance of every roller centre (q, follower) to every outline point (the last axis), m."""
    return np.hypot(centres[..., None, 0] - pts[:, 0], centres[..., None, 1] - pts[:, 1])


def _clearance(design: CamDesign, table: dict, v, q) -> np.ndarray:
    """The least distance of the outline's points from each roller's circle (q, follower), m."""
    pts = _samples(v)
    out = [_distances(_rollers(design, table, q[i : i + 50]), pts).min(axis=-1) for i in range(0, len(q), 50)]
    return np.concatenate(out) - design.roller_radius


def test_the_dxf_outline_matches_the_profile_table_within_0_01_mm_over_the_lobes(drawn):
    _, design, v, table = drawn
    n, per = design.followers, int(np.sum(table["lobe"] == 1))
    assert len(v) == n * (per + 2)  # each lobe's points, then the fillet's end and the dwell arc's end
    lobes = v.reshape(n, per + 2, 3)[:, :per]
    gap = np.hypot(lobes[..., 0].ravel() - table["cam_x"], lobes[..., 1].ravel() - table["cam_y"])
    assert gap.max() < 1e-5  # 0.01 mm
    assert np.all(lobes[:, :-1, 2] == 0)  # the lobes are the table's points; the arcs are bulges


def test_the_fillets_are_the_rollers_at_the_end_stops_and_the_dwell_arcs_the_base_circle(drawn):
    _, design, v, table = drawn
    n, per = design.followers, int(np.sum(table["lobe"] == 1))
    r_b, r_r = design.base_radius, design.roller_radius
    arcs = [_arc(a, b, bulge) for a, b, bulge in _segments(v) if bulge != 0]
    assert len(arcs) == 3 * n
    for k in range(n):
        end, dwell, start = arcs[3 * k : 3 * k + 3]
        # lobe k+1's end (q = -q_H): the roller's centre on its axis at +q_H, at R_b + r_r (the lift is 0 there)
        for (centre, radius, _, sweep), theta in ((end, Q_H), (start, 2 * math.pi / n - Q_H)):
            theta += 2 * math.pi * k / n
            assert np.allclose(centre, (r_b + r_r) * np.array([math.cos(theta), math.sin(theta)]), rtol=0, atol=1e-9)
            assert radius == pytest.approx(r_r, abs=1e-9) and sweep < 0  # clockwise: concave
        centre, radius, a0, sweep = dwell
        assert np.allclose(centre, 0, atol=1e-9) and radius == pytest.approx(r_b, abs=1e-9)
        assert math.degrees(sweep) == pytest.approx(360 / n - 30, abs=1e-6)  # from +q_H to the next lobe's -q_H
    # the fillet turns through the pressure angle at the stroke's end, tan(alpha) = |d rho / dq| / rho (the table)
    one = table["lobe"] == 1
    q, rho = table["angle"][one][:-4:-1], table["pitch_radius"][one][:-4:-1]  # q = -q_H and the next two inside
    h = q[1] - q[0]
    slope = (-3 * rho[0] + 4 * rho[1] - rho[2]) / (2 * h)
    assert abs(arcs[0][3]) == pytest.approx(math.atan(abs(slope) / rho[0]), abs=1e-5)
    assert arcs[0][3] == pytest.approx(arcs[2][3], abs=1e-12)  # both ends alike (the lift is even)
    lobes = v.reshape(n, per + 2, 3)
    # each fillet ends on the base circle at the roller's lowest point, on the follower's axis
    low = lobes[:, per, :2]
    assert np.allclose(np.hypot(low[:, 0], low[:, 1]), r_b, rtol=0, atol=1e-12)


def _direction(p0, p1, p2) -> np.ndarray:
    """The curve's unit tangent at p0 away from p1, p2 (equally spaced points: a second-order difference)."""
    t = 3 * p0 - 4 * p1 + p2
    return t / np.linalg.norm(t)


def _arc_tangent(arc, at_end: bool) -> np.ndarray:
    centre, radius, start, sweep = arc
    t = start + (sweep if at_end else 0.0)
    return math.copysign(1.0, sweep) * np.array([-math.sin(t), math.cos(t)])


def test_the_outline_is_tangent_continuous_at_every_join(drawn):
    _, design, v, table = drawn
    n, per = design.followers, int(np.sum(table["lobe"] == 1))
    lobes = v.reshape(n, per + 2, 3)
    arcs = [_arc(a, b, bulge) for a, b, bulge in _segments(v) if bulge != 0]

    def angle(u, w):
        return math.atan2(abs(u[0] * w[1] - u[1] * w[0]), float(np.dot(u, w)))

    for k in range(n):
        end, dwell, start = arcs[3 * k : 3 * k + 3]
        pts, nxt = lobes[k, :per, :2], lobes[(k + 1) % n, :per, :2]
        t_end = _direction(pts[-1], pts[-2], pts[-3])  # onward at the lobe's last point
        t_start = -_direction(nxt[0], nxt[1], nxt[2])  # arriving at the next lobe's first point
        assert angle(t_end, _arc_tangent(end, False)) < 1e-5
        assert angle(_arc_tangent(end, True), _arc_tangent(dwell, False)) < 1e-9
        assert angle(_arc_tangent(dwell, True), _arc_tangent(start, False)) < 1e-9
        assert angle(_arc_tangent(start, True), t_start) < 1e-5


def test_the_whole_outline_stays_clear_of_every_roller_over_the_stroke_and_at_the_end_stops(drawn):
    name, design, v, table = drawn
    q = np.unique(np.concatenate([np.linspace(-Q_H, Q_H, 401), table["angle"]]))  # the table's angles among them
    clear = _clearance(design, table, v, q)
    assert clear.min() >= -1e-9
    # the roller touches the outline at its contact point only: the points within 0.1 um of a roller's circle lie
    # within 1 mm of that roller's contact point (the table's), at every angle of the table inside the stroke
    pts = _samples(v)
    one = table["lobe"] == 1
    inside = np.abs(table["angle"][one]) < Q_H - 1e-12
    qs = table["angle"][one][inside][::10]
    centres = _rollers(design, table, qs)
    near = _distances(centres, pts) < design.roller_radius + 1e-7
    n = design.followers
    for i, qi in enumerate(qs):
        for k in range(n):
            row = np.flatnonzero(one)[inside][::10][i] + k * int(one.sum())  # lobe k+1's row at this angle
            contact = np.array([table["cam_x"][row], table["cam_y"][row]])
            assert table["angle"][row] == qi and near[i, k].any()
            assert np.hypot(*(pts[near[i, k]] - contact).T).max() < 1e-3
    # at the end stops the roller seats in its fillet: the fillet's points lie on the roller's circle
    ends = _rollers(design, table, np.array([-Q_H, Q_H]))
    d = _distances(ends, pts)
    assert d.min() >= design.roller_radius - 1e-9
    seated = (np.abs(d - design.roller_radius) < 1e-9).sum(axis=-1)
    assert np.all(seated > 700)  # a whole arc (801 samples each), not a point


@pytest.mark.parametrize("name", list(OLD_INTRUSION))
def test_an_outline_of_dwell_arcs_at_the_lobe_end_radius_cuts_into_the_roller(name):
    """The test's own geometry on the old outline (each lobe's end joined to the next by an arc about the shaft at
    its last contact point's radius): it finds the reviewers' intrusion."""
    _, design, v, table = _drawn(name)
    n, per = design.followers, int(np.sum(table["lobe"] == 1))
    lobes = v.reshape(n, per + 2, 3)[:, :per].copy()
    for k in range(n):
        a, b = lobes[k, -1, :2], lobes[(k + 1) % n, 0, :2]
        span = (math.atan2(b[1], b[0]) - math.atan2(a[1], a[0])) % (2 * math.pi)
        lobes[k, -1, 2] = math.tan(span / 4)
    old = lobes.reshape(-1, 3)
    clear = _clearance(design, table, old, np.array([-Q_H, Q_H]))
    assert clear.min() == pytest.approx(-OLD_INTRUSION[name], abs=1e-6)
