"""The cam's manufacturing sheet as XLSX and PDF (issue 22): ``synth export`` of the cam LSM writes sheet.xlsx (a
worksheet a table of the sheet, its numbers in engineering units under headers naming them; Profile: cam_profile.csv
itself; Values: sheet.json in SI) and sheet.pdf (the cam's drawing, the sheet, a profile table). Each is read back
(openpyxl, pypdf) and held against the files written beside it: cam_profile.csv as text, sheet.json's numbers with
the units' factors written out here. Text is text: a problem named like a formula stays a string."""

from __future__ import annotations

import copy
import csv
import io
import json
import math
import re

import pytest
from openpyxl import load_workbook

from synth.cli import main
from synth.manufacture.cam.geometry import PROFILE_COLUMNS
from synth.manufacture.writers import Q, Table, flatten
from tests.test_sheets_safe import _assert_text_is_text  # no formula in the XML nor as openpyxl reads it

HOSTILE = "=cmd|'/C calc'!A0"


@pytest.fixture(scope="module")
def files(cam_exported):
    """The shared cam export (:func:`tests.conftest.cam_exported`): its folder, sheet.json, the workbook and the
    stderr of the run."""
    root, _, err = cam_exported
    folder = root / "export"
    return folder, json.loads((folder / "sheet.json").read_text()), load_workbook(folder / "sheet.xlsx"), err


def _csv(folder) -> list:
    with open(folder / "cam_profile.csv", newline="") as f:
        return list(csv.reader(f))


def _pairs(ws) -> dict:
    """A quantity worksheet's rows: quantity -> (value, unit)."""
    return {r[0]: tuple(r[1:]) for r in ws.iter_rows(min_row=2, values_only=True)}


# -- XLSX --------------------------------------------------------------------------------------------------------------
def test_the_xlsx_profile_worksheet_is_cam_profile_csv_to_the_last_digit(files):
    folder, _, wb, _ = files
    text = _csv(folder)
    rows = list(wb["Profile"].iter_rows(values_only=True))
    assert len(rows) == len(text) > 1000 and list(rows[0]) == text[0]
    assert text[0][:3] == ["lobe", "angle_rad", "lift_m"]
    for got, written in zip(rows[1:], text[1:]):
        assert isinstance(got[0], int) and str(got[0]) == written[0]
        # the number as the CSV writes it, digit for digit (openpyxl's own writer would keep 16 of the 17)
        assert [float.__repr__(x) for x in got[1:]] == written[1:], written


def test_the_xlsx_tables_are_the_json_in_engineering_units_under_headers_naming_them(files):
    _, sheet, wb, _ = files
    c = sheet["cam"]
    cam = _pairs(wb["Cam"])
    for label, value, unit in (
        ("base radius R_b", c["base_radius"] * 1e3, "mm"),
        ("half stroke q_H", math.degrees(c["stroke"]), "deg"),
        ("follower rate (the spring's)", c["follower_rate"] / 1e3, "N/mm"),
    ):
        assert cam[label][0] == pytest.approx(value, rel=1e-15) and cam[label][1] == unit, label
    knots = list(wb["Knots"].iter_rows(values_only=True))
    assert knots[0] == ("q (deg)", "lift (mm)")
    assert [r[0] for r in knots[1:]] == pytest.approx([math.degrees(a) for a in c["knots"]["angle"]], rel=1e-15)
    assert [r[1] for r in knots[1:]] == pytest.approx([x * 1e3 for x in c["knots"]["lift"]], rel=1e-15, abs=1e-15)
    ws = wb["Checks"]
    head = [x.value for x in ws[1]]
    assert head[:8] == ["check", "sense", "value", "limit", "margin", "unit", "at (deg)", "result"]
    checks = {r[0]: r for r in ws.iter_rows(min_row=2, values_only=True)}
    assert list(checks) == [x["name"] for x in sheet["checks"]]
    factor = {"m": (1e3, "mm"), "N": (1.0, "N"), "Pa": (1e-6, "MPa"), "rad": (180 / math.pi, "deg")}
    for x in sheet["checks"]:
        row = checks[x["name"]]
        assert row[1] == x["sense"] and row[7] == ("ok" if x["ok"] else "FAIL")
        if x["unit"] in factor and x["value"] is not None:
            f, unit = factor[x["unit"]]
            assert row[2] == pytest.approx(x["value"] * f, rel=1e-15) and row[5] == unit, x["name"]
    for ws in wb.worksheets:  # every header is text
        assert all(isinstance(h.value, str) for h in ws[1]), ws.title
    # Values: every number of sheet.json in SI, to its last digit, with its unit where the cam's keys have one
    values = {r[0]: r[1:] for r in wb["Values"].iter_rows(min_row=2, values_only=True)}
    numbers = [(p, v) for p, v in flatten(sheet) if isinstance(v, (int, float)) and not isinstance(v, bool)]
    assert len(numbers) > 800
    for p, v in numbers:
        assert values[p][0] == v, p
    assert values["cam.base_radius"] == (c["base_radius"], "m")
    assert values["outline.fillets.0.start_angle"][1] == "rad" and values["cam.knots.lift.3"][1] == "m"
    assert values["performance.realised.contact_stress_max"][1] == "Pa"
    assert values["inertia.cam_inertia"][1] == "kg*m^2" and values["follower_assembly.spring_seat"][1] == "m"


