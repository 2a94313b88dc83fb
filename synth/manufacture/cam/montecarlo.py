"""The cam's tolerance analysis: a seeded Monte Carlo of built units (the bands of
:mod:`synth.manufacture.cam.tolerances`, the units of :mod:`synth.manufacture.cam.population`) and its yield.

**Tolerances** (:func:`analyse_tolerances`, the sheet's ``tolerance_analysis``). As built, adjusted (q_st for the
rated force, c0 for the sheet's K_ACFS(0) on the unit's own K, moved into the range that meets min_stiffness over
the window and the loop's window on K(0) aimed inside by the setting tolerance, as the springs' l_st;
:func:`adjusted_designs`) and relaxed (the follower springs' relaxation until the next re-adjustment). A unit is in
spec when every active requirement passes by its own test, those of :func:`set_aside` excepted; the verdict's yield
is the units in spec adjusted and relaxed, within the adjusters' range (:func:`adjuster_range`), against
``[tolerances] yield_min`` (:func:`synth.manufacture.sheet.export_verdict`, the springs' rule). Beside: the
metrics' 5-95 % bands, a first-order worst case (:func:`worst_case`), each band's variance share and the profile
study (:func:`profile_study`: the yield and the force error at finer form tolerances: what the cam must be ground
to).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from synth.manufacture import tolerances as tol
from synth.manufacture.cam.population import Population, built_designs, evaluate_units, sample_drawn
from synth.manufacture.cam.tolerances import (
    SCALARS,
    STROKE_POINTS,
    TOLERANCE_MODEL,
    WINDOW_POINTS,
    CamToleranceSpec,
    band_unit,
)
from synth.manufacture.sheet import criterion
from synth.manufacture.tolerances import _every as every_unit
from synth.manufacture.tolerances import _summary as summary_stats
from synth.manufacture.tolerances import failure_shares
from synth.model import cam as cam_model
from synth.model import mechanism
from synth.optimise import cam as cam_opt
from synth.report import fmt
from synth.requirements import population_passes

#: Shares of the form tolerance of the profile study (the yield and the force error at each), on the first samples.
STUDY_SCALES = (1.0, 0.3, 0.1, 0.03, 0.01, 0.0)
STUDY_SAMPLES = 2000
#: Share of the builds the stated adjuster ranges (the preload's shims, the pre-twist) cover, and the most of the
#: builds in spec over the life they may leave out (as the springs' :mod:`synth.manufacture.tolerances`).
ADJUSTER_COVERAGE = tol.ADJUSTER_COVERAGE
ADJUSTER_LOSS = tol.ADJUSTER_LOSS
#: Requirements no sample is accepted by, and why (as the springs' :func:`synth.manufacture.tolerances.set_aside`).
ASIDE = {
    "torsion_bar_length": "a bound on a toleranced dimension itself (L_tor): met by the nominal on the drawing",
    "spring_energy_cap": "an epsilon cap of [objective] that shapes the optimum (a point of the front), no "
    "requirement of the built mechanism",
    "cam_lift": "the parametrisation's (the base circle is the cam's least radius): a form error below it at the "
    "stroke's end moves the base circle, no requirement of the built cam",
}
AS_BUILT_ASIDE = {
    "required_force": "the force setting is made at installation (the worm gear, section 2.3.2); its as-built "
    "error is the metric force_setting_error",
}
#: Metrics of each sample: name, SI unit, the side that is worse, and the registry value behind it as (population,
#: requirement) ("max_force_error" as |worst|; None: computed otherwise, :func:`unit_metrics`); the ``_relaxed``
#: ones after the follower springs' relaxation (with a [duty] or [tolerances] relaxation).
METRIC_TABLE = (
    ("max_force_error", "N", "high", ("as_built", "max_force_error")),
    ("stiffness_at_zero", "N/rad", "both", ("as_built", "loop_stiffness_max")),
    ("force_setting_error", "N", "both", None),
    ("max_force_error_adjusted", "N", "high", ("adjusted", "max_force_error")),
    ("max_force_error_window_adjusted", "N", "high", ("adjusted", "max_force_error_window")),
    ("stiffness_at_zero_adjusted", "N/rad", "both", ("adjusted", "loop_stiffness_max")),
    ("min_stiffness_window_adjusted", "N/rad", "low", ("adjusted", "stability")),
    ("follower_force_min_adjusted", "N", "low", ("adjusted", "follower_load_min")),
    ("follower_force_max_adjusted", "N", "high", ("adjusted", "follower_load_max")),
    ("contact_stress_adjusted", "Pa", "high", ("adjusted", "contact_stress")),
    ("pressure_angle_adjusted", "rad", "high", ("adjusted", "pressure_angle")),
    ("T_prime", "N*m/rad", "both", None),
    ("preload_adjustment", "m", "both", None),
    ("q_st_adjustment", "rad", "both", None),
    ("max_force_error_relaxed", "N", "high", ("relaxed", "max_force_error")),
    ("stiffness_at_zero_relaxed", "N/rad", "both", ("relaxed", "loop_stiffness_max")),
)
#: The metrics with their SI unit and the side that is worse: as built and adjusted, and after the relaxation.
METRICS = {name: (unit, side) for name, unit, side, _ in METRIC_TABLE if not name.endswith("_relaxed")}
RELAXED_METRICS = {name: (unit, side) for name, unit, side, _ in METRIC_TABLE if name.endswith("_relaxed")}
#: The registry value behind a metric: metric -> (population, requirement).
MEASURED = {name: behind for name, _, _, behind in METRIC_TABLE if behind is not None}


def adjusted_designs(spec: CamToleranceSpec, P: np.ndarray, u: np.ndarray, built: Population) -> tuple:
    """The adjustment of the as-built units ``P`` (drawn deviations ``u``, their evaluation ``built``): q_st for the
    rated force and c0 for the design's K_ACFS(0) on each unit's own K (affine in c0), moved where needed into the
    range that meets the stability limit over the window and the loop's window on K(0), each aimed inside by the
    setting tolerance (half way where there is no room), then the unit's setting error (:data:`TOLERANCE_MODEL`).
    Returns the adjusted design matrix and K_ACFS(0) before and after (n,)."""
    K, dK = built.K, built.dK
    n = P.shape[1]
    at = {k: i for i, k in enumerate(spec.variables)}
    s = spec.band("preload_setting")
    setting = np.atleast_2d(np.asarray(u, float))[spec.form_points + SCALARS.index("preload_setting")]
    lower, upper = np.full(n, -math.inf), np.full(n, math.inf)

    def bound(slope, need):  # slope * shift >= need
        nonlocal lower, upper
        with np.errstate(divide="ignore", invalid="ignore"):
            b = need / slope
        lower = np.maximum(lower, np.where(slope > 0, b, -math.inf))
        upper = np.minimum(upper, np.where(slope < 0, b, math.inf))

    stability = spec.limit("stability")
    if stability is not None:  # K + dK shift + (the setting error's worst) >= the limit, at every window angle
        for j in range(K.shape[0]):
            bound(dK[j], stability - K[j] - np.minimum(dK[j] * s.lower, dK[j] * s.upper))
    low, high = spec.limit("loop_stiffness_min"), spec.limit("loop_stiffness_max")
    if low is not None:
        bound(dK[0], low - K[0] - np.minimum(dK[0] * s.lower, dK[0] * s.upper))
    if high is not None:
        bound(-dK[0], K[0] + np.maximum(dK[0] * s.lower, dK[0] * s.upper) - high)
    with np.errstate(divide="ignore", invalid="ignore"):
        aim = np.where(dK[0] != 0, (spec.target - K[0]) / np.where(dK[0] != 0, dK[0], 1.0), 0.0)
    shift = np.where(lower <= upper, np.clip(aim, lower, upper), 0.5 * (lower + upper))
    shift = np.where(np.isfinite(shift), shift, aim)
    c0 = P[at["follower_preload"]]
    final = c0 + shift + setting  # the aimed length, then this unit's setting error
    adjusted = P.copy()
    adjusted[at["follower_preload"]] = final
    force = spec.limit("required_force")
    if force is not None:
        adjusted[at["q_st"]] = force * float(spec.design.R) / P[at["T_prime"]]
    return adjusted, K[0], K[0] + dK[0] * (final - c0)


def relaxed_designs(spec: CamToleranceSpec, adjusted: np.ndarray) -> np.ndarray:
    """The adjusted units at the end of the follower springs' relaxation before a re-adjustment: c0 shorter by the
    loss of force / k (:attr:`synth.manufacture.relaxation.Relaxation.drift`, at every length)."""
    out = adjusted.copy()
    if spec.relaxation is not None and spec.relaxation.drift > 0:
        at = {k: i for i, k in enumerate(spec.variables)}
        out[at["follower_preload"]] -= spec.relaxation.drift / adjusted[at["follower_rate"]]
    return out


def set_aside(spec: CamToleranceSpec, adjusted: bool) -> dict:
    """The requirements the acceptance of a unit leaves aside, with the reason of each (:data:`ASIDE`; as built
    also :data:`AS_BUILT_ASIDE`)."""
    out = {k: v for k, v in ASIDE.items() if k in spec.registry}
    if not adjusted:
        out.update({k: v for k, v in AS_BUILT_ASIDE.items() if k in spec.registry})
    return out


def acceptance(spec: CamToleranceSpec, values: dict, adjusted: bool) -> dict:
    """{requirement: which units meet it (bool, (n,))}: every active requirement of the registry but those
    :func:`set_aside`, each by its own test (:meth:`~synth.requirements.Requirement.passes`)."""
    return population_passes(spec.problem, values, spec.registry, skip=set_aside(spec, adjusted))


@dataclass(frozen=True)
class Units:
    """One Monte Carlo (or one set of drawn deviations) through the three states of a unit: ``u`` the drawn
    deviations; ``built``, ``adjusted``, ``relaxed`` the design matrices; ``populations`` {state: Population};
    ``k0`` K_ACFS(0) before and after the adjustment; ``G`` each unit's shear modulus."""

    u: np.ndarray = field(repr=False)
    built: np.ndarray = field(repr=False)
    adjusted: np.ndarray = field(repr=False)
    relaxed: np.ndarray | None = field(repr=False)
    populations: dict = field(repr=False)
    k0: tuple = field(repr=False)
    G: np.ndarray = field(repr=False)


