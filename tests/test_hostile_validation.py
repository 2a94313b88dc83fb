"""Issue 15 (hostile testing, third round), findings 1, 5 and 9: every design a file, a solve or a sweep
point reaches is validated by the same rules, round-off of a solve never throws a result away, and
hostile values are one-line errors naming the argument or the key."""

from __future__ import annotations

import json
import tomllib

import pandas as pd
import pytest
import tomli_w

import synth
from synth.cli import main
from synth.errors import ProblemError
from tests.conftest import EXAMPLE, PROBLEMS

PHI = PROBLEMS / "liu2018_phi.toml"
BAND = {"min": "-20 deg", "max": "20 deg"}


def tables(path=EXAMPLE) -> dict:
    return tomllib.loads(path.read_text())


def phi_tables(count=8, phi=None) -> dict:
    data = tables(PHI)
    data["springs"]["count"] = count
    data["variables"]["phi"] = BAND if phi is None else phi
    return data


def write(tmp_path, data, name="p.toml"):
    path = tmp_path / name
    path.write_text(json.dumps(data) if name.endswith(".json") else tomli_w.dumps(data))
    return path


def one_line(capsys, code, expected=2) -> str:
    cap = capsys.readouterr()
    assert code == expected, cap.err + cap.out[-400:]
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and err.startswith("synth: error: "), err
    return err.removeprefix("synth: error: ")


@pytest.fixture(scope="module")
def phi_problem():
    return synth.load(phi_tables())


@pytest.fixture()
def no_solving(monkeypatch):
    """A sweep that reaches its runner fails the test at once (nothing may be solved)."""
    from synth.explore import runner

    def refuse(*args, **kwargs):
        pytest.fail("the sweep started solving")

    monkeypatch.setattr(runner, "drive", refuse)


# -- finding 1: an odd spring count with phi free -----------------------------------------------


@pytest.mark.parametrize(
    "phi", [BAND, {"min": "0 deg", "max": "30 deg"}, {"min": "-5 deg"}, "5 deg", {"init": "5 deg"}]
)
def test_an_odd_count_with_phi_free_or_not_zero_is_refused_at_load(phi):
    with pytest.raises(ProblemError) as err:
        synth.load(phi_tables(7, phi))
    assert err.value.key == "variables.phi" and "even springs.count" in str(err.value) and "7 springs" in str(err.value)


@pytest.mark.parametrize("phi", ["0 deg", {"min": "0 deg", "max": "0 deg"}, {"max": "0 deg"}])
def test_an_odd_count_with_phi_fixed_at_zero_loads(phi):
    assert synth.load(phi_tables(7, phi)).springs.count == 7


