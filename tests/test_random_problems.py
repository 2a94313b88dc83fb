"""Random problems against the dense re-check (issue 15, finding 2): whatever ``[solver] samples`` and
``dense_points`` say, a solve (or a sweep point) that reports "optimal" and passed re-evaluates as
passing with ``synth.evaluate`` on 20001 points, and the re-check is never the NLP's own samples."""

from __future__ import annotations

import numpy as np
import pytest

import synth
from synth.model.design import DESIGN_VECTOR_FIELDS, Design
from synth.optimise import LSMProgram
from synth.optimise.nlp import default_fractions, structure_of
from synth.optimise.solve import dense_points
from synth.problem.schema import MAX_POINTS, SECTIONS
from tests.conftest import PROBLEMS, without_loop

#: The split-offset layout (model.md 1b) free: its stiffness dips between samples most readily.
PHI_FREE = {"min": "0 deg", "max": "30 deg", "init": "15 deg"}
#: Problems, the tests they are solved in (a few, each building its own programs, :func:`_chunks`),
#: the seed of their generator (the issue's number) and the points of the evaluation.
COUNT, CHUNKS, SEED, EVALUATE_POINTS = 100, 4, 15, 20001


def draw(rng: np.random.Generator) -> dict:
    """One problem as values over problems/liu2018.toml: the stroke and control window, the stiffness
    bound, the torsion-bar length, the envelope, the spring energy cap and the spring size within
    plausible ranges, phi free a third of the time; samples 11..61 and dense_points as many as the samples,
    fewer, or any of 11..3001; one start."""
    stroke = rng.uniform(10.0, 18.0)
    samples = int(rng.integers(11, 62))
    dense = int(rng.choice([samples, rng.integers(11, samples + 1), rng.integers(11, 3002)]))
    values = {
        "requirements.stroke": f"{stroke:.2f} deg",
        "requirements.control_window": f"{rng.uniform(0.3, 1.0) * stroke:.2f} deg",
        "requirements.min_stiffness": f"{rng.uniform(0.2, 0.9):.3f} N/deg",
        "envelope.torsion_bar_length_max": f"{rng.uniform(350.0, 500.0):.1f} mm",
        "envelope.e_max": f"{rng.uniform(90.0, 120.0):.1f} mm",
        "envelope.r_min": f"{rng.uniform(25.0, 35.0):.1f} mm",
        "objective.spring_energy_max": f"{rng.uniform(35.0, 60.0):.2f} J",
        "springs.max_load": f"{rng.uniform(550.0, 800.0):.0f} N",
        "solver.samples": samples,
        "solver.dense_points": dense,
        "solver.multistart": 1,
    }
    if rng.random() < 1 / 3:
        values["variables.phi"] = PHI_FREE
    return values


_rng = np.random.default_rng(SEED)
CASES = [draw(_rng) for _ in range(COUNT)]


