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

Servo drive with a compliant element (``coupling_stiffness`` k_c, ``coupling_damping`` c_c, C(s) = c_c s
+ k_c) between the drive body J_d = J1 - J_i (where k_v, mu1 act: tau = k_v (w - omega_d)) and the LSM
input body J_i = ``coupling_inertia``, T_c = (C(s) / s) (omega_d - omega1), reel held:

    J_i s omega1 = T_c - (K_t / s + mu2) omega1  =>  omega1 = C omega_d / Dm,  Dm = J_i s^2 + (c_c + mu2) s + k_c + K_t
    J_d s omega_d = k_v (w - omega_d) - mu1 omega_d - T_c
    =>  omega_d = k_v w s Dm / D2,  omega1 = k_v w s C / D2,
        D2 = (J_d s + mu1 + k_v) s Dm + C (J_i s^2 + mu2 s + K_t)
    G1(s) = k_v Gm(s) (mu2 s + K_t) C(s) / (R D2(s))

(D2 -> k_c D1 as k_c -> infinity); the drive torque is k_v (w - omega_d) = k_v Gm (D2 - k_v s Dm) / D2 u.
The sling end moved (w = 0): with H_d = J_d s^2 + (k_v + mu1) s the drive body's impedance, the input
terminal sees the coupling and the drive body in series, Z = C H_d / (C + H_d), so
theta1 = (mu2 s + K_t) theta2 / (J_i s^2 + Z + mu2 s + K_t) and

    Gd(s) = -[(mu2 s + K_t) N_y / D2 + J2 s^2 + mu3 s] / R,   N_y = J_i s^2 (C + H_d) + C H_d

