"""`synth sweep` of a cam problem ([mechanism] kind = "cam", issue 22): an energy sweep whose points are the
independent solves of the file at each cap, resumed after an interrupt without losing a point; its axes; the
chains cut where the cam's program changes."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import signal

import numpy as np
import pandas as pd
import pytest

import synth
from synth.cli import main
from synth.explore.cam import start_of_row
from synth.explore.store import Journal
from tests.conftest import PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"
DEG = math.pi / 180
#: The caps swept: near the ideal bound (4.95 J), twice it, and the file's own (the paper's spring energy).
CAPS = (6.0, 10.0, 38.0152)
FOLDER = "sweep-spring_energy_max"


def _problem(folder):
    """liu2018_cam with one start per solve (the file ships 8): cheap, and the sweep's first point and every
    independent solve below start alike."""
    text = CAM.read_text()
    assert text.count("multistart = 8") == 1
    return write_problem(folder, text.replace("multistart = 8", "multistart = 1"), "cam.toml")


def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The sweep of the caps on the command line, interrupted by Ctrl-C (SIGINT to this process) as soon as its
    first point is journalled, then run again: what each run left."""
    tmp = tmp_path_factory.mktemp("cam_sweep")
    path, out = _problem(tmp), tmp / "out"
    args = ["sweep", str(path), "--vary", "spring_energy_max=" + ",".join(f"{c!r}J" for c in CAPS), "--out", str(out)]
    append = Journal.append

    def append_then_interrupt(self, record):
        append(self, record)
        os.kill(os.getpid(), signal.SIGINT)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Journal, "append", append_then_interrupt)
        stopped = _run([*args, "--json"])
    journal = next((out / "sweep-journal").glob("*.jsonl"))
    before = journal.read_bytes()
    left = (out / FOLDER / "sweep.parquet").exists()
    resumed = _run([*args, "--json", "--plots"])
    return {
        "path": path,
        "out": out / FOLDER,
        "stopped": stopped,
        "left_table": left,
        "before": before,
        "after": journal.read_bytes(),
        "resumed": resumed,
        "table": pd.read_parquet(out / FOLDER / "sweep.parquet").sort_values("objective.spring_energy_max"),
    }


def test_the_force_error_falls_with_the_cap_and_each_point_is_an_independent_solve(swept):
    df = swept["table"]
    assert df["objective.spring_energy_max"].tolist() == pytest.approx(CAPS)
    assert (df["status"] == "optimal").all() and df["passed"].all()
    fe, energy = df["max_force_error"].to_numpy(), df["spring_energy_max"].to_numpy()
    assert np.all(np.diff(fe) < 0), fe  # a larger cap buys a flatter force law ...
    assert energy == pytest.approx(CAPS, rel=1e-6)  # ... the cap binding at every point
    # the stiffness bound's floor (0.45 N/deg over +-5 deg: 2.25 N at the window's edge) holds at each point
    assert (fe >= 0.45 * 5 - 1e-9).all() and fe[-1] < 3.0
    # the energy over the ideal bound 1/2 T' q_H^2 from the row's own torsion bar
    ideal = 0.5 * df["T_prime"].to_numpy() * (15 * DEG) ** 2
    assert df["energy_ratio"].to_numpy() == pytest.approx(energy / ideal, rel=1e-9)
    assert df["energy_ratio"].iloc[0] < 1.25 and (df["margin.pressure_angle"] >= -1e-9).all()
    assert df["warm_started"].tolist() == [False, True, True]  # each from its neighbour's design
    problem = synth.load(swept["path"])
    for _, row in df.iterrows():
        cap = float(row["objective.spring_energy_max"])
        alone = synth.solve(problem.with_values({"objective.spring_energy_max": f"{cap!r} J"}))
        assert alone.status == "optimal"
        # the same optimum up to the multistart's reach: at 10 J the warm start finds 2.9689 N, eight cold starts
        # 2.9675 N (the stroke-wide loop_stiffness_stable leaves neighbouring local optima 4.7e-4 apart)
        assert row["max_force_error"] == pytest.approx(alone.metrics["max_force_error"], rel=1e-3), cap
        assert row["spring_energy_max"] == pytest.approx(alone.metrics["spring_energy_max"], rel=1e-6)
        assert row["pressure_angle_max"] == pytest.approx(alone.metrics["pressure_angle_max"], rel=1e-3)
    # a point picked from the table is the cam problem with its design: evaluated afresh, the row's figures
    table = synth.explore.read_table(swept["out"])
    chosen = synth.pick(table, spring_energy_max=f"{CAPS[1]!r} J")
    ev = synth.evaluate(chosen)
    row = df.iloc[1]
    assert ev.passed and ev.metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-9)
    assert chosen.design.lift == pytest.approx([row[f"lift_{j}"] for j in range(9)], rel=1e-15)


