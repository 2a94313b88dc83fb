"""Calibration as estimation (issue 20): MAP with priors on a physical plant.

A synthetic rig made here from known physical parameters (a fast speed loop, a two-mass mode, a sensor
filter, inertias unlike liu2018's) is recovered within two standard errors where the method says the
data identify a parameter; the paper's Eq. 60 names what it forces; a design change moves nothing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from synth.cli import main
from synth.frequency import calibrate as cb
from synth.frequency import physical
from synth.frequency.transfer import torsional_stiffness
from synth.model import lsm
from synth.problem.loader import load

PHYSICAL = "problems/liu2018_physical.toml"
STATIC = "problems/liu2018_static.csv"

#: The rig: a 0.3 kg*m^2 drive body with a 60 Hz speed loop, a 20 Hz mode on a 0.05 kg*m^2 input body,
#: a 25 ms sensor filter.
TRUE = {
    "motor_gain": 0.5,
    "motor_time_constant": 2e-3,
    "motor_damping": 0.6,
    "J1": 0.35,
    "coupling_inertia": 0.05,
    "coupling_stiffness": 0.05 * (2 * math.pi * 20) ** 2,
    "coupling_damping": 2 * 0.08 * math.sqrt(0.05 * 0.05 * (2 * math.pi * 20) ** 2),
    "speed_loop_gain": 0.3 * 2 * math.pi * 60,
    "mu1": 0.2,
    "mu2": 0.1,
    "sensor_time_constant": 0.025,
}
#: Priors off the truth by up to about one prior standard deviation.
OFF = {
    "motor_gain": 2.0,
    "motor_time_constant": 1.5,
    "motor_damping": 0.8,
    "J1": 1.2,
    "coupling_inertia": 0.7,
    "coupling_stiffness": 0.5,
    "coupling_damping": 2.0,
    "speed_loop_gain": 1.6,
    "mu1": 3.0,
    "mu2": 0.4,
    "sensor_time_constant": 2.0,
}
SPREAD = {
    "J1": 1.3,
    "coupling_inertia": 1.5,
    "motor_damping": 1.5,
    "motor_time_constant": 2.0,
    "speed_loop_gain": 2.0,
}


@pytest.fixture(scope="module")
def rig():
    problem = load("problems/liu2018_example.toml")
    design = problem.design
    base = dataclasses.replace(problem.dynamics, **TRUE)
    f = np.logspace(-1, math.log10(40.0), 60)
    h = physical.response(base, torsional_stiffness(design), design.R, f)
    priors = {
        n: physical.Prior(n, TRUE[n] * OFF[n], SPREAD.get(n, 3.0), "test: off the truth")
        for n in physical.names_of("two_mass+sensor")
    }
    start = dataclasses.replace(problem.dynamics, **{n: p.value for n, p in priors.items()})
    fit = physical.fit_map(design, start, f, h, "two_mass+sensor", priors)
    return fit, f, h, design


def test_synthetic_rig_recovers_what_it_identifies(rig):
    fit, f, h, design = rig
    identified = [n for n in fit.names if fit.identified[n]]
    assert len(identified) >= 7, fit.reasons  # the mode, the sensor, the gain, mu2 at least
    for n in identified:
        err = abs(math.log(fit.values[n] / TRUE[n]))
        assert err <= 2 * fit.log_sd[n] + 1e-9, (n, fit.values[n], TRUE[n], fit.log_sd[n])
    for n in ("coupling_stiffness", "sensor_time_constant", "mu2", "motor_gain"):
        assert fit.identified[n], (n, fit.reasons[n])
    # those not identified are marked and stay at their priors
    for n in fit.names:
        if not fit.identified[n] and n not in fit.fitted:
            assert fit.values[n] == pytest.approx(fit.priors[n].value, rel=1e-9)
    model = physical.response(fit.dynamics, torsional_stiffness(design), design.R, f)
    ratio = model / h
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.02
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 2.0


def test_synthetic_rig_posterior_narrows_where_the_data_speak(rig):
    fit, *_ = rig
    for n in fit.names:
        if fit.identified[n]:
            assert fit.log_sd[n] < physical.IDENTIFIED_FRACTION * fit.priors[n].log_sd
        else:
            assert fit.log_sd[n] >= physical.IDENTIFIED_FRACTION * fit.priors[n].log_sd * 0.999 or n in fit.fitted


def test_exact_jacobian_matches_differences(rig):
    """The CasADi Jacobian of the MAP residuals against central differences."""
    fit, f, h, design = rig
    names = fit.names
    k_t, R = torsional_stiffness(design), design.R
    x, _, res, _, _ = physical._solve(
        fit.dynamics, "two_mass+sensor", names, fit.priors, {}, f, h, k_t, R, (0.01, None), []
    )
    x = np.log([fit.values[n] for n in names])
    jac = res.jacobian(x)
    step = 1e-6
    num = np.column_stack([(res(x + step * e) - res(x - step * e)) / (2 * step) for e in np.eye(len(x))])
    assert np.max(np.abs(jac - num)) < 1e-4 * max(1.0, np.max(np.abs(num)))


@pytest.fixture(scope="module")
def liu_cal():
    problem = load(PHYSICAL)
    return cb.calibrate(problem, errors=STATIC)


def test_liu2018_map_names_what_eq60_forces(liu_cal):
    mf = liu_cal.map_fit
    assert mf is not None and liu_cal.to_json()["method"] == "MAP"
    for n in mf.names:
        lo, hi = physical.BOUNDS[n]
        assert lo <= mf.values[n] <= hi
    j1 = mf.z["J1"]
    if abs(j1) > 3:  # beyond three prior standard deviations of Eq. 44: the report must say what forces it
        assert any(s.startswith("J1 = ") and "forced by the real poles" in s for s in mf.forced)
    # every value beyond FORCED_Z prior standard deviations is named, with a measurement that settles it
    named = {s.split(" = ")[0] for s in mf.forced}
    assert named == {n for n in mf.names if abs(mf.z[n]) > physical.FORCED_Z}
    assert all("what would settle it" in s for s in mf.forced)
    # the structures are compared, best score first
    scores = [m.score for m in liu_cal.structures]
    assert scores == sorted(scores) and len(scores) == 4


def test_map_json_and_the_written_uncertainty(liu_cal, tmp_path):
    obj = liu_cal.to_json()
    for name in liu_cal.map_fit.names:
        p = obj["parameters"][name]
        assert {"value", "standard_error", "identified", "prior"} <= set(p)
        assert isinstance(p["identified"], bool)
    table = cb.problem_file_table(liu_cal)
    assert table["uncertainty"]["parameters"] == list(liu_cal.map_fit.names)
    assert "priors" in table
    import tomli_w

    path = tmp_path / "cal.toml"
    path.write_text(tomli_w.dumps(table))
    again = load(path)
    assert again.uncertainty is not None and again.uncertainty.parameters == liu_cal.map_fit.names
    assert again.dynamics.J1 == pytest.approx(liu_cal.dynamics.J1)


def test_a_design_change_moves_no_calibrated_parameter(liu_cal):
    """K(0) from 0.45 to 1.2 N/deg: the file's design is re-installed at the rig's stiffness for the fit."""
    problem = load(PHYSICAL)
    d = problem.design

    def at(n_per_deg):
        return d.replace(l_st=lsm.installed_length_for_stiffness(d, 0.0, n_per_deg / math.radians(1)))

    stiff, soft = at(1.2), at(0.8)
    assert float(lsm.stiffness(stiff, 0.0)) == pytest.approx(1.2 / math.radians(1), rel=1e-6)
    preferred = liu_cal.map_fit.structure
    priors = physical.read_priors(problem)
    f, h, _, _ = cb._target(problem, None, None)
    dc = cb.static_dc_gain(problem, 0.5)
    fits = []
    for d_ in (stiff, soft):
        rig_design = cb.identified_design(problem, d_)  # the data belong to the rig: 0.45 N/deg
        assert float(lsm.stiffness(rig_design, 0.0)) == pytest.approx(0.45 / math.radians(1), rel=1e-9)
        fits.append(physical.compare(rig_design, problem.dynamics, f, h, priors, dc, structures=(preferred,))[0])
    for n in liu_cal.map_fit.names:
        assert fits[0].values[n] == pytest.approx(fits[1].values[n], rel=1e-6), n
        # the file's design is the rig within its rounding (0.4501 against the stated 0.45 N/deg)
        assert fits[0].values[n] == pytest.approx(liu_cal.map_fit.values[n], rel=2e-3), n
    other = dataclasses.replace(problem.dynamics, **fits[0].values)
    third = dataclasses.replace(problem.dynamics, **fits[1].values)
    other = physical.dynamics_of(other, preferred, {})
    third = physical.dynamics_of(third, preferred, {})
    # the model loop then changes only through K_t: G1 of the stiff design is the same formula at its K_t
    from synth import loop

    k_t = torsional_stiffness(stiff)
    num, den = loop.g1_polynomials(other, k_t, stiff.R)
    num0, den0 = loop.g1_polynomials(third, k_t, stiff.R)
    assert np.allclose(num, num0, rtol=1e-6) and np.allclose(den, den0, rtol=1e-6)
    # and the stiffer LSM raises the loop gain in proportion at low frequency (force per speed command ~ K_t)
    s = 2j * math.pi * 0.2
    g_stiff = np.polyval(num, s) / np.polyval(den, s)
    nums, dens = loop.g1_polynomials(third, torsional_stiffness(soft), soft.R)
    g_soft = np.polyval(nums, s) / np.polyval(dens, s)
    assert 1.0 < abs(g_stiff / g_soft) <= 1.2 / 0.8 + 1e-9


def test_bad_priors_are_refused(tmp_path):
    text = open(PHYSICAL).read()
    bad = text.replace('J1 = { value = "0.67 kg*m^2", spread = 1.3,', 'J1 = { value = "0.67 kg*m^2", spread = 0.5,')
    assert bad != text
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    assert main(["calibrate", str(path), "--out", str(tmp_path / "o")]) == 2
    bad = text.replace("[priors]\n", "[priors]\nwheel = { value = 1.0 }\n")
    path.write_text(bad)
    assert main(["calibrate", str(path), "--out", str(tmp_path / "o")]) == 2


def test_the_optimum_does_not_hang_on_the_screening_seed(liu_cal, monkeypatch):
    """The MAP objective has local minima: the screened starts must find the same optimum from another seed."""
    problem = load(PHYSICAL)
    monkeypatch.setattr(physical, "SCREEN_SEED", 3)
    other = cb.calibrate(problem, errors=STATIC)
    assert other.map_fit.structure == liu_cal.map_fit.structure
    assert other.map_fit.score == pytest.approx(liu_cal.map_fit.score, rel=1e-6)
    for n in liu_cal.map_fit.names:
        assert other.map_fit.values[n] == pytest.approx(liu_cal.map_fit.values[n], rel=1e-4), n


def test_the_drive_body_keeps_the_motor_side_inertia(liu_cal):
    """Eq. 44's motor side stays on the drive body: J1 - coupling_inertia within 3 prior sd of its prior."""
    mf = liu_cal.map_fit
    body = physical.drive_body_prior(mf.priors)
    assert body is not None
    j_d = mf.values["J1"] - mf.values["coupling_inertia"]
    assert abs(math.log(j_d) - body[0]) / body[1] < 3
    assert abs(mf.z["J1"]) < 3  # Eq. 44's J1 within three prior standard deviations


