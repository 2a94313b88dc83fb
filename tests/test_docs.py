"""The documentation: every closed form of docs/model.md checked against synth.model, and the site built.

Each test names the section of docs/model.md it checks. Closed forms agree with the code to a relative
1e-9 (values that pass through zero: 1e-9 of their scale); numbers the page prints are checked at the
rounding it prints them with, so the page and the code cannot drift apart.
"""

from __future__ import annotations

import dataclasses
import html
import importlib.util
import math
import re
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from synth.model import drive, lsm, torsion_bar
from synth.model.design import Design

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
DEG = math.pi / 180
REL = 1e-9

# The paper's design example (problems/liu2018_example.toml; model.md section 7).
T_EXAMPLE = 2.52 / DEG
EXAMPLE = Design(
    T_prime=T_EXAMPLE, q_st=500 * 0.1 / T_EXAMPLE, k=18e3, l0=0.1, l_st=0.0770221, e=0.1, r=0.03, d=9.4e-3, L_tor=0.4
)
# Near the optimum of problems/liu2018_phi.toml (model.md section 1b), as its report rounds it.
OFFSET = Design(
    T_prime=2.5225 / DEG,
    q_st=19.822 * DEG,
    k=11938.0,
    l0=0.1,
    l_st=0.071785,
    e=0.081332,
    r=0.050421,
    d=9.4e-3,
    L_tor=0.4,
    phi=15.442 * DEG,
)
# Another layout: six springs, a large offset.
OTHER = Design(
    T_prime=150.0,
    q_st=0.4,
    k=9000.0,
    l0=0.12,
    l_st=0.09,
    e=0.09,
    r=0.04,
    d=0.01,
    L_tor=0.4,
    phi=25 * DEG,
    n_springs=6,
    R=0.12,
)
DESIGNS = {"example": EXAMPLE, "offset": OFFSET, "other": OTHER}
ANGLES = np.array([-15, -9, -2.5, 0.7, 4, 11, 15]) * DEG


def close(a, b, rel=REL):
    return a == pytest.approx(b, rel=rel, abs=0)


def f(x):
    return float(np.asarray(x).ravel()[0]) if not isinstance(x, (float, int)) else float(x)


def d5(fun, x, h=1e-3):
    """Five-point central difference (error ~ h^4)."""
    return (fun(x - 2 * h) - 8 * fun(x - h) + 8 * fun(x + h) - fun(x + 2 * h)) / (12 * h)


def l_of(e, r, angle):
    return math.sqrt(r * r + e * e - 2 * e * r * math.cos(angle))


def stiffness_closed(design, q):
    """K_ACFS(q) of model.md section 1b (section 1.5 with phi = 0), spring by spring."""
    e, r, k = design.e, design.r, design.k
    l_phi = l_of(e, r, design.phi)
    total = design.T_prime
    for s in (1, -1):
        th = q + s * design.phi
        li = l_of(e, r, th)
        delta = design.l0 - design.l_st + l_phi - li
        total += (
            design.n_springs
            / 2
            * k
            * (
                e * e * r * r * math.sin(th) ** 2 / li**2
                - delta * e * r * (li * li * math.cos(th) - e * r * math.sin(th) ** 2) / li**3
            )
        )
    return total / design.R


# -- section 1: kinematics, compression, energies, torque ----------------------------------------------


def test_1_1_lever_arm_is_dl_dq():
    e, r = EXAMPLE.e, EXAMPLE.r
    for q in ANGLES:
        l = f(lsm.hinge_distance(e, r, q))
        assert close(l, l_of(e, r, q))
        sin_alpha = e * math.sin(q) / l
        assert close(d5(lambda x: f(lsm.hinge_distance(e, r, x)), q), r * sin_alpha)
    assert close(f(lsm.hinge_distance(e, r, 0.0)), e - r)


def test_1_2_compression_of_the_paper_layout():
    d = EXAMPLE
    for q in ANGLES:
        plus, minus = (f(x) for x in lsm.compression(d, q))
        assert close(plus, d.l0 - d.l_st + (d.e - d.r) - l_of(d.e, d.r, q)) and close(minus, plus)
    for design in DESIGNS.values():
        assert all(close(f(x), design.l0 - design.l_st) for x in lsm.compression(design, 0.0))


