"""Units in the user's terms (issue 17, item 8): a stroke as a sling travel, stiffness bounds in N/mm,
limits shown in the unit the file wrote, a cap that says what to change, "did you mean" for every key."""

from __future__ import annotations

import copy
import json
import math
import tomllib

import pytest

import synth
from synth.cli import main
from synth.errors import ProblemError
from synth.problem import load_problem
from synth.problem.axes import parse_axis
from synth.problem.schema import SECTIONS
from synth.problem.values import closest
from tests.conftest import EXAMPLE, PROBLEMS, write_problem

DEG = math.pi / 180
MM = 1e-3


@pytest.fixture(scope="module")
def tables():
    """liu2018.toml's tables (requirements and envelope, design free)."""
    return tomllib.loads((PROBLEMS / "liu2018.toml").read_text())


@pytest.fixture(scope="module")
def example_tables():
    """liu2018_example.toml's tables (with its [design])."""
    return tomllib.loads(EXAMPLE.read_text())


def changed(base: dict, **keys) -> dict:
    """A deep copy of tables with dotted keys set (``requirements__stroke="100 mm"``)."""
    data = copy.deepcopy(base)
    for dotted, value in keys.items():
        section, _, key = dotted.partition("__")
        data.setdefault(section, {})[key] = value
    return data


def refusal(data) -> ProblemError:
    with pytest.raises(ProblemError) as err:
        synth.load(data)
    return err.value


# -- a stroke and a control window as a sling travel --------------------------------------------------


def test_a_stroke_given_as_a_sling_travel_is_the_travel_over_the_reel_radius(tables):
    p = synth.load(changed(tables, requirements__stroke="100 mm", envelope__reel_radius="70 mm"))
    assert p.requirements.stroke == pytest.approx(100 / 70, rel=1e-15)  # 1.428571 rad, L / R by hand
    w = synth.load(changed(tables, requirements__control_window="10 mm"))
    assert w.requirements.control_window == pytest.approx(10 / 100, rel=1e-15)  # R = 100 mm in liu2018


def test_100_mm_on_a_60_mm_reel_is_1_667_rad_and_the_error_names_the_reel_that_would_do(tables):
    p = synth.load(changed(tables, requirements__stroke="100 mm", envelope__reel_radius="60 mm"))
    assert p.requirements.stroke == pytest.approx(1.6667, abs=1e-4)  # 100 / 60 by hand
    # 200 mm / 60 mm = 3.333 rad, beyond the half turn (pi) the stroke may span; pi R >= 200 mm needs R >= 63.66 mm
    err = refusal(changed(tables, requirements__stroke="200 mm", envelope__reel_radius="60 mm"))
    text = str(err)
    assert err.key == "requirements.stroke"
    assert "found 200 mm (3.33333 rad at the reel radius of 60 mm)" in text, text
    assert "a reel radius (envelope.reel_radius) of at least 64 mm" in text, text
    assert "at most 188.496 mm" in text and "180 deg" in text, text  # the cap as a travel: pi * 60 mm
    # the reel radius named is enough, and the one below it is not (the advice is the least whole mm)
    ok = synth.load(changed(tables, requirements__stroke="200 mm", envelope__reel_radius="64 mm"))
    assert ok.requirements.stroke == pytest.approx(200 / 64) and ok.requirements.stroke <= math.pi
    refusal(changed(tables, requirements__stroke="200 mm", envelope__reel_radius="63 mm"))


