"""Predictions with bands (issue 20, item 3): the parameter samples of [uncertainty] in simulate and verify.

Independent routes: the sampler's covariance against the one it was given (its sampling error derived
below); the loop bands against python-control's own margins of C Gc G1 with each sample's G1 and
numpy's percentiles; the simulated bands against each sample run on its own, one by one.
"""

from __future__ import annotations

import dataclasses
import json
import math

import control as ct
import numpy as np
import pytest

from synth.cli import main
from synth.dynamics.controller import controller_tf
from synth.dynamics.posterior import (
    COUPLING_SHARE_MAX,
    BandedCheck,
    draw,
    linear_band,
    log_covariance,
    log_draws,
    percentile_band,
    posterior,
    principal_directions,
    sample_dynamics,
)
from synth.dynamics.simulate import Simulator, run_samples, simulate
from synth.errors import ProblemError
from synth.frequency.transfer import g1
from synth.model.drive import input_inertia
from synth.problem.sections import Uncertainty
from synth.problem.types import Scenario
from synth.verification import sampled_loops, verify
from tests.conftest import example_text, write_problem

NAMES = ("J1", "speed_loop_gain", "mu2", "motor_time_constant")
SES = (0.2, 0.2, 0.15, 0.1)
#: J1 and k_v move together (G1 fixes little more than their ratio)
CORR = ((1.0, 0.9, 0.0, 0.0), (0.9, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, -0.3), (0.0, 0.0, -0.3, 1.0))
SECTION = f"""
[uncertainty]
source = "test spread"
parameters = {list(NAMES)!r}
log_standard_errors = {list(SES)!r}
correlations = {[list(r) for r in CORR]!r}
""".replace("'", '"')
#: loop requirements every sample meets, but the phase margin's (set per test)
LOOSE = {
    "verification.bandwidth_min": 'bandwidth_min = "1 Hz"',
    "verification.gain_margin_min": 'gain_margin_min = "2 dB"',
    "verification.settling_time_max": 'settling_time_max = "60 s"',
}


def spread(**kw) -> Uncertainty:
    return Uncertainty(NAMES, SES, CORR, **{"samples": 32, "seed": 0, "band": (5.0, 95.0), "source": "", **kw})


# -- the sampler -------------------------------------------------------------------------------------


def test_the_sampler_is_deterministic_by_seed_and_its_covariance_converges(example):
    """2000 draws: the sample covariance of the logs is within 4 of its standard errors of the given one,
    sqrt((S_ii S_jj + S_ij^2) / N) for a normal sample (a false alarm about 6e-5 per entry)."""
    unc = spread(samples=2000, seed=7)
    x = log_draws(unc)
    assert np.array_equal(x, log_draws(unc)) and not np.array_equal(x, log_draws(dataclasses.replace(unc, seed=8)))
    n = len(x)
    given = log_covariance(unc)
    assert given[0, 1] == pytest.approx(0.9 * 0.2 * 0.2) and given[2, 3] == pytest.approx(-0.3 * 0.15 * 0.1)
    found = np.cov(x.T, ddof=1)
    se = np.sqrt((np.outer(np.diag(given), np.diag(given)) + given**2) / n)
    assert np.all(np.abs(found - given) <= 4 * se), (found - given) / se
    assert np.all(np.abs(x.mean(axis=0)) <= 4 * np.sqrt(np.diag(given) / n))
    # each sample is the file's [dynamics] with those values scaled by exp(x), the rest unchanged
    post = draw(example.dynamics, dataclasses.replace(unc, samples=5))
    for row, dyn in zip(post.logs, post.samples, strict=True):
        for name, xi in zip(NAMES, row, strict=True):
            assert math.log(getattr(dyn, name) / getattr(example.dynamics, name)) == pytest.approx(xi, abs=1e-12)
        assert dyn.J2 == example.dynamics.J2 and dyn.torque_limit == example.dynamics.torque_limit


def test_a_semi_definite_correlation_is_sampled_along_its_one_direction():
    """A correlation of 1 (no Cholesky factor): the two logs move in proportion, sample by sample."""
    unc = Uncertainty(("J1", "mu2"), (0.2, 0.1), ((1.0, 1.0), (1.0, 1.0)), 50, 0, (5.0, 95.0), "")
    x = log_draws(unc)
    assert np.allclose(x[:, 1], 0.5 * x[:, 0], atol=1e-12) and np.std(x[:, 0]) > 0.1


