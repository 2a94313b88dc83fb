"""The model loop away from the working point: a cam's K_ACFS over the stroke below the top of the stiffnesses at
which the loop, frozen there, still settles (``loop_stiffness_stable``, synth.loop.stable_window).

The margins of ``loop_stiffness_min``/``max`` hold at q = 0; a cam passed them with 69 N/deg at 2 deg and
diverged in every scenario that moved q there. tests/data/cam_loop_unstable.json is that solve's solution.json
(liu2018_cam with ``cam.friction = "built"``), kept as the hostile case.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.conftest import PROBLEMS, ROOT

DEG = math.pi / 180
UNSTABLE = ROOT / "tests" / "data" / "cam_loop_unstable.json"


def _slowest(p, K: float) -> float:
    """The test's own loop: G1 of the servo drive on a rigid input (the formula of liu2018.toml's comment),
    times the PD with incomplete derivative (Eq. 61) and the correction link (Eq. 62); the largest real part of
    the closed-loop poles (the roots of den + num), 1/s."""
    dyn, c, R = p.dynamics, p.controller, float(p.envelope.reel_radius)
    k_t, k_v, tm = R * K, dyn.speed_loop_gain, dyn.motor_time_constant
    g_num = np.array([dyn.mu2, k_t]) * k_v * dyn.motor_gain / R
    g_den = np.polymul([tm**2, 2 * dyn.motor_damping * tm, 1.0], [dyn.J1, k_v + dyn.mu1 + dyn.mu2, k_t])
    c_num = np.polymul([c.P + c.D * c.N, c.P * c.N], [c.correction_zero_time, 1.0])
    c_den = np.polymul([1.0, c.N], [c.correction_pole_time, 1.0])
    return float(np.max(np.roots(np.polyadd(np.polymul(c_den, g_den), np.polymul(c_num, g_num))).real))


def _top(p, sigma: float) -> float:
    """The stiffness (N/deg) above 1 N/deg where the slowest pole crosses Re p = sigma, bisected."""
    lo, hi = 1.0, 100.0
    assert _slowest(p, lo / DEG) < sigma < _slowest(p, hi / DEG)
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _slowest(p, mid / DEG) < sigma else (lo, mid)
    return lo


def test_the_top_is_where_the_test_s_own_closed_loop_stops_settling_or_goes_unstable():
    from synth import api, loop

    p = api.load(PROBLEMS / "liu2018_cam.toml")
    top = loop.stable_window(p).high * DEG  # N/deg
    settle = p.verification.settling_time_max
    assert settle == pytest.approx(10.0) and top == pytest.approx(7.5594, abs=1e-3)
    assert top == pytest.approx(_top(p, -4.0 / settle), rel=2e-5) and top < _top(p, -4.0 / settle)
    free = p.replace(verification=dataclasses.replace(p.verification, settling_time_max=None))
    unstable_at = loop.stable_window(free).high * DEG
    assert unstable_at == pytest.approx(8.2909, abs=1e-3) and unstable_at == pytest.approx(_top(p, 0.0), rel=2e-5)


def test_a_problem_without_a_loop_asks_nothing_of_it():
    from synth import api, loop
    from synth.requirements import CAM

    p = api.load(PROBLEMS / "liu2018_cam_ideal.toml")  # no [dynamics]
    assert loop.stable_window(p) is None and CAM["loop_stiffness_stable"].limit(p) is None


def test_the_springs_registry_does_not_ask_it():
    """The springs' K_ACFS rises smoothly with |q|: liu2018's optimum reaches 7.1 N/deg at 15 deg; the rule is the
    cam's (docs/model.md section 6b says why)."""
    from synth.requirements import CAM, DEFAULT

    assert "loop_stiffness_stable" in CAM.names and "loop_stiffness_stable" not in DEFAULT.names


@pytest.fixture(scope="module")
def unstable():
    from synth import api

    p = api.load(UNSTABLE)
    return p, api.design_for(p)


def test_the_cam_that_diverged_now_fails_by_name_and_angle(unstable):
    """The hostile cam passed solve (K(0) = 0.4529 N/deg on the window's top) and diverged in verify; its
    K_ACFS reaches 69 N/deg at 2 deg by the test's own derivative of the cam's force."""
    from synth import api
    from synth.model import cam as cam_model

    p, d = unstable
    d = d[0] if isinstance(d, tuple) else d
    q = np.radians(np.array([0.0, 2.0]))
    h = 1e-8  # K has a kink at 0 (the lift's |q|): the central difference errs by about (dK/dq) h / 2
    K = (np.asarray(cam_model.force(d, q + h), float) - np.asarray(cam_model.force(d, q - h), float)).ravel() / (2 * h)
    assert K[0] * DEG == pytest.approx(0.4529, abs=1e-3) and K[1] * DEG > 60.0
    from synth.optimise.cam import failing_text

    ev = api.evaluate(p)
    assert ev.check("loop_stiffness_max").passed and ev.check("loop_stiffness_min").passed
    check = ev.check("loop_stiffness_stable")
    assert not check.passed and check.value * DEG > 60.0
    text = failing_text(check)
    assert "loop_stiffness_stable" in text and " deg" in text, text


def test_and_its_loop_does_diverge(unstable):
    """The failing check is true: the fixed end, started 2 deg off, runs q out of the window (59 deg in verify)."""
    from synth import api

    p, _ = unstable
    (run,) = api.simulate(p, scenarios=["fixed_end"]).results
    assert float(np.max(np.abs(run.series["q"]))) > 5 * DEG


def test_with_the_fixed_end_s_allowance_the_built_cam_solves_and_verifies(tmp_path):
    """liu2018_cam with the built friction of [cam] is infeasible at the paper's 0.5 N fixed-end error (H(0) >=
    0.58 N); allowed 3.1 N it solves, and the loop holds what solve passed: the fixed end at 2.98 N and the 2 Hz
    sine at 0.42 deg (verify's figures; here the two scenarios that diverged before)."""
    from synth import api

    text = (PROBLEMS / "liu2018_cam.toml").read_text()
    text = text.replace('# friction = "built"', 'friction = "built"').replace(
        'steady_state_error_max = "0.5 N"', 'steady_state_error_max = "3.1 N"'
    )
    path = tmp_path / "camf.toml"
    path.write_text(text)
    p = api.load(path)
    s = api.solve(p)
    assert s.status == "optimal" and not s.failed
    assert s.check("loop_stiffness_stable").passed
    runs = api.simulate(p, s.design, scenarios=["fixed_end", "sine_2hz"]).results
    ends = {r.scenario.name: r for r in runs}
    assert ends["fixed_end"].metrics["steady_state_error"] <= 3.1
    assert float(np.max(np.abs(ends["sine_2hz"].series["q"]))) < 5 * DEG
