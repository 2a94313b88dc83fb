"""`synth export` of the cam LSM (issue 22, item 3): the DXF drawing read back by ezdxf against the profile table
(within 0.01 mm), the follower spring against EN 13906-1's closed forms for its own loads, the realised cam's force
law by virtual work from the exported table, and bad input in one line (exit 2). Every comparison reads the
written files back; no synth call enters it."""

from __future__ import annotations

import csv
import json
import math

import ezdxf
import numpy as np
import pytest

from synth.cli import main
from tests.conftest import PROBLEMS

CAM = PROBLEMS / "liu2018_cam.toml"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """liu2018_cam solved once and its solution.json exported through the command line: (folder, exit code)."""
    root = tmp_path_factory.mktemp("cam_export") / "liu2018_cam"
    assert main(["solve", str(CAM), "--out", str(root), "--quiet"]) == 0
    code = main(["export", str(root / "solution.json"), "--out", str(root), "--quiet"])
    return root, code


def _table(path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    # the header names each column with its SI unit (angle_rad, pitch_radius_m; the lobe a count): the bare names
    units = {"lobe": "", "angle": "rad", "cam_angle": "rad"}
    bare = {k: k if k == "lobe" else k.rpartition("_")[0] for k in rows[0]}
    assert all(k == "lobe" or k.rpartition("_")[2] == units.get(b, "m") for k, b in bare.items()), list(rows[0])
    return {bare[k]: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _sheet(root) -> dict:
    return json.loads((root / "export" / "sheet.json").read_text())


def test_the_export_passes_and_writes_the_drawing_the_table_and_the_sheets(exported):
    root, code = exported
    assert code == 0
    names = {p.name for p in (root / "export").iterdir()}
    assert {"cam.dxf", "cam_profile.csv", "sheet.json", "sheet.md", "buildable.json"} <= names
    sheet = _sheet(root)
    assert sheet["verdict"]["passed"] and all(c["ok"] for c in sheet["checks"])
    assert "(check)" in sheet["cam"]["contact_source"]
    md = (root / "export" / "sheet.md").read_text()
    assert "## Follower spring (EN 13906-1)" in md and "(check)" in md


def test_the_dxf_opens_with_ezdxf_and_its_outline_matches_the_profile_table_within_0_01_mm(exported):
    root, _ = exported
    doc = ezdxf.readfile(root / "export" / "cam.dxf")
    assert doc.dxfversion == "AC1024" and doc.header["$INSUNITS"] == 4  # R2010, millimetres
    assert {"CAM_OUTLINE", "BASE_CIRCLE", "ROLLER", "FOLLOWER"} <= {layer.dxf.name for layer in doc.layers}
    msp = doc.modelspace()
    (outline,) = msp.query('LWPOLYLINE[layer=="CAM_OUTLINE"]')
    assert outline.closed
    v = np.array(outline.get_points("xyb"))
    t = _table(root / "export" / "cam_profile.csv")
    assert len(v) == len(t["cam_x"])
    gap = np.hypot(v[:, 0] - t["cam_x"] * 1e3, v[:, 1] - t["cam_y"] * 1e3)
    assert gap.max() < 0.01
    # the table's points are the cam surface: a roller's radius from the pitch points, at their own radius
    sheet = _sheet(root)
    r_r = sheet["cam"]["roller_radius"]
    assert np.allclose(np.hypot(t["pitch_x"] - t["cam_x"], t["pitch_y"] - t["cam_y"]), r_r, rtol=0, atol=1e-9)
    assert np.allclose(np.hypot(t["cam_x"], t["cam_y"]), t["cam_radius"], rtol=0, atol=1e-12)
    # each dwell arc (a bulge on a lobe's last vertex) is a circle about the shaft at the lobe-end radius
    ends = np.flatnonzero(v[:, 2] != 0)
    lobes = int(t["lobe"].max())
    assert len(ends) == lobes
    for i in ends:
        a, b, bulge = v[i, :2], v[(i + 1) % len(v), :2], v[i, 2]
        chord = b - a
        c = np.linalg.norm(chord)
        radius = c * (1 + bulge**2) / (4 * abs(bulge))
        sagitta_to_centre = radius - c * abs(bulge) / 2  # from the chord's midpoint, to its left for a CCW arc
        centre = (a + b) / 2 + np.array([-chord[1], chord[0]]) / c * sagitta_to_centre * np.sign(bulge)
        assert np.hypot(*centre) < 0.01
        assert abs(radius - t["cam_radius"][i] * 1e3) < 0.01 and abs(radius - np.hypot(*b)) < 0.01
    # the rollers at q = 0 sit on the lobes' crests at the pitch radius
    crest = t["pitch_radius"][(t["angle"] == 0) & (t["lobe"] == 1)][0] * 1e3
    rollers = list(msp.query('CIRCLE[layer=="ROLLER"]'))
    assert len(rollers) == lobes
    for circle in rollers:
        centre = circle.dxf.center
        assert abs(circle.dxf.radius - r_r * 1e3) < 0.01 and abs(math.hypot(centre.x, centre.y) - crest) < 0.01


def test_the_follower_spring_meets_en_13906_1_for_its_own_loads(exported):
    root, _ = exported
    sheet = _sheet(root)
    sp, cam = sheet["follower_spring"], sheet["cam"]
    d, D, n, G = sp["wire_diameter"], sp["mean_diameter"], sp["active_coils"], sp["shear_modulus"]
    rate = G * d**4 / (8 * D**3 * n)
    assert rate == pytest.approx(sp["rate"], rel=1e-12) and rate == pytest.approx(cam["follower_rate"], rel=1e-12)
    assert abs(rate / cam["follower_rate_given"] - 1) <= 3 * 0.05e-3 / D  # D rounded to 0.1 mm
    # the loads: the spring's compression x = c0 + the roller centre's lift, over the exported table
    t = _table(root / "export" / "cam_profile.csv")
    x = cam["follower_preload"] + t["pitch_radius"] - cam["base_radius"] - cam["roller_radius"]
    force = rate * x
    w = D / d
    corrected = (w + 0.5) / (w - 0.75) * 8 * D * force.max() / (math.pi * d**3)
    assert corrected == pytest.approx(sp["corrected_stress_max"], rel=1e-6)
    assert corrected <= 0.5 * sp["tensile_strength"]  # EN 13906-1, patented cold-drawn wire, static
    assert 4 <= w <= 12 and n >= 2
    f_max = math.pi * d**3 * 0.5 * sp["tensile_strength"] / (8 * D)
    low, high = cam["follower_load_window"]
    assert low * f_max <= force.min() and force.max() <= high * f_max
    # the shortest installed length above L_n = n_t d_max + 1.5 S_a ([duty] is cyclic), S_a = n (0.0015 D^2/d + 0.1 d)
    least = (n + 2) * sp["wire_diameter_max"] + 1.5 * n * (0.0015 * D * D / d + 0.1 * d)
    assert sp["free_length"] - x.max() >= least - 1e-12
    assert sp["free_length"] - x.max() == pytest.approx(sp["installed_length_min"], abs=1e-9)


def test_the_realised_cam_keeps_k0_and_its_force_law_by_virtual_work_is_the_sheets(exported, tmp_path):
    root, _ = exported
    sheet = _sheet(root)
    cam, bar = sheet["cam"], sheet["design"]
    realised, given = sheet["performance"]["realised"], sheet["performance"]["given"]
    assert realised["stiffness_at_zero"] == pytest.approx(given["stiffness_at_zero"], rel=1e-6)
    assert cam["follower_preload"] != cam["follower_preload_given"]  # re-adjusted for the spring's rate
    # F = dV/dq / R from lobe 1 of the table with the spring's rate and the re-adjusted preload
    t = _table(root / "export" / "cam_profile.csv")
    one = t["lobe"] == 1
    q = t["angle"][one]
    x = cam["follower_preload"] + t["pitch_radius"][one] - cam["base_radius"] - cam["roller_radius"]
    v = 0.5 * bar["T_prime"] * (q + bar["q_st"]) ** 2 + 0.5 * cam["followers"] * cam["follower_rate"] * x * x
    f = np.gradient(v, q, edge_order=2) / bar["R"]
    assert np.max(np.abs(f - 500)) == pytest.approx(realised["max_force_error"], abs=0.02)
    # buildable.json is a problem file of the realised cam: synth evaluate reproduces the sheet's figures
    assert main(["evaluate", str(root / "export" / "buildable.json"), "--out", str(tmp_path), "--quiet"]) == 0
    ev = json.loads((tmp_path / "evaluation" / "evaluation.json").read_text())
    assert ev["metrics"]["max_force_error"] == pytest.approx(realised["max_force_error"], rel=1e-9)


def test_a_check_that_fails_exits_1_naming_it(exported, tmp_path, capsys):
    root, _ = exported
    data = json.loads((root / "solution.json").read_text())
    data["cam"]["roller_width"] = "0.2 mm"  # the Hertz pressure far above the allowable
    path = tmp_path / "narrow.json"
    path.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["export", str(path), "--out", str(tmp_path / "out")]) == 1
    cap = capsys.readouterr()
    assert "contact_stress" in cap.err and "contact_stress" in cap.out
    assert not _sheet(tmp_path / "out")["verdict"]["passed"]


def test_a_cam_problem_without_a_design_or_with_a_catalogue_is_one_line_exit_2(exported, capsys):
    root, _ = exported
    capsys.readouterr()
    assert main(["export", str(CAM)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cam.base_radius" in err and "Traceback" not in err
    solution = root / "solution.json"
    assert main(["export", str(solution), "--catalogue", "springs.csv", "--out", str(root / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--catalogue" in err
