"""The model loop in the synthesis (issue 17, item 1): the window of K_ACFS(0) where the loop meets
[verification], held by the registry in the NLP, the dense check, sweeps and exports."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import synth
from synth import loop
from synth.frequency import margins
from synth.model import lsm
from synth.requirements import DEFAULT, evaluate_population
from tests.conftest import PROBLEMS, Forks, without_loop

DEG = math.pi / 180


@pytest.fixture(scope="module")
def paper():
    return synth.load(PROBLEMS / "liu2018.toml")


@pytest.fixture(scope="module")
def phi():
    p = synth.load(PROBLEMS / "liu2018_phi.toml")
    return p, synth.solve(p)


@pytest.fixture(scope="module")
def phi_alone(phi):
    """liu2018_phi solved without the loop's requirements: the mechanism alone."""
    return synth.solve(without_loop(phi[0]))


def _grid_phase_margin(problem, stiffness: float) -> tuple[float, float]:
    """(phase margin deg, crossover Hz) of the model loop at K_ACFS(0) = stiffness from L(jw) on a dense
    log grid of w, interpolated at |L| = 1: the polynomials evaluated directly, not python-control."""
    R = problem.envelope.reel_radius
    dyn, c = problem.dynamics, problem.controller
    tm = dyn.motor_time_constant
    k_t = R * stiffness
    w = np.logspace(0, 3, 400001)
    s = 1j * w
    gm = dyn.motor_gain / (tm * tm * s * s + 2 * dyn.motor_damping * tm * s + 1)
    d1 = dyn.J1 * s * s + (dyn.speed_loop_gain + dyn.mu1 + dyn.mu2) * s + k_t
    g1 = dyn.speed_loop_gain * gm * (dyn.mu2 * s + k_t) / (R * d1)
    pd = c.P + c.D * c.N * s / (s + c.N)
    gc = (c.correction_zero_time * s + 1) / (c.correction_pole_time * s + 1)
    L = pd * gc * g1
    mag = np.abs(L)
    i = int(np.nonzero((mag[:-1] >= 1) & (mag[1:] < 1))[0][0])
    t = (mag[i] - 1) / (mag[i] - mag[i + 1])
    phase = np.unwrap(np.angle(L))
    ph = phase[i] + t * (phase[i + 1] - phase[i])
    return 180 + math.degrees(ph), (w[i] + t * (w[i + 1] - w[i])) / (2 * math.pi)


def test_window_edges_are_where_the_margins_reach_their_limits(paper):
    """The high edge: the phase margin equals phase_margin_min (29.9 deg), by a dense frequency grid of
    L(jw); just above it the margin is short. The low edge: the settling time equals settling_time_max."""
    w = loop.problem_window(paper)
    assert w.binding == ("settling_time_max", "phase_margin_min")
    assert w.low * DEG == pytest.approx(0.26398, rel=1e-4) and w.high * DEG == pytest.approx(0.45290, rel=1e-4)
    pm, fc = _grid_phase_margin(paper, w.high)
    assert pm == pytest.approx(29.9, abs=2e-3) and pm >= 29.9 - 1e-4
    assert _grid_phase_margin(paper, w.high * 1.01)[0] < 29.9 - 0.01
    assert fc == pytest.approx(3.1027, abs=1e-3)
    at_low = loop.margins_at(paper, w.low)
    assert at_low["settling_time_s"] == pytest.approx(10.0, rel=1e-4) and at_low["settling_time_s"] <= 10.0
    assert loop.margins_at(paper, w.low * 0.99)["settling_time_s"] > 10.0


def test_paper_optimum_lies_inside_and_its_loop_passes(paper):
    """liu2018: K(0) = 0.45 N/deg, inside the window; the loop requirement does not move the paper's optimum."""
    s = synth.solve(paper)
    names = {c.name: c for c in s.checks}
    assert names["loop_stiffness_max"].passed and names["loop_stiffness_min"].passed
    assert not names["loop_stiffness_max"].active  # 0.45 vs 0.4529 N/deg: room left
    assert s.evaluation.metrics["max_force_error"] == pytest.approx(41.079, abs=0.01)


