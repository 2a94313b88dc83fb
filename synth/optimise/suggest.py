"""What to change when a problem is infeasible: the smallest change of one limit, or of two, that makes it solve.

Single changes: for each requirement phase one named (conflicting or binding) whose limit comes from a
problem-file key, a phase one with only that requirement relaxed finds the least violation of it while
every other requirement holds; that limit, rounded outward to three significant digits in engineering
units, is written as the key's value and the problem re-solved. Only changes that solve to optimal (the
dense re-check holding) are suggested, smallest relative change first.

Pairs, when no single change solves: pairs of those requirements (with two different keys, at least one
of them conflicting; pairs of two conflicting requirements first, in phase one's order of violation),
at most :data:`MAX_PAIR_TRIALS` of them (fewer once ``count`` pairs without a plausibility note are
verified), each get a phase one relaxing both; the two limits are rounded outward, written together and
re-solved. The verified pairs are suggested, the plausible ones first, each group by the smallest summed
relative change. Cost: each trial is a phase one of three starts (0.2-1 s) and, where it converges, a
verifying solve (0.1-0.5 s): 1-3 s when a single change suffices, 5-15 s when pairs are searched.

Each suggestion is a dict: ``changes`` lists every key to change ([{"key", "value", "requirement",
"change", "note"}], one entry for a single change, two for a pair); ``key``, ``value``, ``requirement``,
``change`` and ``note`` repeat the first change (the keys of a single change as before), ``kind`` is
"single" or "pair", ``total_change`` the summed relative change, and ``max_force_error``, ``objective``,
``objective_kind``, ``verified`` describe the verifying solve.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import replace

from synth.errors import ProblemError
from synth.materials import MATERIALS
from synth.optimise.nlp import LSMProgram
from synth.optimise.solve import solve, start_points
from synth.problem.cam import CAM_KEYS
from synth.problem.schema import SECTIONS
from synth.report import display

#: Starts of the multistart that verifies each suggested change.
VERIFY_STARTS = 8
#: Pairs of requirements relaxed together (a phase one each) when no single change solves.
MAX_PAIR_TRIALS = 10
#: Phase-one starts per trial.
PHASE_STARTS = 3
#: Outward margins tried on the least violation (1 = exactly phase one's) before a change is given up.
MARGINS = (1.0, 1.02, 1.1)


def _key_unit(key: str) -> str:
    section, _, name = key.partition(".")
    spec = (CAM_KEYS if section == "cam" else SECTIONS.get(section, {})).get(name)
    return spec.si_unit() if spec else "1"


def _outward(value: float, up: bool) -> float:
    """Round to 3 significant digits away from the current value (up or down)."""
    if value == 0:
        return 0.0
    exp = math.floor(math.log10(abs(value))) - 2
    step = 10.0**exp
    n = value / step
    return (math.ceil(n - 1e-9) if up else math.floor(n + 1e-9)) * step


def _text(value_si: float, unit: str, up: bool) -> str | float:
    """The key's value as the file writes it: a string with its unit, or a number for a dimensionless key."""
    shown, shown_unit = display(value_si, unit)
    rounded = _outward(shown, up)
    return f"{rounded:.6g} {shown_unit}" if shown_unit else float(f"{rounded:.6g}")


def _loosened(problem, requirement, limit):
    """The problem with the requirement's key moved far out (for the variable bounds only)."""
    up = requirement.sense in ("<=", "|<=|")
    far = limit * 10 if up else limit / 10
    value = requirement.key_value(problem, far) if requirement.key_value else far
    try:
        return problem.with_values({requirement.key: value})
    except ProblemError:
        return problem


def _plausibility(key: str, value_si: float) -> str:
    """A note where a suggested value is beyond what a built-in material or part offers ("" otherwise)."""
    if key == "torsion_bar.allowable_shear_stress":
        best = max(MATERIALS.values(), key=lambda m: m.allowable_shear_stress)
        if value_si > best.allowable_shear_stress:
            return (
                f"above every built-in torsion-bar material (the highest: {best.name}, "
                f"{best.allowable_shear_stress / 1e6:g} MPa)"
            )
    return ""


