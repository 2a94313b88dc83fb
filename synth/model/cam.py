"""The cam LSM (paper section 2.3.1, Fig. 3a; issue 22): a cam on the LSM shaft and N roller followers, each
pressed on it by a compression spring, in place of the radial springs. The torsion bar is the paper's.

Kinematics. The followers translate along radial lines evenly spaced around the shaft (no offset); the
cam has one lobe per follower. With the cam turned by q, a follower's roller centre sits at the pitch radius
rho(q) = R_b + r_r + s(q) (base radius R_b, roller radius r_r, lift s over the base circle); in the cam's own
frame the roller centre traces the pitch curve P(theta) = rho (cos theta, sin theta), theta = -q.

Mechanics (virtual work, exact for a radial follower without friction). Each follower spring is compressed by
x(q) = c0 + s(q) (c0: its compression on the base circle, the follower preload) and stores k_f x^2 / 2; the
LSM's energy is V = T'(q + q_st)^2 / 2 + N k_f x^2 / 2 and its torque T_LSM = dV/dq = T'(q + q_st) +
N k_f x s'(q), so the force error is FE(q) = [T' q + N k_f x s'(q)] / R (as Eq. 29). The followers cancel the
torsion bar's increment T' q exactly when N k_f x^2 / 2 = N k_f x_H^2 / 2 + T'(q_H^2 - q^2) / 2: the lobe is
highest at q = 0 and the springs give back, as the cam turns, what the bar takes (a negative stiffness, as the
radial springs'). So the closed form

    x(q) = sqrt(x_H^2 + T'(q_H^2 - q^2) / (N k_f)),  s(q) = x(q) - c0,  x_H = c0 + s(q_H)

and the springs' energy at q = 0 is N k_f x_H^2 / 2 + T' q_H^2 / 2: the ideal bound T' q_H^2 / 2 as x_H goes to
0. (Issue 22 writes the lift the other way round, compression growing with |q|; that stores energy with q^2
and would add T' q instead of cancelling it.) The slope is steepest at the stroke's ends, |s'(q_H)| =
T' q_H / (N k_f x_H): at twice the ideal energy (N k_f x_H^2 = T' q_H^2) it is sqrt(T' / (N k_f)).

The lift is a C2 cubic spline in u = |q| / q_H with ``n`` knots u_j = j / (n - 1), s'(0) = 0 (even in q) and
a not-a-knot end at u = 1 (no condition the profile must meet there): its value and derivatives at given angles
are linear in the knot values (:func:`spline_weights`), so the NLP's rows are exact in them.

Geometry of contact (exact). Pressure angle: tan(alpha) = |rho'| / rho (rho' = ds/dq). Pitch-curve
curvature kappa = (rho^2 + 2 rho'^2 - rho rho'') / (rho^2 + rho'^2)^(3/2) (positive: convex); the cam surface is
the pitch curve offset inward by r_r, of radius 1/kappa - r_r where convex (an undercut where kappa > 1/r_r)
and 1/|kappa| + r_r where concave. Contact point C = P - r_r n, n = (rho e_r - rho' e_theta) / sqrt(rho^2 +
rho'^2) the pitch curve's outward normal. The normal force F_n = k_f x / cos(alpha); the Hertz line contact
of the roller (width b) on the cam: p_max = sqrt(F_n E* / (pi b R')), 1/R' = 1/r_r + kappa_s (kappa_s the cam
surface's curvature, negative where concave), E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2).

Friction (the built unit; :func:`friction_torque`). Three losses oppose the motion; each is a force or moment times
the relative motion it resists, so by virtual work (power over |dq/dt|) the friction torque at the LSM is

    T_f(q) = N [ f F_n w / r_r  +  b F_n (w - r_r)  +  g k_f x s'^2 / rho ],   w = sqrt(rho^2 + s'^2),

with F_n = k_f x / cos(alpha) = k_f x w / rho the contact's normal force (the frictionless one: first order in the
coefficients), and:

- rolling resistance on the cam: the moment f F_n (f the rolling friction's lever arm, m) against the roller's
  rotation relative to the cam. In the cam's frame the contact point is the roller's instantaneous centre, so the
  roller turns at (speed of its centre along the pitch curve) / r_r = w |dq/dt| / r_r relative to the cam;
- the roller's bearing: the moment mu_b F_n d_b / 2 = b F_n r_r (b = mu_b d_b / D: mu_b referred to the bearing's
  bore d_b, the roller's outer diameter D = 2 r_r) against the roller's rotation relative to the follower, which
  is the rotation relative to the cam less the follower line's own (-dq/dt in the cam's frame): (w - r_r) |dq/dt|
  / r_r (on the base circle R_b / r_r, the familiar ratio of a roller on a disc);
- the follower's guide: the side load F_n sin(alpha) = k_f x |s'| / rho is carried by the guide's two ends; with
  the roller's centre a beyond the guide's near end and a guide of length L the two reactions sum to
  (1 + 2 a / L) F_n sin(alpha), and mu_g of them resists the follower's travel |s'| |dq/dt|: g = mu_g (1 + 2 a / L).
  It vanishes where s' = 0 (q = 0 and wherever the lift is flat).

Neglected (second order in the coefficients): the friction forces' own effect on the normal force (relative size
g tan(alpha), f / r_r), the rolling resistance's tangential force on the guide, the guide friction's moment about
the follower's axis. Every term is smooth in the design and q (x > 0, w > r_r), so the NLP needs no smoothing.
H(q) = T_f / R is the half width of the built unit's force band at the sling, F_LSM(q) +- H(q) by the direction
of motion, and its force error is max |FE| + H (as the springs' hinges, :mod:`synth.model.friction`).

All functions take floats, numpy arrays or CasADi symbols for the design's fields. The angles q are numbers
(the spline's weights are computed for them, what the NLP's rows use) or a CasADi symbol (the simulator's
q = theta1 - theta2): then the spline is evaluated piecewise (:func:`lift_symbolic`: the interval of |q| / q_H
selected with ``if_else``, beyond the stroke the last cubic continued, as the numeric spline does), the same
arithmetic as the weights'.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class CamDesign:
    """A cam LSM (module docstring), SI.

    Attributes
    ----------
    T_prime : torsion-bar rate, N*m/rad;  q_st : its pre-twist at the working point, rad
    d : torsion-bar diameter, m;  L_tor : its active length, m;  R : reel radius, m
    stroke : half stroke q_H the profile spans, rad
    base_radius : least radius of the cam R_b, m;  roller_radius : r_r, m;  roller_width : b, m
    followers : number of followers N (and lobes), evenly spaced
    follower_rate : k_f of one follower spring, N/m
    follower_preload : c0, the spring's compression with the roller on the base circle, m
    lift : lift over the base circle at the knots u_j = j / (n - 1) of |q| / q_H, m (n = len(lift) >= 4), or
        :data:`CLOSED_FORM` (the closed form itself)
    contact_modulus : E* of the roller on the cam, Pa
    rolling_friction : f, the lever arm of the roller's rolling resistance on the cam, m (0: none)
    bearing_friction : b = mu_b d_b / D, the roller bearing's friction moment per newton of load over r_r, 1
    guide_friction : g = mu_g (1 + 2 a / L), the follower guide's friction force per newton of side load, 1
    (the friction terms: module docstring; all 0 is the frictionless model)
    """

    T_prime: Any
    q_st: Any
    d: Any
    L_tor: Any
    R: Any
    stroke: float
    base_radius: Any
    roller_radius: Any
    follower_rate: Any
    follower_preload: Any
    lift: tuple
    followers: int = 1
    roller_width: Any = 0.01
    contact_modulus: float = 115.4e9
    rolling_friction: Any = 0.0
    bearing_friction: Any = 0.0
    guide_friction: Any = 0.0

    def replace(self, **changes) -> CamDesign:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The design as floats (followers as int, lift as a list), SI."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out = {
            k: v if isinstance(v, str) else (float(v) if not isinstance(v, tuple) else [float(x) for x in v])
            for k, v in out.items()
        }
        out["followers"] = int(round(out["followers"]))
        return out


#: The scalar fields of a cam design that the NLP may vary, in order (then the lift's knots).
CAM_VARIABLES = ("T_prime", "q_st", "d", "L_tor", "base_radius", "roller_radius", "follower_rate", "follower_preload")


def knots(n: int) -> np.ndarray:
    """The spline's knots in u = |q| / q_H (n >= 4: the not-a-knot end needs three intervals)."""
    return np.linspace(0.0, 1.0, n)


