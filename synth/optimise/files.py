"""What ``synth solve`` writes beside its report: solution.json, and the exit code of each status."""

from __future__ import annotations

from synth.errors import InfeasibleError, SolverFailure

EXIT = {"optimal": 0, "infeasible": InfeasibleError.exit_code, "failed": SolverFailure.exit_code}


def solution_file(problem, solution) -> dict:
    """The problem the solve used, with [design] replaced by the optimum (SI) and a [solution]
    section: a valid input of ``synth evaluate`` and ``synth solve``."""
    data = problem.replace(design=solution.design, design_given=()).to_dict()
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
    data["solution"]["source"] = str(problem.path)
    data["solution"]["units"] = "SI (m, rad, N, N/m, N*m/rad)"
    return data
