"""A problem of the cam LSM (issue 22): ``[mechanism] kind = "cam"`` and its ``[cam]`` section.

The file is the LSM's (requirements, envelope, torsion bar, objective, solver, dynamics, controller,
scenarios, verification), with ``[springs]`` replaced by ``[cam]``; every ``[cam]`` key has a default, so
liu2018's file with ``[springs]`` removed and ``[mechanism] kind = "cam"`` added is a problem as it stands.

``[cam]``: the followers and the contact (``followers``, ``roller_width``, ``material``,
``contact_stress_max``), the limits of the profile (``pressure_angle_max``, ``min_radius``), the follower
spring's load window (``follower_max_load``, ``follower_load_window``), the spring energy's bound over the ideal
one (``energy_ratio_max``: the ideal bound T' q_H^2 / 2 moves with the torsion bar's T', which the NLP varies, so
"twice the ideal" is a ratio, not an energy), the spline's knots
(``profile_points``), the friction of the built unit (``rolling_friction``, ``roller_bearing_friction``,
``roller_bearing_bore``, ``guide_friction``, ``guide_length``, ``guide_overhang``: :data:`FRICTION_SOURCES`, the
model :mod:`synth.model.cam`), and a design's values: ``base_radius``, ``roller_radius``, ``follower_rate``,
``follower_preload`` and ``profile`` (the lift at the knots, a list of lengths, or ``"closed_form"``). A
design is complete when ``[cam]`` gives these five and ``[design]`` the torsion bar (``T_prime``, or ``d``
and ``L_tor``; ``q_st`` from the rated force when absent). ``[variables]`` bounds the NLP's variables:
``T_prime``, ``q_st``, ``d``, ``L_tor``, ``base_radius``, ``roller_radius``, ``follower_rate``,
``follower_preload`` and ``lift`` (every knot), each with a default range.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

from synth.errors import ProblemError
from synth.model import lsm, torsion_bar
from synth.model.cam import CLOSED_FORM, CamDesign
from synth.problem.reader import _beyond_span, _Reader, sections_of
from synth.problem.schema import DESIGN_PARAMETERS, Key, nonnegative, positive
from synth.problem.serialise import set_key
from synth.problem.types import Problem
from synth.problem.validate import check_value
from synth.problem.values import shown, suggest
from synth.units import KINDS

#: The contact materials: E, Poisson's ratio and the allowable Hertz pressure of a line contact, SI.
CONTACT_MATERIALS: dict[str, dict[str, Any]] = {
    "hardened_steel": {
        "E": 210e9,
        "nu": 0.3,
        "contact_stress_max": 1.5e9,
        "source": "through-hardened bearing steel 100Cr6, 58-62 HRC, roller on cam (line contact, static and "
        "slow rolling): allowable Hertz pressure about 1.5 GPa, Niemann, Winter, Hoehn: Maschinenelemente 1, "
        "Hertzian pressure tables (check)",
    },
    "steel": {
        "E": 210e9,
        "nu": 0.3,
        "contact_stress_max": 0.65e9,
        "source": "quenched and tempered steel 42CrMo4 (about 300 HB): allowable Hertz pressure about 0.65 GPa, "
        "Niemann, Winter, Hoehn: Maschinenelemente 1 (check)",
    },
}

#: Where the defaults of the cam's friction keys come from; "(check)" marks typical values awaiting a citation.
FRICTION_SOURCES = {
    "rolling_friction": "lever arm of rolling resistance, hardened steel on hardened steel: f = 0.005-0.01 mm "
    "(Roloff/Matek and Dubbel, rolling friction tables); taken at 0.005 mm (check)",
    "roller_bearing_friction": "needle roller bearing of a stud-type track roller (cam follower): mu = 0.002-0.0035 "
    "referred to the bore (SKF rolling bearings catalogue, constant coefficient of friction; Koyo/JTEKT table 8-1); "
    "0.0025, as synth.materials' needle bearing (check)",
    "roller_bearing_bore": "bore (stud diameter) over outer diameter of stud-type track rollers KR 16-90: "
    "0.33-0.46 (Schaeffler/INA, SKF catalogue dimensions); 0.4 (check)",
    "guide_friction": "linear ball bearing (ball bushing) on a hardened shaft, lubricated, sealed: mu = 0.001-0.005 "
    "(Schaeffler/INA linear ball bearings, friction); 0.005, the sealed end; a plain bronze bushing about 0.1 (check)",
    "guide_length": "a follower plunger guided over 40 mm, typical (check)",
    "guide_overhang": "the roller's centre 10 mm beyond the guide's end, so that the roller clears it, typical (check)",
}

#: ``[cam]``'s keys.
CAM_KEYS: dict[str, Key] = {
    "followers": Key(
        "int",
        False,
        2,
        "roller followers (and cam lobes), evenly spaced around the shaft: at least 2 (one alone pushes the shaft "
        "sideways with its whole load)",
        2,
        12,
    ),
    "profile_points": Key("int", False, 9, "knots of the lift's spline over 0..q_H (even in q)", 4, 65),
    "roller_width": positive("length", default=0.012, doc="b, the roller's width in contact"),
    "material": Key("str", False, "hardened_steel", "contact material of roller and cam (synth.problem.cam)"),
    "contact_stress_max": positive("pressure", doc="allowable Hertz pressure; overrides the material's"),
    "pressure_angle_max": positive("angle", default=math.radians(30), doc="largest pressure angle", hi=1.4),
    "min_radius": positive("length", default=0.003, doc="least radius of the cam surface (the cutter's)"),
    "follower_max_load": positive("force", doc="F_max of the follower spring (with it, the load window holds)"),
    "energy_ratio_max": Key(
        "float",
        False,
        None,
        "the followers' spring energy over the stroke at most this many times the ideal bound T' q_H^2 / 2 of the "
        "design's own torsion bar (it moves with T')",
        1.0,
        1e3,
        True,
    ),
    "follower_load_window": Key("list", False, [0.2, 0.8], "working loads as fractions of follower_max_load"),
    "base_radius": positive("length", doc="R_b, the least radius of the cam (a design's)"),
    "roller_radius": positive("length", doc="r_r (a design's)"),
    "follower_rate": positive("spring_rate", doc="k_f of one follower spring (a design's)"),
    "follower_preload": nonnegative("length", default=None, doc="c0, the spring's compression on the base circle"),
    "profile": Key("any", False, None, 'the lift at the knots (lengths), or "closed_form" (a design\'s)'),
    "friction": Key(
        "str",
        False,
        None,
        "the built unit's friction: \"none\" (the ideal model, as the paper's and the springs' without [hinges]) "
        'or "built" (each coefficient below as given, else its cited default); default "built" when a coefficient is '
        'given, else "none"',
    ),
    "rolling_friction": nonnegative(
        "length",
        default=5e-6,
        doc="f, the lever arm of the rollers' rolling resistance on the cam (moment f F_n); 0: none",
        hi=1e-3,
    ),
    "roller_bearing_friction": Key(
        "float",
        False,
        0.0025,
        "mu_b of the rollers' bearings, referred to their bore (moment mu_b F_n d_b / 2)",
        0.0,
        0.3,
    ),
    "roller_bearing_bore": Key(
        "float", False, 0.4, "d_b / D: the roller bearing's bore over the roller's outer diameter", 0.05, 0.95
    ),
    "guide_friction": Key(
        "float",
        False,
        0.005,
        "mu_g of the followers' guides (a ball bushing's; a plain bronze bushing about 0.1) on the side load",
        0.0,
        0.5,
    ),
    "guide_length": positive("length", default=0.04, doc="L, the length over which a follower is guided", hi=1.0),
    "guide_overhang": nonnegative(
        "length",
        default=0.01,
        doc="a, the roller's centre beyond the guide's end (the reactions grow by 1 + 2a/L)",
        hi=1.0,
    ),
}
#: The friction keys of ``[cam]`` (:data:`FRICTION_SOURCES`).
FRICTION_KEYS = tuple(FRICTION_SOURCES)
#: ``cam.friction``: the ideal model, or the built unit's friction.
FRICTION_MODES = ("none", "built")
#: The cam's design values that ``[variables]`` may bound (then every knot of the lift: ``lift``).
CAM_VARIABLES = ("base_radius", "roller_radius", "follower_rate", "follower_preload")
#: The torsion bar's, in ``[design]`` and ``[variables]``.
BAR_VARIABLES = ("T_prime", "q_st", "d", "L_tor")
#: The kind of each variable (the lift's: a length).
VARIABLE_KINDS = {
    **{k: DESIGN_PARAMETERS[k] for k in BAR_VARIABLES},
    "base_radius": "length",
    "roller_radius": "length",
    "follower_rate": "spring_rate",
    "follower_preload": "length",
    "lift": "length",
}
#: The sections a cam problem replaces: its [springs] and the springs' [hinges], [tolerances] of the layout.
NOT_FOR_THE_CAM = ("springs", "hinges")


@dataclass(frozen=True)
class CamSpec:
    """``[cam]`` (module docstring), SI.

    Attributes
    ----------
    followers : N;  profile_points : knots of the lift;  roller_width : b, m
    material : contact material name;  contact_modulus : E* of roller on cam, Pa
    contact_stress_max : allowable Hertz pressure, Pa;  source : where the contact values come from
    pressure_angle_max : rad;  min_radius : least cam surface radius, m
    follower_max_load : N or None;  follower_load_window : (low, high) fractions of it
    energy_ratio_max : the spring energy's bound over the ideal T' q_H^2 / 2, or None (none)
    friction : "none" (the ideal model: the coefficients 0) or "built"
    rolling_friction : f, m;  roller_bearing_friction : mu_b;  roller_bearing_bore : d_b / D
    guide_friction : mu_g;  guide_length : L, m;  guide_overhang : a, m (the friction, :mod:`synth.model.cam`)
    friction_sources : where each friction number comes from (the file, or :data:`FRICTION_SOURCES`)
    """

    followers: int
    profile_points: int
    roller_width: float
    material: str
    contact_modulus: float
    contact_stress_max: float
    source: str
    pressure_angle_max: float
    min_radius: float
    follower_max_load: float | None
    follower_load_window: tuple
    energy_ratio_max: float | None = None
    friction: str = "none"
    rolling_friction: float = 0.0
    roller_bearing_friction: float = 0.0
    roller_bearing_bore: float = 0.4
    guide_friction: float = 0.0
    guide_length: float = 0.04
    guide_overhang: float = 0.0
    friction_sources: dict = field(default_factory=dict, compare=False)

    @property
    def guide_factor(self) -> float:
        """1 + 2 a / L: the guide's two reactions over the side load (a cantilevered follower), 1."""
        return 1.0 + 2.0 * self.guide_overhang / self.guide_length

    def friction_fields(self) -> dict:
        """The friction fields of a :class:`~synth.model.cam.CamDesign`: f (m), b = mu_b d_b / D and
        g = mu_g (1 + 2 a / L)."""
        return {
            "rolling_friction": self.rolling_friction,
            "bearing_friction": self.roller_bearing_friction * self.roller_bearing_bore,
            "guide_friction": self.guide_friction * self.guide_factor,
        }

    def friction_json(self) -> dict:
        """The friction numbers, the design's fields made of them and their sources, SI."""
        return {
            **{k: getattr(self, k) for k in FRICTION_KEYS},
            "guide_factor": self.guide_factor,
            "design": self.friction_fields(),
            "sources": dict(self.friction_sources),
        }


