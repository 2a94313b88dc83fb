"""Issue 15, findings 6 and 7: degenerate frequency data refused, and work bounded before it runs."""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from synth.cli import main
from synth.dynamics import scenarios as scn
from synth.dynamics.simulate import Simulator
from synth.errors import ProblemError
from synth.frequency import calibrate as cal
from synth.frequency.calibrate import Measurement
from synth.problem.schema import MAX_GRID_CELLS, MAX_SCENARIOS
from tests.conftest import EXAMPLE


def one_line(capsys, code, expected=2) -> str:
    cap = capsys.readouterr()
    assert code == expected, cap.err + cap.out[-500:]
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def response_csv(path, freq, h, columns=("frequency", "gain", "phase"), **extra) -> Path:
    """A frequency-response CSV: the named columns from ``freq`` and ``h``, plus ``extra`` columns (arrays)."""
    values = {
        "frequency": freq,
        "gain": np.abs(h),
        "phase": np.degrees(np.angle(h)),
        "gain_db": 20 * np.log10(np.abs(h)),
        "real": h.real,
        "imag": h.imag,
        **extra,
    }
    names = list(columns) + list(extra)
    rows = [",".join(names)] + [",".join(f"{float(values[n][k])!r}" for n in names) for k in range(len(freq))]
    return write(path, "\n".join(rows) + "\n")


def eq60(f):
    s = 2j * math.pi * np.asarray(f, float)
    return np.polyval([4.031e5, 2.87e5], s) / np.polyval([1, 29.65, 6233, 4.372e4, 1912], s)


# -- finding 6: degenerate or inconsistent frequency data ------------------------------------------


@pytest.fixture
def degenerate(tmp_path):
    """The issue's 8 rows at 1.000000000000 to 1.000000000007 Hz."""
    f = 1.0 + np.arange(8) * 1e-12
    return write(
        tmp_path / "degenerate.csv",
        "frequency,gain,phase\n" + "".join(f"{x:.12f},{100.0 + k},{-90.0 - k}\n" for k, x in enumerate(f)),
    )


def test_degenerate_frequencies_are_refused_by_calibrate_and_identify(tmp_path, capsys, degenerate):
    err = one_line(capsys, main(["calibrate", str(EXAMPLE), "--data", str(degenerate), "--out", str(tmp_path / "c")]))
    assert "degenerate.csv" in err and "distinct frequencies" in err and "found 1 " in err
    err = one_line(
        capsys, main(["identify", str(degenerate), "--zeros", "1", "--poles", "4", "--out", str(tmp_path / "i")])
    )
    assert "degenerate.csv" in err and "distinct frequencies" in err
    assert not (tmp_path / "c").exists() and not (tmp_path / "i").exists()


def test_frequencies_must_span_an_octave(tmp_path, capsys):
    """Distinct but within a factor of 1.5: the fit cannot tell the poles apart (refused), while the
    same count of frequencies over 0.75-1.5 Hz is accepted."""
    narrow = np.linspace(1.0, 1.5, 12)
    path = response_csv(tmp_path / "narrow.csv", narrow, eq60(narrow))
    err = one_line(capsys, main(["identify", str(path), "--zeros", "1", "--poles", "4", "--out", str(tmp_path / "i")]))
    assert "a factor of 2" in err and "1.5" in err
    with pytest.raises(ProblemError, match="a factor of 2"):
        cal.calibrate(cal_problem(), data=(narrow, eq60(narrow)))
    wide = np.linspace(0.75, 1.5, 12)
    assert (
        main(
            [
                "identify",
                str(response_csv(tmp_path / "wide.csv", wide, eq60(wide))),
                "--zeros",
                "0",
                "--poles",
                "1",
                "--out",
                str(tmp_path / "w"),
                "--no-plots",
                "--quiet",
            ]
        )
        == 0
    )


def cal_problem():
    from synth.problem import load_problem

    return load_problem(EXAMPLE)