@pytest.mark.parametrize("name", DESIGNS)
def test_1_3_torque_is_dV_dq(name):
    d = DESIGNS[name]
    q = ca.SX.sym("q")
    exact = ca.Function("dV", [q], [ca.gradient(lsm.energy(d, q), q)])
    for x in ANGLES:
        t = f(lsm.torque(d, x))
        assert close(f(exact(x)), t)
        assert close(d5(lambda y: f(lsm.energy(d, y)), x), t)


def test_1_3_torque_of_the_paper_layout():
    d = EXAMPLE
    for q in ANGLES:
        l = l_of(d.e, d.r, q)
        delta = d.l0 - d.l_st + d.e - d.r - l
        expected = d.T_prime * (q + d.q_st) - d.n_springs * d.k * delta * d.e * d.r * math.sin(q) / l
        assert close(f(lsm.torque(d, q)), expected)
        assert close(f(lsm.force(d, q)), expected / d.R)
        assert close(f(lsm.spring_energy(d, q)), 0.5 * d.n_springs * d.k * delta**2)


@pytest.mark.parametrize("name", DESIGNS)
def test_1_4_required_force_and_force_error(name):
    d = DESIGNS[name]
    f_st = d.T_prime * d.q_st / d.R
    assert close(f(lsm.required_force(d)), f_st)
    assert close(f(lsm.force(d, 0.0)), f_st)  # F(0) = F_st, also with the offset (section 1b)
    scale = d.T_prime * 0.3 / d.R
    for q in ANGLES:
        fe = f(lsm.force_error(d, q))
        assert abs(fe - (f(lsm.force(d, q)) - f_st)) <= REL * scale
        assert abs(fe - f(lsm.force_error(d.replace(q_st=2 * d.q_st), q))) <= REL * scale  # q_st shifts only
        # Eq. 28: d V_ACFS / dq = R FE with V_ACFS = V_LSM - F_st R q
        v_acfs = lambda y: f(lsm.energy(d, y)) - f_st * d.R * y  # noqa: E731
        assert abs(d5(v_acfs, q) - d.R * fe) <= REL * d.R * scale
    assert close(f(lsm.pretwist_for_force(d, 700.0)), 700.0 * d.R / d.T_prime)


# -- 1.5-1.7: stiffness, stability, zero stiffness -----------------------------------------------------


@pytest.mark.parametrize("name", DESIGNS)
def test_1_5_stiffness_closed_form_at_any_angle(name):
    d = DESIGNS[name]
    scale = d.T_prime / d.R
    for q in ANGLES:
        k = lsm.stiffness(d, float(q))
        assert abs(stiffness_closed(d, q) - k) <= REL * scale
        assert abs(d5(lambda y: f(lsm.force_error(d, y)), q) - k) <= REL * scale


def test_1_5_stiffness_at_zero_closed_form():
    d = EXAMPLE
    closed = (d.T_prime - d.n_springs * d.k * (d.l0 - d.l_st) * d.r * d.e / (d.e - d.r)) / d.R
    assert close(lsm.stiffness(d, 0.0), closed)
    assert close(f(lsm.stiffness_at_zero_closed_form(d)), closed)
    assert round(closed, 3) == 25.789 and round(closed * DEG, 4) == 0.4501  # the page's numbers
    assert close(f(lsm.torsional_stiffness_at_zero(d)), d.R * closed)


def test_1_6_corrected_eq_32():
    d = EXAMPLE
    boundary = d.l0 - d.T_prime * (d.e - d.r) / (d.n_springs * d.k * d.r * d.e)
    assert close(f(lsm.zero_stiffness_installed_length(d)), boundary)
    assert close(lsm.installed_length_for_stiffness(d, 0.0, 0.0), boundary)
    assert abs(lsm.stiffness(d.replace(l_st=boundary), 0.0)) <= REL * d.T_prime / d.R
    assert lsm.stiffness(d.replace(l_st=boundary + 1e-4), 0.0) > 0 > lsm.stiffness(d.replace(l_st=boundary - 1e-4), 0.0)
    assert round(boundary * 1e3, 3) == 76.604 and round((d.l_st - boundary) * 1e3, 2) == 0.42
    # the printed Eq. 32 (with n k for k) sits r lower; with the per-spring k its term exceeds the spring
    printed = (d.l0 + d.e - d.r) - (d.T_prime * (d.e - d.r) / (d.n_springs * d.k * d.r * d.e) + d.e)
    assert close(printed, boundary - d.r) and round(printed * 1e3, 1) == 46.6
    assert round(d.T_prime * (d.e - d.r) / (d.k * d.r * d.e) * 1e3) == 187