def _second_derivative_map(n: int) -> np.ndarray:
    """M = A^-1 B: the spline's second derivatives (in u) at the knots from the knot values, (n x n)."""
    h = 1.0 / (n - 1)
    A, B = np.zeros((n, n)), np.zeros((n, n))
    A[0, 0], A[0, 1] = h / 3, h / 6  # s'(0) = 0
    B[0, 0], B[0, 1] = -1 / h, 1 / h
    for i in range(1, n - 1):
        A[i, i - 1], A[i, i], A[i, i + 1] = h / 6, 2 * h / 3, h / 6
        B[i, i - 1], B[i, i], B[i, i + 1] = 1 / h, -2 / h, 1 / h
    if n >= 4:  # not-a-knot at the end: one cubic over the last two intervals (the stroke's end is free)
        A[n - 1, n - 3], A[n - 1, n - 2], A[n - 1, n - 1] = 1.0, -2.0, 1.0
    else:
        A[n - 1, n - 1] = 1.0  # natural end
    return np.linalg.solve(A, B)


def spline_weights(n: int, u) -> tuple:
    """(W0, W1, W2), each (len(u) x n): s(u) = W0 v, ds/du = W1 v, d2s/du2 = W2 v for knot values v; u in
    [0, 1] (beyond 1 the last cubic continues)."""
    u = np.atleast_1d(np.asarray(u, float))
    h = 1.0 / (n - 1)
    M = _second_derivative_map(n)
    i = np.clip(np.floor(u / h).astype(int), 0, n - 2)
    t = u / h - i
    W0, W1, W2 = np.zeros((u.size, n)), np.zeros((u.size, n)), np.zeros((u.size, n))
    rows = np.arange(u.size)
    a, b = 1 - t, t
    W0[rows, i] += a
    W0[rows, i + 1] += b
    W1[rows, i] += -1 / h
    W1[rows, i + 1] += 1 / h
    c0 = h * h / 6 * (a**3 - a)
    c1 = h * h / 6 * (b**3 - b)
    d0 = h / 6 * -(3 * a * a - 1)
    d1 = h / 6 * (3 * b * b - 1)
    W0 += c0[:, None] * M[i] + c1[:, None] * M[i + 1]
    W1 += d0[:, None] * M[i] + d1[:, None] * M[i + 1]
    W2 += a[:, None] * M[i] + b[:, None] * M[i + 1]
    return W0, W1, W2


