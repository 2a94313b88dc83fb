"""`synth simulate`: the closed-loop time-domain model against closed forms and linear theory."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from synth.cli import main
from synth.dynamics.analysis import first_harmonic
from synth.dynamics.controller import controller_tf
from synth.dynamics.simulate import (
    Simulation,
    Simulator,
    analytic_recovery,
    failing_limits,
    simulation_checks,
    warned_limits,
)
from synth.frequency.transfer import disturbance_tf, g1, g2
from synth.model import lsm
from synth.problem.types import Scenario
from tests.conftest import EXAMPLE, example_text, run_cli, write_problem

DEG = math.pi / 180


def variant(problem, scenarios=(), **dyn):
    return dataclasses.replace(
        problem, dynamics=dataclasses.replace(problem.dynamics, **dyn), scenarios=tuple(scenarios) or problem.scenarios
    )


def scenario(kind, name="s", **kw):
    defaults = {"duration": 5.0, "settle": 1.0, "setpoint": None}
    defaults.update(kw)
    return Scenario(name, kind, **defaults)


def run(problem, sc):
    return Simulator(problem, problem.design).run(sc)


@pytest.mark.parametrize("mu2", [None, 0.05])
def test_self_recovery_matches_eq_56(example, mu2):
    """Controller off, the brake holds the input, a small impulse: omega_n and xi within 2 % of Eq. 56.

    The shipped (calibrated) mu2 makes the recovery overdamped (xi about 8); mu2 = 0.05 N*m*s/rad gives
    the paper's under-damped oscillation."""
    p = example if mu2 is None else variant(example, mu2=mu2)
    r = run(p, next(s for s in p.scenarios if s.kind == "impulse"))
    m = r.metrics
    wn, xi = analytic_recovery(p.design, p)
    k_t = p.design.R * lsm.stiffness(p.design, 0.0)
    assert wn == pytest.approx(math.sqrt(k_t / p.dynamics.J2))
    assert (xi > 1) == (mu2 is None)
    assert m["analytic_natural_frequency_hz"] == pytest.approx(wn / (2 * math.pi))
    assert m["natural_frequency_hz"] == pytest.approx(m["analytic_natural_frequency_hz"], rel=0.02)
    assert m["damping_ratio"] == pytest.approx(m["analytic_damping_ratio"], rel=0.02)
    assert np.max(np.abs(r.series["omega1"])) < 1e-9  # the brake holds the input


def _energy(problem, r):
    d, dyn = problem.design, problem.dynamics
    q_st = r.metrics["setpoint"] * d.R / d.T_prime
    dd = d.replace(q_st=q_st)
    th1, th2, w2 = r.series["states"][0], r.series["theta2"], r.series["omega2"]
    v = np.asarray(lsm.energy(dd, th1 - th2)).ravel()
    return 0.5 * dyn.J2 * w2**2 + v + r.metrics["setpoint"] * d.R * th2


@pytest.mark.parametrize("substeps", [1, 2])
def test_energy_is_conserved_without_friction_and_control(example, substeps):
    frictionless = variant(
        example,
        mu1=0.0,
        mu2=0.0,
        mu3=0.0,
        coulomb_input=0.0,
        coulomb_output=0.0,
        coulomb_relative=0.0,
        substeps=substeps,
    )
    sc = scenario("impulse", impulse=0.5, controller=False, duration=4.0, settle=0.0)
    r = run(frictionless, sc)
    e = _energy(frictionless, r)
    swing = 0.5 * frictionless.dynamics.J2 * np.max(r.series["omega2"] ** 2)
    drift = np.max(np.abs(e - e[0])) / swing
    assert drift < 1e-6
    if substeps == 2:  # fourth order: halving the step cuts the drift about sixteenfold
        coarse = run(variant(frictionless, substeps=1), sc)
        assert drift < np.max(np.abs(_energy(frictionless, coarse) - _energy(frictionless, coarse)[0])) / swing / 8


