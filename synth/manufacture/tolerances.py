"""Tolerance analysis of a buildable LSM: Monte Carlo, worst case, shares, and the paper's adjustment.

Each toleranced parameter (G, k, l0, l_st, d, L_tor, e, r, phi) deviates within its band. All eight
springs are taken to deviate together (one production lot, one set of hinge plates): the model has
one k, l0, e, r and phi for all springs, and independent per-spring deviations would partly average
out, so this is the conservative reading. The torsion-bar rate follows from G, d and L_tor (Eq. 34).

The samples are two populations of designs, evaluated by the requirement registry itself
(:func:`synth.requirements.evaluate_population`: one CasADi function per domain mapped over the
samples and the angles, 0..q_H and 0..control window, which by symmetry cover the whole stroke):

- as built: each sample's design, with its own G in the context;
- adjusted as in the paper's section 2.3.4: q_st is reset for the force the ``required_force``
  requirement asks (F_st = T' q_st / R, the worm gear; it moves the force curve and nothing else),
  and l_st is reset for the design's own K_ACFS(0) (the stiffness the sheet gives the workshop), raised
  where needed to the least length that gives K_ACFS at the ``stability`` limit over the window, aimed
  above it by the setting tolerance of l_st so that the setting error cannot undo it (K_ACFS is affine
  in l_st: delta_i = l0 - l_st + l(phi) - l_i(q), so one evaluation of K and dK/dl_st gives that length
  exactly). For a design at the stability limit (liu2018) the two agree.

A sample is in spec when every active requirement of the registry passes for it (coil bind,
``least_working_length``, and K_ACFS(0) > 0, ``positive_stiffness``, among them: the export registry
:func:`~synth.manufacture.springs.export_registry` adds both), by the requirement's own test
(:meth:`synth.requirements.Requirement.passes`, the rule of ``Check.passed``); the requirements set
aside are :func:`set_aside` (with the reason of each). The metrics (the statistics of the sheet) are
the registry's values of the samples where a requirement measures them.

The worst case is searched over the box of the bands: all 2^9 corners, then a bounded local search
(L-BFGS-B) from the worst corner of each metric. Shares: the variance share of each tolerance by
a linear regression of the metric on the deviations (with R^2), and its one-at-a-time swing.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from synth.jit import call_buffered, mapped
from synth.manufacture.springs import export_registry, springs_with
from synth.manufacture.stock import iso286_it
from synth.model import lsm, torsion_bar
from synth.model import spring as en13906
from synth.model.design import DESIGN_VECTOR_FIELDS, Design, design_from_vector
from synth.problem.types import TOLERANCED, Problem, ToleranceBand
from synth.requirements import Context, Registry, evaluate_population, population_passes

#: Angles of the analysis: stroke points over 0..q_H and window points over 0..control window.
STROKE_POINTS = 31
WINDOW_POINTS = 11
_IDX = {name: i for i, name in enumerate(DESIGN_VECTOR_FIELDS)}

#: Metrics of each sample, with their SI unit and the side that is worse.
METRICS = {
    "max_force_error": ("N", "high"),
    "stiffness_at_zero": ("N/rad", "both"),
    "min_stiffness_window": ("N/rad", "low"),
    "force_setting_error": ("N", "both"),
    "spring_force_min": ("N", "low"),
    "spring_force_max": ("N", "high"),
    "spring_length_min": ("m", "low"),
    "shear_stress": ("Pa", "high"),
    "T_prime": ("N*m/rad", "both"),
    "max_force_error_adjusted": ("N", "high"),
    "stiffness_at_zero_adjusted": ("N/rad", "both"),
    "spring_force_min_adjusted": ("N", "low"),
    "spring_force_max_adjusted": ("N", "high"),
    "spring_length_min_adjusted": ("m", "low"),
    "l_st_adjustment": ("m", "both"),
    "q_st_adjustment": ("rad", "both"),
}

#: The registry's value behind each metric that a requirement measures ((metric as built, metric adjusted):
#: requirement); "max_force_error" is |worst|.
_MEASURED = {
    ("max_force_error", "max_force_error_adjusted"): "max_force_error",
    ("min_stiffness_window", None): "stability",
    ("spring_force_min", "spring_force_min_adjusted"): "spring_load_min",
    ("spring_force_max", "spring_force_max_adjusted"): "spring_load_max",
    ("spring_length_min", "spring_length_min_adjusted"): "least_working_length",
    ("shear_stress", None): "shear_stress",
}

#: Requirements no sample is accepted by, and why.
_ASIDE = {
    "e_max": "a bound on a toleranced dimension itself (the hinge radius e): the drawing meets it with the nominal "
    "(checked on the sheet), the part meets its drawing within the tolerance band",
    "r_min": "a bound on a toleranced dimension itself (the hinge radius r): met by the nominal on the drawing",
    "hinge_gap": "a bound on toleranced dimensions themselves (e - r): met by the nominals on the drawing",
    "torsion_bar_length": "a bound on a toleranced dimension itself (L_tor): met by the nominal on the drawing",
    "spring_energy_cap": "an epsilon cap of [objective] that shapes the optimum (a point of the front), no "
    "requirement of the built mechanism",
    "force_error_cap": "an epsilon cap of [objective] that shapes the optimum (a point of the front), no "
    "requirement of the built mechanism ([tolerances] max_force_error is the acceptance limit)",
}
_AS_BUILT_ASIDE = {
    "required_force": "the force setting is made at installation (the worm gear, section 2.3.2); its as-built "
    "error is the metric force_setting_error",
}
_SAME_AS_LEAST_WORKING_LENGTH = (
    "the least working length as a fraction of the nominal free length, (L0 - L_n)/L0 "
    "(the form the NLP takes); least_working_length tests it for a sample's own l0"
)


def set_aside(registry: Registry, adjusted: bool) -> dict:
    """The requirements of ``registry`` the acceptance of a sample leaves aside, with the reason of each.

    Always: the envelope bounds on toleranced dimensions themselves (``e_max``, ``r_min``, ``hinge_gap``,
    ``torsion_bar_length``: the nominal meets them on the drawing, the part its drawing within the band) and
    the epsilon caps of ``[objective]`` (``spring_energy_cap``, ``force_error_cap``: they shape the optimum,
    they are no requirement of the built mechanism); ``spring_compression`` when the registry has
    ``least_working_length`` (the same coil-bind requirement as a fraction of the nominal free length, where
    least_working_length is exact for a sample's own l0). As built also ``required_force``: the force
    setting is made at installation (the worm gear), its error is the metric ``force_setting_error``;
    after the adjustment it is tested (q_st is set for it).
    """
    out = {name: why for name, why in _ASIDE.items() if name in registry}
    if "least_working_length" in registry and "spring_compression" in registry:
        out["spring_compression"] = _SAME_AS_LEAST_WORKING_LENGTH
    if not adjusted:
        out.update({name: why for name, why in _AS_BUILT_ASIDE.items() if name in registry})
    return out


@functools.lru_cache(maxsize=8)
def _stiffness_function(mw: int) -> ca.Function:
    """Per design: K_ACFS (:func:`synth.model.lsm.stiffness`) at mw window angles and its d/dl_st."""
    p = ca.SX.sym("p", len(DESIGN_VECTOR_FIELDS))
    ws = ca.SX.sym("w", mw)
    dz = design_from_vector(p)
    K = ca.vertcat(*[lsm.stiffness(dz, ws[j]) for j in range(mw)])
    return ca.Function("lsm_stiffness_samples", [ws, p], [K, ca.jacobian(K, p[_IDX["l_st"]])], ["w", "p"], ["K", "dK"])


@functools.lru_cache(maxsize=32)
def _mapped(mw: int, n: int) -> ca.Function:
    """The per-design function mapped over n designs, its body compiled to C (cached) where it can be."""

    return mapped(_stiffness_function(mw), n)


def stiffness_and_slope(w: np.ndarray, p: np.ndarray) -> list:
    """K_ACFS at the angles ``w`` and its derivative in l_st, (mw x n) each, of the designs (columns of a
    design matrix ``p``), through a CasADi FunctionBuffer: K is affine in l_st (Eq. 24), so the two give the
    l_st of any stiffness exactly."""

    w = np.asarray(w, float)
    return call_buffered(_mapped(len(w), p.shape[1]), [w[:, None], p])


_stiffness = stiffness_and_slope


@dataclass(frozen=True)
class Band:
    """A resolved tolerance band: deviations (lower, upper) about the nominal, SI, and its source."""

    name: str
    nominal: float
    lower: float
    upper: float
    source: str

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "nominal": self.nominal,
            "lower": self.lower,
            "upper": self.upper,
            "source": self.source,
        }


@dataclass(frozen=True, eq=False)
class ToleranceSpec:
    """What the analysis needs besides the design: the bands, the acceptance and the settings.

    Attributes
    ----------
    bands : one :class:`Band` per toleranced parameter, in :data:`TOLERANCED` order
    problem : the acceptance problem: the buildable design's problem (the chosen spring's F_max and
        compression limit), with ``requirements.max_force_error`` the ``[tolerances]`` acceptance limit
        where given; every limit the analysis uses is a registry requirement's limit of it
    registry : the requirements (:func:`synth.manufacture.springs.export_registry`: the default ones and
        the chosen spring's least working length; the metrics read the values of ``max_force_error``,
        ``stability``, ``spring_load_min``, ``spring_load_max``, ``least_working_length``, ``shear_stress``
        and ``required_force``)
    distribution, samples, seed
    """

    bands: tuple
    problem: Problem
    registry: Registry
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0

    @property
    def lower(self) -> np.ndarray:
        return np.array([b.lower for b in self.bands])

    @property
    def upper(self) -> np.ndarray:
        return np.array([b.upper for b in self.bands])

    @property
    def shear_modulus(self) -> float:
        """Nominal G of the torsion bar, Pa."""
        return self.problem.torsion_bar.shear_modulus

    @property
    def stroke(self) -> float:
        """Half stroke q_H, rad."""
        return self.problem.requirements.stroke

    @property
    def window(self) -> float:
        """Half control window, rad."""
        return self.problem.requirements.control_window

    @functools.cached_property
    def evaluated(self) -> Registry:
        """The requirements of the registry the samples are evaluated for: those the acceptance tests (as
        built and adjusted) and those the metrics read; the rest (set aside, not asked for) is not computed."""
        aside = set_aside(self.registry, True)
        used = {r.name for r, _limit in self.registry.active(self.problem) if r.name not in aside}
        used |= set(_MEASURED.values()) | {"required_force", "stability"}
        return Registry(tuple(r for r in self.registry if r.name in used))

    @functools.cached_property
    def _limits(self) -> dict:
        out = {}
        for r in self.registry:
            value = r.limit(self.problem)
            out[r.name] = None if value is None else float(value)
        return out

    def limit(self, name: str):
        """The limit of a requirement of the registry (SI), None when absent or not asked for."""
        return self._limits.get(name)

    def angles(self) -> dict:
        """The angles of the analysis: {"stroke": 0..q_H, "window": 0..control window}, rad."""
        return dict(self._angles)

    @functools.cached_property
    def _angles(self) -> dict:
        return {
            "stroke": np.linspace(0.0, self.stroke, STROKE_POINTS),
            "window": np.linspace(0.0, self.window, WINDOW_POINTS),
        }


def sample_deviations(spec: ToleranceSpec, n: int | None = None, seed: int | None = None) -> np.ndarray:
    """Deviations of the toleranced parameters, shape (9, n), within the bands.

    "normal": centred in the band with sigma = half band / 3, truncated at the band (redrawn);
    "uniform": uniform in the band. Reproducible by ``seed``.
    """
    n = spec.samples if n is None else n
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    lo, hi = spec.lower[:, None], spec.upper[:, None]
    if spec.distribution == "uniform":
        return lo + (hi - lo) * rng.random((len(spec.bands), n))
    z = rng.standard_normal((len(spec.bands), n))
    bad = np.abs(z) > 3
    while bad.any():
        z[bad] = rng.standard_normal(int(bad.sum()))
        bad = np.abs(z) > 3
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * z / 3


def sample_designs(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """The as-built designs of deviations ``x`` (9 x n): a (fields x n) matrix in
    :data:`DESIGN_VECTOR_FIELDS` order, and each sample's shear modulus G (n,)."""
    x = np.atleast_2d(np.asarray(x, float))
    n = x.shape[1]
    dev = dict(zip(TOLERANCED, x, strict=True))
    G = spec.shear_modulus + dev["G"]
    d = design.d + dev["d"]
    L = design.L_tor + dev["L_tor"]
    p = np.tile(np.array([[float(getattr(design, f))] for f in DESIGN_VECTOR_FIELDS]), (1, n))
    for name, value in (
        ("T_prime", torsion_bar.rate_from_geometry(G, d, L)),
        ("k", design.k + dev["k"]),
        ("l0", design.l0 + dev["l0"]),
        ("l_st", design.l_st + dev["l_st"]),
        ("e", design.e + dev["e"]),
        ("r", design.r + dev["r"]),
        ("d", d),
        ("L_tor", L),
        ("phi", design.phi + dev["phi"]),
    ):
        p[_IDX[name]] = value
    return p, G