def test_an_interrupted_sweep_resumes_without_losing_a_finished_point(swept):
    code, _, err = swept["stopped"]
    assert code == 130 and "resume" in err and "Traceback" not in err
    assert not swept["left_table"]  # nothing written but the journal
    before, after = swept["before"], swept["after"]
    done = [json.loads(line)["record"]["id"] for line in before.splitlines() if line.strip()]
    assert done == ["g0"]
    assert after.startswith(before.rstrip(b"\n"))  # the finished point kept ...
    ids = [json.loads(line)["record"]["id"] for line in after.splitlines() if line.strip()]
    assert sorted(ids) == ["g0", "g1", "g2"]  # ... and not solved again
    code, text, _ = swept["resumed"]
    assert code == 0
    obj = json.loads(text)
    assert obj["resumed"] == 1 and obj["computed"] == 2 and obj["rows"] == 3


def test_the_sweeps_files_and_its_points_json_carry_the_cams_design(swept):
    folder, df = swept["out"], swept["table"]
    for name in ("sweep.parquet", "sweep.json", "report.md", "influence_spring_energy_max.png"):
        assert (folder / name).stat().st_size > 0
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["axes"][0]["key"] == "objective.spring_energy_max" and meta["axes"][0]["unit"] == "J"
    assert meta["columns"]["base_radius"] == "m" and meta["columns"]["lift_8"] == "m"
    assert meta["columns"]["margin.contact_stress"] == "Pa" and "pressure_angle" in meta["requirements"]
    assert "base_radius" in (folder / "report.md").read_text()
    obj = json.loads(swept["resumed"][1])
    assert len(obj["pareto"]) == 3
    for p in obj["pareto"]:
        row = df[df["point"] == p["point"]].iloc[0]
        cam, design = p["cam"], p["design"]
        assert set(cam) == {"base_radius", "roller_radius", "followers", "follower_rate", "follower_preload", "profile"}
        assert cam["followers"] == 2 and cam["base_radius"] == row["base_radius"]
        assert design["lift"] == [row[f"lift_{j}"] for j in range(9)] and design["T_prime"] == row["T_prime"]
        angle, lift = np.array(cam["profile"]["angle"]), np.array(cam["profile"]["lift"])
        assert angle[0] == pytest.approx(-15 * DEG) and angle[-1] == pytest.approx(15 * DEG)
        # the lift is 0 at the stroke's ends (the base circle) and even in q
        assert abs(lift[0]) < 1e-12 and lift == pytest.approx(lift[::-1], abs=1e-12)
        assert lift[len(lift) // 2] == pytest.approx(row["lift_0"], rel=1e-12)


@pytest.mark.parametrize(
    "option,found",
    [
        ("cam.bogus=1,2", "cam.bogus"),
        ("count=6:10:3", "count"),  # the springs' key: not the cam's
        ("followers=1,2", "found 1"),
        ("followers=13", "found 13"),
        ("followers=11", "at most 10 followers"),  # lobes of +-15 deg that do not fit a turn
    ],
)
def test_a_bad_axis_exits_2_with_one_line(tmp_path, option, found):
    code, _, err = _run(["sweep", str(CAM), "--vary", option, "--out", str(tmp_path / "o")])
    assert code == 2
    line = err.strip()
    assert len(line.splitlines()) == 1 and "--vary" in line and found in line and "Traceback" not in line
    assert not (tmp_path / "o").exists()


def test_chains_are_cut_where_the_cams_program_changes():
    """Warm starts only between points of one program: the same followers and knots."""
    plan = synth.api.plan_sweep(
        CAM, vary={"followers": "2,3", "profile_points": "9,12", "spring_energy_max": "10J,12J"}, workers=1
    )
    chains = [c.ids for c in plan.chains()]
    assert chains == [("g0", "g1"), ("g2", "g3"), ("g4", "g5"), ("g6", "g7")]
    shapes = {(g.problem.cam.followers, g.problem.cam.profile_points) for g in plan.groups}
    assert shapes == {(2, 9), (2, 12), (3, 9), (3, 12)}
    row = {"followers": 2, **{f"lift_{j}": 0.001 for j in range(9)}}
    row.update(dict.fromkeys(("T_prime", "q_st", "d", "L_tor", "base_radius", "roller_radius"), 0.05))
    row.update({"follower_rate": 2e5, "follower_preload": 0.01})
    assert start_of_row(row, plan.groups[0].problem) is not None  # 2 followers, 9 knots: its own structure
    assert start_of_row(row, plan.groups[2].problem) is None  # 12 knots
    assert start_of_row(row, plan.groups[4].problem) is None  # 3 followers
