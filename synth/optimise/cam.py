"""Synthesis of the cam LSM's profile (issue 22): a CasADi NLP of the torsion bar, the followers and the lift's
spline knots, solved by IPOPT with exact derivatives from closed-form starts, re-checked densely.

Variables (SI; bounds from ``[variables]`` or these defaults, Q_C = design_force * R, q_H the half stroke):

================  ======================================  ===========
T_prime           0.01 .. 1 x Q_C / q_H                    N*m/rad
q_st              0 .. pi                                  rad
d, L_tor          0.5 .. 200 mm, 1 mm .. L_max             m
base_radius       r_min .. e_max                           m
roller_radius     3 .. 30 mm                               m
follower_rate     10 .. 5000 N/mm                          N/m
follower_preload  0.1 .. 50 mm                             m
lift (each knot)  0 .. e_max - r_min; the last 0             m
================  ======================================  ===========

The lift is 0 at the stroke's ends (its last knot fixed): the base circle is where the rollers are at +-q_H and
the follower preload their springs' compression there. Without it the base radius, the preload and the lift
would be one direction of the same cam (R_b + t, c0 + t, s - t).

Rows: every requirement of :data:`synth.requirements.CAM` the problem asks for, at the samples of its domain
(0..q_H and 0..window: the profile is even, the force error odd). The objective minimises the largest |force
error| (epigraph), the largest spring energy, or both weighted, as ``[objective]`` says. Starts: the closed
form (:func:`synth.model.cam.closed_form_design`) for a seeded Latin hypercube of (T', k_f, energy ratio), the
torsion bar completed for each start as ``synth solve`` does.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from synth.checks import checks_table
from synth.model import cam as cam_model
from synth.model import lsm, torsion_bar
from synth.optimise.solve import latin_hypercube
from synth.problem.cam import BAR_VARIABLES, CAM_VARIABLES, CamProblem
from synth.report import fmt, table
from synth.requirements import CAM, CamContext, Registry, cam_checks, grid, objective_measures

INF = math.inf
#: The weight of the least spring energy among designs of the same objective (normalised): a tie-break.
TIE_WEIGHT = 1e-3
#: Most rounds of a limit held further inside after a dense re-check that fails between the samples.
MAX_REFINEMENTS = 3
_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.max_iter": 3000,
    "ipopt.tol": 1e-9,
    "ipopt.constr_viol_tol": 1e-9,
    "error_on_fail": False,
    "show_eval_warnings": False,  # an iterate whose rows overflow is rejected by IPOPT (it steps back)
    # the starts lie on the lift's bounds (the closed form is 0 at the stroke's end, next to the fixed knot): a
    # default push off them kinks the profile into an undercut before the first iteration
    "ipopt.bound_push": 1e-8,
    "ipopt.bound_frac": 1e-8,
}


def names_of(problem: CamProblem) -> tuple:
    """The NLP's variables: the torsion bar's, the cam's, then ``lift_0`` .. one per knot."""
    return BAR_VARIABLES + CAM_VARIABLES + tuple(f"lift_{j}" for j in range(problem.cam.profile_points))


def default_bounds(problem: CamProblem) -> dict:
    """The default bounds of each variable (module docstring), SI."""
    env, req = problem.envelope, problem.requirements
    q_c = lsm.design_torque(req.design_force, env.reel_radius)
    return {
        "T_prime": (0.01 * q_c / req.stroke, q_c / req.stroke),
        "q_st": (0.0, math.pi),
        "d": (0.5e-3, 0.2),
        "L_tor": (1e-3, env.torsion_bar_length_max),
        "base_radius": (env.r_min, env.e_max),
        "roller_radius": (3e-3, 30e-3),
        "follower_rate": (1e4, 5e6),
        "follower_preload": (1e-4, 0.05),
        "lift": (0.0, max(env.e_max - env.r_min, 1e-3)),
    }


@dataclass(frozen=True)
class Bounds:
    """Lower and upper bounds, the inits given and the scales of the variables, in :func:`names_of` order."""

    names: tuple
    lower: np.ndarray
    upper: np.ndarray
    init: np.ndarray
    scale: np.ndarray


