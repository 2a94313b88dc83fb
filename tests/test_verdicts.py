"""One verdict across the pipeline (issue 17, items 2 and 6).

- The identified [plant] decides only for a design within 5 % of the K_ACFS(0) it was identified at
  (``plant.identified_at_stiffness``, default: the file's [design]); otherwise it is reported "not
  applicable" and the model loop decides, and the report and the JSON say so.
- A limit reached is a failure, or a warning, in ``synth simulate`` and ``synth verify`` alike, as
  ``[verification] limits`` says; every report has one Result line, and it agrees with the exit code.
"""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

import synth
from synth.cli import main
from synth.frequency.margins import applicability
from synth.model.lsm import stiffness_at_zero_closed_form
from synth.verification import verify
from tests.conftest import EXAMPLE, PROBLEMS, example_text, write_problem

DEG = math.pi / 180
#: The shipped files' plant was identified on the paper's hand design: K_ACFS(0) = 0.45 N/deg.
IDENTIFIED_AT = 0.45 / DEG
IDENTIFIED_LINE = 'identified_at_stiffness = "0.45 N/deg"'


def at_stiffness(design, n_per_deg):
    """The design with l_st set for K_ACFS(0) = ``n_per_deg``, by the closed form of model.md section 1
    (phi = 0): K(0) R = T' - n k (l0 - l_st) r e / (e - r)."""
    d = design
    l_st = d.l0 - (d.T_prime - n_per_deg / DEG * d.R) * (d.e - d.r) / (d.n_springs * d.k * d.r * d.e)
    return d.replace(l_st=l_st)


def result_lines(text):
    return [line for line in text.splitlines() if line.startswith("Result:")]


def one_result(capsys, code):
    """The report's one Result line, checked against the exit code (0: a pass, 1: FAILED)."""
    out = capsys.readouterr().out
    lines = result_lines(out)
    assert len(lines) == 1, out[-3000:]
    assert code in (0, 1) and lines[0].startswith("Result: FAILED") == (code == 1), (code, lines[0])
    return lines[0]


# -- the identified plant applies to its own design ----------------------------------------------------


@pytest.fixture(scope="module")
def stiff(example):
    """The hand design re-installed for K_ACFS(0) = 1.22 N/deg (what solving liu2018_phi gave before the
    loop was in the synthesis), verified on both loops without the scenarios."""
    design = at_stiffness(example.design, 1.22)
    return design, verify(example, design, skip_simulation=True)


def test_the_shipped_files_state_where_their_plant_was_identified():
    for name in ("liu2018", "liu2018_phi", "liu2018_phi_window", "liu2018_example"):
        p = synth.load(PROBLEMS / f"{name}.toml")
        assert p.plant.identified_at_stiffness == pytest.approx(IDENTIFIED_AT, rel=1e-12), name


def test_the_identified_loop_decides_for_the_design_it_was_identified_on(example):
    v = verify(example, skip_simulation=True)
    k0 = stiffness_at_zero_closed_form(example.design)  # an independent route to K(0)
    app = v.applicability
    assert app.status == "applicable" and app.source == "plant.identified_at_stiffness"
    assert app.design_stiffness == pytest.approx(k0, rel=1e-9)
    assert app.relative_difference == pytest.approx(abs(k0 - IDENTIFIED_AT) / IDENTIFIED_AT, rel=1e-6)
    assert app.relative_difference < 0.001  # 0.4501 N/deg
    assert v.deciding == ("identified", "model") and v.passed
    assert {c.where for c in v.requirements} >= {"identified loop", "model loop"}
    assert "decided on the identified and model loops" in v.report()


def test_a_design_far_from_it_is_decided_on_the_model_loop(stiff):
    design, v = stiff
    assert stiffness_at_zero_closed_form(design) * DEG == pytest.approx(1.22, rel=1e-9)
    app = v.applicability
    assert app.status == "not applicable" and app.relative_difference == pytest.approx(1.22 / 0.45 - 1, rel=1e-6)
    assert v.deciding == ("model",) and v.bandwidth is v.loops["model"].bandwidth
    assert not v.loops["identified"].decides and v.loops["identified"].passed  # it passes, and does not count
    # the model loop with the stiffer design: PM 26.44 deg (the measurement), which fails 29.9 deg
    assert v.loops["model"].bandwidth.phase_margin_deg == pytest.approx(26.44, abs=0.01)
    assert not v.passed and [(c.where, c.name) for c in v.failures] == [("model loop", "phase_margin")]
    assert all(c.where == "identified loop" for c in v.informative) and v.informative
    report = v.report()
    assert "decided on the model loop; the identified loop is not counted: not applicable" in report
    assert "identified (not counted)" in report and "1.22 N/deg" in report and "0.45 N/deg" in report
    assert len(result_lines(report)) == 1 and "not applicable to this design" in result_lines(report)[0]
    obj = v.to_json()
    assert obj["deciding_loops"] == ["model"] and obj["bandwidth_loop"] == "model"
    assert obj["identified_applicability"]["status"] == "not applicable"
    assert obj["identified_applicability"]["design_stiffness_n_per_deg"] == pytest.approx(1.22, rel=1e-9)
    assert obj["loops"]["identified"]["decides"] is False and obj["loops"]["model"]["decides"] is True
    assert obj["passed"] is False and {r["where"] for r in obj["requirements"]} == {"model loop"}
    assert {r["where"] for r in obj["not_counted"]} == {"identified loop"}


