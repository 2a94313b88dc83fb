"""The parametric NLP of LSM synthesis (CasADi SX graph, IPOPT with exact derivatives).

The rows come from the requirement registry (:mod:`synth.requirements`): each requirement the
problem asks for is applied symbolically at the samples of its domain (0..q_H, 0..window: the
symmetry of the layout covers the other half). The objective minimises measures (the max or RMS
force error, the largest spring energy) through epigraph variables; a requirement that caps the
minimised measure bounds its epigraph variable.

Built once per problem *structure* (spring count, objective, sample points, which requirements are
present); the limits' values are row bounds and the problem quantities (R, q_H, window, Q_C, G) NLP
parameters, both set at call time, so sweeps re-solve without rebuilding, warm-started.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.model.design import Design
from synth.optimise.variables import NAMES, VariableSet, variable_set
from synth.problem.types import Problem
from synth.requirements import DEFAULT, MEASURES, Context, Registry, objective_measures

INF = math.inf


@dataclass(frozen=True)
class Row:
    """One constraint row: ``expr / scale`` within the bounds of ``name`` (a requirement or an
    epigraph row ``"<measure>_epigraph"``), at the sample ``q`` (a fraction of the domain; None at a point)."""

    name: str
    expr: object
    scale: float
    q: float | None = None
    side: str = ""  # epigraph rows: "upper" (value - t <= 0) or "lower" (value + t >= 0)


def _fractions(n: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def _sense_bounds(sense: str, limit: float) -> tuple[float, float]:
    return {"<=": (-INF, limit), ">=": (limit, INF), "==": (limit, limit), "|<=|": (-limit, limit)}[sense]


class LSMProgram:
    """The LSM synthesis NLP of one problem structure.

    Parameters
    ----------
    problem : Problem
        Supplies the structure (spring count, objective, sample counts, which requirements exist)
        and the scales.
    stroke_fractions, window_fractions : array, optional
        Sample angles as fractions of q_H (and of the control window), in 0..1; refinement adds
        points here.
    elastic : bool or tuple of names
        Build a phase-one problem: one slack per relaxable requirement (or only the named ones),
        minimise their sum.
    registry : Registry
        The requirements (default: :data:`synth.requirements.DEFAULT`).
    """

    def __init__(self, problem: Problem, stroke_fractions=None, window_fractions=None, elastic=False,
                 registry: Registry = DEFAULT):
        t0 = time.perf_counter()
        self.problem = problem
        self.registry = registry
        self.elastic = elastic
        opts = problem.solver
        self.stroke_fractions = np.unique(np.asarray(
            stroke_fractions if stroke_fractions is not None else _fractions((opts.samples + 1) // 2), float))
        self.window_fractions = np.unique(np.asarray(
            window_fractions if window_fractions is not None else _fractions(max(5, (opts.samples + 1) // 6)),
            float))
        self.variables: VariableSet = variable_set(problem)
        self.measures = objective_measures(problem)
        self.refs = {m: MEASURES[m].reference(problem) for m in MEASURES}
        self.structure = self.structure_of(problem)
        self._build()
        self.build_time = time.perf_counter() - t0

    def structure_of(self, problem: Problem) -> tuple:
        """What a problem must share with the one this program was built for, to be solved by it."""
        vs = variable_set(problem)
        phi = NAMES.index("phi")
        return (problem.springs.count, problem.objective.minimise, problem.objective.force_error_measure,
                tuple(r.name for r, _ in self.registry.active(problem)),
                bool(vs.lower[phi] == 0 == vs.upper[phi]))

    def fits(self, problem: Problem) -> bool:
        """True when this program can solve ``problem`` (same structure)."""
        return self.structure_of(problem) == self.structure

    # -- construction -------------------------------------------------------------------------
    def _samples(self, where: str, at_zero: bool) -> list:
        if where == "point":
            return [None]
        fr = self.stroke_fractions if where == "stroke" else self.window_fractions
        return [float(s) for s in fr if at_zero or s > 0]

    def _build(self):
        pb, vs = self.problem, self.variables
        x = ca.SX.sym("x", len(NAMES))
        p = ca.SX.sym("p", 1 + len(Context.FIELDS))  # R, then the Context fields
        R = p[0]
        ctx = Context.symbolic(p[1:])
        design = Design(**{name: x[i] * vs.scale[i] for i, name in enumerate(NAMES)},
                        n_springs=pb.springs.count, R=R)
        self.symbolic_design = design
        one_half = self.structure[-1]  # phi fixed at 0: the two spring halves coincide

        def values(fn, where, at_zero, halves):
            out = []
            for s in self._samples(where, at_zero):
                q = None if s is None else s * (ctx.q_H if where == "stroke" else ctx.window)
                v = fn(design, q, ctx)
                entries = (list(v)[:1] if one_half else list(v)) if halves else [v]
                out.extend((s, e) for e in entries)
            return out

        extra, self.extra_names, epi = [], [], {}
        for m in self.measures:
            sym = ca.SX.sym(m)
            extra.append(sym)
            self.extra_names.append(m)
            epi[m] = sym * self.refs[m]
        rows: list[Row] = []
        self._measure_exprs = {}
        for m, aggregate in self.measures.items():
            meas = MEASURES[m]
            vals = values(meas.value, meas.where, meas.at_zero, False)
            ref = self.refs[m]
            if aggregate == "rms":
                rms = ca.sqrt(sum(v * v for _, v in vals) / len(vals))
                rows.append(Row(f"{m}_epigraph", rms - epi[m], ref, side="upper"))
                self._measure_exprs[m] = rms
                continue
            for s, v in vals:
                rows.append(Row(f"{m}_epigraph", v - epi[m], ref, s, "upper"))
                if meas.absolute:
                    rows.append(Row(f"{m}_epigraph", v + epi[m], ref, s, "lower"))
            self._measure_exprs[m] = ca.mmax(ca.vertcat(*[ca.fabs(v) if meas.absolute else v for _, v in vals]))
        self.requirement_rows = {}
        for r, limit in self.registry.active(pb):
            scale = r.scale_for(pb, limit)
            aggregate = r.aggregate_for(pb)
            first = len(rows)
            if r.measure in self.measures and self.measures[r.measure] == aggregate:
                rows.append(Row(r.name, epi[r.measure], scale))
            else:
                vals = values(r.value, r.where, r.at_zero, r.halves)
                if aggregate == "rms":
                    rows.append(Row(r.name, ca.sqrt(sum(v * v for _, v in vals) / len(vals)), scale))
                else:
                    rows.extend(Row(r.name, v, scale, s) for s, v in vals)
            self.requirement_rows[r.name] = (first, len(rows))
        self.rows = rows

        weights = {"force_error": pb.objective.weight_force_error if pb.objective.minimise == "weighted" else 1.0,
                   "spring_energy": pb.objective.weight_spring_energy if pb.objective.minimise == "weighted" else 1.0}
        f = sum(weights[m] * sym for m, sym in zip(self.extra_names, extra))
        self.n_design = len(NAMES)
        X = ca.vertcat(x, *extra)
        g = ca.vertcat(*[r.expr / r.scale for r in rows])
        self._x, self._p, self._g = X, p, g
        self.slack_names = []
        if self.elastic:
            X, f, g = self._elastic(X, g)
        self._f = f
        nlp = {"x": X, "p": p, "f": f, "g": g}
        base = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": pb.solver.tolerance, "ipopt.max_iter": 3000, "ipopt.acceptable_iter": 15,
                "ipopt.acceptable_tol": 1e-7, "ipopt.constr_viol_tol": 1e-9, "error_on_fail": False}
        self.solver = ca.nlpsol("lsm", "ipopt", nlp, base)
        warm = dict(base)
        warm.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
                     "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_init": 1e-7,
                     "ipopt.warm_start_slack_bound_push": 1e-9})
        self.warm_solver = ca.nlpsol("lsm_warm", "ipopt", nlp, warm)
        self._evalf = ca.Function("rows", [self._x, p], [self._g])
        self._measuref = ca.Function("measures", [x, p], [ca.vertcat(*[self._measure_exprs[m]
                                                                        for m in self.extra_names] or [0])])

    def _elastic(self, X, g):
        """Phase one: one slack per relaxable requirement (or per named one); minimise their sum."""
        lbg, ubg = self.row_bounds(self.problem)
        chosen = self.elastic if isinstance(self.elastic, (tuple, list)) else None
        names = [r.name for r, _ in self.registry.active(self.problem)
                 if r.relaxable and (chosen is None or r.name in chosen)]
        s = ca.SX.sym("s", len(names))
        idx = {n: i for i, n in enumerate(names)}
        new_g, bounds = [], []
        for j, (row, lo, hi) in enumerate(zip(self.rows, lbg, ubg)):
            if row.name not in idx:
                new_g.append(g[j])
                bounds.append((lo, hi))
                continue
            sj = s[idx[row.name]]
            if np.isfinite(lo):
                new_g.append(g[j] + sj)
                bounds.append((lo, INF))
            if np.isfinite(hi):
                new_g.append(g[j] - sj)
                bounds.append((-INF, hi))
        self.slack_names = names
        self._elastic_rows = np.array(bounds, float).reshape(-1, 2)
        return ca.vertcat(X, s), ca.sum1(s), ca.vertcat(*new_g)

    # -- bounds and parameters at call time ------------------------------------------------------
    def parameters(self, problem: Problem) -> np.ndarray:
        return np.array([problem.envelope.reel_radius, *Context.of(problem).vector()], float)

    def row_bounds(self, problem: Problem):
        """(lbg, ubg) of the rows, scaled, from the problem's limits."""
        limits = {r.name: (r, lim) for r, lim in self.registry.active(problem)}
        lb, ub = np.empty(len(self.rows)), np.empty(len(self.rows))
        for j, row in enumerate(self.rows):
            if row.side == "upper":
                lo, hi = -INF, 0.0
            elif row.side == "lower":
                lo, hi = 0.0, INF
            else:
                r, lim = limits[row.name]
                lo, hi = _sense_bounds(r.sense, lim)
            lb[j], ub[j] = lo / row.scale, hi / row.scale
        return lb, ub

    def bounds(self, problem: Problem, variables_from: Problem | None = None):
        """All call-time inputs: lbx, ubx, lbg, ubg, p (scaled); the variable bounds from
        ``variables_from`` when given (phase one of a suggestion loosens the envelope's)."""
        if not self.fits(problem):
            raise ValueError("the problem's structure differs from the program's: build a new LSMProgram")
        vs = variable_set(variables_from or problem)
        lbx = list(vs.lower / self.variables.scale) + [0.0] * len(self.extra_names)
        ubx = list(vs.upper / self.variables.scale) + [INF] * len(self.extra_names)
        lbg, ubg = self.row_bounds(problem)
        if self.elastic:
            lbx += [0.0] * len(self.slack_names)
            ubx += [INF] * len(self.slack_names)
            lbg, ubg = self._elastic_rows[:, 0], self._elastic_rows[:, 1]
        return np.array(lbx), np.array(ubx), np.asarray(lbg), np.asarray(ubg), self.parameters(problem)

    # -- solving --------------------------------------------------------------------------------
    def initial_extra(self, design_x: np.ndarray, problem: Problem) -> list:
        """Initial epigraph variables consistent with a design point (scaled): 5 % above the measures."""
        vals = np.asarray(self._measuref(design_x, self.parameters(problem)), float).ravel()
        return [1.05 * v / self.refs[m] + 1e-3 for m, v in zip(self.extra_names, vals)]

    def solve(self, x0_design_si, problem: Problem | None = None, warm: dict | None = None,
              variables_from: Problem | None = None):
        """One IPOPT solve, cold from a design point (SI, NAMES order) or warm from an earlier raw
        result of this program (primal and dual). Returns a raw result dict."""
        problem = problem or self.problem
        lbx, ubx, lbg, ubg, p = self.bounds(problem, variables_from)
        if warm is not None:
            x0 = np.clip(np.asarray(warm["x"]).ravel(), lbx, ubx)
            solver = self.warm_solver
            args = {"lam_x0": warm["lam_x"], "lam_g0": warm["lam_g"]}
        else:
            xd = np.asarray(x0_design_si, float) / self.variables.scale
            xd = np.clip(xd, lbx[: self.n_design], ubx[: self.n_design])
            x0 = np.concatenate([xd, self.initial_extra(xd, problem)])
            if self.elastic:
                x0 = np.concatenate([x0, np.ones(len(self.slack_names))])
            solver = self.solver
            args = {}
        t0 = time.perf_counter()
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=p, **args)
        elapsed = time.perf_counter() - t0
        stats = solver.stats()
        xs = np.asarray(sol["x"]).ravel()
        return {
            "x": xs, "lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel(),
            "g": np.asarray(sol["g"]).ravel(), "f": float(sol["f"]), "status": stats["return_status"],
            "success": bool(stats["success"]), "iterations": int(stats.get("iter_count", 0)),
            "time": elapsed, "design_si": xs[: self.n_design] * self.variables.scale,
        }

    def design(self, design_si: np.ndarray, problem: Problem | None = None) -> Design:
        """A numeric Design from a solution vector (SI)."""
        problem = problem or self.problem
        vals = {name: float(v) for name, v in zip(NAMES, design_si)}
        return Design(**vals, n_springs=problem.springs.count, R=problem.envelope.reel_radius)

    def multipliers(self, raw: dict) -> dict:
        """Per requirement: the sum of its rows' IPOPT multipliers divided by the row scale (the change
        of the normalised objective per SI unit of the limit; positive: an upper limit binds)."""
        lam = raw["lam_g"]
        out = {}
        for name, (a, b) in self.requirement_rows.items():
            out[name] = float(sum(lam[j] / self.rows[j].scale for j in range(a, b))) if not self.elastic else 0.0
        return out

    def slacks(self, raw: dict) -> dict:
        """Phase one: each relaxed requirement's violation at the least-violation point, SI."""
        if not self.slack_names:
            return {}
        s = raw["x"][-len(self.slack_names):]
        scale = {r.name: r.scale for r in self.rows}
        return {n: float(v * scale[n]) for n, v in zip(self.slack_names, s)}
