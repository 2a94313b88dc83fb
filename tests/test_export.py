"""synth export: spring model closed forms, the buildable design, tolerances, sheets in every format."""

from __future__ import annotations

import hashlib
import json
import math

import casadi as ca
import numpy as np
import pytest

from synth.api import export
from synth.cli import main
from synth.errors import ProblemError
from synth.manufacture import tolerances as tol
from synth.manufacture.hinges import hinge_table, neighbour_distance
from synth.manufacture.stock import WIRE_DIAMETERS, iso286_it, next_stock, read_catalogue
from synth.manufacture.writers import flatten
from synth.model import lsm
from synth.model import spring as en13906
from synth.problem import load_problem
from tests.conftest import EXAMPLE, PROBLEMS, example_text, run_cli, write_problem

DEG = math.pi / 180
CATALOGUE = PROBLEMS / "catalogues" / "example_springs.csv"


def _solve(tmp, name):
    out = tmp / name
    assert main(["solve", str(PROBLEMS / f"{name}.toml"), "--out", str(out)]) == 0
    return out / "solution.json"


@pytest.fixture(scope="module")
def liu(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    solution = _solve(tmp, "liu2018")
    result = export(solution, out=tmp / "sheet")  # every format, verify with the scenarios
    return solution, result, tmp


@pytest.fixture(scope="module")
def paper_static(tmp_path_factory):
    """The paper's hand design (liu2018_example) without its dynamics, exported: the yield as the static
    requirements give it (the loop's window on K(0) aside)."""
    text = EXAMPLE.read_text()
    path = tmp_path_factory.mktemp("static") / "paper.toml"
    path.write_text(text[: text.index("# ---- ACFS dynamics")])
    return export(path, write=False)


@pytest.fixture(scope="module")
def liu_phi(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export_phi")
    return export(_solve(tmp, "liu2018_phi"), verify=False, write=False)


# -- EN 13906-1 closed forms -----------------------------------------------------------------------
def test_spring_closed_forms():
    G, d, D, n = 81.5e9, 4e-3, 30e-3, 6.5
    assert en13906.rate(G, d, D, n) == pytest.approx(G * d**4 / (8 * D**3 * n), rel=1e-15)
    assert en13906.mean_diameter_for_rate(G, d, n, en13906.rate(G, d, D, n)) == pytest.approx(D, rel=1e-12)
    assert en13906.bergstraesser_factor(6.0) == pytest.approx(6.5 / 5.25)
    assert en13906.wahl_factor(6.0) == pytest.approx(23 / 20 + 0.615 / 6)
    assert en13906.solid_length(8.5, d) == pytest.approx(8.5 * d)
    assert en13906.solid_length(8.5, d, ground=False) == pytest.approx(10 * d)
    assert en13906.minimum_gap_sum(n, d, D) == pytest.approx(n * (0.0015 * D**2 / d + 0.1 * d))
    # the surge frequency in its homogeneous form equals EN 13906-1's 3560 d/(n D^2) sqrt(G/rho) in mm units
    f = float(en13906.surge_frequency(d, D, n, G, 7850))
    assert f == pytest.approx(3560 * 4 / (n * 30**2) * math.sqrt(81500 / 7.85), rel=5e-4)
    # a short, fat spring cannot buckle; a slender one buckles at the formula's deflection
    assert math.isinf(float(en13906.buckling_deflection(0.05, 0.04, G, 206e9)))
    g = G / 206e9
    a = (1 - g) / (0.5 + g) * (math.pi * 0.02 / 0.1) ** 2
    assert float(en13906.buckling_deflection(0.1, 0.02, G, 206e9)) == pytest.approx(
        0.1 * (1 - math.sqrt(1 - a)) / (2 * (1 - g))
    )
    # EN 15800: the grade factor Q scales the load tolerance (0.63 : 1 : 1.6)
    a1, a2, a3 = (en13906.en15800_load_tolerance(400, 5e-3, 35e-3, 8, g) for g in (1, 2, 3))
    assert (a1 / a2, a3 / a2) == pytest.approx((0.63, 1.6))
    assert en13906.en15800_free_length_tolerance(5e-3, 35e-3, 8, 18e3) * 18e3 == pytest.approx(
        en13906.en15800_alpha(5e-3, 35e-3) * en13906.en15800_coil_factor(8)
    )


def test_spring_functions_take_symbols():
    d, D, n = ca.SX.sym("d"), ca.SX.sym("D"), ca.SX.sym("n")
    f = ca.Function("k", [d, D, n], [en13906.rate(79e9, d, D, n), en13906.corrected_stress(400, d, D)])
    k, tau_k = f(4e-3, 30e-3, 6.5)
    assert float(k) == pytest.approx(en13906.rate(79e9, 4e-3, 30e-3, 6.5))
    assert float(tau_k) == pytest.approx(en13906.bergstraesser_factor(7.5) * 8 * 30e-3 * 400 / (math.pi * 4e-3**3))


def test_stock_tables():
    assert iso286_it(9.5e-3, 9) == pytest.approx(36e-6)
    assert iso286_it(400e-3, 13) == pytest.approx(890e-6)
    assert next_stock(9.4007e-3, [9e-3, 9.5e-3, 10e-3]) == 9.5e-3
    assert next_stock(9.5e-3, [9e-3, 9.5e-3, 10e-3]) == 9.5e-3


# -- the buildable design of liu2018 -----------------------------------------------------------
def test_designed_spring_of_liu2018_satisfies_its_checks(liu):
    _, result, _ = liu
    sp, design = result.sheet["spring"], result.build.design
    G, d, D, n = sp["shear_modulus"], sp["wire_diameter"], sp["mean_diameter"], sp["active_coils"]
    assert sp["rate"] == pytest.approx(G * d**4 / (8 * D**3 * n), rel=1e-12)  # EN 13906-1
    assert design.k == sp["rate"]  # the LSM was re-optimised with the spring's own rate
    assert abs(sp["rate"] / sp["target_rate"] - 1) <= sp["rate_rounding"]  # within the rounding the sheet states
    assert sp["rate_rounding"] == pytest.approx(3 * 0.05e-3 / D, rel=1e-6)
    assert round(D * 1e4) == pytest.approx(D * 1e4, abs=1e-6)  # D rounded to 0.1 mm
    assert d in WIRE_DIAMETERS
    assert sp["total_coils"] == n + 2 and sp["solid_length"] == pytest.approx(sp["total_coils"] * d)
    assert sp["stress_correction_factor"] == pytest.approx((D / d + 0.5) / (D / d - 0.75))
    names = {c.name: c for c in result.build.spring_checks}
    for name in (
        "spring_index_min",
        "spring_index_max",
        "spring_stress",
        "buckling",
        "neighbour_clearance",
        "coil_pitch",
    ):
        assert names[name].passed, names[name].describe()
    # the load window and the least working length are the registry's requirements, listed once among the checks
    checks = {c.name: c for c in result.checks}
    assert [c.name for c in result.checks].count("spring_load_min") == 1
    for name in ("least_working_length", "spring_load_min", "spring_load_max"):
        assert name not in names and checks[name].passed, checks[name].describe()
    assert checks["least_working_length"].limit == sp["least_working_length"]
    assert checks["spring_load_max"].limit == pytest.approx(0.8 * sp["max_load"])
    assert sp["working_load_min"] >= 0.2 * sp["max_load"] and sp["max_working_load"] <= 0.8 * sp["max_load"]
    assert sp["installed_length_min"] >= sp["least_working_length"]
    # the optimum's spring rate (the paper's 18 N/mm, recovered by solve) realised within the rounding of D
    assert sp["target_rate"] == pytest.approx(result.build.optimum.k, rel=1e-12)
    assert sp["rate"] == pytest.approx(18e3, rel=0.01)


def test_buildable_design_keeps_the_requirements(liu):
    _, result, _ = liu
    ev, b = result.evaluation, result.build
    assert ev.passed and all(c.passed for c in result.checks)
    assert b.design.d == 9.5e-3  # 9.40 mm rounded up to the stock 9.5 mm
    assert b.design.L_tor <= 0.4 * (1 + 1e-9)
    loss = result.sheet["performance"]["loss_against_optimum"]["max_force_error"]
    assert loss["optimum"] == pytest.approx(41.08, abs=0.05)  # the paper's hand design, recovered by solve
    assert 0 <= loss["change"] < 0.1 * loss["optimum"]  # buildable costs a little, and says how much
    # kept, not re-optimised: the optimum's epsilon cap is not a requirement of the build, and the sheet says so
    assert result.build.mode == "keep" and "spring_energy_max" not in result.sheet["objective"]
    assert any("not checked: objective.spring_energy_max = 38.015 J" in n for n in result.sheet["notes"])
    # re-verified on both loops and every scenario; the loops pass (the calibrated model's 2 Hz cell sits at the
    # paper's measured 20 N by construction, so a stiffer bar can take it a few hundredths over: reported, not hidden)
    v = result.verdict
    assert v is not None and v.simulation is not None
    assert all(loop.passed for loop in v.loops.values())
    for c in v.failures:
        assert c.name.startswith("dynamic_force_error") and c.value <= 1.01 * c.limit, c.describe()
    yield_ok = result.tolerance.yield_adjusted >= 0.99
    assert result.passed == (v.passed and all(c.passed for c in result.checks) and yield_ok)


def test_adjustment_table(liu):
    _, result, _ = liu
    d, rows = result.build.design, result.sheet["adjustment"]
    assert rows[0]["force"] == 500 and rows[-1]["force"] == 1000
    for row in rows:
        assert row["q_st"] == pytest.approx(row["force"] * d.R / d.T_prime)  # Eq. 40
        assert row["sling_travel"] == pytest.approx(d.R * row["q_st"])
    rated = [r for r in rows if r["force"] == 500][0]
    assert rated["q_st"] == pytest.approx(d.q_st)


def test_hinges_with_offset(liu_phi):
    d = liu_phi.build.design
    assert d.phi > 5 * DEG
    rows = hinge_table(d)
    assert [r["group"] for r in rows] == ["A"] * 4 + ["B"] * 4
    for r in rows:
        assert r["inner_angle"] - r["outer_angle"] == pytest.approx(r["offset_sign"] * d.phi)
        dist = math.hypot(r["outer_x"] - r["inner_x"], r["outer_y"] - r["inner_y"])
        assert dist == pytest.approx(float(lsm.hinge_distance(d.e, d.r, d.phi)))  # Eq. 22 at q = 0
    # four springs at 90 deg, no offset: the closest approach is between the inner hinges, r sqrt(2)
    assert neighbour_distance(d.replace(phi=0.0), 1e-9, points=3) == pytest.approx(d.r * math.sqrt(2))


# -- tolerances --------------------------------------------------------------------------------
def test_monte_carlo_reproducible_by_seed(liu):
    _, result, _ = liu
    spec = result.tolerance.spec
    a, b = tol.sample_deviations(spec, 500, seed=3), tol.sample_deviations(spec, 500, seed=3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, tol.sample_deviations(spec, 500, seed=4))
    assert np.all(a >= spec.lower[:, None]) and np.all(a <= spec.upper[:, None])
    again = tol.analyse(result.build.design, spec, worst=False)
    assert again.summary["max_force_error"]["median"] == result.tolerance.summary["max_force_error"]["median"]


def test_worst_case_bounds_every_sample(liu):
    _, result, _ = liu
    t = result.tolerance
    assert all(t.worst_case_bounds.values()), t.worst_case_bounds
    for name in ("max_force_error", "max_force_error_adjusted"):
        assert t.samples[name].max() <= t.summary[name]["worst_high"] * (1 + 1e-9)
    assert t.samples["stiffness_at_zero"].min() >= t.summary["stiffness_at_zero"]["worst_low"] * (1 + 1e-9)


def test_adjusted_samples_equal_a_direct_evaluation(liu):
    """The l_st adjustment is exact: K, the force error and the spring loads are affine in l_st."""
    _, result, _ = liu
    t, design = result.tolerance, result.build.design
    q = np.linspace(0, t.spec.stroke, tol.STROKE_POINTS)
    for j in range(3):
        dev = dict(zip(tol.TOLERANCED, t.deviations[:, j]))
        T = tol.torsion_bar.rate_from_geometry(
            t.spec.shear_modulus + dev["G"], design.d + dev["d"], design.L_tor + dev["L_tor"]
        )
        dz = design.replace(
            T_prime=T,
            k=design.k + dev["k"],
            l0=design.l0 + dev["l0"],
            l_st=design.l_st + t.samples["l_st_adjustment"][j],
            e=design.e + dev["e"],
            r=design.r + dev["r"],
            phi=design.phi + dev["phi"],
        )
        fe = lsm.curves(dz, q)["force_error"]
        assert np.max(np.abs(fe)) == pytest.approx(t.samples["max_force_error_adjusted"][j], rel=1e-9)
        w = np.linspace(0, t.spec.window, tol.WINDOW_POINTS)
        if lsm.stiffness(dz, w).min() < t.spec.limit("stability") * (1 - 1e-6):
            # no room for both bounds: the aim lies half way, so K(0) is within a setting tolerance of the
            # loop's window top (K is affine in l_st: dK/dl_st from two evaluations)
            rate = float(lsm.stiffness(dz.replace(l_st=dz.l_st + 1e-4), 0.0) - lsm.stiffness(dz, 0.0)) / 1e-4
            band = t.spec.bands[tol.TOLERANCED.index("l_st")]
            room = rate * (band.upper - band.lower)
            assert float(lsm.stiffness(dz, 0.0)) >= t.spec.limit("loop_stiffness_max") - room * 1.01
        assert float(lsm.stiffness(dz, 0.0)) == pytest.approx(t.samples["stiffness_at_zero_adjusted"][j], rel=1e-9)


def test_adjustment_brings_samples_back_to_spec(paper_static):
    result = paper_static
    t = result.tolerance
    assert t.yield_as_built < 0.9  # the nominal design sits at the stiffness bound: tolerances break it
    assert t.yield_adjusted == 1.0  # the paper's section 2.3.4: l_st and q_st restore it
    # each acceptance requirement's failure share, the worst first: the stiffness bound
    built = t.failures["as_built"]
    assert next(iter(built)) == "stability" and t.worst_failure("as_built")[0] == "stability"
    assert max(built.values()) <= 1 - t.yield_as_built + 1e-12 <= sum(built.values()) + 1e-12
    assert t.worst_failure("adjusted") is None and "required_force" in t.failures["adjusted"]
    listed = result.sheet["tolerance_analysis"]["failure_shares"]["as_built"]
    assert [f["share"] for f in listed] == sorted((f["share"] for f in listed), reverse=True)
    assert "stability" in result.report() and "failing as built" in result.report() and result.passed
    assert t.summary["force_setting_error"]["nominal"] == pytest.approx(0, abs=1e-9)
    shares = t.shares["max_force_error"]["by_parameter"]
    assert sum(s["variance_share"] for s in shares.values()) == pytest.approx(1.0)


def test_offset_layout_advantage_survives_tolerances(liu, liu_phi):
    a = liu[1].tolerance.summary["max_force_error_adjusted"]
    b = liu_phi.tolerance.summary["max_force_error_adjusted"]
    # the split offset's advantage at the nominal (by the optimum the problem's requirements allow) is kept by
    # the tolerance samples after the adjustment, within a quarter of it
    assert b["nominal"] < 0.75 * a["nominal"]
    for key in ("median", "p95"):
        assert b[key] / a[key] < 1.25 * b["nominal"] / a["nominal"], key


# -- sheets --------------------------------------------------------------------------------------
def test_every_format_and_the_pdf_has_pages(liu):
    from pypdf import PdfReader

    _, result, tmp = liu
    assert set(result.files) == {"md", "csv", "json", "xlsx", "pdf"}
    for path in result.files.values():
        assert path.stat().st_size > 0
    reader = PdfReader(str(result.files["pdf"]))
    texts = [p.extract_text() for p in reader.pages]
    assert len(texts) >= 5 and "Parameter sheet: liu2018" in texts[0]
    first = next(i for i, t in enumerate(texts) if "Checks, performance, tolerances" in t)
    assert first >= 4 and "CHECKS" in texts[first]
    # nothing cut: a long text page goes on to "(continued)" pages, down to the notes
    assert "NOTES" in texts[-1] and "not checked: objective.spring_energy_max" in " ".join(texts[first:])
    assert all("(continued)" in t for t in texts[first + 1 :])
    assert "Compression spring (EN 13906-1)" in result.files["md"].read_text()


def test_sheet_header_and_contract(liu):
    solution, result, _ = liu
    sheet = json.loads(result.files["json"].read_text())
    head = sheet["sheet"]
    assert head["problem"] == "liu2018" and head["tool_version"]
    assert head["problem_sha256"] == hashlib.sha256(solution.read_bytes()).hexdigest()
    assert {
        "wire_diameter",
        "mean_diameter",
        "active_coils",
        "total_coils",
        "shear_modulus",
        "rate",
        "free_length",
        "solid_length",
        "max_working_load",
        "corrected_stress_max",
        "stress_correction_factor",
    } <= set(sheet["spring"])
    assert {"diameter", "length", "rate", "max_shear_stress"} <= set(sheet["torsion_bar"])
    assert all(set(a) >= {"force", "q_st", "sling_travel"} for a in sheet["adjustment"])
    assert any(m["check"] for m in sheet["materials"])  # EN 10270 values carry their (check) mark
    assert {c["name"] for c in sheet["checks"]} >= {"stability", "spring_stress", "buckling", "stock_bar_stress"}


def test_xlsx_holds_the_json_numbers(liu):
    from openpyxl import load_workbook

    _, result, _ = liu
    sheet = json.loads(result.files["json"].read_text())
    wb = load_workbook(result.files["xlsx"])
    values = {row[0]: row[1] for row in wb["Values"].iter_rows(min_row=2, values_only=True)}
    expected = {
        p: v
        for p, v in flatten(sheet)
        if isinstance(v, (int, float))
        and not isinstance(v, bool)
        and not p.startswith(("performance.curve", "performance.optimum_curve"))
    }
    assert len(expected) > 300
    for path, v in expected.items():  # openpyxl writes 16 significant digits (JSON: 17)
        assert values[path] == pytest.approx(v, rel=1e-15, abs=0), path
    spring = {row[0]: row[1:] for row in wb["Spring"].iter_rows(min_row=2, values_only=True)}  # display units
    for key, factor, unit in (
        ("rate", 1e-3, "N/mm"),
        ("wire_diameter", 1e3, "mm"),
        ("mean_diameter", 1e3, "mm"),
        ("active_coils", 1.0, ""),
        ("max_load", 1.0, "N"),
    ):
        value, shown = spring[key]
        assert value == pytest.approx(sheet["spring"][key] * factor, rel=1e-15) and (shown or "") == unit, key
    curve = list(wb["Curve"].iter_rows(min_row=2, values_only=True))
    assert [r[1] for r in curve] == pytest.approx(sheet["performance"]["curve"]["force"], rel=1e-15)


def test_json_sheet_reevaluates_to_the_same_metrics(liu, capsys):
    _, result, tmp = liu
    code = main(["evaluate", str(result.files["json"]), "--json", "--out", str(tmp / "ev")])
    obj = json.loads(capsys.readouterr().out)
    assert code == 0
    metrics = json.loads(result.files["json"].read_text())["performance"]["metrics"]
    assert obj["metrics"] == pytest.approx(metrics, rel=1e-12)
    assert obj["design"]["k"] == result.sheet["spring"]["rate"]


def test_tampered_sheet_is_refused(liu, tmp_path, capsys):
    sheet = json.loads(liu[1].files["json"].read_text())
    sheet["spring"]["rate"] *= 1.01
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(sheet))
    assert main(["evaluate", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.json: spring.rate" in err


@pytest.mark.parametrize(
    "line, key",
    [
        ('k = "200 %"', "tolerances.k"),
        ('d = ["0.1 mm", "0.2 mm"]', "tolerances.d"),
        ('distribution = "triangular"', "tolerances.distribution"),
        ("grade = 4", "tolerances.grade"),
        ('e = "3 N"', "tolerances.e"),
    ],
)
def test_bad_tolerances_exit_2_one_line(tmp_path, capsys, line, key):
    text = example_text() + f"\n[tolerances]\n{line}\n"
    path = write_problem(tmp_path, text)
    assert main(["evaluate", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"p.toml: {key}" in err and "Traceback" not in err


def test_tolerances_section_overrides_the_defaults(tmp_path):
    text = example_text() + '\n[tolerances]\nk = "1 %"\nl_st = ["-0.05 mm", "0.2 mm"]\nsamples = 100\nseed = 7\n'
    p = load_problem(write_problem(tmp_path, text))
    from synth.manufacture.springs import designed_spring
    from synth.materials import SPRING_WIRES

    spring = designed_spring(SPRING_WIRES["EN10270-1-SH"], 4.5e-3, 30.9e-3, 7.5, p.design.l0)
    spec = tol.spec_for(p, p.design, spring)
    bands = {b.name: b for b in spec.bands}
    assert (bands["k"].lower, bands["k"].upper) == pytest.approx((-0.01 * p.design.k, 0.01 * p.design.k))
    assert (bands["l_st"].lower, bands["l_st"].upper) == pytest.approx((-0.05e-3, 0.2e-3))
    assert "EN 15800" in bands["l0"].source and spec.samples == 100 and spec.seed == 7


def test_export_bad_input(tmp_path, capsys):
    assert main(["export", str(tmp_path / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err
    assert main(["export", str(PROBLEMS / "liu2018.toml"), "--out", str(tmp_path / "o")]) == 2  # no [design]
    assert "liu2018.toml: [design]: expected a [design] to build" in capsys.readouterr().err
    assert main(["export", str(PROBLEMS / "liu2018_example.toml"), "--format", "md,docx"]) == 2
    assert "--format" in capsys.readouterr().err


def test_catalogue_rows_are_validated(tmp_path):
    bad = tmp_path / "cat.csv"
    bad.write_text(CATALOGUE.read_text().replace("EX-002,example data,4,", "EX-002,example data,four,"))
    with pytest.raises(ProblemError, match=r"row 2, wire_diameter_mm"):
        read_catalogue(bad)
    assert len(read_catalogue(CATALOGUE)) == 12


def test_catalogue_spring_is_chosen_and_realised(liu):
    solution, _, _ = liu
    result = export(solution, catalogue=CATALOGUE, verify=False, write=False)
    sp, given = result.build.spring, result.build.optimum
    assert sp.origin == "catalogue" and sp.part.startswith("EX-")
    assert result.build.design.k == sp.rate and result.build.design.l0 == sp.free_length
    assert abs(sp.rate / given.k - 1) <= sp.rate_tolerance  # a rate the catalogue's tolerance admits for k
    # another free length moves l_st with it: the compression at q = 0 is set for the given K(0)
    assert float(lsm.stiffness(result.build.design, 0.0)) == pytest.approx(float(lsm.stiffness(given, 0.0)), rel=1e-6)
    assert result.evaluation.passed and all(c.passed for c in result.build.spring_checks)
    k_band = [b for b in result.tolerance.spec.bands if b.name == "k"][0]
    assert k_band.upper == pytest.approx(0.10 * sp.rate)  # the catalogue's +-10 %


def test_export_command_in_a_real_process(liu, tmp_path):
    solution, _, _ = liu
    proc = run_cli("export", solution, "--format", "json", "--skip-simulation", "--out", tmp_path / "x", cwd=tmp_path)
    sheet = json.loads((tmp_path / "x" / "export" / "sheet.json").read_text())
    assert sheet["sheet"]["problem"] == "liu2018" and "Traceback" not in proc.stderr
    # one verdict: the exit code, the Result line and the sheet's verdict agree (a failure named on stderr)
    assert proc.returncode == (0 if sheet["verdict"]["passed"] else 1), proc.stderr
    assert ("Result: all checks pass" in proc.stdout) == sheet["verdict"]["passed"]
    assert (proc.stderr.strip() == "") == sheet["verdict"]["passed"]
