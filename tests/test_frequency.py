"""Bandwidth check, identification, tuning and `synth verify`."""

from __future__ import annotations

import csv
import json
import math

import control as ct
import numpy as np
import pytest

from synth.cli import main
from synth.dynamics.controller import controller_tf
from synth.frequency.identify import fit
from synth.frequency.margins import analyse, bandwidth_check, controller_hf_gain
from synth.frequency.sweep import virtual_sweep
from synth.frequency.transfer import g1
from synth.problem.types import ControllerSpec
from tests.conftest import EXAMPLE, PROBLEMS, example_text, write_problem

PAPER_G = ct.tf([4.031e5, 2.87e5], [1, 29.65, 6233, 4.372e4, 1912])


@pytest.fixture()
def cli(tmp_path, capsys, monkeypatch):
    """``synth ARGS`` in-process, run from the test's folder (as a user's shell would): (exit code, stdout,
    stderr). In-process: a subprocess of its own would import synth and python-control again for each command."""
    monkeypatch.chdir(tmp_path)

    def run(*args) -> tuple[int, str, str]:
        capsys.readouterr()
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def test_paper_bandwidth_and_margins():
    """Eq. 60-62: crossover about 3 Hz, gain margin about 11 dB, phase margin about 30 deg (Fig. 21)."""
    r = analyse(controller_tf(ControllerSpec()) * PAPER_G, "identified")
    assert 2.9 <= r.crossover_hz <= 3.3
    assert r.gain_margin_db == pytest.approx(11.0, abs=0.5)
    assert r.phase_margin_deg == pytest.approx(30.0, abs=1.0)
    assert r.stable and r.phase_crossover_hz > r.gain_crossover_hz
    assert r.closed_loop_bandwidth_hz > r.crossover_hz


def test_controller_transfer_function_is_eq_61_times_62():
    c = ControllerSpec()
    s = 2j * math.pi * 1.7
    expected = (4.5 + 0.006 * 550 * s / (s + 550)) * (0.01 * s + 1) / (0.8 * s + 1)
    assert complex(controller_tf(c)(s)) == pytest.approx(expected, rel=1e-12)
    assert controller_hf_gain(c) == pytest.approx((4.5 + 0.006 * 550) * 0.01 / 0.8)


@pytest.mark.parametrize("seed", range(5))
def test_identification_round_trip(seed):
    """One zero, four poles (shaped like Eq. 60: a slow pole, a fast one, a lightly damped pair), 60
    frequencies over 0.02-25 Hz, 1 % complex noise: poles and zero recovered within 2 %."""
    zeros, poles = np.array([-3.0]), np.array([-0.5, -20.0, -12 + 75j, -12 - 75j])
    num, den = 1e5 * np.poly(zeros), np.real(np.poly(poles))
    f = np.logspace(math.log10(0.02), math.log10(25), 60)
    s = 2j * math.pi * f
    rng = np.random.default_rng(seed)
    h = (
        np.polyval(num, s)
        / np.polyval(den, s)
        * (1 + 0.01 * (rng.standard_normal(60) + 1j * rng.standard_normal(60)) / math.sqrt(2))
    )
    r = fit(f, h, 1, 4)
    for true in poles:
        assert np.min(np.abs(r.poles - true)) / abs(true) < 0.02
    assert abs(r.zeros[0] - zeros[0]) / abs(zeros[0]) < 0.02
    assert r.fit_error < 0.02


def test_identification_enforces_stable_poles():
    f = np.logspace(-1, 1, 40)
    s = 2j * math.pi * f
    h = 10 / (s - 3.0)  # an unstable pole: the fit must return a stable one
    r = fit(f, h, 0, 1)
    assert np.all(r.poles.real < 0)


def test_virtual_sweep_identifies_g1(example):
    """The simulator in its linear regime: identified G1 (one zero, four poles, as Eq. 60) within 5 % in
    gain and 5 deg in phase to 5 Hz."""
    f = np.logspace(-1, math.log10(15), 30)
    d = virtual_sweep(example, example.design, f)
    r = fit(d["frequency_hz"], d["real"] + 1j * d["imag"], 1, 4)
    band = f <= 5
    true = np.array([complex(g1(example.design, example.dynamics)(2j * math.pi * x)) for x in f[band]])
    got = r.response(f[band])
    assert np.max(np.abs(np.abs(got) / np.abs(true) - 1)) < 0.05
    assert np.max(np.abs(np.degrees(np.angle(got / true)))) < 5.0


def test_verify_liu2018_passes_with_the_papers_controller(tmp_path, cli):
    code, out, _ = cli("verify", PROBLEMS / "liu2018.toml", "--json", "--plots", "--out", tmp_path / "v")
    obj = json.loads(out)
    assert code == 0, [r for r in obj["requirements"] if not r["ok"]]
    b = obj["bandwidth"]
    assert {
        "crossover_hz",
        "gain_margin_db",
        "phase_margin_deg",
        "gain_crossover_hz",
        "phase_crossover_hz",
        "closed_loop_bandwidth_hz",
        "stable",
        "plant",
    } <= set(b)
    assert b["plant"] == "identified" and b["stable"]
    assert obj["simulation"]["scenarios"] and obj["passed"] is True
    names = {r["name"] for r in obj["requirements"]}
    assert {"stable", "bandwidth", "gain_margin", "phase_margin", "steady_state_error:fixed_end"} <= names
    assert (tmp_path / "v" / "verification" / "bode.png").stat().st_size > 0