def eq31_boundary(d, q):
    e, r = d.e, d.r
    l = l_of(e, r, q)
    den = l * l * math.cos(q) - e * r * math.sin(q) ** 2
    return (d.l0 + e - r) - (d.T_prime * l**3 / (d.n_springs * d.k * e * r * den) + l**3 * math.cos(q) / den)


def test_1_6_corrected_eq_31_at_any_angle():
    d = EXAMPLE
    for q in ANGLES:
        assert close(eq31_boundary(d, q), lsm.installed_length_for_stiffness(d, float(q), 0.0))
    stroke = np.linspace(-15, 15, 301) * DEG
    assert max(eq31_boundary(d, q) for q in stroke) <= eq31_boundary(d, 0.0) * (1 + 1e-12)  # largest at q = 0
    assert close(eq31_boundary(d, 0.0), f(lsm.zero_stiffness_installed_length(d)))


def test_1_6_installed_length_for_a_least_stiffness():
    d = EXAMPLE
    k_min = 0.45 / DEG
    expected = d.l0 - (d.T_prime - d.R * k_min) * (d.e - d.r) / (d.n_springs * d.k * d.r * d.e)
    assert close(lsm.installed_length_for_stiffness(d, 0.0, k_min), expected)
    assert round(expected * 1e3, 4) == 77.0220
    assert d.l_st >= expected and round(d.l_st - expected, 7) == 1e-7  # the example's 77.0221 mm: rounded up


def test_1_7_eq_38_is_the_limit_r_over_e_to_zero():
    d = EXAMPLE
    eq38 = d.replace(l_st=d.l0 - d.T_prime / (d.n_springs * d.k * d.r))
    expected = -d.T_prime * d.r / ((d.e - d.r) * d.R)
    assert close(lsm.stiffness(eq38, 0.0), expected)
    assert round(expected, 1) == -618.8 and round(expected * DEG, 1) == -10.8
    assert round(d.T_prime * (d.e - d.r) / (d.n_springs * d.r * d.e), 1) == 421.1
    assert round(d.T_prime / (d.n_springs * d.r), 1) == 601.6
    # the exact zero-stiffness preload tends to Eq. 38's as r/e -> 0, the relative gap being r/(e - r)
    for r in (3e-2, 3e-3, 3e-5):
        small = d.replace(r=r)
        exact = d.l0 - f(lsm.zero_stiffness_installed_length(small))
        approx = d.T_prime / (d.n_springs * d.k * r)
        assert close(approx / exact - 1, r / (d.e - r))


def test_1_7_spring_energy_at_zero_stiffness():
    d = EXAMPLE
    zero = d.replace(l_st=f(lsm.zero_stiffness_installed_length(d)))
    expected = d.T_prime**2 * (d.e - d.r) ** 2 / (2 * d.n_springs * d.k * d.r**2 * d.e**2)
    assert close(f(lsm.spring_energy(zero, 0.0)), expected)


# -- section 1b: the split-offset layout -----------------------------------------------------------------


@pytest.mark.parametrize("name", ["offset", "other"])
def test_1b_offset_force_law(name):
    d = DESIGNS[name]
    e, r, k = d.e, d.r, d.k
    l_phi = l_of(e, r, d.phi)
    for q in ANGLES:
        springs = 0.0
        energy = 0.0
        for s in (1, -1):
            li = l_of(e, r, q + s * d.phi)
            delta = d.l0 - d.l_st + l_phi - li
            springs += d.n_springs / 2 * k * delta * e * r * math.sin(q + s * d.phi) / li
            energy += d.n_springs / 2 * 0.5 * k * delta**2
        assert close(f(lsm.torque(d, q)), d.T_prime * (q + d.q_st) - springs)
        assert close(f(lsm.spring_energy(d, q)), energy)
        plus, minus = (f(x) for x in lsm.compression(d, q))
        assert close(plus, d.l0 - d.l_st + l_phi - l_of(e, r, q + d.phi))
        assert close(minus, d.l0 - d.l_st + l_phi - l_of(e, r, q - d.phi))
    # the two groups' torques at q = 0 cancel, each one being +-k Delta e r sin(phi) / l(phi)
    assert f(lsm.torque(d, 0.0)) == d.T_prime * d.q_st


