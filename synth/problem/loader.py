"""Read and validate a problem file (TOML, or the JSON that ``synth solve`` writes)."""

from __future__ import annotations

import difflib
import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np

from synth import materials
from synth.errors import ProblemError
from synth.model import lsm, torsion_bar
from synth.model.design import Design
from synth.problem.schema import DESIGN_PARAMETERS, RESERVED_SECTIONS, SECTIONS, Key
from synth.problem.types import (
    ControllerSpec, Dynamics, Envelope, IdentifiedPlant, Verification, Objective, Problem, Requirements, Scenario, SolverOptions, SpringSpec,
    TorsionBarSpec)
from synth.units import UnitParseError, to_si

_NAME = re.compile(r"^[A-Za-z0-9_-]+$")


def _suggest(word, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class _Reader:
    """Reads values of one file, raising ProblemError that name the file and the key."""

    def __init__(self, path):
        self.path = str(path)

    def fail(self, key, expected, found):
        raise ProblemError(self.path, key, expected, found)

    def table(self, data, section) -> dict:
        value = data.get(section, {})
        if not isinstance(value, dict):
            self.fail(f"[{section}]", "a table", f"a {type(value).__name__}")
        return value

    def check_keys(self, table, section, schema):
        for key in table:
            if key not in schema:
                self.fail(f"{section}.{key}", f"one of the keys of [{section}]{_suggest(key, schema)}",
                          f"the unknown key {key!r}")
        for key, spec in schema.items():
            if spec.required and key not in table:
                self.fail(f"{section}.{key}", f"the required key {key!r} in [{section}]", "nothing")

    def value(self, table, section, key, spec: Key):
        full = f"{section}.{key}"
        if key not in table:
            return spec.default
        v = table[key]
        kind = spec.kind
        if kind == "str":
            if not isinstance(v, str):
                self.fail(full, "a string", repr(v))
            return v
        if kind == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(full, "a whole number", repr(v))
            return v
        if kind == "float":
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(full, "a number", repr(v))
            return float(v)
        if kind == "bool":
            if not isinstance(v, bool):
                self.fail(full, "true or false", repr(v))
            return v
        if kind == "table":
            if not isinstance(v, dict):
                self.fail(full, "a table", repr(v))
            return v
        if kind == "list":
            if not isinstance(v, list):
                self.fail(full, "a list", repr(v))
            return v
        if kind == "stiffness":
            return self.stiffness(v, full)
        if kind in ("damping", "friction"):
            return self.either(v, full, *(("rotational_damping", "linear_damping") if kind == "damping"
                                          else ("torque", "force")))
        if kind == "any":
            return v
        if kind == "decibel":
            return self.decibel(v, full)
        return self.quantity(v, kind, full)

    def decibel(self, v, full):
        """A gain in dB: a number, or a string like '11 dB'."""
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
        if isinstance(v, str):
            text = v.strip()
            if text.lower().endswith("db"):
                text = text[:-2]
            try:
                return float(text)
            except ValueError:
                pass
        self.fail(full, "a gain in dB like '11 dB' (or a bare number of dB)", repr(v))

    def either(self, v, full, rotational, at_sling):
        """A rotational quantity, or its value at the sling: returns (which, SI value)."""
        try:
            return ("rotational", to_si(v, rotational))
        except UnitParseError as first:
            try:
                return ("sling", to_si(v, at_sling))
            except UnitParseError:
                self.fail(full, first.expected + f" or a {at_sling.replace('_', ' ')} at the sling", first.found)

    def quantity(self, v, kind, full):
        try:
            return to_si(v, kind)
        except UnitParseError as err:
            self.fail(full, err.expected, err.found)

    def stiffness(self, v, full):
        """A K_ACFS bound: force per angle (N/deg), or torque per angle (N*m/deg) to divide by R."""
        try:
            return ("force", to_si(v, "force_stiffness"))
        except UnitParseError as first:
            try:
                return ("torque", to_si(v, "torsional_stiffness"))
            except UnitParseError:
                self.fail(full, first.expected + " or a torsional stiffness like '0.2 N*m/deg'",
                          first.found)

    def positive(self, value, full, what="a positive value"):
        if value is not None and not value > 0:
            self.fail(full, what, f"{value:g} (SI)")
        return value


def read_file(path) -> dict:
    """Parse a TOML (or JSON) file into a dict; errors name the file and the line."""
    p = Path(path)
    if not p.exists():
        raise ProblemError(p, None, "an existing problem file", "no such file")
    if p.is_dir():
        raise ProblemError(p, None, "a problem file", "a directory")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ProblemError(p, None, "a readable UTF-8 text file", str(err)) from None
    if p.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ProblemError(p, f"line {err.lineno}", "valid JSON", err.msg) from None
        if not isinstance(data, dict):
            raise ProblemError(p, None, "a JSON object", type(data).__name__)
        return data
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"line (\d+)", msg)
        where = f"line {m.group(1)}" if m else None
        raise ProblemError(p, where, "valid TOML", f"a syntax error: {msg}") from None