@pytest.mark.parametrize(
    "extra,key",
    [
        ({"gain_db": lambda h: 20 * np.log10(10 * np.abs(h))}, "gain_db"),  # 10x (20 dB) off: was silently ignored
        ({"gain_db": lambda h: 20 * np.log10(np.abs(h)) + 0.05}, "gain_db"),  # 0.05 dB off
        ({"f": lambda h: np.logspace(-1, math.log10(15), 40) * 1.01}, "f"),  # f beside frequency, 1 % off
        ({"phase_deg": lambda h: np.degrees(np.angle(h)) + 1.0}, "phase_deg"),
    ],
)
def test_columns_of_one_quantity_must_agree(tmp_path, capsys, extra, key):
    f = np.logspace(-1, math.log10(15), 40)
    h = eq60(f)
    path = response_csv(tmp_path / "d.csv", f, h, **{k: fn(h) for k, fn in extra.items()})
    err = one_line(capsys, main(["identify", str(path), "--zeros", "1", "--poles", "4", "--out", str(tmp_path / "i")]))
    assert f"d.csv: {key}:" in err and "row 1" in err
    assert main(["calibrate", str(EXAMPLE), "--data", str(path), "--out", str(tmp_path / "c")]) == 2


def test_columns_that_agree_are_accepted(tmp_path):
    """gain_db rounded to 0.001 dB beside gain, f equal to frequency, phase wrapped by 360 deg: one answer."""
    from synth.frequency.identify import read_frequency_response

    f = np.logspace(-1, math.log10(15), 40)
    h = eq60(f)
    path = response_csv(
        tmp_path / "d.csv",
        f,
        h,
        gain_db=np.round(20 * np.log10(np.abs(h)), 3),
        f=f.copy(),
        phase_deg=np.degrees(np.angle(h)) + 360.0,
    )
    f2, h2 = read_frequency_response(path)
    np.testing.assert_allclose(f2, f)
    np.testing.assert_allclose(h2, h, rtol=1e-12)


def test_an_rhp_zero_is_reported_in_the_json(tmp_path, capsys):
    """A non-minimum-phase plant k (1 - s/a) / (1 + s/b): identify fits it, exit 0, and says so."""
    f = np.logspace(-1, 1, 30)
    s = 2j * math.pi * f
    path = response_csv(tmp_path / "nmp.csv", f, 3.0 * (1 - s / 4.0) / (1 + s / 20.0))
    assert main(["identify", str(path), "--zeros", "1", "--poles", "1", "--json", "--out", str(tmp_path / "i")]) == 0
    captured = capsys.readouterr()
    obj = json.loads(captured.out)
    assert "right-half-plane zero" in captured.err  # also said on stderr, as a note
    assert obj["rhp_zeros"] == 1 and obj["rhp_poles"] == 0
    assert len(obj["warnings"]) == 1 and "right-half-plane zero" in obj["warnings"][0]
    assert obj["zeros"][0][0] == pytest.approx(4.0, rel=1e-6)  # the zero itself is right: +4 rad/s
    assert {"numerator", "denominator", "zeros", "poles", "fit_error", "iterations"} <= set(obj)
    path = response_csv(tmp_path / "mp.csv", f, 3.0 * (1 + s / 4.0) / (1 + s / 20.0))
    assert main(["identify", str(path), "--zeros", "1", "--poles", "1", "--json", "--out", str(tmp_path / "m")]) == 0
    captured = capsys.readouterr()
    obj = json.loads(captured.out)
    assert obj["rhp_zeros"] == 0 and obj["warnings"] == [] and "right-half-plane" not in captured.err


def test_the_report_warns_of_rhp_zeros():
    from synth.frequency.identify import fit

    f = np.logspace(-1, 1, 30)
    s = 2j * math.pi * f
    ident = fit(f, (1 - s / 4.0) / (1 + s / 20.0), 1, 1)
    assert ident.rhp_zeros == 1 and "warning: the fit has 1 right-half-plane zero" in ident.report()


# -- finding 7: work bounded before it runs --------------------------------------------------------


def problem_with_scenarios(tmp_path, scenarios: str) -> Path:
    """The shipped example with its [[scenarios]] replaced."""
    head = EXAMPLE.read_text().split("[[scenarios]]")[0]
    return write(tmp_path / "p.toml", head + scenarios)


def grid(nf: int, na: int, f0=40.0, f1=50.0, cycles=1, settle=0) -> str:
    fs = ", ".join(f"{x:.6g}" for x in np.geomspace(f0, f1, nf))
    amps = ", ".join(f'"{x:.6g} mm/s"' for x in np.linspace(3.5, 17.3, na))
    return (
        f'[[scenarios]]\nname = "grid"\nkind = "excitation_grid"\nfrequencies = [{fs}]\namplitudes = [{amps}]\n'
        f"cycles = {cycles}\nsettle_cycles = {settle}\n"
    )


