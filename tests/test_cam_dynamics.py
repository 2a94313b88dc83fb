"""The cam LSM in the dynamics (issue 22): the spline at a symbolic angle, the one dispatch point of the mechanism,
solve -> verify -> simulate of liu2018_cam through the command line, the simulator's small-signal stiffness against
the exported profile, and liu2018's requirements with the paper's stiffness statement near the ideal energy."""

from __future__ import annotations

import csv
import json
import math

import casadi as ca
import numpy as np
import pytest

import synth
from synth.cli import main
from synth.errors import ProblemError
from synth.manufacture.cam import Outline, section
from synth.model import cam, lsm, mechanism
from synth.model.cam import CamDesign
from tests.conftest import PROBLEMS

CAM = PROBLEMS / "liu2018_cam.toml"
IDEAL = PROBLEMS / "liu2018_cam_ideal.toml"
DEG = math.pi / 180


def _table(path) -> dict:
    """A cam_profile.csv's columns by their bare names (the header says each unit: angle_rad, pitch_radius_m)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    bare = {k: k.removesuffix("_rad").removesuffix("_m") for k in rows[0]}
    return {bare[k]: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _by_virtual_work(table, d: dict) -> tuple:
    """(q, F, x) from a profile table and the design alone: V = T'(q + q_st)^2 / 2 + N k_f x^2 / 2 with x = c0 + the
    roller centre's distance from the base circle, F = dV/dq / R (second-order differences)."""
    q = table["angle"]
    x = d["follower_preload"] + table["pitch_radius"] - d["base_radius"] - d["roller_radius"]
    v = 0.5 * d["T_prime"] * (q + d["q_st"]) ** 2 + 0.5 * d["followers"] * d["follower_rate"] * x * x
    return q, np.gradient(v, q, edge_order=2) / d["R"], x


@pytest.fixture(scope="module")
def solved(cam_solved):
    """liu2018_cam solved once through the command line (the shared :func:`tests.conftest.cam_solved`), then
    verified (its solution.json): (folder, exit codes)."""
    verify = main(["verify", str(cam_solved / "solution.json"), "--out", str(cam_solved), "--quiet"])
    return cam_solved, 0, verify


@pytest.fixture(scope="module")
def ideal(tmp_path_factory):
    """liu2018_cam_ideal.toml solved once through the command line: the folder."""
    root = tmp_path_factory.mktemp("cam_ideal") / "liu2018_cam_ideal"
    assert main(["solve", str(IDEAL), "--out", str(root), "--quiet"]) == 0
    return root


def _hand_design(n: int = 9) -> CamDesign:
    """A cam of liu2018's size, its lift the closed form at n knots with a bump: no solve needed."""
    base = CamDesign(144.0, 0.347, 0.0094, 0.4, 0.1, 15 * DEG, 0.06, 0.005, 2e5, 0.0, (0.0,) * n, 2)
    d = cam.closed_form_design(base, 15 * DEG * math.sqrt(144 / 4e5), n)
    return d.replace(lift=tuple(v + 1e-4 * math.sin(3 * j) for j, v in enumerate(d.lift[:-1])) + (0.0,))


# -- the spline at a symbolic q ------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [4, 9, 17])
def test_the_symbolic_spline_is_the_numeric_one_at_every_angle_and_beyond_the_stroke(n):
    d = _hand_design(n)
    q_h = d.stroke
    knots = cam.knots(n) * q_h
    q = np.concatenate([np.linspace(-1.4 * q_h, 1.4 * q_h, 1201), knots, -knots, [0.0]])
    x = ca.SX.sym("q")
    f = ca.Function("f", [x], [*cam.lift_symbolic(d, x), cam.cam_torque(d, x), mechanism.torque(d, x)])
    symbolic = np.array([[float(v) for v in f(a)] for a in q]).T
    numeric = [np.asarray(ca.evalf(v), float).ravel() for v in cam.lift_at(d, q)]
    numeric += [np.asarray(ca.evalf(cam.cam_torque(d, q)), float).ravel(), mechanism.torque(d, q)]
    for name, s, v in zip(("s", "ds/dq", "d2s/dq2", "cam torque", "torque"), symbolic, numeric):
        assert np.max(np.abs(s - v)) <= 1e-12 * np.max(np.abs(v)), name
    # the closed form too, and the numbers a float q gives
    closed = d.replace(lift=cam.CLOSED_FORM, follower_preload=0.004)
    g = ca.Function("g", [x], [mechanism.torque(closed, x)])
    inside = np.linspace(-q_h, q_h, 101)
    assert np.allclose([float(g(a)) for a in inside], mechanism.torque(closed, inside), rtol=1e-13, atol=0)
    assert isinstance(mechanism.torque(d, 0.1), float) and mechanism.torque(d, 0.1) == mechanism.torque(d, [0.1])[0]


