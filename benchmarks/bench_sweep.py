"""Benchmark: the 50-point epsilon front of problems/liu2018.toml, against pymoo's NSGA-II.

In one run: ``synth.sweep(problem, front=50)`` on 2 local workers (seconds, the median of
--repeat runs, each with a new pool of workers) and in this process (seconds_one_process); then
pymoo's NSGA-II on the same two objectives (spring energy, max force error) and the same constraints
(every requirement of the registry at the NLP's samples, the same variable bounds), given the wall
time of the 2-worker sweep (pymoo_seconds). NSGA-II searches the free design variables with the two
equalities (required force, rate from geometry) solved for q_st and L_tor, and evaluates a whole
population in one vectorised call. Both fronts are then re-checked on the dense grid; the
hypervolume of the points that pass it (their dense objectives) is measured against one reference
point, 10 % beyond the NLP front's largest spring energy and largest force error.
The compiled NLP libraries are in the disk cache (a sweep in another process makes sure);
seconds_first_call is the first sweep of this process (it loads them from disk), seconds the
median of the next ones (the parent keeps what it loaded, the workers it forks inherit it). Process
start-up and the problem's loading are excluded.

With --smoke (the tests' contract run): a front of 4 points in chains of 2 (:data:`SMOKE_POINTS`,
:data:`SMOKE_CHAIN`: each of the 2 workers warm-starts one point from its neighbour), each sweep once,
NSGA-II with a population of 10 for 0.05 s (:data:`SMOKE_POPULATION`, :data:`SMOKE_PYMOO_SECONDS`: its
first generations), and no other process to fill the disk cache first (the first sweep compiles what is
not there); the same JSON keys, figures that are not the benchmark's.

    python benchmarks/bench_sweep.py [--json] [--repeat N] [--smoke]
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import subprocess
import sys
import time

import casadi as ca
import numpy as np
from common import ROOT, arguments, emit

import synth
from synth.explore.recheck import recheck
from synth.model.design import Design
from synth.optimise import LSMProgram
from synth.optimise.variables import NAMES, variable_set
from synth.requirements import MEASURES, Context

POINTS = 50
POPULATION = 100
#: --smoke: the front's points, the points of a chain (the sweep's default: 25), NSGA-II's population and time
SMOKE_POINTS = 4
SMOKE_CHAIN = 2
SMOKE_POPULATION = 10
SMOKE_PYMOO_SECONDS = 0.05


def hypervolume(energy, error, ref) -> float:
    """Area dominated by the points (both objectives minimised) within the reference point, J*N:
    along the energy axis each point adds the strip between its error and the best error so far."""
    pts = sorted((e, f) for e, f in zip(energy, error) if e < ref[0] and f < ref[1])
    area, level = 0.0, ref[1]
    for e, f in pts:
        if f < level:
            area += (ref[0] - e) * (level - f)
            level = f
    return area


class Reduced:
    """The NLP's constraints and both objectives of designs given by their free variables, the two
    equalities solved (q_st from the rated force, L_tor from the rate), vectorised over a population."""

    def __init__(self, problem):
        self.problem = problem.replace(objective=dataclasses.replace(problem.objective, spring_energy_max=None))
        self.program = LSMProgram(self.problem, compile=False)
        vs = variable_set(self.problem)
        self.vs = vs
        self.free = [n for n in ("T_prime", "k", "l_st", "e", "r", "d")]
        idx = [NAMES.index(n) for n in self.free]
        lbx, ubx, self.lbg, self.ubg, self.p = self.program.bounds(self.problem)
        scale = self.program.variables.scale
        self.xl, self.xu = lbx[idx] * scale[idx], ubx[idx] * scale[idx]
        z = ca.SX.sym("z", len(self.free))
        vals = {n: vs.lower[i] for i, n in enumerate(NAMES)}  # the fixed ones (l0, phi)
        vals.update({n: z[j] for j, n in enumerate(self.free)})
        req, env, bar = self.problem.requirements, self.problem.envelope, self.problem.torsion_bar
        vals["q_st"] = req.rated_force * env.reel_radius / vals["T_prime"]
        vals["L_tor"] = bar.shear_modulus * math.pi * vals["d"] ** 4 / (32 * vals["T_prime"])
        x_design = ca.vertcat(*[vals[n] for n in NAMES])
        design = Design(**{n: vals[n] for n in NAMES}, n_springs=self.problem.springs.count, R=env.reel_radius)
        ctx = Context.of(self.problem)
        q = [float(s) * req.stroke for s in self.program.stroke_fractions]
        fe = ca.vertcat(*[MEASURES["force_error"].value(design, qi, ctx) for qi in q])
        en = ca.vertcat(*[MEASURES["spring_energy"].value(design, qi, ctx) for qi in q])
        energy, error = ca.mmax(en), ca.mmax(ca.fabs(fe))
        t = error / self.program.refs["force_error"]
        x = ca.vertcat(x_design / scale, t)
        _, g_fun = self.program.functions()
        g = g_fun(x, self.p)
        viol = ca.vertcat(
            ca.fmax(self.lbg - g, g - self.ubg),
            lbx[: len(NAMES)] - x_design / scale,
            x_design / scale - ubx[: len(NAMES)],
        )
        self.f = ca.Function("reduced", [z], [ca.vertcat(energy, error), ca.mmax(viol)])
        self._mapped = {}
        self.to_design = ca.Function("design", [z], [x_design])

    def evaluate(self, Z: np.ndarray):
        n = Z.shape[0]
        if n not in self._mapped:
            self._mapped[n] = self.f.map(n)
        F, G = self._mapped[n](Z.T)
        return np.asarray(F).T, np.asarray(G).reshape(-1, 1)

    def design(self, z) -> Design:
        x = np.asarray(self.to_design(z), float).ravel()
        return Design(
            **dict(zip(NAMES, map(float, x))), n_springs=self.problem.springs.count, R=self.problem.envelope.reel_radius
        )


def nsga2(reduced: Reduced, seconds: float, seed: int = 1, population: int = POPULATION):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from pymoo.termination.max_time import TimeBasedTermination

    class P(Problem):
        def __init__(self):
            super().__init__(n_var=len(reduced.free), n_obj=2, n_ieq_constr=1, xl=reduced.xl, xu=reduced.xu)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"], out["G"] = reduced.evaluate(np.asarray(X, float))

    t0 = time.perf_counter()
    res = minimize(P(), NSGA2(pop_size=population), TimeBasedTermination(seconds), seed=seed, verbose=False)
    elapsed = time.perf_counter() - t0
    X = np.atleast_2d(res.X) if res.X is not None else np.zeros((0, len(reduced.free)))
    return X, elapsed, int(res.algorithm.n_gen), int(res.algorithm.evaluator.n_eval)


def main(argv=None):
    args = arguments(__doc__, 3, argv, smoke=f"a front of {SMOKE_POINTS} points in chains of {SMOKE_CHAIN}")
    repeat = 1 if args.smoke else max(1, args.repeat)
    points, chain = (SMOKE_POINTS, SMOKE_CHAIN) if args.smoke else (POINTS, None)
    problem = synth.load(ROOT / "problems" / "liu2018.toml")
    if not args.smoke:  # in another process: every library compiled and in the disk cache
        subprocess.run(
            [
                sys.executable,
                "-c",
                f"import synth; synth.sweep({str(ROOT / 'problems' / 'liu2018.toml')!r}, front={POINTS}, workers=2)",
            ],
            check=True,
            capture_output=True,
        )
    import pandas  # noqa: F401  (imported by the first sweep otherwise; a library import, not the sweep's work)

    t = time.perf_counter()
    synth.sweep(problem, front=points, chain=chain, workers=2)  # the first in this process: loads the libraries
    first = time.perf_counter() - t
    times, df = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        df = synth.sweep(problem, front=points, chain=chain, workers=2)
        times.append(time.perf_counter() - t)
    seconds = statistics.median(times)
    one = []
    for _ in range(repeat):
        t = time.perf_counter()
        df1 = synth.sweep(problem, front=points, chain=chain, workers=1)
        one.append(time.perf_counter() - t)
    cols = [c for c in df.columns if c != "solve_time_s"]
    same = bool(df[cols].equals(df1[cols]))

    ok = df[df["passed"] & (df["status"] == "optimal")]
    ref = (1.1 * ok["spring_energy_max"].max(), 1.1 * ok["max_force_error"].max())
    hv = hypervolume(ok["spring_energy_max"], ok["max_force_error"], ref)

    reduced = Reduced(problem)
    if args.smoke:
        X, pymoo_seconds, generations, evaluations = nsga2(reduced, SMOKE_PYMOO_SECONDS, population=SMOKE_POPULATION)
    else:
        X, pymoo_seconds, generations, evaluations = nsga2(reduced, seconds)
    energy, error, passed = [], [], 0
    for z in X:
        rc = recheck(reduced.problem, reduced.design(z))
        if rc.passed:
            passed += 1
            energy.append(rc.metrics["spring_energy_max"])
            error.append(rc.metrics["max_force_error"])
    pymoo_hv = hypervolume(energy, error, ref)
    out = {
        "points": len(df),
        "seconds": seconds,
        "seconds_one_process": statistics.median(one),
        "seconds_first_call": first,
        "hypervolume": hv,
        "pymoo_seconds": pymoo_seconds,
        "pymoo_hypervolume": pymoo_hv,
        "ratio_hypervolume": hv / pymoo_hv if pymoo_hv > 0 else math.inf,
        "points_passed": int(len(ok)),
        "pymoo_front_points": int(len(X)),
        "pymoo_points_passed": passed,
        "pymoo_generations": generations,
        "pymoo_evaluations": evaluations,
        "reference_point": list(ref),
        "same_table_one_process": same,
        "seconds_all": times,
        "repeat": repeat if args.smoke else args.repeat,
        "smoke": args.smoke,
        "front": points,
        "warm_started": int(df["warm_started"].sum()),
        "iterations": int(df["iterations"].sum()),
    }
    emit(out, args.json)


if __name__ == "__main__":
    main()
