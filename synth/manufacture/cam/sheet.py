"""The cam's parameter sheet (``sheet.json``, SI): what :func:`make_sheet` gathers of the realised cam, its
parts, its built units and its checks, and the verdict (:data:`VERDICT_RULE`)."""

from __future__ import annotations

import datetime
from pathlib import Path

import synth
from synth.manufacture.cam.common import column
from synth.manufacture.cam.dxf import LAYERS
from synth.manufacture.cam.envelope import FollowerAssembly
from synth.manufacture.cam.geometry import Outline
from synth.manufacture.cam.inertia import CamInertia
from synth.manufacture.cam.montecarlo import CamToleranceResult
from synth.manufacture.cam.spring import MAX_LOAD_RULE, RANK_RULE, Candidate, least_working_length, stress_max_load
from synth.manufacture.cam.tolerances import drawn_tolerances
from synth.manufacture.fatigue import FatigueResult
from synth.manufacture.sheet import HEAT_TREATMENT, export_verdict, file_content, materials_rows, sha256, spring_section
from synth.manufacture.springs import is_cyclic, sheet_keys
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from synth.problem.cam import CONTACT_MATERIALS, CamProblem
from synth.report import fmt

#: The rule of the export's exit code (the sheet's ``verdict``).
VERDICT_RULE = (
    "pass (exit 0) only when every check passes (the cam's requirements re-checked on the dense grids with the "
    "chosen follower spring's rate, preload and F_max, the spring's own checks (EN 13906-1) and, under a [duty], the "
    "follower springs' and the torsion bar's fatigue) and at least [tolerances] yield_min of the built units of the "
    "tolerance analysis are in spec after the adjustment of c0 and q_st, and stay in spec through the follower "
    "springs' relaxation until the next re-adjustment (with a [duty]), as the springs' export; otherwise exit 1, "
    "naming the failing checks and the most failed criterion"
)


def _contact_source(spec) -> str:
    source = spec.source
    return source if "(check)" in source else f"{source}; E and nu of {spec.material} (check)"