@dataclass(frozen=True, repr=False)
class CamProblem:
    """A validated problem of the cam LSM.

    Attributes
    ----------
    base : the shared sections as a :class:`~synth.problem.types.Problem` (requirements, envelope, torsion
        bar, objective, solver, dynamics, controller, scenarios, verification); its ``springs`` are not the
        cam's and nothing of the cam reads them
    cam : ``[cam]`` (:class:`CamSpec`)
    design : the design ``[cam]`` and ``[design]`` give, or None
    variables : ``[variables]``: name -> (min, max, init), SI
    data : the file's tables
    unused : ``[variables]`` keys of the spring layout's parameters (k, l0, ..): not the cam's, reported unused
    """

    path: str
    base: Any
    cam: CamSpec
    design: CamDesign | None = None
    variables: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict, compare=False)
    unused: tuple = ()

    kind = "cam"

    #: A cam has no ``[hinges]``: its rollers' and guides' friction is ``[cam]``'s (:mod:`synth.model.cam`).
    hinges = None

    def __getattr__(self, name):
        if name in ("name", "title", "requirements", "envelope", "torsion_bar", "objective", "solver"):
            return getattr(self.base, name)
        if name in ("dynamics", "controller", "scenarios", "verification", "plant", "uncertainty", "extras"):
            return getattr(self.base, name)
        if name == "springs":  # the base's neutral [springs]: code shared with the springs' LSM reads its max_load
            return self.base.springs  # only to size [hinges] pins, which a cam has none of (hinges is None)
        raise AttributeError(name)

    def __repr__(self) -> str:
        return (
            f"<CamProblem {self.base.name} ({self.path}): {self.cam.followers} followers, "
            f"{'a design' if self.design is not None else 'no design'}, {len(self.variables)} [variables]>"
        )

    def replace(self, **changes) -> CamProblem:
        """A copy with fields changed: the cam's own (``design``, ``cam``, ``base``, ..) here, the shared sections
        (``dynamics``, ``controller``, ``scenarios``, ``verification``, ..) in the base (validated as the
        LSM's are). The file's tables (``data``) are not changed."""
        own = {f.name for f in dataclasses.fields(self)}
        mine = {k: v for k, v in changes.items() if k in own}
        shared = {k: v for k, v in changes.items() if k not in own}
        if shared:
            mine["base"] = mine.get("base", self.base).replace(**shared)
        return dataclasses.replace(self, **mine)

    def to_dict(self) -> dict:
        """The problem file's tables (the design's values in SI)."""
        return dict(self.data)

    def with_values(self, values: dict | None = None, **sections) -> CamProblem:
        """A validated copy with problem-file keys changed (as :meth:`synth.problem.types.Problem.with_values`:
        ``{"cam.roller_radius": "12 mm"}`` or ``cam={"roller_radius": "12 mm"}``; None removes a key)."""
        data = copy.deepcopy(self.data)
        items = list((values or {}).items()) + [
            (f"{section}.{key}", value) for section, table in sections.items() for key, value in dict(table).items()
        ]
        for key, value in items:
            try:
                set_key(data, key, value)
            except (KeyError, TypeError, AttributeError, IndexError, ValueError) as err:
                raise ProblemError(
                    self.path, str(key)[:80], "a problem-file key like 'cam.roller_radius'", str(err)[:160]
                ) from None
        return read_cam(data, self.path, sections_of, Problem)


