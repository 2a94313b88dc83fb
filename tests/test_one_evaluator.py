"""Issue 16, item 1: the registry is the only evaluator.

Structural: the sources of synth/ outside synth/requirements.py and synth/model/ hold none of the known
restatements of a requirement (its formula, its limit, its tolerance), of K = d(force error)/dq or of
Q_C = design_force * R; the scanner is shown to find each of them in a planted copy of a file.
Behavioural: the Monte Carlo acceptance of synth export equals, sample by sample, ``synth.evaluate`` of
that sample's own problem and design (an independent route: one design at a time, the dense check of
the registry, ``Check.passed``).
"""

from __future__ import annotations

import dataclasses
import io
import math
import re
import tokenize

import numpy as np
import pytest

import synth
from synth.checks import Check, meets
from synth.manufacture import tolerances as tol
from synth.manufacture.springs import designed_spring
from synth.materials import SPRING_WIRES
from synth.model import lsm, torsion_bar
from synth.model.design import Design
from synth.problem.types import TOLERANCED
from synth.requirements import DEFAULT, Registry, evaluate_checks, evaluate_population
from tests.conftest import PROBLEMS, ROOT, without_loop

SYNTH = ROOT / "synth"

# -- the scanner -------------------------------------------------------------------------------------
#: The last names of the registry's limit keys (requirements.min_stiffness -> min_stiffness, ...).
LIMIT_NAMES = "|".join(sorted({r.key.rsplit(".", 1)[-1] for r in DEFAULT if r.key}))

#: The known restatements, one regular expression each (on code: comments and long strings blanked).
PATTERNS = {
    "min_stiffness times a factor": r"\bmin_stiffness\s*\*",
    "load-window fraction times F_max": r"\bload_window\s*\[\s*\d\s*\]\s*\*|\b(lo|hi|low|high)\s*\*\s*[\w.]*max_load\b",
    "shear stress compared with tau_P": (
        r"(stress|tau)\w*[\"'\]]*\s*(<=|>=|<|>)\s*[\w.\[\]\"']*allowable_shear_stress"
        r"|Check\([^\n]*\b(tau|stress)\w*\s*,\s*[\w.]*allowable_shear_stress\s*,"
        r"\s*\"(<=|>=)\""
    ),
    "Q_C = design_force * R": r"\bdesign_force\s*\*\s*(\w+\.)*(reel_radius|R)\b",
    "no torque reversal, F_min R / q_H": r"\bmin_force\s*\*[^\n]*/[^\n]*\bstroke\b",
    "K = d(force error)/dq": r"jacobian\([^\n]*force_error\(|jacobian\(\s*fe\s*,\s*q\w*\s*\)",
    "own 1e-9 tolerance on a limit": (
        rf"(<=|>=|<|>)[^\n]*\.({LIMIT_NAMES})\b[^\n]*1e-9"
        rf"|\.({LIMIT_NAMES})\b[^\n]*(<=|>=|<|>)[^\n]*1e-9"
    ),
    "a check dropped by its name": r"\bc\.name\s+not\s+in\s*\(",
}
_COMPILED = {name: re.compile(p) for name, p in PATTERNS.items()}

#: Restatements found in files other engineers own (reported in issue 16, not edited here): (file or
#: package folder, pattern) -> how many. A finding beyond these fails; fixing one passes (then lower
#: the count, so that it stays fixed).
REPORTED: dict = {}  # every restatement found in the first review is gone


def _reported(file: str, name: str):
    return next((key for key in REPORTED if key[1] == name and file.startswith(key[0])), None)


def code_text(source: str) -> str:
    """The source with comments and text (strings holding white space: docstrings, messages) blanked,
    line for line; literals without white space ("<=", "shear_stress") are kept, a sense or a key is code."""
    lines = source.splitlines(keepends=True)
    chars = [list(line) for line in lines]
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    except (tokenize.TokenError, IndentationError):
        return source
    for tok in tokens:
        if tok.type == tokenize.COMMENT or (tok.type == tokenize.STRING and re.search(r"\s", tok.string)):
            (r0, c0), (r1, c1) = tok.start, tok.end
            for r in range(r0, r1 + 1):
                row = chars[r - 1]
                lo = c0 if r == r0 else 0
                hi = c1 if r == r1 else len(row)
                for c in range(lo, min(hi, len(row))):
                    if row[c] != "\n":
                        row[c] = " "
    return "".join("".join(row) for row in chars)


