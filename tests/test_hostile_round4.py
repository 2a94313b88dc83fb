"""Hostile round 4 on issue 17 (verdicts that hold across the pipeline): each finding as a test.

1. ``[controller] designed_at_stiffness`` of 0 or below was accepted (exit 0): a stiffness a controller is
   designed for is positive, like ``[plant] identified_at_stiffness``.
2. ``synth sweep --name JOURNAL`` wrote ``sweep-JOURNAL/``: on a case-insensitive file system (macOS, Windows)
   that is the journals' folder ``sweep-journal/``. Refused in any case.
3. ``synth tune problems/liu2018_phi.toml`` exits 0; its controller.toml put into the file made ``synth
   verify`` exit 2 ("solve failed"): the tuned controller meets the loop limits only on a narrow band of
   K_ACFS(0) around the design it was tuned on, which the window's scan (8 points a decade) stepped over,
   so the window was empty. The scan now looks between its points when none meets, and controller.toml
   says where the controller was designed (``designed_at_stiffness``, a point of the scan).
4. ``[objective] controller = "free"`` with a file controller that meets the loop at no stiffness (D = 0 on
   liu2018_phi) was infeasible after 30 s: the co-design was never tried.
5. ``controller = "free"``: the window reached up to the largest K_ACFS(0) the co-design found a controller
   for (67 N/deg on liu2018_phi), but no controller exists from about 6.5 to 45 N/deg; a solve whose
   optimum fell there (spring_energy_max = 2.7752 J) exited 4 and a sweep listed the same point optimal.
   The window now ends where the controllers, followed up from the file's, end.
6. CasADi printed one "nlp_g failed: Inf detected" line per bad iterate on stderr (99 to 425 lines for a
   controller with P = 0) above the one-line result.
7. ``synth tune --max-verifications 1`` said "2 judged, budget 1".
8. A stroke given as a sling travel over a tiny reel radius (26 mm at 1 um) was refused as "an angle ... of
   size 1e-09 to 1000 rad, found 26000.000000000004", the unit written and the reel radius that would do lost.
9. A sweep of a ``controller = "free"`` problem solved its points without the fixed-end scenario, whose static
   error bounds the co-designed controller's DC gain: a wider window than synth solve's, so a front point
   (spring energy 2.78 J, K(0) 10.9 N/deg) was listed optimal that synth solve could give no controller for.
10. ``controller = "free"`` without a model loop (no [dynamics], or no crossover, margin or settling time in
    [verification]) solved and then exited 4 "no controller meets the loop limits": now exit 2 saying why.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import tomllib

import casadi  # noqa: F401  (the C++ warnings tested below are CasADi's)
import control as ct
import numpy as np
import pytest
import tomli_w

import synth
from synth import loop
from synth.cli import main
from synth.explore.plan import synthesis_only
from synth.model import lsm
from synth.optimise.nlp import LSMProgram
from synth.optimise.solve import start_points, variable_set
from tests.conftest import EXAMPLE, PROBLEMS

DEG = math.pi / 180
PHI = PROBLEMS / "liu2018_phi.toml"
#: ``synth tune problems/liu2018_phi.toml`` (crossover, seed 0): its controller.toml before this round.
TUNED_PHI = {
    "P": 4.516885140526165,
    "D": 0.005995312724140428,
    "N": 542.0746523537618,
    "correction_zero_time": 0.010040240344740452,
    "correction_pole_time": 0.8000587728119176,
}
#: K_ACFS(0) of the optimum of synth solve of liu2018_phi, the design tune judged that controller on, N/rad.
TUNED_AT = 25.949175638568818


def _cli(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err[-2000:]
    return lines[0]


def _write(tmp_path, name, text, replace=()):
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def python_control_margins(problem, stiffness: float, controller: tuple) -> dict:
    """The model loop's figures at K_ACFS(0) = ``stiffness`` with ``controller`` (P, D, N, tau_z, tau_p), from
    transfer functions built here (Eq. 61-62 and G1 of model.md section 5) and python-control: an independent
    route from synth.loop's polynomials."""
    dyn, R = problem.dynamics, float(problem.envelope.reel_radius)
    P, D, N, tz, tp = controller
    s = ct.tf("s")
    C = (P + D * N * s / (s + N)) * (tz * s + 1) / (tp * s + 1)
    tm = dyn.motor_time_constant
    kt = R * stiffness
    drive = 1 / (tm**2 * s**2 + 2 * dyn.motor_damping * tm * s + 1)
    G1 = dyn.speed_loop_gain * dyn.motor_gain * (dyn.mu2 * s + kt) * drive
    G1 = G1 / (R * (dyn.J1 * s**2 + (dyn.speed_loop_gain + dyn.mu1 + dyn.mu2) * s + kt))
    L = C * G1
    gm, pm, _sm, _wpc, wgc, _wms = ct.stability_margins(L)
    poles = ct.poles(ct.feedback(L, 1))
    return {
        "crossover_hz": wgc / (2 * math.pi),
        "gain_margin_db": 20 * math.log10(gm) if np.isfinite(gm) else math.inf,
        "phase_margin_deg": pm,
        "settling_time_s": 4 / -max(poles.real),
    }


