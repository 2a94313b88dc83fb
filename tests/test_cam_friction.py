"""The cam LSM's friction, the built unit (issue 22): the rollers' rolling resistance and bearings and the followers'
guides. Each term against the test's own free body of the follower and kinematics of the roller in the ground frame
(from the pitch radius alone, by finite differences), the identities (no coefficient, no friction; no guide friction
where the lift is flat), the symbolic angle of the simulator, the [cam] keys, the metrics and the registry, and the
simulator's relative Coulomb friction against T_f(q)."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import synth
from synth.cli import main
from synth.dynamics.simulate import Simulator
from synth.errors import ProblemError
from synth.explore import cam as cam_sweep
from synth.model import cam, mechanism
from synth.model.cam import CamDesign
from synth.optimise import cam as cam_opt
from synth.problem.sections import Scenario
from synth.requirements import CAM as CAM_REGISTRY
from synth.requirements import cam_checks
from tests.conftest import PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"
IDEAL = PROBLEMS / "liu2018_cam_ideal.toml"
DEG = math.pi / 180
#: The friction of a hand case: f (m), b = mu_b d_b / D and g = mu_g (1 + 2 a / L), as the test builds them.
MU_B, BORE, MU_G, OVERHANG, LENGTH = 0.0025, 0.4, 0.05, 0.012, 0.04
FRICTION = {
    "rolling_friction": 8e-6,
    "bearing_friction": MU_B * BORE,
    "guide_friction": MU_G * (1 + 2 * OVERHANG / LENGTH),
}
ZERO = dict.fromkeys(FRICTION, 0.0)


def _design(n: int = 9, **friction) -> CamDesign:
    """A cam of liu2018's size, its lift the closed form at n knots with a bump (no solve), with ``friction``."""
    base = CamDesign(144.0, 0.347, 0.0094, 0.4, 0.1, 15 * DEG, 0.06, 0.008, 2e5, 0.0, (0.0,) * n, 2)
    d = cam.closed_form_design(base, 15 * DEG * math.sqrt(144 / 4e5), n)
    d = d.replace(lift=tuple(v + 1e-4 * math.sin(3 * j) for j, v in enumerate(d.lift[:-1])) + (0.0,))
    return d.replace(**friction)


def _col(x) -> np.ndarray:
    return np.asarray(ca.evalf(ca.DM(x)), float).ravel()


def _rho(d: CamDesign, q: float) -> float:
    return float(_col(cam.pitch_radius(d, [q]))[0])


def _by_hand(d: CamDesign, q: float, h: float = 1e-6) -> tuple:
    """(rolling, bearing, guide) torques at q from the follower's free body and the roller's rolling in the ground
    frame, with only the pitch radius rho(q) known. The follower lies on the x axis, the cam turned by q (dq/dt = 1):
    the pitch curve in the cam's frame is P_c(theta) = rho(-theta) (cos, sin)(theta); its normal n there, turned
    by q, is the contact normal; the contact point C = P - r_r n. No slip at C gives the roller's spin, the axial
    balance the normal force, the guide's two reactions the side load's amplification."""
    r_r, n = d.roller_radius, d.followers

    def pitch_c(theta):
        return _rho(d, -theta) * np.array([math.cos(theta), math.sin(theta)])

    th = -q
    tangent = (pitch_c(th + h) - pitch_c(th - h)) / (2 * h)
    normal_c = np.array([tangent[1], -tangent[0]]) / np.hypot(*tangent)
    normal_c *= np.sign(normal_c @ pitch_c(th))  # outward
    c, s = math.cos(q), math.sin(q)
    n_g = np.array([c * normal_c[0] - s * normal_c[1], s * normal_c[0] + c * normal_c[1]])
    rho = _rho(d, q)
    drho = (_rho(d, q + h) - _rho(d, q - h)) / (2 * h)
    p_g = np.array([rho, 0.0])
    c_g = p_g - r_r * n_g
    t_g = np.array([-n_g[1], n_g[0]])
    v_centre = np.array([drho, 0.0])  # the follower slides along x
    v_cam = np.array([-c_g[1], c_g[0]])  # the cam's material point at C, turning at 1 rad/s
    spin = (v_centre - v_cam) @ t_g / r_r  # v_centre + spin z x (C - P) = v_cam along t; z x (C - P) = -r_r t
    spring = d.follower_rate * (d.follower_preload + float(_col(cam.lift_at(d, [q])[0])[0]))
    f_n = spring / abs(n_g[0])  # the axial balance of the follower
    side = f_n * abs(n_g[1])
    reactions = side * (1 + OVERHANG / LENGTH) + side * OVERHANG / LENGTH  # near end, far end (moments about near)
    g_over_a_l = d.guide_friction / (1 + 2 * OVERHANG / LENGTH)  # mu_g of a design built with this a / L
    rolling = n * d.rolling_friction * f_n * abs(spin - 1.0)  # against the roller's rotation relative to the cam
    bearing = n * (d.bearing_friction * r_r) * f_n * abs(spin)  # mu_b d_b / 2 = b r_r, relative to the follower
    guide = n * g_over_a_l * reactions * abs(drho)
    return rolling, bearing, guide