def find_restatements(source: str) -> list:
    """[(line number, pattern name, line)] of every known restatement in a Python source."""
    out = []
    for number, line in enumerate(code_text(source).splitlines(), 1):
        for name, rx in _COMPILED.items():
            if rx.search(line):
                out.append((number, name, line.strip()))
    return out


def scanned_files() -> list:
    """The sources of synth/ outside synth/requirements.py and synth/model/."""
    return sorted(p for p in SYNTH.rglob("*.py") if p != SYNTH / "requirements.py" and SYNTH / "model" not in p.parents)


def scan() -> dict:
    """{(file relative to the repository, pattern): [(line, text)]}."""
    out: dict = {}
    for path in scanned_files():
        for number, name, line in find_restatements(path.read_text()):
            out.setdefault((path.relative_to(ROOT).as_posix(), name), []).append((number, line))
    return out


def test_no_known_restatement_outside_the_registry_and_the_model():
    assert len(scanned_files()) > 40
    counted: dict = {}
    new = []
    for (file, name), hits in scan().items():
        key = _reported(file, name)
        counted[key] = counted.get(key, 0) + len(hits)
        if key is None or counted[key] > REPORTED[key]:
            new += [f"{file}:{n}: {name}: {line}" for n, line in hits]
    assert not new, "\n".join(new)


def test_export_and_the_checks_restate_nothing():
    """The files of this change hold none, not even a reported one."""
    own = [p for p in scanned_files() if SYNTH / "manufacture" in p.parents or p == SYNTH / "checks.py"]
    assert len(own) >= 9
    for path in own:
        assert find_restatements(path.read_text()) == [], path


#: Lines of synth/manufacture before this change (git history), each planted into a copy of a file.
PLANTED = [
    (
        "tolerances.py",
        """
def in_spec(spec, m, adjusted):
    kmin = m["min_stiffness_window"]
    ok = (kmin >= spec.min_stiffness * (1 - 1e-9)) \\
        & (m["spring_force_min" + suffix] >= lo * spec.spring_max_load) \\
        & (m["shear_stress"] <= spec.allowable_shear_stress) \\
        & (m["T_prime"] <= spec.min_force * spec.reel_radius / spec.stroke)
    return ok
""",
        {
            "min_stiffness times a factor",
            "own 1e-9 tolerance on a limit",
            "load-window fraction times F_max",
            "shear stress compared with tau_P",
            "no torque reversal, F_min R / q_H",
        },
    ),
    (
        "tolerances.py",
        """
    out = {"shear_stress": torsion_bar.shear_stress(torsion_bar.peak_torque(spec.design_force * R, T, spec.stroke), d)}
""",
        {"Q_C = design_force * R"},
    ),
    (
        "tolerances.py",
        """
    kf = ca.Function("K", [qk, p], [ca.jacobian(lsm.force_error(dz, qk), qk)])
""",
        {"K = d(force error)/dq"},
    ),
    (
        "springs.py",
        """
        Check("spring_window_min", s.force_min, lo * spring.max_load, ">=", "N", "paper 2.2.6 step 6",
              f"spring load >= {lo:g} F_max over the stroke"),
""",
        {"load-window fraction times F_max"},
    ),
    (
        "sheet.py",
        """
    tau = torsion_bar.shear_stress(torsion_bar.peak_torque(req.design_force * env.reel_radius, design.T_prime,
                                                           req.stroke), design.d - _h9(design.d))
    return (Check("stock_bar_stress", tau, bar.allowable_shear_stress, "<=", "Pa", "Eq. 33",
                  "16 (Q_C + T' q_H) / (pi d^3) <= tau_P at the smallest diameter of the h9 stock bar"),)
""",
        {"Q_C = design_force * R", "shear stress compared with tau_P"},
    ),
    (
        "tolerances.py",
        """
            "acceptance": {"spring_load_window": [s.load_window[0] * s.spring_max_load,
                                                  s.load_window[1] * s.spring_max_load]},
""",
        {"load-window fraction times F_max"},
    ),
    (
        "__init__.py",
        """
    own = tuple(c for c in b.spring_checks if c.name not in ("spring_window_min", "spring_window_max"))
""",
        {"a check dropped by its name"},
    ),
]


