"""Spring groups with their own geometry (issue 21): the problem file's keys, one force law summed over the
groups, the per-group requirements, the packaging of the groups around the axis, and the two-group optimum
on liu2018's constraints."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import synth
from synth.cli import main
from synth.errors import ProblemError
from synth.optimise.files import solution_file
from tests.conftest import EXAMPLE, PROBLEMS, without_loop, write_problem

GROUPS = PROBLEMS / "liu2018_groups.toml"


@pytest.fixture(scope="module")
def two_groups():
    """liu2018_groups.toml solved as shipped (8 starts; CasADi's VM: no C compile of a new structure)."""
    from synth.optimise.nlp import LSMProgram
    from synth.optimise.solve import solve

    problem = synth.load(GROUPS)
    return solve(problem, program=LSMProgram(problem, compile=False))


# -- one group through the new keys: exactly today's results ----------------------------------------------
@pytest.mark.parametrize(
    "name, old, new",
    [
        ("liu2018.toml", "count = 8", "groups = [8]"),
        ("liu2018_phi.toml", 'phi = { min = "0 deg"', 'phi_1 = { min = "0 deg"'),
    ],
)
def test_one_group_by_the_new_keys_solves_to_the_same_design(tmp_path, name, old, new):
    text = (PROBLEMS / name).read_text()
    assert old in text
    given = synth.load(write_problem(tmp_path, text.replace(old, new), name))
    today = synth.load(PROBLEMS / name)
    assert given.springs.group_counts == today.springs.group_counts == (8,)
    a, b = synth.solve(without_loop(today)), synth.solve(without_loop(given))
    assert a.status == b.status == "optimal"
    assert a.design.to_dict() == b.design.to_dict()  # to the last bit
    assert a.evaluation.metrics == b.evaluation.metrics


def test_the_papers_design_by_per_group_keys_evaluates_the_same(tmp_path):
    text = EXAMPLE.read_text()
    for key in ("k", "e", "r"):
        lines = [ln for ln in text.splitlines() if ln.strip().startswith(f"{key} =")]
        assert len(lines) == 1, key
        text = text.replace(lines[0], lines[0].replace(f"{key} =", f"{key}_1 =", 1))
    text = text.replace("count = 8", "groups = [8]")
    a = synth.evaluate(EXAMPLE)
    b = synth.evaluate(write_problem(tmp_path, text))
    assert a.metrics == b.metrics
    assert [c.value for c in a.checks] == [c.value for c in b.checks]


# -- the two-group optimum ----------------------------------------------------------------------------------
def test_two_groups_on_liu2018s_constraints_reach_3_7_n(two_groups):
    s = two_groups
    assert s.status == "optimal"
    assert s.design.n_groups == 2 and [g.count for g in s.design.groups] == [4, 4]
    groups = s.design.groups
    assert groups[0].e != pytest.approx(groups[1].e) and groups[0].phi != pytest.approx(groups[1].phi)
    ev = s.evaluation
    assert ev.passed  # every requirement re-checked on the dense grid, the packaging ones among them
    assert {"spring_spacing", "hinge_order"} <= {c.name for c in ev.checks}
    assert ev.metrics["max_force_error"] <= 3.7
    # a finer grid than the dense re-check's, by the independent sum below
    q = np.linspace(-math.radians(15), math.radians(15), 20001)
    assert np.max(np.abs(_independent_force(s.design, q) - 500.0)) <= 3.7
    # one offset pair on the same constraints without the loop's window reaches 5.12 N (liu2018_phi: 18.5 N with it)
    assert ev.metrics["max_force_error"] < 0.75 * 5.11


def _independent_force(design, q):
    """F_LSM(q) by an independent sum over every spring (no synth.model calls): each spring pushes its inner
    hinge I away from its outer hinge O with k (l0 - length), its length l_st + |O - I|(q) - |O - I|(0); the
    disc's torque is sum I x F, the torsion bar's T'(q + q_st); the force at the reel is their difference / R."""
    d = design.to_dict()
    groups = d.get("groups") or [{k: d[k] for k in ("k", "l0", "l_st", "e", "r", "phi")} | {"count": d["n_springs"]}]
    total = np.zeros_like(q)
    for g in groups:
        n = g["count"]
        for j in range(n):
            theta = 2 * math.pi * j / n  # where it sits does not matter (rotation); its offset sign does
            sign = (1.0 if j % 2 == 0 else -1.0) if n % 2 == 0 else 0.0
            ox, oy = g["e"] * math.cos(theta), g["e"] * math.sin(theta)

            def inner(a, theta=theta, sign=sign, g=g):
                return g["r"] * np.cos(theta + sign * g["phi"] + a), g["r"] * np.sin(theta + sign * g["phi"] + a)

            ix, iy = inner(q)
            ix0, iy0 = inner(np.zeros(1))
            length = np.hypot(ix - ox, iy - oy)
            spring = g["l_st"] + length - np.hypot(ix0 - ox, iy0 - oy)
            force = g["k"] * (g["l0"] - spring)
            fx, fy = force * (ix - ox) / length, force * (iy - oy) / length
            total += ix * fy - iy * fx
    return (d["T_prime"] * (q + d["q_st"]) - total) / d["R"]


def test_a_two_group_design_agrees_with_an_independent_sum_over_its_springs(two_groups):
    ev = two_groups.evaluation
    q = ev.curve["q"]
    mine = _independent_force(two_groups.design, q)
    assert np.max(np.abs(mine - ev.curve["force"])) <= 1e-9 * np.max(np.abs(mine))
    # each group's share of the spring torque, summed, is the springs' torque
    shares = ev.curve["spring_torque_1"] + ev.curve["spring_torque_2"]
    torsion = two_groups.design.T_prime * (q + two_groups.design.q_st)
    assert np.allclose(torsion - shares, ev.curve["force"] * two_groups.design.R, rtol=0, atol=1e-9 * 50)
    # the energy's derivative is the torque (Eq. 26), over every group's springs
    from synth.model import lsm

    h = 1e-6
    dv = (lsm.energy(two_groups.design, 0.1 + h) - lsm.energy(two_groups.design, 0.1 - h)) / (2 * h)
    assert float(dv) == pytest.approx(float(lsm.torque(two_groups.design, 0.1)), rel=1e-7)


def test_solution_json_of_two_groups_is_a_problem_file_of_the_same_design(two_groups, tmp_path):
    data = solution_file(two_groups.problem, two_groups)
    assert data["springs"]["groups"] == [4, 4]
    assert {"e_1", "e_2", "phi_1", "phi_2", "l_st_1", "l_st_2"} <= set(data["design"])
    path = tmp_path / "solution.json"
    path.write_text(json.dumps(data))
    again = synth.load(path)
    from synth.model.design import design_values

    assert design_values(again.design) == pytest.approx(design_values(two_groups.design), rel=1e-12)
    ev = synth.evaluate(again)
    assert ev.passed and ev.metrics["max_force_error"] == pytest.approx(
        two_groups.evaluation.metrics["max_force_error"], rel=1e-9
    )
    groups = ev.to_json()["design"]["groups"]
    assert [g["count"] for g in groups] == [4, 4] and set(groups[0]) == {"count", "k", "l0", "l_st", "e", "r", "phi"}


# -- packaging ---------------------------------------------------------------------------------------------
def test_groups_whose_springs_come_too_close_fail_with_both_groups_named(two_groups):
    spacing = two_groups.evaluation.check("spring_spacing").value
    # by hand: the least distance between group 1's and group 2's spring axes, from the layout's angles
    assert spacing == pytest.approx(_least_axis_distance(two_groups.design), rel=1e-6)
    wide = two_groups.problem.with_values({"springs.outer_diameter": f"{spacing * 1e3 + 5} mm"})
    ev = synth.evaluate(wide, two_groups.design)
    check = ev.check("spring_spacing")
    assert not check.passed
    assert "group 1" in check.describe() and "group 2" in check.describe()


def _least_axis_distance(design):
    """Least distance between the neighbouring spring axes of each plane over the stroke, by brute force:
    points along each axis (group 1 at 0 and 180 deg, group 2 at 90 and 270 deg of each plane)."""
    g1, g2 = design.groups
    q = np.linspace(-math.radians(15), math.radians(15), 31)
    t = np.linspace(0, 1, 301)
    best = math.inf
    for sign in (1.0, -1.0):
        axes = []
        for g, theta in ((g1, 0.0), (g2, math.pi / 2), (g1, math.pi)):
            o = np.array([g.e * math.cos(theta), g.e * math.sin(theta)])
            a = theta + sign * g.phi + q
            i = np.stack([g.r * np.cos(a), g.r * np.sin(a)], -1)  # (q, 2)
            axes.append(o[None, None, :] + t[None, :, None] * (i[:, None, :] - o[None, None, :]))  # (q, t, 2)
        for a, b in ((axes[0], axes[1]), (axes[1], axes[2])):
            dist = np.linalg.norm(a[:, :, None, :] - b[:, None, :, :], axis=-1)
            best = min(best, float(dist.min()))
    return best


# -- bad input ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "old, new, key, says",
    [
        ("e_2 = {}", "e_3 = {}", "variables.e_3", "group number from 1 to 2"),
        ('l0 = "100 mm"', 'l0 = "100 mm"\nd_2 = "10 mm"', "variables.d_2", "one value for every group"),
        ("e_2 = {}", "e_2 = {}\ne = {}", "variables.e_1", "not both"),
        ("groups = [4, 4]", "groups = [4, 0]", "springs.groups", "whole numbers of springs"),
        ("groups = [4, 4]", "groups = [4, 4]\ncount = 9", "springs.count", "every group together, 8"),
        ("groups = [4, 4]", "groups = [3, 5]", "variables.phi_1", "even number of springs in group 1"),
    ],
)
def test_bad_group_keys_are_one_line_errors(tmp_path, capsys, old, new, key, says):
    text = GROUPS.read_text()
    assert old in text
    path = write_problem(tmp_path, text.replace(old, new, 1))
    with pytest.raises(ProblemError) as err:
        synth.load(path)
    assert err.value.key == key and says in str(err.value)
    assert main(["evaluate", str(path)]) == 2
    cap = capsys.readouterr()
    assert len(cap.err.strip().splitlines()) == 1 and key in cap.err and "Traceback" not in cap.err


