"""`synth sweep` over spring groups (issue 21): the layout as an axis (``springs.groups``), a per-group design
parameter as an axis (``e_2``), the design columns of every group, warm starts kept within one layout."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

import synth
from synth.cli import main
from synth.explore import run, spec_for
from synth.explore.plan import Plan
from synth.explore.point import start_of_row
from synth.explore.store import Journal
from synth.model.design import Design, SpringGroup
from synth.optimise.variables import names_of
from tests.conftest import LIU2018_ENVELOPE, write_problem

#: liu2018's constraints with two groups of four springs, each with its own e, r, phi and installed length
#: (the lead's groups.toml), with a small multistart to keep the test cheap.
GROUPS = (
    """
[problem]
name = "liu2018_groups"
title = "Liu et al. 2018 with two spring groups"

[requirements]
rated_force = "500 N"
design_force = "1000 N"
min_force = "500 N"
stroke = "15 deg"
control_window = "5 deg"
min_stiffness = "0.45 N/deg"

"""
    + LIU2018_ENVELOPE
    + """
[springs]
groups = [4, 4]
max_load = "600 N"
load_window = [0.2, 0.8]

[variables]
l0 = "100 mm"
phi_1 = { min = "0 deg", max = "40 deg", init = "10 deg" }
phi_2 = { min = "0 deg", max = "40 deg", init = "25 deg" }
e_1 = {}
e_2 = {}
r_1 = {}
r_2 = {}
l_st_1 = {}
l_st_2 = {}

[objective]
minimise = "force_error"
force_error_measure = "max"
spring_energy_max = "38.0152 J"

