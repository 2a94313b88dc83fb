"""The built unit's hinge friction (issue "The built unit", item 1): the hysteresis band of the force law,
the built force error, the registry's requirements and the solve that minimises what a built unit shows.

Every figure is checked by a route of its own: the hinge angles of each spring from its hinge coordinates
(atan2), their rates by central differences, each pin's friction torque times its relative rotation summed
by virtual work; never the model's closed-form swing rates.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import synth
from synth.cli import main
from tests.conftest import EXAMPLE, PROBLEMS, write_problem

MU_PLAIN, MU_NEEDLE = 0.10, 0.0025


def _independent_hysteresis(design, q, mu_pin, pin_diameter, mu_guide=0.0, transverse=0.0, h=1e-6):
    """H(q) by virtual work on each spring's hinge coordinates (numpy, finite differences), N."""
    n = int(design.n_springs)
    e, r, phi = design.e, design.r, design.phi
    signs = [1.0] * (n // 2) + [-1.0] * (n // 2) if n % 2 == 0 else [0.0] * n

    def axis(qq, s):  # the spring's axis: its angle against the frame and its length
        outer = np.array([e, 0.0])
        inner = np.stack([r * np.cos(qq + s * phi), r * np.sin(qq + s * phi)])
        v = inner - outer[:, None]
        return np.unwrap(np.arctan2(v[1], v[0])), np.hypot(v[0], v[1])

    torque = np.zeros_like(q)
    for s in signs:
        _, l_now = axis(q, s)
        a_up, l_up = axis(q + h, s)
        a_dn, l_dn = axis(q - h, s)
        swing_frame = (a_up - a_dn) / (2 * h)  # the axis against the frame (outer pin)
        swing_disc = swing_frame - 1.0  # against the disc, which turns with q (inner pin)
        length_rate = (l_up - l_dn) / (2 * h)
        l_ref = math.sqrt(r * r + e * e - 2 * e * r * math.cos(phi))
        force = design.k * (design.l0 - design.l_st + l_ref - l_now)
        pins = mu_pin * pin_diameter / 2 * (np.abs(swing_frame) + np.abs(swing_disc))
        torque += np.abs(force) * (pins + mu_guide * transverse * np.abs(length_rate))
    return torque / design.R


@pytest.fixture(scope="module")
def bearings():
    """The paper's design evaluated with each bearing (and a plain one with guide rods)."""
    base = synth.load(EXAMPLE)
    out = {b: synth.evaluate(base.with_values({"hinges.bearing": b})) for b in ("ideal", "needle", "plain")}
    out["rod"] = synth.evaluate(base.with_values({"hinges.bearing": "plain", "hinges.guide": "rod"}))
    return out


def test_the_hysteresis_is_the_virtual_work_of_the_pins_and_guides(bearings):
    for name, mu, guide in (("plain", MU_PLAIN, 0.0), ("needle", MU_NEEDLE, 0.0), ("rod", MU_PLAIN, 0.15 * 0.05)):
        ev = bearings[name]
        hinges = ev.problem.hinges
        d_pin = synth.materials.pin_diameter(hinges.bearing, ev.problem.springs.max_load)
        q = ev.curve["q"]
        mine = _independent_hysteresis(ev.design, q, mu, d_pin, 0.15 if guide else 0.0, 0.05 if guide else 0.0)
        np.testing.assert_allclose(ev.curve["hysteresis"], mine, rtol=1e-2)
        assert ev.metrics["hysteresis_max"] == pytest.approx(mine.max(), rel=1e-2)
        built = np.max(np.abs(ev.curve["force_error"]) + mine)
        assert ev.metrics["max_force_error_built"] == pytest.approx(built, rel=1e-2)
    assert bearings["ideal"].metrics["hysteresis_max"] == 0.0
    assert bearings["ideal"].metrics["max_force_error_built"] == bearings["ideal"].metrics["max_force_error"]


def test_the_split_offset_layout_hysteresis_is_the_virtual_work_too():
    problem = synth.load(EXAMPLE).with_values({"hinges.bearing": "plain", "design.phi": "12 deg"})
    ev = synth.evaluate(problem)
    q = ev.curve["q"]
    mine = _independent_hysteresis(ev.design, q, MU_PLAIN, synth.materials.pin_diameter("plain", 600.0))
    np.testing.assert_allclose(ev.curve["hysteresis"], mine, rtol=1e-2)


def test_plain_bushings_give_the_hysteresis_the_review_estimated():
    """The review's hand figure: 8 springs of about 420 N on 8 mm pins (4 mm radius), mu 0.1, each axis
    swinging 0.43 rad against the frame and 1.43 rad against the disc per radian of q: about 2.5 N*m at the
    LSM, 25 N at the sling (R = 100 mm)."""
    problem = synth.load(EXAMPLE).with_values({"hinges.bearing": "plain", "hinges.pin_diameter": "8 mm"})
    ev = synth.evaluate(problem)
    d = ev.design
    f0 = d.k * (d.l0 - d.l_st)
    hand = 8 * f0 * MU_PLAIN * 0.004 * (d.r / (d.e - d.r) + d.e / (d.e - d.r)) / d.R
    h0 = float(np.interp(0.0, ev.curve["q"], ev.curve["hysteresis"]))
    assert h0 == pytest.approx(hand, rel=1e-6)
    assert 24 < h0 < 26


def test_the_built_error_orders_the_bearings(bearings):
    m = {b: bearings[b].metrics for b in bearings}
    assert (
        m["ideal"]["max_force_error_built"] < m["needle"]["max_force_error_built"] < m["plain"]["max_force_error_built"]
    )
    assert m["rod"]["hysteresis_max"] > m["plain"]["hysteresis_max"]
    # needle bearings: tens of times less than plain bushings at the same load
    assert m["plain"]["hysteresis_max"] > 20 * m["needle"]["hysteresis_max"]


def test_evaluate_json_gives_the_band_and_the_built_error(tmp_path, capsys):
    path = write_problem(tmp_path, EXAMPLE.read_text() + '\n[hinges]\nbearing = "plain"\n')
    # exit 1: plain bushings' band (+-15 N) is far above the fixed-end error the loop may leave (0.5 N)
    assert main(["evaluate", str(path), "--json", "--out", str(tmp_path / "out")]) == 1
    obj = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in obj["checks"] if not c["ok"]] == ["hysteresis_fixed_end"]
    m, c = obj["metrics"], obj["curve"]
    assert {"hysteresis_max", "max_force_error_built", "max_force_error_built_window"} <= set(m)
    assert len(c["hysteresis"]) == len(c["q"]) == len(c["force_error"])
    fe, h = np.array(c["force_error"]), np.array(c["hysteresis"])
    assert m["max_force_error_built"] == pytest.approx(np.max(np.abs(fe) + h), rel=1e-9)
    assert m["hysteresis_max"] == pytest.approx(h.max(), rel=1e-12) and h.min() > 0


