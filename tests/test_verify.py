"""`synth verify` on both loops, the settling requirement, and `synth tune --objective grid`."""

from __future__ import annotations

import dataclasses
import json
import math

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from synth.cli import main
from synth.dynamics.controller import controller_tf
from synth.frequency.margins import controller_hf_gain, loops
from synth.frequency.tune import tune
from synth.problem.types import ControllerSpec
from synth.verification import verify
from tests.conftest import example_text, write_problem

EQ60_NUM, EQ60_DEN = [4.031e5, 2.87e5], [1, 29.65, 6233, 4.372e4, 1912]
#: The shipped file's [dynamics] put back to the catalogue estimates (the ideal drive of Eq. 53).
ESTIMATES = {
    "dynamics.speed_loop_gain": None,
    "dynamics.motor_gain": "motor_gain = 2.0",
    "dynamics.mu2": 'mu2 = "0.05 N*m*s/rad"',
    "dynamics.J1": 'J1 = "0.66565 kg*m^2"',
    "dynamics.motor_time_constant": 'motor_time_constant = "12.8 ms"',
    "dynamics.motor_damping": "motor_damping = 0.15",
}


def test_the_shipped_file_passes_both_loops(example):
    v = verify(example, skip_simulation=True)
    assert set(v.loops) == {"identified", "model"} and v.passed
    d = v.disagreement
    assert d["max_gain_error"] < 0.01 and d["max_phase_error_deg"] < 1.0
    assert d["band_hz"][0] == pytest.approx(3.10 / 3, rel=0.01)


def test_verify_fails_when_the_model_loop_fails_naming_the_loop(tmp_path, capsys):
    """The identified loop passes, the model's (the estimates) does not: exit 1, the model loop named."""
    path = write_problem(tmp_path, example_text(**ESTIMATES))
    assert main(["verify", str(path), "--skip-simulation", "--json", "--plots", "--out", str(tmp_path / "v")]) == 1
    out, err = capsys.readouterr()
    obj = json.loads(out)
    assert len(err.strip().splitlines()) == 1 and "model loop: bandwidth" in err and "identified loop" not in err
    assert obj["loops"]["identified"]["passed"] is True and obj["loops"]["model"]["passed"] is False
    keys = {"bandwidth", "simulation", "requirements", "passed"}
    assert keys <= set(obj) and all(set(obj["loops"][n]) == keys | {"decides", "why"} for n in ("identified", "model"))
    assert (
        obj["deciding_loops"] == ["identified", "model"] and obj["identified_applicability"]["status"] == "applicable"
    )
    assert obj["bandwidth"] == obj["loops"]["identified"]["bandwidth"]  # the top level describes the identified loop
    model = {r["name"]: r for r in obj["loops"]["model"]["requirements"]}
    assert model["bandwidth"]["value"] == pytest.approx(2.887, abs=0.005) and not model["bandwidth"]["ok"]
    assert model["gain_margin"]["value"] == pytest.approx(9.40, abs=0.01) and not model["gain_margin"]["ok"]
    assert obj["disagreement"]["max_gain_error"] > 0.2
    assert (tmp_path / "v" / "verification" / "bode_model.png").stat().st_size > 0


def test_checks_are_si(example):
    checks = {c.name: c for c in verify(example, skip_simulation=True).loops["identified"].checks}
    pm = checks["phase_margin"]
    assert pm.unit == "rad" and pm.value == pytest.approx(math.radians(29.986), rel=1e-4)
    assert pm.limit == pytest.approx(math.radians(29.9))
    assert checks["bandwidth"].unit == "Hz" and checks["gain_margin"].unit == "dB"
    assert checks["settling_time"].unit == "s" and checks["settling_time"].key == "verification.settling_time_max"