def load_problem(path) -> Problem:
    """Read, validate and complete a problem file.

    Returns
    -------
    Problem
        All values SI; ``design`` completed as described in the README.

    Raises
    ------
    ProblemError
        Naming the file, the key, what was expected and what was found.
    """
    data = read_file(path)
    rd = _Reader(path)
    known = list(SECTIONS) + list(RESERVED_SECTIONS)
    for section in data:
        if section not in known:
            rd.fail(f"[{section}]", f"a known section{_suggest(section, known)}", f"the unknown section [{section}]")
    for required in ("problem", "requirements", "envelope", "torsion_bar", "springs"):
        if required not in data:
            rd.fail(f"[{required}]", f"the required section [{required}]", "nothing")

    tables = {s: rd.table(data, s) for s in SECTIONS}  # [[scenarios]] is parsed below
    for section, schema in SECTIONS.items():
        if section in data:
            rd.check_keys(tables[section], section, schema)

    def section_values(section):
        return {k: rd.value(tables[section], section, k, spec) for k, spec in SECTIONS[section].items()}

    prob = section_values("problem")
    if not _NAME.match(prob["name"]):
        rd.fail("problem.name", "letters, digits, '-' and '_' only", repr(prob["name"]))

    env = section_values("envelope")
    for k in ("reel_radius", "torsion_bar_length_max", "e_max", "r_min"):
        rd.positive(env[k], f"envelope.{k}", "a positive length")
    if env["hinge_gap_min"] < 0:
        rd.fail("envelope.hinge_gap_min", "a length >= 0", f"{env['hinge_gap_min']:g} m")
    envelope = Envelope(**env)

    req = section_values("requirements")
    for k in ("rated_force", "design_force", "min_force", "stroke", "control_window"):
        rd.positive(req[k], f"requirements.{k}")
    stiff_kind, stiff = req["min_stiffness"]
    req["min_stiffness"] = stiff if stiff_kind == "force" else stiff / envelope.reel_radius
    if not req["min_force"] <= req["rated_force"] <= req["design_force"]:
        rd.fail("requirements", "min_force <= rated_force <= design_force",
                f"{req['min_force']:g} N, {req['rated_force']:g} N, {req['design_force']:g} N")
    if req["stroke"] >= math.pi / 2:
        rd.fail("requirements.stroke", "a half stroke below 90 deg", f"{math.degrees(req['stroke']):g} deg")
    if req["control_window"] > req["stroke"]:
        rd.fail("requirements.control_window", "at most the stroke",
                f"{math.degrees(req['control_window']):g} deg > {math.degrees(req['stroke']):g} deg")
    for k in ("max_force_error", "max_force_error_window"):
        rd.positive(req[k], f"requirements.{k}", "a positive force")
    requirements = Requirements(**req)

    tb = section_values("torsion_bar")
    material = None
    if tb["material"] is not None:
        if tb["material"] not in materials.MATERIALS:
            rd.fail("torsion_bar.material",
                    f"one of {sorted(materials.MATERIALS)}{_suggest(tb['material'], materials.MATERIALS)}",
                    repr(tb["material"]))
        material = materials.MATERIALS[tb["material"]]
    for k in ("shear_modulus", "allowable_shear_stress"):
        if tb[k] is None:
            if material is None:
                rd.fail(f"torsion_bar.{k}", f"{k} or a material", "neither")
            tb[k] = getattr(material, k)
        rd.positive(tb[k], f"torsion_bar.{k}", "a positive pressure")
    source = tb["source"] or (material.source if material and "shear_modulus" not in tables["torsion_bar"]
                              else "problem file")
    bar = TorsionBarSpec(tb["shear_modulus"], tb["allowable_shear_stress"], tb["material"], source)

    spr = section_values("springs")
    if spr["count"] < 1:
        rd.fail("springs.count", "at least one spring", str(spr["count"]))
    rd.positive(spr["max_load"], "springs.max_load", "a positive force")
    window = spr["load_window"]
    if (len(window) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in window)
            or not 0 <= window[0] < window[1] <= 1):
        rd.fail("springs.load_window", "two fractions [low, high] with 0 <= low < high <= 1", repr(window))
    if not 0 < spr["max_compression"] < 1:
        rd.fail("springs.max_compression", "a fraction of the free length between 0 and 1",
                repr(spr["max_compression"]))
    springs = SpringSpec(spr["count"], spr["max_load"], (float(window[0]), float(window[1])),
                         spr["max_compression"])

    design, given = None, ()
    if "design" in data:
        design, given = _complete_design(rd, tables["design"], requirements, envelope, bar, springs)

    variables = _variables(rd, tables["variables"])
    objective = _objective(rd, section_values("objective"))
    sol = section_values("solver")
    for k in ("samples", "multistart", "dense_points"):
        rd.positive(sol[k], f"solver.{k}", "a positive whole number")
    if sol["samples"] < 3:
        rd.fail("solver.samples", "at least 3 stroke points", str(sol["samples"]))
    if sol["max_refinements"] < 0:
        rd.fail("solver.max_refinements", "a whole number >= 0", str(sol["max_refinements"]))
    rd.positive(sol["tolerance"], "solver.tolerance", "a positive tolerance")

    dynamics = _dynamics(rd, tables["dynamics"], envelope) if "dynamics" in data else None
    plant = _plant(rd, section_values("plant")) if "plant" in data else None
    verification = Verification(**section_values("verification"))
    controller = _controller(rd, section_values("controller"))
    scenarios = _scenarios(rd, data.get("scenarios", []), requirements, Path(path).parent)

    return Problem(
        path=str(path), name=prob["name"], title=prob["title"], requirements=requirements,
        envelope=envelope, torsion_bar=bar, springs=springs, design=design, design_given=given,
        variables=variables, objective=objective, solver=SolverOptions(**sol), raw=data,
        dynamics=dynamics, controller=controller, scenarios=scenarios, plant=plant, verification=verification)


