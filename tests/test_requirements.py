"""The requirement registry: one definition is checked, constrained, relaxed and reported everywhere."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

import synth
from synth.optimise.solve import phase_one
from synth.requirements import DEFAULT, Requirement
from tests.conftest import PROBLEMS, ROOT

DEG = math.pi / 180

#: A requirement defined here only: the outer hinges inside a 95 mm radius (a housing, say).
HOUSING = Requirement(
    "housing_radius", lambda d, q, c: d.e, "<=", lambda p: 0.095, "m", "test", "outer hinge radius inside the housing"
)
REGISTRY = DEFAULT.extended(HOUSING)


@pytest.fixture(scope="module")
def paper():
    return synth.load(PROBLEMS / "liu2018.toml")


@pytest.fixture(scope="module")
def paper_solution(paper):
    return synth.solve(paper)


@pytest.fixture(scope="module")
def housed(paper):
    return synth.solve(paper, registry=REGISTRY)


def _row(report: str, name: str) -> list:
    line = next(s for s in report.splitlines() if s.startswith(f"| {name} "))
    return [c.strip() for c in line.strip("|").split("|")]


def test_a_new_requirement_is_checked_by_evaluate(example):
    ev = synth.evaluate(example, registry=REGISTRY)
    check = ev.check("housing_radius")
    assert check.value == pytest.approx(0.1) and not check.passed
    assert not ev.passed and "housing_radius" in ev.report()
    assert "housing_radius" not in {c.name for c in synth.evaluate(example).checks}


def test_a_new_requirement_constrains_solve(paper_solution, housed):
    assert housed.status == "optimal", housed.report()
    assert housed.design.e == pytest.approx(0.095, rel=1e-6)
    assert paper_solution.design.e == pytest.approx(0.1, rel=1e-6)
    check = housed.check("housing_radius")
    assert check.active and check.multiplier > 0 and check.shown_margin == 0
    # the optimum moved: less room for the springs costs force error at the same energy
    assert housed.objective > paper_solution.objective * 1.01
    assert _row(housed.report(), "housing_radius")[-1] != "-"


def test_a_new_requirement_is_relaxed_and_named_by_phase_one(paper):
    tight = Requirement("housing_radius", lambda d, q, c: d.e, "<=", lambda p: 0.04, "m", "test")
    s = synth.solve(
        paper.replace(solver=paper.solver.__class__(samples=31, multistart=2, seed=1)), registry=DEFAULT.extended(tight)
    )
    assert s.status == "infeasible"
    named = {c["name"]: c["violation"] for c in s.conflicts}
    # e >= r_min + hinge_gap_min = 50 mm by the variable bounds: 10 mm too far out
    assert named == pytest.approx({"housing_radius": 0.01}, rel=1e-3)
    assert "housing_radius by 10 mm" in s.message
    _, slacks, program = phase_one(paper, s.internals["program"])
    assert "housing_radius" in program.slack_names and slacks["housing_radius"] == pytest.approx(0.01, rel=1e-3)


def test_the_same_requirement_reads_the_same_in_evaluate_and_solve(paper, paper_solution):
    ev = synth.evaluate(paper, paper_solution.design)
    for name in ("no_torque_reversal", "shear_stress", "stability", "spring_energy_cap"):
        assert _row(ev.report(), name)[:4] == _row(paper_solution.report(), name)[:4], name
    assert _row(ev.report(), "no_torque_reversal")[1:3] == ["378.37 N", "<= 500 N"]


def test_active_constraints_show_margin_zero_and_active(paper_solution):
    report = paper_solution.report()
    active = [c for c in paper_solution.checks if c.active]
    assert {"torsion_bar_length", "shear_stress", "e_max", "r_min", "spring_energy_cap", "stability"} <= {
        c.name for c in active
    }
    for c in active:
        row = _row(report, c.name)
        assert row[3].split()[0] == "0" and row[4] == "active", row
        assert c.to_json()["margin"] == 0.0
    # an active inequality's raw margin is round-off, not a violation
    assert all(abs(c.margin) <= c.tolerance for c in active if c.sense != "==")


def test_registry_names_are_unique():
    with pytest.raises(ValueError):
        DEFAULT.extended(Requirement("e_max", lambda d, q, c: d.e, "<=", lambda p: 1.0, "m"))


# --- layers point one way ----------------------------------------------------------------------


def _synth_imports(path: Path) -> set:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m == "synth" or m.startswith("synth.")}


@pytest.mark.parametrize(
    "package,forbidden",
    [
        ("model", None),
        (
            "problem",
            ("synth.dynamics", "synth.optimise", "synth.frequency", "synth.cli", "synth.sweep", "synth.export"),
        ),
    ],
)
def test_the_import_graph_points_down(package, forbidden):
    files = sorted((ROOT / "synth" / package).glob("*.py"))
    assert files
    for f in files:
        for m in _synth_imports(f):
            if forbidden is None:
                assert m.startswith("synth.model"), f"{f.name} imports {m}"
            else:
                assert not m.startswith(forbidden), f"{f.name} imports {m}"