def adjusted_designs(spec: ToleranceSpec, p: np.ndarray, x: np.ndarray, k0: float | None = None) -> tuple:
    """The section 2.3.4 adjustment of the as-built designs ``p`` (deviations ``x``): the designs with
    q_st for the ``required_force`` limit and l_st set for the design's K_ACFS(0) = ``k0`` (None: none
    aimed at), raised where needed to meet the ``stability`` limit over the window aimed above it by the
    setting tolerance, and lowered where needed to keep K_ACFS(0) below the model loop's
    ``loop_stiffness_max`` by the setting tolerance (half way between the two when the setting tolerance
    leaves no room for both); then this sample's setting error. Returns them and K_ACFS(0) before and after (n,)."""
    x = np.atleast_2d(np.asarray(x, float))
    dev = dict(zip(TOLERANCED, x, strict=True))
    w = spec.angles()["window"]
    K, dK = _stiffness(w, p)
    l_set = spec.bands[TOLERANCED.index("l_st")]
    l_st = p[_IDX["l_st"]]
    lowest = l_st + np.max((spec.limit("stability") - K) / dK, axis=0) - l_set.lower
    target = lowest
    if k0 is not None:  # w[0] = 0: the working point
        target = np.maximum(target, l_st + (k0 - K[0]) / dK[0])
    high = spec.limit("loop_stiffness_max")
    if high is not None:  # the model loop's window on K(0): aimed below its top by the setting tolerance too
        highest = np.where(dK[0] > 0, l_st + (high - K[0]) / np.where(dK[0] > 0, dK[0], 1.0) - l_set.upper, np.inf)
        # inside [lowest, highest] where there is room, else half way: the best chance for both bounds
        target = np.where(lowest <= highest, np.minimum(target, highest), 0.5 * (lowest + highest))
    dl = target + dev["l_st"] - l_st
    adjusted = p.copy()
    adjusted[_IDX["l_st"]] = l_st + dl
    adjusted[_IDX["q_st"]] = lsm.pretwist_for_force(design_from_vector(p), spec.limit("required_force"))
    return adjusted, K[0], K[0] + dK[0] * dl  # K is affine in l_st: exact