@pytest.mark.parametrize("drive", ["servo", "ideal"])
@pytest.mark.parametrize("f", [0.5, 1.0, 2.0])
def test_small_sine_matches_the_linear_closed_loop(example, f, drive):
    """|F_err / v_end| of the nonlinear discrete loop within 5 % of S(jw) Gd(jw) / (R jw): the
    disturbance path with the yielding servo drive, G2 of Eq. 53-54 with the ideal one."""
    linear = variant(
        example, coulomb_input=0.0, coulomb_output=0.0, coulomb_relative=0.0, sensor_noise=0.0, sensor_resolution=0.0
    )
    if drive == "ideal":
        linear = variant(linear, speed_loop_gain=None, mu2=0.05, motor_gain=2.0, J1=0.66565)
    a = 1e-3
    sc = scenario("sine_velocity", frequency=f, amplitude=a, duration=(4 + 6) / f, settle=4 / f)
    r = run(linear, sc)
    t, err = r.t, r.series["force"] - r.series["reference"]
    after = t >= 4 / f
    measured = abs(first_harmonic(t[after], err[after], f)) / a
    d, dyn = linear.design, linear.dynamics
    s = 2j * math.pi * f
    L = controller_tf(linear.controller)(s) * g1(d, dyn)(s)
    predicted = abs(disturbance_tf(d, dyn)(s) / (1 + L) / (d.R * s))
    assert measured == pytest.approx(predicted, rel=0.05)
    if drive == "ideal":
        assert complex(disturbance_tf(d, dyn)(s)) == pytest.approx(complex(g2(d, dyn)(s)))


def _tail_ptp(r, seconds):
    return float(np.ptp(r.series["force"][r.t > r.t[-1] - seconds]))


def test_fixed_end_settles_to_the_drives_static_error_without_a_limit_cycle(example):
    """Friction on (Karnopp), no noise: the error settles to a constant, the closed form of the yielding
    drive e = F_ref R / (k_v Km P + R) within the drive-side friction's dead band F_C1 / (k_v Km P)."""
    quiet = variant(example, sensor_noise=0.0, sensor_resolution=0.0)
    sc = dataclasses.replace(next(s for s in example.scenarios if s.kind == "fixed_end"), duration=12.0)
    r = run(quiet, sc)
    assert r.metrics["coulomb_friction"]
    dyn, ctrl = quiet.dynamics, quiet.controller
    f_ref, R = r.metrics["setpoint"], quiet.design.R
    closed_form = f_ref * R / (dyn.speed_loop_gain * dyn.motor_gain * ctrl.P + R)
    dead_band = dyn.coulomb_input / (dyn.speed_loop_gain * dyn.motor_gain * ctrl.P)
    err = f_ref - r.series["force"][-1]
    assert abs(err - closed_form) <= dead_band * (1 + 1e-6)
    assert _tail_ptp(r, 2.0) < 1e-3  # settled: no sustained oscillation
    frictionless = run(variant(quiet, coulomb_input=0.0, coulomb_output=0.0), sc)
    assert f_ref - frictionless.series["force"][-1] == pytest.approx(closed_form, rel=1e-3)


def test_an_lsm_friction_that_locks_the_lsm_chatters(example):
    """The detector of the test above can fail: Coulomb friction inside the LSM strong enough to lock it
    turns the fixed end into a sustained stick-slip cycle of several newtons (why the shipped
    coulomb_relative is 0)."""
    sticky = variant(example, sensor_noise=0.0, sensor_resolution=0.0, coulomb_relative=0.3)
    sc = dataclasses.replace(next(s for s in example.scenarios if s.kind == "fixed_end"), duration=12.0)
    assert _tail_ptp(run(sticky, sc), 2.0) > 1.0


def test_fixed_end_error_with_noise_and_quantisation_is_of_the_papers_order(example):
    """Fig. 24: 0.5 N at the fixed end; the shipped model with its sensor noise and quantisation."""
    sc = dataclasses.replace(next(s for s in example.scenarios if s.kind == "fixed_end"), duration=8.0)
    m = run(example, sc).metrics
    assert 0.25 <= m["steady_state_error"] <= 1.0


def test_coulomb_friction_raises_the_sine_error_and_is_reported(example):
    sc = scenario("sine_velocity", frequency=1.0, amplitude=17.3e-3, duration=6.0, settle=2.0)
    with_f = run(example, sc).metrics
    without = run(example, dataclasses.replace(sc, coulomb=False)).metrics
    assert with_f["coulomb_friction"] and not without["coulomb_friction"]
    assert with_f["max_force_error"] > 1.5 * without["max_force_error"]
    assert with_f["rms_force_error"] > without["rms_force_error"]


