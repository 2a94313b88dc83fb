"""From optimum to a buildable design: standard parts, tolerances and parameter sheets (``synth export``).

``export(path)`` reads a problem file whose ``[design]`` is a continuous optimum (a solution.json of
``synth solve``), makes it buildable (:mod:`synth.manufacture.buildable`: stock torsion bar, a designed or
catalogue spring, re-optimised), re-verifies it (evaluate, and verify when the file has dynamics),
analyses its tolerances (:mod:`synth.manufacture.tolerances`) and writes the parameter sheet
(:mod:`synth.manufacture.sheet`) as JSON, Markdown, CSV, XLSX and PDF.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from synth.errors import ProblemError

FORMATS = ("md", "csv", "json", "xlsx", "pdf")


@dataclass(frozen=True, repr=False)
class ExportResult:
    """What ``export`` made.

    Attributes
    ----------
    sheet : the JSON sheet (dict, SI)
    files : format -> path written
    build : the :class:`~synth.manufacture.buildable.Buildable`
    evaluation : the buildable design's evaluation;  checks : every check of the sheet
    tolerance : the :class:`~synth.manufacture.tolerances.ToleranceResult`
    verdict : ``synth.verify`` verdict, or None without dynamics
    """

    sheet: dict
    files: dict
    build: object
    evaluation: object
    checks: tuple
    tolerance: object
    verdict: object = None
    folder: Path | None = None

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks) and (self.verdict is None or self.verdict.passed)

    def __repr__(self) -> str:
        sp, b = self.build.spring, self.build
        failed = [c.name for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append("verify")
        return (f"<ExportResult {self.sheet['sheet']['problem']}: {'passed' if not failed else 'FAILED ' + ', '.join(failed)}; "
                f"spring {sp.label()}, bar d {b.design.d * 1e3:.4g} mm x {b.design.L_tor * 1e3:.4g} mm; "
                f"{len(self.files)} files>")

    def report(self) -> str:
        from synth.report import fmt

        b, sp, t = self.build, self.build.spring, self.tolerance
        loss = self.sheet["performance"]["loss_against_optimum"]["max_force_error"]
        mfe = t.summary["max_force_error_adjusted"]
        lines = [f"synth export: {self.sheet['sheet']['problem']}",
                 f"spring: {sp.label()}, k {fmt(sp.rate, 'N/m')}, F_max {fmt(sp.max_load, 'N')} ({sp.origin})",
                 f"torsion bar: d {fmt(b.design.d, 'm')}, L_tor {fmt(b.design.L_tor, 'm')}, "
                 f"T' {fmt(b.design.T_prime, 'N*m/rad')}",
                 f"max force error: optimum {fmt(loss['optimum'], 'N')}, buildable {fmt(loss['buildable'], 'N')}; "
                 f"under tolerances (adjusted) median {fmt(mfe['median'], 'N')}, 95 % {fmt(mfe['p95'], 'N')}, "
                 f"worst {fmt(mfe['worst_high'], 'N')}",
                 f"in spec as built {t.yield_as_built:.1%}, after adjustment {t.yield_adjusted:.1%}"
                 + "".join(f"; {pop.replace('_', ' ')} most failed: {w[0]} ({w[1]:.1%})"
                           for pop, w in (("as_built", t.worst_failure("as_built")),
                                          ("adjusted", t.worst_failure("adjusted"))) if w is not None)]
        failed = [c.name for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append("verify: " + self.verdict.summary())
        lines.append("Result: " + ("all checks pass" if not failed else "FAILED: " + ", ".join(failed)))
        if self.folder is not None:
            lines.append(f"written to {self.folder}/ ({', '.join(sorted(self.files))})")
        return "\n".join(lines)


def export(path, formats=FORMATS, out=None, catalogue=None, material: str = "EN10270-1-SH", verify: bool = True,
           simulate: bool = True, force: bool = False, write: bool = True, root=None) -> ExportResult:
    """Export the buildable design of a solved problem as parameter sheets.

    Parameters
    ----------
    path : a problem file whose ``[design]`` is the optimum (``results/<name>/solution.json``)
    formats : any of ``"md", "csv", "json", "xlsx", "pdf"``
    out : the sheet's folder (default ``results/<name>/export``), staged and swapped in whole
    catalogue : a spring catalogue CSV (``problems/catalogues/``); None designs the spring from wire
    material : spring wire of a designed spring (:data:`synth.materials.SPRING_WIRES`)
    verify, simulate : run ``synth.verification.verify`` when the problem has dynamics (``simulate=False``:
        the bandwidth check only)
    force : write into a folder synth did not make;  write : False returns the sheet without files
    root : the problem's results root ``out`` lies in (checked like ``out``; the command line passes --out)

    Raises
    ------
    ProblemError
        Bad input (file, key, expected, found).
    InfeasibleError
        No buildable design meets the checks.
    """
    import synth
    from synth.evaluation import evaluate
    from synth.manufacture import tolerances
    from synth.manufacture.buildable import build as make_buildable
    from synth.manufacture.sheet import make_sheet, stock_checks
    from synth.manufacture.springs import service
    from synth.materials import SPRING_WIRES
    from synth.problem import load_problem

    formats = tuple(formats)
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ProblemError("<command line>", "--format", f"a comma-separated list of {', '.join(FORMATS)}",
                           ", ".join(bad) or "nothing")
    if material not in SPRING_WIRES:
        raise ProblemError("<command line>", "--material", f"one of {', '.join(SPRING_WIRES)}", repr(material))
    if hasattr(path, "design") and hasattr(path, "evaluation"):  # a Solution of synth.solve
        path = path.problem.replace(design=path.design, design_given=())
    problem = path if hasattr(path, "requirements") else load_problem(path)
    path = problem.path
    if problem.design is None:
        raise ProblemError(path, "[design]", "the optimum in [design] (a solution.json of synth solve)", "nothing")
    output = None
    if write:  # the folder is checked before any work, and written only at the end
        from synth.io import Output, check_name

        if out is None:
            root = Path("results") / check_name(problem.name, path, "problem.name")
            out = root / "export"
        output = Output(Path(out), force=force, root=root)
    optimum = problem.design
    b = make_buildable(problem, optimum, material=material, catalogue=catalogue)
    ev = evaluate(b.problem, b.design, registry=b.registry)  # the registry with the spring's least working length
    ev_opt = evaluate(problem, optimum)
    stroke = problem.requirements.stroke
    checks = tuple(ev.checks) + tuple(b.spring_checks) + stock_checks(b.problem, b.design, b.registry)
    spec = tolerances.spec_for(b.problem, b.design, b.spring, b.registry)
    tol = tolerances.analyse(b.design, spec)
    verdict = None
    if verify and problem.dynamics is not None:
        from synth.verification import verify as run_verify

        verdict = run_verify(b.problem, b.design, skip_simulation=not simulate)
    sheet = make_sheet(problem, b, ev, ev_opt, service(b.spring, b.design, stroke), checks, tol, verdict, path,
                       synth.__version__)
    files, folder = {}, None
    if output is not None:
        from synth.manufacture.pdf import write_pdf
        from synth.manufacture.writers import markdown, write_csv, write_json, write_xlsx

        makers = {"json": lambda: write_json(sheet), "md": lambda: markdown(sheet).encode("utf-8"),
                  "csv": lambda: write_csv(sheet), "xlsx": lambda: write_xlsx(sheet),
                  "pdf": lambda: write_pdf(sheet, tol.samples)}
        try:
            for f in formats:
                output.write_bytes(f"sheet.{f}", makers[f]())
        except BaseException:
            output.abort()
            raise
        folder = output.commit()
        files = {f: folder / f"sheet.{f}" for f in formats}
    return ExportResult(sheet, files, b, ev, checks, tol, verdict, folder)


__all__ = ["FORMATS", "ExportResult", "export"]