def make_sheet(
    problem: CamProblem,
    original: CamProblem,
    given: cam_model.CamDesign,
    best: Candidate,
    candidates: tuple,
    evaluation,
    given_evaluation,
    shape: Outline,
    checks: tuple,
    notes: list,
    now: datetime.datetime | None = None,
    inertia: CamInertia | None = None,
    fatigue: FatigueResult | None = None,
    tolerance: CamToleranceResult | None = None,
    assembly: FollowerAssembly | None = None,
) -> dict:
    """The cam's parameter sheet (JSON-able, SI): header, torsion bar, cam, outline, follower spring, the follower
    assembly's envelope (``follower_assembly``), parts,
    materials, the moving parts' inertia (``inertia``: with ``[dynamics]`` the J1 and J2 of the file and those
    used, the problem's own with them), performance against the given design, the parts' fatigue under ``[duty]``
    (``fatigue``), the drawn tolerances (``tolerances``) and their analysis (``tolerance_analysis``), checks,
    verdict (:data:`VERDICT_RULE`: with a tolerance analysis the springs' export's rule on its yield), notes."""
    design, spring, service = best.design, best.spring, best.service
    spec, req = problem.cam, problem.requirements
    now = now or datetime.datetime.now(datetime.UTC)
    src = Path(original.path)
    d = design.to_dict()
    material = CONTACT_MATERIALS[spec.material]
    cyclic = is_cyclic(problem.base)
    x0 = float(column(cam_model.compression(design, [0.0]))[0])  # at q = 0: the assembly position
    follower = {
        "count": spec.followers,
        **spring_section(spring, service),
        **sheet_keys(spring, problem.base),
        "least_working_length": least_working_length(spring, cyclic),
        "max_load_stress": stress_max_load(spring),
        "max_load_least_working_length": float(
            spring.rate * (spring.free_length - least_working_length(spring, cyclic))
        ),
        "max_load_rule": MAX_LOAD_RULE,
        "installed_length_base_circle": spring.free_length - float(design.follower_preload),
        "preload_force": spring.rate * float(design.follower_preload),
        "installed_length_at_zero": spring.free_length - x0,
        "force_at_zero": spring.rate * x0,
        "rate_tolerance_source": "drawing requirement (+-5 %): the preload is re-adjusted on assembly",
        "free_length_tolerance_source": "EN 15800 (the installed length is set on assembly)",
    }
    tb = problem.torsion_bar
    # the torsion bar's row of the materials, as the springs' sheet has it
    bar_material = next(m for m in materials_rows(problem, spring) if m["part"] == "torsion bar")
    shear = next((c for c in checks if c.name == "shear_stress"), None)
    failed = [c for c in checks if not c.passed]
    prior = file_content(original).get("solution", {})
    moving = None if inertia is None else inertia.to_json()
    if moving is not None and problem.dynamics is not None:
        file_dynamics = original.dynamics
        moving.update(
            J1_file=file_dynamics.J1,
            J2_file=file_dynamics.J2,
            J2_used=problem.dynamics.J2,
        )
    return {
        "kind": "synth parameter sheet",
        "mechanism": "cam",
        "sheet": {
            "problem": problem.name,
            "title": problem.title,
            "date": now.isoformat(timespec="seconds"),
            "tool": "synth",
            "tool_version": synth.__version__,
            "problem_file": str(src.resolve()),
            "problem_sha256": sha256(src),
            "source_problem_file": prior.get("source") if isinstance(prior, dict) else None,
            "units": "SI: m, rad, N, N/m, N*m/rad, N/rad, Pa, J, kg, Hz (sheet.md: mm, deg, N, N/mm, N*m/deg, N/deg, "
            "MPa; cam.dxf: mm)",
        },
        "design": {k: d[k] for k in ("T_prime", "q_st", "d", "L_tor", "R")},
        "torsion_bar": {
            "material": tb.material,
            "diameter": d["d"],
            "length": d["L_tor"],
            "rate": d["T_prime"],
            "shear_modulus": tb.shear_modulus,
            "allowable_shear_stress": tb.allowable_shear_stress,
            "max_shear_stress": None if shear is None else shear.value,
            "source": tb.source,
            "heat_treatment": HEAT_TREATMENT.get(tb.material or "", "per the material's datasheet (check)"),
            "note": "ground to the given diameter (a stock diameter would change T', which the profile cancels); "
            "L_tor is the effective length between the clamps",
        },
        "cam": {
            "followers": spec.followers,
            "base_radius": d["base_radius"],
            "roller_radius": d["roller_radius"],
            "roller_width": d["roller_width"],
            "follower_rate": d["follower_rate"],
            "follower_rate_given": float(given.follower_rate),
            "follower_preload": d["follower_preload"],
            "follower_preload_given": float(given.follower_preload),
            "stroke": float(req.stroke),
            "knots": {
                "angle": [float(u * req.stroke) for u in cam_model.knots(len(d["lift"]))],
                "lift": d["lift"],
            },
            "profile_given": given.lift if isinstance(given.lift, str) else "spline",
            "material": spec.material,
            "youngs_modulus": material["E"],
            "poisson_ratio": material["nu"],
            "contact_modulus": spec.contact_modulus,
            "contact_stress_max": spec.contact_stress_max,
            "contact_source": _contact_source(spec),
            "pressure_angle_max": spec.pressure_angle_max,
            "min_radius": spec.min_radius,
            "follower_max_load": spec.follower_max_load,
            "follower_load_window": list(spec.follower_load_window),
        },
        "outline": {
            "points_per_lobe": len(shape.lobes[0]["angle"]),
            "lobes": len(shape.lobes),
            "order": "counter-clockwise in the cam's frame: lobe 1 (centred on +x) from q = +q_H to -q_H, its end "
            "fillet, the dwell arc, lobe 2's start fillet, lobe 2, ...; at q = 0 follower k sits on lobe k's axis, at "
            "2 pi (k - 1) / N",
            "radius_min": shape.radius_min,
            "radius_max": shape.radius_max,
            "dwell_arcs": [dict(a) for a in shape.arcs],
            "fillets": [dict(f) for pair in shape.fillets for f in pair],
            "fillet_radius": shape.fillet_radius,
            "fillet_angle": shape.fillet_angle,
            "join_slope_change": shape.join_slope_change,
            "roller_clearance": shape.roller_clearance,
            "chord_deviation": shape.chord_deviation,
            "note": "after each lobe's last contact point the roller's own circle at the end stop (a concave fillet of "
            "radius r_r about the roller's centre there, on the follower's axis at the pitch radius R_b + r_r) down "
            "to the base circle R_b, then the dwell arc on the base circle to the next lobe's fillet: "
            "tangent-continuous at every join (join_slope_change); no roller cuts the outline over the stroke "
            "(roller_clearance: 0 at the contact); at the end stops the roller seats in its fillet",
            "files": {"drawing": "cam.dxf", "table": "cam_profile.csv"},
            "dxf_layers": {k: v[2] for k, v in LAYERS.items()},
            "dxf_units": "mm ($INSUNITS 4), DXF R2010",
        },
        "follower_spring": follower,
        "follower_assembly": None if assembly is None else assembly.to_json(),
        "inertia": moving,
        "spring_selection": [{"rank": i + 1, **c.to_json()} for i, c in enumerate(candidates)],
        "spring_ranking": RANK_RULE,
        "parts": [
            {
                "item": 1,
                "part": "cam",
                "quantity": 1,
                "description": f"{spec.followers}-lobe cam, {spec.material}, "
                f"outline cam.dxf, width at least the roller's {fmt(d['roller_width'], 'm')}",
            },
            {
                "item": 2,
                "part": "roller follower",
                "quantity": spec.followers,
                "description": f"roller "
                f"{fmt(2 * d['roller_radius'], 'm')} diameter x {fmt(d['roller_width'], 'm')}, {spec.material}, "
                "radially guided",
            },
            {
                "item": 3,
                "part": "follower spring",
                "quantity": spec.followers,
                "description": spring.label() + f", {spring.material.name}, ends closed and ground",
            },
            {
                "item": 4,
                "part": "torsion bar",
                "quantity": 1,
                "description": f"d {fmt(d['d'], 'm')} x L_tor {fmt(d['L_tor'], 'm')}, {tb.material or 'problem file'}",
            },
        ],
        "materials": [
            {
                "part": "cam and rollers",
                "name": spec.material,
                "youngs_modulus": material["E"],
                "poisson_ratio": material["nu"],
                "allowable_contact_stress": spec.contact_stress_max,
                "source": _contact_source(spec),
                "check": True,
            },
            {
                "part": "follower springs",
                "name": spring.material.name,
                "shear_modulus": spring.material.shear_modulus,
                "tensile_strength": spring.tensile_strength,
                "allowable_stress": spring.allowable_stress,
                "source": spring.material.source,
                "check": "(check)" in spring.material.source,
            },
            bar_material,
        ],
        "performance": {
            "realised": dict(evaluation.metrics),
            "given": dict(given_evaluation.metrics),
        },
        "checks": [c.to_json() for c in checks],
        "fatigue": (fatigue or FatigueResult()).to_json(),
        **({} if tolerance is None else {"tolerances": drawn_tolerances(tolerance.spec)}),
        "tolerance_analysis": None if tolerance is None else tolerance.to_json(),
        "verdict": (
            {
                "passed": not failed,
                "rule": VERDICT_RULE,
                "failed_checks": [c.name for c in failed],
                "reasons": [cam_opt.failing_text(c) for c in failed],  # with the angle of the worst sample
            }
            if tolerance is None
            else _with_angles(export_verdict(checks, tolerance, None, tolerance.spec.yield_min), checks)
        ),
        "notes": list(notes),
    }


def _with_angles(verdict: dict, checks) -> dict:
    """The springs' verdict (:func:`synth.manufacture.sheet.export_verdict`) with the cam's rule, each failing
    check's reason with the angle of its worst sample (:func:`synth.optimise.cam.failing_text`)."""
    texts = {c.describe(): cam_opt.failing_text(c) for c in checks if not c.passed}
    return {**verdict, "reasons": [texts.get(r, r) for r in verdict.get("reasons", [])], "rule": VERDICT_RULE}