@pytest.mark.parametrize("name", ["offset", "other"])
def test_1b_symmetry(name):
    d = DESIGNS[name]
    q = np.linspace(0, 15, 61) * DEG
    fe_p, fe_m = (np.asarray(lsm.force_error(d, x)).ravel() for x in (q, -q))
    assert np.max(np.abs(fe_p + fe_m)) <= REL * np.max(np.abs(fe_p))  # FE odd
    k_p, k_m = lsm.stiffness(d, q), lsm.stiffness(d, -q)
    assert np.max(np.abs(k_p - k_m)) <= REL * d.T_prime / d.R  # K even
    v_p, v_m = (np.asarray(lsm.spring_energy(d, x)).ravel() for x in (q, -q))
    assert np.max(np.abs(v_p - v_m)) <= REL * np.max(v_p)  # V_spr even
    f_st = f(lsm.required_force(d))
    acfs = [np.asarray(lsm.energy(d, x)).ravel() - f_st * d.R * x for x in (q, -q)]
    assert np.max(np.abs(acfs[0] - acfs[1])) <= REL * np.max(np.abs(acfs[0]))  # V_ACFS even
    (pp, pm), (mp, mm) = ([np.asarray(v).ravel() for v in lsm.spring_forces(d, x)] for x in (q, -q))
    assert np.max(np.abs(pp - mm)) <= REL * np.max(pp) and np.max(np.abs(pm - mp)) <= REL * np.max(pp)  # loads swap


def test_1b_one_crank_law_shifted_both_ways():
    d = OFFSET
    c = d.l0 - d.l_st + l_of(d.e, d.r, d.phi)

    def s(theta):
        lt = l_of(d.e, d.r, theta)
        return d.k * (c - lt) * d.e * d.r * math.sin(theta) / lt

    for q in ANGLES:
        springs = d.T_prime * (q + d.q_st) - f(lsm.torque(d, q))
        assert close(springs, d.n_springs / 2 * (s(q + d.phi) + s(q - d.phi)))


@pytest.mark.parametrize("name", ["offset", "other"])
def test_1b_stiffness_and_stability_at_zero(name):
    d = DESIGNS[name]
    e, r, n, k, p = d.e, d.r, d.n_springs, d.k, d.phi
    lp = l_of(e, r, p)
    delta = d.l0 - d.l_st
    den = lp * lp * math.cos(p) - e * r * math.sin(p) ** 2
    k0 = (d.T_prime + n * k * e * e * r * r * math.sin(p) ** 2 / lp**2 - n * k * delta * e * r * den / lp**3) / d.R
    assert close(lsm.stiffness(d, 0.0), k0)
    boundary = d.l0 - (d.T_prime + n * k * e * e * r * r * math.sin(p) ** 2 / lp**2) * lp**3 / (n * k * e * r * den)
    assert close(lsm.installed_length_for_stiffness(d, 0.0, 0.0), boundary)
    # phi -> 0 gives section 1.5's closed form
    flat = d.replace(phi=0.0)
    assert close(lsm.stiffness(flat, 0.0), f(lsm.stiffness_at_zero_closed_form(flat)))


def test_1b_least_stiffness_is_not_at_zero_with_an_offset():
    d = OFFSET
    window = lsm.stiffness(d, np.linspace(-5, 5, 201) * DEG)
    assert round(lsm.stiffness(d, 0.0) * DEG, 1) == 1.2
    assert window.min() == pytest.approx(window[0]) and window.min() < lsm.stiffness(d, 0.0)
    assert round(window.min() * DEG, 2) == 0.45
    assert lsm.stiffness(d, 10 * DEG) < 0 and lsm.stiffness(d, -10 * DEG) < 0


# -- section 2: the ideal energy bound -------------------------------------------------------------------


def peak_energy(T, q_h, a):
    """Least peak of V_rem over [-q_H, q_H] with V_rem >= 0 there, brute force over the candidates."""
    v = lambda q, c1: -0.5 * T * q * q + T * a * q + c1  # noqa: E731  (Q_C - T' q_st = T' a)
    ends = (-q_h, q_h)
    c1 = -min(v(q, 0.0) for q in ends)  # lowest point (an end, the function being concave) at zero
    candidates = list(ends) + ([a] if -q_h <= a <= q_h else [])
    return max(v(q, c1) for q in candidates)


