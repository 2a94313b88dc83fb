"""The parametric NLP of LSM synthesis (CasADi SX graph, IPOPT with exact derivatives).

Built once per problem *structure* (spring count, objective kind, sample points); the
requirement values, envelope limits and caps enter as NLP parameters or as constraint bounds
at call time, so sweeps re-solve without rebuilding, warm-started.

Symmetry: for every offset phi the force error is odd in q and the spring energy, the stiffness
and the set of spring loads are even (model.md section 1b: the +phi and -phi halves mirror each
other), so the samples cover 0..q_H (and 0..control window); the dense re-check covers the
whole stroke.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.model import lsm
from synth.model.design import Design
from synth.optimise.variables import NAMES, VariableSet, variable_set
from synth.problem.types import Problem

INF = math.inf

#: Families that phase one may relax (the requirements); the physics equalities stay hard.
RELAXABLE = ("stability", "shear_stress", "torsion_bar_length", "no_torque_reversal", "spring_load_min",
             "spring_load_max", "compression", "spring_compression", "e_max", "r_min", "hinge_gap", "spring_energy_cap",
             "force_error_cap", "max_force_error", "max_force_error_window")


@dataclass(frozen=True)
class Row:
    """One constraint row: ``expr / scale`` in [lower / scale, upper / scale]; SI ``unit``."""

    family: str
    expr: object
    scale: float
    unit: str
    q: float | None = None


def reference_values(problem: Problem) -> dict:
    """Normalisation of the objectives (documented in the README).

    F_ref = 1 % of the rated force (N); E_ref = rated_force * R * q_H / 2, the ideal spring energy
    of a torsion bar at the no-reversal limit with min_force = rated_force (J).
    """
    req, env = problem.requirements, problem.envelope
    return {"force": 0.01 * req.rated_force, "energy": 0.5 * req.rated_force * env.reel_radius * req.stroke}


def _fractions(n: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


class LSMProgram:
    """The LSM synthesis NLP of one problem structure.

    Parameters
    ----------
    problem : Problem
        Supplies the structure (spring count, objective, sample counts) and the scales.
    stroke_fractions, window_fractions : array, optional
        Sample angles as fractions of q_H (and of the control window), in 0..1; refinement adds
        points here.
    elastic : bool
        Build the phase-one problem: one slack per relaxable family, minimise their sum.
    """

    def __init__(self, problem: Problem, stroke_fractions=None, window_fractions=None, elastic=False):
        t0 = time.perf_counter()
        self.problem = problem
        self.elastic = elastic
        opts = problem.solver
        self.stroke_fractions = np.unique(np.asarray(
            stroke_fractions if stroke_fractions is not None else _fractions((opts.samples + 1) // 2), float))
        self.window_fractions = np.unique(np.asarray(
            window_fractions if window_fractions is not None else _fractions(max(5, (opts.samples + 1) // 6)),
            float))
        self.variables: VariableSet = variable_set(problem)
        self.refs = reference_values(problem)
        self._build()
        self.build_time = time.perf_counter() - t0

    # -- construction -------------------------------------------------------------------------
    def _build(self):
        pb, vs, refs = self.problem, self.variables, self.refs
        obj = pb.objective
        x = ca.SX.sym("x", len(NAMES))
        p = ca.SX.sym("p", 5)  # R, q_H, control window, Q_C, G
        R, q_h, w, q_c, G = (p[i] for i in range(5))
        phys = {name: x[i] * vs.scale[i] for i, name in enumerate(NAMES)}
        design = Design(**phys, n_springs=pb.springs.count, R=R)
        self.symbolic_design = design
        use_t = obj.minimise in ("force_error", "weighted")
        use_e = obj.minimise in ("spring_energy", "weighted")
        extra, extra_names = [], []
        if use_t:
            extra.append(ca.SX.sym("t"))
            extra_names.append("force_error_slack")
        if use_e:
            extra.append(ca.SX.sym("E"))
            extra_names.append("spring_energy_slack")
        self.extra_names = extra_names
        t = extra[extra_names.index("force_error_slack")] * refs["force"] if use_t else None
        E = extra[extra_names.index("spring_energy_slack")] * refs["energy"] if use_e else None

        spr, req = pb.springs, pb.requirements
        fmax = spr.max_load
        f_scale = max(pb.requirements.rated_force, fmax)
        k_scale = max(req.min_stiffness, 1e-3 * float(vs.scale[0]) / pb.envelope.reel_radius)
        len_scale = max(pb.envelope.e_max, 1e-3)
        rows: list[Row] = []
        add = rows.append
        T, q_st, d, L = design.T_prime, design.q_st, design.d, design.L_tor
        add(Row("required_force", T * q_st / R, req.rated_force, "N"))
        add(Row("torsion_bar_rate", 32 * L * T / (math.pi * d**4 * G), 1.0, "1"))
        add(Row("shear_stress", 16 * (q_c + T * q_h) / (math.pi * d**3), pb.torsion_bar.allowable_shear_stress, "Pa"))
        add(Row("torsion_bar_length", L, max(pb.envelope.torsion_bar_length_max, 1e-3), "m"))
        add(Row("no_torque_reversal", T * q_h / R, req.min_force, "N"))
        add(Row("e_max", design.e, len_scale, "m"))
        add(Row("r_min", design.r, len_scale, "m"))
        add(Row("hinge_gap", design.e - design.r, len_scale, "m"))
        add(Row("l_st_below_l0", design.l0 - design.l_st, len_scale, "m"))
        for s in self.window_fractions:
            add(Row("stability", lsm.stiffness(design, s * w), k_scale, "N/rad", float(s)))
        phi_fixed_zero = vs.lower[NAMES.index("phi")] == 0 == vs.upper[NAMES.index("phi")]
        halves = (0,) if phi_fixed_zero else (0, 1)
        fe_rows, energy_exprs = [], []
        for s in self.stroke_fractions:
            q = s * q_h
            forces = lsm.spring_forces(design, q)
            for h in halves:
                add(Row("spring_load_min", forces[h], f_scale, "N", float(s)))
                add(Row("spring_load_max", forces[h], f_scale, "N", float(s)))
                delta = lsm.compression(design, q)[h]
                add(Row("spring_compression", delta / design.l0, 1.0, "1", float(s)))
                if spr.load_window[0] == 0:
                    add(Row("compression", delta, len_scale, "m", float(s)))
            energy_exprs.append((float(s), lsm.spring_energy(design, q)))
            if s > 0:
                fe_rows.append((float(s), lsm.force_error(design, q)))
        for s in self.window_fractions:
            if s > 0:
                add(Row("max_force_error_window", lsm.force_error(design, s * w), f_scale, "N", float(s)))
        for s, fe in fe_rows:
            add(Row("max_force_error", fe, f_scale, "N", s))
        rms = ca.sqrt(sum(fe * fe for _, fe in fe_rows) / len(fe_rows)) if fe_rows else 0
        if use_t:
            if obj.force_error_measure == "max":
                for s, fe in fe_rows:
                    add(Row("force_error_slack_upper", fe - t, refs["force"], "N", s))
                    add(Row("force_error_slack_lower", fe + t, refs["force"], "N", s))
            else:
                add(Row("force_error_slack_upper", rms - t, refs["force"], "N"))
            add(Row("force_error_cap", t, refs["force"], "N"))
        else:
            if obj.force_error_measure == "max":
                for s, fe in fe_rows:
                    add(Row("force_error_cap", fe, refs["force"], "N", s))
            else:
                add(Row("force_error_cap", rms, refs["force"], "N"))
        for s, v in energy_exprs:
            if use_e:
                add(Row("spring_energy_slack", v - E, refs["energy"], "J", s))
            else:
                add(Row("spring_energy_cap", v, refs["energy"], "J", s))
        if use_e:
            add(Row("spring_energy_cap", E, refs["energy"], "J"))
        # rows whose limits are both absent (optional requirements and caps not given) are dropped:
        # whether a limit is present is part of the structure, its value is not
        lbg, ubg = self._si_bounds(pb, rows)
        self.rows = [r for r, lo, hi in zip(rows, lbg, ubg) if np.isfinite(lo) or np.isfinite(hi)]
        rows = self.rows

        if obj.minimise == "force_error":
            f = t / refs["force"]
        elif obj.minimise == "spring_energy":
            f = E / refs["energy"]
        else:
            f = obj.weight_force_error * t / refs["force"] + obj.weight_spring_energy * E / refs["energy"]
        self.rms_expr = rms
        self.n_design = len(NAMES)
        X = ca.vertcat(x, *extra)
        g = ca.vertcat(*[r.expr / r.scale for r in rows])
        self._x, self._p, self._g = X, p, g
        self.slack_families = []
        if self.elastic:
            X, f, g = self._elastic(X, g)
        self._f = f
        nlp = {"x": X, "p": p, "f": f, "g": g}
        base = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": pb.solver.tolerance, "ipopt.max_iter": 3000, "ipopt.acceptable_iter": 15,
                "ipopt.acceptable_tol": 1e-7, "ipopt.constr_viol_tol": 1e-9,
                "error_on_fail": False}
        self.solver = ca.nlpsol("lsm", "ipopt", nlp, base)
        warm = dict(base)
        warm.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
                     "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_init": 1e-7,
                     "ipopt.warm_start_slack_bound_push": 1e-9})
        self.warm_solver = ca.nlpsol("lsm_warm", "ipopt", nlp, warm)
        self._evalf = ca.Function("rows", [self._x, p], [self._g, rms])

    def _elastic(self, X, g):
        """Phase one: one slack per relaxable family with a finite bound; minimise their sum."""
        lbg, ubg = self.row_bounds(self.problem)
        fams = sorted({r.family for r, lo, hi in zip(self.rows, lbg, ubg)
                       if r.family in RELAXABLE and (np.isfinite(lo) or np.isfinite(hi))})
        s = ca.SX.sym("s", len(fams))
        idx = {f: i for i, f in enumerate(fams)}
        new_g, new_bounds, origin = [], [], []
        for j, (r, lo, hi) in enumerate(zip(self.rows, lbg, ubg)):
            if r.family not in idx:
                new_g.append(g[j])
                new_bounds.append((lo, hi))
                origin.append(j)
                continue
            sj = s[idx[r.family]]
            if np.isfinite(lo):
                new_g.append(g[j] + sj)
                new_bounds.append((lo, INF))
                origin.append(j)
            if np.isfinite(hi):
                new_g.append(g[j] - sj)
                new_bounds.append((-INF, hi))
                origin.append(j)
        self.slack_families = fams
        self._elastic_bounds = np.array(new_bounds).reshape(-1, 2)
        self._elastic_origin = origin
        return ca.vertcat(X, s), ca.sum1(s), ca.vertcat(*new_g)

    # -- bounds and parameters at call time ------------------------------------------------------
    def parameters(self, problem: Problem) -> np.ndarray:
        env, req = problem.envelope, problem.requirements
        return np.array([env.reel_radius, req.stroke, req.control_window, req.design_force * env.reel_radius,
                         problem.torsion_bar.shear_modulus])

    def row_bounds(self, problem: Problem):
        """(lbg, ubg) of the rows, scaled, from the problem's values (inf where absent)."""
        lb, ub = self._si_bounds(problem, self.rows)
        scale = np.array([r.scale for r in self.rows])
        return lb / scale, ub / scale

    @staticmethod
    def _si_bounds(problem: Problem, rows):
        req, env, spr, obj = problem.requirements, problem.envelope, problem.springs, problem.objective
        cap = lambda v: INF if v is None else v  # noqa: E731
        si = {
            "required_force": (req.rated_force, req.rated_force),
            "torsion_bar_rate": (1.0, 1.0),
            "shear_stress": (-INF, problem.torsion_bar.allowable_shear_stress),
            "torsion_bar_length": (-INF, env.torsion_bar_length_max),
            "no_torque_reversal": (-INF, req.min_force),
            "e_max": (-INF, env.e_max),
            "r_min": (env.r_min, INF),
            "hinge_gap": (env.hinge_gap_min, INF),
            "l_st_below_l0": (0.0, INF),
            "stability": (req.min_stiffness, INF),
            "spring_load_min": (spr.load_window[0] * spr.max_load, INF),
            "spring_load_max": (-INF, spr.load_window[1] * spr.max_load),
            "compression": (0.0, INF),
            "spring_compression": (-INF, spr.max_compression),
            "max_force_error": (-cap(req.max_force_error), cap(req.max_force_error)),
            "max_force_error_window": (-cap(req.max_force_error_window), cap(req.max_force_error_window)),
            "force_error_slack_upper": (-INF, 0.0),
            "force_error_slack_lower": (0.0, INF),
            "spring_energy_slack": (-INF, 0.0),
            "spring_energy_cap": (-INF, cap(obj.spring_energy_max)),
        }
        fe_cap = cap(obj.force_error_max)
        lb, ub = [], []
        for r in rows:
            if r.family == "force_error_cap":  # per-sample rows are two-sided, slack/RMS rows not
                lo, hi = (-fe_cap if r.q is not None else -INF), fe_cap
            else:
                lo, hi = si[r.family]
            lb.append(lo)
            ub.append(hi)
        return np.array(lb, float), np.array(ub, float)

    def bounds(self, problem: Problem):
        """All call-time inputs: lbx, ubx, lbg, ubg, p (scaled)."""
        vs = variable_set(problem)
        lbx = list(vs.lower / self.variables.scale)
        ubx = list(vs.upper / self.variables.scale)
        for name in self.extra_names:
            lbx.append(0.0)
            ubx.append(INF)
        lbg, ubg = self.row_bounds(problem)
        if self.elastic:
            lbx += [0.0] * len(self.slack_families)
            ubx += [INF] * len(self.slack_families)
            lbg, ubg = self._elastic_bounds[:, 0], self._elastic_bounds[:, 1]
        return np.array(lbx), np.array(ubx), np.asarray(lbg), np.asarray(ubg), self.parameters(problem)

    # -- solving --------------------------------------------------------------------------------
    def initial_extra(self, design_x: np.ndarray, problem: Problem) -> list:
        """Initial slacks consistent with a design point (scaled)."""
        g, rms = self._evalf(np.concatenate([design_x, np.zeros(len(self.extra_names))]),
                             self.parameters(problem))
        g = np.asarray(g).ravel()
        out = []
        for name in self.extra_names:
            if name == "force_error_slack":
                fam = "max_force_error" if problem.objective.force_error_measure == "max" else None
                vals = [abs(g[j]) * r.scale for j, r in enumerate(self.rows) if r.family == fam]
                val = max(vals) if vals else float(rms)
                out.append(1.05 * val / self.refs["force"] + 1e-3)
            else:
                vals = [g[j] * r.scale for j, r in enumerate(self.rows) if r.family == "spring_energy_slack"]
                out.append(1.05 * max(vals) / self.refs["energy"] + 1e-3)
        return out

    def solve(self, x0_design_si, problem: Problem | None = None, warm: dict | None = None):
        """One IPOPT solve, cold from a design point (SI, NAMES order) or warm from an earlier raw
        result of this program (primal and dual). Returns a raw result dict."""
        problem = problem or self.problem
        lbx, ubx, lbg, ubg, p = self.bounds(problem)
        if warm is not None:
            x0 = np.asarray(warm["x"]).ravel()
            solver = self.warm_solver
            args = {"lam_x0": warm["lam_x"], "lam_g0": warm["lam_g"]}
        else:
            xd = np.asarray(x0_design_si, float) / self.variables.scale
            xd = np.clip(xd, lbx[: self.n_design], ubx[: self.n_design])
            x0 = np.concatenate([xd, self.initial_extra(xd, problem)])
            if self.elastic:
                x0 = np.concatenate([x0, np.ones(len(self.slack_families))])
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

    def row_values(self, raw: dict, problem: Problem | None = None) -> np.ndarray:
        """Rows (scaled) at a solution of the non-elastic problem."""
        problem = problem or self.problem
        g, _ = self._evalf(raw["x"][: self.n_design + len(self.extra_names)], self.parameters(problem))
        return np.asarray(g).ravel()