def _slow_plant(pole=0.02, target=-0.024):
    """Eq. 60 times a slow doublet (s + z) / (s + pole), z chosen so the paper's loop has its slowest
    closed-loop pole at ``target``: an offset then takes 1 / 0.024 = 42 s to decay."""
    c = controller_tf(ControllerSpec())

    def slowest(z):
        g = ct.tf(np.polymul(EQ60_NUM, [1, z]), np.polymul(EQ60_DEN, [1, pole]))
        return max(p.real for p in ct.poles(ct.feedback(c * g, 1))) - target

    z = brentq(slowest, pole * 1.0001, 0.0299)
    return np.polymul(EQ60_NUM, [1, z]), np.polymul(EQ60_DEN, [1, pole])


def test_a_slow_closed_loop_pole_fails_on_settling(tmp_path, capsys):
    num, den = _slow_plant()
    text = example_text(
        **{
            "plant.numerator": f"numerator = {list(map(float, num))}",
            "plant.denominator": f"denominator = {list(map(float, den))}",
        }
    )
    path = write_problem(tmp_path, text)
    assert main(["verify", str(path), "--skip-simulation", "--json", "--plots", "--out", str(tmp_path / "v")]) == 1
    out, err = capsys.readouterr()
    ident = {r["name"]: r for r in json.loads(out)["loops"]["identified"]["requirements"]}
    assert ident["settling_time"]["value"] == pytest.approx(4 / 0.024, rel=1e-3) and not ident["settling_time"]["ok"]
    for name in ("stable", "bandwidth", "gain_margin", "phase_margin"):  # the margins do not see it
        assert ident[name]["ok"], name
    assert "identified loop: settling_time" in err and "slowest closed-loop pole -0.024" in err


@pytest.fixture(scope="module")
def small_grid(example):
    """The shipped example with a small excitation grid (two frequencies, the largest amplitude)."""
    sc = tuple(
        dataclasses.replace(s, frequencies=(1.0, 2.0), amplitudes=(17.3e-3,), cycles=3, settle_cycles=2)
        if s.kind == "excitation_grid"
        else s
        for s in example.scenarios
    )
    return dataclasses.replace(example, scenarios=sc)


def test_tune_grid_lowers_the_worst_grid_error_at_the_required_margins(small_grid):
    t = tune(small_grid, objective="grid", max_simulations=25)
    assert t.objective == "grid" and t.grid_error < t.baseline_grid_error
    ver = small_grid.verification
    for name, bw in loops(small_grid, small_grid.design, t.controller).items():
        assert bw.stable, name
        assert bw.gain_margin_db >= ver.gain_margin_min - 1e-9 and bw.crossover_hz >= ver.bandwidth_min - 1e-9
        assert math.radians(bw.phase_margin_deg) >= ver.phase_margin_min - 1e-9
        assert bw.settling_time <= ver.settling_time_max
    assert controller_hf_gain(t.controller) <= t.hf_gain_max * (1 + 1e-9)
    from synth.dynamics.simulate import Simulator

    grid = next(s for s in small_grid.scenarios if s.kind == "excitation_grid")
    again = Simulator(small_grid, small_grid.design, controller=t.controller).run(grid).metrics["max_force_error"]
    assert again == pytest.approx(t.grid_error, rel=1e-9)  # the reported error is the tuned controller's


def test_tune_cli_grid_objective(tmp_path, capsys):
    text = example_text().replace(
        'kind = "excitation_grid"',
        'kind = "excitation_grid"\nfrequencies = [2.0]\namplitudes = ["17.3 mm/s"]\ncycles = 2\nsettle_cycles = 1',
    )
    path = write_problem(tmp_path, text)
    # the command line's contract, on a small budget (the search itself: the test above; the defaults, 100
    # candidates from 20 generations, took 7 s here for the same contract)
    budget = ["--max-simulations", "5", "--generations", "3"]
    assert main(["tune", str(path), "--objective", "grid", "--json", *budget, "--out", str(tmp_path / "t")]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["objective"] == "grid" and obj["grid_error"] <= obj["baseline_grid_error"]
    assert 1 <= obj["simulations"] <= 5  # the budget asked for is the one searched with (the defaults ran 53)
    assert main(["tune", str(path), "--objective", "fastest"]) == 2  # one line naming the option
    assert "--objective" in capsys.readouterr().err