def test_a_worksheet_carries_each_columns_unit_in_its_header_or_one_unit_column():
    plain = Table("T", ["q", "lift"], [[Q(0.1, "rad"), Q(0.002, "m")], [Q(None, "rad"), Q(0.0, "m")]])
    headers, rows = plain.cells()
    assert headers == ["q (deg)", "lift (mm)"] and rows[1] == [None, 0.0]
    assert rows[0] == pytest.approx([math.degrees(0.1), 2.0], rel=1e-15)
    assert str(plain.rows[0][1]) == "2 mm" and str(plain.rows[1][0]) == "-"  # the Markdown's cells
    mixed = Table("M", ["metric", "given", "realised", "note"], [["k", Q(1e3, "N/m"), Q(2e3, "N/m"), "x"]])
    mixed.rows.append(["r", Q(0.01, "m"), Q(0.02, "m"), "=y"])
    headers, rows = mixed.cells()
    assert headers == ["metric", "given", "realised", "unit", "note"]  # one unit column for the two of a row's unit
    assert rows == [["k", 1.0, 2.0, "N/mm", "x"], ["r", 10.0, 20.0, "mm", "=y"]]


def test_text_is_never_a_formula_even_a_problem_named_like_one(files):
    from synth.manufacture.cam.pdf import write_pdf  # lazy: matplotlib, for this test only
    from synth.manufacture.cam.xlsx import write_xlsx  # lazy: as above

    folder, sheet, _, _ = files
    hostile = copy.deepcopy(sheet)
    hostile["sheet"]["problem"] = HOSTILE
    hostile["sheet"]["title"] = '+SUM(1,1) =HYPERLINK("http://x","y") $\\frac$ \x07'
    hostile["materials"][0]["source"] = "-2+3 @SUM(A1)"
    hostile["notes"].append("@cmd|' /C calc'!A0")
    text = _csv(folder)
    bare = {name: column for name, column in zip(text[0], PROFILE_COLUMNS, strict=True)}
    # every 20th point of cam_profile.csv's (the guard is the text's; fewer points, a cheaper workbook and PDF)
    profile = [{bare[k]: int(v) if k == "lobe" else float(v) for k, v in zip(text[0], r)} for r in text[1::20]]
    wb = _assert_text_is_text(write_xlsx(hostile, profile))
    head = _pairs(wb["Sheet"])
    assert head["problem"][0] == HOSTILE and head["title"][0].startswith("+SUM(1,1)")
    materials = list(wb["Materials"].iter_rows(min_row=2, values_only=True))
    assert materials[0][-1] == "-2+3 @SUM(A1)"
    assert ("Notes", "@cmd|' /C calc'!A0") in set(wb["Text"].iter_rows(min_row=2, values_only=True))
    pdf = write_pdf(hostile, profile)  # no mathtext of "$\frac$" (it would stop the PDF), the name as it is
    assert pdf.startswith(b"%PDF-") and HOSTILE.encode() in pdf


