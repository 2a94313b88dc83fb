"""The cam's built unit (issue 22; synth.manufacture.cam): the follower springs' and the torsion bar's fatigue under
[duty] by hand from the sheet's figures (EN 13906-1's corrected stresses, the wire's Goodman line; Zimmerli's for the
bar), a duty the follower springs cannot survive named at exit 1, and the tolerance Monte Carlo of the cam: the
command line's figures reproduced in process by the seed, zero bands giving the design itself, the force error's
spread linear in the profile's form tolerance, and one sampled unit's force error by virtual work from its own
parameters (scipy's spline and finite differences of the energy, not the model's functions)."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import synth
from synth.cli import main
from synth.manufacture import cam as cam_export
from synth.manufacture import fatigue
from synth.manufacture.springs import designed_spring
from synth.materials import SPRING_WIRES
from synth.model import cam as cam_model
from tests.conftest import LIU2018_ENVELOPE, PROBLEMS

CAM = PROBLEMS / "liu2018_cam.toml"
DEG = math.pi / 180

#: A hand design whose follower springs cycle hard: a parabolic lift of 7 mm on a 2 mm preload over the full
#: stroke, not shot-peened (their loads span about 0.2 to 0.8 of F_max: a stroke above the endurance stroke).
HARD = (
    """
[mechanism]
kind = "cam"

[cam]
followers = 2
base_radius = "60 mm"
roller_radius = "10 mm"
follower_rate = "20 N/mm"
follower_preload = "2 mm"
profile = ["7 mm", "6.890625 mm", "6.5625 mm", "6.015625 mm", "5.25 mm", "4.265625 mm", "3.0625 mm",
           "1.640625 mm", "0 mm"]
follower_load_window = [0.05, 0.8]
pressure_angle_max = "45 deg"

[problem]
name = "cam_hard_duty"

[requirements]
rated_force = "500 N"
design_force = "1000 N"
min_force = "500 N"
stroke = "15 deg"
control_window = "5 deg"
min_stiffness = "0 N/deg"

"""
    + LIU2018_ENVELOPE
    + """
[design]
d = "9.5 mm"
L_tor = "400 mm"

[duty]
cycles = 8e6
shot_peened = false

[tolerances]
samples = 200
"""
)


def _run(args) -> tuple:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(args)
    return code, err.getvalue()


@pytest.fixture(scope="module")
def built(cam_exported):
    """liu2018_cam solved and exported through the command line (in process; the shared
    :func:`tests.conftest.cam_exported`): folder, exit code, stderr, sheet."""
    root, code, err = cam_exported
    return root, code, err, json.loads((root / "export" / "sheet.json").read_text())


@pytest.fixture(scope="module")
def spec(built):
    """The cam's tolerance analysis rebuilt from what the export wrote: buildable.json (the realised cam) and the
    sheet's follower spring (EN 13906-1 from its wire, coils and free length)."""
    root, _, _, sheet = built
    problem = synth.load(root / "export" / "buildable.json")
    sp = sheet["follower_spring"]
    spring = designed_spring(
        SPRING_WIRES[sp["material"]], sp["wire_diameter"], sp["mean_diameter"], sp["active_coils"], sp["free_length"]
    )
    assert spring.rate == pytest.approx(sp["rate"], rel=1e-12)
    design = problem.design
    x = np.asarray(cam_model.compression(design, np.linspace(-design.stroke, design.stroke, 2001)), float).ravel()
    return cam_export.tolerance_spec(problem, design, spring, cam_export.service_of(spring, x))


def _lift(knots, stroke):
    """The lift as scipy's cubic spline through the knots over u = |q| / q_H: s'(0) = 0, not-a-knot at the end."""
    return CubicSpline(np.linspace(0, 1, len(knots)), np.asarray(knots, float), bc_type=((1, 0.0), "not-a-knot"))


def _energy(design, spline):
    """V(q) = T'(q + q_st)^2 / 2 + N k_f (c0 + s(q))^2 / 2 (virtual work: the LSM's torque is dV/dq)."""

    def v(q):
        x = design.follower_preload + spline(np.abs(q) / design.stroke)
        return 0.5 * design.T_prime * (q + design.q_st) ** 2 + 0.5 * design.followers * design.follower_rate * x * x

    return v


