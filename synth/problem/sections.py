"""The sections of a problem file as frozen dataclasses, all in SI (the :class:`~synth.problem.types.Problem`
holds one of each; it validates them together on construction).

Every default is the schema's: a field ``x: float = SCHEMA`` takes its key's default
(:func:`_schema_defaults`; a scenario's by kind from
:func:`synth.problem.schema.scenario_defaults`), so a section built in Python and one read from a file
that leaves the key out hold the same value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from synth.model.drive import INERTIA_PARTS, input_inertia
from synth.problem.schema import DRAWING_TOLERANCES, SCENARIO_KEYS, SECTIONS, TOLERANCE_KINDS, scenario_defaults

#: The default of a field that is its schema key's (``x: float = SCHEMA``), put in by :func:`_schema_defaults`.
SCHEMA: Any = object()


def _schema_defaults(section: str):
    """A class decorator (below ``@dataclass``): each field whose value in the class body is :data:`SCHEMA`
    takes the default of its key in the schema of ``section`` (``"scenarios"``: of a scenario table), a
    list as a tuple; a field that is not an optional key there is a mistake (KeyError)."""
    schema = SCENARIO_KEYS if section == "scenarios" else SECTIONS[section]

    def decorate(cls):
        for name, value in list(vars(cls).items()):
            if value is SCHEMA:
                key = schema[name]
                if key.required:
                    raise KeyError(f"{section}.{name} is required: it has no default")
                setattr(cls, name, tuple(key.default) if isinstance(key.default, list) else key.default)
        return cls

    return decorate


@dataclass(frozen=True)
@_schema_defaults("requirements")
class Requirements:
    """``[requirements]``.

    Attributes
    ----------
    rated_force : F_st at the working point, N
    design_force : largest force setting (sizes the torsion bar, Q_C = design_force * R), N
    min_force : smallest force setting (no torque reversal), N
    stroke : half stroke q_H, rad
    control_window : half width of the window where min_stiffness applies, rad
    min_stiffness : lower bound of K_ACFS over the control window, N/rad
    max_force_error : optional bound of |F - F_st| over the stroke, N
    max_force_error_window : optional bound of |F - F_st| over the control window, N
    """

    rated_force: float
    design_force: float
    min_force: float
    stroke: float
    control_window: float
    min_stiffness: float
    max_force_error: float | None = SCHEMA
    max_force_error_window: float | None = SCHEMA
    max_force_error_built: float | None = SCHEMA
    max_force_error_built_window: float | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("envelope")
class Envelope:
    """``[envelope]``.

    Attributes
    ----------
    reel_radius : R, m
    torsion_bar_length_max : largest active torsion-bar length, m
    e_max : largest outer-hinge radius, m
    r_min : smallest inner-hinge radius, m
    hinge_gap_min : least e - r, m
    housing_radius : inner radius of the housing the spring assemblies sweep inside, m (None: not checked)
    """

    reel_radius: float
    torsion_bar_length_max: float
    e_max: float
    r_min: float
    hinge_gap_min: float = SCHEMA
    housing_radius: float | None = SCHEMA


@dataclass(frozen=True)
class TorsionBarSpec:
    """``[torsion_bar]``.

    Attributes
    ----------
    shear_modulus : G, Pa
    allowable_shear_stress : tau_P, Pa
    material : name from the built-in table, or None
    source : citation of the values
    """

    shear_modulus: float
    allowable_shear_stress: float
    material: str | None = None
    source: str = "problem file"


@dataclass(frozen=True)
@_schema_defaults("springs")
class SpringSpec:
    """``[springs]``.

    Attributes
    ----------
    count : number of springs n, of every group together
    max_load : maximum load of one spring F_max, N (of every group)
    load_window : working loads as fractions of F_max, (low, high)
    max_compression : largest compression over the stroke as a fraction of the free length, (l0 - L_n)/l0
        with L_n the least working length (solid length plus gaps, EN 13906-1); 0.6 is a typical value
        for cold-coiled springs to replace by the datasheet's
    groups : the springs of each group when there is more than one (:mod:`synth.problem.groups`), None for one
    outer_diameter : the widest of a spring assembly across its axis, m, or None: the least distance between
        neighbouring spring axes (:mod:`synth.model.layout`)
    radial_force_max : the largest net sideways force of the springs on the disc, N, or None (then 1 % of the rated
        force where a group has fewer than two springs in a plane)
    group_limits : with per-group keys (``max_load_2``, ``load_window_2``, ``max_compression_2``), each group's
        ``(max_load, load_window, max_compression)``; None when every group has the section's
    """

    count: int
    max_load: float
    load_window: tuple[float, float] = SCHEMA
    max_compression: float = SCHEMA
    groups: tuple | None = SCHEMA
    outer_diameter: float | None = SCHEMA
    radial_force_max: float | None = SCHEMA
    group_limits: tuple | None = None

    @property
    def group_counts(self) -> tuple:
        """The springs of each group: ``groups``, or ``(count,)`` for the one group of the paper's layout."""
        return tuple(self.groups) if self.groups else (self.count,)

    def limits_of(self, group: int) -> tuple:
        """``(max_load, load_window, max_compression)`` of a spring group (1-based): its own (``max_load_2``, ..)
        where given, else the section's."""
        if self.group_limits:
            return self.group_limits[group - 1]
        return self.max_load, self.load_window, self.max_compression


