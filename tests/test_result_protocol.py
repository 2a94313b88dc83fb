"""Every public result type follows one protocol (synth.result): a short repr with the status first and
engineering units, an HTML table for notebooks (status, failing checks first, text escaped), report(),
to_json() that survives a JSON round trip (no NaN), to_pandas(what=...) and plot() -> {name: Figure} of
figures of their own (not pyplot's).

Each result comes from the cheapest real call on the shipped problems, once per module.
"""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import synth
from synth.result import Result, ResultMixin, html_summary, json_result
from tests.conftest import CAM_HAND, EXAMPLE, PROBLEMS

#: The tables each type offers through to_pandas(what=...), the default first.
WHATS = {
    "Evaluation": ["curves", "checks", "metrics"],
    "Solution": ["checks", "curves", "metrics"],
    "Simulation": ["series", "metrics"],
    "Verdict": ["requirements", "loops"],
    "Tuning": ["controller", "requirements"],
    "Identification": ["response", "roots"],
    "Calibration": ["dynamics", "response"],
    "SweepResult": ["points", "pareto"],
    "ExportResult": ["checks", "samples", "parts"],
    "CamSolution": ["checks", "metrics", "profile", "curves", "curve"],
    "CamExport": ["checks", "profile"],
}

#: A hand design of the cam LSM (liu2018_cam's requirements): the closed-form lift, cheap to evaluate and export.
CAM_DESIGN = {**CAM_HAND, "tolerances.samples": 200}  # the export's Monte Carlo, small
#: Requirements that design meets (its K(0) is 0: no stiffness bound, no loop), for the export: a design given that
#: fails realises every candidate spring (32 evaluations of the cam, 5 s), one that passes stops at the first few
#: that pass (1 s). The export still fails, on its tolerance yield: a failing check to list first.
LOOP = ("bandwidth_min", "gain_margin_min", "phase_margin_min", "settling_time_max")
CAM_MET = {"requirements.min_stiffness": "0 N/deg", **{f"verification.{k}": None for k in LOOP}}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """One result of each public type, from the shipped problems."""
    from synth.api import plan_sweep, run_sweep

    ex = synth.load(EXAMPLE)
    one = ex.replace(scenarios=ex.scenarios[:1])  # the fixed end alone: the cheapest simulation
    base = synth.load(PROBLEMS / "liu2018.toml")
    quick = base.replace(solver=base.solver.__class__(**{**vars(base.solver), "multistart": 1}))
    # a frequency response of the identified plant (Eq. 60), to identify
    f = np.logspace(-1, 1, 25)
    s = 2j * math.pi * f
    h = np.polyval(ex.plant.numerator, s) / np.polyval(ex.plant.denominator, s)
    csv = tmp_path_factory.mktemp("identify") / "response.csv"
    pd.DataFrame({"frequency_hz": f, "gain": np.abs(h), "phase_deg": np.degrees(np.angle(h))}).to_csv(csv, index=False)
    cam = synth.load(PROBLEMS / "liu2018_cam.toml").with_values(CAM_DESIGN)
    exported = cam.with_values(CAM_MET)
    assert synth.evaluate(exported).passed  # else its export realises every candidate spring (CAM_MET)
    return {
        "Evaluation": synth.evaluate(ex),
        "Solution": synth.solve(quick),
        "Simulation": synth.simulate(one),
        "Verdict": synth.verify(one),
        "Tuning": synth.tune(one, maxiter=2, max_verifications=2),
        "Identification": synth.identify(csv, 1, 4),
        "Calibration": synth.calibrate(ex),
        "SweepResult": run_sweep(plan_sweep(quick, front=2)),
        "ExportResult": synth.export(ex, write=False, simulate=False),
        "CamSolution": synth.evaluate(cam),  # synth.solve's type too (tests/test_cam_api.py: a solve's)
        "CamExport": synth.export(exported, write=False, simulate=False),
    }


