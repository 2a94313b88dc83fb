"""Problem files: units, validation and the one-line errors of bad input (exit code 2)."""

from __future__ import annotations

import json
import math

import pytest

from synth.cli import main
from synth.problem import load_problem
from tests.conftest import EXAMPLE, example_text, run_cli, write_problem

DEG = math.pi / 180


def test_example_loads_in_si(example):
    d = example.design
    assert d.T_prime == pytest.approx(2.52 / DEG)
    assert d.k == 18000.0 and d.l0 == 0.1 and d.e == 0.1 and d.r == 0.03 and d.R == 0.1
    assert d.q_st == pytest.approx(500 * 0.1 / d.T_prime)  # derived from rated_force
    assert example.requirements.min_stiffness == pytest.approx(0.45 / DEG)
    assert example.torsion_bar.shear_modulus == 75.4e9


def test_torsional_min_stiffness_is_divided_by_the_reel_radius(tmp_path):
    p = load_problem(
        write_problem(tmp_path, example_text(**{"requirements.min_stiffness": 'min_stiffness = "0.2 N*m/deg"'}))
    )
    assert p.requirements.min_stiffness == pytest.approx(0.2 / DEG / 0.1)


def test_bare_numbers_are_si(tmp_path):
    p = load_problem(
        write_problem(
            tmp_path, example_text(**{"design.e": "e = 0.1", "requirements.stroke": "stroke = 0.2617993877991494"})
        )
    )
    assert p.design.e == 0.1 and p.requirements.stroke == pytest.approx(15 * DEG)


def test_t_prime_follows_from_geometry(tmp_path):
    p = load_problem(write_problem(tmp_path, example_text(**{"design.T_prime": None})))
    assert p.design.T_prime == pytest.approx(75.4e9 * math.pi * 9.4e-3**4 / (32 * 0.4))


def test_solution_style_json_is_a_valid_input(tmp_path, example):
    import tomllib

    data = tomllib.loads(EXAMPLE.read_text())
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    assert load_problem(path).design == example.design


