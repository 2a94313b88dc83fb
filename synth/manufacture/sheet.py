"""The parameter sheet as one JSON-able dict (the contract of ``synth export``), all SI.

Beside a header (``sheet``) and the sheet's own sections it holds the problem-file sections with
``[design]`` = the buildable design, ``[springs]`` = the chosen spring's F_max and compression limit and
the sheet keys inside ``torsion_bar``: ``synth evaluate sheet.json`` reproduces its metrics.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime
import hashlib
import math
from pathlib import Path

import numpy as np

from synth import materials
from synth.manufacture.fatigue import NOT_CHECKED
from synth.manufacture.hinges import hinge_table
from synth.manufacture.springs import sheet_keys as spring_keys
from synth.manufacture.stock import BAR_SOURCE, iso286_it
from synth.model import lsm, torsion_bar
from synth.model.design import GROUP_PARAMETERS, split_parameter
from synth.problem.loader import read_file
from synth.problem.serialise import section_table
from synth.report import fmt
from synth.requirements import DEFAULT, Registry, design_torque, evaluate_checks, evaluate_population

#: What each acceptance criterion of a tolerance sample means, in words (the registry's note otherwise).
CRITERIA = {
    "least_working_length": "coil bind: the shortest installed length over the stroke below the spring's L_n",
    "positive_stiffness": "K_ACFS(0) <= 0: unstable at the working point",
    "stability": "K_ACFS below requirements.min_stiffness over the control window",
    "spring_load_min": "a spring load below the load window",
    "spring_load_max": "a spring load above the load window",
    "max_force_error": "the force error above its acceptance limit",
    "shear_stress": "the torsion-bar stress above tau_P",
    "required_force": "the force setting missed",
    "no_torque_reversal": "torque reversal over the stroke at the smallest setting",
}
#: The rule of the export's exit code (the sheet's ``verdict``).
VERDICT_RULE = (
    "pass (exit 0) only when every nominal check passes, the closed loop verifies (where the problem has "
    "[dynamics]) and at least [tolerances] yield_min of the tolerance samples are in spec after the adjustment "
    "of q_st and l_st, and stay in spec through the springs' relaxation until the next re-adjustment (with a "
    "[duty]); otherwise exit 1, naming the most failed criterion; and, the given design kept (not --redesign), "
    "only when the design given passes its own checks (GIVEN_RULE)"
)
#: What the export says of the design it is given (the verdict's ``given_failures``; the springs' and the cam's).
GIVEN_RULE = (
    "the design given is checked as synth evaluate checks its file (its problem's requirements, the epsilon caps of "
    "[objective] included); each failing check is named (given_failures, one line each in the report) and, the "
    "design kept as given (the default, not --redesign, which re-optimises it), fails the export (exit 1) even "
    "where the realised unit passes: the sheet still states what was realised"
)


def given_failing(verdict: dict) -> list:
    """(name, line) of each check the design given fails that fails the export (``verdict`` of
    :func:`given_verdict`; [] when it passes, or does not bind: --redesign)."""
    if not verdict.get("given_binding", True):
        return []
    return list(zip(verdict.get("given_failures", []), verdict.get("given_reasons", []), strict=True))


def given_verdict(verdict: dict, failures, binding: bool = True, text=None) -> dict:
    """``verdict`` (of :func:`export_verdict`, or a cam's) with what the design given fails (:data:`GIVEN_RULE`):
    ``given_passed``, ``given_failures`` (the failing checks' names), ``given_reasons`` (one line each; first in
    ``reasons`` too where ``binding``), ``given_binding`` and ``given_rule``; not ``passed`` when the design given
    fails and ``binding`` (the design kept as given). ``failures``: the given design's checks (those failing
    count); ``text``: a check in words (default :meth:`~synth.checks.Check.describe`)."""
    failures = [c for c in failures if not c.passed]
    describe = text or (lambda c: c.describe())
    lines = [f"the design given fails {describe(c)}" for c in failures]
    return {
        **verdict,
        "passed": bool(verdict["passed"] and not (binding and failures)),
        "given_passed": not failures,
        "given_failures": [c.name for c in failures],
        "given_reasons": lines,
        "given_binding": bool(binding),
        "given_rule": GIVEN_RULE,
        "reasons": (lines if binding else []) + list(verdict.get("reasons", [])),
    }


def criterion(name: str) -> str:
    """``name (what it means)`` of an acceptance criterion (of a spring group's, ``spring_load_min_2``, for the
    group)."""
    if name in CRITERIA:
        return f"{name} ({CRITERIA[name]})"
    base, group = split_parameter(name)
    if group is not None and base in CRITERIA:
        return f"{name} ({CRITERIA[base]}, spring group {group})"
    return name


def export_verdict(checks, tolerance, verdict, yield_min: float) -> dict:
    """The export's verdict (the sheet's ``verdict``, SI): the nominal checks, the closed loop, the yield after
    the adjustment against ``yield_min``, each criterion's failure share after it (the worst first) and the
    reasons of a failure, one line each (:data:`VERDICT_RULE`)."""
    failed = [c for c in checks if not c.passed]
    shares = [{"name": k, "share": v} for k, v in tolerance.failures.get("adjusted", {}).items() if v > 0]
    built = [{"name": k, "share": v} for k, v in tolerance.failures.get("as_built", {}).items() if v > 0]
    life = tolerance.yield_life if getattr(tolerance, "yield_life", None) is not None else tolerance.yield_adjusted
    adjuster = (getattr(tolerance, "life", None) or {}).get("adjuster_range")
    if adjuster is not None:  # the builds whose settings lie beyond the stated adjuster range cannot be made
        life = min(life, adjuster["yield"])
    relaxed = [{"name": k, "share": v} for k, v in tolerance.failures.get("relaxed", {}).items() if v > 0]
    named = shares  # the criterion named: the relaxed samples' where the relaxation fails more than the adjustment
    if life < tolerance.yield_adjusted and relaxed and (not shares or relaxed[0]["share"] > shares[0]["share"]):
        named = relaxed
    worst = named[0]["name"] if named else None
    yield_ok = bool(life >= yield_min)
    loop_ok = None if verdict is None else bool(verdict.passed)
    reasons = []
    if not yield_ok:
        where = (
            "after adjustment"
            if life == tolerance.yield_adjusted
            else "over the life (adjusted within the stated adjuster range, then relaxed)"
        )
        reasons.append(
            f"in spec {where} {life:.1%} < yield_min {yield_min:.1%}: most failed "
            f"{criterion(worst)} in {named[0]['share']:.1%} of the samples"
            + ("" if named is shares else " after the relaxation")
            + "".join(f", {f['name']} {f['share']:.1%}" for f in named[1:4])
            if worst
            else f"in spec {where} {life:.1%} < yield_min {yield_min:.1%}"
        )
    reasons += [c.describe() for c in failed]
    if loop_ok is False:
        reasons += [f"verify: {c.where + ': ' if c.where else ''}{c.describe()}" for c in verdict.failures]
    return {
        "passed": bool(not failed and yield_ok and loop_ok is not False),
        "rule": VERDICT_RULE,
        "nominal_checks_passed": not failed,
        "failed_checks": [c.name for c in failed],
        "verification_passed": loop_ok,
        "yield_as_built": tolerance.yield_as_built,
        "yield_adjusted": tolerance.yield_adjusted,
        "yield_life": life,
        "yield_min": yield_min,
        "yield_passed": yield_ok,
        "worst_criterion": worst,
        "failure_shares_adjusted": shares,
        "failure_shares_as_built": built,
        "failure_shares_relaxed": relaxed,
        "reasons": reasons,
    }


#: Heat-treatment and handling notes by torsion-bar material.
HEAT_TREATMENT = {
    "51CrV4-preset": "51CrV4 (EN 10089) hardened and tempered, shot-peened, then pre-set (scragged) in the working "
    "direction; load in the pre-set direction only (no torque reversal holds it) (check)",
    "51CrV4": "51CrV4 (EN 10089) hardened and tempered, shot-peened; not pre-set (check)",
    "liu2018": "the paper does not name the bar's material: G = 75.4 GPa and tau_P = 845 MPa are the values its "
    "example implies; choose a spring steel (e.g. 51CrV4, hardened and tempered, pre-set) that meets "
    "them and confirm G by test (check)",
}


def sha256(path) -> str | None:
    p = Path(path)
    return hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else None


def file_content(problem) -> dict:
    """The problem file's tables as read (``Problem.to_dict()`` where the API has it)."""
    if hasattr(problem, "to_dict"):
        return copy.deepcopy(problem.to_dict())

    return copy.deepcopy(read_file(problem.path))


