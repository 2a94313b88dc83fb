"""synth export of a design of two spring groups (issue 21): one spring type per group, each to EN 13906-1 for
its own group's loads and toleranced, the hinge table of every group, the assemblies' inertia of every group."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from synth.cli import main
from synth.manufacture import hinges
from synth.manufacture.springs import designed_spring
from synth.materials import SPRING_WIRES
from synth.model import assembly
from synth.model.design import Design, SpringGroup
from synth.problem import load_problem
from tests.conftest import LIU2018_ENVELOPE

DEG = math.pi / 180
#: The load window of each group's springs (the problem's load_window, load_window_2).
WINDOWS = {1: (0.2, 0.8), 2: (0.15, 0.85)}
#: liu2018's constraints with two spring groups, each its own e, r, phi and preload (problems/liu2018_groups.toml,
#: the example of issue 21), group 2 with its own max_load and load window, fewer starts (3 find the optimum,
#: 2.99 N) and tolerance samples (the test needs the sheet, not the yield's precision).
GROUPS = (
    """
[problem]
name = "liu2018_groups"
title = "Liu et al. 2018 with two spring groups"

[requirements]
rated_force = "500 N"
design_force = "1000 N"
min_force = "500 N"
stroke = "15 deg"
control_window = "5 deg"
min_stiffness = "0.45 N/deg"

"""
    + LIU2018_ENVELOPE
    + """
[springs]
groups = [4, 4]
max_load = "600 N"
load_window = [0.2, 0.8]
max_load_2 = "500 N"
load_window_2 = [0.15, 0.85]

[variables]
l0 = "100 mm"
phi_1 = { min = "0 deg", max = "40 deg", init = "10 deg" }
phi_2 = { min = "0 deg", max = "40 deg", init = "25 deg" }
e_1 = {}
e_2 = {}
r_1 = {}
r_2 = {}
l_st_1 = {}
l_st_2 = {}

[objective]
minimise = "force_error"
force_error_measure = "max"
spring_energy_max = "38.0152 J"

[solver]
samples = 31
multistart = 3
seed = 1

[tolerances]
samples = 2000
"""
)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The two-group optimum solved and exported through the CLI: (solution path, exit code, sheet, folder)."""
    tmp = tmp_path_factory.mktemp("groups")
    problem = tmp / "groups.toml"
    problem.write_text(GROUPS, encoding="utf-8")
    assert main(["solve", str(problem), "--out", str(tmp / "solve"), "--no-plots", "--quiet"]) == 0
    solution = tmp / "solve" / "solution.json"
    code = main(["export", str(solution), "--out", str(tmp / "export"), "--format", "json,md", "--quiet"])
    folder = tmp / "export" / "export"
    sheet = json.loads((folder / "sheet.json").read_text())
    return solution, code, sheet, folder


def _group(sheet, g: int) -> dict:
    """Group g's parameters from the sheet's [design] (SI), by the test's own reading of the keys."""
    d = sheet["design"]
    return {base: d[f"{base}_{g}"] for base in ("k", "l0", "l_st", "e", "r", "phi")}


def _loads(grp: dict, q_h: float, points: int = 2001, start: float | None = None) -> tuple:
    """(F_min, F_max, shortest length) of one spring of the group over -q_H..q_H (or ``start``..q_H), both halves,
    by the closed form (Eq. 22, 24): delta = l0 - l_st + l(phi) - l(q +- phi), F = k delta."""
    q = np.linspace(-q_h if start is None else start, q_h, points)
    e, r, phi = grp["e"], grp["r"], grp["phi"]

    def length(a):
        return np.sqrt(r * r + e * e - 2 * e * r * np.cos(a))

    deltas = np.concatenate([grp["l0"] - grp["l_st"] + length(phi) - length(q + s * phi) for s in (1.0, -1.0)])
    return grp["k"] * deltas.min(), grp["k"] * deltas.max(), grp["l0"] - deltas.max()