#: The ``lift`` of a design whose profile is the closed form itself (for its T', N, k_f and preload).
CLOSED_FORM = "closed_form"


def is_symbolic(x) -> bool:
    """True for a CasADi symbol or expression (SX, MX)."""
    return isinstance(x, (ca.SX, ca.MX))


def _closed_form_lift(design: CamDesign, qc) -> tuple:
    a = design.T_prime / (design.followers * design.follower_rate)
    x = ca.sqrt(design.follower_preload**2 + a * (design.stroke**2 - qc * qc))
    return x - design.follower_preload, -a * qc / x, -a / x - a * a * qc * qc / x**3


def lift_symbolic(design: CamDesign, q) -> tuple:
    """(s, ds/dq, d2s/dq2) at a CasADi expression ``q`` (a scalar), m, m/rad, m/rad^2: the spline through
    ``design.lift`` evaluated piecewise. The interval i = clip(floor(u / h), 0, n - 2) of u = |q| / q_H (h the knot
    spacing) picks the knot values and second derivatives of its ends (nested ``if_else``; floor's derivative is
    0), and its cubic is the one of :func:`spline_weights` (t = u / h - i: beyond the stroke the last cubic
    continues). CasADi's derivatives of s in q are ds/dq and d2s/dq2, at q = 0 too. The closed form when
    ``design.lift`` is :data:`CLOSED_FORM`."""
    if isinstance(design.lift, str):
        if design.lift != CLOSED_FORM:
            raise ValueError(f"lift: knot values or {CLOSED_FORM!r}, not {design.lift!r}")
        return _closed_form_lift(design, q)
    n, qH = len(design.lift), design.stroke
    h = 1.0 / (n - 1)
    M = _second_derivative_map(n)
    if any(is_symbolic(x) for x in design.lift):
        v: list = list(design.lift)
        m_v = ca.mtimes(ca.DM(M), ca.vertcat(*design.lift))
        m: list = [m_v[j] for j in range(n)]
    else:
        vals = np.array([float(x) for x in design.lift])
        v, m = [float(x) for x in vals], [float(x) for x in M @ vals]
    # |q| = sq q with sq = +-1 a constant of each side (1 at q = 0): CasADi's derivatives are then the one-sided
    # ones, which agree at q = 0 (s even, s'(0) = 0), and d2s/dq2 there is s''(0), not fabs' sign(0)^2 = 0
    sq = ca.if_else(q < 0, -1, 1)
    u = sq * q / qH
    i = ca.fmin(ca.fmax(ca.floor(u / h), 0), n - 2)

    def pick(values):
        out = values[n - 2]
        for k in range(n - 3, -1, -1):
            out = ca.if_else(i < k + 0.5, values[k], out)
        return out

    v0, v1, m0, m1 = pick(v[:-1]), pick(v[1:]), pick(m[:-1]), pick(m[1:])
    t = u / h - i
    a, b = 1 - t, t
    s = a * v0 + b * v1 + h * h / 6 * (a**3 - a) * m0 + h * h / 6 * (b**3 - b) * m1
    ds_du = (v1 - v0) / h + h / 6 * -(3 * a * a - 1) * m0 + h / 6 * (3 * b * b - 1) * m1
    d2s_du2 = a * m0 + b * m1
    return s, ds_du * sq / qH, d2s_du2 / qH**2


