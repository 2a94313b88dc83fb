"""Static model of the LSM: kinematics, energies, torque, force, stiffness.

Paper Eq. 22-30 and model.md sections 1-1b. Half the springs have their inner hinge offset
by +phi, half by -phi; with phi = 0 both halves coincide and the paper's equations result
exactly. A design may have several spring groups (issue 21), each with its own rate, lengths,
hinge radii and offset: the springs' terms (compression, forces, energy, torque) are summed over
the groups, and the per-spring values are tuples over (group, half) in that order. All functions
accept floats, numpy arrays (then return CasADi DM columns; use ``np.asarray``) and CasADi SX/MX
symbols.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi as ca
import numpy as np

from synth.model.design import (  # noqa: F401 (DESIGN_VECTOR_FIELDS: imported from here too)
    DESIGN_VECTOR_FIELDS,
    Design,
    design_from_vector,
    design_vector,
    groups_of,
    vector_size,
)


def hinge_distance(e, r, angle):
    """Distance between outer and inner hinge, l = sqrt(r^2 + e^2 - 2 e r cos(angle)) (Eq. 22), m."""
    return ca.sqrt(r * r + e * e - 2 * e * r * ca.cos(angle))


def spring_halves(design: Design):
    """The two halves of a one-group design as (count, offset sign): n/2 springs at +phi, n/2 at -phi."""
    half = design.n_springs / 2
    return ((half, 1.0), (half, -1.0))


def _group_compression(design: Design, q):
    l_ref = hinge_distance(design.e, design.r, design.phi)
    pre = design.l0 - design.l_st + l_ref
    return tuple(pre - hinge_distance(design.e, design.r, q + s * design.phi) for _, s in spring_halves(design))


def compression(design: Design, q):
    """Compression of one spring of each half of each group, (delta_1+, delta_1-, delta_2+, ...), m.

    delta_i(q) = l0 - l_st + l(phi) - l_i(q) (Eq. 24; model.md section 1b), each group with its own.
    """
    return tuple(delta for i in range(design.n_groups) for delta in _group_compression(design.group(i), q))


def spring_forces(design: Design, q):
    """Force of one spring of each half of each group, (F_1+, F_1-, F_2+, ...) = k_g * delta, N."""
    return tuple(g.k * delta for i, g in enumerate(design.groups) for delta in _group_compression(design.group(i), q))


def group_of_entry(design: Design) -> tuple:
    """The group number (1-based) of each entry of :func:`compression` and :func:`spring_forces`."""
    return tuple(i + 1 for i in range(design.n_groups) for _ in range(2))


def torsion_energy(design: Design, q):
    """V_tor = T'(q + q_st)^2 / 2 (Eq. 5), J."""
    return 0.5 * design.T_prime * (q + design.q_st) ** 2


def _group_spring_energy(design: Design, q):
    (n1, _), (n2, _) = spring_halves(design)
    d1, d2 = _group_compression(design, q)
    return 0.5 * design.k * (n1 * d1 * d1 + n2 * d2 * d2)


def spring_energy(design: Design, q):
    """V_spr = sum over groups of k_g/2 * sum_i delta_i^2 over the group's springs (Eq. 24), J."""
    return sum(
        (_group_spring_energy(design.group(i), q) for i in range(1, design.n_groups)),
        _group_spring_energy(design.group(0), q),
    )


def energy(design: Design, q):
    """V_LSM = V_tor + V_spr (Eq. 25), J."""
    return torsion_energy(design, q) + spring_energy(design, q)


def group_spring_torque(design: Design, q):
    """Torque of the springs of a one-group design about the LSM axis, sum_i k delta_i e r sin(q + s_i phi) / l_i,
    N*m (apply to ``design.group(i)`` for group i's share)."""
    e, r = design.e, design.r
    total = 0
    for (n_half, s), delta in zip(spring_halves(design), _group_compression(design, q)):
        angle = q + s * design.phi
        total = total + n_half * design.k * delta * e * r * ca.sin(angle) / hinge_distance(e, r, angle)
    return total


