"""Where the springs sit around the LSM axis, and how close neighbours come (issue 21; model.md section 1b).

The springs lie in two planes along the axis (the paper's prototype, section 2.2.6 step 4): plane A holds
every group's half at +phi_g, plane B every group's half at -phi_g. In plane A, group g's m_g = n_g / 2
springs are equally spaced (so each group loads the shaft with a torque but no radial force), its first
outer hinge at the angle delta_g = 2 pi (g - 1) / (G m_max) from the first group's: the groups interleave
([4, 4]: group 1 at 0 and 180 deg, group 2 at 90 and 270 deg). Plane B is plane A's mirror image (its
angles negated): a -phi spring at q is then a +phi spring at -q mirrored, so requirements sampled over 0..q_H
cover both planes over the whole stroke whatever the groups' counts. A group of an odd count (phi_g = 0 only)
lies whole in plane A. Angles at q = 0 from the first outer hinge; at the angle q the inner hinges have
turned by q (Eq. 22).

Springs in a plane must not touch: the least distance between the pin-to-pin segments (the spring axes) of
every pair is at least the springs' outer diameter (``[springs] outer_diameter``: the coil or its seat, the
widest), over the stroke. For segments that do not cross, that distance is the least of the four distances
from an end of one to the other segment (each a smooth function almost everywhere, so the NLP holds each),
and segments do not cross while each group's inner hinges keep the angular order of the outer ones
(:func:`order_margins`).
"""

from __future__ import annotations

import math

import casadi as ca

from synth.model import lsm
from synth.model.design import Design