def test_stick_slip_holds_the_reel_below_breakaway(example):
    """Karnopp: an unbalanced torque below F_C leaves the reel at rest; tanh friction lets it creep."""
    q0 = 2 * DEG
    unbalance = example.design.R * lsm.stiffness(example.design, 0.0) * q0
    sc = scenario("impulse", impulse=1e-9, controller=False, duration=3.0, settle=0.0, initial_q=q0)
    stick = run(variant(example, coulomb_output=2 * unbalance, coulomb_relative=0.0, friction_model="stick_slip"), sc)
    smooth = run(variant(example, coulomb_output=2 * unbalance, coulomb_relative=0.0, friction_model="smooth"), sc)
    moved_stick = np.ptp(stick.series["theta2"])
    moved_smooth = np.ptp(smooth.series["theta2"])
    assert moved_stick < 1e-5 * q0
    assert moved_smooth > 100 * moved_stick
    slip = run(variant(example, coulomb_output=0.5 * unbalance, coulomb_relative=0.0, friction_model="stick_slip"), sc)
    assert np.ptp(slip.series["theta2"]) > 0.1 * q0  # above breakaway it slides


def test_noise_is_deterministic_by_seed(example):
    sc = scenario("fixed_end", duration=1.0, settle=0.2, seed=3)
    a, b = run(example, sc), run(example, sc)
    np.testing.assert_array_equal(a.series["force"], b.series["force"])
    c = run(example, dataclasses.replace(sc, seed=4))
    assert not np.array_equal(a.series["measured"], c.series["measured"])


def test_compiled_and_virtual_machine_agree(example):
    sc = scenario("sine_velocity", frequency=2.0, amplitude=10e-3, duration=2.0, settle=0.5)
    compiled, vm = Simulator(example, example.design), Simulator(variant(example, jit=False), example.design)
    assert compiled.plant("prescribed", True).compiled, "no C compiler here: nothing compiled to compare"
    assert not vm.plant("prescribed", True).compiled
    a, b = compiled.run(sc), vm.run(sc)
    np.testing.assert_allclose(a.series["force"], b.series["force"], rtol=0, atol=1e-9)


def test_servo_substeps_converge(example):
    """RK4 converges (Coulomb friction off: Karnopp's stick events fall on the substep grid)."""
    sc = scenario("payload", mass=50.0, external_force=40.0, duration=3.0, settle=0.5, coulomb=False)
    a = run(variant(example, substeps=2), sc).series["force"]
    b = run(variant(example, substeps=8), sc).series["force"]
    assert np.max(np.abs(a - b)) < 1e-3


def test_payload_reports_the_gravity_error(example):
    sc = next(s for s in example.scenarios if s.kind == "payload")
    m = run(example, sc).metrics
    assert m["setpoint"] == pytest.approx(sc.mass * (9.80665 - 9.80665 / 6))
    assert m["gravity_error_max"] == pytest.approx(m["max_force_error"] / sc.mass)
    assert m["within_limits"]


def test_excitation_grid_cells(example):
    sc = dataclasses.replace(
        next(s for s in example.scenarios if s.kind == "excitation_grid"),
        frequencies=(0.5, 2.0),
        amplitudes=(3.5e-3, 17.3e-3),
        cycles=4,
        settle_cycles=2,
    )
    r = run(example, sc)
    assert len(r.grid) == 4
    assert all(c["force_error_max"] > 0 for c in r.grid)
    small, big = (
        next(c for c in r.grid if c["frequency_hz"] == 2.0 and c["amplitude"] == a) for a in (3.5e-3, 17.3e-3)
    )
    assert big["force_error_max"] > small["force_error_max"]  # a larger excitation, a larger error (Fig. 27)
    # the grid reaches what any of its cells reaches (not only its last cell's): the big 2 Hz cell saturates
    assert not big["within_limits"] and r.metrics["limits_reached"] == ["torque limit"]
    bad = sum(not c["within_limits"] for c in r.grid)
    assert r.metrics["notes"].startswith(f"torque limit reached in {bad} of 4 cells")