BAD = {
    "unknown_key": ({"requirements.stroke": 'strok = "15 deg"'}, "requirements.strok", "did you mean 'stroke'"),
    "missing_required": ({"requirements.rated_force": None}, "requirements.rated_force", "required"),
    "wrong_dimension": ({"design.e": 'e = "100 N"'}, "design.e", "length"),
    "zero_length": ({"design.r": 'r = "0 mm"'}, "design.r", "positive"),
    "negative_length": ({"envelope.reel_radius": 'reel_radius = "-100 mm"'}, "envelope.reel_radius", "positive"),
    "e_not_above_r": ({"design.r": 'r = "100 mm"'}, "design.e", "e > r"),
    "springs_in_tension": ({"design.l_st": 'l_st = "99.5 mm"'}, "design.l_st", "tension"),
    "odd_count_with_offset": (
        {"springs.count": "count = 7", "design.L_tor": 'L_tor = "400 mm"\nphi = "10 deg"'},
        "design.phi",
        "even",
    ),
    "unknown_unit": ({"design.k": 'k = "18 Nerds/mm"'}, "design.k", "pint"),
    "stiffness_not_per_angle": (
        {"requirements.min_stiffness": 'min_stiffness = "0.45 N"'},
        "requirements.min_stiffness",
        "per angle",
    ),
    "bad_name": ({"problem.name": 'name = "my problem!"'}, "problem.name", "letters"),
    "unknown_material": ({"torsion_bar.material": 'material = "unobtainium"'}, "torsion_bar.material", "one of"),
    "string_for_count": ({"springs.count": 'count = "8"'}, "springs.count", "whole number"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_gives_one_line_and_exit_2(case, tmp_path, capsys):
    changes, key, words = BAD[case]
    path = write_problem(tmp_path, example_text(**dict(changes)))
    code = main(["evaluate", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and key in err and words in err, err
    assert "Traceback" not in err


def test_unknown_section_suggests(tmp_path, capsys):
    path = write_problem(tmp_path, example_text() + "\n[requirments]\n")
    assert main(["evaluate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "[requirments]" in err and "did you mean 'requirements'" in err


def test_missing_file(tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert "nope.toml" in err and "no such file" in err


def test_toml_syntax_error_names_the_line(tmp_path, capsys):
    text = example_text().replace('stroke = "15 deg"', 'stroke = "15 deg')
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("stroke ="))
    path = write_problem(tmp_path, text)
    assert main(["evaluate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"line {line}" in err and "TOML" in err


def test_no_traceback_in_a_real_process(tmp_path):
    path = write_problem(tmp_path, example_text(**{"design.e": 'e = "100 N"'}))
    proc = run_cli("evaluate", path, "--json", cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "design.e" in proc.stderr
    err = json.loads(proc.stdout)["error"]  # --json: one object, also on failure
    assert err["exit_code"] == 2 and err["key"] == "design.e" and err["file"] == str(path)


# -- each default once: the schema's (issue 16, item 5) ----------------------------------------------


#: Each section dataclass and the schema table its defaults come from.
def _sections():
    from synth.problem import sections as s

    return [
        (s.Requirements, "requirements"),
        (s.Envelope, "envelope"),
        (s.SpringSpec, "springs"),
        (s.Objective, "objective"),
        (s.SolverOptions, "solver"),
        (s.Tolerances, "tolerances"),
        (s.Dynamics, "dynamics"),
        (s.ControllerSpec, "controller"),
        (s.IdentifiedPlant, "plant"),
        (s.Verification, "verification"),
        (s.SweepSpec, "sweep"),
        (s.Scenario, "scenarios"),
    ]


def _schema(section) -> dict:
    from synth.problem.schema import SCENARIO_KEYS, SECTIONS

    return SCENARIO_KEYS if section == "scenarios" else SECTIONS[section]


def _schema_default(section, key):
    value = _schema(section)[key].default
    return tuple(value) if isinstance(value, list) else value


def test_the_section_dataclasses_default_to_the_schema():
    import dataclasses

    checked = 0
    for cls, section in _sections():
        for f in dataclasses.fields(cls):
            if f.default is dataclasses.MISSING or f.name not in _schema(section):  # (objective weights: a table)
                continue
            assert f.default == _schema_default(section, f.name), f"{cls.__name__}.{f.name}"
            checked += 1
    assert checked > 80


def _minimal_tables() -> dict:
    """The example problem with only the required keys, and one bare scenario of each kind."""
    import tomllib

    from synth.problem.schema import SCENARIO_KINDS, SECTIONS

    data = tomllib.loads(EXAMPLE.read_text())
    out = {
        s: {k: v for k, v in data[s].items() if SECTIONS[s][k].required}
        for s in ("problem", "requirements", "envelope", "springs", "dynamics")
    }
    out["torsion_bar"] = {"material": "liu2018"}
    out["design"] = data["design"]
    out["dynamics"]["J1"] = data["dynamics"]["J1"]
    out["scenarios"] = [{"name": kind, "kind": kind} for kind in SCENARIO_KINDS if kind != "motion_csv"]
    return out


def test_a_file_that_leaves_keys_out_reads_the_schema_defaults():
    import dataclasses

    import synth
    from synth.problem.schema import SCENARIO_DURATION, scenario_defaults
    from synth.problem.sections import Scenario

    problem = synth.load(_minimal_tables())
    given = _minimal_tables()
    for cls, section in _sections():
        if section == "scenarios":
            continue
        obj = getattr(problem, section)
        if obj is None:
            continue
        for f in dataclasses.fields(cls):
            if f.name in given.get(section, {}) or f.default is dataclasses.MISSING or f.name not in _schema(section):
                continue
            assert getattr(obj, f.name) == _schema_default(section, f.name), f"{section}.{f.name}"
    assert [sc.kind for sc in problem.scenarios] == [k for k in SCENARIO_DURATION if k != "motion_csv"]
    for sc in problem.scenarios:  # read from a file or built in Python: the same scenario
        assert sc == Scenario(sc.name, sc.kind)
        by_kind = scenario_defaults(sc.kind)
        assert by_kind == {k: getattr(sc, k) for k in by_kind} and sc.duration > 0 and sc.settle >= 0
        for f in dataclasses.fields(Scenario):
            if f.name not in by_kind and f.default is not dataclasses.MISSING and f.name != "setpoint":
                assert getattr(sc, f.name) == _schema_default("scenarios", f.name), f"{sc.name}.{f.name}"


def test_the_scenario_defaults_by_kind():
    from synth.dynamics.simulate import DEFAULT_SCENARIOS
    from synth.problem.schema import scenario_defaults

    assert scenario_defaults("fixed_end") == {"duration": 5.0, "settle": 1.0, "controller": True, "amplitude": None}
    assert scenario_defaults("impulse")["controller"] is False
    assert scenario_defaults("sine_velocity") == {
        "duration": 13.0,
        "settle": 3.0,
        "controller": True,
        "amplitude": 17.3e-3,
    }
    assert scenario_defaults("sine_velocity", frequency=2.0, cycles=4, settle_cycles=2)["duration"] == 3.0
    assert scenario_defaults("step", duration=10.0) == {
        "duration": 10.0,
        "settle": 1.0,
        "controller": True,
        "amplitude": 5e-3,
    }
    assert scenario_defaults("sine_velocity", frequency=0.0)["duration"] is None  # left for the validation
    assert scenario_defaults("nope") == {"duration": None, "settle": None, "controller": None, "amplitude": None}
    fixed, recovery, sine = DEFAULT_SCENARIOS
    assert (fixed.duration, fixed.settle, recovery.duration, recovery.settle, recovery.controller) == (
        5.0,
        1.0,
        5.0,
        0.0,
        False,
    )
    assert (sine.duration, sine.settle, sine.amplitude) == (13.0, 3.0, 17.3e-3)


def test_a_bad_scenario_built_in_python_is_refused_by_the_problem(example):
    import dataclasses

    from synth.errors import ProblemError
    from synth.problem.sections import Scenario

    for bad in (Scenario("x", "sine_velocity", frequency=0.0), Scenario("x", "bogus")):
        with pytest.raises(ProblemError, match="scenarios.x"):
            dataclasses.replace(example, scenarios=(bad,))


def test_eq_44_parts_are_written_once():
    import inspect

    from synth.model.drive import INERTIA_PARTS, input_inertia
    from synth.problem.schema import SECTIONS

    assert INERTIA_PARTS == tuple(inspect.signature(input_inertia).parameters)
    assert set(INERTIA_PARTS) < set(SECTIONS["dynamics"])


def test_the_unit_tables_are_those_of_the_kinds():
    import dataclasses

    from synth.frequency.calibrate import UNITS
    from synth.model.design import Design
    from synth.problem.schema import DESIGN_PARAMETERS, DESIGN_UNITS, HELD_AS, SECTIONS
    from synth.units import KINDS

    assert set(DESIGN_UNITS) == {f.name for f in dataclasses.fields(Design)} - {"more_groups"}
    assert all(DESIGN_UNITS[k] == KINDS[kind].si for k, kind in DESIGN_PARAMETERS.items())
    assert set(HELD_AS.values()) <= set(KINDS)
    assert UNITS["J1"] == KINDS["inertia"].si and UNITS["mu2"] == "N*m*s/rad" and UNITS["coulomb_input"] == "N*m"
    assert "motor_gain" not in UNITS and not set(UNITS) & {"J_motor", "gear_ratio"}
    assert SECTIONS["requirements"]["min_stiffness"].si_unit() == "N/rad"
    assert SECTIONS["solver"]["samples"].si_unit() == "1"
