"""The paper's experiments on the calibrated example: the paper-vs-simulation table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth.dynamics.experiments import FACTOR, fitted_keys, reproduce, static_test
from synth.frequency.calibrate import read_errors
from synth.model import lsm
from tests.conftest import PROBLEMS


@pytest.fixture(scope="module")
def table(example):
    return reproduce(example, fitted=fitted_keys(read_errors(PROBLEMS / "liu2018_fig27.csv")))


def rows(table):
    return {r.key: r for r in table.rows}


def test_static_test_shows_the_lsm_curve(example):
    """Fig. 23 at 1 deg/s: the largest |F - F_ref| over +-5 deg is the design's curve (Eq. 26) there,
    the LSM's damping adding little at the swing's ends, where the speed is zero."""
    st = static_test(example, example.design)
    q = np.linspace(-st["window"], st["window"], 2001)
    curve = float(np.max(np.abs(np.asarray(lsm.force(example.design, q)).ravel() - example.requirements.rated_force)))
    assert st["max_error"] == pytest.approx(curve, rel=0.03)
    assert np.degrees(np.max(np.abs(st["q"]))) == pytest.approx(5.0, rel=1e-3)


@pytest.mark.parametrize(
    "key", ["static", "steady_state", "sine_1hz_bound", "sine_2hz", "sine_5hz_bound", "worst_cell", "payload"]
)
def test_within_a_factor_of_the_papers_value(table, key):
    r = rows(table)[key]
    assert r.within, (r.experiment, r.simulated, r.paper)
    if r.relation == "=":
        assert 1 / FACTOR <= r.ratio <= FACTOR


def test_fitted_rows_are_marked(table):
    marked = {r.key for r in table.rows if r.fitted}
    assert marked == {"steady_state", "sine_2hz"}
    assert "fitted" in table.table() and "predicted" in table.table()


def test_the_phase_lag_falls_short_of_fig_28(table):
    """A known shortfall, kept visible: the simulated lag at the smallest amplitude stays below 180 deg
    up to 5 Hz (about 156 deg), where Fig. 28 passes 180 deg beyond about 3 Hz."""
    r = rows(table)["phase_lag"]
    assert r.simulated is None and not r.within
    small = min(c["amplitude"] for c in table.grid)
    lags = [c["phase_lag_deg"] for c in sorted(table.grid, key=lambda c: c["frequency_hz"]) if c["amplitude"] == small]
    assert 120 < lags[-1] < 180 and lags[-1] > lags[2]  # it does grow with frequency past crossover


def test_the_worst_cell_saturates_the_drive(table):
    cells = table.grid
    worst = max(cells, key=lambda c: c["force_error_max"])
    assert (worst["frequency_hz"], worst["amplitude"]) == (2.0, max(c["amplitude"] for c in cells))
    assert not worst["within_limits"]  # the drive at its torque limit: the paper's "motor hysteresis"
    slow = [c for c in cells if c["frequency_hz"] <= 1.0]
    assert all(c["within_limits"] for c in slow)
    assert math.isfinite(worst["phase_lag_deg"])


def test_the_banded_table_is_the_percentiles_of_each_sample_run_alone(example):
    """With [uncertainty], each row's band is the percentiles of the same experiment run on each parameter
    sample; checked here against each sample simulated one by one (short scenarios, four samples)."""
    import dataclasses

    from synth.dynamics import posterior
    from synth.dynamics.simulate import Simulator
    from synth.problem.sections import Uncertainty

    short = []
    for sc in example.scenarios:
        if sc.kind == "excitation_grid":
            sc = dataclasses.replace(sc, frequencies=(1.0, 3.0), amplitudes=(0.0035,), cycles=2, settle_cycles=1)
        elif sc.kind in ("fixed_end", "payload"):
            sc = dataclasses.replace(sc, duration=1.0, settle=0.2)
        short.append(sc)
    unc = Uncertainty(("J1", "mu2", "speed_loop_gain"), (0.2, 0.2, 0.2), None, samples=4, seed=3)
    problem = example.replace(scenarios=tuple(short), uncertainty=unc)
    table = reproduce(problem)
    by_key = {r.key: r for r in table.rows}
    assert by_key["static"].band is None  # the LSM's own curve: no drive parameter in it
    post = posterior.posterior(problem)
    payload = next(s for s in problem.scenarios if s.kind == "payload")
    alone = [
        Simulator(problem, problem.design, dynamics=d).run(payload).metrics["max_force_error"] for d in post.samples
    ]
    lo, hi = np.percentile(alone, [5, 95])
    assert by_key["payload"].band == pytest.approx((lo, hi), rel=1e-9)
    assert lo < by_key["payload"].simulated * 1.2 and hi > by_key["payload"].simulated * 0.8
    lag = by_key["phase_lag_3hz"]
    assert lag.relation == ">" and lag.band is not None and lag.band[0] <= lag.band[1]
    assert lag.shortfall == pytest.approx(max(180.0 - max(lag.simulated, lag.band[1]), 0.0) or None)
