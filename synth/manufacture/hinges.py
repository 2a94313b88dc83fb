"""Hinge positions of the springs for the drawing, and the room between neighbouring springs.

Layout (the paper's prototype, section 2.2.6 step 4): the springs sit in two axial groups; in each
group they are equally spaced around the axis. With the split-offset layout (model.md section 1b)
group A holds the springs whose inner hinge is at +phi from its outer hinge, group B those at -phi,
so each group is rotationally symmetric and loads the shaft with a torque but no radial force. An odd
spring count (phi = 0 only) is one group.

Angles are measured at q = 0 from the first outer hinge, positive in the sense of positive q; at an
angle q the inner hinges have turned by q relative to the outer ones (l_i(q) = sqrt(r^2 + e^2 -
2 e r cos(q + s_i phi)), Eq. 22).
"""

from __future__ import annotations

import math

import numpy as np

from synth.model.design import Design


def groups(n_springs: int) -> list:
    """The springs of each group as (group name, offset sign, count)."""
    if n_springs % 2:
        return [("A", 0.0, n_springs)]
    return [("A", 1.0, n_springs // 2), ("B", -1.0, n_springs // 2)]


def hinge_table(design: Design) -> list:
    """One row per spring: group, offset sign, outer and inner hinge angle (rad) and radius (m), and
    the hinge coordinates at q = 0 (m; x along the first outer hinge)."""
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


def _segment_distance(p1, p2, q1, q2) -> np.ndarray:
    """Least distance between segments p1-p2 and q1-q2 in the plane (arrays of points, shape (..., 2))."""

    def point_segment(p, a, b):
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
        return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d = np.minimum.reduce(
        [point_segment(p1, q1, q2), point_segment(p2, q1, q2), point_segment(q1, p1, p2), point_segment(q2, p1, p2)]
    )
    r, s = p2 - p1, q2 - q1
    den = cross(r, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(q1 - p1, s) / den
        u = cross(q1 - p1, r) / den
    crossing = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return np.where(crossing, 0.0, d)


def neighbour_distance(design: Design, stroke: float, points: int = 61) -> float | None:
    """Least distance between the axes of neighbouring springs of one group over -q_H..q_H, m.

    Each spring's axis is taken as the segment between its hinges (the coil cannot reach beyond
    them), so the value is a lower bound of the room a coil has. None when a group has one spring.
    """
    q = np.linspace(-stroke, stroke, points)
    best = math.inf
    for _, sign, count in groups(int(round(design.n_springs))):
        if count < 2:
            continue
        step = 2 * math.pi / count
        ends = []
        for j in (0, 1):
            theta = j * step
            outer = np.stack(
                [np.full_like(q, design.e * math.cos(theta)), np.full_like(q, design.e * math.sin(theta))], -1
            )
            a = theta + sign * design.phi + q
            inner = np.stack([design.r * np.cos(a), design.r * np.sin(a)], -1)
            ends.append((inner, outer))
        best = min(best, float(np.min(_segment_distance(ends[0][0], ends[0][1], ends[1][0], ends[1][1]))))
    return None if math.isinf(best) else best
