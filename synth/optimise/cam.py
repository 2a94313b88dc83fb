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

When no start converges, phase one (as the springs' :func:`synth.optimise.solve.phase_one`) minimises the sum of
one slack per relaxable requirement: requirements it leaves violated, at a least violation it converged to or after
IPOPT found every start infeasible, make the solve "infeasible" (exit 3) with them named (``conflicts``); with none
left, the solve starts again from its point; else it "failed" (exit 4).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from synth.model import cam as cam_model
from synth.model import lsm, torsion_bar
from synth.optimise.solution import suggestion_hint, suggestions_lines
from synth.optimise.solve import latin_hypercube
from synth.problem.cam import BAR_VARIABLES, CAM_VARIABLES, CamProblem, from_zero, nlp_points
from synth.report import fmt, table
from synth.requirements import CAM, CamContext, Registry, cam_checks, grid, objective_measures
from synth.result import ResultMixin, json_result, pick_frame

INF = math.inf
#: The weight of the least spring energy among designs of the same objective (normalised): a tie-break.
TIE_WEIGHT = 1e-3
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
            # a bound given beyond the default range's other end moves that end with it: the defaults are a search
            # range, the requirements (cam_envelope for base_radius's e_max) say whether the value is feasible
            a, b = (a if ga is None else ga), (b if gb is None else gb)
            if a > b:
                a, b = (a, a) if gb is None else (b, b)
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
        **spec.friction_fields(),  # the rollers' and guides' friction ([cam]; synth.model.cam)
    )


def values_of(names, design: cam_model.CamDesign) -> np.ndarray:
    d = design.to_dict()
    lift = d["lift"]
    return np.array([float(lift[int(n[5:])]) if n.startswith("lift_") else float(d[n]) for n in names])


#: Requirements whose rows the NLP holds squared (value^2 <= limit^2) when the preload's bounds admit 0: the Hertz
#: pressure is sqrt(F_n ..), whose derivative is infinite where a follower's load is 0 (at the stroke's ends, on the
#: base circle, with c0 = 0); its square is smooth. With c0 > 0 every load is above 0 and the rows are as written.
SQUARED = ("contact_stress",)
#: IPOPT's statuses of a start that found no feasible point (the infeasibility it detected or its restoration's
#: failure); a solve whose every start ends so, and whose phase one leaves requirements violated, is infeasible.
INFEASIBLE_STATUSES = ("Infeasible_Problem_Detected", "Restoration_Failed")
#: Most starts of phase one (the least violation of the relaxable requirements).
PHASE_ONE_STARTS = 3
#: A slack of phase one above this (its row's scale: 1e-7 of the requirement's scale) is a violation.
SLACK_TOLERANCE = 1e-7


