"""The problem-file schema: sections, keys, kinds, defaults and plain ranges (a contract; see README).

A key's ``kind`` is a units kind of :mod:`synth.units` (values with units, or SI numbers), or one of
``"str"``, ``"int"``, ``"bool"``, ``"float"``, ``"table"``, ``"list"``, or a special reader of the
loader (``"stiffness"``, ``"damping"``, ``"friction"``, ``"decibel"``, ``"any"``, ``"variable"``).
``lo``/``hi`` bound the SI value (``lo_open``: strictly above ``lo``); the validator applies them to
problems built in Python too.

The defaults written here are the only ones: the section dataclasses (:mod:`synth.problem.sections`)
and the reader take theirs from :data:`SECTIONS` and :data:`SCENARIO_KEYS`, and a scenario's defaults
that depend on its kind from :func:`scenario_defaults`.
"""

from __future__ import annotations

from dataclasses import dataclass

from synth.units import KINDS

#: The units kind (of :data:`synth.units.KINDS`) the SI value of a special reader is held in: a
#: stiffness bound per angle of the sling force, damping rotational, Coulomb friction a torque.
HELD_AS = {"stiffness": "force_stiffness", "damping": "rotational_damping", "friction": "torque"}
#: The other forms a "stiffness" value (a sling force per angle, N/rad) may be given in, each (units kind,
#: power of the reel radius R that turns it into N/rad): a torque per angle (N*m/deg, divided by R) or a
#: sling force per sling travel (N/mm, times R).
STIFFNESS_FORMS = (("torsional_stiffness", -1), ("spring_rate", 1))
#: Angle keys that may be given as a sling travel instead: a length L, the angle L / R.
SLING_TRAVEL = ("requirements.stroke", "requirements.control_window", "duty.stroke")


@dataclass(frozen=True)
class Key:
    """One key of a section.

    Attributes
    ----------
    kind : how the value is read (see the module docstring)
    required : the section must give it
    default : the value when absent (SI)
    doc : meaning, for the README and error messages
    lo, hi : plain range of the SI value (None: unbounded)
    lo_open : the value must be strictly above ``lo``
    """

    kind: str
    required: bool = False
    default: object = None
    doc: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False

    def range_text(self) -> str:
        """The range in words, e.g. ``"> 0"`` or ``"between 1 and 1000000"``."""
        if self.lo is not None and self.hi is not None:
            return (
                f"{'above' if self.lo_open else 'between'} {self.lo:g} {'and at most' if self.lo_open else 'and'} "
                f"{self.hi:g}"
            )
        if self.lo is not None:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"<= {self.hi:g}"
        return ""

    @property
    def units_kind(self) -> str | None:
        """The units kind of the SI value (a special reader's as :data:`HELD_AS`), None for a value
        without one (a string, a whole number, a plain float, a table)."""
        kind = HELD_AS.get(self.kind, self.kind)
        return kind if kind in KINDS else None

    def si_unit(self, none: str = "1") -> str:
        """The SI unit of the value (:data:`synth.units.KINDS`), ``none`` for a value without one."""
        kind = self.units_kind
        return KINDS[kind].si if kind is not None else none

    def admits(self, value) -> bool:
        """True when a number lies in the range."""
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return self.hi is None or value <= self.hi


def positive(kind, required=False, default=None, doc="", hi=None) -> Key:
    """A key whose value must be > 0."""
    return Key(kind, required, default, doc, 0.0, hi, True)


def nonnegative(kind, required=False, default=0.0, doc="", hi=None) -> Key:
    """A key whose value must be >= 0."""
    return Key(kind, required, default, doc, 0.0, hi)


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

#: The SI unit of each field of a :class:`synth.model.design.Design` (the ten parameters, the spring
#: count and the reel radius R).
DESIGN_UNITS = {
    **{name: KINDS[kind].si for name, kind in DESIGN_PARAMETERS.items()},
    "n_springs": "1",
    "R": KINDS["length"].si,
}