def _force_error(design, spline, q, h=1e-6):
    """FE(q) = dV/dq / R - T' q_st / R by central differences of the energy, N."""
    v = _energy(design, spline)
    return (v(q + h) - v(q - h)) / (2 * h) / design.R - design.T_prime * design.q_st / design.R


# -- fatigue --------------------------------------------------------------------------------------------------
def test_the_follower_springs_stress_range_and_life_by_hand(built):
    """EN 13906-1: k = (w + 0.5)/(w - 0.75), tau_k = k 8 D F / (pi d^3) at the follower force k_f (c0 + s) over the
    duty's +-5 deg (scipy's spline through the sheet's knots); 8e6 q cycles of two or more load cycles, beyond the
    data's 1e7: the endurance stroke
    of shot-peened DH wire, min(0.36 R_m (1 - tau_kU / 0.67 R_m), 0.5 R_m - tau_kU), R_m = 2218 - 817 log10(d/mm)."""
    root, _, _, sheet = built
    f, sp, cam = sheet["fatigue"], sheet["follower_spring"], sheet["cam"]
    p = f["springs"]
    assert f["checked"] and f["repetitions"] == 8e6 and "duty.stroke" in f["cycle"] and p["part"] == "follower springs"
    lift = _lift(cam["knots"]["lift"], cam["stroke"])  # the sheet's knots, at the duty cycle's angles
    q = np.linspace(-5 * DEG, 5 * DEG, fatigue.POINTS)
    force = sp["rate"] * (cam["follower_preload"] + lift(np.abs(q) / cam["stroke"]))
    low, high = force.min(), force.max()  # the force's extremes (rainflow: the largest cycle governs)
    d, D = sp["wire_diameter"], sp["mean_diameter"]
    w = D / d
    k = (w + 0.5) / (w - 0.75)
    U, O = (k * 8 * D * x / (math.pi * d**3) for x in (low, high))
    assert (p["force_low"], p["force_high"]) == pytest.approx((low, high), rel=1e-12)
    assert (p["stress_low"], p["stress_high"]) == pytest.approx((U, O), rel=1e-12)
    assert p["stress_range"] == pytest.approx(O - U, rel=1e-9)
    rm = min(2800.0, 2218 - 817 * math.log10(d * 1e3)) * 1e6
    assert p["material"] == "EN10270-1-DH" and p["tensile_strength"] == pytest.approx(rm, rel=1e-12)
    # one load cycle per peak of the force over a q cycle -5 .. 5 .. -5 deg: 2 where the lift falls from q = 0
    cycle = np.concatenate([force, force[::-1][1:-1]])
    peaks = int(np.sum((cycle > np.roll(cycle, 1)) & (cycle >= np.roll(cycle, -1))))
    assert p["spring_cycles"] == peaks >= 2 and p["load_cycles"] == 8e6 * peaks > 1e7 and p["shot_peened"]
    allowed = min(0.36 * rm * (1 - U / (0.67 * rm)), 0.5 * rm - U)
    assert p["permissible_stroke"] == pytest.approx(allowed, rel=1e-12)
    assert p["safety_factor"] == pytest.approx(allowed / (O - U), rel=1e-9)
    assert (O - U < allowed) == p["life_infinite"] == p["passed"]  # below the endurance stroke: no damage
    check = next(c for c in sheet["checks"] if c["name"] == "follower_spring_fatigue")
    assert check["value"] == pytest.approx(p["safety_factor"], rel=1e-12) and check["ok"] == p["passed"]
    # the bar, as the springs' LSM's: tau = 16 T'(q + q_st) / (pi d^3) at the design force, d - IT9 (36 um), K_f 1.2,
    # Goodman through Zimmerli's shot-peened point to S_su = 0.67 x 1600 MPa, Basquin at the duty's 8e6 cycles
    bar, dz = f["torsion_bar"], sheet["design"]
    q_st = 1000 * dz["R"] / dz["T_prime"]
    tau = [16 * dz["T_prime"] * (q + q_st) / (math.pi * (dz["d"] - 36e-6) ** 3) for q in (-5 * DEG, 5 * DEG)]
    mean, amp = 1.2 * (tau[0] + tau[1]) / 2, 1.2 * (tau[1] - tau[0]) / 2
    s_su = 0.67 * 1600e6
    strength = 398e6 / (1 - 534e6 / s_su) * (8e6 / 1e7) ** (math.log10(0.36 / 0.42) / 2) * (1 - mean / s_su)
    assert bar["safety_factor"] == pytest.approx(strength / amp, rel=1e-6)
    md = (root / "export" / "sheet.md").read_text()
    assert "## Fatigue ([duty])" in md and "| follower springs |" in md and "## Tolerances of the built cam" in md


