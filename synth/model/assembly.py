"""Mass and inertia of the spring assemblies (a spring and its two seats) and how they enter the
two-inertia model of model.md section 5 (issue "The built unit", item 5).

Which terminal carries which hinge. q = theta1 - theta2, theta1 the input terminal (motor side, after the
reducer), theta2 the output terminal (the reel). The inner hinges (radius r) sit on the hollow input shaft:
the paper chooses r from "the diameter of the torsion bar and the diameter of the hollow input shaft"
(section 2.2.6, step 5), and the torsion bar inside that shaft is fixed at its other end "to the output
frame" (section 2.3.2); the outer hinges (radius e) sit on the output frame. In the model the inner hinges
turn by q against the outer ones (Eq. 22), which is this: outer pivot O on theta2, inner pivot I on theta1.

Each assembly is a two-force member between O and I, so its points move with both terminals. With p(q)
a material point in the output frame's coordinates (O fixed, I turned by q + s phi), its velocity is
a theta1' + b theta2' with a = dp/dq and b = k x p - a (k x p: p turned by 90 deg), and the kinetic
energy of the assembly is 1/2 [theta1', theta2'] M [theta1', theta2']^T with the inertia matrix

    M = sum_k m_k [[a_k.a_k, a_k.b_k], [a_k.b_k, b_k.b_k]];   M11 + 2 M12 + M22 = sum_k m_k |p_k|^2,

the last the assembly's moment of inertia about the LSM axis. Its points: the coil's material between the
seat faces (a point at the fraction xi of the coil's length keeps xi as the spring compresses), each seat
rigid on its pivot and turning with the spring axis. Every part is uniform along the axis and symmetric
across it, so two Gauss points along the axis and two at +-(its RMS transverse distance) integrate the
(quadratic) kinetic energy exactly.

The two-inertia model (Eq. 47-48) has no coupling term. The assemblies enter it lumped by rows at the
working point q = 0: J1 += M11 + M12, J2 += M22 + M12. This keeps the total (the common motion theta1 =
theta2, in which the closed loop holds the LSM within a few degrees) exact and gives the reel equation the
whole inertia it sees in that motion; with theta1 held (self-recovery, Eq. 55-59) the exact reel inertia
is J2 + M22, M12 less than the lumped one (stated on the sheet). J1 (the drive through the reducer) is
larger than the assemblies' M11 + M12 by orders of magnitude.

A design of more spring groups (issue 21): each group's assemblies with its own parts and geometry, the
figures summed over the groups (:func:`assemblies`, :func:`combined`): they turn with the same two terminals.

Every function takes numbers (floats, numpy); nothing here is used by the NLP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Where a part rides: on the inner pivot's seat, on the outer pivot's seat, or the coil between the faces.
RIDES = ("inner", "outer", "coil")


def spring_mass(wire_diameter, mean_diameter, total_coils, density):
    """Mass of a helical spring's wire, m = rho pi^2 d^2 D n_t / 4 (wire length pi D n_t), kg."""
    return density * math.pi**2 * wire_diameter**2 * mean_diameter * total_coils / 4


def coil_spread(wire_diameter, mean_diameter):
    """Mean square in-plane distance of a coil's wire from the spring axis, D^2/8 + d^2/16, m^2 (the wire's
    centre line at D/2, its section's own spread d^2/8, half of it in the plane of the LSM)."""
    return mean_diameter**2 / 8 + wire_diameter**2 / 16


def annulus_spread(inner_diameter, outer_diameter):
    """Mean square in-plane distance from its axis of a ring or disc (inner_diameter 0), (d_i^2 + d_o^2)/16, m^2."""
    return (inner_diameter**2 + outer_diameter**2) / 16


@dataclass(frozen=True)
class Part:
    """A part of a spring assembly, uniform along the spring axis and symmetric across it.

    Attributes
    ----------
    name : what it is ("coil", "outer cup bottom", ...)
    mass : kg
    rides : "inner" or "outer" (rigid on that pivot's seat, turning with the spring axis) or "coil" (the
        spring's wire between the seat faces)
    x0, x1 : its extent along the axis: for a seat part from its pivot, outward (away from the other
        pivot), m; for the coil the fractions 0..1 of its length from the inner face
    spread : mean square in-plane distance from the spring axis, m^2
    """

    name: str
    mass: float
    rides: str
    x0: float
    x1: float
    spread: float = 0.0


