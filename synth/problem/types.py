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
    """

    count: int
    max_load: float
    load_window: tuple[float, float] = (0.2, 0.8)


@dataclass(frozen=True)
class Bound:
    """One NLP variable of ``[variables]``: fixed (min == max) or free in [min, max], SI."""

    min: float
    max: float
    init: float | None = None

    @property
    def fixed(self) -> bool:
        return self.min == self.max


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
