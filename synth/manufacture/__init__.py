"""From optimum to a buildable design: standard parts, tolerances and parameter sheets (``synth export``).

``export(path)`` reads a problem file with a ``[design]`` (a hand design, or a solution.json of ``synth
solve``), makes it buildable (:mod:`synth.manufacture.buildable`: the given design realised with a stock
torsion bar and a designed or catalogue spring, only l_st and q_st re-adjusted and each change stated; or,
with ``redesign=True``, re-optimised around stock parts), re-verifies it (evaluate, and verify when the file
has dynamics), analyses its tolerances (:mod:`synth.manufacture.tolerances`) and makes the parameter sheet
(:mod:`synth.manufacture.sheet`); it writes nothing. It passes only when every nominal check passes, the
loop verifies and at least ``[tolerances] yield_min`` of the samples are in spec after the adjustment
(:data:`synth.manufacture.sheet.VERDICT_RULE`). The sheet's files (JSON, Markdown, CSV, XLSX and
PDF, :data:`FORMATS`) are written by :func:`synth.outputs.write_export`, as every command's are.

A design of more than one spring group (issue 21) gets one spring type per group, each designed to EN 13906-1
for its own group's loads, its own seats and pins, and toleranced on its own (the bar's bands shared); every
group's hinges are in the hinge table, every group's assemblies are checked against each other around the disc
and enter J1 and J2. The sheet keeps the keys of one group for the first group (as the design's flat fields)
and lists every group's in ``groups`` (``spring.groups``, ``hinges.seats.groups``, ``hinges.geometry.groups``,
the tolerance analysis' ``spring_specification.groups``); a group's checks, bands and metrics are named
``<name>_<group>``. Not yet for spring groups: ``redesign=True`` (a ProblemError naming springs.groups).

A cam problem (``[mechanism] kind = "cam"``) is exported by :mod:`synth.manufacture.cam`: its outline (DXF and
profile table), its follower spring to EN 13906-1 and its sheet (``synth.export`` dispatches to it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import synth
from synth.errors import ARGUMENT, ProblemError
from synth.evaluation import Evaluation, evaluate
from synth.manufacture import fatigue, tolerances
from synth.manufacture.buildable import Buildable, ExportInfeasible, realise
from synth.manufacture.buildable import build as make_buildable
from synth.manufacture.hinges import built_geometry
from synth.manufacture.sheet import criterion, given_failing, make_sheet, stock_checks
from synth.manufacture.springs import preferred_wire, service, services
from synth.materials import SPRING_WIRES
from synth.problem import load_problem
from synth.report import fmt
from synth.result import ResultMixin, json_result, pick_frame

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
    problem file (a hand design, or a solution.json); its ``[design]`` is what is built (a ProblemError when it
    has none)."""

    if hasattr(source, "design") and hasattr(source, "evaluation"):  # a Solution of synth.solve
        source = source.problem.replace(design=source.design, design_given=())
    problem = source if hasattr(source, "requirements") else load_problem(source)
    if problem.design is None:
        raise ProblemError(
            problem.path,
            "[design]",
            "a [design] to build (a hand design, or a solution.json of synth solve)",
            "nothing",
        )
    return problem


def with_sized_pins(problem):
    """The problem with its hinges' default pin tied to the load solve sized it for: ``[hinges] pin_design_load``
    = ``springs.max_load`` of the problem solve optimised (:func:`synth.materials.pin_diameter`), so that the
    buildable problem (whose ``springs.max_load`` becomes the chosen spring's own F_max), its seats, its
    hysteresis and its sheet all use the pin the optimum was found with."""
    h = problem.hinges
    if h is None or h.pin_diameter is not None or h.pin_design_load is not None:
        return problem
    return problem.replace(hinges=dataclasses.replace(h, pin_design_load=problem.springs.max_load))


