"""The cam LSM's model (issue 22): the closed-form lift, the spline, virtual work and the contact geometry,
each against an independent route."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth.model import cam

QH = math.radians(15)
RATE = 2e5
X_H = QH * math.sqrt(144.0 / RATE)  # twice the ideal energy: N k_f x_H^2 = T' q_H^2


def _design(**changes):
    base = cam.CamDesign(
        T_prime=144.0,
        q_st=0.35,
        d=9.4e-3,
        L_tor=0.4,
        R=0.1,
        stroke=QH,
        base_radius=0.05,
        roller_radius=0.01,
        follower_rate=RATE,
        follower_preload=X_H,
        lift=cam.CLOSED_FORM,
    )
    return base.replace(**changes)


def _col(x):
    return np.asarray(x, float).ravel()


def test_the_closed_form_cancels_t_prime_q_exactly():
    d = _design()
    q = np.linspace(-QH, QH, 2001)
    assert np.max(np.abs(_col(cam.force_error(d, q)))) < 1e-9 * 500
    assert np.max(np.abs(_col(cam.stiffness(d, q)))) < 1e-9
    # the energy bound: twice the ideal at q = 0, the ideal's share given back over the stroke
    v = _col(cam.spring_energy(d, q))
    assert v[1000] == pytest.approx(2 * cam.ideal_energy(d), rel=1e-12)
    assert np.allclose(v + 0.5 * 144.0 * q**2, v[1000], rtol=1e-12)
    # the steepest slope, at the stroke's end, sqrt(T' / (N k_f)) at twice the ideal energy
    _, ds, _ = cam.lift_at(d, np.array([QH]))
    assert abs(float(ds)) == pytest.approx(math.sqrt(144.0 / RATE), rel=1e-12)


def test_the_torque_is_the_energys_derivative_for_a_spline_profile():
    d = cam.closed_form_design(_design(), X_H, 9).replace(
        lift=tuple(np.array(cam.closed_form_design(_design(), X_H, 9).lift) * 1.1)
    )
    q = np.array([-0.2, -0.05, 0.0, 0.07, 0.21])
    h = 1e-6
    energy = lambda a: 0.5 * 144.0 * (a + 0.35) ** 2 + _col(cam.spring_energy(d, a))  # noqa: E731
    torque = (energy(q + h) - energy(q - h)) / (2 * h)
    assert np.allclose(torque / 0.1, _col(cam.force(d, q)), rtol=1e-7)
    k = (_col(cam.force_error(d, q + h)) - _col(cam.force_error(d, q - h))) / (2 * h)
    assert np.allclose(k, _col(cam.stiffness(d, q)), rtol=1e-5, atol=1e-6)


def test_the_spline_through_the_closed_form_converges_to_it():
    errors = []
    q = np.linspace(-QH, QH, 4001)
    for n in (5, 9, 17, 33):
        d = cam.closed_form_design(_design(), X_H, n)
        errors.append(np.max(np.abs(_col(cam.force_error(d, q)))))
    assert errors[-1] < 0.1  # N
    rates = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert min(rates) > 1.5  # at least order 1.5 in the knot spacing (the end's curvature limits it)
    # the spline interpolates: at the knots it is the closed form
    d = cam.closed_form_design(_design(), X_H, 9)
    s, _, _ = cam.lift_at(d, cam.knots(9) * QH)
    assert np.allclose(_col(s), cam.closed_form_lift(144.0, 1, RATE, X_H, QH, cam.knots(9) * QH), atol=1e-15)


def test_pressure_angle_curvature_and_outline_by_the_geometry_itself():
    d = cam.closed_form_design(_design(), X_H, 17)
    q = np.linspace(-QH, QH, 801)
    prof = cam.profile(d, q)
    # pressure angle: between the pitch curve's normal and the follower's radial line, from the curve's points
    px, py = prof["pitch_x"], prof["pitch_y"]
    tx, ty = np.gradient(px, q), np.gradient(py, q)
    radial = np.stack([px, py], -1) / np.hypot(px, py)[:, None]
    normal = np.stack([ty, -tx], -1) / np.hypot(tx, ty)[:, None]
    angle = np.arccos(np.clip(np.abs(np.sum(radial * normal, -1)), 0, 1))
    assert np.allclose(angle[2:-2], _col(cam.pressure_angle(d, q))[2:-2], atol=2e-5)
    # curvature of the pitch curve from its points (finite differences), and the cam surface r_r inside it
    ax, ay = np.gradient(tx, q), np.gradient(ty, q)
    kappa = (tx * ay - ty * ax) / (tx * tx + ty * ty) ** 1.5
    assert np.allclose(np.abs(kappa[3:-3]), np.abs(_col(cam.pitch_curvature(d, q)))[3:-3], rtol=2e-3)
    gap = np.hypot(prof["cam_x"] - px, prof["cam_y"] - py)
    assert np.allclose(gap, 0.01, atol=1e-15)
    assert np.all(prof["cam_radius"] < prof["pitch_radius"])


def test_hertz_line_contact_by_hand():
    d = _design()
    # at q = 0: the normal force is the spring's (no pressure angle); roller 10 mm on the lobe's convex top
    x0 = math.sqrt(X_H**2 + 144.0 * QH**2 / RATE)
    rho = 0.06 + (x0 - X_H)
    a = 144.0 / RATE
    dds = -a / x0
    kappa = (rho * rho - rho * dds) / rho**3
    r_cam = 1 / kappa - 0.01
    p = math.sqrt(RATE * x0 * 115.4e9 * (1 / 0.01 + 1 / r_cam) / (math.pi * 0.01))
    assert float(cam.contact_stress(d, np.zeros(1))) == pytest.approx(p, rel=1e-12)
