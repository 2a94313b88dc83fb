"""What ``synth solve`` writes beside its report: solution.json, and the exit code of each status."""

from __future__ import annotations

import dataclasses

from synth.errors import InfeasibleError, ProblemError, SolverFailure
from synth.model import lsm

EXIT = {"optimal": 0, "infeasible": InfeasibleError.exit_code, "failed": SolverFailure.exit_code}


def solution_file(problem, solution) -> dict:
    """The problem the solve used, with [design] replaced by the optimum (SI) and a [solution]
    section: a valid input of ``synth evaluate`` and ``synth solve``.

    The point an infeasible or failed solve ends on may not be a valid [design] at all (springs out of
    compression, say): then the file keeps the problem's own [design] and holds that point in
    ``[solution] closest_design`` (SI) with the reason, so the report and its exit code are never lost
    to the writer."""
    closest = None
    if solution.extra.get("controller", {}).get("codesigned"):
        problem = solution.problem  # the co-designed [controller] the design was checked with
    plant = problem.plant
    if plant is not None and plant.identified_at_stiffness is None and problem.design is not None:
        # the [plant] was identified at the input's [design]: pinned, or the optimum written as [design]
        # would become the stiffness it applies to
        at = float(lsm.stiffness(problem.design, 0.0))
        problem = problem.replace(plant=dataclasses.replace(plant, identified_at_stiffness=at))
    try:
        data = problem.replace(design=solution.design, design_given=()).to_dict()
    except ProblemError as err:
        if solution.status == "optimal":
            raise
        data = problem.to_dict()
        closest = {"design": solution.design.to_dict(), "not_a_valid_design": str(err)[:300]}
    info = solution.solver_json()
    data["solution"] = {
        k: info[k]
        for k in (
            "status",
            "objective",
            "objective_kind",
            "ipopt_status",
            "iterations",
            "solve_time_s",
            "starts",
            "starts_converged",
            "refinements",
        )
    }
    if closest is not None:
        data["solution"]["closest_design"] = closest
    data["solution"]["source"] = str(problem.path)
    data["solution"]["units"] = "SI (m, rad, N, N/m, N*m/rad)"
    return data