def run_units(spec: CamToleranceSpec, u: np.ndarray) -> Units:
    """The units of drawn deviations ``u``: as built, adjusted and (with a relaxation) relaxed, each evaluated."""
    P, G = built_designs(spec, u)
    built = evaluate_units(spec, P, G)
    adjusted, k0, k0_after = adjusted_designs(spec, P, u, built)
    drift = spec.relaxation is not None and spec.relaxation.drift > 0
    relaxed = relaxed_designs(spec, adjusted) if drift else None
    both = np.hstack([adjusted] + ([relaxed] if relaxed is not None else []))
    after = evaluate_units(spec, both, np.concatenate([G] * (2 if relaxed is not None else 1)))
    n = P.shape[1]

    def part(pop: Population, i: int) -> Population:
        cut = slice(i * n, (i + 1) * n)
        return Population(
            {k: v[cut] for k, v in pop.values.items()},
            pop.K[:, cut],
            pop.dK[:, cut],
            pop.force_error[:, cut],
            pop.follower_force[:, cut],
            pop.contact_stress[:, cut],
        )

    pops = {"as_built": built, "adjusted": part(after, 0)}
    if relaxed is not None:
        pops["relaxed"] = part(after, 1)
    return Units(np.asarray(u, float), P, adjusted, relaxed, pops, (k0, k0_after), G)


