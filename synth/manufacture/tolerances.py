"""Tolerance analysis of a buildable LSM: Monte Carlo, worst case, shares, the paper's adjustment, the life.

What is drawn is what the standards and the drawing allow (:func:`sample_drawn`), mapped to the deviations of
the design parameters (G, k, l0, l_st, d, L_tor, e, r, phi; :func:`design_deviations`):

- the spring as EN 15800 specifies it (:class:`SpringSpecification`): the force at the installed length
  L1 = l_st, F1 = k (l0 - L1) +- A_F (EN 15800's formula for the grade), and the rate within the drawing's
  measured rate tolerance (EN 15800 has none); the free length is a reference dimension, implied per sample,
  l0 = L1 + F1 / k, not drawn. An ``l0`` band of ``[tolerances]``, or a stock spring, is specified by its free
  length instead (L0 and the rate independent, as its catalogue states them);
- the bar's diameter in its h9 band, one-sided (d - IT9 .. d: the mean below the nominal), its length js13,
  the shear modulus of its material (+-2 % by default);
- every hinge hole's angular position, independently (:class:`HingeTolerance`): each spring's offset error is
  the difference of its inner and outer hole's; the force law sees each half's mean, its symmetric part as a
  deviation of phi (the common rotation of all inner hinges against the outer ones is taken out by the zero of
  q set at the springs' neutral position at assembly);
- all springs of a unit deviate together (one lot: conservative, the force law sees the mean of the springs),
  as do the hinge radii e and r (the hole circles) and the installed length's setting error.

The samples are populations of designs, evaluated by the requirement registry itself
(:func:`synth.requirements.evaluate_population`: one CasADi function per domain mapped over the
samples and the angles, 0..q_H and 0..control window, which by symmetry cover the whole stroke):

- as built: each sample's design, with its own G in the context;
- adjusted as in the paper's section 2.3.4: q_st is reset for the force the ``required_force``
  requirement asks (F_st = T' q_st / R, the worm gear; it moves the force curve and nothing else),
  and l_st is reset for the design's own K_ACFS(0) (the stiffness the sheet gives the workshop), raised
  where needed to the least length that gives K_ACFS at the ``stability`` limit over the window, aimed
  above it by the setting tolerance of l_st so that the setting error cannot undo it (K_ACFS is affine
  in l_st: delta_i = l0 - l_st + l(phi) - l_i(q), so one evaluation of K and dK/dl_st gives that length
  exactly). For a design at the stability limit (liu2018) the two agree;
- relaxed (with a ``[duty]`` or ``[tolerances] relaxation``): the adjusted designs after the springs' relaxation
  until the next re-adjustment (:mod:`synth.manufacture.relaxation`, a loss of spring force at every length).
  A sample is in spec over the life when it is adjusted and relaxed (every metric is affine or convex in l0,
  so the two ends of the drift bound it in between).

A sample is in spec when every active requirement of the registry passes for it (coil bind,
``least_working_length``, and K_ACFS(0) > 0, ``positive_stiffness``, among them: the export registry
:func:`~synth.manufacture.springs.export_registry` adds both), by the requirement's own test
(:meth:`synth.requirements.Requirement.passes`, the rule of ``Check.passed``); the requirements set
aside are :func:`set_aside` (with the reason of each). The metrics (the statistics of the sheet) are
the registry's values of the samples where a requirement measures them.

The worst case is searched over the box of the drawn bands: all corners, then a bounded local search
(L-BFGS-B) from the worst corner of each metric. Shares: the variance share of each drawn tolerance by
a linear regression of the metric on the deviations (with R^2), and its one-at-a-time swing. Beside: the
adjuster range that covers 99 % of the builds over the life (:func:`adjuster_range`) and the yields of the
assembly options (:data:`ASSEMBLY_OPTIONS`).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from synth.jit import call_buffered, mapped
from synth.manufacture import relaxation as relax
from synth.manufacture.springs import export_registry, service, springs_with
from synth.manufacture.stock import iso286_it
from synth.model import lsm, torsion_bar
from synth.model import spring as en13906
from synth.model.design import (
    DESIGN_VECTOR_FIELDS,
    GROUP_FIELDS,
    Design,
    design_from_vector,
    design_values,
    split_parameter,
    vector_size,
)
from synth.problem.types import TOLERANCED, Problem, ToleranceBand
from synth.requirements import Context, Registry, evaluate_population, population_passes

#: Angles of the analysis: stroke points over 0..q_H and window points over 0..control window.
STROKE_POINTS = 31
WINDOW_POINTS = 11
_IDX = {name: i for i, name in enumerate(DESIGN_VECTOR_FIELDS)}
_TOL = {name: i for i, name in enumerate(TOLERANCED)}
#: The toleranced quantities that are one value of the whole mechanism (the torsion bar's); the rest are each spring
#: group's own (issue 21).
SHARED_TOLERANCED = ("G", "d", "L_tor")


def parameter_names(n_groups: int = 1) -> tuple:
    """The design parameters of the deviations, in order: :data:`TOLERANCED` for one spring group; with more, each
    group's own in its place as ``<name>_<group>`` (``k_1``, ``k_2``, ..; G, d and L_tor once)."""
    if n_groups == 1:
        return TOLERANCED
    return tuple(
        n
        for name in TOLERANCED
        for n in ((name,) if name in SHARED_TOLERANCED else (f"{name}_{g}" for g in range(1, n_groups + 1)))
    )


def group_name(name: str, group: int, n_groups: int) -> str:
    """The name of a band, metric or requirement ``name`` of spring group ``group`` (1-based) in an analysis of
    ``n_groups`` groups: ``name`` for one group or a quantity of the whole mechanism, else ``name_<group>``."""
    return name if n_groups == 1 or name in SHARED_TOLERANCED else f"{name}_{group}"


def _row(name: str) -> int:
    """The design-vector row of a design parameter of :func:`parameter_names` (``k_2``: group 2's k)."""
    base, group = split_parameter(name)
    if group is None or group == 1 or base in SHARED_TOLERANCED:
        return _IDX[base]
    return len(DESIGN_VECTOR_FIELDS) + (group - 2) * len(GROUP_FIELDS) + GROUP_FIELDS.index(base)


def _nominal(design: Design, name: str):
    """The design's value of a design parameter of :func:`parameter_names`."""
    base, group = split_parameter(name)
    if group is None or base in SHARED_TOLERANCED:
        return getattr(design, base)
    return getattr(design.groups[group - 1], base)


def _groups_of(p: np.ndarray) -> int:
    """The spring groups of the designs of a design matrix."""
    return 1 + (p.shape[0] - len(DESIGN_VECTOR_FIELDS)) // len(GROUP_FIELDS)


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

#: The metrics of each spring group's springs, named ``<metric>_<group>`` with more than one group.
GROUP_METRICS = (
    "spring_force_min",
    "spring_force_max",
    "spring_length_min",
    "spring_force_min_adjusted",
    "spring_force_max_adjusted",
    "spring_length_min_adjusted",
    "l_st_adjustment",
)


def metrics_of(n_groups: int = 1) -> dict:
    """:data:`METRICS` of an analysis of ``n_groups`` spring groups (:data:`GROUP_METRICS` per group)."""
    if n_groups == 1:
        return METRICS
    out = {}
    for name, v in METRICS.items():
        for g in range(1, n_groups + 1) if name in GROUP_METRICS else (1,):
            out[f"{name}_{g}" if name in GROUP_METRICS else name] = v
    return out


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


def _measured(n_groups: int = 1) -> dict:
    """:data:`_MEASURED` of ``n_groups`` spring groups: each group's spring metrics of its own requirements
    (``spring_force_min_2``: ``spring_load_min_2``, :func:`synth.manufacture.springs.export_registry`)."""
    if n_groups == 1:
        return _MEASURED
    out: dict = {}
    for (built, adjusted), requirement in _MEASURED.items():
        for g in range(1, n_groups + 1) if built in GROUP_METRICS else (1,):
            if built in GROUP_METRICS:
                out[(f"{built}_{g}", adjusted and f"{adjusted}_{g}")] = f"{requirement}_{g}"
            else:
                out[(built, adjusted)] = requirement
    return out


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
def _stiffness_function(mw: int, n_groups: int = 1) -> ca.Function:
    """Per design: K_ACFS (:func:`synth.model.lsm.stiffness`) at mw window angles and its d/dl_st (with more spring
    groups: the derivative in a common change of every group's l_st, the one adjustment)."""
    if n_groups > 1:
        p = ca.SX.sym("p", vector_size(n_groups))
        ws = ca.SX.sym("w", mw)
        K = ca.vertcat(*[lsm.stiffness(design_from_vector(p, n_groups), ws[j]) for j in range(mw)])
        rows = [_row(f"l_st_{g}") for g in range(1, n_groups + 1)]
        dK = sum((ca.jacobian(K, p[r]) for r in rows[1:]), ca.jacobian(K, p[rows[0]]))
        return ca.Function(f"lsm_stiffness_samples_{n_groups}", [ws, p], [K, dK], ["w", "p"], ["K", "dK"])
    p = ca.SX.sym("p", len(DESIGN_VECTOR_FIELDS))
    ws = ca.SX.sym("w", mw)
    dz = design_from_vector(p)
    K = ca.vertcat(*[lsm.stiffness(dz, ws[j]) for j in range(mw)])
    return ca.Function("lsm_stiffness_samples", [ws, p], [K, ca.jacobian(K, p[_IDX["l_st"]])], ["w", "p"], ["K", "dK"])


