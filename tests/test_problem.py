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
    p = load_problem(write_problem(tmp_path, example_text(**{
        "requirements.min_stiffness": 'min_stiffness = "0.2 N*m/deg"'})))
    assert p.requirements.min_stiffness == pytest.approx(0.2 / DEG / 0.1)


def test_bare_numbers_are_si(tmp_path):
    p = load_problem(write_problem(tmp_path, example_text(**{"design.e": "e = 0.1", "requirements.stroke":
                                                             "stroke = 0.2617993877991494"})))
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
    "odd_count_with_offset": ({"springs.count": "count = 7", "design.L_tor": 'L_tor = "400 mm"\nphi = "10 deg"'},
                              "design.phi", "even"),
    "unknown_unit": ({"design.k": 'k = "18 Nerds/mm"'}, "design.k", "pint"),
    "stiffness_not_per_angle": ({"requirements.min_stiffness": 'min_stiffness = "0.45 N"'},
                                "requirements.min_stiffness", "per angle"),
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
