"""Hinge positions of the springs for the drawing, the real spring bodies between their seats, and what they
need: seat swing, coil overhang, collision of neighbours, envelope, mass and inertia (issue "The built unit").

Layout (the paper's prototype, section 2.2.6 step 4): the springs sit in two axial groups; in each
group they are equally spaced around the axis. With the split-offset layout (model.md section 1b)
group A holds the springs whose inner hinge is at +phi from its outer hinge, group B those at -phi,
so each group is rotationally symmetric and loads the shaft with a torque but no radial force. An odd
spring count (phi = 0 only) is one group. The groups lie in two planes along the LSM axis and their
outer hinges share the angles, so only springs of one group can touch each other.

Angles are measured at q = 0 from the first outer hinge, positive in the sense of positive q; at an
angle q the inner hinges have turned by q relative to the outer ones (l_i(q) = sqrt(r^2 + e^2 -
2 e r cos(q + s_i phi)), Eq. 22).

The spring between its seats (:func:`built_geometry`). The model's compression delta = l0 - l_st + l(phi)
- l(q) (Eq. 24) makes the spring's own length l0 - delta = l(q) + (l_st - l(phi)): longer than the pin
distance l(q) by the constant c = l_st - l(phi) over the whole stroke (liu2018_example: 77.02 - 70 =
7.02 mm). The seats are laid out symmetrically: each coil face sits c/2 beyond its pivot along the spring
axis (outward, away from the other pivot; inward when c < 0). A coil that overhangs its pivot (c > 0)
surrounds the pivot's line, so no pin can pass through it: its seat is a trunnion cup (:data:`SEAT_RULES`)
whose bottom carries the coil face, whose wall surrounds the coil's end and whose two trunnion stubs, on
the pivot's axis outside the coil, turn in the frame's (or the disc's) clevis. A coil shorter than its
pin distance (c <= 0) sits on a flat seat with an eye lug on the pin. Each seat turns on its pivot with
the spring axis: against the frame at the outer pivot, against the disc at the inner one (the seat swing,
:func:`axis_angles`).

Spring groups (issue 21): every group's springs sit where :func:`synth.model.layout.spring_positions` puts
them, plane A holding every group's half at +phi_g, plane B every group's half at -phi_g, the groups
interleaved; each group's assemblies have its own spring, seats and pins (:class:`GroupsGeometry`), and the
bodies of any two springs of a plane, of any groups, are checked against each other.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from synth.checks import Check
from synth.manufacture.springs import SpringsView, for_group, group_springs, springs_with
from synth.materials import BEARINGS, PIN_SHEAR_STRESS, hinge_friction_of, pin_diameter
from synth.model import assembly, lsm
from synth.model.design import Design
from synth.model.layout import spring_positions

#: The seat rules of :func:`seats_for`, SI (a design allowance of this tool; confirm on the drawing).
SEAT_RULES = {
    "density": 7850.0,  # steel seats, kg/m^3
    "wall": 2e-3,  # cup wall, m
    "bottom_min": 2e-3,  # least bottom (plate) thickness, m; else half the wire diameter
    "clearance_min": 0.5e-3,  # least radial clearance of the coil in its cup, m; else 2 % of D_e
    "guide_rod_ratio": 0.8,  # guide-rod diameter / coil inner diameter ([hinges] guide = "rod")
}
#: Where the seat rules come from, in words (the sheet states it).
SEAT_SOURCE = (
    "seats laid out by synth: coil faces c/2 beyond each pivot (c = l_st - l(phi)); a coil that overhangs its "
    "pivot sits in a steel trunnion cup (bore D_e + 2 max(0.5 mm, 0.02 D_e), wall 2 mm, bottom max(2 mm, d/2), "
    "depth c/2 + the pin diameter, trunnion stubs of the pin diameter), a shorter one on a flat seat "
    "(diameter D_e, thickness max(2 mm, d/2)) with an eye lug of twice the pin diameter; pins as [hinges] "
    "(or a plain bushing's least pin at springs.max_load, synth.materials.pin_diameter) (check)"
)


def groups(n_springs: int) -> list:
    """The springs of each group as (group name, offset sign, count)."""
    if n_springs % 2:
        return [("A", 0.0, n_springs)]
    return [("A", 1.0, n_springs // 2), ("B", -1.0, n_springs // 2)]


def hinge_table(design: Design) -> list:
    """One row per spring: group, offset sign, outer and inner hinge angle (rad) and radius (m), and
    the hinge coordinates at q = 0 (m; x along the first outer hinge).

    A design of more than one spring group (issue 21): every group's springs where
    :func:`synth.model.layout.spring_positions` puts them (plane A every group's half at +phi_g, plane B the
    half at -phi_g, the groups interleaved), each with its group's e, r and phi; ``group`` is then the spring
    group (1-based) and ``plane`` the axial plane ("A", "B")."""
    if design.more_groups:
        return _group_hinge_table(design)
    rows, number = [], 1
    for name, sign, count in groups(int(round(design.n_springs))):
        for j in range(count):
            theta = 2 * math.pi * j / count
            inner = theta + sign * design.phi
            rows.append(
                {
                    "spring": number,
                    "group": name,
                    "offset_sign": int(sign) if sign else 0,
                    "outer_angle": theta,
                    "inner_angle": inner,
                    "e": design.e,
                    "r": design.r,
                    "outer_x": design.e * math.cos(theta),
                    "outer_y": design.e * math.sin(theta),
                    "inner_x": design.r * math.cos(inner),
                    "inner_y": design.r * math.sin(inner),
                }
            )
            number += 1
    return rows


def _group_hinge_table(design: Design) -> list:
    rows = []
    for number, (g, sign, plane, theta) in enumerate(spring_positions(design), start=1):
        grp = design.groups[g - 1]
        e, r = float(grp.e), float(grp.r)
        inner = theta + sign * float(grp.phi)
        rows.append(
            {
                "spring": number,
                "group": g,
                "plane": plane,
                "offset_sign": int(sign) if sign else 0,
                "outer_angle": theta,
                "inner_angle": inner,
                "e": e,
                "r": r,
                "outer_x": e * math.cos(theta),
                "outer_y": e * math.sin(theta),
                "inner_x": r * math.cos(inner),
                "inner_y": r * math.sin(inner),
            }
        )
    return rows


def _segment_distance(p1, p2, q1, q2) -> np.ndarray:
    """Least distance between segments p1-p2 and q1-q2 in the plane (arrays of points, shape (..., 2))."""

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d = np.minimum.reduce(
        [_point_segment(p1, q1, q2), _point_segment(p2, q1, q2), _point_segment(q1, p1, p2), _point_segment(q2, p1, p2)]
    )
    r, s = p2 - p1, q2 - q1
    den = cross(r, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(q1 - p1, s) / den
        u = cross(q1 - p1, r) / den
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(crossing, 0.0, d)


def _point_segment(p, a, b):
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _hinges(design: Design, q, theta: float, sign: float):
    """Outer and inner hinge of the spring whose outer hinge is at ``theta``, at the angles ``q``, (N, 2) each."""
    outer = np.stack([np.full_like(q, design.e * math.cos(theta)), np.full_like(q, design.e * math.sin(theta))], -1)
    a = theta + sign * design.phi + q
    return outer, np.stack([design.r * np.cos(a), design.r * np.sin(a)], -1)


def neighbour_distance(design: Design, stroke: float, points: int = 61) -> float | None:
    """Least distance between the pin-to-pin segments of neighbouring springs of one group over -q_H..q_H, m.

    The segment between the hinges only: the coil is c = l_st - l(phi) longer than its pin distance and
    reaches c/2 beyond each pin, its seats further (:func:`built_geometry` checks the real bodies, the
    ``spring_collision`` check). A quick measure of the room for choosing a spring. None when a group has
    one spring.
    """
    if design.more_groups:
        rooms = [room for room in group_rooms(design, stroke, points) if room is not None]
        return min(rooms) if rooms else None
    q = np.linspace(-stroke, stroke, points)
    best = math.inf
    for _, sign, count in groups(int(round(design.n_springs))):
        if count < 2:
            continue
        step = 2 * math.pi / count
        ends = [_hinges(design, q, j * step, sign) for j in (0, 1)]
        best = min(best, float(np.min(_segment_distance(ends[0][1], ends[0][0], ends[1][1], ends[1][0]))))
    return None if math.isinf(best) else best


def _neighbours(design: Design) -> list:
    """The neighbouring springs in each plane of a design of spring groups: pairs of (index into
    :func:`~synth.model.layout.spring_positions`, its entry), each spring with the next counter-clockwise."""
    positions = list(enumerate(spring_positions(design)))
    out = []
    for plane in ("A", "B"):
        ring = sorted((s for s in positions if s[1][2] == plane), key=lambda s: s[1][3])
        if len(ring) >= 2:
            out += list(zip(ring, ring[1:] + ring[:1]))[: len(ring) if len(ring) > 2 else 1]
    return out


def group_rooms(design: Design, stroke: float, points: int = 61) -> tuple:
    """Per spring group of a design of more than one: the least distance between the pin-to-pin segments of a
    spring of the group and its neighbours in its plane (of any group) over -q_H..q_H, m; None for a spring
    without a neighbour. The quick measure of :func:`neighbour_distance` for choosing each group's spring; the
    real bodies are checked by :func:`built_geometry`."""
    q = np.linspace(-stroke, stroke, points)
    best = [math.inf] * design.n_groups
    for (_, a), (_, b) in _neighbours(design):
        ends = []
        for g, sign, _, theta in (a, b):
            ends.append(_hinges(design.group(g - 1), q, theta, sign))
        gap = float(np.min(_segment_distance(ends[0][1], ends[0][0], ends[1][1], ends[1][0])))
        for g in {a[0], b[0]}:
            best[g - 1] = min(best[g - 1], gap)
    return tuple(None if math.isinf(b) else b for b in best)


# -- the spring assemblies: seats, bodies, swing, collision, envelope, inertia ------------------------------
@dataclass(frozen=True)
class SeatEnd:
    """The seat at one end of a spring.

    Attributes
    ----------
    end : "inner" (on the disc's pivot, radius r) or "outer" (on the frame's, radius e)
    kind : "trunnion cup" (the coil overhangs its pivot) or "flat seat with eye"
    offset : the coil face beyond the pivot along the spring axis, outward (away from the other pivot), m
    pieces : the seat's outline in the plane: (x0, x1, half width) rectangles along the axis, x from the
        pivot outward, m
    parts : its :class:`synth.model.assembly.Part` s (mass, extent, spread)
    dimensions : the drawing's numbers, SI
    """

    end: str
    kind: str
    offset: float
    pieces: tuple
    parts: tuple
    dimensions: dict

    @property
    def mass(self) -> float:
        return float(sum(p.mass for p in self.parts))


def _seat_end(end: str, offset: float, spring, pin: float) -> SeatEnd:
    rho, d = SEAT_RULES["density"], spring.wire_diameter
    De = spring.outer_diameter
    bottom = max(SEAT_RULES["bottom_min"], d / 2)
    if offset > 0:  # the coil surrounds the pivot's line: a trunnion cup
        bore = De + 2 * max(SEAT_RULES["clearance_min"], 0.02 * De)
        outside = bore + 2 * SEAT_RULES["wall"]
        depth = offset + pin
        stub = SEAT_RULES["wall"] + pin
        parts: tuple = (
            assembly.Part(
                f"{end} cup bottom",
                rho * math.pi / 4 * outside**2 * bottom,
                end,
                offset,
                offset + bottom,
                assembly.annulus_spread(0.0, outside),
            ),
            assembly.Part(
                f"{end} cup wall",
                rho * math.pi / 4 * (outside**2 - bore**2) * depth,
                end,
                offset - depth,
                offset,
                assembly.annulus_spread(bore, outside),
            ),
            assembly.Part(f"{end} trunnion stubs", 2 * rho * math.pi / 4 * pin**2 * stub, end, 0.0, 0.0, 0.0),
        )
        pieces = ((offset - depth, offset + bottom, outside / 2),)
        dims = {
            "cup_bore": bore,
            "cup_outer_diameter": outside,
            "cup_depth": depth,
            "bottom_thickness": bottom,
            "wall_thickness": SEAT_RULES["wall"],
            "trunnion_diameter": pin,
            "trunnion_length": stub,
        }
        return SeatEnd(end, "trunnion cup", offset, pieces, parts, dims)
    back = offset + bottom
    lug = max(pin - back, 0.0)  # the eye lug from the plate's back to beyond the pin
    parts = (
        assembly.Part(f"{end} seat plate", rho * math.pi / 4 * De**2 * bottom, end, offset, back, De**2 / 16),
        assembly.Part(f"{end} eye lug", rho * 2 * pin * pin * lug, end, back, back + lug, (2 * pin) ** 2 / 12),
    )
    pieces = ((offset, back, De / 2),) + (((back, back + lug, pin),) if lug > 0 else ())
    dims = {"plate_diameter": De, "bottom_thickness": bottom, "eye_outer_diameter": 2 * pin, "eye_lug_length": lug}
    return SeatEnd(end, "flat seat with eye", offset, pieces, parts, dims)


@dataclass(frozen=True)
class Seats:
    """Both seats of a spring, its pins and (with a guide rod) the rod (:data:`SEAT_RULES`)."""

    inner: SeatEnd
    outer: SeatEnd
    pin_diameter: float
    pin_source: str
    guide_parts: tuple = ()

    @property
    def excess(self) -> float:
        """c = l_st - l(phi): how much longer the coil is than its pin distance, m (both ends together)."""
        return self.inner.offset + self.outer.offset


def seats_for(problem, design: Design, spring) -> Seats:
    """The seats of the design's springs: faces c/2 beyond each pivot, c = l_st - l(phi) (module docstring),
    pins of ``[hinges]`` (or a plain bushing's least pin at ``springs.max_load``)."""
    c = float(design.l_st - lsm.hinge_distance(design.e, design.r, design.phi))
    friction = hinge_friction_of(problem)
    if friction is not None:
        pin, source = friction.pin_diameter, f"[hinges] {friction.bearing}: {friction.sources['pin_diameter']}"
    else:
        pin = pin_diameter("plain", problem.springs.max_load)
        source = (
            f"no [hinges]: the least pin of a plain bushing at springs.max_load = {problem.springs.max_load:g} N "
            "(synth.materials.pin_diameter) (check)"
        )
    guide: tuple = ()
    if friction is not None and friction.guide == "rod":
        rod = SEAT_RULES["guide_rod_ratio"] * spring.inner_diameter
        half = SEAT_RULES["density"] * math.pi / 4 * rod**2 * design.l_st / 2
        guide = tuple(
            assembly.Part(f"{end} guide rod half", half, end, c / 2 - design.l_st / 2, c / 2, rod**2 / 16)
            for end in ("inner", "outer")
        )
    return Seats(_seat_end("inner", c / 2, spring, pin), _seat_end("outer", c / 2, spring, pin), pin, source, guide)


def assembly_parts(spring, seats: Seats) -> tuple:
    """Every :class:`~synth.model.assembly.Part` of one spring assembly: the coil, both seats, a guide rod."""
    coil = assembly.Part(
        "coil",
        float(
            assembly.spring_mass(
                spring.wire_diameter, spring.mean_diameter, spring.total_coils, spring.material.density
            )
        ),
        "coil",
        0.0,
        1.0,
        assembly.coil_spread(spring.wire_diameter, spring.mean_diameter),
    )
    return (coil,) + seats.inner.parts + seats.outer.parts + tuple(seats.guide_parts)


def _frame(design: Design, q, theta: float, sign: float):
    """Outer and inner hinge, the unit axis u from inner to outer and its normal, (N, 2) each."""
    outer, inner = _hinges(design, q, theta, sign)
    axis = outer - inner
    u = axis / np.linalg.norm(axis, axis=-1)[:, None]
    return outer, inner, u, np.stack([-u[:, 1], u[:, 0]], -1)


def outline(design: Design, seats: Seats, spring, q, theta: float = 0.0, sign: float = 1.0) -> list:
    """The spring assembly's outline in the plane at the angles ``q``: rectangles (corners (N, 4, 2)), the
    coil (D_e wide, face to face) and each seat's pieces."""
    outer, inner, u, n = _frame(design, q, theta, sign)
    rects = []

    def rect(a, b, half):
        return np.stack([a + half * n, b + half * n, b - half * n, a - half * n], -2)

    rects.append(rect(inner - seats.inner.offset * u, outer + seats.outer.offset * u, spring.outer_diameter / 2))
    for x0, x1, half in seats.inner.pieces:
        rects.append(rect(inner - x0 * u, inner - x1 * u, half))
    for x0, x1, half in seats.outer.pieces:
        rects.append(rect(outer + x0 * u, outer + x1 * u, half))
    return rects


def _signed_distance(P, Q) -> np.ndarray:
    """Signed distance between convex quadrilaterals P and Q (corners in order, (N, 4, 2)): the least distance
    when apart, minus the penetration depth (separating axes) when they overlap, m."""
    gaps = []
    for poly in (P, Q):
        for i in (0, 1):
            edge = poly[:, i + 1] - poly[:, i]
            axis = np.stack([-edge[:, 1], edge[:, 0]], -1)
            axis = axis / np.maximum(np.linalg.norm(axis, axis=-1), 1e-300)[:, None]
            p, s = np.einsum("nkd,nd->nk", P, axis), np.einsum("nkd,nd->nk", Q, axis)
            gaps.append(np.maximum(s.min(-1) - p.max(-1), p.min(-1) - s.max(-1)))
    separation = np.max(gaps, axis=0)
    apart = []
    for A, B in ((P, Q), (Q, P)):
        for k in range(4):
            for i in range(4):
                apart.append(_point_segment(A[:, k], B[:, i], B[:, (i + 1) % 4]))
    return np.where(separation > 0, np.min(apart, axis=0), separation)


def _radii(rects) -> tuple:
    """Largest and least distance of the outlines from the LSM axis, (N,) each."""
    far = np.max([np.max(np.linalg.norm(r, axis=-1), -1) for r in rects], axis=0)
    near = []
    for r in rects:
        edges = [_point_segment(np.zeros_like(r[:, 0]), r[:, i], r[:, (i + 1) % 4]) for i in range(4)]
        c = r.mean(axis=1)
        ax1, ax2 = r[:, 1] - r[:, 0], r[:, 3] - r[:, 0]
        inside = (np.abs(np.einsum("nd,nd->n", -c, ax1)) <= 0.5 * np.sum(ax1 * ax1, -1)) & (
            np.abs(np.einsum("nd,nd->n", -c, ax2)) <= 0.5 * np.sum(ax2 * ax2, -1)
        )
        near.append(np.where(inside, 0.0, np.min(edges, axis=0)))
    return far, np.min(near, axis=0)


def axis_angles(design: Design, q, sign: float = 1.0) -> tuple:
    """The spring axis' angle (inner to outer hinge) at the angles ``q`` against the frame (at the outer
    pivot) and against the disc (at the inner pivot, which has turned by q), from the hinge coordinates, rad."""
    q = np.asarray(q, float)
    outer, inner = _hinges(design, q, 0.0, sign)
    axis = outer - inner
    frame = np.unwrap(np.arctan2(axis[:, 1], axis[:, 0]))
    return frame, frame - q


@dataclass(frozen=True)
class BuiltGeometry:
    """The built unit's spring assemblies over the stroke (:func:`built_geometry`), SI.

    Attributes
    ----------
    design, stroke : the design and q_H;  seats : :class:`Seats`;  spring : the chosen spring
    q : the angles sampled over -q_H..q_H, rad
    swing : per half ("plus", "minus"; one with phi = 0): {"frame": angles, "disc": angles} against the
        frame and the disc over ``q``, rad (arrays)
    collision : the closest pair: {"clearance" (m), "q" (rad), "group", "springs" (two numbers)}, None
        without neighbours
    outer_radius, inner_radius : farthest and nearest point of the assemblies from the LSM axis over the stroke, m
    e_max : the problem's envelope.e_max, m;  inertia : :class:`synth.model.assembly.AssemblyInertia`
    housing_radius : the problem's envelope.housing_radius (the housing the assemblies sweep inside), m, or None
    pin_load : the largest spring force over the stroke, the load of each pin, N
    bearing : the bearing of [hinges] (None: no [hinges], the default pin of a plain bushing)
    """

    design: Design
    stroke: float
    seats: Seats
    spring: Any
    q: np.ndarray
    swing: dict
    collision: dict | None
    outer_radius: float
    inner_radius: float
    e_max: float
    inertia: assembly.AssemblyInertia
    housing_radius: float | None = None
    pin_load: float = 0.0
    bearing: str | None = None

    @property
    def overhang(self) -> float:
        """How far the coil reaches beyond its pivot at each end, m (the larger end; < 0: it ends short of it)."""
        return max(self.seats.inner.offset, self.seats.outer.offset)

    @property
    def coil_length_min(self) -> float:
        """The coil's shortest length between its seats over the stroke, l(q) + c, m."""
        lengths = [
            np.min(np.asarray(lsm.hinge_distance(self.design.e, self.design.r, self.q + s * self.design.phi)))
            for s in (1.0, -1.0)
        ]
        return float(min(lengths) + self.seats.excess)

    def overhang_limit(self) -> float:
        """The largest overhang per end the trunnion cups allow: their rims (c/2 + pin diameter deep) stay
        apart at the coil's shortest length, m."""
        return (self.coil_length_min - 2 * self.seats.pin_diameter) / 2

    def swing_figures(self) -> dict:
        """Per pivot, the largest over the halves: swing (max - min over the stroke) and amplitude (largest
        departure from q = 0) of the seat on its pin, rad."""
        zero = int(np.argmin(np.abs(self.q)))
        out = {}
        for where, pivot in (("frame", "outer"), ("disc", "inner")):
            angles = [v[where] for v in self.swing.values()]
            out[pivot] = {
                "against": "the frame (output terminal)" if where == "frame" else "the disc (input terminal)",
                "swing": float(max(np.max(a) - np.min(a) for a in angles)),
                "swing_amplitude": float(max(np.max(np.abs(a - a[zero])) for a in angles)),
            }
        return out

    def checks(self) -> tuple:
        """The checks of the spring assemblies (one :class:`~synth.checks.Check` each): the coil overhang
        against what its cups allow, the least clearance between neighbours, the assemblies' reach toward
        the torsion bar."""
        out = [
            Check(
                "coil_overhang",
                self.overhang,
                self.overhang_limit(),
                "<=",
                "m",
                "Eq. 24",
                "coil beyond each pivot, (l_st - l(phi))/2, seated in a trunnion cup; at most what leaves the cups' "
                "rims apart at the shortest coil length (l(q) + c - 2 pin diameters) / 2",
            )
        ]
        if self.collision is not None:
            c = self.collision
            out.append(
                PairCheck(
                    "spring_collision",
                    c["clearance"],
                    0.0,
                    ">=",
                    "m",
                    "",
                    f"least clearance between the outlines (coil D_e, seats) of springs {c['springs'][0]} and "
                    f"{c['springs'][1]} of group {c['group']} over the stroke (neighbours alike by symmetry; the "
                    "two groups lie in separate planes)",
                    where=f"springs {c['springs'][0]} and {c['springs'][1]} of group {c['group']}",
                    at=c["q"],
                )
            )
        out.append(
            Check(
                "assembly_inner_radius",
                self.inner_radius,
                self.design.d / 2,
                ">=",
                "m",
                "",
                "nearest point of the coils and seats to the LSM axis over the stroke, outside the torsion bar "
                "(the hollow input shaft carrying the inner hinges must stay inside it too)",
            )
        )
        if self.bearing is not None:  # a pin of [hinges] (given, or sized for springs.max_load) carries its load
            out += self.pin_checks()
        if self.housing_radius is not None:
            out.append(
                Check(
                    "assembly_outer_radius",
                    self.outer_radius,
                    self.housing_radius,
                    "<=",
                    "m",
                    "",
                    "farthest point of the coils and seats from the LSM axis over the stroke, inside the housing",
                    key="envelope.housing_radius",
                )
            )
        return tuple(out)

    def pin_checks(self) -> list:
        """The pins under the largest spring load over the stroke: double shear 2 F / (pi d^2) against
        :data:`synth.materials.PIN_SHEAR_STRESS`, and the bearing's projected-area pressure F / (d b), b = width
        ratio x d, against its allowable (the rule of :func:`synth.materials.pin_diameter`)."""
        d, load = self.seats.pin_diameter, self.pin_load
        rule = "Roloff/Matek, pin joints (check)"
        out = [
            Check(
                "pin_shear",
                2 * load / (math.pi * d * d),
                PIN_SHEAR_STRESS,
                "<=",
                "Pa",
                rule,
                f"double shear of the {d * 1e3:g} mm hinge pins at the largest spring load {load:.4g} N",
                key="hinges.pin_diameter",
            )
        ]
        b = BEARINGS[self.bearing or "plain"]  # called with [hinges] only (checks())
        if math.isfinite(b.allowable_pressure):
            out.append(
                Check(
                    "pin_bearing_pressure",
                    load / (d * d * b.width_ratio),
                    b.allowable_pressure,
                    "<=",
                    "Pa",
                    rule,
                    f"projected-area pressure of the {self.bearing} bearings (width {b.width_ratio:g} x the pin) at "
                    f"{load:.4g} N",
                    key="hinges.pin_diameter",
                )
            )
        return out

    def dynamics(self, dynamics):
        """``[dynamics]`` with the assemblies' inertia in J1 and J2 (:attr:`AssemblyInertia.RULE`): a share
        the file already holds (``J1_assemblies``, ``J2_assemblies``, e.g. a sheet exported again) replaced,
        not added twice. With a compliant element the J1 share is the LSM input body's (``coupling_inertia``)."""
        return with_inertia(dynamics, self.inertia)

    def sheet(self, dynamics=None) -> dict:
        """The sheet's ``hinges.seats`` and ``hinges.geometry``, SI."""
        s, inertia = self.seats, self.inertia
        seats = {
            "design": SEAT_SOURCE,
            "pin_diameter": s.pin_diameter,
            "pin_source": s.pin_source,
            "inner": {"kind": s.inner.kind, "face_offset": s.inner.offset, "mass": s.inner.mass, **s.inner.dimensions},
            "outer": {"kind": s.outer.kind, "face_offset": s.outer.offset, "mass": s.outer.mass, **s.outer.dimensions},
            "guide_rod_mass": float(sum(p.mass for p in s.guide_parts)),
            "spring_mass": float(
                assembly.spring_mass(
                    self.spring.wire_diameter,
                    self.spring.mean_diameter,
                    self.spring.total_coils,
                    self.spring.material.density,
                )
            ),
            "assembly_mass": inertia.mass,
            "count": inertia.count,
            "total_mass": inertia.total_mass,
            "inertia_matrix": [list(map(list, m)) for m in inertia.matrix],
            "axis_inertia": inertia.axis_inertia,
            "J1_added": inertia.J1_added,
            "J2_added": inertia.J2_added,
            "J2_added_input_held": inertia.J2_held,
            "inertia_rule": assembly.AssemblyInertia.RULE,
        }
        if dynamics is not None:
            seats.update(
                {
                    "J1_file": dynamics.J1,
                    "J2_file": dynamics.J2,
                    "J1_used": self.dynamics(dynamics).J1,
                    "J2_used": self.dynamics(dynamics).J2,
                }
            )
        sw = self.swing_figures()
        geometry = {
            "pin_distance_at_zero": float(lsm.hinge_distance(self.design.e, self.design.r, self.design.phi)),
            "installed_length": float(self.design.l_st),
            "coil_excess": s.excess,
            "overhang": self.overhang,
            "overhang_limit": self.overhang_limit(),
            "coil_length_min": self.coil_length_min,
            "seat_swing": sw,
            "seat_requirement": self.requirement(),
            "clearance": None if self.collision is None else self.collision["clearance"],
            "clearance_q": None if self.collision is None else self.collision["q"],
            "clearance_springs": None
            if self.collision is None
            else f"springs {self.collision['springs'][0]} and {self.collision['springs'][1]} of group "
            f"{self.collision['group']}",
            "outer_radius": self.outer_radius,
            "outer_radius_beyond_e_max": self.outer_radius - self.e_max,
            "inner_radius": self.inner_radius,
            "envelope": self.envelope_note(),
            "planes": "groups A and B lie in two planes along the LSM axis (their outer hinges share the angles): "
            "only springs of one group can touch",
            "points": int(self.q.size),
        }
        return {"seats": seats, "geometry": geometry}

    def requirement(self) -> str:
        """The seats' pivot requirement, in words (display units)."""
        sw = self.swing_figures()
        (o_amp, o_swing), (i_amp, i_swing) = (
            (math.degrees(sw[end]["swing_amplitude"]), math.degrees(sw[end]["swing"])) for end in ("outer", "inner")
        )
        return (
            f"each seat pivots freely on its pin: the outer seat at least +-{o_amp:.1f} deg against the frame "
            f"({o_swing:.1f} deg over the stroke), the inner seat at least +-{i_amp:.1f} deg against the disc "
            f"({i_swing:.1f} deg)"
        )

    def envelope_note(self) -> str:
        """What the envelope of the assemblies means for the housing, in words (display units)."""
        beyond = self.outer_radius - self.e_max
        return (
            f"coils and seats sweep out to radius {self.outer_radius * 1e3:.1f} mm over the stroke, "
            f"{beyond * 1e3:.1f} mm {'beyond' if beyond > 0 else 'inside'} envelope.e_max = {self.e_max * 1e3:.1f} mm "
            "(which bounds the outer hinge radius e): the housing and the reel's bore must clear that radius; "
            f"inward they reach {self.inner_radius * 1e3:.1f} mm from the axis"
        )

    def notes(self, dynamics=None) -> list:
        """The sheet's notes of the assemblies, one line each (display units)."""
        out = [f"drawing requirement: {self.requirement()}", self.envelope_note()]
        if self.seats.inner.kind == "trunnion cup" or self.seats.outer.kind == "trunnion cup":
            out.append(
                f"the coil is {self.seats.excess * 1e3:.2f} mm longer than its pin distance at q = 0 (l_st "
                f"{self.design.l_st * 1e3:.2f} mm, l(phi) {(self.design.l_st - self.seats.excess) * 1e3:.2f} mm) "
                f"and overhangs each pivot by {self.overhang * 1e3:.2f} mm: no pin can pass through it, so each "
                "end sits in a trunnion cup whose stubs, outside the coil on the pivot's axis, turn in a clevis"
            )
        if dynamics is not None:
            i, used = self.inertia, self.dynamics(dynamics)
            out.append(
                f"spring assemblies: {i.count} x {i.mass:.3f} kg = {i.total_mass:.3f} kg, "
                f"{i.axis_inertia * 1e4:.4g} kg*cm^2 about the LSM axis; the closed loop is verified with J2 = "
                f"{used.J2 * 1e4:.4g} kg*cm^2 (the rest {(dynamics.J2 - dynamics.J2_assemblies) * 1e4:.4g} + "
                f"{i.J2_added * 1e4:.4g}) and J1 = {used.J1 * 1e4:.6g} kg*cm^2 (+ {i.J1_added * 1e4:.4g}); the sheet's "
                "[dynamics] holds these, with the assemblies' share in J1_assemblies and J2_assemblies"
            )
        return out


def with_inertia(dynamics, i: assembly.AssemblyInertia):
    """``[dynamics]`` with the assemblies' inertia ``i`` in J1 and J2 (:meth:`BuiltGeometry.dynamics`)."""
    changes = {}
    if dynamics.coupled and dynamics.coupling_inertia is not None:
        # the assemblies turn with the LSM input body, beyond the compliant element
        changes["coupling_inertia"] = dynamics.coupling_inertia - dynamics.J1_assemblies + i.J1_added
    return dataclasses.replace(
        dynamics,
        J1=dynamics.J1 - dynamics.J1_assemblies + i.J1_added,
        J2=dynamics.J2 - dynamics.J2_assemblies + i.J2_added,
        J1_assemblies=i.J1_added,
        J2_assemblies=i.J2_added,
        **changes,
    )


@dataclass(frozen=True)
class PairCheck(Check):
    """A :class:`~synth.checks.Check` between two parts: a failing one names them and the angle (``where``, ``at``)."""

    def describe(self) -> str:
        if self.passed or self.value is None:
            return super().describe()
        at = "" if self.at is None else f" at q = {math.degrees(self.at):.1f} deg"
        return (
            f"{self.name}: {self.where} collide: clearance {self.value * 1e3:.1f} mm{at} "
            f"(required {self.sense} {self.limit * 1e3:g} mm)"
        )


def _collision(design: Design, seats: Seats, spring, q) -> dict | None:
    """The least signed clearance between springs of one group over ``q`` (each group is rotationally
    symmetric: spring 1 of a group against each other spring of it stands for every pair)."""
    best, number = None, 1
    for name, sign, count in groups(int(round(design.n_springs))):
        if count >= 2:
            first = outline(design, seats, spring, q, 0.0, sign)
            for k in range(1, count // 2 + 1):
                other = outline(design, seats, spring, q, 2 * math.pi * k / count, sign)
                gap = np.min([_signed_distance(a, b) for a in first for b in other], axis=0)
                i = int(np.argmin(gap))
                if best is None or gap[i] < best["clearance"]:
                    best = {
                        "clearance": float(gap[i]),
                        "q": float(q[i]),
                        "group": name,
                        "springs": (number, number + k),
                    }
        number += count
    return best


def built_geometry(problem, design: Design, spring, points: int = 241):
    """The spring assemblies of a numeric design with its chosen spring over -q_H..q_H (``points`` angles,
    an odd number keeps q = 0): seats, seat swing, clearance between neighbours, envelope, mass and inertia.

    A design of more than one spring group: ``spring`` is a sequence of one spring per group, and the result a
    :class:`GroupsGeometry` (each group's assemblies with its own spring, seats and pins, every group's bodies
    against each other around the disc)."""
    stroke = problem.requirements.stroke
    q = np.linspace(-stroke, stroke, points | 1)
    if design.more_groups:
        springs = tuple(spring)
        if len(springs) != design.n_groups:
            raise ValueError(f"{len(springs)} springs for a design of {design.n_groups} spring groups")
        each = tuple(
            _built(
                SpringsView(problem, springs_with(group_springs(problem.springs, i + 1), sp)),
                design.group(i),
                sp,
                q,
                collide=False,
            )
            for i, sp in enumerate(springs)
        )
        return GroupsGeometry(
            design=design,
            stroke=stroke,
            q=q,
            groups=each,
            collision=_group_collision(design, each, q),
            inertia=assembly.combined(g.inertia for g in each),
            e_max=problem.envelope.e_max,
            housing_radius=problem.envelope.housing_radius,
        )
    return _built(problem, design, spring, q)


def _built(problem, design: Design, spring, q, collide: bool = True) -> BuiltGeometry:
    """The :class:`BuiltGeometry` of a one-group design (``collide``: with the collision of its neighbours)."""
    stroke = problem.requirements.stroke
    seats = seats_for(problem, design, spring)
    n = int(round(design.n_springs))
    halves = {"plus": 1.0, "minus": -1.0} if n % 2 == 0 and float(design.phi) != 0 else {"plus": 1.0}
    swing = {}
    far, near = [], []
    for half, sign in halves.items():
        frame, disc = axis_angles(design, q, sign)
        swing[half] = {"frame": frame, "disc": disc}
        f, m = _radii(outline(design, seats, spring, q, 0.0, sign))
        far.append(float(np.max(f)))
        near.append(float(np.min(m)))
    inertia = assembly.assemblies(design, assembly_parts(spring, seats), seats.inner.offset, seats.outer.offset)
    return BuiltGeometry(
        design=design,
        stroke=stroke,
        seats=seats,
        spring=spring,
        q=q,
        swing=swing,
        collision=_collision(design, seats, spring, q) if collide else None,
        outer_radius=max(far),
        inner_radius=min(near),
        e_max=problem.envelope.e_max,
        inertia=inertia,
        housing_radius=problem.envelope.housing_radius,
        pin_load=float(max(np.max(np.asarray(f)) for f in lsm.spring_forces(design, q))),
        bearing=None if getattr(problem, "hinges", None) is None else problem.hinges.bearing,
    )


def _group_collision(design: Design, each: tuple, q) -> dict | None:
    """The least signed clearance between any two springs of a plane (of any groups) over ``q``: every pair of
    every plane, the groups' bodies with their own springs and seats (:func:`outline`)."""
    positions = spring_positions(design)
    shapes = []
    for g, sign, plane, theta in positions:
        b = each[g - 1]
        shapes.append((plane, g, outline(b.design, b.seats, b.spring, q, theta, sign)))
    best = None
    for i, (plane, ga, a) in enumerate(shapes):
        for j in range(i + 1, len(shapes)):
            other_plane, gb, b = shapes[j]
            if other_plane != plane:
                continue
            gap = np.min([_signed_distance(x, y) for x in a for y in b], axis=0)
            k = int(np.argmin(gap))
            if best is None or gap[k] < best["clearance"]:
                best = {
                    "clearance": float(gap[k]),
                    "q": float(q[k]),
                    "springs": (i + 1, j + 1),
                    "groups": (ga, gb),
                    "plane": plane,
                }
    return best


@dataclass(frozen=True)
class GroupsGeometry:
    """The built unit's spring assemblies of a design of more than one spring group (:func:`built_geometry`), SI.

    Attributes
    ----------
    design : the design (every group);  stroke : q_H;  q : the angles sampled, rad
    groups : each group's :class:`BuiltGeometry` (its one-group design, spring, seats, pins, swing, envelope and
        inertia; no collision of its own)
    collision : the closest pair of springs of one plane, of any groups: {"clearance" (m), "q" (rad), "springs"
        (two numbers of the hinge table), "groups" (their groups), "plane"}, None without neighbours
    inertia : every group's assemblies together (:func:`synth.model.assembly.combined`)
    e_max, housing_radius : the problem's envelope.e_max and envelope.housing_radius (or None), m
    """

    design: Design
    stroke: float
    q: np.ndarray
    groups: tuple
    collision: dict | None
    inertia: assembly.AssemblyInertia
    e_max: float
    housing_radius: float | None = None

    @property
    def seats(self) -> Seats:
        """The first group's seats (as the design's flat fields are the first group's)."""
        return self.groups[0].seats

    @property
    def spring(self):
        return self.groups[0].spring

    @property
    def outer_radius(self) -> float:
        return max(g.outer_radius for g in self.groups)

    @property
    def inner_radius(self) -> float:
        return min(g.inner_radius for g in self.groups)

    def checks(self) -> tuple:
        """Each group's checks of its assemblies (coil overhang, reach toward the bar, pins, housing; named
        ``<check>_<group>``) and the least clearance between any two springs of a plane (``spring_collision``)."""
        out: list = []
        for g, b in enumerate(self.groups, start=1):
            out += for_group(b.checks(), g)
        if self.collision is not None:
            c = self.collision
            where = self._pair()
            out.append(
                PairCheck(
                    "spring_collision",
                    c["clearance"],
                    0.0,
                    ">=",
                    "m",
                    "",
                    f"least clearance between the outlines (coil D_e, seats; each group its own) of any two springs of "
                    f"a plane over the stroke: {where} the closest (every group's springs around the disc, "
                    "synth.model.layout; planes A and B apart)",
                    where=where,
                    at=c["q"],
                )
            )
        return tuple(out)

    def _pair(self) -> str:
        c = self.collision
        assert c is not None
        (a, b), (ga, gb) = c["springs"], c["groups"]
        return f"springs {a} (group {ga}) and {b} (group {gb}) of plane {c['plane']}"

    def dynamics(self, dynamics):
        """``[dynamics]`` with every group's assemblies' inertia in J1 and J2 (:func:`with_inertia`)."""
        return with_inertia(dynamics, self.inertia)

    def sheet(self, dynamics=None) -> dict:
        """The sheet's ``hinges.seats`` and ``hinges.geometry``, SI: the first group's seats and geometry (as the
        flat design fields), the whole unit's assemblies (count, masses, inertia, J1/J2 shares), the least
        clearance of every spring of a plane and the envelope of every group; each group's in ``groups``."""
        first = self.groups[0].sheet()
        i = self.inertia
        seats = dict(first["seats"])
        seats.update(
            {
                "count": i.count,
                "total_mass": i.total_mass,
                "inertia_matrix": [list(map(list, m)) for m in i.matrix],
                "axis_inertia": i.axis_inertia,
                "J1_added": i.J1_added,
                "J2_added": i.J2_added,
                "J2_added_input_held": i.J2_held,
                "groups": [{"group": g, **b.sheet()["seats"]} for g, b in enumerate(self.groups, start=1)],
            }
        )
        if dynamics is not None:
            used = self.dynamics(dynamics)
            seats.update({"J1_file": dynamics.J1, "J2_file": dynamics.J2, "J1_used": used.J1, "J2_used": used.J2})
        local = ("clearance", "clearance_q", "clearance_springs", "envelope", "planes")
        geometry = dict(first["geometry"])
        geometry.update(
            {
                "seat_requirement": self.requirement(),
                "clearance": None if self.collision is None else self.collision["clearance"],
                "clearance_q": None if self.collision is None else self.collision["q"],
                "clearance_springs": None if self.collision is None else self._pair(),
                "outer_radius": self.outer_radius,
                "outer_radius_beyond_e_max": self.outer_radius - self.e_max,
                "inner_radius": self.inner_radius,
                "envelope": self.envelope_note(),
                "planes": "plane A holds every group's half at +phi_g, plane B every group's half at -phi_g, the "
                "groups interleaved around the disc (synth.model.layout): springs of one plane, of any groups, can "
                "touch",
                "groups": [
                    {"group": g, **{k: v for k, v in b.sheet()["geometry"].items() if k not in local}}
                    for g, b in enumerate(self.groups, start=1)
                ],
            }
        )
        return {"seats": seats, "geometry": geometry}

    def requirement(self) -> str:
        """The seats' pivot requirement of every group, in words (display units)."""
        return "; ".join(f"group {g}: {b.requirement()}" for g, b in enumerate(self.groups, start=1))

    def envelope_note(self) -> str:
        """What the envelope of every group's assemblies means for the housing, in words (display units)."""
        beyond = self.outer_radius - self.e_max
        return (
            f"the coils and seats of every group sweep out to radius {self.outer_radius * 1e3:.1f} mm over the "
            f"stroke, {beyond * 1e3:.1f} mm {'beyond' if beyond > 0 else 'inside'} envelope.e_max = "
            f"{self.e_max * 1e3:.1f} mm (which bounds the outer hinge radii e_g): the housing and the reel's bore "
            f"must clear that radius; inward they reach {self.inner_radius * 1e3:.1f} mm from the axis"
        )

    def notes(self, dynamics=None) -> list:
        """The sheet's notes of the assemblies, one line each (display units)."""
        out = [f"drawing requirement: {self.requirement()}", self.envelope_note()]
        for g, b in enumerate(self.groups, start=1):
            out += [f"group {g}: {n}" for n in b.notes()[2:]]  # the trunnion cups' note
        if dynamics is not None:
            i, used = self.inertia, self.dynamics(dynamics)
            each = ", ".join(f"group {g}: {x.count} x {x.mass:.3f} kg" for g, x in enumerate(i.groups, start=1))
            out.append(
                f"spring assemblies of every group ({each}) = {i.total_mass:.3f} kg, {i.axis_inertia * 1e4:.4g} "
                f"kg*cm^2 about the LSM axis; the closed loop is verified with J2 = {used.J2 * 1e4:.4g} kg*cm^2 (the "
                f"rest {(dynamics.J2 - dynamics.J2_assemblies) * 1e4:.4g} + {i.J2_added * 1e4:.4g}) and J1 = "
                f"{used.J1 * 1e4:.6g} kg*cm^2 (+ {i.J1_added * 1e4:.4g}); the sheet's [dynamics] holds these, with "
                "the assemblies' share in J1_assemblies and J2_assemblies"
            )
        return out
