"""The compression spring of a buildable LSM: designed from a wire series or taken from a catalogue.

A :class:`SpringDesign` is the spring a workshop orders (EN 13906-1 geometry and data); its
:func:`spring_checks` are the properties of the part itself in its LSM (index, coils, pitch, corrected
stress, buckling, room between neighbours). What the LSM asks of its spring is in the requirement
registry: the load window (``spring_load_min``, ``spring_load_max``, with the spring's F_max as
``springs.max_load``, :data:`LSM_MAX_LOAD_RULE`) and the least working length (``least_working_length``, added by
:func:`export_registry` with the chosen spring's L_n, a number only export knows).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from synth.checks import Check
from synth.errors import ProblemError
from synth.materials import (
    DYNAMIC_GRADE,
    SPRING_FATIGUE,
    WIRE_DIAMETER_TOLERANCE_SOURCE,
    SpringWire,
    wire_diameter_tolerance,
)
from synth.model import lsm
from synth.model import spring as en13906
from synth.model.design import Design
from synth.requirements import DEFAULT, Registry, Requirement

#: Limits of the spring-index check: the scope of EN 13906-1:2013 for cold-coiled compression springs,
#: 4 <= w <= 12 (its Table 1: d <= 20 mm, n >= 2), whose rate and stress formulas the sheet uses.
INDEX_RANGE = (4.0, 12.0)
#: The scope of EN 15800 (the tolerances of cold-coiled compression springs): 4 <= w <= 20 (its Table 1).
EN15800_INDEX_RANGE = (4.0, 20.0)
#: What the index checks say of the two scopes.
INDEX_SCOPE = (
    f"EN 13906-1 scope for cold-coiled springs {INDEX_RANGE[0]:g} <= w <= {INDEX_RANGE[1]:g} (the rate and stress "
    f"formulas; EN 15800's tolerances hold for {EN15800_INDEX_RANGE[0]:g} <= w <= {EN15800_INDEX_RANGE[1]:g})"
)
#: The sum of the least gaps S_a under cyclic loading is this times the static one (EN 13906-1).
DYNAMIC_GAP_FACTOR = 1.5
#: The rule of the block (solid) stress check.
BLOCK_RULE = (
    "uncorrected stress at solid length tau_c = 8 D F_c / (pi d^3), F_c = k (L0 - L_c) at the nominal L_c, "
    "<= the wire's permissible tau_c,zul = {fraction:g} R_m (EN 13906-1, cold-coiled; to be verified for a "
    "dynamically loaded spring, which must survive being compressed solid)"
)
#: The practical index range preferred when ranking (components.md, check).
PRACTICAL_INDEX = (6.0, 12.0)
#: Fewest active coils (EN 13906-1: the rate formula needs at least 2).
MIN_ACTIVE_COILS = 2.0
#: Step of the active coils of a designed spring and rounding of its mean diameter, m.
COIL_STEP = 0.5
DIAMETER_ROUNDING = 0.1e-3
#: Least clearance between the coils of neighbouring springs, m (a design allowance of this tool).
NEIGHBOUR_CLEARANCE = 2e-3
#: Seating coefficient nu of the buckling check: both ends hinged (the LSM's springs).
SEATING = 1.0
#: Largest coil pitch as a fraction of D: pitch <= D/2 is a helix angle <= 9 deg, where the EN 13906-1
#: rate and stress formulas hold (check).
MAX_PITCH_RATIO = 0.5


@dataclass(frozen=True)
class SpringDesign:
    """One compression spring, SI.

    Attributes
    ----------
    wire_diameter d, mean_diameter D, free_length L0 : m
    active_coils n, total_coils n_t : coils (ends closed and ground, n_t = n + 2)
    material : the wire
    rate : k, N/m (EN 13906-1 for a designed spring; the catalogue's for a stock one)
    solid_length : L_c, m;  max_load : F_max, N (a designed spring's by :data:`LSM_MAX_LOAD_RULE`, the stress-limited
        load; a cam's follower spring's :func:`usable_max_load`; a catalogue spring's the catalogue's F_n)
    origin : "wire series" or "catalogue"
    part, supplier : catalogue part number and supplier ("" for a designed spring)
    rate_tolerance, free_length_tolerance : catalogue values (relative, m), None for a designed spring
        (EN 15800 then applies)
    target_rate : the rate the spring was designed for, N/m (None for a catalogue spring)
    wire_tolerance : +- deviation of the wire diameter (EN 10270), m: the solid length of a designed spring
        is n_t d_max; 0 for a catalogue spring, whose solid length is the catalogue's
    """

    wire_diameter: float
    mean_diameter: float
    active_coils: float
    total_coils: float
    free_length: float
    material: SpringWire
    rate: float
    solid_length: float
    max_load: float
    origin: str = "wire series"
    part: str = ""
    supplier: str = ""
    rate_tolerance: float | None = None
    free_length_tolerance: float | None = None
    target_rate: float | None = None
    wire_tolerance: float = 0.0

    # -- derived data of the datasheet ---------------------------------------------------------
    @property
    def index(self) -> float:
        return self.mean_diameter / self.wire_diameter

    @property
    def outer_diameter(self) -> float:
        return self.mean_diameter + self.wire_diameter

    @property
    def inner_diameter(self) -> float:
        return self.mean_diameter - self.wire_diameter

    @property
    def stress_correction_factor(self) -> float:
        return float(en13906.bergstraesser_factor(self.index))

    @property
    def tensile_strength(self) -> float:
        return self.material.tensile_strength(self.wire_diameter)

    @property
    def allowable_stress(self) -> float:
        return self.material.allowable_stress(self.wire_diameter)

    @property
    def gap_sum(self) -> float:
        """Least sum of gaps S_a under static load (EN 13906-1), m."""
        return float(en13906.minimum_gap_sum(self.active_coils, self.wire_diameter, self.mean_diameter))

    @property
    def gap_sum_dynamic(self) -> float:
        """Least sum of gaps under cyclic load, 1.5 S_a (EN 13906-1), m."""
        return float(en13906.minimum_gap_sum(self.active_coils, self.wire_diameter, self.mean_diameter, True))

    @property
    def wire_diameter_max(self) -> float:
        """d_max = d + the EN 10270 deviation (designed springs; d for a catalogue spring), m."""
        return self.wire_diameter + self.wire_tolerance

    @property
    def solid_length_max(self) -> float:
        """L_c at the largest wire diameter, n_t d_max (EN 13906-1: L_c <= n_t d_max); the catalogue's L_c, m."""
        return self.solid_length + self.total_coils * self.wire_tolerance

    @property
    def least_working_length(self) -> float:
        """L_n = L_c,max + S_a, static load (EN 13906-1), m."""
        return self.solid_length_max + self.gap_sum

    @property
    def least_working_length_dynamic(self) -> float:
        """L_n = L_c,max + 1.5 S_a, cyclic load (EN 13906-1), m."""
        return self.solid_length_max + self.gap_sum_dynamic

    @property
    def buckling_deflection(self) -> float:
        return float(
            en13906.buckling_deflection(
                self.free_length, self.mean_diameter, self.material.shear_modulus, self.material.youngs_modulus, SEATING
            )
        )

    @property
    def surge_frequency(self) -> float:
        return float(
            en13906.surge_frequency(
                self.wire_diameter,
                self.mean_diameter,
                self.active_coils,
                self.material.shear_modulus,
                self.material.density,
            )
        )

    @property
    def pitch(self) -> float:
        """Unloaded pitch of the active coils, m = (L0 - L_c)/n + d, m."""
        return (self.free_length - self.solid_length) / self.active_coils + self.wire_diameter

    @property
    def mass(self) -> float:
        """Wire mass, rho (pi d^2 / 4) (pi D n_t), kg."""
        return (
            self.material.density
            * math.pi
            * self.wire_diameter**2
            / 4
            * math.pi
            * self.mean_diameter
            * self.total_coils
        )

    @property
    def solid_stress(self) -> float:
        """Uncorrected stress at solid length, 8 D k (L0 - L_c) / (pi d^3), Pa (block safety)."""
        return float(
            en13906.shear_stress(
                self.rate * (self.free_length - self.solid_length), self.wire_diameter, self.mean_diameter
            )
        )

    @property
    def solid_stress_limit(self) -> float:
        """The wire's permissible stress at solid length, tau_c,zul = solid_fraction R_m (0.56 R_m), Pa."""
        return self.material.solid_fraction * self.tensile_strength

    @property
    def block_safe(self) -> bool:
        """True when the spring may be compressed solid: solid stress <= tau_c,zul (:data:`BLOCK_RULE`)."""
        return self.solid_stress <= self.solid_stress_limit

    @property
    def block_rule(self) -> str:
        """The rule of :attr:`block_safe`, with the wire's fraction."""
        return BLOCK_RULE.format(fraction=self.material.solid_fraction)

    @property
    def rate_rounding(self) -> float | None:
        """Bound of |k / k_target - 1| that the rounding of D to 0.1 mm allows, 3 (0.05 mm) / D (k ~ D^-3)."""
        if self.target_rate is None:
            return None
        return 3 * (DIAMETER_ROUNDING / 2) / self.mean_diameter * (1 + 1e-9)

    def label(self) -> str:
        if self.origin == "catalogue":
            return f"{self.part} ({self.supplier})"
        return (
            f"d {self.wire_diameter * 1e3:g} mm, D {self.mean_diameter * 1e3:.1f} mm, n {self.active_coils:g}, "
            f"L0 {self.free_length * 1e3:.4g} mm"
        )


#: How the F_max of the cam's follower spring is found (its sheet states it; the LSM's springs take
#: :data:`LSM_MAX_LOAD_RULE`). A catalogue spring's F_max is the catalogue's own F_n.
MAX_LOAD_RULE = (
    "F_max = min(F_tau, F_n) (EN 13906-1): F_tau = pi d^3 tau_zul / (8 D), the load at the allowable uncorrected "
    "stress, and F_n = k (L0 - L_n), the force at the least working length L_n (with the dynamic sum of gaps under a "
    "cyclic [duty], as the least-working-length check): the spring is never to be worked beyond L_n, so no load "
    "above F_n is usable whatever the stress allows; the load window cam.follower_load_window is taken of it"
)
#: The F_max of a designed spring of the LSM (the sheet states it, with F_n beside it). The load window of
#: ``[springs]`` is taken of the stress-limited load, as the NLP's ``springs.max_load`` is; the force at L_n is
#: stated and the least-working-length check keeps every working length above L_n. Taken of F_n, as the cam's
#: follower springs are (:data:`MAX_LOAD_RULE`), liu2018_built's optimum (working to 95 % of its F_n, 196 N of
#: 206 N) has no spring within [0.2, 0.8]: the NLP would have to know F_n = k (L0 - L_n), which it does not yet.
LSM_MAX_LOAD_RULE = (
    "F_max = F_tau = pi d^3 tau_zul / (8 D), the load at the allowable uncorrected stress (EN 13906-1), of which the "
    "load window (springs.load_window) is taken; F_n = k (L0 - L_n), the force at the least working length, is "
    "stated beside it, and the least-working-length check keeps every working length above L_n"
)
#: A catalogue spring's F_max (the sheet states it).
CATALOGUE_MAX_LOAD_RULE = "F_max = the catalogue's F_n, the load at its least working length"


def least_working_length(spring: SpringDesign, cyclic: bool) -> float:
    """L_n of the spring: L_c,max + S_a, the dynamic sum of gaps under a cyclic ``[duty]`` (EN 13906-1), m."""
    return spring.least_working_length_dynamic if cyclic else spring.least_working_length


def stress_max_load(spring: SpringDesign) -> float:
    """F_tau = pi d^3 tau_zul / (8 D): the load at the wire's allowable uncorrected stress, N (EN 13906-1)."""
    return float(en13906.max_load(spring.wire_diameter, spring.mean_diameter, spring.allowable_stress))


def least_working_length_load(spring: SpringDesign, cyclic: bool) -> float:
    """F_n = k (L0 - L_n): the spring's force at its least working length (:func:`least_working_length`), N."""
    return float(spring.rate * (spring.free_length - least_working_length(spring, cyclic)))


def usable_max_load(spring: SpringDesign, cyclic: bool) -> float:
    """F_max of a follower spring (:data:`MAX_LOAD_RULE`): the lesser of the stress-limited load and the force at
    the least working length, N."""
    return min(stress_max_load(spring), least_working_length_load(spring, cyclic))


def designed_spring(
    material: SpringWire, d: float, D: float, n: float, free_length: float, target_rate: float | None = None
) -> SpringDesign:
    """A spring wound to order from wire ``d``: rate, solid length and F_max from EN 13906-1 (:data:`LSM_MAX_LOAD_RULE`:
    the stress-limited load; the cam's follower spring takes :func:`usable_max_load`)."""
    n_t = float(en13906.total_coils(n))
    return SpringDesign(
        wire_diameter=d,
        mean_diameter=D,
        active_coils=n,
        total_coils=n_t,
        free_length=free_length,
        material=material,
        rate=float(en13906.rate(material.shear_modulus, d, D, n)),
        solid_length=float(en13906.solid_length(n_t, d)),
        max_load=float(en13906.max_load(d, D, material.allowable_stress(d))),
        target_rate=target_rate,
        wire_tolerance=wire_diameter_tolerance(d),
    )


#: What a catalogue's tolerance must be: a spring is never exact (EN 15800 grades: some 5-10 % on the load).
CATALOGUE_TOLERANCE = "a tolerance > 0 (EN 15800 classes give 5-10 %)"


def _catalogue_tolerance(item, attr: str, column: str, factor: float, unit: str) -> float | None:
    """The catalogue's +- tolerance ``attr`` of ``item`` (SI), None (the EN 15800 default) when it gives none.

    Raises
    ------
    ProblemError
        For a tolerance <= 0 or not finite: a zero is no spring's tolerance and a negative one a
        reversed band; neither is replaced by the default.
    """
    value = getattr(item, attr)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        shown = f"{value * factor:g} {unit}" if isinstance(value, (int, float)) else repr(value)[:40]
        raise ProblemError("spring catalogue", f"part {item.part!r}"[:60] + f", {column}", CATALOGUE_TOLERANCE, shown)
    return float(value)


def catalogue_spring(item, material: SpringWire) -> SpringDesign:
    """A stock spring as its catalogue states it (rate, solid length, max load, tolerances).

    A tolerance the catalogue leaves out (None) takes the EN 15800 default of the tolerance analysis;
    one <= 0 is refused (:func:`_catalogue_tolerance`), never replaced.
    """
    return SpringDesign(
        wire_diameter=item.wire_diameter,
        mean_diameter=item.mean_diameter,
        active_coils=item.active_coils,
        total_coils=item.total_coils,
        free_length=item.free_length,
        material=material,
        rate=item.rate,
        solid_length=item.solid_length,
        max_load=item.max_load,
        origin="catalogue",
        part=item.part,
        supplier=item.supplier,
        rate_tolerance=_catalogue_tolerance(item, "rate_tolerance", "rate_tolerance_percent", 100.0, "%"),
        free_length_tolerance=_catalogue_tolerance(
            item, "free_length_tolerance", "free_length_tolerance_mm", 1e3, "mm"
        ),
    )


def wire_series_candidates(
    material: SpringWire, target_rate: float, free_length: float, wire_diameters, max_coils: float = 40.0
) -> list:
    """Every designable spring of the rate: each wire of the series, active coils in 0.5 steps, the mean
    diameter solved for the rate and rounded to 0.1 mm; index inside :data:`INDEX_RANGE` (F_max as
    :func:`designed_spring`)."""
    out = []
    G = material.shear_modulus
    lo, hi = material.diameter_range
    for d in wire_diameters:
        if not lo <= d <= hi:
            continue
        for n in np.arange(MIN_ACTIVE_COILS + COIL_STEP, max_coils + COIL_STEP / 2, COIL_STEP):
            D = float(en13906.mean_diameter_for_rate(G, d, float(n), target_rate))
            D = round(D / DIAMETER_ROUNDING) * DIAMETER_ROUNDING
            if not INDEX_RANGE[0] <= D / d <= INDEX_RANGE[1]:
                continue
            out.append(designed_spring(material, d, D, float(n), free_length, target_rate))
    return out


# -- working state and checks --------------------------------------------------------------------
@dataclass(frozen=True)
class SpringService:
    """A spring's loads and lengths over the stroke in its LSM, SI."""

    force_min: float
    force_max: float
    length_min: float
    length_max: float
    deflection_max: float
    corrected_stress_max: float
    shear_stress_max: float


def service(spring: SpringDesign, design: Design, stroke: float, points: int = 2001) -> SpringService:
    """Loads and lengths of one spring over -q_H..q_H (both halves), with the design's k and l0 (of one spring
    group: for group i of a design of more, ``design.group(i)``, :func:`services`)."""
    _one_group(design, "the service of a spring")
    q = np.linspace(-stroke, stroke, points)
    deltas = np.concatenate([np.asarray(c, float).ravel() for c in lsm.compression(design, q)])
    fmin, fmax = design.k * deltas.min(), design.k * deltas.max()
    return SpringService(
        force_min=float(fmin),
        force_max=float(fmax),
        length_min=float(design.l0 - deltas.max()),
        length_max=float(design.l0 - deltas.min()),
        deflection_max=float(deltas.max()),
        corrected_stress_max=float(en13906.corrected_stress(fmax, spring.wire_diameter, spring.mean_diameter)),
        shear_stress_max=float(en13906.shear_stress(fmax, spring.wire_diameter, spring.mean_diameter)),
    )


def services(springs, design: Design, stroke: float, points: int = 2001) -> tuple:
    """The :func:`service` of each spring group's spring in its own group (``springs``: one per group)."""
    springs = tuple(springs)
    if len(springs) != design.n_groups:
        raise ValueError(f"{len(springs)} springs for a design of {design.n_groups} spring groups")
    return tuple(service(sp, design.group(i), stroke, points) for i, sp in enumerate(springs))


def _one_group(design: Design, what: str) -> None:
    if design.more_groups:
        raise ValueError(f"{what} is of one spring group: pass design.group(i) (a design of {design.n_groups})")


def group_name(name: str, group: int | None) -> str:
    """The name of a check or requirement of spring group ``group`` (1-based): ``name_<group>``; ``name`` for
    None (a design of one group)."""
    return name if group is None else f"{name}_{group}"


def for_group(checks, group: int | None) -> tuple:
    """Checks of one spring group's part named for the group (:func:`group_name`) and their notes saying so;
    as they are for None (one group)."""
    if group is None:
        return tuple(checks)
    return tuple(c.replace(name=group_name(c.name, group), note=f"group {group}: {c.note}") for c in checks)


def service_of(spring: SpringDesign, design: Design, force_min: float, force_max: float, length_min: float):
    """The :class:`SpringService` from the extreme loads and the shortest installed length over the stroke
    (the registry's values of ``spring_load_min``, ``spring_load_max`` and ``least_working_length``)."""
    return SpringService(
        force_min=float(force_min),
        force_max=float(force_max),
        length_min=float(length_min),
        length_max=float(design.l0 - force_min / design.k),
        deflection_max=float(design.l0 - length_min),
        corrected_stress_max=float(en13906.corrected_stress(force_max, spring.wire_diameter, spring.mean_diameter)),
        shear_stress_max=float(en13906.shear_stress(force_max, spring.wire_diameter, spring.mean_diameter)),
    )


def spring_checks(
    spring: SpringDesign, design: Design, stroke: float, neighbour_distance: float | None = None, points: int = 2001
) -> tuple:
    """The spring's own checks in its LSM over the whole stroke (one :class:`Check` each): index, coils,
    pitch, corrected stress, buckling and room between neighbours. The load window and the least working
    length are requirements of the registry (:func:`export_registry`), not checked here.

    ``neighbour_distance``: the least distance between the axes of neighbouring springs over the
    stroke (from :func:`synth.manufacture.hinges.neighbour_distance`), None when a spring has no neighbour.
    """
    return part_checks(spring, service(spring, design, stroke, points), neighbour_distance)


def part_checks(spring: SpringDesign, s: SpringService, neighbour_distance: float | None = None) -> tuple:
    """The checks of :func:`spring_checks` from the spring's :class:`SpringService` in its LSM."""
    checks = [
        Check(
            "spring_index_min",
            spring.index,
            INDEX_RANGE[0],
            ">=",
            "1",
            "EN 13906-1, EN 15800",
            f"spring index w = D/d within the {INDEX_SCOPE}",
        ),
        Check(
            "spring_index_max",
            spring.index,
            INDEX_RANGE[1],
            "<=",
            "1",
            "EN 13906-1",
            f"spring index w = D/d within the {INDEX_SCOPE}",
        ),
        Check(
            "active_coils",
            spring.active_coils,
            MIN_ACTIVE_COILS,
            ">=",
            "1",
            "EN 13906-1",
            "at least 2 active coils for the rate formula",
        ),
        Check(
            "coil_pitch",
            spring.pitch,
            MAX_PITCH_RATIO * spring.mean_diameter,
            "<=",
            "m",
            "EN 13906-1",
            "unloaded pitch (L0 - L_c)/n + d <= D/2 (helix angle <= 9 deg, where the formulas hold; check)",
        ),
        Check(
            "spring_stress",
            s.corrected_stress_max,
            spring.allowable_stress,
            "<=",
            "Pa",
            "EN 13906-1",
            f"corrected stress k_B 8 D F / (pi d^3) at the largest working load <= "
            f"{spring.material.allowable_fraction:g} R_m (conservative: static design allows the uncorrected)",
        ),
        Check(
            "buckling",
            s.deflection_max,
            spring.buckling_deflection,
            "<=",
            "m",
            "EN 13906-1",
            "largest deflection <= critical deflection s_K, both ends hinged (nu = 1); a guide rod adds margin",
        ),
    ]
    if neighbour_distance is not None:
        checks.append(
            Check(
                "neighbour_clearance",
                spring.outer_diameter,
                neighbour_distance - NEIGHBOUR_CLEARANCE,
                "<=",
                "m",
                "",
                f"outer coil diameter <= least distance between neighbouring spring axes "
                f"over the stroke - {NEIGHBOUR_CLEARANCE * 1e3:g} mm",
            )
        )
    return tuple(checks)


# -- the spring's requirements in the registry ------------------------------------------------------
@dataclass(frozen=True)
class PartLimits:
    """What only export knows of the chosen parts, read by the requirements :func:`export_registry` adds (SI).

    Attributes
    ----------
    least_working_length : L_n = L_c,max + S_a of the chosen spring (EN 13906-1), m
    least_working_length_dynamic : L_n = L_c,max + 1.5 S_a, the limit under a cyclic ``[duty]``, m (None:
        the static one)

    A problem-file key would carry it instead (``springs.least_working_length``, m, optional); until
    synth/problem has one, export passes it here.
    """

    least_working_length: float
    least_working_length_dynamic: float | None = None

    @classmethod
    def of(cls, spring: SpringDesign) -> PartLimits:
        return cls(float(spring.least_working_length), float(spring.least_working_length_dynamic))

    def least_working_length_limit(self, problem) -> float:
        """The limit of ``least_working_length``: the part's own L_n, with the dynamic S_a when the problem has
        a ``[duty]`` (the springs are cyclically loaded, EN 13906-1), m."""
        if self.least_working_length_dynamic is not None and is_cyclic(problem):
            return self.least_working_length_dynamic
        return self.least_working_length


def is_cyclic(problem) -> bool:
    """True when the problem has a ``[duty]``: its springs and bar are cyclically loaded."""
    return getattr(problem, "duty", None) is not None


def installed_lengths(design: Design, q, ctx=None):
    """Installed length of one spring of each half (of each group), l0 - delta_i(q) (Eq. 24), m."""
    if not design.more_groups:
        return tuple(design.l0 - delta for delta in lsm.compression(design, q))
    free = [g.l0 for g in design.groups for _ in range(2)]
    return tuple(l0 - delta for l0, delta in zip(free, lsm.compression(design, q), strict=True))


@functools.cache
def _of_group(value, group: int):
    """A requirement value of the springs of group ``group`` (1-based) only: ``value`` of its one-group design
    (one function per value and group: the registry's compiled functions are cached by their values)."""

    def of_group(design: Design, q, ctx=None):
        return value(design.group(group - 1), q, ctx)

    return of_group


def least_working_length_requirement(parts: PartLimits, group: int | None = None) -> Requirement:
    """Coil bind: the shortest installed length over the stroke >= the chosen spring's L_n (EN 13906-1).

    At the nominal free length it is ``spring_compression`` with ``springs.max_compression`` =
    (l0 - L_n)/l0 (as export sets it); for a spring whose free length deviates (a tolerance sample) it
    is the exact form: L_n belongs to the wire and the coils, not to l0.

    ``group``: the requirement of the springs of that group (1-based) of a design of more, with its own spring's
    L_n (named ``least_working_length_<group>``); None: every spring of a one-group design.
    """
    return Requirement(
        group_name("least_working_length", group),
        installed_lengths if group is None else _of_group(installed_lengths, group),
        ">=",
        parts.least_working_length_limit,
        "m",
        "EN 13906-1",
        ("" if group is None else f"group {group}: ")
        + "shortest installed length over the stroke >= L_n = L_c,max + S_a of the spring (L_c at the largest wire "
        "diameter of EN 10270; S_a x 1.5 under a cyclic [duty])",
        where="stroke",
        halves=True,
        relaxable=False,
        limit_doc="the chosen spring's L_n (export)",
    )


def compression_limit(spring: SpringDesign) -> float:
    """The largest compression the spring allows as a fraction of its free length, (L0 - L_n)/L0."""
    return (spring.free_length - spring.least_working_length) / spring.free_length


def group_springs(springs, group: int):
    """``[springs]`` of one spring group (1-based) of a problem of more: the group's own limits (``max_load_2``,
    ``load_window_2``, ``max_compression_2``, else the section's) as the section's, no per-group keys."""
    load, window, compression = springs.limits_of(group)
    return dataclasses.replace(
        springs, max_load=load, load_window=tuple(window), max_compression=compression, group_limits=None
    )


class SpringsView:
    """A problem with another ``[springs]``, as the limits and the seats read it (one spring group's spring of
    a design of more: not validated, never solved)."""

    def __init__(self, problem, springs):
        self._problem, self.springs = problem, springs

    def __getattr__(self, name):
        return getattr(self._problem, name)


def springs_with(springs, spring):
    """``[springs]`` (a :class:`~synth.problem.types.SpringSpec`) with the spring's F_max as ``max_load`` and
    its least working length as the compression limit, (L0 - L_n)/L0.

    ``spring``: a sequence of one spring per group for a design of more than one group: each group's own limits
    (``group_limits``, ``[springs] max_load_<g>``, ``max_compression_<g>``) are then its spring's, its load window
    its own as the problem gives it, and ``max_load``, ``max_compression`` the first group's (the flat spring of
    the sheet, as the flat design fields are the first group's)."""
    if not isinstance(spring, SpringDesign):
        springs_of = tuple(spring)
        if len(springs_of) > 1:
            own = tuple(
                (sp.max_load, tuple(springs.limits_of(g)[1]), compression_limit(sp))
                for g, sp in enumerate(springs_of, start=1)
            )
            return dataclasses.replace(springs, max_load=own[0][0], max_compression=own[0][2], group_limits=own)
        spring = springs_of[0]
    return dataclasses.replace(
        springs,
        max_load=spring.max_load,
        max_compression=(spring.free_length - spring.least_working_length) / spring.free_length,
    )


def _stiffness_at_zero(design: Design, q, ctx=None):
    """K_ACFS(0), N/rad (Eq. 30; the registry's stiffness at the working point)."""
    return lsm.stiffness(design, 0.0)


#: K_ACFS(0) > 0: the build's working point is statically stable, whatever ``min_stiffness`` says (a
#: limit of 0 with no round-off allowance, so a negative stiffness never passes).
POSITIVE_STIFFNESS = Requirement(
    "positive_stiffness",
    _stiffness_at_zero,
    ">=",
    lambda p: 0.0,
    "N/rad",
    "Eq. 30-32",
    "K_ACFS(0) > 0: the LSM is stable at the working point (a sample with K(0) <= 0 falls off it)",
    relaxable=False,
    rtol=0.0,
    limit_doc="0 (export)",
)


#: The registry requirements of every spring at once that :func:`export_registry` gives each group of its own
#: (the load window and the compression limit, whose limits are the spring's).
PER_SPRING = ("spring_load_min", "spring_load_max", "spring_compression")


def group_load_requirements(spring: SpringDesign, group: int) -> tuple:
    """The load window of the springs of group ``group`` (1-based) with their own spring's F_max:
    ``spring_load_min_<group>``, ``spring_load_max_<group>`` (the registry's ``spring_load_min``,
    ``spring_load_max`` of that group's springs, the limits ``springs.load_window`` x this spring's F_max)."""
    out = []
    for name, end in (("spring_load_min", 0), ("spring_load_max", 1)):
        r = DEFAULT[name]
        out.append(
            dataclasses.replace(
                r,
                name=group_name(name, group),
                value=_of_group(r.value, group),
                limit=lambda p, end=end, f_max=spring.max_load: p.springs.limits_of(group)[1][end] * f_max,
                note=f"group {group}: {r.note} (F_max of the group's spring)",
                key=None,
                key_value=None,
                limit_doc=f"springs.load_window_{group}[{end}] (or load_window) x F_max of group {group}'s spring",
            )
        )
    return tuple(out)


def export_registry(spring, base: Registry = DEFAULT) -> Registry:
    """The registry export checks a design with the spring ``spring`` against: ``base``, the spring's
    least working length (coil bind) and K_ACFS(0) > 0 (:data:`POSITIVE_STIFFNESS`); every sample of the
    tolerance analysis is accepted by the same requirements.

    ``spring``: a sequence of one spring per group for a design of more than one spring group: the
    requirements of :data:`PER_SPRING` are then each group's, with its own spring's F_max and L_n
    (:func:`group_load_requirements`, ``least_working_length_<g>``), not one for every spring."""
    if not isinstance(spring, SpringDesign):
        springs = tuple(spring)
        if len(springs) == 1:
            return export_registry(springs[0], base)
        extra = []
        for g, sp in enumerate(springs, start=1):
            extra += [*group_load_requirements(sp, g), least_working_length_requirement(PartLimits.of(sp), g)]
        if POSITIVE_STIFFNESS.name not in base:
            extra.append(POSITIVE_STIFFNESS)
        return base.without(*PER_SPRING).extended(*extra)
    extra = [least_working_length_requirement(PartLimits.of(spring))]
    if POSITIVE_STIFFNESS.name not in base:
        extra.append(POSITIVE_STIFFNESS)
    return base.extended(*extra)


#: The registry requirements the pre-check of a candidate spring asks (its load window and coil bind).
PRECHECK = ("spring_load_min", "spring_load_max", "least_working_length")


def is_dynamic_grade(spring: SpringDesign) -> bool:
    """True for a wire of an EN 10270 grade for dynamic duty (:data:`synth.materials.SPRING_FATIGUE`)."""
    data = SPRING_FATIGUE.get(spring.material.name)
    return bool(data is not None and data.dynamic_grade)


def rank_key(spring: SpringDesign, cyclic: bool = False):
    """Ranking of designable springs before re-optimisation: under a cyclic duty (``cyclic``) a wire of a
    dynamic-duty grade first (EN 10270-1: D grades for frequent or predominantly dynamic loading); then a
    practical index, block safety, then light."""
    practical = PRACTICAL_INDEX[0] <= spring.index <= PRACTICAL_INDEX[1]
    key = (not practical, not spring.block_safe, spring.mass)
    return ((not is_dynamic_grade(spring),) + key) if cyclic else key


def preferred_wire(problem, material: str | None, default: str) -> tuple:
    """The wire of a designed spring and why: ``material`` when the user names one; else ``default``, which under
    a cyclic ``[duty]`` gives way to its dynamic-duty grade (EN 10270-1 SH -> DH,
    :data:`synth.materials.DYNAMIC_GRADE`).

    Returns
    -------
    (material, note) : the wire's key and a note for the sheet (None: unchanged)
    """
    if material is not None:  # named by the user: kept
        return material, None
    if not is_cyclic(problem) or default not in DYNAMIC_GRADE:
        return default, None
    dynamic = DYNAMIC_GRADE[default]
    return dynamic, (
        f"spring wire {dynamic} instead of the default {default}: the [duty] is cyclic, and EN 10270-1 calls for "
        "a grade for dynamic duty (D) under frequent or predominantly dynamic loading, S grades being for static "
        "or infrequent dynamic loading"
    )


def block_check(spring: SpringDesign) -> Check:
    """The block (solid) stress against the wire's permissible tau_c,zul (:data:`BLOCK_RULE`): a check of export
    under a cyclic duty (EN 13906-1 asks it of a dynamically loaded spring)."""
    return Check(
        "block_stress",
        spring.solid_stress,
        spring.solid_stress_limit,
        "<=",
        "Pa",
        "EN 13906-1",
        spring.block_rule,
    )


def sheet_keys(spring: SpringDesign, problem) -> dict:
    """The spring section's keys of the standard's points (SI): the solid length at the largest wire diameter,
    the sum of gaps and the least working length the build is checked with (dynamic under a ``[duty]``), the
    stress-limited load and the force at L_n with the F_max rule (:data:`LSM_MAX_LOAD_RULE`), the index scopes and
    the block rule."""
    cyclic = is_cyclic(problem)
    return {
        "wire_diameter_tolerance": spring.wire_tolerance,
        "wire_diameter_max": spring.wire_diameter_max,
        "wire_diameter_tolerance_source": WIRE_DIAMETER_TOLERANCE_SOURCE
        if spring.origin != "catalogue"
        else "the catalogue's solid length",
        "solid_length_max": spring.solid_length_max,
        "gap_sum_static": spring.gap_sum,
        "gap_sum": spring.gap_sum_dynamic if cyclic else spring.gap_sum,
        "gap_sum_rule": (
            f"dynamic: {DYNAMIC_GAP_FACTOR:g} x n (0.0015 D^2/d + 0.1 d), the springs cycle ([duty]; EN 13906-1)"
            if cyclic
            else "static: n (0.0015 D^2/d + 0.1 d) (EN 13906-1; x 1.5 under a cyclic [duty])"
        ),
        "least_working_length": least_working_length(spring, cyclic),
        "least_working_length_rule": "L_n = L_c,max + S_a, L_c,max = n_t d_max (EN 13906-1)",
        "max_load_stress": stress_max_load(spring),
        "max_load_least_working_length": least_working_length_load(spring, cyclic),
        "max_load_rule": LSM_MAX_LOAD_RULE if spring.origin != "catalogue" else CATALOGUE_MAX_LOAD_RULE,
        "index_scope": INDEX_SCOPE,
        "block_rule": spring.block_rule,
        "solid_stress_limit": spring.solid_stress_limit,
        "dynamic_grade": is_dynamic_grade(spring),
    }