def test_2_ideal_energy_bound():
    T, q_h = 2.5 / DEG, 15 * DEG
    ideal = 0.5 * T * q_h**2
    assert close(ideal, 25 * math.pi / 16) and round(ideal, 3) == 4.909
    for a in np.linspace(-2.5, 2.5, 41) * q_h:
        expected = 0.5 * T * (abs(a) + q_h) ** 2 if abs(a) <= q_h else 2 * T * abs(a) * q_h
        assert close(peak_energy(T, q_h, a), expected)
        assert peak_energy(T, q_h, a) >= ideal * (1 - 1e-12)
    assert close(peak_energy(T, q_h, 0.0), ideal)
    assert close(peak_energy(T, q_h, q_h), 2 * T * q_h**2)


def test_2_energy_ratio_of_the_example():
    from synth.evaluation import evaluate
    from synth.problem import load_problem

    problem = load_problem(ROOT / "problems" / "liu2018_example.toml")
    m = evaluate(problem, points=201).metrics
    d = problem.design
    assert close(m["ideal_spring_energy"], 0.5 * d.T_prime * problem.requirements.stroke**2)
    assert close(m["energy_ratio"], f(lsm.spring_energy(d, 0.0)) / m["ideal_spring_energy"])
    assert round(m["energy_ratio"], 2) == 7.68 and round(m["ideal_spring_energy"], 3) == 4.948
    # E_ref of the optimiser is V_ideal of a bar at the no-reversal limit with F_min = F_rated
    f_r, R, q_h = problem.requirements.rated_force, d.R, problem.requirements.stroke
    assert close(0.5 * torsion_bar.no_reversal_rate_limit(f_r, R, q_h) * q_h**2, f_r * R * q_h / 2)


# -- section 3: the torsion bar --------------------------------------------------------------------------


def test_3_rate_stress_and_the_paper_example():
    from synth.materials import MATERIALS

    d, L, q_h, Q_C = 9.4e-3, 0.4, 15 * DEG, 100.0
    for G in (75.4e9, 79.3e9):
        assert close(torsion_bar.rate_from_geometry(G, d, L), G * math.pi * d**4 / (32 * L))
        assert close(torsion_bar.length_for_rate(G, d, T_EXAMPLE), G * math.pi * d**4 / (32 * T_EXAMPLE))
    implied_G = 32 * T_EXAMPLE * L / (math.pi * d**4)
    tau = torsion_bar.shear_stress(torsion_bar.peak_torque(Q_C, T_EXAMPLE, q_h), d)
    assert close(tau, 16 * (Q_C + T_EXAMPLE * q_h) / (math.pi * d**3))
    assert round(implied_G / 1e9, 2) == 75.35 and round(tau / 1e6, 1) == 845.0
    m = MATERIALS["liu2018"]
    assert (m.shear_modulus, m.allowable_shear_stress) == (75.4e9, 845e6)
    assert round(torsion_bar.rate_from_geometry(m.shear_modulus, d, L) * DEG, 4) == 2.5217
    assert round(torsion_bar.length_for_rate(79.3e9, d, T_EXAMPLE) * 1e3) == 421
    d_min = torsion_bar.min_diameter(torsion_bar.peak_torque(Q_C, T_EXAMPLE, q_h), m.allowable_shear_stress)
    assert close(
        torsion_bar.shear_stress(torsion_bar.peak_torque(Q_C, T_EXAMPLE, q_h), d_min), m.allowable_shear_stress
    )


def test_3_generalised_no_torque_reversal():
    R, q_h, f_design = 0.1, 15 * DEG, 1000.0
    Q_C = f(lsm.design_torque(f_design, R))
    for f_min in (200.0, 500.0, 800.0):
        limit = torsion_bar.no_reversal_rate_limit(f_min, R, q_h)
        assert close(limit, f_min * R / q_h)
        q_st_min = f_min * R / limit  # the smallest setting at that rate
        assert abs(limit * (-q_h + q_st_min)) <= REL * limit * q_h  # the bar's torque reaches 0 at -q_H
    assert close(torsion_bar.no_reversal_rate_limit(f_design / 2, R, q_h), Q_C / (2 * q_h))  # the paper's Eq. 36
    assert round(T_EXAMPLE * q_h / R, 1) == 378.0 and round(500 * R / q_h * DEG, 2) == 3.33


