"""The Python API: problems from files, text and dicts, validated on construction; results for notebooks."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib

import pytest

import synth
import synth.examples
from synth.errors import ProblemError
from synth.io import atomic_write_json
from synth.optimise.files import solution_file
from tests.conftest import EXAMPLE, PROBLEMS, write_problem

DEG = math.pi / 180


@pytest.fixture(scope="module")
def paper():
    return synth.load(PROBLEMS / "liu2018.toml")


def test_longer_torsion_bar_from_python_writes_a_solution_that_says_so(paper, tmp_path):
    longer = paper.with_values({"envelope.torsion_bar_length_max": "450 mm"})
    assert longer.envelope.torsion_bar_length_max == pytest.approx(0.45)
    s = synth.solve(longer)
    assert s.status == "optimal"
    assert s.evaluation.metrics["max_force_error"] == pytest.approx(32.2, abs=0.05)
    path = atomic_write_json(tmp_path / "solution.json", solution_file(longer, s))
    data = json.loads(path.read_text())
    assert synth.units.to_si(data["envelope"]["torsion_bar_length_max"], "length") == pytest.approx(0.45)
    again = synth.evaluate(synth.load(path))
    assert again.passed, again.report()
    assert again.metrics["max_force_error"] == pytest.approx(s.evaluation.metrics["max_force_error"], rel=1e-9)


def test_replace_validates_and_keeps_nothing_stale(paper):
    env = dataclasses.replace(paper.envelope, torsion_bar_length_max=0.45)
    longer = paper.replace(envelope=env)
    assert longer.to_dict()["envelope"]["torsion_bar_length_max"] == "0.45 m"
    with pytest.raises(ProblemError) as err:
        paper.replace(envelope=dataclasses.replace(paper.envelope, e_max=-0.1))
    assert "envelope.e_max" in str(err.value) and "positive" in str(err.value)
    with pytest.raises(ProblemError, match="envelope.reel_radius"):
        paper.replace(envelope=dataclasses.replace(paper.envelope, reel_radius=float("nan")))


def test_a_changed_reel_radius_reaches_the_design(example):
    other = example.replace(envelope=dataclasses.replace(example.envelope, reel_radius=0.12))
    assert other.design.R == 0.12


@pytest.mark.parametrize("name", synth.examples.names())
def test_to_dict_reads_back_to_the_same_problem(name):
    p = synth.load(PROBLEMS / f"{name}.toml")
    again = synth.load(p.to_dict())
    for f in dataclasses.fields(p):
        if f.name == "base":  # a cam problem's shared sections: a Problem of its own path
            assert dataclasses.replace(again.base, path=p.base.path) == p.base
        elif f.name not in ("path", "design_given"):
            assert getattr(again, f.name) == getattr(p, f.name), f.name


def test_load_accepts_a_path_text_and_a_dict(example):
    text = EXAMPLE.read_text()
    from_text = synth.load(text)
    from_dict = synth.load(tomllib.loads(text))
    assert from_text.design == from_dict.design == example.design
    assert from_dict.path == "<dict>"


def test_a_dict_with_a_bad_key_gives_the_same_error_as_the_file(tmp_path, capsys):
    data = tomllib.loads(EXAMPLE.read_text())
    data["requirements"]["strok"] = data["requirements"].pop("stroke")
    with pytest.raises(ProblemError) as from_dict:
        synth.load(data)
    text = EXAMPLE.read_text().replace('stroke = "15 deg"', 'strok = "15 deg"')
    path = write_problem(tmp_path, text)
    with pytest.raises(ProblemError) as from_file:
        synth.load(path)
    for attr in ("key", "expected", "found"):
        assert getattr(from_dict.value, attr) == getattr(from_file.value, attr)
    assert str(from_dict.value).count("\n") == 0
    assert str(from_dict.value).startswith("<dict>: requirements.strok: expected")
    from synth.cli import main

    assert main(["evaluate", str(path)]) == 2
    assert capsys.readouterr().err.strip().endswith(str(from_file.value))


def test_results_have_short_reprs_frames_and_figures(example):
    ev = synth.evaluate(example)
    assert repr(ev).startswith("<Evaluation liu2018_example: passed;") and len(repr(ev)) < 200
    curves = ev.to_pandas()
    assert len(curves) == 2001 and {"force", "force_error", "stiffness"} <= set(curves.columns)
    checks = ev.to_pandas("checks")
    assert checks.loc["shear_stress", "limit"] == pytest.approx(845e6)
    figs = ev.plot()
    assert {"force.png", "energy.png"} <= set(figs) and all(hasattr(f, "savefig") for f in figs.values())
    import matplotlib.pyplot as plt

    for f in figs.values():
        plt.close(f)


def test_public_api_is_exported():
    for name in (
        "load",
        "evaluate",
        "solve",
        "simulate",
        "verify",
        "tune",
        "identify",
        "Problem",
        "Check",
        "Requirement",
        "Registry",
    ):
        assert name in synth.__all__ and getattr(synth, name) is not None