#: Most points of the dense re-check (2e5 points take a few seconds per evaluation).
MAX_POINTS = 200_001

SECTIONS: dict[str, dict[str, Key]] = {
    "mechanism": {
        "kind": Key(
            "str",
            False,
            "springs",
            '"springs" (the torsion bar and radial springs, the paper\'s LSM) | "cam" (a cam and roller followers '
            "in place of the springs: [cam], synth.problem.cam)",
        ),
    },
    "problem": {
        "name": Key("str", True, doc="results folder name: letters, digits, - and _ (at most 64)"),
        "title": Key("str", False, "", "free text"),
    },
    "requirements": {
        "rated_force": positive("force", True, doc="F_st at the working point"),
        "design_force": positive("force", True, doc="largest force setting; sizes the torsion bar"),
        "min_force": positive("force", True, doc="smallest force setting; no torque reversal"),
        "stroke": positive(
            "angle",
            True,
            doc="half stroke q_H, at most 180 deg: a half turn, where the hinge kinematics turn back (or a sling "
            "travel, divided by R)",
            hi=3.141592653589793,
        ),
        "control_window": positive(
            "angle", True, doc="half width where min_stiffness applies (or a sling travel, divided by R)"
        ),
        "min_stiffness": Key(
            "stiffness", True, doc="K_ACFS lower bound (N/deg; N*m/deg divided by R; or N/mm, times R)"
        ),
        "max_force_error": positive("force", doc="bound of |F - F_st| over the stroke"),
        "max_force_error_window": positive("force", doc="bound of |F - F_st| over the control window"),
        "max_force_error_built": positive(
            "force",
            doc="bound of |F - F_st| + H over the stroke: the built unit's, with the hinge friction of [hinges]",
        ),
        "max_force_error_built_window": positive(
            "force", doc="bound of |F - F_st| + H over the control window (built unit, [hinges])"
        ),
    },
    "envelope": {
        "reel_radius": positive("length", True, doc="R"),
        "torsion_bar_length_max": positive("length", True, doc="largest active torsion-bar length"),
        "e_max": positive("length", True, doc="largest outer-hinge radius"),
        "r_min": positive("length", True, doc="smallest inner-hinge radius"),
        "hinge_gap_min": nonnegative("length", doc="least e - r"),
        "housing_radius": positive(
            "length",
            doc="inner radius of the housing the spring assemblies (coils and seats) sweep inside; synth export "
            "checks their outer radius over the stroke against it",
        ),
    },
    "torsion_bar": {
        "material": Key("str", doc="a name of the built-in table (synth.materials)"),
        "shear_modulus": positive("pressure", doc="G; overrides the material's"),
        "allowable_shear_stress": positive("pressure", doc="tau_P; overrides the material's"),
        "source": Key("str", doc="citation of the values"),
    },
    "springs": {
        "count": Key(
            "int", True, doc="number of springs n (with groups: their sum, which it may leave out)", lo=1, hi=1000
        ),
        "groups": Key(
            "list",
            False,
            None,
            "springs of each group, e.g. [4, 4]: each group half at +phi_g, half at -phi_g, with its own k, l0, l_st, "
            "e, r, phi given as k_1, k_2, .. in [design] and [variables] (or one value for every group)",
        ),
        "max_load": positive("force", True, doc="F_max of one spring"),
        "load_window": Key("list", False, [0.2, 0.8], "working loads as fractions of F_max, 0 <= low < high <= 1"),
        "max_compression": Key(
            "float", False, 0.6, "largest compression as a fraction of the free length, (l0 - L_n)/l0", 0.0, 1.0, True
        ),
        "radial_force_max": positive(
            "force",
            doc="largest net sideways force of the springs on the disc (shaft_radial_force); default 1 % of the rated "
            "force where a group has fewer than two springs in a plane",
        ),
        "outer_diameter": positive(
            "length",
            doc="the widest of a spring assembly across its axis (coil or seat): with it, neighbouring springs keep "
            "this distance between their axes over the stroke (spring_spacing, synth.model.layout)",
        ),
    },
    "design": {name: Key(kind) for name, kind in DESIGN_PARAMETERS.items()},
    "variables": {name: Key("variable") for name in DESIGN_PARAMETERS},
    "objective": {
        "minimise": Key("str", False, "force_error", '"force_error" | "spring_energy" | "weighted"'),
        "force_error_measure": Key(
            "str",
            False,
            "max",
            '"max" (minimax) | "rms" | "built" (minimax of |FE| + H, the hinge friction of [hinges]; the default '
            "when [hinges] is given)",
        ),
        "controller": Key(
            "str",
            False,
            "fixed",
            '"fixed" ([controller] as given) | "free" (P, D and the correction link designed with the mechanism; '
            "needs [dynamics] and a crossover, margin or settling time in [verification])",
        ),
        "weights": Key("table", False, None, "{ force_error = .., spring_energy = .. }, numbers >= 0"),
        "spring_energy_max": positive("energy", doc="epsilon cap on the spring energy"),
        "force_error_max": positive("force", doc="epsilon cap on the force error measure"),
    },
    "solver": {
        "samples": Key("int", False, 61, "stroke points of the NLP", 3, 201),
        "multistart": Key("int", False, 8, "number of starts", 1, 100),
        "seed": Key("int", False, 0, "seed of the Latin hypercube of starts", 0, 2**32 - 1),
        "dense_points": Key(
            "int",
            False,
            2001,
            "points of the dense re-check over the stroke (and over the window): finer than the NLP's samples, or it "
            "re-reads only what the NLP holds by construction and a dip between samples passes. The springs' "
            "re-check takes at least max(dense_points, 2001, 10 x samples) (synth.optimise.solve.dense_points); a "
            "cam's takes dense_points, refused below 2^(R+1) (m - 1) + 2 for the m angles its NLP holds over 0..q_H "
            "and R = max_refinements (a point strictly between any two of the last refinement's; "
            "synth.problem.cam.least_dense_points)",
            11,
            MAX_POINTS,
        ),
        "max_refinements": Key("int", False, 3, "rounds of sample refinement", 0, 10),
        "tolerance": Key("float", False, 1e-9, "IPOPT tol", 0.0, 1e-2, True),
    },
}

