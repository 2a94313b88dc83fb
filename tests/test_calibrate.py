"""`synth calibrate`: the model's G1 fitted to an identified plant, swept-sine data and measured errors."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import control as ct
import numpy as np
import pytest

from synth.cli import main
from synth.dynamics.controller import controller_tf
from synth.frequency.calibrate import Measurement, calibrate, fit_errors, read_errors, static_dc_gain
from synth.frequency.margins import analyse
from synth.frequency.sweep import virtual_sweep
from synth.frequency.transfer import g1
from synth.problem import load_problem
from synth.problem.types import IdentifiedPlant
from tests.conftest import EXAMPLE, PROBLEMS, example_text, run_cli, write_problem

EQ60 = ct.tf([4.031e5, 2.87e5], [1, 29.65, 6233, 4.372e4, 1912])
ERRORS = PROBLEMS / "liu2018_fig27.csv"
BAND = np.logspace(math.log10(0.3), 1, 200)  # the 0.3-10 Hz, independent of the fitted grid


def g1_errors(problem, plant):
    """Max relative gain and phase (deg) error of the problem's model G1 against ``plant`` over 0.3-10 Hz."""
    s = 2j * math.pi * BAND
    model, target = g1(problem.design, problem.dynamics), plant
    ratio = np.array([complex(model(x)) / complex(target(x)) for x in s])
    return float(np.max(np.abs(np.abs(ratio) - 1))), float(np.max(np.abs(np.degrees(np.angle(ratio)))))


def with_plant(problem, tf, source="test"):
    num, den = (np.asarray(v, float).ravel() for v in (tf.num[0][0], tf.den[0][0]))
    return dataclasses.replace(problem, plant=IdentifiedPlant(tuple(num / den[0]), tuple(den / den[0]), source))


@pytest.fixture(scope="module")
def start(example):
    """The shipped example with its [dynamics] put back to the catalogue estimates (ideal drive)."""
    return dataclasses.replace(
        example,
        dynamics=dataclasses.replace(
            example.dynamics,
            speed_loop_gain=None,
            J1=0.66565,
            mu2=0.05,
            motor_gain=2.0,
            motor_time_constant=0.0128,
            motor_damping=0.15,
            torque_limit=120.0,
        ),
    )


@pytest.fixture(scope="module")
def eq60(start):
    return calibrate(start)


@pytest.fixture(scope="module")
def with_errors(start):
    return calibrate(start, errors=ERRORS)


@pytest.mark.parametrize("which", ["eq60", "with_errors"])
def test_calibrated_to_eq_60_within_5_percent_and_5_deg(request, which):
    cal = request.getfixturevalue(which)
    assert cal.drive == "servo"
    gain, phase = g1_errors(cal.problem, EQ60)
    assert gain < 0.05 and phase < 5.0
    assert cal.max_gain_error == pytest.approx(max(gain, cal.max_gain_error))  # the report's own figure is sound
    assert cal.band_hz == (0.1, 15.0)


@pytest.mark.parametrize("which", ["eq60", "with_errors"])
def test_model_loop_with_the_papers_controller_gives_the_papers_margins(request, which):
    """3.10 Hz, 10.95 dB and 30 deg (Eq. 60-62, Fig. 21) within 3 %, on the model's own G1."""
    p = request.getfixturevalue(which).problem
    r = analyse(controller_tf(p.controller) * g1(p.design, p.dynamics))
    assert r.crossover_hz == pytest.approx(3.10, rel=0.03)
    assert r.gain_margin_db == pytest.approx(10.95, rel=0.03)
    assert r.phase_margin_deg == pytest.approx(30.0, rel=0.03)


def test_the_starting_model_misses_eq_60(start):
    """What calibration fixes: the catalogue estimates' G1 is far from Eq. 60 (the issue's 2.887 Hz, 9.40 dB)."""
    gain, phase = g1_errors(start, EQ60)
    assert gain > 0.2 and phase > 30
    r = analyse(controller_tf(start.controller) * g1(start.design, start.dynamics))
    assert r.crossover_hz == pytest.approx(2.887, abs=0.005) and r.gain_margin_db == pytest.approx(9.40, abs=0.01)


RIG = {
    "J1": 2.5,
    "speed_loop_gain": 30.0,
    "mu2": 1.2,
    "motor_gain": 0.8,
    "motor_time_constant": 0.008,
    "motor_damping": 0.35,
}


