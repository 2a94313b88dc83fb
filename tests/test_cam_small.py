"""Three small faults of the cam LSM (issue 22, problems/liu2018_cam.toml):

1. a front sweep's least-energy anchor is found without ``front_range`` (it is solved on the lift's knots), and is
   the least: a solve capped 1 % below it is infeasible;
2. ``[solver] dense_points`` too coarse for the cam's NLP is refused at load (and absurd point counts of [solver]
   and [cam] are);
3. simulate and verify say so when a trace's |q| runs past the cam's lobes (+-q_H)."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pandas as pd
import pytest
import tomli_w

import synth
from synth.cli import main
from synth.dynamics.simulate import lobe_limit
from synth.errors import ProblemError
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from synth.optimise.solve import dense_points
from synth.problem.cam import least_dense_points, nlp_points
from tests.conftest import CAM_HAND, PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"
DEG = math.pi / 180


def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def _cam_text(**lines) -> str:
    """liu2018_cam.toml with one start per solve (cheap), and ``section__key = value`` lines: the file's line of the
    key replaced, else the line put first in its section."""
    text = CAM.read_text()
    assert text.count("multistart = 8") == 1
    text = text.replace("multistart = 8", "multistart = 1")
    for full, value in lines.items():
        section, _, key = full.partition("__")
        head = f"[{section}]\n"
        before, body = text.split(head, 1)
        own, rest = (body.split("\n[", 1) + [""])[:2]
        kept = [line for line in own.split("\n") if not line.startswith(f"{key} =")]
        text = before + head + f"{key} = {value}\n" + "\n".join(kept) + ("\n[" + rest if rest else "")
    return text


# -- 1. the least-energy anchor of a cam front ----------------------------------------------------------------
@pytest.fixture(scope="module")
def front(tmp_path_factory):
    """``synth sweep --front 2`` of liu2018_cam (one start) through the command line, no front_range: its exit code,
    sweep.json and table."""
    tmp = tmp_path_factory.mktemp("cam_front")
    path = write_problem(tmp, _cam_text(), "cam.toml")
    code, _, err = _run(["sweep", str(path), "--front", "2", "--workers", "1", "--out", str(tmp / "out"), "--json"])
    meta = json.loads((tmp / "out" / "sweep" / "sweep.json").read_text())
    table = pd.read_parquet(tmp / "out" / "sweep" / "sweep.parquet").sort_values("objective.spring_energy_max")
    return {"tmp": tmp, "code": code, "err": err, "meta": meta, "table": table}


def test_the_front_finds_its_least_energy_anchor_and_solves_from_it(front):
    assert front["code"] == 0, front["err"]
    (group,) = front["meta"]["fronts"]
    lo, hi = group["anchors"]["lo"], group["anchors"]["hi"]
    assert lo["status"] == hi["status"] == "optimal"
    df = front["table"]
    assert (df["status"] == "optimal").all() and df["passed"].all()
    caps = [lo["spring_energy_max"], hi["spring_energy_max"]]
    assert df["objective.spring_energy_max"].tolist() == pytest.approx(caps)
    # near the ideal bound 1/2 T' q_H^2 of its own bar, far below the least force error's energy
    ideal = 0.5 * df.iloc[0]["T_prime"] * (15 * DEG) ** 2
    assert ideal < lo["spring_energy_max"] < 1.1 * ideal < 10 * ideal < hi["spring_energy_max"]


def test_a_cap_one_percent_below_the_anchor_is_infeasible(front):
    """The anchor is the least energy any cam meeting the requirements reaches, by the NLP's own verdict: capped
    1 % below it, the file's solve is infeasible (exit 3), not a failure to converge."""
    energy = front["meta"]["fronts"][0]["anchors"]["lo"]["spring_energy_max"]
    path = write_problem(front["tmp"], _cam_text().replace('"38.0152 J"', f'"{0.99 * energy!r} J"'), "capped.toml")
    code, out, _ = _run(["solve", str(path), "--json", "--no-suggestions", "--out", str(front["tmp"] / "capped")])
    assert code == 3, out[:400]
    assert json.loads(out)["status"] == "infeasible"