def test_every_public_result_type_is_covered(results):
    from synth.dynamics.simulate import Simulation
    from synth.evaluation import Evaluation
    from synth.explore import SweepResult
    from synth.frequency.calibrate import Calibration
    from synth.frequency.identify import Identification
    from synth.frequency.tune import Tuning
    from synth.manufacture import ExportResult
    from synth.manufacture.cam import CamExport
    from synth.optimise.cam import CamSolution
    from synth.optimise.solution import Solution
    from synth.verification import Verdict

    types = (Evaluation, Solution, Simulation, Verdict, Tuning, Identification, Calibration, SweepResult, ExportResult)
    types += (CamSolution, CamExport)  # the cam LSM's (synth.solve, synth.evaluate; synth.export)
    assert {t.__name__ for t in types} == set(results) == set(WHATS)
    for t in types:
        assert issubclass(t, ResultMixin), t
        assert isinstance(results[t.__name__], t)
        assert isinstance(results[t.__name__], Result)  # the runtime-checkable protocol


NAMES = sorted(WHATS)


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.rows, self.text = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "tr":
            self.rows.append([])

    def handle_data(self, data):
        self.text.append(data)
        if self.rows:
            self.rows[-1].append(data)


@pytest.mark.parametrize("name", NAMES)
def test_repr_is_short_with_the_status_first_in_engineering_units(results, name):
    r = results[name]
    text = repr(r)
    status = r._summary()[1]
    assert text.startswith(f"<{name}") and text.endswith(">") and len(text) < 320, text
    # the status is the first thing after the head "<Type name:"
    assert text.split(": ", 1)[1].startswith(status.split(" ")[0]), (text, status)
    assert not re.search(r"\d\.\d{7,}", text), f"SI floats at full precision in {text}"


@pytest.mark.parametrize("name", NAMES)
def test_html_is_a_compact_table_status_then_failing_then_figures(results, name):
    r = results[name]
    title, status, passed, figures, failing = r._summary()
    page = r._repr_html_()
    parser = _Tags()
    parser.feed(page)
    assert set(parser.tags) <= {"table", "caption", "b", "tr", "th", "td"}, "unescaped markup in the table"
    rows = parser.rows
    assert rows[0] == ["status", status]
    assert len(rows) == 1 + len(failing) + len(figures) and len(rows) <= 20
    for row, (check, _) in zip(rows[1:], failing):
        assert row[0] == f"fails: {check}"
    assert passed in (True, False, None)


@pytest.mark.parametrize("name", ["ExportResult", "CamExport"])
def test_the_failing_checks_come_first_where_something_fails(results, name):
    r = results[name]  # the example's design and the cam's hand design fail their tolerance yield as built
    assert not r.passed
    parser = _Tags()
    parser.feed(r._repr_html_())
    assert parser.rows[1][0].startswith("fails: ")


def test_html_escapes_text():
    page = html_summary("<script>", "FAILED <b>", False, [("a&b", "<i>x</i>")], [("c", "1 < 2")])
    assert "<script>" not in page and "&lt;script&gt;" in page and "&lt;i&gt;" in page and "1 &lt; 2" in page


@pytest.mark.parametrize("name", NAMES)
def test_report_is_text(results, name):
    text = results[name].report()
    assert isinstance(text, str) and text.startswith("synth ") and "\n" in text


@pytest.mark.parametrize("name", NAMES)
def test_to_json_round_trips_without_nan(results, name):
    r = results[name]
    obj = r.to_json()
    text = json.dumps(obj, allow_nan=False)  # raises on NaN or infinity
    assert json.loads(text) == obj
    if name in ("Evaluation", "Simulation", "Verdict", "CamSolution"):
        assert obj["passed"] == r.passed


def test_to_json_nulls_non_finite_values_and_says_where():
    class R:
        @json_result
        def to_json(self):
            return {"a": float("nan"), "inner": Inner().to_json(), "t": (1, np.float64(2.5))}

    class Inner:
        @json_result
        def to_json(self):
            return {"b": float("inf")}

    obj = R().to_json()
    assert obj["a"] is None and obj["inner"] == {"b": None} and obj["t"] == [1, 2.5]
    # the note of synth.io.dumps_json, at the top only
    assert obj["non_finite"]["keys"] == ["a", "inner.b"]
    assert json.loads(json.dumps(obj, allow_nan=False)) == obj

    held = {"x": [1.5, "a", None, True]}

    class Plain:
        @json_result
        def to_json(self):
            return held

    assert Plain().to_json() is held  # JSON as it is: the same objects, not a copy