def test_destabilising_gain_exits_1_and_says_unstable(tmp_path, capsys):
    path = write_problem(tmp_path, example_text(**{"controller.P": "P = 45"}))
    assert main(["verify", str(path), "--skip-simulation", "--no-plots", "--out", str(tmp_path / "v")]) == 1
    cap = capsys.readouterr()
    assert "unstable" in cap.err and "unstable" in cap.out.lower()
    assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err


def test_failed_requirement_is_named_with_its_shortfall(tmp_path, capsys):
    path = write_problem(tmp_path, example_text(**{"verification.bandwidth_min": 'bandwidth_min = "5 Hz"'}))
    assert main(["verify", str(path), "--skip-simulation", "--out", str(tmp_path / "v")]) == 1
    err = capsys.readouterr().err
    assert "bandwidth" in err and "short by" in err and "5 Hz" in err


def test_identified_plant_needs_no_dynamics(tmp_path, cli):
    text = (
        example_text().split("# ---- ACFS dynamics")[0]
        + """
[controller]
P = 4.5

[plant]
numerator = [4.031e5, 2.87e5]
denominator = [1, 29.65, 6233, 4.372e4, 1912]

[verification]
bandwidth_min = "3 Hz"
"""
    )
    code, out, err = cli(
        "verify", write_problem(tmp_path, text), "--skip-simulation", "--json", "--out", tmp_path / "v"
    )
    assert code == 0, err
    assert json.loads(out)["simulation"] is None


def test_model_plant_is_g1_when_no_plant_is_given(example):
    import dataclasses

    r = bandwidth_check(dataclasses.replace(example, plant=None), example.design)
    assert r.plant == "model"
    s = 2j * math.pi * 2.0
    assert complex(r.plant_tf(s)) == pytest.approx(complex(g1(example.design, example.dynamics)(s)))


# The tuner's tests (its answer passes synth verify, the report, the CLI contract, the seed):
# tests/test_tune_verify.py.


def _write_csv(path, f, h, mode):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        if mode == "polar":
            w.writerow(["frequency", "gain", "phase"])
            w.writerows(zip(f, np.abs(h), np.degrees(np.angle(h))))
        else:
            w.writerow(["frequency", "real", "imag"])
            w.writerows(zip(f, h.real, h.imag))


@pytest.mark.parametrize("mode", ["polar", "complex"])
def test_identify_cli_contract(tmp_path, cli, mode):
    f = np.logspace(-1, math.log10(15), 40)
    s = 2j * math.pi * f
    h = np.polyval([4.031e5, 2.87e5], s) / np.polyval([1, 29.65, 6233, 4.372e4, 1912], s)
    _write_csv(tmp_path / "data.csv", f, h, mode)
    code, out, err = cli(
        "identify", tmp_path / "data.csv", "--zeros", "1", "--poles", "4", "--json", "--plots", "--out", tmp_path / "id"
    )
    assert code == 0, err
    obj = json.loads(out)
    assert {"numerator", "denominator", "zeros", "poles", "fit_error"} <= set(obj)
    assert obj["denominator"][0] == 1.0
    np.testing.assert_allclose(obj["denominator"], [1, 29.65, 6233, 4.372e4, 1912], rtol=1e-6)
    assert (tmp_path / "id" / "identify" / "bode.png").exists() and (
        tmp_path / "id" / "identify" / "plant.toml"
    ).exists()


@pytest.mark.parametrize(
    "text,words",
    [
        ("freq,gain,phase\n1,2,3\n", "frequency"),
        ("frequency,gain\n1,2\n2,3\n", "phase"),
        ("frequency,gain,phase\n1,x,3\n2,3,4\n", "numbers"),
    ],
)
def test_identify_bad_csv_exits_2(tmp_path, capsys, text, words):
    (tmp_path / "d.csv").write_text(text)
    assert main(["identify", str(tmp_path / "d.csv"), "--zeros", "0", "--poles", "1"]) == 2
    err = capsys.readouterr().err
    assert "d.csv" in err and words in err and len(err.strip().splitlines()) == 1


def test_swept_sine_cli_writes_an_identifiable_csv(tmp_path, cli):
    code, _, err = cli("swept-sine", EXAMPLE, "--points", "12", "--fmax", "5", "--out", tmp_path / "s")
    assert code == 0, err
    csv_path = tmp_path / "s" / "swept_sine" / "frequency_response.csv"
    code, out, err = cli("identify", csv_path, "--zeros", "1", "--poles", "3", "--json", "--out", tmp_path / "i")
    assert code == 0, err
    assert json.loads(out)["fit_error"] < 0.05
