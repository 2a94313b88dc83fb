"""The time-domain plant with a compliant element (two-mass mode) and a filtered force sensor, checked by
independent routes: the frequency domain (synth.loop.g1_polynomials, synth.frequency.transfer), the
sampled-data response, a rigid limit, an equilibrium, the filter's recursion and energy conservation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from synth.dynamics.controller import discrete_controller
from synth.dynamics.plant import N_INPUTS, PARAMS, Structure, parameters, plant_for
from synth.dynamics.simulate import Simulator
from synth.errors import ProblemError
from synth.frequency.transfer import disturbance_tf, drive_speed_tf, drive_torque_tf, g2, input_speed_tf
from synth.frequency.transfer import torsional_stiffness as k_t_of
from synth.loop import g1_polynomials
from synth.model import lsm
from synth.problem.types import Scenario

DEG = math.pi / 180
J_D, J_I = 0.3, 0.1  # kg*m^2: the drive body (not liu2018's calibrated 12.5 kg*m^2) and the LSM input body
MODE_HZ = 10.0
K_C = J_I * (2 * math.pi * MODE_HZ) ** 2  # N*m/rad: the input body's mode at ~10 Hz (the drive body held)
K_V = J_D * 2 * math.pi * 100.0  # N*m*s/rad: a 100 Hz speed loop on the drive body
TAU_S = 5e-3  # s: the sensor's filter, corner at 32 Hz
FREQS = (2.0, 8.0, 10.0, 12.0)  # Hz: around the two-mass mode
SETTLE, SPAN = 2.0, 1.0  # s: the mode's transient decays as exp(-4 t) (zeta omega = (c_c + mu2) / (2 J_i))


def coupled(problem, **kw):
    """The example with the two-mass drive and the sensor filter; linear (no Coulomb friction, noise,
    quantisation, reachable limits) and on CasADi's VM (no compilation in the test)."""
    dyn = dict(
        J1=J_D + J_I,
        speed_loop_gain=K_V,
        coupling_stiffness=K_C,
        coupling_damping=0.6,
        coupling_inertia=J_I,
        mu2=0.2,
        sensor_time_constant=TAU_S,
        sensor_noise=0.0,
        sensor_resolution=0.0,
        torque_limit=1e4,
        speed_limit=1e3,
        jit=False,
    )
    dyn.update(kw)
    return dataclasses.replace(problem, dynamics=dataclasses.replace(problem.dynamics, **dyn))


def lstsq_harmonic(t, x, w):
    """Complex amplitude h of x = Re(h) sin(w t) + Im(h) cos(w t) + c (least squares): the response to a
    unit sin(w t) of a system H has h = H(j w)."""
    a = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(a, x, rcond=None)[0]
    return complex(c[0], c[1])


def tf_at(tf, s):
    return complex(tf(s))


@pytest.fixture(scope="module")
def sweep(example):
    """The reel held, the controller off, Coulomb off: a small sine of the external speed command on top
    of the command that holds the working point, one run per frequency. Per frequency: the harmonics of the
    measured and true force, omega1, omega_d (state) and the drive torque, per unit command."""
    p = coupled(example)
    d, dyn = p.design, p.dynamics
    sim = Simulator(p, d)
    plant = sim.plant("prescribed", False)
    f_ref = p.requirements.rated_force
    params = sim.parameters(lsm.pretwist_for_force(d, f_ref), enabled=False)
    x0 = plant.initial_state(params, 0.0, f_ref=f_ref)
    u_hold = x0[2] / dyn.motor_gain
    T = dyn.servo_period
    n = int(round((SETTLE + SPAN) / T))
    t = np.arange(n) * T
    keep = t >= SETTLE - 1e-12
    out = {}
    for f in FREQS:
        w = 2 * math.pi * f
        amp = 0.05 * DEG / abs(tf_at(input_speed_tf(d, dyn), 1j * w) / (1j * w))  # q amplitude 0.05 deg
        u = np.zeros((N_INPUTS, n))
        u[6] = f_ref
        u[8] = u_hold + amp * np.sin(w * t)
        r = plant.simulate(x0, u, params)
        assert np.max(np.abs(r["q"])) < 0.5 * DEG  # the LSM's small-signal regime
        series = {
            "measured": r["measured"] - f_ref,
            "force": r["force"] - f_ref,
            "omega1": r["omega1"],
            "omega_d": r["states"][plant.n_plant - 1],
            "torque": r["motor_torque"],
        }
        out[f] = {k: lstsq_harmonic(t[keep], v[keep], w) / amp for k, v in series.items()}
    return p, out


