"""What the fifth review round of the cam (issue 22) found and what now holds: a frictionless solve says it is
frictionless, a bare number for a cam length is refused before it makes a 12 m roller, the cam's workbook holds
its numbers as numbers, a limit that is not given reads "none", and a misspelt [cam] is named."""

from __future__ import annotations

import contextlib
import io
import math

import pytest
from openpyxl import load_workbook

from synth.checks import Check
from synth.cli import main
from synth.manufacture.writers import _PLAIN_NUMBER
from tests.conftest import PROBLEMS, write_problem

CAM = PROBLEMS / "liu2018_cam.toml"


def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def test_a_frictionless_solve_says_so_and_not_that_friction_was_found_zero(cam_solved):
    report = (cam_solved / "report.md").read_text()
    assert 'frictionless (cam.friction = "none", the default)' in report
    assert "built (the rollers' and guides' friction of [cam])" not in report


@pytest.mark.parametrize(
    "key, line", [("roller_width", 'roller_width = "12 mm"'), ("min_radius", 'min_radius = "3 mm"')]
)
def test_a_bare_number_for_a_cam_length_is_refused_naming_the_unit(tmp_path, key, line):
    text = CAM.read_text()
    assert line in text
    bare = line.split("=")[0] + "= " + line.split('"')[1].split()[0]  # 12 mm -> 12 (metres)
    path = write_problem(tmp_path, text.replace(line, bare), "bare.toml")
    code, out, err = _run(["solve", path, "--out", tmp_path / "out"])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert f"cam.{key}" in err and "at most envelope.e_max = 100 mm" in err and "a bare number is in m" in err
    assert f"found {float(line.split(chr(34))[1].split()[0]) * 1000:g} mm" in err


def test_the_cam_workbook_holds_no_number_as_text(cam_exported):
    root, _, _ = cam_exported
    wb = load_workbook(root / "export" / "sheet.xlsx")
    as_text = [
        (ws.title, cell.coordinate, cell.value)
        for ws in wb.worksheets
        if ws.title not in ("Sheet", "Text")
        for row in ws.iter_rows()
        for cell in row
        if isinstance(cell.value, str)
        and _PLAIN_NUMBER.fullmatch(cell.value.strip())
        # a unit is text: "1", the unit of a ratio (the Values' SI unit column, and sheet.json's "unit" entries)
        and not (ws.title == "Values" and (cell.column == 3 or str(ws.cell(cell.row, 1).value).endswith(".unit")))
    ]
    assert not as_text, as_text[:10]
    numbers = [c.value for ws in wb.worksheets for row in ws.iter_rows() for c in row if isinstance(c.value, float)]
    assert len(numbers) > 1000  # the profile, the tables and the values


def test_a_limit_not_given_reads_none_and_round_off_on_a_zero_limit_reads_zero():
    free = Check("follower_envelope", 0.14266, math.inf, "<=", "m", "", "no housing given")
    assert free.cells()[2:4] == ["none", "-"] and free.passed
    touching = Check("outline_clearance", -9.541e-18, 0.0, ">=", "m", "", "contact", tolerance=1e-9)
    assert touching.active and touching.cells()[1] == "0 mm"
    cutting = Check("outline_clearance", -1e-6, 0.0, ">=", "m", "", "contact", tolerance=1e-9)
    assert not cutting.passed and cutting.cells()[1].startswith("-0.001")


def test_a_misspelt_cam_section_is_named(tmp_path):
    path = write_problem(tmp_path, CAM.read_text().replace("[cam]\n", "[cams]\n", 1), "cams.toml")
    code, _, err = _run(["solve", path, "--out", tmp_path / "out"])
    assert code == 2 and "did you mean 'cam'?" in err and len(err.strip().splitlines()) == 1


def test_a_run_past_the_cam_s_lobes_fails_verify_naming_it(cam_solved, tmp_path):
    """A scenario whose |q| leaves +-q_H ran on a surface the built cam has not (its rollers meet the end stops): verify
    fails it (within_lobes:<scenario>), whatever [verification] limits says; the same design within them passes it."""
    import json

    data = json.loads((cam_solved / "solution.json").read_text())
    data["scenarios"] = [
        {"name": "far", "kind": "fixed_end", "duration": "1 s", "initial_q": "20 deg"},
        {"name": "near", "kind": "fixed_end", "duration": "1 s", "initial_q": "2 deg"},
    ]
    data["verification"].pop("peak_q_max", None)
    path = tmp_path / "lobes.json"
    path.write_text(json.dumps(data))
    code, out, err = _run(["verify", path, "--out", tmp_path / "v", "--json", "--no-plots"])
    checks = {c["name"]: c for c in json.loads(out)["requirements"]}
    assert code == 1 and "within_lobes:far" in err
    far, near = checks["within_lobes:far"], checks["within_lobes:near"]
    assert not far["ok"] and far["limit"] == pytest.approx(15 * math.pi / 180) and far["value"] >= far["limit"]
    assert near["ok"] and near["value"] < 3 * math.pi / 180


def test_an_infeasible_cam_solve_suggests_a_verified_change(tmp_path):
    """The built-friction cam cannot hold the fixed end at 0.5 N (H(0) above it): solve exits 3 and suggests the
    least steady-state allowance that solves, verified by a solve; the test's own solve with that value is optimal
    and its H(0) is within it, one limit below it (0.5 N) is not."""
    import json

    import synth

    text = CAM.read_text().replace('# friction = "built"', 'friction = "built"')
    for old, new in (("profile_points = 9", "profile_points = 5"), ("multistart = 8", "multistart = 2")):
        text = text.replace(old, new)
    text = text.replace("samples = 31 ", "samples = 11 ")
    path = write_problem(tmp_path, text, "built.toml")
    code, out, err = _run(["solve", path, "--out", tmp_path / "out", "--json", "--no-plots"])
    obj = json.loads(out)
    assert code == 3 and obj["conflicts"][0]["name"] == "hysteresis_fixed_end"
    (s,) = obj["suggestions"]
    assert s["key"] == "verification.steady_state_error_max" and s["verified"]["status"] == "optimal"
    assert f'try verification.steady_state_error_max = "{s["value"]}"' in err and len(err.strip().splitlines()) == 1
    allowance = float(s["value"].split()[0])
    assert 0.5 < allowance <= 0.5 + 1.5 * obj["conflicts"][0]["violation"] + 0.01
    again = synth.solve(synth.load(path).with_values({s["key"]: s["value"]}))
    h = again.check("hysteresis_fixed_end")
    assert again.status == "optimal" and h.passed and h.limit == pytest.approx(allowance) and h.value > 0.5
    code, _, _ = _run(["solve", path, "--out", tmp_path / "out2", "--no-suggestions", "--quiet", "--no-plots"])
    assert code == 3


def test_sheet_text_keeps_no_control_character_and_no_tag():
    """A title or note with a bell and an HTML tag is text in sheet.md (the hostile review's \\x07 and <script>)."""
    from synth.manufacture.writers import md_cell, md_line

    line = md_line("bell\x07 <script>alert(1)</script>\nnext\tline F <= 3 <!-- x")
    assert "\x07" not in line and "<script" not in line and "</script" not in line and "<!--" not in line
    assert "&lt;script>" in line and "F <= 3" in line and "\n" not in line and "\t" not in line
    assert md_cell("a|b <img src=x>\x1b") == "a\\|b &lt;img src=x>\ufffd"