def unit_metrics(spec: CamToleranceSpec, units: Units) -> dict:
    """The metrics of :data:`METRICS` (and :data:`RELAXED_METRICS` with a relaxation) of every unit, arrays."""
    at = {k: i for i, k in enumerate(spec.variables)}
    out = {}
    for name in {**METRICS, **RELAXED_METRICS}:
        if name in MEASURED:
            pop, requirement = MEASURED[name]
            if pop not in units.populations:
                continue
            v = units.populations[pop].values[requirement]
            out[name] = np.abs(v) if requirement.startswith("max_force_error") else v
    rated = spec.limit("required_force")
    out["stiffness_at_zero"] = units.k0[0]
    out["stiffness_at_zero_adjusted"] = units.k0[1]
    out["force_setting_error"] = units.populations["as_built"].values["required_force"] - (rated or 0.0)
    out["T_prime"] = units.built[at["T_prime"]]
    out["preload_adjustment"] = units.adjusted[at["follower_preload"]] - float(spec.design.follower_preload)
    out["q_st_adjustment"] = units.adjusted[at["q_st"]] - float(spec.design.q_st)
    names = list(METRICS) + (list(RELAXED_METRICS) if units.relaxed is not None else [])
    return {k: out[k] for k in names}


def _curves(units: Units) -> dict:
    """The curves of the first-order worst case: name -> (state, curve, reduction to the metric)."""
    p = units.populations
    return {
        "max_force_error": p["as_built"].force_error,
        "stiffness_at_zero": p["as_built"].K[:1],
        "max_force_error_adjusted": p["adjusted"].force_error,
        "stiffness_at_zero_adjusted": p["adjusted"].K[:1],
        "min_stiffness_window_adjusted": p["adjusted"].K,
        "follower_force_min_adjusted": p["adjusted"].follower_force,
        "follower_force_max_adjusted": p["adjusted"].follower_force,
        "contact_stress_adjusted": p["adjusted"].contact_stress,
    }


