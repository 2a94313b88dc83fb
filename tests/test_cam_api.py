"""The cam LSM for a new user (issue 22's review): its results follow the protocol of every result (a solve's
too), cam.png draws every roller, the reports say what a dimensionless requirement measures and do not call a
limit held by construction binding, the follower loads are in the summary line, the knee column is pick's,
a simulated force's margin is shown as simulated, and the command line says what it does not do for a cam.

The expensive results are made once: a cheap variant of liu2018_cam (one start, 11 samples, 5 knots, 401
dense points) solved, and hand designs of the closed-form lift evaluated.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pandas as pd
import pytest

import synth
from synth.checks import Check
from synth.cli import main
from synth.errors import ProblemError
from synth.report import fmt
from tests.conftest import CAM_HAND, PROBLEMS

CAM = PROBLEMS / "liu2018_cam.toml"
#: liu2018_cam made cheap: the protocol and the rules below do not depend on the optimum's accuracy.
CHEAP = {"solver.multistart": 1, "solver.samples": 11, "cam.profile_points": 5, "solver.dense_points": 401}
#: A hand design of the closed-form lift (synth.model.cam.closed_form_lift): FE = 0 by construction.
HAND = CAM_HAND


@pytest.fixture(scope="module")
def cheap():
    return synth.load(CAM).with_values(CHEAP)


@pytest.fixture(scope="module")
def solved(cheap):
    return synth.solve(cheap)


def _run(args) -> tuple:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


# -- 1. the result protocol, of a solve ----------------------------------------------------------------------
def test_a_cam_solve_has_a_short_repr_an_html_table_tables_and_a_figure(solved):
    from matplotlib.figure import Figure

    text = repr(solved)
    assert text.startswith(f"<CamSolution {solved.problem.name}: {solved.status}") and len(text) < 320, text
    assert "object at 0x" not in text and f"{solved.starts} starts" in text and "follower loads" in text
    page = solved._repr_html_()
    assert page.startswith('<table class="synth-result">') and "IPOPT" in page and "follower loads" in page
    for what in ("checks", "metrics", "profile", "curves", "curve"):
        assert isinstance(solved.to_pandas(what), pd.DataFrame), what
    with pytest.raises(ValueError, match="what must be one of 'checks', 'metrics', 'profile', 'curves'"):
        solved.to_pandas("nonsense")
    figs = solved.plot()
    assert list(figs) == ["cam.png"] and isinstance(figs["cam.png"], Figure)
    obj = solved.to_json()
    assert json.loads(json.dumps(obj, allow_nan=False)) == obj and obj["mechanism"] == "cam"


def test_the_curves_agree_with_the_energy_by_virtual_work(solved):
    """F = dV/dq / R of the energy V = T'(q + q_st)^2 / 2 + N k_f (c0 + s)^2 / 2 built from the curves' own lift
    (central differences), and tan(alpha) = |ds/dq| / rho from the same lift: an independent route to the force,
    force error, stiffness and pressure angle columns."""
    c = solved.to_pandas("curves")
    d = solved.design
    q, s = c.index.to_numpy(), c["lift"].to_numpy()
    v = 0.5 * d.T_prime * (q + d.q_st) ** 2 + 0.5 * d.followers * d.follower_rate * (d.follower_preload + s) ** 2
    force = np.gradient(v, q, edge_order=2) / d.R
    inner = slice(5, -5)  # the ends' one-sided differences aside
    assert np.max(np.abs(force - c["force"].to_numpy())[inner]) < 1e-3 * solved.problem.requirements.rated_force
    assert np.allclose(c["force"] - c["force_error"], solved.problem.requirements.rated_force, atol=1e-6)
    stiffness = np.gradient(c["force"].to_numpy(), q, edge_order=2)
    scale = np.max(np.abs(c["stiffness"]))
    assert np.max(np.abs(stiffness - c["stiffness"].to_numpy())[inner]) < 0.02 * scale
    rho = d.base_radius + d.roller_radius + s
    alpha = np.arctan(np.abs(np.gradient(s, q, edge_order=2)) / rho)
    assert np.max(np.abs(alpha - c["pressure_angle"].to_numpy())[inner]) < 2e-3  # rad
    assert np.allclose(c["follower_force"], d.follower_rate * (d.follower_preload + s), rtol=1e-12)


# -- 6. the follower loads in the summary line ---------------------------------------------------------------
@pytest.mark.parametrize("kind", ["solve", "evaluate"])
def test_the_report_gives_the_follower_loads_in_its_summary_line(solved, kind):
    result = solved if kind == "solve" else synth.evaluate(solved.problem, solved.design)
    m = result.metrics
    (line,) = [ln for ln in result.report().splitlines() if ln.startswith("max force error")]
    loads = f"follower loads {fmt(m['follower_force_min'], 'N', 4)} to {fmt(m['follower_force_max'], 'N', 4)}"
    assert loads in line, line
    assert m["follower_force_min"] < m["follower_force_max"]  # k_f (c0 + s) over a lift that varies


# -- 2. cam.png: every roller ------------------------------------------------------------------------------
@pytest.mark.parametrize("followers", [2, 3])
def test_the_cam_figure_draws_every_followers_roller_at_q_0(followers):
    from matplotlib.colors import to_hex

    hand = synth.load(CAM).with_values({**HAND, "cam.followers": followers})
    result = synth.evaluate(hand)
    assert result.metrics["max_force_error"] < 1e-9 * hand.requirements.rated_force  # the closed form's FE = 0
    fig = result.plot()["cam.png"]
    outline = fig.axes[1]
    rollers = [ln for ln in outline.lines if to_hex(ln.get_color()) == to_hex("tab:orange")]
    assert len(rollers) == followers
    d = result.design
    rho0 = 1e3 * (d.base_radius + d.roller_radius + result.curves(3)["lift"][1])  # mm, the pitch radius at q = 0
    angles = []
    for ln in rollers:
        x, y = np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata())
        cx, cy = x[:-1].mean(), y[:-1].mean()  # a closed circle: its last point is its first
        assert np.hypot(x - cx, y - cy) == pytest.approx(np.full(len(x), 1e3 * d.roller_radius), rel=1e-6)
        assert math.hypot(cx, cy) == pytest.approx(rho0, rel=1e-3)
        angles.append(math.atan2(cy, cx) % (2 * math.pi))
    gaps = np.diff(sorted(angles) + [sorted(angles)[0] + 2 * math.pi])
    assert gaps == pytest.approx(np.full(followers, 2 * math.pi / followers), abs=1e-3)  # evenly spaced


# -- 3. what a dimensionless requirement measures; cam_lift fixed by construction ----------------------------
def test_the_dimensionless_requirements_say_what_they_measure(solved):
    rows = {ln.split("|")[1].strip(): ln for ln in solved.report().splitlines() if ln.startswith("| cam_")}
    assert "cam_undercut: 1 - r_r kappa (> 0: no undercut)" in rows
    assert any(k.startswith("cam_min_radius: 1 - (r_r + rho_c) kappa (> 0:") for k in rows), list(rows)


def test_cam_lift_is_fixed_by_construction_not_binding(solved):
    c = solved.check("cam_lift")
    assert c.value == 0.0 and c.passed  # the lift's last knot: 0 at the stroke's ends
    assert c.status == "fixed" and not c.active and c.to_json()["active"] is False and c.to_json()["fixed_by"]
    assert "cam_lift" not in [x.name for x in solved.checks if x.active]  # notebooks/cam.ipynb's list
    assert "cam_lift is fixed by construction" in solved.report()
    # a lift that is 0 inside the stroke too (every knot 0) binds there: it is active, not fixed
    flat = synth.evaluate(synth.load(CAM).with_values({**HAND, "cam.profile": ["0 mm"] * 9}))
    lift = flat.check("cam_lift")
    assert lift.passed and lift.active and lift.status == "active" and not lift.fixed_by


# -- 8. a simulated force's margin shown as simulated ---------------------------------------------------------
def test_a_margin_within_the_pass_allowance_but_beyond_the_resolution_is_shown():
    def check(value, **kw):
        return Check("steady_state_error:fixed_end", value, 0.5, "<=", "N", tolerance=0.01, **kw)

    old = check(0.49018)
    assert old.shown_margin == 0.0 and old.status == "active"  # the tolerance alone: what verify showed
    c = check(0.49018, resolution=2e-3)
    assert c.shown_margin == pytest.approx(0.00982, abs=1e-12) and c.status == "ok" and c.passed
    assert c.cells()[3] == "0.00982 N"
    near = check(0.4995, resolution=2e-3)  # within the simulation's accuracy: at the limit
    assert near.shown_margin == 0.0 and near.status == "active"
    over = check(0.505, resolution=2e-3)  # beyond the limit, within the pass allowance: accepted, binding
    assert over.passed and over.status == "active" and over.shown_margin == pytest.approx(-0.005)
    assert check(0.52, resolution=2e-3).status == "FAIL"


def test_verify_shows_the_simulated_margin_and_keeps_its_verdict(monkeypatch):
    import importlib

    from synth.verification import FORCE_TOLERANCE, simulation_checks

    simulate = importlib.import_module("synth.dynamics.simulate")  # the module (synth.dynamics.simulate is a function)

    made = (
        Check("steady_state_error:fixed_end", 0.49018, 0.5, "<=", "N", tolerance=FORCE_TOLERANCE),
        Check("dynamic_force_error:sine_2hz", 22.005, 22.0, "<=", "N", tolerance=FORCE_TOLERANCE),
        Check("peak_q:fixed_end", 0.0349, 0.0873, "<=", "rad"),
    )
    monkeypatch.setattr(simulate, "simulation_checks", lambda sim, ver: made)
    shown = simulation_checks(None, None)
    assert [c.passed for c in shown] == [c.passed for c in made] == [True, True, True]  # the verdict unchanged
    assert shown[0].cells()[3:] == ["0.00982 N", "ok"]
    assert shown[1].status == "active" and shown[2] == made[2]


# -- 7. the knee column is pick's ------------------------------------------------------------------------------
def _knee_by_hand(df) -> int:
    """The knee of a table's non-dominated points: farthest below the line joining the front's ends, both
    objectives scaled to 0..1 (README), written out."""
    f = df[df["pareto"]]
    x, y = f["spring_energy_max"].to_numpy(), f["max_force_error"].to_numpy()
    xs = (x - x.min()) / ((x.max() - x.min()) or 1.0)
    ys = (y - y.min()) / ((y.max() - y.min()) or 1.0)
    return f.index[int(np.argmax(1 - xs - ys))]


@pytest.mark.parametrize("mechanism", ["cam", "springs"])
def test_the_knee_column_and_pick_agree_on_a_grid_over_the_spring_energy_cap(cheap, mechanism):
    if mechanism == "cam":
        problem, caps = cheap, ["6 J", "10 J", "38.0152 J"]
    else:
        problem = synth.load(PROBLEMS / "liu2018.toml").with_values({"solver.multistart": 1})
        caps = ["20 J", "30 J", "38.0152 J"]
    df = synth.sweep(problem, vary={"spring_energy_max": caps}, workers=1)
    assert df["pareto"].any()
    knee = _knee_by_hand(df)
    assert df.index[df["knee"]].tolist() == [knee]
    picked = synth.pick(df, knee=True)
    assert picked.objective.spring_energy_max == pytest.approx(df.loc[knee, "objective.spring_energy_max"])


def test_pick_refuses_the_knee_of_a_grid_without_a_cap():
    df = pd.DataFrame(
        {
            "envelope.e_max": [0.09, 0.1, 0.11],
            "spring_energy_max": [10.0, 20.0, 30.0],
            "max_force_error": [9.0, 2.0, 1.0],
            "pareto": [True] * 3,
            "knee": [False] * 3,
        }
    )
    with pytest.raises(ProblemError, match="a table with a front for the knee"):
        synth.pick(df, knee=True, problem=CAM)


# -- 4, 5. the command line ---------------------------------------------------------------------------------
def test_solve_and_evaluate_help_mention_the_cam(capsys):
    for command in ("solve", "evaluate", "export"):
        assert main([command, "--help"]) == 0
        page = capsys.readouterr().out
        assert 'kind = "cam"' in page and "cam_profile.csv" in page, command
    assert "buildable.json" in page and "xlsx" in page


def test_calibrate_says_not_yet_plainly():
    with pytest.raises(ProblemError) as err:
        synth.calibrate(CAM)
    assert "does not take the cam LSM yet" in str(err.value) and "follows" not in str(err.value)


def test_a_cam_export_says_which_formats_it_does_not_write_and_evaluate_takes_buildable_json(solved, tmp_path):
    from synth.optimise.cam import solution_file

    data = solution_file(solved.problem, solved)
    data["tolerances"] = {"samples": 200}
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(data))
    out = tmp_path / "out"
    code, _, err = _run(["export", str(path), "--out", str(out), "--skip-simulation", "--format", "json,md,csv"])
    assert code in (0, 1)
    folder = out / "export"
    assert {p.name for p in folder.iterdir()} >= {"sheet.json", "sheet.md", "buildable.json", "cam.dxf"}
    assert not (folder / "sheet.csv").exists() and not (folder / "sheet.pdf").exists()  # pdf: not asked
    (note,) = [ln for ln in err.splitlines() if "--format" in ln]
    assert "no sheet.csv yet" in note
    # sheet.json is not a cam's problem file: one line naming buildable.json beside it, exit 2
    code, _, err = _run(["evaluate", str(folder / "sheet.json"), "--out", str(tmp_path / "e1")])
    assert code == 2 and len(err.strip().splitlines()) == 1 and str(folder / "buildable.json") in err
    with pytest.raises(ProblemError, match="buildable.json"):
        synth.load(folder / "sheet.json")
    code, _, err = _run(["evaluate", str(folder / "buildable.json"), "--out", str(tmp_path / "e2"), "--quiet"])
    assert code in (0, 1) and (tmp_path / "e2" / "evaluation" / "cam.png").exists()
