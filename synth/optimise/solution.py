"""The result of ``synth solve``: the optimum, its dense evaluation and the constraint report."""

from __future__ import annotations

from dataclasses import dataclass, field

from synth.checks import checks_table
from synth.evaluation import UNITS_LINE, Evaluation, design_table
from synth.model import lsm
from synth.report import fmt, table
from synth.result import ResultMixin, json_result

OBJECTIVE_NAMES = {
    "force_error_max": "max force error over the stroke",
    "force_error_rms": "RMS force error",
    "force_error_built": "built force error |FE| + H over the stroke",
    "spring_energy": "largest spring energy",
    "weighted": "weighted normalised sum",
    "phase_one_violation": "phase one: summed violation (scaled)",
    "none": "none",
}
OBJECTIVE_UNITS = {
    "force_error_max": "N",
    "force_error_rms": "N",
    "force_error_built": "N",
    "spring_energy": "J",
    "weighted": "1",
    "phase_one_violation": "1",
    "none": "1",
}


@dataclass(frozen=True, repr=False)
class Solution(ResultMixin):
    """The outcome of a synthesis.

    Attributes
    ----------
    status : str
        "optimal", "infeasible" or "failed".
    evaluation : Evaluation
        Dense evaluation of the design (the optimum, or phase one's least-violation point).
    objective : float
        The objective in SI (max or RMS force error in N, spring energy in J, or the weighted
        normalised sum).
    objective_kind : str
        What ``objective`` measures.
    ipopt_status : str
        IPOPT's return status of the solve that decided.
    iterations : int
        IPOPT iterations of all solves together.
    solve_time_s : float
        Wall time of the whole synthesis, s.
    starts : int
        Multi-start count.
    starts_converged : int
        Starts that converged.
    refinements : int
        Rounds of adding samples after a dense-check violation.
    checks : tuple of Check
        The constraint report: every requirement on the dense grid (the evaluation's checks)
        with the NLP multipliers of its rows.
    conflicts : tuple of dict
        For "infeasible": [{"name", "violation", "unit", "key"}] of phase one, largest first.
    message : str
        One line for the user.
    extra : dict
        More JSON-able solver facts (for "infeasible": the binding requirements; once searched, the
        suggestions and what the search found: see :attr:`suggestions`).
    internals : dict
        The raw IPOPT result and the LSMProgram (for warm starts); from ``synth.solve``, "suggest":
        the search :attr:`suggestions` runs on first access; not serialised.

    Examples
    --------
    >>> import synth
    >>> sol = synth.solve("problems/liu2018.toml")
    >>> sol.status  # doctest: +SKIP
    'optimal'
    """

    status: str
    evaluation: Evaluation
    objective: float
    objective_kind: str
    ipopt_status: str
    iterations: int
    solve_time_s: float
    starts: int
    starts_converged: int
    refinements: int
    checks: tuple
    conflicts: tuple = ()
    message: str = ""
    extra: dict = field(default_factory=dict)
    internals: dict = field(default_factory=dict, compare=False)

    @property
    def design(self):
        """The design found (the optimum, or phase one's least-violation point), SI.

        Examples
        --------
        >>> sol.design  # doctest: +SKIP
        Design(T_prime=2.52 N*m/deg, ...)
        """
        return self.evaluation.design

    @property
    def problem(self):
        """The problem solved.

        Examples
        --------
        >>> sol.problem.name  # doctest: +SKIP
        'liu2018'
        """
        return self.evaluation.problem

    @property
    def constraints(self) -> tuple:
        """The constraint report (the checks with their multipliers).

        Examples
        --------
        >>> [c.name for c in sol.constraints][:2]  # doctest: +SKIP
        ['required_force', 'torsion_bar_rate']
        """
        return self.checks

    @property
    def passed(self) -> bool:
        """True when the status is "optimal".

        Examples
        --------
        >>> sol.passed  # doctest: +SKIP
        True
        """
        return self.status == "optimal"

    def check(self, name: str):
        """The constraint report's check of a requirement, by name.

        Parameters
        ----------
        name : str
            The requirement's name.

        Returns
        -------
        Check
            Its check, with the NLP multiplier.

        Raises
        ------
        StopIteration
            When no check has that name.

        Examples
        --------
        >>> sol.check("stability").passed  # doctest: +SKIP
        True
        """
        return next(c for c in self.checks if c.name == name)

    def _summary(self) -> tuple:
        m = self.evaluation.metrics
        figures = [
            ("objective", fmt(self.objective, OBJECTIVE_UNITS.get(self.objective_kind, "1"), 4)),
            ("max force error (stroke)", fmt(m["max_force_error"], "N", 4)),
            ("spring energy (max)", fmt(m["spring_energy_max"], "J", 4)),
            ("stiffness K(0)", fmt(m["stiffness_at_zero"], "N/rad", 4)),
            ("IPOPT", f"{self.ipopt_status}, {self.iterations} iterations, {self.starts} starts"),
            ("time", f"{self.solve_time_s * 1e3:.0f} ms"),
        ]
        failing = [(c["name"], f"violated by {fmt(c['violation'], c['unit'], 4)}") for c in self.conflicts]
        failing += [(c.name, c.describe()) for c in self.checks if not c.passed and c.name not in dict(failing)]
        if self.message:
            figures.append(("message", self.message))
        return f"Solution {self.problem.name}", self.status, self.passed, figures, failing

    @property
    def suggestions(self) -> list:
        """For "infeasible": the verified changes that make it solve (the objects ``synth solve --json`` writes
        as ``solver.suggestions``): single changes of one limit, or, when none suffices, pairs (``kind``
        "pair", both keys in ``changes``); [] for any other status. For a solution of ``synth.solve`` they are
        searched on first access (trial solves: about 1-3 s when a single change suffices, 5-15 s when pairs
        are searched), then kept in ``extra`` with ``single_change_suffices`` and ``suggestions_note``, so
        ``to_json()`` and ``report()`` show them from then on. ``synth.suggest`` searches with a count and a
        progress callable.

        Examples
        --------
        >>> [s['key'] for s in sol.suggestions]  # doctest: +SKIP
        ['requirements.stroke']
        """
        if self.status != "infeasible":
            return []
        if "suggestions" not in self.extra and callable(self.internals.get("suggest")):
            self.internals["suggest"](self)  # synth.suggest with the problem bound, put there by synth.solve
        return self.extra.get("suggestions", [])

    def suggestion_hint(self) -> str:
        """What to try, for the one-line failure message.

        Returns
        -------
        str
            ``"; try KEY = VALUE"`` or the search's note; "" when nothing was searched.

        Examples
        --------
        >>> sol.suggestion_hint()  # doctest: +SKIP
        '; try requirements.stroke = 12'
        """
        return suggestion_hint(self.extra)

    def __repr__(self) -> str:
        m = self.evaluation.metrics
        return (
            f"<Solution {self.evaluation.problem.name}: {self.status} ({self.ipopt_status}); "
            f"objective {fmt(self.objective, OBJECTIVE_UNITS.get(self.objective_kind, '1'))}, "
            f"max force error {fmt(m['max_force_error'], 'N')}, spring energy {fmt(m['spring_energy_max'], 'J')}; "
            f"{self.starts} starts, {self.iterations} iterations, {self.solve_time_s * 1e3:.0f} ms>"
        )

    def solver_json(self) -> dict:
        """The ``"solver"`` object of ``synth solve --json``.

        Returns
        -------
        dict
            Status, objective, counts, the constraint report, conflicts, message and the extra facts.

        Examples
        --------
        >>> sol.solver_json()["status"]  # doctest: +SKIP
        'optimal'
        """
        return {
            "status": self.status,
            "objective": self.objective,
            "objective_kind": self.objective_kind,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "starts": self.starts,
            "starts_converged": self.starts_converged,
            "ipopt_status": self.ipopt_status,
            "refinements": self.refinements,
            "constraints": [c.to_json() for c in self.checks],
            "dense_check": [
                {"name": c.name, "ok": c.passed, "margin": c.to_json()["margin"], "unit": c.unit} for c in self.checks
            ],
            "conflicts": list(self.conflicts),
            "message": self.message,
            **self.extra,
        }

    @json_result
    def to_json(self) -> dict:
        """The ``synth solve --json`` object: the evaluate JSON of the design plus "solver".

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null).

        Examples
        --------
        >>> sol.to_json()["solver"]["status"]  # doctest: +SKIP
        'optimal'
        """
        out = self.evaluation.to_json()
        out["solver"] = self.solver_json()
        return out

    def to_pandas(self, what: str = "checks"):
        """The solution as a table.

        Parameters
        ----------
        what : {"checks", "curves", "metrics"}
            ``"checks"``: the constraint report, one row per requirement, SI, with multipliers;
            ``"curves"`` or ``"metrics"``: of the design's evaluation.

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
        >>> sol.to_pandas("checks").loc["stability", "passed"]  # doctest: +SKIP
        True
        """
        import pandas as pd  # lazy: pandas (start-up time)

        if what == "checks":
            return pd.DataFrame([c.to_json() for c in self.checks]).set_index("name")
        return self.evaluation.to_pandas(what)

    def plot(self) -> dict:
        """The evaluation figures of the design, by file name (:meth:`Evaluation.plot`).

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            Figures of their own (not pyplot's).

        Examples
        --------
        >>> sorted(sol.plot())[:1]  # doctest: +SKIP
        ['energies.png']
        """
        return self.evaluation.plot()

    def _band_lines(self) -> list:
        """The K_ACFS(0) band the stiffness bound and the model loop's window leave, in N/deg and in um of
        l_st (K is affine in l_st): what a build's setting of the installed length must hold."""
        band = _stiffness_band(self.checks)
        if band is None or self.status != "optimal":
            return []
        low, high = band
        d = self.design
        per_m = float(lsm.stiffness(d.replace(l_st=d.l_st + 1e-4), 0.0) - lsm.stiffness(d, 0.0)) / 1e-4
        width = high - low
        um = f", {abs(width / per_m) * 1e6:.3g} um of l_st" if per_m else ""
        return [
            f"K_ACFS(0) band left by the stiffness bound and the model loop: {fmt(low, 'N/rad')} to "
            f"{fmt(high, 'N/rad')} ({fmt(width, 'N/rad')} wide{um}; synth export checks that builds hold it)"
        ]

    def _controller_lines(self) -> list:
        """The controller designed with the mechanism ([objective] controller = "free"), beside the file's."""
        designed = self.extra.get("controller", {})
        if not designed.get("codesigned"):
            return []
        rows = [
            [name, f"{designed['file'][name]:.6g}", f"{designed['designed'][name]:.6g}", unit]
            for name, unit in (
                ("P", "(rad/s)/N"),
                ("D", "(rad/s)/(N/s)"),
                ("N", "rad/s"),
                ("correction_zero_time", "s"),
                ("correction_pole_time", "s"),
            )
        ]
        return [
            "",
            'Controller designed with the mechanism ([objective] controller = "free"; solution.json\'s [controller])',
            table(["parameter", "file", "designed", "unit"], rows),
        ]

    def report(self) -> str:
        """Readable report (engineering units: mm, deg, N, N/deg, N*m/deg, MPa, J).

        Returns
        -------
        str
            Text whose tables are Markdown: objective, design, requirements, conflicts and suggestions.

        Examples
        --------
        >>> print(sol.report())  # doctest: +SKIP
        synth solve: liu2018: optimal ...
        """
        ev = self.evaluation
        lines = [f"synth solve: {ev.problem.name}: {self.status} ({self.ipopt_status})", UNITS_LINE, ""]
        lines.append(
            f"objective: {OBJECTIVE_NAMES.get(self.objective_kind, self.objective_kind)} "
            f"{fmt(self.objective, OBJECTIVE_UNITS.get(self.objective_kind, '1'))}"
        )
        m = ev.metrics
        rated = ev.problem.requirements.rated_force
        which = (
            "the optimum"
            if self.status == "optimal"
            else "the least-violation point of phase one"
            if self.status == "infeasible"
            else "the last iterate"
        )
        lines.append(
            f"{which}: max force error {fmt(m['max_force_error'], 'N')} over the stroke "
            f"({m['max_force_error'] / rated:.2%} of the rated force), "
            f"{fmt(m['max_force_error_window'], 'N')} over the control window; "
            f"spring energy {fmt(m['spring_energy_max'], 'J')}"
        )
        if ev.problem.hinges is not None:
            lines.append(
                f"built unit ({ev.problem.hinges.bearing} hinges): hysteresis up to {fmt(m['hysteresis_max'], 'N')}, "
                f"force error |FE| + H {fmt(m['max_force_error_built'], 'N')} over the stroke, "
                f"{fmt(m['max_force_error_built_window'], 'N')} over the control window"
            )
        lines.append(
            f"starts {self.starts}, converged {self.starts_converged}, IPOPT iterations {self.iterations}, "
            f"refinements {self.refinements}, time {self.solve_time_s * 1e3:.1f} ms"
        )
        if self.message:
            lines.append(self.message)
        lines += [
            "",
            "Design",
            design_table(ev.design),
            "",
        ]
        lines += [
            f"Requirements (dense re-check on {len(ev.curve['q'])} points; multiplier: the change of the "
            "normalised objective per SI unit of the limit, positive where an upper limit binds)",
            checks_table(self.checks, multipliers=True),
            "",
        ]
        bad = [c.name for c in self.checks if not c.passed]
        lines.append("Dense re-check: " + ("every requirement holds" if not bad else "VIOLATED: " + ", ".join(bad)))
        lines += self._band_lines() + self._controller_lines()
        if self.conflicts:
            lines.append("Requirements that cannot be met together (phase one, least violation):")
            for c in self.conflicts:
                lines.append(
                    f"  {c['name']}: violated by {fmt(c['violation'], c['unit'])}"
                    + (f" (limit from {c['key']})" if c.get("key") else "")
                )
        lines += suggestions_lines(self.extra)
        return "\n".join(lines)


