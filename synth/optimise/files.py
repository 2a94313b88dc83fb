"""What ``synth solve`` writes beside its report: solution.json, and the exit code of each status."""

from __future__ import annotations

import copy
from pathlib import Path

from synth.errors import InfeasibleError, SolverFailure

EXIT = {"optimal": 0, "infeasible": InfeasibleError.exit_code, "failed": SolverFailure.exit_code}


def solution_file(problem, solution) -> dict:
    """The problem as read, with [design] replaced by the optimum (SI) and a [solution] section:
    a valid input of ``synth evaluate`` and ``synth solve``."""
    data = copy.deepcopy(problem.raw)
    folder = Path(problem.path).resolve().parent
    scenarios = data.get("scenarios", [])
    for sc in scenarios if isinstance(scenarios, list) else [scenarios]:
        if isinstance(sc, dict) and isinstance(sc.get("file"), str):  # keep recorded motions reachable
            sc["file"] = str((folder / sc["file"]).resolve())
    design = solution.design.to_dict()
    data["design"] = {k: design[k] for k in ("T_prime", "q_st", "k", "l0", "l_st", "e", "r", "d", "L_tor", "phi")}
    info = solution.solver_json()
    data["solution"] = {k: info[k] for k in ("status", "objective", "objective_kind", "ipopt_status", "iterations",
                                             "solve_time_s", "starts", "starts_converged", "refinements")}
    data["solution"]["source"] = str(problem.path)
    data["solution"]["units"] = "SI (m, rad, N, N/m, N*m/rad)"
    return data
