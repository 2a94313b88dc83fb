"""A way forward from every infeasible solve (issue 17, item 7): when no single change of a limit makes the
problem solve, a verified pair of changes, and both the report and the JSON say that no single change
suffices; ``synth.solve(...).suggestions`` gives the same objects as ``synth solve --json``."""

from __future__ import annotations

import contextlib
import io
import json
import math
import tomllib

import pytest
import tomli_w

import synth
from synth.cli import main
from tests.conftest import PROBLEMS

BAR_KEYS = {"envelope.torsion_bar_length_max", "torsion_bar.allowable_shear_stress", "requirements.min_force"}
SPRING_KEYS = {"springs.max_compression", "springs.max_load"}
DEG = math.pi / 180


def two_change_data() -> dict:
    """liu2018 (without its loop sections) with two conflicts that share no key, by construction:

    - the bar: a 100 mm envelope, where the bar needs at least 338.8 mm (:func:`least_bar_length`);
    - the springs: a fixed rate of 18 N/mm and a load of at least 0.2 x 600 N = 120 N (6.67 mm of compression,
      0.0667 of the 100 mm free length) with at most 0.05 of the free length of compression.

    Neither conflict involves the other's variables or keys, so each single change leaves one of them.
    e and r are fixed (fewer binding requirements to try) and the multistart is 3 (cheap verifying solves).
    """
    data = tomllib.loads((PROBLEMS / "liu2018.toml").read_text())
    for section in ("dynamics", "controller", "plant", "verification", "scenarios"):
        data.pop(section, None)
    data["problem"]["name"] = "two_changes"
    data["envelope"]["torsion_bar_length_max"] = "100 mm"
    data["springs"]["max_compression"] = 0.05
    data["variables"].update({"k": "18 N/mm", "e": "90 mm", "r": "40 mm"})
    data["solver"]["multistart"] = 3
    return data


def least_bar_length(tau=845e6, G=75.4e9, F_min=500.0, R=0.1, Q_C=100.0, q_H=15 * DEG) -> float:
    """The shortest bar of liu2018 (model.md 3.2), by hand: T' at the no-reversal limit F_min R / q_H (Eq. 36),
    the least diameter for the peak torque Q_C + T' q_H at tau_P (Eq. 33), L = G pi d^4 / (32 T') (Eq. 34)."""
    T = F_min * R / q_H
    d = (16 * (Q_C + T * q_H) / (math.pi * tau)) ** (1 / 3)
    return G * math.pi * d**4 / (32 * T)


def applied(data: dict, changes) -> dict:
    out = json.loads(json.dumps(data))
    for c in changes:
        section, key = c["key"].split(".")
        out[section][key] = c["value"]
    return out


@pytest.fixture(scope="module")
def pair_run(tmp_path_factory):
    """``synth solve --json`` in-process on the two-change problem: (exit code, JSON, stderr, report.md)."""
    tmp = tmp_path_factory.mktemp("pairs")
    path = tmp / "two.toml"
    path.write_text(tomli_w.dumps(two_change_data()))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["solve", str(path), "--json", "--no-plots", "--out", str(tmp / "o")])
    return code, json.loads(out.getvalue()), err.getvalue(), (tmp / "o" / "report.md").read_text()


def test_no_single_change_suffices_and_the_json_and_stderr_say_so(pair_run):
    code, obj, err, _ = pair_run
    solver = obj["solver"]
    assert code == 3 and solver["status"] == "infeasible"
    assert solver["single_change_suffices"] is False
    assert solver["suggestions_note"].startswith("no single change suffices")
    assert solver["suggestions_tried"]["single"] >= 3 and 1 <= solver["suggestions_tried"]["pair"] <= 10
    found = solver["suggestions"]
    assert found and all(s["kind"] == "pair" and len(s["changes"]) == 2 for s in found)
    for s in found:  # the contract of a single change still holds: key/value/... are the first change's
        assert {
            "key",
            "value",
            "requirement",
            "change",
            "max_force_error",
            "objective",
            "objective_kind",
            "note",
        } <= set(s)
        assert (s["key"], s["value"]) == (s["changes"][0]["key"], s["changes"][0]["value"])
        assert len({c["key"] for c in s["changes"]}) == 2
        assert s["verified"]["status"] == "optimal" and s["verified"]["dense_check"] is True
    line = err.strip()
    assert len(line.splitlines()) == 1 and "no single change suffices" in line
    first = found[0]["changes"]
    assert f"try {first[0]['key']} = " in line and f" and {first[1]['key']} = " in line