def spring_section(spring, service) -> dict:
    """The ``spring`` section: the datasheet of one spring, SI."""
    m = spring.material
    return {
        "origin": spring.origin,
        "part": spring.part,
        "supplier": spring.supplier,
        "material": m.name,
        "wire_diameter": spring.wire_diameter,
        "mean_diameter": spring.mean_diameter,
        "outer_diameter": spring.outer_diameter,
        "inner_diameter": spring.inner_diameter,
        "active_coils": spring.active_coils,
        "total_coils": spring.total_coils,
        "ends": "closed and ground",
        "shear_modulus": m.shear_modulus,
        "youngs_modulus": m.youngs_modulus,
        "density": m.density,
        "rate": spring.rate,
        "target_rate": spring.target_rate,
        "rate_rounding": spring.rate_rounding,
        "free_length": spring.free_length,
        "solid_length": spring.solid_length,
        "gap_sum": spring.gap_sum,
        "least_working_length": spring.least_working_length,
        "pitch": spring.pitch,
        "index": spring.index,
        "installed_length_min": service.length_min,
        "installed_length_max": service.length_max,
        "working_load_min": service.force_min,
        "max_working_load": service.force_max,
        "max_load": spring.max_load,
        "tensile_strength": spring.tensile_strength,
        "allowable_stress": spring.allowable_stress,
        "shear_stress_max": service.shear_stress_max,
        "corrected_stress_max": service.corrected_stress_max,
        "stress_correction_factor": spring.stress_correction_factor,
        "buckling_deflection": None if math.isinf(spring.buckling_deflection) else spring.buckling_deflection,
        "deflection_max": service.deflection_max,
        "surge_frequency": spring.surge_frequency,
        "solid_stress": spring.solid_stress,
        "block_safe": spring.block_safe,
        "mass": spring.mass,
        "rate_tolerance": spring.rate_tolerance,
        "free_length_tolerance": spring.free_length_tolerance,
    }


