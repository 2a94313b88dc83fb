"""The sections of a problem file as frozen dataclasses, all in SI (the :class:`~synth.problem.types.Problem`
holds one of each; it validates them together on construction)."""

from __future__ import annotations

from dataclasses import dataclass, field

from synth.model.drive import input_inertia
from synth.problem.schema import TOLERANCE_KINDS


@dataclass(frozen=True)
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
    max_force_error: float | None = None
    max_force_error_window: float | None = None


@dataclass(frozen=True)
class Envelope:
    """``[envelope]``.

    Attributes
    ----------
    reel_radius : R, m
    torsion_bar_length_max : largest active torsion-bar length, m
    e_max : largest outer-hinge radius, m
    r_min : smallest inner-hinge radius, m
    hinge_gap_min : least e - r, m
    """

    reel_radius: float
    torsion_bar_length_max: float
    e_max: float
    r_min: float
    hinge_gap_min: float = 0.0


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
class SpringSpec:
    """``[springs]``.

    Attributes
    ----------
    count : number of springs n
    max_load : maximum load of one spring F_max, N
    load_window : working loads as fractions of F_max, (low, high)
    max_compression : largest compression over the stroke as a fraction of the free length, (l0 - L_n)/l0
        with L_n the least working length (solid length plus gaps, EN 13906-1); 0.6 is a typical value
        for cold-coiled springs to replace by the datasheet's
    """

    count: int
    max_load: float
    load_window: tuple[float, float] = (0.2, 0.8)
    max_compression: float = 0.6


@dataclass(frozen=True)
class Objective:
    """``[objective]``.

    Attributes
    ----------
    minimise : "force_error" | "spring_energy" | "weighted"
    force_error_measure : "max" (minimax over the stroke samples) or "rms"
    weight_force_error, weight_spring_energy : weights of the normalised objectives
    spring_energy_max : optional epsilon cap on the spring energy, J
    force_error_max : optional epsilon cap on the force error measure, N
    """

    minimise: str = "force_error"
    force_error_measure: str = "max"
    weight_force_error: float = 1.0
    weight_spring_energy: float = 1.0
    spring_energy_max: float | None = None
    force_error_max: float | None = None


@dataclass(frozen=True)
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

    samples: int = 61
    multistart: int = 8
    seed: int = 0
    dense_points: int = 2001
    max_refinements: int = 3
    tolerance: float = 1e-9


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


#: The design parameters a ``[tolerances]`` section may tolerance (G is the torsion bar's).
TOLERANCED = tuple(TOLERANCE_KINDS)


@dataclass(frozen=True)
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
    """

    bands: dict = field(default_factory=dict)
    distribution: str = "normal"
    samples: int = 10000
    seed: int = 0
    grade: int = 2
    max_force_error: float | None = None


@dataclass(frozen=True)
class Dynamics:
    """``[dynamics]``: drive train, friction, drive and sensor (model.md section 5), SI.

    Attributes
    ----------
    J1 : input-side inertia at the LSM input, kg*m^2: given whole, or (J_motor + J_brake) i^2 +
        J_reducer + J_coupling + J_in from its parts (Eq. 44, :func:`synth.model.drive.input_inertia`)
    J_motor, J_brake : motor-side inertias, kg*m^2 (None: J1 given whole);  gear_ratio : i
    J_reducer, J_coupling, J_in : LSM-side inertias of the input, kg*m^2
    J2 : reel and output terminal, kg*m^2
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
    jit : compile the simulation loop to C (CasADi's virtual machine when no compiler works)
    """

    J1: float
    J2: float
    motor_gain: float
    motor_time_constant: float
    motor_damping: float
    speed_limit: float
    torque_limit: float
    J_motor: float | None = None
    J_brake: float = 0.0
    gear_ratio: float = 1.0
    J_reducer: float = 0.0
    J_coupling: float = 0.0
    J_in: float = 0.0
    mu1: float = 0.0
    mu2: float = 0.0
    mu3: float = 0.0
    coulomb_input: float = 0.0
    coulomb_output: float = 0.0
    coulomb_relative: float = 0.0
    friction_model: str = "stick_slip"
    friction_velocity: float = 0.01
    servo_period: float = 1e-3
    sensor_noise: float = 0.0
    sensor_resolution: float = 0.0
    delay: bool = False
    substeps: int = 2
    jit: bool = True
    source: str = ""
    speed_loop_gain: float | None = None

    @property
    def inertia_parts(self) -> tuple | None:
        """(J_motor, J_brake, gear_ratio, J_reducer, J_coupling, J_in) when J1 comes from them (Eq. 44)."""
        if self.J_motor is None:
            return None
        parts = (self.J_motor, self.J_brake, self.gear_ratio, self.J_reducer, self.J_coupling, self.J_in)
        return parts if input_inertia(*parts) == self.J1 else None


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: C(s) = P + D N s/(s + N) (Eq. 61), Gc(s) = (tz s + 1)/(tp s + 1) (Eq. 62).

    Units: P in (rad/s)/N, D in (rad/s)/(N/s), N in rad/s, times in s.
    """

    P: float = 4.5
    D: float = 0.006
    N: float = 550.0
    correction_zero_time: float = 0.01
    correction_pole_time: float = 0.8
    enabled: bool = True


@dataclass(frozen=True)
class Scenario:
    """One ``[[scenarios]]`` table, SI (see README for the keys of each kind)."""

    name: str
    kind: str
    duration: float
    settle: float
    setpoint: float | None
    initial_q: float = 0.0
    controller: bool = True
    seed: int = 0
    frequency: float = 1.0
    amplitude: float | None = None
    impulse: float = 0.5
    rise_time: float = 0.05
    mass: float = 50.0
    gravity_target: float = 9.80665 / 6
    external_force: float = 0.0
    external_frequency: float = 1.0
    file: str | None = None
    frequencies: tuple = ()
    amplitudes: tuple = ()
    cycles: int = 10
    settle_cycles: int = 3
    coulomb: bool = True


@dataclass(frozen=True)
class IdentifiedPlant:
    """``[plant]``: F(s) / omega_cmd(s) identified from measurements (Eq. 60), descending powers of s."""

    numerator: tuple
    denominator: tuple
    source: str = ""


@dataclass(frozen=True)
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
    """

    bandwidth_min: float | None = None
    gain_margin_min: float | None = None
    phase_margin_min: float | None = None
    steady_state_error_max: float | None = None
    dynamic_force_error_max: float | None = None
    peak_q_max: float | None = None
    controller_hf_gain_max: float | None = None
    settling_time_max: float | None = None


@dataclass(frozen=True)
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

    vary: tuple = ()
    front: int = 0
    front_range: tuple | None = None
    chain: int = 25
    workers: int | None = None
    scheduler: str | None = None