def _kinematics(design, q: float, sign: float):
    """Inner pivot I, its rate dI/dq, the unit axis u (I to O), du/dq, the pin distance l and dl/dq, with
    the outer pivot O at (e, 0) of the output frame."""
    beta = q + sign * float(design.phi)
    e, r = float(design.e), float(design.r)
    outer = np.array([e, 0.0])
    inner = r * np.array([math.cos(beta), math.sin(beta)])
    d_inner = r * np.array([-math.sin(beta), math.cos(beta)])
    axis = outer - inner
    length = float(np.hypot(*axis))
    u = axis / length
    d_length = float(u @ -d_inner)
    du = (-d_inner - u * d_length) / length
    return outer, inner, d_inner, u, du, length, d_length


def points(design, parts, inner_offset: float, outer_offset: float, q: float = 0.0, sign: float = 1.0) -> tuple:
    """The quadrature points of one assembly: (masses (K,), positions p (K, 2), dp/dq (K, 2)) in the output
    frame (O at (e, 0)); ``inner_offset`` / ``outer_offset``: the coil's faces beyond the inner / outer pivot
    along the axis (outward positive), m."""
    outer, inner, d_inner, u, du, length, d_length = _kinematics(design, q, sign)
    n, dn = np.array([-u[1], u[0]]), np.array([-du[1], du[0]])
    coil = length + inner_offset + outer_offset
    g = 0.5 / math.sqrt(3.0)  # Gauss points at the middle +- half length / sqrt(3)
    masses, pos, rate = [], [], []
    for part in parts:
        if part.rides not in RIDES:
            raise ValueError(f"rides must be one of {RIDES}, not {part.rides!r}")
        mid, half = 0.5 * (part.x0 + part.x1), part.x1 - part.x0
        for x in (mid - g * half, mid + g * half):
            for y in (-math.sqrt(part.spread), math.sqrt(part.spread)):
                if part.rides == "outer":
                    p, dp = outer + x * u + y * n, x * du + y * dn
                elif part.rides == "inner":
                    p, dp = inner - x * u + y * n, d_inner - x * du + y * dn
                else:  # the coil: the point at the fraction x of its length from the inner face
                    along = -inner_offset + x * coil
                    p = inner + along * u + y * n
                    dp = d_inner + x * d_length * u + along * du + y * dn
                masses.append(part.mass / 4)
                pos.append(p)
                rate.append(dp)
    return np.asarray(masses), np.asarray(pos).reshape(-1, 2), np.asarray(rate).reshape(-1, 2)


def inertia_matrix(
    design, parts, inner_offset: float, outer_offset: float, q: float = 0.0, sign: float = 1.0
) -> np.ndarray:
    """M (2 x 2, kg*m^2) of one assembly for (theta1', theta2'): its kinetic energy 1/2 w^T M w (module
    docstring); M11 + 2 M12 + M22 is its moment of inertia about the LSM axis."""
    m, p, a = points(design, parts, inner_offset, outer_offset, q, sign)
    b = np.stack([-p[:, 1], p[:, 0]], -1) - a
    cols = (a, b)
    return np.array([[float(np.sum(m * np.sum(x * y, -1))) for y in cols] for x in cols])


def axis_inertia(design, parts, inner_offset: float, outer_offset: float, q: float = 0.0, sign: float = 1.0) -> float:
    """The assembly's moment of inertia about the LSM axis, sum m |p|^2, kg*m^2."""
    m, p, _ = points(design, parts, inner_offset, outer_offset, q, sign)
    return float(np.sum(m * np.sum(p * p, -1)))