def tolerance_sources(tolerances, spring) -> dict:
    """Where the spring's rate and free-length bands of the tolerance analysis come from: the problem's
    ``[tolerances]``, the catalogue, or (none given) the default: the drawing's rate tolerance of a spring made to
    drawing (EN 15800 has no rate tolerance), whose free length is a reference dimension (EN 15800 tolerates its
    force at the installed length, ``preload_tolerance_source``); a stock spring's EN 15800 free-length tolerance
    and the usual stock rate tolerance."""
    by_length = "l0" in tolerances.bands or (spring.origin == "catalogue" and "preload" not in tolerances.bands)
    out = {}
    for key, name, value in (
        ("rate_tolerance_source", "k", spring.rate_tolerance),
        ("free_length_tolerance_source", "l0", spring.free_length_tolerance),
    ):
        if name in tolerances.bands:
            out[key] = f"problem file [tolerances] {name}"
        elif value is not None:
            out[key] = "catalogue"
        elif name == "k":
            out[key] = "stock default (+-10 %)" if spring.origin == "catalogue" else "drawing requirement (+-5 %)"
        elif by_length:
            out[key] = f"EN 15800 default (grade {tolerances.grade})"
        else:
            out[key] = "reference dimension (EN 15800: the force at l_st is toleranced)"
    if not by_length:
        out["preload_tolerance_source"] = (
            "problem file [tolerances] preload"
            if "preload" in tolerances.bands
            else f"EN 15800 default (grade {tolerances.grade}): A_F at the installed length"
        )
    return out


def torsion_bar_section(problem, design) -> dict:
    """The sheet keys of ``torsion_bar`` (beside the problem-file keys), SI."""

    bar = problem.torsion_bar
    tau = float(evaluate_population(problem, design, registry=Registry((DEFAULT["shear_stress"],)))["shear_stress"][0])
    return {
        "diameter": design.d,
        "length": design.L_tor,
        "rate": design.T_prime,
        "rate_from_geometry": torsion_bar.rate_from_geometry(bar.shear_modulus, design.d, design.L_tor),
        "polar_moment": math.pi * design.d**4 / 32,
        "section_modulus": math.pi * design.d**3 / 16,
        "max_shear_stress": tau,
        "max_torque": torsion_bar.peak_torque(design_torque(problem), design.T_prime, problem.requirements.stroke),
        "diameter_tolerance": [-iso286_it(design.d, 9), 0.0],
        "stock": BAR_SOURCE,
        "heat_treatment": HEAT_TREATMENT.get(bar.material or "", "per the material's datasheet (check)"),
        "note": "L_tor is the effective length between the clamps; DIN 2091 corrects the shank for the heads",
    }


