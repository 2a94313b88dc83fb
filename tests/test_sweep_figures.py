"""Sweeps that show what matters (issue 17, item 9): a status in every table, the infeasible and failed
points on every figure, whole-number ticks on a count axis, a value constant within round-off shown as
constant, each front point's design with the knee marked, and named sweeps that keep each other.

One module fixture runs the command line (in-process) on the paper's problem with a single start per
chain (``multistart = 1``: the figures and reports are under test here, not the optimiser) into one
results root: a grid over the stroke (15 deg solves, 30 deg is infeasible), a grid over the spring
count (the spring energy is held by its cap: constant), a front alone with its range starting below
the least feasible spring energy (the default folder), a grid of fronts where one grid point has no
front, then two sweeps again (one resumed under its own name, one under a new name)."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import synth
from synth.cli import main
from synth.explore import default_name, folder_name, read_table
from synth.explore.figures import front_figure, influence_figure, report
from synth.explore.front import knee_index
from synth.explore.table import ROUND_OFF, constant
from tests.conftest import PROBLEMS, write_problem

PAPER = PROBLEMS / "liu2018.toml"
FRONT = '\n[sweep]\nfront = 4\nfront_range = ["2 J", "40 J"]\n'
DEG = math.pi / 180


def _text() -> str:
    text = PAPER.read_text()
    assert "multistart = 8" in text
    return text.replace("multistart = 8", "multistart = 1")


def _sweep(*args) -> tuple[int, dict]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["sweep", *map(str, args), "--json", "--quiet", "--no-plots"])
    return code, json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("named")
    quick = write_problem(tmp, _text(), "quick.toml")
    front = write_problem(tmp, _text() + FRONT, "front.toml")
    root = tmp / "out"
    runs = {}
    for name, args in {
        "stroke": (quick, "--vary", "stroke=15deg,30deg"),
        "count": (quick, "--vary", "count=6,8,10"),
        "front": (front,),
        "grid_front": (quick, "--vary", "torsion_bar_length_max=100mm,400mm", "--front", "3"),
        "stroke_again": (quick, "--vary", "stroke=15deg,30deg"),
        "count_named": (quick, "--vary", "count=6,8,10", "--name", "counts_again"),
    }.items():
        code, obj = _sweep(*args, "--out", root)
        assert code == 0, (name, obj)
        runs[name] = obj
    return root, runs


def _folder(swept, run) -> Path:
    return Path(swept[1][run]["table"]).parent


def _table(swept, run):
    return read_table(_folder(swept, run))


def _report(swept, run):
    return (_folder(swept, run) / "report.md").read_text()


def _section(text: str, title: str) -> list:
    """The rows of the Markdown table under the line starting with ``title``: lists of cells."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(title))
    rows = []
    for line in lines[start + 1 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return [rows[0]] + rows[2:]  # the header, then the rows (not the |---| line)


# -- names and folders -------------------------------------------------------------------------------


def test_each_sweep_writes_its_own_folder_and_keeps_the_others(swept):
    root, runs = swept
    assert {p.name for p in root.iterdir() if p.is_dir()} == {
        "sweep",
        "sweep-stroke",
        "sweep-count",
        "sweep-torsion_bar_length_max-front",
        "sweep-counts_again",
        "sweep-journal",
    }
    for folder in ("sweep", "sweep-stroke", "sweep-count", "sweep-torsion_bar_length_max-front", "sweep-counts_again"):
        assert {"sweep.parquet", "sweep.json", "report.md"} <= {p.name for p in (root / folder).iterdir()}, folder
    # the first sweep is still there after four others, whole: its table has both of its points
    assert len(pd.read_parquet(root / "sweep-stroke" / "sweep.parquet")) == 2
    # the default (a front alone, no name) keeps the README's contract: <root>/sweep/
    assert runs["front"]["table"] == str(root / "sweep" / "sweep.parquet")
    meta = {
        f: json.loads((root / f / "sweep.json").read_text()) for f in ("sweep", "sweep-count", "sweep-counts_again")
    }
    assert meta["sweep"]["name"] is None and meta["sweep-count"]["name"] == "count"
    assert meta["sweep-counts_again"]["name"] == "counts_again"
    assert "(sweep count)" in _report(swept, "count").splitlines()[0]


def test_a_named_sweep_resumes_from_the_journal(swept):
    _, runs = swept
    # the same sweep again: nothing solved, the same answer
    assert runs["stroke"]["computed"] == 2 and runs["stroke"]["resumed"] == 0
    assert runs["stroke_again"]["computed"] == 0 and runs["stroke_again"]["resumed"] == 2
    assert runs["stroke_again"]["pareto"] == runs["stroke"]["pareto"]
    # a new name for a sweep already journalled: its points are taken from the journal (keyed by the sweep)
    assert runs["count_named"]["computed"] == 0 and runs["count_named"]["resumed"] == 3
    a, b = _table(swept, "count"), _table(swept, "count_named")
    cols = [c for c in a.columns if c != "solve_time_s"]
    pd.testing.assert_frame_equal(a[cols], b[cols])


def test_the_default_name_comes_from_the_axes():
    problem = synth.load(PAPER)
    plan = synth.api.plan_sweep(problem, vary=["count=6,8", "e_max=95mm,100mm"])
    assert default_name(plan.spec) == "count-e_max" and folder_name(plan.spec) == "sweep-count-e_max"
    fronts = synth.api.plan_sweep(problem, vary=["count=6,8"], front=3)
    assert folder_name(fronts.spec) == "sweep-count-front"
    alone = synth.api.plan_sweep(problem, front=3)
    assert default_name(alone.spec) is None and folder_name(alone.spec) == "sweep"
    assert folder_name(alone.spec, "lengths_2") == "sweep-lengths_2"


@pytest.mark.parametrize("name", ["../up", "a/b", "journal", "", "a b", "x" * 65, ".", "..", "n\n", "é"])
def test_a_bad_sweep_name_is_refused_before_anything_is_made(tmp_path, capsys, name):
    out = tmp_path / "out"
    assert main(["sweep", str(PAPER), "--front", "3", "--name", name, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--name" in err and "Traceback" not in err, err
    assert not out.exists() and not list(tmp_path.glob(".*"))


def test_a_sweep_folder_that_is_a_link_is_refused(tmp_path, capsys):
    from synth.io import prepare_output_dir

    out, elsewhere = prepare_output_dir(tmp_path / "out"), tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "sweep-mine").symlink_to(elsewhere)
    assert main(["sweep", str(PAPER), "--front", "3", "--name", "mine", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert not list(elsewhere.iterdir())


# -- a status in every table ---------------------------------------------------------------------------


def test_every_table_has_a_status(swept):
    _, runs = swept
    for run in ("stroke", "count", "front", "grid_front"):
        df = _table(swept, run)
        text = _report(swept, run)
        assert "status" in df.columns
        points = _section(text, "Points")
        assert "status" in points[0] and len(points) - 1 == len(df)
        assert [r[points[0].index("status")] for r in points[1:]] == df["status"].tolist()
        assert "status" in _section(text, "Non-dominated points")[0]
        meta = json.loads((_folder(swept, run) / "sweep.json").read_text())
        assert meta["statuses"] == df["status"].value_counts().to_dict()
        assert all("status" in p and p["status"] == "optimal" and p["passed"] for p in runs[run]["pareto"])
    # the grid's step table: a status column, and no change printed between an optimum and an infeasible point
    df = _table(swept, "stroke")
    assert df["status"].tolist() == ["optimal", "infeasible"]
    steps = _section(_report(swept, "stroke"), "What each step")
    assert steps[0] == ["requirements.stroke", "status", "change of max force error", "change of spring energy"]
    assert steps[1] == ["15 deg -> 30 deg", "optimal -> infeasible", "-", "-"]


def test_a_point_whose_recheck_fails_is_said_so_and_marked(swept):
    """An optimum whose dense re-check fails (a loop requirement, say) is no answer: its status says so
    in the report, it is not non-dominated, and the figures mark it as failed."""
    df = _table(swept, "count").copy()
    df.loc[1, "passed"] = False
    text = report(df, json.loads((_folder(swept, "count") / "sweep.json").read_text()))
    points = _section(text, "Points")
    assert points[2][points[0].index("re-check")] == "FAILS"
    assert "optimal, re-check fails" in text
    fig = influence_figure(df, "springs.count")
    failed = [ln for ln in fig.axes[0].lines if ln.get_marker() == "X"]
    assert failed and failed[0].get_xdata().tolist() == [8.0]


# -- every point on every figure -------------------------------------------------------------------------


def _marks(ax, marker):
    return sorted(float(x) for ln in ax.lines if ln.get_marker() == marker for x in ln.get_xdata())


def test_infeasible_points_are_drawn_on_every_figure(swept):
    # a grid: the infeasible stroke on both plots, at its stroke (deg), with its legend label
    grid = _table(swept, "stroke")
    fig = influence_figure(grid, "requirements.stroke")
    bad = grid.loc[grid["status"] == "infeasible", "requirements.stroke"] / DEG
    for ax in fig.axes:
        assert _marks(ax, "v") == pytest.approx(sorted(bad))
        assert [ln.get_xdata().tolist() for ln in ax.lines if ln.get_marker() == "o"] == [pytest.approx([15.0])]
    assert "infeasible" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    # a front: the cap below the least feasible spring energy marked at its cap (J)
    front = _table(swept, "front")
    assert front["status"].tolist() == ["infeasible", "optimal", "optimal", "optimal"]
    fig = front_figure(front)
    (ax,) = fig.axes
    assert _marks(ax, "v") == pytest.approx([2.0])
    held = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
    assert sorted(held[0].get_xdata()) == pytest.approx(sorted(front.loc[front["pareto"], "spring_energy_max"]))
    # a grid of fronts: the grid point without a front (its ends infeasible) is named on the plot
    fronts = _table(swept, "grid_front")
    short = fronts[np.isclose(fronts["envelope.torsion_bar_length_max"], 0.1)]
    assert (short["status"] == "infeasible").all() and short["objective.spring_energy_max"].isna().all()
    fig = front_figure(fronts)
    said = [t.get_text() for t in fig.axes[0].texts] + [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("no front at torsion_bar_length_max = 100 mm: infeasible" in t for t in said), said
    fig = influence_figure(fronts, "envelope.torsion_bar_length_max")
    for ax in fig.axes:
        assert _marks(ax, "v") == pytest.approx([100.0])


def test_the_front_figure_circles_the_knee_of_pick(swept):
    front = _table(swept, "front")
    knee = synth.pick(front, knee=True)
    fig = front_figure(front)
    (circle,) = [ln for ln in fig.axes[0].lines if ln.get_label() == "knee"]
    assert circle.get_xdata().tolist() == pytest.approx([synth.evaluate(knee).metrics["spring_energy_max"]], rel=1e-6)


# -- whole numbers, and constants ---------------------------------------------------------------------------


def test_a_count_axis_has_whole_number_ticks(swept):
    df = _table(swept, "count")
    fig = influence_figure(df, "springs.count")
    fig.canvas.draw()
    for ax in fig.axes:
        ticks = ax.get_xticks()
        assert ticks.tolist() == [6.0, 8.0, 10.0]
        labels = [t.get_text() for t in ax.get_xticklabels()]
        assert all(lbl in ("", "6", "8", "10") for lbl in labels), labels


def test_a_value_constant_within_round_off_is_drawn_and_printed_as_constant(swept):
    df = _table(swept, "count")
    assert (df["status"] == "optimal").all() and df["passed"].all()
    energy = df["spring_energy_max"].to_numpy()
    # the cap binds at every count: one value to round-off (checked here from the table itself)
    assert np.ptp(energy) <= ROUND_OFF * energy.max() and constant(energy)
    assert energy == pytest.approx(synth.load(PAPER).objective.spring_energy_max, rel=1e-6)
    noisy = df.copy()
    noisy["spring_energy_max"] = energy[0] + np.array([0.0, 1e-9, 2e-9])  # the '1e-9+3.80152e1'
    for table in (df, noisy):
        fig = influence_figure(table, "springs.count")
        fig.canvas.draw()
        a2 = fig.axes[1]
        assert a2.yaxis.get_major_formatter().get_offset() == ""
        lo, hi = a2.get_ylim()
        assert lo < energy[0] < hi and hi - lo >= 0.05 * energy[0]
        labels = [t.get_text() for t in a2.get_yticklabels() if t.get_text()]
        assert labels and not any("e" in lbl or "+" in lbl for lbl in labels), labels
        assert any("constant within round-off" in t.get_text() for t in a2.texts)
    text = _report(swept, "count")
    steps = _section(text, "What each step")
    assert [r[-1] for r in steps[1:]] == ["0 J", "0 J"]
    assert "spring energy: 38.015 J at every point that holds (constant within round-off" in text


# -- the front's report: each point's design, the knee -------------------------------------------------------


def test_the_front_report_lists_each_points_design_and_marks_the_knee(swept):
    df = _table(swept, "front")
    points = _section(_report(swept, "front"), "Points")
    head = points[0]
    assert {"k, N/mm", "l0, mm", "l_st, mm", "e, mm", "r, mm", "d, mm", "L_tor, mm", "phi, deg"} <= set(head)
    rows = points[1:]
    assert len(rows) == len(df) == 4
    for (_, r), cells in zip(df.iterrows(), rows, strict=True):
        if r["status"] != "optimal":  # no design of an infeasible point is shown
            assert cells[head.index("k, N/mm")] == "-" and cells[head.index("mark")] == ""
            continue
        assert float(cells[head.index("k, N/mm")]) == pytest.approx(r["k"] * 1e-3, rel=1e-4)
        assert float(cells[head.index("l_st, mm")]) == pytest.approx(r["l_st"] * 1e3, rel=1e-4)
        assert float(cells[head.index("max force error, N")]) == pytest.approx(r["max_force_error"], rel=1e-4)
    knee_rows = [cells for cells in rows if cells[head.index("mark")] == "KNEE"]
    assert len(knee_rows) == 1
    # the knee is pick's: its design, and the rule by hand on the non-dominated points
    knee = synth.pick(df, knee=True)
    assert float(knee_rows[0][head.index("k, N/mm")]) == pytest.approx(knee.design.k * 1e-3, rel=1e-4)
    f = df[df["pareto"]].sort_values("spring_energy_max")
    by_hand = f.iloc[knee_index(f["spring_energy_max"], f["max_force_error"])]
    assert by_hand["knee"] and df["knee"].sum() == 1
    meta = json.loads((_folder(swept, "front") / "sweep.json").read_text())
    assert meta["fronts"][0]["knee"] == by_hand["point"]
    # a grid of fronts: one knee per grid point that has a front, none where there is no front
    fronts = _table(swept, "grid_front")
    knees = fronts[fronts["knee"]]
    assert knees["envelope.torsion_bar_length_max"].tolist() == pytest.approx([0.4])