def _complete_design(rd, table, req, env, bar, springs):
    vals = {k: rd.value(table, "design", k, spec) for k, spec in SECTIONS["design"].items()}
    given = tuple(k for k in DESIGN_PARAMETERS if vals[k] is not None)
    for k in ("k", "l0", "l_st", "e", "r"):
        if vals[k] is None:
            rd.fail(f"design.{k}", f"the key {k!r} (the design to evaluate)", "nothing")
    for k in ("T_prime", "k", "l0", "l_st", "e", "r", "d", "L_tor"):
        rd.positive(vals[k], f"design.{k}", "a positive value")
    if vals["q_st"] is not None and vals["q_st"] <= 0:
        rd.fail("design.q_st", "a positive pre-twist", f"{math.degrees(vals['q_st']):g} deg")
    phi = vals["phi"] or 0.0
    if abs(phi) >= math.pi / 2:
        rd.fail("design.phi", "an offset below 90 deg", f"{math.degrees(phi):g} deg")
    if phi != 0 and springs.count % 2:
        rd.fail("design.phi", "an even springs.count when phi != 0 (half the springs at +phi, half at -phi)",
                f"phi = {math.degrees(phi):g} deg with {springs.count} springs")
    if vals["e"] <= vals["r"]:
        rd.fail("design.e", "e > r (outer hinge farther from the axis than the inner hinge)",
                f"e = {vals['e'] * 1e3:g} mm, r = {vals['r'] * 1e3:g} mm")
    T, d, L = vals["T_prime"], vals["d"], vals["L_tor"]
    G = bar.shear_modulus
    if T is None:
        if d is None or L is None:
            rd.fail("design.T_prime", "T_prime, or both d and L_tor", "neither")
        T = torsion_bar.rate_from_geometry(G, d, L)
    elif d is None and L is None:
        d = torsion_bar.min_diameter(torsion_bar.peak_torque(req.design_force * env.reel_radius, T, req.stroke),
                                     bar.allowable_shear_stress)
        L = torsion_bar.length_for_rate(G, d, T)
    elif d is None:
        d = (32 * T * L / (G * math.pi)) ** 0.25
    elif L is None:
        L = torsion_bar.length_for_rate(G, d, T)
    q_st = vals["q_st"] if vals["q_st"] is not None else req.rated_force * env.reel_radius / T
    design = Design(T_prime=T, q_st=q_st, k=vals["k"], l0=vals["l0"], l_st=vals["l_st"], e=vals["e"],
                    r=vals["r"], d=d, L_tor=L, phi=phi, n_springs=springs.count, R=env.reel_radius)
    q = np.linspace(-req.stroke, req.stroke, 2001)
    worst = min((float(np.min(np.asarray(c))), i) for i, c in enumerate(lsm.compression(design, q)))
    if worst[0] <= 0:
        dmin = [np.asarray(c).ravel() for c in lsm.compression(design, q)][worst[1]]
        at = math.degrees(q[int(np.argmin(dmin))])
        rd.fail("design.l_st", "springs in compression over the whole stroke",
                f"a spring in tension (compression {worst[0] * 1e3:.3g} mm at q = {at:.3g} deg)")
    return design, given


