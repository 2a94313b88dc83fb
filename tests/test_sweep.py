"""`synth sweep`: the epsilon front, grids, resuming after a kill, the Dask runner, pick, the faster NLP."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import synth
from synth import loop
from synth.cli import main
from synth.errors import ProblemError
from synth.explore.front import knee_index
from synth.explore.table import non_dominated
from tests.conftest import EXAMPLE, PROBLEMS, write_problem

PAPER = PROBLEMS / "liu2018.toml"
DEG = math.pi / 180
#: Columns that differ from run to run (wall time).
TIMING = ["solve_time_s"]


@pytest.fixture(scope="module")
def paper():
    return synth.load(PAPER)


@pytest.fixture(scope="module")
def hand():
    return synth.evaluate(synth.load(EXAMPLE))


@pytest.fixture(scope="module")
def front(paper):
    return synth.sweep(paper, front=50, workers=2)


@pytest.fixture(scope="module")
def lengths(paper):
    """Torsion-bar length limits 350..500 mm at the paper's spring energy (its [objective] cap)."""
    return synth.sweep(paper, vary={"torsion_bar_length_max": "350mm:500mm:4"}, workers=1)


def _same_table(a, b):
    cols = [c for c in a.columns if c not in TIMING]
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_exact=True)


# -- the front ---------------------------------------------------------------------------------------


def test_front_has_every_column_of_the_contract(front):
    from synth.requirements import DEFAULT

    names = DEFAULT.names
    cols = set(front.columns)
    assert {
        "objective.spring_energy_max",
        "status",
        "max_force_error",
        "spring_energy_max",
        "iterations",
        "solve_time_s",
    } <= cols
    assert {"T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi", "n_springs", "R"} <= cols
    assert {f"margin.{n}" for n in names} <= cols
    assert len(front) == 50 and (front["status"] == "optimal").all()


def test_every_front_point_passes_the_dense_recheck(front, paper):
    assert front["passed"].all()
    # the margins are the dense re-check's: re-evaluate a few points from their designs
    for i in (0, 17, 49):
        row = front.iloc[i]
        ev = synth.evaluate(
            synth.pick(front.iloc[[i]], spring_energy_max=row["spring_energy_max"] * (1 + 1e-12), problem=paper)
        )
        assert ev.passed, ev.report()
        assert ev.metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-9)
        assert ev.check("stability").margin == pytest.approx(row["margin.stability"], rel=1e-6, abs=1e-9)


def test_sweep_points_are_solved_with_the_files_loop(paper, front):
    """A point is solved from the problem with its [dynamics], [controller] and [verification] (what the
    registry's model-loop requirements read), so the dense re-check holds every point inside the loop's
    stiffness window: no front point has a model loop that fails."""
    plan = synth.api.plan_sweep(paper, front=3)
    point = plan.groups[0].problem
    assert point.dynamics == paper.dynamics and point.controller == paper.controller
    assert point.verification == paper.verification
    assert not point.scenarios and point.plant is None  # what the synthesis does not read is left out
    window = loop.problem_window(paper)
    assert window is not None and not window.empty
    margin = front["margin.loop_stiffness_max"].to_numpy()
    assert np.isfinite(margin).all() and front["passed"].all()
    assert (margin >= -1e-6).all() and (front["margin.loop_stiffness_min"] >= -1e-6).all()  # N/rad, round-off
    # by another route: python-control's margins of the model loop at each end of the front's K(0)
    k0 = window.high - margin  # K(0) = the window's high end less the margin (N/rad)
    for k in (k0.min(), k0.max()):
        m = loop.margins_at(paper, float(k))
        assert m["phase_margin_deg"] >= math.degrees(paper.verification.phase_margin_min) - 1e-6
        assert m["gain_margin_db"] >= paper.verification.gain_margin_min - 1e-6