def test_3_shortest_bar_is_at_the_no_reversal_limit():
    G, tau_p, R, q_h, Q_C, f_min = 75.4e9, 845e6, 0.1, 15 * DEG, 100.0, 500.0

    def length(T):
        return torsion_bar.length_for_rate(G, torsion_bar.min_diameter(torsion_bar.peak_torque(Q_C, T, q_h), tau_p), T)

    t_max = torsion_bar.no_reversal_rate_limit(f_min, R, q_h)
    closed = G * math.pi / (32 * t_max) * (16 * (Q_C + t_max * q_h) / (math.pi * tau_p)) ** (4 / 3)
    assert close(length(t_max), closed) and round(closed * 1e3, 1) == 338.8
    for T in np.linspace(0.2, 1.0, 9) * t_max:  # d ln L / dT' < 0 over the allowed range
        slope = d5(lambda x: math.log(length(x)), T, h=1e-3 * T)
        assert close(slope, (T * q_h / 3 - Q_C) / (T * (Q_C + T * q_h))) and slope < 0


# -- section 4: the spring-load window -----------------------------------------------------------------


def test_4_spring_load_extremes():
    d, q_h = EXAMPLE, 15 * DEG
    delta = d.l0 - d.l_st
    assert close(f(lsm.spring_forces(d, 0.0)[0]), d.k * delta)
    assert close(f(lsm.spring_forces(d, q_h)[0]), d.k * (delta + d.e - d.r - l_of(d.e, d.r, q_h)))
    stroke = np.linspace(-15, 15, 601) * DEG
    for design in (d, OFFSET, OTHER):
        delta, lp = design.l0 - design.l_st, l_of(design.e, design.r, design.phi)
        loads = np.concatenate([np.asarray(x).ravel() for x in lsm.spring_forces(design, stroke)])
        if design.phi <= q_h:
            high, at = design.k * (delta + lp - (design.e - design.r)), -design.phi
        else:
            high, at = design.k * (delta + lp - l_of(design.e, design.r, design.phi - q_h)), -q_h
        low = design.k * (delta + lp - l_of(design.e, design.r, q_h + design.phi))
        assert close(f(lsm.spring_forces(design, at)[0]), high) and close(f(lsm.spring_forces(design, q_h)[0]), low)
        assert loads.max() <= high * (1 + 1e-12) and loads.min() >= low * (1 - 1e-12)


# -- sections 5-6: dynamics, transfer functions, controller, bandwidth -----------------------------------


@pytest.fixture(scope="module")
def paper():
    import synth

    return synth.load(ROOT / "problems" / "liu2018.toml")


def test_5_input_inertia():
    parts = dict(J_motor=2.3e-4, J_brake=0.3e-4, gear_ratio=50, J_reducer=1.5e-4, J_coupling=0.5e-4, J_in=1e-4)
    expected = (2.3e-4 + 0.3e-4) * 50**2 + 1.5e-4 + 0.5e-4 + 1e-4
    assert close(drive.input_inertia(**parts), expected)


def test_5_g1_ideal_and_servo(paper):
    from synth.frequency.transfer import g1_coefficients

    dyn = paper.dynamics
    k_t, R = f(lsm.torsional_stiffness_at_zero(EXAMPLE)), EXAMPLE.R
    Km, Tm, xi = dyn.motor_gain, dyn.motor_time_constant, dyn.motor_damping
    gm = lambda s: Km / (Tm * Tm * s * s + 2 * xi * Tm * s + 1)  # noqa: E731
    ideal = dataclasses.replace(dyn, speed_loop_gain=None)
    stiff = dataclasses.replace(dyn, speed_loop_gain=1e12)  # k_v -> infinity: the ideal G1
    for w in (0.3, 3.0, 30.0, 300.0):
        s = 1j * w
        num, den = g1_coefficients(ideal, k_t, R)
        g_ideal = gm(s) * (dyn.mu2 * s + k_t) / (R * s)
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(g_ideal, rel=REL)
        num, den = g1_coefficients(dyn, k_t, R)
        kv = dyn.speed_loop_gain
        d1 = dyn.J1 * s * s + (kv + dyn.mu1 + dyn.mu2) * s + k_t
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(
            kv * gm(s) * (dyn.mu2 * s + k_t) / (R * d1), rel=REL
        )
        num, den = g1_coefficients(stiff, k_t, R)
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(g_ideal, rel=1e-6)


