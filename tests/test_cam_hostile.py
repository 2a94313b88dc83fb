"""A hostile review of the cam LSM (issue 22): a cam solve that cannot be met says infeasible (exit 3) and names
what conflicts, the API checks a CamDesign as a file's [cam] is and takes the problem's followers and contact, a
cam sweep with a refused scheduler is a one-line exit 2, a bad torsion bar in a cam's [design] is refused at load,
synth reads the lifts it writes, and ``mechanism = "cam"`` written as a key is named.

Cheap throughout: liu2018_cam with one start, five knots and 401 dense points (the infeasible solves stop in phase
one, well under a second each); the rest loads and evaluates."""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math

import pytest

import synth
from synth.cli import main
from synth.errors import ARGUMENT, ProblemError
from synth.explore import cam as cam_sweep
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from tests.conftest import CAM_HAND, PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"
CHEAP = {"solver.multistart": 1, "solver.samples": 11, "cam.profile_points": 5, "solver.dense_points": 401}
R_MIN, E_MAX = 0.03, 0.1  # liu2018's envelope
#: A hand design (the closed-form lift's values at the five knots, the followers' spring of test_cam_api's).
HAND = {k: v for k, v in CAM_HAND.items() if k != "cam.profile"}


@pytest.fixture(scope="module")
def cheap():
    return synth.load(CAM).with_values(CHEAP)


@pytest.fixture(scope="module")
def hand(cheap):
    """The hand design with its lift at the knots (the closed form's, as numbers)."""
    closed = cheap.with_values({**HAND, "cam.profile": "closed_form"}).design
    x_h, n = closed.follower_preload, closed.followers
    q = cam_model.knots(5) * closed.stroke
    lift = cam_model.closed_form_lift(closed.T_prime, n, closed.follower_rate, x_h, closed.stroke, q)
    return cheap.with_values({**HAND, "cam.profile": [f"{float(x)!r} m" for x in lift]})


def _run(args) -> tuple:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _file(tmp_path, problem, name="p.json"):
    path = tmp_path / name
    path.write_text(json.dumps(problem.data), encoding="utf-8")
    return path


# -- 1. infeasible, with what conflicts ------------------------------------------------------------------------
def test_rollers_beyond_the_envelope_are_infeasible_exit_3_naming_cam_envelope(cheap, tmp_path):
    path = _file(tmp_path, cheap.with_values(variables={"roller_radius": "80 mm"}))
    code, _, err = _run(["solve", path, "--out", tmp_path / "out", "--no-plots", "--quiet"])
    lines = err.strip().splitlines()
    assert code == 3 and len(lines) == 1 and "infeasible" in lines[0] and "cam_envelope" in lines[0], err
    obj = json.loads((tmp_path / "out" / "solve.json").read_text())
    assert obj["status"] == "infeasible" and obj["conflicts"][0]["name"] == "cam_envelope"
    assert obj["conflicts"][0]["key"] == "envelope.e_max"
    # the least outer edge: base radius at r_min, the roller's centre r_r above it, its edge r_r further
    # (phase one keeps K_ACFS under the loop's settling top over the stroke, loop_stiffness_stable, at 0.14 mm more)
    least = R_MIN + 2 * 0.08 - E_MAX
    assert least - 2e-5 <= obj["conflicts"][0]["violation"] <= least + 5e-4
    # its solution.json (phase one's point, knots at 0 within round-off) is a problem synth reads: a check fails
    code, _, err = _run(["evaluate", tmp_path / "out" / "solution.json", "--out", tmp_path / "ev", "--no-plots"])
    assert code == 1, err


def test_a_lift_fixed_at_zero_is_infeasible_the_bar_alone_too_stiff(cheap):
    s = synth.solve(cheap.with_values(variables={"lift": "0 mm"}))
    assert s.status == "infeasible" and "infeasible" in s.message
    conflicts = {c["name"]: c for c in s.conflicts}
    assert "loop_stiffness_max" in conflicts and "loop_stiffness_max" in s.message
    # a circle adds no stiffness: K(0) = T' / R of the bar alone (dF/dq, F = T'(q_st + q) / R), its excess the violation
    d = s.design
    assert max(d.lift) == 0.0
    limit = s.check("loop_stiffness_max").limit
    assert conflicts["loop_stiffness_max"]["violation"] == pytest.approx(d.T_prime / d.R - limit, rel=1e-4)
    assert s.to_json()["conflicts"][0]["name"] in conflicts