def bounds_of(problem: CamProblem) -> Bounds:
    defaults = default_bounds(problem)
    names = names_of(problem)
    lo, hi, init = [], [], []
    last = f"lift_{problem.cam.profile_points - 1}"
    for name in names:
        base = "lift" if name.startswith("lift_") else name
        a, b = defaults[base]
        given = problem.variables.get(base)
        x0 = None
        if name == last:  # the base circle at the stroke's ends: R_b, c0 and the lift are otherwise one
            a = b = 0.0  # direction (R_b + t, c0 + t, s - t is the same cam), and R_b a circle never touched
        elif given is not None:
            ga, gb, x0 = given
            a, b = (a if ga is None else ga), (b if gb is None else gb)
        lo.append(a)
        hi.append(b)
        init.append(np.nan if x0 is None else x0)
    lo_a, hi_a = np.array(lo), np.array(hi)
    scale = np.where((lo_a > 0) & (hi_a > 0), np.sqrt(lo_a * hi_a), np.maximum(np.abs(lo_a), np.abs(hi_a)))
    return Bounds(names, lo_a, hi_a, np.array(init), np.where(scale > 0, scale, 1.0))


def design_of(problem: CamProblem, names, values) -> cam_model.CamDesign:
    """The cam design of the variables' values (floats or symbols)."""
    v = dict(zip(names, values))
    n = problem.cam.profile_points
    spec = problem.cam
    return cam_model.CamDesign(
        T_prime=v["T_prime"],
        q_st=v["q_st"],
        d=v["d"],
        L_tor=v["L_tor"],
        R=problem.envelope.reel_radius,
        stroke=problem.requirements.stroke,
        base_radius=v["base_radius"],
        roller_radius=v["roller_radius"],
        follower_rate=v["follower_rate"],
        follower_preload=v["follower_preload"],
        lift=tuple(v[f"lift_{j}"] for j in range(n)),
        followers=spec.followers,
        roller_width=spec.roller_width,
        contact_modulus=spec.contact_modulus,
    )


def values_of(names, design: cam_model.CamDesign) -> np.ndarray:
    d = design.to_dict()
    lift = d["lift"]
    return np.array([float(lift[int(n[5:])]) if n.startswith("lift_") else float(d[n]) for n in names])