def test_the_band_is_numpys_percentiles_and_missing_values_count_as_infinite():
    rng = np.random.default_rng(3)
    v = list(rng.normal(size=33))
    assert percentile_band(v, (5, 95)) == pytest.approx(tuple(np.percentile(v, [5, 95])), abs=1e-15)
    # None: an infinite gain margin (passes >=); NaN: a diverged run, the adverse side of its sense
    assert percentile_band([1.0] * 30 + [None, None], (5, 95), ">=") == (1.0, math.inf)
    assert percentile_band([float("nan")] + [1.0] * 31, (1, 50), ">=")[0] == -math.inf
    assert percentile_band([], (5, 95)) is None


def test_a_sampled_inertia_part_moves_j1_by_eq_44_and_the_coupling_is_clipped(example):
    parts = dict(J_motor=1.6e-4, J_brake=1.0e-4, gear_ratio=50.0, J_reducer=0.05, J_coupling=0.01, J_in=0.02)
    whole = input_inertia(*parts.values())
    dyn = dataclasses.replace(example.dynamics, J1=whole, **parts)
    post = draw(dyn, Uncertainty(("J_motor", "mu2"), (0.3, 0.1), None, 8, 1, (5.0, 95.0), ""))
    for s in post.samples:
        assert s.J1 == pytest.approx(input_inertia(s.J_motor, *list(parts.values())[1:]), rel=1e-12)
        assert s.J_motor != parts["J_motor"]
    with pytest.raises(ProblemError, match="J1 or its Eq. 44 parts"):
        draw(dyn, Uncertainty(("J1", "J_motor"), (0.1, 0.1), None, 4, 0, (5.0, 95.0), ""))
    with pytest.raises(ProblemError, match="given whole"):
        draw(example.dynamics, Uncertainty(("gear_ratio",), (0.1,), None, 4, 0, (5.0, 95.0), ""))
    coupled = dataclasses.replace(example.dynamics, coupling_stiffness=5e4, coupling_inertia=0.8 * dyn.J1, J1=dyn.J1)
    clip = draw(coupled, Uncertainty(("coupling_inertia",), (1.0,), None, 40, 0, (5.0, 95.0), ""))
    assert clip.clipped and all(s.coupling_inertia <= COUPLING_SHARE_MAX * s.J1 * (1 + 1e-12) for s in clip.samples)
    assert max(s.coupling_inertia for s in clip.samples) == pytest.approx(COUPLING_SHARE_MAX * dyn.J1)


# -- bands in verify: the loops ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def loop_band(example, tmp_path_factory):
    """The model loop's phase-margin band of the example with the spread, by python-control's own margins of
    C Gc G1 for each sample's G1 (the independent route) and by verify."""
    path = write_problem(tmp_path_factory.mktemp("band"), example_text(**LOOSE) + SECTION)
    from synth.problem import load_problem

    problem = load_problem(path)
    c = controller_tf(problem.controller)
    pms = [ct.stability_margins(c * g1(problem.design, d))[1] for d in posterior(problem).samples]
    verdict = verify(problem, skip_simulation=True)
    return problem, np.percentile(pms, [5, 95]), verdict


def test_the_loop_band_is_python_controls_margins_of_every_samples_g1(loop_band):
    problem, (lo, hi), verdict = loop_band
    band = verdict.loop_bands["model"]
    assert band["phase_margin_deg"] == pytest.approx([lo, hi], rel=1e-9) and band["samples"] == 32
    assert hi - lo > 1.0  # a spread worth the name
    pm = next(c for c in verdict.loops["model"].checks if c.name == "phase_margin")
    assert isinstance(pm, BandedCheck) and pm.band == pytest.approx((math.radians(lo), math.radians(hi)), rel=1e-9)
    assert pm.value == pytest.approx(math.radians(verdict.loops["model"].bandwidth.phase_margin_deg), rel=1e-12)
    ident = next(c for c in verdict.loops["identified"].checks if c.name == "phase_margin")
    assert ident.band is None  # a measured [plant] is not sampled
    # the samples' light analysis of the nominal [dynamics] gives the nominal loop's figures
    (centre,) = sampled_loops(
        problem, problem.design, dataclasses.replace(posterior(problem), samples=(problem.dynamics,))
    )
    full = verdict.loops["model"].bandwidth
    for key in ("crossover_hz", "gain_margin_db", "phase_margin_deg", "phase_crossover_hz", "settling_time"):
        assert getattr(centre, key) == pytest.approx(getattr(full, key), rel=1e-9), key