@pytest.mark.parametrize("name", NAMES)
def test_to_pandas_gives_each_table_and_refuses_others(results, name):
    r = results[name]
    assert isinstance(r.to_pandas(), pd.DataFrame)
    for what in WHATS[name]:
        df = r.to_pandas(what=what)
        assert isinstance(df, pd.DataFrame), what
    with pytest.raises(ValueError, match="what must be"):
        r.to_pandas(what="nonsense")


def test_to_pandas_agrees_with_the_result(results):
    ev = results["Evaluation"]
    curves = ev.to_pandas("curves")
    assert len(curves) == len(ev.curve["q"]) and curves["force_error"].abs().max() == pytest.approx(
        ev.metrics["max_force_error"]
    )
    sim = results["Simulation"]
    assert list(sim.to_pandas("metrics").index) == [r.scenario.name for r in sim.results]
    assert len(results["SweepResult"].to_pandas()) == len(results["SweepResult"].frame)
    roots = results["Identification"].to_pandas("roots")
    assert (roots["kind"] == "pole").sum() == 4
    cam = results["CamSolution"]
    curves = cam.to_pandas("curves")
    assert len(curves) == cam.problem.solver.dense_points
    assert curves["force_error"].abs().max() == pytest.approx(cam.metrics["max_force_error"], rel=1e-9, abs=1e-9)
    assert curves["follower_force"].max() == pytest.approx(cam.metrics["follower_force_max"], rel=1e-12)
    assert curves["pressure_angle"].max() == pytest.approx(cam.metrics["pressure_angle_max"], rel=1e-12)
    assert set(cam.to_pandas("checks").index) == {c.name for c in cam.checks}
    assert cam.to_pandas("metrics").loc["contact_stress_max", "unit"] == "Pa"


@pytest.mark.parametrize("name", NAMES)
def test_plot_gives_figures_of_their_own_by_name(results, name):
    import sys

    figs = results[name].plot()
    assert isinstance(figs, dict) and figs, "nothing drawn"
    pyplot = sys.modules.get("matplotlib.pyplot")
    before = set(pyplot.get_fignums()) if pyplot else set()
    for key, fig in figs.items():
        assert isinstance(key, str) and isinstance(fig, Figure), key
        assert fig.canvas.manager is None, f"{key} is pyplot's figure"
        assert fig.axes, key
    assert (set(pyplot.get_fignums()) if pyplot else set()) == before


def test_design_reprs_in_engineering_units():
    design = synth.load(EXAMPLE).design  # the file gives T' = 2.52 N*m/deg, l_st = 77.0221 mm, k = 18 N/mm
    text = repr(design)
    assert "T_prime=2.52 N*m/deg" in text and "l_st=77.0221 mm" in text and "k=18 N/mm" in text
    assert "d=9.4 mm" in text and "n_springs=8" in text and "phi=0 deg" in text
    # q_st = F_st R / T' (the file's working point: 500 N at R = 100 mm), in degrees
    q_st = 500 * 0.1 / (2.52 * 180 / math.pi) * 180 / math.pi
    shown = float(re.search(r"q_st=([\d.]+) deg", text).group(1))
    assert shown == pytest.approx(q_st, rel=1e-5)
    assert not re.search(r"\d\.\d{7,}", text)


@pytest.mark.parametrize("what", [["checks"], {"checks": 1}, None, 5])
def test_pick_frame_refuses_a_non_name_with_the_same_clear_error(what):
    from synth.result import pick_frame

    with pytest.raises(ValueError, match="what must be one of 'checks', 'parts'"):
        pick_frame(what, {"checks": lambda: 1, "parts": lambda: 2})