def _variables(rd, table) -> dict:
    out = {}
    for name, v in table.items():
        kind = DESIGN_PARAMETERS[name]
        full = f"variables.{name}"
        if isinstance(v, dict):
            for key in v:
                if key not in ("min", "max", "init"):
                    rd.fail(f"{full}.{key}", f"min, max or init{_suggest(key, ['min', 'max', 'init'])}", repr(key))
            lo = rd.quantity(v["min"], kind, full + ".min") if "min" in v else None
            hi = rd.quantity(v["max"], kind, full + ".max") if "max" in v else None
            init = rd.quantity(v["init"], kind, full + ".init") if "init" in v else None
            if lo is not None and hi is not None and lo > hi:
                rd.fail(full, "min <= max", f"min {lo:g} > max {hi:g} (SI)")
            out[name] = (lo, hi, init)
        else:
            x = rd.quantity(v, kind, full)
            out[name] = (x, x, x)
    return out


def _objective(rd, vals) -> Objective:
    if vals["minimise"] not in ("force_error", "spring_energy", "weighted"):
        rd.fail("objective.minimise", '"force_error", "spring_energy" or "weighted"', repr(vals["minimise"]))
    if vals["force_error_measure"] not in ("max", "rms"):
        rd.fail("objective.force_error_measure", '"max" or "rms"', repr(vals["force_error_measure"]))
    weights = vals["weights"] or {}
    for key, w in weights.items():
        if key not in ("force_error", "spring_energy"):
            rd.fail(f"objective.weights.{key}", "force_error or spring_energy", repr(key))
        if isinstance(w, bool) or not isinstance(w, (int, float)) or w < 0:
            rd.fail(f"objective.weights.{key}", "a number >= 0", repr(w))
    rd.positive(vals["spring_energy_max"], "objective.spring_energy_max", "a positive energy")
    rd.positive(vals["force_error_max"], "objective.force_error_max", "a positive force")
    return Objective(vals["minimise"], vals["force_error_measure"], float(weights.get("force_error", 1.0)),
                     float(weights.get("spring_energy", 1.0)), vals["spring_energy_max"], vals["force_error_max"])