def _verify_at(tmp_path, capsys, limit_deg, name):
    text = example_text(**LOOSE, **{"verification.phase_margin_min": f'phase_margin_min = "{float(limit_deg)!r} deg"'})
    path = write_problem(tmp_path, text + SECTION, name)
    code = main(["verify", str(path), "--skip-simulation", "--json", "--out", str(tmp_path / name[:-5])])
    out, err = capsys.readouterr()
    obj = json.loads(out)
    return code, obj, err, {(r["where"], r["name"]): r for r in obj["requirements"]}


def test_a_band_that_straddles_the_limit_is_uncertain_with_the_band_exit_1(loop_band, tmp_path, capsys):
    _, (lo, hi), _ = loop_band
    mid = round((lo + hi) / 2, 3)
    code, obj, err, req = _verify_at(tmp_path, capsys, mid, "mid.toml")
    assert code == 1 and obj["passed"] is False and obj["verdict"] == "uncertain"
    line = f"model loop: uncertain: phase margin {lo:.4g}-{hi:.4g} deg (5-95 %) straddles {mid:.4g} deg"
    assert len(err.strip().splitlines()) == 1 and line in err, err
    pm = req[("model loop", "phase_margin")]
    assert pm["verdict"] == "uncertain" and pm["ok"] is False and pm["nominal_ok"] is True
    assert pm["band"] == pytest.approx([math.radians(lo), math.radians(hi)], rel=1e-9)  # SI, as its value
    assert 0 < pm["samples_passed"] < 32 and [r["name"] for r in obj["uncertain"]] == ["phase_margin"]
    assert all(r["verdict"] == "passed" for k, r in req.items() if k != ("model loop", "phase_margin"))
    assert obj["summary"].startswith("FAILED: model loop: uncertain: phase margin")


def test_a_band_wholly_above_passes_and_wholly_below_fails(loop_band, tmp_path, capsys):
    _, (lo, hi), _ = loop_band
    code, obj, err, req = _verify_at(tmp_path, capsys, round(lo - 0.5, 3), "above.toml")
    assert code == 0 and obj["verdict"] == "passed" and req[("model loop", "phase_margin")]["verdict"] == "passed"
    assert obj["summary"].startswith("every requirement passes on every band (5-95 % of 32 parameter samples")
    code, obj, err, req = _verify_at(tmp_path, capsys, round(hi + 0.5, 3), "below.toml")
    pm = req[("model loop", "phase_margin")]
    assert code == 1 and obj["verdict"] == "failed" and pm["verdict"] == "failed" and pm["samples_passed"] == 0
    assert f"model loop: failed: phase margin {lo:.4g}-{hi:.4g} deg (5-95 %) below" in err


def test_without_uncertainty_the_json_has_no_band_keys(example, loop_band):
    obj = verify(example, skip_simulation=True).to_json()
    keys = {"band", "verdict", "nominal_ok", "band_percentiles", "samples", "samples_passed"}
    assert obj["requirements"] and not any(keys & set(r) for r in obj["requirements"] + obj["not_counted"])
    assert not {"verdict", "uncertain", "uncertainty", "loop_bands"} & set(obj)
    # the same problem with the spread but bands=False: the same JSON as without the section
    problem = loop_band[0]
    plain = verify(dataclasses.replace(problem, uncertainty=None), skip_simulation=True).to_json()
    assert verify(problem, skip_simulation=True, bands=False).to_json() == plain


# -- bands in simulate: the batch ------------------------------------------------------------------


@pytest.fixture(scope="module")
def short(example):
    """The example with the spread and three short scenarios (a fixed end, a 5 Hz sine, a 2-cell grid)."""
    grid = next(s for s in example.scenarios if s.kind == "excitation_grid")
    scenarios = (
        Scenario("fixed_end", "fixed_end", duration=0.6, initial_q=math.radians(2)),
        Scenario("sine_5hz", "sine_velocity", frequency=5.0, amplitude=17.3e-3, duration=0.8, settle=0.2),
        dataclasses.replace(grid, frequencies=(5.0,), amplitudes=(3.5e-3, 17.3e-3), cycles=2, settle_cycles=1),
    )
    problem = dataclasses.replace(example, uncertainty=spread(samples=12, seed=2), scenarios=scenarios)
    return problem, simulate(problem, problem.design, band_method="samples")