def _stiffness_band(checks) -> tuple | None:
    """(lowest, highest) K_ACFS(0) the checks allow (stability's and the loop window's limits), N/rad."""
    by = {c.name: c for c in checks}
    if "loop_stiffness_max" not in by:
        return None
    low = max(by[n].limit for n in ("stability", "loop_stiffness_min") if n in by)
    return low, by["loop_stiffness_max"].limit


def toml_value(value) -> str:
    """A suggested value as the problem file writes it: a quoted quantity, or a bare number."""
    return f'"{value}"' if isinstance(value, str) else f"{value:g}"


def suggestion_hint(extra: dict) -> str:
    """``"; try KEY = VALUE"`` of the first verified change kept in a solution's ``extra`` (both keys of a pair), the
    search's note when none was verified, "" when nothing was searched (the springs' and the cam's solutions)."""
    found = extra.get("suggestions")
    if found is None:
        return ""
    if not found:
        return "; " + extra.get("suggestions_note", "no verified change")
    changes = found[0].get("changes") or [found[0]]
    hint = "; try " + " and ".join(f"{c['key']} = {toml_value(c['value'])}" for c in changes)
    return hint + (" (no single change suffices)" if len(changes) > 1 else "")


def suggestions_lines(extra: dict) -> list:
    """The report's lines on the suggestions kept in a solution's ``extra`` ([] when none were searched)."""
    if "suggestions" not in extra:
        return []
    found, note = extra["suggestions"], extra.get("suggestions_note", "")
    if not found:
        return [f"No verified change: {note}." if note else "No verified change."]

    def line(s):
        changes = s.get("changes") or [s]
        text = " and ".join(f"{c['key']} = {toml_value(c['value'])}" for c in changes)
        return f"  {text}  (max force error then {s['max_force_error']:.4g} N)" + (
            f"; {s['note']}" if s.get("note") else ""
        )

    if extra.get("single_change_suffices", True):
        head = "To make it feasible, change one of (each verified by a solve):"
    else:
        tried = extra.get("suggestions_tried", {})
        head = (
            f"No single change suffices ({tried.get('single', '?')} limits tried, none solves alone). To make it "
            f"feasible, change both keys of one of these pairs (each pair verified by a solve; "
            f"{tried.get('pair', '?')} pairs tried):"
        )
    return [head] + [line(s) for s in found]