def test_the_over_cap_stroke_is_one_line_and_exit_2(tmp_path, capsys):
    text = (
        EXAMPLE.read_text()
        .replace('stroke = "15 deg"', 'stroke = "200 mm"')
        .replace('reel_radius = "100 mm"', 'reel_radius = "60 mm"')
    )
    path = write_problem(tmp_path, text)
    assert main(["evaluate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(path) in err and "requirements.stroke" in err and "at least 64 mm" in err, err


def test_a_travel_stroke_writes_back_as_written_and_reads_back_to_the_same_angle(example_tables, tmp_path):
    p = synth.load(changed(example_tables, requirements__stroke="26.18 mm"))
    assert p.requirements.stroke == pytest.approx(0.2618, rel=1e-12)
    data = p.replace(design=p.design, design_given=()).to_dict()  # what solution.json is made of
    assert data["requirements"]["stroke"] == "26.18 mm"
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(data))
    again = load_problem(path)
    assert again.requirements.stroke == p.requirements.stroke  # exactly
    assert again.design == p.design and again.requirements == p.requirements


def test_a_travel_stroke_follows_a_changed_reel_radius(tables):
    p = synth.load(changed(tables, requirements__stroke="26.18 mm"))
    q = p.with_values({"envelope.reel_radius": "80 mm"})
    assert q.requirements.stroke == pytest.approx(26.18 / 80, rel=1e-14)
    # a stroke given as an angle stays the angle
    a = synth.load(tables).with_values({"envelope.reel_radius": "80 mm"})
    assert a.requirements.stroke == pytest.approx(15 * DEG, rel=1e-14)


def test_a_reel_radius_sweep_converts_the_travel_stroke_per_point(tables):
    from synth.explore.plan import Plan  # lazy: the sweep's plan (the optimiser's imports)

    data = changed(tables, requirements__stroke="26.18 mm", sweep__vary=["reel_radius=60mm,80mm,100mm"])
    p = synth.load(data)
    groups = Plan(p, p.sweep).groups
    strokes = {round(g.inputs["envelope.reel_radius"], 9): g.problem.requirements.stroke for g in groups}
    assert strokes == pytest.approx({0.06: 26.18 / 60, 0.08: 26.18 / 80, 0.1: 26.18 / 100}, rel=1e-14)
    # and a travel axis beside the reel radius axis: each point's stroke is its travel over its radius
    both = changed(tables, sweep__vary=["reel_radius=60mm,100mm", "stroke=10mm,20mm"])
    p2 = synth.load(both)
    assert [ax.key for ax in p2.sweep.vary] == ["envelope.reel_radius", "requirements.stroke_travel"]
    for g in Plan(p2, p2.sweep).groups:
        R, L = g.inputs["envelope.reel_radius"], g.inputs["requirements.stroke_travel"]
        assert g.problem.requirements.stroke == pytest.approx(L / R, rel=1e-14)


def test_a_sweep_point_beyond_the_cap_names_its_axis_and_the_reel_radius(tables):
    from synth.explore.plan import Plan  # lazy: the sweep's plan (the optimiser's imports)

    p = synth.load(changed(tables, requirements__stroke="200 mm", sweep__vary=["reel_radius=60mm,100mm"]))
    with pytest.raises(ProblemError) as err:
        Plan(p, p.sweep)
    text = str(err.value)
    assert "reel_radius=0.06 m" in text and "found 200 mm (3.33333 rad" in text and "at least 64 mm" in text, text


def test_an_axis_of_mixed_forms_is_refused_and_an_axis_range_shows_its_unit():
    with pytest.raises(ProblemError, match="sling travel"):
        parse_axis("stroke=10deg,50mm")
    with pytest.raises(ProblemError) as err:
        parse_axis("stroke=10deg,200deg")
    assert "at most 180 deg" in str(err.value) and "found 200 deg" in str(err.value)
    assert parse_axis("stroke=50mm:100mm:3").values == pytest.approx((0.05, 0.075, 0.1))


# -- stiffness bounds in N/mm -------------------------------------------------------------------------


def test_min_stiffness_in_n_per_mm_is_the_rate_times_the_reel_radius(tables):
    # by hand: K [N/rad] = k [N/m] * R [m]: 0.258 N/mm = 258 N/m at R = 0.1 m gives 25.8 N/rad = 0.4503 N/deg
    p = synth.load(changed(tables, requirements__min_stiffness="0.258 N/mm"))
    assert p.requirements.min_stiffness == pytest.approx(258 * 0.1, rel=1e-14)
    assert p.requirements.min_stiffness * DEG == pytest.approx(0.45, abs=5e-4)  # the paper's 0.45 N/deg
    q = synth.load(changed(tables, requirements__min_stiffness="0.258 N/mm", envelope__reel_radius="60 mm"))
    assert q.requirements.min_stiffness == pytest.approx(258 * 0.06, rel=1e-14)
    assert q.to_dict()["requirements"]["min_stiffness"] == "0.258 N/mm"
    assert q.with_values({"envelope.reel_radius": "120 mm"}).requirements.min_stiffness == pytest.approx(258 * 0.12)


def test_every_stiffness_key_takes_n_per_mm():
    from synth.problem.reader import _Reader

    keys = [(s, k) for s, table in SECTIONS.items() for k, spec in table.items() if spec.kind == "stiffness"]
    assert ("requirements", "min_stiffness") in keys
    for section, key in keys:
        rd = _Reader("<test>")
        rd.reel_radius = 0.08
        spec = SECTIONS[section][key]
        assert rd.value({key: "0.3 N/mm"}, section, key, spec) == pytest.approx(300 * 0.08)
        assert rd.value({key: "0.2 N*m/deg"}, section, key, spec) == pytest.approx(0.2 / DEG / 0.08)
        assert rd.value({key: "0.45 N/deg"}, section, key, spec) == pytest.approx(0.45 / DEG)


def test_a_stiffness_axis_in_n_per_mm_is_converted_per_point(tables):
    ax = parse_axis("min_stiffness=0.2N/mm,0.3N/mm")
    assert ax.key == "requirements.min_stiffness_linear" and ax.values == pytest.approx((200.0, 300.0))
    p = synth.load(tables).with_values({ax.key: ax.text(ax.values[1]), "envelope.reel_radius": "80 mm"})
    assert p.requirements.min_stiffness == pytest.approx(300 * 0.08)


# -- limits in the unit the file wrote ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("requirements__stroke", "195.5 deg", ("at most 180 deg", "found 195.5 deg")),
        ("requirements__stroke", 3.2, ("at most 3.14159", "found 3.2 rad")),  # a bare number: SI
        ("envelope__hinge_gap_min", "-5 mm", ("a length >= 0", "found -5 mm")),
        ("verification__phase_margin_min", "200 deg", ("between -183.346 deg and 183.346 deg", "found 200 deg")),
        ("requirements__control_window", "30 deg", ("at most the stroke", "found 30 deg > 15 deg")),
        ("requirements__control_window", "30 mm", ("at most the stroke", "30 mm > 15 deg (17.1887 deg > 15 deg)")),
    ],
)
def test_a_limit_error_shows_the_unit_the_file_wrote(tables, key, value, words):
    text = str(refusal(changed(tables, **{key: value})))
    assert all(w in text for w in words), text


