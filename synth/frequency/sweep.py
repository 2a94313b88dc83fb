"""A virtual swept-sine experiment on the simulator (paper section 5.2).

With the sling end fixed and the force controller off, the speed command is a cosine (so the input
angle oscillates about the working point) at each frequency for ``cycles`` full periods after
``settle_cycles`` discarded ones; the linear component of the sling force is taken by Fourier
analysis. The command amplitude grows with frequency so the LSM angle amplitude stays at
``q_amplitude``, as the paper raises its excitation above 1 Hz, but no further than keeps the drive's
inertial torque below half its limit (the linear regime).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from synth.dynamics.analysis import first_harmonic
from synth.dynamics.plant import N_INPUTS
from synth.dynamics.simulate import Simulator
from synth.model.design import Design
from synth.problem.types import Problem


def virtual_sweep(problem: Problem, design: Design, frequencies_hz, q_amplitude: float = math.radians(0.5),
                  cycles: int = 10, settle_cycles: int = 2, coulomb: bool = False) -> dict:
    """Frequency response F/omega_cmd of the simulated plant (G1 of Eq. 53 in its linear regime).

    Returns
    -------
    dict of arrays: frequency_hz, gain (N per rad/s), phase_deg, real, imag
    """
    sim = Simulator(replace(problem, dynamics=replace(problem.dynamics, sensor_noise=0.0, sensor_resolution=0.0)),
                    design)
    plant = sim.plant("prescribed", coulomb)
    dyn = problem.dynamics
    f_ref = problem.requirements.rated_force
    q_st = f_ref * design.R / design.T_prime
    out = []
    for f in np.asarray(frequencies_hz, float):
        w = 2 * math.pi * f
        amp = q_amplitude * w / dyn.motor_gain
        # stay linear: keep the drive's inertial torque J1 |d omega1/dt| below half its limit
        gm = abs(dyn.motor_gain / (1 - (w * dyn.motor_time_constant) ** 2
                                   + 2j * dyn.motor_damping * w * dyn.motor_time_constant))
        amp = min(amp, 0.5 * dyn.torque_limit / (dyn.J1 * w * gm))
        period_steps = 1.0 / f / dyn.servo_period
        n = int(round((settle_cycles + cycles) * period_steps))
        t = np.arange(n) * dyn.servo_period
        u = np.zeros((N_INPUTS, n))
        u[6] = f_ref
        u[8] = amp * np.cos(w * t)
        r = plant.simulate(plant.initial_state(0.0, f0=f_ref), u, 0.0, False, 0.0, 0.0, q_st)
        keep = t >= settle_cycles / f - 1e-12
        hf = first_harmonic(t[keep], r["force"][keep] - f_ref, f)
        hu = first_harmonic(t[keep], u[8][keep], f)
        out.append(hf / hu)
    h = np.array(out)
    f = np.asarray(frequencies_hz, float)
    return {"frequency_hz": f, "gain": np.abs(h), "phase_deg": np.degrees(np.unwrap(np.angle(h))), "real": h.real,
            "imag": h.imag}