def evaluate_samples(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """The metrics of :data:`METRICS` for deviations ``x`` (9 x n, :data:`TOLERANCED` order), arrays of n, and
    the registry's values of the two populations, as built and adjusted ({name: (n,)} each, for the
    requirements of :attr:`ToleranceSpec.evaluated`)."""
    p, G = sample_designs(design, spec, x)
    n = p.shape[1]
    adjusted, k0, k0_adjusted = adjusted_designs(spec, p, x, float(lsm.stiffness(design, 0.0)))
    # the two populations side by side: one call of the registry's functions
    both = evaluate_population(
        spec.problem,
        np.hstack([p, adjusted]),
        spec.angles(),
        spec.evaluated,
        Context.of(spec.problem).replace(G=np.concatenate([G, G])),
    )
    built = {name: v[:n] for name, v in both.items()}
    after = {name: v[n:] for name, v in both.items()}
    out = {}
    for (name, name_adjusted), requirement in _MEASURED.items():
        size = np.abs if requirement == "max_force_error" else (lambda v: v)
        out[name] = size(built[requirement])
        if name_adjusted:
            out[name_adjusted] = size(after[requirement])
    out.update(
        {
            "stiffness_at_zero": k0,
            "stiffness_at_zero_adjusted": k0_adjusted,
            "force_setting_error": built["required_force"] - spec.limit("required_force"),
            "T_prime": p[_IDX["T_prime"]],
            "l_st_adjustment": adjusted[_IDX["l_st"]] - design.l_st,
            "q_st_adjustment": adjusted[_IDX["q_st"]] - design.q_st,
        }
    )
    return {k: out[k] for k in METRICS}, built, after


def evaluate_deviations(design: Design, spec: ToleranceSpec, x: np.ndarray) -> dict:
    """Every metric of :data:`METRICS` for deviations ``x`` (9 x n, :data:`TOLERANCED` order), arrays of n."""
    return evaluate_samples(design, spec, x)[0]


def acceptance(spec: ToleranceSpec, values: dict, adjusted: bool) -> dict:
    """{requirement: which samples meet it (bool, (n,))} for every active requirement of the registry but
    those :func:`set_aside`, each by its own test (:meth:`~synth.requirements.Requirement.passes`) on the
    population's ``values`` (:func:`evaluate_samples`)."""

    return population_passes(spec.problem, values, spec.registry, skip=set_aside(spec.registry, adjusted))


def _every(passes: dict, n: int) -> np.ndarray:
    return np.logical_and.reduce(list(passes.values())) if passes else np.ones(n, bool)


def in_spec(spec: ToleranceSpec, values: dict, adjusted: bool) -> np.ndarray:
    """Which samples are in spec: every requirement of :func:`acceptance` passes (as built: the force
    setting aside; see :func:`set_aside` for every requirement left out and why)."""
    return _every(acceptance(spec, values, adjusted), len(next(iter(values.values()))))


def failure_shares(passes: dict) -> dict:
    """{requirement: share of the samples failing it}, the worst first."""
    shares = {name: float(np.mean(~ok)) for name, ok in passes.items()}
    return dict(sorted(shares.items(), key=lambda kv: -kv[1]))


@dataclass(frozen=True)
class ToleranceResult:
    """The outcome of the tolerance analysis (SI).

    Attributes
    ----------
    spec : what was analysed;  nominal : the metrics of the nominal design on the same angles
    summary : metric -> {nominal, mean, std, median, p05, p95, min, max, worst_low, worst_high}
    shares : metric -> parameter -> {"variance_share", "swing"} (and "r2" per metric)
    yield_as_built, yield_adjusted : fractions of the samples in spec
    worst_case_bounds : True when every sample lies within the worst case (per metric)
    failures : {"as_built": {requirement: share of the samples failing it}, "adjusted": {...}}, the worst first
    samples : the metric arrays (not serialised)
    passes : {"as_built": {requirement: bool per sample}, "adjusted": {...}} (not serialised)
    values : {"as_built": the registry's values of the samples, "adjusted": ...} (not serialised)
    """

    spec: ToleranceSpec
    nominal: dict
    summary: dict
    shares: dict
    yield_as_built: float
    yield_adjusted: float
    worst_case_bounds: dict
    samples: dict = field(repr=False)
    deviations: np.ndarray = field(repr=False)
    worst: dict = field(repr=False, default_factory=dict)
    failures: dict = field(default_factory=dict)
    passes: dict = field(repr=False, default_factory=dict)
    values: dict = field(repr=False, default_factory=dict)

    def worst_failure(self, population: str = "adjusted") -> tuple[str, float] | None:
        """(requirement, share of the samples failing it) of the most failed requirement, or None when none fails."""
        shares = self.failures.get(population, {})
        name = next(iter(shares), None)
        return None if name is None or shares[name] == 0 else (name, shares[name])

    def to_json(self) -> dict:
        s = self.spec
        tested = list(dict.fromkeys([*self.passes.get("as_built", {}), *self.passes.get("adjusted", {})]))
        requirements = []
        for name in tested:
            r = s.registry[name]
            requirements.append(
                {
                    "name": name,
                    "sense": r.sense,
                    "limit": s.limit(name),
                    "unit": r.unit,
                    "where": r.where,
                    "equation": r.equation,
                    "as_built": name in self.passes.get("as_built", {}),
                    "adjusted": name in self.passes.get("adjusted", {}),
                }
            )
        return {
            "distribution": s.distribution,
            "samples": s.samples,
            "seed": s.seed,
            "common_mode": "all springs deviate together (conservative)",
            "stroke_points": STROKE_POINTS,
            "window_points": WINDOW_POINTS,
            "bands": [b.to_json() for b in s.bands],
            "acceptance": {
                "min_stiffness": s.limit("stability"),
                "max_force_error": s.limit("max_force_error"),
                "spring_load_window": [s.limit("spring_load_min"), s.limit("spring_load_max")],
                "least_working_length": s.limit("least_working_length"),
                "allowable_shear_stress": s.limit("shear_stress"),
                "rule": "a sample is in spec when every active requirement of the registry passes for it "
                "(its own test, as the sheet's checks), those set aside excepted",
                "requirements": requirements,
                "set_aside": {"as_built": set_aside(s.registry, False), "adjusted": set_aside(s.registry, True)},
            },
            "yield_as_built": self.yield_as_built,
            "yield_adjusted": self.yield_adjusted,
            "failure_shares": {
                pop: [{"name": k, "share": v} for k, v in shares.items()] for pop, shares in self.failures.items()
            },
            "metrics": {k: {"unit": METRICS[k][0], **v} for k, v in self.summary.items()},
            "shares": self.shares,
            "worst_case_bounds_samples": self.worst_case_bounds,
        }


def _summary(values: np.ndarray, nominal: float, worst: tuple) -> dict:
    p05, p50, p95 = np.percentile(values, [5, 50, 95])
    return {
        "nominal": float(nominal),
        "mean": float(np.mean(values)),
        "std": float(np.std(values)),
        "median": float(p50),
        "p05": float(p05),
        "p95": float(p95),
        "min": float(np.min(values)),
        "max": float(np.max(values)),
        "worst_low": _finite(worst[0]),
        "worst_high": _finite(worst[1]),
    }


def _finite(x):
    return float(x) if x is not None and math.isfinite(x) else None


def worst_case(design: Design, spec: ToleranceSpec, names=None) -> dict:
    """Worst value of each metric over the box of the bands: (low, high, x_low, x_high).

    Only the side(s) that are worse (:data:`METRICS`) are searched; the other is NaN. The 2^9 corners
    first; then, from the worst corner, a bounded L-BFGS-B search with central differences (one
    batched evaluation per gradient).
    """
    from scipy.optimize import minimize  # lazy: scipy (start-up time)

    names = list(METRICS) if names is None else list(names)
    lo, hi = spec.lower, spec.upper
    corners = np.array(list(itertools.product(*zip(lo, hi)))).T
    cm = evaluate_deviations(design, spec, corners)
    free = hi > lo
    span = np.where(free, hi - lo, 1.0)
    idx = np.flatnonzero(free)
    h = 1e-4
    out = {}
    for name in names:
        side = METRICS[name][1]
        res: list[tuple[float, np.ndarray | None]] = [(math.nan, None), (math.nan, None)]
        for j, sign in enumerate((1.0, -1.0)):  # minimise sign * metric: +1 the low side, -1 the high side
            if (sign > 0 and side == "high") or (sign < 0 and side == "low"):
                continue
            x0 = corners[:, int(np.argmin(sign * cm[name]))]
            best = (float(np.min(sign * cm[name]) * sign), x0)

            def fun(u, sign=sign, name=name):
                pts = [lo + u * span]
                steps = []
                for i in idx:
                    up, dn = u.copy(), u.copy()
                    up[i], dn[i] = min(u[i] + h, 1.0), max(u[i] - h, 0.0)
                    pts += [lo + up * span, lo + dn * span]
                    steps.append(up[i] - dn[i])
                v = sign * evaluate_deviations(design, spec, np.array(pts).T)[name]
                g = np.zeros_like(u)
                for k, i in enumerate(idx):
                    g[i] = (v[1 + 2 * k] - v[2 + 2 * k]) / max(steps[k], 1e-12)
                return float(v[0]), g

            u0 = np.where(free, (x0 - lo) / span, 0.0)
            r = minimize(
                fun,
                u0,
                jac=True,
                method="L-BFGS-B",
                bounds=[(0, 1) if f else (0, 0) for f in free],
                options={"maxiter": 50},
            )
            xr = lo + np.clip(r.x, 0, 1) * span
            vr = float(evaluate_deviations(design, spec, xr[:, None])[name][0])
            if sign * vr < sign * best[0]:
                best = (vr, xr)
            res[j] = best
        out[name] = (res[0][0], res[1][0], res[0][1], res[1][1])
    return out


def _shares(spec: ToleranceSpec, x: np.ndarray, m: dict, swings: dict) -> dict:
    """Variance share of each tolerance (linear regression on the samples) and its one-at-a-time swing."""
    free = spec.upper > spec.lower
    xs = x[free]
    xs = (xs - xs.mean(axis=1, keepdims=True)) / np.maximum(xs.std(axis=1, keepdims=True), 1e-300)
    A = np.vstack([xs, np.ones(xs.shape[1])]).T
    names = [b.name for b, f in zip(spec.bands, free) if f]
    out = {}
    metrics = list(METRICS)
    Y = np.column_stack([m[k] for k in metrics])
    try:  # one fit, all metrics: the normal equations of standardised regressors (well conditioned), summed by
        # einsum, not BLAS (whose threads, on a loaded machine, make a 10000 x 10 product or an SVD take ~0.3 s)
        coefs = np.linalg.solve(np.einsum("si,sj->ij", A, A), np.einsum("si,sk->ik", A, Y))
    except np.linalg.LinAlgError:
        coefs, *_ = np.linalg.lstsq(A, Y, rcond=None)
    for j, metric in enumerate(metrics):
        y = m[metric]
        beta = coefs[:-1, j]
        var = float(np.var(y))
        explained = float(np.sum(beta**2))
        r2 = explained / var if var > 0 else 1.0
        total = explained if explained > 0 else 1.0
        shares = {
            n: {"variance_share": float(b * b / total), "swing": float(swings[metric].get(n, 0.0))}
            for n, b in zip(names, beta)
        }
        for b in spec.bands:
            shares.setdefault(b.name, {"variance_share": 0.0, "swing": 0.0})
        out[metric] = {"r2": float(min(r2, 1.0)), "by_parameter": shares}
    return out


def _swings(design: Design, spec: ToleranceSpec, nominal: dict) -> dict:
    """One-at-a-time: the largest change of each metric with one tolerance at either end of its band."""
    pts, who = [], []
    for i, b in enumerate(spec.bands):
        for v in (b.lower, b.upper):
            x = np.zeros(len(spec.bands))
            x[i] = v
            pts.append(x)
            who.append(b.name)
    m = evaluate_deviations(design, spec, np.array(pts).T)
    out = {}
    for metric in METRICS:
        s: dict[str, float] = {}
        for j, name in enumerate(who):
            s[name] = max(s.get(name, 0.0), abs(float(m[metric][j]) - nominal[metric]))
        out[metric] = s
    return out


def analyse(design: Design, spec: ToleranceSpec, worst: bool = True) -> ToleranceResult:
    """The Monte Carlo of ``spec.samples`` samples, its summary, the worst case and the shares."""
    x = sample_deviations(spec)
    m, built, adjusted = evaluate_samples(design, spec, x)
    nom = {k: float(v[0]) for k, v in evaluate_deviations(design, spec, np.zeros((len(spec.bands), 1))).items()}
    wc = worst_case(design, spec) if worst else {k: (math.nan, math.nan, None, None) for k in METRICS}
    summary = {k: _summary(m[k], nom[k], wc[k][:2]) for k in METRICS}
    bounds: dict[str, bool | None] = {}  # None: no worst case searched
    for k in METRICS:
        lo, hi = wc[k][:2]
        if not worst:
            bounds[k] = None
            continue
        scale = max(abs(x) for x in (lo, hi, 1e-12) if math.isfinite(x))
        ok_lo = math.isnan(lo) or np.min(m[k]) >= lo - 1e-9 * scale
        ok_hi = math.isnan(hi) or np.max(m[k]) <= hi + 1e-9 * scale
        bounds[k] = bool(ok_lo and ok_hi)
    shares = _shares(spec, x, m, _swings(design, spec, nom))
    passes = {"as_built": acceptance(spec, built, False), "adjusted": acceptance(spec, adjusted, True)}
    yields = {pop: float(np.mean(_every(ok, x.shape[1]))) for pop, ok in passes.items()}
    return ToleranceResult(
        spec,
        nom,
        summary,
        shares,
        yields["as_built"],
        yields["adjusted"],
        bounds,
        m,
        x,
        wc,
        {pop: failure_shares(ok) for pop, ok in passes.items()},
        passes,
        {"as_built": built, "adjusted": adjusted},
    )


# -- default bands ---------------------------------------------------------------------------------
#: Documented defaults of the bands other than the spring's (SI; "(check)": estimates to confirm).
DEFAULT_SOURCES = {
    "G": "+-2 % of G: scatter of hardened and tempered spring steel (estimate, check)",
    "d": "ground bar h9 (ISO 286-1): 0 / -IT9",
    "L_tor": "js13 (ISO 286-1) on the effective length: +-IT13/2",
    "e": "ISO 2768-1 f (fine) on the hinge radius",
    "r": "ISO 2768-1 f (fine) on the hinge radius",
    "phi": "ISO 2768-1 f linear tolerance at the inner hinge radius r, as an angle",
    "l_st": "+-0.1 mm setting of the installed length (the screwed block of section 2.3.3; estimate, check)",
}


def iso2768_fine(size: float) -> float:
    """ISO 2768-1 class f permissible deviation for a linear size (both m), +-m."""
    mm = size * 1e3
    for upper, dev in ((6, 0.05), (30, 0.1), (120, 0.15), (400, 0.2), (1000, 0.3), (2000, 0.5)):
        if mm <= upper:
            return dev * 1e-3
    return 0.5e-3


def default_bands(design: Design, shear_modulus: float, spring, spring_force: float, grade: int = 2) -> dict:
    """The default band of each parameter: name -> (lower, upper, source), SI."""

    out = {
        "G": (-0.02 * shear_modulus, 0.02 * shear_modulus, DEFAULT_SOURCES["G"]),
        "d": (-iso286_it(design.d, 9), 0.0, DEFAULT_SOURCES["d"]),
        "L_tor": (-iso286_it(design.L_tor, 13) / 2, iso286_it(design.L_tor, 13) / 2, DEFAULT_SOURCES["L_tor"]),
        "e": (-iso2768_fine(design.e), iso2768_fine(design.e), DEFAULT_SOURCES["e"]),
        "r": (-iso2768_fine(design.r), iso2768_fine(design.r), DEFAULT_SOURCES["r"]),
        "phi": (
            (-iso2768_fine(design.r) / design.r, iso2768_fine(design.r) / design.r, DEFAULT_SOURCES["phi"])
            if design.phi != 0
            else (0.0, 0.0, "phi = 0 by construction (inner and outer hinge on one radius)")
        ),
        "l_st": (-0.1e-3, 0.1e-3, DEFAULT_SOURCES["l_st"]),
    }
    d, D, n = spring.wire_diameter, spring.mean_diameter, spring.active_coils
    if spring.rate_tolerance is not None:
        t = spring.rate_tolerance * spring.rate
        out["k"] = (-t, t, f"catalogue rate tolerance +-{spring.rate_tolerance * 100:g} %")
    else:
        a_f = float(en13906.en15800_load_tolerance(spring_force, d, D, n, grade))
        t = a_f / spring_force * spring.rate
        out["k"] = (
            -t,
            t,
            f"EN 15800 grade {grade} load tolerance at the installed load, A_F = {a_f:.3g} N of "
            f"{spring_force:.4g} N, read as a rate tolerance (check)",
        )
    if spring.free_length_tolerance is not None:
        t = spring.free_length_tolerance
        out["l0"] = (-t, t, "catalogue free-length tolerance")
    else:
        t = float(en13906.en15800_free_length_tolerance(d, D, n, spring.rate, grade))
        out["l0"] = (-t, t, f"EN 15800 grade {grade} free-length tolerance A_L0 (check)")
    return out


def resolve_bands(problem: Problem, design: Design, spring, spring_force: float) -> tuple:
    """The bands in :data:`TOLERANCED` order: the problem's ``[tolerances]`` where given, else the defaults."""
    tol = problem.tolerances
    defaults = default_bands(design, problem.torsion_bar.shear_modulus, spring, spring_force, tol.grade)
    nominal = {
        "G": problem.torsion_bar.shear_modulus,
        "k": design.k,
        "l0": design.l0,
        "l_st": design.l_st,
        "d": design.d,
        "L_tor": design.L_tor,
        "e": design.e,
        "r": design.r,
        "phi": design.phi,
    }
    bands = []
    for name in TOLERANCED:
        given: ToleranceBand | None = tol.bands.get(name)
        if given is not None:
            lo, hi = given.absolute(nominal[name])
            src = "problem file [tolerances]" + (" (relative)" if given.relative else "")
        else:
            lo, hi, src = defaults[name]
        bands.append(Band(name, float(nominal[name]), float(lo), float(hi), src))
    return tuple(bands)


def acceptance_problem(problem: Problem, spring) -> Problem:
    """The problem the samples are accepted by: ``problem`` with the spring's ``[springs]`` (its F_max and
    compression limit, as the buildable problem has them) and ``requirements.max_force_error`` =
    ``[tolerances] max_force_error`` where that is given (the acceptance limit of the yield)."""

    changes = {}
    springs = springs_with(problem.springs, spring)
    if springs != problem.springs:
        changes["springs"] = springs
    limit = problem.tolerances.max_force_error
    if limit is not None and limit != problem.requirements.max_force_error:
        changes["requirements"] = dataclasses.replace(problem.requirements, max_force_error=limit)
    return problem.replace(**changes) if changes else problem


def spec_for(problem: Problem, design: Design, spring, registry: Registry | None = None) -> ToleranceSpec:
    """The analysis spec of a buildable design and its spring, from the problem (``registry``: default
    :func:`synth.manufacture.springs.export_registry` of the spring)."""

    preload = design.k * (design.l0 - design.l_st)
    tol = problem.tolerances
    return ToleranceSpec(
        bands=resolve_bands(problem, design, spring, preload),
        problem=acceptance_problem(problem, spring),
        registry=export_registry(spring) if registry is None else registry,
        distribution=tol.distribution,
        samples=tol.samples,
        seed=tol.seed,
    )