def test_the_built_measure_is_the_default_with_hinges_and_refused_without(tmp_path):
    text = EXAMPLE.read_text()
    with_hinges = synth.load(write_problem(tmp_path, text + '\n[hinges]\nbearing = "needle"\n'))
    assert with_hinges.objective.force_error_measure == "built"
    assert synth.load(EXAMPLE).objective.force_error_measure == "max"
    # "built" without [hinges]: ideal hinges, H = 0 (a problem whose [hinges] is removed stays valid)
    plain = synth.load(EXAMPLE).with_values({"objective.force_error_measure": "built"})
    m = synth.evaluate(plain).metrics
    assert m["max_force_error_built"] == m["max_force_error"] and with_hinges.replace(hinges=None).hinges is None
    with pytest.raises(synth.ProblemError, match="hinges.bearing"):
        synth.load(EXAMPLE).with_values({"hinges.bearing": "teflon"})
    with pytest.raises(synth.ProblemError, match="hinges.bearing"):
        synth.load(write_problem(tmp_path, text + '\n[hinges]\nguide = "rod"\n', "g.toml"))


def test_the_built_requirements_hold_the_built_error(bearings):
    ev = bearings["plain"]
    limit = ev.metrics["max_force_error_built"]
    for factor, ok in ((1.01, True), (0.99, False)):
        problem = ev.problem.with_values({"requirements.max_force_error_built": f"{limit * factor} N"})
        check = synth.evaluate(problem).check("max_force_error_built")
        assert check.passed is ok
        assert abs(check.value) == pytest.approx(limit, rel=1e-9)
    window = ev.metrics["max_force_error_built_window"]
    problem = ev.problem.with_values({"requirements.max_force_error_built_window": f"{window * 0.99} N"})
    assert not synth.evaluate(problem).check("max_force_error_built_window").passed