def test_simulate_gives_each_scenario_the_band_of_its_samples_run_one_by_one(short):
    problem, sim = short
    post = posterior(problem)
    obj = sim.to_json()
    assert obj["uncertainty"]["samples"] == 12 and obj["uncertainty"]["parameters"] == list(NAMES)
    for sc, out in zip(problem.scenarios, obj["scenarios"], strict=True):
        alone = [Simulator(problem, problem.design, dynamics=d).run(sc, workers=1).metrics for d in post.samples]
        for key in ("max_force_error", "peak_q"):
            expect = np.percentile([m[key] for m in alone], [5, 95])
            assert out["band"][key] == pytest.approx(list(expect), rel=1e-12), (sc.name, key)
        assert out["max_force_error"] == sim.results[problem.scenarios.index(sc)].metrics["max_force_error"]
        if sc.kind == "excitation_grid":  # and each cell's, the cell run on its own
            for i, (f, a) in enumerate((f, a) for f in sc.frequencies for a in sc.amplitudes):
                cells = [Simulator(problem, problem.design, dynamics=d).cell(sc, f, a) for d in post.samples]
                for key in ("force_error_max", "phase_lag_deg"):
                    expect = np.percentile([c[key] for c in cells], [5, 95])
                    assert out["band"]["grid"][i][key] == pytest.approx(list(expect), rel=1e-12), (f, a, key)
    assert "bands: 5-95 % of 12 parameter samples of [uncertainty]" in sim.summary()
    assert "bands: 5-95 % of 12 parameter samples" in sim.report()
    # one thread or two: the same numbers
    one = run_samples(problem, problem.design, problem.scenarios, post.samples[:3], workers=1)
    two = run_samples(problem, problem.design, problem.scenarios, post.samples[:3], workers=2)
    assert [[r.metrics for r in s] for s in one] == [[r.metrics for r in s] for s in two]
    assert [[r.grid for r in s] for s in one] == [[r.grid for r in s] for s in two]
    assert simulate(dataclasses.replace(problem, uncertainty=None), problem.design).to_json().keys() == (
        obj.keys() - {"uncertainty"}
    )
    assert obj["uncertainty"]["band_method"] == "samples" and all(
        s["band"]["band_method"] == "samples" for s in obj["scenarios"]
    )


def test_verify_bands_the_scenarios_requirements_with_the_simulated_bands(short):
    problem, sim = short
    verdict = verify(problem, band_method="samples")
    bands = sim.bands()
    assert verdict.to_json()["band_method"] == "samples"
    for c in verdict.simulation_checks:
        assert isinstance(c, BandedCheck) and c.samples == 12 and c.method == "samples"
        metric = {"dynamic_force_error": "max_force_error", "peak_q": "peak_q"}.get(c.name.split(":")[0])
        if metric:
            assert list(c.band) == pytest.approx(bands[c.where][metric], rel=1e-12)
    assert verdict.to_json()["simulation"]["scenarios"][0]["band"] == bands["fixed_end"]


# -- linearised bands (the default for the scenarios) ----------------------------------------------------