def fixed_ends(n: int, duration="0.1 s") -> str:
    return "".join(
        f'[[scenarios]]\nname = "s{i}"\nkind = "fixed_end"\nduration = "{duration}"\nsettle = "0 s"\n' for i in range(n)
    )


@pytest.fixture
def no_simulation(monkeypatch):
    """Any simulation fails the test: refusals must come before anything runs."""
    from synth.dynamics import plant

    def refuse(*args, **kw):
        raise AssertionError("simulated before the refusal")

    monkeypatch.setattr(plant.Plant, "simulate", refuse)


def test_a_too_large_excitation_grid_is_refused_with_the_estimate(tmp_path, capsys, no_simulation):
    path = problem_with_scenarios(tmp_path, grid(101, 100))
    err = one_line(capsys, main(["simulate", str(path), "--out", str(tmp_path / "o"), "--no-plots"]))
    assert "scenarios.grid.frequencies" in err and f"at most {MAX_GRID_CELLS} cells" in err
    assert "101 x 100 = 10100 cells" in err and "about" in err and "to simulate" in err
    assert not (tmp_path / "o").exists()


def test_too_many_scenarios_are_refused_with_the_estimate(tmp_path, capsys, no_simulation):
    path = problem_with_scenarios(tmp_path, fixed_ends(MAX_SCENARIOS + 1))
    err = one_line(capsys, main(["simulate", str(path), "--out", str(tmp_path / "o"), "--no-plots"]))
    assert "[[scenarios]]" in err and f"at most {MAX_SCENARIOS} scenarios" in err
    assert f"found {MAX_SCENARIOS + 1} (about" in err
    assert not (tmp_path / "o").exists()


def test_scenarios_estimated_over_10_minutes_are_refused(tmp_path, capsys, no_simulation):
    """60 fixed-end runs of 300 s: within the step caps (1.8e7 servo periods), but their traces alone
    (200,000 rows each) take minutes to write."""
    path = problem_with_scenarios(tmp_path, fixed_ends(60, "300 s"))
    err = one_line(capsys, main(["simulate", str(path), "--out", str(tmp_path / "o"), "--no-plots"]))
    assert "at most about 10.0 min all together" in err and "for all 60 scenarios" in err


def test_the_cost_estimate_follows_the_work():
    """Twice the cells, twice the time; a cell costs whole chunks of the compiled loop; more substeps cost more."""
    sc = scn.Scenario("g", "excitation_grid", 1.0, 0.0, None, frequencies=(1.0, 2.0), amplitudes=(0.01,))
    one = scn.scenario_cost(sc, 1e-3)
    two = scn.scenario_cost(dataclasses.replace(sc, amplitudes=(0.01, 0.02)), 1e-3)
    per_amplitude = scn.cell_seconds(13_000) + scn.cell_seconds(6_500)  # 3 + 10 periods at 1 and 2 Hz
    assert one[0] == 2 and two[0] == 4 and two[1] - one[1] == pytest.approx(per_amplitude)
    from synth.dynamics.plant import Plant
    from synth.outputs import MAX_TRACE_ROWS

    assert scn.TRACE_ROWS == MAX_TRACE_ROWS
    assert scn.CHUNK == Plant.CHUNK and scn.cell_seconds(10) == scn.cell_seconds(1000) < scn.cell_seconds(1001)
    assert scn.cell_seconds(5000, substeps=8) > scn.cell_seconds(5000, substeps=2)
    assert scn.about(45) == "about 45 s" and scn.about(379) == "about 6.3 min" and scn.about(7200) == "about 2 h"


def test_a_long_simulation_says_how_long_first(example, monkeypatch):
    """Above MAX_QUIET_SECONDS a run says its estimate (one line, through ``note``) before it starts."""
    from synth.dynamics.simulate import simulate

    quiet, told = [], []
    simulate(example, scenarios=["fixed_end"], note=quiet.append)
    monkeypatch.setattr(importlib.import_module("synth.dynamics.simulate"), "MAX_QUIET_SECONDS", 0.0)
    simulate(example, scenarios=["fixed_end"], note=told.append)
    assert quiet == [] and len(told) == 1
    assert "simulating 1 scenario will take about" in told[0] and told[0].endswith("(estimate)")