def adjustment_rows(problem, design, count: int = 6) -> list:
    """Pre-twist q_st for force settings min_force .. design_force (Eq. 40), and the sling travel R q_st."""
    req, R = problem.requirements, design.R
    forces = np.linspace(req.min_force, req.design_force, count)
    if not np.any(np.isclose(forces, req.rated_force)):
        forces = np.sort(np.append(forces, req.rated_force))
    return [
        {
            "force": float(f),
            "q_st": float(lsm.pretwist_for_force(design, f)),
            "sling_travel": float(lsm.pretwist_for_force(design, f) * R),
        }
        for f in forces
    ]


def stiffness_rows(problem, design, evaluation, registry=DEFAULT) -> list:
    """Installed lengths l_st for several K_ACFS(0), K being affine in l_st (section 2.3.3), about the
    limit of the ``stability`` requirement. With more spring groups every group's l_st moves by the same amount
    (one adjustment): ``l_st`` is the first group's, ``l_st_groups`` every group's."""
    if design.more_groups:
        return _group_stiffness_rows(problem, design, evaluation, registry)
    k_now = float(lsm.stiffness(design, 0.0))
    k_up = float(lsm.stiffness(design.replace(l_st=design.l_st + 1e-3), 0.0))
    slope = (k_up - k_now) / 1e-3
    kmin = float(registry["stability"].limit(problem))
    rows = []
    for k in sorted({0.0, kmin, 2 * kmin, 4 * kmin}):
        rows.append({"stiffness_at_zero": k, "l_st": design.l_st + (k - k_now) / slope})
    rows.append({"stiffness_at_zero": k_now, "l_st": design.l_st, "note": "as designed"})
    rows.append(
        {
            "stiffness_window_min": kmin,
            "l_st": evaluation.adjustment["l_st_for_min_stiffness"],
            "note": "least l_st with K_ACFS >= min_stiffness over the control window",
        }
    )
    return rows


def _group_stiffness_rows(problem, design, evaluation, registry) -> list:
    def shifted(h):
        return design.with_groups(dataclasses.replace(g, l_st=g.l_st + h) for g in design.groups)

    k_now = float(lsm.stiffness(design, 0.0))
    slope = (float(lsm.stiffness(shifted(1e-3), 0.0)) - k_now) / 1e-3
    kmin = float(registry["stability"].limit(problem))

    def row(shift, **more):
        lengths = [float(g.l_st + shift) for g in design.groups]
        return {**more, "l_st": lengths[0], "l_st_groups": lengths}

    rows = [row((k - k_now) / slope, stiffness_at_zero=k) for k in sorted({0.0, kmin, 2 * kmin, 4 * kmin})]
    rows.append(row(0.0, stiffness_at_zero=k_now, note="as designed"))
    shift = evaluation.adjustment["l_st_for_min_stiffness"] - design.l_st
    rows.append(
        row(
            shift,
            stiffness_window_min=kmin,
            note="least l_st with K_ACFS >= min_stiffness over the control window (every group's moved alike)",
        )
    )
    return rows


def materials_rows(problem, spring) -> list:
    bar = problem.torsion_bar
    w = spring.material
    return [
        {
            "part": "torsion bar",
            "name": bar.material or "problem file",
            "shear_modulus": bar.shear_modulus,
            "allowable_shear_stress": bar.allowable_shear_stress,
            "source": bar.source,
            "check": "(check)" in bar.source,
        },
        {
            "part": "compression springs",
            "name": w.name,
            "shear_modulus": w.shear_modulus,
            "youngs_modulus": w.youngs_modulus,
            "density": w.density,
            "tensile_strength": spring.tensile_strength,
            "allowable_stress": spring.allowable_stress,
            "source": w.source,
            "check": "(check)" in w.source,
        },
    ]


