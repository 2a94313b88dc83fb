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

import synth
from synth.cli import main
from tests.conftest import PROBLEMS

CAM = PROBLEMS / "liu2018_cam.toml"


@pytest.fixture(scope="module")
def exported(cam_exported):
    """liu2018_cam solved once and its solution.json exported through the command line (the shared
    :func:`tests.conftest.cam_exported`): (folder, exit code)."""
    root, code, _ = cam_exported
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


def test_the_export_writes_the_drawing_the_table_and_the_sheets_every_check_passing(exported):
    root, code = exported
    names = {p.name for p in (root / "export").iterdir()}
    assert {"cam.dxf", "cam_profile.csv", "sheet.json", "sheet.md", "buildable.json"} <= names
    sheet = _sheet(root)
    assert sheet["verdict"]["nominal_checks_passed"] and all(c["ok"] for c in sheet["checks"])
    # exit 1 on the tolerances' yield alone (tests/test_cam_built.py): the built units miss the design's window
    assert code == 1 and not sheet["verdict"]["yield_passed"] and sheet["verdict"]["failed_checks"] == []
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
    lobes, per = int(t["lobe"].max()), int(np.sum(t["lobe"] == 1))
    assert len(v) == lobes * (per + 2)  # each lobe's points, then its end fillet's end and the dwell arc's end
    on_lobes = v.reshape(lobes, per + 2, 3)[:, :per].reshape(-1, 3)
    gap = np.hypot(on_lobes[:, 0] - t["cam_x"] * 1e3, on_lobes[:, 1] - t["cam_y"] * 1e3)
    assert gap.max() < 0.01
    # the table's points are the cam surface: a roller's radius from the pitch points, at their own radius
    sheet = _sheet(root)
    r_r, r_b = sheet["cam"]["roller_radius"], sheet["cam"]["base_radius"]
    assert np.allclose(np.hypot(t["pitch_x"] - t["cam_x"], t["pitch_y"] - t["cam_y"]), r_r, rtol=0, atol=1e-9)
    assert np.allclose(np.hypot(t["cam_x"], t["cam_y"]), t["cam_radius"], rtol=0, atol=1e-12)
    # the arcs (bulges): per join the end fillet, the dwell arc, the next lobe's start fillet; each fillet the
    # roller's circle at the end stop (its centre at R_b + r_r: the lift is 0 there), each dwell arc the base circle
    arcs = []
    for i in np.flatnonzero(v[:, 2] != 0):
        a, b, bulge = v[i, :2], v[(i + 1) % len(v), :2], v[i, 2]
        chord = b - a
        c = np.linalg.norm(chord)
        radius = c * (1 + bulge**2) / (4 * abs(bulge))
        sagitta_to_centre = radius - c * abs(bulge) / 2  # from the chord's midpoint, to its left for a CCW arc
        centre = (a + b) / 2 + np.array([-chord[1], chord[0]]) / c * sagitta_to_centre * np.sign(bulge)
        arcs.append((np.hypot(*centre), radius, bulge))
    assert len(arcs) == 3 * lobes
    for k in range(lobes):
        (c_end, r_end, b_end), (c_dwell, r_dwell, b_dwell), (c_start, r_start, b_start) = arcs[3 * k : 3 * k + 3]
        assert abs(c_end - (r_b + r_r) * 1e3) < 1e-6 and abs(r_end - r_r * 1e3) < 1e-6 and b_end < 0
        assert abs(c_start - (r_b + r_r) * 1e3) < 1e-6 and abs(r_start - r_r * 1e3) < 1e-6 and b_start < 0
        assert c_dwell < 1e-6 and abs(r_dwell - r_b * 1e3) < 1e-6 and b_dwell > 0
    o = sheet["outline"]
    assert o["radius_min"] == pytest.approx(r_b, abs=1e-12) and o["fillet_radius"] == r_r
    assert o["join_slope_change"] < 1e-6 and o["roller_clearance"] >= -1e-9
    assert {c["name"] for c in sheet["checks"]} >= {"outline_clearance", "outline_fillet_radius"}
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
    # the shortest installed length above L_n = n_t d_max + 1.5 S_a ([duty] is cyclic), S_a = n (0.0015 D^2/d + 0.1 d)
    least = (n + 2) * sp["wire_diameter_max"] + 1.5 * n * (0.0015 * D * D / d + 0.1 * d)
    assert sp["free_length"] - x.max() >= least - 1e-12
    assert sp["free_length"] - x.max() == pytest.approx(sp["installed_length_min"], abs=1e-9)
    # F_max: the lesser of the load at 0.5 R_m (uncorrected) and the force at L_n, never beyond what the spring
    # carries before it goes solid (k (L0 - L_c)); the load window is taken of it, as the realised cam's check
    f_tau = math.pi * d**3 * 0.5 * sp["tensile_strength"] / (8 * D)
    f_n = rate * (sp["free_length"] - least)
    f_max = min(f_tau, f_n)
    assert sp["max_load"] == pytest.approx(f_max, rel=1e-9) and cam["follower_max_load"] == sp["max_load"]
    assert sp["max_load_stress"] == pytest.approx(f_tau, rel=1e-9)
    assert sp["max_load"] < rate * (sp["free_length"] - (n + 2) * d)
    low, high = cam["follower_load_window"]
    assert low * f_max <= force.min() and force.max() <= high * f_max
    checks = {c["name"]: c for c in sheet["checks"]}
    assert checks["follower_load_max"]["limit"] == pytest.approx(high * f_max, rel=1e-9)
    # the shortest free length that holds the window: L_n + x_max / high, rounded up to 0.5 mm
    room = least + x.max() / high
    assert room - 1e-6 <= sp["free_length"] < room + 0.5e-3 + 1e-6