def test_a_linearised_band_is_exact_for_a_figure_linear_in_the_logs(example):
    """m(x) = a + g^T x on the points of the principal axes: the band is a +- 1.645 sqrt(g^T Sigma g), the
    closed form of a normal figure's 5-95 %; a semi-definite Sigma has axes only where it has variance."""
    post = draw(example.dynamics, spread())
    logs, dyns = post.directions()
    cov = log_covariance(spread())
    assert logs.shape == (4, 4) and np.allclose(logs.T @ logs, cov, atol=1e-15)  # sum of v v^T lambda is Sigma
    for row, dyn in zip(logs, dyns, strict=True):  # each axis's point is the centre scaled by exp(x), as a sample
        assert math.log(dyn.mu2 / example.dynamics.mu2) == pytest.approx(row[2], abs=1e-12)
    g, a = np.array([3.0, -1.0, 0.5, 2.0]), 7.0
    half = 1.6448536269514722 * math.sqrt(g @ cov @ g)
    assert linear_band(a, [a + g @ x for x in logs]) == pytest.approx((a - half, a + half), rel=1e-12)
    assert linear_band(a, [a + g @ x for x in logs], (10, 90))[1] == pytest.approx(a + 1.2815515655 / 1.6448536 * half)
    # a diverged run: the adverse end infinite; a floor for a magnitude; None: the figure does not apply
    assert linear_band(1.0, [2.0, float("nan")])[1] == math.inf
    assert linear_band(1.0, [2.0, None], sense=">=")[0] == -math.inf
    assert linear_band(0.1, [1.1], floor=0.0)[0] == 0.0 and linear_band(None, [1.0]) is None
    assert linear_band(359.0, [1.0], period=360.0) == pytest.approx((359.0 - 2 * 1.6448536, 359.0 + 2 * 1.6448536))
    one = Uncertainty(("J1", "mu2"), (0.2, 0.1), ((1.0, 1.0), (1.0, 1.0)), 8, 0, (5.0, 95.0), "")
    assert principal_directions(one) == pytest.approx(np.array([[0.2, 0.1]]), abs=1e-12)


#: a near-linear scenario: a sine well below the drive's limits, no Coulomb friction (no stick)
NEAR_LINEAR = Scenario(
    "sine_small", "sine_velocity", frequency=2.0, amplitude=7e-3, duration=1.5, settle=0.5, coulomb=False
)


def test_the_linearised_band_agrees_with_400_samples_where_the_response_is_near_linear(example):
    """Half the test spread, 400 samples: each end of the linearised band of the force errors and the peak
    q is within 0.25 of the sampled band's half-width of the sampled end (the sampled percentiles' own
    error is about 0.07 of it, the curvature over the spread about 0.15; a 1-sd band, or one sd too many,
    would be 0.4 off)."""
    unc = dataclasses.replace(spread(samples=400, seed=1), log_standard_errors=tuple(s / 2 for s in SES))
    problem = dataclasses.replace(example, uncertainty=unc, scenarios=(NEAR_LINEAR,))
    lin = simulate(problem, problem.design)
    smp = simulate(problem, problem.design, band_method="samples")
    assert lin.band_method == "linearised" and lin.linear.axes == 4 and not lin.samples
    assert smp.band_method == "samples" and len(smp.samples) == 400
    bl, bs = lin.bands()["sine_small"], smp.bands()["sine_small"]
    assert not lin.results[0].metrics["limits_reached"] and bl["saturated"] == []
    for key in ("max_force_error", "rms_force_error", "peak_q"):
        half = (bs[key][1] - bs[key][0]) / 2
        assert half > 0.04 * lin.results[0].metrics[key]  # a spread worth the name
        assert np.abs(np.array(bl[key]) - bs[key]).max() <= 0.25 * half, (key, bl[key], bs[key])
    obj = lin.to_json()
    assert obj["uncertainty"]["band_method"] == "linearised" and obj["uncertainty"]["axes"] == 4
    assert obj["scenarios"][0]["band"]["band_method"] == "linearised" and "to first order" in lin.report()


@pytest.fixture(scope="module")
def linear_case(example):
    """The test spread on a near-linear sine and a 2 x 3 grid at 4-5 Hz, linearised; each axis's point."""
    grid = next(s for s in example.scenarios if s.kind == "excitation_grid")
    small = dataclasses.replace(
        grid, frequencies=(4.0, 5.0), amplitudes=(3.5e-3, 10.4e-3, 17.3e-3), cycles=2, settle_cycles=1
    )
    problem = dataclasses.replace(example, uncertainty=spread(samples=8), scenarios=(NEAR_LINEAR, small))
    return problem, simulate(problem, problem.design), posterior(problem).directions()[1]


