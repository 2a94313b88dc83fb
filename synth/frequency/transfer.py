"""Linear transfer functions of the ACFS around the working point (Eq. 52-54, model.md section 5)."""

from __future__ import annotations

import control as ct

from synth.model import lsm
from synth.model.design import Design
from synth.problem.types import Dynamics


def torsional_stiffness(design: Design) -> float:
    """K_t = R K_ACFS(0), N*m/rad."""
    return design.R * float(lsm.stiffness(design, 0.0))


def drive_tf(dyn: Dynamics) -> ct.TransferFunction:
    """Gm(s) = Km / (Tm^2 s^2 + 2 xi_m Tm s + 1): speed command to input speed (Eq. 52)."""
    tm = dyn.motor_time_constant
    return ct.tf([dyn.motor_gain], [tm * tm, 2 * dyn.motor_damping * tm, 1.0])


def g1(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """G1(s) = F/omega_cmd, reel held: Km (mu2 s + K_t) / (R s (Tm^2 s^2 + 2 xi Tm s + 1)) (Eq. 53)."""
    s = ct.tf("s")
    return drive_tf(dyn) * (dyn.mu2 * s + torsional_stiffness(design)) / (design.R * s)


def g2(design: Design, dyn: Dynamics) -> ct.TransferFunction:
    """G2(s) = F/theta2, input held: -(J2 s^2 + (mu2 + mu3) s + K_t) / R (Eq. 53-54)."""
    return ct.tf([-dyn.J2 / design.R, -(dyn.mu2 + dyn.mu3) / design.R, -torsional_stiffness(design) / design.R], [1.0])