def worst_case(spec: CamToleranceSpec) -> dict:
    """The first-order worst case of the metrics read from curves (:func:`_curves`), {metric: (low, high)} (NaN on
    the side that is not worse, and for the other metrics): at each angle the nominal plus every drawn band's
    one-at-a-time change at its worse end (the form error's control values each on its own), summed; then the
    metric's reduction over the angles. The bound of every unit within the bands where the unit's curves are linear
    in the deviations (the sheet states whether the samples lie within it)."""
    rows = len(spec.names)
    lo, hi = spec.lower, spec.upper
    cols = [np.zeros(rows)]
    for i in range(rows):
        for end in (lo[i], hi[i]):
            x = np.zeros(rows)
            x[i] = end
            cols.append(x)
    curves = _curves(run_units(spec, np.array(cols).T))
    out = {}
    for name, (_unit, side) in {**METRICS, **RELAXED_METRICS}.items():
        if name not in curves:
            out[name] = (math.nan, math.nan)
            continue
        c = curves[name]
        base = c[:, 0]
        dev = c[:, 1:].reshape(c.shape[0], rows, 2) - base[:, None, None]
        up = base + np.sum(np.maximum(dev.max(axis=2), 0.0), axis=1)
        down = base + np.sum(np.minimum(dev.min(axis=2), 0.0), axis=1)
        if name.startswith("max_force_error"):  # the largest |FE|: the signed bounds' larger size
            up = np.maximum(np.abs(up), np.abs(down))
        low = float(np.min(down)) if side in ("low", "both") else math.nan
        high = float(np.max(up)) if side in ("high", "both") else math.nan
        out[name] = (low, high)
    return out


def _shares(spec: CamToleranceSpec, u: np.ndarray, metrics: dict) -> dict:
    """Each drawn band's variance share of each metric by a linear regression on the standardised deviations (the
    form error's control values summed into ``profile_form``), with R^2."""
    free = spec.upper > spec.lower
    x = u[free]
    x = (x - x.mean(axis=1, keepdims=True)) / np.maximum(x.std(axis=1, keepdims=True), 1e-300)
    A = np.vstack([x, np.ones(x.shape[1])]).T
    names = [("profile_form" if n.startswith("form_") else n) for n, f in zip(spec.names, free) if f]
    Y = np.column_stack([metrics[k] for k in metrics])
    try:  # the normal equations of standardised regressors, summed by einsum (as the springs' analysis)
        coefs = np.linalg.solve(np.einsum("si,sj->ij", A, A), np.einsum("si,sk->ik", A, Y))
    except np.linalg.LinAlgError:
        coefs = np.linalg.lstsq(A, Y, rcond=None)[0]
    out = {}
    for j, metric in enumerate(metrics):
        beta = coefs[:-1, j]
        var = float(np.var(metrics[metric]))
        explained = float(np.sum(beta**2))
        by: dict = {n: 0.0 for n in ("profile_form", *SCALARS)}
        for n, b in zip(names, beta):
            by[n] += float(b * b / explained) if explained > 0 else 0.0
        out[metric] = {"r2": float(min(explained / var, 1.0)) if var > 0 else 1.0, "variance_share": by}
    return out