@dataclass(frozen=True, repr=False)
class ExportResult(ResultMixin):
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

    Examples
    --------
    >>> import synth
    >>> result = synth.export("problems/liu2018_example.toml", write=False)  # doctest: +SKIP
    >>> result.passed  # doctest: +SKIP
    False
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
        """Every nominal check passes, the loop verifies (with dynamics) and the yield after adjustment is
        at least ``[tolerances] yield_min`` (the sheet's ``verdict``).

        Examples
        --------
        >>> result.passed  # doctest: +SKIP
        True
        """
        return bool(self.sheet["verdict"]["passed"])

    def summary(self) -> str:
        """One line: "all checks pass", or what fails (the most failed tolerance criterion first).

        Returns
        -------
        str
            The verdict in words.

        Examples
        --------
        >>> result.summary()  # doctest: +SKIP
        'all checks pass'
        """
        v = self.sheet["verdict"]
        return "all checks pass" if v["passed"] else "FAILED: " + "; ".join(v["reasons"])

    def _springs_text(self) -> str:
        """The spring (of each group), in words."""
        springs = self.build.group_springs
        if len(springs) == 1:
            return f"spring {springs[0].label()}"
        return "springs " + "; ".join(f"group {g}: {sp.label()}" for g, sp in enumerate(springs, start=1))

    def __repr__(self) -> str:
        b = self.build
        failed = [f"given {name}" for name, _ in given_failing(self.sheet["verdict"])]
        failed += [c.name for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append("verify")
        if not self.sheet["verdict"]["yield_passed"]:
            failed.append(f"yield ({self.sheet['verdict']['worst_criterion']})")
        return (
            f"<ExportResult {self.sheet['sheet']['problem']}: "
            f"{'passed' if not failed else 'FAILED ' + ', '.join(failed)}; "
            f"{self._springs_text()}, bar d {b.design.d * 1e3:.4g} mm x {b.design.L_tor * 1e3:.4g} mm; "
            f"{len(self.files)} files>"
        )

    def _failing(self) -> list:
        failed = [(f"given {name}", line) for name, line in given_failing(self.sheet["verdict"])]
        failed += [(c.name, c.describe()) for c in self.checks if not c.passed]
        if self.verdict is not None and not self.verdict.passed:
            failed.append(("verify", self.verdict.summary()))
        if not self.sheet["verdict"]["yield_passed"]:
            failed.append(("yield", "; ".join(self.sheet["verdict"]["reasons"])))
        return failed

    def _summary(self) -> tuple:
        b, t = self.build, self.tolerance
        loss = self.sheet["performance"]["loss_against_optimum"]["max_force_error"]
        springs = b.group_springs
        figures = [
            (
                "spring" if len(springs) == 1 else f"spring of group {g}",
                f"{sp.label()}, k {fmt(sp.rate, 'N/m', 4)}, F_max {fmt(sp.max_load, 'N', 4)}",
            )
            for g, sp in enumerate(springs, start=1)
        ]
        figures += [
            ("torsion bar", f"d {fmt(b.design.d, 'm', 4)}, L_tor {fmt(b.design.L_tor, 'm', 4)}"),
            ("max force error", f"{fmt(loss['buildable'], 'N', 4)} (given design {fmt(loss['optimum'], 'N', 4)})"),
            ("in spec", f"as built {t.yield_as_built:.1%}, after adjustment {t.yield_adjusted:.1%}"),
            ("files", ", ".join(sorted(self.files)) or "none written"),
        ]
        status = "passed" if self.passed else "FAILED"
        return f"ExportResult {self.sheet['sheet']['problem']}", status, self.passed, figures, self._failing()

    @json_result
    def to_json(self) -> dict:
        """The parameter sheet as JSON (what ``sheet.json`` holds) and the files written.

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null): the sheet's keys (SI), then ``files`` (format -> path)
            and ``folder`` (None until written).

        Examples
        --------
        >>> result.to_json()["verdict"]["passed"]  # doctest: +SKIP
        True
        """
        return {
            **self.sheet,
            "files": {k: str(v) for k, v in self.files.items()},
            "folder": None if self.folder is None else str(self.folder),
        }

    def to_pandas(self, what: str = "checks"):
        """The export as a table.

        Parameters
        ----------
        what : {"checks", "samples", "parts"}
            ``"checks"``: every check of the sheet, one row each, SI; ``"samples"``: the tolerance analysis's
            samples, one row each (SI); ``"parts"``: the parts list of the sheet.

        Returns
        -------
        pandas.DataFrame
            The table.

        Raises
        ------
        ValueError
            For any other ``what``.

        Examples
        --------
        >>> result.to_pandas("checks")["passed"].all()  # doctest: +SKIP
        True
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def parts():
            p = self.sheet.get("parts")
            return pd.DataFrame(p if isinstance(p, list) else [p] if isinstance(p, dict) else [])

        return pick_frame(
            what,
            {
                "checks": lambda: pd.DataFrame([c.to_json() for c in self.checks]).set_index("name"),
                "samples": lambda: pd.DataFrame({k: list(v) for k, v in (self.tolerance.samples or {}).items()}),
                "parts": parts,
            },
        )

    def plot(self) -> dict:
        """The figures of the PDF sheet.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``performance`` (force error, spring loads and K_ACFS against the given design), ``hinges`` (the
            layout) and ``tolerances`` (the distributions); figures of their own (not pyplot's).

        Examples
        --------
        >>> sorted(result.plot())  # doctest: +SKIP
        ['hinges', 'performance', 'tolerances']
        """
        from synth.manufacture import pdf  # lazy: matplotlib (start-up time)

        return {
            "performance": pdf._page_curves(self.sheet),
            "hinges": pdf._page_hinges(self.sheet),
            "tolerances": pdf._page_tolerances(self.sheet, self.tolerance.samples),
        }

    def report(self) -> str:
        """The parts, the changes to the given design, the predicted performance, the tolerances' yield.

        Returns
        -------
        str
            Text ending with the Result line (and where the files were written).

        Examples
        --------
        >>> print(result.report())  # doctest: +SKIP
        synth export: liu2018_example ...
        """
        b, t = self.build, self.tolerance
        v = self.sheet["verdict"]
        loss = self.sheet["performance"]["loss_against_optimum"]["max_force_error"]
        mfe = t.summary["max_force_error_adjusted"]
        start = "given" if b.mode == "keep" else "optimum"
        lines = [
            f"synth export: {self.sheet['sheet']['problem']} ("
            + ("the given design kept, realised with stock parts" if b.mode == "keep" else "redesigned for stock parts")
            + ")",
            *(
                f"spring{'' if len(b.group_springs) == 1 else f' of group {g}'}: {sp.label()}, "
                f"k {fmt(sp.rate, 'N/m')}, F_max {fmt(sp.max_load, 'N')} ({sp.origin})"
                for g, sp in enumerate(b.group_springs, start=1)
            ),
            f"torsion bar: d {fmt(b.design.d, 'm')}, L_tor {fmt(b.design.L_tor, 'm')}, "
            f"T' {fmt(b.design.T_prime, 'N*m/rad')}",
        ]
        if b.changes:
            lines.append("changes to the given design:")
            lines += [f"  {c.text()}" for c in b.changes]
        lines += [line for _, line in given_failing(v)]  # one line each: a failing design given fails the export
        lines += [
            f"max force error: {start} {fmt(loss['optimum'], 'N')}, buildable {fmt(loss['buildable'], 'N')}; "
            f"under tolerances (adjusted) median {fmt(mfe['median'], 'N')}, 95 % {fmt(mfe['p95'], 'N')}, "
            f"worst {fmt(mfe['worst_high'], 'N')}",
            f"in spec as built {t.yield_as_built:.1%}, after adjustment {t.yield_adjusted:.1%}"
            + (
                f", over the life {v['yield_life']:.1%} (adjusted within the adjuster range, then relaxed)"
                if v.get("yield_life") is not None and v["yield_life"] != t.yield_adjusted
                else ""
            )
            + f" (required: at least {v['yield_min']:.1%}, [tolerances] yield_min)",
        ]
        friction = self.sheet.get("hinges", {}).get("friction") or {}
        if friction.get("bearing"):
            lines.insert(
                len(lines) - 1,  # after the max force error, before the yields
                f"built unit ({friction['bearing']} hinges, {fmt(friction['pin_diameter'], 'm')} pins): hysteresis up "
                f"to {fmt(friction['hysteresis_max'], 'N')}, force error |FE| + H "
                f"{fmt(friction['max_force_error_built'], 'N')} over the stroke",
            )
        for key, label in (("failure_shares_adjusted", "after adjustment"), ("failure_shares_as_built", "as built")):
            if v[key]:
                lines.append(
                    f"failing {label} (share of the samples, the worst first): "
                    + ", ".join(f"{criterion(f['name'])} {f['share']:.1%}" for f in v[key])
                )
        lines.append("Result: " + self.summary())
        if self.folder is not None:
            lines.append(f"written to {self.folder}/ ({', '.join(sorted(self.files))})")
        return "\n".join(lines)


def export(
    source,
    catalogue=None,
    material: str | None = None,
    verify: bool = True,
    simulate: bool = True,
    redesign: bool = False,
) -> ExportResult:
    """The buildable design of a design and its parameter sheet (nothing written).

    Parameters
    ----------
    source : a problem file with a ``[design]`` (a hand design, or ``results/<name>/solution.json``), a
        Problem or a Solution (:func:`problem_of`)
    catalogue : a spring catalogue CSV (``problems/catalogues/``); None designs the spring from wire
    material : spring wire of a designed spring (:data:`synth.materials.SPRING_WIRES`; None: EN 10270-1 SH, or DH
        under a cyclic [duty])
    verify, simulate : run ``synth.verification.verify`` when the problem has dynamics (``simulate=False``:
        the bandwidth check only)
    redesign : False (default): keep the given design, realised with stock parts, only l_st and q_st
        re-adjusted (:func:`synth.manufacture.buildable.realise`); True: re-optimise the LSM around stock
        parts (:func:`synth.manufacture.buildable.build`)

    Raises
    ------
    ProblemError
        Bad input (file, key, expected, found).
    InfeasibleError
        No buildable design (:class:`~synth.manufacture.buildable.ExportInfeasible`: what would do, and the
        verified changes of an infeasible solve with the stock parts in ``suggestions``).
    """

    if material is not None:
        check_material(material)
    problem = with_sized_pins(problem_of(source))
    material, wire_note = preferred_wire(problem, material, DEFAULT_MATERIAL)  # DH for a cyclic [duty]
    optimum = problem.design
    if redesign:
        b = make_buildable(problem, optimum, material=material, catalogue=catalogue)
    else:
        b = realise(problem, optimum, material=material, catalogue=catalogue)
    assert b.registry is not None  # build always gives the spring's export registry
    ev = evaluate(b.problem, b.design, registry=b.registry)  # the registry with the spring's least working length
    ev_opt = evaluate(problem, optimum)
    stroke = problem.requirements.stroke
    chosen = b.chosen  # the spring, or the spring of each group of a design of more groups
    geometry = built_geometry(b.problem, b.design, chosen)  # seats, swing, collision, assemblies' inertia
    # the spring's checks hold the built bodies' (seats, neighbours, pins, housing): the realisation ranks with them
    checks = tuple(ev.checks) + tuple(b.spring_checks) + stock_checks(b.problem, b.design, b.registry)
    fat = fatigue.analyse(b.problem, b.design, chosen)  # the springs and the bar under [duty] (none without)
    checks += fat.checks
    spec = tolerances.spec_for(b.problem, b.design, chosen, b.registry)
    tol = tolerances.analyse(b.design, spec)
    verdict = None
    if verify and problem.dynamics is not None:
        from synth.verification import verify as run_verify  # lazy: python-control (start-up time)

        # the spring assemblies' inertia added to J1 and J2 (synth.model.assembly)
        with_assemblies = b.problem.replace(dynamics=geometry.dynamics(b.problem.dynamics))
        verdict = run_verify(with_assemblies, b.design, skip_simulation=not simulate)
    sheet = make_sheet(
        problem,
        b,
        ev,
        ev_opt,
        services(chosen, b.design, stroke) if b.design.more_groups else service(b.spring, b.design, stroke),
        checks,
        tol,
        verdict,
        problem.path,
        synth.__version__,
        geometry=geometry,
        fatigue=fat,
        extra_notes=(wire_note,) if wire_note else (),
    )
    return ExportResult(sheet=sheet, build=b, evaluation=ev, checks=checks, tolerance=tol, verdict=verdict)


__all__ = [
    "DEFAULT_MATERIAL",
    "FORMATS",
    "ExportInfeasible",
    "ExportResult",
    "check_formats",
    "check_material",
    "export",
    "problem_of",
]