# -- the model -----------------------------------------------------------------------------------------------
def test_without_a_coefficient_there_is_no_friction():
    d = _design()
    assert CamDesign(1, 0, 1, 1, 1, 0.2, 0.05, 0.01, 1e5, 0.0, (0.0,) * 4).rolling_friction == 0  # the default
    q = np.linspace(-20 * DEG, 20 * DEG, 41)
    assert not cam.has_friction(d) and not mechanism.has_friction(d)
    assert np.all(_col(cam.friction_torque(d, q)) == 0)
    assert np.all(mechanism.hysteresis_curve(d, q, 0.5, 0.5) == 0)  # the hinges' numbers are not the cam's
    x = ca.SX.sym("q")
    f = ca.Function("f", [x], [mechanism.friction_torque(d, x, 0.0, 0.0)])
    assert all(float(f(v)) == 0 for v in q)
    assert cam.has_friction(d.replace(guide_friction=1e-9))


@pytest.mark.parametrize("q_deg", [0.0, 3.0, -7.5, 14.0])
def test_each_term_is_the_hand_free_body_of_the_follower(q_deg):
    d = _design(**FRICTION)
    q = q_deg * DEG
    hand = _by_hand(d, q)
    model = [float(_col(t)[0]) for t in cam.friction_terms(d, [q])]
    for name, a, b in zip(("rolling", "bearing", "guide"), model, hand):
        assert a == pytest.approx(b, rel=1e-6, abs=1e-12), name
    assert min(model[:2]) > 0
    assert float(mechanism.friction_torque(d, q, 0, 0)) == pytest.approx(sum(hand), rel=1e-6)
    assert float(mechanism.hysteresis_curve(d, [q], 0, 0)[0]) == pytest.approx(sum(hand) / d.R, rel=1e-6)
    # one coefficient at a time: each term is its own coefficient's
    for key in FRICTION:
        alone = [float(_col(t)[0]) for t in cam.friction_terms(d.replace(**{**ZERO, key: getattr(d, key)}), [q])]
        i = list(FRICTION).index(key)
        assert alone[i] == pytest.approx(model[i], rel=1e-12) and sum(alone) == pytest.approx(model[i], rel=1e-12)


def test_the_guide_term_vanishes_where_the_lift_is_flat():
    d = _design(**FRICTION)
    rolling, bearing, guide = (float(_col(t)[0]) for t in cam.friction_terms(d, [0.0]))
    assert guide == 0 and rolling > 0 and bearing > 0  # s'(0) = 0: no side load, no travel
    assert float(_col(cam.friction_terms(d, [5 * DEG])[2])[0]) > 0
    # the base circle (no lift): a roller on a disc of radius R_b, spinning R_b / r_r times the cam
    disc = d.replace(lift=(0.0,) * 9, follower_preload=0.004)
    q = np.linspace(-15 * DEG, 15 * DEG, 7)
    r, b, g = (_col(t) for t in cam.friction_terms(disc, q))
    load, n = disc.follower_rate * 0.004, disc.followers
    assert np.all(g == 0)
    assert r == pytest.approx(n * disc.rolling_friction * load * (0.06 + 0.008) / 0.008, rel=1e-12)
    assert b == pytest.approx(n * disc.bearing_friction * 0.008 * load * 0.06 / 0.008, rel=1e-12)


def test_the_simulators_symbolic_angle_gives_the_numeric_friction():
    d = _design(**FRICTION)
    x = ca.SX.sym("q")
    f = ca.Function("f", [x], [mechanism.friction_torque(d, x, 0.0, 0.0)])
    q = np.concatenate([np.linspace(-1.3 * d.stroke, 1.3 * d.stroke, 301), [0.0]])
    symbolic = np.array([float(f(v)) for v in q])
    numeric = np.asarray(mechanism.friction_torque(d, q, 0.0, 0.0))
    assert symbolic == pytest.approx(numeric, rel=1e-9, abs=1e-15)
    assert np.all(numeric > 0)