# -- calibrate --errors: the measured cells simulated a bounded number of times --------------------


def fake_cell(calls):
    """Simulator.cell_error of a drive that needs 40 + 400 A f N*m: the error grows where the limit cuts it."""

    def cell_error(self, sc, frequency, amplitude):
        limit = self.problem.dynamics.torque_limit
        calls.append((frequency, amplitude, limit))
        need = 40.0 + 400.0 * amplitude * frequency
        error = 5.0 * amplitude / 0.0173 * (1.0 + max(0.0, need - limit) / 5.0)
        return {"force_error_max": error, "peak_motor_torque": min(need, limit), "motor_torque_step": 0.01}

    return cell_error


def test_200_measured_errors_are_simulated_a_bounded_number_of_times(example, monkeypatch):
    """200 rows, 100 distinct (frequency, amplitude) cells each twice: every cell is run at most once
    per value tried, a cell the limit never cuts only once, and the fit finds the limit back. (The
    previous code ran all 200 rows at each of the 23 values: 4600 runs; 200 real rows now take about
    45 s on this machine under load, 85 s before.)"""
    rng = np.random.default_rng(3)
    cells = [
        (float(f), float(a))
        for f, a in zip(
            np.exp(rng.uniform(math.log(0.5), math.log(5), 100)), rng.uniform(3.5e-3, 17.3e-3, 100), strict=True
        )
    ]
    truth = []
    monkeypatch.setattr(Simulator, "cell_error", fake_cell(truth))
    at_60 = dataclasses.replace(example, dynamics=dataclasses.replace(example.dynamics, torque_limit=60.0))
    measured = [Simulator(at_60, example.design).cell_error(None, f, a)["force_error_max"] for f, a in cells]
    rows = [Measurement(f, a, e) for (f, a), e in zip(cells, measured, strict=True)] * 2
    calls = []
    monkeypatch.setattr(Simulator, "cell_error", fake_cell(calls))
    fitted, fit = cal.fit_errors(example, example.design, rows)
    assert fit.value == pytest.approx(60.0, abs=0.1) and fitted.dynamics.torque_limit == fit.value
    assert len(calls) == fit.simulations and fit.evaluations <= cal.SCAN_POINTS + cal.BRENT_MAXITER + 1
    per_value = {}
    for f, a, limit in calls:
        per_value.setdefault(limit, []).append((f, a))
    assert len(per_value) <= fit.evaluations and all(len(set(v)) == len(v) <= 100 for v in per_value.values())
    lowest = min(per_value)  # below its bound (1.02 x its need) a cell is run again; above it never
    never_cut = [(f, a) for f, a in cells if (40.0 + 400.0 * a * f) * 1.02 < lowest]
    assert never_cut and all(sum(1 for c in calls if c[:2] == cell) == 1 for cell in never_cut)
    assert len(calls) < 100 * fit.evaluations < 200 * 23


def test_a_limit_the_drive_never_meets_reuses_the_run_exactly(example):
    """The reuse is exact: a cell run with the limit at its reuse bound is the run at the top."""
    top = 100.0
    rows = [Measurement(5.0, 3.5e-3, 1.0)] * 3
    cells = cal._Cells(example, example.design, rows, "torque_limit", top=top)
    at_top = cells.errors(top)
    assert cells.simulations == 1 and 0 in cells.free
    bound = cells.free[0][0]
    assert cells.errors(bound) == at_top and cells.simulations == 1
    direct = dataclasses.replace(example, dynamics=dataclasses.replace(example.dynamics, torque_limit=bound))
    sc = dataclasses.replace(cal._grid_scenario(example), coulomb=True)
    assert Simulator(direct, example.design).cell(sc, 5.0, 3.5e-3)["force_error_max"] == at_top[0]
    assert cells.simulated(bound) == [at_top[0]] * 3


def low_frequency_errors(tmp_path, rows: int) -> Path:
    """``rows`` measured errors at the documented lowest frequency, 0.05 Hz, each a distinct amplitude."""
    return write(
        tmp_path / "low.csv",
        "frequency,amplitude,force_error,relation\n0,0,0.5,=\n"
        + "".join(f"0.05,{0.001 + k * 1e-4:.6g},{5 + k * 0.01:.6g},=\n" for k in range(rows)),
    )