def test_front_is_non_dominated_and_monotone(front):
    f = front.sort_values("objective.spring_energy_max")
    assert f["pareto"].all()
    assert non_dominated(f["spring_energy_max"], f["max_force_error"], np.ones(len(f), bool)).all()
    energy, error = f["spring_energy_max"].to_numpy(), f["max_force_error"].to_numpy()
    assert np.all(np.diff(energy) > 0) and np.all(np.diff(error) < 0)
    # the cap binds everywhere up to the energy of the least force error
    assert energy == pytest.approx(f["objective.spring_energy_max"].to_numpy(), rel=1e-6)


def test_paper_design_lies_on_the_front(front, hand):
    """The hand design is the optimum at its own spring energy: the front passes through it."""
    e, fe = hand.metrics["spring_energy_max"], hand.metrics["max_force_error"]
    assert e == pytest.approx(38.0152, rel=1e-5) and fe == pytest.approx(41.08, rel=2e-3)
    f = front.sort_values("spring_energy_max")
    on_front = np.interp(e, f["spring_energy_max"], f["max_force_error"])
    assert on_front == pytest.approx(fe, rel=0.01)
    # and nothing on the front beats it: at its energy the front is no lower than the design
    assert on_front >= fe * (1 - 0.01)


def test_front_ends_are_the_anchors(front, paper):
    lo = synth.solve(paper.with_values({"objective.spring_energy_max": None, "objective.minimise": "spring_energy"}))
    hi = synth.solve(paper.with_values({"objective.spring_energy_max": None}))
    f = front.sort_values("spring_energy_max")
    assert f["spring_energy_max"].iloc[0] == pytest.approx(lo.evaluation.metrics["spring_energy_max"], rel=1e-6)
    assert f["max_force_error"].iloc[-1] == pytest.approx(hi.evaluation.metrics["max_force_error"], rel=1e-6)
    # the warm-started points agree with a fresh solve at their cap
    row = f.iloc[30]
    assert row["warm_started"]
    fresh = synth.solve(
        paper.with_values({"objective.spring_energy_max": f"{float(row['objective.spring_energy_max'])!r} J"})
    )
    assert fresh.evaluation.metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-6)


def test_each_extra_50_mm_of_torsion_bar_buys_less_force_error(lengths):
    df = lengths.sort_values("envelope.torsion_bar_length_max")
    assert (df["status"] == "optimal").all() and df["passed"].all()
    L = df["envelope.torsion_bar_length_max"].to_numpy()
    fe = df["max_force_error"].to_numpy()
    assert L == pytest.approx([0.35, 0.40, 0.45, 0.50])
    assert fe[1] == pytest.approx(41.08, rel=2e-3) and fe[2] == pytest.approx(32.2, abs=0.05)
    gains = -np.diff(fe)
    assert np.all(gains > 0), fe  # each 50 mm lowers the max force error ...
    assert np.all(np.diff(gains) < 0), gains  # ... by less than the 50 mm before
    # at the same spring energy (the cap binds) and with the torsion bar at its length limit
    assert df["spring_energy_max"].to_numpy() == pytest.approx(38.0152, rel=1e-5)
    assert df["L_tor"].to_numpy() == pytest.approx(L, rel=1e-6)
    assert df["margin.torsion_bar_length"].abs().max() < 1e-6


def test_pick_returns_the_point_as_a_problem(front, paper):
    knee = synth.pick(front, knee=True)
    f = front.sort_values("spring_energy_max")
    i = knee_index(f["spring_energy_max"], f["max_force_error"])
    assert 0 < i < len(f) - 1
    row = f.iloc[i]
    assert knee.design is not None and knee.design.k == pytest.approx(row["k"], rel=1e-12)
    assert knee.objective.spring_energy_max == pytest.approx(row["objective.spring_energy_max"], rel=1e-12)
    ev = synth.evaluate(knee)
    assert ev.passed and ev.metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-9)
    cheap = synth.pick(front, max_force_error="40 N")
    ok = f[f["max_force_error"] <= 40]
    assert cheap.objective.spring_energy_max == pytest.approx(ok["objective.spring_energy_max"].min(), rel=1e-12)
    best = synth.pick(front, spring_energy_max=38.0152)
    ok = f[f["spring_energy_max"] <= 38.0152]
    assert synth.evaluate(best).metrics["max_force_error"] == pytest.approx(ok["max_force_error"].min(), rel=1e-9)
    with pytest.raises(ProblemError, match="exactly one"):
        synth.pick(front, knee=True, max_force_error=30)
    with pytest.raises(ProblemError, match="reaches"):
        synth.pick(front, max_force_error="1 N")


