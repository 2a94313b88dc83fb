"""The follower spring of the cam, and the cam realised with it.

**The follower spring** (:func:`choose_spring`), designed to EN 13906-1 with the machinery of the LSM's spring
(:mod:`synth.manufacture.springs`): every spring of the wire series for the follower rate k_f
(:func:`~synth.manufacture.springs.wire_series_candidates`, the mean diameter rounded to 0.1 mm), each with the
free length L0 = L_n + x_max / w_hi rounded up to 0.5 mm (L_n the least working length, with the dynamic sum of
gaps under a cyclic ``[duty]``; x_max the largest compression over the stroke; w_hi the high end of
``cam.follower_load_window``: the shortest spring whose largest working load is within the window of its force at
L_n), its F_max the load it can carry (:func:`~synth.manufacture.springs.usable_max_load`,
:data:`~synth.manufacture.springs.MAX_LOAD_RULE`, written beside the LSM's springs' rule: the lesser of the
stress-limited load and the force at L_n), its own checks in its working state
(:func:`~synth.manufacture.springs.part_checks`: index, coils, pitch, corrected stress, buckling; the least
working length; the block stress under a ``[duty]``), ranked as the LSM's are
(:func:`~synth.manufacture.springs.rank_key`, the wire chosen by
:func:`~synth.manufacture.springs.preferred_wire`). The cam is realised with each of the best: its profile as
given, the spring's own rate, and the preload c0 (the installed length, the unit's adjuster) set for the given
design's K_ACFS(0), raised where needed to meet ``requirements.min_stiffness`` over the control window (K is
affine in c0: :func:`preload_for`); every cam requirement is re-checked on the dense grids with the spring's
F_max as ``cam.follower_max_load`` (the follower load window holds). The first whose every check passes is
chosen (:data:`RANK_RULE`). A closed-form profile (``profile = "closed_form"``) depends on k_f and c0 itself:
it is realised as the spline through the fewest knots of it (9, 17, 33 or 65) within 1e-8 m of it (its
deviation stated): the profile that is cut.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from synth.checks import Check
from synth.manufacture import stock
from synth.manufacture.buildable import ExportInfeasible
from synth.manufacture.cam.common import column
from synth.manufacture.springs import MAX_LOAD_RULE as MAX_LOAD_RULE  # the follower spring's rule, written once
from synth.manufacture.springs import (
    SpringDesign,
    SpringService,
    block_check,
    is_cyclic,
    least_working_length,
    part_checks,
    rank_key,
    usable_max_load,
    wire_series_candidates,
)
from synth.manufacture.springs import stress_max_load as stress_max_load
from synth.materials import SPRING_WIRES
from synth.model import cam as cam_model
from synth.model import spring as en13906
from synth.optimise import cam as cam_opt
from synth.problem.cam import CAM_KEYS, CamProblem
from synth.report import fmt
from synth.requirements import CAM, DENSE_POINTS, grid

#: Free lengths of a follower spring are rounded up to this, m.
LENGTH_STEP = 0.5e-3
#: Knots of the splines tried for a closed-form profile, the fewest first (up to the most ``cam.profile_points``
#: allows), and the largest deviation from the closed form the spline that realises it may have, m.
CLOSED_FORM_KNOTS = (9, 17, 33, int(CAM_KEYS["profile_points"].hi or 65))
KNOT_TOLERANCE = 1e-8
#: The spring wire of a follower spring unless another is asked for (as the LSM's, synth.manufacture).
DEFAULT_MATERIAL = "EN10270-1-SH"
#: Candidates realised in full (every cam requirement re-checked) after the ranking; when none of them passes, the
#: next in rank order are realised until one does, at most :data:`REALISE_MAX` in all.
KEEP = 4
REALISE_MAX = 32
#: How the follower spring is chosen (the sheet states it).
RANK_RULE = (
    "springs of the wire series for the follower rate whose own checks pass in their working state, ranked as the "
    "LSM's (under a [duty] a dynamic-duty wire first; an index in the practical range first, block-safe first, "
    f"then the lighter); the best {KEEP} realised in the cam (the spring's rate, the preload set for the given "
    "K_ACFS(0)) with every cam requirement re-checked, and when none of them passes the next in rank order until "
    f"one does (at most {REALISE_MAX}): the first whose every check passes is chosen"
)


def with_knots(design: cam_model.CamDesign) -> tuple:
    """The design with its profile as knot values: a closed-form profile (it depends on k_f and c0 itself) as
    the spline through the fewest knots of it of :data:`CLOSED_FORM_KNOTS` within :data:`KNOT_TOLERANCE` of it
    on the dense grid (else the most); and that spline's largest deviation from the closed form, m (0 for a
    spline)."""
    if not isinstance(design.lift, str):
        return design, 0.0
    q = np.linspace(0.0, float(design.stroke), DENSE_POINTS)
    exact = column(cam_model.lift_at(design, q)[0])
    for n in CLOSED_FORM_KNOTS:
        lift = cam_model.closed_form_lift(
            float(design.T_prime),
            int(design.followers),
            float(design.follower_rate),
            float(design.follower_preload),
            float(design.stroke),
            cam_model.knots(n) * float(design.stroke),
        )
        out = design.replace(lift=tuple(float(v) for v in lift))
        deviation = float(np.max(np.abs(column(cam_model.lift_at(out, q)[0]) - exact)))
        if deviation <= KNOT_TOLERANCE:
            break
    return out, deviation


@dataclass(frozen=True)
class Terms:
    """What the realisation of a fixed profile with another spring needs, from the model once (SI): the lift s
    over the stroke (the compression is x = c0 + s, :func:`synth.model.cam.compression`) and K_ACFS's terms at
    q = 0 and over the control window. K = [T' + N k (s'^2 + (c0 + s) s'')] / R is affine in k and in k c0:
    K = base + k (u + c0 v), the three terms from :func:`synth.model.cam.stiffness` at k = 0, at (k_f, 0) and at
    (k_f, 1 mm).

    Attributes
    ----------
    q : the stroke's dense grid, rad;  lift : s at ``q``, m
    base, u, v : K's terms at q = 0 (first) and over the window, N/rad, 1/m, 1/m^2
    target : the given design's K_ACFS(0), N/rad;  limit : requirements.min_stiffness, N/rad (None: none)
    """

    q: np.ndarray = field(repr=False)
    lift: np.ndarray = field(repr=False)
    base: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    target: float
    limit: float | None

    @classmethod
    def of(cls, problem: CamProblem, given: cam_model.CamDesign) -> Terms:
        stroke = float(given.stroke)
        q = np.linspace(-stroke, stroke, DENSE_POINTS)
        lift = column(cam_model.compression(given.replace(follower_preload=0.0), q))
        at = np.concatenate([[0.0], grid(problem, "window", DENSE_POINTS)])
        h, k_f = 1e-3, float(given.follower_rate)
        base = column(cam_model.stiffness(given.replace(follower_rate=0.0, follower_preload=0.0), at))
        at0 = column(cam_model.stiffness(given.replace(follower_preload=0.0), at))
        at_h = column(cam_model.stiffness(given.replace(follower_preload=h), at))
        target = float(column(cam_model.stiffness(given, [0.0]))[0])
        return cls(q, lift, base, (at0 - base) / k_f, (at_h - at0) / (k_f * h), target, CAM["stability"].limit(problem))

    def preload(self, rate: float, fallback: float) -> float:
        """The preload c0 with which a spring of ``rate`` keeps the given K_ACFS(0), raised where needed to meet
        ``requirements.min_stiffness`` over the control window (``fallback`` where K does not depend on c0), m."""
        base, u, v = self.base, self.u, self.v
        c0 = (self.target - base[0] - rate * u[0]) / (rate * v[0]) if v[0] != 0 else fallback
        if self.limit is None:
            return float(c0)
        slope, need = rate * v[1:], self.limit - base[1:] - rate * u[1:]  # slope c0 >= need over the window
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = need / slope
        lo = np.max(bound[slope > 0], initial=-math.inf)
        hi = np.min(bound[slope < 0], initial=math.inf)
        return float(np.clip(c0, lo, hi)) if lo <= hi else float(c0)


def preload_for(problem: CamProblem, given: cam_model.CamDesign, rate: float) -> float:
    """The preload c0 with which the cam (its profile as given) and a follower spring of ``rate`` keep the given
    design's K_ACFS(0), raised where needed to meet ``requirements.min_stiffness`` over the control window, m
    (:class:`Terms`)."""
    return Terms.of(problem, given).preload(rate, float(given.follower_preload))


def service_of(spring: SpringDesign, compression: np.ndarray) -> SpringService:
    """The follower spring's loads and lengths at its compressions x over the stroke, SI."""
    forces = spring.rate * compression
    f_max = float(forces.max())
    return SpringService(
        force_min=float(forces.min()),
        force_max=f_max,
        length_min=float(spring.free_length - compression.max()),
        length_max=float(spring.free_length - compression.min()),
        deflection_max=float(compression.max()),
        corrected_stress_max=float(en13906.corrected_stress(f_max, spring.wire_diameter, spring.mean_diameter)),
        shear_stress_max=float(en13906.shear_stress(f_max, spring.wire_diameter, spring.mean_diameter)),
    )


