"""The built unit's geometry and mass (issue 19, item 5): the real spring between its seats.

- The coil is l_st - l(phi) longer than its pin distance over the whole stroke (Eq. 24), so it overhangs each
  pivot by half of it: for liu2018_example (l_st 77.02 mm, e - r = 70 mm) 3.51 mm (by hand).
- The seat swing on the sheet equals the spring axis' rotation integrated from the closed-form rates of
  synth.model.friction (another route than the module's atan2 of the hinge coordinates).
- The clearance between neighbours agrees with a hand case (corners facing at q = 0) and with a brute-force
  sampling of the outlines; a design whose neighbours collide exits 1 naming the two springs.
- Spring mass rho pi^2 d^2 D n_t / 4 by hand; the assemblies' inertia matrix against the closed form of a
  radial line (phi = 0), and the export's verification runs with J2 + the assemblies' share.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from synth.api import export
from synth.cli import main
from synth.manufacture import hinges, pdf, writers
from synth.manufacture.springs import designed_spring
from synth.materials import SPRING_WIRES
from synth.model import assembly, lsm
from synth.model.friction import swing_rates
from tests.conftest import EXAMPLE

DEG = math.pi / 180
STATIC_END = "# ---- ACFS dynamics"


def _spring(d=4.5e-3, D=31.4e-3, n=7.5, L0=0.1):
    return designed_spring(SPRING_WIRES["EN10270-1-SH"], d, D, n, L0)


def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def given(example):
    """The paper's hand design with the spring synth designs for it (d 4.5 mm, D 31.4 mm, 7.5 coils)."""
    return example, example.design, _spring(), hinges.built_geometry(example, example.design, _spring())


@pytest.fixture(scope="module")
def exported():
    """liu2018_example exported with its loops (no scenarios): the Python result."""
    return export(EXAMPLE, write=False, simulate=False)


#: One stock spring of the example's rate, 40 mm outside: it passes the pin-segment room of neighbour_clearance
#: (D_e <= r sqrt(2) - 2 mm = 40.4 mm) but not with its real body (test data; rate 81.5 GPa 5^4 / (8 35^3 8.25)).
FAT = """# test data
part,supplier,wire_diameter_mm,outer_diameter_mm,free_length_mm,solid_length_mm,rate_N_per_mm,max_load_N,total_coils,material,rate_tolerance_percent,free_length_tolerance_mm
FAT-40,test data,5.0,40.0,100,51.25,18.0,900,10.25,EN10270-1-SH,10,1.0
"""


@pytest.fixture(scope="module")
def colliding(tmp_path_factory):
    """The static example with l_st = 85 mm and a 40 mm stock spring: each coil overhangs its pivots by 7.5 mm,
    so the inner trunnion cups of neighbouring springs overlap near the axis; exported on the command line."""
    tmp = tmp_path_factory.mktemp("collide")
    text = EXAMPLE.read_text()
    text = text[: text.index(STATIC_END)].replace('l_st = "77.0221 mm"', 'l_st = "85 mm"')
    path, catalogue = tmp / "fat.toml", tmp / "fat.csv"
    path.write_text(text)
    catalogue.write_text(FAT)
    code, out, err = _cli("export", path, "--catalogue", catalogue, "--format", "json", "--out", tmp / "out", "--quiet")
    return code, out, err, json.loads((tmp / "out" / "export" / "sheet.json").read_text())


