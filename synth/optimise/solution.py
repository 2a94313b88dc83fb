"""The result of ``synth solve``: the optimum, its dense evaluation and the constraint report."""

from __future__ import annotations

from dataclasses import dataclass, field

from synth.evaluate import Evaluation
from synth.report import DESIGN_UNITS, fmt, table


@dataclass(frozen=True)
class ConstraintReport:
    """One named constraint family at the optimum (the worst of its rows), SI.

    ``multiplier`` is the sum of the family's IPOPT multipliers divided by the row scale: the
    change of the normalised objective per SI unit of the limit (positive: an upper limit binds).
    """

    name: str
    value: float
    lower: float | None
    upper: float | None
    margin: float
    active: bool
    multiplier: float
    unit: str

    def to_json(self) -> dict:
        return {"name": self.name, "value": self.value, "lower": self.lower, "upper": self.upper,
                "margin": self.margin, "active": self.active, "multiplier": self.multiplier, "unit": self.unit}


@dataclass(frozen=True)
class Solution:
    """The outcome of a synthesis.

    Attributes
    ----------
    status : "optimal" | "infeasible" | "failed"
    evaluation : dense evaluation of the design (the optimum, or phase one's least-violation point)
    objective : the objective in SI (max or RMS force error in N, spring energy in J, or the weighted
        normalised sum)
    objective_kind : what ``objective`` measures
    ipopt_status : IPOPT's return status of the solve that decided
    iterations, solve_time_s : of all IPOPT solves together, and wall time of the whole synthesis
    starts, starts_converged : multi-start counts
    refinements : rounds of adding samples after a dense-check violation
    constraints : ConstraintReport per family
    dense_check : the evaluate checks plus the caps on the dense grid, as (name, ok, margin, unit)
    conflicts : for "infeasible": [{"name", "violation", "unit"}] of phase one, largest first
    message : one line for the user
    extra : more JSON-able solver facts (for "infeasible": the binding requirements)
    internals : the raw IPOPT result and the LSMProgram (for warm starts), not serialised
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
    constraints: tuple
    dense_check: tuple = ()
    conflicts: tuple = ()
    message: str = ""
    extra: dict = field(default_factory=dict)
    internals: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def design(self):
        return self.evaluation.design

    def solver_json(self) -> dict:
        return {
            "status": self.status, "objective": self.objective, "objective_kind": self.objective_kind,
            "iterations": self.iterations, "solve_time_s": self.solve_time_s, "starts": self.starts,
            "starts_converged": self.starts_converged, "ipopt_status": self.ipopt_status,
            "refinements": self.refinements, "constraints": [c.to_json() for c in self.constraints],
            "dense_check": [{"name": n, "ok": ok, "margin": m, "unit": u} for n, ok, m, u in self.dense_check],
            "conflicts": list(self.conflicts), "message": self.message, **self.extra,
        }

    def to_json(self) -> dict:
        """The ``synth solve --json`` object: the evaluate JSON of the design plus "solver"."""
        out = self.evaluation.to_json()
        out["solver"] = self.solver_json()
        return out

    def report(self) -> str:
        """Readable report (engineering units: mm, deg, N, N/deg, N*m/deg, MPa, J)."""
        ev = self.evaluation
        lines = [f"synth solve: {ev.problem.name}: {self.status} ({self.ipopt_status})",
                 "units: lengths mm, angles deg, forces N, stiffness N/deg, stress MPa, energy J", ""]
        unit = {"force_error_max": "N", "force_error_rms": "N", "spring_energy": "J"}.get(self.objective_kind, "1")
        lines.append(f"objective ({self.objective_kind}): {fmt(self.objective, unit)}")
        m = ev.metrics
        lines.append(f"max force error {fmt(m['max_force_error'], 'N')} over the stroke, "
                     f"{fmt(m['max_force_error_window'], 'N')} over the control window; "
                     f"spring energy {fmt(m['spring_energy_max'], 'J')}")
        lines.append(f"starts {self.starts}, converged {self.starts_converged}, IPOPT iterations {self.iterations}, "
                     f"refinements {self.refinements}, time {self.solve_time_s * 1e3:.1f} ms")
        if self.message:
            lines.append(self.message)
        lines += ["", "Design", table(["parameter", "value"],
                                      [[k, fmt(v, DESIGN_UNITS[k])] for k, v in ev.design.to_dict().items()]), ""]
        rows = [[c.name, fmt(c.value, c.unit), fmt(c.lower, c.unit), fmt(c.upper, c.unit), fmt(c.margin, c.unit),
                 "active" if c.active else "", f"{c.multiplier:.4g}"] for c in self.constraints]
        lines += ["Constraints (worst sample of each family)",
                  table(["constraint", "value", "lower", "upper", "margin", "active", "multiplier"], rows), ""]
        if self.dense_check:
            bad = [n for n, ok, _, _ in self.dense_check if not ok]
            lines.append("Dense re-check (%d points): %s" % (
                len(ev.curve["q"]), "every constraint holds" if not bad else "VIOLATED: " + ", ".join(bad)))
        if self.conflicts:
            lines.append("Requirements that cannot be met together (phase one, least violation):")
            for c in self.conflicts:
                lines.append(f"  {c['name']}: violated by {fmt(c['violation'], c['unit'])}")
        return "\n".join(lines)