def test_the_anchors_cam_meets_every_requirement_on_a_grid_ten_times_finer(front):
    """The front's first point (at the anchor's energy) picked from the table and evaluated afresh on 20001 points
    (the re-check's 2001 x 10): every requirement holds, at the anchor's energy."""
    table = synth.explore.read_table(front["tmp"] / "out" / "sweep")
    energy = front["meta"]["fronts"][0]["anchors"]["lo"]["spring_energy_max"]
    chosen = synth.pick(table, spring_energy_max=f"{energy * (1 + 1e-9)!r} J")
    ev = synth.evaluate(chosen, points=20001)
    assert ev.passed, [c.describe() for c in ev.checks if not c.passed]
    assert ev.metrics["spring_energy_max"] == pytest.approx(energy, rel=1e-6)
    # by hand, the least this cam can store: its torque's slope T' + V_s'' is R K_ACFS (K in N/rad of q), at most
    # R K_top over the stroke (loop_stiffness_stable), and V_s'(0) = 0, so the followers give back at least
    # (T' - R K_top) q_H^2 / 2 from q = 0 to q_H, over the N k_f c0^2 / 2 they keep there; the anchor is 9 % above
    d, top = chosen.design, ev.check("loop_stiffness_stable").limit
    floor = 0.5 * (d.T_prime - d.R * top) * d.stroke**2 + 0.5 * d.followers * d.follower_rate * d.follower_preload**2
    assert floor < energy < 1.2 * floor


# -- 2. point counts refused at load ---------------------------------------------------------------------------
def test_dense_points_too_coarse_for_the_cam_is_refused_in_one_line(tmp_path):
    path = write_problem(tmp_path, _cam_text(solver__dense_points=11), "coarse.toml")
    with pytest.raises(ProblemError) as err:
        synth.load(path)
    e = err.value
    assert e.key == "solver.dense_points" and str(path) in str(e) and "at least 386" in str(e) and "found 11" in str(e)
    code, out, stderr = _run(["solve", str(path), "--out", str(tmp_path / "out")])
    assert code == 2 and out == "" and "Traceback" not in stderr
    assert len(stderr.strip().splitlines()) == 1 and "solver.dense_points" in stderr
    assert not (tmp_path / "out").exists()  # refused before anything is made


def test_the_least_dense_points_is_the_fewest_with_a_point_between_any_two_refined_samples():
    """By the built program itself: its rows of a stroke requirement are the NLP's angles over 0..q_H (m), and
    2^R (m - 1) + 1 after R refinements (each grid the one before and the points between); with the least
    dense_points (2^(R+1) (m - 1) + 2, R = [solver] max_refinements) the re-check's grid has a point strictly inside
    every interval of the last refined angles (mirrored over the stroke), with one fewer it lies on them (it re-reads
    the NLP's own). Every knot of the lift is among the NLP's angles."""
    problem = synth.load(CAM)
    m = [
        sum(name == "pressure_angle" for name, *_ in cam_opt.CamProgram(problem, density=2**r)._row_info)
        for r in (0, 1)
    ]
    # the third refinement's program (density 8) by the rule the built ones follow (building it takes 3 s)
    m.append(nlp_points(problem.solver.samples, problem.cam.profile_points, 8))
    assert m[:2] == [nlp_points(problem.solver.samples, problem.cam.profile_points, d) for d in (1, 2)]
    assert m == [25, 49, 193] and problem.solver.max_refinements == 3
    assert least_dense_points(problem.solver.samples, problem.cam.profile_points, 3) == 2 * (m[2] - 1) + 2 == 386
    assert least_dense_points(problem.solver.samples, problem.cam.profile_points, 1) == 4 * m[0] - 2 == 98
    q_h = problem.requirements.stroke
    grid = np.linspace(0.0, q_h, m[0])
    knots = cam_model.knots(problem.cam.profile_points) * q_h
    assert all(np.min(np.abs(grid - k)) < 1e-12 for k in knots)  # the lift's knots are samples
    assert np.all(np.isin(np.round(grid, 12), np.round(np.linspace(0.0, q_h, m[1]), 12)))  # refined: a superset
    half = np.linspace(0.0, q_h, m[2])
    refined = np.concatenate([-half[:0:-1], half])

    def intervals_missed(points):
        q = np.linspace(-q_h, q_h, points)
        inside = [np.any((q > a + 1e-12) & (q < b - 1e-12)) for a, b in zip(refined[:-1], refined[1:], strict=True)]
        return len(inside) - sum(inside)

    assert intervals_missed(386) == 0
    assert intervals_missed(385) == len(refined) - 1  # the grid is the refined angles themselves
    assert synth.load(CAM).with_values({"solver.dense_points": 386}).solver.dense_points == 386
    with pytest.raises(ProblemError, match="solver.dense_points"):
        synth.load(CAM).with_values({"solver.dense_points": 385})
    # a finer NLP asks for more: 61 samples (30 over a half stroke: 4 per knot interval, 33 angles) want 514;
    # one refinement allowed, 130
    with pytest.raises(ProblemError, match="at least 514"):
        synth.load(CAM).with_values({"solver.samples": 61, "solver.dense_points": 513})
    fewer = {"solver.samples": 61, "solver.max_refinements": 1}
    assert synth.load(CAM).with_values({**fewer, "solver.dense_points": 130}).solver.dense_points == 130