# [dynamics]: the drive train and friction of the ACFS (model.md section 5). Damping may be given
# rotational (N*m*s/rad) or at the sling (N*s/m, times R^2); Coulomb friction as a torque (N*m) or
# a force at the sling (N, times R).
SECTIONS["dynamics"] = {
    "J1": positive("inertia", doc="input-side inertia at the LSM input, given whole (instead of Eq. 44's parts)"),
    "J_motor": positive("inertia", doc="motor rotor, motor side (required unless J1 is given whole)"),
    "J_brake": nonnegative("inertia", doc="brake, motor side"),
    "gear_ratio": Key("float", False, 1.0, "i, motor turns per LSM input turn", 0.0, 1e5, True),
    "J_reducer": nonnegative("inertia", doc="reducer, LSM side"),
    "J_coupling": nonnegative("inertia"),
    "J_in": nonnegative("inertia", doc="LSM input terminal"),
    "J2": positive("inertia", True, doc="reel and LSM output terminal"),
    "J1_assemblies": nonnegative(
        "inertia", doc="the spring assemblies' share of J1, included in it (synth export writes it into its sheet)"
    ),
    "J2_assemblies": nonnegative(
        "inertia", doc="the spring assemblies' share of J2, included in it (synth export writes it into its sheet)"
    ),
    "mu1": nonnegative("damping", doc="viscous, input terminal to ground"),
    "mu2": nonnegative("damping", doc="viscous, between the terminals"),
    "mu3": nonnegative("damping", doc="viscous, output terminal to ground"),
    "coulomb_input": nonnegative("friction", doc="Coulomb, input terminal to ground"),
    "coulomb_output": nonnegative("friction", doc="Coulomb, output terminal (reel) to ground"),
    "coulomb_relative": nonnegative(
        "friction",
        doc="Coulomb, between the terminals: other relative friction besides the hinges (with [hinges] the "
        "simulator adds the pins' and guides' T_f(q) of synth.model.friction)",
    ),
    "friction_model": Key("str", False, "stick_slip", '"stick_slip" (Karnopp, every pair) | "smooth" (tanh)'),
    "friction_velocity": positive("angular_speed", False, 0.01, "Karnopp stick band / tanh width"),
    "motor_gain": Key("float", True, doc="Km of the speed loop (Eq. 52)", lo=0.0, hi=1e6, lo_open=True),
    "motor_time_constant": positive("time", True, doc="Tm (Eq. 52)"),
    "motor_damping": Key("float", True, doc="xi_m (Eq. 52)", lo=0.0, hi=100.0, lo_open=True),
    "speed_loop_gain": positive(
        "rotational_damping",
        False,
        None,
        "k_v: drive torque per unit speed error at the LSM input; absent: an ideal speed source (Eq. 52-53)",
    ),
    "coupling_stiffness": positive(
        "torsional_stiffness",
        False,
        None,
        "a compliant element between the drive body and the LSM input body (the coupling, the spring-end "
        "blocks): its torsional stiffness; absent: one rigid input body",
    ),
    "coupling_damping": nonnegative("rotational_damping", doc="viscous damping of the compliant element"),
    "coupling_inertia": positive(
        "inertia",
        False,
        None,
        "the part of J1 beyond the compliant element (LSM input terminal, its shaft, the assemblies moving "
        "with it): required with coupling_stiffness, less than J1",
    ),
    "sensor_time_constant": nonnegative(
        "time",
        doc="first-order filter of the force sensor and its amplifier (0: none); the loop sees the filtered force",
    ),
    "speed_limit": positive("angular_speed", True, doc="at the LSM input"),
    "torque_limit": positive("torque", True, doc="at the LSM input"),
    "servo_period": Key("time", False, 1e-3, "controller sample time, 1 us to 1 s", 1e-6, 1.0),
    "sensor_noise": nonnegative("force", doc="RMS of the force-sensor noise"),
    "sensor_resolution": nonnegative("force", doc="quantisation step of the force sensor"),
    "delay": Key("bool", False, False, "one servo period of delay in the loop"),
    "substeps": Key("int", False, 2, "RK4 steps per servo period", 1, 100),
    "jit": Key("bool", False, True, "compile the simulation loop to C (falls back to CasADi's VM)"),
    "source": Key("str", False, "", "where the values come from"),
}
SECTIONS["controller"] = {
    "P": nonnegative("float", False, 4.5, "proportional gain, (rad/s)/N (Eq. 61)", 1e6),
    "D": nonnegative("float", False, 0.006, "derivative gain, (rad/s)/(N/s) (Eq. 61)", 1e6),
    "N": positive("angular_speed", False, 550.0, "derivative filter, rad/s (Eq. 61)"),
    "correction_zero_time": positive("time", False, 0.01, "tau_z (Eq. 62)"),
    "correction_pole_time": positive("time", False, 0.8, "tau_p (Eq. 62)"),
    "enabled": Key("bool", False, True),
    "designed_at_stiffness": positive(
        "stiffness", doc="K_ACFS(0) the controller was designed for (synth solve with controller = free, synth tune)"
    ),
}
#: The simulated time of a scenario of each kind that gives no ``duration``, s (None: its periods,
#: (settle_cycles + cycles) / frequency); the kinds in order.
SCENARIO_DURATION = {
    "fixed_end": 5.0,
    "impulse": 5.0,
    "sine_velocity": None,
    "step": 3.0,
    "motion_csv": None,
    "payload": 10.0,
    "excitation_grid": None,
}
SCENARIO_KINDS = tuple(SCENARIO_DURATION)
#: The ``amplitude`` of a kind that gives none, SI: sine_velocity's velocity (m/s), step's length (m).
SCENARIO_AMPLITUDE = {"sine_velocity": 17.3e-3, "step": 5e-3}


