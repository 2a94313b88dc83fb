"""Benchmark: synthesis of problems/liu2018.toml.

In one run: NLP construction (build_ms), a cold IPOPT solve from the first multistart point
(cold_ms), a warm-started re-solve after a 1 % change of the spring-energy cap (warm_ms; the
sweep use case: same program, new bounds), each the median of >= 20; and the same formulation
(same rows, bounds, scaling and start) solved by scipy.optimize SLSQP with finite-difference
derivatives (slsqp_ms, median of 5). SLSQP calls the NLP's functions through CasADi's virtual
machine, which answers a single call from Python sooner than the compiled library IPOPT uses
(the baseline gets the faster of the two). Process start-up is excluded; build_ms is the build of
a program whose compiled library is in the cache (build_graph_ms: building the graph anew).

Spring groups (issue 21), in the same run: the whole solve (multistart as shipped, refinement and dense
re-check: ``synth.optimise.solve``) of problems/liu2018_groups.toml ([4, 4], each group its own e, r, phi, l_st;
groups_solve_ms) against liu2018.toml's (one group; one_group_solve_ms), and the warm re-solve of each
(groups_warm_ms against warm_ms), with their ratios. A quick run (--repeat < 3) builds the groups' program
without the C compile (CasADi's VM) and times one solve of two starts of each: its ratios are not the shipped figures.

With --smoke (the tests' contract run): every case once (the builds, the cold, warm and SLSQP solves, and the
groups' as a quick run has them, their warm re-solve once too), without the process's warm-up solve; the same
JSON keys, figures that are not the benchmark's (SLSQP still solves the whole NLP: objective_slsqp is its optimum).

    python benchmarks/bench_solve.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import dataclasses

import numpy as np
from common import ROOT, arguments, emit, timed
from scipy.optimize import minimize

from synth.optimise import LSMProgram
from synth.optimise.solve import solve, start_points
from synth.problem import load_problem


def slsqp(program: LSMProgram, problem, x0_si):
    """The program's NLP (objective, rows, bounds) handed to SLSQP with finite differences (give it
    a program built with ``compile=False``: its functions answer single calls sooner)."""
    lbx, ubx, lbg, ubg, p = program.bounds(problem)
    f_fun, g_fun = program.functions()
    free = ubx > lbx
    fixed = np.where(free, 0.0, lbx)
    xd = np.clip(np.asarray(x0_si) / program.variables.scale, lbx[: program.n_design], ubx[: program.n_design])
    x0 = np.concatenate([xd, program.initial_extra(xd, problem)])

    def full(z):
        x = fixed.copy()
        x[free] = z
        return x

    eq = np.isfinite(lbg) & (lbg == ubg)
    lo = np.isfinite(lbg) & ~eq
    hi = np.isfinite(ubg) & ~eq
    cons = [
        {"type": "eq", "fun": lambda z: np.asarray(g_fun(full(z), p)).ravel()[eq] - lbg[eq]},
        {
            "type": "ineq",
            "fun": lambda z: np.concatenate(
                [
                    np.asarray(g_fun(full(z), p)).ravel()[lo] - lbg[lo],
                    ubg[hi] - np.asarray(g_fun(full(z), p)).ravel()[hi],
                ]
            ),
        },
    ]
    res = minimize(
        lambda z: float(f_fun(full(z), p)),
        x0[free],
        method="SLSQP",
        bounds=list(zip(lbx[free], np.where(np.isfinite(ubx[free]), ubx[free], None))),
        constraints=cons,
        options={"maxiter": 1000, "ftol": 1e-12},
    )
    return res


def main(argv=None):
    args = arguments(__doc__, 20, argv, smoke="the groups' as --repeat 1 has them")
    repeat = 1 if args.smoke else args.repeat

    def runs(n):  # timed runs of a case: n, or one in a smoke run
        return 1 if args.smoke else n

    problem = load_problem(ROOT / "problems" / "liu2018.toml")
    build_ms, program = timed(lambda: LSMProgram(problem), runs(5))
    build_graph_ms, graph = timed(lambda: LSMProgram(problem, compile=False), runs(3))
    x0 = start_points(problem, program.variables)[0]
    if not args.smoke:
        program.solve(x0, problem)  # warm-up of the process (first call)
    cold_ms, base = timed(lambda: program.solve(x0, problem), repeat)
    assert base["success"], base["status"]
    nudged = dataclasses.replace(
        problem,
        objective=dataclasses.replace(problem.objective, spring_energy_max=problem.objective.spring_energy_max * 1.01),
    )
    warm_ms, warm = timed(lambda: program.solve(None, nudged, warm=base), repeat)
    assert warm["success"], warm["status"]
    slsqp_ms, res = timed(lambda: slsqp(graph, problem, x0), runs(5))
    groups = _groups(problem, program, repeat, warm_ms, args.smoke)
    out = {
        "cold_ms": cold_ms,
        "warm_ms": warm_ms,
        "build_ms": build_ms,
        "build_graph_ms": build_graph_ms,
        "compiled": program.library is not None,
        "slsqp_ms": slsqp_ms,
        "ratio_slsqp_over_warm": slsqp_ms / warm_ms,
        "ratio_slsqp_over_cold": slsqp_ms / cold_ms,
        "objective": base["f"],
        "objective_slsqp": float(res.fun),
        "slsqp_success": bool(res.success),
        "slsqp_message": str(res.message),
        "cold_iterations": base["iterations"],
        "warm_iterations": warm["iterations"],
        "objective_warm_nudged": warm["f"],
        "objective_max_force_error_N": base["f"] * program.refs["force_error"],
        "repeat": repeat,
        "smoke": args.smoke,
        **groups,
    }
    emit(out, args.json)


def _nudged(problem):
    """The problem with its spring-energy cap 1 % higher (the sweep use case of a warm re-solve)."""
    cap = problem.objective.spring_energy_max * 1.01
    return dataclasses.replace(problem, objective=dataclasses.replace(problem.objective, spring_energy_max=cap))


def _groups(one, one_program, repeat: int, one_warm_ms: float, smoke: bool = False) -> dict:
    """The two-group problem's whole solve and warm re-solve against the one group's, in this run (``smoke``:
    as a quick run, the warm re-solve once)."""
    quick = smoke or repeat < 3
    problem = load_problem(ROOT / "problems" / "liu2018_groups.toml")
    if quick:  # the contract only: two starts each
        problem = problem.with_values({"solver.multistart": 2})
        one = one.with_values({"solver.multistart": 2})
    program = LSMProgram(problem, compile=not quick)
    n = 1 if quick else max(3, repeat // 4)
    one_solve_ms, one_solution = timed(lambda: solve(one, program=one_program), n)
    solve_ms, solution = timed(lambda: solve(problem, program=program), n)
    assert solution.status == "optimal", solution.status
    x0 = start_points(problem, program.variables)[0]
    base = program.solve(x0, problem)
    nudged = _nudged(problem)
    warm_ms, warm = timed(lambda: program.solve(None, nudged, warm=base), 1 if smoke else max(n, 3))
    return {
        "one_group_solve_ms": one_solve_ms,
        "groups_solve_ms": solve_ms,
        "ratio_groups_over_one_group_solve": solve_ms / one_solve_ms,
        "groups_warm_ms": warm_ms,
        "ratio_groups_over_one_group_warm": warm_ms / one_warm_ms,
        "groups_compiled": program.library is not None,
        "groups_max_force_error_N": solution.evaluation.metrics["max_force_error"],
        "one_group_max_force_error_N": one_solution.evaluation.metrics["max_force_error"],
        "groups_warm_success": bool(warm["success"]),
    }


if __name__ == "__main__":
    main()
