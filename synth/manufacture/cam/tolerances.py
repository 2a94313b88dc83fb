"""What the cam's tolerance analysis draws: the drawn bands of the built cam and the analysis' settings.

**Tolerances** (:func:`tolerance_spec`, the sheet's ``tolerances``: :func:`drawn_tolerances`;
:data:`TOLERANCE_MODEL`). Each sample of the Monte Carlo (:mod:`synth.manufacture.cam.montecarlo`) is a built
unit: the profile's form error (:data:`PROFILE_TOLERANCE`, a drawing requirement: an even deviation of the lift,
the spline through independent draws at :data:`FORM_POINTS` control angles, added to the knots, every lobe
alike), the roller's radius (h6), the follower springs' rate (+-5 %, drawing requirement), the setting of their
installed length (the preload c0, ``[tolerances] l_st``, +-0.1 mm), the bar's d (h9), L_tor (js13) and G
(+-2 %), ``[tolerances]``'s bands of ``G``, ``k``, ``d``, ``L_tor`` and ``l_st`` replacing the defaults; the
``[tolerances]`` samples, seed and distribution as the springs' analysis draws them.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from synth.errors import ProblemError
from synth.manufacture import relaxation as relax
from synth.manufacture import tolerances as tol
from synth.manufacture.cam.common import column
from synth.manufacture.springs import SpringDesign, SpringService
from synth.manufacture.stock import iso286_it
from synth.model import cam as cam_model
from synth.model import spring as en13906
from synth.optimise import cam as cam_opt
from synth.problem.cam import CamProblem
from synth.requirements import CAM, Registry

#: Control angles of the profile's form error over 0..q_H, evenly spaced (the even spline of synth.model.cam through
#: them): its shortest half-wave is q_H / (FORM_POINTS - 1), whatever the design's knots.
FORM_POINTS = 5
#: The profile's form tolerance on radius unless another is asked for, +-m, and what it is.
PROFILE_TOLERANCE = 10e-6
PROFILE_SOURCE = (
    "drawing requirement: the cam surface within +-0.01 mm of cam_profile.csv on radius over each lobe's stroke "
    "(a line-profile tolerance of 0.02 mm, ISO 1101; a ground cam, check with the grinder)"
)
#: The roller's diameter tolerance (ISO 286-1 h6, below the nominal), and what it is.
ROLLER_SOURCE = (
    "drawing requirement: the roller's diameter ground h6 (ISO 286-1; IT6 = IT9 / 4, the standard's 10 i against "
    "40 i), the radius band half of it; a track roller's outer ring is made to a tolerance of this order (check the "
    "maker's catalogue)"
)


def roller_it(diameter: float) -> float:
    """IT6 of ISO 286-1 for a diameter (m): IT9 / 4 (the standard tolerance factor's 10 i against 40 i), m."""
    return iso286_it(diameter, 9) / 4


SETTING_SOURCE = (
    "+-0.1 mm setting of the follower spring's installed length at q = 0 (the preload c0: shims, as the springs' "
    "l_st setting of section 2.3.3; estimate, check)"
)
#: The drawn quantities besides the form error, in order, and the [tolerances] key each takes its band from.
SCALARS = ("roller_radius", "k", "preload_setting", "d", "L_tor", "G")
TOLERANCE_KEYS = {"k": "k", "preload_setting": "l_st", "d": "d", "L_tor": "L_tor", "G": "G"}
#: The [tolerances] bands of the springs' LSM that a cam has no part for.
NOT_CAM_BANDS = ("l0", "e", "r", "phi", "preload", "hinge_position")
#: Angles of the analysis: over 0..q_H and over 0..control window (the form error is even in q, as the lift).
STROKE_POINTS = 61
WINDOW_POINTS = 21
#: The model of the analysis, in words (the sheet's ``tolerance_analysis.model``).
TOLERANCE_MODEL = (
    "each sample a built unit: the profile's form error an even deviation of the lift, the spline through "
    f"independent draws at {FORM_POINTS} control angles over 0..q_H (each within the form tolerance), added to the "
    "lift's knots, every lobe alike (one grinding setup: conservative, as the springs' one lot); the roller's radius "
    "r_r + dr, which moves the roller centre by dr / cos(alpha) (the lift's knots by dr (1/cos(alpha) - 1), the "
    "compression by dr; first order); the follower springs' rate (all alike); the setting of their installed length "
    "at q = 0; the torsion bar's d (h9), L_tor (js13) and G, which give T'. As built: the preload as the sheet "
    "sets it plus the setting error, q_st as designed. Adjusted (section 2.3.4, as the springs' LSM's l_st): q_st "
    "set for the rated force, and c0 set for the design's K_ACFS(0) on the unit's own K (affine in c0: exact), "
    "moved where needed into the range that meets min_stiffness over the window and the loop's window on K(0) "
    "aimed inside by the setting tolerance (half way where there is no room), then the setting error. Relaxed: the "
    "adjusted unit after the follower springs' relaxation until the next re-adjustment (a loss of force at every "
    "length, c0 shorter by the loss / k)"
)


@dataclass(frozen=True, eq=False)
class CamToleranceSpec:
    """What the cam's tolerance analysis takes (SI).

    Attributes
    ----------
    design : the realised design (the follower spring's rate, the preload as set, the profile's knots)
    problem : the acceptance problem (the realised problem: the spring's F_max as ``cam.follower_max_load``;
        ``requirements.max_force_error`` = ``[tolerances] max_force_error`` where that is given)
    form : the profile's form tolerance (a :class:`~synth.manufacture.tolerances.Band`, nominal 0), drawn at
        ``form_points`` control angles;  bands : one Band per :data:`SCALARS` quantity
    distribution, samples, seed : the Monte Carlo's;  yield_min : the verdict's
    relaxation : the follower springs' relaxation (:class:`synth.manufacture.relaxation.Relaxation`) or None
    registry : the requirements a sample is accepted by and measured with (:data:`synth.requirements.CAM`)
    """

    design: cam_model.CamDesign
    problem: CamProblem
    form: tol.Band
    bands: tuple
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0
    yield_min: float = 0.99
    relaxation: relax.Relaxation | None = None
    registry: Registry = CAM
    form_points: int = FORM_POINTS

    @property
    def names(self) -> tuple:
        """The drawn rows: ``form_1`` .. the form error's control values, then :data:`SCALARS`."""
        return tuple(f"form_{j + 1}" for j in range(self.form_points)) + SCALARS

    @property
    def draws(self) -> tuple:
        """One Band per drawn row."""
        return (self.form,) * self.form_points + tuple(self.bands)

    def band(self, name: str) -> tol.Band:
        return self.bands[SCALARS.index(name)] if name in SCALARS else self.form

    @property
    def lower(self) -> np.ndarray:
        """The drawn rows' lower deviations (:attr:`draws`' order), SI."""
        return tol.band_limits(self.draws)[0]

    @property
    def upper(self) -> np.ndarray:
        return tol.band_limits(self.draws)[1]

    @functools.cached_property
    def variables(self) -> tuple:
        """The design vector's fields (the cam NLP's, :func:`synth.optimise.cam.names_of`)."""
        return cam_opt.names_of(
            self.problem.replace(cam=dataclasses.replace(self.problem.cam, profile_points=self.knots))
        )

    @property
    def knots(self) -> int:
        return len(self.design.lift)

    @functools.cached_property
    def angles(self) -> dict:
        req = self.problem.requirements
        return {
            "stroke": np.linspace(0.0, req.stroke, STROKE_POINTS),
            "window": np.linspace(0.0, req.control_window, WINDOW_POINTS),
        }

    @functools.cached_property
    def form_map(self) -> np.ndarray:
        """(knots x form_points): the form error at the design's knots of its values at the control angles."""
        return cam_model.spline_weights(self.form_points, cam_model.knots(self.knots))[0]

    @functools.cached_property
    def secant(self) -> np.ndarray:
        """1 / cos(alpha) - 1 at the design's knots: a roller larger by dr lifts them by dr times this."""
        alpha = column(cam_model.pressure_angle(self.design, cam_model.knots(self.knots) * float(self.design.stroke)))
        return 1 / np.cos(alpha) - 1

    @functools.cached_property
    def target(self) -> float:
        """K_ACFS(0) the adjustment aims at: the realised design's (the sheet's), N/rad."""
        return float(column(cam_model.stiffness(self.design, [0.0]))[0])

    def limit(self, name: str):
        """The limit of an active requirement of the registry (SI), None when not asked for."""
        r = self.registry[name] if name in self.registry else None
        value = None if r is None else r.limit(self.problem)
        return None if value is None else float(value)


def _band_from(problem, key: str, nominal: float, default: tuple) -> tuple:
    """(lower, upper, source) of a band: ``[tolerances] key`` where given, else ``default``."""
    band = problem.base.tolerances.bands.get(key)
    if band is None:
        return default
    lo, hi = band.absolute(nominal)
    return float(lo), float(hi), "problem file [tolerances]" + (" (relative)" if band.relative else "")


def tolerance_spec(
    problem: CamProblem,
    design: cam_model.CamDesign,
    spring: SpringDesign,
    service: SpringService,
    profile_tolerance: float | None = None,
    roller_tolerance: tuple | None = None,
    samples: int | None = None,
    seed: int | None = None,
    form_points: int = FORM_POINTS,
) -> CamToleranceSpec:
    """The tolerance analysis of a realised cam (its problem, design, follower spring and service): the bands of
    ``[tolerances]`` that apply to a cam (``G``, ``k``, ``d``, ``L_tor``, and ``l_st`` for the follower springs'
    installed length, the preload's setting; the springs' defaults otherwise: G +-2 %, d h9, L_tor js13, the rate
    +-5 % (drawing requirement), the setting +-0.1 mm), the profile's form tolerance (``profile_tolerance``, +-m;
    default :data:`PROFILE_TOLERANCE`) and the roller radius' band (``roller_tolerance``, (lower, upper) m; default
    half of h6 on the diameter), the Monte Carlo settings of ``[tolerances]`` (``samples``, ``seed``: overrides).

    Raises
    ------
    ProblemError
        When ``[tolerances]`` gives a band of the springs' LSM that a cam has no part for (l0, e, r, phi, preload,
        hinge_position).
    """
    t = problem.base.tolerances
    for key in NOT_CAM_BANDS:
        if key in t.bands:
            raise ProblemError(
                problem.path,
                f"tolerances.{key}",
                "a band of the cam's parts (G, k, d, L_tor; l_st: the follower springs' installed length)",
                f"{key}, a part of the springs' LSM",
            )
    g = problem.torsion_bar.shear_modulus
    form = PROFILE_TOLERANCE if profile_tolerance is None else float(profile_tolerance)
    form_source = PROFILE_SOURCE if profile_tolerance is None else "the analysis' argument profile_tolerance"
    r_r = float(design.roller_radius)
    if roller_tolerance is None:
        roller = (-roller_it(2 * r_r) / 2, 0.0, ROLLER_SOURCE)
    else:
        roller = (float(roller_tolerance[0]), float(roller_tolerance[1]), "the analysis' argument roller_tolerance")
    rate = float(spring.rate)
    defaults = {
        "k": (-tol.RATE_TOLERANCE * rate, tol.RATE_TOLERANCE * rate, tol.RATE_TOLERANCE_SOURCE),
        "preload_setting": (-0.1e-3, 0.1e-3, SETTING_SOURCE),
        "d": (-iso286_it(float(design.d), 9), 0.0, tol.DEFAULT_SOURCES["d"]),
        "L_tor": (
            -iso286_it(float(design.L_tor), 13) / 2,
            iso286_it(float(design.L_tor), 13) / 2,
            tol.DEFAULT_SOURCES["L_tor"],
        ),
        "G": (-0.02 * g, 0.02 * g, tol.DEFAULT_SOURCES["G"]),
    }
    nominal = {"roller_radius": r_r, "k": rate, "preload_setting": float(design.follower_preload)}
    nominal.update(d=float(design.d), L_tor=float(design.L_tor), G=g)
    bands = []
    for name in SCALARS:
        lo, hi, source = (
            roller
            if name == "roller_radius"
            else _band_from(problem, TOLERANCE_KEYS[name], nominal[name], defaults[name])
        )
        bands.append(tol.Band(name, nominal[name], float(lo), float(hi), source))
    accept = problem
    if t.max_force_error is not None:  # the acceptance limit of the yield
        accept = problem.replace(
            requirements=dataclasses.replace(problem.requirements, max_force_error=t.max_force_error)
        )
    tau_k = float(en13906.corrected_stress(service.force_max, spring.wire_diameter, spring.mean_diameter))
    duty = problem.base.duty
    return CamToleranceSpec(
        design=design,
        problem=accept,
        form=tol.Band("profile_form", 0.0, -form, form, form_source),
        bands=tuple(bands),
        distribution=t.distribution,
        samples=int(t.samples if samples is None else samples),
        seed=int(t.seed if seed is None else seed),
        yield_min=float(t.yield_min),
        relaxation=relax.spring_relaxation(spring.material.name, tau_k, service.force_max, duty, t.relaxation),
        form_points=int(form_points),
    )


def drawn_tolerances(spec: CamToleranceSpec) -> dict:
    """The sheet's ``tolerances``: what the drawings state, each band (lower, upper; SI) with its source, and the
    Monte Carlo's settings; the keys of ``[tolerances]`` that give the same bands again (``l_st``: the preload's
    setting) in ``problem_keys``."""
    bands = {
        b.name: {"lower": b.lower, "upper": b.upper, "unit": band_unit(b.name), "source": b.source}
        for b in (spec.form, *spec.bands)
    }
    bands["profile_form"]["control_points"] = spec.form_points
    return {
        "bands": bands,
        "problem_keys": {TOLERANCE_KEYS[b.name]: [b.lower, b.upper] for b in spec.bands if b.name in TOLERANCE_KEYS},
        "distribution": spec.distribution,
        "samples": spec.samples,
        "seed": spec.seed,
        "yield_min": spec.yield_min,
        "max_force_error": spec.limit("max_force_error"),
        "relaxation": None if spec.relaxation is None else spec.relaxation.interval,
    }


def band_unit(name: str) -> str:
    return {"k": "N/m", "G": "Pa"}.get(name, "m")
