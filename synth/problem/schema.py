"""The problem-file schema: sections, keys, kinds and defaults (a contract; see README).

A key's ``kind`` is a units kind of :mod:`synth.units` (values with units, or SI numbers),
or one of ``"str"``, ``"int"``, ``"bool"``, ``"float"``, ``"table"``, ``"list"``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Key:
    """One key of a section: its kind, whether it is required, its default and meaning."""

    kind: str
    required: bool = False
    default: object = None
    doc: str = ""


#: The ten design parameters, with their kinds (model.md section 1).
DESIGN_PARAMETERS = {
    "T_prime": "torsional_stiffness",
    "q_st": "angle",
    "k": "spring_rate",
    "l0": "length",
    "l_st": "length",
    "e": "length",
    "r": "length",
    "d": "length",
    "L_tor": "length",
    "phi": "angle",
}

SECTIONS: dict[str, dict[str, Key]] = {
    "problem": {
        "name": Key("str", True, doc="results folder name: letters, digits, - and _"),
        "title": Key("str", False, "", "free text"),
    },
    "requirements": {
        "rated_force": Key("force", True, doc="F_st at the working point"),
        "design_force": Key("force", True, doc="largest force setting; sizes the torsion bar"),
        "min_force": Key("force", True, doc="smallest force setting; no torque reversal"),
        "stroke": Key("angle", True, doc="half stroke q_H"),
        "control_window": Key("angle", True, doc="half width where min_stiffness applies"),
        "min_stiffness": Key("stiffness", True, doc="K_ACFS lower bound (N/deg, or N*m/deg divided by R)"),
        "max_force_error": Key("force", doc="bound of |F - F_st| over the stroke"),
        "max_force_error_window": Key("force", doc="bound of |F - F_st| over the control window"),
    },
    "envelope": {
        "reel_radius": Key("length", True, doc="R"),
        "torsion_bar_length_max": Key("length", True),
        "e_max": Key("length", True),
        "r_min": Key("length", True),
        "hinge_gap_min": Key("length", False, 0.0, "least e - r"),
    },
    "torsion_bar": {
        "material": Key("str", doc="a name of the built-in table (synth.materials)"),
        "shear_modulus": Key("pressure", doc="G; overrides the material's"),
        "allowable_shear_stress": Key("pressure", doc="tau_P; overrides the material's"),
        "source": Key("str", doc="citation of the values"),
    },
    "springs": {
        "count": Key("int", True, doc="number of springs n"),
        "max_load": Key("force", True, doc="F_max of one spring"),
        "load_window": Key("list", False, [0.2, 0.8], "working loads as fractions of F_max"),
        "max_compression": Key("float", False, 0.6,
                               "largest compression as a fraction of the free length, (l0 - L_n)/l0"),
    },
    "design": {name: Key(kind) for name, kind in DESIGN_PARAMETERS.items()},
    "variables": {name: Key("variable") for name in DESIGN_PARAMETERS},
    "objective": {
        "minimise": Key("str", False, "force_error", '"force_error" | "spring_energy" | "weighted"'),
        "force_error_measure": Key("str", False, "max", '"max" (minimax) | "rms"'),
        "weights": Key("table", False, None, "{ force_error = .., spring_energy = .. }"),
        "spring_energy_max": Key("energy"),
        "force_error_max": Key("force"),
    },
    "solver": {
        "samples": Key("int", False, 61),
        "multistart": Key("int", False, 8),
        "seed": Key("int", False, 0),
        "dense_points": Key("int", False, 2001),
        "max_refinements": Key("int", False, 3),
        "tolerance": Key("float", False, 1e-9),
    },
}

# [dynamics]: the drive train and friction of the ACFS (model.md section 5). Damping may be given
# rotational (N*m*s/rad) or at the sling (N*s/m, times R^2); Coulomb friction as a torque (N*m) or
# a force at the sling (N, times R).
SECTIONS["dynamics"] = {
    "J1": Key("inertia", False, None, "input-side inertia at the LSM input, given whole (instead of Eq. 44's parts)"),
    "J_motor": Key("inertia", False, None, "motor rotor, motor side (required unless J1 is given)"),
    "J_brake": Key("inertia", False, 0.0, "brake, motor side"),
    "gear_ratio": Key("float", False, 1.0, "i, motor turns per LSM input turn"),
    "J_reducer": Key("inertia", False, 0.0, "reducer, LSM side"),
    "J_coupling": Key("inertia", False, 0.0),
    "J_in": Key("inertia", False, 0.0, "LSM input terminal"),
    "J2": Key("inertia", True, doc="reel and LSM output terminal"),
    "mu1": Key("damping", False, 0.0, "viscous, input terminal to ground"),
    "mu2": Key("damping", False, 0.0, "viscous, between the terminals"),
    "mu3": Key("damping", False, 0.0, "viscous, output terminal to ground"),
    "coulomb_input": Key("friction", False, 0.0, "Coulomb, input terminal to ground"),
    "coulomb_output": Key("friction", False, 0.0, "Coulomb, output terminal (reel) to ground"),
    "coulomb_relative": Key("friction", False, 0.0, "Coulomb, between the terminals"),
    "friction_model": Key("str", False, "stick_slip", '"stick_slip" (Karnopp, every pair) | "smooth" (tanh)'),
    "friction_velocity": Key("angular_speed", False, 0.01, "Karnopp stick band / tanh width"),
    "motor_gain": Key("float", True, doc="Km of the speed loop (Eq. 52)"),
    "motor_time_constant": Key("time", True, doc="Tm (Eq. 52)"),
    "motor_damping": Key("float", True, doc="xi_m (Eq. 52)"),
    "speed_loop_gain": Key("rotational_damping", False, None,
                           "k_v: drive torque per unit speed error at the LSM input; absent: an ideal speed "
                           "source (Eq. 52-53)"),
    "speed_limit": Key("angular_speed", True, doc="at the LSM input"),
    "torque_limit": Key("torque", True, doc="at the LSM input"),
    "servo_period": Key("time", False, 1e-3),
    "sensor_noise": Key("force", False, 0.0, "RMS of the force-sensor noise"),
    "sensor_resolution": Key("force", False, 0.0, "quantisation step of the force sensor"),
    "delay": Key("bool", False, False, "one servo period of delay in the loop"),
    "substeps": Key("int", False, 2, "RK4 steps per servo period"),
    "jit": Key("bool", False, True, "compile the simulation loop to C (falls back to CasADi's VM)"),
    "source": Key("str", False, "", "where the values come from"),
}
SECTIONS["controller"] = {
    "P": Key("float", False, 4.5, "proportional gain, (rad/s)/N (Eq. 61)"),
    "D": Key("float", False, 0.006, "derivative gain, (rad/s)/(N/s) (Eq. 61)"),
    "N": Key("angular_speed", False, 550.0, "derivative filter, rad/s (Eq. 61)"),
    "correction_zero_time": Key("time", False, 0.01, "tau_z (Eq. 62)"),
    "correction_pole_time": Key("time", False, 0.8, "tau_p (Eq. 62)"),
    "enabled": Key("bool", False, True),
}
SCENARIO_KINDS = ("fixed_end", "impulse", "sine_velocity", "step", "motion_csv", "payload", "excitation_grid")
SCENARIO_KEYS = {
    "name": Key("str", True),
    "kind": Key("str", True, doc=" | ".join(SCENARIO_KINDS)),
    "duration": Key("time", False, None, "simulated time (default by kind)"),
    "settle": Key("time", False, None, "transient excluded from the metrics (default by kind)"),
    "setpoint": Key("force", False, None, "force reference (default rated_force; payload: m (g - g_target))"),
    "initial_q": Key("angle", False, 0.0, "LSM angle at t = 0"),
    "controller": Key("bool", False, None, "closed loop on/off (default: off for impulse)"),
    "seed": Key("int", False, 0, "seed of the sensor noise"),
    "frequency": Key("frequency", False, 1.0),
    "amplitude": Key("any", False, None, "sine_velocity: velocity; step: length"),
    "impulse": Key("momentum", False, 0.5, "impulse on the sling, N*s"),
    "rise_time": Key("time", False, 0.05, "step: duration of the smooth step"),
    "mass": Key("mass", False, 50.0),
    "gravity_target": Key("acceleration", False, 9.80665 / 6, "payload's reduced gravity"),
    "external_force": Key("force", False, 0.0, "payload: walking-pattern force amplitude"),
    "external_frequency": Key("frequency", False, 1.0, "payload: walking-pattern frequency"),
    "file": Key("str", False, None, "motion_csv: CSV with time (s) and position (m) columns"),
    "frequencies": Key("list", False, [0.5, 1.0, 2.0, 3.0, 4.0, 5.0], "excitation_grid, Hz"),
    "amplitudes": Key("list", False, ["3.5 mm/s", "7 mm/s", "10.4 mm/s", "13.8 mm/s", "17.3 mm/s"],
                      "excitation_grid velocity amplitudes"),
    "cycles": Key("int", False, 10, "periods analysed per frequency"),
    "settle_cycles": Key("int", False, 3, "periods discarded per frequency"),
    "coulomb": Key("bool", False, True, "false: Coulomb friction off in this scenario"),
}

# [plant]: an identified plant F(s)/omega_cmd(s), coefficients in descending powers of s (Eq. 60).
SECTIONS["plant"] = {
    "numerator": Key("list", True, doc="descending powers of s"),
    "denominator": Key("list", True, doc="descending powers of s"),
    "source": Key("str", False, ""),
}
# [verification]: what the closed loop must achieve (synth verify, synth tune).
SECTIONS["verification"] = {
    "bandwidth_min": Key("frequency", doc="least gain-crossover frequency, Hz"),
    "gain_margin_min": Key("decibel", doc="dB"),
    "phase_margin_min": Key("angle"),
    "steady_state_error_max": Key("force", doc="fixed-end scenarios"),
    "dynamic_force_error_max": Key("force", doc="scenarios with a moving sling end or payload"),
    "peak_q_max": Key("angle", doc="every scenario"),
    "settling_time_max": Key("time", doc="4 / |Re p| of the slowest closed-loop pole, each loop"),
    "controller_hf_gain_max": Key("float", doc="tune: bound of |C Gc| at high frequency, (rad/s)/N"),
}

#: Sections that later commands read and validate themselves; accepted here as tables.
RESERVED_SECTIONS = ("sweep", "tolerances", "solution", "scenarios")