@functools.lru_cache(maxsize=32)
def _mapped(mw: int, n: int, n_groups: int = 1) -> ca.Function:
    """The per-design function mapped over n designs, its body compiled to C (cached) where it can be."""

    return mapped(_stiffness_function(mw, n_groups), n)


def stiffness_and_slope(w: np.ndarray, p: np.ndarray) -> list:
    """K_ACFS at the angles ``w`` and its derivative in l_st, (mw x n) each, of the designs (columns of a
    design matrix ``p``), through a CasADi FunctionBuffer: K is affine in l_st (Eq. 24), so the two give the
    l_st of any stiffness exactly."""

    w = np.asarray(w, float)
    n_groups = _groups_of(p)
    if n_groups > 1:
        return call_buffered(_mapped(len(w), p.shape[1], n_groups), [w[:, None], p])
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


def band_limits(bands) -> tuple:
    """(lower, upper): the deviations of ``bands`` (:class:`Band`) as arrays in their order, SI."""
    return np.array([b.lower for b in bands]), np.array([b.upper for b in bands])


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
    drawn : the drawn bands (:func:`sample_drawn`), one per drawn quantity; empty: the design bands themselves
    spring : how the spring is specified (:class:`SpringSpecification`), None: by the bands alone
    hinges : the hinge holes' angular tolerances (:class:`HingeTolerance`), None: phi drawn as one band
    relaxation : the springs' relaxation over the duty (:class:`synth.manufacture.relaxation.Relaxation`), or None
    assembly : the assembly the yields are of (:data:`ASSEMBLY_OPTIONS`)
    n_groups : the spring groups of the design (issue 21): with more than one, the bands, the drawn quantities and
        the metrics of each group's springs are named ``<name>_<group>`` (:func:`parameter_names`,
        :func:`metrics_of`), and ``spring``, ``hinges`` and ``relaxation`` are the first group's;
    springs, group_hinges, relaxations : with more groups, each group's specification, hinge holes and relaxation
        (empty for one group: :attr:`spring_specifications` .. give them either way)
    """

    bands: tuple
    problem: Problem
    registry: Registry
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0
    drawn: tuple = ()
    spring: SpringSpecification | None = None
    hinges: HingeTolerance | None = None
    relaxation: relax.Relaxation | None = None
    assembly: str = "default"
    n_groups: int = 1
    springs: tuple = ()
    group_hinges: tuple = ()
    relaxations: tuple = ()

    @property
    def parameters(self) -> tuple:
        """The names of the design bands, in order (:func:`parameter_names`)."""
        return parameter_names(self.n_groups)

    @property
    def metrics(self) -> dict:
        """The metrics of each sample, with their SI unit and worse side (:func:`metrics_of`)."""
        return metrics_of(self.n_groups)

    @property
    def spring_specifications(self) -> tuple:
        """Each spring group's :class:`SpringSpecification` (or None)."""
        return self.springs or (self.spring,)

    @property
    def hinge_tolerances(self) -> tuple:
        """Each spring group's :class:`HingeTolerance` (or None)."""
        return self.group_hinges or (self.hinges,)

    @property
    def group_relaxations(self) -> tuple:
        """Each spring group's springs' relaxation (or None)."""
        return self.relaxations or (self.relaxation,)

    def band(self, name: str) -> Band:
        """The design band of a parameter of :attr:`parameters`."""
        return self.bands[self.parameters.index(name)]

    @property
    def lower(self) -> np.ndarray:
        """Lower deviations of the design bands (:data:`TOLERANCED` order; l0 and phi as implied)."""
        return band_limits(self.bands)[0]

    @property
    def upper(self) -> np.ndarray:
        return band_limits(self.bands)[1]

    @property
    def draws(self) -> tuple:
        """The drawn bands (the design bands where nothing else is drawn)."""
        return self.drawn or self.bands

    @property
    def drawn_names(self) -> tuple:
        return tuple(b.name for b in self.draws)

    @property
    def drawn_lower(self) -> np.ndarray:
        return band_limits(self.draws)[0]

    @property
    def drawn_upper(self) -> np.ndarray:
        return band_limits(self.draws)[1]

    def problem_bands(self) -> dict:
        """The drawn bands as ``[tolerances]`` keys, {name: [lower, upper]} SI, that give this analysis again: the
        implied ones (l0 of a spring specified by its force at a length, phi of the hinge positions) left out, the
        hinge holes' band where the problem gave it."""
        if self.n_groups > 1:  # the bar's: each group's bands are its spring's and hinges' own ([tolerances] has one)
            return {b.name: [b.lower, b.upper] for b in self.draws if b.name in SHARED_TOLERANCED}
        out = {b.name: [b.lower, b.upper] for b in self.draws if b.name != "hinge_position"}
        if self.hinges is not None and self.hinges.given:
            out["hinge_position"] = list(self.hinges.inner)
        return out

    @property
    def setting(self) -> float:
        """The share of one adjuster's setting error in the installed length the force law sees (1: one adjuster
        for all springs; 1/2: one per half, the second trimming what the first left, on half the springs)."""
        return ASSEMBLY_OPTIONS[self.assembly]["setting"]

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
        used |= set(_measured(self.n_groups).values()) | {"required_force", "stability"}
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


def _unit_draws(rng, shape, distribution: str) -> np.ndarray:
    """Draws in [-1, 1]: "normal" z / 3 of a standard normal truncated at 3 (redrawn), "uniform" uniform."""
    if distribution == "uniform":
        return 2.0 * rng.random(shape) - 1.0
    z = rng.standard_normal(shape)
    bad = np.abs(z) > 3
    while bad.any():
        z[bad] = rng.standard_normal(int(bad.sum()))
        bad = np.abs(z) > 3
    return z / 3


def sample_drawn(spec: ToleranceSpec, n: int | None = None, seed: int | None = None) -> np.ndarray:
    """The drawn deviations, shape (len(spec.draws), n), within the drawn bands (:attr:`ToleranceSpec.draws`).

    "normal": centred in the band with sigma = half band / 3, truncated at the band (redrawn), so a one-sided
    band (the bar's h9) is drawn about its middle, below the nominal; "uniform": uniform in the band. The
    ``hinge_position`` row is no draw of its own: each of the 2 n_springs hinge holes is drawn in its band
    (:class:`HingeTolerance`), and the row is the halves' mean offset error, (mean_A - mean_B) / 2, of the
    springs' offset errors (inner hole minus outer hole). Reproducible by ``seed``.
    """
    n = spec.samples if n is None else n
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    lo, hi = spec.drawn_lower[:, None], spec.drawn_upper[:, None]
    u = 0.5 * (lo + hi) + 0.5 * (hi - lo) * _unit_draws(rng, (len(spec.draws), n), spec.distribution)
    for g, hinges in enumerate(spec.hinge_tolerances, start=1):
        name = group_name("hinge_position", g, spec.n_groups)
        if hinges is not None and name in spec.drawn_names:
            u[spec.drawn_names.index(name)] = hinges.draw(rng, n, spec.distribution)
    return u


def design_deviations(spec: ToleranceSpec, u: np.ndarray) -> np.ndarray:
    """The deviations of the design parameters (9 x n, :data:`TOLERANCED` order) of drawn deviations ``u``.

    A spring specified by its force at a length: l0 = L1 + (F1 + dF) / (k + dk), the reference dimension the
    drawn force and rate imply (EN 15800); the hinge positions: phi's deviation is the halves' mean offset error.
    The other drawn quantities are design parameters themselves.
    """
    u = np.atleast_2d(np.asarray(u, float))
    drawn = dict(zip(spec.drawn_names, u, strict=True))
    if spec.n_groups > 1:
        return _group_deviations(spec, drawn, u.shape[1])
    x = np.zeros((len(TOLERANCED), u.shape[1]))
    for i, name in enumerate(TOLERANCED):
        if name in drawn:
            x[i] = drawn[name]
    if "preload" in drawn:
        s = spec.spring
        assert s is not None  # a preload is drawn only for a spring specified by its force at a length
        k = spec.bands[_TOL["k"]].nominal
        x[_TOL["l0"]] = s.test_length + (s.force + drawn["preload"]) / (k + drawn["k"]) - spec.bands[_TOL["l0"]].nominal
    if "hinge_position" in drawn:
        x[_TOL["phi"]] = drawn["hinge_position"]
    return x