@dataclass(frozen=True)
@_schema_defaults("objective")
class Objective:
    """``[objective]``.

    Attributes
    ----------
    minimise : "force_error" | "spring_energy" | "weighted"
    force_error_measure : "max" (minimax over the stroke samples) or "rms"
    weight_force_error, weight_spring_energy : weights of the normalised objectives
    spring_energy_max : optional epsilon cap on the spring energy, J
    force_error_max : optional epsilon cap on the force error measure, N
    controller : "fixed" (the [controller] as given) or "free" (its P, D and correction-link times are
        designed with the mechanism: :mod:`synth.loop`)
    """

    minimise: str = SCHEMA
    force_error_measure: str = SCHEMA
    controller: str = SCHEMA
    weight_force_error: float = 1.0
    weight_spring_energy: float = 1.0
    spring_energy_max: float | None = SCHEMA
    force_error_max: float | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("solver")
class SolverOptions:
    """``[solver]``.

    Attributes
    ----------
    samples : stroke points of the NLP
    multistart : number of starts
    seed : seed of the Latin hypercube of starts
    dense_points : points of the dense re-check
    max_refinements : rounds of sample refinement after a dense-check violation
    tolerance : IPOPT tol
    """

    samples: int = SCHEMA
    multistart: int = SCHEMA
    seed: int = SCHEMA
    dense_points: int = SCHEMA
    max_refinements: int = SCHEMA
    tolerance: float = SCHEMA


@dataclass(frozen=True)
class ToleranceBand:
    """A manufacturing tolerance: the deviation from nominal lies in [lower, upper] (lower <= 0 <= upper).

    Attributes
    ----------
    lower, upper : deviations, SI (or fractions of the nominal when ``relative``)
    relative : True when given in % of the nominal
    """

    lower: float
    upper: float
    relative: bool = False

    def absolute(self, nominal: float) -> tuple[float, float]:
        """The band as SI deviations (lower, upper) about ``nominal``."""
        if self.relative:
            return self.lower * abs(nominal), self.upper * abs(nominal)
        return self.lower, self.upper


#: The design parameters a ``[tolerances]`` section may tolerance (G is the torsion bar's); the drawing
#: tolerances (``preload``, ``hinge_position``) are bands too, of quantities that are no design parameter.
TOLERANCED = tuple(k for k in TOLERANCE_KINDS if k not in DRAWING_TOLERANCES)


@dataclass(frozen=True)
@_schema_defaults("tolerances")
class Tolerances:
    """``[tolerances]``: manufacturing tolerances and the Monte Carlo settings of ``synth export``.

    Attributes
    ----------
    bands : parameter name (one of :data:`TOLERANCED`) -> ToleranceBand; absent ones take the
        export's documented defaults (EN 15800 for the spring's k and l0)
    distribution : "normal" (sigma = half band / 3, truncated at the band) or "uniform"
    samples : Monte Carlo samples
    seed : seed of the sampling
    grade : EN 15800 grade of the spring defaults (1, 2 or 3)
    max_force_error : acceptance limit of the max force error over the stroke, N (None: the
        requirement's, if any)
    yield_min : least share of the samples in spec after the adjustment for ``synth export`` to pass
    assembly : "default" | "matched" | "per_half" | "matched_per_half" (the assembly the yield is of)
    relaxation : loss of spring force before a re-adjustment, fraction of the highest working load (None:
        EN 13906-1 at the stress and the ``[duty]`` temperature; no relaxation without ``[duty]``)

    The spring: ``k`` is the drawing's rate tolerance, ``preload`` the tolerance of the force at the installed
    length (EN 15800 A_F by default), the free length a reference dimension; an ``l0`` band switches to a
    free-length specification (L0 and the rate toleranced independently, as a stock spring's catalogue).
    ``hinge_position``: the angular position tolerance of every hinge hole (default ISO 2768-1 f at its radius);
    a ``phi`` band without it draws one deviation common to every spring's offset instead of the holes'.
    """

    bands: dict = field(default_factory=dict)
    distribution: str = SCHEMA
    samples: int = SCHEMA
    seed: int = SCHEMA
    grade: int = SCHEMA
    max_force_error: float | None = SCHEMA
    yield_min: float = SCHEMA
    assembly: str = SCHEMA
    relaxation: float | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("dynamics")