def is_cam(data: dict) -> bool:
    """True when the tables say ``[mechanism] kind = "cam"``, or write ``mechanism`` as a value, not a table
    (``mechanism = "cam"``), which :func:`read_cam` refuses in one line naming the key and the table to write."""
    if not isinstance(data, dict) or "mechanism" not in data:
        return False
    mech = data["mechanism"]
    return not isinstance(mech, dict) or mech.get("kind") == "cam"


def read_cam(data: dict, path, sections_of, problem_type) -> CamProblem:
    """The CamProblem of a file's tables: the shared sections through the LSM's reader (with a neutral
    ``[springs]`` it does not keep), then ``[cam]``, ``[design]`` and ``[variables]`` here."""
    rd = _Reader(path)
    mech = data.get("mechanism")
    if not isinstance(mech, dict):  # mechanism = "cam": a key, where the kind is a table's
        kind = mech if mech in ("springs", "cam") else "cam" if "cam" in data else "springs"
        rd.fail("mechanism", f'a table: [mechanism] kind = "{kind}" (not a value mechanism = ...)', shown(mech))
    for section in NOT_FOR_THE_CAM:
        if section in data:
            rd.fail(f"[{section}]", f'no [{section}] with mechanism.kind = "cam" ([cam] holds the followers)', "it")
    shared = {k: v for k, v in data.items() if k not in ("cam", "design", "variables", "solution")}
    shared["springs"] = {"count": 2, "max_load": "1 N"}  # read, not kept: the cam's followers are in [cam]
    base = problem_type(**sections_of(shared, path))
    table = rd.table(data, "cam") if "cam" in data else {}
    rd.check_keys(table, "cam", CAM_KEYS)
    vals = {k: rd.value(table, "cam", k, spec) for k, spec in CAM_KEYS.items()}
    spec = _spec(rd, vals, base, tuple(table))
    _check_dense_points(rd, base.solver, spec.profile_points)
    table = data.get("variables", {})
    springs_only = tuple(k for k in table if k in DESIGN_PARAMETERS and k not in VARIABLE_KINDS)
    variables = _variables(rd, {k: v for k, v in table.items() if k not in springs_only}, spec)
    design = _design(rd, data, vals, spec, base, lift_limit(base, variables))
    return CamProblem(str(path), base, spec, design, variables, data, springs_only)