def scenario_defaults(
    kind, duration=None, settle=None, controller=None, amplitude=None, frequency=1.0, cycles=10, settle_cycles=3
) -> dict:
    """``duration``, ``settle``, ``controller`` and ``amplitude`` of a ``[[scenarios]]`` table of ``kind``: each as
    given, or (None) its default by kind: the duration of :data:`SCENARIO_DURATION` (else the periods at
    ``frequency``), a settle of ``settle_cycles`` periods for sine_velocity and of a fifth of the duration (at
    most 1 s) for the others, the loop closed but for an impulse, the amplitude of :data:`SCENARIO_AMPLITUDE`.
    Values that cannot make a default (an unknown kind, a frequency that is not positive) leave it None, for
    the validation to refuse them."""
    known = isinstance(kind, str) and kind in SCENARIO_DURATION
    periodic = _positive(frequency) and all(_positive(c, 0) for c in (cycles, settle_cycles))
    if duration is None and known:
        duration = SCENARIO_DURATION[kind] or ((settle_cycles + cycles) / frequency if periodic else None)
    if settle is None and known:
        if kind == "sine_velocity":
            settle = settle_cycles / frequency if periodic else None
        elif _positive(duration, float("-inf")):
            settle = min(1.0, 0.2 * duration)
    if controller is None and known:
        controller = kind != "impulse"
    if amplitude is None and known:
        amplitude = SCENARIO_AMPLITUDE.get(kind)
    return {"duration": duration, "settle": settle, "controller": controller, "amplitude": amplitude}