def spring_positions(design: Design) -> list:
    """Every spring as ``(group, sign, plane, outer_angle)``: the group (1-based), the offset sign (+1, -1; 0
    for a group of an odd count), its plane ("A" or "B") and the outer hinge's angle, rad (module docstring).
    Empty when the counts are symbols (a design vector's): the layout needs numbers."""
    if any(isinstance(g.count, (ca.SX, ca.MX)) and not g.count.is_constant() for g in design.groups):
        return []
    counts = [int(round(float(g.count))) for g in design.groups]
    halves = [n // 2 if n % 2 == 0 else n for n in counts]
    step = 2 * math.pi / (len(counts) * max(halves))
    out: list = []
    for g, n in enumerate(counts, start=1):
        signs = ((1.0, "A"), (-1.0, "B")) if n % 2 == 0 else ((0.0, "A"),)
        m = halves[g - 1]
        for sign, plane in signs:
            mirror = -1.0 if plane == "B" else 1.0  # plane B the mirror of plane A: the -phi half at q is the +phi
            # half at -q mirrored, so the samples over 0..q_H of both planes cover the whole stroke
            out.extend(
                (g, sign, plane, (mirror * ((g - 1) * step + 2 * math.pi * j / m)) % (2 * math.pi)) for j in range(m)
            )
    return out


def _plane_pairs(design: Design, pairs_of) -> list:
    """The pairs ``pairs_of(springs)`` gives for each plane's springs (by angle), each ``(a, b)`` with b counter-
    clockwise of a; pairs alike by rotation (the same groups, signs and angular step) listed once."""
    out: list = []
    seen: set = set()
    for plane in ("A", "B"):
        springs = sorted((s for s in spring_positions(design) if s[2] == plane), key=lambda s: s[3])
        for a, b in pairs_of(springs):
            key = (a[0], a[1], b[0], b[1], round((b[3] - a[3]) % (2 * math.pi), 9))
            if key not in seen:
                seen.add(key)
                out.append((a, b))
    return out


def _every_pair(springs):
    for i, a in enumerate(springs):
        for b in springs[i + 1 :]:
            yield (a, b) if (b[3] - a[3]) % (2 * math.pi) <= math.pi + 1e-12 else (b, a)


def _next_pairs(springs):
    return zip(springs, springs[1:] + springs[:1]) if len(springs) >= 2 else ()


def neighbour_pairs(design: Design) -> list:
    """The distinct pairs of springs in a plane, as ``(spring a, spring b)`` of :func:`spring_positions` with b
    counter-clockwise of a by less than half a turn (or by half a turn): every pair, not only angular neighbours
    (a long spring reaches past a short one between them); pairs alike by rotation (the same groups, signs and
    angular step) are listed once. Empty for a plane of one spring."""
    return _plane_pairs(design, _every_pair)


def _angular_neighbours(design: Design) -> list:
    """The distinct pairs of angular neighbours in a plane (b the next after a counter-clockwise)."""
    return _plane_pairs(design, _next_pairs)


def _hinges(design: Design, spring, q):
    """Outer and inner hinge (x, y) of a spring at the angle q."""
    g, sign, _, theta = spring
    grp = design.groups[g - 1]
    inner = theta + sign * grp.phi + q
    return (grp.e * math.cos(theta), grp.e * math.sin(theta)), (grp.r * ca.cos(inner), grp.r * ca.sin(inner))


def _point_segment(p, a, b):
    """Distance from the point p to the segment a-b (CasADi or floats)."""
    ux, uy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / (ux * ux + uy * uy)
    t = ca.fmin(ca.fmax(t, 0), 1)
    dx, dy = p[0] - a[0] - t * ux, p[1] - a[1] - t * uy
    return ca.sqrt(dx * dx + dy * dy)


def neighbour_distances(design: Design, q) -> tuple:
    """Per neighbouring pair (:func:`neighbour_pairs`), the four end-to-segment distances between their spring
    axes at the angle ``q``, m; their least is the pair's distance while the axes do not cross."""
    out: list = []
    for a, b in neighbour_pairs(design):
        oa, ia = _hinges(design, a, q)
        ob, ib = _hinges(design, b, q)
        out += [
            _point_segment(oa, ob, ib),
            _point_segment(ia, ob, ib),
            _point_segment(ob, oa, ia),
            _point_segment(ib, oa, ia),
        ]
    return tuple(out)


def order_margins(design: Design) -> tuple:
    """Per pair of angular neighbours in a plane, how far (rad) the inner hinge of the next spring stays ahead of
    this one's, in the sense of the outer hinges: positive while the spring axes do not cross (q turns both
    alike)."""
    out: list = []
    for a, b in _angular_neighbours(design):
        step = (b[3] - a[3]) % (2 * math.pi)
        out.append(step + b[1] * design.groups[b[0] - 1].phi - a[1] * design.groups[a[0] - 1].phi)
    return tuple(out)


def pair_label(design: Design, entry: int, per_pair: int = 4) -> str:
    """The springs of entry ``entry`` of :func:`neighbour_distances` (``per_pair`` entries per pair) or, with
    ``per_pair = 1``, of :func:`order_margins`, in words: ``"group 1 (+phi, 0 deg) and group 2 (+phi, 90 deg),
    plane A"``."""
    pairs = neighbour_pairs(design) if per_pair == 4 else _angular_neighbours(design)
    a, b = pairs[entry // per_pair]

    def one(s):
        sign = {1.0: "+phi", -1.0: "-phi", 0.0: "phi 0"}[s[1]]
        return f"group {s[0]} ({sign}, {math.degrees(s[3]):.0f} deg)"

    return f"{one(a)} and {one(b)}, plane {a[2]}"


def unbalanced(design: Design) -> bool:
    """True when a group has fewer than two springs in a plane: its springs then push the shaft sideways (a
    group of two has one spring in each plane, both at its angle)."""
    for g in design.groups:
        n = int(round(float(g.count)))
        if (n // 2 if n % 2 == 0 else n) < 2:
            return True
    return False


def radial_force(design: Design, q):
    """The net sideways force of every spring on the disc (at the inner hinges, along each spring's axis,
    k delta outward from its outer hinge), its magnitude, N: zero for groups of two or more springs in each
    plane (equally spaced), not otherwise. Empty tuple when the counts are symbols."""
    springs = spring_positions(design)
    if not springs:
        return ()
    delta = lsm.compression(design, q)
    fx, fy = 0, 0
    for g, sign, _, theta in springs:
        grp = design.groups[g - 1]
        (ox, oy), (ix, iy) = _hinges(design, (g, sign, None, theta), q)
        dx, dy = ix - ox, iy - oy
        length = ca.sqrt(dx * dx + dy * dy)
        force = grp.k * delta[2 * (g - 1) + (1 if sign < 0 else 0)]
        fx, fy = fx + force * dx / length, fy + force * dy / length
    return (ca.sqrt(fx * fx + fy * fy),)