def _chunks() -> list:
    """The cases split into :data:`CHUNKS` of similar cost, the cases of one program (phi free or fixed,
    the stroke samples) in one chunk: the two cores then build no program twice."""
    groups: dict = {}
    for i, c in enumerate(CASES):
        groups.setdefault(("variables.phi" in c, (c["solver.samples"] + 1) // 2), []).append(i)
    chunks, cost = [[] for _ in range(CHUNKS)], [0.0] * CHUNKS
    for (phi, n), cases in sorted(groups.items(), key=lambda g: -len(g[1])):
        k = cost.index(min(cost))
        chunks[k] += cases
        cost[k] += len(cases) * (3 if phi else 1) * (1 + n / 30)  # phi free: refinements
    return [sorted(c) for c in chunks]


CHUNK_CASES = _chunks()


@pytest.fixture(scope="module")
def paper():
    # the mechanism's dense re-check rule is what these cases test; the loop's window (synth.loop) would
    # make most random stiffness bounds infeasible (tests/test_loop_synthesis.py covers it)
    return without_loop(synth.load(PROBLEMS / "liu2018.toml"))


@pytest.fixture(scope="module")
def programs():
    """The NLPs of this module's problems, by structure and sample counts: built in CasADi's virtual
    machine once each (nothing compiled, so a fresh cache costs nothing)."""
    return {}


def program_for(programs, problem) -> LSMProgram:
    key = (structure_of(problem), *(len(f) for f in default_fractions(problem)))
    if key not in programs:
        programs[key] = LSMProgram(problem, compile=False)
    assert programs[key].fits(problem)
    return programs[key]


def test_the_draws_cover_the_hostile_settings():
    """The generator gives what finding 2 needs: dense_points equal to the samples and below them, phi
    free and fixed, windows from a third of the stroke to all of it."""
    same = sum(c["solver.dense_points"] == c["solver.samples"] for c in CASES)
    fewer = sum(c["solver.dense_points"] < c["solver.samples"] for c in CASES)
    phi = sum("variables.phi" in c for c in CASES)
    assert same >= 20 and fewer >= 20 and 20 <= phi <= 50
    assert len({c["solver.samples"] for c in CASES}) >= 30
    assert sorted(i for c in CHUNK_CASES for i in c) == list(range(COUNT))


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_a_passed_optimum_passes_evaluate_on_20001_points(paper, programs, chunk):
    wrong, passed = [], 0
    for i in CHUNK_CASES[chunk]:
        problem = paper.with_values(CASES[i])
        s = synth.solve(problem, program=program_for(programs, problem))
        assert s.status in ("optimal", "infeasible", "failed"), (i, s.message)
        assert len(s.evaluation.curve["q"]) == dense_points(problem)
        if s.status == "optimal" and s.evaluation.passed:
            passed += 1
            ev = synth.evaluate(problem, s.design, points=EVALUATE_POINTS)
            if not ev.passed:
                wrong.append((i, CASES[i], [c.describe() for c in ev.failed]))
    assert not wrong, wrong
    assert passed >= 0.6 * len(CHUNK_CASES[chunk])  # not vacuous: most of them solve


# -- the exact finding ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def dip(paper):
    """samples = dense_points = 21 on the paper's problem with phi free and the stiffness bound over the
    whole stroke: the re-check on 21 angles (over the stroke the NLP's own samples; over the window the
    angles its refinement had just added as samples) passed a design whose K_ACFS lies 4.2 % below the
    bound at +-8.3 deg, between two of them."""
    return paper.with_values(
        {
            "solver.samples": 21,
            "solver.dense_points": 21,
            "requirements.control_window": "15 deg",
            "variables.phi": PHI_FREE,
        }
    )


def test_samples_equal_to_dense_points_cannot_pass_a_dip_between_samples(dip, programs):
    assert dense_points(dip) == 2001
    s = synth.solve(dip, program=program_for(programs, dip))
    assert s.status == "optimal" and s.evaluation.passed, s.message
    assert s.refinements >= 1  # the dip was found and refined away
    ev = synth.evaluate(dip, s.design, points=EVALUATE_POINTS)
    assert ev.passed, [c.describe() for c in ev.failed]


def test_a_sweep_rechecks_by_the_same_rule(dip):
    df = synth.sweep(dip, vary={"min_stiffness": "0.45N/deg,0.5N/deg"}, workers=1)
    assert df["passed"].all() and (df["status"] == "optimal").all()
    for _, row in df.iterrows():
        problem = dip.with_values({"requirements.min_stiffness": f"{float(row['requirements.min_stiffness'])!r} N/rad"})
        design = Design(
            **{k: float(row[k]) for k in DESIGN_VECTOR_FIELDS if k not in ("n_springs", "R")},
            n_springs=int(row["n_springs"]),
            R=float(row["R"]),
        )
        ev = synth.evaluate(problem, design, points=EVALUATE_POINTS)
        assert ev.passed, [c.describe() for c in ev.failed]


# -- the rule ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("samples", [3, 4, 11, 21, 60, 61, 121, SECTIONS["solver"]["samples"].hi])
def test_the_dense_grid_is_denser_than_the_samples_and_between_each_two(paper, samples):
    for dense in sorted(
        {max(11, d) for d in (11, samples, samples - 1, 2 * samples + 1, 2001, MAX_POINTS - 1)} | {MAX_POINTS}
    ):
        p = paper.with_values({"solver.samples": samples, "solver.dense_points": dense})
        n = dense_points(p)
        assert n >= max(dense, 2001, 10 * samples) and n % 2 == 1 and n <= MAX_POINTS
        for where, fractions in zip(("stroke", "window"), default_fractions(p), strict=True):
            half = p.requirements.stroke if where == "stroke" else p.requirements.control_window
            angles = np.concatenate([-fractions[::-1], fractions]) * half  # the NLP's, mirrored
            q = np.linspace(-half, half, n)  # what evaluate checks on n points
            inside = np.searchsorted(q, angles[1:], "left") - np.searchsorted(q, angles[:-1], "right")
            gaps = np.diff(angles) > 0
            assert inside[gaps].min() >= 9, (samples, dense, where)