def test_the_derivative_of_the_energy_is_the_torque_and_its_derivative_the_stiffness():
    d = _hand_design()
    x = ca.SX.sym("q")
    torque = mechanism.torque(d, x)
    f = ca.Function("f", [x], [ca.jacobian(mechanism.energy(d, x), x), torque, ca.jacobian(torque, x) / d.R])
    q = np.concatenate([np.linspace(-d.stroke, d.stroke, 601), [0.0]])
    dv, t, k = (np.array(v) for v in zip(*[[float(v) for v in f(a)] for a in q]))
    assert np.max(np.abs(dv - t)) <= 1e-12 * np.max(np.abs(t))
    stiffness = mechanism.stiffness(d, q)  # [T' + N k_f (s'^2 + x s'')] / R, the model's closed form
    assert np.max(np.abs(k - stiffness)) <= 1e-10 * np.max(np.abs(stiffness))
    assert k[-1] == pytest.approx(mechanism.stiffness_at_zero(d), rel=1e-12)  # at q = 0 too (|q| one-sided)
    # the torque at q = 0 is T' q_st: the followers push radially there (s'(0) = 0)
    assert mechanism.torque(d, 0.0) == pytest.approx(d.T_prime * d.q_st, rel=1e-14)


def test_the_springs_path_is_the_lsm_functions_themselves(example):
    d, q, x = example.design, np.linspace(-0.2, 0.2, 7), ca.SX.sym("q")
    assert not mechanism.is_cam(d) and mechanism.kind(d) == "springs"
    assert np.array_equal(np.asarray(mechanism.torque(d, q)), np.asarray(lsm.torque(d, q)))
    assert str(mechanism.torque(d, x)) == str(lsm.torque(d, x))
    assert mechanism.torsional_stiffness_at_zero(d) == lsm.torsional_stiffness_at_zero(d)
    assert mechanism.pretwist_for_force(d, 500.0) == lsm.pretwist_for_force(d, 500.0)
    assert mechanism.stiffness_at_zero(d) == float(lsm.stiffness(d, 0.0))
    # the cam's rollers: no friction modelled
    c = _hand_design()
    assert mechanism.friction_torque(c, x, 0.1, 0.1).is_zero()
    assert not np.any(mechanism.hysteresis_curve(c, q, 0.1, 0.1))


# -- liu2018_cam through the pipeline ----------------------------------------------------------------------
def test_a_solved_cam_verifies_with_the_identified_plant_applying(solved):
    root, solve, verify = solved
    assert (solve, verify) == (0, 0)
    v = json.loads((root / "verification" / "verification.json").read_text())
    assert v["passed"] and v["deciding_loops"] == ["identified", "model"]
    assert v["identified_applicability"]["status"] == "applicable"
    k0 = v["identified_applicability"]["design_stiffness_n_per_deg"]
    assert 0.45 * 0.95 <= k0 <= 0.45 * 1.05
    design = v["simulation"]["design"]
    assert design["followers"] == 2 and len(design["lift"]) == 9  # the cam's design (CamDesign.to_dict)


def test_the_simulators_small_signal_stiffness_is_the_exported_profiles(solved):
    """Independent: K_t from the self-recovery the compiled plant simulated (omega_n^2 J2, theta1 held) against a
    finite difference of the force by virtual work from cam_profile.csv, and R K_ACFS(0) of the model."""
    root, _, _ = solved
    d = json.loads((root / "solve.json").read_text())
    bar, follower = d["design"], d["cam"]
    q, _, x = _by_virtual_work(_table(root / "cam_profile.csv"), {**bar, **follower})
    i = int(np.argmin(np.abs(q)))
    assert abs(q[i]) < 1e-12  # the table has q = 0 (an odd number of points over +-q_H)
    v = 0.5 * bar["T_prime"] * (q + bar["q_st"]) ** 2 + 0.5 * follower["followers"] * follower["follower_rate"] * x * x

    def second_difference(m):  # d2V/dq2 / R at q = 0 over +-m points: the lift is even in |q|, so its error is O(h)
        return (v[i + m] - 2 * v[i] + v[i - m]) / (q[i + m] - q[i]) ** 2 / bar["R"]

    k_table = 2 * second_difference(1) - second_difference(2)  # Richardson: the O(h) term cancels, N/rad
    verdict = json.loads((root / "verification" / "verification.json").read_text())
    sc = next(s for s in verdict["simulation"]["scenarios"] if s["name"] == "self_recovery")
    problem = synth.load(root / "solution.json")
    k_sim = (2 * math.pi * sc["natural_frequency_hz"]) ** 2 * problem.dynamics.J2 / bar["R"]  # K_t / R
    k_model = mechanism.stiffness_at_zero(problem.design)
    assert k_table == pytest.approx(k_model, rel=1e-4)
    assert k_sim == pytest.approx(k_table, rel=5e-3)
    assert k_model == pytest.approx(d["metrics"]["stiffness_at_zero"], rel=1e-12)