def test_a_sweep_point_whose_base_radius_is_beyond_the_envelope_is_infeasible(cheap):
    # min 1 m above the default range's max (e_max): once an IPOPT error (lower bound above upper), now the
    # range moves with it and the point is infeasible, cam_envelope by R_b + 2 r_r - e_max (r_r at its 3 mm floor)
    row = cam_sweep.solve_point(cheap.with_values(variables={"base_radius": {"min": "1 m"}}))
    assert row["status"] == "infeasible"
    # (at least that: phase one keeps K_ACFS under the loop's settling top, loop_stiffness_stable, 0.9 mm further)
    least = -(1.0 + 2 * 0.003 - E_MAX)
    assert least - 2e-3 <= row["margin.cam_envelope"] <= least + 1e-4


def test_a_preload_of_zero_no_longer_stops_ipopt_at_its_first_iterate(cheap):
    # the Hertz pressure sqrt(F_n ..) has an infinite slope at the stroke's ends where c0 = 0 unloads the followers:
    # its rows are held squared (smooth), so IPOPT iterates (it stopped with Invalid_Number_Detected at 0)
    problem = cheap.with_values(variables={"follower_preload": "0 mm"})
    program = cam_opt.CamProgram(problem)
    raw = program.solve(cam_opt.start_points(problem, program.bounds)[0])
    assert raw["status"] != "Invalid_Number_Detected" and raw["iterations"] > 0
    assert "contact_stress" in cam_opt.SQUARED


# -- 2. the API checks a CamDesign ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "change, key",
    [
        ({"roller_radius": -0.004}, "design.roller_radius"),
        ({"roller_radius": 0.0}, "design.roller_radius"),
        ({"followers": 0}, "design.followers"),
        ({"followers": 3}, "design.followers"),
        ({"T_prime": "x"}, "design.T_prime"),
        ({"follower_preload": math.nan}, "design.follower_preload"),
        ({"lift": "banana"}, "design.lift"),
        ({"lift": (0.001,) * 3}, "design.lift"),
        ({"lift": (-0.001,) * 5}, "design.lift"),
    ],
)
def test_the_api_refuses_a_bad_cam_design_in_one_line(hand, change, key):
    with pytest.raises(ProblemError) as err:
        synth.evaluate(hand, hand.design.replace(**change), points=101)
    assert err.value.key == key and "\n" not in str(err.value)


def test_simulate_and_export_check_the_design_too(hand):
    bad = hand.design.replace(roller_radius=-0.004)
    with pytest.raises(ProblemError, match="design.roller_radius"):
        synth.simulate(hand, bad, scenarios=["fixed_end"])
    with pytest.raises(ProblemError, match="design.roller_radius"):
        synth.export(hand.replace(design=bad), write=False)


def test_the_problems_roller_width_contact_and_stroke_are_used_not_the_designs(hand):
    d = hand.design
    own = synth.evaluate(hand, points=401).metrics["contact_stress_max"]
    other = hand.design.replace(roller_width=1.0, contact_modulus=1.0, stroke=0.1, R=0.5)
    assert synth.evaluate(hand, other, points=401).metrics["contact_stress_max"] == pytest.approx(own, rel=1e-12)
    # a CamDesign built with its defaults (10 mm wide, one follower's count given): the file's 12 mm are used;
    # Hertz p ~ 1 / sqrt(b), so the 10 mm one (checked without the API) is sqrt(12 / 10) higher
    fields = {k: getattr(d, k) for k in ("T_prime", "q_st", "d", "L_tor", "R", "stroke", "base_radius")}
    fields.update({k: getattr(d, k) for k in ("roller_radius", "follower_rate", "follower_preload", "lift")})
    bare = cam_model.CamDesign(**fields, followers=2, contact_modulus=d.contact_modulus)
    assert bare.roller_width == 0.01 and d.roller_width == 0.012
    assert synth.evaluate(hand, bare, points=401).metrics["contact_stress_max"] == pytest.approx(own, rel=1e-12)
    narrow = cam_opt.evaluate(hand, bare, 401).metrics["contact_stress_max"]
    assert narrow == pytest.approx(own * math.sqrt(12 / 10), rel=1e-9)


