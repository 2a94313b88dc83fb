"""The cam LSM through the command line and the API (issue 22): liu2018's requirements with the cam, the
closed-form profile's exported table by virtual work, and the failures that name the requirement and angle."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import synth
from synth.cli import main
from synth.errors import ProblemError
from tests.conftest import PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"
DEG = math.pi / 180


@pytest.fixture(scope="module")
def as_shipped():
    return synth.solve(CAM)


def _profile(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    # the header names each column with its SI unit (angle_rad, pitch_radius_m; the lobe a count): the bare names
    units = {"lobe": "", "angle": "rad", "cam_angle": "rad"}
    bare = {k: k if k == "lobe" else k.rpartition("_")[0] for k in rows[0]}
    assert all(k == "lobe" or k.rpartition("_")[2] == units.get(b, "m") for k, b in bare.items()), list(rows[0])
    return {bare[k]: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _force_by_virtual_work(table, cam: dict, bar: dict, R: float) -> np.ndarray:
    """F(q) = dV/dq / R from the profile table alone: V = T'(q + q_st)^2 / 2 + N k_f x^2 / 2, x = c0 + the
    roller centre's distance from the base circle (second-order differences)."""
    q = table["angle"]
    x = cam["follower_preload"] + table["pitch_radius"] - cam["base_radius"] - cam["roller_radius"]
    v = 0.5 * bar["T_prime"] * (q + bar["q_st"]) ** 2 + 0.5 * cam["followers"] * cam["follower_rate"] * x * x
    return np.gradient(v, q, edge_order=2) / R


def test_liu2018s_file_with_the_cam_in_place_of_the_springs_solves(as_shipped, tmp_path):
    s = as_shipped
    assert s.status == "optimal" and all(c.passed for c in s.checks)
    m = s.metrics
    # the stiffness bound alone forces |FE| >= 0.45 N/deg x 5 deg at the window's edge; the cam comes close
    assert 0.45 * 5 <= m["max_force_error"] <= 2.8
    assert m["max_force_error"] < 3.01  # the two spring groups' (liu2018_groups.toml)
    # liu2018.toml as it stands, [springs] removed and [mechanism] kind = "cam" added
    text = (PROBLEMS / "liu2018.toml").read_text()
    a, b = text.index("[springs]"), text.index("[variables]")
    p = synth.load(write_problem(tmp_path, '[mechanism]\nkind = "cam"\n\n' + text[:a] + text[b:]))
    assert p.unused == ("l0",)
    assert synth.solve(p).metrics["max_force_error"] == pytest.approx(m["max_force_error"], rel=1e-9)


def test_without_the_stiffness_bound_the_cam_is_within_1_n_at_twice_the_ideal_energy(tmp_path):
    text = CAM.read_text().replace('min_stiffness = "0.45 N/deg"', 'min_stiffness = "0.0001 N/deg"')
    text = text.replace('spring_energy_max = "38.0152 J"', 'spring_energy_max = "9.9 J"')  # 2 x 4.95 J
    s = synth.solve(write_problem(tmp_path, text))
    assert s.status == "optimal" and all(c.passed for c in s.checks)
    m = s.metrics
    assert m["max_force_error"] <= 1.0 and m["energy_ratio"] <= 2.0 + 1e-6
    assert m["pressure_angle_max"] <= 30 * DEG
    # the force by virtual work from the exported profile table agrees with the model's
    out = tmp_path / "out"
    assert main(["evaluate", str(_solution(s, tmp_path)), "--out", str(out)]) == 0
    table = _profile(out / "evaluation" / "cam_profile.csv")
    obj = json.loads((out / "evaluation" / "evaluation.json").read_text())
    f = _force_by_virtual_work(table, obj["cam"], obj["design"], 0.1)
    assert np.max(np.abs(f - 500)) == pytest.approx(m["max_force_error"], abs=0.02)


def _solution(solution, tmp_path):
    from synth.optimise.cam import solution_file

    path = tmp_path / "solution.json"
    path.write_text(json.dumps(solution_file(solution.problem, solution)))
    return path


