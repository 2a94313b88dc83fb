"""From the continuous optimum to a buildable design: stock torsion bar, a real spring, re-optimised.

The procedure (the paper's section 2.2.6 steps 3 and 6, done by the NLP instead of by hand):

1. Torsion bar: the diameter is rounded up to the next stock size (the stress limit, Eq. 33, makes
   rounding down infeasible); its length is then re-solved for the rate by the NLP's torsion-bar
   equality (Eq. 34). When the stock bar forces a stiffer bar than the optimum's (its length at the
   limit), a spring-energy cap of ``[objective]`` is scaled by the same ratio, so the design keeps
   its ratio to the ideal energy 1/2 T' q_H^2; the sheet says so.
2. An intermediate optimum with the stock bar gives the spring rate to design for.
3. Spring candidates: every wire of the series with active coils in 0.5 steps and the mean diameter
   solved for the rate (rounded to 0.1 mm), or every spring of a catalogue. Each candidate's
   pre-check uses the intermediate design (its own checks and the registry's load window and
   least working length, :data:`~synth.manufacture.springs.PRECHECK`, for every candidate at once
   through :func:`synth.requirements.evaluate_population`); the best few (by practical index, then
   mass) are re-optimised with the spring's k, l0, F_max and least working length fixed, the torsion-bar
   diameter and the hinge radii fixed, and l_st, q_st, T', L_tor and phi (where free) free. They are
   ranked by all their checks passing (the spring's own and every requirement of
   :func:`~synth.manufacture.springs.export_registry`), then the objective, then mass.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from synth.errors import InfeasibleError
from synth.manufacture import stock
from synth.manufacture.hinges import neighbour_distance
from synth.manufacture.springs import (
    PRECHECK,
    SpringDesign,
    catalogue_spring,
    export_registry,
    rank_key,
    spring_checks,
    springs_with,
    wire_series_candidates,
)
from synth.materials import SPRING_WIRES
from synth.model import torsion_bar
from synth.model.design import Design
from synth.optimise.solve import solve
from synth.problem.types import Problem
from synth.requirements import Registry, evaluate_checks, evaluate_population


@dataclass(frozen=True)
class Candidate:
    """One spring re-optimised in its LSM."""

    spring: SpringDesign
    status: str
    objective: float
    design: Design | None
    spring_checks: tuple
    requirement_checks: tuple = ()
    problem: Problem | None = field(default=None, repr=False)
    solution: object = field(default=None, repr=False)

    @property
    def checks(self) -> tuple:
        """The spring's own checks and every requirement of its export registry."""
        return tuple(self.spring_checks) + tuple(self.requirement_checks)

    @property
    def passed(self) -> bool:
        return self.status == "optimal" and all(c.passed for c in self.checks)

    def to_json(self) -> dict:
        return {
            "spring": self.spring.label(),
            "origin": self.spring.origin,
            "status": self.status,
            "objective": self.objective if math.isfinite(self.objective) else None,
            "mass": self.spring.mass,
            "rate": self.spring.rate,
            "passed": self.passed,
            "failed_checks": [c.name for c in self.checks if not c.passed],
        }


@dataclass(frozen=True)
class Buildable:
    """The buildable design and how it was reached.

    Attributes
    ----------
    problem : the problem of the buildable design (spring F_max and compression limit, fixed
        variables, scaled caps), whose ``design`` is the buildable design
    design : the buildable design, SI
    spring : the chosen spring;  spring_checks : its own checks in the LSM (index, stress, buckling, ...;
        its load window and least working length are requirements of ``registry``)
    registry : the requirements the design is checked against (:func:`~synth.manufacture.springs.export_registry`)
    bar_diameter : the stock diameter;  bar_source : the stock list
    optimum : the continuous optimum it started from;  optimum_problem : its problem
    candidates : every re-optimised candidate, ranked
    notes : what the procedure changed (caps scaled, ...), one line each
    """

    problem: Problem
    design: Design
    spring: SpringDesign
    spring_checks: tuple
    bar_diameter: float
    optimum: Design
    optimum_problem: Problem
    candidates: tuple
    notes: tuple = ()
    registry: Registry | None = None


