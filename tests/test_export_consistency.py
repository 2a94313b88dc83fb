"""synth export judges what it builds as ``synth evaluate`` judges the file it writes, and the design it is given.

- The springs' sheet states both loads of EN 13906-1, recounted by hand from the sheet's own numbers: the
  stress-limited F_max (of which the load window is taken, as the NLP's springs.max_load) and the force at the least
  working length F_n (the cam's follower springs take the lesser of the two: the rule is written once).
- Export's verdict on the realised design equals ``synth evaluate``'s of the problem file it writes (sheet.json for
  the springs, buildable.json for the cam): the same requirements, the same failing; the epsilon caps of
  ``[objective]`` shape an optimum and are in neither (the cam's buildable.json kept them while export dropped them).
- A design given that fails one of its own checks fails the export (exit 1), named one line each, even when the
  realised unit passes.

Cheap on purpose: liu2018 without its loop (no verification), a few hundred tolerance samples, every export once.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from synth import api
from synth.cli import main
from synth.manufacture import springs
from synth.manufacture.cam import spring as cam_spring
from tests.conftest import EXAMPLE, PROBLEMS

STATIC_END = "# ---- ACFS dynamics"  # liu2018 without [dynamics] and what follows ([duty] is put back)
#: liu2018_built's optimum (``synth solve problems/liu2018_built.toml``) as a hand design.
BUILT_DESIGN = """[design]
T_prime = "144.52781250153316 N*m/rad"
q_st = "0.34595417404155065 rad"
k = "3169.9618037111027 N/m"
l0 = "0.1 m"
l_st = "0.04524527154538347 m"
e = "0.10000000006476334 m"
r = "0.06801825242072315 m"
d = "0.009400696789232416 m"
L_tor = "0.40000000001442393 m"
phi = "0.23153803842162224 rad"
"""


def _cli(*args):
    """main() in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _liu2018(tmp, name, tolerances, **replace):
    """liu2018.toml without its loop ([duty] kept), with the paper's hand design (what solve gives) and
    ``[tolerances]``; ``replace``: line -> line."""
    text = (PROBLEMS / "liu2018.toml").read_text()
    example = EXAMPLE.read_text()
    design = example[example.index("[design]") : example.index(STATIC_END)]
    body = text[: text.index(STATIC_END)] + "\n" + design + "\n[tolerances]\n" + tolerances + "\n"
    body += text[text.index("[duty]") :]
    for old, new in replace.items():
        assert old in body, old
        body = body.replace(old, new)
    path = tmp / name
    path.write_text(body)
    return path


def _registry_agreement(export_checks: dict, evaluation) -> list:
    """The names of the requirements ``synth evaluate`` checks of the written file, each asserted to be checked by
    export with the same result; returns evaluate's failing names."""
    for c in evaluation.checks:
        assert c.name in export_checks, f"{c.name}: checked by synth evaluate of the file export wrote, not by export"
        assert export_checks[c.name] == c.passed, f"{c.name}: export {export_checks[c.name]}, evaluate {c.passed}"
    return [c.name for c in evaluation.checks if not c.passed]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("consistency")


@pytest.fixture(scope="module")
def liu(tmp):
    """liu2018 (its [duty]: cyclic springs) with the hand design and its spring-energy cap 0.01 J above the given
    design's energy (38.0152 J), exported through the command line: (exit code, stdout, stderr, sheet)."""
    path = _liu2018(
        tmp,
        "liu.toml",
        "samples = 300",
        **{'spring_energy_max = "38.0152 J"': 'spring_energy_max = "38.0252 J"'},
    )
    code, out, err = _cli("export", path, "--format", "json", "--out", tmp / "liu", "--quiet")
    written = tmp / "liu" / "export" / "sheet.json"
    return code, out, err, json.loads(written.read_text()), written


