"""Tolerance analysis of a buildable LSM: Monte Carlo, worst case, shares, and the paper's adjustment.

Each toleranced parameter (G, k, l0, l_st, d, L_tor, e, r, phi) deviates within its band. All eight
springs are taken to deviate together (one production lot, one set of hinge plates): the model has
one k, l0, e, r and phi for all springs, and independent per-spring deviations would partly average
out, so this is the conservative reading. The torsion-bar rate follows from G, d and L_tor (Eq. 34).

For every sample (vectorised: one CasADi function of the design built from :mod:`synth.model.lsm`,
mapped over the samples):

- as built: the force error over 0..q_H (by symmetry the whole stroke), K_ACFS over 0..control
  window, the spring loads and lengths, the bar stress, the force at q = 0 with the nominal q_st;
- adjusted as in the paper's section 2.3.4: q_st is reset for the rated force (F_st = T' q_st / R,
  the worm gear; it moves the force curve and nothing else), and l_st is reset to the least length that
  gives K_ACFS >= min_stiffness over the window, aimed above it by the setting tolerance of l_st so
  that the setting error cannot undo it. K_ACFS, the force error and the spring loads are affine in
  l_st (delta_i = l0 - l_st + l(phi) - l_i(q)), so the adjusted values follow exactly from one
  evaluation with d/dl_st.

The worst case is searched over the box of the bands: all 2^9 corners, then a bounded local search
(L-BFGS-B) from the worst corner of each metric. Shares: the variance share of each tolerance by
a linear regression of the metric on the deviations (with R^2), and its one-at-a-time swing.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from synth.model import lsm, torsion_bar
from synth.model.design import DESIGN_VECTOR_FIELDS, Design, design_from_vector, design_vector
from synth.problem.types import TOLERANCED, Problem, ToleranceBand

#: Angles of the analysis: stroke points over 0..q_H and window points over 0..control window.
STROKE_POINTS = 31
WINDOW_POINTS = 11
_IDX = {name: i for i, name in enumerate(DESIGN_VECTOR_FIELDS)}

#: Metrics of each sample, with their SI unit and the side that is worse.
METRICS = {
    "max_force_error": ("N", "high"), "stiffness_at_zero": ("N/rad", "both"),
    "min_stiffness_window": ("N/rad", "low"), "force_setting_error": ("N", "both"),
    "spring_force_min": ("N", "low"), "spring_force_max": ("N", "high"),
    "spring_length_min": ("m", "low"), "shear_stress": ("Pa", "high"), "T_prime": ("N*m/rad", "both"),
    "max_force_error_adjusted": ("N", "high"), "stiffness_at_zero_adjusted": ("N/rad", "both"),
    "spring_force_min_adjusted": ("N", "low"), "spring_force_max_adjusted": ("N", "high"),
    "spring_length_min_adjusted": ("m", "low"), "l_st_adjustment": ("m", "both"), "q_st_adjustment": ("rad", "both"),
}


@functools.lru_cache(maxsize=8)
def _sample_function(m: int, mw: int) -> ca.Function:
    """Per design: force error and d/dl_st at m stroke angles, both spring forces, K_ACFS and
    d/dl_st at mw window angles; all from :mod:`synth.model.lsm`."""
    p = ca.SX.sym("p", len(DESIGN_VECTOR_FIELDS))
    qs, ws = ca.SX.sym("q", m), ca.SX.sym("w", mw)
    dz = design_from_vector(p)
    l_st = p[_IDX["l_st"]]
    fe = ca.vertcat(*[lsm.force_error(dz, qs[j]) for j in range(m)])
    forces = [lsm.spring_forces(dz, qs[j]) for j in range(m)]
    fp = ca.vertcat(*[f[0] for f in forces])
    fm = ca.vertcat(*[f[1] for f in forces])
    qk = ca.SX.sym("qk")
    kf = ca.Function("K", [qk, p], [ca.jacobian(lsm.force_error(dz, qk), qk)])
    K = ca.vertcat(*[kf(ws[j], p) for j in range(mw)])
    return ca.Function("lsm_samples", [qs, ws, p],
                       [fe, ca.jacobian(fe, l_st), fp, fm, K, ca.jacobian(K, l_st)],
                       ["q", "w", "p"], ["fe", "dfe", "fp", "fm", "K", "dK"])


@functools.lru_cache(maxsize=32)
def _mapped(m: int, mw: int, n: int) -> ca.Function:
    """The per-design function mapped over n designs, its body compiled to C (cached) where it can be."""
    from synth.jit import mapped

    return mapped(_sample_function(m, mw), n)


def _evaluate(q: np.ndarray, w: np.ndarray, p: np.ndarray) -> list:
    """The mapped function on n designs (columns of ``p``): its outputs as numpy arrays (through a
    CasADi FunctionBuffer: numpy memory in and out, no DM conversion)."""
    from synth.jit import call_buffered

    return call_buffered(_mapped(len(q), len(w), p.shape[1]), [q[:, None], w[:, None], p])


@dataclass(frozen=True)
class Band:
    """A resolved tolerance band: deviations (lower, upper) about the nominal, SI, and its source."""

    name: str
    nominal: float
    lower: float
    upper: float
    source: str

    def to_json(self) -> dict:
        return {"name": self.name, "nominal": self.nominal, "lower": self.lower, "upper": self.upper,
                "source": self.source}


@dataclass(frozen=True)
class ToleranceSpec:
    """What the analysis needs besides the design: limits of the spec and the settings.

    Attributes
    ----------
    bands : one :class:`Band` per toleranced parameter, in :data:`TOLERANCED` order
    shear_modulus : nominal G of the torsion bar, Pa
    rated_force, min_force, design_force : N;  reel_radius : m;  stroke, window : rad
    min_stiffness : N/rad;  allowable_shear_stress : Pa
    spring_max_load : F_max, N;  load_window : (low, high) fractions
    least_working_length : L_n of the spring, m
    max_force_error : acceptance limit, N, or None
    distribution, samples, seed
    """

    bands: tuple
    shear_modulus: float
    rated_force: float
    min_force: float
    design_force: float
    reel_radius: float
    stroke: float
    window: float
    min_stiffness: float
    allowable_shear_stress: float
    spring_max_load: float
    load_window: tuple
    least_working_length: float
    max_force_error: float | None = None
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0

    @property
    def lower(self) -> np.ndarray:
        return np.array([b.lower for b in self.bands])

    @property
    def upper(self) -> np.ndarray:
        return np.array([b.upper for b in self.bands])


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


def evaluate_deviations(design: Design, spec: ToleranceSpec, x: np.ndarray) -> dict:
    """Every metric of :data:`METRICS` for deviations ``x`` (9 x n, :data:`TOLERANCED` order), arrays of n."""
    x = np.atleast_2d(np.asarray(x, float))
    n = x.shape[1]
    dev = dict(zip(TOLERANCED, x))
    G = spec.shear_modulus + dev["G"]
    d = design.d + dev["d"]
    L = design.L_tor + dev["L_tor"]
    T = torsion_bar.rate_from_geometry(G, d, L)
    k = design.k + dev["k"]
    p = np.tile(np.asarray(design_vector(design), float).reshape(-1, 1), (1, n))
    for name, value in (("T_prime", T), ("k", k), ("l0", design.l0 + dev["l0"]), ("l_st", design.l_st + dev["l_st"]),
                        ("e", design.e + dev["e"]), ("r", design.r + dev["r"]), ("d", d), ("L_tor", L),
                        ("phi", design.phi + dev["phi"])):
        p[_IDX[name]] = value
    q = np.linspace(0.0, spec.stroke, STROKE_POINTS)
    w = np.linspace(0.0, spec.window, WINDOW_POINTS)
    fe, dfe, fp, fm, K, dK = _evaluate(q, w, p)
    R = design.R
    l_set = spec.bands[TOLERANCED.index("l_st")]
    # the paper's section 2.3.4: l_st to the least length meeting the stiffness bound (K is affine in l_st),
    # aimed above it by the setting tolerance; the setting error of this sample then applies
    target = p[_IDX["l_st"]] + np.max((spec.min_stiffness - K) / dK, axis=0)
    l_adj = target - l_set.lower + dev["l_st"]
    dl = l_adj - p[_IDX["l_st"]]
    fe_adj = fe + dfe * dl
    forces = np.concatenate([fp, fm])
    forces_adj = forces - k * dl
    l0 = p[_IDX["l0"]]
    q_st_rated = spec.rated_force * R / T
    out = {
        "max_force_error": np.max(np.abs(fe), axis=0),
        "stiffness_at_zero": K[0],
        "min_stiffness_window": np.min(K, axis=0),
        "force_setting_error": T * design.q_st / R - spec.rated_force,
        "spring_force_min": np.min(forces, axis=0),
        "spring_force_max": np.max(forces, axis=0),
        "spring_length_min": l0 - np.max(forces, axis=0) / k,
        "shear_stress": torsion_bar.shear_stress(torsion_bar.peak_torque(spec.design_force * R, T, spec.stroke), d),
        "T_prime": T,
        "max_force_error_adjusted": np.max(np.abs(fe_adj), axis=0),
        "stiffness_at_zero_adjusted": K[0] + dK[0] * dl,
        "spring_force_min_adjusted": np.min(forces_adj, axis=0),
        "spring_force_max_adjusted": np.max(forces_adj, axis=0),
        "spring_length_min_adjusted": l0 - np.max(forces_adj, axis=0) / k,
        "l_st_adjustment": l_adj - design.l_st,
        "q_st_adjustment": q_st_rated - design.q_st,
        "_min_stiffness_window_adjusted": np.min(K + dK * dl, axis=0),
    }
    return out


def in_spec(spec: ToleranceSpec, m: dict, adjusted: bool) -> np.ndarray:
    """Which samples meet the spec: stiffness bound, spring load window and least working length, bar
    stress, no torque reversal, and the force-error limit if any (as built: the force setting aside)."""
    suffix = "_adjusted" if adjusted else ""
    lo, hi = spec.load_window
    kmin = m["_min_stiffness_window_adjusted"] if adjusted else m["min_stiffness_window"]
    ok = (kmin >= spec.min_stiffness * (1 - 1e-9)) \
        & (m["spring_force_min" + suffix] >= lo * spec.spring_max_load) \
        & (m["spring_force_max" + suffix] <= hi * spec.spring_max_load) \
        & (m["spring_length_min" + suffix] >= spec.least_working_length) \
        & (m["shear_stress"] <= spec.allowable_shear_stress) \
        & (m["T_prime"] <= spec.min_force * spec.reel_radius / spec.stroke)
    if spec.max_force_error is not None:
        ok &= m["max_force_error" + suffix] <= spec.max_force_error
    return ok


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
    samples : the metric arrays (not serialised)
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

    def to_json(self) -> dict:
        s = self.spec
        return {
            "distribution": s.distribution, "samples": s.samples, "seed": s.seed,
            "common_mode": "all springs deviate together (conservative)",
            "stroke_points": STROKE_POINTS, "window_points": WINDOW_POINTS,
            "bands": [b.to_json() for b in s.bands],
            "acceptance": {"min_stiffness": s.min_stiffness, "max_force_error": s.max_force_error,
                           "spring_load_window": [s.load_window[0] * s.spring_max_load,
                                                  s.load_window[1] * s.spring_max_load],
                           "least_working_length": s.least_working_length,
                           "allowable_shear_stress": s.allowable_shear_stress},
            "yield_as_built": self.yield_as_built, "yield_adjusted": self.yield_adjusted,
            "metrics": {k: {"unit": METRICS[k][0], **v} for k, v in self.summary.items()},
            "shares": self.shares, "worst_case_bounds_samples": self.worst_case_bounds,
        }


def _summary(values: np.ndarray, nominal: float, worst: tuple) -> dict:
    p05, p50, p95 = np.percentile(values, [5, 50, 95])
    return {"nominal": float(nominal), "mean": float(np.mean(values)), "std": float(np.std(values)),
            "median": float(p50), "p05": float(p05), "p95": float(p95), "min": float(np.min(values)),
            "max": float(np.max(values)), "worst_low": _finite(worst[0]), "worst_high": _finite(worst[1])}


def _finite(x):
    return float(x) if x is not None and math.isfinite(x) else None


def worst_case(design: Design, spec: ToleranceSpec, names=None) -> dict:
    """Worst value of each metric over the box of the bands: (low, high, x_low, x_high).

    Only the side(s) that are worse (:data:`METRICS`) are searched; the other is NaN. The 2^9 corners
    first; then, from the worst corner, a bounded L-BFGS-B search with central differences (one
    batched evaluation per gradient).
    """
    from scipy.optimize import minimize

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
        res = [(math.nan, None), (math.nan, None)]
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
            r = minimize(fun, u0, jac=True, method="L-BFGS-B", bounds=[(0, 1) if f else (0, 0) for f in free],
                         options={"maxiter": 50})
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
    coefs, *_ = np.linalg.lstsq(A, np.column_stack([m[k] for k in metrics]), rcond=None)  # one fit, all metrics
    for j, metric in enumerate(metrics):
        y = m[metric]
        beta = coefs[:-1, j]
        var = float(np.var(y))
        explained = float(np.sum(beta**2))
        r2 = explained / var if var > 0 else 1.0
        total = explained if explained > 0 else 1.0
        shares = {n: {"variance_share": float(b * b / total), "swing": float(swings[metric].get(n, 0.0))}
                  for n, b in zip(names, beta)}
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
        s = {}
        for j, name in enumerate(who):
            s[name] = max(s.get(name, 0.0), abs(float(m[metric][j]) - nominal[metric]))
        out[metric] = s
    return out


def analyse(design: Design, spec: ToleranceSpec, worst: bool = True) -> ToleranceResult:
    """The Monte Carlo of ``spec.samples`` samples, its summary, the worst case and the shares."""
    x = sample_deviations(spec)
    m = evaluate_deviations(design, spec, x)
    nom = {k: float(v[0]) for k, v in evaluate_deviations(design, spec, np.zeros((len(spec.bands), 1))).items()}
    wc = worst_case(design, spec) if worst else {k: (math.nan, math.nan, None, None) for k in METRICS}
    summary = {k: _summary(m[k], nom[k], wc[k][:2]) for k in METRICS}
    bounds = {}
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
    return ToleranceResult(spec, nom, summary, shares, float(np.mean(in_spec(spec, m, False))),
                           float(np.mean(in_spec(spec, m, True))), bounds, m, x, wc)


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
    from synth.manufacture.stock import iso286_it
    from synth.model import spring as en13906

    out = {
        "G": (-0.02 * shear_modulus, 0.02 * shear_modulus, DEFAULT_SOURCES["G"]),
        "d": (-iso286_it(design.d, 9), 0.0, DEFAULT_SOURCES["d"]),
        "L_tor": (-iso286_it(design.L_tor, 13) / 2, iso286_it(design.L_tor, 13) / 2, DEFAULT_SOURCES["L_tor"]),
        "e": (-iso2768_fine(design.e), iso2768_fine(design.e), DEFAULT_SOURCES["e"]),
        "r": (-iso2768_fine(design.r), iso2768_fine(design.r), DEFAULT_SOURCES["r"]),
        "phi": ((-iso2768_fine(design.r) / design.r, iso2768_fine(design.r) / design.r, DEFAULT_SOURCES["phi"])
                if design.phi != 0 else (0.0, 0.0, "phi = 0 by construction (inner and outer hinge on one radius)")),
        "l_st": (-0.1e-3, 0.1e-3, DEFAULT_SOURCES["l_st"]),
    }
    d, D, n = spring.wire_diameter, spring.mean_diameter, spring.active_coils
    if spring.rate_tolerance is not None:
        t = spring.rate_tolerance * spring.rate
        out["k"] = (-t, t, f"catalogue rate tolerance +-{spring.rate_tolerance * 100:g} %")
    else:
        a_f = float(en13906.en15800_load_tolerance(spring_force, d, D, n, grade))
        t = a_f / spring_force * spring.rate
        out["k"] = (-t, t, f"EN 15800 grade {grade} load tolerance at the installed load, A_F = {a_f:.3g} N of "
                           f"{spring_force:.4g} N, read as a rate tolerance (check)")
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
    nominal = {"G": problem.torsion_bar.shear_modulus, "k": design.k, "l0": design.l0, "l_st": design.l_st,
               "d": design.d, "L_tor": design.L_tor, "e": design.e, "r": design.r, "phi": design.phi}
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


def spec_for(problem: Problem, design: Design, spring) -> ToleranceSpec:
    """The analysis spec of a buildable design and its spring, from the problem."""
    req = problem.requirements
    preload = design.k * (design.l0 - design.l_st)
    tol = problem.tolerances
    spec = ToleranceSpec(
        bands=resolve_bands(problem, design, spring, preload), shear_modulus=problem.torsion_bar.shear_modulus,
        rated_force=req.rated_force, min_force=req.min_force, design_force=req.design_force,
        reel_radius=problem.envelope.reel_radius, stroke=req.stroke,
        window=req.control_window, min_stiffness=req.min_stiffness,
        allowable_shear_stress=problem.torsion_bar.allowable_shear_stress, spring_max_load=spring.max_load,
        load_window=problem.springs.load_window, least_working_length=spring.least_working_length,
        max_force_error=tol.max_force_error if tol.max_force_error is not None else req.max_force_error,
        distribution=tol.distribution, samples=tol.samples, seed=tol.seed)
    return spec