@dataclass(frozen=True)
class CamToleranceResult:
    """The cam's tolerance analysis (SI), as :class:`synth.manufacture.tolerances.ToleranceResult` gives the
    springs' LSM's: the metrics' summary, the yields, the failure shares, the worst case, the shares, and beside
    them the relaxation, the adjuster ranges and the profile study.

    Attributes
    ----------
    spec : what was analysed;  units : the samples' units (:class:`Units`);  samples : the metric arrays
    nominal : the metrics of the undeviated unit on the same angles
    summary : metric -> {nominal, mean, std, median, p05, p95, min, max, worst_low, worst_high}
    yield_as_built, yield_adjusted, yield_life : shares of the samples in spec (life: adjusted and relaxed)
    failures : {population: {requirement: share failing}}, the worst first;  passes : {population: {requirement:
        bool per sample}}
    worst_case_bounds : metric -> every sample within the first-order worst case (None: none searched)
    shares : :func:`_shares`;  life : {"adjuster_range": ..}: the preload's and the pre-twist's range (no gate)
    study : the profile study (yields and the force error at shares of the form tolerance)
    nominal_failing : {population: the requirements the undeviated unit fails} (after the relaxation, the
        relaxation alone)
    """

    spec: CamToleranceSpec
    units: Units = field(repr=False)
    samples: dict = field(repr=False)
    nominal: dict
    summary: dict
    yield_as_built: float
    yield_adjusted: float
    yield_life: float
    failures: dict
    passes: dict = field(repr=False)
    worst_case_bounds: dict = field(default_factory=dict)
    shares: dict = field(default_factory=dict)
    life: dict = field(default_factory=dict)
    study: tuple = ()
    nominal_failing: dict = field(default_factory=dict)

    def unit(self, i: int, state: str = "adjusted") -> cam_model.CamDesign:
        """Sample ``i``'s unit as a design (its deviations applied; ``state`` "as_built", "adjusted" or
        "relaxed")."""
        matrix = {"as_built": self.units.built, "adjusted": self.units.adjusted, "relaxed": self.units.relaxed}[state]
        if matrix is None:
            raise ValueError(f"no {state} units (no relaxation)")
        values = matrix[:, i]
        return cam_opt.design_of(
            self.spec.problem.replace(cam=dataclasses.replace(self.spec.problem.cam, profile_points=self.spec.knots)),
            self.spec.variables,
            [float(v) for v in values],
        )

    def worst_failure(self, population: str = "adjusted") -> tuple[str, float] | None:
        """(requirement, share failing) of the most failed requirement, or None."""
        return tol.worst_failure(self.failures, population)

    def to_json(self) -> dict:
        s = self.spec
        tested = list(dict.fromkeys(n for pop in self.passes.values() for n in pop))
        return {
            "model": TOLERANCE_MODEL,
            "distribution": s.distribution,
            "samples": s.samples,
            "seed": s.seed,
            "stroke_points": STROKE_POINTS,
            "window_points": WINDOW_POINTS,
            "form_points": s.form_points,
            "bands": [dict(b.to_json(), unit=band_unit(b.name)) for b in (s.form, *s.bands)],
            "acceptance": {
                "rule": "a unit is in spec when every active requirement of the registry passes for it (its own "
                "test, as the sheet's checks), those set aside excepted; the yield of the verdict: in spec adjusted "
                "and, with a relaxation, still after it",
                "requirements": [
                    {
                        "name": n,
                        "sense": s.registry[n].sense,
                        "limit": s.limit(n),
                        "unit": s.registry[n].unit,
                        "where": s.registry[n].where,
                        **{pop: n in self.passes[pop] for pop in self.passes},
                    }
                    for n in tested
                ],
                "set_aside": {"as_built": set_aside(s, False), "adjusted": set_aside(s, True)},
                "max_force_error": s.limit("max_force_error"),
            },
            "yield_as_built": self.yield_as_built,
            "yield_adjusted": self.yield_adjusted,
            "yield_life": self.yield_life,
            "yield_min": s.yield_min,
            "failure_shares": {
                pop: [{"name": k, "share": v} for k, v in shares.items()] for pop, shares in self.failures.items()
            },
            "metrics": {k: {"unit": {**METRICS, **RELAXED_METRICS}[k][0], **v} for k, v in self.summary.items()},
            "worst_case": "first order: at each angle the nominal plus every band's one-at-a-time change at its worse "
            "end, summed (the form error's control values each on its own); for the metrics read from curves",
            "worst_case_bounds_samples": self.worst_case_bounds,
            "shares": self.shares,
            "relaxation": None if s.relaxation is None else s.relaxation.to_json(),
            **self.life,
            "profile_study": list(self.study),
            "nominal_failing": {k: list(v) for k, v in self.nominal_failing.items()},
        }