class Dynamics:
    """``[dynamics]``: drive train, friction, drive and sensor (model.md section 5), SI.

    Attributes
    ----------
    J1 : input-side inertia at the LSM input, kg*m^2: given whole, or (J_motor + J_brake) i^2 +
        J_reducer + J_coupling + J_in from its parts (Eq. 44, :func:`synth.model.drive.input_inertia`)
    J_motor, J_brake : motor-side inertias, kg*m^2 (None: J1 given whole);  gear_ratio : i
    J_reducer, J_coupling, J_in : LSM-side inertias of the input, kg*m^2
    J2 : reel and output terminal, kg*m^2
    J1_assemblies, J2_assemblies : the spring assemblies' share of J1 and J2 (included in them), kg*m^2;
        ``synth export`` sets them from the spring's geometry (:mod:`synth.model.assembly`) and writes them
        into its sheet, so that a sheet exported again replaces the share instead of adding it twice
    mu1, mu2, mu3 : viscous friction: input-ground, input-output, output-ground, N*m*s/rad
    coulomb_input, coulomb_output, coulomb_relative : Coulomb friction torques, N*m
    friction_model : "stick_slip" (Karnopp stick band, every pair) or "smooth" (F_C tanh(v / v_s))
    friction_velocity : v_s, the stick band or the tanh width, rad/s
    motor_gain, motor_time_constant, motor_damping : Km, Tm (s), xi_m of Eq. 52
    speed_loop_gain : k_v, the drive's torque per unit speed error at the LSM input, N*m*s/rad;
        None: an ideal speed source (the paper's Eq. 52-53)
    speed_limit : at the LSM input, rad/s;  torque_limit : at the LSM input, N*m
    servo_period : s;  sensor_noise : RMS, N;  sensor_resolution : N;  delay : one period
    substeps : RK4 steps per servo period
    coupling_stiffness, coupling_damping : a compliant element (N*m/rad, N*m*s/rad) between the drive body
        (J1 - coupling_inertia, on which the speed loop acts) and the LSM input body (coupling_inertia):
        a two-mass mode; None: one rigid input body J1
    coupling_inertia : the part of J1 beyond the compliant element, kg*m^2
    sensor_time_constant : first-order filter of the force sensor, s (0: none)
    jit : compile the simulation loop to C (CasADi's virtual machine when no compiler works)
    """

    J1: float
    J2: float
    motor_gain: float
    motor_time_constant: float
    motor_damping: float
    speed_limit: float
    torque_limit: float
    J_motor: float | None = SCHEMA
    J_brake: float = SCHEMA
    gear_ratio: float = SCHEMA
    J_reducer: float = SCHEMA
    J_coupling: float = SCHEMA
    J_in: float = SCHEMA
    mu1: float = SCHEMA
    mu2: float = SCHEMA
    mu3: float = SCHEMA
    coulomb_input: float = SCHEMA
    coulomb_output: float = SCHEMA
    coulomb_relative: float = SCHEMA
    friction_model: str = SCHEMA
    friction_velocity: float = SCHEMA
    servo_period: float = SCHEMA
    sensor_noise: float = SCHEMA
    sensor_resolution: float = SCHEMA
    delay: bool = SCHEMA
    substeps: int = SCHEMA
    jit: bool = SCHEMA
    source: str = SCHEMA
    speed_loop_gain: float | None = SCHEMA
    J1_assemblies: float = SCHEMA
    J2_assemblies: float = SCHEMA
    coupling_stiffness: float | None = SCHEMA
    coupling_damping: float = SCHEMA
    coupling_inertia: float | None = SCHEMA
    sensor_time_constant: float = SCHEMA

    @property
    def coupled(self) -> bool:
        """The input side is two bodies joined by a compliant element (``coupling_stiffness`` given)."""
        return self.coupling_stiffness is not None

    @property
    def drive_inertia(self) -> float:
        """The drive body's inertia at the LSM input, kg*m^2: J1 less the ``coupling_inertia`` beyond the
        compliant element (all of J1 when rigid)."""
        return self.J1 - (self.coupling_inertia or 0.0) if self.coupled else self.J1

    @property
    def inertia_parts(self) -> tuple | None:
        """The values of :data:`~synth.model.drive.INERTIA_PARTS` when J1 comes from them (Eq. 44)."""
        if self.J_motor is None:
            return None
        parts = tuple(getattr(self, k) for k in INERTIA_PARTS)
        return parts if input_inertia(*parts) == self.J1 else None