# -- a group's own spring limits -------------------------------------------------------------------------
def test_a_groups_own_spring_limits_hold_in_the_solve_and_the_check(two_groups, tmp_path):
    from synth.optimise.nlp import LSMProgram
    from synth.optimise.solve import solve

    text = GROUPS.read_text().replace(
        'outer_diameter = "40 mm"', 'outer_diameter = "40 mm"\nmax_load_2 = "200 N"\nload_window_2 = [0.3, 0.8]'
    )
    problem = synth.load(write_problem(tmp_path, text))
    assert problem.springs.limits_of(1) == (600.0, (0.2, 0.8), 0.6)
    assert problem.springs.limits_of(2) == (200.0, (0.3, 0.8), 0.6)
    # the two-group optimum of the shared limits loads group 2 beyond its own 160 N: named, with its limit
    ev = synth.evaluate(problem, two_groups.design)
    high = ev.check("spring_load_max")
    loads = ev.groups[1]["spring_force_max"]
    assert loads > 160 and not high.passed and high.limit == 160 and high.entry == "group 2"
    assert high.value == pytest.approx(loads, rel=1e-12)
    # the solve holds each group to its own window: by the springs' own loads (curves of the model)
    s = solve(problem, program=LSMProgram(problem, compile=False))
    assert s.status == "optimal" and s.evaluation.passed
    from synth.model import lsm

    q = np.linspace(-math.radians(15), math.radians(15), 4001)
    c = lsm.curves(s.design, q)
    for g, (load, window, _) in ((1, problem.springs.limits_of(1)), (2, problem.springs.limits_of(2))):
        forces = np.concatenate([c[f"spring_force_plus_{g}"], c[f"spring_force_minus_{g}"]])
        assert window[0] * load * (1 - 1e-6) <= forces.min() and forces.max() <= window[1] * load * (1 + 1e-6)
    # and its solution file keeps them
    again = synth.load(solution_file(problem, s))
    assert again.springs.group_limits == problem.springs.group_limits