def test_the_smooth_friction_of_the_nlp_is_above_the_exact_and_close():
    from synth.model import friction

    d = synth.load(EXAMPLE).design.replace(phi=0.2)
    q = np.linspace(-0.3, 0.3, 101)
    exact = np.array([float(friction.hysteresis(d, x, 4e-4, 7.5e-3)) for x in q])
    smooth = np.array([float(friction.hysteresis(d, x, 4e-4, 7.5e-3, 1e-4)) for x in q])
    assert np.all(smooth >= exact) and np.max(smooth - exact) < 1e-3 * exact.max()


@pytest.fixture(scope="module")
def phi_solutions():
    base = synth.load(PROBLEMS / "liu2018_phi.toml")
    frictionless = synth.solve(base.with_values({"objective.force_error_measure": "max"}))
    plain = base.with_values(  # the fixed-end allowance above plain bushings' +-14 N band (hysteresis_fixed_end)
        {
            "hinges.bearing": "plain",
            "objective.force_error_measure": "built",
            "verification.steady_state_error_max": "20 N",
        }
    )
    return frictionless, plain, synth.solve(plain)


def test_solving_for_the_built_error_moves_the_optimum_and_lowers_it(phi_solutions):
    frictionless, plain, built = phi_solutions
    assert frictionless.status == built.status == "optimal"
    ours = built.evaluation.metrics["max_force_error_built"]
    theirs = synth.evaluate(plain, frictionless.design).metrics["max_force_error_built"]
    assert ours < theirs - 1.0  # N: the frictionless optimum is not the built unit's optimum
    a, b = frictionless.design.to_dict(), built.design.to_dict()
    assert abs(a["k"] - b["k"]) / a["k"] > 0.05  # the optimum moved (softer springs: less pin load)
    assert built.objective == pytest.approx(ours, rel=1e-9)
    # and the frictionless optimum is still the best frictionless force error
    assert frictionless.evaluation.metrics["max_force_error"] < built.evaluation.metrics["max_force_error"]


def test_the_readme_lists_every_requirement_and_section():
    """The README's tables cannot drift from the registry and the schema (each requirement and each
    problem-file section, the new [hinges] and [duty] among them, has its row)."""
    from synth.problem.schema import SECTIONS
    from synth.requirements import CAM, DEFAULT
    from tests.conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    missing = [r.name for registry in (DEFAULT, CAM) for r in registry if f"| `{r.name}` |" not in readme]
    assert not missing, missing  # the cam's requirements (synth.requirements.CAM) have their rows too
    sections = [s for s in SECTIONS if f"| `[{s}]` |" not in readme]
    assert not sections, sections


def test_the_tolerance_acceptance_limit_is_on_the_built_error_with_hinges():
    from synth.manufacture.springs import designed_spring
    from synth.manufacture.tolerances import acceptance_problem

    base = synth.load(EXAMPLE).with_values({"tolerances.max_force_error": "50 N"})
    spring = designed_spring(synth.materials.SPRING_WIRES["EN10270-1-SH"], 4.5e-3, 31.4e-3, 7.5, 0.1)
    assert acceptance_problem(base, spring).requirements.max_force_error == 50.0
    built = base.with_values({"hinges.bearing": "plain"})
    accepted = acceptance_problem(built, spring).requirements
    assert accepted.max_force_error_built == 50.0 and accepted.max_force_error is None


def test_the_shipped_built_problem_is_solved_for_its_bearings():
    """problems/liu2018_built.toml (plain bushings and guide rods): its optimum has a lower built error than
    the frictionless optimum of the same problem built with the same bearings (the figures of its header)."""
    problem = synth.load(PROBLEMS / "liu2018_built.toml")
    assert problem.objective.force_error_measure == "built" and problem.hinges.guide == "rod"
    built = synth.solve(problem)
    frictionless = synth.solve(problem.with_values({"objective.force_error_measure": "max"}))
    ours = built.evaluation.metrics
    theirs = synth.evaluate(problem, frictionless.design).metrics
    assert built.status == frictionless.status == "optimal"
    assert ours["max_force_error_built"] == pytest.approx(22.9, abs=0.1)
    assert theirs["max_force_error_built"] == pytest.approx(32.65, abs=0.1)
    assert theirs["max_force_error"] == pytest.approx(5.12, abs=0.01)
    assert theirs["max_force_error"] < ours["max_force_error"]  # the built optimum gives up |FE| for less H