def test_a_grids_band_runs_the_cells_that_can_decide_it_each_as_run_alone(linear_case):
    """The cell at the grid's largest force error runs along the axes, and those within reach of it (twice
    its half-width, not below 70 % of it); each has the band of its runs one by one, the others none; the
    grid's own band is that of the largest over its cells, the cells not run at their nominal figures."""
    problem, sim, dyns = linear_case
    sc, r = problem.scenarios[1], sim.results[1]
    run = sim.linear.cells[sc.name]
    fe = [c["force_error_max"] for c in r.grid]
    keys = [(f, a) for f in sc.frequencies for a in sc.amplitudes]
    along = {i: [Simulator(problem, problem.design, dynamics=d).cell(sc, *keys[i]) for d in dyns] for i in run}
    pct = (5.0, 95.0)
    top = fe.index(max(fe))
    half = linear_band(max(fe), [c["force_error_max"] for c in along[top]], pct)[1] - max(fe)
    reach = {i for i, v in enumerate(fe) if v >= max(max(fe) - 2 * half, 0.7 * max(fe))}
    assert top in run and reach <= set(run) and len(reach) < len(fe), (reach, run)
    band = sim.bands()[sc.name]
    assert band["grid_cells_run"] == list(run)
    for i, cell in enumerate(band["grid"]):
        if i not in run:
            assert cell["force_error_max"] == [] and cell["peak_q"] == []
            continue
        expect = linear_band(r.grid[i]["force_error_max"], [c["force_error_max"] for c in along[i]], pct, floor=0.0)
        assert cell["force_error_max"] == pytest.approx(list(expect), rel=1e-12)
    worst = [
        max(
            [c["force_error_max"] for c in (along[i][k] for i in run)] + [fe[i] for i in range(len(fe)) if i not in run]
        )
        for k in range(len(dyns))
    ]
    assert band["max_force_error"] == pytest.approx(list(linear_band(max(fe), worst, pct, floor=0.0)), rel=1e-12)


def test_a_grid_requirement_near_its_limit_is_simulated_at_its_ends_as_every_cell_run_there_says(linear_case):
    """The grid's force-error limit just above its nominal: the band's two ends along the gradient are run in
    the cells the axes' runs put highest there; the grid's error there is the largest of every cell run there
    alone (none missed)."""
    problem, sim, _ = linear_case
    sc = problem.scenarios[1]
    top = sim.results[1].metrics["max_force_error"]
    near = dataclasses.replace(problem.verification, dynamic_force_error_max=top + 0.01)
    verdict = verify(dataclasses.replace(problem, verification=near), skip_simulation=False)
    got = verdict.simulation.linear.refined[f"dynamic_force_error:{sc.name}"]
    check = next(c for c in verdict.simulation_checks if c.name == f"dynamic_force_error:{sc.name}")
    assert got["monotone"] and check.refined and check.band == pytest.approx(got["values"], rel=1e-12)
    keys = [(f, a) for f in sc.frequencies for a in sc.amplitudes]
    for logs, value in zip(got["logs"], got["values"], strict=True):
        dyn = sample_dynamics(problem.dynamics, NAMES, np.array(logs))[0]
        alone = Simulator(problem, problem.design, dynamics=dyn)
        assert value == pytest.approx(max(alone.cell(sc, f, a)["force_error_max"] for f, a in keys), rel=1e-12)


