"""Each requirement defined once: the registry that evaluate, the NLP, phase one and every report read.

A :class:`Requirement` is one definition: its name; its value, an expression built from the
:mod:`synth.model` functions (so it takes floats, numpy and CasADi symbols alike); its sense; where
its limit comes from (a function of the problem, and the problem-file key); where it is sampled (a
point, the stroke, the control window); its SI unit; the equation it comes from; and whether phase
one may relax it. :func:`evaluate_checks` applies the registry numerically on dense grids; the NLP
(:class:`synth.optimise.nlp.LSMProgram`) applies it symbolically on its samples;
:func:`evaluate_population` applies it to a population of designs (the Monte Carlo samples of
``synth export``) through one CasADi function per domain mapped over the designs, and
:meth:`Requirement.passes` tests that population with the rule of :attr:`synth.checks.Check.passed`
(:func:`synth.checks.meets`). Nothing else writes a requirement's formula or limit.

Adding a requirement is one ``Requirement(...)`` in :data:`DEFAULT` (or ``DEFAULT.extended(...)``
passed as ``registry=`` to :func:`synth.evaluate` and :func:`synth.solve`).

Sampling: by the symmetry of the layout (model.md section 1b) the force error is odd in q and the
spring loads, the energy and the stiffness are even, so the NLP samples 0..q_H (and 0..window); the
dense check covers the whole stroke.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth import loop, materials
from synth.checks import Check, meets
from synth.checks import margin as checks_margin
from synth.errors import ProblemError
from synth.jit import call_buffered, mapped
from synth.model import cam as cam_model
from synth.model import friction, layout, lsm, torsion_bar
from synth.model.design import (
    DESIGN_VECTOR_FIELDS,
    Design,
    design_from_vector,
    design_values,
    design_vector,
    groups_of,
    vector_size,
)

WHERE = ("point", "stroke", "window")
#: s of the smooth |x| of the hinge friction in the NLP (rates per radian): above the exact value by at most
#: s times the friction per unit rate, 1e-4 of it.
FRICTION_SMOOTHING = 1e-4
#: Round-off allowance of the inequality checks, as a fraction of their scale (1 ppm).
RTOL = 1e-6


def design_torque(problem):
    """Q_C = design_force * R, the torque that sizes the torsion bar (Eq. 33), N*m: every user of Q_C reads it
    here (:func:`synth.model.lsm.design_torque`)."""
    return lsm.design_torque(problem.requirements.design_force, problem.envelope.reel_radius)


@dataclass(frozen=True)
class Context:
    """The problem quantities requirement values use besides the design (floats or NLP parameters).

    Attributes
    ----------
    q_H : half stroke, rad;  window : half control window, rad
    Q_C : design torque design_force * R, N*m;  G : torsion-bar shear modulus, Pa
    pin_friction : mu * pin radius of the hinges ([hinges]; 0: ideal), m
    guide_friction : mu_g * c_t of the guide rods (0: none), 1
    smoothing : s of the smooth |x| in the hinge friction (:mod:`synth.model.friction`; 0: exact, the
        dense checks; the NLP's is :data:`FRICTION_SMOOTHING`)
    """

    q_H: object
    window: object
    Q_C: object
    G: object
    pin_friction: object = 0.0
    guide_friction: object = 0.0
    smoothing: object = 0.0

    FIELDS = ("q_H", "window", "Q_C", "G", "pin_friction", "guide_friction", "smoothing")

    @classmethod
    def of(cls, problem) -> Context:
        req = problem.requirements
        h = materials.hinge_friction_of(problem)
        return cls(
            req.stroke,
            req.control_window,
            design_torque(problem),
            problem.torsion_bar.shear_modulus,
            0.0 if h is None else h.pin_friction,
            0.0 if h is None else h.guide_friction,
        )

    def replace(self, **changes) -> Context:
        """A copy with some quantities changed (floats, or arrays of one value per design of a population)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def symbolic(cls, p) -> Context:
        """From a CasADi column of :attr:`FIELDS`."""
        return cls(*(p[i] for i in range(len(cls.FIELDS))))

    def vector(self) -> list:
        return [getattr(self, f) for f in self.FIELDS]


@dataclass(frozen=True)
class Requirement:
    """One requirement.

    Attributes
    ----------
    name : its name in every report
    value : ``value(design, q, ctx)``, the quantity (SI ``unit``); for ``halves``, a tuple (one value
        per spring half, equal when phi = 0); q is None for a point requirement
    sense : ``"<="``, ``">="``, ``"=="`` or ``"|<=|"``
    limit : ``limit(problem)``, SI, or None when the problem does not ask for it; a tuple of one limit per entry
        of the value where the spring groups have their own (``[springs] max_load_2``)
    unit : SI unit of value and limit
    equation : where it comes from (the paper's equation, model.md section)
    note : what it means, one line
    where : ``"point"``, ``"stroke"`` or ``"window"``
    aggregate : ``"worst"`` (every sample) or ``"rms"`` over the samples; or ``aggregate(problem)``
    relaxable : phase one may relax it (requirements); physics identities stay hard
    key : the problem-file key of the limit (suggestions name it)
    key_value : ``key_value(problem, limit)``: the key's SI value that gives that limit (default: the limit)
    scale : ``scale(problem)``: the NLP row scale, SI (default: the size of the limit)
    measure : the objective measure the requirement caps (``"force_error"``, ``"spring_energy"``): when
        the objective minimises that measure with the same aggregate, the NLP bounds its epigraph variable
    at_zero : sample q = 0 (False where the value is zero there by symmetry)
    halves : the value is a tuple over the two spring halves (of each spring group, in order)
    groups : the value is one per spring group (a tuple when there is more than one; a shared parameter's
        entries are the same expression, which the NLP takes once)
    sides : the value is a tuple over the two directions of motion of the built unit (never merged)
    rtol : round-off allowance as a fraction of the scale (equalities: the agreement required)
    limit_doc : where the limit comes from, in words (default: the key)
    entry_label : ``entry_label(design, i)``: entry i of the value in words (the check names the worst), or None
    layout : the value depends on the spring counts (:mod:`synth.model.layout`), so its functions are built for
        given counts

    Examples
    --------
    >>> from synth.requirements import DEFAULT
    >>> DEFAULT["stability"].sense  # doctest: +SKIP
    '>='
    """

    name: str
    value: Callable
    sense: str
    limit: Callable
    unit: str
    equation: str = ""
    note: str = ""
    where: str = "point"
    aggregate: str | Callable[..., str] = "worst"
    relaxable: bool = True
    key: str | None = None
    key_value: Callable | None = None
    scale: Callable | None = None
    measure: str | None = None
    at_zero: bool = True
    halves: bool = False
    groups: bool = False
    sides: bool = False
    rtol: float = RTOL
    limit_doc: str = ""
    entry_label: Callable | None = None
    layout: bool = False

    def __post_init__(self):
        if self.where not in WHERE:
            raise ValueError(f"{self.name}: where must be one of {WHERE}")

    def aggregate_for(self, problem) -> str:
        return self.aggregate(problem) if callable(self.aggregate) else self.aggregate

    def scale_for(self, problem, limit: float) -> float:
        s = self.scale(problem) if self.scale is not None else abs(limit)
        return float(s) if s and math.isfinite(s) else 1.0

    def tolerance(self, problem, limit) -> float:
        """Absolute round-off allowance, SI (of the largest, for one limit per entry)."""
        limit = float(np.max(np.abs(limit))) if isinstance(limit, (tuple, np.ndarray)) else limit
        if self.sense == "==":
            return self.rtol * max(abs(limit), 1e-300)
        return self.rtol * max(abs(limit), self.scale_for(problem, limit))

    def passes(self, problem, values):
        """Which values meet this (active) requirement (numpy bool array): the rule of
        :attr:`Check.passed` (:func:`synth.checks.meets`) with this requirement's limit and tolerance."""
        limit = self.limit(problem)
        if isinstance(limit, tuple):
            raise ProblemError(
                problem.path, self.key, f"one {self.name} limit for every spring group here", "one per group"
            )
        limit = float(limit)
        return meets(self.sense, np.asarray(values, float), limit, self.tolerance(problem, limit))

    def check(self, problem, value, at=None, multiplier=None, entry="", index: int = 0, key=None) -> Check:
        """The Check of a value of this requirement (SI); ``index``: the value's entry, whose limit applies where
        the requirement has one per entry (a spring group's own); ``key``: the problem-file key of that limit
        (default :attr:`key`)."""
        limit = self.limit(problem)
        if isinstance(limit, tuple):
            limit = limit[index]
        return Check(
            self.name,
            None if value is None else float(value),
            float(limit),
            self.sense,
            self.unit,
            self.equation,
            self.note,
            self.tolerance(problem, limit),
            multiplier,
            self.where,
            self.key if key is None else key,
            at,
            entry,
        )


@dataclass(frozen=True)
class Registry:
    """An ordered set of requirements with unique names.

    Attributes
    ----------
    requirements : tuple of Requirement
        In the order they are checked and reported.

    Examples
    --------
    >>> from synth.requirements import DEFAULT
    >>> "stability" in DEFAULT.names
    True
    """

    requirements: tuple = ()

    def __post_init__(self):
        names = [r.name for r in self.requirements]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate requirement names in {names}")

    def __iter__(self):
        return iter(self.requirements)

    def __len__(self):
        return len(self.requirements)

    def __getitem__(self, name: str) -> Requirement:
        for r in self.requirements:
            if r.name == name:
                return r
        raise KeyError(name)

    def __contains__(self, name) -> bool:
        return any(r.name == name for r in self.requirements)

    @property
    def names(self) -> tuple:
        return tuple(r.name for r in self.requirements)

    def extended(self, *requirements: Requirement) -> Registry:
        """A registry with more requirements (appended)."""
        return Registry(self.requirements + tuple(requirements))

    def without(self, *names: str) -> Registry:
        return Registry(tuple(r for r in self.requirements if r.name not in names))

    def active(self, problem) -> list:
        """The requirements this problem asks for, with their limits: [(Requirement, limit SI)]."""
        out = []
        for r in self.requirements:
            limit = r.limit(problem)
            if limit is not None:
                out.append((r, np.asarray(limit, float) if isinstance(limit, tuple) else float(limit)))
        return out


# -- objective measures -------------------------------------------------------------------------


@dataclass(frozen=True)
class Measure:
    """A quantity the objective may minimise (its epigraph variable is an NLP variable).

    value(design, q, ctx) over ``where``; ``absolute``: its size is |value|; ``sides``: the value is a tuple
    (the two directions of motion of the built unit), the measure the largest over both; ``reference(problem)``:
    the normalisation of the objective (README), SI.
    """

    name: str
    value: Callable
    unit: str
    reference: Callable
    where: str = "stroke"
    absolute: bool = False
    at_zero: bool = True
    sides: bool = False


def _force_reference(problem) -> float:
    """F_ref = 1 % of the rated force, N."""
    return 0.01 * problem.requirements.rated_force


def _energy_reference(problem) -> float:
    """E_ref = rated_force R q_H / 2: the ideal spring energy of a torsion bar at the no-reversal
    limit with min_force = rated_force, J."""
    req = problem.requirements
    return 0.5 * req.rated_force * problem.envelope.reel_radius * req.stroke


def _built_force_error(d, q, c):
    """(FE + H, FE - H): the built unit's force error in each direction of motion ([hinges]), N."""
    return friction.built_force_error(d, q, c.pin_friction, c.guide_friction, c.smoothing)


MEASURES = {
    "force_error": Measure(
        "force_error", lambda d, q, c: lsm.force_error(d, q), "N", _force_reference, absolute=True, at_zero=False
    ),
    "spring_energy": Measure("spring_energy", lambda d, q, c: lsm.spring_energy(d, q), "J", _energy_reference),
    "force_error_built": Measure(
        "force_error_built", _built_force_error, "N", _force_reference, absolute=True, sides=True
    ),
}


def objective_measures(problem) -> dict:
    """The measures the objective minimises, with their aggregates: {name: "worst" | "rms"}."""
    obj = problem.objective
    out = {}
    if obj.minimise in ("force_error", "weighted"):
        if obj.force_error_measure == "built":
            out["force_error_built"] = "worst"
        else:
            out["force_error"] = "worst" if obj.force_error_measure == "max" else "rms"
    if obj.minimise in ("spring_energy", "weighted"):
        out["spring_energy"] = "worst"
    return out


# -- the requirements of synth ------------------------------------------------------------------


def _force_scale(problem) -> float:
    return max(problem.requirements.rated_force, problem.springs.max_load)


def _length_scale(problem) -> float:
    return max(problem.envelope.e_max, 1e-3)


def _stiffness_scale(problem) -> float:
    req, env = problem.requirements, problem.envelope
    return max(abs(req.min_stiffness), 1e-3 * 0.1 * design_torque(problem) / req.stroke / env.reel_radius)


def _spring_loads(d, q, c):
    return lsm.spring_forces(d, q)


def _spring_limit(of_group: Callable) -> Callable:
    """A limit of ``[springs]`` (``of_group(max_load, load_window, max_compression)``): one number for every
    group, or with per-group keys one per entry of the spring values (two per group: its halves)."""

    def limit(p):
        spr = p.springs
        if not spr.group_limits:
            return of_group(spr.max_load, spr.load_window, spr.max_compression)
        return tuple(float(of_group(*spr.limits_of(g))) for g in range(1, len(spr.group_counts) + 1) for _ in range(2))

    return limit


def _compression_ratio(d, q, c):
    l0 = [g.l0 for g in d.groups for _ in range(2)]
    return tuple(delta / free for delta, free in zip(lsm.compression(d, q), l0))


def _radial_force_limit(p):
    """``springs.radial_force_max``, or 1 % of the rated force where a group has fewer than two springs in a plane
    (their sideways push on the shaft is not balanced by the layout), else not asked."""
    spr = p.springs
    if spr.radial_force_max is not None:
        return spr.radial_force_max
    if any((n // 2 if n % 2 == 0 else n) < 2 for n in spr.group_counts):
        return 0.01 * p.requirements.rated_force
    return None


def _per_group(of_group: Callable) -> Callable:
    """A requirement value ``of_group(group)`` of each spring group: a tuple over them when there is more than
    one, else the one value (the paper's layout: the same expression as before)."""

    def value(d, q, c):
        if not d.more_groups:
            return of_group(d)
        return tuple(of_group(g) for g in d.groups)

    return value


def _rms_if_asked(problem) -> str:
    return "rms" if problem.objective.force_error_measure == "rms" else "worst"


def _loop_low(problem):
    """The least K_ACFS(0) at which the model loop meets [verification] (:mod:`synth.loop`), N/rad."""
    w = loop.problem_window(problem)
    return None if w is None or w.low <= 0 or not math.isfinite(w.low) else w.low


def _loop_high(problem):
    """The largest K_ACFS(0) at which the model loop meets [verification] (:mod:`synth.loop`), N/rad."""
    w = loop.problem_window(problem)
    return None if w is None or not math.isfinite(w.high) else w.high


def _loop_stable_high(problem):
    """The largest K_ACFS at which the model loop, frozen there, settles (:func:`synth.loop.stable_window`), N/rad."""
    w = loop.stable_window(problem)
    return None if w is None or w.empty or not math.isfinite(w.high) else w.high


def _loop_key_value(key: str) -> Callable:
    """The value of a [verification] loop key (SI) that the loop has at a stiffness ``limit``: what
    relaxing that key to admit the stiffness means."""

    def value(problem, limit):
        return loop.limit_at(problem, key, limit)

    return value


def _fixed_end_hysteresis_limit(problem):
    """The fixed-end error allowed, where the hinges' friction makes the loop hunt across its band: with [hinges]
    (not ideal), [dynamics] and ``verification.steady_state_error_max``; else None."""
    h = problem.hinges
    if h is None or problem.dynamics is None or (h.bearing == "ideal" and h.guide != "rod"):
        return None
    return problem.verification.steady_state_error_max


def _stiffness_at_zero(d, q, c):
    return lsm.stiffness(d, 0.0)


DEFAULT = Registry(
    (
        Requirement(
            "required_force",
            lambda d, q, c: lsm.required_force(d),
            "==",
            lambda p: p.requirements.rated_force,
            "N",
            "Eq. 27, 40",
            "F_st = T' q_st / R equals the rated force",
            relaxable=False,
            key="requirements.rated_force",
            rtol=1e-3,
        ),
        Requirement(
            "torsion_bar_rate",
            lambda d, q, c: d.T_prime / torsion_bar.rate_from_geometry(c.G, d.d, d.L_tor),
            "==",
            lambda p: 1.0,
            "1",
            "Eq. 34",
            "T' / (G pi d^4 / (32 L_tor)): the rate agrees with the geometry",
            relaxable=False,
            rtol=1e-2,
            limit_doc="1, within 1 % (the NLP holds it exactly)",
        ),
        Requirement(
            "shear_stress",
            lambda d, q, c: torsion_bar.shear_stress(torsion_bar.peak_torque(c.Q_C, d.T_prime, c.q_H), d.d),
            "<=",
            lambda p: p.torsion_bar.allowable_shear_stress,
            "Pa",
            "Eq. 33",
            "16 (Q_C + T' q_H) / (pi d^3) <= tau_P",
            key="torsion_bar.allowable_shear_stress",
        ),
        Requirement(
            "torsion_bar_length",
            lambda d, q, c: d.L_tor,
            "<=",
            lambda p: p.envelope.torsion_bar_length_max,
            "m",
            "Eq. 35",
            "active length of the torsion bar",
            key="envelope.torsion_bar_length_max",
        ),
        Requirement(
            "no_torque_reversal",
            lambda d, q, c: d.T_prime * c.q_H / d.R,
            "<=",
            lambda p: p.requirements.min_force,
            "N",
            "Eq. 36 (generalised, model.md 3)",
            "T' q_H / R <= F_min: no torque reversal over the stroke at the smallest setting",
            key="requirements.min_force",
        ),
        Requirement(
            "e_max",
            _per_group(lambda g: g.e),
            "<=",
            lambda p: p.envelope.e_max,
            "m",
            "envelope",
            "outer hinge radius",
            key="envelope.e_max",
            groups=True,
        ),
        Requirement(
            "r_min",
            _per_group(lambda g: g.r),
            ">=",
            lambda p: p.envelope.r_min,
            "m",
            "envelope",
            "inner hinge radius",
            key="envelope.r_min",
            scale=_length_scale,
            groups=True,
        ),
        Requirement(
            "hinge_gap",
            _per_group(lambda g: g.e - g.r),
            ">=",
            lambda p: p.envelope.hinge_gap_min,
            "m",
            "envelope",
            "e - r",
            key="envelope.hinge_gap_min",
            scale=_length_scale,
            groups=True,
        ),
        Requirement(
            "installed_length",
            _per_group(lambda g: g.l0 - g.l_st),
            ">=",
            lambda p: 0.0,
            "m",
            "Eq. 24",
            "l0 - l_st: the spring is shorter than free at q = 0 (preload)",
            relaxable=False,
            scale=_length_scale,
            limit_doc="0",
            groups=True,
        ),
        Requirement(
            "stability",
            lambda d, q, c: lsm.stiffness(d, q),
            ">=",
            lambda p: p.requirements.min_stiffness,
            "N/rad",
            "Eq. 30-32",
            "K_ACFS over the control window",
            where="window",
            key="requirements.min_stiffness",
            scale=_stiffness_scale,
        ),
        Requirement(
            "loop_stiffness_min",
            _stiffness_at_zero,
            ">=",
            _loop_low,
            "N/rad",
            "Eq. 53, 61-62; model.md 6b",
            "K_ACFS(0) at least where the model loop (G1, [controller]) meets [verification]'s settling time",
            key="verification.settling_time_max",
            key_value=_loop_key_value("settling_time_max"),
            scale=_stiffness_scale,
            limit_doc="the low end of the model loop's stiffness window (synth.loop)",
        ),
        Requirement(
            "loop_stiffness_max",
            _stiffness_at_zero,
            "<=",
            _loop_high,
            "N/rad",
            "Eq. 53, 61-62; model.md 6b",
            "K_ACFS(0) at most where the model loop (G1, [controller]) meets [verification]'s margins",
            key="verification.phase_margin_min",
            key_value=_loop_key_value("phase_margin_min"),
            scale=_stiffness_scale,
            limit_doc="the high end of the model loop's stiffness window (synth.loop)",
        ),
        Requirement(
            "hysteresis_fixed_end",
            lambda d, q, c: friction.hysteresis(d, 0.0, c.pin_friction, c.guide_friction, c.smoothing),
            "<=",
            _fixed_end_hysteresis_limit,
            "N",
            "model.md 1c; the fixed-end limit cycle (synth simulate)",
            "H(0) at most the fixed-end error allowed: against a fixed end the loop limit-cycles across the hinges' "
            "friction band F_LSM +- H, so the force is held no closer than about H",
            key="verification.steady_state_error_max",
            scale=_force_scale,
            limit_doc="verification.steady_state_error_max, with [hinges] and [dynamics]",
        ),
        Requirement(
            "spring_load_min",
            _spring_loads,
            ">=",
            _spring_limit(lambda load, window, _: window[0] * load),
            "N",
            "section 2.2.6 step 6",
            "spring load over the stroke, low end of the load window",
            where="stroke",
            halves=True,
            key="springs.max_load",
            key_value=lambda p, lim: lim / p.springs.load_window[0],
            scale=_force_scale,
            limit_doc="springs.load_window[0] x springs.max_load",
        ),
        Requirement(
            "spring_load_max",
            _spring_loads,
            "<=",
            _spring_limit(lambda load, window, _: window[1] * load),
            "N",
            "section 2.2.6 step 6",
            "spring load over the stroke, high end of the load window",
            where="stroke",
            halves=True,
            key="springs.max_load",
            key_value=lambda p, lim: lim / p.springs.load_window[1],
            scale=_force_scale,
            limit_doc="springs.load_window[1] x springs.max_load",
        ),
        Requirement(
            "spring_compression",
            _compression_ratio,
            "<=",
            _spring_limit(lambda load, window, compression: compression),
            "1",
            "EN 13906-1 (least working length)",
            "largest compression over the stroke / free length",
            where="stroke",
            halves=True,
            key="springs.max_compression",
            scale=lambda p: 1.0,
        ),
        Requirement(
            "compression",
            lambda d, q, c: lsm.compression(d, q),
            ">=",
            lambda p: (
                0.0
                if any(p.springs.limits_of(g)[1][0] == 0 for g in range(1, len(p.springs.group_counts) + 1))
                else None
            ),
            "m",
            "Eq. 24",
            "springs in compression over the stroke (implied by spring_load_min when its fraction is > 0)",
            where="stroke",
            halves=True,
            relaxable=False,
            scale=_length_scale,
        ),
        Requirement(
            "spring_spacing",
            lambda d, q, c: layout.neighbour_distances(d, q),
            ">=",
            lambda p: p.springs.outer_diameter,
            "m",
            "packaging (synth.model.layout)",
            "least distance between the axes of neighbouring springs in a plane (every group's) over the stroke",
            where="stroke",
            key="springs.outer_diameter",
            scale=_length_scale,
            entry_label=lambda d, i: layout.pair_label(d, i),
            layout=True,
        ),
        Requirement(
            "shaft_radial_force",
            lambda d, q, c: layout.radial_force(d, q),
            "<=",
            _radial_force_limit,
            "N",
            "packaging (synth.model.layout)",
            "the springs' net sideways force on the disc over the stroke (zero for two or more springs of each group "
            "in each plane)",
            where="stroke",
            key="springs.radial_force_max",
            scale=_force_scale,
            layout=True,
            limit_doc="springs.radial_force_max; 1 % of the rated force for a layout with a group of fewer than two "
            "springs in a plane",
        ),
        Requirement(
            "hinge_order",
            lambda d, q, c: layout.order_margins(d),
            ">=",
            lambda p: 0.0 if p.springs.outer_diameter is not None else None,
            "rad",
            "packaging (synth.model.layout)",
            "each spring's inner hinge stays ahead of its neighbour's as the outer hinges are: the axes do not cross",
            key="springs.outer_diameter",
            scale=lambda p: 1.0,
            limit_doc="0 (with springs.outer_diameter)",
            entry_label=lambda d, i: layout.pair_label(d, i, 1),
            layout=True,
        ),
        Requirement(
            "max_force_error",
            MEASURES["force_error"].value,
            "|<=|",
            lambda p: p.requirements.max_force_error,
            "N",
            "Eq. 29",
            "|F - F_st| over the stroke",
            where="stroke",
            at_zero=False,
            key="requirements.max_force_error",
            scale=_force_scale,
            measure="force_error",
        ),
        Requirement(
            "max_force_error_window",
            MEASURES["force_error"].value,
            "|<=|",
            lambda p: p.requirements.max_force_error_window,
            "N",
            "Eq. 29",
            "|F - F_st| over the control window",
            where="window",
            at_zero=False,
            key="requirements.max_force_error_window",
            scale=_force_scale,
        ),
        Requirement(
            "max_force_error_built",
            _built_force_error,
            "|<=|",
            lambda p: p.requirements.max_force_error_built,
            "N",
            "Eq. 29 with the hinge friction (synth.model.friction)",
            "|F - F_st| + H over the stroke, both directions: the built unit with the bearings of [hinges]",
            where="stroke",
            key="requirements.max_force_error_built",
            scale=_force_scale,
            measure="force_error_built",
            sides=True,
        ),
        Requirement(
            "max_force_error_built_window",
            _built_force_error,
            "|<=|",
            lambda p: p.requirements.max_force_error_built_window,
            "N",
            "Eq. 29 with the hinge friction (synth.model.friction)",
            "|F - F_st| + H over the control window, both directions (built unit, [hinges])",
            where="window",
            key="requirements.max_force_error_built_window",
            scale=_force_scale,
            sides=True,
        ),
        Requirement(
            "spring_energy_cap",
            MEASURES["spring_energy"].value,
            "<=",
            lambda p: p.objective.spring_energy_max,
            "J",
            "Eq. 24; section 2.1",
            "spring energy over the stroke (epsilon cap)",
            where="stroke",
            key="objective.spring_energy_max",
            scale=_energy_reference,
            measure="spring_energy",
        ),
        Requirement(
            "force_error_cap",
            MEASURES["force_error"].value,
            "|<=|",
            lambda p: p.objective.force_error_max if p.objective.force_error_measure != "built" else None,
            "N",
            "Eq. 29",
            "force error measure over the stroke (epsilon cap; RMS when the measure is rms)",
            where="stroke",
            aggregate=_rms_if_asked,
            at_zero=False,
            key="objective.force_error_max",
            scale=_force_reference,
            measure="force_error",
        ),
        Requirement(
            "force_error_built_cap",
            _built_force_error,
            "|<=|",
            lambda p: p.objective.force_error_max if p.objective.force_error_measure == "built" else None,
            "N",
            "Eq. 29 with the hinge friction",
            "built force error |FE| + H over the stroke (epsilon cap; force_error_measure = built)",
            where="stroke",
            key="objective.force_error_max",
            scale=_force_reference,
            measure="force_error_built",
            sides=True,
        ),
    )
)


# -- numeric application on dense grids ---------------------------------------------------------


def grid(problem, where: str, points: int) -> np.ndarray:
    """Dense angles of a requirement's domain: the stroke or the control window (symmetric), rad."""
    half = problem.requirements.stroke if where == "stroke" else problem.requirements.control_window
    return np.linspace(-half, half, points)


def _entries(halves: bool, value) -> list:
    """The entries of a value: a tuple's (the halves, the groups, the sides), else the one value."""
    return list(value) if halves or isinstance(value, tuple) else [value]


def _structure(registry: Registry, where: str) -> tuple:
    """What the values function of ``where`` depends on: (name, value, halves) of its requirements. Limits,
    senses and keys do not enter it, so registries that differ only there (an export's part limits) share
    one function."""
    return tuple((r.name, r.value, r.halves or r.sides) for r in registry if r.where == where)


@functools.lru_cache(maxsize=64)
def _values_function_of(structure: tuple, where: str, n_groups: int = 1, counts: tuple | None = None) -> tuple:
    """The values function of a structure for designs of ``n_groups`` spring groups; with ``counts`` (the
    springs of each group), for those counts only (a layout requirement's value depends on them)."""
    q = ca.SX.sym("q")
    p = ca.SX.sym("p", vector_size(n_groups))
    c = ca.SX.sym("c", len(Context.FIELDS))
    design, ctx = design_from_vector(p, n_groups), Context.symbolic(c)
    if counts is not None:
        design = design.with_counts(counts)
    outs: list = []  # CasADi expressions
    slices: dict[str, tuple[int, int]] = {}
    for name, value, halves in structure:
        values = _entries(halves, value(design, None if where == "point" else q, ctx))
        slices[name] = (len(outs), len(outs) + len(values))
        outs.extend(values)
    f = ca.Function(
        f"requirements_{where}", [q, p, c], [ca.vertcat(*outs) if outs else ca.SX(0, 1)], {"cse": True}
    )  # requirements sharing a value (the loads, the force error) compute it once
    return f, slices


def _asks_layout(problem, registry: Registry) -> bool:
    """Whether the problem asks for a layout requirement of ``registry`` (only their limits are computed: the
    others', the loop's window among them, are not needed to know it)."""
    return any(r.layout and r.limit(problem) is not None for r in registry)


def counts_for(problem, design: Design, registry: Registry) -> tuple | None:
    """The design's spring counts when the problem asks for a layout requirement of ``registry`` (its values are
    built for them), else None (a layout requirement then has no entries: the counts of a design vector are
    symbols)."""
    if not _asks_layout(problem, registry):
        return None
    return tuple(int(round(float(g.count))) for g in design.groups)


def _values_function(registry: Registry, where: str, n_groups: int = 1, counts: tuple | None = None) -> tuple:
    """One CasADi Function of (q, design vector, context) giving every value of ``where``'s requirements,
    and each requirement's rows: (function, {name: (first, end)}), for designs of ``n_groups`` spring groups
    (of ``counts`` springs, where a layout requirement needs them)."""
    return _values_function_of(_structure(registry, where), where, n_groups, counts)


@functools.lru_cache(maxsize=64)
def _mapped_values_of(structure: tuple, where: str, n: int, n_groups: int = 1, counts=None) -> ca.Function:

    return mapped(_values_function_of(structure, where, n_groups, counts)[0], n)


def _mapped_values(registry: Registry, where: str, n: int, n_groups: int = 1, counts=None) -> ca.Function:
    """The values function mapped over ``n`` angles (its body compiled to C where that works)."""
    return _mapped_values_of(_structure(registry, where), where, n, n_groups, counts)


def _dense_values(registry, where, design: Design, ctx: Context, q: np.ndarray, counts: tuple | None = None):
    n_groups = groups_of(design)
    f, slices = _values_function(registry, where, n_groups, counts)
    if not slices:
        return {}, slices
    if where == "point":
        out = np.asarray(f(0.0, design_vector(design), ctx.vector()), float).reshape(-1, 1)
    else:
        F = _mapped_values(registry, where, q.size, n_groups, counts)
        p = np.array(design_values(design), float)  # no DM on the way
        out = call_buffered(F, [q.reshape(1, -1), p, ctx.vector()])[0]
    return out, slices


def _worst(sense: str, values: np.ndarray):
    """(index of the worst sample, the worst value, index of its entry) of an (entries x points) array."""
    key = {"<=": values, ">=": -values, "|<=|": np.abs(values), "==": np.abs(values)}[sense]
    flat = int(np.argmax(key))
    i, j = np.unravel_index(flat, values.shape)
    return j, float(values[i, j]), int(i)


def _least_margin(sense: str, values: np.ndarray, limits: np.ndarray) -> tuple:
    """(sample, entry) of an (entries x points) array where its limits (one per entry) are met by the least."""
    room = checks_margin(sense, values, limits.reshape(-1, 1))
    i, j = np.unravel_index(int(np.argmin(room)), room.shape)
    return int(j), int(i)


def _label(r: Requirement, design: Design, entry: int, entries: int, own_limits: bool = False) -> str:
    """The requirement's worst entry in words, where it names its entries and has more than one; with a limit
    per entry (a spring group's own), the entry's group."""
    if r.entry_label is not None and entries > 1:
        return r.entry_label(design, entry)
    return f"group {lsm.group_of_entry(design)[entry]}" if own_limits else ""


def evaluate_checks(problem, design: Design, points: int = 2001, registry: Registry = DEFAULT) -> tuple:
    """Every requirement the problem asks for, checked on dense grids (``points`` over the stroke and
    over the control window); the worst sample's angle is kept in ``Check.at``."""
    ctx = Context.of(problem)
    grids = {w: grid(problem, w, points) for w in ("stroke", "window")}
    counts = counts_for(problem, design, registry)
    values = {w: _dense_values(registry, w, design, ctx, grids.get(w, np.zeros(1)), counts) for w in WHERE}
    checks = []
    for r, _limit in registry.active(problem):
        out, slices = values[r.where]
        a, b = slices[r.name]
        v = out[a:b]
        if r.where == "point":
            j, worst, i = _worst(r.sense, v)
            checks.append(r.check(problem, worst, entry=_label(r, design, i, v.shape[0])))
            continue
        q = grids[r.where]
        if r.aggregate_for(problem) == "rms":
            checks.append(r.check(problem, float(np.sqrt(np.mean(v**2)))))
        elif isinstance(_limit, np.ndarray):  # one limit per entry: the entry of least margin
            j, i = _least_margin(r.sense, v, _limit)
            label = _label(r, design, i, v.shape[0], own_limits=True)
            own = f"{r.key}_{lsm.group_of_entry(design)[i]}" if r.key else None  # the group's key (max_load_2)
            checks.append(r.check(problem, float(v[i, j]), at=float(q[j]), entry=label, index=i, key=own))
        else:
            j, worst, i = _worst(r.sense, v)
            checks.append(r.check(problem, worst, at=float(q[j]), entry=_label(r, design, i, v.shape[0])))
    return tuple(checks)


# -- numeric application to a population of designs ------------------------------------------------
#: Points of the dense grids of :func:`evaluate_checks` (and the default of :func:`evaluate_population`).
DENSE_POINTS = 2001
#: Up to this many angles a population function inlines the values at each angle (SX); above, it loops.
_INLINE_ANGLES = 64


def _reduction(structure: tuple) -> tuple:
    """(name, value, halves, sense, rms) of a population function: the values and how each is reduced
    over the angles (its worst sample by its sense; and its RMS where the aggregate may be "rms")."""
    return tuple((r.name, r.value, r.halves or r.sides, r.sense, r.aggregate != "worst") for r in structure)


@functools.lru_cache(maxsize=64)
def _population_function(reduction: tuple, where: str, m: int, n_groups: int = 1, counts=None) -> tuple:
    """Per design: each requirement's worst value over ``m`` angles (a column input), then the RMS of those
    that may take it; built on the values function of ``where`` mapped over the angles. Returns
    (function, {name: row of the worst}, {name: row of the RMS})."""
    f, slices = _values_function_of(tuple(r[:3] for r in reduction), where, n_groups, counts)
    q = ca.MX.sym("q", m)
    p = ca.MX.sym("p", vector_size(n_groups))
    c = ca.MX.sym("c", len(Context.FIELDS))
    values = f(0.0, p, c) if where == "point" else f.map(m)(q.T, p, c)
    worst: list = []
    rms: list = []
    rows_worst: dict = {}
    rows_rms: dict = {}
    for name, _value, _halves, sense, with_rms in reduction:
        a, b = slices[name]
        if a == b:  # no entries (a layout requirement without the counts): not a number
            rows_worst[name] = len(worst)
            worst.append(ca.MX(np.nan))
            if with_rms:
                rows_rms[name] = len(worst) + len(rms)
                rms.append(ca.MX(np.nan))
            continue
        block = values[a:b, :]
        hi, lo = ca.mmax(block), ca.mmin(block)
        rows_worst[name] = len(worst)
        worst.append({"<=": hi, ">=": lo}.get(sense, ca.if_else(ca.fabs(hi) > ca.fabs(lo), hi, lo)))
        if with_rms:
            rows_rms[name] = len(worst) + len(rms)
            rms.append(ca.sqrt(ca.sumsqr(block) / block.numel()))
    g = ca.Function(f"population_{where}_{m}", [q, p, c], [ca.vertcat(*worst, *rms)])
    if m <= _INLINE_ANGLES:  # a few angles: the values at each inlined (SX), what they share computed once
        e = g.expand()
        g = ca.Function(g.name(), e.sx_in(), e.call(e.sx_in()), {"cse": True})
    return g, rows_worst, rows_rms


@functools.lru_cache(maxsize=64)
def _mapped_population(reduction: tuple, where: str, m: int, n: int, n_groups: int = 1, counts=None) -> ca.Function:

    return mapped(_population_function(reduction, where, m, n_groups, counts)[0], n)


def _design_matrix(designs) -> np.ndarray:
    """A (fields x n) design matrix (:func:`~synth.model.design.design_values` order) from a Design, a list of
    them (of one number of spring groups) or a matrix."""
    if isinstance(designs, Design):
        designs = [designs]
    if isinstance(designs, (list, tuple)):
        if len({groups_of(d) for d in designs}) > 1:
            raise ValueError("designs: a population of one number of spring groups")
        return np.array([[float(v) for v in design_values(d)] for d in designs]).T
    out = np.asarray(designs, float)
    extra = (out.shape[0] - len(DESIGN_VECTOR_FIELDS)) if out.ndim == 2 else -1
    if extra < 0 or extra % (vector_size(2) - vector_size(1)):
        raise ValueError(f"designs: expected a ({len(DESIGN_VECTOR_FIELDS)} x n) matrix, not {out.shape}")
    return out


def _counts_of_matrix(P: np.ndarray, n_groups: int) -> tuple:
    """The spring counts of every design of a matrix (one for all: a layout requirement is built for them)."""
    base, per_group = len(DESIGN_VECTOR_FIELDS), vector_size(2) - vector_size(1)
    rows = [DESIGN_VECTOR_FIELDS.index("n_springs")] + [base + j * per_group for j in range(n_groups - 1)]
    counts = np.rint(P[rows, :]).astype(int)
    if np.any(counts != counts[:, :1]):
        raise ValueError("designs: a population of one spring layout (the same counts) for the packaging checks")
    return tuple(int(n) for n in counts[:, 0])


def _groups_of_matrix(P: np.ndarray) -> int:
    per_group = vector_size(2) - vector_size(1)
    return 1 + (P.shape[0] - len(DESIGN_VECTOR_FIELDS)) // per_group


def evaluate_population(
    problem, designs, points=DENSE_POINTS, registry: Registry = DEFAULT, context: Context | None = None
) -> dict:
    """Every requirement of ``registry`` for a population of designs: {name: value per design, (n,)}.

    The value is what :func:`evaluate_checks` would check for that design: the worst sample over the
    requirement's domain by its sense (the signed value of largest size for ``"|<=|"``), or the RMS
    over it where the problem asks for that aggregate; active or not (limits do not enter). One CasADi
    function per domain (the registry's values mapped over the angles, reduced), mapped over the
    designs, compiled to C where that works.

    Parameters
    ----------
    designs : a (fields x n) matrix in :data:`DESIGN_VECTOR_FIELDS` order, a Design or a list of them
    points : points of the symmetric dense grids (:func:`grid`), or {"stroke": angles, "window": angles}
        (e.g. 0..q_H only: the force error is odd and the loads of the two halves mirror each other)
    context : the problem quantities (default ``Context.of(problem)``); a field may be an array of one
        value per design (e.g. each sample's shear modulus G)
    """

    P = _design_matrix(designs)
    n = P.shape[1]
    layout_asked = _asks_layout(problem, registry)
    for r, limit in registry.active(problem):
        if isinstance(limit, np.ndarray):
            raise ProblemError(
                problem.path,
                r.key,
                "one limit for every spring group (the population checks of export and tolerances take one)",
                f"{r.name} per group",
            )
    ctx = Context.of(problem) if context is None else context
    quantities = [np.asarray(v, float) for v in ctx.vector()]
    if all(v.ndim == 0 for v in quantities):
        C = np.array(quantities).reshape(-1, 1)  # one context for every design
    else:
        C = np.array([np.broadcast_to(v, (n,)) for v in quantities])
    out = {}
    for where in WHERE:
        reqs = [r for r in registry if r.where == where]
        if not reqs:
            continue
        if where == "point":
            q = np.zeros(1)
        elif isinstance(points, dict):
            q = np.asarray(points[where], float).ravel()
        else:
            q = grid(problem, where, int(points))
        reduction = _reduction(tuple(reqs))
        n_groups = _groups_of_matrix(P)
        counts = _counts_of_matrix(P, n_groups) if layout_asked else None
        _, rows_worst, rows_rms = _population_function(reduction, where, q.size, n_groups, counts)
        F = _mapped_population(reduction, where, q.size, n, n_groups, counts)
        V = call_buffered(F, [q.reshape(-1, 1), P, C])[0]
        for r in reqs:
            rms = where != "point" and r.aggregate_for(problem) == "rms"
            out[r.name] = np.array(V[rows_rms[r.name] if rms else rows_worst[r.name]])
    return out


def population_passes(problem, values: dict, registry: Registry = DEFAULT, skip=()) -> dict:
    """{name: which designs meet it (bool, (n,))} for every active requirement of ``registry`` (those of
    ``skip`` aside), from :func:`evaluate_population`'s values, by :meth:`Requirement.passes`."""
    return {r.name: r.passes(problem, values[r.name]) for r, _limit in registry.active(problem) if r.name not in skip}


# -- the cam LSM (issue 22) --------------------------------------------------------------------------------
@dataclass(frozen=True)
class CamContext:
    """The problem quantities the cam's requirement values use besides the design: those of :class:`Context`
    the torsion bar's requirements read, and the least cam surface radius, SI."""

    q_H: object
    window: object
    Q_C: object
    G: object
    min_radius: object

    @classmethod
    def of(cls, problem) -> CamContext:
        req = problem.requirements
        return cls(
            req.stroke,
            req.control_window,
            design_torque(problem),
            problem.torsion_bar.shear_modulus,
            problem.cam.min_radius,
        )


def _cam_force_scale(problem) -> float:
    return max(problem.requirements.rated_force, problem.cam.follower_max_load or 0.0)


def _cam_fixed_end_hysteresis_limit(problem):
    """The fixed-end error allowed, as the springs' (:func:`_fixed_end_hysteresis_limit`): with the rollers' or
    guides' friction of ``[cam]`` (a coefficient above 0), [dynamics] and ``verification.steady_state_error_max``;
    else None."""
    if problem.dynamics is None or not any(v > 0 for v in problem.cam.friction_fields().values()):
        return None
    return problem.verification.steady_state_error_max


def _cam_follower_limit(side: int) -> Callable:
    def limit(p):
        spec = p.cam
        return None if spec.follower_max_load is None else spec.follower_load_window[side] * spec.follower_max_load

    return limit


#: The requirements of the cam LSM: the torsion bar's as the springs' LSM, the force law's from the cam's model
#: (:mod:`synth.model.cam`), and the cam's own (pressure angle, undercut, cutter radius, contact stress,
#: follower loads, envelope). Values take the angles as numbers (the spline's weights are computed for them).
CAM = Registry(
    tuple(DEFAULT[n] for n in ("required_force", "torsion_bar_rate", "shear_stress", "torsion_bar_length"))
    + (
        DEFAULT["no_torque_reversal"],
        dataclasses.replace(DEFAULT["stability"], value=lambda d, q, c: cam_model.stiffness(d, q)),
        dataclasses.replace(DEFAULT["loop_stiffness_min"], value=lambda d, q, c: cam_model.stiffness(d, [0.0])),
        dataclasses.replace(DEFAULT["loop_stiffness_max"], value=lambda d, q, c: cam_model.stiffness(d, [0.0])),
        Requirement(
            "loop_stiffness_stable",
            lambda d, q, c: cam_model.stiffness(d, q),
            "<=",
            _loop_stable_high,
            "N/rad",
            "Eq. 53, 61-62; model.md 6b",
            "K_ACFS over the stroke at most where the model loop, frozen at that angle, still settles: a cam's "
            "stiffness need not rise smoothly from K(0), as the springs' does",
            where="stroke",
            key="verification.settling_time_max",
            key_value=_loop_key_value("settling_time_max"),
            scale=_stiffness_scale,
            limit_doc="the top of the stiffnesses at which the model loop settles within "
            "verification.settling_time_max (synth.loop.stable_window)",
        ),
        dataclasses.replace(
            DEFAULT["max_force_error"], value=lambda d, q, c: cam_model.force_error(d, q), scale=_cam_force_scale
        ),
        dataclasses.replace(
            DEFAULT["max_force_error_window"], value=lambda d, q, c: cam_model.force_error(d, q), scale=_cam_force_scale
        ),
        dataclasses.replace(DEFAULT["spring_energy_cap"], value=lambda d, q, c: cam_model.spring_energy(d, q)),
        dataclasses.replace(
            DEFAULT["hysteresis_fixed_end"],
            value=lambda d, q, c: cam_model.hysteresis(d, [0.0]),
            limit=_cam_fixed_end_hysteresis_limit,
            equation="model.md 1e (the cam's friction); the fixed-end limit cycle (synth simulate)",
            note="H(0) at most the fixed-end error allowed: against a fixed end the loop limit-cycles across the "
            "rollers' friction band F_LSM +- H, so the force is held no closer than about H",
            scale=_cam_force_scale,
            limit_doc="verification.steady_state_error_max, with the [cam] friction and [dynamics]",
        ),
        Requirement(
            "energy_ratio",
            lambda d, q, c: cam_model.spring_energy(d, q) / cam_model.ideal_energy(d),
            "<=",
            lambda p: p.cam.energy_ratio_max,
            "1",
            "section 2.1 (the ideal bound T' q_H^2 / 2)",
            "the followers' spring energy over the ideal bound of the design's own torsion bar, over the stroke",
            where="stroke",
            key="cam.energy_ratio_max",
            scale=lambda p: 1.0,
        ),
        Requirement(
            "pressure_angle",
            lambda d, q, c: cam_model.pressure_angle(d, q),
            "<=",
            lambda p: p.cam.pressure_angle_max,
            "rad",
            "synth.model.cam (tan alpha = |s'| / rho)",
            "pressure angle of the followers over the stroke",
            where="stroke",
            key="cam.pressure_angle_max",
            scale=lambda p: 1.0,
        ),
        Requirement(
            "cam_undercut",
            lambda d, q, c: cam_model.undercut_margin(d, q),
            ">=",
            lambda p: 0.0,
            "1",
            "synth.model.cam (1 - r_r kappa)",
            "the roller fits the pitch curve: its radius of curvature above the roller's (no undercut)",
            where="stroke",
            relaxable=False,
            scale=lambda p: 1.0,
            limit_doc="0",
        ),
        Requirement(
            "cam_min_radius",
            lambda d, q, c: 1 - (d.roller_radius + c.min_radius) * cam_model.pitch_curvature(d, q),
            ">=",
            lambda p: 0.0,
            "1",
            "synth.model.cam (1 - (r_r + rho_min) kappa)",
            "the cam surface's radius, 1/kappa - r_r where convex, at least cam.min_radius (the cutter's)",
            where="stroke",
            key="cam.min_radius",
            scale=lambda p: 1.0,
            limit_doc="0 (the radius at least cam.min_radius)",
        ),
        Requirement(
            "contact_stress",
            lambda d, q, c: cam_model.contact_stress(d, q),
            "<=",
            lambda p: p.cam.contact_stress_max,
            "Pa",
            "Hertz line contact (synth.model.cam)",
            "the roller's contact pressure on the cam over the stroke",
            where="stroke",
            key="cam.contact_stress_max",
        ),
        Requirement(
            "follower_load_min",
            lambda d, q, c: cam_model.follower_forces(d, q),
            ">=",
            _cam_follower_limit(0),
            "N",
            "EN 13906-1 (the follower spring's working loads)",
            "follower spring load over the stroke, low end of its window",
            where="stroke",
            key="cam.follower_max_load",
            scale=_cam_force_scale,
        ),
        Requirement(
            "follower_load_max",
            lambda d, q, c: cam_model.follower_forces(d, q),
            "<=",
            _cam_follower_limit(1),
            "N",
            "EN 13906-1 (the follower spring's working loads)",
            "follower spring load over the stroke, high end of its window",
            where="stroke",
            key="cam.follower_max_load",
            scale=_cam_force_scale,
        ),
        Requirement(
            "roller_clearance",
            lambda d, q, c: cam_model.roller_clearance(d, q),
            ">=",
            lambda p: 0.0,
            "m",
            "synth.model.cam",
            "the gap between neighbouring followers' rollers over the stroke",
            where="stroke",
            relaxable=False,
            scale=_length_scale,
            limit_doc="0",
        ),
        Requirement(
            "cam_envelope",
            lambda d, q, c: cam_model.pitch_radius(d, q) + d.roller_radius,
            "<=",
            lambda p: p.envelope.e_max,
            "m",
            "envelope",
            "the rollers' outer edge over the stroke (pitch radius + r_r)",
            where="stroke",
            key="envelope.e_max",
            scale=_length_scale,
        ),
        Requirement(
            "cam_lift",
            lambda d, q, c: cam_model.lift_at(d, q)[0],
            ">=",
            lambda p: 0.0,
            "m",
            "synth.model.cam",
            "the lift over the base circle (the base circle is the cam's least radius)",
            where="stroke",
            relaxable=False,
            scale=_length_scale,
            limit_doc="0",
        ),
    )
)


def cam_checks(problem, design, points: int = DENSE_POINTS, registry: Registry = CAM) -> tuple:
    """Every requirement of the cam problem, checked on dense grids (``points`` over the stroke and the control
    window); the worst sample's angle in ``Check.at``."""
    ctx = CamContext.of(problem)
    out = []
    for r, _limit in registry.active(problem):
        q = grid(problem, r.where, points) if r.where != "point" else np.zeros(1)
        v = np.atleast_1d(np.asarray(ca.evalf(ca.DM(r.value(design, q, ctx))), float).ravel())
        if r.where == "point":
            out.append(r.check(problem, float(v[0])))
            continue
        if r.aggregate_for(problem) == "rms":
            out.append(r.check(problem, float(np.sqrt(np.mean(v**2)))))
            continue
        j, worst, _ = _worst(r.sense, v.reshape(1, -1))
        out.append(r.check(problem, worst, at=float(q[j])))
    return tuple(out)