def _dynamics(rd, table, envelope) -> Dynamics:
    vals = {k: rd.value(table, "dynamics", k, spec) for k, spec in SECTIONS["dynamics"].items()}
    R = envelope.reel_radius
    for k in ("mu1", "mu2", "mu3"):
        if isinstance(vals[k], tuple):
            which, x = vals[k]
            vals[k] = x if which == "rotational" else x * R * R
        if vals[k] < 0:
            rd.fail(f"dynamics.{k}", "a damping >= 0", f"{vals[k]:g} N*m*s/rad")
    for k in ("coulomb_input", "coulomb_output", "coulomb_relative"):
        if isinstance(vals[k], tuple):
            which, x = vals[k]
            vals[k] = x if which == "rotational" else x * R
        if vals[k] < 0:
            rd.fail(f"dynamics.{k}", "a friction >= 0", f"{vals[k]:g} N*m")
    parts = [k for k in ("J_motor", "J_brake", "gear_ratio", "J_reducer", "J_coupling", "J_in") if k in table]
    if vals["J1"] is not None and parts:
        rd.fail(f"dynamics.{parts[0]}", "J1 given whole, or its parts (Eq. 44), not both", f"J1 and {parts[0]}")
    if vals["J1"] is None and vals["J_motor"] is None:
        rd.fail("dynamics.J_motor", "the required key 'J_motor' (or J1 given whole) in [dynamics]", "nothing")
    for k in ("J1", "J_motor", "J2", "motor_time_constant", "speed_limit", "torque_limit", "servo_period",
              "friction_velocity", "motor_gain", "motor_damping", "speed_loop_gain"):
        rd.positive(vals[k], f"dynamics.{k}")
    for k in ("J_brake", "J_reducer", "J_coupling", "J_in", "sensor_noise", "sensor_resolution"):
        if vals[k] < 0:
            rd.fail(f"dynamics.{k}", "a value >= 0", f"{vals[k]:g} (SI)")
    rd.positive(vals["gear_ratio"], "dynamics.gear_ratio")
    if vals["friction_model"] not in ("smooth", "stick_slip"):
        rd.fail("dynamics.friction_model", '"smooth" or "stick_slip"', repr(vals["friction_model"]))
    if vals["substeps"] < 1:
        rd.fail("dynamics.substeps", "at least 1", str(vals["substeps"]))
    i = vals.pop("gear_ratio")
    J1 = vals.pop("J1")
    parts = (vals.pop("J_motor") or 0.0, vals.pop("J_brake"), vals.pop("J_reducer"), vals.pop("J_coupling"),
             vals.pop("J_in"))
    if J1 is None:  # Eq. 44
        J1 = (parts[0] + parts[1]) * i * i + parts[2] + parts[3] + parts[4]
    return Dynamics(J1=J1, **vals)


def _controller(rd, vals) -> ControllerSpec:
    for k in ("P", "D"):
        if vals[k] < 0:
            rd.fail(f"controller.{k}", "a gain >= 0", f"{vals[k]:g}")
    for k in ("N", "correction_zero_time", "correction_pole_time"):
        rd.positive(vals[k], f"controller.{k}")
    return ControllerSpec(**vals)


_DEFAULT_DURATION = {"fixed_end": 5.0, "impulse": 5.0, "sine_velocity": None, "step": 3.0, "motion_csv": None,
                     "payload": 10.0, "excitation_grid": None}