def fixed(problem: Problem, **values) -> Problem:
    """The problem with some design parameters fixed (``[variables]``), SI."""
    variables = dict(problem.variables)
    variables.update({k: (float(v), float(v), float(v)) for k, v in values.items()})
    return dataclasses.replace(problem, variables=variables)


def _solve(problem: Problem, start: Design):
    """Re-optimise from ``start``: one warm start, then the problem's multistart if it fails."""

    one = dataclasses.replace(problem, design=start, solver=dataclasses.replace(problem.solver, multistart=1))
    sol = solve(one)
    if sol.status != "optimal":
        sol = solve(dataclasses.replace(problem, design=start))
    return sol


def _with_spring(problem: Problem, spring: SpringDesign) -> Problem:
    return fixed(
        dataclasses.replace(problem, springs=springs_with(problem.springs, spring)),
        k=spring.rate,
        l0=spring.free_length,
    )


class _WithSprings:
    """A problem with another ``[springs]``, as the registry's limits read it (the pre-check of many
    candidates: not validated, never solved; the chosen candidates get a validated problem)."""

    def __init__(self, problem: Problem, springs):
        self._problem, self.springs = problem, springs

    def __getattr__(self, name):
        return getattr(self._problem, name)


def _trial(base: Design, sp: SpringDesign) -> Design:
    """The intermediate design with the spring's rate and free length, at the same preload."""
    return base.replace(k=sp.rate, l_st=sp.free_length - (base.l0 - base.l_st) * base.k / sp.rate, l0=sp.free_length)


def precheck(problem: Problem, base: Design, pool, room, points: int = 201) -> list:
    """The names of the failed pre-checks of each candidate spring in the intermediate LSM ``base``: its own
    checks and the registry's :data:`~synth.manufacture.springs.PRECHECK` requirements (their values for
    every candidate through one population evaluation, each tested against the candidate's limits)."""
    if not pool:
        return []
    stroke = problem.requirements.stroke
    trials = [_trial(base, sp) for sp in pool]
    values = evaluate_population(problem, trials, points, registry=export_registry(pool[0]))
    out = []
    for i, (sp, trial) in enumerate(zip(pool, trials, strict=True)):
        bad = [c.name for c in spring_checks(sp, trial, stroke, room, points=points) if not c.passed]
        registry, limits = export_registry(sp), _WithSprings(problem, springs_with(problem.springs, sp))
        bad += [name for name in PRECHECK if not registry[name].passes(limits, values[name][i])]
        out.append(bad)
    return out


def stock_bar_problem(problem: Problem, optimum: Design, bar_series=stock.BAR_DIAMETERS):
    """The problem with the torsion bar at the next stock diameter and the hinge radii fixed; notes."""
    d = stock.next_stock(optimum.d, bar_series)
    out = fixed(problem, d=d, e=optimum.e, r=optimum.r)
    notes = [f"torsion bar diameter {optimum.d * 1e3:.4g} mm rounded up to the stock {d * 1e3:g} mm"]
    obj = problem.objective
    t_min = torsion_bar.rate_from_geometry(
        problem.torsion_bar.shear_modulus, d, problem.envelope.torsion_bar_length_max
    )
    if obj.spring_energy_max is not None and t_min > optimum.T_prime:
        ratio = t_min / optimum.T_prime
        cap = obj.spring_energy_max * ratio
        out = dataclasses.replace(out, objective=dataclasses.replace(obj, spring_energy_max=cap))
        notes.append(
            f"objective.spring_energy_max scaled by {ratio:.5f} to {cap:.5g} J: the stock bar at its longest "
            f"is stiffer than the optimum's (T' >= {math.degrees(1) ** -1 * t_min:.5g} N*m/deg)"
        )
    return out, d, notes