def test_a_plant_of_my_own_making_is_recovered(start):
    """A different drive and inertia (not Eq. 60): same accuracy, and the rig's own values come back."""
    rig = dataclasses.replace(start.dynamics, **RIG)
    target = g1(start.design, rig)
    cal = calibrate(with_plant(start, target))
    gain, phase = g1_errors(cal.problem, target)
    assert gain < 0.05 and phase < 5.0
    for name, value in RIG.items():
        assert getattr(cal.dynamics, name) == pytest.approx(value, rel=1e-4)
    c = controller_tf(start.controller)
    want, got = analyse(c * target), analyse(c * g1(cal.problem.design, cal.dynamics))
    for key in ("crossover_hz", "gain_margin_db", "phase_margin_deg"):
        assert getattr(got, key) == pytest.approx(getattr(want, key), rel=0.03)


def test_an_ideal_drive_plant_is_recognised(start):
    """A plant of the paper's own form (Eq. 53: an integrator, no yielding drive) is fitted as such."""
    cal = calibrate(with_plant(start, g1(start.design, start.dynamics)))
    assert cal.drive == "ideal" and cal.dynamics.speed_loop_gain is None
    assert cal.dynamics.mu2 == pytest.approx(0.05, rel=1e-6)
    assert cal.dynamics.motor_gain == pytest.approx(2.0, rel=1e-6)


@pytest.fixture(scope="module")
def swept_rig(start, tmp_path_factory):
    """Swept-sine data of a hidden rig, measured on the simulator (the time domain), as a CSV."""
    hidden = dataclasses.replace(start, dynamics=dataclasses.replace(start.dynamics, **RIG))
    f = np.logspace(-1, math.log10(15), 24)
    data = virtual_sweep(hidden, start.design, f, cycles=6)
    path = tmp_path_factory.mktemp("sweep") / "frequency_response.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frequency", "real", "imag"])
        w.writerows(zip(data["frequency_hz"], data["real"], data["imag"]))
    return hidden, path


def test_swept_sine_data_of_a_rig_calibrate_the_model(start, swept_rig):
    hidden, path = swept_rig
    cal = calibrate(start, data=path)
    assert cal.band_hz == pytest.approx((0.1, 15.0))
    truth = g1(hidden.design, hidden.dynamics)
    gain, phase = g1_errors(cal.problem, truth)
    assert gain < 0.05 and phase < 5.0
    for name in ("J1", "speed_loop_gain", "mu2"):
        assert getattr(cal.dynamics, name) == pytest.approx(RIG[name], rel=0.05)


def test_shipped_dynamics_are_what_calibrate_gives(example, with_errors):
    """problems/liu2018_example.toml carries the output of the calibration, rounded to 7 digits."""
    for name in ("J1", "mu2", "motor_gain", "motor_time_constant", "motor_damping", "speed_loop_gain"):
        assert getattr(example.dynamics, name) == pytest.approx(getattr(with_errors.dynamics, name), rel=1e-5)
    assert example.dynamics.torque_limit == pytest.approx(with_errors.dynamics.torque_limit, abs=0.05)
    assert with_errors.errors_fit.parameter == "torque_limit"


def test_calibration_is_deterministic(start, eq60):
    again = calibrate(start)
    assert again.dynamics == eq60.dynamics


@pytest.mark.parametrize("error", [0.5, 1.0])
def test_a_static_error_fixes_the_dc_gain(start, error):
    """G1(0) = (F_ref - e) / (P e); the calibrated loop then holds the fixed end e below the setpoint."""
    from synth.dynamics.simulate import Simulator

    cal = calibrate(start, errors=[Measurement(0.0, 0.0, error)])
    d = cal.dynamics
    assert d.motor_gain * d.speed_loop_gain / cal.design.R == pytest.approx(static_dc_gain(start, error), rel=1e-9)
    gain, phase = g1_errors(cal.problem, EQ60)
    assert gain < 0.05 and phase < 5.0  # Eq. 60's DC gain was an extrapolation: the band barely moves
    quiet = dataclasses.replace(
        cal.problem,
        dynamics=dataclasses.replace(d, sensor_noise=0.0, sensor_resolution=0.0, coulomb_input=0.0, coulomb_output=0.0),
    )
    sc = dataclasses.replace(next(s for s in quiet.scenarios if s.kind == "fixed_end"), duration=10.0)
    r = Simulator(quiet, quiet.design).run(sc)
    assert r.metrics["setpoint"] - r.series["force"][-1] == pytest.approx(error, rel=2e-3)


