"""The parametric NLP of LSM synthesis (CasADi SX graph, IPOPT with exact derivatives).

The rows come from the requirement registry (:mod:`synth.requirements`): each requirement the
problem asks for is applied symbolically at the samples of its domain (0..q_H, 0..window: the
symmetry of the layout covers the other half). A requirement whose value *is* a design variable
(``e <= e_max``, ``r >= r_min``, ``L_tor <= torsion_bar_length_max``) is no row at all but a bound
of that variable (``lbx``/``ubx``), its multiplier read from ``lam_x``: a duplicate of a variable
bound as a row makes the multipliers degenerate and costs the solver iterations. The objective
minimises measures (the max or RMS force error, the largest spring energy) through epigraph
variables; a requirement that caps the minimised measure bounds its epigraph variable.

Built once per problem *structure* (spring count, objective, sample points, which requirements are
present, phi fixed or free). Every number of the problem is an NLP parameter: the quantities R,
q_H, window, Q_C and G, and the scales of the variables, the objective and the rows (fixed when the
program is built); the limits are row and variable bounds. So one program re-solves any problem of
its structure without rebuilding (sweeps, warm-started), and its functions are compiled to C once
per structure and kept on disk (:mod:`synth.optimise.compiled`): a later process loads the library
and skips building the graph.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.model.design import Design
from synth.optimise import compiled
from synth.optimise.variables import NAMES, VariableSet, design_of_values, variable_set
from synth.problem.types import Problem
from synth.requirements import DEFAULT, FRICTION_SMOOTHING, MEASURES, Context, Registry, objective_measures

INF = math.inf
#: The measures in a fixed order (their reference scales are parameters in this order).
MEASURE_ORDER = tuple(MEASURES)


@dataclass(frozen=True)
class ParameterLayout:
    """The NLP's parameter vector by name: each part's name and size, in order (every problem number is
    a parameter, so one program serves every problem of its structure).

    Parts: ``R`` (reel radius, m), ``context`` (:attr:`synth.requirements.Context.FIELDS`, SI), ``scale``
    (the variables' scales, SI per unit), ``reference`` and ``weight`` (per objective measure of
    :data:`MEASURE_ORDER`), ``requirement_scale`` (one per active requirement, SI).
    """

    parts: tuple  # ((name, size), ...)

    @classmethod
    def of(cls, n_requirements: int, n_variables: int = len(NAMES)) -> ParameterLayout:
        return cls(
            (
                ("R", 1),
                ("context", len(Context.FIELDS)),
                ("scale", n_variables),
                ("reference", len(MEASURE_ORDER)),
                ("weight", len(MEASURE_ORDER)),
                ("requirement_scale", n_requirements),
            )
        )

    @property
    def size(self) -> int:
        return sum(n for _, n in self.parts)

    def unpack(self, p) -> dict:
        """{part: p's slice} of a vector (numpy or CasADi) of :attr:`size`."""
        out, i = {}, 0
        for name, n in self.parts:
            out[name] = p[i : i + n]
            i += n
        return out

    def pack(self, **values) -> np.ndarray:
        """The vector from every part's values (each of its size)."""
        if set(values) != {name for name, _ in self.parts}:
            raise ValueError(f"the parts {[name for name, _ in self.parts]} are needed, given {sorted(values)}")
        chunks = []
        for name, n in self.parts:
            v = np.atleast_1d(np.asarray(values[name], float)).ravel()
            if v.size != n:
                raise ValueError(f"parameter part {name}: {n} values expected, {v.size} given")
            chunks.append(v)
        return np.concatenate(chunks)


_BASE_OPTIONS = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.max_iter": 3000,
    "ipopt.acceptable_iter": 15,
    "ipopt.acceptable_tol": 1e-7,
    "ipopt.constr_viol_tol": 1e-9,
    "error_on_fail": False,
    # an iterate whose rows overflow is rejected by IPOPT (it steps back): no CasADi line on stderr for each
    "show_eval_warnings": False,
    # MUMPS' own scaling and permutation cost a third of a warm re-solve of these few rows
    # and change no answer here (the rows are scaled by the program)
    "ipopt.mumps_permuting_scaling": 0,
    "ipopt.mumps_scaling": 0,
}
_WARM_OPTIONS = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
    "ipopt.mu_init": 1e-7,
    "ipopt.warm_start_slack_bound_push": 1e-9,
}