def test_a_duty_the_follower_springs_cannot_survive_fails_export_naming_them(tmp_path):
    path = tmp_path / "hard.toml"
    path.write_text(HARD)
    code, err = _run(["export", str(path), "--out", str(tmp_path / "out")])
    sheet = json.loads((tmp_path / "out" / "export" / "sheet.json").read_text())
    p = sheet["fatigue"]["springs"]
    assert code == 1 and not p["passed"] and "follower_spring_fatigue" in sheet["verdict"]["failed_checks"]
    assert p["safety_factor"] < 1 and p["life"] < 8e6 and not p["shot_peened"]
    line = err.strip().splitlines()[-1]
    assert "follower_spring_fatigue: the follower springs cannot survive the duty" in line
    assert f"safety factor {p['safety_factor']:.3g}" in line and f"life {p['life']:.3g} cycles" in line


# -- tolerances -----------------------------------------------------------------------------------------------
def test_the_monte_carlo_is_the_command_lines_by_its_seed(built, spec):
    """The in-process analysis of what the export wrote, with the sheet's samples and seed, gives the sheet's yields
    and bands exactly; the same seed twice the same units, another seed others."""
    _, code, err, sheet = built
    t = sheet["tolerance_analysis"]
    assert (spec.samples, spec.seed) == (t["samples"], t["seed"]) and "tolerances" in sheet
    limits = {r["name"]: r["limit"] for r in t["acceptance"]["requirements"]}
    assert all(spec.limit(n) == pytest.approx(v, rel=1e-12) for n, v in limits.items() if v is not None)
    result = cam_export.analyse_tolerances(spec, worst=False, study=False)
    for key in ("yield_as_built", "yield_adjusted", "yield_life"):
        assert getattr(result, key) == t[key]
    for name, m in result.summary.items():
        for stat in ("p05", "median", "p95", "min", "max"):
            assert m[stat] == pytest.approx(t["metrics"][name][stat], rel=1e-9, abs=1e-12), (name, stat)
    again = cam_export.analyse_tolerances(spec, worst=False, study=False)
    other = cam_export.analyse_tolerances(dataclasses.replace(spec, seed=spec.seed + 1), worst=False, study=False)
    fe = "max_force_error_adjusted"
    assert np.array_equal(result.samples[fe], again.samples[fe])
    assert not np.array_equal(result.samples[fe], other.samples[fe])
    # the verdict follows the springs' rule on the yield: below [tolerances] yield_min it exits 1, naming it
    v = sheet["verdict"]
    assert v["yield_passed"] == (v["yield_life"] >= v["yield_min"] == 0.99)
    assert (code == 0) == (v["yield_passed"] and v["nominal_checks_passed"])
    if not v["yield_passed"]:
        assert "yield_min" in err and v["worst_criterion"] in err


def _zero(spec, form=0.0):
    """``spec`` with every band zero but the form tolerance's, no relaxation."""
    bands = tuple(dataclasses.replace(b, lower=0.0, upper=0.0) for b in spec.bands)
    return dataclasses.replace(
        spec, form=dataclasses.replace(spec.form, lower=-form, upper=form), bands=bands, relaxation=None, samples=200
    )


def test_zero_tolerances_build_the_design_itself(built, spec):
    _, _, _, sheet = built
    result = cam_export.analyse_tolerances(_zero(spec), worst=False, study=False)
    assert result.yield_as_built == result.yield_adjusted == result.yield_life == 1.0
    # the design's force error by virtual work from the sheet's knots, on the analysis' angles
    d = spec.design
    assert list(d.lift) == sheet["cam"]["knots"]["lift"]
    q = spec.angles["stroke"]
    own = np.max(np.abs(_force_error(d, _lift(d.lift, d.stroke), q)))
    for name in ("max_force_error", "max_force_error_adjusted"):
        assert np.allclose(result.samples[name], own, rtol=1e-7, atol=0)
    k0 = sheet["performance"]["realised"]["stiffness_at_zero"]
    # (the design's K(0) sits on loop_stiffness_max, the adjustment's target: they agree to its round-off, 2e-8)
    assert np.allclose(result.samples["stiffness_at_zero_adjusted"], k0, rtol=5e-8, atol=0)
    assert np.max(np.abs(result.samples["preload_adjustment"])) < 1e-9  # m: nothing to adjust
    assert np.max(np.abs(result.samples["q_st_adjustment"])) < 1e-12  # rad