def build(
    problem: Problem,
    optimum: Design,
    material: str = "EN10270-1-SH",
    catalogue=None,
    keep: int = 4,
    wire_series=stock.WIRE_DIAMETERS,
) -> Buildable:
    """Make the optimum buildable (see the module docstring).

    Parameters
    ----------
    problem : the problem of the optimum
    optimum : the continuous optimum, SI
    material : spring wire for a designed spring (a key of :data:`synth.materials.SPRING_WIRES`)
    catalogue : path of a spring catalogue CSV, or None to design the spring from ``wire_series``
    keep : candidates re-optimised

    Raises
    ------
    InfeasibleError
        When no candidate spring passes its checks in a re-optimised LSM.
    """
    notes = []
    bar_problem, d_bar, bar_notes = stock_bar_problem(problem, optimum)
    notes += bar_notes
    inter = _solve(
        bar_problem,
        optimum.replace(
            d=d_bar, L_tor=torsion_bar.length_for_rate(problem.torsion_bar.shear_modulus, d_bar, optimum.T_prime)
        ),
    )
    if inter.status != "optimal":
        raise InfeasibleError(
            f"{problem.path}: with the stock torsion bar ({d_bar * 1e3:g} mm) the problem is "
            f"{inter.status}: {inter.message}"
        )
    base = inter.design
    stroke = problem.requirements.stroke
    room = neighbour_distance(base, stroke)
    if catalogue is None:
        wire = SPRING_WIRES[material]
        pool = wire_series_candidates(wire, base.k, base.l0, wire_series)
        source = f"{wire.name} wire ({stock.WIRE_SOURCE})"
    else:
        items = stock.read_catalogue(catalogue)
        pool = [catalogue_spring(it, SPRING_WIRES[it.material]) for it in items]
        source = f"catalogue {catalogue}"

    failing: dict = {}
    failed = precheck(bar_problem, base, pool, room)  # in the intermediate LSM, each spring's rate and length
    for bad in failed:
        for name in bad:
            failing[name] = failing.get(name, 0) + 1
    viable = sorted((sp for sp, bad in zip(pool, failed, strict=True) if not bad), key=rank_key)
    if catalogue is not None and not viable:  # a catalogue is small: re-optimise the nearest rates anyway
        viable = sorted(pool, key=lambda sp: abs(math.log(sp.rate / base.k)))
    chosen = viable[:keep]
    if not chosen:
        most = ", ".join(
            f"{name} ({count} of {len(pool)})" for name, count in sorted(failing.items(), key=lambda kv: -kv[1])[:3]
        )
        hint = ""
        if "spring_load_min" in failing or "spring_load_max" in failing:
            hint = (
                "; the load window follows springs.max_load: a spring whose own F_max suits the preload, or "
                "another springs.max_load and re-solve"
            )
        raise InfeasibleError(
            f"{problem.path}: no spring of {source} passes index, stress, least working length, "
            f"buckling, load window and clearance for k = {base.k * 1e-3:.4g} N/mm; most often "
            f"failed: {most or 'none'}; try catalogue=CSV, another material=...{hint}"
        )
    candidates = []
    for sp in chosen:
        pb = _with_spring(bar_problem, sp)
        sol = _solve(pb, _trial(base, sp))
        design = sol.design if sol.status == "optimal" else None
        own, required = (), ()
        if design is not None:
            own = spring_checks(sp, design, stroke, neighbour_distance(design, stroke))
            required = evaluate_checks(pb, design, registry=export_registry(sp))
        candidates.append(
            Candidate(
                sp,
                sol.status,
                float(sol.objective),
                design,
                own,
                required,
                dataclasses.replace(pb, design=design) if design is not None else None,
                sol,
            )
        )
    candidates.sort(
        key=lambda c: (
            not c.passed,
            round(c.objective, 1) if math.isfinite(c.objective) else math.inf,
            *rank_key(c.spring),
        )
    )
    best = candidates[0]
    if not best.passed:
        why = "; ".join(
            f"{c.spring.label()}: {c.status}"
            + (
                f", fails {', '.join(x.name for x in c.checks if not x.passed)}"
                if any(not x.passed for x in c.checks)
                else ""
            )
            for c in candidates
        )
        raise InfeasibleError(f"{problem.path}: no spring of {source} passes its checks in a re-optimised LSM ({why})")
    assert best.problem is not None and best.design is not None  # passed: solved optimal, so both are set
    notes.append(
        f"spring {source}: {len(pool)} candidates, {len(viable)} pass the pre-check, {len(chosen)} re-optimised"
    )
    return Buildable(
        best.problem,
        best.design,
        best.spring,
        best.spring_checks,
        d_bar,
        optimum,
        problem,
        tuple(candidates),
        tuple(notes),
        export_registry(best.spring),
    )