def lift_at(design: CamDesign, q) -> tuple:
    """(s, ds/dq, d2s/dq2) at the angles ``q`` (numbers), each a CasADi column, m, m/rad, m/rad^2: of the
    spline through ``design.lift``, or of the closed form itself when ``design.lift`` is :data:`CLOSED_FORM`
    (the follower preload then the compression at the stroke's ends). At a CasADi expression ``q``
    :func:`lift_symbolic`."""
    if is_symbolic(q):
        return lift_symbolic(design, q)
    q = np.atleast_1d(np.asarray(q, float))
    if isinstance(design.lift, str):
        if design.lift != CLOSED_FORM:
            raise ValueError(f"lift: knot values or {CLOSED_FORM!r}, not {design.lift!r}")
        return _closed_form_lift(design, ca.DM(q))
    n, qH = len(design.lift), design.stroke
    W0, W1, W2 = spline_weights(n, np.abs(q) / qH)
    sign = np.sign(q)
    if not any(isinstance(x, (ca.SX, ca.MX)) for x in design.lift):  # numbers: numpy's products, then columns
        v = np.array([float(x) for x in design.lift])
        return ca.DM(W0 @ v), ca.DM((W1 @ v) * sign / qH), ca.DM((W2 @ v) / qH**2)
    v = ca.vertcat(*design.lift)
    return ca.mtimes(ca.DM(W0), v), ca.mtimes(ca.DM(W1 * sign[:, None] / qH), v), ca.mtimes(ca.DM(W2 / qH**2), v)


def _numeric(x):
    return np.asarray(ca.evalf(x), float).ravel() if isinstance(x, ca.DM) else x


def compression(design: CamDesign, q):
    """x(q) = c0 + s(q), each follower spring's compression, m."""
    s, _, _ = lift_at(design, q)
    return design.follower_preload + s


def follower_forces(design: CamDesign, q):
    """The force of one follower spring k_f x(q), N."""
    return design.follower_rate * compression(design, q)


def cam_torque(design: CamDesign, q):
    """N k_f x s'(q): the followers' share of dV/dq, N*m (negative stiffness: opposite to T' q)."""
    s, ds, _ = lift_at(design, q)
    return design.followers * design.follower_rate * (design.follower_preload + s) * ds


def force_error(design: CamDesign, q):
    """FE(q) = [T' q + N k_f x s'(q)] / R (module docstring), N."""
    qc = q if is_symbolic(q) else ca.DM(np.atleast_1d(np.asarray(q, float)))
    return (design.T_prime * qc + cam_torque(design, q)) / design.R


def force(design: CamDesign, q):
    """F_LSM(q) = [T'(q + q_st) + N k_f x s'] / R, N."""
    return force_error(design, q) + design.T_prime * design.q_st / design.R