def test_linearised_verdicts_pass_fail_and_uncertain(linear_case, tmp_path, capsys):
    """The force-error requirement of the near-linear sine set inside, above and below its band: uncertain
    (exit 1, the band in the one line), passed, failed. Near the limit the band's ends are simulated at
    +-1.645 sd along the gradient; here they are the values of those two points run alone, within a fifth
    of the half-width of the linear ends (a near-linear response)."""
    problem, sim, dyns = linear_case
    lo, hi = sim.bands()["sine_small"]["max_force_error"]
    m0 = sim.results[0].metrics["max_force_error"]
    assert hi - lo > 0.2
    # the gradient in the whitened logs from the runs along the axes, and the band's two ends along it
    change = np.array([res[0].metrics["max_force_error"] - m0 for res in sim.linear.results])
    x = 1.6448536269514722 * (change / np.linalg.norm(change)) @ sim.linear.logs
    scaled = lambda sign: dataclasses.replace(  # noqa: E731
        problem.dynamics, **{n: getattr(problem.dynamics, n) * math.exp(sign * v) for n, v in zip(NAMES, x)}
    )
    ends = [Simulator(problem, problem.design, dynamics=scaled(s)).run(NEAR_LINEAR).metrics for s in (-1, 1)]
    ends = [e["max_force_error"] for e in ends]
    assert np.allclose(ends, [lo, hi], atol=0.2 * (hi - lo) / 2)
    loose = dict(LOOSE, **{"verification.phase_margin_min": 'phase_margin_min = "20 deg"'})
    text = example_text(**loose).split("[[scenarios]]")[0] + SECTION.replace('source = "test spread"', "samples = 8")
    text += """
[[scenarios]]
name = "sine_small"
kind = "sine_velocity"
frequency = "2 Hz"
amplitude = "7 mm/s"
duration = "1.5 s"
settle = "0.5 s"
coulomb = false
"""

    def run(limit, *extra):
        line = f'dynamic_force_error_max = "{limit!r} N"'
        path = write_problem(tmp_path, text.replace('dynamic_force_error_max = "22 N"', line), f"{limit}.toml")
        code = main(["verify", str(path), "--json", "--out", str(tmp_path / f"o{limit}"), *extra])
        out, err = capsys.readouterr()
        obj = json.loads(out)
        return code, obj, err, next(r for r in obj["requirements"] if r["name"] == "dynamic_force_error:sine_small")

    code, obj, err, req = run(round(m0 + 0.01, 4))
    assert code == 1 and obj["verdict"] == "uncertain" and req["verdict"] == "uncertain" and req["nominal_ok"]
    assert req["band"] == pytest.approx(ends, rel=1e-9) and req["band_method"] == "linearised" and req["band_refined"]
    assert obj["band_method"] == "linearised" and obj["uncertainty"]["loop_band_method"] == "samples"
    a, b = ends
    assert f"sine_small: uncertain: dynamic force error {a:.4g}-{b:.4g} N (5-95 %, linearised) straddles" in err
    code, obj, err, req = run(round(b + 0.02, 4))
    assert code == 0 and req["verdict"] == "passed" and obj["verdict"] == "passed", obj["summary"]
    below = dataclasses.replace(problem.verification, dynamic_force_error_max=a - 0.02)
    failed = verify(dataclasses.replace(problem, verification=below, scenarios=(NEAR_LINEAR,)))
    check = next(c for c in failed.simulation_checks if c.name == "dynamic_force_error:sine_small")
    assert check.verdict == "failed" and check.refined and failed.verdict == "failed"
    code, obj, err, req = run(1.0, "--band-method", "samples")  # every sample's error is above 1 N
    assert code == 1 and req["verdict"] == "failed" and req["band_method"] == "samples" and req["samples"] == 8
    assert obj["band_method"] == "samples" and req["samples_passed"] == 0


def test_a_drive_limit_the_band_reaches_makes_limits_reached_uncertain(linear_case):
    """The torque limit set between the nominal's peak torque and the band's upper end, limits = "fail":
    the nominal passes, the adverse end reaches it (a run along an axis, run alone, passes it)."""
    problem, sim, dyns = linear_case
    peak = sim.results[0].metrics["peak_motor_torque"]
    top = sim.bands()["sine_small"]["peak_motor_torque"][1]
    limit = (peak + top) / 2
    dyn = dataclasses.replace(problem.dynamics, torque_limit=limit)
    ver = dataclasses.replace(problem.verification, limits="fail")
    tight = dataclasses.replace(problem, dynamics=dyn, verification=ver, scenarios=(NEAR_LINEAR,))
    verdict = verify(tight, skip_simulation=False)
    check = next(c for c in verdict.simulation_checks if c.name == "limits_reached:sine_small")
    assert check.nominal_passed and check.band == (0.0, 1.0) and check.verdict == "uncertain"
    assert verdict.simulation.bands()["sine_small"]["limits_reached_band"] == {
        "favourable": [],
        "adverse": ["torque limit"],
    }
    along = [
        Simulator(tight, tight.design, dynamics=dataclasses.replace(d, torque_limit=limit)).run(NEAR_LINEAR)
        for d in dyns
    ]
    assert any("torque limit" in r.metrics["limits_reached"] for r in along)


def test_the_band_method_is_checked(example, linear_case):
    problem = linear_case[0]
    with pytest.raises(ProblemError, match="band_method"):
        simulate(problem, problem.design, band_method="mc")
    with pytest.raises(ProblemError, match="band_method"):
        verify(problem, skip_simulation=True, band_method="Samples")
    with pytest.raises(ProblemError, match="scenario_samples"):
        simulate(problem, problem.design, scenario_samples=4, band_method="linearised")
    assert simulate(problem, problem.design, scenario_samples=2).band_method == "samples"  # it counts samples