def _group_deviations(spec: ToleranceSpec, drawn: dict, n: int) -> np.ndarray:
    """:func:`design_deviations` of a design of more than one spring group: each group's implied l0 and phi from
    its own drawn force, rate and hinge holes."""
    names = spec.parameters
    x = np.zeros((len(names), n))
    for i, name in enumerate(names):
        if name in drawn:
            x[i] = drawn[name]
    for g, s in enumerate(spec.spring_specifications, start=1):
        k, l0, preload = (f"{name}_{g}" for name in ("k", "l0", "preload"))
        if preload in drawn:
            assert s is not None  # a preload is drawn only for a spring specified by its force at a length
            x[names.index(l0)] = (
                s.test_length + (s.force + drawn[preload]) / (spec.band(k).nominal + drawn[k]) - spec.band(l0).nominal
            )
        if f"hinge_position_{g}" in drawn:
            x[names.index(f"phi_{g}")] = drawn[f"hinge_position_{g}"]
    return x


def sample_deviations(spec: ToleranceSpec, n: int | None = None, seed: int | None = None) -> np.ndarray:
    """Deviations of the design parameters, shape (9, n), :data:`TOLERANCED` order, within the design bands: the
    :func:`design_deviations` of :func:`sample_drawn`. Reproducible by ``seed``."""
    return design_deviations(spec, sample_drawn(spec, n, seed))


