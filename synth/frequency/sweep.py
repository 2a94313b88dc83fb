"""A virtual swept-sine experiment on the simulator (paper section 5.2).

With the sling end fixed and the force controller off, the speed command is a cosine (so the input
angle oscillates about the working point) at each frequency for ``cycles`` full periods after
``settle_cycles`` discarded ones; the linear component of the sling force is taken by Fourier
analysis (the force the controller sees: through the sensor's filter when ``sensor_time_constant``
gives one, as G1 of :func:`synth.loop.g1_polynomials`; noise and quantisation are off). The command
amplitude grows with frequency so the LSM angle amplitude stays at ``q_amplitude``, as the paper raises
its excitation above 1 Hz, but no further than keeps the drive's oscillating torque below half of its
limit (the linear regime).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from synth.dynamics.analysis import first_harmonic
from synth.dynamics.plant import N_INPUTS
from synth.dynamics.simulate import Simulator
from synth.errors import ProblemError
from synth.frequency.transfer import drive_torque_tf, input_speed_tf
from synth.model import mechanism
from synth.model.mechanism import Mechanism
from synth.problem.types import Problem


def virtual_sweep(
    problem: Problem,
    design: Mechanism,
    frequencies_hz,
    q_amplitude: float = math.radians(0.5),
    cycles: int = 10,
    settle_cycles: int = 2,
    coulomb: bool = False,
) -> dict:
    """Frequency response F/omega_cmd of the simulated plant (G1 of Eq. 53 in its linear regime).

    A drive that yields under load (servo drive) gets the constant command that holds the working
    point's force on top of the sine, as the paper's sweep holds 500 N. The input angle's amplitude is
    that of the LSM input terminal (beyond a coupling, :func:`synth.frequency.transfer.input_speed_tf`).

    Returns
    -------
    dict of arrays: frequency_hz, gain (N per rad/s), phase_deg, real, imag
    """
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    dyn = replace(problem.dynamics, sensor_noise=0.0, sensor_resolution=0.0)
    sim = Simulator(problem.replace(dynamics=dyn), design)
    plant = sim.plant("prescribed", coulomb)
    f_ref = problem.requirements.rated_force
    q_st = mechanism.pretwist_for_force(design, f_ref)
    params = sim.parameters(q_st, enabled=False)
    x0 = plant.initial_state(params, 0.0, f_ref=f_ref)
    u_hold = x0[2] / dyn.motor_gain if dyn.speed_loop_gain is not None else 0.0
    hold_torque = float(mechanism.torque(design.replace(q_st=q_st), 0.0)) if dyn.speed_loop_gain is not None else 0.0
    angle_tf, torque_tf = input_speed_tf(design, dyn), drive_torque_tf(design, dyn)
    out = []
    for f in np.asarray(frequencies_hz, float):
        w = 2 * math.pi * f
        s = 1j * w
        amp = q_amplitude / abs(complex(angle_tf(s)) / s)  # the input angle's amplitude is q_amplitude
        # stay linear: keep the drive's oscillating torque below half of what the limit leaves
        amp = min(amp, 0.5 * (dyn.torque_limit - abs(hold_torque)) / abs(complex(torque_tf(s))))
        period_steps = 1.0 / f / dyn.servo_period
        n = int(round((settle_cycles + cycles) * period_steps))
        t = np.arange(n) * dyn.servo_period
        u = np.zeros((N_INPUTS, n))
        u[6] = f_ref
        u[8] = u_hold + amp * np.cos(w * t)
        r = plant.simulate(x0, u, params)
        keep = t >= settle_cycles / f - 1e-12
        hf = first_harmonic(t[keep], r["measured"][keep] - f_ref, f)  # the filtered force (no noise, no steps)
        hu = first_harmonic(t[keep], u[8][keep], f)
        out.append(hf / hu)
    h = np.array(out)
    f = np.asarray(frequencies_hz, float)
    return {
        "frequency_hz": f,
        "gain": np.abs(h),
        "phase_deg": np.degrees(np.unwrap(np.angle(h))),
        "real": h.real,
        "imag": h.imag,
    }