def spring_own_checks(spring: SpringDesign, service: SpringService, cyclic: bool) -> tuple:
    """The follower spring's checks as a part: those of the LSM's spring (index, coils, pitch, corrected stress,
    buckling; no neighbours), the least working length, and the block stress under a cyclic ``[duty]``."""
    limit = least_working_length(spring, cyclic)
    checks = part_checks(spring, service) + (
        Check(
            "follower_least_working_length",
            service.length_min,
            limit,
            ">=",
            "m",
            "EN 13906-1",
            "the follower spring's shortest length over the stroke >= L_n = L_c,max + "
            + ("1.5 S_a (cyclic [duty])" if cyclic else "S_a"),
        ),
    )
    return checks + ((block_check(spring),) if cyclic else ())


@dataclass(frozen=True)
class Candidate:
    """A follower spring realised in the cam: the spring (its free length chosen), the realised design, its
    service, its own checks and, when realised in full, the realised cam's evaluation (every cam requirement
    re-checked with the spring's F_max as ``cam.follower_max_load``)."""

    spring: SpringDesign
    design: cam_model.CamDesign
    service: SpringService
    spring_checks: tuple
    evaluation: cam_opt.CamSolution | None = None

    @property
    def checks(self) -> tuple:
        return (tuple(self.evaluation.checks) if self.evaluation is not None else ()) + tuple(self.spring_checks)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_json(self) -> dict:
        return {
            "spring": self.spring.label(),
            "rate": self.spring.rate,
            "free_length": self.spring.free_length,
            "follower_preload": float(self.design.follower_preload),
            "index": self.spring.index,
            "mass": self.spring.mass,
            "max_working_load": self.service.force_max,
            "realised_in_full": self.evaluation is not None,
            "passed": self.passed,
            "failed_checks": [c.name for c in self.checks if not c.passed],
        }