# -- 1. F_max of the springs ---------------------------------------------------------------------------------------
def test_the_springs_sheet_states_f_max_and_the_force_at_L_n_by_hand(liu):
    *_, sheet, _ = liu
    sp = sheet["spring"]
    G, d, D, n = sp["shear_modulus"], sp["wire_diameter"], sp["mean_diameter"], sp["active_coils"]
    L0 = sp["free_length"]
    # EN 13906-1 by hand: k = G d^4 / (8 D^3 n); closed and ground ends n_t = n + 2, L_c,max = n_t d_max; under the
    # cyclic [duty] the least sum of gaps 1.5 n (0.0015 D^2/d + 0.1 d); tau_zul = 0.5 R_m (patented wire)
    k = G * d**4 / (8 * D**3 * n)
    L_n = (n + 2) * sp["wire_diameter_max"] + 1.5 * n * (0.0015 * D**2 / d + 0.1 * d)
    F_n = k * (L0 - L_n)
    F_tau = math.pi * d**3 * (0.5 * sp["tensile_strength"]) / (8 * D)
    assert sp["rate"] == pytest.approx(k, rel=1e-12) and sp["least_working_length"] == pytest.approx(L_n, rel=1e-12)
    assert sp["max_load"] == pytest.approx(F_tau, rel=1e-9) == pytest.approx(959.76, abs=0.01)
    assert sp["max_load_stress"] == pytest.approx(F_tau, rel=1e-9)
    assert sp["max_load_least_working_length"] == pytest.approx(F_n, rel=1e-9) == pytest.approx(866.43, abs=0.01)
    assert "F_n = k (L0 - L_n)" in sp["max_load_rule"] and "stated beside it" in sp["max_load_rule"]
    # the load window is taken of F_max, as the NLP's springs.max_load; the working loads stay short of L_n
    checks = {c["name"]: c for c in sheet["checks"]}
    assert checks["spring_load_max"]["limit"] == pytest.approx(0.8 * F_tau, rel=1e-9)
    assert checks["spring_load_max"]["value"] < F_n and checks["least_working_length"]["ok"]
    assert sheet["springs"]["max_load"] == sp["max_load"]
    # one rule for the cam's follower springs (the lesser of the two), written once
    assert cam_spring.usable_max_load is springs.usable_max_load and cam_spring.MAX_LOAD_RULE is springs.MAX_LOAD_RULE


# -- 2. export judges the realised design as synth evaluate judges the file it writes ---------------------------
def test_a_realised_spring_past_the_energy_cap_is_judged_alike_by_export_and_evaluate_of_its_sheet(liu):
    """The epsilon cap shapes an optimum and is not a requirement of the build: export drops it and says so, and
    the problem file it writes has none, so synth evaluate of that file gives export's verdict."""
    code, _, err, sheet, written = liu
    given = sheet["optimum"]["metrics"]["spring_energy_max"]
    realised = sheet["performance"]["metrics"]["spring_energy_max"]
    # the given design is within its cap; the realised one (the stock bar is stiffer) is not
    assert given == pytest.approx(38.0152, abs=1e-3) and given < 38.0252 < realised
    assert "spring_energy_max" not in sheet["objective"]
    assert any("not checked: objective.spring_energy_max = 38.025 J" in n for n in sheet["notes"])
    assert "spring_energy_cap" not in sheet["verdict"]["failed_checks"] and sheet["verdict"]["given_passed"]
    failing = _registry_agreement({c["name"]: c["ok"] for c in sheet["checks"]}, api.evaluate(written))
    assert failing == [n for n in sheet["verdict"]["failed_checks"] if n in failing]
    assert "spring_energy_cap" not in err


def test_liu2018_built_export_agrees_with_evaluate_of_its_sheet(tmp):
    text = (PROBLEMS / "liu2018_built.toml").read_text()
    text = text.replace("[objective]", "[tolerances]\nsamples = 200\n\n" + BUILT_DESIGN + "\n[objective]", 1)
    path = tmp / "built.toml"
    path.write_text(text)
    result = api.export(path, formats="json", out=tmp / "built" / "export", root=tmp / "built", verify=False)
    sp = result.build.spring
    assert sp.max_load == pytest.approx(springs.stress_max_load(sp), rel=1e-12)
    # its optimum's springs work to 95 % of their force at L_n (196 N of 206 N): inside the window of F_max, and
    # short of L_n (the least-working-length check), but a window taken of F_n would hold no spring
    assert springs.least_working_length_load(sp, True) < 0.8 * sp.max_load
    evaluation = api.evaluate(result.files["json"])
    failing = _registry_agreement({c.name: c.passed for c in result.checks}, evaluation)
    assert [c.name for c in result.evaluation.checks if not c.passed] == failing