def parts_rows(problem, design, spring) -> list:
    """The parts list; a design of more than one spring group: ``spring`` is the spring of each group, one row
    of springs per group."""
    if design.more_groups:
        return _group_parts_rows(problem, design, tuple(spring))
    n = int(round(design.n_springs))
    groups = f"two axial groups of {n // 2}" if n % 2 == 0 else "one group"
    sp = (
        f"helical compression spring, {spring.material.name}, d {spring.wire_diameter * 1e3:g} mm, "
        f"D {spring.mean_diameter * 1e3:.1f} mm (D_e {spring.outer_diameter * 1e3:.1f} mm), n {spring.active_coils:g} "
        f"active / {spring.total_coils:g} total, L0 {spring.free_length * 1e3:.2f} mm, ends closed and ground"
    )
    if spring.origin == "catalogue":
        sp = f"stock spring {spring.part} ({spring.supplier}): " + sp
    return [
        {
            "item": 1,
            "part": "torsion bar",
            "quantity": 1,
            "description": f"solid round bar d {design.d * 1e3:g} mm h9, effective length {design.L_tor * 1e3:.2f} mm, "
            f"{problem.torsion_bar.material or 'material per the materials table'}",
        },
        {"item": 2, "part": "compression spring", "quantity": n, "description": sp + f"; {groups}"},
        {
            "item": 3,
            "part": "spring hinges",
            "quantity": 2 * n,
            "description": f"outer hinges at e = {design.e * 1e3:.3f} mm, inner at r = {design.r * 1e3:.3f} mm "
            f"(angles in the hinge table)" + _bearing_text(problem),
        },
    ] + (
        []
        if problem.hinges is not None and problem.hinges.guide != "rod"
        else [
            {
                "item": 4,
                "part": "guide rods",
                "quantity": n,
                "description": "one per spring, with a sliding bearing (paper section 2.3.4)",
            }
        ]
    )


def _spring_text(spring) -> str:
    sp = (
        f"helical compression spring, {spring.material.name}, d {spring.wire_diameter * 1e3:g} mm, "
        f"D {spring.mean_diameter * 1e3:.1f} mm (D_e {spring.outer_diameter * 1e3:.1f} mm), n {spring.active_coils:g} "
        f"active / {spring.total_coils:g} total, L0 {spring.free_length * 1e3:.2f} mm, ends closed and ground"
    )
    return f"stock spring {spring.part} ({spring.supplier}): " + sp if spring.origin == "catalogue" else sp


def _group_parts_rows(problem, design, springs) -> list:
    total = int(round(float(design.spring_count)))
    rows = [
        {
            "item": 1,
            "part": "torsion bar",
            "quantity": 1,
            "description": f"solid round bar d {design.d * 1e3:g} mm h9, effective length {design.L_tor * 1e3:.2f} mm, "
            f"{problem.torsion_bar.material or 'material per the materials table'}",
        }
    ]
    for g, (grp, sp) in enumerate(zip(design.groups, springs, strict=True), start=1):
        n = int(round(float(grp.count)))
        halves = f"{n // 2} in each plane (+phi_{g}, -phi_{g})" if n % 2 == 0 else "all in plane A"
        rows.append(
            {
                "item": len(rows) + 1,
                "part": f"compression spring, group {g}",
                "quantity": n,
                "description": _spring_text(sp) + f"; group {g}: {halves}",
                "group": g,
            }
        )
    radii = "; ".join(
        f"group {g}: outer at e_{g} = {grp.e * 1e3:.3f} mm, inner at r_{g} = {grp.r * 1e3:.3f} mm"
        for g, grp in enumerate(design.groups, start=1)
    )
    rows.append(
        {
            "item": len(rows) + 1,
            "part": "spring hinges",
            "quantity": 2 * total,
            "description": f"{radii} (angles in the hinge table)" + _bearing_text(problem),
        }
    )
    if problem.hinges is None or problem.hinges.guide == "rod":
        rows.append(
            {
                "item": len(rows) + 1,
                "part": "guide rods",
                "quantity": total,
                "description": "one per spring, with a sliding bearing (paper section 2.3.4)",
            }
        )
    return rows


def _bearing_text(problem) -> str:
    """The hinges' bearings for the parts list ("" without [hinges])."""
    f = materials.hinge_friction_of(problem)
    if f is None:
        return ""
    return f"; {f.bearing} bearings on {f.pin_diameter * 1e3:g} mm pins ([hinges])"