# -- the problem's keys ----------------------------------------------------------------------------------------
def _built():
    """liu2018_cam with the built unit's friction (cam.friction = "built": each coefficient its cited default)."""
    return synth.load(CAM).with_values(cam={"friction": "built"})


def test_the_friction_is_the_ideal_models_unless_asked_and_a_number_asks_for_it(tmp_path):
    """As the springs without [hinges]: no friction by default; a coefficient given turns it on (the others then
    their defaults); a coefficient with cam.friction = "none" is a one-line error."""
    ideal = synth.load(CAM).cam
    assert ideal.friction == "none" and ideal.friction_fields() == {k: 0.0 for k in ideal.friction_fields()}
    given = synth.load(CAM).with_values(cam={"guide_friction": 0.1}).cam
    assert given.friction == "built" and given.rolling_friction == 5e-6 and given.guide_friction == 0.1
    text = CAM.read_text().replace("[cam]\n", '[cam]\nfriction = "none"\nguide_friction = 0.1\n', 1)
    with pytest.raises(ProblemError) as err:
        synth.load(write_problem(tmp_path, text))
    assert err.value.key == "cam.guide_friction"
    with pytest.raises(ProblemError) as err:
        synth.load(write_problem(tmp_path, CAM.read_text().replace("[cam]\n", '[cam]\nfriction = "some"\n', 1)))
    assert err.value.key == "cam.friction"


def test_the_friction_keys_have_sourced_defaults_and_can_be_overridden():
    spec = _built().cam
    assert (spec.rolling_friction, spec.roller_bearing_friction, spec.roller_bearing_bore) == (5e-6, 0.0025, 0.4)
    assert (spec.guide_friction, spec.guide_length, spec.guide_overhang) == (0.005, 0.04, 0.01)
    assert all("(check)" in spec.friction_sources[k] for k in spec.friction_sources)
    fields = spec.friction_fields()
    assert fields == pytest.approx(
        {"rolling_friction": 5e-6, "bearing_friction": 0.0025 * 0.4, "guide_friction": 0.005 * (1 + 2 * 10 / 40)}
    )
    bushing = _built().with_values(cam={"guide_friction": 0.1, "guide_overhang": "0 mm"})
    assert bushing.cam.friction_fields()["guide_friction"] == pytest.approx(0.1)
    assert bushing.cam.friction_sources["guide_friction"] == "given in [cam]"
    # a design of the file and an optimum of its NLP carry [cam]'s friction
    closed = bushing.with_values(
        cam={
            "base_radius": "60 mm",
            "roller_radius": "8 mm",
            "follower_rate": "200 N/mm",
            "follower_preload": "4 mm",
            "profile": "closed_form",
        },
        design={"T_prime": "144 N*m/rad"},
    )
    assert closed.design.guide_friction == pytest.approx(0.1) and closed.design.bearing_friction == pytest.approx(1e-3)
    names = cam_opt.names_of(closed)
    built = cam_opt.design_of(closed, names, [1.0] * len(names))
    assert (built.rolling_friction, built.bearing_friction, built.guide_friction) == pytest.approx((5e-6, 1e-3, 0.1))


@pytest.mark.parametrize(
    "line, key",
    [
        ('rolling_friction = "5 mm"', "cam.rolling_friction"),
        ('rolling_friction = "-1 um"', "cam.rolling_friction"),
        ("roller_bearing_friction = 0.5", "cam.roller_bearing_friction"),
        ("roller_bearing_bore = 1.2", "cam.roller_bearing_bore"),
        ("guide_friction = -0.1", "cam.guide_friction"),
        ('guide_length = "0 mm"', "cam.guide_length"),
        ('guide_overhang = "-1 mm"', "cam.guide_overhang"),
        ('guide_friction = 0.4\nguide_overhang = "100 mm"', "cam.guide_friction"),  # jams at 30 deg
    ],
)
def test_absurd_friction_keys_are_one_line_errors(tmp_path, line, key):
    path = write_problem(tmp_path, CAM.read_text().replace("[cam]\n", f"[cam]\n{line}\n", 1))
    with pytest.raises(ProblemError) as err:
        synth.load(path)
    assert err.value.key == key


