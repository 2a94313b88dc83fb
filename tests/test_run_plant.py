"""Plant.simulate (the chunk loop on a thread's reused, time-major buffers) against the test's own loop (each chunk a
plain CasADi call, its last state the next one's start): the same numbers to the last bit, for runs shorter than,
equal to and longer than a chunk, one after another on the same buffers, on two state sizes; and a grid cell's
harmonics on the tail slice against the boolean masks they replaced."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from synth.dynamics.analysis import first_harmonic
from synth.dynamics.plant import N_INPUTS, OUTPUTS, Plant
from synth.dynamics.simulate import Simulator
from synth.model import mechanism


def _own_loop(plant, x0, inputs, params) -> dict:
    """The closed loop by plain calls of the plant's compiled chunk: CHUNK columns a call (the last input column
    repeated to fill the last chunk), each chunk's last state the next one's start."""
    n, c = inputs.shape[1], plant.CHUNK
    padded = np.concatenate([inputs, np.repeat(inputs[:, -1:], -(-n // c) * c - n, axis=1)], axis=1)
    x, states, outs = np.array(x0, float), [], []
    for k in range(padded.shape[1] // c):
        xs, ys = (np.asarray(v, float) for v in plant.chunk(x, padded[:, k * c : (k + 1) * c], params))
        states.append(xs)
        outs.append(ys)
        x = xs[:, -1]
    xs, ys = np.hstack(states)[:, :n], np.hstack(outs)[:, :n]
    return {**{name: ys[i] for i, name in enumerate(OUTPUTS)}, "states": xs}


def _inputs(n, seed, f_ref):
    """A prescribed end moving by a few mm at 3 Hz with noise: the inputs of a run of n servo periods."""
    rng = np.random.default_rng(seed)
    t = np.arange(n + 1) * 1e-3
    th = 0.02 * np.sin(2 * math.pi * 3.0 * t)
    w = np.gradient(th, t)
    u = np.zeros((N_INPUTS, n))
    u[0], u[1], u[2], u[3], u[4] = th[:-1], w[:-1], np.gradient(w, t)[:-1], th[1:], w[1:]
    u[6], u[7] = f_ref, 0.05 * rng.standard_normal(n)
    return u


def _plant_run(problem):
    sim = Simulator(problem, problem.design)
    plant = sim.plant("prescribed", True)
    f_ref = problem.requirements.rated_force
    params = sim.parameters(mechanism.pretwist_for_force(problem.design, f_ref), enabled=True)
    return plant, plant.initial_state(params, 0.0, f_ref=f_ref), params, f_ref


@pytest.fixture(scope="module")
def plants(example):
    """The example's compiled plant, and a two-mass one on CasADi's VM (another state size)."""
    dyn = dataclasses.replace(
        example.dynamics, coupling_stiffness=300.0, coupling_damping=0.5, coupling_inertia=0.05, jit=False
    )
    return [_plant_run(example), _plant_run(dataclasses.replace(example, dynamics=dyn))]


def test_the_plants_buffered_loop_is_the_plain_one(plants):
    for plant, x0, params, f_ref in plants:
        ran = []
        # longer than a chunk, then shorter (the kept buffers hold the longer run's tail), a chunk exactly, one step
        for k, n in enumerate((2 * plant.CHUNK + 337, 517, plant.CHUNK, 1)):
            u = _inputs(n, k, f_ref)
            want, got = _own_loop(plant, x0, u, params), plant.simulate(x0, u, params)
            assert want.keys() == got.keys()
            for name in want:
                assert got[name].shape == want[name].shape, name
                np.testing.assert_array_equal(got[name], want[name], err_msg=f"{name}, n = {n}")
            ran.append((n, want, got))
        # every result is its own: the later runs on the same buffers changed none of the earlier ones
        for n, want, got in ran:
            for name in want:
                np.testing.assert_array_equal(got[name], want[name], err_msg=f"{name}, n = {n}, after the others")
    assert plants[0][0].n_state != plants[1][0].n_state


def test_grid_cells_by_the_buffered_and_the_plain_loop(example, monkeypatch):
    grid = dataclasses.replace(
        next(s for s in example.scenarios if s.kind == "excitation_grid"), frequencies=(2.0, 5.0), amplitudes=(0.0104,)
    )
    sim = Simulator(example, example.design)
    fast = sim.run(grid)
    monkeypatch.setattr(Plant, "simulate", _own_loop)
    plain = sim.run(grid)
    assert fast.grid == plain.grid
    assert repr(fast.metrics) == repr(plain.metrics)
    for name in plain.series:
        np.testing.assert_array_equal(fast.series[name], plain.series[name], err_msg=name)


def test_cell_harmonics_on_the_tail_slice_are_the_masked_ones(example):
    """Simulator.cell analyses the tail t >= settle as a slice: the same numbers as the boolean masks."""
    grid = next(s for s in example.scenarios if s.kind == "excitation_grid")
    sim = Simulator(example, example.design)
    for f, a in ((3.0, 0.0138), (0.5, 0.0035)):  # a period of a non-integer number of servo periods, and a long one
        cell = sim.cell(grid, f, a)
        r, v = sim._cell_run(grid, f, a)
        t, err = r.t, r.series["force"] - r.series["reference"]
        after = t >= grid.settle_cycles / f - 1e-12
        e1, v1 = first_harmonic(t[after], err[after], f), first_harmonic(t[after], v[after], f)
        assert cell["force_error_amplitude"] == float(abs(e1))
        assert cell["phase_lag_deg"] == float(math.degrees(np.angle(v1) - np.angle(e1)) % 360.0)
