"""From a design to a buildable one: stock torsion bar and a real spring, the given design kept or re-optimised.

Two procedures. :func:`realise` (the default of ``synth export``) keeps the design it is given: it
realises the given k, l0, e, r and phi with stock parts and re-adjusts only what a workshop adjusts,
and states each change (:class:`Change`):

1. Torsion bar: the diameter is rounded up to the next stock size (the stress limit, Eq. 33, makes
   rounding down unsafe) and cut to the length that keeps the given T' (Eq. 34); when that length
   exceeds ``envelope.torsion_bar_length_max`` the bar is cut to the longest allowed and is stiffer.
2. Spring: every wire of the series with active coils in 0.5 steps and the mean diameter solved for
   the given rate (rounded to 0.1 mm, so the rate is within that rounding), the given free length;
   or the springs of a catalogue whose rate is within their own rate tolerance of the given one.
3. Settings: the installed length l_st for the given K_ACFS(0) (K is affine in l_st), raised where
   needed to meet ``min_stiffness`` over the control window; the pre-twist q_st for the rated force.
4. The springs that realise the design (their own checks, the load window and coil bind pass in the
   realised LSM) are ranked by :data:`KEEP_RULE`; when none does, an :class:`ExportInfeasible` says
   what fails most often and what spring would realise it.

:func:`build` (``--redesign``) re-optimises the LSM around stock parts
(the paper's section 2.2.6 steps 3 and 6, done by the NLP instead of by hand):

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
   ranked by :data:`REDESIGN_RULE`. When the problem with the stock bar is infeasible, the verified
   changes of :mod:`synth.optimise.suggest` for that problem come with the error.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from synth.errors import InfeasibleError, ProblemError
from synth.manufacture import stock
from synth.manufacture.hinges import built_geometry, group_rooms, neighbour_distance
from synth.manufacture.springs import (
    NEIGHBOUR_CLEARANCE,
    PRACTICAL_INDEX,
    PRECHECK,
    SpringDesign,
    catalogue_spring,
    export_registry,
    for_group,
    group_springs,
    is_cyclic,
    part_checks,
    rank_key,
    service_of,
    spring_checks,
    springs_with,
    wire_series_candidates,
)
from synth.manufacture.tolerances import WINDOW_POINTS, stiffness_and_slope
from synth.materials import SPRING_WIRES
from synth.model import lsm, torsion_bar
from synth.model.design import DESIGN_VECTOR_FIELDS, Design
from synth.optimise.solve import solve
from synth.optimise.suggest import suggestions
from synth.problem.types import Problem
from synth.report import fmt
from synth.requirements import DEFAULT, DENSE_POINTS, Registry, evaluate_checks, evaluate_population, grid

#: How :func:`realise` ranks the springs that realise the given design (the sheet states it).
KEEP_RULE = (
    "springs whose every check passes first; then those with an index in the practical range "
    f"{PRACTICAL_INDEX[0]:g}-{PRACTICAL_INDEX[1]:g} first, then the block-safe ones (solid stress <= 0.56 R_m), "
    "then the lighter (from a catalogue: after the checks, the rate nearest the given one first)"
)
#: How :func:`build` ranks the re-optimised candidates (the sheet states it).
REDESIGN_RULE = (
    "candidates whose every check passes first; then the objective of the re-optimised LSM rounded to one "
    "decimal (0.1 N for a force error, 0.1 J for an energy: closer values count as equal), then an index in the "
    f"practical range {PRACTICAL_INDEX[0]:g}-{PRACTICAL_INDEX[1]:g} first, then block-safe ones first, then the lighter"
)
#: A catalogue spring realises a rate within its own rate tolerance of it, or within this when the
#: catalogue gives none (the +-10 % common for stock springs).
CATALOGUE_RATE_MATCH = 0.10


class ExportInfeasible(InfeasibleError):
    """No buildable design: the message says why and what would do; ``suggestions`` are the verified
    changes of :func:`synth.optimise.suggest.suggestions` where a solve with the stock parts was infeasible."""

    def __init__(self, message: str, suggestions: tuple | list = ()):
        super().__init__(message)
        self.suggestions = list(suggestions)


@dataclass(frozen=True)
class Change:
    """One parameter the buildable design has differently from the given one, and why (SI ``unit``)."""

    name: str
    given: float
    realised: float
    unit: str
    reason: str

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "given": self.given,
            "realised": self.realised,
            "change": self.realised - self.given,
            "unit": self.unit,
            "reason": self.reason,
        }

    def text(self) -> str:
        return f"{self.name} {fmt(self.given, self.unit, 6)} -> {fmt(self.realised, self.unit, 6)}: {self.reason}"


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
    objective_kind: str = "force_error_max"
    max_force_error: float | None = None
    springs: tuple = ()

    @property
    def group_springs(self) -> tuple:
        """The spring of each group (``springs`` for a design of more than one group, else ``(spring,)``)."""
        return self.springs or (self.spring,)

    @property
    def checks(self) -> tuple:
        """The spring's own checks and every requirement of its export registry."""
        return tuple(self.spring_checks) + tuple(self.requirement_checks)

    @property
    def passed(self) -> bool:
        """Re-optimised to optimal (or realised without a solve) and every check passing."""
        return self.status in ("optimal", "realised") and all(c.passed for c in self.checks)

    def to_json(self) -> dict:
        mfe = self.max_force_error
        if len(self.springs) > 1:  # one spring of each group
            more = {
                "spring": "; ".join(f"group {g}: {sp.label()}" for g, sp in enumerate(self.springs, start=1)),
                "origin": self.spring.origin,
                "mass": float(sum(sp.mass for sp in self.springs)),
                "rate": self.spring.rate,
                "index": self.spring.index,
                "block_safe": all(sp.block_safe for sp in self.springs),
                "springs": [
                    {"group": g, "spring": sp.label(), "rate": sp.rate, "index": sp.index, "mass": sp.mass}
                    for g, sp in enumerate(self.springs, start=1)
                ],
            }
        return {
            "spring": self.spring.label(),
            "origin": self.spring.origin,
            "status": self.status,
            "objective": self.objective if math.isfinite(self.objective) else None,
            "objective_kind": self.objective_kind,
            "max_force_error": mfe if mfe is not None and math.isfinite(mfe) else None,
            "mass": self.spring.mass,
            "rate": self.spring.rate,
            "index": self.spring.index,
            "block_safe": self.spring.block_safe,
            "passed": self.passed,
            "failed_checks": [c.name for c in self.checks if not c.passed],
            **(more if len(self.springs) > 1 else {}),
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
    optimum : the design it started from (the given design; with ``redesign`` the continuous optimum);
        optimum_problem : its problem
    candidates : every candidate re-optimised (or realised), ranked by ``rule``
    notes : what the procedure changed (caps scaled, ...), one line each
    mode : "keep" (:func:`realise`) or "redesign" (:func:`build`)
    changes : the :class:`Change` of each parameter the buildable design has differently from the given one
    rule : how the candidates are ranked (:data:`KEEP_RULE`, :data:`REDESIGN_RULE`)
    springs : the spring of each group of a design of more than one spring group (``spring`` is the first's);
        empty for one group (:attr:`group_springs` gives them either way)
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
    mode: str = "redesign"
    changes: tuple = ()
    rule: str = REDESIGN_RULE
    springs: tuple = ()

    @property
    def group_springs(self) -> tuple:
        """The spring of each group (``springs`` for a design of more than one group, else ``(spring,)``)."""
        return self.springs or (self.spring,)

    @property
    def chosen(self):
        """The chosen spring, or with more spring groups the spring of each group (what
        :func:`~synth.manufacture.hinges.built_geometry`, :func:`~synth.manufacture.fatigue.analyse` and
        :func:`~synth.manufacture.tolerances.spec_for` take)."""
        return self.springs if len(self.springs) > 1 else self.spring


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


def precheck(problem: Problem, base: Design, pool, room, points: int = 201, trials=None) -> list:
    """The names of the failed pre-checks of each candidate spring in the intermediate LSM ``base``: its own
    checks and the registry's :data:`~synth.manufacture.springs.PRECHECK` requirements (their values for
    every candidate through one population evaluation, each tested against the candidate's limits).
    ``trials``: each candidate's design (default: ``base`` with the spring at the same preload)."""
    if not pool:
        return []
    trials = [_trial(base, sp) for sp in pool] if trials is None else list(trials)
    values = evaluate_population(problem, trials, points, registry=export_registry(pool[0]))
    out = []
    for i, (sp, trial) in enumerate(zip(pool, trials, strict=True)):
        s = service_of(
            sp, trial, values["spring_load_min"][i], values["spring_load_max"][i], values["least_working_length"][i]
        )  # the registry's worst values on the same grid as service(): one population evaluation for all
        bad = [c.name for c in part_checks(sp, s, room) if not c.passed]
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
    ProblemError
        For a design of more than one spring group (not yet: its groups' springs are realised as given,
        :func:`realise`).
    """
    if optimum.more_groups:
        raise ProblemError(
            problem.path,
            "springs.groups",
            "a design of one spring group to re-optimise around its stock spring (a design of more groups is "
            "exported as given; re-optimising around each group's stock spring is not yet supported)",
            f"a design of {optimum.n_groups} groups",
        )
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
        found = suggestions(bar_problem, inter) if inter.status == "infeasible" else []
        raise ExportInfeasible(
            f"{problem.path}: with the stock torsion bar ({d_bar * 1e3:g} mm) the problem is "
            + (inter.message if inter.message.startswith(inter.status) else f"{inter.status}: {inter.message}")
            + suggestion_text(found, inter.status),
            found,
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
    cyclic = is_cyclic(problem)  # a dynamic-duty wire first under a [duty]
    viable = sorted((sp for sp, bad in zip(pool, failed, strict=True) if not bad), key=lambda sp: rank_key(sp, cyclic))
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
            own += built_geometry(pb, design, sp).checks()  # the real bodies (seats, neighbours, housing)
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
                sol.objective_kind,
                float(sol.evaluation.metrics["max_force_error"]) if design is not None else None,
            )
        )
    candidates.sort(
        key=lambda c: (
            not c.passed,
            round(c.objective, 1) if math.isfinite(c.objective) else math.inf,
            *rank_key(c.spring, is_cyclic(problem)),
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
        "redesign",
        changes_between(optimum, best.design, _redesign_reasons(best.spring)),
        REDESIGN_RULE,
    )


def suggestion_text(found, status: str = "infeasible") -> str:
    """The verified changes of :func:`synth.optimise.suggest.suggestions` as the end of a one-line message."""
    if status != "infeasible":
        return ""
    if not found:
        return "; no verified change of one limit (or of two) makes it solve with the stock parts"
    items = []
    for s in found:
        changes = s.get("changes") or [s]
        text = " and ".join(f'{c["key"]} = "{c["value"]}"' for c in changes)
        mfe = s.get("max_force_error")
        items.append(text + (f" (max force error then {mfe:.4g} N)" if mfe is not None else ""))
    return "; with the stock parts fixed, change one of (each verified by a solve): " + "; or ".join(items)


_UNITS = {"T_prime": "N*m/rad", "q_st": "rad", "k": "N/m", "phi": "rad"}


def changes_between(given: Design, realised: Design, reasons: dict) -> tuple:
    """The :class:`Change` of each design parameter that differs (beyond 1 ppm), with ``reasons[name]``; with more
    than one spring group each group's parameters named ``<name>_<group>`` (``k_2``; the reason of ``k_2``, else of
    ``k``)."""
    if given.more_groups:
        return _group_changes(given, realised, reasons)
    out = []
    for name in ("d", "L_tor", "T_prime", "k", "l0", "l_st", "q_st", "e", "r", "phi"):
        a, b = float(getattr(given, name)), float(getattr(realised, name))
        scale = max(abs(a), abs(b), 1e-3)
        if abs(b - a) > 1e-6 * scale:
            out.append(Change(name, a, b, _UNITS.get(name, "m"), reasons.get(name, "re-optimised")))
    return tuple(out)


def _group_changes(given: Design, realised: Design, reasons: dict) -> tuple:
    out = []
    values = []
    for name in ("d", "L_tor", "T_prime", "q_st"):
        values.append((name, name, getattr(given, name), getattr(realised, name)))
    for base in ("k", "l0", "l_st", "e", "r", "phi"):
        for g, (a, b) in enumerate(zip(given.groups, realised.groups, strict=True), start=1):
            values.append((f"{base}_{g}", base, getattr(a, base), getattr(b, base)))
    for name, base, a, b in values:
        a, b = float(a), float(b)
        scale = max(abs(a), abs(b), 1e-3)
        if abs(b - a) > 1e-6 * scale:
            why = reasons.get(name, reasons.get(base, "re-optimised"))
            out.append(Change(name, a, b, _UNITS.get(base, "m"), why))
    return tuple(out)


def _redesign_reasons(spring: SpringDesign) -> dict:
    return {
        "d": "the next stock diameter (ground bar h9)",
        "k": f"the chosen spring's rate ({spring.label()})",
        "l0": f"the chosen spring's free length ({spring.label()})",
    }


# -- keep the given design (the default) ----------------------------------------------------------------
def stock_bar(problem: Problem, given: Design, bar_series=stock.BAR_DIAMETERS) -> tuple:
    """The given design with the stock torsion bar: d rounded up to stock, cut to the length of the given T'
    (at most ``envelope.torsion_bar_length_max``, then stiffer); and the reasons of the changes."""
    G = problem.torsion_bar.shear_modulus
    try:
        d = stock.next_stock(given.d, bar_series)
    except ValueError:
        raise ExportInfeasible(
            f"{problem.path}: no stock torsion bar realises d = {fmt(given.d, 'm')}: the stock list "
            f"({stock.BAR_SOURCE}) ends at {fmt(max(bar_series), 'm')}; a bar of at least {fmt(given.d, 'm')} "
            f"would (a special order), or redesign=True"
        ) from None
    length = float(torsion_bar.length_for_rate(G, d, given.T_prime))
    longest = problem.envelope.torsion_bar_length_max
    reasons = {"d": f"the next stock diameter at or above {fmt(given.d, 'm')} ({stock.BAR_SOURCE})"}
    if length <= longest * (1 + 1e-9):
        T = float(given.T_prime)
        reasons["L_tor"] = "cut for the given T' with the stock diameter (Eq. 34)"
    else:
        T = float(torsion_bar.rate_from_geometry(G, d, longest))
        reasons["L_tor"] = (
            f"the given T' would need {fmt(length, 'm')} of the stock bar, beyond envelope.torsion_bar_length_max: "
            "cut to the longest allowed"
        )
        reasons["T_prime"] = "the stock bar at the longest allowed length is stiffer (Eq. 34)"
        length = longest
    return given.replace(d=d, L_tor=length, T_prime=T), reasons


def installed_lengths_for(problem: Problem, designs: np.ndarray, k0: float) -> np.ndarray:
    """l_st of each design (a design matrix) for K_ACFS(0) = ``k0``, raised where needed to the least that
    meets the ``stability`` limit over 0..control window (the tolerance analysis's angles; K is even in q by
    the layout's symmetry and affine in l_st, Eq. 24: exact), m."""
    q = np.linspace(0.0, problem.requirements.control_window, WINDOW_POINTS)
    K, dK = stiffness_and_slope(q, designs)
    l_st = designs[DESIGN_VECTOR_FIELDS.index("l_st")]
    for_k0 = l_st + (k0 - K[0]) / dK[0]
    for_window = l_st + np.max((DEFAULT["stability"].limit(problem) - K) / dK, axis=0)
    return np.maximum(for_k0, for_window)


def settings_for(problem: Problem, design: Design, k0: float) -> Design:
    """``design`` with the workshop's settings: l_st for K_ACFS(0) = ``k0``, raised where needed to the least
    that meets the ``stability`` limit on the dense window grid
    (:func:`synth.model.lsm.installed_length_for_stiffness`), and q_st for the rated force (Eq. 40). With more
    than one spring group every group's l_st moves by the same amount (one adjustment,
    :func:`synth.model.lsm.installed_shift_for_stiffness`)."""
    if design.more_groups:
        return _group_settings(problem, design, k0)
    h = 1e-3
    k_a = float(lsm.stiffness(design, 0.0))
    k_b = float(lsm.stiffness(design.replace(l_st=design.l_st + h), 0.0))
    for_k0 = design.l_st + (k0 - k_a) * h / (k_b - k_a)
    for_window = lsm.installed_length_for_stiffness(
        design, grid(problem, "window", DENSE_POINTS), DEFAULT["stability"].limit(problem)
    )
    out = design.replace(l_st=float(max(for_k0, for_window)))
    return out.replace(q_st=float(lsm.pretwist_for_force(out, DEFAULT["required_force"].limit(problem))))


def _shifted(design: Design, shift: float) -> Design:
    """The design with every group's l_st longer by ``shift``."""
    return design.with_groups(dataclasses.replace(g, l_st=float(g.l_st + shift)) for g in design.groups)


def _group_settings(problem: Problem, design: Design, k0: float) -> Design:
    h = 1e-3
    k_a = float(lsm.stiffness(design, 0.0))
    k_b = float(lsm.stiffness(_shifted(design, h), 0.0))
    for_k0 = (k0 - k_a) * h / (k_b - k_a)
    for_window = lsm.installed_shift_for_stiffness(
        design, grid(problem, "window", DENSE_POINTS), DEFAULT["stability"].limit(problem)
    )
    out = _shifted(design, float(max(for_k0, for_window)))
    return out.replace(q_st=float(lsm.pretwist_for_force(out, DEFAULT["required_force"].limit(problem))))


def _design_matrix(designs) -> np.ndarray:
    return np.array([[float(getattr(d, name)) for d in designs] for name in DESIGN_VECTOR_FIELDS])


def realised_designs(problem: Problem, given: Design, bar: Design, pool) -> list:
    """The given design with the stock bar and each spring of ``pool`` (anything with ``rate`` and
    ``free_length``): its rate and free length, l_st for the given K_ACFS(0) (raised to meet
    ``min_stiffness`` over the window, :func:`installed_lengths_for`; a free length other than the given
    one moves l_st with it first) and q_st for the rated force (Eq. 40)."""
    if not pool:
        return []
    start = [bar.replace(k=sp.rate, l0=sp.free_length, l_st=given.l_st + sp.free_length - given.l0) for sp in pool]
    l_st = installed_lengths_for(problem, _design_matrix(start), float(lsm.stiffness(given, 0.0)))
    rated = DEFAULT["required_force"].limit(problem)
    out = []
    for d, length in zip(start, l_st, strict=True):
        d = d.replace(l_st=float(length))
        out.append(d.replace(q_st=float(lsm.pretwist_for_force(d, rated))))
    return out


def _without_caps(problem: Problem) -> tuple:
    """The problem without the epsilon caps of ``[objective]`` (they shape an optimum; a design kept as given
    is not re-optimised), and a note naming each cap dropped."""
    obj = problem.objective
    caps = {"spring_energy_max": ("J", obj.spring_energy_max), "force_error_max": ("N", obj.force_error_max)}
    given = {k: v for k, v in caps.items() if v[1] is not None}
    if not given:
        return problem, []
    none: dict = dict.fromkeys(given)
    out = problem.replace(objective=dataclasses.replace(obj, **none))
    note = (
        "not checked: "
        + ", ".join(f"objective.{k} = {fmt(v, u)}" for k, (u, v) in given.items())
        + " (epsilon caps that shape an optimum; the given design is realised, not re-optimised: "
        "export redesign=True keeps them)"
    )
    return out, [note]


def wanted_spring(problem: Problem, design: Design, room: float | None) -> str:
    """What a spring must offer to realise ``design`` (its rate and free length, the load window, coil bind,
    room, buckling), in words."""
    stroke = problem.requirements.stroke
    q = np.linspace(-stroke, stroke, 2001)
    deltas = np.concatenate([np.asarray(c, float).ravel() for c in lsm.compression(design, q)])
    f_lo, f_hi = design.k * deltas.min(), design.k * deltas.max()
    lw = problem.springs.load_window
    lo = f_hi / lw[1]
    hi = f_lo / lw[0] if lw[0] > 0 else math.inf
    load = (
        f"F_max {fmt(lo, 'N')} to {fmt(hi, 'N')}"
        if hi >= lo
        else f"no F_max (the working loads {fmt(f_lo, 'N')}..{fmt(f_hi, 'N')} span more than the load window "
        f"{lw[0]:g}..{lw[1]:g} F_max)"
    )
    parts = [
        f"k {fmt(design.k, 'N/m')}",
        f"L0 {fmt(design.l0, 'm')} (another free length moves l_st with it)",
        load,
        f"least working length L_n <= {fmt(design.l0 - deltas.max(), 'm')}",
        f"critical buckling deflection >= {fmt(deltas.max(), 'm')} (or a guide rod)",
    ]
    if room is not None:
        parts.append(f"outside diameter <= {fmt(room - NEIGHBOUR_CLEARANCE, 'm')}")
    return ", ".join(parts)


def _spring_pool(given: Design, material: str, catalogue, wire_series) -> tuple:
    """The springs that may realise the given rate and free length, and where they come from."""
    if catalogue is None:
        wire = SPRING_WIRES[material]
        return wire_series_candidates(wire, given.k, given.l0, wire_series), f"{wire.name} wire ({stock.WIRE_SOURCE})"
    items = stock.read_catalogue(catalogue)
    springs = [catalogue_spring(it, SPRING_WIRES[it.material]) for it in items]
    near = [
        sp
        for sp in springs
        if abs(sp.rate / given.k - 1) <= (CATALOGUE_RATE_MATCH if sp.rate_tolerance is None else sp.rate_tolerance)
    ]
    near.sort(key=lambda sp: abs(math.log(sp.rate / given.k)))
    if not near:
        nearest = min(springs, key=lambda sp: abs(math.log(sp.rate / given.k)))
        raise ExportInfeasible(
            f"catalogue {catalogue}: no spring's rate is within its rate tolerance of the given k = "
            f"{fmt(given.k, 'N/m')} (the nearest: {nearest.label()}, {fmt(nearest.rate, 'N/m')}); "
            "a spring of that rate from another catalogue, the wire series (no catalogue=CSV), or redesign=True"
        )
    return near, f"catalogue {catalogue}"


def realise(
    problem: Problem,
    given: Design,
    material: str = "EN10270-1-SH",
    catalogue=None,
    keep: int = 4,
    wire_series=stock.WIRE_DIAMETERS,
    bar_series=stock.BAR_DIAMETERS,
) -> Buildable:
    """The given design with stock parts, re-adjusting only l_st and q_st (see the module docstring).

    Raises
    ------
    ExportInfeasible
        When no stock bar or no spring of the series (or the catalogue) realises the design: what fails
        most often and what spring would.

    A design of more than one spring group: each group's spring realised in its own group
    (:func:`_realise_groups`).
    """
    if given.more_groups:
        return _realise_groups(problem, given, material, catalogue, keep, wire_series, bar_series)
    bar, reasons = stock_bar(problem, given, bar_series)
    checked, notes = _without_caps(problem)
    stroke = problem.requirements.stroke
    room = neighbour_distance(bar, stroke)
    pool, source = _spring_pool(given, material, catalogue, wire_series)
    trials = realised_designs(checked, given, bar, pool)
    failed = precheck(checked, bar, pool, room, trials=trials)
    failing: dict = {}
    for bad in failed:
        for name in bad:
            failing[name] = failing.get(name, 0) + 1
    order = sorted(
        (i for i, bad in enumerate(failed) if not bad),
        key=lambda i: (
            abs(math.log(pool[i].rate / given.k)) if catalogue is not None else 0.0,
            *rank_key(pool[i], is_cyclic(problem)),
        ),
    )
    if not order:
        most = ", ".join(
            f"{name} ({count} of {len(pool)})" for name, count in sorted(failing.items(), key=lambda kv: -kv[1])[:3]
        )
        target = settings_for(
            checked, bar.replace(k=given.k, l0=given.l0, l_st=given.l_st), float(lsm.stiffness(given, 0.0))
        )
        raise ExportInfeasible(
            f"{problem.path}: no spring of {source} realises the given design (k = {fmt(given.k, 'N/m')}, "
            f"l0 = {fmt(given.l0, 'm')}): {len(pool)} candidate{'' if len(pool) == 1 else 's'}, most often "
            f"failed: {most or 'none'}; a spring that would: {wanted_spring(checked, target, room)}; or "
            "catalogue=CSV, another material=..., or "
            "redesign=True (re-optimises the LSM around a stock spring)"
        )
    candidates = []
    k0 = float(lsm.stiffness(given, 0.0))
    for i in order[:keep]:
        sp = pool[i]
        design = settings_for(checked, trials[i], k0)
        pb = checked.replace(springs=springs_with(checked.springs, sp), design=design)
        own = spring_checks(sp, design, stroke, neighbour_distance(design, stroke))
        own += built_geometry(pb, design, sp).checks()  # the real bodies: a spring that collides is not chosen
        registry = export_registry(sp)
        required = evaluate_checks(pb, design, registry=registry)
        mfe = float(
            evaluate_population(pb, design, registry=Registry((DEFAULT["max_force_error"],)))["max_force_error"][0]
        )
        candidates.append(
            Candidate(sp, "realised", abs(mfe), design, own, required, pb, None, "force_error_max", abs(mfe))
        )
    candidates.sort(
        key=lambda c: (
            not c.passed,
            abs(math.log(c.spring.rate / given.k)) if catalogue is not None else 0.0,
            *rank_key(c.spring, is_cyclic(problem)),
        )
    )
    best = candidates[0]
    assert best.problem is not None and best.design is not None  # realised: both are set
    wanted_k0 = fmt(k0, "N/rad")
    raised = float(lsm.stiffness(best.design, 0.0)) > k0 * (1 + 1e-6) + 1e-9
    reasons.update(
        {
            "k": (
                f"the spring's rate: wire {fmt(best.spring.wire_diameter, 'm')}, D rounded to 0.1 mm "
                f"(within +-{(best.spring.rate_rounding or 0) * 100:.2g} % of the given rate)"
                if catalogue is None
                else f"the catalogue spring's rate ({best.spring.label()})"
            ),
            "l0": f"the catalogue spring's free length ({best.spring.label()}); l_st moves with it",
            "l_st": (
                f"installed length set for the given K_ACFS(0) = {wanted_k0}"
                if not raised
                else f"installed length set to raise K_ACFS(0) above the given {wanted_k0} to meet "
                "requirements.min_stiffness over the control window"
            ),
            "q_st": f"pre-twist set for the rated force {fmt(DEFAULT['required_force'].limit(checked), 'N')} (Eq. 40)",
        }
    )
    changes = changes_between(given, best.design, reasons)
    notes.append(
        f"spring {source}: {len(pool)} candidates, {len(order)} realise the given design, "
        f"{len(candidates)} checked in full"
    )
    return Buildable(
        best.problem,
        best.design,
        best.spring,
        best.spring_checks,
        bar.d,
        given,
        problem,
        tuple(candidates),
        tuple(notes),
        export_registry(best.spring),
        "keep",
        changes,
        KEEP_RULE,
    )


# -- a design of more than one spring group ------------------------------------------------------------
#: How :func:`_realise_groups` chooses the springs of the groups (the sheet states it).
GROUPS_RULE = (
    "each group's springs that realise its given rate and free length in its own group (the pre-check with the "
    "given geometry) ranked as for one group (" + KEEP_RULE + "); then the combinations of the groups' best "
    "springs, fewest rank steps first, each checked in full in the whole LSM (every group's l_st moved by one "
    "adjustment) until one passes every check: it is chosen (else the first of those checked)"
)


def _group_pools(problem: Problem, checked: Problem, given: Design, bar: Design, material, catalogue, wire_series):
    """Per group: (pool, source, order, failing, room, trials) of the springs realising its rate and free length,
    pre-checked in its own one-group design (its loads, coil bind, own checks; the other groups do not enter) with
    the group's own ``[springs]`` limits; and the problem of the group."""
    stroke = problem.requirements.stroke
    rooms = group_rooms(bar, stroke)
    cyclic = is_cyclic(problem)  # a dynamic-duty wire first under a [duty]
    out = []
    for i in range(given.n_groups):
        gd, bd = given.group(i), bar.group(i)
        try:
            pool, source = _spring_pool(gd, material, catalogue, wire_series)
        except ExportInfeasible as err:  # no redesign of spring groups yet: not offered
            raise ExportInfeasible(f"spring group {i + 1}: " + str(err).replace(", or redesign=True", "")) from None
        trials = [bd.replace(k=sp.rate, l0=sp.free_length, l_st=gd.l_st + sp.free_length - gd.l0) for sp in pool]
        own = checked.replace(springs=group_springs(checked.springs, i + 1))  # the group's limits as [springs]'s
        failed = precheck(own, bd, pool, rooms[i], trials=trials)
        failing: dict = {}
        for bad in failed:
            for name in bad:
                failing[name] = failing.get(name, 0) + 1

        def rank(j: int, pool=pool, gd=gd) -> tuple:
            return (abs(math.log(pool[j].rate / gd.k)) if catalogue is not None else 0.0, *rank_key(pool[j], cyclic))

        order = sorted((j for j, bad in enumerate(failed) if not bad), key=rank)
        out.append((pool, source, order, failing, rooms[i], own))
    return out


def _combinations(orders, keep: int) -> list:
    """The combinations of one candidate per group (positions in each group's ranking), fewest rank steps
    first, at most ``keep``."""
    ranges = [range(min(len(o), keep)) for o in orders]
    combos = sorted(itertools.product(*ranges), key=lambda c: (sum(c), c))
    return combos[:keep]


def _realise_groups(problem, given, material, catalogue, keep, wire_series, bar_series) -> Buildable:
    """:func:`realise` of a design of more than one spring group: the stock bar (shared), then one spring per
    group realising the group's given rate and free length, each pre-checked in its own group
    (:func:`_group_pools`); the best combinations (:func:`_combinations`) checked in full in the whole LSM with
    every group's l_st moved by one adjustment for the given K_ACFS(0) (raised to meet min_stiffness over the
    window) and q_st for the rated force, until one passes every check (:data:`GROUPS_RULE`)."""
    bar, reasons = stock_bar(problem, given, bar_series)
    checked, notes = _without_caps(problem)
    stroke = problem.requirements.stroke
    pools = _group_pools(problem, checked, given, bar, material, catalogue, wire_series)
    for g, (pool, source, order, failing, room, limits) in enumerate(pools, start=1):
        if order:
            continue
        gd = given.group(g - 1)
        most = ", ".join(
            f"{name} ({count} of {len(pool)})" for name, count in sorted(failing.items(), key=lambda kv: -kv[1])[:3]
        )
        target = bar.group(g - 1)  # the group's given geometry and preload with the stock bar
        raise ExportInfeasible(
            f"{problem.path}: no spring of {source} realises spring group {g} of the given design (k_{g} = "
            f"{fmt(gd.k, 'N/m')}, l0_{g} = {fmt(gd.l0, 'm')}): {len(pool)} candidate{'' if len(pool) == 1 else 's'}, "
            f"most often failed: {most or 'none'}; a spring that would: {wanted_spring(limits, target, room)}; or "
            "catalogue=CSV, or another material=..."
        )
    k0 = float(lsm.stiffness(given, 0.0))
    candidates = []
    for combo in _combinations([p[2] for p in pools], keep):
        springs = tuple(pools[g][0][pools[g][2][j]] for g, j in enumerate(combo))
        start = given.replace(d=bar.d, L_tor=bar.L_tor, T_prime=bar.T_prime).with_groups(
            dataclasses.replace(grp, k=sp.rate, l0=sp.free_length, l_st=float(grp.l_st + sp.free_length - grp.l0))
            for grp, sp in zip(given.groups, springs, strict=True)
        )
        design = settings_for(checked, start, k0)
        pb = checked.replace(springs=springs_with(checked.springs, springs), design=design)
        rooms = group_rooms(design, stroke)
        own: tuple = ()
        for g, sp in enumerate(springs, start=1):
            own += for_group(spring_checks(sp, design.group(g - 1), stroke, rooms[g - 1]), g)
        own += built_geometry(pb, design, springs).checks()  # every group's real bodies around the disc
        registry = export_registry(springs)
        required = evaluate_checks(pb, design, registry=registry)
        mfe = float(
            evaluate_population(pb, design, registry=Registry((DEFAULT["max_force_error"],)))["max_force_error"][0]
        )
        candidates.append(
            Candidate(
                springs[0], "realised", abs(mfe), design, own, required, pb, None, "force_error_max", abs(mfe), springs
            )
        )
        if candidates[-1].passed:  # the combinations come best first: the first that passes is chosen
            break
    candidates.sort(key=lambda c: not c.passed)  # stable: the fewest rank steps first among equals
    best = candidates[0]
    assert best.problem is not None and best.design is not None  # realised: both are set
    raised = float(lsm.stiffness(best.design, 0.0)) > k0 * (1 + 1e-6) + 1e-9
    wanted_k0 = fmt(k0, "N/rad")
    for g, sp in enumerate(best.springs, start=1):
        reasons[f"k_{g}"] = (
            f"group {g}'s spring's rate: wire {fmt(sp.wire_diameter, 'm')}, D rounded to 0.1 mm (within "
            f"+-{(sp.rate_rounding or 0) * 100:.2g} % of the given rate)"
            if catalogue is None
            else f"group {g}'s catalogue spring's rate ({sp.label()})"
        )
        reasons[f"l0_{g}"] = f"group {g}'s catalogue spring's free length ({sp.label()}); l_st_{g} moves with it"
    reasons.update(
        {
            "l_st": (
                f"every group's installed length moved by one adjustment for the given K_ACFS(0) = {wanted_k0}"
                if not raised
                else "every group's installed length moved by one adjustment to raise K_ACFS(0) above the given "
                f"{wanted_k0} to meet requirements.min_stiffness over the control window"
            ),
            "q_st": f"pre-twist set for the rated force {fmt(DEFAULT['required_force'].limit(checked), 'N')} (Eq. 40)",
        }
    )
    sources = "; ".join(f"group {g}: {p[1]}" for g, p in enumerate(pools, start=1))
    notes.append(
        f"springs of {sources}: "
        + ", ".join(f"group {g} {len(p[0])} candidates, {len(p[2])} realise it" for g, p in enumerate(pools, start=1))
        + f"; {len(candidates)} combinations checked in full"
    )
    return Buildable(
        best.problem,
        best.design,
        best.spring,
        best.spring_checks,
        bar.d,
        given,
        problem,
        tuple(candidates),
        tuple(notes),
        export_registry(best.springs),
        "keep",
        changes_between(given, best.design, reasons),
        GROUPS_RULE,
        best.springs,
    )