@dataclass(frozen=True)
class Row:
    """One constraint row: ``expr / scale`` within the bounds of ``name`` (a requirement or an
    epigraph row ``"<measure>_epigraph"``), at the sample ``q`` (a fraction of the domain; None at a
    point). ``expr`` is None for a program loaded from its compiled library."""

    name: str
    expr: object
    scale: float
    q: float | None = None
    side: str = ""  # epigraph rows: "upper" (value - t <= 0) or "lower" (value + t >= 0)
    entry: int = 0  # which entry of the requirement's value (its limit where it has one per entry)


def _fractions(n: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def default_fractions(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """The default sample fractions of the stroke and of the control window."""
    n = problem.solver.samples
    # at least 9 over the window: a stiffness bound held at 5 samples dips between them for a flat K_ACFS (the
    # split-offset layout), and the refinement's re-solve can then leave the optimum for another local one
    return _fractions((n + 1) // 2), _fractions(max(9, (n + 1) // 6))


def _sense_bounds(sense: str, limit: float) -> tuple[float, float]:
    return {"<=": (-INF, limit), ">=": (limit, INF), "==": (limit, limit), "|<=|": (-limit, limit)}[sense]


def structure_of(problem: Problem, registry: Registry = DEFAULT) -> tuple:
    """The structure of a problem's NLP: spring count, objective, force-error measure, the
    requirements it asks for, phi fixed at 0 (with the default samples, what one program solves); with more
    than one spring group, also the groups' counts and the variables (which parameters are per group)."""
    vs = variable_set(problem)
    phis = vs.indices("phi")
    out: tuple = (
        problem.springs.count,
        problem.objective.minimise,
        problem.objective.force_error_measure,
        tuple(r.name for r, _ in registry.active(problem)),
        bool(all(vs.lower[i] == 0 == vs.upper[i] for i in phis)),
    )
    if problem.springs.groups:
        out = out[:-1] + ((tuple(problem.springs.group_counts), vs.names),) + out[-1:]
    return out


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
        minimise their sum (every requirement a row).
    registry : Registry
        The requirements (default: :data:`synth.requirements.DEFAULT`).
    compile : bool, optional
        Compile the NLP's functions to C (cached on disk by the structure) and solve with the
        library. Default: for the default samples of a non-elastic program, when a C compiler
        works and ``SYNTH_JIT`` is not ``0``; refined and phase-one programs use CasADi's virtual
        machine.

    Attributes
    ----------
    rows : the constraint rows;  requirement_rows : requirement name -> (first, end) row range
    bound_requirements : requirement name -> index of the variable it bounds (no rows)
    library : path of the compiled library, or None;  build_time : seconds
    """

    def __init__(
        self,
        problem: Problem,
        stroke_fractions=None,
        window_fractions=None,
        elastic=False,
        registry: Registry = DEFAULT,
        compile: bool | None = None,
    ):
        t0 = time.perf_counter()
        self.problem = problem
        self.registry = registry
        self.elastic = elastic
        s_default, w_default = default_fractions(problem)
        self.stroke_fractions = np.unique(
            np.asarray(stroke_fractions if stroke_fractions is not None else s_default, float)
        )
        self.window_fractions = np.unique(
            np.asarray(window_fractions if window_fractions is not None else w_default, float)
        )
        self.variables: VariableSet = variable_set(problem)
        self.measures = objective_measures(problem)
        self.refs = {m: MEASURES[m].reference(problem) for m in MEASURES}
        self.structure = self.structure_of(problem)
        self.active = registry.active(problem)
        self.requirement_scales = {r.name: r.scale_for(problem, limit) for r, limit in self.active}
        obj = problem.objective
        weighted = obj.minimise == "weighted"
        self.weights = {
            "force_error": obj.weight_force_error if weighted else 1.0,
            "force_error_built": obj.weight_force_error if weighted else 1.0,
            "spring_energy": obj.weight_spring_energy if weighted else 1.0,
        }
        self.n_design = len(self.variables.names)
        self.extra_names = list(self.measures)
        self.slack_names: list = []
        self.library = None
        self._warm_solver = None
        if compile is None:
            compile = not elastic and stroke_fractions is None and window_fractions is None

        loaded = compiled.load(self) if compile and not elastic else None
        if loaded is None:
            self._build()
            if compile and not elastic:
                loaded = compiled.store(self)
        if loaded is not None:
            try:
                self._use_library(*loaded)
            except (RuntimeError, KeyError, TypeError, ValueError):  # a library that does not load or fit
                loaded, self.library = None, None
                if not hasattr(self, "_x"):
                    self._build()
        if loaded is None:
            self._use_graph()
        self._prepare_bounds()
        self.build_time = time.perf_counter() - t0

    def structure_of(self, problem: Problem) -> tuple:
        """What a problem must share with the one this program was built for, to be solved by it."""
        return structure_of(problem, self.registry)

    def fits(self, problem: Problem) -> bool:
        """True when this program can solve ``problem`` (same structure)."""
        return self.structure_of(problem) == self.structure

    # -- construction -------------------------------------------------------------------------
    @property
    def layout(self) -> ParameterLayout:
        """The parameter vector's parts by name (:class:`ParameterLayout`)."""
        return ParameterLayout.of(len(self.active), len(self.variables.names))

    @property
    def n_parameters(self) -> int:
        return self.layout.size

    def _samples(self, where: str, at_zero: bool) -> list:
        if where == "point":
            return [None]
        fr = self.stroke_fractions if where == "stroke" else self.window_fractions
        return [float(s) for s in fr if at_zero or s > 0]

    def _build(self):
        """The symbolic NLP (SX): rows, bounds, objective; common subexpressions shared."""
        pb = self.problem
        x = ca.SX.sym("x", self.n_design)
        p = ca.SX.sym("p", self.n_parameters)
        part = self.layout.unpack(p)
        R, ctx, vscale = part["R"][0], Context.symbolic(part["context"]), part["scale"]
        ref = {m: part["reference"][j] for j, m in enumerate(MEASURE_ORDER)}
        weight = {m: part["weight"][j] for j, m in enumerate(MEASURE_ORDER)}
        rscale = {r.name: part["requirement_scale"][j] for j, (r, _) in enumerate(self.active)}
        design = design_of_values(self.variables.names, [x[k] * vscale[k] for k in range(self.n_design)], pb, R)
        one_half = self.structure[-1]  # phi fixed at 0: the two spring halves (of each group) coincide

        def entries_of(v, halves, sides):
            """The (index, expression) of each entry taken: an index is its place in the value's tuple."""
            if sides:  # both directions of motion: never merged
                return list(enumerate(v))
            if halves:
                return list(enumerate(v))[::2] if one_half else list(enumerate(v))
            if isinstance(v, tuple):  # one per spring group: a value the groups share (a shared variable) once
                out: list = []
                for k, e in enumerate(v):
                    if not any(e is o or ca.is_equal(e, o, 3) for _, o in out):
                        out.append((k, e))
                return out
            return [(0, v)]

        def values(fn, where, at_zero, halves, sides=False):
            """(sample, expression, entry index) of every row of a value."""
            if where == "point":
                return [(None, e, k) for k, e in entries_of(fn(design, None, ctx), halves, sides)]
            # traced once as a function of the angle, then called (inlined) at each sample: building
            # a program of many samples (a refinement's) costs the samples' rows, not a Python trace each
            qs = ca.SX.sym("q")
            entries = entries_of(fn(design, qs, ctx), halves, sides)
            at = ca.Function("value_at", [qs, x, p], [ca.vertcat(*[e for _, e in entries])])
            half = ctx.q_H if where == "stroke" else ctx.window
            out = []
            for s in self._samples(where, at_zero):
                column = at(s * half, x, p)
                out.extend((s, column[j], k) for j, (k, _) in enumerate(entries))
            return out

        extra, epi = [], {}
        for m in self.extra_names:
            sym = ca.SX.sym(m)
            extra.append(sym)
            epi[m] = sym * ref[m]
        rows: list[Row] = []
        exprs: list = []  # the scaled row expressions
        measure_exprs = {}
        for m, aggregate in self.measures.items():
            meas = MEASURES[m]
            vals = values(meas.value, meas.where, meas.at_zero, False, meas.sides)
            if aggregate == "rms":
                rms = ca.sqrt(sum(v * v for _, v, _ in vals) / len(vals))
                rows.append(Row(f"{m}_epigraph", rms - epi[m], self.refs[m], side="upper"))
                exprs.append((rms - epi[m]) / ref[m])
                measure_exprs[m] = rms
                continue
            for s, v, _ in vals:
                rows.append(Row(f"{m}_epigraph", v - epi[m], self.refs[m], s, "upper"))
                exprs.append((v - epi[m]) / ref[m])
                if meas.absolute:
                    rows.append(Row(f"{m}_epigraph", v + epi[m], self.refs[m], s, "lower"))
                    exprs.append((v + epi[m]) / ref[m])
            measure_exprs[m] = ca.mmax(ca.vertcat(*[ca.fabs(v) if meas.absolute else v for _, v, _ in vals]))
        requirement_rows, bound_requirements = {}, {}
        for r, _limit in self.active:
            scale, sym = self.requirement_scales[r.name], rscale[r.name]
            aggregate = r.aggregate_for(pb)
            first = len(rows)
            if r.measure in self.measures and self.measures[r.measure] == aggregate:
                rows.append(Row(r.name, epi[r.measure], scale))
                exprs.append(epi[r.measure] / sym)
            else:
                vals = values(r.value, r.where, r.at_zero, r.halves, r.sides)
                if aggregate == "rms":
                    v = ca.sqrt(sum(v * v for _, v, _ in vals) / len(vals))
                    rows.append(Row(r.name, v, scale))
                    exprs.append(v / sym)
                else:
                    k = self._bounded_variables(r, vals, x, vscale) if not self.elastic else None
                    if k is not None:
                        bound_requirements[r.name] = k
                        continue
                    for s, v, k in vals:
                        rows.append(Row(r.name, v, scale, s, entry=k))
                        exprs.append(v / sym)
            requirement_rows[r.name] = (first, len(rows))
        self.rows = rows
        self.requirement_rows = requirement_rows
        self.bound_requirements = bound_requirements

        f = sum(weight[m] * sym for m, sym in zip(self.extra_names, extra))
        X = ca.vertcat(x, *extra)
        g = ca.vertcat(*exprs) if exprs else ca.SX(0, 1)
        if self.elastic:
            X, f, g = self._elastic(X, g)
        self._x, self._p, self._f, self._g = X, p, f, ca.cse(g)
        self._design_x = x
        self._measures = ca.vertcat(*[measure_exprs[m] for m in self.extra_names] or [ca.SX(0)])

    def _bounded_variables(self, requirement, vals, x, vscale):
        """The index of the design variable a point requirement's value is (then it is a bound), or with one
        value per spring group the list of their indices, when each is a variable; else None."""
        if requirement.where != "point" or not vals:
            return None
        found = []
        for _, v, _ in vals:
            for k in range(self.n_design):
                field = x[k] * vscale[k]
                if ca.is_equal(v, field, 3):
                    found.append(k)
                    break
            else:
                return None
        return found[0] if len(found) == 1 else found

    def _elastic(self, X, g):
        """Phase one: one slack per relaxable requirement (or per named one); minimise their sum."""
        lbg, ubg = self._row_bounds_loop(self.problem)
        chosen = self.elastic if isinstance(self.elastic, (tuple, list)) else None
        names = [r.name for r, _ in self.active if r.relaxable and (chosen is None or r.name in chosen)]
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

    def library_functions(self) -> list:
        """The NLP's functions with exact derivatives (SX, common subexpressions shared), named as
        ``nlpsol`` loads them from a library, and ``lsm_measures`` (the measures of a design)."""
        x, p, f, g = self._x, self._p, self._f, self._g
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
        lag = lam_f * f + ca.dot(lam_g, g)
        grad_f, jac_g = ca.gradient(f, x), ca.cse(ca.jacobian(g, x))
        hess = ca.cse(ca.triu(ca.hessian(lag, x)[0]))
        grad_x, grad_p = ca.cse(ca.gradient(lag, x)), ca.cse(ca.gradient(lag, p))
        xp, lam = ["x", "p"], ["x", "p", "lam_f", "lam_g"]
        return [
            ca.Function("nlp", [x, p], [f, g], xp, ["f", "g"]),
            ca.Function("nlp_f", [x, p], [f], xp, ["f"]),
            ca.Function("nlp_g", [x, p], [g], xp, ["g"]),
            ca.Function(
                "nlp_grad",
                [x, p, lam_f, lam_g],
                [f, g, grad_x, grad_p],
                lam,
                ["f", "g", "grad_gamma_x", "grad_gamma_p"],
            ),
            ca.Function("nlp_grad_f", [x, p], [f, grad_f], xp, ["f", "grad_f_x"]),
            ca.Function("nlp_jac_g", [x, p], [g, jac_g], xp, ["g", "jac_g_x"]),
            ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess], lam, ["triu_hess_gamma_x_x"]),
            ca.Function("lsm_measures", [self._design_x, p], [self._measures], ["x", "p"], ["measures"]),
        ]

    def _options(self, warm: bool) -> dict:
        opts = dict(_BASE_OPTIONS, **{"ipopt.tol": self.problem.solver.tolerance})
        if warm:
            opts.update(_WARM_OPTIONS)
        return opts

    def _use_graph(self):
        nlp = {"x": self._x, "p": self._p, "f": self._f, "g": self._g}
        self._nlp = nlp
        self.solver = ca.nlpsol("lsm", "ipopt", nlp, self._options(False))
        self._measuref = ca.Function("lsm_measures", [self._design_x, self._p], [self._measures])

    def _use_library(self, library, meta):
        """Solve with a compiled library; ``meta`` gives the rows when the graph was not built."""
        self.library = str(library)
        if meta is not None:
            self.rows = [
                Row(
                    name,
                    None,
                    self.refs[name[: -len("_epigraph")]] if side else self.requirement_scales[name],
                    q,
                    side,
                    *rest,
                )
                for name, q, side, *rest in meta["rows"]
            ]
            self.requirement_rows = {k: tuple(v) for k, v in meta["requirement_rows"].items()}
            self.bound_requirements = dict(meta["bound_requirements"])
        self._nlp = self.library
        self.solver = ca.nlpsol("lsm", "ipopt", self.library, self._options(False))
        self._measuref = ca.external("lsm_measures", self.library)

    @property
    def warm_solver(self):
        """The warm-start IPOPT solver (built on first use)."""
        if self._warm_solver is None:
            self._warm_solver = ca.nlpsol("lsm_warm", "ipopt", self._nlp, self._options(True))
        return self._warm_solver

    def functions(self) -> tuple:
        """(f, g): the objective and the scaled rows as CasADi Functions of (x, p)."""
        if self.library is not None:
            return ca.external("nlp_f", self.library), ca.external("nlp_g", self.library)
        return (ca.Function("f", [self._x, self._p], [self._f]), ca.Function("g", [self._x, self._p], [self._g]))

    # -- bounds and parameters at call time ------------------------------------------------------
    def _prepare_bounds(self):
        """Index arrays that turn the requirements' limits into row bounds without a Python loop."""
        names = [r.name for r, _ in self.active]
        index = {n: i for i, n in enumerate(names)}
        self._row_req = np.array([index.get(r.name, -1) for r in self.rows], int)
        self._row_side = np.array([{"upper": 1, "lower": 2}.get(r.side, 0) for r in self.rows], int)
        self._row_scale = np.array([r.scale for r in self.rows], float)
        self._row_entry = np.array([r.entry for r in self.rows], int)
        self._bound_index = [
            (index[n], k) for n, ks in self.bound_requirements.items() for k in ([ks] if isinstance(ks, int) else ks)
        ]
        self._params = None

    def parameters(self, problem: Problem) -> np.ndarray:
        """R, the problem's Context, then the program's fixed scales."""
        if self._params is None:  # the program's own parts, fixed
            self._params = {
                "scale": self.variables.scale,
                "reference": [self.refs[m] for m in MEASURE_ORDER],
                "weight": [self.weights[m] for m in MEASURE_ORDER],
                "requirement_scale": [self.requirement_scales[r.name] for r, _ in self.active],
            }
        context = Context.of(problem).replace(smoothing=FRICTION_SMOOTHING)  # the hinge friction's |x| smooth
        return self.layout.pack(R=problem.envelope.reel_radius, context=context.vector(), **self._params)

    def _limits(self, problem: Problem) -> tuple[np.ndarray, np.ndarray]:
        """Each requirement's (lower, upper) bound from the problem's limits, SI: (requirements x entries)
        arrays, a requirement of one limit for every entry (the most) having it in each column."""
        limits = [r.limit(problem) for r, _ in self.active]
        width = max([len(v) for v in limits if isinstance(v, tuple)] + [1])
        lo, hi = np.empty((len(self.active), width)), np.empty((len(self.active), width))
        for i, ((r, _), limit) in enumerate(zip(self.active, limits)):
            for k, value in enumerate(limit if isinstance(limit, tuple) else [limit] * width):
                lo[i, k], hi[i, k] = _sense_bounds(r.sense, float(value))
        return lo, hi

    def _row_bounds_loop(self, problem: Problem):
        lo, hi = self._limits(problem)
        index = {r.name: i for i, (r, _) in enumerate(self.active)}
        lb, ub = np.empty(len(self.rows)), np.empty(len(self.rows))
        for j, row in enumerate(self.rows):
            if row.side == "upper":
                a, b = -INF, 0.0
            elif row.side == "lower":
                a, b = 0.0, INF
            else:
                k = min(row.entry, lo.shape[1] - 1)  # a requirement of one limit has it in every column
                a, b = lo[index[row.name], k], hi[index[row.name], k]
            lb[j], ub[j] = a / row.scale, b / row.scale
        return lb, ub

    def row_bounds(self, problem: Problem):
        """(lbg, ubg) of the rows, scaled, from the problem's limits."""
        lo, hi = self._limits(problem)
        return self._row_bounds(lo, hi)

    def _row_bounds(self, lo, hi):
        req = np.maximum(self._row_req, 0)
        entry = np.minimum(self._row_entry, lo.shape[1] - 1)
        lb = np.where(self._row_side == 0, lo[req, entry], np.where(self._row_side == 1, -INF, 0.0))
        ub = np.where(self._row_side == 0, hi[req, entry], np.where(self._row_side == 1, 0.0, INF))
        return lb / self._row_scale, ub / self._row_scale

    def bounds(self, problem: Problem, variables_from: Problem | None = None):
        """All call-time inputs: lbx, ubx, lbg, ubg, p (scaled); the variable bounds from
        ``variables_from`` when given (phase one of a suggestion loosens the envelope's), each
        intersected with the limits of the requirements that bound a variable."""
        if not self.fits(problem):
            raise ValueError("the problem's structure differs from the program's: build a new LSMProgram")
        vs = variable_set(variables_from or problem)
        lo2, hi2 = self._limits(problem)
        lo, hi = lo2[:, 0], hi2[:, 0]  # a requirement that bounds a variable has one limit
        v_lo, v_hi = vs.lower.copy(), vs.upper.copy()
        for i, k in self._bound_index:
            a, b = max(v_lo[k], lo[i]), min(v_hi[k], hi[i])
            if a > b:  # the limit misses the variable's own range: by round-off, keep the variable's
                r, limit = self.active[i]
                tol = r.tolerance(problem, float(r.limit(problem)))
                if lo[i] > v_hi[k] and lo[i] - v_hi[k] <= tol:
                    a = v_hi[k]
                elif hi[i] < v_lo[k] and v_lo[k] - hi[i] <= tol:
                    b = v_lo[k]
            v_lo[k], v_hi[k] = a, b
        n_extra = len(self.extra_names)
        lbx = np.concatenate([v_lo / self.variables.scale, np.zeros(n_extra)])
        ubx = np.concatenate([v_hi / self.variables.scale, np.full(n_extra, INF)])
        if self.elastic:
            lbx = np.concatenate([lbx, np.zeros(len(self.slack_names))])
            ubx = np.concatenate([ubx, np.full(len(self.slack_names), INF)])
            lbg, ubg = self._elastic_rows[:, 0], self._elastic_rows[:, 1]
        else:
            lbg, ubg = self._row_bounds(lo2, hi2)
        return lbx, ubx, np.asarray(lbg), np.asarray(ubg), self.parameters(problem)

    # -- solving --------------------------------------------------------------------------------
    def initial_extra(self, design_x: np.ndarray, problem: Problem) -> list:
        """Initial epigraph variables consistent with a design point (scaled): 5 % above the measures."""
        vals = np.asarray(self._measuref(design_x, self.parameters(problem)), float).ravel()
        return [1.05 * v / self.refs[m] + 1e-3 for m, v in zip(self.extra_names, vals)]

    def solve(
        self,
        x0_design_si,
        problem: Problem | None = None,
        warm: dict | None = None,
        variables_from: Problem | None = None,
    ):
        """One IPOPT solve, cold from a design point (SI, NAMES order) or warm from an earlier raw
        result of this program (primal and dual). Returns a raw result dict."""
        problem = problem or self.problem
        lbx, ubx, lbg, ubg, p = self.bounds(problem, variables_from)
        if np.any(lbx > ubx):  # a requirement's limit outside its variable's bounds: no point to start from
            x = np.clip(
                np.concatenate(
                    [
                        np.asarray(x0_design_si if warm is None else warm["design_si"], float) / self.variables.scale,
                        np.zeros(len(lbx) - self.n_design),
                    ]
                ),
                lbx,
                ubx,
            )
            return {
                "x": x,
                "lam_x": np.zeros(len(lbx)),
                "lam_g": np.zeros(len(lbg)),
                "g": np.full(len(lbg), np.nan),
                "f": math.inf,
                "status": "Infeasible_Variable_Bounds",
                "success": False,
                "iterations": 0,
                "time": 0.0,
                "design_si": x[: self.n_design] * self.variables.scale,
                "ubx": ubx[: self.n_design],
                "lbx": lbx[: self.n_design],
            }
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
        if stats["return_status"] == "NonIpopt_Exception_Thrown":
            # CasADi turns Ctrl-C during IPOPT into this status and swallows the KeyboardInterrupt
            # (the NLP's own functions throw nothing else): give it back to the caller
            raise KeyboardInterrupt
        xs = np.asarray(sol["x"]).ravel()
        return {
            "x": xs,
            "lam_x": np.asarray(sol["lam_x"]).ravel(),
            "lam_g": np.asarray(sol["lam_g"]).ravel(),
            "g": np.asarray(sol["g"]).ravel(),
            "f": float(sol["f"]),
            "status": stats["return_status"],
            "success": bool(stats["success"]),
            "iterations": int(stats.get("iter_count", 0)),
            "time": elapsed,
            "design_si": xs[: self.n_design] * self.variables.scale,
            "ubx": ubx[: self.n_design],
            "lbx": lbx[: self.n_design],
        }

    def design(self, design_si: np.ndarray, problem: Problem | None = None) -> Design:
        """A numeric Design from a solution vector (SI)."""
        problem = problem or self.problem
        return design_of_values(self.variables.names, [float(v) for v in design_si], problem)

    def multipliers(self, raw: dict, problem: Problem | None = None) -> dict:
        """Per requirement: the sum of its rows' IPOPT multipliers divided by the row scale (the change
        of the normalised objective per SI unit of the limit; positive: an upper limit binds). A
        requirement that bounds a variable takes the variable's bound multiplier when its limit is
        the bound in force (not a tighter ``[variables]`` bound)."""
        if self.elastic:
            return {name: 0.0 for name in self.requirement_rows}
        lam = raw["lam_g"]
        out = {name: float(np.sum(lam[a:b] / self._row_scale[a:b])) for name, (a, b) in self.requirement_rows.items()}
        if self.bound_requirements:
            lo2, hi2 = self._limits(problem or self.problem)
            lo, hi = lo2[:, 0], hi2[:, 0]
            index = {r.name: i for i, (r, _) in enumerate(self.active)}
            for name, ks in self.bound_requirements.items():
                total, i = 0.0, index[name]
                for k in [ks] if isinstance(ks, int) else ks:
                    lam_k = float(raw["lam_x"][k])
                    bound = raw["ubx"][k] if lam_k > 0 else raw["lbx"][k]
                    limit = hi[i] if lam_k > 0 else lo[i]
                    mine = math.isfinite(limit) and math.isclose(bound * self.variables.scale[k], limit, rel_tol=1e-12)
                    total += lam_k / self.variables.scale[k] if mine and lam_k != 0 else 0.0
                out[name] = total
        return out

    def slacks(self, raw: dict) -> dict:
        """Phase one: each relaxed requirement's violation at the least-violation point, SI."""
        if not self.slack_names:
            return {}
        s = raw["x"][-len(self.slack_names) :]
        scale = {r.name: r.scale for r in self.rows}
        return {n: float(v * scale[n]) for n, v in zip(self.slack_names, s)}