def adjuster_range(spec: CamToleranceSpec, units: Units, over_life) -> dict:
    """The preload's (the follower springs' installed length: c0, its shims) and the pre-twist's range that cover
    :data:`ADJUSTER_COVERAGE` of the builds, and the yield with them, SI (as the springs' l_st and q_st,
    :func:`synth.manufacture.tolerances.adjuster_range`): c0 each build's adjusted one and, where ``[duty]
    readjust_interval`` re-adjusts it, the one that makes up the relaxation of the life (c0 longer by the loss /
    k); q_st the pre-twists of min_force .. design_force for the build's T'. The range is widened until it covers
    the share stated and loses at most 0.1 % of the builds in spec over the life; a build outside it counts as
    failed in the yield with it."""
    at = {k: i for i, k in enumerate(spec.variables)}
    first = units.adjusted[at["follower_preload"]]
    rel = spec.relaxation
    readjusted = rel is not None and rel.readjusted and rel.drift_life > 0
    last = first + rel.drift_life / units.adjusted[at["follower_rate"]] if readjusted and rel is not None else first
    c_lo, c_hi = np.minimum(first, last), np.maximum(first, last)
    req = spec.problem.requirements
    bar = spec.design.replace(T_prime=units.built[at["T_prime"]])  # each build's T' (R is the design's)
    q_lo, q_hi = (mechanism.pretwist_for_force(bar, f) for f in (req.min_force, req.design_force))
    (lengths, twists), inside = tol.covering_ranges([(c_lo, c_hi), (q_lo, q_hi)], over_life)
    return {
        "adjuster_range": {
            "follower_preload": list(lengths),
            "follower_preload_nominal": float(spec.design.follower_preload),
            "q_st": list(twists),
            "q_st_nominal": float(spec.design.q_st),
            **tol.coverage_keys(inside, over_life, readjusted),
            "rule": "follower_preload: the adjusted preload c0 of each build (its installed length at q = 0 is the "
            "spring's free length less c0 and the crest's lift: the shims to provide) and, with re-adjustments, the "
            "one that makes up the relaxation of the life; q_st: the pre-twists of min_force .. design_force for "
            "each build's T'; the range covers the share stated; a build outside it counts as failed in the yield",
        }
    }


def _yields(spec: CamToleranceSpec, units: Units) -> tuple:
    """({population: {requirement: passes}}, yield as built, adjusted, over the life (adjusted and relaxed), the
    units in spec over the life)."""
    n = units.u.shape[1]
    passes = {
        "as_built": acceptance(spec, units.populations["as_built"].values, False),
        "adjusted": acceptance(spec, units.populations["adjusted"].values, True),
    }
    life = every_unit(passes["adjusted"], n)
    if "relaxed" in units.populations:
        passes["relaxed"] = acceptance(spec, units.populations["relaxed"].values, True)
        life = life & every_unit(passes["relaxed"], n)
    return (
        passes,
        float(np.mean(every_unit(passes["as_built"], n))),
        float(np.mean(every_unit(passes["adjusted"], n))),
        float(np.mean(life)),
        life,
    )


def profile_study(spec: CamToleranceSpec, u: np.ndarray) -> tuple:
    """The yields and the force error's band at shares of the form tolerance (:data:`STUDY_SCALES`), the other bands
    as drawn, on the first :data:`STUDY_SAMPLES` samples: what the cam must be ground to."""
    u = u[:, :STUDY_SAMPLES]
    out = []
    for share in STUDY_SCALES:
        scale = np.ones(len(spec.names))
        scale[: spec.form_points] = share
        units = run_units(spec, u * scale[:, None])
        passes, _, y_adj, y_life, _ = _yields(spec, units)
        m = unit_metrics(spec, units)
        p05, p95 = np.percentile(m["max_force_error_adjusted"], [5, 95])
        k05, k95 = np.percentile(m["stiffness_at_zero_adjusted"], [5, 95])
        shares = failure_shares(passes["adjusted"])
        out.append(
            {
                "form_tolerance": share * spec.form.upper,
                "samples": int(u.shape[1]),
                "yield_adjusted": y_adj,
                "yield_life": y_life,
                "max_force_error_adjusted_p05": float(p05),
                "max_force_error_adjusted_p95": float(p95),
                "stiffness_at_zero_adjusted_p05": float(k05),
                "stiffness_at_zero_adjusted_p95": float(k95),
                "most_failed": next(iter(shares), None) if any(v > 0 for v in shares.values()) else None,
            }
        )
    return tuple(out)