def test_a_registry_of_a_wrong_type_is_a_type_error(hand):
    for call in (
        lambda: synth.evaluate(hand, registry="junk"),
        lambda: synth.solve(hand, registry="junk"),
        lambda: synth.api.plan_sweep(hand, vary={"followers": "2,3"}, registry="junk"),
    ):
        with pytest.raises(TypeError, match="registry"):
            call()


# -- 3. a refused scheduler ----------------------------------------------------------------------------------
def test_a_cam_sweep_with_a_refused_scheduler_is_a_one_line_exit_2(cheap, tmp_path, monkeypatch):
    import synth.explore as explore

    def refused(*args, **kwargs):  # what a scheduler that does not answer gives (after a 20 s timeout)
        raise ProblemError(ARGUMENT, "scheduler", "the address of a running Dask scheduler", "no answer")

    monkeypatch.setattr(explore, "runner_for", refused)
    path = _file(tmp_path, cheap)
    args = ["sweep", path, "--vary", "followers=2,3", "--scheduler", "tcp://127.0.0.1:1", "--out", tmp_path / "o"]
    code, _, err = _run([*args, "--quiet"])
    assert code == 2 and len(err.strip().splitlines()) == 1 and "scheduler" in err and "internal" not in err, err


# -- 4. the torsion bar of a cam's [design] -----------------------------------------------------------------
@pytest.mark.parametrize(
    "key, value", [("T_prime", "0 N*m/rad"), ("T_prime", "-1 N*m/rad"), ("q_st", "-1 deg"), ("d", "0 mm")]
)
def test_a_bad_torsion_bar_in_a_cam_design_is_exit_2_at_load(hand, tmp_path, key, value):
    data = copy.deepcopy(hand.data)
    data["design"][key] = value
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    code, _, err = _run(["evaluate", path, "--out", tmp_path / "o", "--no-plots"])
    assert code == 2 and len(err.strip().splitlines()) == 1 and f"design.{key}" in err, err


# -- 5. the lifts synth writes load --------------------------------------------------------------------------
def test_every_lift_the_nlp_admits_loads(hand):
    tiny = [f"{x!r} m" for x in (9.81e-7, 5e-7, 2e-7, 1e-9, 0.0)]  # a stroke of 0.1 deg's lifts
    assert hand.with_values({"cam.profile": tiny}).design.lift[0] == pytest.approx(9.81e-7)
    # the NLP's upper bound (e_max - r_min by default) of a large envelope: above the 1 m once refused
    big = hand.with_values({"envelope.e_max": "3 m"})
    upper = cam_opt.bounds_of(big).upper[cam_opt.names_of(big).index("lift_0")]
    assert upper > 1.0
    assert big.with_values({"cam.profile": [f"{float(upper)!r} m"] + ["0 m"] * 4}).design.lift[0] == upper
    with pytest.raises(ProblemError, match="cam.profile"):
        hand.with_values({"cam.profile": ["-1e-7 m"] + ["0 m"] * 4})


def test_a_knots_round_off_below_zero_is_written_as_zero(hand):
    lift = (*hand.design.lift[:3], -7e-11, 0.0)  # a failed solve's knot at its bound 0
    solution = cam_opt.evaluate(hand, hand.design.replace(lift=lift), 101)
    data = cam_opt.solution_file(hand, solution)
    assert data["cam"]["profile"][3] == "0.0 m"
    assert synth.load(data).design.lift[3] == 0.0
    # the API takes that design as it (a solve's CamSolution exported or evaluated): the knot at 0, not refused
    assert synth.evaluate(hand, solution.design, points=101).design.lift[3] == 0.0


# -- 6. mechanism = "cam" ------------------------------------------------------------------------------------
def test_mechanism_written_as_a_string_is_named(tmp_path):
    text = CAM.read_text().replace('[mechanism]\nkind = "cam"\n', "")
    path = write_problem(tmp_path, 'mechanism = "cam"\n' + text)
    code, _, err = _run(["evaluate", path, "--out", tmp_path / "o"])
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert ": mechanism:" in err and '[mechanism] kind = "cam"' in err and "unknown section" not in err