# -- overhang ------------------------------------------------------------------------------------------
def test_coil_overhangs_its_pins_by_hand(given):
    problem, design, spring, geo = given
    assert design.l_st == pytest.approx(77.0221e-3) and design.e - design.r == pytest.approx(0.070)
    # the spring's own length l0 - delta(q) is the pin distance plus the constant 7.0221 mm (Eq. 24)
    q = np.linspace(-15 * DEG, 15 * DEG, 7)
    delta = np.asarray(lsm.compression(design, q)[0]).ravel()
    pins = np.asarray(lsm.hinge_distance(design.e, design.r, q)).ravel()
    assert np.allclose(design.l0 - delta - pins, 7.0221e-3, atol=1e-12)
    assert geo.seats.excess == pytest.approx(7.0221e-3, abs=1e-12)
    assert geo.overhang == pytest.approx(3.51105e-3, abs=1e-9)  # 7.0221 / 2 at each end
    assert geo.seats.inner.kind == geo.seats.outer.kind == "trunnion cup"  # no pin can pass through the coil
    # the cups' rims stay apart at the shortest coil (q = 0 with phi = 0: l_st): (77.02 - 2 x 5 mm pins) / 2
    assert geo.seats.pin_diameter == 5e-3  # a plain bushing's least pin at springs.max_load = 600 N
    overhang = {c.name: c for c in geo.checks()}["coil_overhang"]
    assert overhang.passed and overhang.limit == pytest.approx((77.0221e-3 - 10e-3) / 2)


def test_sheet_states_overhang_swing_clearance_and_mass(exported):
    sheet = exported.sheet
    g, s, d = sheet["hinges"]["geometry"], sheet["hinges"]["seats"], exported.build.design
    assert g["coil_excess"] == pytest.approx(d.l_st - (d.e - d.r), abs=1e-12)  # the realised l_st (75.98 mm)
    assert g["overhang"] == pytest.approx(g["coil_excess"] / 2)
    checks = {c["name"]: c for c in sheet["checks"]}
    for name in ("coil_overhang", "spring_collision", "assembly_inner_radius"):
        assert checks[name]["ok"], checks[name]
    assert checks["spring_collision"]["value"] == g["clearance"] > 0
    assert "the outer seat at least +-6." in g["seat_requirement"] and "+-21." in g["seat_requirement"]
    assert any(n.startswith("drawing requirement: each seat pivots") for n in sheet["notes"])
    # the envelope of coils and seats, beyond e = e_max by the overhang, the cup bottom and its corners
    assert g["outer_radius"] > d.e + g["overhang"] + s["outer"]["bottom_thickness"]
    md = writers.markdown(sheet)
    assert "### Spring assemblies" in md and "seat swing against the frame" in md and "least clearance" in md
    text = "\n".join(t.get_text() for page in pdf._page_data(sheet) for t in page.texts)
    assert "SPRING ASSEMBLIES" in text and "least clearance between neighbours" in text