def analyse_tolerances(spec: CamToleranceSpec, worst: bool = True, study: bool = True) -> CamToleranceResult:
    """The Monte Carlo of ``spec.samples`` built units (seeded), its summary against the nominal on the same angles,
    the yields, the failure shares, the first-order worst case, the shares, the adjuster ranges and the profile
    study (module docstring)."""
    u = sample_drawn(spec)
    units = run_units(spec, u)
    m = unit_metrics(spec, units)
    nominal_units = run_units(spec, np.zeros((len(spec.names), 1)))
    nominal = {k: float(v[0]) for k, v in unit_metrics(spec, nominal_units).items()}
    wc = worst_case(spec) if worst else {}
    summary: dict = {}
    bounds: dict[str, bool | None] = {}  # None: no worst case of the metric
    for k, v in m.items():
        lo, hi = wc.get(k, (math.nan, math.nan))
        summary[k] = summary_stats(v, nominal[k], (lo, hi))
        if not worst or (math.isnan(lo) and math.isnan(hi)):
            bounds[k] = None
            continue
        scale = max(abs(x) for x in (lo, hi, 1e-12) if math.isfinite(x))
        ok_lo = math.isnan(lo) or float(np.min(v)) >= lo - 1e-9 * scale
        ok_hi = math.isnan(hi) or float(np.max(v)) <= hi + 1e-9 * scale
        bounds[k] = bool(ok_lo and ok_hi)
    passes, y_built, y_adjusted, y_life, over_life = _yields(spec, units)
    return CamToleranceResult(
        spec,
        units,
        m,
        nominal,
        summary,
        y_built,
        y_adjusted,
        y_life,
        {pop: failure_shares(ok) for pop, ok in passes.items()},
        passes,
        bounds,
        _shares(spec, u, m),
        adjuster_range(spec, units, over_life),
        profile_study(spec, u) if study else (),
        {pop: tuple(k for k, ok in p.items() if not ok[0]) for pop, p in _yields(spec, nominal_units)[0].items()},
    )


def tolerance_notes(result: CamToleranceResult) -> list:
    """What the sheet's notes say of the tolerance analysis: the yield's most failed requirement, and how much of
    the built force error and K_ACFS(0) the form tolerance makes (its variance share)."""
    out = []
    worst = result.worst_failure("adjusted")
    if worst is not None:
        out.append(
            f"tolerances: {worst[1]:.1%} of the adjusted units fail {criterion(worst[0])}; the profile study "
            "(tolerance_analysis.profile_study) gives the yield and the force error at finer form tolerances"
        )
    bar = result.failures.get("adjusted", {}).get("shear_stress", 0.0)
    if bar > 0.1 and result.spec.band("d").upper <= 0:
        out.append(
            f"{bar:.0%} of the units' bars are above tau_P: the design's bar is at its allowable stress and h9 puts "
            "every bar at or below the nominal d; grind it with its band above the nominal ([tolerances] d = "
            '["0 mm", "<IT9>"]) or choose a d with margin (T\' moves: the preload\'s adjustment restores K_ACFS(0))'
        )
    relaxed = result.nominal_failing.get("relaxed")
    if relaxed and result.spec.relaxation is not None:
        r = result.spec.relaxation
        out.append(
            f"the follower springs relax by {r.interval:.1%} of F_max ({fmt(r.drift, 'N')}) before a re-adjustment: "
            f"the nominal unit then fails {', '.join(relaxed)} (K_ACFS(0) moves with c0 by N k_f s''(0) / R); "
            "re-adjust the preload within the life ([duty] readjust_interval) or pre-set the springs"
        )
    for metric in ("max_force_error_adjusted", "stiffness_at_zero"):
        share = result.shares.get(metric, {}).get("variance_share", {}).get("profile_form")
        if share is not None and share > 0.5:
            out.append(
                f"the profile's form error makes {share:.0%} of the variance of {metric}: K_ACFS = [T' + N k_f (s'^2 "
                "+ x s'')] / R weighs the lift's curvature error by the follower's whole compression x"
            )
    return out