def test_solve_refuses_an_odd_count_with_phi_free_before_solving(tmp_path, capsys):
    path = write(tmp_path, phi_tables(7))
    err = one_line(capsys, main(["solve", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: variables.phi:") and "7 springs" in err
    assert not (tmp_path / "out").exists()


def test_a_sweep_point_with_an_odd_count_and_phi_free_is_refused_naming_the_vary_point(tmp_path, capsys, no_solving):
    path = write(tmp_path, phi_tables(8))
    err = one_line(capsys, main(["sweep", str(path), "--vary", "count=8,7", "--out", str(tmp_path / "out")]))
    assert err.startswith("<command line>: --vary count=7:"), err
    assert f"{path}: variables.phi" in err and "7 springs" in err
    assert not (tmp_path / "out").exists()


def test_the_axis_value_to_blame_is_named_among_several_axes(phi_problem, no_solving):
    with pytest.raises(ProblemError) as err:
        synth.sweep(phi_problem, vary={"envelope.e_max": "100mm,110mm", "count": "8,9"})
    assert err.value.file == "<python>" and err.value.key == "vary.count=9", str(err.value)


def test_a_file_sweep_point_names_the_file_and_its_key(tmp_path, capsys, no_solving):
    data = phi_tables(8)
    data["sweep"] = {"vary": ["count=7,8"]}
    path = write(tmp_path, data)
    err = one_line(capsys, main(["sweep", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: sweep.vary count=7:") and "variables.phi" in err


def test_a_phi_axis_with_an_odd_count_is_refused_naming_its_value(tmp_path, capsys, no_solving):
    data = tables(PHI)
    data["springs"]["count"] = 7
    del data["variables"]["phi"]
    path = write(tmp_path, data)
    err = one_line(capsys, main(["sweep", str(path), "--vary", "phi=0,5deg", "--out", str(tmp_path / "out")]))
    assert err.startswith("<command line>: --vary phi=0.0872664") and "variables.phi" in err


def test_a_linspace_axis_through_zero_gives_zero_not_round_off(phi_problem):
    from synth.explore import plan_for, spec_for
    from synth.problem.axes import axis

    assert axis("phi", "-0.1:0.2:4").values[1] == 0.0  # -0.1 + 0.3 / 3 is 1.4e-17 in floats
    plan = plan_for(phi_problem, spec_for(phi_problem, vary={"phi": "-0.1:0.2:4"}))
    assert [g.problem.variables["phi"][0] for g in plan.groups][1] == 0.0


# -- finding 5: round-off of a solve is snapped where a design becomes a problem ----------------


@pytest.fixture(scope="module")
def tiny_phi(phi_problem):
    """The example's design with the phi of round-off that a spring-energy solve returned."""
    return synth.load(EXAMPLE).design.replace(phi=-1.76e-17)


def test_what_solve_writes_loads_back_when_phi_is_round_off(phi_problem, tiny_phi):
    from synth.evaluation import evaluate
    from synth.optimise.files import solution_file
    from synth.optimise.solution import Solution

    problem = phi_problem.replace(objective=phi_problem.objective.__class__(minimise="spring_energy"))
    ev = evaluate(problem, tiny_phi)  # what solve does with the optimum (no validation)
    solution = Solution("optimal", ev, 2.78, "spring_energy", "Solve_Succeeded", 10, 0.1, 1, 1, 0, ev.checks)
    data = json.loads(json.dumps(solution_file(problem, solution)))  # as solution.json holds it
    assert data["design"]["phi"] == "0.0 rad"
    back = synth.load(data)
    assert back.design.phi == 0.0 and back.design.k == tiny_phi.k


@pytest.mark.parametrize("phi", ["-1.76e-17 rad", -1.76e-17, "1e-15 deg", "3e-10"])
def test_a_loaded_design_value_within_round_off_of_zero_is_zero(phi):
    data = tables()
    data["design"]["phi"] = phi
    assert synth.load(data).design.phi == 0.0


def test_pick_of_a_row_with_round_off_phi_gives_its_problem(phi_problem, tiny_phi):
    row = {
        **tiny_phi.to_dict(),
        "status": "optimal",
        "passed": True,
        "pareto": True,
        "max_force_error": 1.0,
        "spring_energy_max": 30.0,
    }
    df = pd.DataFrame([row])
    df.attrs["synth"] = {"problem": phi_problem.to_dict(), "front": 0}
    picked = synth.pick(df, spring_energy_max="40 J")
    assert picked.design.phi == 0.0 and picked.design.l_st == tiny_phi.l_st


def test_snap_takes_only_round_off_into_the_span():
    from synth.problem.validate import snap

    assert snap(1.78e-17, "angle", zero=True) == 0.0
    assert snap(0.99999999e-6, "length") == 1e-6 and snap(-100.00001, "length") == -100.0
    assert snap(0.5e-6, "length") == 0.5e-6 and snap(101.0, "length") == 101.0  # refused later, not snapped
    assert snap(0.02, "length") == 0.02 and snap(0.0, "angle") == 0.0
    data = tables()
    data["design"]["phi"] = "2000 rad"
    with pytest.raises(ProblemError, match="design.phi"):
        synth.load(data)


# -- finding 9: hostile values ---------------------------------------------------------------------


def test_an_integer_of_401_digits_in_a_toml_file_exits_2(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text(EXAMPLE.read_text().replace("count = 8", "count = 1" + "0" * 400))
    err = one_line(capsys, main(["evaluate", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: springs.count:") and "401 digits" in err


def _deep(n=100_000):
    root = node = []
    for _ in range(n):
        node.append([])
        node = node[0]
    return root


@pytest.mark.parametrize(
    "where,key",
    [
        (("problem", "title"), "problem.title"),
        (("springs", "load_window"), "springs.load_window"),
        (("springs", "count"), "springs.count"),
        (("plant", "numerator"), "plant.numerator"),
        (("design", "phi"), "design.phi"),
        (("requirements", "stroke"), "requirements.stroke"),
        (("sweep", "front_range"), "sweep.front_range"),
    ],
)
def test_a_deeply_nested_value_is_a_problem_error(where, key):
    data = tables()
    data.setdefault(where[0], {})[where[1]] = _deep()
    with pytest.raises(ProblemError) as err:
        synth.load(data)
    assert err.value.key == key and len(str(err.value)) < 400


def test_deeply_nested_scenarios_are_a_problem_error():
    data = tables()
    data["scenarios"] = _deep()
    with pytest.raises(ProblemError, match=r"scenarios\[0\]"):
        synth.load(data)


@pytest.mark.parametrize(
    "section,key,value,named",
    [
        ("springs", "count", 10**400, "springs.count"),
        ("springs", "load_window", [0.2, 10**400], "springs.load_window"),
        ("objective", "weights", {"force_error": 10**400}, "objective.weights.force_error"),
        ("plant", "numerator", [10**400], "plant.numerator"),
        ("solver", "tolerance", 10**400, "solver.tolerance"),
        ("controller", "P", -(10**400), "controller.P"),
    ],
)
def test_huge_integers_from_python_are_problem_errors(section, key, value, named):
    data = tables()
    data.setdefault(section, {})[key] = value
    with pytest.raises(ProblemError) as err:
        synth.load(data)
    assert err.value.key == named and len(str(err.value)) < 300


def test_a_huge_integer_sweep_value_is_a_problem_error(phi_problem):
    from synth.explore import spec_for

    with pytest.raises(ProblemError, match="vary.count"):
        spec_for(phi_problem, vary={"count": [10**400]})


@pytest.mark.parametrize(
    "call,argument",
    [
        (lambda p: synth.solve(p, registry="x"), "registry"),
        (lambda p: synth.evaluate(p, registry="x"), "registry"),
        (lambda p: synth.sweep(p, registry="x"), "registry"),
        (lambda p: synth.solve(p, program="x"), "program"),
        (lambda p: synth.solve(p, warm=[1]), "warm"),
        (lambda p: synth.solve(p, progress=5), "progress"),
    ],
)
def test_api_arguments_of_the_wrong_type_are_type_errors_naming_them(phi_problem, call, argument):
    with pytest.raises(TypeError, match=f"^{argument}: expected"):
        call(phi_problem)


@pytest.mark.parametrize(
    "args,kwargs,key,found",
    [
        ((), {"requirements": "x"}, "with_values(requirements=...)", "'x'"),
        (({"envelope.e_max": "90 mm"},), {"requirements": 3}, "with_values(requirements=...)", "3"),
        (("envelope.e_max",), {}, "with_values(values)", "'envelope.e_max'"),
    ],
)
def test_with_values_misuse_names_the_argument(phi_problem, args, kwargs, key, found):
    with pytest.raises(ProblemError) as err:
        phi_problem.with_values(*args, **kwargs)
    assert err.value.key == key and err.value.found == found


def test_a_repeated_key_in_a_json_problem_file_is_an_error_naming_it(tmp_path, capsys):
    text = json.dumps(synth.load(EXAMPLE).to_dict(), indent=1)
    assert text.count('"count": 8') == 1
    path = tmp_path / "solution.json"
    path.write_text(text.replace('"count": 8', '"count": 8, "count": 7'))
    err = one_line(capsys, main(["evaluate", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: springs.count:") and "'count' twice" in err
    path.write_text(text.replace('"problem": {', '"problem": {"name": "other",'))
    err = one_line(capsys, main(["evaluate", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: problem.name:")


def test_a_file_scheduler_that_fails_is_named_as_the_files_key(tmp_path, capsys, refusing_dask):
    """A Dask scheduler of the file's [sweep] that cannot be reached: the file and sweep.scheduler, not the
    command line (dask stand-ins that refuse the connection at once, so no cluster or timeout is needed)."""
    data = tables(PROBLEMS / "liu2018.toml")
    data["sweep"] = {"vary": ["torsion_bar_length_max=350mm,400mm"], "scheduler": "tcp://127.0.0.1:1"}
    path = write(tmp_path, data)
    err = one_line(capsys, main(["sweep", str(path), "--out", str(tmp_path / "out")]))
    assert err.startswith(f"{path}: sweep.scheduler:") and "tcp://127.0.0.1:1" in err
    err = one_line(
        capsys, main(["sweep", str(path), "--scheduler", "tcp://127.0.0.1:2", "--out", str(tmp_path / "out")])
    )
    assert err.startswith("<command line>: --scheduler:")
    with pytest.raises(ProblemError) as python:
        synth.sweep(synth.load(path), scheduler="tcp://127.0.0.1:3")
    assert (python.value.file, python.value.key) == ("<python>", "scheduler")


@pytest.mark.parametrize("name", ["simulation", "report", "verification", "bode", "Bode_model"])
def test_a_scenario_may_not_take_the_name_of_a_file_simulate_or_verify_writes(name):
    """A scenario called "simulation" would be overwritten by simulation.json (hostile round 3, after)."""
    import synth

    data = tomllib.loads(EXAMPLE.read_text())
    data["scenarios"][0]["name"] = name
    with pytest.raises(synth.ProblemError, match=r"scenarios\.\w+\.name: expected a name other than simulation"):
        synth.load(data)


def test_an_infeasible_solve_whose_last_point_is_no_valid_design_still_exits_3(tmp_path, capsys):
    """A reel of 1 um: the solve ends infeasible on a point that is no valid [design] (springs out of
    compression); the writer keeps the report and the exit code (3, not 2) and files the point under
    [solution] closest_design with the reason."""
    import json

    from synth.cli import main

    text = (PROBLEMS / "liu2018.toml").read_text().replace('reel_radius = "100 mm"', 'reel_radius = "1 um"')
    assert 'reel_radius = "1 um"' in text
    path = tmp_path / "p.toml"
    path.write_text(text)
    assert main(["solve", str(path), "--out", str(tmp_path / "o"), "--no-suggestions", "--no-plots", "--quiet"]) == 3
    sol = json.loads((tmp_path / "o" / "solution.json").read_text())
    assert sol["solution"]["status"] == "infeasible"
    assert set(sol["solution"]["closest_design"]) == {"design", "not_a_valid_design"}
    assert "expected" in sol["solution"]["closest_design"]["not_a_valid_design"]