def test_a_limit_fails_or_warns_as_the_file_says(example):
    """One run that reaches the drive's torque limit, judged under each ``[verification] limits``: the
    simulation's verdict, its one Result line and verify's check of the scenario agree."""
    sc = Scenario("sine_2hz", "sine_velocity", frequency=2.0, amplitude=17.3e-3, cycles=1, settle_cycles=1)
    r = run(example, sc)
    assert r.metrics["limits_reached"] == ["torque limit"] and not r.metrics["within_limits"]
    tau = np.abs(r.series["motor_torque"])
    assert tau.max() == pytest.approx(example.dynamics.torque_limit, rel=1e-12)  # saturated, by the series itself
    for limits, passed in ((None, False), ("fail", False), ("warn", True)):
        p = example.replace(verification=dataclasses.replace(example.verification, limits=limits))
        sim = Simulation(p, p.design, (r,))
        assert sim.passed is passed and sim.failed == ([] if passed else ["sine_2hz"])
        assert sim.warned == (["sine_2hz"] if passed else [])
        results = [line for line in sim.report().splitlines() if line.startswith("Result:")]
        assert len(results) == 1 and results[0].startswith("Result: FAILED") is (not passed), results
        assert "LIMIT reached in sine_2hz (torque limit)" in results[0]
        check = next(c for c in simulation_checks(sim, p.verification) if c.name == "limits_reached:sine_2hz")
        assert check.passed is passed and check.key == "verification.limits"
        assert sim.to_json()["scenarios"][0]["limits_failed"] == ([] if passed else ["torque limit"])


def test_a_diverged_response_fails_under_either_rule():
    m = {"limits_reached": ["control window", "torque limit", "diverged"]}
    assert failing_limits(m, "fail") == m["limits_reached"] and warned_limits(m, "fail") == []
    assert failing_limits(m, "warn") == ["diverged"] and warned_limits(m, "warn") == ["control window", "torque limit"]
    assert failing_limits({"limits_reached": []}, "fail") == []


def test_grid_phase_lag_and_amplitude_match_linear_theory(example):
    """Coulomb friction off, small amplitude: each cell's first harmonic of the force error against the
    sling-end velocity equals Gd / (R s (1 + C Gc G1)), in gain (3 %: the discrete controller) and phase
    lag (1 deg, with the sign of Fig. 28)."""
    from synth.dynamics.controller import controller_tf
    from synth.frequency.transfer import disturbance_tf

    sc = dataclasses.replace(
        next(s for s in example.scenarios if s.kind == "excitation_grid"),
        frequencies=(0.5, 1.0, 2.0, 4.0),
        amplitudes=(3.5e-3,),
        cycles=4,
        settle_cycles=2,
        coulomb=False,
    )
    r = run(example, sc)
    d, dyn = example.design, example.dynamics
    loop = controller_tf(example.controller) * g1(d, dyn)
    gd = disturbance_tf(d, dyn)
    for c in r.grid:
        s = 2j * math.pi * c["frequency_hz"]
        theory = complex(gd(s)) / (d.R * s * (1 + complex(loop(s))))
        lag = (-math.degrees(np.angle(theory))) % 360
        assert c["force_error_amplitude"] == pytest.approx(abs(theory) * 3.5e-3, rel=0.03), c  # Tustin at 1 ms
        assert abs((c["phase_lag_deg"] - lag + 180) % 360 - 180) < 1.0, c


def test_simulate_cli_json_and_files(tmp_path):
    proc = run_cli(
        "simulate",
        EXAMPLE,
        "--json",
        "--plots",
        "--scenario",
        "fixed_end",
        "--scenario",
        "self_recovery",
        "--out",
        tmp_path / "out",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout)
    names = [s["name"] for s in obj["scenarios"]]
    assert names == ["fixed_end", "self_recovery"]
    keys = {
        "name",
        "kind",
        "max_force_error",
        "rms_force_error",
        "steady_state_error",
        "peak_q",
        "natural_frequency_hz",
        "damping_ratio",
        "analytic_natural_frequency_hz",
        "analytic_damping_ratio",
    }
    for s in obj["scenarios"]:
        assert keys <= set(s)
    assert obj["scenarios"][0]["natural_frequency_hz"] is None and obj["scenarios"][1]["natural_frequency_hz"] > 0
    sim = tmp_path / "out" / "simulation"
    assert (sim / "simulation.json").exists() and (sim / "fixed_end.png").stat().st_size > 0


def test_grid_csv_is_written(tmp_path, capsys):
    text = example_text() + ""
    path = write_problem(
        tmp_path,
        text.replace(
            'kind = "excitation_grid"',
            'kind = "excitation_grid"\nfrequencies = [1.0, 2.0]\namplitudes = ["3.5 mm/s"]\ncycles = 3',
        ),
    )
    assert main(["simulate", str(path), "--scenario", "excitation_grid", "--out", str(tmp_path / "o")]) == 0
    rows = (tmp_path / "o" / "simulation" / "excitation_grid.csv").read_text().strip().splitlines()
    assert rows[0].startswith("frequency_hz,amplitude,force_error_max,force_error_amplitude,phase_lag_deg")
    assert len(rows) == 3