def _spring_torque(design: Design, q):
    """Torque of all springs of every group about the LSM axis, N*m."""
    return sum(
        (group_spring_torque(design.group(i), q) for i in range(1, design.n_groups)),
        group_spring_torque(design.group(0), q),
    )


def torque(design: Design, q):
    """T_LSM = dV_LSM/dq = T'(q + q_st) - sum_i k delta_i e r sin(q + s_i phi)/l_i (Eq. 26), N*m."""
    return design.T_prime * (q + design.q_st) - _spring_torque(design, q)


def force(design: Design, q):
    """Sling force F_LSM = T_LSM / R (Eq. 26), N."""
    return torque(design, q) / design.R


def required_force(design: Design):
    """F_st = T' q_st / R (Eq. 27, 40), N."""
    return design.T_prime * design.q_st / design.R


def force_error(design: Design, q):
    """FE(q) = F_LSM(q) - F_st = [T' q - spring torque] / R (Eq. 29), N."""
    return (design.T_prime * q - _spring_torque(design, q)) / design.R


@functools.cache
def stiffness_function(n_groups: int = 1) -> ca.Function:
    """The CasADi function ``(q, p) -> K_ACFS`` at one angle (p :func:`design_vector`), exact (Eq. 30)."""
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", vector_size(n_groups))
    fe = force_error(design_from_vector(p, n_groups), q)
    return ca.Function("K_ACFS", [q, p], [ca.jacobian(fe, q)], ["q", "p"], ["K"])


@functools.lru_cache(maxsize=64)
def _mapped_stiffness(n: int, n_groups: int = 1) -> ca.Function:
    return stiffness_function(n_groups).map(n)


def stiffness(design: Design, q):
    """Equivalent stiffness K_ACFS(q) = dFE/dq (Eq. 30), N/rad, by exact differentiation.

    ``q`` may be a float (returns float), a numpy array (returns a numpy array of its shape)
    or a CasADi expression (returns an expression).
    """
    n_groups = groups_of(design)
    f = stiffness_function(n_groups)
    p = design_vector(design)
    if isinstance(q, (ca.SX, ca.MX)) or isinstance(p, (ca.SX, ca.MX)):
        return f(q, p)

    qa = np.asarray(q, dtype=float)
    if qa.ndim == 0:
        return float(f(float(qa), p))
    out = _mapped_stiffness(qa.size, n_groups)(qa.reshape(1, -1), p)
    return np.asarray(out).reshape(qa.shape)


def design_torque(force, reel_radius):
    """The torque of a sling force at the reel, Q = F R; with the design force, Q_C, which sizes the torsion
    bar (Eq. 33), N*m."""
    return force * reel_radius


def pretwist_for_force(design: Design, force):
    """The pre-twist that sets the required force: q_st = F R / T' (Eq. 27, 40; section 2.3.2), rad."""
    return force * design.R / design.T_prime


def torsional_stiffness_at_zero(design: Design):
    """K_t = R K_ACFS(0), the LSM's torsional stiffness at the working point (Eq. 53), N*m/rad."""
    return design.R * stiffness(design, 0.0)


def installed_length_for_stiffness(design: Design, q, target, stiffness=stiffness) -> float:
    """Least l_st with K_ACFS(q) >= target at every angle of ``q`` (numeric design), m.

    Exact: the spring compression, hence the torque and K_ACFS, is affine in l_st (Eq. 24), so
    one secant step solves K(l_st) = target at each angle. With more spring groups every group's l_st
    moves by the same amount (:func:`installed_shift_for_stiffness`); the first group's is returned.
    """
    return float(design.l_st + installed_shift_for_stiffness(design, q, target, stiffness))


def with_installed_shift(design: Design, shift) -> Design:
    """The design with every group's installed length l_st changed by ``shift``, m."""
    if not design.more_groups:
        return design.replace(l_st=design.l_st + shift)
    return design.with_groups(dataclasses.replace(g, l_st=g.l_st + shift) for g in design.groups)