def sample_designs(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """The as-built designs of deviations ``x`` (9 x n): a (fields x n) matrix in
    :data:`DESIGN_VECTOR_FIELDS` order, and each sample's shear modulus G (n,)."""
    x = np.atleast_2d(np.asarray(x, float))
    n = x.shape[1]
    if spec.n_groups > 1:
        return _group_designs(design, spec, x)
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


def _group_designs(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """:func:`sample_designs` of a design of more than one spring group (every group's deviations in its rows)."""
    dev = dict(zip(spec.parameters, x, strict=True))
    G = spec.shear_modulus + dev["G"]
    d, L = design.d + dev["d"], design.L_tor + dev["L_tor"]
    p = np.tile(np.array([[float(v)] for v in design_values(design)]), (1, x.shape[1]))
    p[_IDX["T_prime"]] = torsion_bar.rate_from_geometry(G, d, L)
    for name in spec.parameters:
        if name != "G":
            p[_row(name)] = _nominal(design, name) + dev[name]
    return p, G


def adjusted_designs(
    spec: ToleranceSpec, p: np.ndarray, x: np.ndarray, k0: float | None = None, setting: float | None = None
) -> tuple:
    """The section 2.3.4 adjustment of the as-built designs ``p`` (deviations ``x``): the designs with
    q_st for the ``required_force`` limit and l_st set for the design's K_ACFS(0) = ``k0`` (None: none
    aimed at), raised where needed to meet the ``stability`` limit over the window aimed above it by the
    setting tolerance, and lowered where needed to keep K_ACFS(0) below the model loop's
    ``loop_stiffness_max`` by the setting tolerance (half way between the two when the setting tolerance
    leaves no room for both); then this sample's setting error, times ``setting`` (default
    :attr:`ToleranceSpec.setting` of the assembly; the aims use the setting band times it too). Returns them and
    K_ACFS(0) before and after (n,)."""
    setting = spec.setting if setting is None else setting
    x = np.atleast_2d(np.asarray(x, float))
    if spec.n_groups > 1:
        return _group_adjusted(spec, p, x, k0, setting)
    dev = dict(zip(TOLERANCED, x, strict=True))
    w = spec.angles()["window"]
    K, dK = _stiffness(w, p)
    l_set = spec.bands[TOLERANCED.index("l_st")]
    l_st = p[_IDX["l_st"]]
    lowest = l_st + np.max((spec.limit("stability") - K) / dK, axis=0) - setting * l_set.lower
    target = lowest
    if k0 is not None:  # w[0] = 0: the working point
        target = np.maximum(target, l_st + (k0 - K[0]) / dK[0])
    high = spec.limit("loop_stiffness_max")
    if high is not None:  # the model loop's window on K(0): aimed below its top by the setting tolerance too
        highest = np.where(
            dK[0] > 0, l_st + (high - K[0]) / np.where(dK[0] > 0, dK[0], 1.0) - setting * l_set.upper, np.inf
        )
        # inside [lowest, highest] where there is room, else half way: the best chance for both bounds
        target = np.where(lowest <= highest, np.minimum(target, highest), 0.5 * (lowest + highest))
    dl = target + setting * dev["l_st"] - l_st
    adjusted = p.copy()
    adjusted[_IDX["l_st"]] = l_st + dl
    adjusted[_IDX["q_st"]] = lsm.pretwist_for_force(design_from_vector(p), spec.limit("required_force"))
    return adjusted, K[0], K[0] + dK[0] * dl  # K is affine in l_st: exact


def _group_adjusted(spec: ToleranceSpec, p: np.ndarray, x: np.ndarray, k0: float | None, setting: float) -> tuple:
    """:func:`adjusted_designs` of a design of more than one spring group: one adjustment moves every group's l_st
    by the same amount (aimed as for one group, with the widest of the groups' setting bands), each group's seats
    set with its own setting error."""
    dev = dict(zip(spec.parameters, x, strict=True))
    w = spec.angles()["window"]
    K, dK = _stiffness(w, p)
    names = [f"l_st_{g}" for g in range(1, spec.n_groups + 1)]
    lower = min(spec.band(n).lower for n in names)
    upper = max(spec.band(n).upper for n in names)
    l_st = p[_IDX["l_st"]]  # group 1's: the adjustment as a change of it
    lowest = l_st + np.max((spec.limit("stability") - K) / dK, axis=0) - setting * lower
    target = lowest
    if k0 is not None:
        target = np.maximum(target, l_st + (k0 - K[0]) / dK[0])
    high = spec.limit("loop_stiffness_max")
    if high is not None:
        highest = np.where(dK[0] > 0, l_st + (high - K[0]) / np.where(dK[0] > 0, dK[0], 1.0) - setting * upper, np.inf)
        target = np.where(lowest <= highest, np.minimum(target, highest), 0.5 * (lowest + highest))
    shift = target - l_st
    adjusted = p.copy()
    for name in names:
        adjusted[_row(name)] = p[_row(name)] + shift + setting * dev[name]
    adjusted[_IDX["q_st"]] = lsm.pretwist_for_force(design_from_vector(p, spec.n_groups), spec.limit("required_force"))
    after = _stiffness(w[:1], adjusted)[0][0]  # K is affine in each l_st: the adjusted designs' own K(0)
    return adjusted, K[0], after


def evaluate_samples(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """The metrics of :data:`METRICS` for deviations ``x`` (9 x n, :data:`TOLERANCED` order), arrays of n, and
    the registry's values of the two populations, as built and adjusted ({name: (n,)} each, for the
    requirements of :attr:`ToleranceSpec.evaluated`)."""
    return _evaluate(design, spec, x)[:3]


def _evaluate(design: Design, spec: ToleranceSpec, x: np.ndarray) -> tuple:
    """:func:`evaluate_samples` and the design matrices as built and adjusted, and each sample's G."""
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
    for (name, name_adjusted), requirement in _measured(spec.n_groups).items():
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
    if spec.n_groups > 1:  # each group's installed length
        for g, grp in enumerate(design.groups, start=1):
            out[f"l_st_adjustment_{g}"] = adjusted[_row(f"l_st_{g}")] - grp.l_st
    return {k: out[k] for k in spec.metrics}, built, after, p, adjusted, G


def evaluate_deviations(design: Design, spec: ToleranceSpec, x: np.ndarray) -> dict:
    """Every metric of :data:`METRICS` for deviations ``x`` (9 x n, :data:`TOLERANCED` order), arrays of n."""
    return evaluate_samples(design, spec, x)[0]


def evaluate_drawn(design: Design, spec: ToleranceSpec, u: np.ndarray) -> dict:
    """Every metric of :data:`METRICS` for drawn deviations ``u`` (:attr:`ToleranceSpec.draws` order), arrays of n."""
    return evaluate_deviations(design, spec, design_deviations(spec, u))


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


def worst_failure(failures: dict, population: str = "adjusted") -> tuple[str, float] | None:
    """(requirement, share of the samples failing it) of the most failed requirement of ``population`` in
    ``failures`` ({population: :func:`failure_shares`}), or None when none fails."""
    shares = failures.get(population, {})
    name = next(iter(shares), None)
    return None if name is None or shares[name] == 0 else (name, shares[name])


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
    yield_life : share of the samples in spec adjusted and at the end of the relaxation before a re-adjustment
        (the yield of the verdict; = yield_adjusted without relaxation)
    life : the relaxation, the adjuster range, the bar's and the springs' drawn figures and the assembly
        options (:func:`life_analysis`; JSON-able, SI)
    drawn_deviations : the drawn deviations (:func:`sample_drawn`; not serialised)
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
    yield_life: float | None = None
    life: dict = field(repr=False, default_factory=dict)
    drawn_deviations: np.ndarray | None = field(repr=False, default=None)

    def worst_failure(self, population: str = "adjusted") -> tuple[str, float] | None:
        """(requirement, share of the samples failing it) of the most failed requirement, or None when none fails."""
        return worst_failure(self.failures, population)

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
        first = {name: group_name(name, 1, s.n_groups) for name in ("spring_load_min", "spring_load_max")}
        first["least_working_length"] = group_name("least_working_length", 1, s.n_groups)
        acceptance_groups = (
            {
                "groups": [
                    {
                        "group": g,
                        "spring_load_window": [s.limit(f"spring_load_min_{g}"), s.limit(f"spring_load_max_{g}")],
                        "least_working_length": s.limit(f"least_working_length_{g}"),
                    }
                    for g in range(1, s.n_groups + 1)
                ]
            }
            if s.n_groups > 1
            else {}
        )
        return {
            "distribution": s.distribution,
            "samples": s.samples,
            "seed": s.seed,
            "common_mode": "all springs deviate together (conservative); each hinge hole's angular position on its "
            "own (the force law sees each half's mean)",
            "stroke_points": STROKE_POINTS,
            "window_points": WINDOW_POINTS,
            "bands": [b.to_json() for b in s.bands],
            "acceptance": {
                "min_stiffness": s.limit("stability"),
                "max_force_error": s.limit("max_force_error"),
                "spring_load_window": [s.limit(first["spring_load_min"]), s.limit(first["spring_load_max"])],
                "least_working_length": s.limit(first["least_working_length"]),
                "allowable_shear_stress": s.limit("shear_stress"),
                "rule": "a sample is in spec when every active requirement of the registry passes for it "
                "(its own test, as the sheet's checks), those set aside excepted",
                "requirements": requirements,
                "set_aside": {"as_built": set_aside(s.registry, False), "adjusted": set_aside(s.registry, True)},
                **acceptance_groups,
            },
            "yield_as_built": self.yield_as_built,
            "yield_adjusted": self.yield_adjusted,
            "failure_shares": {
                pop: [{"name": k, "share": v} for k, v in shares.items()] for pop, shares in self.failures.items()
            },
            "metrics": {k: {"unit": s.metrics[k][0], **v} for k, v in self.summary.items()},
            "shares": self.shares,
            "worst_case_bounds_samples": self.worst_case_bounds,
            "drawn": [dict(b.to_json(), unit=_band_unit(b.name)) for b in s.draws],
            "spring_specification": _with_groups(s.spring_specifications),
            "hinge_positions": _with_groups(s.hinge_tolerances),
            "assembly": s.assembly,
            "yield_life": self.yield_life if self.yield_life is not None else self.yield_adjusted,
            **self.life,
        }


def _with_groups(items) -> dict | None:
    """The JSON of the first group's item (None: none), with more groups each group's in ``groups``."""
    items = tuple(items)
    if items[0] is None:
        return None
    out = items[0].to_json()
    if len(items) > 1:
        out["groups"] = [None if x is None else {"group": g, **x.to_json()} for g, x in enumerate(items, start=1)]
    return out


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


#: Most drawn bands whose every corner the worst case evaluates (2^15 = 32768 corners: two spring groups).
MAX_CORNER_BANDS = 15


def _corners(spec: ToleranceSpec, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The corners of the box of the drawn bands (columns): all of them up to :data:`MAX_CORNER_BANDS` bands; with
    more (three spring groups and more), every combination of the ends of each quantity's band with the same end in
    every group (``k_1``, ``k_2``, .. together), the local search then moving each band on its own."""
    if len(lo) <= MAX_CORNER_BANDS:
        return np.array(list(itertools.product(*zip(lo, hi)))).T
    kinds = [split_parameter(name)[0] for name in spec.drawn_names]
    bases = list(dict.fromkeys(kinds))
    ends = np.array(list(itertools.product((0, 1), repeat=len(bases)))).T  # (bases, corners)
    pick = ends[[bases.index(k) for k in kinds]]
    return np.where(pick == 1, hi[:, None], lo[:, None])


def worst_case(design: Design, spec: ToleranceSpec, names=None) -> dict:
    """Worst value of each metric over the box of the drawn bands: (low, high, u_low, u_high), u drawn deviations.

    Only the side(s) that are worse (:data:`METRICS`) are searched; the other is NaN. The 2^9 corners
    first (:func:`_corners` with more spring groups); then, from the worst corner, a bounded L-BFGS-B search
    with central differences (one batched evaluation per gradient).
    """
    from scipy.optimize import minimize  # lazy: scipy (start-up time)

    names = list(spec.metrics) if names is None else list(names)
    lo, hi = spec.drawn_lower, spec.drawn_upper
    corners = _corners(spec, lo, hi)
    cm = evaluate_drawn(design, spec, corners)
    free = hi > lo
    span = np.where(free, hi - lo, 1.0)
    idx = np.flatnonzero(free)
    h = 1e-4
    out = {}
    for name in names:
        side = spec.metrics[name][1]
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
                v = sign * evaluate_drawn(design, spec, np.array(pts).T)[name]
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
            vr = float(evaluate_drawn(design, spec, xr[:, None])[name][0])
            if sign * vr < sign * best[0]:
                best = (vr, xr)
            res[j] = best
        out[name] = (res[0][0], res[1][0], res[0][1], res[1][1])
    return out


def _shares(spec: ToleranceSpec, x: np.ndarray, m: dict, swings: dict) -> dict:
    """Variance share of each drawn tolerance (linear regression on the drawn deviations ``x``) and its
    one-at-a-time swing."""
    free = spec.drawn_upper > spec.drawn_lower
    xs = x[free]
    xs = (xs - xs.mean(axis=1, keepdims=True)) / np.maximum(xs.std(axis=1, keepdims=True), 1e-300)
    A = np.vstack([xs, np.ones(xs.shape[1])]).T
    names = [b.name for b, f in zip(spec.draws, free) if f]
    out = {}
    metrics = list(spec.metrics)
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
        for b in (*spec.draws, *spec.bands):  # l0 and phi implied by what is drawn: no share of their own
            shares.setdefault(b.name, {"variance_share": 0.0, "swing": 0.0})
        out[metric] = {"r2": float(min(r2, 1.0)), "by_parameter": shares}
    return out


def _swings(design: Design, spec: ToleranceSpec, nominal: dict) -> dict:
    """One-at-a-time: the largest change of each metric with one drawn tolerance at either end of its band."""
    pts, who = [], []
    for i, b in enumerate(spec.draws):
        for v in (b.lower, b.upper):
            x = np.zeros(len(spec.draws))
            x[i] = v
            pts.append(x)
            who.append(b.name)
    m = evaluate_drawn(design, spec, np.array(pts).T)
    out = {}
    for metric in spec.metrics:
        s: dict[str, float] = {}
        for j, name in enumerate(who):
            s[name] = max(s.get(name, 0.0), abs(float(m[metric][j]) - nominal[metric]))
        out[metric] = s
    return out


def analyse(design: Design, spec: ToleranceSpec, worst: bool = True) -> ToleranceResult:
    """The Monte Carlo of ``spec.samples`` samples, its summary, the worst case, the shares and the life."""
    u = sample_drawn(spec)
    x = design_deviations(spec, u)
    m, built, adjusted, p, p_adjusted, G = _evaluate(design, spec, x)
    nom = {k: float(v[0]) for k, v in evaluate_deviations(design, spec, np.zeros((len(spec.bands), 1))).items()}
    metrics = spec.metrics
    wc = worst_case(design, spec) if worst else {k: (math.nan, math.nan, None, None) for k in metrics}
    summary = {k: _summary(m[k], nom[k], wc[k][:2]) for k in metrics}
    bounds: dict[str, bool | None] = {}  # None: no worst case searched
    for k in metrics:
        lo, hi = wc[k][:2]
        if not worst:
            bounds[k] = None
            continue
        scale = max(abs(x) for x in (lo, hi, 1e-12) if math.isfinite(x))
        ok_lo = math.isnan(lo) or np.min(m[k]) >= lo - 1e-9 * scale
        ok_hi = math.isnan(hi) or np.max(m[k]) <= hi + 1e-9 * scale
        bounds[k] = bool(ok_lo and ok_hi)
    shares = _shares(spec, u, m, _swings(design, spec, nom))
    passes = {"as_built": acceptance(spec, built, False), "adjusted": acceptance(spec, adjusted, True)}
    values = {"as_built": built, "adjusted": adjusted}
    n = x.shape[1]
    yields = {pop: float(np.mean(_every(ok, n))) for pop, ok in passes.items()}
    over_life = _every(passes["adjusted"], n)
    if _drifts(spec):
        values["relaxed"] = _relaxed_values(spec, relaxed_designs(spec, p_adjusted), G)
        passes["relaxed"] = acceptance(spec, values["relaxed"], True)
        over_life = over_life & _every(passes["relaxed"], n)
    life = life_analysis(design, spec, u, x, p, p_adjusted, G, over_life, yields["adjusted"])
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
        values,
        float(np.mean(over_life)),
        life,
        u,
    )


# -- the life: relaxation, the adjuster range, the assembly options ----------------------------------
#: The assembly options: the share of one adjuster's setting error the force law sees, whether the springs are
#: sorted, and what it costs. One adjuster per half: the second half is set after the first, with K(0) measured
#: between, so the last setting error moves half the springs (its effect on K(0) halves).
ASSEMBLY_OPTIONS: dict[str, dict[str, Any]] = {
    "default": {"setting": 1.0, "matched": False, "cost": "none: the springs as delivered, one l_st adjuster"},
    "matched": {
        "setting": 1.0,
        "matched": True,
        "cost": "every spring's force at L1 and rate measured (the drawing's test on each spring), the springs "
        "sorted by rate into the two halves",
    },
    "per_half": {
        "setting": 0.5,
        "matched": False,
        "cost": "a second l_st adjuster with its lock; the halves set one after the other, K(0) measured between",
    },
    "matched_per_half": {"setting": 0.5, "matched": True, "cost": "both: every spring measured, two adjusters"},
}
#: Why sorting the springs into the halves changes no yield of this model.
MATCHED_NOTE = (
    "same samples as without sorting: all springs of a unit deviate together (one lot), so the halves match "
    "already; sorting acts on a spring-to-spring scatter, which at phi = 0 cannot reach the force law (it sees "
    "the sum of each half's springs at one kinematics) and at phi != 0 only through the two halves' difference "
    "(an even term of the force curve the one-design model of a sample does not carry)"
)
#: Most of the builds in spec over the life the stated adjuster range may leave out (their settings beyond it).
ADJUSTER_LOSS = 1e-3
#: Share of the builds the stated adjuster range covers.
ADJUSTER_COVERAGE = 0.99
#: The shares of the builds an adjuster range is widened through (:func:`covering_ranges`), the stated one first.
COVERAGE_STEPS = (ADJUSTER_COVERAGE, 0.995, 0.998, 0.999, 0.9995, 1.0)


def covering_ranges(settings, over_life) -> tuple:
    """The ranges of adjusters: per adjuster the central quantile interval of the builds' settings, widened through
    :data:`COVERAGE_STEPS` until the builds with every setting inside cover :data:`ADJUSTER_COVERAGE` and leave out
    at most :data:`ADJUSTER_LOSS` of those in spec over the life.

    Parameters
    ----------
    settings : per adjuster (low, high), each build's least and largest setting, arrays (n,)
    over_life : each build in spec over the life, bool (n,)

    Returns
    -------
    (ranges, inside) : [(lower, upper)] per adjuster; each build with every setting inside, bool (n,)
    """
    over_life = np.asarray(over_life, bool)
    ranges: list = []
    inside = np.ones(len(over_life), bool)
    for c in COVERAGE_STEPS:
        a = (1 - c) / 2
        ranges = [(float(np.quantile(lo, a)), float(np.quantile(hi, 1 - a))) for lo, hi in settings]
        inside = np.ones(len(over_life), bool)
        for (r_lo, r_hi), (lo, hi) in zip(ranges, settings):
            inside &= (lo >= r_lo) & (hi <= r_hi)
        # wide enough for the stated share of the builds, and to lose at most 0.1 % of those in spec over the life:
        # the verdict's yield is the one with this range (a build's adjuster has ends)
        if np.mean(inside) >= ADJUSTER_COVERAGE and float(np.mean(over_life & ~inside)) <= ADJUSTER_LOSS:
            break
    return ranges, inside


def coverage_keys(inside, over_life, readjusted: bool) -> dict:
    """What an adjuster range states besides its ends: the coverage aimed at and reached, whether the adjusters
    are re-set over the life, and the yield with the range (a build outside it failed)."""
    return {
        "coverage_target": ADJUSTER_COVERAGE,
        "coverage": float(np.mean(inside)),
        "readjusted": bool(readjusted),
        "yield": float(np.mean(np.asarray(over_life, bool) & inside)),
    }


def _drifts(spec: ToleranceSpec) -> bool:
    return any(r is not None and r.drift > 0 for r in spec.group_relaxations)


def relaxed_designs(spec: ToleranceSpec, adjusted: np.ndarray) -> np.ndarray:
    """The adjusted designs at the end of the springs' relaxation before a re-adjustment: the free length
    shortened by drift / k (:attr:`synth.manufacture.relaxation.Relaxation.drift`, at every length)."""
    out = adjusted.copy()
    if _drifts(spec) and spec.n_groups > 1:  # each group's springs by their own relaxation
        for g, rel in enumerate(spec.group_relaxations, start=1):
            if rel is not None and rel.drift > 0:
                l0, k = _row(f"l0_{g}"), _row(f"k_{g}")
                out[l0] = adjusted[l0] - rel.drift / adjusted[k]
    elif _drifts(spec):
        assert spec.relaxation is not None
        out[_IDX["l0"]] = adjusted[_IDX["l0"]] - spec.relaxation.drift / adjusted[_IDX["k"]]
    return out


def _relaxed_values(spec: ToleranceSpec, p: np.ndarray, G: np.ndarray) -> dict:
    return evaluate_population(
        spec.problem, p, spec.angles(), spec.evaluated, Context.of(spec.problem).replace(G=np.asarray(G, float))
    )


def _option_yields(design: Design, spec: ToleranceSpec, x, p, G, setting: float) -> tuple:
    """(yield adjusted, yield over the life) of the samples adjusted with ``setting`` (see adjusted_designs)."""
    n = p.shape[1]
    adjusted = adjusted_designs(spec, p, x, float(lsm.stiffness(design, 0.0)), setting)[0]
    pops = [adjusted, relaxed_designs(spec, adjusted)] if _drifts(spec) else [adjusted]
    values = _relaxed_values(spec, np.hstack(pops), np.concatenate([G] * len(pops)))
    ok = [
        _every(acceptance(spec, {k: v[i * n : (i + 1) * n] for k, v in values.items()}, True), n)
        for i in range(len(pops))
    ]
    return float(np.mean(ok[0])), float(np.mean(np.logical_and.reduce(ok)))


def adjuster_range(design: Design, spec: ToleranceSpec, p: np.ndarray, adjusted: np.ndarray, over_life) -> dict:
    """The range of the l_st and q_st adjusters that covers :data:`ADJUSTER_COVERAGE` of the builds over the life,
    and the yield with it, SI.

    l_st: each sample's adjusted length and, where ``[duty] readjust_interval`` re-adjusts it, the length that
    makes up the relaxation of the whole life (the free length shorter by the loss over the life / k, the same
    compression: K(0) and the force curve restored); q_st: the pre-twists of the force settings min_force ..
    design_force for the sample's T' (Eq. 40). The range is the central quantile interval of each, widened until
    every setting of the covered share of the builds lies inside it; a build outside it cannot be adjusted and
    counts as failed in the yield with the range. With more spring groups each group's l_st has its range (the
    first group's as ``l_st``, every group's in ``groups``), a build inside when every setting is.
    """
    if spec.n_groups > 1:
        return _group_adjuster_range(design, spec, p, adjusted, over_life)
    k = adjusted[_IDX["k"]]
    first = adjusted[_IDX["l_st"]]
    rel = spec.relaxation
    readjusted = rel is not None and rel.readjusted and rel.drift_life > 0
    last = first - rel.drift_life / k if readjusted and rel is not None else first
    l_lo, l_hi = np.minimum(first, last), np.maximum(first, last)
    req = spec.problem.requirements
    dz = design_from_vector(p)
    q_lo = np.asarray(lsm.pretwist_for_force(dz, req.min_force), float).ravel()
    q_hi = np.asarray(lsm.pretwist_for_force(dz, req.design_force), float).ravel()
    (lengths, twists), inside = covering_ranges([(l_lo, l_hi), (q_lo, q_hi)], over_life)
    return {
        "l_st": list(lengths),
        "q_st": list(twists),
        "l_st_nominal": float(design.l_st),
        "q_st_nominal": float(design.q_st),
        **coverage_keys(inside, over_life, readjusted),
        "rule": "l_st: the adjusted installed length of each build and, with re-adjustments, the one that makes up "
        "the relaxation of the life; q_st: the pre-twists of min_force .. design_force for each build's T'; the "
        "range covers the share of the builds stated; a build outside it counts as failed in the yield",
    }


def _group_adjuster_range(design: Design, spec: ToleranceSpec, p, adjusted, over_life) -> dict:
    """:func:`adjuster_range` of a design of more than one spring group."""
    lows, highs, readjusted = [], [], False
    for g, rel in enumerate(spec.group_relaxations, start=1):
        first = adjusted[_row(f"l_st_{g}")]
        again = rel is not None and rel.readjusted and rel.drift_life > 0
        readjusted = readjusted or again
        last = first - rel.drift_life / adjusted[_row(f"k_{g}")] if again and rel is not None else first
        lows.append(np.minimum(first, last))
        highs.append(np.maximum(first, last))
    req = spec.problem.requirements
    dz = design_from_vector(p, spec.n_groups)
    q_lo = np.asarray(lsm.pretwist_for_force(dz, req.min_force), float).ravel()
    q_hi = np.asarray(lsm.pretwist_for_force(dz, req.design_force), float).ravel()
    ranges, inside = covering_ranges([*zip(lows, highs), (q_lo, q_hi)], over_life)
    lengths, twists = ranges[:-1], ranges[-1]  # each group's l_st, then q_st
    return {
        "l_st": list(lengths[0]),
        "q_st": list(twists),
        "l_st_nominal": float(design.l_st),
        "q_st_nominal": float(design.q_st),
        **coverage_keys(inside, over_life, readjusted),
        "rule": "l_st: each group's adjusted installed length of each build (one adjustment moves every group's) "
        "and, with re-adjustments, the one that makes up the relaxation of the life; q_st: the pre-twists of "
        "min_force .. design_force for each build's T'; the range covers the share of the builds stated; a build "
        "outside it counts as failed in the yield",
        "groups": [
            {"group": g, "l_st": list(rng), "l_st_nominal": float(grp.l_st)}
            for g, (rng, grp) in enumerate(zip(lengths, design.groups), start=1)
        ],
    }


def _stats(values) -> dict:
    v = np.asarray(values, float)
    return {"mean": float(np.mean(v)), "std": float(np.std(v)), "min": float(np.min(v)), "max": float(np.max(v))}


def life_analysis(design: Design, spec: ToleranceSpec, u, x, p, adjusted, G, over_life, yield_adjusted) -> dict:
    """The sheet's figures beside the yields (JSON-able, SI): the spring's drawn force, rate and implied free
    length, the bar's one-sided diameter and its T', the relaxation, the adjuster range and the assembly options."""
    drawn = dict(zip(spec.drawn_names, u, strict=True))
    dev = dict(zip(spec.parameters, x, strict=True))
    each = []
    for g, grp in enumerate(design.groups, start=1):
        k = grp.k + dev[group_name("k", g, spec.n_groups)]
        l0 = grp.l0 + dev[group_name("l0", g, spec.n_groups)]
        each.append(
            {
                "force_at_installed_length": _stats(k * (l0 - grp.l_st)),
                "rate": _stats(k),
                "free_length": _stats(l0),
                "free_length_drawn": group_name("l0", g, spec.n_groups) in drawn,
            }
        )
    springs = dict(each[0])
    if spec.n_groups > 1:
        springs["groups"] = [{"group": g, **e} for g, e in enumerate(each, start=1)]
    nominal_rate = float(torsion_bar.rate_from_geometry(spec.shear_modulus, design.d, design.L_tor))
    T = p[_IDX["T_prime"]]
    bar = {
        "diameter_band": [spec.band("d").lower, spec.band("d").upper],
        "diameter_deviation_mean": float(np.mean(dev["d"])),
        "rate_change_mean": float(np.mean(T) / nominal_rate - 1),
        "rate_change_mean_from_diameter": float(np.mean(((design.d + dev["d"]) / design.d) ** 4) - 1),
        "note": "h9 is one-sided (d - IT9 .. d): drawn about the band's middle, so T' (d^4) is below its nominal on "
        "average; the adjustment of l_st restores K(0)",
    }
    options = []
    computed: dict = {}
    for name, o in ASSEMBLY_OPTIONS.items():
        setting = o["setting"]
        if setting not in computed:
            if setting == spec.setting:
                computed[setting] = (float(yield_adjusted), float(np.mean(over_life)))
            else:
                computed[setting] = _option_yields(design, spec, x, p, G, setting)
        y_adjusted, y_life = computed[setting]
        options.append(
            {
                "option": name,
                "yield_adjusted": y_adjusted,
                "yield_life": y_life,
                "cost": o["cost"],
                "note": MATCHED_NOTE if o["matched"] else "",
                "chosen": name == spec.assembly,
            }
        )
    return {
        "spring_samples": springs,
        "bar_diameter": bar,
        "relaxation": _with_groups(spec.group_relaxations),
        "adjuster_range": adjuster_range(design, spec, p, adjusted, over_life),
        "assembly_options": options,
    }


# -- default bands ---------------------------------------------------------------------------------
#: Documented defaults of the bands other than the spring's (SI; "(check)": estimates to confirm).
DEFAULT_SOURCES = {
    "G": "+-2 % of G: the scatter of one spring-steel grade, hardened and tempered (the grades' G differ by "
    "about 4 %, 78.5 GPa for EN 10089 51CrV4 against 81.5 GPa for EN 10270-1 wire; estimate, check: confirm "
    "by measuring the bar's T')",
    "d": "ground bar h9 (ISO 286-1): 0 / -IT9, one-sided (drawn about the band's middle)",
    "L_tor": "js13 (ISO 286-1) on the effective length: +-IT13/2",
    "e": "ISO 2768-1 f (fine) on the hinge radius",
    "r": "ISO 2768-1 f (fine) on the hinge radius",
    "phi": "ISO 2768-1 f linear tolerance at the inner hinge radius r, as an angle",
    "l_st": "+-0.1 mm setting of the installed length (the screwed block of section 2.3.3; estimate, check)",
    "hinge_position": "ISO 2768-1 f linear tolerance of each hinge hole's position at its radius (outer at e, "
    "inner at r), as an angle; every hole on its own (check: a positional tolerance of the hole circles may be "
    "stated instead)",
}
#: The drawing's rate tolerance of a spring made to drawing (relative, +-), and where it comes from.
RATE_TOLERANCE = 0.05
RATE_TOLERANCE_SOURCE = (
    "drawing requirement: EN 15800 tolerates the force at a length, not the rate (over the stroke the force "
    "changes by less than A_F, so the force tolerance cannot hold the rate); +-5 % is a usual made-to-drawing "
    "value (check with the spring maker; stock springs +-10 %, components.md)"
)
#: The rate tolerance of a stock spring whose catalogue gives none (components.md: "commonly sold with +-10 %").
STOCK_RATE_TOLERANCE = 0.10
#: EN 15800's formula of the permissible deviation of a spring force, as the sheet cites it.
EN15800_FORCE = (
    "EN 15800:2008, permissible deviation of the spring force at a given length: A_F = +-(alpha_F k_F + "
    "0.015 F) Q, alpha_F = 65.92 d^3.3 / D^1.6 (-0.84 x^3 + 3.781 x^2 - 4.244 x + 2.274), x = w / 10 (mm, N: a "
    "fit of the standard's diagram, components.md, check), k_F = 1/(3 n^2) + 8/(5 n) + 0.803, Q = 0.63 / 1 / 1.6 "
    "for grades 1 / 2 / 3; L0 is then a reference dimension"
)
#: The lengths between which EN 15800 applies its force tolerance, as fractions of the deflection to solid (check).
EN15800_DEFLECTION_RANGE = (0.3, 0.7)


def iso2768_fine(size: float) -> float:
    """ISO 2768-1 class f permissible deviation for a linear size (both m), +-m."""
    mm = size * 1e3
    for upper, dev in ((6, 0.05), (30, 0.1), (120, 0.15), (400, 0.2), (1000, 0.3), (2000, 0.5)):
        if mm <= upper:
            return dev * 1e-3
    return 0.5e-3


def _band_unit(name: str) -> str:
    """The SI unit of a band's deviations (of a group's band, ``k_2``, its quantity's)."""
    name = split_parameter(name)[0]
    return {
        "G": "Pa",
        "k": "N/m",
        "preload": "N",
        "phi": "rad",
        "hinge_position": "rad",
    }.get(name, "m")


@dataclass(frozen=True)
class SpringSpecification:
    """How the spring's drawing specifies it, SI.

    Attributes
    ----------
    kind : "force_at_length" (EN 15800: the force F1 at the test length L1 = the installed length at q = 0,
        +-A_F; the free length a reference dimension, implied; plus a measured rate tolerance) or
        "free_length" (L0 and the rate toleranced independently: a stock spring, or an ``l0`` band given)
    test_length : L1, m;  force : F1 = k (l0 - L1), N;  force_tolerance : A_F (force_at_length), N
    free_length_tolerance : +- of L0 (free_length), m;  rate : k, N/m;  rate_tolerance : (lower, upper), relative
    rate_test_lengths : the two lengths the rate is measured between (L1 and the end of the working range
        farther from it), m
    deflection_ratios : their deflections as fractions of the deflection to solid
    grade : EN 15800 grade;  sources : {"force", "rate", "free_length"}: where each figure comes from
    """

    kind: str
    test_length: float
    force: float
    force_tolerance: float | None
    free_length_tolerance: float | None
    rate: float
    rate_tolerance: tuple
    rate_test_lengths: tuple
    deflection_ratios: tuple
    grade: int
    sources: dict

    def to_json(self) -> dict:
        force = self.kind == "force_at_length"
        return {
            "kind": self.kind,
            "meaning": (
                "the force at the installed length, +-A_F (EN 15800), and the rate, by a measured tolerance (a "
                "drawing requirement); the free length is a reference dimension (l0 = L1 + F1 / k per spring)"
                if force
                else "the free length and the rate, each toleranced on its own (L0 +- its tolerance, k +- its "
                "tolerance): the catalogue's or the problem file's"
            ),
            "test_length": self.test_length,
            "force": self.force,
            "force_tolerance": self.force_tolerance,
            "force_tolerance_relative": None if self.force_tolerance is None else self.force_tolerance / self.force,
            "free_length_tolerance": self.free_length_tolerance,
            "rate": self.rate,
            "rate_tolerance": list(self.rate_tolerance),
            "rate_test_lengths": list(self.rate_test_lengths),
            "deflection_ratios": list(self.deflection_ratios),
            "deflection_range": list(EN15800_DEFLECTION_RANGE),
            "grade": self.grade,
            "drawing_requirements": self.requirements(),
            "sources": dict(self.sources),
        }

    def requirements(self) -> list:
        """The lines the spring's drawing states (mm, N)."""
        L1, L2 = (x * 1e3 for x in self.rate_test_lengths)
        lo, hi = (x * 100 for x in self.rate_tolerance)
        rate = (
            f"rate k = {self.rate * 1e-3:.3f} N/mm {lo:+.1f} / {hi:+.1f} %, measured: the force at L1 = {L1:.2f} mm "
            f"and at L2 = {L2:.2f} mm (after pre-setting), k = (F2 - F1) / (L1 - L2)"
        )
        if self.kind == "force_at_length":
            assert self.force_tolerance is not None
            return [
                f"F1 = {self.force:.1f} N +- {self.force_tolerance:.1f} N at L1 = {L1:.2f} mm (EN 15800 grade "
                f"{self.grade})",
                rate,
                f"L0 = {(self.test_length + self.force / self.rate) * 1e3:.2f} mm, a reference dimension "
                "(not toleranced)",
            ]
        tol = self.free_length_tolerance or 0.0
        return [f"L0 = {(self.test_length + self.force / self.rate) * 1e3:.2f} mm +- {tol * 1e3:.2f} mm", rate]


@dataclass(frozen=True)
class HingeTolerance:
    """The angular position tolerance of the hinge holes, rad: outer holes (on the frame, radius e) and inner
    ones (on the disc, radius r), each (lower, upper), every hole on its own.

    A spring's offset error is its inner hole's minus its outer hole's; the force law of a sample sees each
    half's mean (all springs of a half at one kinematics, to first order), the halves' difference as a deviation
    of phi, (mean_A - mean_B) / 2, and their common rotation as an offset of q, taken out by the zero of q set at
    the springs' neutral position at assembly (the encoders' zero and the stops).
    """

    outer: tuple
    inner: tuple
    n_springs: int
    source: str
    given: bool = False

    @property
    def band(self) -> tuple:
        """(lower, upper) of the drawn deviation of phi: every hole at its band's edge, in the worse sense."""
        lo, hi = self.inner[0] - self.outer[1], self.inner[1] - self.outer[0]
        return (lo, hi) if self.n_springs < 2 else (-(hi - lo) / 2, (hi - lo) / 2)

    def draw(self, rng, n: int, distribution: str) -> np.ndarray:
        """The deviation of phi of ``n`` samples from each hole's own draw."""
        m = self.n_springs
        z = _unit_draws(rng, (2 * m, n), distribution)
        (olo, ohi), (ilo, ihi) = self.outer, self.inner
        outer = 0.5 * (olo + ohi) + 0.5 * (ohi - olo) * z[:m]
        inner = 0.5 * (ilo + ihi) + 0.5 * (ihi - ilo) * z[m:]
        offset = inner - outer
        if m < 2:
            return offset[0]
        half = m // 2
        return 0.5 * (offset[:half].mean(axis=0) - offset[half:].mean(axis=0))

    def to_json(self) -> dict:
        return {
            "outer_angle_tolerance": list(self.outer),
            "inner_angle_tolerance": list(self.inner),
            "phi_band": list(self.band),
            "holes": 2 * self.n_springs,
            "model": "every hole on its own; each spring's offset error = inner - outer hole; the force law sees "
            "each half's mean: the halves' difference / 2 as a deviation of phi, their common rotation taken out by "
            "the zero of q set at the springs' neutral position at assembly",
            "source": self.source,
        }


def default_bands(design: Design, shear_modulus: float, spring, spring_force: float, grade: int = 2) -> dict:
    """The default band of each drawn quantity: name -> (lower, upper, source), SI. The spring: ``k`` the drawing's
    rate tolerance (a stock spring's catalogue), ``preload`` EN 15800's A_F at the installed length, ``l0`` the
    free-length tolerance of a spring specified by its free length (the catalogue's, or EN 15800's A_L0);
    ``hinge_position`` the hole's angle band at the inner radius (the outer one: :func:`hinge_tolerance`)."""

    t_r = iso2768_fine(design.r) / design.r
    out = {
        "G": (-0.02 * shear_modulus, 0.02 * shear_modulus, DEFAULT_SOURCES["G"]),
        "d": (-iso286_it(design.d, 9), 0.0, DEFAULT_SOURCES["d"]),
        "L_tor": (-iso286_it(design.L_tor, 13) / 2, iso286_it(design.L_tor, 13) / 2, DEFAULT_SOURCES["L_tor"]),
        "e": (-iso2768_fine(design.e), iso2768_fine(design.e), DEFAULT_SOURCES["e"]),
        "r": (-iso2768_fine(design.r), iso2768_fine(design.r), DEFAULT_SOURCES["r"]),
        "phi": (-t_r, t_r, DEFAULT_SOURCES["phi"]),
        "hinge_position": (-t_r, t_r, DEFAULT_SOURCES["hinge_position"]),
        "l_st": (-0.1e-3, 0.1e-3, DEFAULT_SOURCES["l_st"]),
    }
    d, D, n = spring.wire_diameter, spring.mean_diameter, spring.active_coils
    if spring.rate_tolerance is not None:
        t = spring.rate_tolerance * spring.rate
        out["k"] = (-t, t, f"catalogue rate tolerance +-{spring.rate_tolerance * 100:g} %")
    elif spring.origin == "catalogue":
        t = STOCK_RATE_TOLERANCE * spring.rate
        out["k"] = (
            -t,
            t,
            f"+-{STOCK_RATE_TOLERANCE * 100:g} %: what stock springs are commonly sold with (the "
            "catalogue gives none; components.md, check)",
        )
    else:
        t = RATE_TOLERANCE * spring.rate
        out["k"] = (-t, t, f"+-{RATE_TOLERANCE * 100:g} %, " + RATE_TOLERANCE_SOURCE)
    a_f = float(en13906.en15800_load_tolerance(spring_force, d, D, n, grade))
    out["preload"] = (
        -a_f,
        a_f,
        f"EN 15800 grade {grade}: A_F = {a_f:.3g} N at F1 = {spring_force:.4g} N, the installed length "
        f"(A_F = (alpha_F k_F + 0.015 F) Q; check)",
    )
    if spring.free_length_tolerance is not None:
        t = spring.free_length_tolerance
        out["l0"] = (-t, t, "catalogue free-length tolerance")
    else:
        t = float(en13906.en15800_free_length_tolerance(d, D, n, spring.rate, grade))
        out["l0"] = (-t, t, f"EN 15800 grade {grade} free-length tolerance A_L0 (check)")
    return out


def hinge_tolerance(problem: Problem, design: Design) -> HingeTolerance | None:
    """The hinge holes' tolerances: ``[tolerances] hinge_position`` for every hole where given, else ISO 2768-1 f
    at each hole's radius; None where ``[tolerances] phi`` is given without it (phi then drawn as one band, a
    deviation common to every spring's offset)."""
    tol = problem.tolerances
    n = max(1, int(round(float(design.n_springs))))
    given = tol.bands.get("hinge_position")
    if given is not None:
        band = given.absolute(0.0)
        return HingeTolerance(band, band, n, "problem file [tolerances] hinge_position, every hole", True)
    if "phi" in tol.bands:
        return None
    t_e, t_r = iso2768_fine(design.e) / design.e, iso2768_fine(design.r) / design.r
    return HingeTolerance((-t_e, t_e), (-t_r, t_r), n, DEFAULT_SOURCES["hinge_position"])


def specified_by_free_length(tolerances, spring) -> bool:
    """True when the spring is specified by its free length (an ``l0`` band given, or a stock spring without a
    ``preload`` band: its catalogue tolerates L0 and the rate), False for a force at a length (EN 15800)."""
    return "l0" in tolerances.bands or (spring.origin == "catalogue" and "preload" not in tolerances.bands)


def _given(problem: Problem, name: str, nominal: float):
    band: ToleranceBand | None = problem.tolerances.bands.get(name)
    if band is None:
        return None
    lo, hi = band.absolute(nominal)
    return float(lo), float(hi), "problem file [tolerances]" + (" (relative)" if band.relative else "")


def _resolve(problem: Problem, design: Design, spring, spring_force: float) -> tuple:
    """(the 9 design bands, the drawn bands, the :class:`SpringSpecification`, the :class:`HingeTolerance`)."""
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
        "preload": spring_force,
        "hinge_position": 0.0,
    }

    def band(name: str) -> Band:
        lo, hi, src = _given(problem, name, nominal[name]) or defaults[name]
        return Band(name, float(nominal[name]), float(lo), float(hi), src)

    by_length = specified_by_free_length(tol, spring)
    hinges = hinge_tolerance(problem, design)
    drawn = {name: band(name) for name in ("G", "k", "l0" if by_length else "preload", "l_st", "d", "L_tor", "e", "r")}
    if hinges is None:
        drawn["phi"] = band("phi")
    else:
        lo, hi = hinges.band
        drawn["hinge_position"] = Band("hinge_position", 0.0, lo, hi, hinges.source)
    k = drawn["k"]
    stroke = problem.requirements.stroke
    working = service(spring, design, stroke, points=201)
    # the rate test's second length: the end of the working range farther from L1 (q = 0 is the shortest at phi = 0)
    other = max((working.length_min, working.length_max), key=lambda x: abs(x - design.l_st))
    deflection_solid = design.l0 - spring.solid_length
    spec = SpringSpecification(
        kind="free_length" if by_length else "force_at_length",
        test_length=float(design.l_st),
        force=float(spring_force),
        force_tolerance=None if by_length else max(-drawn["preload"].lower, drawn["preload"].upper),
        free_length_tolerance=max(-drawn["l0"].lower, drawn["l0"].upper) if by_length else None,
        rate=float(design.k),
        rate_tolerance=(k.lower / design.k, k.upper / design.k),
        rate_test_lengths=(float(design.l_st), float(other)),
        deflection_ratios=tuple(float((design.l0 - x) / deflection_solid) for x in (design.l_st, other)),
        grade=tol.grade,
        sources={
            "force": EN15800_FORCE if not by_length else "",
            "force_band": "" if by_length else drawn["preload"].source,
            "rate": k.source,
            "free_length": drawn["l0"].source
            if by_length
            else "reference dimension (EN 15800: a force at a length is specified)",
        },
    )
    bands = []
    for name in TOLERANCED:
        if name in drawn:
            bands.append(drawn[name])
        elif name == "l0":  # the reference dimension: the free lengths the drawn force and rate imply
            p, L1 = drawn["preload"], design.l_st
            lo = L1 + (spring_force + p.lower) / (design.k + k.upper) - design.l0
            hi = L1 + (spring_force + p.upper) / (design.k + k.lower) - design.l0
            bands.append(
                Band(
                    "l0",
                    float(design.l0),
                    float(min(lo, 0.0)),
                    float(max(hi, 0.0)),
                    "reference dimension: L1 + F1 / k of the drawn force at L1 and rate (EN 15800), not drawn",
                )
            )
        else:  # phi: the halves' mean offset error of the hinge positions
            h = drawn["hinge_position"]
            bands.append(Band("phi", float(design.phi), h.lower, h.upper, "the hinge positions: " + h.source))
    return tuple(bands), tuple(drawn.values()), spec, hinges


def resolve_bands(problem: Problem, design: Design, spring, spring_force: float) -> tuple:
    """The design bands in :data:`TOLERANCED` order: the problem's ``[tolerances]`` where given, else the
    defaults; l0 (for a spring specified by its force at a length) and phi (from the hinge positions) as the
    drawn quantities imply them."""
    return _resolve(problem, design, spring, spring_force)[0]


def acceptance_problem(problem: Problem, spring) -> Problem:
    """The problem the samples are accepted by: ``problem`` with the spring's ``[springs]`` (its F_max and
    compression limit, as the buildable problem has them) and ``requirements.max_force_error`` =
    ``[tolerances] max_force_error`` where that is given (the acceptance limit of the yield; with [hinges]
    ``requirements.max_force_error_built``: the built unit's |FE| + H)."""

    changes = {}
    springs = springs_with(problem.springs, spring)
    if springs != problem.springs:
        changes["springs"] = springs
    limit = problem.tolerances.max_force_error
    key = "max_force_error_built" if problem.hinges is not None else "max_force_error"  # what a built unit shows
    if limit is not None and limit != getattr(problem.requirements, key):
        changes["requirements"] = dataclasses.replace(problem.requirements, **{key: limit})
    return problem.replace(**changes) if changes else problem


def spec_for(problem: Problem, design: Design, spring, registry: Registry | None = None) -> ToleranceSpec:
    """The analysis spec of a buildable design and its spring, from the problem (``registry``: default
    :func:`synth.manufacture.springs.export_registry` of the spring).

    A design of more than one spring group: ``spring`` is a sequence of one spring per group; each group's bands
    are its own spring's and hinges' (the defaults, or ``[tolerances]`` for every group), named
    ``<name>_<group>`` (the bar's G, d, L_tor once), each group's spring specified by its own force at its
    installed length (EN 15800) and relaxing by its own stress."""
    if design.more_groups:
        return _group_spec(problem, design, tuple(spring), registry)

    preload = design.k * (design.l0 - design.l_st)
    tol = problem.tolerances
    bands, drawn, spring_spec, hinges = _resolve(problem, design, spring, preload)
    most = service(spring, design, problem.requirements.stroke)
    tau_k = float(en13906.corrected_stress(most.force_max, spring.wire_diameter, spring.mean_diameter))
    return ToleranceSpec(
        bands=bands,
        problem=acceptance_problem(problem, spring),
        registry=export_registry(spring) if registry is None else registry,
        distribution=tol.distribution,
        samples=tol.samples,
        seed=tol.seed,
        drawn=drawn,
        spring=spring_spec,
        hinges=hinges,
        relaxation=relax.spring_relaxation(spring.material.name, tau_k, most.force_max, problem.duty, tol.relaxation),
        assembly=tol.assembly,
    )


def _group_spec(problem: Problem, design: Design, springs: tuple, registry: Registry | None) -> ToleranceSpec:
    """:func:`spec_for` of a design of more than one spring group."""
    n = design.n_groups
    if len(springs) != n:
        raise ValueError(f"{len(springs)} springs for a design of {n} spring groups")
    tol = problem.tolerances
    stroke = problem.requirements.stroke
    each, relaxations = [], []
    for i, sp in enumerate(springs):
        gd = design.group(i)
        each.append(_resolve(problem, gd, sp, gd.k * (gd.l0 - gd.l_st)))
        most = service(sp, gd, stroke)
        tau_k = float(en13906.corrected_stress(most.force_max, sp.wire_diameter, sp.mean_diameter))
        relaxations.append(
            relax.spring_relaxation(sp.material.name, tau_k, most.force_max, problem.duty, tol.relaxation)
        )

    def of_group(band: Band, g: int) -> Band:
        return band if band.name in SHARED_TOLERANCED else dataclasses.replace(band, name=f"{band.name}_{g}")

    by_name = [{b.name: of_group(b, g) for b in bands} for g, (bands, *_rest) in enumerate(each, start=1)]
    bands = []
    for name in parameter_names(n):
        base, g = split_parameter(name)
        bands.append(by_name[(g or 1) - 1][base])
    drawn = [b for b in each[0][1] if b.name in SHARED_TOLERANCED]
    for g, (_bands, group_drawn, *_rest) in enumerate(each, start=1):
        drawn += [of_group(b, g) for b in group_drawn if b.name not in SHARED_TOLERANCED]
    return ToleranceSpec(
        bands=tuple(bands),
        problem=acceptance_problem(problem, springs),
        registry=export_registry(springs) if registry is None else registry,
        distribution=tol.distribution,
        samples=tol.samples,
        seed=tol.seed,
        drawn=tuple(drawn),
        spring=each[0][2],
        hinges=each[0][3],
        relaxation=relaxations[0],
        assembly=tol.assembly,
        n_groups=n,
        springs=tuple(e[2] for e in each),
        group_hinges=tuple(e[3] for e in each),
        relaxations=tuple(relaxations),
    )