def _candidates(problem, solution, registry) -> list:
    """The requirements a change may relax: [(name, Requirement, limit SI, conflicting)], the conflicts
    first in phase one's order (largest scaled violation first), then the binding ones."""
    conflicting = [c["name"] for c in solution.conflicts]
    names = conflicting + list(solution.extra.get("binding", ()))
    out, seen = [], set()
    for name in names:
        if name in seen or name not in registry:
            continue
        seen.add(name)
        r = registry[name]
        limit = r.limit(problem)
        if r.relaxable and r.key is not None and limit is not None and not isinstance(limit, tuple):
            out.append((name, r, float(limit), name in conflicting))
    return out


def _least_violation(problem, program, registry, chosen) -> dict | None:
    """A phase one relaxing only the ``chosen`` requirements ([(name, Requirement, limit, _)]): their
    violations at its least-violation point ({name: SI}), or None when no start converges."""
    loose = problem
    for _, r, limit, _ in chosen:
        loose = _loosened(loose, r, limit)
    phase = LSMProgram(
        problem,
        program.stroke_fractions,
        program.window_fractions,
        elastic=tuple(name for name, *_ in chosen),
        registry=registry,
    )
    starts = start_points(loose, phase.variables)[:PHASE_STARTS]
    good = [x for x in (phase.solve(x, problem, variables_from=loose) for x in starts) if x["success"]]
    if not good:
        return None
    if len(chosen) == 1:  # one slack: its least value over the starts
        name = chosen[0][0]
        return {name: min(phase.slacks(x)[name] for x in good)}
    return phase.slacks(min(good, key=lambda x: x["f"]))  # the least scaled sum


def _change(problem, r, limit: float, violation: float, margin: float) -> dict:
    """The key's new value (text) for the requirement's limit moved out by ``margin`` x its violation."""
    up = r.sense in ("<=", "|<=|")
    new_limit = limit + margin * violation if up else limit - margin * violation
    old_key = r.key_value(problem, limit) if r.key_value else limit
    new_key = r.key_value(problem, new_limit) if r.key_value else new_limit
    return {
        "key": r.key,
        "value": _text(new_key, _key_unit(r.key), new_key >= old_key),
        "requirement": r.name,
        "change": abs(new_key - old_key) / max(abs(old_key), 1e-300),
        "_si": new_key,
    }


def _verified(problem, registry, relaxed, seen: dict) -> dict | None:
    """The first margin whose changes of every relaxed requirement ([(Requirement, limit, violation)])
    solve to optimal (the dense re-check holding): the suggestion, or None. ``seen`` keeps the change sets
    solved already (None: not to optimal), so a pair that comes down to a tried single change is not re-solved."""
    for margin in MARGINS:
        changes = [_change(problem, r, limit, v, margin) for r, limit, v in relaxed]
        values = {c["key"]: c["value"] for c in changes}
        tag = tuple(sorted(values.items()))
        if tag in seen:
            if seen[tag] is None:  # solved already, not to optimal: the next margin
                continue
            return None  # verified already: suggested already
        try:
            changed = problem.with_values(values)
        except ProblemError:
            return None
        # verified by a solve of at most VERIFY_STARTS starts (up to 18 of them follow an infeasible one)
        s = solve(
            changed.replace(solver=replace(changed.solver, multistart=min(changed.solver.multistart, VERIFY_STARTS))),
            registry=registry,
        )
        seen[tag] = True if s.status == "optimal" else None
        if s.status != "optimal":
            continue
        for c in changes:
            si = c.pop("_si")
            c["note"] = _plausibility(
                c["key"],
                changed.torsion_bar.allowable_shear_stress if c["key"] == "torsion_bar.allowable_shear_stress" else si,
            )
        first = changes[0]
        return {
            "key": first["key"],
            "value": first["value"],
            "requirement": first["requirement"],
            "change": first["change"],
            "max_force_error": s.evaluation.metrics["max_force_error"],
            "objective": s.objective,
            "objective_kind": s.objective_kind,
            "note": "; ".join(
                f"{c['key']}: {c['note']}" if len(changes) > 1 else c["note"] for c in changes if c["note"]
            ),
            "kind": "single" if len(changes) == 1 else "pair",
            "changes": changes,
            "total_change": sum(c["change"] for c in changes),
            "verified": {
                "status": s.status,
                "dense_check": all(c.passed for c in s.checks),
                "starts": s.starts,
                "solve_time_s": s.solve_time_s,
            },
        }
    return None