def test_calibrating_the_calibrated_file_again_changes_nothing(liu_cal, tmp_path):
    """Every prior used is written into the calibrated file's [priors] (the defaulted ones too), so its
    [dynamics], now the posterior, is not taken as a prior: the data are not counted twice."""
    import tomli_w

    path = tmp_path / "calibrated.toml"
    path.write_text(tomli_w.dumps(cb.problem_file_table(liu_cal)))
    again = cb.calibrate(load(path), errors=STATIC)
    assert again.map_fit.structure == liu_cal.map_fit.structure
    for n in liu_cal.map_fit.names:
        assert getattr(again.dynamics, n) == pytest.approx(getattr(liu_cal.dynamics, n), rel=1e-6), n


def test_mu1_is_kept_and_its_prior_refused(tmp_path):
    """mu1 enters G1 only as k_v + mu1: not fitted, not spread, and a prior for it is refused (it would be
    silently unused)."""
    text = open(PHYSICAL).read()
    path = tmp_path / "mu1.toml"
    path.write_text(text.replace("[priors]\n", '[priors]\nmu1 = { value = "0.5 N*m*s/rad", spread = 10.0 }\n'))
    assert main(["calibrate", str(path), "--out", str(tmp_path / "o")]) == 2
    problem = load(PHYSICAL)
    assert "mu1" not in problem.uncertainty.parameters