def test_the_cam_export_agrees_with_evaluate_of_its_buildable_json(cam_exported):
    root, code, _ = cam_exported
    sheet = json.loads((root / "export" / "sheet.json").read_text())
    evaluation = api.evaluate(root / "export" / "buildable.json")
    export_checks = {c["name"]: c["ok"] for c in sheet["checks"]}
    # the cap of [objective] is in neither: buildable.json kept it while export dropped it, and a softer realised
    # spring could break it in evaluate of buildable.json with export passing
    assert "spring_energy_cap" not in export_checks and "spring_energy_max" not in json.loads(
        (root / "export" / "buildable.json").read_text()
    ).get("objective", {})
    assert "spring_energy_cap" not in {c.name for c in evaluation.checks}
    failing = _registry_agreement(export_checks, evaluation)
    assert failing == [n for n in sheet["verdict"]["failed_checks"] if n in export_checks and n in failing]
    assert code == (0 if sheet["verdict"]["passed"] else 1)


# -- 3. a design given that fails its own checks ---------------------------------------------------------------
def test_a_failing_given_springs_design_fails_the_export_though_the_realised_unit_passes(tmp):
    # springs.max_load = 500 N: the given design's largest spring load (414 N) is above 0.8 x 500 N; the realised
    # spring's own F_max (its force at L_n, 919 N here: no [duty]) holds it
    text = (PROBLEMS / "liu2018.toml").read_text()
    example = EXAMPLE.read_text()
    body = text[: text.index(STATIC_END)] + example[example.index("[design]") : example.index(STATIC_END)]
    body = body.replace('max_load = "600 N"', 'max_load = "500 N"').replace('spring_energy_max = "38.0152 J"', "")
    path = tmp / "given_fails.toml"
    path.write_text(body + "\n[tolerances]\nsamples = 100\nyield_min = 0\n")
    code, out, err = _cli("export", path, "--format", "json", "--out", tmp / "gf", "--quiet")
    sheet = json.loads((tmp / "gf" / "export" / "sheet.json").read_text())
    v = sheet["verdict"]
    assert v["given_failures"] == ["spring_load_max"] and not v["given_passed"]
    assert v["nominal_checks_passed"] and v["yield_passed"] and v["failed_checks"] == []  # the realised unit passes
    assert code == 1 and not v["passed"]
    (line,) = v["given_reasons"]
    assert line.startswith("the design given fails spring_load_max = ") and "required <= 400 N (short by" in line
    assert line in out.splitlines() and line in err
    # the sheet still states what was realised: its spring's F_max, 0.8 of which the realised loads keep
    assert sheet["springs"]["max_load"] == sheet["spring"]["max_load"] == pytest.approx(959.79, abs=0.01)


def test_a_failing_given_cam_design_fails_the_export_though_the_realised_cam_passes(cam_solved, tmp):
    # cam.follower_max_load = 800 N: the given follower loads (736 N) above 0.8 x 800 N; the realised cam takes its
    # follower spring's F_max (922.5 N) instead
    data = json.loads((cam_solved / "solution.json").read_text())
    data["cam"]["follower_max_load"] = "800 N"
    data["tolerances"] = {"samples": 100, "yield_min": 0}
    path = tmp / "cam_given_fails.json"
    path.write_text(json.dumps(data))
    code, out, err = _cli("export", path, "--format", "json", "--out", tmp / "cgf", "--quiet")
    sheet = json.loads((tmp / "cgf" / "export" / "sheet.json").read_text())
    v = sheet["verdict"]
    assert v["given_failures"] == ["follower_load_max"] and v["failed_checks"] == [] and v["yield_passed"]
    assert code == 1 and not v["passed"]
    (line,) = v["given_reasons"]
    assert line.startswith("the design given fails follower_load_max = 736.") and "required <= 640 N (short by" in line
    assert line in out.splitlines() and line in err
    assert api.evaluate(tmp / "cgf" / "export" / "buildable.json").passed  # what was realised passes