@dataclass(frozen=True)
@_schema_defaults("controller")
class ControllerSpec:
    """``[controller]``: C(s) = P + D N s/(s + N) (Eq. 61), Gc(s) = (tz s + 1)/(tp s + 1) (Eq. 62).

    Units: P in (rad/s)/N, D in (rad/s)/(N/s), N in rad/s, times in s; ``designed_at_stiffness``: the
    K_ACFS(0) it was designed for, N/rad (None: not stated); the model loop's stiffness window is the
    interval around it (:mod:`synth.loop`).
    """

    P: float = SCHEMA
    D: float = SCHEMA
    N: float = SCHEMA
    correction_zero_time: float = SCHEMA
    correction_pole_time: float = SCHEMA
    enabled: bool = SCHEMA
    designed_at_stiffness: float | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("scenarios")
class Scenario:
    """One ``[[scenarios]]`` table, SI (see README for the keys of each kind); ``duration``, ``settle``,
    ``controller`` and ``amplitude`` left None take their defaults by kind
    (:func:`synth.problem.schema.scenario_defaults`), ``setpoint`` None is the rated force."""

    name: str
    kind: str
    duration: float = SCHEMA
    settle: float = SCHEMA
    setpoint: float | None = SCHEMA
    initial_q: float = SCHEMA
    controller: bool = SCHEMA
    seed: int = SCHEMA
    frequency: float = SCHEMA
    amplitude: float | None = SCHEMA
    impulse: float = SCHEMA
    rise_time: float = SCHEMA
    mass: float = SCHEMA
    gravity_target: float = SCHEMA
    external_force: float = SCHEMA
    external_frequency: float = SCHEMA
    file: str | None = SCHEMA
    frequencies: tuple = SCHEMA
    amplitudes: tuple = SCHEMA
    cycles: int = SCHEMA
    settle_cycles: int = SCHEMA
    coulomb: bool = SCHEMA

    def __post_init__(self):
        # duration, settle, controller and amplitude left None take their defaults by kind
        for key, value in scenario_defaults(
            self.kind,
            self.duration,
            self.settle,
            self.controller,
            self.amplitude,
            self.frequency,
            self.cycles,
            self.settle_cycles,
        ).items():
            object.__setattr__(self, key, value)


@dataclass(frozen=True)
@_schema_defaults("plant")
class IdentifiedPlant:
    """``[plant]``: F(s) / omega_cmd(s) identified from measurements (Eq. 60), descending powers of s.

    ``identified_at_stiffness``: K_ACFS(0) of the design it was identified on, N/rad (None: that of the
    file's [design], or unknown without one); verify checks the identified loop only near it."""

    numerator: tuple
    denominator: tuple
    source: str = SCHEMA
    identified_at_stiffness: float | None = SCHEMA
    accuracy: float = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("verification")
class Verification:
    """``[verification]``: requirements of ``synth verify`` (None: not required).

    Attributes
    ----------
    bandwidth_min : least gain-crossover frequency, Hz
    gain_margin_min : dB;  phase_margin_min : rad
    steady_state_error_max : fixed-end scenarios, N
    dynamic_force_error_max : scenarios with a moving end or a payload, N
    peak_q_max : every scenario, rad
    controller_hf_gain_max : ``synth tune``'s bound of |C(jw) Gc(jw)| as w -> inf, (rad/s)/N
    settling_time_max : bound of 4 / |Re p| for the slowest closed-loop pole p of each loop, s
    limits : "fail" (None: the default) or "warn": what a scenario that reaches the control window or a
        drive limit is, in simulate and verify alike
    """

    bandwidth_min: float | None = SCHEMA
    gain_margin_min: float | None = SCHEMA
    phase_margin_min: float | None = SCHEMA
    steady_state_error_max: float | None = SCHEMA
    dynamic_force_error_max: float | None = SCHEMA
    peak_q_max: float | None = SCHEMA
    controller_hf_gain_max: float | None = SCHEMA
    settling_time_max: float | None = SCHEMA
    limits: str | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("hinges")