def test_knee_of_a_known_curve():
    x = np.linspace(0, 1, 101)
    # the knee maximises 1 - x - (1 - x)^3: 3 (1 - x)^2 = 1
    assert x[knee_index(x, (1 - x) ** 3)] == pytest.approx(1 - 1 / math.sqrt(3), abs=0.006)


def test_non_dominated_by_hand():
    energy = [1, 2, 3, 2, 4]
    error = [5, 3, 4, 3, 1]
    ok = [True, True, True, True, False]
    assert non_dominated(energy, error, ok).tolist() == [True, True, False, True, False]


# -- the journal: resumed sweeps ----------------------------------------------------------------------

KILLED = ["--vary", "torsion_bar_length_max=350mm:600mm:6", "--vary", "e_max=95mm,100mm"]
#: Its folder: the sweep's name by default from its axes.
KILLED_FOLDER = "sweep-torsion_bar_length_max-e_max"


def _kill_problem(tmp_path):
    text = PAPER.read_text().split("# ---- ACFS dynamics")[0] + "\n[sweep]\nchain = 1\n"
    return write_problem(tmp_path, text, "killed.toml")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("whole")
    path = _kill_problem(tmp)
    assert main(["sweep", str(path), *KILLED, "--workers", "2", "--out", str(tmp / "out"), "--quiet", "--json"]) == 0
    return path, pd.read_parquet(tmp / "out" / KILLED_FOLDER / "sweep.parquet")


def _journal(out):
    files = list((out / "sweep-journal").glob("*.jsonl"))
    return files[0] if files else None


