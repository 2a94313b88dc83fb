"""`synth evaluate`: JSON contract, checks, exit codes, files written."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from synth.cli import main
from synth.evaluation import evaluate
from synth.model import lsm
from tests.conftest import EXAMPLE, example_text, write_problem

DEG = math.pi / 180

CONTRACT = {
    "design": {"T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi", "n_springs", "R"},
    "metrics": {
        "max_force_error",
        "max_force_error_window",
        "stiffness_at_zero",
        "min_stiffness_window",
        "spring_energy_at_zero",
        "spring_energy_max",
        "ideal_spring_energy",
        "max_shear_stress",
        "torsion_bar_rate_from_geometry",
        "spring_force_min",
        "spring_force_max",
    },
    "adjustment": {
        "q_st_for_rated",
        "q_st_for_min",
        "q_st_for_design",
        "l_st_zero_stiffness",
        "l_st_for_min_stiffness",
    },
    "curve": {"q", "force", "force_error", "stiffness", "spring_energy", "torsion_energy", "spring_force"},
}


def test_json_contract_and_files(tmp_path, capsys):
    assert main(["evaluate", str(EXAMPLE), "--json", "--plots", "--out", str(tmp_path / "out")]) == 0
    obj = json.loads(capsys.readouterr().out)  # exactly one JSON object
    assert obj["problem"] == "liu2018_example"
    for section, keys in CONTRACT.items():
        assert keys <= set(obj[section]), section
    assert len(obj["curve"]["q"]) >= 2001
    for check in obj["checks"]:
        assert {"name", "value", "limit", "unit", "ok"} <= set(check)
    for name in ("evaluation.json", "force.png", "energy.png", "force_settings.png", "installed_lengths.png"):
        assert (tmp_path / "out" / "evaluation" / name).stat().st_size > 0
    assert json.loads((tmp_path / "out" / "evaluation" / "evaluation.json").read_text()) == obj


def test_metric_definitions(example):
    ev = evaluate(example)
    m, d, req = ev.metrics, example.design, example.requirements
    assert m["ideal_spring_energy"] == pytest.approx(d.T_prime * req.stroke**2 / 2)
    assert m["max_shear_stress"] == pytest.approx(16 * (1000 * 0.1 + d.T_prime * req.stroke) / (math.pi * d.d**3))
    assert m["spring_energy_at_zero"] == pytest.approx(0.5 * 8 * 18000 * (d.l0 - d.l_st) ** 2)
    assert m["spring_force_max"] == pytest.approx(18000 * (d.l0 - d.l_st))
    fe_end = float(lsm.force_error(d, req.stroke))
    assert m["max_force_error"] == pytest.approx(abs(fe_end), rel=1e-9)  # largest at the ends of the stroke


@pytest.fixture(scope="module")
def offset_optimum():
    """The split-offset optimum: its largest force error lies inside the stroke (about -6.8 deg), not at an end."""
    from synth.optimise import solve
    from synth.problem import load_problem
    from tests.conftest import PROBLEMS, without_loop

    p = without_loop(load_problem(PROBLEMS / "liu2018_phi.toml"))  # with the loop the peak is at the stroke's end
    return p, solve(p).design


def test_maxima_converge_with_grid_refinement(offset_optimum):
    """The sampled maximum of |FE| converges to the true one at the rate of the sampling theorem for a
    smooth peak: true - sampled <= |FE''(q*)| h^2 / 8 with h the grid step, and never overshoots."""
    p, d = offset_optimum
    q = np.linspace(-p.requirements.stroke, p.requirements.stroke, 200001)
    fe = np.abs(lsm.curves(d, q)["force_error"])
    peak = q[np.argmax(fe)]
    assert 0.2 * p.requirements.stroke < abs(peak) < 0.8 * p.requirements.stroke  # an interior maximum
    curvature = abs((lsm.stiffness(d, peak + 1e-5) - lsm.stiffness(d, peak - 1e-5)) / 2e-5)
    true = fe.max()
    errors = []
    for n in (11, 21, 41, 81, 161, 321):
        h = 2 * p.requirements.stroke / (n - 1)
        err = true - evaluate(p, d, points=n).metrics["max_force_error"]
        assert -1e-9 <= err <= 1.01 * curvature * h**2 / 8, n
        errors.append(err)
    assert all(b <= a + 1e-12 for a, b in zip(errors, errors[1:]))  # nested grids: never worse
    assert errors[0] > 1e-3  # the coarse grid does miss the peak: the test can tell


def test_adjustment_settings(example):
    ev = evaluate(example)
    a, d = ev.adjustment, example.design
    assert a["l_st_zero_stiffness"] == pytest.approx(lsm.zero_stiffness_installed_length(d), rel=1e-9)
    assert a["l_st_for_min_stiffness"] == pytest.approx(d.l_st, abs=1e-7)
    assert a["q_st_for_design"] == pytest.approx(2 * a["q_st_for_rated"])


def test_installed_length_for_stiffness_meets_the_bound_with_offset(example):
    d = example.design.replace(phi=15 * DEG)
    q = np.linspace(-5 * DEG, 5 * DEG, 201)
    l_st = lsm.installed_length_for_stiffness(d, q, 0.45 / DEG)
    k = lsm.stiffness(d.replace(l_st=l_st), q)
    assert k.min() == pytest.approx(0.45 / DEG, rel=1e-9)


def test_a_failed_check_exits_1_and_still_writes(tmp_path, capsys):
    path = write_problem(
        tmp_path,
        example_text(**{"requirements.min_stiffness": 'min_stiffness = "0.45 N/deg"\nmax_force_error = "30 N"'}),
    )
    code = main(["evaluate", str(path), "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code == 1 and "FAILED: max_force_error" in out
    assert (tmp_path / "o" / "evaluation" / "evaluation.json").exists()


def test_user_folder_is_not_overwritten(tmp_path, capsys):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    assert main(["evaluate", str(EXAMPLE), "--out", str(user)]) == 2
    assert "--force" in capsys.readouterr().err
    assert sorted(p.name for p in user.iterdir()) == ["notes.txt"]