def test_calibrate_refuses_errors_estimated_over_10_minutes(tmp_path, capsys, no_simulation):
    path = low_frequency_errors(tmp_path, 199)  # and the static error: 200 rows, the most read_errors takes
    err = one_line(capsys, main(["calibrate", str(EXAMPLE), "--errors", str(path), "--out", str(tmp_path / "c")]))
    assert "low.csv: --errors:" in err and "199 distinct cells" in err and "min" in err
    assert not (tmp_path / "c").exists()


def test_calibrate_says_how_long_a_long_fit_takes(tmp_path, example):
    lines = []
    rows = cal.read_errors(low_frequency_errors(tmp_path, 5))
    seconds = cal.check_errors_budget(example, [m for m in rows if not m.static], "low.csv", lines.append)
    assert 30 < seconds < 600 and len(lines) == 1
    assert lines[0].startswith("low.csv: fitting to 5 measured cells will take about") and "(estimate)" in lines[0]


def test_too_many_scenarios_and_too_large_a_grid_are_refused_at_load(tmp_path, capsys):
    """The structural caps hold for every problem, also one loaded in Python or by evaluate (no simulation)."""
    import synth

    path = problem_with_scenarios(tmp_path, fixed_ends(MAX_SCENARIOS + 1))
    with pytest.raises(synth.ProblemError, match=r"at most 100 scenarios"):
        synth.load(path)
    err = one_line(capsys, main(["evaluate", str(path), "--out", str(tmp_path / "o"), "--no-plots"]))
    assert "[[scenarios]]" in err and "(about" in err
    assert not (tmp_path / "o").exists()


def test_the_grid_tuner_refuses_a_grid_it_cannot_simulate_its_budget_of_times(capsys):
    """100 simulations of the grid must fit the 10-minute budget; a 20 x 20 grid does not (refused at once)."""
    import synth
    from synth.problem.cost import scenario_cost

    problem = synth.load(EXAMPLE)
    grid = next(s for s in problem.scenarios if s.kind == "excitation_grid")
    big = dataclasses.replace(
        grid, frequencies=tuple(np.linspace(1.0, 5.0, 20)), amplitudes=tuple(np.linspace(0.003, 0.017, 20))
    )
    wide = problem.replace(scenarios=tuple(big if s is grid else s for s in problem.scenarios))
    each = scenario_cost(big, wide.dynamics.servo_period, wide.dynamics.substeps)[1]
    assert 100 * each > 600  # the premise: beyond the budget
    with pytest.raises(synth.ProblemError, match=r"simulate 100 times in about 10\.0 min"):
        synth.tune(wide, objective="grid")


def test_identify_warns_when_the_fit_misses_unstable_data(tmp_path, capsys):
    """H = 1 / ((s - 1)(s + 3)) has a right-half-plane pole; the fit is kept stable and misses the data:
    identify says so in the JSON and on stderr (hostile round 3, after the fixes)."""
    f = np.logspace(-1, np.log10(15), 30)
    s = 2j * math.pi * f
    path = response_csv(tmp_path / "rhp_pole.csv", f, 1 / ((s - 1) * (s + 3)))
    assert main(["identify", str(path), "--zeros", "0", "--poles", "2", "--json", "--out", str(tmp_path / "i")]) == 0
    captured = capsys.readouterr()
    obj = json.loads(captured.out)
    assert obj["fit_error"] > 0.1
    assert any("the fit misses the data" in w for w in obj["warnings"]) and "the fit misses the data" in captured.err


def test_the_estimate_counts_the_virtual_machine(example):
    """[dynamics] jit = false runs the loop in CasADi's VM, 3.5-4.5 times slower: the estimate says so."""
    from synth.problem.cost import VM_FACTOR

    sc = scn.Scenario("g", "fixed_end", 100.0, 0.0, None)
    compiled = scn.scenario_cost(sc, 1e-3)[1]
    vm = scn.scenario_cost(sc, 1e-3, vm=True)[1]
    loop = scn.chunked(scn.run_steps(100.0, 1e-3)) * scn.step_seconds(2)  # the compiled loop's share
    assert 3.5 <= VM_FACTOR and vm - compiled == pytest.approx((VM_FACTOR - 1) * loop)
    slow = example.replace(dynamics=dataclasses.replace(example.dynamics, jit=False))
    assert scn.check_budget(slow, [sc]) == pytest.approx(vm)