def test_a_guide_that_jams_exits_2_with_one_line(tmp_path, capsys):
    path = write_problem(
        tmp_path, CAM.read_text().replace("[cam]\n", '[cam]\nguide_friction = 0.45\nguide_overhang = "60 mm"\n')
    )
    assert main(["solve", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cam.guide_friction" in err and "jam" in err


# -- evaluate, solve, sweep: the built unit ----------------------------------------------------------------
def test_the_metrics_and_the_sweep_row_carry_the_built_force_error():
    problem = _built()
    d = _design(**problem.cam.friction_fields())
    solution = cam_opt.evaluate(problem.replace(design=d), d, 401)
    m = solution.metrics
    q = np.linspace(-problem.requirements.stroke, problem.requirements.stroke, 401)
    h = np.array([sum(_by_hand(d, v)) for v in q]) / d.R  # the hand route on the metrics' grid
    fe = np.abs(_col(cam.force_error(d, q)))
    assert m["hysteresis_max"] == pytest.approx(np.max(h), rel=1e-6)
    assert m["hysteresis_at_zero"] == pytest.approx(sum(_by_hand(d, 0.0)) / d.R, rel=1e-6)
    assert m["max_force_error_built"] == pytest.approx(np.max(fe + h), rel=1e-6)
    assert m["max_force_error"] < m["max_force_error_built"] <= m["max_force_error"] + m["hysteresis_max"]
    assert "built force error" in solution.report()
    row = cam_sweep.row_of(problem, solution, 0, 0.0, False)
    assert row["max_force_error_built"] == m["max_force_error_built"] and row["hysteresis_max"] == m["hysteresis_max"]
    frictionless = cam_opt.evaluate(problem, d.replace(**ZERO), 401).metrics  # the force law's own, as before
    assert frictionless["hysteresis_max"] == 0
    assert frictionless["max_force_error_built"] == frictionless["max_force_error"] == pytest.approx(np.max(fe))


def test_the_fixed_end_hysteresis_is_required_with_friction_and_dynamics():
    problem = _built()
    d = _design(**problem.cam.friction_fields())
    active = dict((r.name, limit) for r, limit in CAM_REGISTRY.active(problem))
    assert active["hysteresis_fixed_end"] == problem.verification.steady_state_error_max == 0.5
    check = next(c for c in cam_checks(problem, d, 201) if c.name == "hysteresis_fixed_end")
    assert check.value == pytest.approx(sum(_by_hand(d, 0.0)) / d.R, rel=1e-6)
    assert check.passed == (check.value <= 0.5)
    zero = problem.with_values(cam={"rolling_friction": "0 m", "roller_bearing_friction": 0, "guide_friction": 0})
    assert "hysteresis_fixed_end" not in {r.name for r, _ in CAM_REGISTRY.active(zero)}
    assert "hysteresis_fixed_end" not in {r.name for r, _ in CAM_REGISTRY.active(synth.load(IDEAL))}  # no [dynamics]
    assert "hysteresis_fixed_end" not in {r.name for r, _ in CAM_REGISTRY.active(synth.load(CAM))}  # no friction


# -- the simulator -----------------------------------------------------------------------------------------
def test_the_simulators_relative_friction_is_the_cams_friction_torque():
    """The sling end moved by a sine with the controller off and an ideal drive (the input held): the same motion
    with and without the cam's friction, so the sling forces differ by the relative pair's friction alone,
    T_f(q) sat(v_rel / v_s) / R at each period's start (model.md 5: R F = T_LSM + mu2 v_rel + f_rel - ..)."""
    problem = _built()
    d = _design(**problem.cam.friction_fields())
    dyn = dataclasses.replace(problem.dynamics, speed_loop_gain=None, coulomb_input=0.0, coulomb_output=0.0)
    sc = Scenario("slide", "sine_velocity", frequency=1.0, amplitude=0.0173, controller=False, duration=0.4, settle=0.0)
    runs = {}
    for name, design in (("built", d), ("ideal", d.replace(**ZERO))):
        sim = Simulator(problem.replace(design=design, dynamics=dyn, scenarios=(sc,)), design)
        assert sim.hinge_friction_on == (name == "built")
        runs[name] = sim.run(sc)
    built, ideal = runs["built"].series, runs["ideal"].series
    assert np.array_equal(built["q"], ideal["q"])
    v_rel = built["omega1"] - built["omega2"]
    t_f = np.asarray(mechanism.friction_torque(d, built["q"], 0.0, 0.0))
    expected = t_f * np.clip(v_rel / dyn.friction_velocity, -1, 1) / d.R
    assert np.max(np.abs(expected)) > 1.0  # the friction is there, and it is this
    assert built["force"] - ideal["force"] == pytest.approx(expected, abs=1e-9)
    m = runs["built"].metrics
    assert m["hinge_bearing"] == "cam rollers" and m["coulomb_friction"]
    assert m["hinge_friction_torque_max"] == pytest.approx(float(np.max(t_f)), rel=1e-3)
    assert runs["ideal"].metrics["hinge_bearing"] is None