# -- did you mean, for every key ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "value", "where", "meant"),
    [
        ("springs__spring_count", 8, "springs.spring_count", "did you mean 'count'"),
        ("springs__n_springs", 8, "springs.n_springs", "did you mean 'count'"),
        ("requirements__min_stifness", "1 N/deg", "requirements.min_stifness", "did you mean 'min_stiffness'"),
        ("requirements__reel_radius", "1 mm", "requirements.reel_radius", "is a key of [envelope]"),
        ("controller__Kp", 1.0, "controller.Kp", "did you mean 'P'"),
        ("tolerances__spring_k", "5 %", "tolerances.spring_k", "did you mean 'k'"),
        ("variables__spring_rate", "1 N/mm", "variables.spring_rate", "did you mean 'k'"),
        ("solver__multi_start", 3, "solver.multi_start", "did you mean 'multistart'"),
        ("objective__weights", {"energy": 1.0}, "objective.weights.energy", "did you mean 'spring_energy'"),
        ("requirment__stroke", "1 deg", "[requirment]", "did you mean 'requirements'"),
        ("sweep__vary", ["reel_raduis=60mm,80mm"], "sweep.vary", "did you mean 'reel_radius'"),
        ("sweep__vary", ["spring_count=6,8"], "sweep.vary", "did you mean 'springs.count'"),
    ],
)
def test_an_unknown_key_anywhere_gets_did_you_mean(tables, key, value, where, meant):
    err = refusal(changed(tables, **{key: value}))
    assert err.key == where and meant in str(err), str(err)


def test_scenario_keys_and_changed_keys_get_did_you_mean(tables):
    data = changed(tables)
    data["scenarios"] = [{"name": "a", "kind": "step", "durations": "1 s"}]
    assert "did you mean 'duration'" in str(refusal(data))
    with pytest.raises(ProblemError, match="did you mean 'count'"):
        synth.load(tables).with_values({"springs.spring_count": 6})
    with pytest.raises(ProblemError, match="did you mean 'reel_radius'"):
        parse_axis("reel_raduis=60mm,80mm")
    with pytest.raises(ProblemError, match="did you mean 'sine_2hz'"):
        synth.load(PROBLEMS / "liu2018.toml").with_values({"scenarios.sine_2hzz.duration": "1 s"})


def test_closest_only_proposes_what_is_near():
    assert closest("gain_margin_min", SECTIONS["controller"]) is None  # no controller key is meant
    assert closest("zzz", SECTIONS["requirements"]) is None
    assert closest("R", SECTIONS["envelope"]) == "reel_radius" and closest("r", SECTIONS["envelope"]) == "r_min"


# -- last round's leftovers ---------------------------------------------------------------------------


def test_a_phi_bound_of_round_off_size_is_zero(tables):
    p = synth.load(changed(tables, variables__phi="1e-17 rad"))
    assert p.variables["phi"] == (0.0, 0.0, 0.0)
    q = synth.load(changed(tables, springs__count=8, variables__phi={"min": "-1e-17 rad", "max": "5 deg"}))
    assert q.variables["phi"][:2] == (0.0, pytest.approx(5 * DEG))


def test_a_signed_tolerance_is_refused_and_deviations_in_percent_are_read(example_tables):
    err = refusal(changed(example_tables, tolerances__k="-5 %"))
    assert err.key == "tolerances.k" and "a sign alone is no band" in str(err) and "['-5 %', '0 %']" in str(err)
    assert "a sign alone" in str(refusal(changed(example_tables, tolerances__l_st="-0.1 mm")))
    sym = synth.load(changed(example_tables, tolerances__k="+-5 %")).tolerances.bands["k"]
    assert (sym.lower, sym.upper, sym.relative) == (-0.05, 0.05, True)
    p = synth.load(changed(example_tables, tolerances__k=["-5 %", "0 %"]))
    band = p.tolerances.bands["k"]
    assert (band.lower, band.upper, band.relative) == (-0.05, 0.0, True)
    assert synth.load(p.to_dict()).tolerances == p.tolerances  # an uneven band in % reads back