@pytest.mark.parametrize("name, planted, expected", PLANTED, ids=[f"{p[0]}-{i}" for i, p in enumerate(PLANTED)])
def test_the_scanner_finds_a_planted_restatement(tmp_path, name, planted, expected):
    original = (SYNTH / "manufacture" / name).read_text()
    assert find_restatements(original) == []
    copy = tmp_path / name
    copy.write_text(original + "\n" + planted)
    found = find_restatements(copy.read_text())
    assert {n for _, n, _ in found} == expected, found
    first = len(original.splitlines()) + 2
    assert all(line >= first for line, _, _ in found)  # in the planted lines, nowhere else


def test_the_scanner_reads_code_not_text():
    text = 'def f():\n    """Q_C = design_force * R (Eq. 33)."""\n    return 1  # min_stiffness * 2\n'
    assert find_restatements(text) == []
    assert [n for _, n, _ in find_restatements("x = req.design_force * env.reel_radius\n")] == [
        "Q_C = design_force * R"
    ]


# -- one rule of "meets the limit" -------------------------------------------------------------------
@pytest.mark.parametrize("sense", ["<=", ">=", "|<=|", "=="])
def test_check_and_population_share_one_rule(sense):
    limit, tol_ = 2.0, 1e-3
    values = np.array([-3.0, -2.0005, -2.0, -1.0, 1.999, 1.9995, 2.0, 2.0005, 2.0015, 3.0, math.nan])
    shared = meets(sense, values, limit, tol_)
    assert shared.dtype == bool and shared.shape == values.shape
    one_by_one = [Check("x", float(v), limit, sense, "1", tolerance=tol_).passed for v in values]
    assert list(shared) == one_by_one
    assert not shared[-1]  # NaN fails


def test_requirement_passes_is_its_check(example):
    design = example.design
    values = evaluate_population(example, design)
    for check in evaluate_checks(example, design):
        r = DEFAULT[check.name]
        assert r.passes(example, values[check.name])[0] == check.passed, check.name


def test_population_values_equal_the_dense_check(example):
    """One design as a population of one gives the dense check's value of every requirement."""
    d = example.design
    designs = [d, d.replace(l_st=d.l_st + 1e-3), d.replace(phi=0.05)]
    values = evaluate_population(example, designs, 401)
    for j, design in enumerate(designs):
        for check in evaluate_checks(example, design, 401):
            assert values[check.name][j] == pytest.approx(check.value, rel=1e-12, abs=1e-12), check.name
    # and limits do not enter: a requirement not asked for still has its values
    assert "max_force_error" not in {c.name for c in evaluate_checks(example, d)}
    assert abs(values["max_force_error"][0]) == pytest.approx(
        float(
            np.max(
                np.abs(
                    lsm.curves(d, np.linspace(-example.requirements.stroke, example.requirements.stroke, 401))[
                        "force_error"
                    ]
                )
            )
        )
    )


def test_a_limit_of_another_registry_shares_the_compiled_function(example):
    from synth.manufacture.springs import export_registry
    from synth.requirements import _values_function

    wire = SPRING_WIRES["EN10270-1-SH"]
    a = export_registry(designed_spring(wire, 4.5e-3, 30.9e-3, 7.5, 0.1))
    b = export_registry(designed_spring(wire, 4.5e-3, 30.9e-3, 8.5, 0.1))
    assert a["least_working_length"].limit(example) != b["least_working_length"].limit(example)
    assert _values_function(a, "stroke")[0] is _values_function(b, "stroke")[0]


def test_design_torque_is_written_once(example):
    from synth.requirements import Context, design_torque

    req, env = example.requirements, example.envelope
    assert design_torque(example) == lsm.design_torque(req.design_force, env.reel_radius) == pytest.approx(100.0)
    assert Context.of(example).Q_C == design_torque(example)