def test_the_two_mass_mode_is_near_10_hz(example):
    """The design of the test itself: D2 of g1_polynomials has a lightly damped pair at ~10 Hz, and the
    coupled G1 differs from the rigid drive's near it (so the sweep below can tell them apart)."""
    p = coupled(example)
    k_t = k_t_of(p.design)
    num, den = g1_polynomials(p.dynamics, k_t, p.design.R)
    tm = p.dynamics.motor_time_constant
    gm_pair = np.roots([tm * tm, 2 * p.dynamics.motor_damping * tm, 1.0])
    mode = min((r for r in np.roots(den) if r.imag > 0), key=lambda r: abs(abs(r) / (2 * math.pi) - MODE_HZ))
    assert np.min(np.abs(gm_pair - mode)) > 0.1 * abs(mode)  # the coupling's, not the drive filter's (12 Hz)
    assert abs(mode) / (2 * math.pi) == pytest.approx(MODE_HZ, rel=0.05)
    assert -mode.real / abs(mode) < 0.1  # lightly damped
    rigid = dataclasses.replace(p.dynamics, coupling_stiffness=None, coupling_damping=0.0, coupling_inertia=None)
    nr, dr = g1_polynomials(rigid, k_t, p.design.R)
    s = 2j * math.pi * MODE_HZ
    assert abs(np.polyval(num, s) / np.polyval(den, s)) > 2 * abs(np.polyval(nr, s) / np.polyval(dr, s))


@pytest.mark.parametrize("f", FREQS)
def test_simulated_response_matches_g1_of_the_coupled_filtered_plant(sweep, f):
    """F_measured / u_ext of the simulated plant within 2 % and 3 deg of G1 (loop.g1_polynomials); and,
    tighter, the sampled-data prediction: the command's zero-order hold (exp(-j w T / 2)), the true force
    G1 (tau_s s + 1), the discrete filter (1 - a) / (1 - a exp(-j w T)) (0.3 %, 0.3 deg)."""
    p, out = sweep
    d, dyn = p.design, p.dynamics
    w = 2 * math.pi * f
    s, T = 1j * w, dyn.servo_period
    num, den = g1_polynomials(dyn, k_t_of(d), d.R)
    g1 = np.polyval(num, s) / np.polyval(den, s)
    got = out[f]["measured"]
    assert abs(got) == pytest.approx(abs(g1), rel=0.02)
    assert abs(math.degrees(np.angle(got / g1))) < 3.0
    zoh = np.exp(-s * T / 2)
    a = math.exp(-T / TAU_S)
    true = g1 * (TAU_S * s + 1) * zoh
    filt = (1 - a) / (1 - a * np.exp(-s * T))
    for key, want in (("force", true), ("measured", true * filt)):
        assert abs(out[f][key] / want - 1) < 3e-3, (key, out[f][key], want)


@pytest.mark.parametrize("f", FREQS)
def test_simulated_motion_and_torque_match_transfer(sweep, f):
    """omega1, omega_d and the drive torque per unit command against input_speed_tf, drive_speed_tf and
    drive_torque_tf (with the command's zero-order hold), 0.3 %."""
    p, out = sweep
    d, dyn = p.design, p.dynamics
    s = 2j * math.pi * f
    zoh = np.exp(-s * dyn.servo_period / 2)
    # the states are those at the period's end: omega_d's series leads by one period
    for key, tf, lead in (
        ("omega1", input_speed_tf, 0),
        ("omega_d", drive_speed_tf, 1),
        ("torque", drive_torque_tf, 0),
    ):
        want = tf_at(tf(d, dyn), s) * zoh * np.exp(lead * s * dyn.servo_period)
        assert abs(out[f][key] / want - 1) < 3e-3, (key, out[f][key], want)


