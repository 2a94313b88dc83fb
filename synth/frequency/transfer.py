"""Linear transfer functions of the ACFS around the working point (Eq. 52-54, model.md section 5).

K_t = R K_ACFS(0) is the LSM's torsional stiffness at the working point; Gm(s) is the drive's
reference filter Km / (Tm^2 s^2 + 2 xi_m Tm s + 1) (Eq. 52).

Ideal drive (the paper: the input speed follows Gm(s) whatever the load), reel held:

    G1(s) = Km (mu2 s + K_t) / (R s (Tm^2 s^2 + 2 xi_m Tm s + 1))                        (Eq. 53)

Servo drive (``speed_loop_gain`` k_v: tau = k_v (w - w1) acting on J1 through Eq. 47), reel held:

    J1 s w1 = k_v (Gm u - w1) - mu1 w1 - (K_t / s + mu2) w1
    G1(s) = k_v Gm(s) (mu2 s + K_t) / (R D1(s)),   D1(s) = J1 s^2 + (k_v + mu1 + mu2) s + K_t

Four poles (the pair of Gm and the two real roots of D1) and one zero at -K_t / mu2: the form of the
identified Eq. 60. Its DC gain Km k_v / R is finite: the drive yields under a steady load. As
k_v -> infinity, D1 -> k_v s and Eq. 53 results.

The sling end moved (the disturbance path, controller output u = 0): input held,

    G2(s) = -(J2 s^2 + (mu2 + mu3) s + K_t) / R                                          (Eq. 53-54)

and, with the servo drive, the input yields to the LSM torque as well:

    Gd(s) = -[(mu2 s + K_t) (J1 s + k_v + mu1) s / D1(s) + J2 s^2 + mu3 s] / R

(Gd = G2 for the ideal drive). In closed loop the force error is Gd theta2 / (1 + C Gc G1).
"""

from __future__ import annotations

import control as ct
import numpy as np

from synth import loop
from synth.model import lsm
from synth.model.design import Design
from synth.problem.types import Dynamics


def torsional_stiffness(design: Design) -> float:
    """K_t = R K_ACFS(0), N*m/rad."""
    return float(lsm.torsional_stiffness_at_zero(design))


def drive_tf(dyn: Dynamics) -> ct.TransferFunction:
    """Gm(s) = Km / (Tm^2 s^2 + 2 xi_m Tm s + 1): speed command to the drive's speed reference (Eq. 52)."""
    tm = dyn.motor_time_constant
    return ct.tf([dyn.motor_gain], [tm * tm, 2 * dyn.motor_damping * tm, 1.0])


def _d1(design: Design, dyn: Dynamics, k_v: float) -> ct.TransferFunction:
    """D1(s) = J1 s^2 + (k_v + mu1 + mu2) s + K_t of the servo drive (k_v: its speed_loop_gain)."""
    return ct.tf([dyn.J1, k_v + dyn.mu1 + dyn.mu2, torsional_stiffness(design)], [1.0])


def input_speed_tf(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """omega1(s) / u(s) with the reel held: Gm (ideal drive) or k_v Gm s / D1 (servo drive)."""
    if dyn.speed_loop_gain is None:
        return drive_tf(dyn)
    s = ct.tf("s")
    return dyn.speed_loop_gain * drive_tf(dyn) * s / _d1(design, dyn, dyn.speed_loop_gain)


def g1_coefficients(dyn: Dynamics, k_t: float, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of G1 (descending powers of s) for a stiffness K_t and reel radius R
    (:func:`synth.loop.g1_polynomials`, which the loop's window uses)."""
    return loop.g1_polynomials(dyn, k_t, R)


def g1(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """G1(s) = F/omega_cmd with the reel held (Eq. 53; the servo drive's form above)."""
    return ct.tf(*g1_coefficients(dyn, torsional_stiffness(design), design.R))


def drive_torque_tf(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """tau(s) / u(s) with the reel held: omega1/u times (J1 s^2 + (mu1 + mu2) s + K_t) / s (Eq. 47)."""
    s = ct.tf("s")
    load = dyn.J1 * s * s + (dyn.mu1 + dyn.mu2) * s + torsional_stiffness(design)
    if dyn.speed_loop_gain is None:
        return drive_tf(dyn) * load / s
    return dyn.speed_loop_gain * drive_tf(dyn) * load / _d1(design, dyn, dyn.speed_loop_gain)


def g2(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """G2(s) = F/theta2, input held: -(J2 s^2 + (mu2 + mu3) s + K_t) / R (Eq. 53-54)."""
    return ct.tf([-dyn.J2 / design.R, -(dyn.mu2 + dyn.mu3) / design.R, -torsional_stiffness(design) / design.R], [1.0])


def disturbance_tf(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """Gd(s) = F/theta2 with the speed command at zero: G2 (ideal drive), or the yielding input (servo)."""
    if dyn.speed_loop_gain is None:
        return g2(design, dyn)
    s = ct.tf("s")
    k_t = torsional_stiffness(design)
    yielding = (
        (dyn.mu2 * s + k_t)
        * (dyn.J1 * s * s + (dyn.speed_loop_gain + dyn.mu1) * s)
        / _d1(design, dyn, dyn.speed_loop_gain)
    )
    return -(yielding + dyn.J2 * s * s + dyn.mu3 * s) / design.R
