"""The cam's export, the stage that ties its parts (:func:`export`): the outline, the follower spring, the realised
design, the moving parts, fatigue, the follower assembly, the tolerance analysis and the sheet, gathered in a
:class:`CamExport`; and the ``buildable.json`` of it (:func:`buildable_file`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from synth.errors import ProblemError
from synth.manufacture import stock
from synth.manufacture.buildable import _without_caps as without_caps
from synth.manufacture.cam.envelope import FOLLOWER_ASSEMBLY_MODEL, FollowerAssembly
from synth.manufacture.cam.fatigue import cam_fatigue
from synth.manufacture.cam.geometry import Outline, outline, outline_checks, profile_rows
from synth.manufacture.cam.inertia import CamInertia, cam_inertia, with_cam_inertia
from synth.manufacture.cam.montecarlo import CamToleranceResult, analyse_tolerances, tolerance_notes
from synth.manufacture.cam.sheet import make_sheet
from synth.manufacture.cam.spring import DEFAULT_MATERIAL, choose_spring, with_knots
from synth.manufacture.cam.tolerances import tolerance_spec
from synth.manufacture.fatigue import FatigueResult
from synth.manufacture.sheet import criterion, given_failing, given_verdict
from synth.manufacture.springs import SpringDesign, SpringService, preferred_wire
from synth.manufacture.writers import _table as md_table
from synth.model import cam as cam_model
from synth.optimise import cam as cam_opt
from synth.problem.cam import CamProblem
from synth.report import fmt
from synth.result import ResultMixin, json_result, pick_frame

#: What the cam's export does not do yet (the sheet's notes).
NOT_YET = (
    "not for the cam yet: a stock torsion bar (the bar is to be ground to the given diameter: a stock diameter "
    "changes T', which the profile cancels), a spring catalogue and --redesign"
)


def problem_of(source) -> CamProblem | None:
    """The cam problem to export of a CamSolution (its design) or a CamProblem; None for anything else."""
    if isinstance(source, cam_opt.CamSolution):
        return source.problem.replace(design=source.design)
    return source if isinstance(source, CamProblem) else None


@dataclass(frozen=True, repr=False)
class CamExport(ResultMixin):
    """What the cam's ``export`` made (the files are written by :func:`synth.outputs.write_export`).

    Attributes
    ----------
    sheet : the JSON sheet (dict, SI)
    problem : the CamProblem;  given : the design exported;  design : the realised design (the spring's rate,
        the preload re-adjusted, the profile as cut)
    spring : the follower spring (:class:`~synth.manufacture.springs.SpringDesign`);  service : its working state
    checks : every check of the sheet;  evaluation : the realised cam's evaluation (a CamSolution)
    outline : the :class:`Outline`;  files : name -> path written;  folder : where, or None
    tolerance : the tolerance analysis (:class:`CamToleranceResult`);  fatigue : the parts' fatigue under
        ``[duty]`` (:class:`~synth.manufacture.fatigue.FatigueResult`, empty without one)
    """

    sheet: dict
    problem: CamProblem
    given: cam_model.CamDesign
    design: cam_model.CamDesign
    spring: SpringDesign
    service: SpringService
    checks: tuple
    evaluation: cam_opt.CamSolution
    outline: Outline
    files: dict = field(default_factory=dict)
    folder: Path | None = None
    tolerance: CamToleranceResult | None = None
    fatigue: FatigueResult | None = None

    @property
    def passed(self) -> bool:
        """Every check passes and the yield is at least ``[tolerances] yield_min`` (the sheet's ``verdict``)."""
        return bool(self.sheet["verdict"]["passed"])

    def summary(self) -> str:
        """One line: "all checks pass", or what fails."""
        v = self.sheet["verdict"]
        return "all checks pass" if v["passed"] else "FAILED: " + "; ".join(v["reasons"])

    def __repr__(self) -> str:
        failed = [f"given {name}" for name, _ in given_failing(self.sheet["verdict"])]
        failed += [c.name for c in self.checks if not c.passed]
        if not self.sheet["verdict"].get("yield_passed", True):
            failed.append(f"yield ({self.sheet['verdict']['worst_criterion']})")
        return (
            f"<CamExport {self.problem.name}: {'passed' if not failed else 'FAILED ' + ', '.join(failed)}; "
            f"{self.problem.cam.followers} lobes, follower spring {self.spring.label()}; {len(self.files)} files>"
        )

    def _summary(self) -> tuple:
        m = self.evaluation.metrics
        figures = [
            ("follower spring", f"{self.spring.label()}, k {fmt(self.spring.rate, 'N/m', 4)}"),
            ("preload c0", fmt(self.design.follower_preload, "m", 4)),
            ("max force error", fmt(m["max_force_error"], "N", 4)),
            ("cam radius", f"{fmt(self.outline.radius_min, 'm', 4)} to {fmt(self.outline.radius_max, 'm', 4)}"),
            *(
                [
                    (
                        "in spec",
                        f"adjusted {self.tolerance.yield_adjusted:.1%}, over the life {self.tolerance.yield_life:.1%}",
                    )
                ]
                if self.tolerance is not None
                else []
            ),
            ("files", ", ".join(sorted(self.files)) or "none written"),
        ]
        failing = [(f"given {name}", line) for name, line in given_failing(self.sheet["verdict"])]
        failing += [(c.name, cam_opt.failing_text(c)) for c in self.checks if not c.passed]
        if not self.sheet["verdict"].get("yield_passed", True):
            failing.append(("yield", "; ".join(r for r in self.sheet["verdict"]["reasons"] if "yield_min" in r)))
        status = "passed" if self.passed else "FAILED"
        return f"CamExport {self.problem.name}", status, self.passed, figures, failing

    @json_result
    def to_json(self) -> dict:
        """The sheet as JSON (what ``sheet.json`` holds), the files written and their folder."""
        return {
            **self.sheet,
            "files": {k: str(v) for k, v in self.files.items()},
            "folder": None if self.folder is None else str(self.folder),
        }

    def to_pandas(self, what: str = "checks"):
        """``"checks"``: every check, one row each; ``"profile"``: cam_profile.csv's rows; ``"samples"``: the
        tolerance analysis' built units, one row each (the metrics); SI."""
        import pandas as pd  # lazy: pandas (start-up time)

        return pick_frame(
            what,
            {
                "checks": lambda: pd.DataFrame([c.to_json() for c in self.checks]).set_index("name"),
                "profile": lambda: pd.DataFrame(profile_rows(self.outline)),
                "samples": lambda: pd.DataFrame(
                    {k: list(v) for k, v in (self.tolerance.samples if self.tolerance is not None else {}).items()}
                ),
            },
        )

    def plot(self) -> dict:
        """``{"cam": figure}``: the realised cam's force error and outline (:func:`synth.plots.cam_figure`)."""
        from synth.plots import cam_figure  # lazy: matplotlib (start-up time)

        return {"cam": cam_figure(self.evaluation)}

    def _built_lines(self) -> list:
        """The report's lines on the built unit: the parts' fatigue under [duty], the tolerances' yields."""
        out = []
        f = self.sheet.get("fatigue") or {}
        for key in ("springs", "torsion_bar"):
            part = f.get(key) if f.get("checked") else None
            if part:
                life = "infinite" if part["life_infinite"] else f"{part['life']:.3g} {part['life_unit']}"
                sf = "inf" if part["safety_factor"] is None else f"{part['safety_factor']:.3g}"
                out.append(
                    f"fatigue ({f['repetitions']:.3g} x {f['cycle']}): the {part['part']} "
                    f"{_survives(part['part'], part['passed'])}: safety factor {sf}, life {life}"
                )
        t = self.sheet.get("tolerance_analysis")
        if t:
            fe = t["metrics"]["max_force_error_adjusted"]
            k0 = t["metrics"]["stiffness_at_zero_adjusted"]
            out += [
                f"under tolerances ({t['samples']} built units, seed {t['seed']}), adjusted: max force error "
                f"{fmt(fe['p05'], 'N')} .. {fmt(fe['p95'], 'N')} (5-95 %), median {fmt(fe['median'], 'N')}; K_ACFS(0) "
                f"{fmt(k0['p05'], 'N/rad')} .. {fmt(k0['p95'], 'N/rad')}",
                f"in spec as built {t['yield_as_built']:.1%}, adjusted {t['yield_adjusted']:.1%}, over the life "
                f"{self.sheet['verdict'].get('yield_life', t['yield_life']):.1%} (required: at least "
                f"{t['yield_min']:.1%}, [tolerances] yield_min)",
            ]
            shares = [x for x in t["failure_shares"].get("adjusted", []) if x["share"] > 0]
            if shares:
                out.append(
                    "failing after adjustment (share of the units, the worst first): "
                    + ", ".join(f"{criterion(x['name'])} {x['share']:.1%}" for x in shares[:4])
                )
        return out

    def report(self) -> str:
        """The cam, the follower spring, the realisation, the built unit (fatigue, tolerances) and the checks, in
        engineering units."""
        s, o, sp = self.sheet, self.sheet["outline"], self.sheet["follower_spring"]
        m, g = s["performance"]["realised"], s["performance"]["given"]
        lines = [
            f"synth export: {self.problem.name} (the cam LSM, {self.problem.cam.followers} lobes; the given design "
            "realised with the follower spring, the preload re-adjusted)",
            f"follower spring ({self.problem.cam.followers} off): {self.spring.label()}, k {fmt(sp['rate'], 'N/m')} "
            f"(given k_f {fmt(s['cam']['follower_rate_given'], 'N/m')}), F_max {fmt(sp['max_load'], 'N')}, working "
            f"loads {fmt(sp['working_load_min'], 'N')} to {fmt(sp['max_working_load'], 'N')}",
            f"preload c0 {fmt(s['cam']['follower_preload'], 'm')} (given {fmt(s['cam']['follower_preload_given'], 'm')}"
            f"): installed length at q = 0 {fmt(sp['installed_length_at_zero'], 'm')}, the force there "
            f"{fmt(sp['force_at_zero'], 'N')}",
            f"outline: radius {fmt(o['radius_min'], 'm')} to {fmt(o['radius_max'], 'm')}, fillets of "
            f"{fmt(o['fillet_radius'], 'm')} over {fmt(o['fillet_angle'], 'rad')} at the lobes' ends, dwell arcs on "
            f"the base circle {fmt(o['dwell_arcs'][0]['radius'], 'm')}, direction change at the joins "
            f"{fmt(o['join_slope_change'], 'rad')}, least clearance to the rollers {fmt(o['roller_clearance'], 'm')}, "
            f"chords within {fmt(o['chord_deviation'], 'm')} of the surface",
            *(
                [
                    f"follower assembly: reaches {fmt(a['housing_radius_needed'], 'm')} from the axis (spring seat "
                    f"{fmt(a['spring_seat'], 'm')}, guide's end {fmt(a['guide_end'], 'm')}), "
                    + (
                        "no [envelope] housing_radius given"
                        if a["housing_radius"] is None
                        else f"housing_radius {fmt(a['housing_radius'], 'm')}"
                    )
                ]
                if (a := s.get("follower_assembly"))
                else []
            ),
            f"max force error: given {fmt(g['max_force_error'], 'N')}, realised {fmt(m['max_force_error'], 'N')}; "
            f"K_ACFS(0) given {fmt(g['stiffness_at_zero'], 'N/rad')}, realised {fmt(m['stiffness_at_zero'], 'N/rad')}",
            *s["verdict"].get("given_reasons", []),  # one line each: a failing design given fails the export
            *self._built_lines(),
            "",
            "Checks",
            md_table(["check", "value", "limit", "margin", "result"], [c.cells() for c in self.checks]),
            "",
            "Result: " + self.summary(),
        ]
        if self.folder is not None:
            lines.append(f"written to {self.folder}/ ({', '.join(sorted(self.files))})")
        return "\n".join(lines)


def export(problem: CamProblem, material: str | None = None, wire_series=stock.WIRE_DIAMETERS) -> CamExport:
    """The cam made for manufacture (:mod:`synth.manufacture.cam`): outline, follower spring, realised design and sheet.

    Raises
    ------
    ProblemError
        When the problem has no cam design, or its lobes leave no room between them.
    ExportInfeasible
        When no follower spring of the wire series passes its own checks.
    """
    if problem.design is None:
        raise ProblemError(
            problem.path,
            "cam.base_radius",
            "a cam design in [cam] to export (a hand design, or the solution.json of synth solve)",
            "nothing",
        )
    given = problem.design
    material, wire_note = preferred_wire(problem.base, material, DEFAULT_MATERIAL)  # DH for a cyclic [duty]
    knotted, knot_deviation = with_knots(given)
    try:
        shape = outline(knotted)
    except ValueError as err:
        raise ProblemError(
            problem.path, "cam.followers", "lobes with room for the dwell arcs between them", str(err)
        ) from None
    base, cap_notes = without_caps(problem.base)  # epsilon caps shape an optimum; the given design is realised
    checked = problem.replace(base=base)  # buildable.json is written without them (buildable_file): one verdict
    if knotted is not given:  # the spline of the closed form: as many knots as it has
        checked = checked.replace(cam=dataclasses.replace(checked.cam, profile_points=len(knotted.lift)))
    best, candidates, source = choose_spring(checked, knotted, material, wire_series)
    assert best.evaluation is not None  # realised in full
    realised_problem, evaluation = best.evaluation.problem, best.evaluation
    given_evaluation = cam_opt.evaluate(problem, given)
    inertia = cam_inertia(best.design, shape, best.spring)
    if problem.dynamics is not None:  # J1, J2 with the cam's moving parts (buildable.json carries them)
        used = with_cam_inertia(problem.dynamics, inertia)
        realised_problem = realised_problem.replace(dynamics=used)
    fat = cam_fatigue(problem, best.design, best.spring)  # the follower springs and the bar under [duty]
    assembly = FollowerAssembly.of(problem, best.design, best.spring)
    checks = tuple(evaluation.checks) + outline_checks(problem, shape) + tuple(best.spring_checks)
    checks += (assembly.check(),)
    checks += tuple(p.check for p in (fat.springs, fat.bar) if p is not None)  # block stress: a spring check
    spec = tolerance_spec(best.evaluation.problem, best.design, best.spring, best.service)
    tolerance = analyse_tolerances(spec)
    notes = [f"follower spring from {source}: {len(candidates)} realised in the cam in full"]
    notes += [n.replace(": export redesign=True keeps them", "") for n in cap_notes]  # no redesign of a cam yet
    if wire_note:
        notes.append(wire_note)
    if knotted is not given:
        notes.append(
            f"the closed-form profile is cut as the spline through {len(knotted.lift)} knots of it (largest "
            f"deviation {fmt(knot_deviation, 'm')} over the stroke): the closed form depends on k_f and c0, which "
            "the realised spring changes"
        )
    notes += [
        "limit the stroke to +-q_H by end stops: the force law holds over the lobes only; at the end stops each "
        "roller seats in its fillet (outline.fillets: the roller's own circle there, radius r_r), and the dwell arcs "
        "on the base circle join the fillets tangent-continuously (outline.join_slope_change)",
        "follower assembly: "
        + FOLLOWER_ASSEMBLY_MODEL
        + (
            f"; it reaches {fmt(assembly.housing_radius_needed, 'm')} from the axis: the housing radius it needs "
            "(no [envelope] housing_radius to check it against)"
            if assembly.housing_radius is None
            else ""
        ),
        "set the preload on assembly by the installed length (shim) at q = 0: follower_spring."
        "installed_length_at_zero, or the follower force there, follower_spring.force_at_zero",
        "no shaft bore is drawn: bore, key or clamp to the LSM shaft",
        "closed loop not verified by export: synth verify buildable.json verifies it, its [dynamics] J2 with the "
        "followers (inertia.J2_used); the cam disc's inertia (inertia.cam_inertia) belongs to the LSM input terminal "
        "J_in that [dynamics] J1 holds"
        if problem.dynamics is not None
        else "closed loop not verified: the problem has no [dynamics]",
        CamInertia.NOT_COUNTED,
        *tolerance_notes(tolerance),
        NOT_YET,
    ]
    sheet = make_sheet(
        realised_problem,
        problem,
        given,
        best,
        candidates,
        evaluation,
        given_evaluation,
        shape,
        checks,
        notes,
        inertia=inertia,
        fatigue=fat,
        tolerance=tolerance,
        assembly=assembly,
    )
    # the design given as synth evaluate checks it: a failing one fails the export, whatever its realisation gives
    sheet["verdict"] = given_verdict(sheet["verdict"], given_evaluation.checks, text=cam_opt.failing_text)
    return CamExport(
        sheet,
        realised_problem,
        given,
        best.design,
        best.spring,
        best.service,
        checks,
        evaluation,
        shape,
        tolerance=tolerance,
        fatigue=fat,
    )


def _survives(part: str, passed: bool) -> str:
    verb = "survive" if part.endswith("s") else "survives"
    return verb if passed else "cannot survive"


def buildable_file(result: CamExport) -> dict:
    """A problem file of the realised cam (``[cam]`` with the spring's rate, the re-adjusted preload, the spring's
    F_max as ``follower_max_load``; the profile as cut; ``[dynamics]`` with the J1 and J2 of the cam's moving parts,
    :class:`CamInertia`): ``synth evaluate`` reproduces the sheet's cam checks, ``synth verify`` verifies its loop."""
    problem = result.problem
    data = dict(problem.data)
    table = dict(data.get("cam", {}))
    table["follower_max_load"] = f"{float(result.spring.max_load)!r} N"
    table["profile_points"] = int(problem.cam.profile_points)
    data["cam"] = table
    # the epsilon caps of [objective] shape an optimum and are not checked of the build (export drops them, as the
    # springs' sheet.json does): synth evaluate of this file gives export's verdict
    data["objective"] = {
        k: v for k, v in data.get("objective", {}).items() if k not in ("spring_energy_max", "force_error_max")
    }
    if problem.dynamics is not None:  # J1 and J2 with the cam's moving parts (CamInertia)
        data["dynamics"] = problem.base.to_dict()["dynamics"]
    return cam_opt.solution_file(problem.replace(data=data), result.evaluation)