@dataclass(frozen=True)
class AssemblyInertia:
    """The spring assemblies of one LSM in the two-inertia model (module docstring), SI.

    Attributes
    ----------
    count : number of assemblies;  mass : of one, kg;  total_mass : of all, kg
    matrix : M of one assembly of each half (+phi, -phi) at q = 0, kg*m^2 (2 x 2 nested lists)
    axis_inertia : all assemblies about the LSM axis, kg*m^2
    J1_added, J2_added : what they add to J1 and J2 (rows of M summed: M11 + M12, M22 + M12), kg*m^2
    J2_held : what they add to J2 with theta1 held (M22: the exact figure of self-recovery), kg*m^2
    groups : with more than one spring group, each group's own :class:`AssemblyInertia` (its spring, seats and
        hinge geometry); the figures above are then their sums over every group (``mass``: the mean of one
        assembly, ``matrix``: every group's halves in turn); empty for one group
    """

    count: int
    mass: float
    total_mass: float
    matrix: tuple
    axis_inertia: float
    J1_added: float
    J2_added: float
    J2_held: float
    groups: tuple = ()

    #: How they enter the two-inertia model, in words.
    RULE = (
        "lumped by rows of the assemblies' inertia matrix M at q = 0: J1 += M11 + M12 (input, inner hinges), "
        "J2 += M22 + M12 (output, outer hinges); exact for the common motion of both terminals (the total "
        "M11 + 2 M12 + M22 kept); with theta1 held the reel sees M22 (synth.model.assembly)"
    )


def assemblies(design, parts, inner_offset, outer_offset, q: float = 0.0) -> AssemblyInertia:
    """The assemblies of a numeric design (``n_springs`` of them, half at +phi, half at -phi; all alike
    with phi = 0) in the two-inertia model at the angle ``q`` (the working point: 0).

    A design of more than one spring group (issue 21): ``parts``, ``inner_offset`` and ``outer_offset`` are
    sequences of one entry per group (each group's own spring and seats), each group's assemblies are those of
    its own geometry (``design.group(i)``: its e, r, phi, l_st and count), and the figures are summed over every
    group (:func:`combined`)."""
    if getattr(design, "more_groups", ()):
        n = design.n_groups
        sizes = [len(x) if isinstance(x, (list, tuple)) else None for x in (parts, inner_offset, outer_offset)]
        if sizes != [n, n, n] or not all(isinstance(p, (list, tuple)) for p in parts):
            raise ValueError(
                f"assemblies of a design of {n} spring groups: the parts and both offsets of each group, "
                f"{n} each (sequences of {sizes} given)"
            )
        return combined([_assemblies(design.group(i), parts[i], inner_offset[i], outer_offset[i], q) for i in range(n)])
    return _assemblies(design, parts, float(inner_offset), float(outer_offset), q)


def combined(groups) -> AssemblyInertia:
    """The assemblies of every spring group together: counts, masses, inertias and the J1/J2 shares summed (the
    groups' assemblies turn with the same two terminals, so their kinetic energies add); ``groups`` kept."""
    groups = tuple(groups)
    count = sum(g.count for g in groups)
    total = sum(g.total_mass for g in groups)
    return AssemblyInertia(
        count=count,
        mass=float(total / count) if count else 0.0,
        total_mass=float(total),
        matrix=tuple(m for g in groups for m in g.matrix),
        axis_inertia=float(sum(g.axis_inertia for g in groups)),
        J1_added=float(sum(g.J1_added for g in groups)),
        J2_added=float(sum(g.J2_added for g in groups)),
        J2_held=float(sum(g.J2_held for g in groups)),
        groups=groups,
    )


def _assemblies(design, parts, inner_offset: float, outer_offset: float, q: float = 0.0) -> AssemblyInertia:
    """The assemblies of a one-group design (:func:`assemblies`)."""
    n = int(round(float(design.n_springs)))
    halves = ((n / 2, 1.0), (n / 2, -1.0)) if n % 2 == 0 else ((float(n), 1.0),)
    mats = [(count, inertia_matrix(design, parts, inner_offset, outer_offset, q, s)) for count, s in halves]
    total = np.sum([count * m for count, m in mats], axis=0)
    one = sum(p.mass for p in parts)
    return AssemblyInertia(
        count=n,
        mass=float(one),
        total_mass=float(n * one),
        matrix=tuple(tuple(tuple(float(x) for x in row) for row in m) for _, m in mats),
        axis_inertia=float(total[0, 0] + 2 * total[0, 1] + total[1, 1]),
        J1_added=float(total[0, 0] + total[0, 1]),
        J2_added=float(total[1, 1] + total[0, 1]),
        J2_held=float(total[1, 1]),
    )