def test_plane_b_is_plane_as_mirror_so_half_the_stroke_covers_both():
    """For groups of unequal counts ([2, 2, 4]), a -phi spring at q is a +phi spring at -q mirrored: the
    spacing of plane B's pairs at q is plane A's at -q (the NLP samples 0..q_H only)."""
    from synth.model import layout
    from synth.model.design import Design, SpringGroup

    d = Design(
        T_prime=190.0, q_st=0.26, k=7e3, l0=0.1, l_st=0.07, e=0.1, r=0.07, d=0.01, L_tor=0.37, phi=0.2, n_springs=2
    )
    d = d.with_groups(
        [
            d.groups[0],
            SpringGroup(2, 7e3, 0.1, 0.075, 0.09, 0.06, 0.35),
            SpringGroup(4, 7e3, 0.1, 0.08, 0.085, 0.05, 0.1),
        ]
    )
    pairs = layout.neighbour_pairs(d)
    planes = [a[2] for a, _ in pairs]
    assert "A" in planes and "B" in planes
    for q in (0.05, 0.2):
        dist = np.asarray(layout.neighbour_distances(d, q), float).reshape(-1, 4).min(axis=1)
        back = np.asarray(layout.neighbour_distances(d, -q), float).reshape(-1, 4).min(axis=1)
        a = sorted(dist[i] for i, p in enumerate(planes) if p == "A")
        b = sorted(back[i] for i, p in enumerate(planes) if p == "B")
        assert np.allclose(a, b, rtol=1e-12)