def test_the_springs_dense_points_rule_is_unchanged(example):
    """The springs' re-check raises a coarse dense_points itself (max(dense_points, 2001, 10 x samples)): still
    accepted, as the README says."""
    coarse = example.with_values({"solver.dense_points": 11})
    assert coarse.solver.dense_points == 11 and dense_points(coarse) == 2001


@pytest.mark.parametrize(
    "key",
    [
        "solver__samples",
        "solver__multistart",
        "solver__dense_points",
        "solver__max_refinements",
        "cam__profile_points",
        "cam__followers",
    ],
)
def test_a_billion_points_of_any_count_is_refused_at_load(tmp_path, key):
    path = write_problem(tmp_path, _cam_text(**{key: 1_000_000_000}), "huge.toml")
    with pytest.raises(ProblemError) as err:
        synth.load(path)
    assert err.value.key == key.replace("__", ".") and "1e+09" in str(err.value)


# -- 3. |q| past the cam's lobes ---------------------------------------------------------------------------------
#: A hand cam (the closed-form lift: K_ACFS = 0 over the stroke, nothing restores q) kicked with the controller off
#: and the motor held: q runs to R I / (mu2 + mu3) on the reel's damping alone, 30.6 deg for 20 N*s (past the
#: +-15 deg lobes) and 12.2 deg for 8 N*s (past the +-5 deg window only); and a grid whose 300 mm/s at 2 Hz does.
SCENARIOS = [
    {"name": "kick", "kind": "impulse", "impulse": "20 N*s", "duration": "0.2 s", "coulomb": False},
    {"name": "nudge", "kind": "impulse", "impulse": "8 N*s", "duration": "0.2 s", "coulomb": False},
    {
        "name": "grid",
        "kind": "excitation_grid",
        "frequencies": [2.0, 5.0],
        "amplitudes": ["10 mm/s", "300 mm/s"],
        "cycles": 1,
        "settle_cycles": 0,
        "coulomb": False,
    },
]


@pytest.fixture(scope="module")
def kicked(tmp_path_factory):
    """The hand cam with :data:`SCENARIOS`, simulated and verified through the command line: each command's JSON."""
    tmp = tmp_path_factory.mktemp("cam_lobes")
    data = synth.load(CAM).with_values(CAM_HAND).to_dict()
    data["scenarios"] = SCENARIOS
    path = tmp / "kicked.toml"
    path.write_bytes(tomli_w.dumps(data).encode())
    out = {}
    # simulate: the window and the torque limit reached are warnings ([verification] limits = "warn"); verify: the
    # hand cam fails its loop (K_ACFS = 0 is outside the loop's stiffness window)
    for command, expected in (("simulate", 0), ("verify", 1)):
        code, text, err = _run([command, str(path), "--json", "--out", str(tmp / "out")])
        assert code == expected, err
        out[command] = json.loads(text)
    out["report"] = (tmp / "out" / "simulation" / "report.md").read_text()
    return out


def _scenarios(doc) -> dict:
    return {s["name"]: s for s in (doc["scenarios"] if "scenarios" in doc else doc["simulation"]["scenarios"])}


@pytest.mark.parametrize("command", ["simulate", "verify"])
def test_a_trace_past_the_lobes_says_so_in_its_notes(kicked, command):
    s = _scenarios(kicked[command])
    kick, nudge, grid = s["kick"], s["nudge"], s["grid"]
    dyn = synth.load(CAM).dynamics
    by_hand = 0.1 * 20 / (dyn.mu2 + dyn.mu3)  # R I / (mu2 + mu3), rad
    assert kick["peak_q"] == pytest.approx(by_hand, rel=0.01)
    assert kick["lobe_limit"] == pytest.approx(15 * DEG, rel=1e-12) and kick["beyond_lobes"] is True
    note = f"|q| reached {math.degrees(kick['peak_q']):.3g} deg, beyond the cam's lobes (+-15 deg): the model past"
    assert note in kick["notes"] and "30.6 deg" in note
    assert "beyond the control window" in nudge["notes"] and "lobes" not in nudge["notes"]
    assert nudge["beyond_lobes"] is False and 5 * DEG < nudge["peak_q"] < 15 * DEG
    # the grid counts its cells past the lobes (300 mm/s at 2 Hz, 23 deg; 10.3 deg at 5 Hz is not)
    assert grid["beyond_lobes"] is True and "beyond the cam's lobes (+-15 deg) in 1 of 4 cells" in grid["notes"]


def test_the_report_carries_the_note_and_the_springs_have_none(kicked, example):
    assert (
        "kick: |q| reached 30.6 deg, beyond the control window; |q| reached 30.6 deg, beyond the cam's lobes"
        in (kicked["report"])
    )
    assert lobe_limit(example.design) is None
