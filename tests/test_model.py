"""The LSM model: the paper's numbers, closed forms and physics identities."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synth.evaluation import fit_force_polynomial
from synth.model import Design, design_from_vector, design_vector, lsm, torsion_bar

DEG = math.pi / 180


def test_cubic_fit_of_the_example_reproduces_eq_41(example):
    """F ~ 0.01 q^3 + 0.45 q + 500 over +-5 deg (q in deg, F in N), Eq. 41-42."""
    c3, c2, c1, c0 = fit_force_polynomial(example.design, 5 * DEG)
    assert c1 == pytest.approx(0.45, rel=0.01)
    assert c3 == pytest.approx(0.01, rel=0.1)
    assert abs(c2) < 1e-9
    assert c0 == pytest.approx(500.0, rel=1e-6)


def test_ideal_energy_bound_of_table_1(tmp_path):
    """V_ideal = T' q_H^2 / 2 = 25 pi / 16 J for T' = 2.5 N*m/deg, q_H = 15 deg (Table 1), as evaluate reports it."""
    from synth.evaluation import evaluate
    from synth.problem import load_problem
    from tests.conftest import example_text, write_problem

    p = load_problem(write_problem(tmp_path, example_text(**{"design.T_prime": 'T_prime = "2.5 N*m/deg"'})))
    assert p.requirements.stroke == pytest.approx(15 * DEG)
    assert evaluate(p).metrics["ideal_spring_energy"] == pytest.approx(25 * math.pi / 16, rel=1e-12)


def test_torsion_bar_stress_of_eq_33():
    """d = 9.4 mm with Q_C = 100 N*m and T' = 2.52 N*m/deg at q_H = 15 deg gives about 845 MPa."""
    tau = torsion_bar.shear_stress(torsion_bar.peak_torque(100.0, 2.52 / DEG, 15 * DEG), 9.4e-3)
    assert tau == pytest.approx(845e6, rel=2e-3)
    assert torsion_bar.min_diameter(torsion_bar.peak_torque(100.0, 2.52 / DEG, 15 * DEG), tau) == pytest.approx(9.4e-3)


def test_torsion_bar_length_of_eq_34():
    """G = 75.4 GPa makes T' = 2.52 N*m/deg, d = 9.4 mm and L_tor = 400 mm agree; 79.3 GPa gives ~421 mm."""
    assert torsion_bar.length_for_rate(75.4e9, 9.4e-3, 2.52 / DEG) == pytest.approx(0.400, rel=2e-3)
    assert torsion_bar.length_for_rate(79.3e9, 9.4e-3, 2.52 / DEG) == pytest.approx(0.421, rel=2e-3)


def test_example_force_error_and_stiffness(example):
    from synth.evaluation import evaluate

    m = evaluate(example).metrics
    assert m["max_force_error"] == pytest.approx(41.0, rel=0.01)
    assert m["stiffness_at_zero"] * DEG == pytest.approx(0.45, rel=1e-3)


# --- property tests on random valid designs -------------------------------------------------


@st.composite
def designs(draw, offset=False):
    e = draw(st.floats(0.05, 0.2))
    r = draw(st.floats(0.1, 0.6)) * e
    phi = draw(st.floats(0.02, 0.5)) if offset else 0.0
    n = draw(st.sampled_from([2, 4, 6, 8, 10] if offset else [1, 3, 4, 8]))
    q_h = 0.35
    # least compression that keeps every spring compressed over +-q_h
    grow = max(float(lsm.hinge_distance(e, r, a)) for a in np.linspace(-q_h - phi, q_h + phi, 201))
    base = float(lsm.hinge_distance(e, r, phi))
    delta0 = (grow - base) + draw(st.floats(1e-3, 0.03))
    l0 = draw(st.floats(0.06, 0.2))
    return Design(
        T_prime=draw(st.floats(20.0, 500.0)),
        q_st=draw(st.floats(0.05, 1.0)),
        k=draw(st.floats(3e3, 6e4)),
        l0=l0,
        l_st=l0 - delta0,
        e=e,
        r=r,
        d=0.01,
        L_tor=0.4,
        phi=phi,
        n_springs=n,
        R=draw(st.floats(0.05, 0.2)),
    )


angles = st.floats(-0.35, 0.35)


@settings(max_examples=60, deadline=None)
@given(designs(), angles)
def test_energy_derivative_equals_torque(design, q):
    h = 1e-6
    fd = (lsm.energy(design, q + h) - lsm.energy(design, q - h)) / (2 * h)
    assert fd == pytest.approx(lsm.torque(design, q), rel=1e-6, abs=1e-6)