def hinge_bearings(problem, evaluation) -> dict:
    """The bearings of the springs' pins ([hinges], as the problem file writes them) and the friction
    figures of the built unit (``friction``: pin diameter, mu, sources, the hysteresis and the built force
    error, N); a problem without [hinges] states that the sheet assumes ideal hinges."""
    friction = materials.hinge_friction_of(problem)
    if friction is None:
        return {
            "friction": {
                "bearing": None,
                "note": "no [hinges]: the force law assumes frictionless hinges; name the bearings (synth "
                "[hinges] bearing) to see the built unit's hysteresis",
            }
        }
    m = evaluation.metrics
    return {
        **section_table(problem.hinges, "hinges"),
        "friction": {
            **friction.to_json(),
            "source": problem.hinges.source,
            "hysteresis_max": m["hysteresis_max"],
            "max_force_error": m["max_force_error"],
            "max_force_error_built": m["max_force_error_built"],
            "max_force_error_built_window": m["max_force_error_built_window"],
            "note": "H = friction torque of the pins (and guides) / R by virtual work; the sling force of the built "
            "unit lies in F_LSM +- H, the sign by the direction of motion",
        },
    }


def curve_section(evaluation, points: int = 121) -> dict:
    """The evaluation's curves at ``points`` angles, with the load of the stronger spring half beside
    the weaker one's (``spring_force``), SI."""
    c = evaluation.curve
    idx = np.unique(np.linspace(0, len(c["q"]) - 1, points).round().astype(int))
    out = {
        k: [float(x) for x in np.asarray(c[k])[idx]] for k in ("q", "force", "force_error", "stiffness", "spring_force")
    }
    both = lsm.curves(evaluation.design, np.asarray(out["q"]))
    out["spring_force_max"] = [float(x) for x in np.maximum(both["spring_force_plus"], both["spring_force_minus"])]
    if evaluation.design.more_groups:  # each group's weaker and stronger half (the flat keys: the first group's)
        groups: list = []
        for g in range(1, evaluation.design.n_groups + 1):
            plus, minus = both[f"spring_force_plus_{g}"], both[f"spring_force_minus_{g}"]
            groups.append(
                {
                    "group": g,
                    "spring_force": [float(x) for x in np.minimum(plus, minus)],
                    "spring_force_max": [float(x) for x in np.maximum(plus, minus)],
                }
            )
        return {**out, "groups": groups}
    return out


def loss_section(ev, ev_opt) -> dict:
    keys = (
        "max_force_error",
        "max_force_error_window",
        "stiffness_at_zero",
        "min_stiffness_window",
        "spring_energy_max",
        "energy_ratio",
        "max_shear_stress",
    )
    return {
        k: {"optimum": ev_opt.metrics[k], "buildable": ev.metrics[k], "change": ev.metrics[k] - ev_opt.metrics[k]}
        for k in keys
    }