def test_the_follower_assembly_reaches_past_e_max_and_the_sheet_says_what_housing_it_needs(exported):
    root, _ = exported
    sheet = _sheet(root)
    sp, cam, a = sheet["follower_spring"], sheet["cam"], sheet["follower_assembly"]
    problem = synth.load(CAM)
    # by hand: the roller's centre at q = 0, the spring from the roller's outer edge over its installed length,
    # its outer seat's corner at D_e / 2 off the axis; the guide from guide_overhang beyond the centre over its length
    rho0 = cam["base_radius"] + cam["roller_radius"] + cam["knots"]["lift"][0]
    seat = rho0 + cam["roller_radius"] + sp["installed_length_at_zero"]
    corner = math.hypot(seat, (sp["mean_diameter"] + sp["wire_diameter"]) / 2)
    guide = rho0 + problem.cam.guide_overhang + problem.cam.guide_length
    assert a["spring_seat"] == pytest.approx(seat, rel=1e-12) and a["guide_end"] == pytest.approx(guide, rel=1e-12)
    assert a["housing_radius_needed"] == pytest.approx(max(corner, guide), rel=1e-12)
    # the seat is fixed: rho(q) + r_r + L(q) is the same at every angle of the table
    t = _table(root / "export" / "cam_profile.csv")
    x = cam["follower_preload"] + t["pitch_radius"] - cam["base_radius"] - cam["roller_radius"]
    assert np.allclose(t["pitch_radius"] + cam["roller_radius"] + sp["free_length"] - x, seat, rtol=0, atol=1e-12)
    # e_max bounds the rollers only (cam_envelope); the assembly needs more, reported without failing (no housing)
    checks = {c["name"]: c for c in sheet["checks"]}
    envelope = checks["follower_envelope"]
    assert envelope["ok"] and envelope["limit"] is None and envelope["value"] == a["housing_radius_needed"]
    assert a["housing_radius"] is None and a["housing_radius_needed"] > problem.envelope.e_max
    assert checks["cam_envelope"]["value"] <= problem.envelope.e_max
    md = (root / "export" / "sheet.md").read_text()
    assert "## Follower assembly (envelope)" in md and "housing radius needed" in md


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
    data["envelope"]["housing_radius"] = "110 mm"  # beyond e_max, short of the follower assemblies' reach
    path = tmp_path / "narrow.json"
    path.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["export", str(path), "--out", str(tmp_path / "out")]) == 1
    cap = capsys.readouterr()
    assert "contact_stress" in cap.err and "contact_stress" in cap.out
    line = next(ln for ln in cap.err.splitlines() if "contact_stress" in ln)
    assert " at q = " in line and " deg" in line, line  # the requirement and the angle of its worst sample
    sheet = _sheet(tmp_path / "out")
    assert not sheet["verdict"]["passed"] and {"contact_stress", "follower_envelope"} <= set(
        sheet["verdict"]["failed_checks"]
    )
    envelope = next(c for c in sheet["checks"] if c["name"] == "follower_envelope")
    assert envelope["limit"] == pytest.approx(0.11) and envelope["value"] > 0.11
    assert envelope["key"] == "envelope.housing_radius" and "follower_envelope" in cap.out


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