def test_the_report_says_no_single_change_suffices_and_lists_the_pairs(pair_run):
    _, obj, _, report = pair_run
    assert "No single change suffices" in report and "change both keys of one of these pairs" in report
    for s in obj["solver"]["suggestions"]:
        a, b = s["changes"]
        assert f"{a['key']} = " in report and f" and {b['key']} = " in report


def test_the_best_pair_fixes_both_conflicts_and_neither_change_alone_does(pair_run):
    found = pair_run[1]["solver"]["suggestions"]
    best = found[0]
    keys = {c["key"] for c in best["changes"]}
    assert keys & BAR_KEYS and keys & SPRING_KEYS  # one change for each conflict of the construction
    assert not best["note"]  # the plausible pair ranks first (no steel above the tables)
    values = {c["key"]: c["value"] for c in best["changes"]}
    if "envelope.torsion_bar_length_max" in values:  # the least bar, rounded up: 338.8 mm -> 339 mm
        length = float(values["envelope.torsion_bar_length_max"].removesuffix(" mm")) * 1e-3
        assert least_bar_length() <= length <= least_bar_length() * 1.005
    if "springs.max_compression" in values:  # a number (the file's type), above 120 N / 18 N/mm / 100 mm
        assert isinstance(values["springs.max_compression"], float)
        assert values["springs.max_compression"] > 120 / 18e3 / 0.1

    data = two_change_data()
    both = synth.solve(applied(data, best["changes"]))
    assert both.status == "optimal", both.message
    fine = synth.evaluate(both.problem, both.design, points=20001)  # a grid ten times finer than solve's
    assert fine.passed, [c.name for c in fine.checks if not c.passed]
    assert both.evaluation.metrics["max_force_error"] == pytest.approx(best["max_force_error"], rel=1e-6)
    assert both.suggestions == [] and "suggestions" not in both.to_json()["solver"]  # nothing to search
    for change in best["changes"]:
        alone = synth.solve(applied(data, [change]))
        assert alone.status == "infeasible", change


def test_synth_solve_suggestions_for_the_tutorials_infeasible_example():
    short = synth.load(PROBLEMS / "liu2018.toml").with_values({"envelope.torsion_bar_length_max": "100 mm"})
    s = synth.solve(short)
    assert s.status == "infeasible"
    assert "suggestions" not in s.to_json()["solver"]  # searched on first access only
    found = s.suggestions
    assert found and s.suggestions is found  # searched once
    assert s.extra["single_change_suffices"] is True and all(x["kind"] == "single" for x in found)
    bar = next(x for x in found if x["key"] == "envelope.torsion_bar_length_max")
    one = {k: bar[k] for k in ("key", "value", "requirement", "change", "note")}
    assert bar["changes"] == [one]  # a single change keeps its keys, and lists itself in changes
    assert least_bar_length() <= float(bar["value"].removesuffix(" mm")) * 1e-3 <= least_bar_length() * 1.005
    solver = s.to_json()["solver"]  # the objects synth solve --json writes
    assert solver["suggestions"] is found and json.loads(json.dumps(solver))["suggestions"] == found
    assert "To make it feasible, change one of" in s.report()
    assert s.suggestion_hint().startswith(f'; try envelope.torsion_bar_length_max = "{bar["value"]}"')