def test_fit_errors_recovers_a_torque_limit(eq60):
    """Stage 2 round trip: 'measure' a saturating 2 Hz cell at a known torque limit and bounds at 1 and
    5 Hz (as the paper's text gives them), fit the limit back. One number alone is not enough: the
    saturated error is not monotone in the limit (it falls off a cliff a few N*m above the onset of
    saturation), and a far lower limit meets it too."""
    from synth.dynamics.simulate import Simulator

    p = eq60.problem
    truth = dataclasses.replace(p, dynamics=dataclasses.replace(p.dynamics, torque_limit=66.0))
    grid = next(s for s in p.scenarios if s.kind == "excitation_grid")
    sim = Simulator(truth, p.design)
    measured = {f: sim.cell(grid, f, 17.3e-3)["force_error_max"] for f in (1.0, 2.0, 5.0)}
    unsaturated = Simulator(p, p.design).cell(grid, 2.0, 17.3e-3)["force_error_max"]
    assert measured[2.0] > 1.5 * unsaturated  # the limit matters in this cell
    data = [Measurement(2.0, 17.3e-3, measured[2.0])] + [
        Measurement(f, 17.3e-3, 1.05 * measured[f], "<=") for f in (1.0, 5.0)
    ]
    fitted, fit = fit_errors(p, p.design, data)
    assert fit.value == pytest.approx(66.0, abs=1.5)
    assert fit.rows[0][2] == pytest.approx(measured[2.0], rel=0.02)
    alone = fit_errors(p, p.design, data[:1])[1]
    assert alone.rows[0][2] == pytest.approx(measured[2.0], rel=0.02)  # met, but maybe by another limit


def test_calibrate_cli_json_contract_and_a_complete_problem_file(tmp_path):
    proc = run_cli("calibrate", EXAMPLE, "--json", "--errors", ERRORS, "--out", tmp_path / "c", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    obj = json.loads(proc.stdout)
    assert {"problem_file", "max_gain_error", "max_phase_error_deg", "band_hz"} <= set(obj)
    assert obj["band_hz"] == [0.1, 15.0] and obj["max_gain_error"] < 0.05 and obj["max_phase_error_deg"] < 5
    path = tmp_path / "c" / "calibration" / "calibrated.toml"
    assert obj["problem_file"] == str(path.resolve())
    calibrated = load_problem(path)  # a complete, valid problem file
    assert calibrated.dynamics.speed_loop_gain == pytest.approx(obj["parameters"]["speed_loop_gain"]["value"])
    assert "fitted to" in calibrated.dynamics.source and "kept from" in calibrated.dynamics.source
    original = load_problem(EXAMPLE)
    assert calibrated.design == original.design and calibrated.scenarios == original.scenarios
    assert main(["verify", str(path), "--skip-simulation", "--out", str(tmp_path / "v")]) == 0


@pytest.mark.parametrize(
    "args,words",
    [
        (["--data", "missing.csv"], "missing.csv"),
        (["--band", "10", "1"], "--band"),
        (["--errors", "bad.csv"], "relation"),
    ],
)
def test_calibrate_bad_input_exits_2(tmp_path, capsys, args, words):
    (tmp_path / "bad.csv").write_text("frequency,amplitude,force_error,relation\n2,0.0173,20,~\n")
    args = [str(tmp_path / a) if a.endswith(".csv") else a for a in args]
    assert main(["calibrate", str(EXAMPLE), *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_calibrate_without_a_plant_or_data_exits_2(tmp_path, capsys):
    text = example_text(**{"plant.source": None, "plant.numerator": None, "plant.denominator": None})
    text = text.replace("[plant]\n", "")
    assert main(["calibrate", str(write_problem(tmp_path, text)), "--out", str(tmp_path / "o")]) == 2
    assert "[plant]" in capsys.readouterr().err


def test_read_errors_accepts_the_papers_file():
    ms = read_errors(ERRORS)
    assert ms[0].static and ms[0].force_error == 0.5
    assert [(m.frequency, m.relation) for m in ms[1:]] == [(2.0, "="), (1.0, "<="), (5.0, "<=")]