def meets_phi_limits(m: dict) -> bool:
    """liu2018_phi's [verification]: 3 Hz, 10.9 dB, 29.9 deg, 10 s (a hair of round-off allowed)."""
    return (
        m["crossover_hz"] >= 3.0 * (1 - 1e-6)
        and m["gain_margin_db"] >= 10.9 - 1e-6
        and m["phase_margin_deg"] >= 29.9 - 1e-6
        and 0 < m["settling_time_s"] <= 10.0
    )


@pytest.fixture(scope="module")
def phi():
    return synth.load(PHI)


@pytest.fixture(scope="module")
def phi_program(phi):
    """One LSM program of liu2018_phi's structure (the controller is no part of it): shared by the solves here."""
    return LSMProgram(phi)


# -- 1 -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", ['"-1 N/deg"', '"0 N/deg"', "-3"])
def test_a_controller_designed_at_a_stiffness_of_zero_or_below_is_refused(tmp_path, value):
    text = EXAMPLE.read_text()
    path = _write(
        tmp_path,
        "p.toml",
        text,
        [('correction_pole_time = "0.8 s"', f'correction_pole_time = "0.8 s"\ndesigned_at_stiffness = {value}')],
    )
    code, _out, err = _cli("evaluate", path, "--no-plots", "--out", tmp_path / "out")
    line = _one_line(err)
    assert code == 2 and "controller.designed_at_stiffness" in line and "positive" in line, line
    assert not (tmp_path / "out").exists()


# -- 2 -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["JOURNAL", "Journal", "jOuRnAl"])
def test_a_sweep_named_like_the_journals_folder_in_any_case_is_refused(tmp_path, name):
    out = tmp_path / "out"
    code, _o, err = _cli(
        "sweep", PROBLEMS / "liu2018.toml", "--vary", "count=8", "--name", name, "--quiet", "--no-plots", "--out", out
    )
    line = _one_line(err)
    assert code == 2 and "--name" in line and "journal" in line, line
    assert not out.exists()


# -- 3 -------------------------------------------------------------------------------------------------
def test_the_window_of_a_controller_tuned_on_a_narrow_band_is_found(phi):
    """The tuned controller meets the limits at the design it was tuned on (python-control, built here);
    the window of the file holding it (no designed_at_stiffness) holds that stiffness."""
    tuned = dataclasses.replace(phi.controller, **TUNED_PHI)
    c = tuple(TUNED_PHI.values())
    assert meets_phi_limits(python_control_margins(phi, TUNED_AT, c))
    assert not meets_phi_limits(python_control_margins(phi, TUNED_AT * 0.98, c))  # a narrow band: 2 % off fails
    w = loop.problem_window(phi.replace(controller=tuned))
    assert not w.empty and w.low <= TUNED_AT <= w.high, (w.low * DEG, w.high * DEG)
    for K in (w.low, w.high, math.sqrt(w.low * w.high)):
        assert meets_phi_limits(python_control_margins(phi, K, c)), K * DEG