def _closed(tmp_path, **cam):
    """liu2018_cam.toml with a design of the closed-form profile: two followers of 200 N/mm at twice the ideal
    energy, T' = 144 N*m/rad; ``cam``: [cam] keys changed (TOML values)."""
    x_h = 15 * DEG * math.sqrt(144 / (2 * 2e5))
    keys = {
        "base_radius": '"50 mm"',
        "roller_radius": '"10 mm"',
        "follower_rate": '"200 N/mm"',
        "follower_preload": f'"{x_h!r} m"',
        "profile": '"closed_form"',
        **cam,
    }
    text = CAM.read_text()
    for k in cam:
        text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(f"{k} ="))
    lines = "".join(f"{k} = {v}\n" for k, v in keys.items())
    text = text.replace("[cam]\n", "[cam]\n" + lines, 1).replace(
        "[problem]", '[design]\nT_prime = "144 N*m/rad"\n\n[problem]', 1
    )
    return write_problem(tmp_path, text, f"closed{len(cam)}{abs(hash(str(cam))) % 1000}.toml")


def test_the_closed_form_profile_exported_reproduces_t_prime_q_exactly(tmp_path):
    path = _closed(tmp_path)
    out = tmp_path / "out"
    main(["evaluate", str(path), "--out", str(out)])
    table = _profile(out / "evaluation" / "cam_profile.csv")
    obj = json.loads((out / "evaluation" / "evaluation.json").read_text())
    f = _force_by_virtual_work(table, obj["cam"], obj["design"], 0.1)
    rated = 144 * obj["design"]["q_st"] / 0.1
    assert np.max(np.abs(f - rated)) < 1e-9 * rated


def test_an_undercut_or_an_overloaded_contact_fails_naming_the_requirement_and_angle(tmp_path, capsys):
    under = synth.evaluate(_closed(tmp_path, roller_radius='"45 mm"'))
    check = next(c for c in under.checks if c.name == "cam_undercut")
    assert not check.passed and check.at is not None and "cam_undercut" in check.describe()
    narrow = synth.evaluate(_closed(tmp_path, roller_width='"0.2 mm"'))
    check = next(c for c in narrow.checks if c.name == "contact_stress")
    assert not check.passed and abs(check.at) <= 15 * DEG + 1e-12
    assert main(["evaluate", str(_closed(tmp_path, roller_width='"0.2 mm"'))]) == 1
    assert "contact_stress" in capsys.readouterr().out


@pytest.mark.parametrize(
    "line, key",
    [
        ("followers = 1", "cam.followers"),
        ("followers = -2", "cam.followers"),
        ("profile_points = 3", "cam.profile_points"),
        ("profile_points = 100000", "cam.profile_points"),
        ('pressure_angle_max = "2 rad"', "cam.pressure_angle_max"),
        ('min_radius = "-3 mm"', "cam.min_radius"),
        ('roller_width = "0 mm"', "cam.roller_width"),
    ],
)
def test_cam_keys_out_of_range_are_one_line_errors(tmp_path, line, key):
    text = CAM.read_text()
    name = line.split(" =")[0]
    text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(f"{name} ="))
    with pytest.raises(ProblemError) as err:
        synth.load(write_problem(tmp_path, text.replace("[cam]\n", f"[cam]\n{line}\n", 1)))
    assert err.value.key == key


def test_rollers_that_overlap_their_neighbours_fail(tmp_path):
    ev = synth.evaluate(_closed(tmp_path, followers="10", roller_radius='"25 mm"', base_radius='"20 mm"'))
    check = next(c for c in ev.checks if c.name == "roller_clearance")
    # by hand: centres 2 rho sin(18 deg) apart on the pitch circle at the stroke's end (rho = R_b + r_r there)
    assert check.value == pytest.approx(2 * 0.045 * math.sin(math.pi / 10) - 0.05, rel=1e-9)
    assert not check.passed


def test_a_misspelt_mechanism_kind_is_named_as_such(tmp_path):
    with pytest.raises(ProblemError) as err:
        synth.load(write_problem(tmp_path, CAM.read_text().replace('kind = "cam"', 'kind = "Cam"')))
    assert err.value.key == "mechanism.kind" and "cam" in str(err.value)
