"""What to change when a cam problem is infeasible: one limit of a conflicting requirement, moved out past its
violation and verified by the cam's own solve (:func:`synth.optimise.cam.solve`).

As the springs' single changes (:mod:`synth.optimise.suggest`: the key's new value rounded outward to three
significant digits in engineering units, written into the problem, the problem re-solved, only changes that solve
to optimal with the dense re-check holding suggested, the smallest relative change first), with one difference:
the violation is phase one's least violation with every requirement relaxed together (the cam's phase one,
:func:`synth.optimise.cam.phase_one`), not one requirement at a time, so each limit is tried at :data:`MARGINS`
times it before it is given up. No pairs are searched. Each trial is a solve of at most
:data:`~synth.optimise.suggest.VERIFY_STARTS` starts (1-60 s a solve for a cam, so the search can take minutes;
``synth solve --no-suggestions`` skips it).
"""

from __future__ import annotations

import dataclasses
import time

from synth.errors import ProblemError
from synth.optimise import cam as cam_opt
from synth.optimise.suggest import VERIFY_STARTS, change_of, plausibility
from synth.requirements import CAM

#: The least violation of phase one (all relaxed together) times these, tried in turn for each limit.
MARGINS = (1.0, 1.1, 1.5)


def _candidates(problem, solution) -> list:
    """(Requirement, limit SI, violation SI) of each conflict whose limit comes from one problem-file key."""
    out = []
    for c in solution.conflicts:
        r = CAM[c["name"]] if c["name"] in CAM.names else None
        if r is None or r.key is None or not r.relaxable:
            continue
        limit = r.limit(problem)
        if limit is None or isinstance(limit, tuple):
            continue
        out.append((r, float(limit), float(c["violation"])))
    return out


def _verified(problem, r, limit: float, violation: float, progress) -> dict | None:
    """The first margin whose change solves to optimal: the suggestion, or None."""
    for margin in MARGINS:
        change = change_of(problem, r, limit, violation, margin)
        try:
            changed = problem.with_values({change["key"]: change["value"]})
        except ProblemError:
            return None
        starts = min(changed.solver.multistart, VERIFY_STARTS)
        changed = changed.replace(solver=dataclasses.replace(changed.solver, multistart=starts))
        if progress is not None:
            progress(1)
        s = cam_opt.solve(changed)
        if s.status != "optimal":
            continue
        si = change.pop("_si")
        change["note"] = plausibility(change["key"], si)
        return {
            **{k: change[k] for k in ("key", "value", "requirement", "change", "note")},
            "max_force_error": s.metrics["max_force_error"],
            "objective": s.metrics[
                "spring_energy_max" if problem.objective.minimise == "spring_energy" else "max_force_error"
            ],
            "objective_kind": problem.objective.minimise,
            "kind": "single",
            "changes": [change],
            "total_change": change["change"],
            "verified": {
                "status": s.status,
                "dense_check": s.passed,
                "starts": s.starts,
                "solve_time_s": s.solve_time_s,
            },
        }
    return None


def search(problem, solution, count: int = 3, progress=None) -> dict:
    """The verified changes for an infeasible cam solve and what the search did, as the springs' search gives them
    ({"suggestions", "single_change_suffices", "suggestions_note", "suggestions_tried", "suggestions_time_s"}, also
    written into ``solution.extra``)."""
    t0 = time.perf_counter()
    candidates = _candidates(problem, solution)
    found: list = []
    for r, limit, violation in candidates:
        one = _verified(problem, r, limit, violation, progress)
        if one is not None:
            found.append(one)
        if len(found) >= count:
            break
    found.sort(key=lambda d: (bool(d["note"]), d["total_change"]))
    if not candidates:
        note = "no conflicting requirement has its limit from a problem-file key: nothing to change"
    elif found:
        note = f"a single change suffices ({len(found)} verified of {len(candidates)} conflicting limits)"
    else:
        note = (
            f"no single change suffices ({len(candidates)} conflicting limits tried, each moved out to "
            f"{MARGINS[-1]:g} x its violation; pairs are not searched for a cam)"
        )
    facts = {
        "suggestions": found[:count],
        "single_change_suffices": bool(found),
        "suggestions_note": note,
        "suggestions_tried": {"single": len(candidates), "pair": 0},
        "suggestions_time_s": time.perf_counter() - t0,
    }
    solution.extra.update(facts)
    return facts