# -- seat swing ----------------------------------------------------------------------------------------
def _integrated_swing(design, stroke, points=20001):
    """Swing (max - min) and amplitude of the axis against the frame and the disc, from the closed-form rates
    d alpha/dq of synth.model.friction integrated by the trapezoidal rule, the larger over the halves."""
    q = np.linspace(-stroke, stroke, points)
    out = {"frame": (0.0, 0.0), "disc": (0.0, 0.0)}
    for half in (0, 1):
        rates = swing_rates(design, q)[half]
        for key, rate in (("frame", rates[0]), ("disc", rates[1])):
            r = np.asarray(rate).ravel()
            angle = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(q))])
            angle -= angle[points // 2]  # from q = 0
            swing, amp = float(angle.max() - angle.min()), float(np.abs(angle).max())
            out[key] = (max(out[key][0], swing), max(out[key][1], amp))
    return out


def test_seat_swing_by_integrating_the_rates(exported):
    d, stroke = exported.build.design, exported.build.problem.requirements.stroke
    sheet = exported.sheet["hinges"]["geometry"]["seat_swing"]
    ref = _integrated_swing(d, stroke)
    for pivot, against in (("outer", "frame"), ("inner", "disc")):
        assert sheet[pivot]["swing"] == pytest.approx(ref[against][0], rel=1e-6)
        assert sheet[pivot]["swing_amplitude"] == pytest.approx(ref[against][1], rel=1e-6)
    assert math.degrees(sheet["inner"]["swing_amplitude"]) == pytest.approx(21.2, abs=0.1)  # the review's ~21 deg
    assert math.degrees(sheet["outer"]["swing_amplitude"]) == pytest.approx(6.2, abs=0.1)


def test_seat_swing_with_split_offset(given):
    problem, design, spring, _ = given
    split = design.replace(phi=15 * DEG)
    geo = hinges.built_geometry(problem, split, spring, points=1201)
    ref = _integrated_swing(split, problem.requirements.stroke)
    sw = geo.swing_figures()
    assert sw["outer"]["swing"] == pytest.approx(ref["frame"][0], rel=1e-6)
    assert sw["inner"]["swing_amplitude"] == pytest.approx(ref["disc"][1], rel=1e-4)  # the grid's q = 0 aside


# -- collision -----------------------------------------------------------------------------------------
def test_clearance_by_hand_and_by_sampling(given):
    problem, design, spring, geo = given
    # four springs at 90 deg, phi = 0, q = 0: the inner cups' back corners face each other across the diagonal,
    # at (b, h) and (h, b) with b the cup back's radius and h its half width: clearance sqrt(2) (b - h)
    cup = geo.seats.inner
    b = design.r - cup.offset - cup.dimensions["bottom_thickness"]
    h = cup.dimensions["cup_outer_diameter"] / 2
    q0 = np.zeros(1)
    at_zero = min(
        float(hinges._signed_distance(p, o)[0])
        for p in hinges.outline(design, geo.seats, spring, q0, 0.0, 1.0)
        for o in hinges.outline(design, geo.seats, spring, q0, math.pi / 2, 1.0)
    )
    assert at_zero == pytest.approx(math.sqrt(2) * (b - h), rel=1e-9) and b > h
    # over the stroke: the least distance from points sampled densely on one outline's edges to the other's edges
    q = np.linspace(-problem.requirements.stroke, problem.requirements.stroke, 13)

    def edges(rects):
        return [(r[:, i], r[:, (i + 1) % 4]) for r in rects for i in range(4)]

    def to_edges(points, segs):  # points (N, K, 2) to each segment (N, 2) - (N, 2): least distance (N,)
        best = np.full(points.shape[0], np.inf)
        for a, b in segs:
            ab = (b - a)[:, None]
            t = np.clip(np.sum((points - a[:, None]) * ab, -1) / np.sum(ab * ab, -1), 0, 1)
            best = np.minimum(best, np.min(np.linalg.norm(points - a[:, None] - t[..., None] * ab, axis=-1), -1))
        return best

    t = np.linspace(0, 1, 400)[None, :, None]
    outlines = [hinges.outline(design, geo.seats, spring, q, theta, 1.0) for theta in (0.0, math.pi / 2)]
    sampled = np.inf
    for one, other in (outlines, outlines[::-1]):
        points = np.concatenate([a[:, None] + t * (b - a)[:, None] for a, b in edges(one)], 1)
        sampled = min(sampled, float(np.min(to_edges(points, edges(other)))))
    assert geo.collision["clearance"] <= sampled + 1e-9
    assert geo.collision["clearance"] == pytest.approx(sampled, abs=0.05e-3)
    assert geo.collision["springs"] == (1, 2) and geo.collision["group"] == "A"


def test_fat_springs_collide_and_are_named(given):
    """Five springs to a group (72 deg apart) of the same coil: the inner cups overlap; the check names springs."""
    problem, design, spring, _ = given
    geo = hinges.built_geometry(problem, design.replace(n_springs=10), spring, points=61)
    check = {c.name: c for c in geo.checks()}["spring_collision"]
    assert not check.passed and check.value < 0
    line = check.describe()
    assert line.startswith("spring_collision: springs 1 and 2 of group A collide: clearance -") and "at q = " in line
    # the two groups lie in separate planes: the pair is in one group, spring 6 starts group B
    assert [r["group"] for r in hinges.hinge_table(design.replace(n_springs=10))].index("B") == 5


def test_export_of_colliding_springs_exits_1_naming_them(colliding):
    code, out, err, sheet = colliding
    assert code == 1 and "Traceback" not in err
    failed = sheet["verdict"]["failed_checks"]
    assert "spring_collision" in failed
    reason = next(r for r in sheet["verdict"]["reasons"] if r.startswith("spring_collision"))
    assert "springs 1 and 2 of group A collide: clearance -" in reason and " mm at q = " in reason
    assert sheet["hinges"]["geometry"]["overhang"] == pytest.approx(
        (sheet["design"]["l_st"] - 0.07) / 2, abs=1e-12
    )  # 7.5 mm at each end
    assert {c["name"]: c for c in sheet["checks"]}["neighbour_clearance"]["ok"]  # the pin segments have room
    assert "spring_collision" in out + err


# -- mass and inertia ----------------------------------------------------------------------------------
def test_spring_mass_by_hand(exported):
    sp = exported.sheet["spring"]
    assert (sp["wire_diameter"], sp["mean_diameter"], sp["total_coils"]) == pytest.approx((4.5e-3, 31.4e-3, 9.5))
    by_hand = 7850 * math.pi**2 * 4.5e-3**2 * 31.4e-3 * 9.5 / 4  # 0.1170 kg
    seats = exported.sheet["hinges"]["seats"]
    assert by_hand == pytest.approx(0.11700, abs=1e-5)
    assert seats["spring_mass"] == pytest.approx(by_hand, rel=1e-12) == sp["mass"]
    assert seats["total_mass"] == pytest.approx(8 * seats["assembly_mass"])
    assert seats["assembly_mass"] == pytest.approx(
        by_hand + seats["inner"]["mass"] + seats["outer"]["mass"] + seats["guide_rod_mass"]
    )


def _radial_line_matrix(design, parts, s_in, s_out):
    """M at q = 0 with phi = 0 by the closed form: every point of the (radial) axis at radius rho moves
    tangentially with a(rho) theta1' + b(rho) theta2', a = r (e - rho)/(e - r), b = e (rho - r)/(e - r), and the
    spread turns with the axis, w = (e theta2' - r theta1')/(e - r); a part's mass is uniform over its radii."""
    e, r = design.e, design.r
    length = e - r + s_in + s_out
    M = np.zeros((2, 2))
    for p in parts:
        if p.rides == "coil":
            lo, hi = r - s_in + p.x0 * length, r - s_in + p.x1 * length
        elif p.rides == "outer":
            lo, hi = e + p.x0, e + p.x1
        else:
            lo, hi = r - p.x1, r - p.x0
        m1, m2 = (lo + hi) / 2, (lo * lo + lo * hi + hi * hi) / 3  # the mean of rho and of rho^2
        coef = ((r * e / (e - r), -r / (e - r)), (-e * r / (e - r), e / (e - r)))  # a, b = c0 + c1 rho
        spin = (-r / (e - r), e / (e - r))
        for i, (f0, f1) in enumerate(coef):
            for j, (g0, g1) in enumerate(coef):
                mean = f0 * g0 + (f0 * g1 + f1 * g0) * m1 + f1 * g1 * m2
                M[i, j] += p.mass * (mean + spin[i] * spin[j] * p.spread)
    return M


def test_inertia_against_the_radial_line(given, exported):
    problem, design, spring, geo = given
    parts = hinges.assembly_parts(spring, geo.seats)
    s_in, s_out = geo.seats.inner.offset, geo.seats.outer.offset
    M = assembly.inertia_matrix(design, parts, s_in, s_out)
    assert M == pytest.approx(_radial_line_matrix(design, parts, s_in, s_out), rel=1e-9)
    # the total about the LSM axis is sum m |p|^2: rows and columns of M add up to it
    assert M.sum() == pytest.approx(assembly.axis_inertia(design, parts, s_in, s_out), rel=1e-12)
    coil = parts[0]
    rho1, rho2 = design.r - s_in, design.e + s_out
    assert assembly.axis_inertia(design, (coil,), s_in, s_out) == pytest.approx(
        coil.mass * ((rho1**2 + rho1 * rho2 + rho2**2) / 3 + coil.spread), rel=1e-12
    )
    # the export: J2 + the assemblies' row (M22 + M12) x 8, and the verification ran with it
    seats = exported.sheet["hinges"]["seats"]
    (m11, m12), (_, m22) = seats["inertia_matrix"][0]
    assert seats["J2_added"] == pytest.approx(8 * (m22 + m12)) and seats["J1_added"] == pytest.approx(8 * (m11 + m12))
    assert seats["J2_used"] == pytest.approx(seats["J2_file"] + seats["J2_added"]) and seats["J2_file"] == 0.02
    assert exported.verdict.problem.dynamics.J2 == seats["J2_used"]
    assert exported.verdict.problem.dynamics.J1 == pytest.approx(12.46095 + seats["J1_added"])
    assert 0.006 < seats["J2_added"] < 0.012  # 83 kg*cm^2: 42 % of the file's 200 kg*cm^2


def test_the_sheet_holds_the_assemblies_inertia_once(exported, tmp_path):
    """The sheet's [dynamics] is what export verified with (J2 with the assemblies' share, kept apart in
    J2_assemblies), so `synth verify sheet.json` sees the same plant; exporting the sheet again replaces the
    share instead of adding it a second time."""
    import json

    import synth

    seats = exported.sheet["hinges"]["seats"]
    dyn = exported.sheet["dynamics"]
    sheet = tmp_path / "sheet.json"
    sheet.write_text(json.dumps(exported.sheet))
    loaded = synth.load(sheet).dynamics
    assert loaded.J2 == pytest.approx(seats["J2_used"], rel=1e-12)
    assert loaded.J2_assemblies == pytest.approx(seats["J2_added"], rel=1e-12)
    assert loaded.J1 == pytest.approx(seats["J1_used"], rel=1e-12) and "J2_assemblies" in dyn
    again = export(sheet, write=False, simulate=False)
    assert again.verdict.problem.dynamics.J2 == pytest.approx(seats["J2_used"], rel=1e-9)
    assert again.sheet["hinges"]["seats"]["J2_used"] == pytest.approx(seats["J2_used"], rel=1e-9)


def test_the_housing_radius_bounds_the_swept_assemblies(given):
    """[envelope] housing_radius: the coils and seats sweep beyond e (109.3 mm for the example, e = 100 mm);
    a housing of 120 mm holds them, one of 105 mm fails naming the key."""
    problem, design, spring, geo = given
    assert "assembly_outer_radius" not in [c.name for c in geo.checks()]  # no housing given: not checked
    assert geo.outer_radius > design.e
    for radius, ok in (("120 mm", True), ("105 mm", False)):
        p = problem.with_values({"envelope.housing_radius": radius})
        (check,) = [c for c in hinges.built_geometry(p, design, spring).checks() if c.name == "assembly_outer_radius"]
        assert check.passed is ok and check.key == "envelope.housing_radius"
        assert check.value == pytest.approx(geo.outer_radius, rel=1e-12)


def test_each_check_of_an_export_is_listed_once(exported):
    names = [c.name for c in exported.checks]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    assert {"coil_overhang", "spring_collision", "assembly_inner_radius"} <= set(names)


def test_with_a_compliant_element_the_assemblies_turn_with_the_input_body(given):
    """The assemblies' J1 share goes into J1 and into coupling_inertia (the LSM input body beyond the
    compliant element), so the drive body J1 - coupling_inertia keeps Eq. 44's motor side unchanged."""
    import dataclasses

    example, _, _, geo = given
    coupled = dataclasses.replace(
        example.dynamics, coupling_stiffness=24.0, coupling_damping=0.2, coupling_inertia=1.3e-3, J1=0.58
    )
    out = geo.dynamics(coupled)
    added = geo.inertia.J1_added
    assert added > 0
    assert out.J1 == pytest.approx(0.58 + added) and out.coupling_inertia == pytest.approx(1.3e-3 + added)
    assert out.drive_inertia == pytest.approx(coupled.drive_inertia)
    again = geo.dynamics(out)  # a sheet exported again: the share replaced, not added twice
    assert again.coupling_inertia == pytest.approx(out.coupling_inertia)