def test_an_uncertainty_of_a_value_the_file_lacks_is_refused(tmp_path, capsys):
    text = open(PHYSICAL).read()
    head, _, _ = text.partition("\n[uncertainty]\n")
    bad = head + '\n[uncertainty]\nparameters = ["sensor_time_constant"]\nlog_standard_errors = [1.0]\n'
    path = tmp_path / "absent.toml"
    path.write_text(bad)
    assert main(["verify", str(path), "--skip-simulation", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "uncertainty.parameters" in err and "sensor_time_constant" in err and "Traceback" not in err


def test_the_command_line_calibrates_on_the_rig_too(tmp_path, liu_cal):
    """synth calibrate of a file whose [design] was changed to 1.2 N/deg fits on the rig of its [plant]
    (0.45 N/deg) as the Python call does: the same calibrated values (the CLI passes the file's design on)."""
    import tomli_w

    problem = load(PHYSICAL)
    d = problem.design
    stiff = d.replace(l_st=lsm.installed_length_for_stiffness(d, 0.0, 1.2 / math.radians(1)))
    table = problem.replace(design=stiff).to_dict()
    path = tmp_path / "stiff.toml"
    path.write_text(tomli_w.dumps(table))
    out = tmp_path / "o"
    assert main(["calibrate", str(path), "--errors", STATIC, "--out", str(out)]) == 0
    again = load(out / "calibration" / "calibrated.toml")
    for n in liu_cal.map_fit.names:
        assert getattr(again.dynamics, n) == pytest.approx(getattr(liu_cal.dynamics, n), rel=2e-3), n


def test_one_structure_can_be_asked_for(tmp_path):
    """--structure fits that structure only: the rigid input on Eq. 60 needs the heavy J1 it names."""
    import json

    out = tmp_path / "o"
    assert main(["calibrate", PHYSICAL, "--errors", STATIC, "--structure", "rigid", "--json", "--out", str(out)]) == 0
    obj = json.loads((out / "calibration" / "calibration.json").read_text())
    assert obj["structure"] == "rigid" and [s["structure"] for s in obj["structures"]] == ["rigid"]
    assert obj["parameters"]["J1"]["value"] > 5.0  # Eq. 60's middle real pole on a rigid input
    assert any(s.startswith("J1 = ") for s in obj["forced"])
    assert main(["calibrate", PHYSICAL, "--structure", "three_mass", "--out", str(tmp_path / "x")]) == 2