def test_two_spring_specifications_each_to_en13906_for_its_own_loads(exported):
    _, code, sheet, folder = exported
    assert code in (0, 1) and (code == 0) == sheet["verdict"]["passed"]
    assert sheet["verdict"]["nominal_checks_passed"], sheet["verdict"]["failed_checks"]
    groups = sheet["spring"]["groups"]
    assert [g["group"] for g in groups] == [1, 2] and [g["count"] for g in groups] == [4, 4]
    q_h = 15 * DEG
    ranges = []
    for g, sp in enumerate(groups, start=1):
        grp = _group(sheet, g)
        d, D, n, n_t = sp["wire_diameter"], sp["mean_diameter"], sp["active_coils"], sp["total_coils"]
        # EN 13906-1: the rate of the wound spring is the group's k (the design's, the sheet's [design] k_g)
        assert sp["shear_modulus"] * d**4 / (8 * D**3 * n) == pytest.approx(sp["rate"], rel=1e-12)
        assert sp["rate"] == pytest.approx(grp["k"], rel=1e-12) and n_t == n + 2
        # its service loads: the group's own compression range
        f_min, f_max, shortest = _loads(grp, q_h)
        assert sp["working_load_min"] == pytest.approx(f_min, rel=1e-9)
        assert sp["max_working_load"] == pytest.approx(f_max, rel=1e-9)
        assert sp["installed_length_min"] == pytest.approx(shortest, rel=1e-9)
        ranges.append((f_min, f_max))
        # corrected stress k_B 8 D F / (pi d^3) at the largest load within the wire's allowable
        w = D / d
        tau = (w + 0.5) / (w - 0.75) * 8 * D * f_max / (math.pi * d**3)
        assert sp["corrected_stress_max"] == pytest.approx(tau, rel=1e-9) and tau <= sp["allowable_stress"]
        # F_max = pi d^3 tau_zul / (8 D); the group's load window (of F_max) holds the group's loads
        low, high = WINDOWS[g]
        assert sp["max_load"] == pytest.approx(math.pi * d**3 * sp["allowable_stress"] / (8 * D), rel=1e-12)
        assert low * sp["max_load"] <= f_min * (1 + 1e-9) and f_max <= high * sp["max_load"]
        # coil bind: L_n = n_t d_max + n (0.0015 D^2/d + 0.1 d) below the group's shortest installed length
        l_n = n_t * (d + sp["wire_diameter_tolerance"]) + n * (0.0015 * D * D / d + 0.1 * d)
        assert sp["least_working_length"] == pytest.approx(l_n, rel=1e-12) and shortest >= l_n
        # the group's own checks on the sheet, by name
        checks = {c["name"]: c for c in sheet["checks"]}
        for name in ("spring_load_min", "spring_load_max", "least_working_length", "spring_stress", "buckling"):
            assert checks[f"{name}_{g}"]["ok"], checks[f"{name}_{g}"]
        assert checks[f"spring_load_max_{g}"]["value"] == pytest.approx(f_max, rel=1e-6)
        assert checks[f"spring_load_max_{g}"]["limit"] == pytest.approx(high * sp["max_load"], rel=1e-12)
        assert checks[f"spring_load_min_{g}"]["limit"] == pytest.approx(low * sp["max_load"], rel=1e-12)
        # the sheet's [springs]: each group's own F_max (group 1's also as max_load, the flat spring's)
        assert sheet["springs"][f"max_load_{g}"] == sp["max_load"]
    # two different springs: the groups' loads differ (one spring for both would be wrong for one of them)
    assert abs(ranges[0][0] - ranges[1][0]) > 0.01 * ranges[0][0] or abs(ranges[0][1] - ranges[1][1]) > 1.0
    assert "spring_load_min" not in {c["name"] for c in sheet["checks"]}  # no check of one F_max for both
    md = (folder / "sheet.md").read_text()
    assert "### Spring group 1 (4 springs)" in md and "### Spring group 2 (4 springs)" in md


def test_each_group_is_toleranced_with_its_own_spring(exported):
    _, _, sheet, _ = exported
    t = sheet["tolerance_analysis"]
    specs = t["spring_specification"]["groups"]
    assert len(specs) == 2
    for g, s in enumerate(specs, start=1):
        grp = _group(sheet, g)
        # EN 15800: the force at the installed length L1 = l_st_g, F1 = k_g (l0_g - l_st_g)
        assert s["test_length"] == pytest.approx(grp["l_st"], rel=1e-12)
        assert s["force"] == pytest.approx(grp["k"] * (grp["l0"] - grp["l_st"]), rel=1e-12)
        assert s["rate"] == pytest.approx(grp["k"], rel=1e-12)
    drawn = {b["name"] for b in t["drawn"]}
    assert {"G", "d", "L_tor", "k_1", "k_2", "preload_1", "preload_2", "hinge_position_2"} <= drawn
    assert {"spring_force_max_1", "spring_force_max_2", "spring_length_min_2"} <= set(t["metrics"])
    # the nominal sample is the design: its group-2 spring load over 0..q_H (31 points) is the closed form's
    _, f_max, _ = _loads(_group(sheet, 2), 15 * DEG, 31, start=0.0)
    assert t["metrics"]["spring_force_max_2"]["nominal"] == pytest.approx(f_max, rel=1e-9)


