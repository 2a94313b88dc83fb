"""The README's stated limits are the code's (issue 15, finding 9): each statement is found exactly once
in the README text and its numbers are compared with the constants the code enforces."""

from __future__ import annotations

import inspect
import re

import pytest

from synth.evaluation import DENSE_POINTS
from synth.frequency.identify import MAX_ROWS
from synth.io import SAFE_NAME
from synth.optimise.solve import DENSE_PER_SAMPLE, MIN_DENSE_POINTS
from synth.optimise.suggest import suggestions
from synth.problem.schema import MAX_POINTS, MAX_STEPS, MAX_SWEEP_TASKS, MAX_TOTAL_STEPS, SECTIONS
from synth.units import KINDS
from tests.conftest import PROBLEMS, ROOT

README = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())  # one line: statements wrap
#: A number as the README writes one: 200001, 20,000, 10^7, 3 x 10^7, 2^32-1, 1e9.
NUMBER = r"\d+(?:\.\d+)?e\d+|\d[\d,]*(?:\^\d+(?:-\d+)?)?(?: x \d+\^\d+)?"

WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5}


def number(text: str) -> float:
    text = text.replace(",", "")
    m = re.fullmatch(r"(\d+)\^(\d+)(?:-(\d+))?", text)
    if m:
        return int(m[1]) ** int(m[2]) - int(m[3] or 0)
    m = re.fullmatch(r"(\d+) x (\d+)\^(\d+)", text)
    if m:
        return int(m[1]) * int(m[2]) ** int(m[3])
    return float(text)


def stated(pattern: str) -> tuple:
    """The numbers of the one README statement that matches ``pattern`` (``{n}`` marks a number)."""
    found = re.findall(pattern.replace("{n}", f"({NUMBER})"), README)
    assert len(found) == 1, f"the README states {pattern!r} {len(found)} times"
    groups = found[0] if isinstance(found[0], tuple) else (found[0],)
    return tuple(number(g) for g in groups)


@pytest.mark.parametrize("key", ["samples", "multistart", "seed", "dense_points", "max_refinements"])
def test_solver_ranges(key):
    spec = SECTIONS["solver"][key]
    assert stated(rf"`{key}` \({{n}}\.\.{{n}}[);]") == (spec.lo, spec.hi)


def test_dense_points_cap_and_the_recheck_rule():
    assert stated(r"`dense_points` at most {n}") == (MAX_POINTS,) == (SECTIONS["solver"]["dense_points"].hi,)
    assert stated(r"at least max\(`dense_points`, {n}, {n} x `samples`\)") == (MIN_DENSE_POINTS, DENSE_PER_SAMPLE)
    assert stated(r"re-checked on max\(`dense_points`, {n}, {n} x `samples`\) points") == (
        MIN_DENSE_POINTS,
        DENSE_PER_SAMPLE,
    )
    assert stated(r"every requirement checked on {n} points") == (DENSE_POINTS,)


def test_servo_periods_sweeps_and_rows():
    assert stated(r"at most {n} servo periods per scenario and {n} in all") == (MAX_STEPS, MAX_TOTAL_STEPS)
    assert stated(r"at most {n} solves per sweep") == (MAX_SWEEP_TASKS,)
    assert stated(r"at most {n} rows of frequency-response data") == (MAX_ROWS,)


def test_spans_names_and_suggestions():
    lo, hi = stated(r"lengths {n} um to {n} m")
    assert (lo * 1e-6, hi) == KINDS["length"].span
    assert stated(r"forces below {n} N") == (KINDS["force"].span[1],)
    assert stated(r"must be {n}-{n} letters, digits") == tuple(
        float(x) for x in re.search(r"\{(\d+),(\d+)\}", SAFE_NAME.pattern).groups()
    )
    words = re.findall(r"up to (\w+) verified changes", README)
    assert len(words) == 1 and WORDS[words[0]] == inspect.signature(suggestions).parameters["count"].default


def test_the_parser_reads_the_readme_notation():
    assert [number(t) for t in ("200001", "20,000", "10^7", "3 x 10^7", "2^32-1", "1e9")] == [
        200001,
        20000,
        10**7,
        3 * 10**7,
        2**32 - 1,
        1e9,
    ]


def test_the_largest_documented_settings_are_estimated_under_ten_minutes():
    """Issue 15, finding 7: the largest [solver] settings the README allows (samples, multistart,
    dense_points, max_refinements at their caps) took 502 s; the caps keep the estimate, compile included,
    under 10 minutes, and a solve estimated above 30 s has a line to say so before it starts."""
    import synth
    from synth.optimise.solve import NOTE_SECONDS, cost_note, estimate_seconds
    from tests.conftest import PROBLEMS

    paper = synth.load(PROBLEMS / "liu2018.toml")
    largest = paper.with_values(
        {f"solver.{k}": SECTIONS["solver"][k].hi for k in ("samples", "multistart", "dense_points", "max_refinements")}
    )
    assert estimate_seconds(largest, compile=True) < 600
    note = cost_note(largest)
    assert note is not None and note.startswith("this solve will take up to about ") and " min " in note
    assert estimate_seconds(paper, compile=True) < NOTE_SECONDS and cost_note(paper) is None
    # the estimate grows with each setting
    for key, value in (("samples", 101), ("multistart", 50), ("dense_points", 100001), ("max_refinements", 5)):
        assert estimate_seconds(paper.with_values({f"solver.{key}": value})) > estimate_seconds(paper), key


def test_solve_says_how_long_a_long_solve_will_take(tmp_path, capsys, monkeypatch):
    """The estimate reaches the user before the work: a note on stderr (here with the threshold at 0 s)."""
    import importlib

    from synth.cli import main

    solve_module = importlib.import_module("synth.optimise.solve")

    monkeypatch.setattr(solve_module, "NOTE_SECONDS", 0.0)
    assert main(["solve", str(PROBLEMS / "liu2018.toml"), "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "this solve will take up to about" in err and "multistart" in err


def test_a_long_sweep_says_how_long_before_it_starts(tmp_path, capsys, monkeypatch):
    """3,000 points (within the 20,000 cap) are estimated at minutes and say so first; a small sweep
    is quiet. The estimate is not run here: the runner is stopped at once."""
    import synth
    from synth import api

    problem = synth.load(PROBLEMS / "liu2018.toml")
    big = api.plan_sweep(problem, vary=["torsion_bar_length_max=300mm:500mm:60", "min_stiffness=0.3N/deg:0.6N/deg:50"])
    small = api.plan_sweep(problem, vary=["torsion_bar_length_max=350mm:450mm:3"])
    assert big.total == 3000 and api.sweep_seconds(big) > 5 * 60 and api.sweep_seconds(small) < 30

    class Stop(Exception):
        pass

    def stop(*args, **kwargs):
        raise Stop

    monkeypatch.setattr(api, "run", stop)  # the sweep's runner, as the API calls it
    told = []
    with pytest.raises(Stop):
        api.run_sweep(big, note=told.append)
    assert len(told) == 1 and "this sweep of 3000 solves will take about" in told[0]