@pytest.mark.parametrize("share,applies", [(0.049, True), (-0.049, True), (0.051, False), (-0.051, False)])
def test_the_boundary_is_5_percent_of_the_identified_stiffness(example, share, applies):
    design = at_stiffness(example.design, 0.45 * (1 + share))
    app = applicability(example, design)
    assert app.applies == applies and app.relative_difference == pytest.approx(abs(share), rel=1e-6)


def _scaled_plant(tmp_path, at):
    """The shipped example with the identified plant's gain doubled (its gain margin 6 dB short) and
    ``identified_at_stiffness = at``."""
    text = example_text(
        **{
            "plant.numerator": "numerator = [8.062e5, 5.74e5]",
            "plant.identified_at_stiffness": f'identified_at_stiffness = "{at}"',
        }
    )
    return write_problem(tmp_path, text)


@pytest.mark.parametrize("at,code", [("0.45 N/deg", 1), ("1.0 N/deg", 0)])
def test_a_failing_identified_loop_fails_only_the_design_it_applies_to(tmp_path, capsys, at, code):
    path = _scaled_plant(tmp_path, at)
    args = ["verify", str(path), "--skip-simulation", "--no-plots", "--json", "--out", str(tmp_path / "v")]
    assert main(args) == code
    obj = json.loads(capsys.readouterr().out)
    ident = {r["name"]: r for r in obj["loops"]["identified"]["requirements"]}
    gm = 20 * math.log10(2)  # doubling the plant takes 6.02 dB off the gain margin
    assert ident["gain_margin"]["value"] == pytest.approx(10.948 - gm, abs=0.01) and not ident["gain_margin"]["ok"]
    assert obj["loops"]["model"]["passed"] is True
    assert obj["loops"]["identified"]["decides"] is (code == 1)
    assert obj["passed"] is (code == 0)
    assert main(["verify", str(path), "--skip-simulation", "--no-plots", "--out", str(tmp_path / "v")]) == code
    line = one_result(capsys, code)
    assert ("identified loop: gain_margin" in line) == (code == 1)


def test_without_the_key_the_files_design_is_the_reference(example, stiff):
    text = example_text(**{"plant.identified_at_stiffness": None})
    p = synth.load(text)
    assert p.plant.identified_at_stiffness is None
    app = verify(p, skip_simulation=True).applicability
    assert app.status == "applicable" and app.source == "[design]" and app.relative_difference == 0
    v = verify(p, stiff[0], skip_simulation=True)  # another design than the file's: the file's is the reference
    assert v.applicability.status == "not applicable" and v.deciding == ("model",)


def test_without_the_key_and_without_a_design_the_applicability_is_unknown(example):
    text = (PROBLEMS / "liu2018.toml").read_text()
    assert IDENTIFIED_LINE in text
    p = synth.load(text.replace(IDENTIFIED_LINE, ""))
    assert p.design is None and p.plant.identified_at_stiffness is None
    v = verify(p, example.design, skip_simulation=True)
    assert v.applicability.status == "unknown" and v.deciding == ("model",) and v.passed
    assert (
        "applicability unknown" in v.loops["identified"].why and "the model loop decides" in v.loops["identified"].why
    )
    assert "its applicability is unknown" in v.report()
    assert v.to_json()["identified_applicability"]["status"] == "unknown"


def test_a_plant_alone_decides_only_where_it_applies(example, stiff):
    alone = dataclasses.replace(example, dynamics=None)
    assert verify(alone, example.design, skip_simulation=True).passed
    v = verify(alone, stiff[0], skip_simulation=True)
    assert v.deciding == () and not v.passed
    assert [c.name for c in v.failures] == ["identified_plant_applies"]
    assert "no model loop to decide on" in v.summary()