def _scenarios(rd, items, req, folder) -> tuple:
    from synth.problem.schema import SCENARIO_KEYS, SCENARIO_KINDS

    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        rd.fail("[[scenarios]]", "an array of tables", type(items).__name__)
    out, names = [], set()
    for n, table in enumerate(items):
        sec = f"scenarios[{n}]"
        if not isinstance(table, dict):
            rd.fail(sec, "a table", repr(table))
        rd.check_keys(table, sec, SCENARIO_KEYS)
        v = {k: rd.value(table, sec, k, spec) for k, spec in SCENARIO_KEYS.items()}
        sec = f"scenarios.{v['name']}"
        if v["name"] in names:
            rd.fail(f"{sec}.name", "a unique scenario name", repr(v["name"]))
        names.add(v["name"])
        if v["kind"] not in SCENARIO_KINDS:
            rd.fail(f"{sec}.kind", f"one of {', '.join(SCENARIO_KINDS)}{_suggest(v['kind'], SCENARIO_KINDS)}",
                    repr(v["kind"]))
        kind = v["kind"]
        if v["amplitude"] is not None:
            v["amplitude"] = rd.quantity(v["amplitude"], "length" if kind == "step" else "velocity",
                                         f"{sec}.amplitude")
        elif kind == "sine_velocity":
            v["amplitude"] = 17.3e-3
        elif kind == "step":
            v["amplitude"] = 5e-3
        if kind == "motion_csv":
            if not v["file"]:
                rd.fail(f"{sec}.file", "a CSV file of time (s) and position (m)", "nothing")
            p = Path(v["file"])
            v["file"] = str(p if p.is_absolute() else folder / p)
            if not Path(v["file"]).exists():
                rd.fail(f"{sec}.file", "an existing CSV file", f"no such file {v['file']}")
            from synth.dynamics.scenarios import read_motion

            read_motion(v["file"])  # validated now, before anything runs
        freqs = v["frequencies"]
        if not all(isinstance(f, (int, float)) and not isinstance(f, bool) and f > 0 for f in freqs) or not freqs:
            rd.fail(f"{sec}.frequencies", "a list of positive frequencies in Hz", repr(freqs))
        amps = tuple(rd.quantity(a, "velocity", f"{sec}.amplitudes") for a in v["amplitudes"])
        if not amps or min(amps) <= 0:
            rd.fail(f"{sec}.amplitudes", "a list of positive velocities", repr(v["amplitudes"]))
        v["frequencies"], v["amplitudes"] = tuple(float(f) for f in freqs), amps
        for k in ("frequency", "mass", "rise_time", "impulse", "external_frequency"):
            rd.positive(v[k], f"{sec}.{k}")
        if v["cycles"] < 1 or v["settle_cycles"] < 0:
            rd.fail(f"{sec}.cycles", "cycles >= 1 and settle_cycles >= 0", f"{v['cycles']}, {v['settle_cycles']}")
        if v["duration"] is None:
            v["duration"] = _DEFAULT_DURATION[kind] or (v["settle_cycles"] + v["cycles"]) / v["frequency"]
        rd.positive(v["duration"], f"{sec}.duration")
        if v["settle"] is None:
            v["settle"] = {"sine_velocity": v["settle_cycles"] / v["frequency"]}.get(kind, min(1.0, 0.2 * v["duration"]))
        if not 0 <= v["settle"] < v["duration"]:
            rd.fail(f"{sec}.settle", "0 <= settle < duration", f"{v['settle']:g} s of {v['duration']:g} s")
        if v["controller"] is None:
            v["controller"] = kind != "impulse"
        out.append(Scenario(**v))
    return tuple(out)


def _plant(rd, vals) -> IdentifiedPlant:
    out = {}
    for k in ("numerator", "denominator"):
        c = vals[k]
        if not c or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in c):
            rd.fail(f"plant.{k}", "a list of numbers (descending powers of s)", repr(c))
        out[k] = tuple(float(x) for x in c)
    if out["denominator"][0] == 0:
        rd.fail("plant.denominator", "a nonzero leading coefficient", repr(list(out["denominator"])))
    if len(out["numerator"]) > len(out["denominator"]):
        rd.fail("plant.numerator", "a proper transfer function (degree <= the denominator's)",
                f"{len(out['numerator']) - 1} > {len(out['denominator']) - 1}")
    return IdentifiedPlant(out["numerator"], out["denominator"], vals["source"])