# -- behavioural: the Monte Carlo acceptance, sample by sample ----------------------------------------
@pytest.fixture(scope="module")
def mixed():
    """The example LSM with a designed spring, a bar of 9.42 mm at the stress limit within its h9 band, the
    installed length just above the stiffness bound and a force-error acceptance limit of 44.5 N: the
    samples pass and fail the stability, force-error and stress requirements in both populations."""
    p = without_loop(synth.load(PROBLEMS / "liu2018_example.toml"))  # the loop's window would fail every adjusted one
    spring = designed_spring(SPRING_WIRES["EN10270-1-SH"], 4.5e-3, 30.9e-3, 7.5, p.design.l0)
    G = p.torsion_bar.shear_modulus
    d = 9.42e-3
    design = p.design.replace(k=spring.rate, d=d, L_tor=torsion_bar.length_for_rate(G, d, p.design.T_prime))
    window = np.linspace(-p.requirements.control_window, p.requirements.control_window, 21)
    design = design.replace(
        l_st=lsm.installed_length_for_stiffness(design, window, p.requirements.min_stiffness) + 0.08e-3
    )
    p = p.replace(tolerances=dataclasses.replace(p.tolerances, max_force_error=44.5))
    spec = tol.spec_for(p, design, spring)
    x = tol.sample_deviations(spec, 50, seed=11)
    metrics, built, adjusted = tol.evaluate_samples(design, spec, x)
    return spec, design, x, metrics, {"as_built": built, "adjusted": adjusted}


def _sample(spec, design: Design, dev: dict, l_st_change=0.0, q_st_change=0.0):
    """The problem and the design of one sample, built from its deviations (not by the analysis)."""
    bar = spec.problem.torsion_bar
    G = bar.shear_modulus + dev["G"]
    d, L = design.d + dev["d"], design.L_tor + dev["L_tor"]
    problem = spec.problem.replace(torsion_bar=dataclasses.replace(bar, shear_modulus=G))
    sample = Design(
        T_prime=G * math.pi * d**4 / (32 * L),
        q_st=design.q_st + q_st_change,
        k=design.k + dev["k"],
        l0=design.l0 + dev["l0"],
        l_st=design.l_st + dev["l_st"] + l_st_change,
        e=design.e + dev["e"],
        r=design.r + dev["r"],
        d=d,
        L_tor=L,
        phi=design.phi + dev["phi"],
        n_springs=design.n_springs,
        R=design.R,
    )
    return problem, sample


def _evaluated(problem, design, registry) -> dict:
    """{requirement: passed} by synth.evaluate on the analysis's angles: 0..q_H in 31 steps is the half of a
    61-point grid over the stroke, 0..window in 11 the half of a 21-point one (the other half mirrors it)."""
    stroke = synth.evaluate(problem, design, points=2 * tol.STROKE_POINTS - 1, registry=registry)
    window = synth.evaluate(problem, design, points=2 * tol.WINDOW_POINTS - 1, registry=registry)
    return {c.name: c.passed for c in stroke.checks if c.where != "window"} | {
        c.name: c.passed for c in window.checks if c.where == "window"
    }


@pytest.mark.parametrize("population", ["as_built", "adjusted"])
def test_monte_carlo_acceptance_equals_evaluate_sample_by_sample(mixed, population):
    spec, design, x, metrics, values = mixed
    adjusted = population == "adjusted"
    aside = tol.set_aside(spec.registry, adjusted)
    assert "e_max" in aside and "spring_energy_cap" in aside and ("required_force" in aside) != adjusted
    registry = Registry(tuple(r for r in spec.registry if r.name not in aside))
    accepted = tol.in_spec(spec, values[population], adjusted)
    per_requirement = tol.acceptance(spec, values[population], adjusted)
    assert len(accepted) == 50 and 0 < accepted.sum() < 50  # not vacuous: some pass, some fail
    mixed_names = {n for n, ok in per_requirement.items() if 0 < ok.sum() < 50}
    assert len(mixed_names) >= 2, per_requirement
    for j in range(x.shape[1]):
        dev = dict(zip(TOLERANCED, x[:, j], strict=True))
        changes = (
            {"l_st_change": metrics["l_st_adjustment"][j] - dev["l_st"], "q_st_change": metrics["q_st_adjustment"][j]}
            if adjusted
            else {}
        )
        problem, sample = _sample(spec, design, dev, **changes)
        passed = _evaluated(problem, sample, registry)
        assert set(passed) == set(per_requirement), j
        for name, ok in per_requirement.items():
            assert bool(ok[j]) == passed[name], (j, name)
        assert bool(accepted[j]) == all(passed.values()), j