def test_the_key_survives_a_solution_file(example):
    again = synth.load(example.to_dict())
    assert again.plant.identified_at_stiffness == pytest.approx(IDENTIFIED_AT, rel=1e-12)


@pytest.mark.parametrize(
    "line,key",
    [
        ('identified_at_stiffness = "0.45 N*m"', "plant.identified_at_stiffness"),
        ('identified_at_stiffness = "-0.45 N/deg"', "plant.identified_at_stiffness"),
        ('limits = "wrn"', "verification.limits"),
    ],
)
def test_bad_values_of_the_new_keys_exit_2(tmp_path, capsys, line, key):
    section = "plant.identified_at_stiffness" if key.startswith("plant") else "verification.limits"
    path = write_problem(tmp_path, example_text(**{section: line}))
    assert main(["verify", str(path), "--skip-simulation", "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "Traceback" not in err


# -- one verdict: a limit reached, in simulate and verify ----------------------------------------------

#: One short 2 Hz sine at 17.3 mm/s: the calibrated drive reaches its torque limit (the paper's
#: "motor hysteresis"), the force error stays under the 22 N required.
SHORT_SINE = """[[scenarios]]
name = "sine_2hz"
kind = "sine_velocity"
frequency = "2 Hz"
amplitude = "17.3 mm/s"
cycles = 1
settle_cycles = 1
"""


def limit_file(tmp_path, limits):
    """The shipped example with the short sine only and ``[verification] limits`` as given (None: absent)."""
    line = None if limits is None else f'limits = "{limits}"'
    text = example_text(**{"verification.limits": line}).split("[[scenarios]]")[0] + SHORT_SINE
    return write_problem(tmp_path, text, f"limits_{limits}.toml")


@pytest.mark.parametrize("limits,code", [(None, 1), ("warn", 0)])
def test_a_limit_reached_gives_one_exit_code_from_simulate_and_verify(tmp_path, capsys, limits, code):
    path = limit_file(tmp_path, limits)
    out = str(tmp_path / "o")
    assert main(["simulate", str(path), "--no-plots", "--json", "--out", out]) == code
    sim = json.loads(capsys.readouterr().out)
    assert sim["scenarios"][0]["limits_reached"] == ["torque limit"]  # the drive saturates at 2 Hz
    # the drive holds its torque limit at saturation (no more): the peak torque is the limit, independently
    assert sim["scenarios"][0]["peak_motor_torque"] == pytest.approx(79.38, rel=1e-9)
    assert sim["passed"] is (code == 0) and sim["limits"] == (limits or "fail")
    assert main(["verify", str(path), "--no-plots", "--json", "--out", out]) == code
    ver = json.loads(capsys.readouterr().out)
    assert ver["passed"] is (code == 0) and ver["limits"] == (limits or "fail")
    rows = {r["name"]: r for r in ver["requirements"]}
    assert rows["limits_reached:sine_2hz"]["ok"] is (code == 0)
    others = [r for n, r in rows.items() if n != "limits_reached:sine_2hz"]
    assert all(r["ok"] for r in others)  # the limit alone decides between the two
    assert ver["warnings"] == ([] if code else ["sine_2hz"])
    # the text reports: one Result line each, agreeing with the exit code, saying what was reached
    assert main(["simulate", str(path), "--no-plots", "--out", out]) == code
    said = one_result(capsys, code)
    assert "LIMIT reached in sine_2hz (torque limit)" in said
    assert main(["verify", str(path), "--no-plots", "--out", out]) == code
    line = one_result(capsys, code)
    assert "LIMIT reached in sine_2hz (torque limit)" in line and ("warning" in line) == (code == 0)
    assert ("warning" in said) == (code == 0)


def test_every_report_of_the_shipped_example_has_one_result_line(tmp_path, capsys, stiff):
    out = str(tmp_path / "o")
    code = main(["verify", str(EXAMPLE), "--skip-simulation", "--no-plots", "--out", out])
    assert code == 0 and one_result(capsys, code) == "Result: every requirement passes"
    code = main(["simulate", str(EXAMPLE), "--scenario", "fixed_end", "--no-plots", "--out", out])
    assert code == 0 and "within the control window" in one_result(capsys, code)
    stiffer = dataclasses.replace(synth.load(EXAMPLE), design=stiff[0]).to_dict()
    path = write_problem(tmp_path, json.dumps(stiffer), "stiff.json")
    code = main(["verify", str(path), "--skip-simulation", "--no-plots", "--out", out])
    assert code == 1 and "model loop: phase_margin" in one_result(capsys, code)