def test_the_tuned_controller_put_into_the_file_solves_and_passes_verify(phi, phi_program):
    """The chain: liu2018_phi with tune's controller (as controller.toml gave it) solves to an optimum whose
    model loop verify passes."""
    tuned = phi.replace(controller=dataclasses.replace(phi.controller, **TUNED_PHI))
    s = synth.solve(tuned, program=phi_program, note=lambda *_: None)
    assert s.status == "optimal", s.message
    verdict = synth.verify(s.problem, s.design, skip_simulation=True)
    assert verdict.passed and "model" in verdict.deciding


@pytest.fixture(scope="module")
def loops_only(tmp_path_factory):
    """liu2018_example with its fixed-end scenario only (verify is quick), tuned on a small budget."""
    tmp = tmp_path_factory.mktemp("tune")
    text = EXAMPLE.read_text()
    head, _, scenarios = text.partition("[[scenarios]]")
    first = "[[scenarios]]" + scenarios.split("[[scenarios]]")[0]
    path = _write(tmp, "p.toml", head + first)
    return path, tmp


def test_tunes_controller_toml_says_where_it_was_designed(loops_only):
    path, tmp = loops_only
    code, _out, err = _cli(
        "tune", path, "--generations", "2", "--max-verifications", "3", "--no-plots", "--out", tmp / "t", "--quiet"
    )
    assert code == 0, err
    table = tomllib.loads((tmp / "t" / "tuning" / "controller.toml").read_text())["controller"]
    design = synth.load(path).design
    # K_ACFS(0) of the design it was tuned on, as the file reads it back (N/rad); the closed form of Eq. 30
    K = float(lsm.stiffness(design, 0.0))
    K_closed = (
        design.T_prime
        - design.n_springs * design.k * (design.l0 - design.l_st) * design.r * design.e / (design.e - design.r)
    ) / design.R
    assert K == pytest.approx(K_closed, rel=1e-9)
    data = tomllib.loads(path.read_text())
    data["controller"] = table
    back = synth.load(_write(tmp, "back.toml", tomli_w.dumps(data)))
    assert back.controller.designed_at_stiffness == pytest.approx(K, rel=1e-12)


# -- 4 -------------------------------------------------------------------------------------------------
def test_a_free_controller_is_designed_even_when_the_files_meets_the_loop_nowhere(phi):
    p = phi.replace(
        controller=dataclasses.replace(phi.controller, D=0.0),
        objective=dataclasses.replace(phi.objective, controller="free"),
    )
    assert loop._fixed_window(p).empty  # the file's controller (no derivative) meets the margins nowhere
    w = loop.problem_window(p)
    assert not w.empty and w.high >= p.requirements.min_stiffness
    for K in (w.low, w.high, math.sqrt(w.low * w.high)):
        c = loop.controller_for(p, K)
        assert c is not None and meets_phi_limits(python_control_margins(p, K, c)), K * DEG
        # the static error of the fixed end, F_ref / (1 + P G1(0)) with G1(0) = k_v Km / R, within 0.5 N
        dyn = p.dynamics
        assert 500 / (1 + c[0] * dyn.speed_loop_gain * dyn.motor_gain / p.envelope.reel_radius) <= 0.5 * (1 + 1e-6)


# -- 5 -------------------------------------------------------------------------------------------------
def test_every_stiffness_of_a_free_window_has_a_controller(phi):
    p = phi.replace(objective=dataclasses.replace(phi.objective, controller="free"))
    w = loop.problem_window(p)
    assert w.high > 1.5 * loop._fixed_window(p).high  # the co-design still opens the window upwards
    for K in np.geomspace(w.low, w.high, 9):
        c = loop.controller_for(p, float(K))
        assert c is not None, f"no controller at K(0) = {K * DEG:.4g} N/deg inside the window"
        assert meets_phi_limits(python_control_margins(p, float(K), c)), K * DEG