def test_phi_optimum_passes_the_model_loop_at_a_price(phi, phi_alone):
    """liu2018_phi with its loop: the optimum sits on the window's high edge and passes verify's model
    loop (python-control's margins); its force error is what the loop costs against the mechanism alone."""
    p, s = phi
    assert s.status == "optimal" and all(c.passed for c in s.checks)
    assert {c.name for c in s.checks if c.active} >= {"loop_stiffness_max"}
    model = margins.loops(p, s.design)["model"]
    assert model.phase_margin_deg >= 29.9 and model.gain_margin_db >= 10.9 and model.crossover_hz >= 3.0
    assert model.stable and model.settling_time <= 10.0
    v = synth.verify(p, s.design, skip_simulation=True)
    assert v.passed
    q = np.linspace(-p.requirements.stroke, p.requirements.stroke, 20001)
    fe = np.abs(lsm.curves(s.design, q)["force_error"])
    assert fe.max() == pytest.approx(18.54, abs=0.05)
    alone = phi_alone
    assert alone.evaluation.metrics["max_force_error"] == pytest.approx(5.1, abs=0.1)
    assert margins.loops(p, alone.design)["model"].phase_margin_deg < 27.0  # what the loop prevents


def test_population_values_are_the_stiffness_at_zero(phi):
    """The Monte Carlo path (evaluate_population) sees the loop requirement with the same value."""
    p, s = phi
    designs = [s.design, s.design.replace(l_st=s.design.l_st + 0.2e-3)]
    values = evaluate_population(p, designs)
    for name in ("loop_stiffness_min", "loop_stiffness_max"):
        assert values[name] == pytest.approx([lsm.stiffness(d, 0.0) for d in designs], rel=1e-12)
    passes = DEFAULT["loop_stiffness_max"].passes(p, values["loop_stiffness_max"])
    assert list(passes) == [True, False]


def test_no_stiffness_meets_an_impossible_loop(paper):
    """A phase margin no stiffness gives: the window is empty and the solve is infeasible, naming the loop."""
    ver = dataclasses.replace(paper.verification, phase_margin_min=math.radians(80))
    p = paper.replace(verification=ver)
    w = loop.problem_window(p)
    assert w.empty and w.intervals == ()
    s = synth.solve(p, note=lambda *_: None)
    assert s.status == "infeasible"
    assert any(c["name"].startswith("loop_stiffness") for c in s.conflicts)


def test_no_loop_asked_no_requirement(paper):
    assert loop.problem_window(without_loop(paper)) is None
    ev = synth.evaluate(without_loop(paper), synth.load(PROBLEMS / "liu2018_example.toml").design)
    assert not any(c.name.startswith("loop") for c in ev.checks)


@pytest.fixture(scope="module")
def free(phi):
    p, _ = phi
    p = p.replace(objective=dataclasses.replace(p.objective, controller="free"))
    return p, synth.solve(p)


def test_codesigned_controller_opens_a_wider_window(phi, free, phi_alone):
    """controller = "free": the mechanism with the controller designed alongside. The window's top is the
    largest K(0) the co-design NLP finds some controller for; python-control's margins of that controller
    at the optimum's K(0) meet the limits (an independent route from the NLP's crossover equations)."""
    p, fixed = phi
    pf, s = free
    assert s.status == "optimal" and all(c.passed for c in s.checks)
    K = float(lsm.stiffness(s.design, 0.0))
    assert K > 1.5 * loop.problem_window(p).high  # well beyond the file controller's window
    c = s.problem.controller
    assert s.problem.objective.controller == "fixed" and c != p.controller
    assert c.P >= p.controller.P * (1 - 1e-9)  # the static error is no worse
    model = margins.loops(s.problem, s.design)["model"]
    assert model.phase_margin_deg >= 29.9 and model.gain_margin_db >= 10.9 and model.crossover_hz >= 3.0
    assert model.stable and model.settling_time <= 10.0
    fe_free, fe_fixed = s.evaluation.metrics["max_force_error"], fixed.evaluation.metrics["max_force_error"]
    assert fe_free < 0.5 * fe_fixed
    # here the loop no longer binds: the mechanism alone's optimum (5.12 N at 1.22 N/deg) with its own controller
    assert fe_free == pytest.approx(phi_alone.evaluation.metrics["max_force_error"], rel=1e-4)
    assert {"loop_stiffness_max"}.isdisjoint(c.name for c in s.checks if c.active)
    assert loop.hf_gain(c.P, c.D, c.N, c.correction_zero_time, c.correction_pole_time) <= 0.0975 * (1 + 1e-9)
    assert synth.verify(s.problem, s.design).passed  # the simulated requirements too
    assert s.extra["controller"]["designed"]["P"] == pytest.approx(c.P)