def test_both_groups_hinges_at_their_radii_and_angles(exported):
    _, _, sheet, _ = exported
    rows = sheet["hinges"]["positions"]
    assert len(rows) == 8 and sorted({r["group"] for r in rows}) == [1, 2]
    for r in rows:
        grp = _group(sheet, r["group"])
        assert math.hypot(r["outer_x"], r["outer_y"]) == pytest.approx(grp["e"], rel=1e-12)
        assert math.hypot(r["inner_x"], r["inner_y"]) == pytest.approx(grp["r"], rel=1e-12)
        assert r["inner_angle"] - r["outer_angle"] == pytest.approx(r["offset_sign"] * grp["phi"], abs=1e-12)
        assert math.atan2(r["inner_y"], r["inner_x"]) % (2 * math.pi) == pytest.approx(
            r["inner_angle"] % (2 * math.pi), abs=1e-9
        )
        assert r["plane"] == ("A" if r["offset_sign"] > 0 else "B")
    for plane in ("A", "B"):  # in each plane the two groups interleave: outer hinges every 90 deg, alternating
        ring = sorted((r for r in rows if r["plane"] == plane), key=lambda r: r["outer_angle"])
        assert [round(math.degrees(r["outer_angle"]), 9) for r in ring] == [0, 90, 180, 270]
        assert [r["group"] for r in ring] == [1, 2, 1, 2]
    # every group's assemblies against each other: the closest pair named, of two groups, and clear
    checks = {c["name"]: c for c in sheet["checks"]}
    assert checks["spring_collision"]["ok"]
    assert "group 1" in checks["spring_collision"]["note"] and "group 2" in checks["spring_collision"]["note"]
    assert {"coil_overhang_1", "coil_overhang_2", "assembly_inner_radius_2"} <= set(checks)


def test_assemblies_of_every_group_enter_the_inertia(exported):
    _, _, sheet, _ = exported
    seats = sheet["hinges"]["seats"]
    each = seats["groups"]
    assert len(each) == 2 and seats["count"] == 8
    for key in ("J1_added", "J2_added", "axis_inertia", "total_mass"):
        assert seats[key] == pytest.approx(sum(g[key] for g in each), rel=1e-12)
    assert each[0]["J2_added"] > 0 and each[1]["J2_added"] > 0 and each[0]["spring_mass"] != each[1]["spring_mass"]


def test_group_assemblies_sum_by_a_closed_form():
    """Point masses on the pivots: an outer one turns with the frame (theta2), an inner one with the disc (theta1),
    so J2 gets sum n_g m_g e_g^2 and J1 sum n_g m_g r_g^2 (independent of the quadrature of synth.model.assembly)."""
    base = Design(T_prime=150.0, q_st=0.3, k=7e3, l0=0.1, l_st=0.07, e=0.1, r=0.06, d=0.01, L_tor=0.4, phi=0.2)
    design = base.with_groups(
        [SpringGroup(4, 7e3, 0.1, 0.07, 0.1, 0.06, 0.2), SpringGroup(6, 5e3, 0.1, 0.08, 0.08, 0.05, 0.1)]
    )
    masses = ((0.3, 0.1), (0.2, 0.05))  # (outer, inner) of each group
    parts = [
        (assembly.Part("outer", mo, "outer", 0.0, 0.0), assembly.Part("inner", mi, "inner", 0.0, 0.0))
        for mo, mi in masses
    ]
    i = assembly.assemblies(design, parts, (0.01, 0.02), (0.01, 0.02))
    assert i.count == 10 and len(i.groups) == 2
    assert i.J2_added == pytest.approx(4 * 0.3 * 0.1**2 + 6 * 0.2 * 0.08**2, rel=1e-12)
    assert i.J1_added == pytest.approx(4 * 0.1 * 0.06**2 + 6 * 0.05 * 0.05**2, rel=1e-12)
    assert i.total_mass == pytest.approx(4 * 0.4 + 6 * 0.25, rel=1e-12)
    with pytest.raises(ValueError, match="2 spring groups"):
        assembly.assemblies(design, parts[0], 0.01, 0.01)


def test_groups_that_collide_fail_naming_both(exported):
    """Group 2 turned by phi_2 = 80 deg: its springs swing into group 1's neighbours (90 deg apart in a plane)."""
    _, _, sheet, folder = exported
    problem = load_problem(folder / "sheet.json")  # the sheet loads back as a problem file of two groups
    assert problem.springs.groups == (4, 4) and problem.design.n_groups == 2
    assert problem.design.groups[1].e == pytest.approx(sheet["design"]["e_2"], rel=1e-15)
    for g, sp in enumerate(sheet["spring"]["groups"], start=1):  # each group's spring's F_max and window
        load, window, _ = problem.springs.limits_of(g)
        assert load == pytest.approx(sp["max_load"], rel=1e-12) and tuple(window) == WINDOWS[g]
    design = problem.design
    springs = [
        designed_spring(
            SPRING_WIRES[s["material"]], s["wire_diameter"], s["mean_diameter"], s["active_coils"], s["free_length"]
        )
        for s in sheet["spring"]["groups"]
    ]
    clear = hinges.built_geometry(problem, design, springs, points=61)
    assert [c.passed for c in clear.checks() if c.name == "spring_collision"] == [True]
    crossing = design.with_groups([design.groups[0], dataclasses.replace(design.groups[1], phi=80 * DEG)])
    geometry = hinges.built_geometry(problem, crossing, springs, points=61)
    (check,) = [c for c in geometry.checks() if c.name == "spring_collision"]
    assert not check.passed and "group 1" in check.describe() and "group 2" in check.describe()


def test_redesign_of_groups_is_refused_one_line(exported, capsys):
    solution, *_ = exported
    capsys.readouterr()
    assert main(["export", str(solution), "--redesign", "--format", "json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "springs.groups" in err[0] and "Traceback" not in err[0]