# -- PDF ---------------------------------------------------------------------------------------------------------------
def test_the_pdf_opens_and_holds_the_drawing_the_parameters_the_checks_and_the_profile(files):
    folder, sheet, _, err = files
    data = (folder / "sheet.pdf").read_bytes()
    assert data.startswith(b"%PDF-") and "findfont" not in err  # no font warning on stderr
    first = dict(zip(_csv(folder)[0], _csv(folder)[1]))
    try:
        import pypdf  # lazy: optional, the test's own reader
    except ImportError:  # matplotlib's output itself: the header, a page object a page
        assert len(re.findall(rb"/Type\s*/Page\b(?!s)", data)) >= 3
        return
    reader = pypdf.PdfReader(io.BytesIO(data))
    assert len(reader.pages) >= 3
    assert "x (mm)" in reader.pages[0].extract_text()  # the drawing's axes
    text = "\n".join(p.extract_text() for p in reader.pages)
    c, spring = sheet["cam"], sheet["follower_spring"]
    for label, value in (  # a row of a table: its label, then its value in engineering units
        ("base radius R_b", f"{c['base_radius'] * 1e3:.5g} mm"),
        ("roller radius r_r", f"{c['roller_radius'] * 1e3:.5g} mm"),
        ("half stroke q_H", f"{math.degrees(c['stroke']):.5g} deg"),
        ("free length L0", f"{spring['free_length'] * 1e3:.5g} mm"),
        ("rate k", f"{spring['rate'] / 1e3:.5g} N/mm"),
        # the profile table's first row: lobe 1, point 1, q, lift, pitch radius, x, in deg and mm from cam_profile.csv
        (
            "1 1",
            f"{math.degrees(float(first['angle_rad'])):.4f} "
            + " ".join(f"{float(first[k]) * 1e3:.4f}" for k in ("lift_m", "pitch_radius_m", "cam_x_m")),
        ),
    ):
        pattern = r"\s+".join(re.escape(x) for x in label.split() + value.split())
        assert re.search(pattern, text), (label, value)
    for needle in (
        "Parameter sheet: liu2018_cam (cam LSM)",
        sheet["parts"][2]["description"].split(",")[0],  # the follower spring: d .., D .., n .., L0 ..
        "FATIGUE ([DUTY])",
        "TOLERANCES OF THE BUILT CAM",
        f"as built {sheet['tolerance_analysis']['yield_as_built']:.1%}",
        "PROFILE TABLE",
        *(x["name"] for x in sheet["checks"]),
    ):
        assert needle in text, needle


# -- the command line --------------------------------------------------------------------------------------------------
def test_the_cli_writes_the_cams_xlsx_and_pdf_and_names_only_the_csv_it_does_not(cam_solved, tmp_path, capsys):
    data = json.loads((cam_solved / "solution.json").read_text())
    data["tolerances"] = {"samples": 200}  # cheap: the sheets, not the yield, are tested here
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(data))
    code = main(["export", str(path), "--out", str(tmp_path / "out"), "--format", "json,xlsx,pdf,csv"])
    err = capsys.readouterr().err
    assert code in (0, 1)
    names = {p.name for p in (tmp_path / "out" / "export").iterdir()}
    assert {"sheet.json", "sheet.xlsx", "sheet.pdf", "cam_profile.csv"} <= names
    assert not {"sheet.md", "sheet.csv"} & names  # md not asked for; csv not written
    (note,) = [ln for ln in err.splitlines() if "--format" in ln]
    assert "--format csv:" in note and "no sheet.csv yet" in note and "sheet.pdf" not in note.split("(")[0]
    assert "findfont" not in err