class CamProgram:
    """The cam LSM's NLP of one problem (module docstring)."""

    def __init__(self, problem: CamProblem, registry: Registry = CAM, density: int = 1):
        t0 = time.perf_counter()
        self.problem, self.registry = problem, registry
        self.bounds = bounds_of(problem)
        n = len(self.bounds.names)
        x = ca.SX.sym("x", n)
        design = design_of(problem, self.bounds.names, [x[i] * self.bounds.scale[i] for i in range(n)])
        ctx = CamContext.of(problem)
        req = problem.requirements
        samples = density * max(problem.solver.samples // 2 + 1, 2 * problem.cam.profile_points + 1)
        where = {
            "stroke": np.linspace(0.0, req.stroke, samples),
            "window": np.linspace(0.0, req.control_window, max(17, samples)),
            "point": np.zeros(1),
        }
        rows, lbg, ubg, names = [], [], [], []
        self._row_info: list = []  # (requirement, sense, scale) of each requirement row
        for r, limit in registry.active(problem):
            v = ca.vertcat(r.value(design, where[r.where], ctx))
            if r.where != "point" and r.name.startswith("max_force_error"):
                v = v[1:]  # q = 0: zero by symmetry
            scale = r.scale_for(problem, limit)
            lo, hi = {"<=": (-INF, limit), ">=": (limit, INF), "==": (limit, limit), "|<=|": (-limit, limit)}[r.sense]
            for k in range(v.shape[0]):
                rows.append(v[k] / scale)
                lbg.append(lo / scale)
                ubg.append(hi / scale)
                names.append(r.name)
                self._row_info.append((r.name, r.sense, scale))
        measures = objective_measures(problem)
        f_ref = 0.01 * req.rated_force
        e_ref = 0.5 * req.rated_force * problem.envelope.reel_radius * req.stroke  # as the springs' LSM's
        extra: list = []
        kinds: list = []
        objective: Any = 0
        weights = problem.objective
        if "force_error" in measures or "force_error_built" in measures:
            t = ca.SX.sym("t_fe")
            fe = ca.vertcat(cam_model.force_error(design, where["stroke"][1:]))
            for k in range(fe.shape[0]):
                rows += [(fe[k] - t * f_ref) / f_ref, (fe[k] + t * f_ref) / f_ref]
                lbg += [-INF, 0.0]
                ubg += [0.0, INF]
                names += ["force_error_epigraph"] * 2
            extra.append(t)
            kinds.append("force_error")
            objective = objective + (weights.weight_force_error if weights.minimise == "weighted" else 1.0) * t
        if "spring_energy" in measures:
            t = ca.SX.sym("t_e")
            en = ca.vertcat(cam_model.spring_energy(design, where["stroke"]))
            for k in range(en.shape[0]):
                rows.append((en[k] - t * e_ref) / e_ref)
                lbg.append(-INF)
                ubg.append(0.0)
                names.append("spring_energy_epigraph")
            extra.append(t)
            kinds.append("spring_energy")
            objective = objective + (weights.weight_spring_energy if weights.minimise == "weighted" else 1.0) * t
        self.n_design = n
        self.extra = len(extra)
        self.kinds = kinds
        self.row_names = names
        self.refs = {"force_error": f_ref, "spring_energy": e_ref}
        # ties broken by the least spring energy at q = 0 (a weight of 1e-3 on it, normalised)
        objective = objective + TIE_WEIGHT * ca.vertcat(cam_model.spring_energy(design, [0.0]))[0] / e_ref
        X = ca.vertcat(x, *extra)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self._fe = ca.Function(
            "fe", [x], [ca.mmax(ca.fabs(ca.vertcat(cam_model.force_error(design, where["stroke"]))))]
        )
        self._en = ca.Function("en", [x], [ca.mmax(ca.vertcat(cam_model.spring_energy(design, where["stroke"])))])
        nlp = {"x": X, "f": objective, "g": ca.vertcat(*rows)}
        self.solver = ca.nlpsol("cam", "ipopt", nlp, _OPTIONS)
        self.build_time = time.perf_counter() - t0

    def _bounds_with(self, backoff: dict) -> tuple:
        """The rows' bounds with each named requirement's limit moved inward by its backoff (SI)."""
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        for k, (name, sense, scale) in enumerate(self._row_info):
            b = backoff.get(name, 0.0) / scale
            if sense == ">=":
                lbg[k] += b
            elif sense == "<=":
                ubg[k] -= b
            elif sense == "|<=|":
                lbg[k] += b
                ubg[k] -= b
        return lbg, ubg

    def solve(self, x0_si: np.ndarray, backoff: dict | None = None) -> dict:
        b = self.bounds
        xd = np.clip(x0_si, b.lower, b.upper) / b.scale
        measure = {"force_error": self._fe, "spring_energy": self._en}
        extra0 = [1.05 * float(measure[k](xd)) / self.refs[k] + 1e-3 for k in self.kinds]
        lbx = np.concatenate([b.lower / b.scale, np.zeros(self.extra)])
        ubx = np.concatenate([b.upper / b.scale, np.full(self.extra, INF)])
        t0 = time.perf_counter()
        lbg, ubg = self._bounds_with(backoff or {})
        sol = self.solver(x0=np.concatenate([xd, extra0]), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self.solver.stats()
        if stats["return_status"] == "NonIpopt_Exception_Thrown":
            raise KeyboardInterrupt
        xs = np.asarray(sol["x"]).ravel()
        return {
            "x": xs,
            "f": float(sol["f"]),
            "success": bool(stats["success"]),
            "status": stats["return_status"],
            "iterations": int(stats.get("iter_count", 0)),
            "time": time.perf_counter() - t0,
            "design_si": xs[: self.n_design] * b.scale,
        }


def start_points(problem: CamProblem, bounds: Bounds) -> list:
    """Closed-form starts (module docstring), the torsion bar completed for each."""
    req, env, bar = problem.requirements, problem.envelope, problem.torsion_bar
    n, N = problem.cam.profile_points, problem.cam.followers
    idx = {name: i for i, name in enumerate(bounds.names)}
    u = latin_hypercube(max(1, problem.solver.multistart), 3, problem.solver.seed)
    out = []
    for row in u:

        def between(name, frac, log=True):
            lo, hi = bounds.lower[idx[name]], bounds.upper[idx[name]]
            if log and lo > 0:
                return math.exp(math.log(lo) + frac * (math.log(hi) - math.log(lo)))
            return lo + frac * (hi - lo)

        x = np.where(np.isnan(bounds.init), 0.5 * (bounds.lower + bounds.upper), bounds.init)
        T = between("T_prime", 0.7 + 0.25 * row[0])  # high in the range: a bar within its length limit
        k = between("follower_rate", 0.3 + 0.6 * row[1])
        ratio = 1.3 + 1.5 * row[2]  # the springs' energy at q = 0 over the ideal bound
        x_H = req.stroke * math.sqrt((ratio - 1) * T / (N * k))
        x[idx["T_prime"]], x[idx["follower_rate"]], x[idx["follower_preload"]] = T, k, x_H
        x[idx["q_st"]] = req.rated_force * env.reel_radius / T
        d = torsion_bar.min_diameter(
            torsion_bar.peak_torque(lsm.design_torque(req.design_force, env.reel_radius), T, req.stroke),
            bar.allowable_shear_stress,
        )
        x[idx["d"]], x[idx["L_tor"]] = d, torsion_bar.length_for_rate(bar.shear_modulus, d, T)
        x[idx["base_radius"]] = between("base_radius", 0.5, log=False)
        x[idx["roller_radius"]] = between("roller_radius", 0.5)
        lift = cam_model.closed_form_lift(T, N, k, x_H, req.stroke, cam_model.knots(n) * req.stroke)
        for j in range(n):
            x[idx[f"lift_{j}"]] = lift[j]
        out.append(np.clip(x, bounds.lower, bounds.upper))
    return out


@dataclass(frozen=True, repr=False)
class CamSolution:
    """A synthesised cam LSM.

    Attributes
    ----------
    problem : the CamProblem;  status : "optimal" (the dense re-check passes), "infeasible" or "failed"
    design : the optimum (CamDesign);  checks : the dense re-check;  metrics : figures of the optimum, SI
    starts, starts_converged, iterations : the multistart;  solve_time_s : seconds
    """

    problem: CamProblem
    status: str
    design: cam_model.CamDesign | None
    checks: tuple
    metrics: dict
    starts: int
    starts_converged: int
    iterations: int
    solve_time_s: float
    extra: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return self.status == "optimal"

    @property
    def message(self) -> str:
        """What went wrong, one line ("" when optimal)."""
        if self.passed:
            return ""
        failing = [c.describe() for c in self.checks if not c.passed]
        return f"the cam {self.status}: " + ("; ".join(failing[:3]) or self.extra.get("ipopt_status", ""))

    def suggestion_hint(self) -> str:
        return ""

    def profile(self, points: int = 721) -> dict:
        """The profile over the stroke (:func:`synth.model.cam.profile`), SI."""
        if self.design is None:
            raise ValueError("no design")
        q = np.linspace(-self.problem.requirements.stroke, self.problem.requirements.stroke, points)
        return cam_model.profile(self.design, q)

    def to_json(self) -> dict:
        """The ``synth solve --json`` object of a cam: status, design (the torsion bar), cam, metrics, checks."""
        d = self.design.to_dict() if self.design is not None else None
        out: dict = {"problem": self.problem.name, "mechanism": "cam", "status": self.status}
        if d is not None:
            prof = self.profile(181)
            out["design"] = {k: d[k] for k in ("T_prime", "q_st", "d", "L_tor", "R")}
            out["cam"] = {
                **{k: d[k] for k in ("base_radius", "roller_radius", "followers", "follower_rate", "follower_preload")},
                "roller_width": d["roller_width"],
                "knots": {
                    "angle": [float(u * self.problem.requirements.stroke) for u in cam_model.knots(len(d["lift"]))],
                    "lift": d["lift"],
                },
                "profile": {"angle": [float(x) for x in prof["angle"]], "lift": [float(x) for x in prof["lift"]]},
            }
        out["metrics"] = {k: float(v) for k, v in self.metrics.items()}
        out["checks"] = [c.to_json() for c in self.checks]
        out["passed"] = self.passed
        out["solver"] = {
            "starts": self.starts,
            "starts_converged": self.starts_converged,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
        }
        return out

    def report(self) -> str:
        evaluated = bool(self.extra.get("evaluated"))
        command = "evaluate" if evaluated else "solve"
        lines = [f"synth {command}: {self.problem.name} (the cam LSM, {self.problem.cam.followers} followers)", ""]
        if evaluated:
            lines.append(f"the design of the file, checked on the dense grids: {'passed' if self.passed else 'FAILED'}")
        else:
            lines.append(
                f"status: {self.status}; starts {self.starts}, converged {self.starts_converged}, "
                f"IPOPT iterations {self.iterations}, {self.solve_time_s:.2f} s"
            )
        if self.problem.unused:
            unused = ", ".join(self.problem.unused)
            lines.append(f"[variables] {unused}: parameters of the springs' layout, not the cam's (unused)")
        m = self.metrics
        if self.design is not None:
            lines += [
                "",
                f"max force error {fmt(m['max_force_error'], 'N')} over the stroke; spring energy "
                f"{fmt(m['spring_energy_max'], 'J')} = {m['energy_ratio']:.3g} x the ideal "
                f"{fmt(m['ideal_spring_energy'], 'J')}; "
                f"pressure angle up to {math.degrees(m['pressure_angle_max']):.3g} deg; contact stress up to "
                f"{fmt(m['contact_stress_max'], 'Pa')}; least cam surface radius {fmt(m['cam_radius_min'], 'm')}",
                "",
                "Design",
                table(["parameter", "value"], [[k, v] for k, v in _design_rows(self.design)]),
            ]
        lines += ["", "Requirements (dense re-check)", checks_table(self.checks), ""]
        lines.append(
            "Result: "
            + (
                "all checks pass"
                if self.passed
                else f"{self.status}: " + "; ".join(_failing(c) for c in self.checks if not c.passed)
            )
        )
        return "\n".join(lines)


def _failing(check) -> str:
    """A failing check in words, with the angle of its worst sample (a sampled requirement)."""
    at = f" at q = {math.degrees(check.at):.4g} deg" if check.at is not None else ""
    return check.describe() + at


#: The SI unit of each scalar field of a cam design but its followers (a count).
DESIGN_UNITS = {
    "T_prime": "N*m/rad",
    "q_st": "rad",
    "d": "m",
    "L_tor": "m",
    "R": "m",
    "base_radius": "m",
    "roller_radius": "m",
    "roller_width": "m",
    "follower_rate": "N/m",
    "follower_preload": "m",
}


def _design_rows(design: cam_model.CamDesign) -> list:
    d = design.to_dict()
    rows = [[k, fmt(d[k], u)] for k, u in DESIGN_UNITS.items()]
    rows.append(["followers", str(d["followers"])])
    lift = d["lift"]
    rows.append(["lift at the knots", lift if isinstance(lift, str) else ", ".join(fmt(x, "m") for x in lift)])
    return rows


def metrics_of(problem: CamProblem, design: cam_model.CamDesign, points: int) -> dict:
    """The optimum's figures on the dense grid, SI."""
    q = grid(problem, "stroke", points)

    def col(x):
        return np.asarray(ca.evalf(ca.DM(x)), float).ravel()

    fe, en = col(cam_model.force_error(design, q)), col(cam_model.spring_energy(design, q))
    kappa = col(cam_model.pitch_curvature(design, q))
    convex = kappa > 0
    radius = np.where(convex, 1 / np.where(convex, kappa, 1) - float(design.roller_radius), np.inf)
    ideal = float(cam_model.ideal_energy(design))
    return {
        "max_force_error": float(np.max(np.abs(fe))),
        "max_force_error_window": float(
            np.max(np.abs(col(cam_model.force_error(design, grid(problem, "window", points)))))
        ),
        "spring_energy_max": float(np.max(en)),
        "ideal_spring_energy": ideal,
        "energy_ratio": float(np.max(en)) / ideal,
        "stiffness_at_zero": float(col(cam_model.stiffness(design, [0.0]))[0]),
        "pressure_angle_max": float(np.max(col(cam_model.pressure_angle(design, q)))),
        "contact_stress_max": float(np.max(col(cam_model.contact_stress(design, q)))),
        "cam_radius_min": float(np.min(radius)),
        "follower_force_min": float(np.min(col(cam_model.follower_forces(design, q)))),
        "follower_force_max": float(np.max(col(cam_model.follower_forces(design, q)))),
        "lift_max": float(np.max(col(cam_model.lift_at(design, q)[0]))),
    }


def solve(problem: CamProblem, registry: Registry = CAM, progress=None, starts=None) -> CamSolution:
    """Synthesise the cam LSM of a problem (module docstring): the multistart (or the given ``starts``, each in the
    order of the NLP's variables, SI, clipped to their bounds: a sweep's neighbour), then, while the dense re-check
    fails between the samples, the best start re-solved on twice the samples with each failing limit held half
    its shortfall further inside (at most :data:`MAX_REFINEMENTS` rounds)."""
    t0 = time.perf_counter()
    program = CamProgram(problem, registry)
    b = program.bounds
    if starts is None:
        starts = start_points(problem, b)
    else:
        starts = [np.clip(np.asarray(x, float), b.lower, b.upper) for x in starts]
    results = []
    for x in starts:
        results.append(program.solve(x))
        if progress is not None:
            progress(1)
    ok = sorted((r for r in results if r["success"]), key=lambda r: r["f"])
    iterations = sum(r["iterations"] for r in results)
    points = problem.solver.dense_points
    names = program.bounds.names
    if not ok:
        best = min(results, key=lambda r: r["f"])
        design = design_of(problem, names, [float(v) for v in best["design_si"]])
        checks = cam_checks(problem, design, points, registry)
        metrics = metrics_of(problem, design, points)
        extra = {"ipopt_status": best["status"], "refinements": 0}
        return CamSolution(
            problem, "failed", design, checks, metrics, len(results), 0, iterations, time.perf_counter() - t0, extra
        )
    raw, refinements = ok[0], 0
    design = design_of(problem, names, [float(v) for v in raw["design_si"]])
    checks = cam_checks(problem, design, points, registry)
    backoff: dict = {}
    while not all(c.passed for c in checks) and refinements < MAX_REFINEMENTS:
        refinements += 1
        for c in checks:  # a limit met at the samples, missed between them: held that much inside, and then some
            if not c.passed and c.where in ("stroke", "window") and c.margin is not None and math.isfinite(c.margin):
                backoff[c.name] = backoff.get(c.name, 0.0) + 0.5 * abs(c.margin) + c.tolerance
        program = CamProgram(problem, registry, density=2**refinements)  # the dips shrink with the spacing squared
        again = program.solve(raw["design_si"], backoff)
        iterations += again["iterations"]
        if not again["success"]:
            break
        raw = again
        design = design_of(problem, names, [float(v) for v in raw["design_si"]])
        checks = cam_checks(problem, design, points, registry)
    status = "optimal" if all(c.passed for c in checks) else "failed"
    extra = {"ipopt_status": raw["status"], "refinements": refinements, "backoff": backoff}
    metrics = metrics_of(problem, design, points)
    return CamSolution(
        problem, status, design, checks, metrics, len(results), len(ok), iterations, time.perf_counter() - t0, extra
    )


def evaluate(problem: CamProblem, design: cam_model.CamDesign, points: int | None = None) -> CamSolution:
    """A cam design checked on the dense grids: a CamSolution of status "optimal" when every requirement holds
    ("failed" otherwise), with no starts."""
    t0 = time.perf_counter()
    points = points or problem.solver.dense_points
    checks = cam_checks(problem, design, points)
    status = "optimal" if all(c.passed for c in checks) else "failed"
    return CamSolution(
        problem,
        status,
        design,
        checks,
        metrics_of(problem, design, points),
        0,
        0,
        0,
        time.perf_counter() - t0,
        {"evaluated": True},
    )


def solution_file(problem: CamProblem, solution: CamSolution) -> dict:
    """The problem's tables with the optimum as its design ([cam]'s design values, [design]'s torsion bar) and
    a [solution] section: a valid problem file of the same cam."""
    data = {k: v for k, v in problem.data.items() if k not in ("solution", "design")}
    if solution.design is None:
        raise ValueError("no design")
    d = solution.design.to_dict()
    cam_table = dict(data.get("cam", {}))
    for k in ("base_radius", "roller_radius", "follower_preload"):
        cam_table[k] = f"{d[k]!r} m"
    cam_table["follower_rate"] = f"{d['follower_rate']!r} N/m"
    cam_table["profile"] = d["lift"] if isinstance(d["lift"], str) else [f"{x!r} m" for x in d["lift"]]
    data["cam"] = cam_table
    data["design"] = {
        "T_prime": f"{d['T_prime']!r} N*m/rad",
        "q_st": f"{d['q_st']!r} rad",
        "d": f"{d['d']!r} m",
        "L_tor": f"{d['L_tor']!r} m",
    }
    data["solution"] = {
        "status": solution.status,
        "starts": solution.starts,
        "starts_converged": solution.starts_converged,
        "iterations": solution.iterations,
        "solve_time_s": solution.solve_time_s,
        "source": str(problem.path),
        "units": "SI (m, rad, N, N/m, N*m/rad)",
    }
    return data


#: The columns of the profile (:meth:`CamSolution.profile`'s keys), SI (m, rad).
PROFILE_COLUMNS = ("angle", "lift", "pitch_radius", "cam_x", "cam_y", "cam_radius", "cam_angle")
#: The SI unit of every column a cam_profile.csv may have (evaluate's and the export's); its header names each
#: column with its unit as a suffix (:func:`with_units`: ``angle_rad``, ``pitch_radius_m``; the lobe a count).
PROFILE_UNITS = {
    "lobe": "",
    "angle": "rad",
    "lift": "m",
    "pitch_radius": "m",
    "cam_x": "m",
    "cam_y": "m",
    "cam_radius": "m",
    "cam_angle": "rad",
    "pitch_x": "m",
    "pitch_y": "m",
}


def csv_name(column: str) -> str:
    """A profile column's name in cam_profile.csv's header: with its unit, ``angle_rad`` (the lobe: ``lobe``)."""
    unit = PROFILE_UNITS[column]
    return f"{column}_{unit}" if unit else column


def with_units(rows) -> list:
    """Profile rows (bare column names) with cam_profile.csv's header names (:func:`csv_name`), in order."""
    return [{csv_name(k): v for k, v in row.items()} for row in rows]


def cam_profile_rows(solution: CamSolution, points: int = 721) -> list:
    """cam_profile.csv: over the stroke, the cam angle q (the follower's line at -q in the cam's frame), the
    lift, the pitch radius (the roller centre's) and the cam surface's point (x, y; polar radius and angle), SI;
    each column named with its unit (``angle_rad, lift_m, pitch_radius_m, cam_x_m, cam_y_m, cam_radius_m,
    cam_angle_rad``, :func:`csv_name`)."""
    prof = solution.profile(points)
    return [{csv_name(k): float(prof[k][i]) for k in PROFILE_COLUMNS} for i in range(points)]