#: The key's new value for a requirement's limit moved out (:mod:`synth.optimise.cam_suggest` takes it too).
change_of = _change
#: A note where a suggested value is beyond what a built-in material offers (the cam's search too).
plausibility = _plausibility


def _pairs(candidates) -> list:
    """The pairs to try: two different keys, at least one conflicting; two conflicts first."""
    pairs = [(a, b) for a, b in itertools.combinations(candidates, 2) if a[1].key != b[1].key and (a[3] or b[3])]
    pairs.sort(key=lambda ab: -(ab[0][3] + ab[1][3]))  # stable: phase one's order within each group
    return pairs[:MAX_PAIR_TRIALS]


def _ranked(found: list) -> list:
    return sorted(found, key=lambda d: (bool(d["note"]), d["total_change"]))  # plausible first, smallest first


def search(problem, solution, count: int = 3, progress=None) -> dict:
    """The suggestions for an infeasible solve and what the search did: {"suggestions", "single_change_suffices",
    "suggestions_note", "suggestions_tried", "suggestions_time_s"} (also written into ``solution.extra``)."""
    t0 = time.perf_counter()
    program = solution.internals.get("program")
    registry = program.registry if program is not None else None
    candidates = _candidates(problem, solution, registry) if program is not None else []
    tried = {"single": 0, "pair": 0}
    singles: list = []
    seen: dict = {}
    for cand in candidates:
        name, r, limit, _ = cand
        if progress is not None:
            progress(1)
        tried["single"] += 1
        slack = _least_violation(problem, program, registry, [cand])
        if slack is None:
            continue
        found = _verified(problem, registry, [(r, limit, slack[name])], seen)
        if found is not None:
            singles.append(found)
    pairs: list = []
    if not singles:
        for pair in _pairs(candidates):
            if sum(not p["note"] for p in pairs) >= count:  # enough plausible pairs: the rest would rank after them
                break
            if progress is not None:
                progress(1)
            tried["pair"] += 1
            slack = _least_violation(problem, program, registry, list(pair))
            if slack is None:
                continue
            relaxed = [
                (r, limit, slack[name])
                for name, r, limit, _ in pair
                if slack[name] > 1e-9 * r.scale_for(problem, limit)
            ]
            if not relaxed:
                continue
            found = _verified(problem, registry, relaxed, seen)
            if found is not None:
                (singles if found["kind"] == "single" else pairs).append(found)
    out = _ranked(singles)[:count] if singles else _ranked(pairs)[:count]
    note = _note(candidates, tried, bool(singles), out)
    facts = {
        "suggestions": out,
        "single_change_suffices": bool(singles),
        "suggestions_note": note,
        "suggestions_tried": tried,
        "suggestions_time_s": time.perf_counter() - t0,
    }
    solution.extra.update(facts)
    return facts


def _note(candidates, tried, single: bool, out: list) -> str:
    if not candidates:
        return "no conflicting or binding requirement has its limit from a problem-file key: nothing to change"
    if single:
        return f"a single change suffices ({len(out)} verified of {tried['single']} tried)"
    head = f"no single change suffices ({tried['single']} limits tried, none solves alone)"
    if out:
        return f"{head}; {len(out)} verified pair{'s' if len(out) > 1 else ''} of {tried['pair']} tried"
    if not tried["pair"]:
        return f"{head}, and no two of them conflict with different keys to try as a pair"
    return (
        f"{head}, and no pair of the {tried['pair']} tried solves: relax more than two of the conflicting requirements"
    )


def suggestions(problem, solution, count: int = 3, progress=None) -> list:
    """Up to ``count`` verified changes for an infeasible solve, the best first: single changes of one limit
    [{"key", "value", "requirement", "change", "max_force_error", "objective", "changes", ...}], or, when no
    single change solves, pairs (``kind`` "pair", both in ``changes``). See :func:`search` for the facts kept
    in ``solution.extra``."""
    return search(problem, solution, count, progress)["suggestions"]