def installed_shift_for_stiffness(design: Design, q, target, stiffness=stiffness) -> float:
    """The least common change of every group's l_st with K_ACFS(q) >= target at every angle of ``q``, m
    (affine in it, as :func:`installed_length_for_stiffness`); ``stiffness(design, q)``: :func:`stiffness` or the
    same function compiled (:func:`synth.evaluation.stiffness`)."""
    q = np.atleast_1d(np.asarray(q, float))
    h = 1e-3
    k_a = stiffness(design, q)
    k_b = stiffness(with_installed_shift(design, h), q)
    return float(np.max((target - k_a) * h / (k_b - k_a)))


def _one_group(design: Design, what: str) -> None:
    if design.more_groups:
        raise ValueError(f"{what} is for a design of one spring group, not {design.n_groups}")


def stiffness_at_zero_closed_form(design: Design):
    """K_ACFS(0) = [T' - sum_g n_g k_g (l0_g - l_st_g) r_g e_g / (e_g - r_g)] / R (model.md section 1; phi = 0
    only), N/rad."""
    springs = 0
    for g in design.groups:
        springs = springs + g.count * g.k * (g.l0 - g.l_st) * g.r * g.e / (g.e - g.r)
    return (design.T_prime - springs) / design.R


def zero_stiffness_installed_length(design: Design):
    """l_st at the stability boundary, l0 - T'(e - r)/(n k r e) (Eq. 32, corrected; phi = 0; one group), m."""
    _one_group(design, "zero_stiffness_installed_length")
    e, r = design.e, design.r
    return design.l0 - design.T_prime * (e - r) / (design.n_springs * design.k * r * e)


#: Outputs of :func:`curves`, in order.
CURVE_NAMES = (
    "force",
    "force_error",
    "stiffness",
    "spring_energy",
    "torsion_energy",
    "spring_force_plus",
    "spring_force_minus",
)


#: Outputs of :func:`curves` for each spring group g = 1, 2, .. of a design of more than one: the group's
#: share of the spring torque (N*m) and the force of one of its springs in each half (N).
GROUP_CURVE_NAMES = ("spring_torque_{g}", "spring_force_plus_{g}", "spring_force_minus_{g}")


def curve_names(n_groups: int = 1) -> tuple:
    """The keys of :func:`curves` for a design of ``n_groups`` spring groups."""
    per_group = tuple(n.format(g=g) for g in range(1, n_groups + 1) for n in GROUP_CURVE_NAMES)
    return CURVE_NAMES + (per_group if n_groups > 1 else ())


@functools.cache
def curve_function(n_groups: int = 1) -> ca.Function:
    """The CasADi function ``(q, p) -> the curves`` of :func:`curves` at one angle (p :func:`design_vector`),
    outputs :func:`curve_names`: to be mapped (or compiled, :func:`synth.evaluation.curves`) over the angles."""
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", vector_size(n_groups))
    dz = design_from_vector(p, n_groups)
    forces = spring_forces(dz, q)
    outs = [
        force(dz, q),
        force_error(dz, q),
        stiffness(dz, q),
        spring_energy(dz, q),
        torsion_energy(dz, q),
        forces[0],
        forces[1],
    ]
    if n_groups > 1:
        for i in range(n_groups):
            outs += [group_spring_torque(dz.group(i), q), forces[2 * i], forces[2 * i + 1]]
    return ca.Function("lsm_curves", [q, p], outs, ["q", "p"], list(curve_names(n_groups)))


@functools.lru_cache(maxsize=64)
def _mapped_curves(n: int, n_groups: int = 1) -> ca.Function:
    return curve_function(n_groups).map(n)


def curves(design: Design, q) -> dict:
    """All static curves of a numeric design at the angles ``q`` (numpy), as numpy arrays.

    One compiled CasADi function built from the functions above (so the same model), mapped
    over the points. Keys: :func:`curve_names` (:data:`CURVE_NAMES`, then per spring group its torque share and
    spring forces when there is more than one; ``spring_force_plus/minus`` are the first group's), SI units
    (N, N, N/rad, J, J, N, N; N*m, N, N).
    """

    qa = np.atleast_1d(np.asarray(q, dtype=float))
    n_groups = groups_of(design)
    outs = _mapped_curves(qa.size, n_groups)(qa.reshape(1, -1), design_vector(design))
    return {name: np.asarray(v).ravel() for name, v in zip(curve_names(n_groups), outs)}