@pytest.mark.parametrize("f", (9.0, 10.0))
def test_sling_end_sine_matches_the_coupled_disturbance_path(example, f):
    """The controller off (its command held at the working point's), the sling end's velocity a sine: the
    true force error per unit reel speed equals Gd(s) / s of disturbance_tf, the coupled drive yielding
    (1 %, 0.5 deg: the end's motion is exact between samples, no hold). A light reel (J2 = 20 kg*cm^2) and
    the two-mass mode's frequencies, where the input body yields: the rigid drive's Gd and G2 (input held)
    are 10 % off."""
    p = coupled(example, J2=0.002)
    d, dyn = p.design, p.dynamics
    sim = Simulator(p, d)
    plant = sim.plant("prescribed", False)
    f_ref = p.requirements.rated_force
    params = sim.parameters(lsm.pretwist_for_force(d, f_ref), enabled=False)
    x0 = plant.initial_state(params, 0.0, f_ref=f_ref)
    T, w = dyn.servo_period, 2 * math.pi * f
    n = int(round((SETTLE + SPAN) / T))
    t = np.arange(n + 1) * T
    v = 2e-4  # m/s
    th, om, al = v / w * (1 - np.cos(w * t)) / d.R, v * np.sin(w * t) / d.R, v * w * np.cos(w * t) / d.R
    u = np.zeros((N_INPUTS, n))
    u[0], u[1], u[2], u[3], u[4] = th[:-1], om[:-1], al[:-1], th[1:], om[1:]
    u[6], u[8] = f_ref, x0[2] / dyn.motor_gain
    r = plant.simulate(x0, u, params)
    keep = t[:-1] >= SETTLE - 1e-12
    got = lstsq_harmonic(t[:-1][keep], r["force"][keep] - f_ref, w) / lstsq_harmonic(t[:-1][keep], om[:-1][keep], w)
    want = tf_at(disturbance_tf(d, dyn), 1j * w) / (1j * w)
    assert abs(got) == pytest.approx(abs(want), rel=0.01)
    assert abs(math.degrees(np.angle(got / want))) < 0.5
    rigid = dataclasses.replace(dyn, coupling_stiffness=None, coupling_damping=0.0, coupling_inertia=None)
    for other in (g2(d, dyn), disturbance_tf(d, rigid)):
        assert abs(got / (tf_at(other, 1j * w) / (1j * w)) - 1) > 0.08


def _fixed_end(problem, coulomb, duration=0.6, q0=2 * DEG, substeps=8):
    p = dataclasses.replace(problem, dynamics=dataclasses.replace(problem.dynamics, substeps=substeps))
    sc = Scenario("s", "fixed_end", duration=duration, settle=0.0, initial_q=q0)
    return Simulator(p, p.design).run(dataclasses.replace(sc, coulomb=coulomb, setpoint=None))


@pytest.mark.parametrize(("coulomb", "friction"), [(False, "stick_slip"), (True, "stick_slip"), (True, "smooth")])
def test_a_stiff_coupling_reproduces_the_rigid_drive(example, coulomb, friction):
    """Closed loop, fixed end, 2 deg off: the force trace with a coupling of k_c = 1e5 and 4e5 N*m/rad (its
    mode at 180 and 370 Hz) against the rigid drive's (J1 = J_d + J_i). The tolerance is the linear
    theory's: the coupling changes G1 below 20 Hz (the loop's transient) by at most
    max |G1(k_c) / G1(rigid) - 1| (0.4 % at 4e5, from g1_polynomials), so the traces may differ by that share
    of the transient's swing. Without friction the difference is O(1 / k_c): fourfold k_c, about a quarter.
    With Karnopp friction (the drive body's and the reel's pairs) within the same bound: the drive-side pair
    holds the drive body as it held the rigid input; the smooth model's on the drive body's speed as well."""
    rigid = coupled(
        example,
        sensor_time_constant=0.0,
        coupling_stiffness=None,
        coupling_damping=0.0,
        coupling_inertia=None,
        friction_model=friction,
    )
    ref = _fixed_end(rigid, coulomb)
    swing = float(np.ptp(ref.series["force"]))
    assert swing > 1.0  # a real transient (N; the low-stiffness LSM: 2 deg are 1.6 N)
    k_t, R = k_t_of(example.design), example.design.R
    f = np.linspace(0.01, 20.0, 400)
    s = 2j * math.pi * f
    nr, dr = g1_polynomials(rigid.dynamics, k_t, R)
    errs = []
    for k_c in (1e5, 4e5):
        stiff = coupled(
            example, sensor_time_constant=0.0, coupling_stiffness=k_c, coupling_damping=0.0, friction_model=friction
        )
        nc, dc = g1_polynomials(stiff.dynamics, k_t, R)
        bound = np.max(np.abs(np.polyval(nc, s) * np.polyval(dr, s) / (np.polyval(dc, s) * np.polyval(nr, s)) - 1))
        r = _fixed_end(stiff, coulomb)
        errs.append(float(np.max(np.abs(r.series["force"] - ref.series["force"]))))
        assert errs[-1] < bound * swing, (k_c, errs[-1], bound * swing)
        np.testing.assert_allclose(r.series["q"], ref.series["q"], atol=bound * np.ptp(ref.series["q"]))
    assert bound < 5e-3
    if not coulomb:  # smooth in 1 / k_c without friction's switching
        assert 3 < errs[0] / errs[1] < 5.5, errs