def stiffness(design: CamDesign, q):
    """K_ACFS(q) = dFE/dq = [T' + N k_f (s'^2 + x s'')] / R, N/rad."""
    s, ds, dds = lift_at(design, q)
    x = design.follower_preload + s
    return (design.T_prime + design.followers * design.follower_rate * (ds * ds + x * dds)) / design.R


def spring_energy(design: CamDesign, q):
    """N k_f x(q)^2 / 2, the followers' springs, J."""
    x = compression(design, q)
    return 0.5 * design.followers * design.follower_rate * x * x


def torsion_energy(design: CamDesign, q):
    """T'(q + q_st)^2 / 2, the torsion bar's, J."""
    qc = q if is_symbolic(q) else ca.DM(np.atleast_1d(np.asarray(q, float)))
    return 0.5 * design.T_prime * (qc + design.q_st) ** 2


def energy(design: CamDesign, q):
    """V_LSM = T'(q + q_st)^2 / 2 + N k_f x^2 / 2, J: the LSM's torque is its derivative in q."""
    return torsion_energy(design, q) + spring_energy(design, q)


def torque(design: CamDesign, q):
    """T_LSM = dV/dq = T'(q + q_st) + N k_f x s'(q), N*m (as CasADi columns at numbers, or an expression)."""
    qc = q if is_symbolic(q) else ca.DM(np.atleast_1d(np.asarray(q, float)))
    return design.T_prime * (qc + design.q_st) + cam_torque(design, q)


def ideal_energy(design: CamDesign):
    """T' q_H^2 / 2: the least spring energy that cancels T' q over the stroke (section 2.1), J."""
    return 0.5 * design.T_prime * design.stroke**2


def pitch_radius(design: CamDesign, q):
    """rho(q) = R_b + r_r + s(q), m."""
    s, _, _ = lift_at(design, q)
    return design.base_radius + design.roller_radius + s


def pressure_angle(design: CamDesign, q):
    """alpha(q) = atan(|s'| / rho), rad (exact for a radial roller follower)."""
    s, ds, _ = lift_at(design, q)
    rho = design.base_radius + design.roller_radius + s
    return ca.atan(ca.fabs(ds) / rho)


def pitch_curvature(design: CamDesign, q):
    """kappa(q) of the pitch curve, 1/m (positive: convex)."""
    s, ds, dds = lift_at(design, q)
    rho = design.base_radius + design.roller_radius + s
    return (rho * rho + 2 * ds * ds - rho * dds) / (rho * rho + ds * ds) ** 1.5


def surface_curvature(design: CamDesign, q):
    """The cam surface's curvature kappa / (1 - r_r kappa), 1/m: its radius 1/kappa - r_r where convex; it grows
    without bound as the pitch curve's radius falls to r_r (an undercut beyond)."""
    k = pitch_curvature(design, q)
    return k / (1 - design.roller_radius * k)


def undercut_margin(design: CamDesign, q):
    """1 - r_r kappa: positive where the roller fits the pitch curve (the cam surface exists), 1."""
    return 1 - design.roller_radius * pitch_curvature(design, q)


def contact_stress(design: CamDesign, q):
    """The Hertz line contact pressure p_max of a roller on the cam (module docstring), Pa."""
    s, ds, _ = lift_at(design, q)
    rho = design.base_radius + design.roller_radius + s
    normal = design.follower_rate * (design.follower_preload + s) * ca.sqrt(1 + ds * ds / (rho * rho))
    inv_r = 1 / design.roller_radius + surface_curvature(design, q)
    # where the roller undercuts the pitch curve (1 - r_r kappa <= 0) there is no surface to press on: the pressure
    # is then that of the sharpest surface the roller fits (cam_undercut fails there), finite for the NLP's rows
    inv_r = ca.if_else(undercut_margin(design, q) > 0, inv_r, 1 / design.roller_radius + 1e6)
    return ca.sqrt(ca.fmax(normal, 0) * design.contact_modulus * ca.fmax(inv_r, 0) / (math.pi * design.roller_width))


