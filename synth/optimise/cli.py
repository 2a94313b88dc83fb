"""``synth solve``: run the synthesis, write solution.json, report.md and plots, map the status."""

from __future__ import annotations

import copy
import sys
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


def run_solve(args) -> int:
    from synth.io import atomic_write_json, atomic_write_text
    from synth.optimise.solve import solve
    from synth.plots import write_evaluation_plots
    from synth.io import prepare_output_dir
    from synth.problem import load_problem

    problem = load_problem(args.file)
    solution = solve(problem)
    out = prepare_output_dir(Path(args.out) if args.out else Path("results") / problem.name, force=args.force)
    obj = solution.to_json()
    atomic_write_json(out / "solve.json", obj)
    atomic_write_json(out / "solution.json", solution_file(problem, solution))
    atomic_write_text(out / "report.md", solution.report() + "\n")
    write_evaluation_plots(solution.evaluation, out)
    if args.json:
        sys.stdout.write(__import__("json").dumps(obj, allow_nan=False) + "\n")
    else:
        sys.stdout.write(solution.report() + f"\nwritten to {out}/\n")
    if solution.status != "optimal":
        print(f"synth: {problem.path}: {solution.message}", file=sys.stderr)
    return EXIT[solution.status]