def _equilibrium_q(problem, q_st, enabled_gain):
    """The LSM angle where the closed loop rests at a fixed end: T(q) / R = F_ref - T(q) / (k_v Km C(1)), the
    drive's standing speed error T / k_v made by the controller's static error (bisection)."""
    d, f_ref = problem.design.replace(q_st=q_st), problem.requirements.rated_force

    def g(q):
        t = float(lsm.torque(d, q))
        return t / d.R - f_ref + t / enabled_gain

    lo, hi = -5 * DEG, 5 * DEG
    assert g(lo) * g(hi) < 0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("delay", [False, True])
def test_the_initial_state_is_an_equilibrium_of_the_coupled_filtered_loop(example, delay):
    """Controller on, fixed end, no noise, the loop started at its rest angle: no state moves (the coupling
    carries T(q0), the filter sits on the measurement, the controller on its static error)."""
    p = coupled(example, delay=delay)
    d, dyn = p.design, p.dynamics
    A, B, C, D = discrete_controller(p.controller, dyn.servo_period)
    c_dc = float((C @ np.linalg.solve(np.eye(A.shape[0]) - A, B) + D).item())
    f_ref = p.requirements.rated_force
    q_st = lsm.pretwist_for_force(d, f_ref)
    q0 = _equilibrium_q(p, q_st, dyn.speed_loop_gain * dyn.motor_gain * c_dc)
    sim = Simulator(p, d)
    plant = sim.plant("prescribed", True)
    params = sim.parameters(q_st, enabled=True)
    x0 = plant.initial_state(params, q0, f_ref=f_ref)
    assert x0[plant.n_plant - 2] - x0[0] == pytest.approx(float(lsm.torque(d.replace(q_st=q_st), q0)) / K_C)
    n = 500
    u = np.zeros((N_INPUTS, n))
    u[6] = f_ref
    r = plant.simulate(x0, u, params)
    scale = np.maximum(np.abs(x0), 1.0)
    drift = np.max(np.abs(r["states"] - x0[:, None]) / scale[:, None])
    assert drift < 1e-9, drift
    assert np.max(np.abs(r["force"] - r["force"][0])) < 1e-8
    # and the equilibrium is not trivial: started at q = 0 instead, the loop moves
    moved = plant.simulate(plant.initial_state(params, 0.0, f_ref=f_ref), u, params)
    assert np.max(np.abs(moved["q"] - moved["q"][0])) > 1e-2 * abs(q0)


def test_without_a_filter_the_measurement_is_the_force_plus_noise_quantised(example):
    """sensor_time_constant = 0 (the shipped example, noise and quantisation on): the measurement is
    round((F + noise) / res) res bit for bit, the filter's state is F + noise exactly, and the parameter
    vector's new entries are 0 (the rigid, unfiltered step of before)."""
    sc = Scenario("s", "fixed_end", duration=0.4, settle=0.0, initial_q=2 * DEG, seed=3)
    r = Simulator(example, example.design).run(sc)
    dyn = example.dynamics
    assert dyn.sensor_time_constant == 0 and dyn.sensor_noise > 0 and dyn.sensor_resolution > 0
    noise = dyn.sensor_noise * np.random.default_rng(3).standard_normal(len(r.t))
    raw = r.series["force"] + noise
    res = dyn.sensor_resolution
    np.testing.assert_array_equal(r.series["measured"], np.floor(raw / res + 0.5) * res)
    np.testing.assert_array_equal(r.series["states"][-2], raw)
    p = dict(zip(PARAMS, parameters(dyn, example.controller, 0.1)))
    assert [p[k] for k in ("coupling_stiffness", "coupling_damping", "coupling_inertia", "sensor_filter")] == [0] * 4
    assert not Structure.of(dyn, "prescribed").coupled