def cam_problem_with(problem: CamProblem, spring: SpringDesign) -> CamProblem:
    """The problem with the spring's F_max as ``cam.follower_max_load`` (the load window then holds)."""
    return problem.replace(cam=dataclasses.replace(problem.cam, follower_max_load=float(spring.max_load)))


def choose_spring(
    problem: CamProblem, given: cam_model.CamDesign, material: str, wire_series=stock.WIRE_DIAMETERS
) -> tuple:
    """The follower spring and the realised cam (module docstring); ``given`` with its profile as knot values
    (:func:`with_knots`).

    Returns
    -------
    (best, candidates, source) : the chosen :class:`Candidate`, every candidate realised in full (ranked) and
        where the springs come from

    Raises
    ------
    ExportInfeasible
        When no spring of the series passes its own checks and the load window in the cam: what fails most
        often and what spring would.
    """
    wire = SPRING_WIRES[material]
    cyclic = is_cyclic(problem.base)
    terms = Terms.of(problem, given)
    low, high = problem.cam.follower_load_window
    pool = wire_series_candidates(wire, float(given.follower_rate), 1.0, wire_series)  # L0 chosen below
    source = f"{wire.name} wire ({stock.WIRE_SOURCE})"
    trials: list = []
    failing: dict = {}
    for sp in pool:
        c0 = terms.preload(sp.rate, float(given.follower_preload))
        x = c0 + terms.lift
        # the shortest spring whose largest working load is within the window of its force at L_n (F_max <= F_n)
        room = least_working_length(sp, cyclic) + float(x.max()) / high
        free = math.ceil(room / LENGTH_STEP - 1e-9) * LENGTH_STEP
        sp = dataclasses.replace(sp, free_length=free)
        sp = dataclasses.replace(sp, max_load=usable_max_load(sp, cyclic))
        service = service_of(sp, x)
        own = spring_own_checks(sp, service, cyclic)
        bad = [c.name for c in own if not c.passed]
        held = problem.replace(cam=dataclasses.replace(problem.cam, follower_max_load=sp.max_load))
        if not (
            CAM["follower_load_min"].passes(held, service.force_min)
            and CAM["follower_load_max"].passes(held, service.force_max)
        ):  # the registry's window, with this spring's F_max
            bad.append("follower_load_window")
        for name in bad:
            failing[name] = failing.get(name, 0) + 1
        if not bad:
            trials.append(Candidate(sp, given.replace(follower_rate=sp.rate, follower_preload=c0), service, own))
    if not trials:
        most = ", ".join(f"{k} ({v} of {len(pool)})" for k, v in sorted(failing.items(), key=lambda kv: -kv[1])[:3])
        f = float(given.follower_rate) * (float(given.follower_preload) + terms.lift)
        raise ExportInfeasible(
            f"{problem.path}: no follower spring of {source} for k_f = {fmt(given.follower_rate, 'N/m')}: "
            f"{len(pool)} candidates, most often failed: {most or 'none'}; a spring that would: F_max from "
            f"{fmt(f.max() / high, 'N')} to {fmt(f.min() / low if low > 0 else math.inf, 'N')} (the working loads "
            f"{fmt(f.min(), 'N')} to {fmt(f.max(), 'N')} within cam.follower_load_window), a deflection of "
            f"{fmt(f.max() / float(given.follower_rate), 'm')} without buckling (or a guide rod); or another "
            "material=..., or a design of another cam.follower_rate"
        )
    trials.sort(key=lambda c: rank_key(c.spring, cyclic))
    realised: list = []
    for c in trials[:REALISE_MAX]:
        if len(realised) >= KEEP and any(r.passed for r in realised):
            break
        realised.append(
            dataclasses.replace(c, evaluation=cam_opt.evaluate(cam_problem_with(problem, c.spring), c.design))
        )
    realised.sort(key=lambda c: (not c.passed, *rank_key(c.spring, cyclic)))
    return realised[0], tuple(realised), source
