"""What to change when a problem is infeasible: the smallest change of one limit that makes it solve.

For each requirement phase one named (conflicting or binding) whose limit comes from a problem-file
key, a phase one with only that requirement relaxed finds the least violation of it while every
other requirement holds; that limit, rounded outward to three significant digits in engineering
units, is written as the key's value and the problem re-solved. Only changes that solve to optimal
are suggested, smallest relative change first.
"""

from __future__ import annotations

import math
from dataclasses import replace

from synth.errors import ProblemError
from synth.materials import MATERIALS
from synth.optimise.nlp import LSMProgram
from synth.optimise.solve import solve, start_points
from synth.problem.schema import SECTIONS
from synth.report import display

#: Starts of the multistart that verifies each suggested change.
VERIFY_STARTS = 8


def _key_unit(key: str) -> str:
    section, _, name = key.partition(".")
    spec = SECTIONS.get(section, {}).get(name)
    return spec.si_unit() if spec else "1"


def _outward(value: float, up: bool) -> float:
    """Round to 3 significant digits away from the current value (up or down)."""
    if value == 0:
        return 0.0
    exp = math.floor(math.log10(abs(value))) - 2
    step = 10.0**exp
    n = value / step
    return (math.ceil(n - 1e-9) if up else math.floor(n + 1e-9)) * step


def _text(value_si: float, unit: str, up: bool) -> str:
    shown, shown_unit = display(value_si, unit)
    rounded = _outward(shown, up)
    return f"{rounded:.6g} {shown_unit}".strip() if shown_unit else f"{rounded:.6g}"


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


def suggestions(problem, solution, count: int = 3, progress=None) -> list:
    """Up to ``count`` verified changes for an infeasible solve: [{"key", "value", "requirement",
    "change", "max_force_error", "objective"}], smallest relative change first."""
    program = solution.internals.get("program")
    if program is None:
        return []
    registry = program.registry
    names = [c["name"] for c in solution.conflicts] + list(solution.extra.get("binding", ()))
    seen, out = set(), []
    for name in names:
        if name in seen or name not in registry:
            continue
        seen.add(name)
        r = registry[name]
        limit = r.limit(problem)
        if not r.relaxable or r.key is None or limit is None:
            continue
        if progress is not None:
            progress(1)
        loose = _loosened(problem, r, limit)
        phase = LSMProgram(
            problem, program.stroke_fractions, program.window_fractions, elastic=(name,), registry=registry
        )
        results = [phase.solve(x, problem, variables_from=loose) for x in start_points(loose, phase.variables)[:3]]
        good = [x for x in results if x["success"]]
        if not good:
            continue
        violation = min(phase.slacks(x)[name] for x in good)
        up = r.sense in ("<=", "|<=|")
        for extra in (1.0, 1.02, 1.1):
            new_limit = limit + extra * violation if up else limit - extra * violation
            old_key = r.key_value(problem, limit) if r.key_value else limit
            new_key = r.key_value(problem, new_limit) if r.key_value else new_limit
            text = _text(new_key, _key_unit(r.key), new_key >= old_key)
            try:
                changed = problem.with_values({r.key: text})
            except ProblemError:
                break
            # verified by a solve of at most VERIFY_STARTS starts (up to 18 of them follow an infeasible one)
            s = solve(
                changed.replace(
                    solver=replace(changed.solver, multistart=min(changed.solver.multistart, VERIFY_STARTS))
                ),
                registry=registry,
            )
            if s.status == "optimal":
                out.append(
                    {
                        "key": r.key,
                        "value": text,
                        "requirement": name,
                        "change": abs(new_key - old_key) / max(abs(old_key), 1e-300),
                        "max_force_error": s.evaluation.metrics["max_force_error"],
                        "objective": s.objective,
                        "objective_kind": s.objective_kind,
                        "note": _plausibility(
                            r.key,
                            changed.torsion_bar.allowable_shear_stress
                            if r.key == "torsion_bar.allowable_shear_stress"
                            else new_key,
                        ),
                    }
                )
                break
    out.sort(key=lambda d: (bool(d["note"]), d["change"]))  # plausible changes first, smallest first
    return out[:count]