@pytest.mark.parametrize("sig,workers", [(signal.SIGINT, "1"), (signal.SIGKILL, "2")])
def test_a_killed_sweep_resumes_without_recomputing(tmp_path, uninterrupted, capsys, sig, workers):
    _, whole = uninterrupted
    path = _kill_problem(tmp_path)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "synth", "sweep", str(path), *KILLED, "--workers", workers, "--out", str(out), "--json"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        j = _journal(out)
        if j is not None and j.read_bytes().count(b"\n") >= 3:
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == (130 if sig == signal.SIGINT else -signal.SIGKILL), err
    if sig == signal.SIGINT:
        assert "Traceback" not in err and "resume" in err
    before = _journal(out).read_bytes()
    done = [json.loads(line)["record"]["id"] for line in before.splitlines() if line.strip()]
    total = len(whole)
    assert 3 <= len(done) < total, "the kill came too late to test a resume"
    assert not (out / KILLED_FOLDER / "sweep.parquet").exists()
    assert main(["sweep", str(path), *KILLED, "--workers", "2", "--out", str(out), "--quiet", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    after = _journal(out).read_bytes()
    assert after.startswith(before.rstrip(b"\n"))  # the finished points were kept ...
    ids = [json.loads(line)["record"]["id"] for line in after.splitlines() if line.strip()]
    assert len(ids) == len(set(ids)) == total  # ... and none was solved again
    assert obj["resumed"] == len(done) and obj["computed"] == total - len(done)
    _same_table(pd.read_parquet(out / KILLED_FOLDER / "sweep.parquet"), whole)


def test_a_finished_sweep_rerun_solves_nothing(tmp_path, capsys):
    path = _kill_problem(tmp_path)
    args = ["sweep", str(path), "--vary", "e_max=95mm,100mm", "--out", str(tmp_path / "o"), "--json", "--quiet"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert first["computed"] == 2 and again["computed"] == 0 and again["resumed"] == 2
    assert again["pareto"] == first["pareto"]


# -- Dask ----------------------------------------------------------------------------------------------


def test_a_local_cluster_gives_the_same_table(paper):
    distributed = pytest.importorskip("distributed")
    local = synth.sweep(paper, front=8, chain=4, workers=2)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = synth.sweep(paper, front=8, chain=4, client=client)
        by_address = synth.sweep(paper, vary={"e_max": "95mm,100mm"}, scheduler=cluster.scheduler_address)
    _same_table(remote, local)
    _same_table(by_address, synth.sweep(paper, vary={"e_max": "95mm,100mm"}, workers=1))


# -- the command line ----------------------------------------------------------------------------------


def test_sweep_cli_json_contract_and_files(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(
            [
                "sweep",
                str(PAPER),
                "--front",
                "6",
                "--vary",
                "torsion_bar_length_max=400mm,450mm",
                "--out",
                str(out),
                "--json",
                "--plots",
                "--quiet",
            ]
        )
        == 0
    )
    obj = json.loads(capsys.readouterr().out)
    folder = out / "sweep-torsion_bar_length_max-front"  # named by default from its axis and its front
    assert obj["rows"] == 12 and obj["table"] == str(folder / "sweep.parquet")
    assert len(obj["pareto"]) == 12
    for p in obj["pareto"]:
        assert {"spring_energy_max", "max_force_error", "status"} <= set(p) and p["status"] == "optimal"
    df = pd.read_parquet(obj["table"])
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["version"] == synth.__version__ and len(meta["problem_hash"]) >= 16
    assert meta["axes"][0]["key"] == "envelope.torsion_bar_length_max"
    assert meta["axes"][0]["values"] == pytest.approx([0.4, 0.45])
    assert meta["columns"]["max_force_error"] == "N" and meta["columns"]["envelope.torsion_bar_length_max"] == "m"
    for name in ("front.png", "influence_torsion_bar_length_max.png", "report.md"):
        assert (folder / name).stat().st_size > 0
    # the longer bar's front lies below the shorter's everywhere
    a, b = (df[df["envelope.torsion_bar_length_max"] == v].sort_values("spring_energy_max") for v in (0.4, 0.45))
    assert np.all(
        np.interp(a["spring_energy_max"], b["spring_energy_max"], b["max_force_error"])
        < a["max_force_error"].to_numpy() + 1e-9
    )
    # the table reads back with its problem, for pick
    table = synth.explore.read_table(folder)
    chosen = synth.pick(table[table["envelope.torsion_bar_length_max"] == 0.45], knee=True)
    assert chosen.envelope.torsion_bar_length_max == pytest.approx(0.45)


def test_sweep_section_of_the_file_is_used(tmp_path, capsys):
    text = PAPER.read_text() + '\n[sweep]\nvary = ["min_stiffness=0.3 N/deg:0.6 N/deg:3"]\nworkers = 1\n'
    path = write_problem(tmp_path, text)
    problem = synth.load(path)
    assert problem.sweep.vary[0].key == "requirements.min_stiffness"
    assert synth.load(problem.to_dict()).sweep == problem.sweep
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--json", "--quiet"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["table"].endswith("sweep-min_stiffness/sweep.parquet")  # named by its axis
    df = pd.read_parquet(obj["table"]).sort_values("requirements.min_stiffness")
    assert len(df) == 3
    # the points are solved with the file's loop (its [dynamics], [controller], [verification]): the
    # model loop of a K(0) of 0.6 N/deg misses the phase margin (python-control's margins, not the NLP),
    # so 0.6 N/deg is infeasible, not an optimum whose loop fails
    stiff = loop.margins_at(problem, 0.6 / DEG)
    assert stiff["phase_margin_deg"] < math.degrees(problem.verification.phase_margin_min)
    assert df["status"].tolist() == ["optimal", "optimal", "infeasible"]
    ok = df[df["status"] == "optimal"]
    assert ok["passed"].all() and (ok["margin.loop_stiffness_max"] >= 0).all()
    # a stiffer LSM is less constant: the force error grows with the stiffness bound
    assert np.all(np.diff(ok["max_force_error"]) > 0)


@pytest.mark.parametrize(
    "option,key",
    [
        ("bogus=1:2:3", "--vary"),
        ("spring_energy_max=20J:60J", "--vary"),
        ("spring_energy_max=20J:60J:x", "--vary"),
        ("torsion_bar_length_max=20J:60J:3", "--vary"),
        ("count=6:10:4", "--vary"),
        ("e_max=-1:1:3", "--vary"),
        ("count", "--vary"),
    ],
)
def test_bad_vary_exits_2_with_one_line(tmp_path, capsys, option, key):
    assert main(["sweep", str(PAPER), "--vary", option, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_nothing_to_sweep_exits_2(tmp_path, capsys):
    assert main(["sweep", str(PAPER), "--front", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--front" in err


@pytest.mark.parametrize(
    "section,key",
    [
        ("[sweep]\nfront = -1", "sweep.front"),
        ('[sweep]\nfront_range = ["60 J", "5 J"]', "sweep.front_range"),
        ('[sweep]\nvary = ["phi=0deg:30deg"]', "sweep.vary"),
        ("[sweep]\nfornt = 3", "sweep.fornt"),
    ],
)
def test_bad_sweep_section_exits_2(tmp_path, capsys, section, key):
    path = write_problem(tmp_path, PAPER.read_text() + "\n" + section + "\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err


def test_an_infeasible_grid_point_is_an_answer(paper):
    df = synth.sweep(paper, vary={"torsion_bar_length_max": "100mm,400mm"}, workers=1)
    assert df["status"].tolist() == ["infeasible", "optimal"]
    assert not df["pareto"].iloc[0] and df["pareto"].iloc[1]


# -- the NLP -------------------------------------------------------------------------------------------


def test_requirements_that_are_variables_are_bounds_not_rows(paper):
    from synth.optimise import LSMProgram

    program = LSMProgram(paper, compile=False)
    assert set(program.bound_requirements) == {"torsion_bar_length", "e_max", "r_min"}
    assert not {"torsion_bar_length", "e_max", "r_min"} & {r.name for r in program.rows}
    # an e_max tighter than the variable's own bound moves the bound
    tight = paper.with_values({"envelope.e_max": "90 mm"})
    lbx, ubx, *_ = program.bounds(tight)
    k = program.bound_requirements["e_max"]
    assert ubx[k] * program.variables.scale[k] == pytest.approx(0.09)


def test_compiled_and_interpreted_programs_agree(paper):
    from synth.optimise import LSMProgram
    from synth.optimise.solve import start_points

    compiled, vm = LSMProgram(paper), LSMProgram(paper, compile=False)
    if compiled.library is None:
        pytest.skip("no C compiler")
    assert [(r.name, r.q, r.side) for r in compiled.rows] == [(r.name, r.q, r.side) for r in vm.rows]
    x0 = start_points(paper, vm.variables)[0]
    a, b = compiled.solve(x0, paper), vm.solve(x0, paper)
    assert a["success"] and b["success"] and a["iterations"] == b["iterations"]
    np.testing.assert_allclose(a["x"], b["x"], rtol=1e-9, atol=1e-12)


def test_a_fresh_process_loads_the_compiled_program_without_building_it(tmp_path):
    code = (
        f"import time, synth; from synth.optimise import LSMProgram; p = synth.load({str(PAPER)!r}); "
        "t = time.perf_counter(); prog = LSMProgram(p); "
        "print(prog.library is not None, hasattr(prog, '_g'), time.perf_counter() - t)"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # compiles once if need be
    proc = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    loaded, built, _seconds = proc.stdout.split()
    if loaded == "False":
        pytest.skip("no C compiler")
    assert built == "False"  # the graph was not built


def test_multistart_points_are_scipys_latin_hypercube():
    from scipy.stats import qmc

    from synth.optimise.solve import latin_hypercube

    for n, d, seed in [(7, 8, 1), (3, 9, 0), (20, 2, 12345)]:
        expected = qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)
        assert np.array_equal(latin_hypercube(n, d, seed), expected)
