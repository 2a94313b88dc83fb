"""From optimum to a buildable design: standard parts, tolerances and parameter sheets (``synth export``).

``export(path)`` reads a problem file whose ``[design]`` is a continuous optimum (a solution.json of
``synth solve``), makes it buildable (:mod:`synth.manufacture.buildable`: stock torsion bar, a designed or
catalogue spring, re-optimised), re-verifies it (evaluate, and verify when the file has dynamics),
analyses its tolerances (:mod:`synth.manufacture.tolerances`) and makes the parameter sheet
(:mod:`synth.manufacture.sheet`); it writes nothing. The sheet's files (JSON, Markdown, CSV, XLSX and
PDF, :data:`FORMATS`) are written by :func:`synth.outputs.write_export`, as every command's are.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import synth
from synth.errors import ARGUMENT, ProblemError
from synth.evaluation import Evaluation, evaluate
from synth.manufacture import tolerances
from synth.manufacture.buildable import Buildable
from synth.manufacture.buildable import build as make_buildable
from synth.manufacture.sheet import make_sheet, stock_checks
from synth.manufacture.springs import service
from synth.materials import SPRING_WIRES
from synth.problem import load_problem
from synth.report import fmt

if TYPE_CHECKING:  # for the annotation only: verify is imported where it runs (python-control, start-up time)
    from synth.verification import Verdict

#: The formats of the parameter sheet, each written as ``sheet.<format>``.
FORMATS = ("md", "csv", "json", "xlsx", "pdf")
#: The spring wire of a designed spring unless another is asked for.
DEFAULT_MATERIAL = "EN10270-1-SH"


def check_formats(formats) -> tuple:
    """The sheet's formats: any of :data:`FORMATS`, a list or one comma-separated string (a ProblemError
    naming ``formats`` otherwise)."""
    if isinstance(formats, str):
        formats = [f.strip() for f in formats.split(",") if f.strip()]
    try:
        formats = tuple(formats)
    except TypeError:
        formats = (formats,)
    bad = [str(f)[:20] for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ProblemError(ARGUMENT, "formats", f"one or more of {', '.join(FORMATS)}", ", ".join(bad) or "nothing")
    return formats


def check_material(material) -> str:
    """A spring wire of :data:`synth.materials.SPRING_WIRES` (a ProblemError naming ``material`` otherwise)."""

    if not isinstance(material, str) or material not in SPRING_WIRES:
        raise ProblemError(ARGUMENT, "material", f"one of {', '.join(SPRING_WIRES)}", repr(material)[:80])
    return material


def problem_of(source):
    """The problem to export: of a Solution of ``synth.solve`` (its optimum as the design), a Problem, or a
    problem file (a solution.json); its ``[design]`` is the optimum (a ProblemError when it has none)."""

    if hasattr(source, "design") and hasattr(source, "evaluation"):  # a Solution of synth.solve
        source = source.problem.replace(design=source.design, design_given=())
    problem = source if hasattr(source, "requirements") else load_problem(source)
    if problem.design is None:
        raise ProblemError(
            problem.path, "[design]", "the optimum in [design] (a solution.json of synth solve)", "nothing"
        )
    return problem


@dataclass(frozen=True, repr=False)
class ExportResult:
    """What ``export`` made.

    Attributes
    ----------
    sheet : the JSON sheet (dict, SI)
    build : the :class:`~synth.manufacture.buildable.Buildable`
    evaluation : the buildable design's evaluation;  checks : every check of the sheet
    tolerance : the :class:`~synth.manufacture.tolerances.ToleranceResult`
    verdict : ``synth.verify`` verdict, or None without dynamics
    files : format -> path written (empty until written: ``synth.export``, :func:`synth.outputs.write_export`)
    folder : the folder they are in, or None
    """

    sheet: dict
    build: Buildable
    evaluation: Evaluation
    checks: tuple
    tolerance: tolerances.ToleranceResult
    verdict: Verdict | None = None
    files: dict = field(default_factory=dict)
    folder: Path | None = None

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks) and (self.verdict is None or self.verdict.passed)

    def __repr__(self) -> str:
        sp, b = self.build.spring, self.build
        failed = [c.name for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append("verify")
        return (
            f"<ExportResult {self.sheet['sheet']['problem']}: "
            f"{'passed' if not failed else 'FAILED ' + ', '.join(failed)}; "
            f"spring {sp.label()}, bar d {b.design.d * 1e3:.4g} mm x {b.design.L_tor * 1e3:.4g} mm; "
            f"{len(self.files)} files>"
        )

    def report(self) -> str:

        b, sp, t = self.build, self.build.spring, self.tolerance
        loss = self.sheet["performance"]["loss_against_optimum"]["max_force_error"]
        mfe = t.summary["max_force_error_adjusted"]
        lines = [
            f"synth export: {self.sheet['sheet']['problem']}",
            f"spring: {sp.label()}, k {fmt(sp.rate, 'N/m')}, F_max {fmt(sp.max_load, 'N')} ({sp.origin})",
            f"torsion bar: d {fmt(b.design.d, 'm')}, L_tor {fmt(b.design.L_tor, 'm')}, "
            f"T' {fmt(b.design.T_prime, 'N*m/rad')}",
            f"max force error: optimum {fmt(loss['optimum'], 'N')}, buildable {fmt(loss['buildable'], 'N')}; "
            f"under tolerances (adjusted) median {fmt(mfe['median'], 'N')}, 95 % {fmt(mfe['p95'], 'N')}, "
            f"worst {fmt(mfe['worst_high'], 'N')}",
            f"in spec as built {t.yield_as_built:.1%}, after adjustment {t.yield_adjusted:.1%}"
            + "".join(
                f"; {pop.replace('_', ' ')} most failed: {w[0]} ({w[1]:.1%})"
                for pop, w in (("as_built", t.worst_failure("as_built")), ("adjusted", t.worst_failure("adjusted")))
                if w is not None
            ),
        ]
        failed = [c.name for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append("verify: " + self.verdict.summary())
        lines.append("Result: " + ("all checks pass" if not failed else "FAILED: " + ", ".join(failed)))
        if self.folder is not None:
            lines.append(f"written to {self.folder}/ ({', '.join(sorted(self.files))})")
        return "\n".join(lines)


def export(
    source, catalogue=None, material: str = DEFAULT_MATERIAL, verify: bool = True, simulate: bool = True
) -> ExportResult:
    """The buildable design of a solved problem and its parameter sheet (nothing written).

    Parameters
    ----------
    source : a problem file whose ``[design]`` is the optimum (``results/<name>/solution.json``), a Problem
        or a Solution (:func:`problem_of`)
    catalogue : a spring catalogue CSV (``problems/catalogues/``); None designs the spring from wire
    material : spring wire of a designed spring (:data:`synth.materials.SPRING_WIRES`)
    verify, simulate : run ``synth.verification.verify`` when the problem has dynamics (``simulate=False``:
        the bandwidth check only)

    Raises
    ------
    ProblemError
        Bad input (file, key, expected, found).
    InfeasibleError
        No buildable design meets the checks.
    """

    check_material(material)
    problem = problem_of(source)
    optimum = problem.design
    b = make_buildable(problem, optimum, material=material, catalogue=catalogue)
    assert b.registry is not None  # build always gives the spring's export registry
    ev = evaluate(b.problem, b.design, registry=b.registry)  # the registry with the spring's least working length
    ev_opt = evaluate(problem, optimum)
    stroke = problem.requirements.stroke
    checks = tuple(ev.checks) + tuple(b.spring_checks) + stock_checks(b.problem, b.design, b.registry)
    spec = tolerances.spec_for(b.problem, b.design, b.spring, b.registry)
    tol = tolerances.analyse(b.design, spec)
    verdict = None
    if verify and problem.dynamics is not None:
        from synth.verification import verify as run_verify  # lazy: python-control (start-up time)

        verdict = run_verify(b.problem, b.design, skip_simulation=not simulate)
    sheet = make_sheet(
        problem,
        b,
        ev,
        ev_opt,
        service(b.spring, b.design, stroke),
        checks,
        tol,
        verdict,
        problem.path,
        synth.__version__,
    )
    return ExportResult(sheet=sheet, build=b, evaluation=ev, checks=checks, tolerance=tol, verdict=verdict)


__all__ = ["DEFAULT_MATERIAL", "FORMATS", "ExportResult", "check_formats", "check_material", "export", "problem_of"]
