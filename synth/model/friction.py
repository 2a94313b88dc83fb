"""Hinge and guide friction of a built LSM: the hysteresis band of the sling force (issue "The built unit").

Each spring is a two-force member between its outer hinge O (radius e, on the frame side) and its inner
hinge I (radius r, on the disc, turned by q + s phi from O). With beta = q + s phi, the spring's axis
makes the angle alpha(beta) with the frame, and

    d alpha / dq        = r (r - e cos beta) / l^2          (swing against the frame, at O)
    d alpha / dq - 1    = -e (e - r cos beta) / l^2         (swing against the disc, at I)
    d l / dq            = e r sin beta / l                   (the spring's length rate, Eq. 22)

with l = l(beta) of Eq. 22. A pin of radius r_p under the spring force F with friction coefficient mu
resists its relative rotation with the torque mu F r_p; a guide rod resists the spring's change of length
with mu_g c_t F (c_t F the spring's transverse force on its rod). By virtual work the friction torque
at the LSM for a rotation dq is

    T_f(q) = sum_i |F_i| [ mu r_p (|d alpha_i/dq| + |d alpha_i/dq - 1|) + mu_g c_t |d l_i/dq| ],

and it opposes the motion: the sling force of a built unit lies in F_LSM(q) +- H(q) with H = T_f / R,
the band's half width (N), depending on the direction of motion. The built unit's force error is
max over q and both directions of |FE(q) +- H(q)| = |FE(q)| + H(q).

Every function takes floats, numpy arrays and CasADi symbols alike. ``smoothing`` s > 0 replaces each
|x| by sqrt(x^2 + s^2) (rates per radian; lengths per radian scaled by e): differentiable for the NLP and
never below the exact value (the dense re-check, with s = 0, is exact).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from synth.model import lsm
from synth.model.design import Design, design_from_vector, design_vector, groups_of, vector_size


def _abs(x, smoothing):
    """sqrt(x^2 + s^2): |x| with s = 0, smooth and above |x| with s > 0."""
    return ca.sqrt(x * x + smoothing * smoothing)


def swing_rates(design: Design, q) -> tuple:
    """Per spring half of a one-group design: (d alpha/dq, d alpha/dq - 1, d l/dq): the spring axis' rotation
    rate against the frame (outer pin) and against the disc (inner pin), 1, and its length rate, m/rad (module
    docstring)."""
    e, r = design.e, design.r
    out = []
    for s in (1.0, -1.0):
        beta = q + s * design.phi
        length = lsm.hinge_distance(e, r, beta)  # Eq. 22
        l2 = length * length
        frame = r * (r - e * ca.cos(beta)) / l2
        disc = -e * (e - r * ca.cos(beta)) / l2
        out.append((frame, disc, e * r * ca.sin(beta) / length))
    return tuple(out)


def friction_torque(design: Design, q, pin_friction, guide_friction, smoothing=0.0):
    """T_f(q): the friction torque of all pins and guides at the LSM, opposing the motion, N*m.

    Parameters
    ----------
    pin_friction : mu * pin radius (the friction torque of a pin per newton of its load), m
    guide_friction : mu_g * c_t (the guide's friction force per newton of axial spring force), 1
    smoothing : s of the smooth |x| (0: exact)

    Summed over the spring groups, each with its own geometry.
    """
    if design.more_groups:
        return sum(
            (
                friction_torque(design.group(i), q, pin_friction, guide_friction, smoothing)
                for i in range(1, design.n_groups)
            ),
            friction_torque(design.group(0), q, pin_friction, guide_friction, smoothing),
        )
    total = 0
    forces = lsm.spring_forces(design, q)  # the load of each of a half's pins
    for (n_half, _), force, (frame, disc, rate) in zip(lsm.spring_halves(design), forces, swing_rates(design, q)):
        per_newton = pin_friction * (_abs(frame, smoothing) + _abs(disc, smoothing)) + guide_friction * _abs(
            rate, smoothing * design.e
        )
        load = _abs(force, smoothing * design.k * design.l0)
        total = total + n_half * load * per_newton
    return total


def hysteresis(design: Design, q, pin_friction, guide_friction, smoothing=0.0):
    """H(q) = T_f(q) / R: the half width of the built unit's force band at the sling, N."""
    return friction_torque(design, q, pin_friction, guide_friction, smoothing) / design.R


def built_force_error(design: Design, q, pin_friction, guide_friction, smoothing=0.0) -> tuple:
    """(FE + H, FE - H): the built unit's force error moving one way and the other (Eq. 29 with the
    hinge friction), N; the larger size of the two is |FE| + H."""
    fe = lsm.force_error(design, q)
    h = hysteresis(design, q, pin_friction, guide_friction, smoothing)
    return fe + h, fe - h


@functools.cache
def _hysteresis_function(n_groups: int = 1) -> ca.Function:
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", vector_size(n_groups))
    mu = ca.SX.sym("mu", 2)
    h = hysteresis(design_from_vector(p, n_groups), q, mu[0], mu[1])
    return ca.Function("hysteresis", [q, p, mu], [h], ["q", "p", "friction"], ["H"])


@functools.lru_cache(maxsize=64)
def _mapped_hysteresis(n: int, n_groups: int = 1) -> ca.Function:
    return _hysteresis_function(n_groups).map(n)


def hysteresis_curve(design: Design, q, pin_friction: float, guide_friction: float) -> np.ndarray:
    """H at the angles ``q`` (numpy) of a numeric design, N: one compiled function mapped over them."""
    qa = np.atleast_1d(np.asarray(q, dtype=float))
    if pin_friction == 0 and guide_friction == 0:
        return np.zeros(qa.shape)
    out = _mapped_hysteresis(qa.size, groups_of(design))(
        qa.reshape(1, -1), design_vector(design), [pin_friction, guide_friction]
    )
    return np.asarray(out).reshape(qa.shape)