@settings(max_examples=40, deadline=None)
@given(designs(offset=True), angles)
def test_energy_derivative_equals_torque_with_offset(design, q):
    qs = ca.SX.sym("q")
    dv = ca.Function("dv", [qs], [ca.gradient(lsm.energy(design, qs), qs)])
    assert float(dv(q)) == pytest.approx(lsm.torque(design, q), rel=1e-10, abs=1e-9)
    h = 1e-6
    fd = (lsm.energy(design, q + h) - lsm.energy(design, q - h)) / (2 * h)
    assert fd == pytest.approx(lsm.torque(design, q), rel=1e-6, abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(designs())
def test_stiffness_at_zero_equals_closed_form(design):
    assert lsm.stiffness(design, 0.0) == pytest.approx(
        lsm.stiffness_at_zero_closed_form(design), rel=1e-9, abs=1e-9 * design.T_prime / design.R
    )


@settings(max_examples=60, deadline=None)
@given(designs())
def test_stability_boundary_gives_zero_stiffness(design):
    boundary = design.replace(l_st=lsm.zero_stiffness_installed_length(design))
    assert abs(lsm.stiffness(boundary, 0.0)) < 1e-9 * design.T_prime / design.R


@settings(max_examples=40, deadline=None)
@given(designs(offset=True), st.floats(0.05, 1.0))
def test_pre_twist_shifts_force_and_keeps_error(design, q_st):
    q = np.linspace(-0.35, 0.35, 41)
    other = design.replace(q_st=q_st)
    f1, f2 = np.asarray(lsm.force(design, q)).ravel(), np.asarray(lsm.force(other, q)).ravel()
    shift = design.T_prime * (q_st - design.q_st) / design.R
    np.testing.assert_allclose(f2 - f1, shift, rtol=1e-9, atol=1e-9 * abs(f1).max())
    np.testing.assert_array_equal(np.asarray(lsm.force_error(design, q)), np.asarray(lsm.force_error(other, q)))


@settings(max_examples=40, deadline=None)
@given(designs(offset=True), angles)
def test_floats_and_symbols_give_the_same_numbers(design, q):
    p = ca.SX.sym("p", len(design_vector(design).nonzeros()))
    qs = ca.SX.sym("q")
    sym = design_from_vector(p)
    names = ["force", "force_error", "energy", "spring_energy", "torsion_energy", "stiffness", "torque"]
    f = ca.Function("f", [qs, p], [getattr(lsm, n)(sym, qs) for n in names])
    out = f(q, design_vector(design))
    for name, value in zip(names, out):
        assert float(value) == pytest.approx(float(getattr(lsm, name)(design, q)), rel=1e-12, abs=1e-10), name


@settings(max_examples=40, deadline=None)
@given(designs(offset=True))
def test_offset_layout_keeps_the_required_force_at_zero(design):
    assert lsm.force(design, 0.0) == pytest.approx(lsm.required_force(design), rel=1e-12)
    assert abs(lsm.force_error(design, 0.0)) < 1e-9


@settings(max_examples=30, deadline=None)
@given(designs())
def test_zero_offset_is_exactly_the_papers_equations(design):
    """phi = 0: Eq. 24-26 written out directly, with sin(alpha) = e sin q / l (Eq. 23)."""
    q = np.linspace(-0.35, 0.35, 13)
    l = np.sqrt(design.r**2 + design.e**2 - 2 * design.e * design.r * np.cos(q))
    delta = design.l0 + design.e - design.r - design.l_st - l
    sin_a = design.e * np.sin(q) / l
    f = (
        design.T_prime * (q + design.q_st) / design.R
        - design.n_springs * design.k * design.r * delta * sin_a / design.R
    )
    scale = design.T_prime * (0.35 + design.q_st) / design.R  # the size of the terms that cancel
    np.testing.assert_allclose(np.asarray(lsm.force(design, q)).ravel(), f, rtol=1e-12, atol=1e-12 * scale)
    v = 0.5 * design.T_prime * (q + design.q_st) ** 2 + 0.5 * design.n_springs * design.k * delta**2
    np.testing.assert_allclose(np.asarray(lsm.energy(design, q)).ravel(), v, rtol=1e-12)


def test_curves_match_the_pointwise_functions(example):
    q = np.linspace(-0.26, 0.26, 7)
    c = lsm.curves(example.design, q)
    np.testing.assert_allclose(c["force"], np.asarray(lsm.force(example.design, q)).ravel(), rtol=1e-13)
    np.testing.assert_allclose(c["stiffness"], lsm.stiffness(example.design, q), rtol=1e-12)
    np.testing.assert_allclose(c["spring_energy"], np.asarray(lsm.spring_energy(example.design, q)).ravel(), rtol=1e-13)