def test_simulate_takes_the_cam_and_writes_its_figures(solved, tmp_path):
    root, _, _ = solved
    out = tmp_path / "sim"
    argv = ["simulate", str(root / "solution.json"), "--out", str(out), "--scenario", "self_recovery", "--quiet"]
    assert main(argv) == 0
    names = {p.name for p in (out / "simulation").iterdir()}
    assert {"self_recovery.png", "self_recovery.json", "simulation.json", "report.md"} <= names
    assert json.loads((out / "simulation" / "simulation.json").read_text())["passed"]


def test_the_stiffness_bound_floors_the_force_error_of_any_mechanism(solved):
    """FE(w) = integral of K_ACFS from 0 to w (FE(0) = 0) >= K_min w: liu2018's 0.45 N/deg over +-5 deg floors
    |FE| at 2.25 N; the shipped optimum, by its dense re-check, meets the bound and so the floor."""
    root, _, _ = solved
    problem = synth.load(root / "solution.json")
    design, req = problem.design, problem.requirements
    ev = synth.evaluate(problem)
    assert next(c for c in ev.checks if c.name == "stability").passed
    w = np.linspace(0.0, req.control_window, 4001)
    k = mechanism.stiffness(design, w)
    assert np.min(k) >= req.min_stiffness * (1 - 1e-9)
    integral = float(np.sum(0.5 * (k[1:] + k[:-1]) * np.diff(w)))
    assert integral == pytest.approx(mechanism.force_error(design, req.control_window), rel=1e-6)
    floor = req.min_stiffness * req.control_window
    assert floor == pytest.approx(2.25, rel=1e-9)
    assert ev.metrics["max_force_error_window"] >= floor and ev.metrics["max_force_error"] >= floor


# -- liu2018's requirements as the paper states its stiffness, at twice the ideal energy ---------------------
def test_liu2018_with_the_cam_within_1_n_at_twice_the_ideal_energy_by_the_dense_check_and_by_hand(ideal):
    s = json.loads((ideal / "solve.json").read_text())
    assert s["status"] == "optimal" and all(c["ok"] for c in s["checks"])
    checks = {c["name"]: c for c in s["checks"]}
    assert {"energy_ratio", "pressure_angle", "stability", "contact_stress", "cam_undercut"} <= set(checks)
    m = s["metrics"]
    assert m["max_force_error"] <= 1.0 and m["energy_ratio"] <= 2.0 * (1 + 1e-9)
    assert m["pressure_angle_max"] <= 30 * DEG and checks["energy_ratio"]["limit"] == 2.0
    # by hand from the solve's profile table: virtual work, the ideal bound of the design's own T', tan(alpha)
    d = {**s["design"], **s["cam"]}
    table = _table(ideal / "cam_profile.csv")
    q, force, x = _by_virtual_work(table, d)
    rated = d["T_prime"] * d["q_st"] / d["R"]
    assert rated == pytest.approx(500.0, rel=1e-9)
    assert np.max(np.abs(force - rated)) <= 1.0
    assert np.max(np.abs(force - rated)) == pytest.approx(m["max_force_error"], abs=0.02)
    ideal_energy = 0.5 * d["T_prime"] * (15 * DEG) ** 2
    assert np.max(0.5 * d["followers"] * d["follower_rate"] * x * x) <= 2 * ideal_energy * (1 + 1e-6)
    rho = table["pitch_radius"]
    assert np.max(np.arctan(np.abs(np.gradient(rho, q, edge_order=2)) / rho)) <= 30 * DEG
    # the paper's statement: K_ACFS >= 0 over the window
    problem = synth.load(ideal / "solution.json")
    assert problem.requirements.min_stiffness == 0.0
    assert np.min(mechanism.stiffness(problem.design, np.linspace(0, 5 * DEG, 2001))) >= -1e-9


