"""`synth tune`'s answer passes `synth verify` (issue 17, item 5).

The tuned controller.toml, put into problems/liu2018.toml, passes verify with both objectives; a problem
no controller can meet exits 3 naming what fails; tune's report lists every requirement verify checks.

liu2018.toml has no [design]: tune and verify each use the optimum of synth solve. It is solved once here
and written into the test's copy as [design] (the same design each command would solve for), so that
four commands do not solve it four times.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import tomllib

import pytest
import tomli_w

import synth
from synth.cli import main
from synth.frequency.transfer import g1
from synth.frequency.tune import FAILS_CHEAP, default_plants, screen_for
from synth.verification import FORCE_TOLERANCE, verify
from tests.conftest import PROBLEMS

#: The controller the search returned before this item (the issue's "P 4.5 to 1.38"): it passes the
#: identified loop's margins and fails verify's steady state (1.59 N), model-loop phase margin and peak q.
OLD_TUNED = {
    "P": 1.3818869323021923,
    "D": 5.832464574841286e-06,
    "N": 167.1574937702238,
    "correction_zero_time": 0.004119760984473311,
    "correction_pole_time": 0.19692032965100095,
}


@pytest.fixture(scope="module")
def liu(tmp_path_factory):
    """problems/liu2018.toml with the optimum of synth solve as its [design]: (data, path, problem)."""
    problem = synth.load(PROBLEMS / "liu2018.toml")
    design, _ = synth.api.design_for(problem)
    data = tomllib.loads((PROBLEMS / "liu2018.toml").read_text())
    data["design"] = problem.replace(design=design).to_dict()["design"]
    path = tmp_path_factory.mktemp("liu") / "liu2018.toml"
    path.write_text(tomli_w.dumps(data))
    return data, path, synth.load(path)


@pytest.fixture(scope="module")
def tuned(liu, tmp_path_factory):
    """Both objectives: the crossover as the command line's defaults have it, the grid on a budget of 10
    verified candidates (instead of 100) from a start searched for 5 generations (instead of 20)."""
    runs = {}
    for objective, flags in (("crossover", ()), ("grid", ("--max-simulations", "10", "--generations", "5"))):
        out = tmp_path_factory.mktemp(objective)
        text = io.StringIO()
        with contextlib.redirect_stdout(text):
            code = main(["tune", str(liu[1]), "--objective", objective, "--no-plots", "--out", str(out), *flags])
        folder = out / "tuning"
        runs[objective] = {
            "code": code,
            "report": text.getvalue(),
            "json": json.loads((folder / "tuning.json").read_text()),
            "controller": tomllib.loads((folder / "controller.toml").read_text())["controller"],
        }
    return runs


@pytest.fixture(scope="module")
def verified(liu, tuned, tmp_path_factory):
    """``synth verify --json`` of liu2018.toml with each tuned controller.toml put in: objective -> (code, JSON)."""
    out = {}
    for objective, run in tuned.items():
        data = dict(liu[0], controller=run["controller"])
        folder = tmp_path_factory.mktemp(f"verify_{objective}")
        path = folder / "liu2018.toml"
        path.write_text(tomli_w.dumps(data))
        text = io.StringIO()
        with contextlib.redirect_stdout(text):
            code = main(["verify", str(path), "--json", "--no-plots", "--out", str(folder / "v")])
        out[objective] = (code, json.loads(text.getvalue()))
    return out


@pytest.mark.parametrize("objective", ["crossover", "grid"])
def test_the_tuned_controller_put_into_the_file_passes_verify(tuned, verified, objective):
    run = tuned[objective]
    assert run["code"] == 0 and run["json"]["passed"] is True
    code, obj = verified[objective]
    assert code == 0 and obj["passed"], obj["summary"]
    # the file verify read holds the tuned controller, not the paper's
    assert run["controller"]["P"] == pytest.approx(run["json"]["controller"]["P"], rel=1e-12)
    assert run["json"]["controller"] != {
        "P": 4.5,
        "D": 0.006,
        "N": 550.0,
        "correction_zero_time": 0.01,
        "correction_pole_time": 0.8,
    }
    # tune's figures are verify's: the same requirements, the same values (through the TOML round trip)
    mine = {(r["where"], r["name"]): r["value"] for r in run["json"]["requirements"]}
    theirs = {(r["where"], r["name"]): r["value"] for r in obj["requirements"]}
    assert set(mine) == set(theirs)
    for key, value in theirs.items():
        assert mine[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key


def test_both_objectives_do_what_they_say_against_the_files_controller(tuned):
    cross, grid = tuned["crossover"]["json"], tuned["grid"]["json"]
    assert cross["bandwidth"]["crossover_hz"] >= cross["baseline"]["crossover_hz"] - 1e-12
    assert grid["grid_error"] <= grid["baseline_grid_error"] + 1e-12
    for obj in (cross, grid):
        assert obj["hf_gain"] <= obj["hf_gain_max"] * (1 + 1e-9)
        assert obj["verifications"] <= obj["max_verifications"]


@pytest.mark.parametrize("objective", ["crossover", "grid"])
def test_the_report_lists_every_requirement_verify_checks_with_the_tuned_values(tuned, verified, objective):
    report = tuned[objective]["report"]
    rows = [
        [cell.strip() for cell in line.strip("|").split("|")] for line in report.splitlines() if line.startswith("| ")
    ]
    listed = {(r[0], r[1]): r[3] for r in rows[1:] if len(r) == 6}
    _, obj = verified[objective]
    for r in obj["requirements"]:
        assert (r["where"], r["name"].split(":")[0]) in listed, r["name"]
    static = next(r for r in obj["requirements"] if r["name"] == "steady_state_error:fixed_end")
    shown = listed[("fixed_end", "steady_state_error")]
    assert shown.endswith(" N") and float(shown.split()[0]) == pytest.approx(static["value"], rel=1e-3)
    assert "Result: every requirement passes" in report


def test_the_screen_refuses_the_static_error_the_old_answer_had(liu):
    """The old answer passes the identified loop's margins but leaves F_ref / (1 + P G1(0)) = 1.6 N at the
    fixed end (limit 0.5 N); verify's simulation gives 1.59 N. The screen refuses it on that ground."""
    problem = liu[2]
    old = problem.replace(controller=dataclasses.replace(problem.controller, **OLD_TUNED))
    g0 = abs(complex(g1(problem.design, problem.dynamics)(0j)))  # N per rad/s: 222 (the file's comment)
    assert g0 == pytest.approx(222, rel=1e-3)
    closed_form = 500.0 / (1 + OLD_TUNED["P"] * g0)
    assert closed_form == pytest.approx(1.62, abs=0.01)
    verdict = verify(old, problem.design)
    static = next(c for c in verdict.requirements if c.name == "steady_state_error:fixed_end")
    assert not static.passed and static.value == pytest.approx(closed_form, rel=0.05)
    screen = screen_for(problem, default_plants(problem, problem.design), FORCE_TOLERANCE)
    assert screen(old.controller)[0] >= FAILS_CHEAP  # refused before any margin is computed
    assert screen.passes(problem.controller)  # the paper's P = 4.5 leaves 500 / 1000 = 0.5 N: allowed