def test_5_static_error_at_the_fixed_end(paper):
    from synth.frequency.transfer import g1_coefficients

    dyn, P, R, F = paper.dynamics, paper.controller.P, paper.envelope.reel_radius, paper.requirements.rated_force
    num, den = g1_coefficients(dyn, f(lsm.torsional_stiffness_at_zero(EXAMPLE)), R)
    g0 = np.polyval(num, 0.0) / np.polyval(den, 0.0)
    assert close(g0, dyn.motor_gain * dyn.speed_loop_gain / R)
    e_ss = F * R / (R + dyn.speed_loop_gain * dyn.motor_gain * P)
    assert close(F / (1 + P * g0), e_ss) and round(e_ss, 2) == 0.50


def test_5_g2_and_self_recovery(paper):
    import control as ct

    from synth.frequency.transfer import g2

    dyn, d = paper.dynamics, EXAMPLE
    k_t = f(lsm.torsional_stiffness_at_zero(d))
    num = np.asarray(ct.tfdata(g2(d, dyn))[0]).ravel()
    expected = -np.array([dyn.J2, dyn.mu2 + dyn.mu3, k_t]) / d.R
    assert np.max(np.abs(num - expected)) <= REL * np.max(np.abs(expected))
    wn, xi = math.sqrt(k_t / dyn.J2), (dyn.mu2 + dyn.mu3) / (2 * math.sqrt(k_t * dyn.J2))
    poles = np.roots([dyn.J2, dyn.mu2 + dyn.mu3, k_t])
    assert close(float(np.prod(poles).real), wn**2) and close(float(-np.sum(poles).real), 2 * xi * wn)
    assert round(xi, 1) == 8.2
    # the impulse response of -(R/J2)/(s^2 + 2 xi wn s + wn^2) for an under-damped case, against python-control
    xi_u = 0.3
    sys_u = ct.tf([-d.R / dyn.J2], [1, 2 * xi_u * wn, wn * wn])
    t = np.linspace(0, 2, 401)
    wd = wn * math.sqrt(1 - xi_u**2)
    _, y = ct.impulse_response(sys_u, t)
    closed = -d.R / (dyn.J2 * wd) * np.exp(-xi_u * wn * t) * np.sin(wd * t)
    assert np.max(np.abs(y - closed)) <= 1e-6 * np.max(np.abs(closed))


def test_6_controller_forms_and_bandwidth(paper):
    import control as ct
    from scipy.optimize import brentq

    from synth.dynamics.controller import controller_tf, correction_tf, pd_tf
    from synth.frequency.margins import analyse, controller_hf_gain

    c = paper.controller
    P, D, N, tz, tp = c.P, c.D, c.N, c.correction_zero_time, c.correction_pole_time
    for w in (0.5, 5.0, 50.0, 500.0):
        s = 1j * w
        assert complex(pd_tf(c)(s)) == pytest.approx(P + D * N / (1 + N / s), rel=REL)  # the printed Eq. 61
        assert complex(pd_tf(c)(s)) == pytest.approx(P + D * s / (1 + s / N), rel=REL)
        assert complex(correction_tf(c)(s)) == pytest.approx((tz * s + 1) / (tp * s + 1), rel=REL)
    assert close(controller_hf_gain(c), (P + D * N) * tz / tp) and round(controller_hf_gain(c), 4) == 0.0975
    plant = ct.tf(list(paper.plant.numerator), list(paper.plant.denominator))
    loop = controller_tf(c) * plant
    result = analyse(loop, "identified", plant)

    def L(w):
        return complex(loop(1j * w))

    wc = brentq(lambda w: abs(L(w)) - 1, 2 * math.pi, 20 * math.pi, xtol=1e-14, rtol=1e-15)
    assert close(result.crossover_hz, wc / (2 * math.pi))
    assert close(result.phase_margin_deg, 180 + math.degrees(np.angle(L(wc))))
    assert (
        round(result.crossover_hz, 2),
        round(result.phase_margin_deg, 2),
        round(result.gain_margin_db, 2),
        round(result.phase_crossover_hz, 2),
    ) == (3.10, 29.99, 10.95, 10.78)
    assert result.stable and round(result.settling_time, 1) == 5.7