def test_the_export_uses_the_pin_the_optimum_was_found_with(tmp_path):
    """The buildable problem's springs.max_load is the chosen spring's own F_max (959.8 N here, against the
    problem's 600 N): its pin, seats and hysteresis must still be those of the pin solve optimised with."""
    text = EXAMPLE.read_text() + '\n[hinges]\nbearing = "plain"\n'
    problem = synth.load(write_problem(tmp_path, text))
    sized = synth.materials.pin_diameter("plain", problem.springs.max_load)
    result = synth.export(problem, write=False, verify=False)
    friction = result.sheet["hinges"]["friction"]
    assert friction["pin_diameter"] == sized == result.sheet["hinges"]["seats"]["pin_diameter"] == 0.005
    assert result.build.problem.springs.max_load > 900  # the spring's own F_max: a larger pin if sized there
    h = _independent_hysteresis(result.build.design, result.evaluation.curve["q"], MU_PLAIN, sized)
    assert friction["hysteresis_max"] == pytest.approx(h.max(), rel=1e-2)
    assert result.sheet["hinges"]["pin_design_load"] == "600.0 N"  # as the problem file writes it
    assert "least pin for 600 N (hinges.pin_design_load)" in friction["sources"]["pin_diameter"]


@pytest.mark.parametrize(
    ("values", "key"),
    [
        ({"hinges.bearing": "ideal", "hinges.friction_coefficient": 0.2}, "hinges.friction_coefficient"),
        ({"hinges.bearing": "plain", "hinges.guide_friction_coefficient": 0.5}, "hinges.guide_friction_coefficient"),
        ({"duty.cycles": 1e6, "duty.temperature": 300}, "duty.temperature"),
        ({"duty.cycles": 1e6, "duty.scenario": "excitation_grid"}, "duty.scenario"),
        ({"dynamics.J2_assemblies": "1 kg*m^2"}, "dynamics.J2_assemblies"),
    ],
)
def test_contradicting_or_absurd_hinge_and_duty_values_are_refused_at_load(values, key):
    """The hostile round's findings: each a one-line ProblemError naming the key, before anything runs."""
    with pytest.raises(synth.ProblemError, match=key.replace(".", r"\.")) as err:
        synth.load(EXAMPLE).with_values(values)
    assert len(str(err.value).splitlines()) == 1


def test_a_given_pin_too_thin_for_its_load_fails_the_export_checks(tmp_path):
    """A 2 mm pin under ~420 N: 67 MPa of double shear passes 100 MPa, but 105 MPa of bushing pressure is far
    above 25 MPa; a 1 mm pin fails both. The default pin (5 mm at 600 N) passes both."""
    from synth.manufacture.hinges import built_geometry
    from synth.manufacture.springs import designed_spring

    base = synth.load(EXAMPLE)
    spring = designed_spring(synth.materials.SPRING_WIRES["EN10270-1-SH"], 4.5e-3, 31.4e-3, 7.5, 0.1)
    for pin, shear_ok, pressure_ok in (("1 mm", False, False), ("2 mm", True, False), (None, True, True)):
        values = {"hinges.bearing": "plain"} | ({"hinges.pin_diameter": pin} if pin else {})
        problem = base.with_values(values)
        checks = {c.name: c for c in built_geometry(problem, problem.design, spring).checks()}
        d = checks["pin_shear"].value and (2 * 413.6 / (math.pi * checks["pin_shear"].value)) ** 0.5
        assert checks["pin_shear"].passed is shear_ok and checks["pin_bearing_pressure"].passed is pressure_ok
        assert d == pytest.approx({"1 mm": 1e-3, "2 mm": 2e-3, None: 5e-3}[pin], rel=1e-3)
        assert checks["pin_shear"].key == "hinges.pin_diameter"


def test_solve_refuses_hinges_whose_friction_band_the_fixed_end_cannot_hold():
    """With [dynamics] the loop limit-cycles across the friction band at a fixed end (tests/test_simulate_friction):
    solve holds H(0) <= steady_state_error_max (0.5 N), so plain bushings are infeasible there, named; needle
    bearings with guide rods are pushed to H(0) = 0.5 N, and that design passes verify (fixed end included)."""
    base = synth.load(PROBLEMS / "liu2018_phi.toml").with_values({"objective.force_error_measure": "built"})
    plain = synth.solve(base.with_values({"hinges.bearing": "plain"}))
    assert plain.status == "infeasible" and "hysteresis_fixed_end" in plain.message
    rods = base.with_values({"hinges.bearing": "needle", "hinges.guide": "rod"})
    solved = synth.solve(rods)
    h0 = float(np.interp(0.0, solved.evaluation.curve["q"], solved.evaluation.curve["hysteresis"]))
    assert solved.status == "optimal" and h0 <= 0.5 * (1 + 1e-6)
    assert synth.verify(rods, solved.design).passed