class CamProgram:
    """The cam LSM's NLP of one problem (module docstring); ``elastic``: phase one instead, one slack per relaxable
    requirement of the registry (:attr:`synth.requirements.Requirement.relaxable`), their sum minimised (the
    least violation; the physics identities, the lift from the base circle, the undercut and the rollers'
    clearance stay hard), as the springs' :func:`synth.optimise.solve.phase_one`."""

    def __init__(self, problem: CamProblem, registry: Registry = CAM, density: int = 1, elastic: bool = False):
        t0 = time.perf_counter()
        self.problem, self.registry, self.elastic = problem, registry, elastic
        self.bounds = bounds_of(problem)
        n = len(self.bounds.names)
        x = ca.SX.sym("x", n)
        design = design_of(problem, self.bounds.names, [x[i] * self.bounds.scale[i] for i in range(n)])
        ctx = CamContext.of(problem)
        req = problem.requirements
        samples = nlp_points(problem.solver.samples, problem.cam.profile_points, density)  # the knots among them
        where = {
            "stroke": np.linspace(0.0, req.stroke, samples),
            "window": np.linspace(0.0, req.control_window, max(17, samples)),
            "point": np.zeros(1),
        }
        rows, lbg, ubg, names = [], [], [], []
        unloaded = self.bounds.lower[self.bounds.names.index("follower_preload")] <= 0  # a load of 0 admitted
        self._row_info: list = []  # (requirement, sense, scale, limit, squared) of each requirement row
        slacks: dict = {}  # phase one: requirement -> its slack
        violations: dict = {}  # phase one: requirement -> its rows' violations (to start each slack at)
        self.slack_scales: dict = {}  # phase one: requirement -> (scale, limit, squared)
        for r, limit in registry.active(problem):
            v = ca.vertcat(r.value(design, where[r.where], ctx))
            if r.where != "point" and r.name.startswith("max_force_error"):
                v = v[1:]  # q = 0: zero by symmetry
            scale = r.scale_for(problem, limit)
            lo, hi = {"<=": (-INF, limit), ">=": (limit, INF), "==": (limit, limit), "|<=|": (-limit, limit)}[r.sense]
            squared = unloaded and r.name in SQUARED and r.sense == "<=" and limit >= 0
            if squared:  # value^2 <= limit^2 (CasADi folds sqrt(x)^2 to x)
                v, lo, hi, scale = v * v, -INF, limit * limit, scale * scale
            relaxed = elastic and r.relaxable
            if relaxed:
                slacks[r.name] = ca.SX.sym(f"s_{r.name}")
                violations[r.name] = []
                self.slack_scales[r.name] = (scale, limit, squared)
            for k in range(v.shape[0]):
                if not relaxed:
                    rows.append(v[k] / scale)
                    lbg.append(lo / scale)
                    ubg.append(hi / scale)
                    names.append(r.name)
                    self._row_info.append((r.name, r.sense, scale, limit, squared))
                    continue
                for bound, side in ((lo, 1.0), (hi, -1.0)):  # g + s >= lo, g - s <= hi
                    if math.isfinite(bound):
                        rows.append(v[k] / scale + side * slacks[r.name])
                        lbg.append(bound / scale if side > 0 else -INF)
                        ubg.append(INF if side > 0 else bound / scale)
                        names.append(r.name)
                        self._row_info.append((r.name, ">=" if side > 0 else "<=", scale, limit, squared))
                        violations[r.name].append(side * (bound - v[k]) / scale)
        self.slack_names = tuple(slacks)
        measures = () if elastic else objective_measures(problem)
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
        if elastic:  # phase one: the least violation, the slacks' sum
            extra = [slacks[name] for name in self.slack_names]
            objective = ca.sum1(ca.vertcat(*extra)) if extra else ca.SX(0)
        self.n_design = n
        self.extra = len(extra)
        self.kinds = kinds
        self.row_names = names
        self.refs = {"force_error": f_ref, "spring_energy": e_ref}
        if not elastic:  # ties broken by the least spring energy at q = 0 (a weight of 1e-3 on it, normalised)
            objective = objective + TIE_WEIGHT * ca.vertcat(cam_model.spring_energy(design, [0.0]))[0] / e_ref
        self._violation = None  # phase one: each slack's requirement's violation at a point (scaled)
        if self.slack_names:
            worst = [ca.mmax(ca.vertcat(0, *violations[k])) for k in self.slack_names]
            self._violation = ca.Function("violation", [x], [ca.vertcat(*worst)])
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
        for k, (name, sense, scale, limit, squared) in enumerate(self._row_info):
            if squared:  # value^2 <= (limit - b)^2
                b = backoff.get(name, 0.0)
                if b:
                    ubg[k] = max(limit - b, 0.0) ** 2 / scale
                continue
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
        if self._violation is not None:  # each slack at its requirement's violation at the start (then feasible)
            extra0 = [1.01 * float(v) + 1e-6 for v in np.asarray(self._violation(xd), float).ravel()]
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

    def slacks(self, raw: dict) -> dict:
        """Phase one: each relaxed requirement's violation at the least-violation point, SI (of its limit: a
        squared row's slack s is sqrt(limit^2 + s scale) - limit)."""
        s = raw["x"][self.n_design : self.n_design + len(self.slack_names)]
        out = {}
        for name, v in zip(self.slack_names, s):
            scale, limit, squared = self.slack_scales[name]
            v = max(float(v), 0.0)
            out[name] = math.sqrt(limit * limit + v * scale) - limit if squared else v * scale
        return out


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
class CamSolution(ResultMixin):
    """A synthesised cam LSM (``synth.solve``), or a cam design checked (``synth.evaluate``: ``extra["evaluated"]``).

    It follows the protocol of every result (:mod:`synth.result`): a short repr (status first), an HTML table in
    Jupyter, :meth:`report`, :meth:`to_json` (SI), :meth:`to_pandas` (``"checks"``, ``"metrics"``, ``"profile"``,
    ``"curves"``) and :meth:`plot` (``{"cam.png": figure}``).

    Attributes
    ----------
    problem : the CamProblem;  status : "optimal" (the dense re-check passes), "infeasible" or "failed"
    design : the optimum (CamDesign);  checks : the dense re-check;  metrics : figures of the optimum, SI
        (:data:`METRIC_UNITS`)
    starts, starts_converged, iterations : the multistart;  solve_time_s : seconds

    Examples
    --------
    >>> import synth
    >>> solution = synth.solve("problems/liu2018_cam.toml")  # doctest: +SKIP
    >>> solution  # doctest: +SKIP
    <CamSolution liu2018_cam: optimal; max force error 2.6546 N, ...>
    >>> solution.to_pandas("curves")["pressure_angle"].max()  # doctest: +SKIP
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
        if self.extra.get("message"):  # a solve with no start converged: infeasible (its conflicts) or failed
            return str(self.extra["message"])
        failing = [c.describe() for c in self.checks if not c.passed]
        return f"the cam {self.status}: " + ("; ".join(failing[:3]) or self.extra.get("ipopt_status", ""))

    @property
    def conflicts(self) -> tuple:
        """For "infeasible": ``[{"name", "violation", "unit", "key"}]`` of phase one, most violated first (SI)."""
        return tuple(self.extra.get("conflicts", ()))

    def suggestion_hint(self) -> str:
        """What to try, for the one-line failure message (:func:`synth.optimise.solution.suggestion_hint`, of the
        changes :mod:`synth.optimise.cam_suggest` verified)."""
        return suggestion_hint(self.extra)

    @property
    def evaluated(self) -> bool:
        """True for a design checked (``synth.evaluate``), False for a synthesis (``synth.solve``)."""
        return bool(self.extra.get("evaluated"))

    @property
    def failed(self) -> list:
        """The checks that fail, in the registry's order."""
        return [c for c in self.checks if not c.passed]

    def check(self, name: str):
        """The check of a requirement, by name (StopIteration when none has it)."""
        return next(c for c in self.checks if c.name == name)

    def _status_word(self) -> str:
        """The status as the repr and the HTML table show it: an evaluation's "passed" or "FAILED", a
        synthesis's status ("optimal", "failed", ..)."""
        if self.evaluated:
            return "passed" if self.passed else "FAILED"
        return self.status

    def _loads(self) -> str:
        """The follower springs' loads over the stroke, least to largest (engineering units)."""
        m = self.metrics
        return f"{fmt(m['follower_force_min'], 'N', 4)} to {fmt(m['follower_force_max'], 'N', 4)}"

    def _summary(self) -> tuple:
        m = self.metrics
        figures = []
        if self.design is not None:
            figures += [
                ("max force error (stroke)", fmt(m["max_force_error"], "N", 4)),
                ("max force error (window)", fmt(m["max_force_error_window"], "N", 4)),
                (
                    "spring energy (max)",
                    f"{fmt(m['spring_energy_max'], 'J', 4)} = {m['energy_ratio']:.3g} x the ideal "
                    f"{fmt(m['ideal_spring_energy'], 'J', 4)}",
                ),
                ("stiffness K(0)", fmt(m["stiffness_at_zero"], "N/rad", 4)),
                ("pressure angle (max)", fmt(m["pressure_angle_max"], "rad", 4)),
                ("contact stress (max)", fmt(m["contact_stress_max"], "Pa", 4)),
                (f"follower loads ({self.problem.cam.followers} followers)", self._loads()),
                ("least cam surface radius", fmt(m["cam_radius_min"], "m", 4)),
            ]
        if not self.evaluated:
            figures += [
                (
                    "IPOPT",
                    f"{self.extra.get('ipopt_status', '-')}, {self.iterations} iterations, {self.starts} starts "
                    f"({self.starts_converged} converged)",
                ),
                ("time", f"{self.solve_time_s * 1e3:.0f} ms"),
            ]
        failing = [(c.name, failing_text(c)) for c in self.failed]
        passed = self.passed
        return f"CamSolution {self.problem.name}", self._status_word(), passed, figures, failing

    def __repr__(self) -> str:
        m = self.metrics
        status = self._status_word()
        if self.failed:
            status += " " + ",".join(c.name for c in self.failed[:4]) + (",.." if len(self.failed) > 4 else "")
        head = f"<CamSolution {self.problem.name}: {status}"
        if self.design is None:
            return head + ">"
        text = (
            f"{head}; max force error {fmt(m['max_force_error'], 'N')}, spring energy "
            f"{fmt(m['spring_energy_max'], 'J')} ({m['energy_ratio']:.3g} x ideal), follower loads {self._loads()}"
        )
        if not self.evaluated:
            text += f"; {self.starts} starts, {self.iterations} iterations, {self.solve_time_s * 1e3:.0f} ms"
        return text + ">"

    def curves(self, points: int | None = None) -> dict:
        """Dense curves over the stroke (``points``, default ``[solver] dense_points``), SI: ``q`` (rad), ``force``
        and ``force_error`` (N), ``stiffness`` (N/rad), ``spring_energy`` (J), ``pressure_angle`` (rad),
        ``contact_stress`` (Pa), ``follower_force`` (N, one follower's), ``lift`` (m), ``undercut_margin``
        (1 - r_r kappa, 1: above 0 the roller fits the pitch curve)."""
        if self.design is None:
            raise ValueError("no design")
        d = self.design
        q = grid(self.problem, "stroke", int(points or self.problem.solver.dense_points))

        def col(x):
            return np.asarray(ca.evalf(ca.DM(x)), float).ravel()

        return {
            "q": q,
            "force": col(cam_model.force(d, q)),
            "force_error": col(cam_model.force_error(d, q)),
            "stiffness": col(cam_model.stiffness(d, q)),
            "spring_energy": col(cam_model.spring_energy(d, q)),
            "pressure_angle": col(cam_model.pressure_angle(d, q)),
            "contact_stress": col(cam_model.contact_stress(d, q)),
            "follower_force": col(cam_model.follower_forces(d, q)),
            "lift": col(cam_model.lift_at(d, q)[0]),
            "undercut_margin": col(cam_model.undercut_margin(d, q)),
        }

    def to_pandas(self, what: str = "checks"):
        """The result as a table.

        Parameters
        ----------
        what : {"checks", "metrics", "profile", "curves"}
            ``"checks"``: one row per requirement (the dense re-check), SI; ``"metrics"``: value and SI unit of
            each figure; ``"profile"``: the profile over the stroke (:meth:`profile`: angle, lift, pitch radius,
            the cam surface's point), SI; ``"curves"`` (or ``"curve"``): force, force error, stiffness, spring
            energy, pressure angle, contact stress, follower load over the stroke (:meth:`curves`), indexed by q.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ValueError
            For any other ``what``.
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def curves():
            return pd.DataFrame(self.curves()).set_index("q")

        return pick_frame(
            what,
            {
                "checks": lambda: pd.DataFrame([c.to_json() for c in self.checks]).set_index("name"),
                "metrics": lambda: pd.DataFrame(
                    {"value": self.metrics, "unit": {k: METRIC_UNITS.get(k, "") for k in self.metrics}}
                ),
                "profile": lambda: pd.DataFrame(self.profile()),
                "curves": curves,
                "curve": curves,
            },
        )

    def plot(self) -> dict:
        """``{"cam.png": figure}``: the force error over the stroke and the cam's outline with every follower's
        roller at q = 0 (:func:`synth.plots.cam_figure`, the file ``synth solve`` writes), a figure of its own."""
        if self.design is None:
            return {}
        from synth.plots import cam_figure  # lazy: matplotlib (start-up time)

        return {"cam.png": cam_figure(self)}

    def profile(self, points: int = 721) -> dict:
        """The profile over the stroke (:func:`synth.model.cam.profile`), SI."""
        if self.design is None:
            raise ValueError("no design")
        q = np.linspace(-self.problem.requirements.stroke, self.problem.requirements.stroke, points)
        return cam_model.profile(self.design, q)

    @json_result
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
        out["conflicts"] = [dict(c) for c in self.conflicts]
        if "suggestions" in self.extra:  # the verified changes of an infeasible solve (synth.optimise.cam_suggest)
            out["suggestions"] = list(self.extra["suggestions"])
            out["suggestions_note"] = self.extra.get("suggestions_note", "")
        out["message"] = self.message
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
                f"{fmt(m['contact_stress_max'], 'Pa')}; least cam surface radius {fmt(m['cam_radius_min'], 'm')}; "
                f"follower loads {self._loads()} (each of the {self.problem.cam.followers} followers)",
                (
                    f"built (the rollers' and guides' friction of [cam]): hysteresis H up to "
                    f"{fmt(m['hysteresis_max'], 'N')} ({fmt(m['hysteresis_at_zero'], 'N')} at q = 0); "
                    f"built force error |FE| + H {fmt(m['max_force_error_built'], 'N')} over the stroke, "
                    f"{fmt(m['max_force_error_built_window'], 'N')} over the window"
                    if cam_model.has_friction(self.design)
                    else "frictionless (cam.friction = \"none\", the default): the rollers' and guides' friction of a "
                    'built unit is not modelled; cam.friction = "built" adds it (docs/model.md section 1e)'
                ),
                "",
                "Design",
                table(["parameter", "value"], [[k, v] for k, v in _design_rows(self.design)]),
            ]
        lines += ["", "Requirements (dense re-check)", requirements_table(self.checks), ""]
        fixed = [c for c in self.checks if c.status == "fixed"]
        if fixed:
            lines += [f"{c.name} is fixed by construction (it binds nothing): {c.fixed_by}" for c in fixed] + [""]
        if self.conflicts:  # phase one's least violation (the design above is that point)
            lines += ["Conflicting requirements (phase one's least violation, the design above)"]
            lines += [f"- {c['name']} by {fmt(c['violation'], c['unit'])} ({c['key'] or '-'})" for c in self.conflicts]
            lines += [""]
            if "suggestions" in self.extra:
                lines += [*suggestions_lines(self.extra), ""]
        lines.append(
            "Result: "
            + (
                "all checks pass"
                if self.passed
                else self.message
                if self.conflicts
                else f"{self.status}: " + "; ".join(failing_text(c) for c in self.checks if not c.passed)
            )
        )
        return "\n".join(lines)


def failing_text(check) -> str:
    """A failing check in words, with the angle of its worst sample (a sampled requirement)."""
    at = f" at q = {math.degrees(check.at):.4g} deg" if check.at is not None else ""
    return check.describe() + at


#: What the dimensionless requirements of the cam measure (their unit "1"), as the report's requirement column
#: says it beside the name.
MEANINGS = {
    "torsion_bar_rate": "T' over G pi d^4 / (32 L_tor)",
    "energy_ratio": "spring energy / (T' q_H^2 / 2)",
    "cam_undercut": "1 - r_r kappa (> 0: no undercut)",
    "cam_min_radius": "1 - (r_r + rho_c) kappa (> 0: surface radius >= rho_c = cam.min_radius)",
}


def requirements_table(checks) -> str:
    """The checks as :func:`synth.checks.checks_table` prints them, a dimensionless requirement's name with what
    it measures (:data:`MEANINGS`: ``cam_undercut: 1 - r_r kappa (> 0: no undercut)``, kappa the pitch curve's
    curvature)."""
    rows = []
    for c in checks:
        cells = c.cells()
        if c.unit == "1" and c.name in MEANINGS:
            cells[0] = f"{cells[0]}: {MEANINGS[c.name]}"
        rows.append(cells)
    return table(["requirement", "value", "limit", "margin", "result"], rows)


#: The SI unit of each figure of :func:`metrics_of` (``CamSolution.metrics``).
METRIC_UNITS = {
    "max_force_error": "N",
    "max_force_error_window": "N",
    "hysteresis_max": "N",
    "hysteresis_at_zero": "N",
    "max_force_error_built": "N",
    "max_force_error_built_window": "N",
    "spring_energy_max": "J",
    "ideal_spring_energy": "J",
    "energy_ratio": "1",
    "stiffness_at_zero": "N/rad",
    "pressure_angle_max": "rad",
    "contact_stress_max": "Pa",
    "cam_radius_min": "m",
    "follower_force_min": "N",
    "follower_force_max": "N",
    "lift_max": "m",
}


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
    qw = grid(problem, "window", points)
    fe_w = col(cam_model.force_error(design, qw))
    # the built unit's band F_LSM +- H of the rollers' and guides' friction ([cam]; synth.model.cam)
    h, h_w = col(cam_model.hysteresis(design, q)), col(cam_model.hysteresis(design, qw))
    return {
        "max_force_error": float(np.max(np.abs(fe))),
        "max_force_error_window": float(np.max(np.abs(fe_w))),
        "hysteresis_max": float(np.max(h)),
        "hysteresis_at_zero": float(col(cam_model.hysteresis(design, [0.0]))[0]),
        "max_force_error_built": float(np.max(np.abs(fe) + h)),
        "max_force_error_built_window": float(np.max(np.abs(fe_w) + h_w)),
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


#: Why ``cam_lift`` holds at the stroke's ends whatever the design (:func:`bounds_of`: the last knot fixed at 0).
LIFT_FIXED = "the lift's last knot is fixed at 0: the rollers are on the base circle at the stroke's ends"


def checks_of(problem: CamProblem, design: cam_model.CamDesign, points: int, registry: Registry = CAM) -> tuple:
    """Every requirement of the cam problem on the dense grids (:func:`synth.requirements.cam_checks`), with
    ``cam_lift`` marked fixed by construction (:attr:`synth.checks.Check.fixed_by`: never "active") when only the
    stroke's ends bind it, where the lift is 0 by construction (:data:`LIFT_FIXED`); a lift that touches 0 inside
    the stroke binds, and reads "active" as any other."""
    checks = cam_checks(problem, design, points, registry)
    out = []
    for c in checks:
        if c.name == "cam_lift" and c.passed and c.active:
            inside = grid(problem, "stroke", points)[1:-1]
            lift = np.asarray(ca.evalf(ca.DM(cam_model.lift_at(design, inside)[0])), float).ravel()
            if float(np.min(lift)) > c.tolerance:
                c = c.replace(fixed_by=LIFT_FIXED)
        out.append(c)
    return tuple(out)


def solve(problem: CamProblem, registry: Registry = CAM, progress=None, starts=None) -> CamSolution:
    """Synthesise the cam LSM of a problem (module docstring): the multistart (or the given ``starts``, each in the
    order of the NLP's variables, SI, clipped to their bounds: a sweep's neighbour), then, while the dense re-check
    fails between the samples, the best start re-solved on twice the samples with each failing limit held half
    its shortfall further inside (at most ``[solver] max_refinements`` rounds, 3 by default)."""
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
    if not ok:  # phase one: the least violation names what conflicts, or starts a feasible solve
        phase, p1, runs = phase_one(problem, registry, starts)
        iterations += sum(r["iterations"] for r in runs)
        conflicts = conflicts_of(phase, p1)
        if not conflicts and p1["success"]:
            retry = program.solve(p1["design_si"])
            iterations += retry["iterations"]
            ok = [retry] if retry["success"] else []
        if not ok:
            return _unsolved(problem, registry, results, p1, conflicts, iterations, t0)
    raw, refinements = ok[0], 0
    design = design_of(problem, names, [float(v) for v in raw["design_si"]])
    checks = checks_of(problem, design, points, registry)
    backoff: dict = {}
    while not all(c.passed for c in checks) and refinements < problem.solver.max_refinements:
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
        checks = checks_of(problem, design, points, registry)
    status = "optimal" if all(c.passed for c in checks) else "failed"
    extra = {"ipopt_status": raw["status"], "refinements": refinements, "backoff": backoff}
    metrics = metrics_of(problem, design, points)
    return CamSolution(
        problem, status, design, checks, metrics, len(results), len(ok), iterations, time.perf_counter() - t0, extra
    )


def phase_one(problem: CamProblem, registry: Registry, starts: list) -> tuple:
    """The least-violation point of the relaxable requirements (:class:`CamProgram` ``elastic``) from the first
    :data:`PHASE_ONE_STARTS` starts: (the phase-one program, its best raw result, every raw result)."""
    phase = CamProgram(problem, registry, elastic=True)
    runs = [phase.solve(x) for x in starts[:PHASE_ONE_STARTS]]
    good = [r for r in runs if r["success"]] or runs
    return phase, min(good, key=lambda r: r["f"] if math.isfinite(r["f"]) else INF), runs


def conflicts_of(phase: CamProgram, raw: dict) -> list:
    """The requirements phase one leaves violated (a slack above :data:`SLACK_TOLERANCE`), most violated (relative to
    its scale) first: ``[{"name", "violation", "unit", "key"}]``, the violation SI."""
    scaled = raw["x"][phase.n_design : phase.n_design + len(phase.slack_names)]
    si = phase.slacks(raw)
    order = sorted(
        (name for name, v in zip(phase.slack_names, scaled) if v > SLACK_TOLERANCE),
        key=lambda name: -float(scaled[phase.slack_names.index(name)]),
    )
    reg = phase.registry
    return [{"name": n, "violation": si[n], "unit": reg[n].unit, "key": reg[n].key} for n in order]


def _unsolved(problem, registry, results, p1, conflicts, iterations, t0) -> CamSolution:
    """The CamSolution of a solve with no start converged: "infeasible" when phase one leaves requirements violated
    and either converged to that least violation or every start ended in IPOPT's infeasibility (its design the
    least-violation point, the conflicts named in its message), else "failed" (the best start's iterate)."""
    points = problem.solver.dense_points
    statuses = sorted({str(r["status"]) for r in results})
    infeasible = bool(conflicts) and (p1["success"] or all(r["status"] in INFEASIBLE_STATUSES for r in results))
    best = p1 if infeasible else min(results, key=lambda r: r["f"] if math.isfinite(r["f"]) else INF)
    design = design_of(problem, names_of(problem), [float(v) for v in best["design_si"]])
    checks = checks_of(problem, design, points, registry)
    extra: dict = {"ipopt_status": results[0]["status"], "refinements": 0, "phase_one_status": p1["status"]}
    if infeasible:
        named = {c["name"] for c in conflicts}
        binding = [c.name for c in checks if c.active and c.passed and c.name not in named and c.sense != "=="]
        message = "infeasible: the requirements cannot be met together: " + ", ".join(
            f"{c['name']} by {fmt(c['violation'], c['unit'])}" + (f" ({c['key']})" if c["key"] else "")
            for c in conflicts
        )
        if binding:
            message += f" (while {', '.join(binding)} {'bind' if len(binding) > 1 else 'binds'})"
        extra.update(conflicts=conflicts, binding=binding, message=message)
    else:
        failing = "; ".join(c.describe() for c in checks if not c.passed)
        extra["message"] = f"the cam failed: IPOPT failed from every start ({', '.join(statuses)})" + (
            f": {failing}" if failing else ""
        )
    return CamSolution(
        problem,
        "infeasible" if infeasible else "failed",
        design,
        checks,
        metrics_of(problem, design, points),
        len(results),
        0,
        iterations,
        time.perf_counter() - t0,
        extra,
    )


def evaluate(problem: CamProblem, design: cam_model.CamDesign, points: int | None = None) -> CamSolution:
    """A cam design checked on the dense grids: a CamSolution of status "optimal" when every requirement holds
    ("failed" otherwise), with no starts."""
    t0 = time.perf_counter()
    points = points or problem.solver.dense_points
    checks = checks_of(problem, design, points)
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
    a [solution] section: a valid problem file of the same cam (a knot's or the preload's round-off below 0
    written as 0, :func:`synth.problem.cam.from_zero`)."""
    data = {k: v for k, v in problem.data.items() if k not in ("solution", "design")}
    if solution.design is None:
        raise ValueError("no design")
    d = solution.design.to_dict()
    cam_table = dict(data.get("cam", {}))
    for k in ("base_radius", "roller_radius", "follower_preload"):
        cam_table[k] = f"{from_zero(d[k])!r} m"
    cam_table["follower_rate"] = f"{d['follower_rate']!r} N/m"
    lift = d["lift"]
    cam_table["profile"] = lift if isinstance(lift, str) else [f"{from_zero(x)!r} m" for x in lift]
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
