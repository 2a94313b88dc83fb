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

#: Sections that later commands read and validate themselves; accepted here as tables.
RESERVED_SECTIONS = ("dynamics", "controller", "plant", "scenarios", "verification", "sweep",
                     "tolerances", "solution")