def test_no_controller_meets_a_peak_q_below_the_fixed_ends_start_exit_3(liu, tmp_path, capsys):
    """The fixed end starts 2 deg off, so |q| reaches 2 deg whatever the controller: peak_q_max = 1.9 deg
    is met by none. Exit 3, one line naming the requirement and the scenario."""
    data = dict(liu[0])
    data["verification"] = dict(data["verification"], peak_q_max="1.9 deg")
    data["scenarios"] = [s for s in data["scenarios"] if s["name"] == "fixed_end"]
    assert data["scenarios"][0]["initial_q"] == "2 deg"
    path = tmp_path / "impossible.toml"
    path.write_text(tomli_w.dumps(data))
    budget = ["--max-verifications", "4", "--generations", "3"]
    code = main(["tune", str(path), "--json", "--no-plots", *budget, "--out", str(tmp_path / "o")])
    cap = capsys.readouterr()
    assert code == 3, cap.err
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "no controller found passes synth verify" in err and "fixed_end: peak_q" in err and "1.9 deg" in err
    assert json.loads(cap.out)["error"]["exit_code"] == 3
    assert not (tmp_path / "o" / "tuning").exists()


def test_the_search_and_its_judgement_are_deterministic_by_seed(liu):
    from synth.tuning import tune

    problem = liu[2].replace(scenarios=tuple(s for s in liu[2].scenarios if s.kind == "fixed_end"))  # cheap to verify
    a = tune(problem, problem.design, seed=7, maxiter=1, max_verifications=3)
    b = tune(problem, problem.design, seed=7, maxiter=1, max_verifications=3)
    assert a.controller == b.controller and a.passed and b.passed
    assert a.verdict.requirements == b.verdict.requirements
    assert math.isfinite(a.seconds)


@pytest.mark.parametrize(
    "flag,value", [("--max-verifications", "0"), ("--max-simulations", "-1"), ("--generations", "100001")]
)
def test_a_bad_budget_is_refused_before_any_work(tmp_path, capsys, flag, value):
    code = main(["tune", str(PROBLEMS / "liu2018.toml"), flag, value, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert (
        code == 2
        and err == f"synth: error: <command line>: {flag}: expected a whole number from 1 to 10000, found {value}"
    )
    assert not (tmp_path / "o").exists()


def test_backtracking_finds_the_passing_point_nearest_the_search_within_its_steps(example):
    """A judge that passes P <= 3 on the line from P = 2 (passes) to P = 8 (fails), the other parameters
    fixed: the line crosses at t = log(3/2) / log(8/2) = 0.2925 (log-parameters); 6 bisections land within
    1/64 below it, and every controller judged lies on the line."""
    from types import SimpleNamespace

    from synth.tuning import _backtrack

    judged = []

    class Judge:
        exhausted = False

        def __call__(self, c):
            judged.append(c)
            return SimpleNamespace(passed=c.P <= 3.0)

    base = dataclasses.replace(example.controller, P=2.0)
    tuned = dataclasses.replace(example.controller, P=8.0)
    how = _backtrack(Judge(), base, tuned, 6)
    t = float(how.split("backtracked to ")[1].split()[0])
    crossing = math.log(1.5) / math.log(4.0)
    assert crossing - 1 / 64 <= t <= crossing and len(judged) == 6
    fixed = example.controller
    assert all(c.N == pytest.approx(fixed.N) and c.D == pytest.approx(fixed.D) for c in judged)