[solver]
samples = 31
multistart = 2
seed = 1
"""
)

#: The same problem of one group of eight springs, written by hand (group 1's keys without their number).
ONE_GROUP = (
    GROUPS.replace("groups = [4, 4]", "count = 8")
    .replace(
        'phi_1 = { min = "0 deg", max = "40 deg", init = "10 deg" }',
        'phi = { min = "0 deg", max = "40 deg", init = "10 deg" }',
    )
    .replace('phi_2 = { min = "0 deg", max = "40 deg", init = "25 deg" }\n', "")
    .replace("e_1 = {}\ne_2 = {}", "e = {}")
    .replace("r_1 = {}\nr_2 = {}", "r = {}")
    .replace("l_st_1 = {}\nl_st_2 = {}", "l_st = {}")
)
#: The design columns of a sweep of one group (today's, unchanged).
ONE_GROUP_DESIGN = ["T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi", "n_springs", "R"]
GROUP_COLUMNS = ("n_springs", "k", "l0", "l_st", "e", "r", "phi")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("groups")
    return write_problem(folder, GROUPS, "groups.toml"), write_problem(folder, ONE_GROUP, "one.toml"), folder


@pytest.fixture(scope="module")
def layouts(files):
    """A sweep of the layouts [8] and [4, 4], journalled."""
    path, _, folder = files
    problem = synth.load(path)
    spec = spec_for(problem, vary=["groups=[8];[4,4]"], workers=1)
    return run(problem, spec, store=folder / "journal")


def _row(df, layout):
    rows = df[df["springs.groups"] == layout]
    assert len(rows) == 1, df["springs.groups"].tolist()
    return rows.iloc[0]


def test_one_group_layout_is_the_plain_one_group_solve(layouts, files):
    df = layouts.frame
    assert df["springs.groups"].tolist() == ["[8]", "[4,4]"] and (df["status"] == "optimal").all()
    row = _row(df, "[8]")
    plain = synth.solve(synth.load(files[1]))  # the hand-written one-group file, solved on its own
    assert plain.status == "optimal"
    assert row["max_force_error"] == pytest.approx(plain.evaluation.metrics["max_force_error"], rel=1e-6)
    assert row["n_springs"] == 8 and math.isnan(row["e_2"]) and row["e_1"] == row["e"]


def test_two_group_row_gives_back_its_design(layouts, files):
    row = _row(layouts.frame, "[4,4]")
    assert row["n_springs_1"] == row["n_springs_2"] == 4 and row["passed"]
    # the design rebuilt from the columns by hand: the torsion bar shared, each group its own springs
    flat = {n: float(row[n]) for n in ONE_GROUP_DESIGN}
    design = Design(**flat).with_groups(SpringGroup(*(float(row[f"{c}_{g}"]) for c in GROUP_COLUMNS)) for g in (1, 2))
    assert design.e != design.more_groups[0].e  # the groups' own geometry
    ev = synth.evaluate(synth.load(files[0]), design)
    assert ev.metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-6)
    # pick gives the point's problem with every group's design
    picked = synth.pick(layouts.frame[layouts.frame["springs.groups"] == "[4,4]"], max_force_error="1000 N")
    assert picked.springs.group_counts == (4, 4)
    assert synth.evaluate(picked).metrics["max_force_error"] == pytest.approx(row["max_force_error"], rel=1e-6)


def test_layout_sweep_resumes_from_its_journal(layouts, files):
    path, _, folder = files
    problem = synth.load(path)
    again = run(problem, spec_for(problem, vary=["groups=[8];[4,4]"], workers=1), store=folder / "journal")
    assert (again.computed, again.resumed) == (0, 2)
    cols = [c for c in again.frame.columns if c != "solve_time_s"]
    pd.testing.assert_frame_equal(again.frame[cols], layouts.frame[cols])
    # a record is taken only with the sizes of its own point's layout: read as one group's, [4,4]'s is refused
    one = Journal(layouts.journal.folder, layouts.key, shape=lambda pid: (len(names_of(synth.load(files[1]))), 1))
    assert set(one.load()) == {"g0"}


def test_layouts_carry_the_per_group_keys_and_never_share_a_start(files):
    problem = synth.load(files[0])
    plan = Plan(problem, spec_for(problem, vary=["spring_energy_max=30J,38J", "groups=[8];[4,4];[2,2,4]"]))
    by = {
        g.problem.springs.group_counts: g.problem for g in plan.groups if g.inputs["objective.spring_energy_max"] == 30
    }
    one, three = by[(8,)], by[(2, 2, 4)]
    assert set(names_of(one)) == {"T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi"}
    assert one.variables["phi"] == problem.variables["phi_1"]  # group 1's keys, without their number
    assert three.variables["e_3"] == problem.variables["e_2"] and three.variables["phi_3"] == problem.variables["phi_2"]
    assert names_of(three).count("e_3") == 1
    for chain in plan.chains():  # a chain (warm starts from its neighbour) holds one layout
        assert len({p.springs.group_counts for p in chain.problems}) == 1
    assert len(plan.chains()) == 6
    # a start from a row of another layout is never used
    row = {n: 1.0 for n in ONE_GROUP_DESIGN} | {"n_springs": 4.0}
    row |= {f"{c}_{g}": (4.0 if c == "n_springs" else 1.0) for c in GROUP_COLUMNS for g in (1, 2)}
    assert start_of_row(row, one) is None and start_of_row(row, three) is None
    assert len(start_of_row(row, by[(4, 4)])) == len(names_of(by[(4, 4)]))


def test_a_group_parameter_as_an_axis(files, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(files[0]), "--vary", "e_2=80mm:100mm:3", "--quiet", "--no-plots", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    df = pd.read_parquet(out / "sweep-e_2" / "sweep.parquet")
    assert df["variables.e_2"].tolist() == pytest.approx([0.08, 0.09, 0.10], rel=1e-12)
    assert df["e_2"].tolist() == pytest.approx([0.08, 0.09, 0.10], rel=1e-12)
    assert (df["status"] == "optimal").all() and not df["e_1"].isna().any()
    meta = json.loads((out / "sweep-e_2" / "sweep.json").read_text())
    assert meta["axes"][0]["key"] == "variables.e_2" and meta["axes"][0]["unit"] == "m"


def test_a_one_group_sweep_keeps_its_columns(files):
    df = synth.sweep(files[1], vary={"spring_energy_max": "37J,38J"}, workers=1)
    design = [c for c in df.columns if c in ONE_GROUP_DESIGN or c.rpartition("_")[2].isdigit()]
    assert design == ONE_GROUP_DESIGN


@pytest.mark.parametrize(
    ("vary", "said"),
    [
        ("e_3=80mm,90mm", "group number from 1 to 2"),
        ("e_0=80mm", "group 0"),
        ("d_2=5mm", "without a group number"),
        ("groups=8;4,4", "[8];[4,4];[2,2,4]"),
        ("groups=[8];[4,0]", "1 to 1000 springs"),
        ("groups=[8];[8]", "distinct"),
    ],
)
def test_bad_group_numbers_and_layouts_are_one_line_errors(files, tmp_path, capsys, vary, said):
    code = main(["sweep", str(files[0]), "--vary", vary, "--quiet", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert said in err and "vary" in err


def test_layout_and_count_axes_together_are_refused(files, tmp_path, capsys):
    code = main(["sweep", str(files[0]), "--vary", "groups=[8];[4,4]", "--vary", "count=8,10", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "not both" in err and len(err.splitlines()) == 1