def test_front_never_holds_a_point_whose_loop_fails(phi):
    """A sweep's front of liu2018_phi: every optimal point passes the model loop (python-control)."""
    p, _ = phi
    front = synth.sweep(p, front=3)
    optimal = front[front["status"] == "optimal"]
    assert len(optimal) >= 2
    for _, row in optimal.iterrows():
        design = synth.Design(
            **{k: float(row[k]) for k in ("T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi")},
            n_springs=p.springs.count,
            R=p.envelope.reel_radius,
        )
        model = margins.loops(p, design)["model"]
        assert model.phase_margin_deg >= 29.9 - 1e-6 and model.gain_margin_db >= 10.9, row.to_dict()


def test_hurwitz_rows_agree_with_the_roots():
    """Routh-Hurwitz on p(s - sigma) (the co-design's settling rows): all rows >= 0 exactly when every root of
    p has real part <= -sigma, checked against numpy's roots on seeded random stable and unstable polynomials."""
    import casadi as ca

    rng = np.random.default_rng(7)
    agree = 0
    for _ in range(200):
        roots = rng.uniform(-3, 0.5, 6) + 1j * np.repeat(rng.uniform(0, 2, 3), 2) * np.array([1, -1] * 3)
        coefficients = list(np.real(np.poly(roots)) * rng.uniform(0.5, 2))
        sigma = float(rng.uniform(0, 1))
        rows = np.array([float(ca.evalf(r)) for r in loop.hurwitz_rows(coefficients, sigma, 1.5)])
        slowest = float(np.max(np.roots(coefficients).real))
        if abs(slowest + sigma) < 1e-6:
            continue  # on the boundary
        assert (rows.min() >= 0) == (slowest < -sigma), (roots, sigma, rows)
        agree += 1
    assert agree >= 190


_MEMO_RUN = """
import sys, synth
from synth import loop
w = loop.problem_window(synth.load(sys.argv[1]))
print(repr((w.low, w.high)), "control" in sys.modules)
"""


@pytest.fixture()
def forks(tmp_path):
    """The runs of the memo test, each a process of its own with the cache in ``tmp_path / "cache"``: forked from
    one that imported synth and the libraries python-control is built on (scipy.signal, matplotlib), not
    python-control itself; so a run that computes a window imports it, one that reads the memo does not."""
    import os  # lazy: this test alone

    (tmp_path / "cache").mkdir(mode=0o700)
    forks = Forks(
        "synth",
        "synth.loop",
        "scipy.signal",
        "matplotlib.pyplot",
        env=dict(os.environ, SYNTH_CACHE_DIR=str(tmp_path / "cache")),
    )
    assert not forks.control
    yield forks
    forks.close()


def test_a_window_is_remembered_across_runs_and_a_foreign_memo_is_not_trusted(tmp_path, forks):
    """The second run reads the window from <cache>/loop.json and imports no python-control; a memo others
    can write, or one with a planted wrong window, is not used."""
    import json
    import os

    cache = tmp_path / "cache"
    problem = str(PROBLEMS / "liu2018.toml")

    def run():
        out = forks.run(_MEMO_RUN, problem, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        window, imported = out.stdout.rsplit(" ", 1)
        return window, imported.strip() == "True"

    first, imported_first = run()
    assert imported_first and (cache / "loop.json").exists()
    again, imported_again = run()
    assert again == first and not imported_again  # remembered: no python-control
    memo = json.loads((cache / "loop.json").read_text())
    key = next(iter(memo))
    memo[key]["high"] = 1e6  # a planted window
    (cache / "loop.json").write_text(json.dumps(memo))
    os.chmod(cache / "loop.json", 0o666)  # writable by others: not trusted
    third, imported_third = run()
    assert third == first and imported_third
    os.chmod(cache / "loop.json", 0o600)
    (cache / "loop.json").write_text(json.dumps({key: {"low": "x"}}))  # malformed: computed again
    fourth, imported_fourth = run()
    assert fourth == first and imported_fourth