def test_the_filter_is_the_first_order_recursion_at_the_servo_rate(example):
    """With tau_s, quantisation and noise on (closed loop, 2 deg off): the filter's state follows m[k] =
    a m[k-1] + (1 - a) (F[k] + noise[k]), a = exp(-T / tau_s), from the initial state's, and the controller
    sees it quantised."""
    p = dataclasses.replace(
        example, dynamics=dataclasses.replace(example.dynamics, sensor_time_constant=TAU_S, jit=False)
    )
    dyn, f_ref = p.dynamics, p.requirements.rated_force
    sim = Simulator(p, p.design)
    r = sim.run(Scenario("s", "fixed_end", duration=0.3, settle=0.0, initial_q=2 * DEG, seed=5))
    noise = dyn.sensor_noise * np.random.default_rng(5).standard_normal(len(r.t))
    a = math.exp(-dyn.servo_period / TAU_S)
    params = sim.parameters(lsm.pretwist_for_force(p.design, f_ref), enabled=True)
    assert dict(zip(PARAMS, params))["sensor_filter"] == pytest.approx(a, rel=1e-15)
    prev = sim.plant("prescribed", True).initial_state(params, 2 * DEG, f_ref=f_ref)[-2]
    m = np.empty(len(r.t))
    for k, x in enumerate(r.series["force"] + noise):
        prev = m[k] = a * prev + (1 - a) * x
    np.testing.assert_allclose(r.series["states"][-2], m, rtol=0, atol=1e-9)
    res = dyn.sensor_resolution
    np.testing.assert_array_equal(r.series["measured"], np.floor(r.series["states"][-2] / res + 0.5) * res)
    assert np.max(np.abs(m - (r.series["force"] + noise))) > 10 * res  # the filter does something


def _mechanical_energy(problem, x, q_st):
    """0.5 J_d w_d^2 + 0.5 J_i w1^2 + 0.5 k_c (theta_d - theta1)^2 + V_LSM(q) of the states x, the reel held."""
    d = problem.design.replace(q_st=q_st)
    th1, w1, thd, wd = x[0], x[1], x[4], x[5]
    v = np.asarray(lsm.energy(d, th1)).ravel()
    return 0.5 * J_D * wd**2 + 0.5 * J_I * w1**2 + 0.5 * K_C * (thd - th1) ** 2 + v


def _energy_drift(problem, dyn):
    """Max |E - E(0)| over 1 s per the initial kinetic energy; and the coupling's largest energy per it."""
    plant = plant_for(problem.design, Structure.of(dyn, "prescribed", False), jit=False)
    params = parameters(dyn, problem.controller, 0.0, enabled=False)  # no pre-twist: the LSM at rest at q = 0
    x0 = np.zeros(plant.n_state)
    x0[0], x0[5] = 1 * DEG, 0.3  # theta1 (q), omega_d (rad/s); the coupling unloaded
    x = plant.simulate(x0, np.zeros((N_INPUTS, 1000)), params)["states"]
    e = _mechanical_energy(problem, np.column_stack([x0, x]), 0.0)
    kinetic = 0.5 * J_D * 0.3**2
    return np.max(np.abs(e - e[0])) / kinetic, 0.5 * K_C * np.max((x[4] - x[0]) ** 2) / kinetic


def test_the_coupling_and_the_lsm_exchange_energy_without_loss(example):
    """No friction, no damping, no drive torque (k_v = 0, the controller off), the reel held, the input 1 deg
    off and the drive body moving: the drive body, the coupling, the input body and the LSM exchange energy,
    whose total stays constant within RK4's error (halving the step cuts the drift about sixteenfold). It
    fails if the coupling torque acted on the wrong body or with the wrong inertia."""
    p = coupled(example)
    lossless = dataclasses.replace(  # k_v = 0 is no valid [dynamics]: the plant's own Dynamics
        p.dynamics,
        speed_loop_gain=0.0,
        mu1=0.0,
        mu2=0.0,
        mu3=0.0,
        coupling_damping=0.0,
        coulomb_input=0.0,
        coulomb_output=0.0,
        coulomb_relative=0.0,
    )
    fine, share = _energy_drift(p, dataclasses.replace(lossless, substeps=2))
    coarse, _ = _energy_drift(p, dataclasses.replace(lossless, substeps=1))
    assert share > 0.3  # the coupling takes a real share of the energy
    assert fine < 1e-6, fine
    assert fine < coarse / 8, (fine, coarse)