@pytest.mark.parametrize(
    "edit,key",
    [
        (('kind = "impulse"', 'kind = "impuls"'), "scenarios.self_recovery.kind"),
        (('J2 = "200 kg*cm^2"', 'J2 = "200 mm"'), "dynamics.J2"),
        (("motor_gain = 0.2615453", "motor_gian = 0.2615453"), "dynamics.motor_gian"),
        (('name = "sine_2hz"', 'name = "sine_1hz"'), "scenarios.sine_1hz.name"),
    ],
)
def test_bad_dynamics_input_exits_2(tmp_path, capsys, edit, key):
    path = write_problem(tmp_path, example_text().replace(*edit))
    assert main(["simulate", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert key in err and len(err.strip().splitlines()) == 1


def test_simulate_without_dynamics_exits_2(tmp_path, capsys):
    text = example_text().split("# ---- ACFS dynamics")[0]
    assert main(["simulate", str(write_problem(tmp_path, text))]) == 2
    assert "[dynamics]" in capsys.readouterr().err


@pytest.mark.parametrize("delay", [False, True])
def test_controller_uses_this_or_the_previous_measurement(example, delay):
    """The discrete controller: u_k = C x_k + D (F_ref - F_meas), with F_meas of period k, or of
    period k - 1 with the one-period delay."""
    from synth.dynamics.controller import discrete_controller

    p = variant(example, delay=delay, sensor_resolution=0.0)
    r = run(p, scenario("fixed_end", duration=0.3, settle=0.0, initial_q=1 * DEG, seed=1))
    A, B, C, D = discrete_controller(p.controller, p.dynamics.servo_period)
    states, meas, u = r.series["states"], r.series["measured"], r.series["command"]
    n_plant = 4
    for k in range(1, 50):
        xc = states[n_plant : n_plant + A.shape[0], k - 1]
        used = states[-1, k - 1] if delay else meas[k]
        expected = float((C @ xc).item() + D.item() * (r.metrics["setpoint"] - used))
        assert u[k] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_motion_csv_reproduces_the_analytic_sine(example, tmp_path):
    f, a = 1.0, 10e-3
    t = np.linspace(0, 6, 6001)
    x = a / (2 * math.pi * f) * (1 - np.cos(2 * math.pi * f * t))
    path = tmp_path / "motion.csv"
    path.write_text("time,position\n" + "\n".join(f"{ti:.17g},{xi:.17g}" for ti, xi in zip(t, x)))
    sine = run(example, scenario("sine_velocity", frequency=f, amplitude=a, duration=5.0, settle=2.0))
    csv_run = run(example, scenario("motion_csv", file=str(path), duration=5.0, settle=2.0))
    assert csv_run.metrics["max_force_error"] == pytest.approx(sine.metrics["max_force_error"], rel=0.02)
    np.testing.assert_allclose(csv_run.series["theta2"], sine.series["theta2"], atol=1e-7)


def test_step_of_the_end_settles(example):
    """A 2 mm step of the end: the loop returns to the drive's static error (as at the fixed end)."""
    quiet = variant(
        example, coulomb_input=0.0, coulomb_output=0.0, coulomb_relative=0.0, sensor_noise=0.0, sensor_resolution=0.0
    )
    r = run(quiet, scenario("step", amplitude=2e-3, rise_time=0.2, duration=12.0, settle=0.3))
    assert r.series["theta2"][-1] == pytest.approx(2e-3 / example.design.R, rel=1e-6)
    dyn, R, f_ref = quiet.dynamics, quiet.design.R, r.metrics["setpoint"]
    static = f_ref * R / (dyn.speed_loop_gain * dyn.motor_gain * quiet.controller.P + R)
    assert f_ref - r.series["force"][-1] == pytest.approx(static, abs=2e-3)
    assert r.metrics["max_force_error"] > 10 * static  # the step itself disturbs the force


def test_bad_motion_csv_exits_2(tmp_path, capsys):
    (tmp_path / "m.csv").write_text("time,position\n0,0\n1,oops\n")
    text = example_text() + '\n[[scenarios]]\nname = "recorded"\nkind = "motion_csv"\nfile = "m.csv"\n'
    path = write_problem(tmp_path, text)
    assert main(["simulate", str(path), "--scenario", "recorded", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "m.csv" in err and len(err.strip().splitlines()) == 1