def friction_terms(design: CamDesign, q) -> tuple:
    """(rolling, bearing, guide): the three friction torques at the LSM of all N followers (module docstring), each
    >= 0, N*m: the rollers' rolling resistance N f F_n w / r_r, their bearings' N b F_n (w - r_r) and the guides'
    N g k_f x s'^2 / rho."""
    s, ds, _ = lift_at(design, q)
    rho = design.base_radius + design.roller_radius + s
    w = ca.sqrt(rho * rho + ds * ds)  # |dP/dtheta|: the roller centre's speed along the pitch curve per rad of q
    load = ca.fabs(design.follower_rate * (design.follower_preload + s))  # the spring's (axial) force k_f x
    normal = load * w / rho  # F_n = k_f x / cos(alpha)
    n = design.followers
    rolling = n * design.rolling_friction * normal * w / design.roller_radius
    bearing = n * design.bearing_friction * normal * (w - design.roller_radius)
    guide = n * design.guide_friction * load * ds * ds / rho  # (F_n sin alpha = k_f x |s'| / rho) x |s'|
    return rolling, bearing, guide


def friction_torque(design: CamDesign, q):
    """T_f(q): the friction torque of the rollers and the followers' guides at the LSM, opposing the motion, N*m
    (the sum of :func:`friction_terms`)."""
    rolling, bearing, guide = friction_terms(design, q)
    return rolling + bearing + guide


def hysteresis(design: CamDesign, q):
    """H(q) = T_f(q) / R: the half width of the built unit's force band at the sling, N."""
    return friction_torque(design, q) / design.R


def has_friction(design: CamDesign) -> bool:
    """True when a numeric design's rollers or guides have friction (any coefficient above 0)."""
    return any(float(x) > 0 for x in (design.rolling_friction, design.bearing_friction, design.guide_friction))


def roller_clearance(design: CamDesign, q):
    """2 rho sin(pi / N) - 2 r_r: the gap between neighbouring rollers (their centres on the pitch circle of the
    same lift), m; negative where they overlap."""
    s, _, _ = lift_at(design, q)
    rho = design.base_radius + design.roller_radius + s
    return 2 * rho * math.sin(math.pi / int(design.followers)) - 2 * design.roller_radius


# -- the closed form ---------------------------------------------------------------------------------------
def closed_form_lift(T_prime: float, followers: int, rate: float, x_H: float, stroke: float, q) -> np.ndarray:
    """s(q) = sqrt(x_H^2 + T'(q_H^2 - q^2) / (N k_f)) - x_H, the lift that cancels T' q exactly with every
    spring compressed x_H at the stroke's ends (module docstring), m."""
    q = np.asarray(q, float)
    return np.sqrt(x_H * x_H + T_prime * (stroke * stroke - q * q) / (followers * rate)) - x_H


def closed_form_design(base: CamDesign, x_H: float, n: int) -> CamDesign:
    """``base`` with the lift at ``n`` knots of the closed form for its T', N and k_f (the follower preload x_H:
    the lift is 0 at the stroke's ends); the spline through them is the NLP's start."""
    u = knots(n)
    lift = closed_form_lift(
        float(base.T_prime), int(base.followers), float(base.follower_rate), x_H, base.stroke, u * base.stroke
    )
    return base.replace(follower_preload=x_H, lift=tuple(float(v) for v in lift))


# -- the outline for manufacture -----------------------------------------------------------------------------
def profile(design: CamDesign, q) -> dict:
    """The numeric design's profile at the cam angles ``q`` (the follower's angle against the cam is -q):
    pitch radius, the contact point (cam surface) in polar and cartesian coordinates of the cam's frame, SI."""
    q = np.asarray(q, float)
    s, ds, _ = (np.asarray(ca.evalf(v), float).ravel() for v in lift_at(design, q))
    rho = float(design.base_radius) + float(design.roller_radius) + s
    theta = -q
    drho = -ds  # d rho / d theta
    norm = np.sqrt(rho * rho + drho * drho)
    er = np.stack([np.cos(theta), np.sin(theta)], -1)
    et = np.stack([-np.sin(theta), np.cos(theta)], -1)
    n = (rho[:, None] * er - drho[:, None] * et) / norm[:, None]
    pitch = rho[:, None] * er
    contact = pitch - float(design.roller_radius) * n
    return {
        "angle": q,
        "lift": s,
        "pitch_radius": rho,
        "pitch_x": pitch[:, 0],
        "pitch_y": pitch[:, 1],
        "cam_x": contact[:, 0],
        "cam_y": contact[:, 1],
        "cam_radius": np.hypot(contact[:, 0], contact[:, 1]),
        "cam_angle": np.arctan2(contact[:, 1], contact[:, 0]),
    }