def test_a_sweeps_points_co_design_as_solve_does(phi):
    """A sweep solves its points from the problem without what the synthesis does not read; a co-designed
    controller's static error is read from the fixed-end scenario, so that one stays: the same bounds on the
    controller, the same window as synth solve's (before: no static-error bound, a window to 67 N/deg)."""
    p = phi.replace(objective=dataclasses.replace(phi.objective, controller="free"))
    points = synthesis_only(p)
    assert loop.FreeSpec.of(points) == loop.FreeSpec.of(p) and loop.FreeSpec.of(p).least_dc_gain == pytest.approx(999)
    assert loop.problem_window(points) == loop.problem_window(p)


# -- 10 ------------------------------------------------------------------------------------------------
def _without_dynamics(text):
    return text[: text.index("# ---- ACFS dynamics")] + text[text.index("[controller]") :]


def _without_loop_limits(text):
    for line in ('bandwidth_min = "3 Hz"', 'gain_margin_min = "10.9 dB"', 'phase_margin_min = "29.9 deg"'):
        text = text.replace(line + "\n", "")
    return text.replace('settling_time_max = "10 s"', "")


@pytest.mark.parametrize(
    "strip, missing",
    [(_without_dynamics, "no [dynamics]"), (_without_loop_limits, "no crossover, margin or settling time")],
)
def test_a_free_controller_without_a_loop_to_design_it_for_is_refused(tmp_path, strip, missing):
    """Before: the solve ran, then exited 4 "no controller meets the loop limits at the optimum's K(0)"."""
    text = strip((PROBLEMS / "liu2018.toml").read_text())
    path = _write(
        tmp_path, "p.toml", text, [('minimise = "force_error"', 'minimise = "force_error"\ncontroller = "free"')]
    )
    code, _out, err = _cli("solve", path, "--out", tmp_path / "out", "--no-plots")
    line = _one_line(err)
    assert code == 2 and "objective.controller" in line and missing in line, line


# -- 6 -------------------------------------------------------------------------------------------------
def test_casadi_prints_no_warning_per_bad_iterate(phi, phi_program, capfd):
    """A start of liu2018_phi with P = 0 (its loop asks for K(0) of about 300 N/deg): IPOPT's iterates
    overflow and are rejected; CasADi may not print a line for each on stderr."""
    p = phi.replace(controller=dataclasses.replace(phi.controller, P=0.0))
    capfd.readouterr()
    result = phi_program.solve(start_points(p, variable_set(p))[0], p)
    assert not result["success"]
    err = capfd.readouterr().err
    assert "CasADi" not in err and "WARNING" not in err, err[:500]


# -- 7 -------------------------------------------------------------------------------------------------
def test_tune_judges_no_more_controllers_than_its_budget(loops_only):
    path, tmp = loops_only
    bad = _write(tmp, "p0.toml", path.read_text(), [("\nP = 4.5", "\nP = 0")])
    code, _out, err = _cli(
        "tune", bad, "--generations", "1", "--max-verifications", "1", "--no-plots", "--out", tmp / "t0", "--quiet"
    )
    line = _one_line(err)
    assert code == 3 and "(1 judged, budget 1)" in line, line


# -- 8 -------------------------------------------------------------------------------------------------
def test_a_sling_travel_over_a_tiny_reel_is_refused_in_its_unit_with_the_reel_that_would_do(tmp_path):
    path = _write(
        tmp_path,
        "p.toml",
        (PROBLEMS / "liu2018.toml").read_text(),
        [
            ('stroke = "15 deg"', 'stroke = "26 mm"'),
            ('control_window = "5 deg"', 'control_window = "8 mm"'),
            ('reel_radius = "100 mm"', 'reel_radius = "0.001 mm"'),
        ],
    )
    code, _out, err = _cli("solve", path, "--out", tmp_path / "out")
    line = _one_line(err)
    assert code == 2 and "requirements.stroke" in line and "26 mm" in line, line
    # the least reel radius for 26 mm in half a turn: 26 mm / pi = 8.276 mm, rounded up
    assert "reel radius (envelope.reel_radius) of at least 8.28 mm" in line, line
    assert "26000.000000000004" not in line