(the rigid drive's N_y = J1 s^2 + (k_v + mu1) s with D1: the same form).

The force sensor's first-order filter (``sensor_time_constant`` tau_s) divides G1 by (tau_s s + 1): the
controller sees the filtered force (:func:`synth.loop.g1_polynomials`). Gd, input_speed_tf and
drive_torque_tf are of the true force and motion (no filter): with L = C Gc G1 holding the filter once,
the true force error in closed loop is still Gd theta2 / (1 + L), the measured one Gd theta2 / ((tau_s s
+ 1) (1 + L)).
"""

from __future__ import annotations

import control as ct
import numpy as np

from synth import loop
from synth.model import mechanism
from synth.model.mechanism import Mechanism
from synth.problem.types import Dynamics


def torsional_stiffness(design: Mechanism) -> float:
    """K_t = R K_ACFS(0), N*m/rad (of the springs' LSM or the cam: :func:`synth.model.mechanism`)."""
    return float(mechanism.torsional_stiffness_at_zero(design))


def drive_tf(dyn: Dynamics) -> ct.TransferFunction:
    """Gm(s) = Km / (Tm^2 s^2 + 2 xi_m Tm s + 1): speed command to the drive's speed reference (Eq. 52)."""
    tm = dyn.motor_time_constant
    return ct.tf([dyn.motor_gain], [tm * tm, 2 * dyn.motor_damping * tm, 1.0])


def _poly(*terms) -> np.ndarray:
    """The sum of polynomials (descending powers of s, numpy's convention)."""
    out = np.zeros(1)
    for t in terms:
        out = np.polyadd(out, np.asarray(t, float))
    return out


def _servo(design: Mechanism, dyn: Dynamics) -> dict:
    """The polynomials of the servo drive with the reel held (k_v = ``speed_loop_gain``; module docstring).

    Keys: ``den`` (D1, or D2 with a coupling), ``drive`` (s M: omega_d = k_v w s M / den, M = 1 rigid,
    Dm coupled), ``input`` (s C: omega1 = k_v w s C / den, C = 1 rigid, c_c s + k_c coupled), ``yielding``
    (N_y of Gd, :func:`disturbance_tf`: q = -theta2 N_y / den with the command at zero).
    """
    k_t = torsional_stiffness(design)
    k_v = dyn.speed_loop_gain
    assert k_v is not None  # the servo drive's
    lsm_path = [dyn.mu2, k_t]
    if not dyn.coupled:
        return {
            "den": np.array([dyn.J1, k_v + dyn.mu1 + dyn.mu2, k_t]),
            "drive": np.array([1.0, 0.0]),
            "input": np.array([1.0, 0.0]),
            "yielding": np.array([dyn.J1, k_v + dyn.mu1, 0.0]),
        }
    j_i, j_d, k_c = dyn.coupling_inertia, dyn.drive_inertia, dyn.coupling_stiffness
    assert j_i is not None and k_c is not None  # validated with the coupling
    coupling = np.array([dyn.coupling_damping, k_c])  # C(s) = c_c s + k_c
    dm = _poly([j_i, dyn.coupling_damping + dyn.mu2, k_c + k_t])
    hd = np.array([j_d, k_v + dyn.mu1, 0.0])  # the drive body's impedance H_d(s) = J_d s^2 + (k_v + mu1) s
    input_body = _poly([j_i, 0.0, 0.0], lsm_path)  # J_i s^2 + mu2 s + K_t
    den = _poly(np.convolve(hd, dm), np.convolve(coupling, input_body))  # D2, as synth.loop's
    yielding = _poly(np.convolve([j_i, 0.0, 0.0], _poly(coupling, hd)), np.convolve(coupling, hd))
    return {
        "den": den,
        "drive": np.convolve(dm, [1.0, 0.0]),
        "input": np.convolve(coupling, [1.0, 0.0]),
        "yielding": yielding,
    }


def _times_gm(dyn: Dynamics, num, den) -> ct.TransferFunction:
    """k_v Gm(s) num / den as a transfer function."""
    tm = dyn.motor_time_constant
    gm_den = [tm * tm, 2 * dyn.motor_damping * tm, 1.0]
    assert dyn.speed_loop_gain is not None  # the servo drive's
    return ct.tf(dyn.speed_loop_gain * dyn.motor_gain * np.asarray(num, float), np.convolve(gm_den, den))


def input_speed_tf(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """omega1(s) / u(s) of the LSM input terminal with the reel held: Gm (ideal drive), k_v Gm s / D1 (servo
    drive), k_v Gm s (c_c s + k_c) / D2 (servo drive with a coupling)."""
    if dyn.speed_loop_gain is None:
        return drive_tf(dyn)
    p = _servo(design, dyn)
    return _times_gm(dyn, p["input"], p["den"])


def drive_speed_tf(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """omega_d(s) / u(s) of the drive body with the reel held: ``input_speed_tf`` when rigid; with a coupling
    k_v Gm s Dm / D2, Dm = J_i s^2 + (c_c + mu2) s + k_c + K_t."""
    if dyn.speed_loop_gain is None:
        return drive_tf(dyn)
    p = _servo(design, dyn)
    return _times_gm(dyn, p["drive"], p["den"])


def g1_coefficients(dyn: Dynamics, k_t: float, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of G1 (descending powers of s) for a stiffness K_t and reel radius R
    (:func:`synth.loop.g1_polynomials`, which the loop's window uses)."""
    return loop.g1_polynomials(dyn, k_t, R)


def g1(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """G1(s) = F/omega_cmd with the reel held (Eq. 53; the servo drive's and the coupled drive's forms above),
    F the force the controller sees (through the sensor's filter when it has one)."""
    return ct.tf(*g1_coefficients(dyn, torsional_stiffness(design), design.R))


def drive_torque_tf(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """tau(s) / u(s) with the reel held: Gm (J1 s^2 + (mu1 + mu2) s + K_t) / s (ideal drive, Eq. 47),
    k_v Gm (D - k_v s M) / D (servo drive: tau = k_v (w - omega_d); D = D1, M = 1 rigid, D = D2, M = Dm
    with a coupling)."""
    if dyn.speed_loop_gain is None:
        s = ct.tf("s")
        load = dyn.J1 * s * s + (dyn.mu1 + dyn.mu2) * s + torsional_stiffness(design)
        return drive_tf(dyn) * load / s
    p = _servo(design, dyn)
    return _times_gm(dyn, _poly(p["den"], -dyn.speed_loop_gain * p["drive"]), p["den"])


def g2(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """G2(s) = F/theta2, input held: -(J2 s^2 + (mu2 + mu3) s + K_t) / R (Eq. 53-54)."""
    return ct.tf([-dyn.J2 / design.R, -(dyn.mu2 + dyn.mu3) / design.R, -torsional_stiffness(design) / design.R], [1.0])


def disturbance_tf(design: Mechanism, dyn: Dynamics) -> ct.TransferFunction:
    """Gd(s) = F/theta2 (the true sling force) with the speed command at zero: G2 (ideal drive), or
    -[(mu2 s + K_t) N_y / D + J2 s^2 + mu3 s] / R with the yielding input (servo drive; module docstring)."""
    if dyn.speed_loop_gain is None:
        return g2(design, dyn)
    p = _servo(design, dyn)
    k_t = torsional_stiffness(design)
    num = _poly(np.convolve([dyn.mu2, k_t], p["yielding"]), np.convolve([dyn.J2, dyn.mu3, 0.0], p["den"]))
    return ct.tf(-num / design.R, p["den"])