@pytest.mark.parametrize("pair", ["drive", "relative", "relative_free"])
def test_a_stuck_pair_loses_its_residual_speed_in_two_substeps(example, pair):
    """Karnopp's correction with the coupled bodies' own inertias: inside the stick band a pair whose
    Coulomb torque can hold it decays its residual speed as v' = -v / (2 h) (model: "in two substeps"), so
    RK4 leaves v R(-1/2)^n after a period of n substeps, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24. The drive
    body's pair (J_d, its own torques, the coupling's among them) and the relative pair on the input body
    (J_i; with the reel held, and free). It fails with J1 in place of J_d or J_i."""
    p = coupled(example, coulomb_output=0.0, substeps=2)
    # the drive body's pair with the relative one sliding (its kinetic torque is not the drive body's)
    big = {"coulomb_input": 50.0, "coulomb_relative": 5.0} if pair == "drive" else {"coulomb_relative": 50.0}
    dyn = dataclasses.replace(p.dynamics, **big)
    mode = "free" if pair == "relative_free" else "prescribed"
    plant = plant_for(p.design, Structure.of(dyn, mode, True), jit=False)
    params = parameters(dyn, p.controller, 0.0, enabled=False)
    v0 = 0.5 * dyn.friction_velocity
    x0 = np.zeros(plant.n_state)
    x0[0] = 0.2 * DEG  # the LSM and the coupling loaded: the pair holds a torque
    idx = plant.n_plant - 1 if pair == "drive" else 1  # omega_d, or omega1 (the reel at rest)
    x0[idx] = v0
    if pair == "drive":
        x0[1] = 30 * dyn.friction_velocity  # the input body slides on the held reel for the three periods
    x = plant.simulate(x0, np.zeros((N_INPUTS, 3)), params)["states"]
    z = -0.5
    rk4 = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    rel = x[idx] - (x[5] if mode == "free" else 0.0)  # the pair's speed: omega_d, or omega1 - omega2
    np.testing.assert_allclose(rel, v0 * rk4 ** (2 * np.arange(1, 4)), rtol=1e-9)
    if pair == "drive":
        assert np.all(x[1] > dyn.friction_velocity)


def test_a_coupling_too_stiff_for_the_substeps_is_refused(example):
    """The two-mass mode sqrt(k_c (1 / J_d + 1 / J_i)) must be resolved by RK4 as the speed loop's pole is:
    k_c = 4e6 N*m/rad (7300 rad/s) with 2 substeps of 0.5 ms is refused, naming the key and the need."""
    p = coupled(example, coupling_stiffness=4e6, substeps=2)
    with pytest.raises(ProblemError, match=r"dynamics\.substeps.*at least 8 substeps for the coupling's mode"):
        Simulator(p, p.design)
    Simulator(coupled(example, coupling_stiffness=4e6, substeps=8), p.design)  # enough


def test_smooth_friction_acts_on_the_drive_body_and_the_reel(example):
    """Smooth friction, the reel free (no load), no drive torque (k_v = 0) and no viscous friction: the
    angular momentum J_d omega_d + J_i omega1 + J2 omega2 changes only by the ground pairs' torques,
    -F_C1 tanh(omega_d / v_s) - F_C3 tanh(omega2 / v_s) (the coupling, the LSM and the relative pair are
    internal), integrated by the trapezoid rule over the periods (1e-3 of the change). The drive body
    starts at 3 v_s, the rest at rest: the input body's speed in place of omega_d would be another answer."""
    p = coupled(example)
    dyn = dataclasses.replace(
        p.dynamics,
        speed_loop_gain=0.0,
        mu1=0.0,
        mu2=0.0,
        mu3=0.0,
        coulomb_input=0.02,
        coulomb_relative=0.01,
        coulomb_output=0.005,
        friction_model="smooth",
    )
    plant = plant_for(p.design, Structure.of(dyn, "free", True), jit=False)
    params = parameters(dyn, p.controller, 0.0, enabled=False)
    vs = dyn.friction_velocity
    x0 = np.zeros(plant.n_state)
    x0[7] = 3 * vs  # omega_d
    x = np.column_stack([x0, plant.simulate(x0, np.zeros((N_INPUTS, 200)), params)["states"]])
    w1, w2, wd = x[1], x[5], x[7]
    momentum = J_D * wd + J_I * w1 + dyn.J2 * w2
    torque = -dyn.coulomb_input * np.tanh(wd / vs) - dyn.coulomb_output * np.tanh(w2 / vs)
    T = dyn.servo_period
    expected = momentum[0] + np.concatenate([[0.0], np.cumsum(0.5 * T * (torque[1:] + torque[:-1]))])
    change = abs(momentum[-1] - momentum[0])
    assert change > 0.5 * dyn.coulomb_input * 200 * T * np.tanh(1.0)  # friction did act
    assert np.max(np.abs(momentum - expected)) < 1e-3 * change
    assert np.ptp(w1) > 0.5 * vs  # the input body moved: the coupling passed momentum on