def test_the_force_errors_spread_grows_linearly_with_the_profiles_form_tolerance(spec):
    """The form error alone, +-5 um and +-10 um, the same seed: K_ACFS(0) as built is linear in the lift's knots
    (ratio 2 to 1e-3); the adjusted unit's force error nearly so."""

    def spread(t):
        r = cam_export.analyse_tolerances(dataclasses.replace(_zero(spec, t), samples=2000), worst=False, study=False)
        return np.std(r.samples["max_force_error_adjusted"]), np.std(r.samples["stiffness_at_zero"])

    (fe1, k1), (fe2, k2) = spread(5e-6), spread(10e-6)
    assert k2 / k1 == pytest.approx(2.0, abs=1e-3)
    assert 1.7 < fe2 / fe1 < 2.3 and fe1 > 0.5  # N: a spread well beyond round-off


def test_one_sampled_units_force_error_by_virtual_work_from_its_parameters(spec):
    """A unit of the full bands rebuilt from its drawn deviations by an independent route (the form error as scipy's
    spline through its control values, the roller's as dr / cos(alpha) - dr on the knots, T' ~ G d^4 / L), its
    adjusted preload and pre-twist taken from the analysis; then FE by differences of the energy, K_ACFS(0) from it."""
    result = cam_export.analyse_tolerances(dataclasses.replace(spec, samples=50, seed=5), worst=False, study=False)
    i = int(np.argmax(result.samples["max_force_error_adjusted"]))
    u = result.units.u[:, i]
    f = spec.form_points
    dev = dict(zip(cam_export.SCALARS, u[f:]))
    d, unit = spec.design, result.unit(i)
    uk = np.linspace(0, 1, len(d.lift))
    nominal = _lift(d.lift, d.stroke)
    rho = d.base_radius + d.roller_radius + nominal(uk)
    alpha = np.arctan(np.abs(nominal(uk, 1) / d.stroke) / rho)
    form = _lift(u[:f], 1.0)(uk)
    knots = np.array(d.lift) + form + dev["roller_radius"] * (1 / np.cos(alpha) - 1)
    assert np.allclose(unit.lift, knots, rtol=0, atol=1e-15)
    assert unit.roller_radius == pytest.approx(d.roller_radius + dev["roller_radius"], rel=1e-15)
    assert unit.follower_rate == pytest.approx(d.follower_rate + dev["k"], rel=1e-15)
    g0 = spec.problem.torsion_bar.shear_modulus
    ratio = (g0 + dev["G"]) / g0 * ((d.d + dev["d"]) / d.d) ** 4 * d.L_tor / (d.L_tor + dev["L_tor"])
    assert unit.T_prime == pytest.approx(d.T_prime * ratio, rel=1e-12)
    assert unit.q_st == pytest.approx(500 * d.R / unit.T_prime, rel=1e-12)  # the force setting reset
    spline = _lift(knots, d.stroke)
    fe = _force_error(unit, spline, spec.angles["stroke"])
    assert np.max(np.abs(fe)) == pytest.approx(result.samples["max_force_error_adjusted"][i], abs=1e-5)
    # K_ACFS(0) = V''(0) / R = [T' + N k_f (c0 + s) s''] / R at q = 0 (s' = 0), s'' of scipy's spline (differences
    # of V converge only as h there: s(|q|) has a |q|^3 term)
    x0 = unit.follower_preload + spline(0.0)
    k0 = (unit.T_prime + unit.followers * unit.follower_rate * x0 * spline(0.0, 2) / d.stroke**2) / unit.R
    assert k0 == pytest.approx(result.samples["stiffness_at_zero_adjusted"][i], rel=1e-9)
