"""Frozen dataclasses of a problem file, all in SI."""

from __future__ import annotations

from dataclasses import dataclass, field

from synth.model.design import Design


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
class Problem:
    """A validated problem file.

    Attributes
    ----------
    path : the file it came from
    name, title : ``[problem]``
    requirements, envelope, torsion_bar, springs : their sections
    design : ``[design]`` completed (q_st, T_prime, d, L_tor derived where absent), or None
    design_given : the [design] keys the file gave
    variables : ``[variables]`` as (min, max, init) per listed parameter, SI, None where not given
    objective, solver : ``[objective]``, ``[solver]``
    dynamics, controller, scenarios : ``[dynamics]`` (or None), ``[controller]``, ``[[scenarios]]``
    plant, verification : ``[plant]`` (or None), ``[verification]``
    raw : the file's tables as read (later commands parse their own sections from it)
    """

    path: str
    name: str
    title: str
    requirements: Requirements
    envelope: Envelope
    torsion_bar: TorsionBarSpec
    springs: SpringSpec
    design: Design | None = None
    design_given: tuple[str, ...] = ()
    variables: dict = field(default_factory=dict)
    objective: Objective = field(default_factory=Objective)
    solver: SolverOptions = field(default_factory=SolverOptions)
    raw: dict = field(default_factory=dict)
    dynamics: "Dynamics | None" = None
    controller: "ControllerSpec" = None
    scenarios: tuple = ()
    plant: "IdentifiedPlant | None" = None
    verification: "Verification" = None


@dataclass(frozen=True)
class Dynamics:
    """``[dynamics]``: drive train, friction, drive and sensor (model.md section 5), SI.

    Attributes
    ----------
    J1 : input-side inertia (J_motor + J_brake) i^2 + J_reducer + J_coupling + J_in (Eq. 44), or
        given whole, kg*m^2
    J2 : reel and output terminal, kg*m^2
    mu1, mu2, mu3 : viscous friction: input-ground, input-output, output-ground, N*m*s/rad
    coulomb_input, coulomb_output, coulomb_relative : Coulomb friction torques, N*m
    friction_model : "smooth" (F_C tanh(v / v_s)) or "stick_slip" (Karnopp stick band)
    friction_velocity : v_s, the tanh width or the stick band, rad/s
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
    mu1: float
    mu2: float
    mu3: float
    coulomb_input: float
    coulomb_output: float
    coulomb_relative: float
    friction_model: str
    friction_velocity: float
    motor_gain: float
    motor_time_constant: float
    motor_damping: float
    speed_limit: float
    torque_limit: float
    servo_period: float = 1e-3
    sensor_noise: float = 0.0
    sensor_resolution: float = 0.0
    delay: bool = False
    substeps: int = 2
    jit: bool = True
    source: str = ""
    speed_loop_gain: float | None = None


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