def _sideways(design, q: float) -> float:
    """The springs' net sideways force on the disc at q, by the test's own sum over the layout's springs."""
    from synth.model import layout

    fx = fy = 0.0
    for g, sign, _, theta in layout.spring_positions(design):
        grp = design.groups[g - 1]
        o = np.array([grp.e * math.cos(theta), grp.e * math.sin(theta)])

        def inner(a, theta=theta, sign=sign, grp=grp):
            return grp.r * np.array([math.cos(theta + sign * grp.phi + a), math.sin(theta + sign * grp.phi + a)])

        i, i0 = inner(q), inner(0.0)
        length = np.linalg.norm(i - o)
        force = grp.k * (grp.l0 - (grp.l_st + length - np.linalg.norm(i0 - o)))
        fx, fy = fx + force * (i - o)[0] / length, fy + force * (i - o)[1] / length
    return math.hypot(fx, fy)


def test_a_group_of_one_spring_per_plane_pushes_the_shaft_and_is_held_to_a_limit(two_groups, tmp_path):
    # two groups of four: each group balanced in each plane, the requirement not asked
    assert _sideways(two_groups.design, 0.2) < 1e-9
    assert "shaft_radial_force" not in {c.name for c in two_groups.evaluation.checks}
    # [2, 2, 4]: groups 1 and 2 have one spring per plane; held to 1 % of the rated force by default
    from synth.model.design import SpringGroup

    d = two_groups.design
    three = d.with_groups(
        [
            d.groups[0].__class__(2, *(getattr(d.groups[0], k) for k in ("k", "l0", "l_st", "e", "r", "phi"))),
            SpringGroup(2, *(getattr(d.groups[1], k) for k in ("k", "l0", "l_st", "e", "r", "phi"))),
            SpringGroup(4, d.k, d.l0, 0.07, 0.09, 0.06, 0.1),
        ]
    )
    problem = two_groups.problem.with_values({"springs.groups": [2, 2, 4]})
    ev = synth.evaluate(problem, three)
    check = ev.check("shaft_radial_force")
    assert check.limit == pytest.approx(5.0) and not check.passed
    q = check.at
    assert check.value == pytest.approx(_sideways(three, q), rel=1e-9)
    # a given limit is the user's
    loose = problem.with_values({"springs.radial_force_max": "5 kN"})
    assert synth.evaluate(loose, three).check("shaft_radial_force").passed


def test_spacing_holds_between_every_pair_in_a_plane_not_only_neighbours(two_groups):
    """[4, 4, 4] with a short group-2 spring between two long ones (the hostile review's case): groups 1 and 3,
    120 deg apart, come closest; the check is the least distance over every pair, by brute force here."""
    from synth.model import layout
    from synth.model.design import SpringGroup

    d = two_groups.design
    deg = math.pi / 180
    three = d.with_groups(
        [
            SpringGroup(4, d.k, 0.1, 0.05, 0.1, 0.03, 40 * deg),
            SpringGroup(4, d.k, 0.1, 0.07, 0.1, 0.075, 10 * deg),
            SpringGroup(4, d.k, 0.1, 0.05, 0.1, 0.03, 0.0),
        ]
    )
    problem = synth.load(GROUPS).with_values({"springs.groups": [4, 4, 4], "springs.count": 12})
    check = synth.evaluate(problem, three).check("spring_spacing")
    t = np.linspace(0, 1, 201)
    best = math.inf
    for q in np.linspace(-15 * deg, 15 * deg, 16):
        for plane in ("A", "B"):
            axes = []
            for g, sign, p, theta in layout.spring_positions(three):
                if p != plane:
                    continue
                grp = three.groups[g - 1]
                o = np.array([grp.e * math.cos(theta), grp.e * math.sin(theta)])
                a = theta + sign * grp.phi + q
                i = grp.r * np.array([math.cos(a), math.sin(a)])
                axes.append(o + t[:, None] * (i - o))
            for j in range(len(axes)):
                for k in range(j + 1, len(axes)):
                    best = min(best, float(np.min(np.linalg.norm(axes[j][:, None] - axes[k][None], axis=-1))))
    assert check.value == pytest.approx(best, rel=2e-3)
    assert "group 1" in check.entry and "group 3" in check.entry