# -- the pages themselves --------------------------------------------------------------------------------


def model_page() -> str:
    return (DOCS / "model.md").read_text(encoding="utf-8")


def test_every_section_the_code_cites_exists():
    anchors = set(re.findall(r"\{#([\w-]+)\}", model_page()))
    assert {f"section-{s}" for s in ("1", "1b", "2", "3", "4", "5", "6", "7")} <= anchors
    cited = set()
    for path in [ROOT / "README.md", *sorted((ROOT / "synth").rglob("*.py"))]:
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"model\.md(?: sections?)? (\d+b?)(?:\s*-\s*(\d+b?))?", text):
            cited.update(g for g in m.groups() if g)
    assert cited, "no citation of model.md found"
    missing = {c for c in cited if f"section-{c}" not in anchors}
    assert not missing, f"model.md sections cited by the code but absent: {sorted(missing)}"


def test_the_tutorial_keeps_the_readme_commands():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    tutorial = (DOCS / "tutorial.md").read_text(encoding="utf-8")
    quick = re.search(r"```\n(python3 -m venv .*?)```", readme, re.S).group(1)
    assert quick in tutorial
    commands = set(re.findall(r"^\| `synth ([a-z-]+)", readme, re.M))
    used = set(re.findall(r"\.venv/bin/synth ([a-z-]+)", tutorial))
    assert used and used <= commands, used - commands
    for line in ("synth.pick(df, knee=True)", "--vary torsion_bar_length_max=350mm:500mm:4"):
        assert line in readme and line in tutorial


def _page_text(path: Path) -> str:
    """A built page as text: tags dropped, entities resolved (the TeX of arithmatex stays as written)."""
    raw = path.read_text(encoding="utf-8")
    return html.unescape(re.sub(r"<[^>]+>", " ", raw))


@pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("mkdocstrings") is None,
    reason="mkdocs and mkdocstrings are not installed (the docs extras)",
)
def test_the_site_builds_strictly_and_holds_the_derivations(tmp_path):
    site = tmp_path / "site"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--quiet",
            "-f",
            str(ROOT / "mkdocs.yml"),
            "-d",
            str(site),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    model = _page_text(site / "model" / "index.html")
    raw = (site / "model" / "index.html").read_text(encoding="utf-8")
    for anchor in (
        "section-1",
        "section-1b",
        "offset-force-law",
        "offset-working-point",
        "symmetry",
        "stability",
        "no-torque-reversal",
        "section-3",
        "section-5",
        "section-6",
        "section-7",
    ):
        assert f'id="{anchor}"' in raw, anchor
    # the offset layout's force law, derived: compression, torque, and why F(0) = F_st
    for tex in (
        r"\delta_i(q) = l_0 - l_{st} + l(\varphi) - l_i(q)",
        r"T_{LSM}(q) = \frac{dV_{LSM}}{dq} = T'(q + q_{st}) - "
        r"\sum_i k\,\delta_i(q)\,\frac{e r \sin(q + s_i\varphi)}{l_i(q)}",
        r"\big[\sin\varphi + \sin(-\varphi)\big] = 0",
        r"l_\pm(-q) = l_\mp(q), \qquad \delta_\pm(-q) = \delta_\mp(q)",
    ):
        assert tex in model, tex
    # the corrected stability condition, its derivation from K_ACFS(0), and the generalised Eq. 36
    for tex in (
        r"l_{st} > l_0 - \frac{T'(e - r)}{n k r e} \qquad \text{(Eq. 32, corrected)}",
        r"K_{ACFS}(0) = \frac{1}{R}\Big[T' - n k\,(l_0 - l_{st})\,\frac{r e}{e - r}\Big]",
        r"T' \le \frac{F_{min}\, R}{q_H}",
    ):
        assert tex in model, tex
    assert "the limit" in model and "Eq. 38 therefore drops a relative term" in model
    api = (site / "api" / "index.html").read_text(encoding="utf-8")
    for name in (
        "synth.api.solve",
        "synth.evaluation.Evaluation",
        "synth.optimise.solution.Solution",
        "synth.requirements.Requirement",
        "synth.model.lsm.stiffness",
        "synth.model.torsion_bar.complete",
        "synth.problem.cam.CamProblem",
        "synth.optimise.cam.CamSolution",
        "synth.model.cam.force_error",
    ):
        assert f'id="{name}"' in api, name