def make_sheet(
    problem,
    build,
    evaluation,
    optimum_evaluation,
    spring_service,
    checks,
    tolerance,
    verdict,
    source_file,
    version: str,
    now: datetime.datetime | None = None,
    geometry=None,
    fatigue=None,
    extra_notes=(),
) -> dict:
    """The whole sheet (see the module docstring); ``geometry``: the spring assemblies'
    :class:`~synth.manufacture.hinges.BuiltGeometry` (the ``hinges`` keys ``seats`` and ``geometry``)."""

    design, spring = build.design, build.spring
    data = file_content(problem)
    data.pop("solution", None)
    if geometry is not None and problem.dynamics is not None:  # J1, J2 with the spring assemblies' inertia
        data["dynamics"] = problem.replace(dynamics=geometry.dynamics(problem.dynamics)).to_dict()["dynamics"]
    now = now or datetime.datetime.now(datetime.UTC)
    src = Path(source_file)
    sheet = {
        "kind": "synth parameter sheet",
        "problem": problem.name,
        "title": problem.title,
        "date": now.isoformat(timespec="seconds"),
        "tool": "synth",
        "tool_version": version,
        "problem_file": str(src.resolve()),
        "problem_sha256": sha256(src),
        "units": "SI: m, rad, N, N/m, N*m/rad, N/rad, Pa, J, kg, Hz (the Markdown, PDF and XLSX sheets: mm, deg, "
        "N, N/mm, N*m/deg, N/deg, MPa; the XLSX Values worksheet and the CSV value_si column SI)",
    }
    prior = file_content(problem).get("solution", {})
    if isinstance(prior, dict) and prior.get("source"):
        sheet["source_problem_file"] = prior["source"]
        sheet["source_problem_sha256"] = sha256(prior["source"])
    dd = design.to_dict()
    multi = bool(design.more_groups)
    if multi:  # every group's own keys (e_1, e_2, ..): the [design] of a problem file of the groups
        data["design"] = {k: dd[k] for k in ("T_prime", "q_st", "d", "L_tor")}
        for base in GROUP_PARAMETERS:
            for g, grp in enumerate(design.groups, start=1):
                data["design"][f"{base}_{g}"] = float(getattr(grp, base))
    else:
        data["design"] = {k: dd[k] for k in ("T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi")}
    springs = dict(data.get("springs", {}))
    springs.update(
        {
            "count": int(round(float(design.spring_count))),
            "max_load": build.problem.springs.max_load if multi else spring.max_load,
            "max_compression": build.problem.springs.max_compression,
        }
    )
    if multi:  # each group's own spring: its F_max and compression limit (and its load window where its own)
        spr = build.problem.springs
        for g, (load, window, compression) in enumerate(spr.group_limits or (), start=1):
            springs.update({f"max_load_{g}": load, f"max_compression_{g}": compression})
            if tuple(window) != tuple(spr.load_window):
                springs[f"load_window_{g}"] = list(window)
    data["springs"] = springs
    variables = dict(data.get("variables", {}))
    if multi:  # the parts fix each group's k, l0, e, r (given per group); d the bar's
        fixed = ("k", "l0", "e", "r")
        variables = {k: v for k, v in variables.items() if split_parameter(k)[0] not in fixed}
        for base in fixed:
            for g, grp in enumerate(design.groups, start=1):
                variables[f"{base}_{g}"] = float(getattr(grp, base))
        variables["d"] = dd["d"]
    else:
        for k in ("k", "l0", "d", "e", "r"):
            variables[k] = dd[k]
    data["variables"] = variables
    obj = dict(data.get("objective", {}))
    for cap in ("spring_energy_max", "force_error_max"):  # a design kept as given is checked without them
        value = getattr(build.problem.objective, cap)
        if value is None:
            obj.pop(cap, None)
        else:
            obj[cap] = value
    data["objective"] = obj
    bar = problem.torsion_bar
    tb = {"material": bar.material} if bar.material else {}
    tb.update(
        {"shear_modulus": bar.shear_modulus, "allowable_shear_stress": bar.allowable_shear_stress, "source": bar.source}
    )
    tb.update(torsion_bar_section(problem, design))
    data["torsion_bar"] = tb
    tol = problem.tolerances
    given_bands = {k: v for k, v in (data.get("tolerances") or {}).items() if k in tol.bands} if multi else {}
    # the drawn bands (l0 a reference dimension: not given); with more spring groups the bar's, and the bands the
    # problem gave for every group as it wrote them (each group's defaults are its own parts')
    data["tolerances"] = {**given_bands, **tolerance.spec.problem_bands()}
    data["tolerances"].update(
        {"distribution": tol.distribution, "samples": tol.samples, "seed": tol.seed, "grade": tol.grade}
    )
    if tol.max_force_error is not None:
        data["tolerances"]["max_force_error"] = tol.max_force_error
    data["tolerances"]["yield_min"] = tol.yield_min
    data["tolerances"]["assembly"] = tol.assembly
    if tol.relaxation is not None:
        data["tolerances"]["relaxation"] = tol.relaxation
    data["sheet"] = sheet
    group_springs = build.group_springs
    services = tuple(spring_service) if multi else (spring_service,)
    sections = []
    for sp, sv in zip(group_springs, services, strict=True):
        section = spring_section(sp, sv)
        section.update(tolerance_sources(tol, sp))
        section.update(spring_keys(sp, problem))  # L_c at d_max, the S_a applied, scopes, block rule
        sections.append(section)
    data["spring"] = dict(sections[0])
    if multi:  # one spring specification per group (the flat keys: the first group's, as [design]'s k, l0)
        data["spring"]["groups"] = [
            {"group": g, "count": int(round(float(grp.count))), **section}
            for g, (grp, section) in enumerate(zip(design.groups, sections, strict=True), start=1)
        ]
    data["fatigue"] = fatigue.to_json() if fatigue is not None else {"checked": False, "note": NOT_CHECKED}
    data["adjustment"] = adjustment_rows(problem, design)
    data["stiffness_adjustment"] = stiffness_rows(problem, design, evaluation)
    data["hinges"] = {
        "e": design.e,
        "r": design.r,
        "phi": design.phi,
        "layout": "group A: inner hinge at +phi from its outer hinge; group B: at -phi; springs equally spaced "
        "in each group; angles at q = 0 from the first outer hinge, positive with q"
        if not multi
        else "spring groups 1.."
        + str(design.n_groups)
        + ", each with its own e_g, r_g, phi_g (e, r, phi: group 1's): plane A holds every group's half with the "
        "inner hinge at +phi_g from its outer hinge, plane B the half at -phi_g; each group's springs equally spaced "
        "in a plane, the groups interleaved (synth.model.layout); angles at q = 0 from the first outer hinge, "
        "positive with q",
        "positions": hinge_table(design),
    }
    if geometry is not None:  # the seats, the seat swing, the clearance, the envelope, the assemblies' inertia
        data["hinges"].update(geometry.sheet(problem.dynamics))
    data["hinges"].update(hinge_bearings(problem, evaluation))
    data["parts"] = parts_rows(problem, design, group_springs if multi else spring)
    data["materials"] = materials_rows(problem, spring)
    if multi:  # the wire of every group (a catalogue's springs may differ)
        seen = {spring.material.name}
        for sp in group_springs[1:]:
            if sp.material.name not in seen:
                seen.add(sp.material.name)
                data["materials"].append(materials_rows(problem, sp)[1])
    data["performance"] = {
        "metrics": dict(evaluation.metrics),
        "adjustment": dict(evaluation.adjustment),
        "passed": all(c.passed for c in checks),
        "curve": curve_section(evaluation),
        "optimum_curve": curve_section(optimum_evaluation),
        "loss_against_optimum": loss_section(evaluation, optimum_evaluation),
    }
    data["checks"] = [c.to_json() for c in checks]
    data["tolerance_analysis"] = tolerance.to_json()
    data["spring_selection"] = [{"rank": i + 1, **c.to_json()} for i, c in enumerate(build.candidates)]
    data["realisation"] = {
        "mode": build.mode,
        "meaning": (
            "the given design realised with stock parts, only l_st and q_st re-adjusted"
            if build.mode == "keep"
            else "the LSM re-optimised around a stock torsion bar and a stock spring (--redesign)"
        ),
        "changes": [c.to_json() for c in build.changes],
        "ranking": build.rule,
    }
    data["verdict"] = given_verdict(
        export_verdict(checks, tolerance, verdict, tol.yield_min),
        optimum_evaluation.checks,  # the design given as synth evaluate checks it
        binding=build.mode == "keep",
    )
    data["optimum"] = {
        "design": optimum_evaluation.design.to_dict(),
        "metrics": dict(optimum_evaluation.metrics),
        "solver": prior if isinstance(prior, dict) else {},
    }
    data["verification_result"] = (
        None
        if verdict is None
        else {
            "passed": verdict.passed,
            "requirements": [r.to_json() for r in verdict.requirements],
            "bandwidth": verdict.bandwidth.to_json() if hasattr(verdict.bandwidth, "to_json") else None,
            "simulated": verdict.simulation is not None,
        }
    )
    notes = list(build.notes) + list(extra_notes)
    if multi:
        notes.append(
            "[springs] max_load_<g> and max_compression_<g> of this sheet are each group's spring's F_max and "
            "(L0 - L_n)/L0 (max_load and max_compression: group 1's); each group's load window and coil bind are "
            "checked against its own spring (spring_load_min_<g>, spring_load_max_<g>, least_working_length_<g>)"
        )
    if geometry is not None:
        notes += geometry.notes(problem.dynamics)
    if verdict is None:
        notes.append(
            "closed loop not verified: the problem has no [dynamics] or [plant] (add them, or run "
            "synth verify on the rig's own identified plant)"
        )
    optimum_limits = {c.name: c.limit for c in optimum_evaluation.checks}
    for c in evaluation.checks:
        before = optimum_limits.get(c.name)
        if before is not None and c.limit != before:
            notes.append(
                f"{c.name}: the buildable design is checked against {fmt(c.limit, c.unit, 6)} (the chosen "
                f"part's own value) instead of the problem's {fmt(before, c.unit, 6)}"
            )
    data["notes"] = notes
    return data


def stock_checks(problem, design, registry=DEFAULT) -> tuple:
    """Checks of the stock torsion bar (one :class:`~synth.checks.Check` each): the registry's
    ``shear_stress`` requirement (Eq. 33) at the smallest diameter of the h9 stock bar."""
    thinnest = design.replace(d=design.d - _h9(design.d))
    (check,) = evaluate_checks(problem, thinnest, registry=Registry((registry["shear_stress"],)))
    return (check.replace(name="stock_bar_stress", note=f"{check.note} at the smallest diameter of the h9 stock bar"),)


def _h9(d):

    return iso286_it(d, 9)