#: Intervals of the cam NLP's grid per interval of the lift's knots, at least (:func:`nlp_points`).
NLP_PER_KNOT = 3


def nlp_points(samples: int, profile_points: int, density: int = 1) -> int:
    """Angles over 0..q_H at which the cam's NLP holds its requirements (:class:`synth.optimise.cam.CamProgram`):
    (n - 1) c + 1 for n knots, c = max(:data:`NLP_PER_KNOT`, ceil((samples // 2) / (n - 1))) intervals per knot
    interval, so that every knot is a sample (the spline's K_ACFS peaks at its knots, where its third derivative
    jumps: a stiffness limit met between them was broken there); a refinement of ``density`` d takes
    d (n - 1) c + 1, the grid before and the points between (each refinement a superset of the one before)."""
    per = max(NLP_PER_KNOT, -(-(samples // 2) // (profile_points - 1)))
    return density * (profile_points - 1) * per + 1


def least_dense_points(samples: int, profile_points: int, refinements: int = 3) -> int:
    """The fewest ``[solver] dense_points`` of a cam: 2^(R+1) (m - 1) + 2 for the NLP's m angles over 0..q_H
    (:func:`nlp_points`) and R = ``[solver] max_refinements``. After R refinements the NLP holds 2^R (m - 1) + 1
    angles over 0..q_H, 2^(R+1) (m - 1) intervals mirrored over the stroke; a dense grid over -q_H..q_H of P points
    has a point strictly inside each of them when its spacing 2 q_H / (P - 1) is below theirs, q_H / (2^R (m - 1)):
    P >= 2^(R+1) (m - 1) + 2 (the ends +-q_H lie inside none); one point fewer and the dense grid is the refined
    angles themselves. A coarser re-check only re-reads what the NLP holds by construction (dense_points 11 on
    liu2018_cam's 25 angles: fewer points than the NLP's own, the dip between them unseen). liu2018_cam (R = 3): 386."""
    return 2 ** (refinements + 1) * (nlp_points(samples, profile_points) - 1) + 2


def _check_dense_points(rd, solver, profile_points: int) -> None:
    """``[solver] dense_points`` of a cam at least :func:`least_dense_points` (the springs' re-check takes its own
    rule, at least max(dense_points, 2001, 10 x samples): :func:`synth.optimise.solve.dense_points`)."""
    least = least_dense_points(solver.samples, profile_points, solver.max_refinements)
    if solver.dense_points < least:
        m = nlp_points(solver.samples, profile_points)
        rd.fail(
            "solver.dense_points",
            f"at least {least} points for this cam: finer than its NLP's samples once refined ({m} angles over "
            f"0..q_H from solver.samples {solver.samples} and cam.profile_points {profile_points}, 2^R (m - 1) + 1 "
            f"after solver.max_refinements R = {solver.max_refinements}), a point strictly between any two of them "
            "(default 2001)",
            str(solver.dense_points),
        )


def lift_limit(base, variables: dict) -> float:
    """The largest lift a knot of a design may have, m: the NLP's upper bound of the lift (``[variables] lift``'s
    max, else its default e_max - r_min, :func:`synth.optimise.cam.default_bounds`), and at least 1 m (so that
    every lift the NLP admits, and every profile it ever wrote, loads)."""
    env = base.envelope
    given = variables.get("lift")
    upper = given[1] if given is not None and given[1] is not None else max(env.e_max - env.r_min, 1e-3)
    return max(float(upper), 1.0)


#: The least size of a length (a smaller one is refused as a typing slip); a lift may be smaller (a tiny stroke's).
_LEAST_LENGTH = KINDS["length"].span[0]


def _knot(rd, v, full: str) -> float:
    """A knot of ``cam.profile``, SI: a length, or one below the least size of a length (a lift of a tiny
    stroke's, as the NLP admits from 0: 9.8e-7 m is a lift, not a typing slip)."""
    try:
        return rd.quantity(v, "length", full)
    except ProblemError:
        x = _beyond_span(v, "length")
        if x is None or not abs(x) < _LEAST_LENGTH:
            raise
        return x


def _spec(rd, vals, base, written: tuple = ()) -> CamSpec:
    """``[cam]``'s values checked (``written``: the keys the file gives)."""
    for key, spec in CAM_KEYS.items():  # the ranges of the keys (types were read)
        if vals[key] is not None and key != "profile":
            check_value(base, f"cam.{key}", spec, vals[key])
    material = vals["material"]
    if material not in CONTACT_MATERIALS:
        rd.fail(
            "cam.material",
            f"one of {', '.join(CONTACT_MATERIALS)}{suggest(material, CONTACT_MATERIALS)}",
            shown(material),
        )
    m = CONTACT_MATERIALS[material]
    e_star = 1.0 / (2 * (1 - m["nu"] ** 2) / m["E"])
    window = vals["follower_load_window"]
    if (
        not isinstance(window, list)
        or len(window) != 2
        or not all(isinstance(x, (int, float)) for x in window)
        or not (0 <= window[0] < window[1] <= 1)
    ):
        rd.fail("cam.follower_load_window", "two fractions [low, high] with 0 <= low < high <= 1", shown(window))
    n = vals["followers"]
    if 2 * base.requirements.stroke * n >= 2 * math.pi * 0.9:
        rd.fail(
            "cam.followers",
            f"lobes of +-q_H that fit the cam (N 2 q_H below 0.9 of a turn: at most "
            f"{int(0.9 * math.pi / base.requirements.stroke)} followers for this stroke)",
            str(n),
        )
    given = vals["contact_stress_max"]
    g = vals["guide_friction"] * (1 + 2 * vals["guide_overhang"] / vals["guide_length"])
    if g * math.tan(vals["pressure_angle_max"]) >= 1:
        rd.fail(
            "cam.guide_friction",
            "a guide that does not jam at cam.pressure_angle_max: mu_g (1 + 2 guide_overhang / guide_length) "
            "tan(pressure_angle_max) below 1",
            f"{g * math.tan(vals['pressure_angle_max']):.3g}",
        )
    e_max = base.envelope.e_max
    for key in ("roller_width", "min_radius"):  # a bare number is in m: 12 for 12 mm is a 12 m roller
        if vals[key] > e_max:
            rd.fail(
                f"cam.{key}",
                f"a length within the envelope, at most envelope.e_max = {e_max * 1e3:g} mm (a bare number is in m: "
                'write "12 mm")',
                f"{vals[key] * 1e3:g} mm",
            )
    coefficients = ("rolling_friction", "roller_bearing_friction", "guide_friction")
    asked = [k for k in FRICTION_KEYS if k in written]
    friction = vals["friction"] if vals["friction"] is not None else ("built" if asked else "none")
    if friction not in FRICTION_MODES:
        rd.fail("cam.friction", " or ".join(f'"{m}"' for m in FRICTION_MODES), shown(friction))
    if friction == "none" and asked:
        rd.fail(f"cam.{asked[0]}", 'cam.friction = "built" (or no cam.friction) for a friction number', '"none"')
    if friction == "none":  # the ideal model: every coefficient 0
        vals = {**vals, **dict.fromkeys(coefficients, 0.0)}
    sources = {
        k: "given in [cam]" if k in written else FRICTION_SOURCES[k] if friction == "built" else 'cam.friction = "none"'
        for k in FRICTION_KEYS
    }
    return CamSpec(
        followers=n,
        profile_points=vals["profile_points"],
        roller_width=vals["roller_width"],
        material=material,
        contact_modulus=e_star,
        contact_stress_max=given if given is not None else m["contact_stress_max"],
        source="cam.contact_stress_max (problem file)" if given is not None else m["source"],
        pressure_angle_max=vals["pressure_angle_max"],
        min_radius=vals["min_radius"],
        follower_max_load=vals["follower_max_load"],
        follower_load_window=tuple(float(x) for x in window),
        energy_ratio_max=vals["energy_ratio_max"],
        friction=friction,
        rolling_friction=vals["rolling_friction"],
        roller_bearing_friction=vals["roller_bearing_friction"],
        roller_bearing_bore=vals["roller_bearing_bore"],
        guide_friction=vals["guide_friction"],
        guide_length=vals["guide_length"],
        guide_overhang=vals["guide_overhang"],
        friction_sources=sources,
    )


def _design(rd, data, vals, spec: CamSpec, base, most_lift: float = 1.0) -> CamDesign | None:
    """The design of [cam] and [design], or None when [cam] gives none of its design values."""
    names = ("base_radius", "roller_radius", "follower_rate", "follower_preload", "profile")
    given = [k for k in names if vals[k] is not None]
    if not given:
        if "design" in data:
            rd.fail("cam.base_radius", "the cam's design values in [cam] with a [design]", "none")
        return None
    for k in names:
        if vals[k] is None:
            rd.fail(f"cam.{k}", f"the key {k!r} (with {given[0]}: the design to evaluate)", "nothing")
    profile = vals["profile"]
    lift: Any
    if profile == CLOSED_FORM:
        lift = CLOSED_FORM
    elif isinstance(profile, list) and len(profile) == spec.profile_points:
        lift = tuple(_knot(rd, v, f"cam.profile[{i}]") for i, v in enumerate(profile))
        if any(not (0 <= x <= most_lift) for x in lift):
            rd.fail("cam.profile", f"lifts from 0 to {most_lift:g} m", shown(profile))
    else:
        rd.fail(
            "cam.profile",
            f'{spec.profile_points} lifts (cam.profile_points), or "closed_form"',
            shown(profile) if not isinstance(profile, list) else f"{len(profile)} values",
        )
    table = rd.table(data, "design") if "design" in data else {}
    rd.check_keys(table, "design", {k: Key(DESIGN_PARAMETERS[k]) for k in BAR_VARIABLES})
    bar = {k: rd.quantity(table[k], DESIGN_PARAMETERS[k], f"design.{k}") if k in table else None for k in BAR_VARIABLES}
    for k, x in bar.items():  # the springs' [design] alike: a positive rate and bar, a pre-twist from 0
        if x is not None and not (x >= 0 if k == "q_st" else x > 0):
            rd.fail(f"design.{k}", "a non-negative value" if k == "q_st" else "a positive value", shown(table[k]))
    req, env, tb = base.requirements, base.envelope, base.torsion_bar
    if bar["T_prime"] is None and (bar["d"] is None or bar["L_tor"] is None):
        rd.fail("design.T_prime", "T_prime, or both d and L_tor", "neither")
    T, d, L = torsion_bar.complete(
        tb.shear_modulus,
        tb.allowable_shear_stress,
        lsm.design_torque(req.design_force, env.reel_radius),
        req.stroke,
        bar["T_prime"],
        bar["d"],
        bar["L_tor"],
    )
    q_st = bar["q_st"] if bar["q_st"] is not None else req.rated_force * env.reel_radius / T
    design = CamDesign(
        T_prime=T,
        q_st=q_st,
        d=d,
        L_tor=L,
        R=env.reel_radius,
        stroke=req.stroke,
        base_radius=vals["base_radius"],
        roller_radius=vals["roller_radius"],
        follower_rate=vals["follower_rate"],
        follower_preload=vals["follower_preload"],
        lift=lift,
        followers=spec.followers,
        roller_width=spec.roller_width,
        contact_modulus=spec.contact_modulus,
        **spec.friction_fields(),
    )
    for k in ("base_radius", "roller_radius", "follower_rate"):
        value = getattr(design, k)
        if not (value > 0 and math.isfinite(value)):
            rd.fail(f"cam.{k}", "a positive value", f"{value:g} (SI)")
    return design


def _variables(rd, table, spec: CamSpec) -> dict:
    """``[variables]`` of a cam problem: name -> (min, max, init), SI."""
    if not isinstance(table, dict):
        rd.fail("[variables]", "a table", type(table).__name__)
    out = {}
    for name, v in table.items():
        full = f"variables.{name}"
        if name not in VARIABLE_KINDS:
            rd.fail(
                full,
                f"a variable of the cam LSM ({', '.join(VARIABLE_KINDS)}){suggest(name, VARIABLE_KINDS)}",
                shown(name),
            )
        kind = VARIABLE_KINDS[name]
        if isinstance(v, dict):
            for key in v:
                if key not in ("min", "max", "init"):
                    rd.fail(f"{full}.{key}", "min, max or init", shown(key))
            lo, hi, init = (rd.quantity(v[p], kind, f"{full}.{p}") if p in v else None for p in ("min", "max", "init"))
        else:
            lo = hi = init = rd.quantity(v, kind, full)
        if lo is not None and hi is not None and lo > hi:
            rd.fail(full, "min <= max", f"min {lo:g} > max {hi:g} (SI)")
        for part, x in (("min", lo), ("max", hi), ("init", init)):
            if x is not None and (
                not math.isfinite(x) or (x < 0 if name in ("q_st", "follower_preload", "lift") else x <= 0)
            ):
                rd.fail(
                    f"{full}.{part}",
                    f"a {'non-negative' if name in ('q_st', 'follower_preload', 'lift') else 'positive'} value",
                    f"{x:g} (SI)",
                )
        out[name] = (lo, hi, init)
    return out


def check_cam(problem) -> Any:
    """Refuse a cam problem where a command does not take one yet (a one-line error, exit 2); the problem
    otherwise (typed as the springs' LSM's)."""
    if isinstance(problem, CamProblem):
        raise ProblemError(
            problem.path,
            "mechanism.kind",
            '"springs": this command does not take the cam LSM yet (solve, evaluate, simulate, verify, tune, '
            "swept-sine, sweep and export do)",
            '"cam"',
        )
    return problem


#: A length below 0 by less than this is round-off of a bound at 0 (IPOPT relaxes its bounds by 1e-8 of the scaled
#: variable: about 1e-9 m on a lift's knot): a solve's knot or preload there is 0 (:func:`from_zero`).
ROUND_OFF_LENGTH = 1e-6


def from_zero(x: float) -> float:
    """A length of a bound at 0 with its round-off below 0 clipped to 0 (:data:`ROUND_OFF_LENGTH`): what a solve
    writes (:func:`synth.optimise.cam.solution_file`) and what a design given to the API is taken as."""
    return 0.0 if -ROUND_OFF_LENGTH < x < 0 else x


#: A CamDesign's fields a design given to the API must have positive, and those it may have 0 (finite numbers).
_POSITIVE_FIELDS = ("T_prime", "d", "L_tor", "base_radius", "roller_radius", "follower_rate")
_NONNEGATIVE_FIELDS = ("q_st", "follower_preload")


def _real(value) -> bool:
    """A finite real number (not a bool; a numpy scalar too)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def checked_design(problem: CamProblem, design) -> CamDesign:
    """A cam design given with a cam problem (an argument of the API: evaluate, simulate, verify, export), checked
    as a file's ``[cam]`` and ``[design]`` are (:func:`read_cam`): a CamDesign of the problem's followers (another
    count is refused, naming ``design.followers``), positive finite rates, radii and bar, a pre-twist and preload
    from 0, and ``cam.profile_points`` knots from 0 (or ``"closed_form"``; a solve's round-off below 0 is 0,
    :func:`from_zero`); a one-line ProblemError naming the field otherwise. The design returned has the problem's
    own reel radius, stroke, roller width, contact modulus and friction (``[cam]``'s: the design's own are not the
    problem's)."""
    path = problem.path
    if not isinstance(design, CamDesign):
        raise ProblemError(path, "design", "a synth.model.cam.CamDesign (a cam problem)", type(design).__name__)
    spec = problem.cam
    n = design.followers
    if not (isinstance(n, numbers.Integral) and not isinstance(n, bool) and n == spec.followers):
        raise ProblemError(
            path, "design.followers", f"the problem's {spec.followers} followers (cam.followers)", shown(n)
        )
    values = {}
    for k in _POSITIVE_FIELDS + _NONNEGATIVE_FIELDS:
        v = getattr(design, k)
        if k == "follower_preload" and _real(v):
            v = from_zero(v)  # a solve's round-off below its bound 0
        ok = _real(v) and (v > 0 if k in _POSITIVE_FIELDS else v >= 0)
        if not ok:
            what = "a positive" if k in _POSITIVE_FIELDS else "a non-negative"
            raise ProblemError(path, f"design.{k}", f"{what} finite number (SI)", shown(v))
        values[k] = float(v)
    lift = design.lift
    if not (isinstance(lift, str) and lift == CLOSED_FORM):
        most = lift_limit(problem.base, problem.variables)
        sized = hasattr(lift, "__len__") and not isinstance(lift, (str, bytes, dict))
        if not sized or len(lift) != spec.profile_points:
            raise ProblemError(
                path,
                "design.lift",
                f'{spec.profile_points} lifts (cam.profile_points), or "closed_form"',
                f"{len(lift)} values" if sized else shown(lift),
            )
        lift = tuple(from_zero(float(x)) if _real(x) else x for x in lift)  # a solve's round-off below 0: 0
        if not all(_real(x) and 0 <= x <= most for x in lift):
            raise ProblemError(path, "design.lift", f"lifts from 0 to {most:g} m (SI)", shown(lift))
    return design.replace(
        **values,
        lift=lift,
        R=problem.envelope.reel_radius,
        stroke=problem.requirements.stroke,
        followers=spec.followers,
        roller_width=spec.roller_width,
        contact_modulus=spec.contact_modulus,
        **spec.friction_fields(),
    )