class Hinges:
    """``[hinges]``: the bearings of the springs' pins and their guides (the built unit's friction).

    Attributes
    ----------
    bearing : "plain", "needle", "ball" or "ideal" (frictionless, the model of Eq. 22-30)
    pin_diameter : pin diameter at both hinges of a spring, m (None: sized by
        :func:`synth.materials.pin_diameter` at ``pin_design_load``)
    pin_design_load : the spring load the default pin is sized for, N (None: ``springs.max_load``)
    friction_coefficient : bearing friction referred to the pin radius (None: the bearing's, of
        :data:`synth.materials.BEARINGS`)
    guide : "none" or "rod" (a guide rod inside each spring)
    guide_friction_coefficient : spring on its rod (None: :data:`synth.materials.GUIDE`'s)
    guide_transverse_fraction : transverse force of a spring on its rod per unit axial force (None:
        :data:`synth.materials.GUIDE`'s)
    source : where the bearing data come from
    """

    bearing: str
    pin_diameter: float | None = SCHEMA
    pin_design_load: float | None = SCHEMA
    friction_coefficient: float | None = SCHEMA
    guide: str = SCHEMA
    guide_friction_coefficient: float | None = SCHEMA
    guide_transverse_fraction: float | None = SCHEMA
    source: str = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("duty")
class Duty:
    """``[duty]``: the service a unit must survive (fatigue and relaxation checks of ``synth export``).

    Attributes
    ----------
    cycles : design life, load cycles (with ``scenario``: repetitions of its trace)
    stroke : half amplitude of a load cycle in q, rad (None: the full stroke q_H)
    scenario : name of a ``[[scenarios]]`` whose simulated q trace gives the cycles (rainflow), or None
    shot_peened : springs and torsion bar shot-peened
    temperature : service temperature, deg C
    readjust_interval : load cycles between re-adjustments of l_st and q_st (None: none over the life)
    hours_under_load : the springs' hours under preload over the life (None: the cycles at 1 Hz)
    """

    cycles: float
    stroke: float | None = SCHEMA
    scenario: str | None = SCHEMA
    shot_peened: bool = SCHEMA
    temperature: float = SCHEMA
    readjust_interval: float | None = SCHEMA
    hours_under_load: float | None = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("uncertainty")
class Uncertainty:
    """``[uncertainty]``: the posterior spread of calibrated ``[dynamics]`` values (``synth calibrate``).

    Attributes
    ----------
    parameters : the [dynamics] names, in order
    log_standard_errors : standard error of ln(value) of each (dimensionless)
    correlations : correlation matrix of the logs (None: independent)
    samples : parameter samples of a band;  seed : their seed
    band : the band's percentiles (low, high)
    source : where it comes from
    """

    parameters: tuple
    log_standard_errors: tuple
    correlations: tuple | None = SCHEMA
    samples: int = SCHEMA
    seed: int = SCHEMA
    band: tuple = SCHEMA
    source: str = SCHEMA


@dataclass(frozen=True)
@_schema_defaults("sweep")
class SweepSpec:
    """``[sweep]``: what ``synth sweep`` varies.

    Attributes
    ----------
    vary : the grid axes (:class:`synth.problem.axes.Axis`: a dotted key and its SI values); the
        sweep covers their cartesian product
    front : points of the epsilon-constraint front (max force error against spring energy) at each
        grid point; 0: none
    front_range : (lowest, highest) spring-energy cap of the front, J; None: from the least spring
        energy that meets the requirements to the spring energy of the least force error
    chain : points solved one after another, each warm-started from its neighbour
    workers : local worker processes (None: the cores, at most one per chain)
    scheduler : address of a Dask distributed scheduler (None: local processes)
    """

    vary: tuple = SCHEMA
    front: int = SCHEMA
    front_range: tuple | None = SCHEMA
    chain: int = SCHEMA
    workers: int | None = SCHEMA
    scheduler: str | None = SCHEMA