def _positive(value, least=None) -> bool:
    """A real number above 0 (or, given ``least``, at least that)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return value >= least if least is not None else value > 0


#: Largest number of servo periods one scenario may simulate (all cells of a grid together), and all
#: scenarios of a problem together.
MAX_STEPS = 10_000_000
MAX_TOTAL_STEPS = 30_000_000
#: Most [[scenarios]] of a problem (each writes its own files and figure), most cells (frequencies x
#: amplitudes) of one excitation_grid, and the longest run of all the scenarios together, estimated
#: before anything runs (synth.dynamics.scenarios.estimate_seconds; calibrate's fit to measured
#: errors has the same bound). Runs estimated above MAX_QUIET_SECONDS say how long they will take.
MAX_SCENARIOS = 100
MAX_GRID_CELLS = 10_000
MAX_SIMULATION_SECONDS = 600.0
MAX_QUIET_SECONDS = 30.0
SCENARIO_KEYS = {
    "name": Key("str", True, doc="letters, digits, - and _ (at most 64); names the result files"),
    "kind": Key("str", True, doc=" | ".join(SCENARIO_KINDS)),
    "duration": positive("time", False, None, "simulated time (default by kind)"),
    "settle": nonnegative("time", False, None, "transient excluded from the metrics (default by kind)"),
    "setpoint": positive("force", False, None, "force reference (default rated_force; payload: m (g - g_target))"),
    "initial_q": Key("angle", False, 0.0, "LSM angle at t = 0"),
    "controller": Key("bool", False, None, "closed loop on/off (default: off for impulse)"),
    "seed": Key("int", False, 0, "seed of the sensor noise", 0, 2**32 - 1),
    "frequency": positive("frequency", False, 1.0),
    "amplitude": Key("any", False, None, "sine_velocity: velocity; step: length"),
    "impulse": positive("momentum", False, 0.5, "impulse on the sling, N*s"),
    "rise_time": positive("time", False, 0.05, "step: duration of the smooth step"),
    "mass": positive("mass", False, 50.0),
    "gravity_target": nonnegative("acceleration", False, 9.80665 / 6, "payload's reduced gravity"),
    "external_force": nonnegative("force", False, 0.0, "payload: walking-pattern force amplitude"),
    "external_frequency": positive("frequency", False, 1.0, "payload: walking-pattern frequency"),
    "file": Key("str", False, None, "motion_csv: CSV with time (s) and position (m) columns"),
    "frequencies": Key("list", False, [0.5, 1.0, 2.0, 3.0, 4.0, 5.0], "excitation_grid, Hz"),
    "amplitudes": Key(
        "list",
        False,
        [mm_s * 1e-3 for mm_s in (3.5, 7.0, 10.4, 13.8, 17.3)],
        "excitation_grid velocity amplitudes (default 3.5 to 17.3 mm/s)",
    ),
    "cycles": Key("int", False, 10, "periods analysed per frequency", 1, 10_000),
    "settle_cycles": Key("int", False, 3, "periods discarded per frequency", 0, 10_000),
    "coulomb": Key("bool", False, True, "false: Coulomb friction off in this scenario"),
}

# [plant]: an identified plant F(s)/omega_cmd(s), coefficients in descending powers of s (Eq. 60).
SECTIONS["plant"] = {
    "accuracy": Key(
        "float",
        False,
        0.01,
        "the data's accuracy a MAP calibration weighs them by: relative in gain and in rad of phase (0.01: 1 %, "
        "0.57 deg)",
        1e-4,
        1.0,
    ),
    "numerator": Key("list", True, doc="descending powers of s"),
    "denominator": Key("list", True, doc="descending powers of s"),
    "source": Key("str", False, ""),
    "identified_at_stiffness": positive(
        "stiffness",
        doc="K_ACFS(0) of the design the plant was identified on, N/deg (or N*m/deg divided by R, or N/mm "
        "times R; default: that of the file's [design]); "
        "verify checks the identified loop only for a design within 5 % of it",
    ),
}
# [verification]: what the closed loop must achieve (synth verify, synth tune).
SECTIONS["verification"] = {
    "bandwidth_min": positive("frequency", doc="least gain-crossover frequency, Hz"),
    "gain_margin_min": Key("decibel", doc="dB", lo=-200.0, hi=200.0),
    "phase_margin_min": Key("angle", doc="least phase margin", lo=-3.2, hi=3.2),
    "steady_state_error_max": positive("force", doc="fixed-end scenarios"),
    "dynamic_force_error_max": positive("force", doc="scenarios with a moving sling end or payload"),
    "peak_q_max": positive("angle", doc="every scenario"),
    "settling_time_max": positive("time", doc="4 / |Re p| of the slowest closed-loop pole, each loop"),
    "controller_hf_gain_max": Key("float", doc="tune: bound of |C Gc| at high frequency, (rad/s)/N", lo=1e-9, hi=1e9),
    "limits": Key(
        "str",
        doc='"fail" (default) | "warn": a scenario that reaches the control window or the drive\'s speed or torque '
        "limit fails simulate and verify, or is reported as a warning (a diverged response always fails)",
    ),
}

# [tolerances]: manufacturing tolerances for synth export's Monte Carlo and worst case. Each parameter
# takes "0.1 mm" (+-), "2 %" (+- of the nominal) or a list [lower, upper] of deviations.
#: The kind of each toleranced parameter (G is the torsion bar's shear modulus).
TOLERANCE_KINDS = {
    "G": "pressure",
    "k": "spring_rate",
    "l0": "length",
    "l_st": "length",
    "d": "length",
    "L_tor": "length",
    "e": "length",
    "r": "length",
    "phi": "angle",
    "preload": "force",
    "hinge_position": "angle",
}
#: The keys of TOLERANCE_KINDS that are drawing tolerances, not design parameters (synth.manufacture.tolerances):
#: the spring force at the installed length (EN 15800 A_F) and the angular position of each hinge hole.
DRAWING_TOLERANCES = ("preload", "hinge_position")
#: The assembly options of [tolerances] assembly (synth.manufacture.tolerances.ASSEMBLY_OPTIONS).
ASSEMBLY_KINDS = ("default", "matched", "per_half", "matched_per_half")
SECTIONS["tolerances"] = {
    **{name: Key("any", doc="+-value, '+-x %', or [lower, upper] deviations") for name in TOLERANCE_KINDS},
    "distribution": Key("str", False, "normal", '"normal" (sigma = band/3, truncated) | "uniform"'),
    "samples": Key("int", False, 10000, "Monte Carlo samples", 1, 200_000),
    "seed": Key("int", False, 0, "seed of the sampling", 0, 2**32 - 1),
    "grade": Key("int", False, 2, "EN 15800 grade (1, 2, 3) of the spring defaults", 1, 3),
    "max_force_error": positive(
        "force",
        doc="acceptance limit of the max force error (with [hinges]: of the built error |FE| + H; default: the "
        "requirement's)",
    ),
    "yield_min": Key(
        "float",
        False,
        0.99,
        "least share of the samples in spec after the adjustment for synth export to pass (0 to 1)",
        0.0,
        1.0,
    ),
    "assembly": Key(
        "str",
        False,
        "default",
        '"default" (one l_st adjuster for all springs) | "matched" (springs sorted by measured rate into the two '
        'halves) | "per_half" (one l_st adjuster per half) | "matched_per_half": the assembly the yield is of',
    ),
    "relaxation": Key(
        "float",
        doc="loss of spring force by relaxation before a re-adjustment, a fraction of the highest working load "
        "(default: EN 13906-1 at the stress and the [duty] temperature; none without [duty])",
        lo=0.0,
        hi=0.5,
    ),
}

# [hinges]: the bearings of the springs' pins and their guides (issue "The built unit"): the friction
# of a built unit, in the force law (synth.model.friction) and in the simulator.
BEARING_KINDS = ("plain", "needle", "ball", "ideal")
GUIDE_KINDS = ("none", "rod")
SECTIONS["hinges"] = {
    "bearing": Key("str", True, doc='"plain" | "needle" | "ball" | "ideal" (frictionless: the model of Eq. 22-30)'),
    "pin_diameter": positive(
        "length",
        doc="pin diameter at both hinges of a spring (default: the least pin for the bearing's allowable pressure "
        "and the pin's double shear at springs.max_load, synth.materials.BEARINGS)",
        hi=0.2,
    ),
    "pin_design_load": positive(
        "force",
        doc="the spring load the default pin is sized for (default: springs.max_load; synth export writes the "
        "solved problem's, so the buildable unit keeps the pin its optimum was found with)",
    ),
    "friction_coefficient": Key(
        "float", doc="bearing friction coefficient referred to the pin radius (default: the bearing's)", lo=0.0, hi=1.0
    ),
    "guide": Key("str", False, "none", '"none" | "rod" (a guide rod inside each spring)'),
    "guide_friction_coefficient": Key(
        "float",
        doc="friction coefficient of the spring on its guide rod (default: synth.materials.GUIDE)",
        lo=0.0,
        hi=1.0,
    ),
    "guide_transverse_fraction": Key(
        "float",
        doc="transverse force of a spring on its guide as a fraction of its axial force (default: "
        "synth.materials.GUIDE)",
        lo=0.0,
        hi=1.0,
    ),
    "source": Key("str", False, "", "where the bearing data come from"),
}
# [duty]: the service a unit must survive (fatigue of the springs and the torsion bar, spring relaxation).
SECTIONS["duty"] = {
    "cycles": positive(
        "float",
        True,
        doc="design life in load cycles (with scenario: repetitions of the scenario's trace)",
        hi=1e12,
    ),
    "stroke": positive(
        "angle",
        doc="half amplitude of a load cycle in q (or a sling travel, divided by R; default: the full stroke "
        "requirements.stroke)",
        hi=3.141592653589793,
    ),
    "scenario": Key("str", doc="a [[scenarios]] name whose simulated q trace gives the cycles (rainflow counting)"),
    "shot_peened": Key("bool", False, True, "springs and torsion bar shot-peened"),
    "temperature": Key(
        "float",
        False,
        20.0,
        "service temperature, deg C, a bare number (the span of the relaxation data)",
        -40.0,
        100.0,
    ),
    "readjust_interval": positive(
        "float", doc="load cycles between re-adjustments of l_st and q_st (default: none over the life)", hi=1e12
    ),
    "hours_under_load": positive(
        "float",
        doc="the springs' hours under preload over the life, a bare number (87600: ten years; relaxation; default: "
        "the cycles at 1 Hz, the time the duty's cycles take)",
        hi=1e7,
    ),
}

# [uncertainty]: the posterior of a calibration (synth calibrate writes it): the spread of the calibrated
# [dynamics] values, which simulate and verify propagate into bands (synth.dynamics.posterior).
SECTIONS["uncertainty"] = {
    "parameters": Key("list", True, doc="the [dynamics] names whose spread is given"),
    "log_standard_errors": Key("list", True, doc="standard error of the natural log of each (0.1: about 10 %)"),
    "correlations": Key("list", False, None, "correlation matrix of the logs, rows in the order of parameters"),
    "samples": Key("int", False, 32, "parameter samples drawn for a band", 2, 1000),
    "seed": Key("int", False, 0, "seed of the samples", 0, 2**32 - 1),
    "band": Key("list", False, [5.0, 95.0], "the band's percentiles, [low, high]"),
    "source": Key("str", False, "", "where the spread comes from"),
}

# [sweep]: what synth sweep varies (the same content as its command-line options).
SECTIONS["sweep"] = {
    "vary": Key(
        "list",
        False,
        [],
        'axes "NAME=START:STOP:COUNT" or "NAME=V1,V2,..." (NAME a problem-file key, '
        "START and STOP with units); their cartesian product is swept",
    ),
    "front": Key(
        "int",
        False,
        0,
        "points of the epsilon-constraint front of max force error against spring energy at each grid point (0: none)",
        0,
        1000,
    ),
    "front_range": Key(
        "list",
        False,
        None,
        '[lowest, highest] spring-energy cap of the front, e.g. ["5 J", "60 J"] '
        "(default: from the least spring energy that meets the requirements to "
        "that of the least force error)",
    ),
    "chain": Key("int", False, 25, "points solved one after another, each warm-started from its neighbour", 1, 100_000),
    "workers": Key("int", False, None, "local worker processes (default: the cores, at most one per chain)", 1, 64),
    "scheduler": Key(
        "str",
        False,
        None,
        "address of a Dask distributed scheduler, tcp://HOST:PORT (trusted: it runs "
        "code in this process; from a file only on this machine, 127.0.0.1 or "
        "localhost, else give --scheduler)",
    ),
}
#: Most points (grid points times front points, anchors included) of one sweep.
MAX_SWEEP_TASKS = 20_000

#: Sections that later commands read and validate themselves; accepted here as tables.
RESERVED_SECTIONS: tuple[str, ...] = ("priors",)
#: Sections that synth writes into its outputs (solution.json); ignored on reading.
OUTPUT_SECTIONS = ("solution",)

#: Sections of a parameter sheet of ``synth export`` (a JSON file with a "sheet" header), accepted beside
#: the problem-file sections in such a file only; "spring" and the sheet keys of "torsion_bar" are
#: cross-checked against [design] and [springs].
SHEET_SECTIONS = (
    "sheet",
    "spring",
    "adjustment",
    "stiffness_adjustment",
    "parts",
    "materials",
    "performance",
    "checks",
    "tolerance_analysis",
    "spring_selection",
    "optimum",
    "verification_result",
    "notes",
    "realisation",
    "verdict",
    "fatigue",
)
#: The keys of a sheet's [hinges] besides the problem file's: the hinge positions and the friction figures.
SHEET_HINGES_KEYS = ("e", "r", "phi", "layout", "positions", "friction", "seats", "geometry")
SHEET_TORSION_BAR_KEYS = (
    "diameter",
    "length",
    "rate",
    "rate_from_geometry",
    "polar_moment",
    "section_modulus",
    "max_shear_stress",
    "max_torque",
    "diameter_tolerance",
    "stock",
    "heat_treatment",
    "note",
)