def test_near_zero_stiffness_lets_q_leave_the_control_window_in_motion(ideal, capsys):
    """The ideal file asks the static question only (verify refuses it: no [dynamics]). Put in liu2018_cam's closed
    loop, its optimum fails: with K_ACFS near 0 over most of the window the sling force hardly tells the loop where
    q is, and at 2 Hz q leaves the +-5 deg window (into K < 0 beyond it), though the force error stays small."""
    problem = synth.load(ideal / "solution.json")
    assert problem.dynamics is None and not problem.scenarios
    assert main(["verify", str(ideal / "solution.json"), "--quiet"]) == 2
    assert "[dynamics]" in capsys.readouterr().err
    looped = synth.load(CAM).replace(design=problem.design)
    sim = synth.simulate(looped, scenarios=["sine_2hz"])
    m = sim.results[0].metrics
    assert m["max_force_error"] <= looped.verification.dynamic_force_error_max
    assert m["peak_q"] > looped.verification.peak_q_max
    assert "control window" in m["limits_reached"]


def test_the_export_carries_the_followers_in_j2_and_the_buildable_file_verifies_its_loops(solved, tmp_path):
    root, _, _ = solved
    out = tmp_path / "exported"
    # exit 1 on the tolerances' yield alone (tests/test_cam_built.py): every nominal check passes
    assert main(["export", str(root / "solution.json"), "--out", str(out), "--quiet"]) == 1
    sheet = json.loads((out / "export" / "sheet.json").read_text())
    assert sheet["verdict"]["nominal_checks_passed"] and not sheet["verdict"]["yield_passed"]
    i, c, sp = sheet["inertia"], sheet["cam"], sheet["follower_spring"]
    rho0 = c["base_radius"] + c["roller_radius"] + c["knots"]["lift"][0]  # the roller centre at q = 0
    n = c["followers"]
    # by hand: every follower's roller and spring lie between the roller centre and the spring's far end
    inner, outer = rho0 - c["roller_radius"], rho0 + c["roller_radius"] + sp["installed_length_at_zero"]
    assert n * (i["roller_mass"] + i["spring_mass"]) * inner**2 < i["J2_added"]
    assert i["J2_added"] < n * (i["roller_mass"] + i["spring_mass"]) * outer**2
    assert i["spring_mass"] == pytest.approx(sp["mass"], rel=1e-12)
    assert i["J2_used"] == pytest.approx(0.02 + i["J2_added"], rel=1e-12) and i["J2_file"] == 0.02
    # the cam disc: a steel disc between its least and largest radius
    b, m = c["roller_width"], i["cam_mass"]
    r_lo, r_hi = sheet["outline"]["radius_min"], sheet["outline"]["radius_max"]
    assert 7850 * math.pi * r_lo**2 * b < m < 7850 * math.pi * r_hi**2 * b
    assert m * r_lo**2 / 2 < i["cam_inertia"] < m * r_hi**2 / 2
    built = synth.load(out / "export" / "buildable.json")
    assert built.dynamics.J2 == pytest.approx(i["J2_used"], rel=1e-12)
    assert built.dynamics.J1 == synth.load(root / "solution.json").dynamics.J1  # the cam: part of J_in of J1
    assert synth.verify(built, skip_simulation=True).passed  # G1 holds the reel: J2 leaves the loops as they were


def test_the_section_of_a_circle_is_the_hand_formula():
    r, t = 0.05, np.linspace(0.0, 2 * math.pi, 4001)[:-1]
    lobe = {"cam_x": r * np.cos(t), "cam_y": r * np.sin(t)}
    arc = {"radius": r, "start_angle": t[-1], "end_angle": 2 * math.pi}
    area, polar = section(Outline((lobe,), (arc,), 0.0, 0.0))
    assert area == pytest.approx(math.pi * r**2, rel=1e-6) and polar == pytest.approx(math.pi * r**4 / 2, rel=1e-6)


def test_calibrate_does_not_take_the_cam_yet_and_says_so_in_one_line(capsys):
    with pytest.raises(ProblemError) as err:
        synth.calibrate(CAM)
    assert err.value.key == "mechanism.kind"
    assert main(["calibrate", str(CAM)]) == 2
    cap = capsys.readouterr()
    assert len(cap.err.strip().splitlines()) == 1 and "mechanism.kind" in cap.err
