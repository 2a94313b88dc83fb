"""Parameter sheets write text as text (issue 15, finding 4) and catalogue tolerances are checked (finding 9).

XLSX: no formula cells at all (synth writes none on purpose), every text cell typed as a string; CSV:
text beginning with = + - @ tab CR gets a leading ' (OWASP), numbers stay numbers; Markdown: the
tables keep their columns; PDF: no mathtext. Catalogue: a tolerance <= 0 is refused, none is replaced.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import zipfile

import pytest

from synth.api import export
from synth.cli import main
from synth.errors import ProblemError
from synth.manufacture.pdf import write_pdf
from synth.manufacture.sheet import tolerance_sources
from synth.manufacture.springs import catalogue_spring, designed_spring
from synth.manufacture.stock import read_catalogue
from synth.manufacture.writers import FORMULA_START, flatten, markdown, si_value, write_csv, write_xlsx
from synth.materials import SPRING_WIRES
from synth.problem import load_problem
from tests.conftest import EXAMPLE, PROBLEMS, example_text, write_problem

CATALOGUE = PROBLEMS / "catalogues" / "example_springs.csv"
SHIPPED = ("liu2018", "liu2018_phi", "liu2018_phi_window")  # the shipped problems synth solve can export

TITLE = '=HYPERLINK("http://x","y") | $\\frac$ \x07 a\nb'
SOURCE = "+cmd|' /C calc'!A0 \\| $x"
PREFIXES = ("=", "-", "+", "@")


def _hostile_catalogue(path):
    """The example catalogue with every part and supplier starting with = - + @ (in turn)."""
    lines = CATALOGUE.read_text().splitlines()
    notes = [ln for ln in lines if ln.startswith("#")]
    rows = list(csv.reader(ln for ln in lines if not ln.startswith("#")))
    for i, row in enumerate(rows[1:]):
        row[0] = f"{PREFIXES[i % 4]}cmd|' /C calc'!A0 {row[0]}"
        row[1] = f"{PREFIXES[(i + 1) % 4]}SUM(1+1)*cmd|' /C calc'!A0"
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    path.write_text("\n".join(notes) + "\n" + buf.getvalue())
    return path


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """name -> the export of a shipped problem, written (xlsx, csv) as synth export writes it."""
    tmp = tmp_path_factory.mktemp("shipped")
    out = {}
    for name in SHIPPED:
        assert main(["solve", str(PROBLEMS / f"{name}.toml"), "--out", str(tmp / name), "--quiet", "--no-plots"]) == 0
        out[name] = export(
            tmp / name / "solution.json", formats=("xlsx", "csv"), out=tmp / name / "export", verify=False
        )
    return out


@pytest.fixture(scope="module")
def hostile_export(tmp_path_factory):
    """The example problem with a hostile title and torsion-bar source, exported with a hostile catalogue,
    not written (each test calls its writer)."""
    tmp = tmp_path_factory.mktemp("hostile")
    text = example_text(
        **{
            "problem.title": f"title = {json.dumps(TITLE)}",
            "torsion_bar.material": f'material = "liu2018"\nsource = {json.dumps(SOURCE)}',
        }
    )
    problem = write_problem(tmp, text, "hostile.toml")
    result = export(problem, catalogue=_hostile_catalogue(tmp / "cat.csv"), verify=False, write=False)
    assert result.sheet["sheet"]["title"] == TITLE and result.sheet["torsion_bar"]["source"] == SOURCE
    return result


@pytest.fixture(scope="module")
def hostile(hostile_export):
    return hostile_export.sheet


def _workbook(data: bytes):
    from openpyxl import load_workbook

    return load_workbook(io.BytesIO(data))


def _assert_text_is_text(data: bytes):
    """No formula cell in any worksheet (neither as openpyxl reads it nor in the XML), every str a string."""
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        for name in z.namelist():
            if name.startswith("xl/worksheets/"):
                xml = z.read(name).decode()
                assert "<f>" not in xml and "<f " not in xml, name
    wb = _workbook(data)
    for ws in wb.worksheets:
        for row in ws.iter_rows():
            for c in row:
                assert c.data_type != "f", (ws.title, c.coordinate, c.value)
                if isinstance(c.value, str):
                    assert c.data_type == "s", (ws.title, c.coordinate, c.value)
    return wb


def _senses(wb):
    ws = wb["Checks"]
    col = [c.value for c in ws[1]].index("sense")
    return [(r[col].value, r[col].data_type) for r in ws.iter_rows(min_row=2)]


# -- finding 4: XLSX ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_xlsx_has_no_formula_cells_and_keeps_the_senses(shipped, name):
    result = shipped[name]
    wb = _assert_text_is_text(result.files["xlsx"].read_bytes())
    senses = _senses(wb)
    assert {v for v, _ in senses} >= {"==", "<=", ">="}
    assert all(t == "s" for _, t in senses)
    assert [v for v, _ in senses] == [c["sense"] for c in result.sheet["checks"]]


def test_hostile_text_stays_text_in_xlsx(hostile):
    wb = _assert_text_is_text(write_xlsx(hostile))
    head = {r[0].value: r[1] for r in wb["Sheet"].iter_rows(min_row=2)}
    assert head["title"].value == TITLE.replace("\x07", "\ufffd") and head["title"].data_type == "s"
    tb = {r[0].value: r[1].value for r in wb["Torsion bar"].iter_rows(min_row=2)}
    spring = {r[0].value: r[1].value for r in wb["Spring"].iter_rows(min_row=2)}
    assert tb["source"] == SOURCE
    assert spring["part"] == hostile["spring"]["part"] and spring["part"][0] in PREFIXES
    assert spring["supplier"] == hostile["spring"]["supplier"] and spring["supplier"][0] in PREFIXES
    assert {s for s, _ in _senses(wb)} >= {"<=", ">="}


# -- finding 4: CSV -------------------------------------------------------------------------------
def test_hostile_text_is_neutralised_in_csv_and_numbers_stay_numbers(hostile):
    rows = list(csv.reader(io.StringIO(write_csv(hostile).decode())))
    cells = {r[0]: r for r in rows[1:]}
    sp = hostile["spring"]
    for path, raw in (
        ("sheet.title", TITLE),
        ("torsion_bar.source", SOURCE),
        ("spring.part", sp["part"]),
        ("spring.supplier", sp["supplier"]),
        ("problem.title", TITLE),
    ):
        assert cells[path][1] == "'" + raw and cells[path][3] == "'" + raw, path
    negative = 0
    for path, value in flatten(hostile):
        if path.startswith(("performance.curve", "performance.optimum_curve")):
            continue
        cell = cells[path][1]
        if isinstance(value, str) and not isinstance(si_value(path, value, "")[0], str):
            assert float(cell) == si_value(path, value, "")[0], path  # a problem-file value, as its SI number
        elif isinstance(value, str):
            assert cell == ("'" + value if value.startswith(FORMULA_START) else value), path
            assert not cell.startswith(FORMULA_START), path
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            assert float(cell) == value, path  # the SI number, parseable and exact
            negative += value < 0
    assert negative > 10  # negative numbers are written as numbers, no quote
    # the problem-file values the user wrote in their units are SI in value_si, display units beside
    stiffness = cells["requirements.min_stiffness"]
    assert float(stiffness[1]) == pytest.approx(0.45 * 180 / math.pi) and stiffness[2] == "N/rad"
    assert float(stiffness[3]) == pytest.approx(0.45, rel=1e-12) and stiffness[4] == "N/deg"


# -- finding 4: Markdown and PDF ------------------------------------------------------------------
def _pipes(line: str) -> int:
    """Column separators of a Markdown table row: pipes not escaped by an odd run of backslashes."""
    count, slashes = 0, 0
    for ch in line:
        if ch == "|" and slashes % 2 == 0:
            count += 1
        slashes = slashes + 1 if ch == "\\" else 0
    return count


def test_hostile_text_keeps_the_markdown_tables(hostile):
    md = markdown(hostile)
    blocks, current = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            blocks.append(current)
            current = []
    assert len(blocks) > 10
    for block in blocks:
        assert {_pipes(ln) for ln in block} == {_pipes(block[0])}, block[0]
    assert "+cmd\\|' /C calc'!A0 \\\\\\| $x" in md  # the source in the torsion-bar table, escaped
    assert '=HYPERLINK("http://x","y") | $\\frac$ \ufffd a b' in md.splitlines()  # one line, the bell shown as U+FFFD
    assert "+-10 % (catalogue)" in md


def test_hostile_text_in_the_pdf(hostile_export):
    from pypdf import PdfReader

    reader = PdfReader(io.BytesIO(write_pdf(hostile_export.sheet, hostile_export.tolerance.samples)))
    assert len(reader.pages) >= 5
    assert "HYPERLINK" in reader.pages[0].extract_text()


# -- finding 9: catalogue tolerances --------------------------------------------------------------
@pytest.mark.parametrize(
    "attr, column, value, found",
    [
        ("rate_tolerance", "rate_tolerance_percent", -0.10, "-10 %"),
        ("rate_tolerance", "rate_tolerance_percent", 0.0, "0 %"),
        ("free_length_tolerance", "free_length_tolerance_mm", -1.7e-3, "-1.7 mm"),
        ("free_length_tolerance", "free_length_tolerance_mm", 0.0, "0 mm"),
    ],
)
def test_catalogue_tolerance_must_be_positive(attr, column, value, found):
    item = read_catalogue(CATALOGUE)[2]
    assert catalogue_spring(item, SPRING_WIRES[item.material]).rate_tolerance == pytest.approx(0.10)
    with pytest.raises(ProblemError) as err:  # refused: a negative one is a reversed band, a zero no spring's
        catalogue_spring(dataclasses.replace(item, **{attr: value}), SPRING_WIRES[item.material])
    msg = str(err.value)
    assert f"part 'EX-003', {column}" in msg and "a tolerance > 0" in msg and msg.endswith(f"found {found}")
    none = catalogue_spring(dataclasses.replace(item, **{attr: None}), SPRING_WIRES[item.material])
    assert getattr(none, attr) is None  # a tolerance the catalogue leaves out: the EN 15800 default


def test_negative_catalogue_tolerance_exits_2_one_line(tmp_path, capsys):
    bad = tmp_path / "cat.csv"
    bad.write_text(CATALOGUE.read_text().replace("EN10270-1-SH,10,", "EN10270-1-SH,-10,"))
    code = main(["export", str(EXAMPLE), "--catalogue", str(bad), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0 and "Traceback" not in err
    assert "rate_tolerance_percent: expected a tolerance > 0" in err and "-10" in err
    assert not (tmp_path / "o").exists()


def test_the_sheet_says_where_the_spring_tolerances_come_from(hostile, shipped, tmp_path):
    assert hostile["spring"]["rate_tolerance_source"] == "catalogue"
    assert hostile["spring"]["rate_tolerance"] == pytest.approx(0.10)
    sp = shipped["liu2018"].sheet["spring"]
    # a spring made to drawing (issue 19): EN 15800 tolerates its force at the installed length, its free length is
    # a reference dimension and its rate tolerance is the drawing's (EN 15800 has none)
    assert sp["rate_tolerance"] is None and sp["rate_tolerance_source"] == "drawing requirement (+-5 %)"
    assert sp["free_length_tolerance_source"].startswith("reference dimension (EN 15800")
    assert sp["preload_tolerance_source"] == "EN 15800 default (grade 2): A_F at the installed length"
    p = load_problem(write_problem(tmp_path, example_text() + '\n[tolerances]\nk = "1 %"\ngrade = 3\n'))
    spring = designed_spring(SPRING_WIRES["EN10270-1-SH"], 4.5e-3, 30.9e-3, 7.5, p.design.l0)
    assert tolerance_sources(p.tolerances, spring) == {
        "rate_tolerance_source": "problem file [tolerances] k",
        "free_length_tolerance_source": "reference dimension (EN 15800: the force at l_st is toleranced)",
        "preload_tolerance_source": "EN 15800 default (grade 3): A_F at the installed length",
    }
    # an l0 band given: the free-length specification, EN 15800's A_L0 where no band is given for it
    p = load_problem(write_problem(tmp_path, example_text() + '\n[tolerances]\nl0 = "0.5 mm"\ngrade = 3\n'))
    assert tolerance_sources(p.tolerances, spring)["free_length_tolerance_source"] == "problem file [tolerances] l0"


@pytest.mark.parametrize("value", ["100", "150", "1e5"])
def test_a_catalogue_rate_tolerance_beyond_50_percent_is_refused(tmp_path, value):
    """A band of 100 % or more would put negative spring rates into the Monte Carlo (hostile round 3, after)."""
    bad = tmp_path / "cat.csv"
    bad.write_text(CATALOGUE.read_text().replace("EN10270-1-SH,10,", f"EN10270-1-SH,{value},"))
    with pytest.raises(ProblemError, match=r"rate_tolerance_percent: expected a rate tolerance of at most 50 %"):
        read_catalogue(bad)


def test_a_csv_cell_beyond_the_csv_modules_limit_is_bad_input(tmp_path):
    """A cell of 200,000 characters is one line of bad input, not an internal error."""
    from synth.io import read_numeric_csv

    path = tmp_path / "big.csv"
    path.write_text("frequency,gain,phase\n1," + "1" * 200_000 + ",0\n2,1,0\n")
    with pytest.raises(ProblemError, match=r"big\.csv: line \d+: expected CSV cells of numbers"):
        read_numeric_csv(path)
    rows = tmp_path / "rows.csv"
    rows.write_text("frequency,gain,phase\n" + "1,1,0\n" * 50)
    with pytest.raises(ProblemError, match=r"at most 10 rows of data, found more than 10 rows"):
        read_numeric_csv(rows, max_rows=10)


def test_a_sheet_with_an_uncertainty_matrix_writes_every_format(tmp_path):
    """A calibrated problem's [uncertainty] holds a correlation matrix (tuples of tuples): the xlsx writer
    took it for one cell and failed with an internal error; it writes it element by element now."""
    physical = PROBLEMS / "liu2018_physical.toml"
    result = export(physical, formats=("xlsx", "csv", "json"), out=tmp_path / "export", verify=False)
    wb = _assert_text_is_text(result.files["xlsx"].read_bytes())
    values = {r[0].value: r[1].value for r in wb["Values"].iter_rows(min_row=2)}
    n = len(result.sheet["uncertainty"]["parameters"])
    corr = [[values[f"uncertainty.correlations.{i}.{j}"] for j in range(n)] for i in range(n)]
    assert all(corr[i][i] == pytest.approx(1.0) for i in range(n))
    assert corr == [list(r) for r in result.sheet["uncertainty"]["correlations"]]
