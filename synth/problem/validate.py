"""Validation of a :class:`~synth.problem.types.Problem`, run on every construction.

Two layers: each section's values against their schema keys (type, finite, the kind's plausible
span, the key's plain range), then the rules that tie keys together (force settings in order, the
control window inside the stroke, e > r, springs in compression over the stroke, scenario sizes).
Every failure is a :class:`~synth.errors.ProblemError` naming the problem's file and the key.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from synth import materials, units
from synth.errors import ProblemError
from synth.model import lsm
from synth.model.design import GROUP_PARAMETERS, SHARED_PARAMETERS, Design, group_parameter, split_parameter
from synth.problem import sections as types
from synth.problem.axes import Axis, real_key
from synth.problem.cost import check_budget
from synth.problem.schema import (
    ASSEMBLY_KINDS,
    BEARING_KINDS,
    DESIGN_PARAMETERS,
    GUIDE_KINDS,
    MAX_STEPS,
    MAX_SWEEP_TASKS,
    MAX_TOTAL_STEPS,
    SCENARIO_KEYS,
    SCENARIO_KINDS,
    SECTIONS,
    TOLERANCE_KINDS,
    Key,
)
from synth.problem.values import (  # noqa: F401 (re-exported)
    Written,
    _int_text,
    check_si,
    finite_number,
    shown,
    suggest,
    to_si,
)
from synth.units import KINDS, UnitParseError, article, describe

#: Names that become paths (problem, scenarios): a full match of this pattern.
NAME = re.compile(r"[A-Za-z0-9_-]{1,64}")
#: Scenario names that would be the files of simulate and verify themselves (simulation.json, report.md,
#: verification.json, bode.png, bode_model.png).
RESERVED_SCENARIO_NAMES = ("simulation", "report", "verification", "bode", "bode_model")
#: Most coefficients of an identified plant.
MAX_PLANT_ORDER = 20


def _fail(problem, key, expected, found):
    raise ProblemError(problem.path, key, expected, found)


def _number_text(value, kind) -> str:
    si = KINDS[kind].si if kind in KINDS else ""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**16:
        return _int_text(value)
    return f"{value:g} {si}".strip() if isinstance(value, (int, float)) else shown(value)


#: Relative round-off within which a computed value just beyond an end of its kind's span is that end.
ROUND_OFF = 1e-6


def snap(value, kind: str, zero: bool = False):
    """A computed SI value (a solver's optimum) put back into its kind's span where only round-off took it
    out: a nonzero value smaller than the span's least size is 0 when ``zero`` (a quantity that may be 0,
    like phi: 1e-17 rad is round-off of 0), or the least size when within :data:`ROUND_OFF` of it; a value
    within ROUND_OFF above the largest size is the largest. Anything else is returned unchanged (and the
    span check refuses it)."""
    if not finite_number(value) or value == 0:
        return value
    lo, hi = KINDS[kind].span
    size = abs(value)
    if size < lo:
        if zero:
            return 0.0
        if size >= lo * (1 - ROUND_OFF):
            return math.copysign(lo, value)
    elif hi < size <= hi * (1 + ROUND_OFF):
        return math.copysign(hi, value)
    return value


def snap_design(design):
    """A design with each value that round-off put just outside its kind's span snapped (:func:`snap`;
    phi may snap to 0): the one place where a solve's optimum, a sweep's row and a loaded ``[design]``
    become the design a Problem holds, so that what a solve writes loads back."""
    changes = {}
    for name, kind in DESIGN_PARAMETERS.items():
        value = getattr(design, name)
        snapped = snap(value, kind, zero=name == "phi")
        if snapped != value:
            changes[name] = float(snapped)
    out = design.replace(**changes) if changes else design
    if design.more_groups:
        more = []
        for g in design.more_groups:
            snapped = {n: snap(getattr(g, n), DESIGN_PARAMETERS[n], zero=n == "phi") for n in GROUP_PARAMETERS}
            more.append(dataclasses.replace(g, **{n: float(v) for n, v in snapped.items() if v != getattr(g, n)}))
        out = out.replace(more_groups=tuple(more))
    return out


def group_key(problem, section: str, base: str, group: int) -> str:
    """The file's key of group ``group``'s (1-based) ``base``: ``design.e_2``, or ``design.e`` for one group or a
    value the groups share."""
    if len(problem.springs.group_counts) == 1:
        return f"{section}.{base}"
    own = group_parameter(base, group)
    given = problem.design_given if section == "design" else tuple(problem.variables)
    return f"{section}.{own}" if own in given else f"{section}.{base}"


def phi_band(problem, name: str = "phi") -> tuple:
    """(min, max) that phi (or a group's, ``phi_2``) takes in a solve: its [variables] bounds, each 0 when not
    given (an init alone fixes it there), as :func:`synth.optimise.variables.variable_set` resolves them; (0, 0)
    when not listed."""
    given = problem.variables.get(name)
    if given is None:
        return 0.0, 0.0
    lo, hi, init = given
    if lo is None and hi is None and init is not None:
        return init, init
    return (0.0 if lo is None else lo), (0.0 if hi is None else hi)


def _expected(key: Key, kind: str) -> str:
    what = key_name(key)
    if key.lo == 0 and key.hi is None:
        return f"a positive {what}" if key.lo_open else f"{article(what)} >= 0"
    return f"{article(what)} {key.range_text()}".strip()


def check_value(problem, full: str, key: Key, value):
    """One value against its schema key (None passes unless required)."""
    if value is None:
        if key.required:
            _fail(problem, full, f"the required key {full.split('.')[-1]!r}", "nothing")
        return
    kind = key.kind
    if key.units_kind is not None:
        try:
            check_si(value, key.units_kind)
        except UnitParseError as err:
            rec = _written(problem, full)
            if rec is not None and rec.at_sling and key.hi is not None and finite_number(value) and value > key.hi:
                _out_of_range(problem, full, key, value)  # a travel over a tiny reel: its cap, the reel that would do
            _fail(problem, full, err.expected, err.found)
    elif kind in ("float", "decibel"):
        if not finite_number(value):
            _fail(problem, full, "a finite number", shown(value))
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            _fail(problem, full, "a whole number", shown(value))
    elif kind == "bool":
        if not isinstance(value, bool):
            _fail(problem, full, "true or false", shown(value))
    elif kind == "str":
        if not isinstance(value, str):
            _fail(problem, full, "a string", shown(value))
        if len(value) > 10_000:
            _fail(problem, full, "a string of at most 10000 characters", f"{len(value)} characters")
        return
    else:
        return
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not key.admits(value):
        _out_of_range(problem, full, key, value)


def _written(problem, full):
    """How the file wrote ``full`` (:class:`~synth.problem.values.Written`), or None (a bare number, a
    problem built in Python)."""
    rec = (getattr(problem, "as_written", None) or {}).get(full)
    return rec if isinstance(rec, Written) else None


def _reel_radius(problem):
    return getattr(getattr(problem, "envelope", None), "reel_radius", None)


def round_up(x: float) -> float:
    """``x`` rounded up to a whole number from 10 on, else to 3 significant digits (a size to propose)."""
    if not finite_number(x) or x <= 0:
        return x
    if x >= 10:
        return float(math.ceil(x - 1e-9 * x))
    step = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.ceil(x / step - 1e-9) * step


def _out_of_range(problem, full, key: Key, value):
    """Refuse a value outside its key's plain range, the range and the value in the unit (and form) the
    file wrote it in; a sling travel beyond an angle cap names the reel radius that would take it."""
    kind = key.units_kind
    rec = _written(problem, full) if kind is not None else None
    R = _reel_radius(problem)
    if kind is None or rec is None or (rec.at_sling and not R):
        _fail(problem, full, _expected(key, key.kind), _number_text(value, kind or ""))
        return
    _fail(problem, full, *_range_in(problem, rec, R, key, kind, value))


def _range_in(problem, rec: Written, R, key: Key, kind: str, value) -> tuple[str, str]:
    """(expected, found) of a value outside its key's range, in the unit and form of ``rec``."""

    def show(x):
        return rec.show(x, R)

    what = _FORM_NAMES.get(rec.kind, rec.kind.replace("_", " ")) if rec.at_sling else key_name(key)
    lo = None if key.lo is None else show(key.lo)
    hi = None if key.hi is None else show(key.hi)
    if key.lo == 0 and key.hi is None:
        bounds = "" if key.lo_open else ">= 0"
    elif lo is not None and hi is not None:
        bounds = f"above {lo} and at most {hi}" if key.lo_open else f"between {lo} and {hi}"
    elif lo is not None:
        bounds = f"above {lo}" if key.lo_open else f"of at least {lo}"
    else:
        bounds = f"of at most {hi}"
    expected = f"a positive {what}" if key.lo == 0 and key.hi is None and key.lo_open else f"{article(what)} {bounds}"
    found = show(value)
    if rec.at_sling:
        length = _written(problem, "envelope.reel_radius")
        r_text = length.show(R) if length is not None else f"{R:g} m"
        held = f"{value:.6g} {KINDS[kind].si}".strip()
        found += f" ({held} at the reel radius of {r_text})"
        if rec.kind == "length" and key.hi is not None and value > key.hi:  # a travel beyond an angle cap
            cap = units.text_in(key.hi, "deg", "angle")
            need = round_up(units.in_unit(rec.form(value, R) / key.hi, length.unit if length else None, "length"))
            unit = length.unit if length is not None else "m"
            expected += (
                f" ({cap} at the reel radius of {r_text}), or a reel radius (envelope.reel_radius) of at least "
                f"{need:.6g} {unit} for {show(value)}"
            )
    return expected, found


#: What a value given at the sling is called in errors, by the kind it was read as.
_FORM_NAMES = {
    "length": "sling travel",
    "spring_rate": "sling force per sling travel",
    "torsional_stiffness": "torsional stiffness",
}


def shown_as(problem, full: str, value: float, kind: str, default: str | None = None) -> str:
    """An SI value of the key ``full`` as text in the unit (and form) its file wrote it in; otherwise in
    ``default`` (an angle in deg unless told), or SI."""
    rec = _written(problem, full)
    R = _reel_radius(problem)
    if rec is not None and (R or not rec.at_sling):
        return rec.show(value, R)
    unit = default if default is not None else ("deg" if kind == "angle" else None)
    return units.text_in(value, unit, kind)


def key_name(key: Key) -> str:
    """What a key's value is, in words ("angle", "length", "whole number", "number")."""
    if key.kind == "int":
        return "whole number"
    if key.kind in ("float", "decibel"):
        return "number"
    kind = key.units_kind
    return KINDS[kind].name.replace("_", " ") if kind is not None else key.kind.replace("_", " ")


def check_section(problem, section: str, obj, schema=None):
    """Every field of a section dataclass that the schema names."""
    schema = schema if schema is not None else SECTIONS[section]
    names = {f.name for f in dataclasses.fields(obj)}
    for key, spec in schema.items():
        if key in names:
            check_value(problem, f"{section}.{key}", spec, getattr(obj, key))


def _choice(problem, full, value, choices):
    if value not in choices:
        _fail(problem, full, " or ".join(shown(c) for c in choices) + suggest(str(value), choices), shown(value))


_SECTION_TYPES = {
    "requirements": "Requirements",
    "envelope": "Envelope",
    "torsion_bar": "TorsionBarSpec",
    "springs": "SpringSpec",
    "objective": "Objective",
    "solver": "SolverOptions",
    "controller": "ControllerSpec",
    "verification": "Verification",
    "tolerances": "Tolerances",
}
_OPTIONAL_TYPES = {
    "design": "Design",
    "dynamics": "Dynamics",
    "plant": "IdentifiedPlant",
    "hinges": "Hinges",
    "duty": "Duty",
    "uncertainty": "Uncertainty",
}


def _types(problem):
    """Each field holds what it should (a problem built or changed in Python may hold anything)."""

    known = {
        **{
            n: getattr(types, n)
            for n in set(_SECTION_TYPES.values()) | {"Dynamics", "IdentifiedPlant", "Hinges", "Duty", "Uncertainty"}
        },
        "Design": Design,
    }
    for name, cls in _SECTION_TYPES.items():
        if not isinstance(getattr(problem, name), known[cls]):
            _fail(problem, f"[{name}]", f"a {cls}", type(getattr(problem, name)).__name__)
    for name, cls in _OPTIONAL_TYPES.items():
        value = getattr(problem, name)
        if value is not None and not isinstance(value, known[cls]):
            _fail(problem, f"[{name}]", f"a {cls} or None", type(value).__name__)
    if not isinstance(problem.path, str):
        _fail(problem, "path", "a string", type(problem.path).__name__)
    if not isinstance(problem.scenarios, tuple) or not all(isinstance(s, types.Scenario) for s in problem.scenarios):
        _fail(problem, "[[scenarios]]", "a tuple of Scenario", shown(problem.scenarios))
    if not isinstance(problem.variables, dict) or not all(
        isinstance(v, tuple) and len(v) == 3 for v in problem.variables.values()
    ):
        _fail(problem, "[variables]", "a dict of (min, max, init) per parameter", shown(problem.variables))
    if not isinstance(problem.extras, dict) or not isinstance(problem.design_given, tuple):
        _fail(problem, "extras", "a dict (and design_given a tuple)", type(problem.extras).__name__)


def validate(problem) -> None:
    """Check a whole problem; see the module docstring. Also makes the design follow the spring
    count and reel radius of their sections (``design.n_springs``, ``design.R``) and snaps its values
    that round-off put just outside their span (:func:`snap_design`)."""
    _types(problem)
    if not isinstance(problem.name, str) or not NAME.fullmatch(problem.name):
        _fail(problem, "problem.name", "letters, digits, '-' and '_' only (1 to 64 of them)", shown(problem.name))
    check_value(problem, "problem.title", SECTIONS["problem"]["title"], problem.title)
    _requirements(problem)
    _envelope(problem)
    _torsion_bar(problem)
    _springs(problem)
    if problem.design is not None:
        counts = problem.springs.group_counts
        if problem.design.n_groups != len(counts):
            _fail(
                problem,
                "[design]",
                f"a design of {len(counts)} spring group{'s' if len(counts) != 1 else ''} (springs.groups)",
                f"{problem.design.n_groups} groups",
            )
        design = snap_design(problem.design.with_counts(counts).replace(R=problem.envelope.reel_radius))
        object.__setattr__(problem, "design", design)
        _design(problem)
    _variables(problem)
    _objective(problem)
    check_section(problem, "solver", problem.solver)
    if problem.dynamics is not None:
        check_section(problem, "dynamics", problem.dynamics)
        for share, whole in (("J1_assemblies", "J1"), ("J2_assemblies", "J2")):
            dyn = problem.dynamics
            if getattr(dyn, share) >= getattr(dyn, whole):
                _fail(
                    problem,
                    f"dynamics.{share}",
                    f"less than {whole} ({getattr(dyn, whole) * 1e4:.6g} kg*cm^2), which includes it",
                    f"{getattr(dyn, share) * 1e4:.6g} kg*cm^2",
                )
        _choice(problem, "dynamics.friction_model", problem.dynamics.friction_model, ("smooth", "stick_slip"))
        _coupling(problem)
    check_section(problem, "controller", problem.controller)
    check_section(problem, "verification", problem.verification)
    if problem.objective.controller == "free":
        _free_controller(problem)
    if problem.verification.limits is not None:
        _choice(problem, "verification.limits", problem.verification.limits, ("fail", "warn"))
    if problem.plant is not None:
        _plant(problem)
    _scenarios(problem)
    _tolerances(problem)
    _sweep(problem)
    _hinges(problem)
    _duty(problem)
    _uncertainty(problem)


#: The [verification] keys of the model loop (synth.loop.KEYS): what a co-designed controller is designed for.
LOOP_KEYS = ("bandwidth_min", "gain_margin_min", "phase_margin_min", "settling_time_max")


def _free_controller(problem):
    """``[objective] controller = "free"`` needs a model loop to design the controller for."""
    if problem.dynamics is None:
        missing = "no [dynamics]"
    elif all(getattr(problem.verification, k) is None for k in LOOP_KEYS):
        missing = "no crossover, margin or settling time in [verification]"
    else:
        return
    _fail(
        problem,
        "objective.controller",
        "'fixed', or 'free' with a model loop to design the controller for ([dynamics] and a crossover, "
        "margin or settling time in [verification])",
        f"'free' with {missing}",
    )


def _sweep(problem):
    sw = problem.sweep
    check_section(problem, "sweep", sw)
    keys = set()
    for ax in sw.vary:
        if not isinstance(ax, Axis) or not ax.values:
            _fail(problem, "sweep.vary", "axes of synth.problem.axes (a key and its values)", shown(ax))
        if real_key(ax.key) in keys:  # requirements.stroke_travel sets requirements.stroke
            _fail(problem, "sweep.vary", "each key once", shown(ax.key))
        keys.add(real_key(ax.key))
    grid = 1
    for ax in sw.vary:
        grid *= len(ax.values)
    tasks = grid * ((sw.front or 1) + (2 if sw.front and sw.front_range is None else 0))
    if tasks > MAX_SWEEP_TASKS:
        _fail(
            problem,
            "sweep.vary",
            f"a sweep of at most {MAX_SWEEP_TASKS} solves (grid points x front points)",
            f"{grid} grid points x {sw.front or 1} = {tasks}",
        )
    if sw.front and "objective.spring_energy_max" in keys:
        _fail(
            problem,
            "sweep.vary",
            "no spring_energy_max axis beside a front (the front varies it; give sweep.front_range instead)",
            "both",
        )
    if sw.front_range is not None:
        lo, hi = sw.front_range
        for v in (lo, hi):
            try:
                check_si(v, "energy")
            except UnitParseError as err:
                _fail(problem, "sweep.front_range", err.expected, err.found)
        if not 0 < lo < hi:
            _fail(problem, "sweep.front_range", "0 < lowest < highest spring energy", f"[{lo:g} J, {hi:g} J]")


def _hinges(problem):
    """[hinges] (None: ideal hinges, and a "built" measure is then the plain force error, H = 0)."""
    h = problem.hinges
    if h is None:
        return
    check_section(problem, "hinges", h)
    _choice(problem, "hinges.bearing", h.bearing, BEARING_KINDS)
    _choice(problem, "hinges.guide", h.guide, GUIDE_KINDS)
    if h.bearing == "ideal" and h.friction_coefficient:
        _fail(
            problem,
            "hinges.friction_coefficient",
            "none (or 0) for ideal, frictionless hinges",
            shown(h.friction_coefficient),
        )
    if h.guide != "rod":
        for key in ("guide_friction_coefficient", "guide_transverse_fraction"):
            if getattr(h, key) is not None:
                _fail(
                    problem, f"hinges.{key}", 'no guide data without guide rods (guide = "rod")', shown(getattr(h, key))
                )


#: Largest log standard error of [uncertainty] (a factor e^3 = 20 at one standard deviation: beyond, a band
#: says nothing) and how far a correlation matrix may be from symmetric with a unit diagonal.
MAX_LOG_SE = 3.0
CORRELATION_TOL = 1e-6


def _uncertainty(problem):
    unc = problem.uncertainty
    if unc is None:
        return
    check_section(problem, "uncertainty", unc)
    if problem.dynamics is None:
        _fail(problem, "uncertainty.parameters", "a problem with [dynamics] (whose values it spreads)", "none")
    names, ses = unc.parameters, unc.log_standard_errors
    # a name whose value a later change removed (a variant without the coupling, an ideal drive) is skipped
    # by the samples; one that is no [dynamics] number at all is refused
    known = [n for n, spec in SECTIONS["dynamics"].items() if spec.kind not in ("str", "bool", "int")]
    if not isinstance(names, tuple) or not names or len(set(names)) != len(names):
        _fail(problem, "uncertainty.parameters", "a list of distinct [dynamics] names", shown(names))
    for n in names:
        value = getattr(problem.dynamics, n, None) if isinstance(n, str) and n in known else False
        if not (value is None or (isinstance(value, float) and value >= 0)):
            _fail(
                problem,
                "uncertainty.parameters",
                f"names of positive [dynamics] values{suggest(str(n), known)}",
                shown(n),
            )
    if (
        not isinstance(ses, tuple)
        or len(ses) != len(names)
        or not all(finite_number(x) and 0 <= x <= MAX_LOG_SE for x in ses)
    ):
        _fail(
            problem,
            "uncertainty.log_standard_errors",
            f"{len(names)} number{'s' if len(names) != 1 else ''} between 0 and {MAX_LOG_SE:g}, one per parameter",
            shown(list(ses) if isinstance(ses, tuple) else ses),
        )
    band = unc.band
    two = isinstance(band, tuple) and len(band) == 2 and all(finite_number(x) for x in band)
    if not (two and 0 < band[0] < band[1] < 100):
        _fail(problem, "uncertainty.band", "two percentiles 0 < low < high < 100", shown(band))
    corr = unc.correlations
    if corr is not None:
        n = len(names)
        ok = isinstance(corr, tuple) and len(corr) == n
        ok = ok and all(isinstance(r, tuple) and len(r) == n and all(finite_number(x) for x in r) for r in corr)
        if ok:
            c = np.array(corr, float)
            ok = bool(
                np.allclose(c, c.T, atol=CORRELATION_TOL)
                and np.allclose(np.diag(c), 1.0, atol=CORRELATION_TOL)
                and np.min(np.linalg.eigvalsh((c + c.T) / 2)) > -CORRELATION_TOL
            )
        if not ok:
            _fail(
                problem,
                "uncertainty.correlations",
                f"a symmetric positive semi-definite {n} x {n} matrix with a unit diagonal",
                shown(corr),
            )


def _duty(problem):
    duty = problem.duty
    if duty is None:
        return
    check_section(problem, "duty", duty)
    if duty.scenario is not None:
        names = [sc.name for sc in problem.scenarios]
        kinds = {sc.name: sc.kind for sc in problem.scenarios}
        if kinds.get(duty.scenario) == "excitation_grid":
            _fail(problem, "duty.scenario", "a scenario of one trace (not an excitation_grid)", shown(duty.scenario))
        if problem.dynamics is None:
            _fail(problem, "duty.scenario", "a problem with [dynamics] to simulate the scenario", shown(duty.scenario))
        if duty.scenario not in names:
            _fail(
                problem,
                "duty.scenario",
                f"the name of a [[scenarios]] table{suggest(duty.scenario, names)}",
                shown(duty.scenario),
            )
        if duty.stroke is not None:
            _fail(problem, "duty.stroke", "no stroke when a scenario gives the cycles", shown(duty.stroke))
    if duty.stroke is not None and duty.stroke > problem.requirements.stroke * (1 + 1e-12):
        _fail(
            problem,
            "duty.stroke",
            f"at most the stroke ({math.degrees(problem.requirements.stroke):g} deg)",
            f"{math.degrees(duty.stroke):g} deg",
        )


def _tolerances(problem):
    tol = problem.tolerances
    check_section(problem, "tolerances", tol)
    _choice(problem, "tolerances.distribution", tol.distribution, ("normal", "uniform"))
    _choice(problem, "tolerances.assembly", tol.assembly, ASSEMBLY_KINDS)
    if "preload" in tol.bands and "l0" in tol.bands:
        _fail(
            problem,
            "tolerances.preload",
            "either preload (the force at the installed length, L0 a reference dimension) or l0 (the free length)",
            "both",
        )
    for name, band in tol.bands.items():
        if name not in TOLERANCE_KINDS:
            _fail(problem, f"tolerances.{name}", f"one of {', '.join(TOLERANCE_KINDS)}", shown(name))
        if not (finite_number(band.lower) and finite_number(band.upper) and band.lower <= 0 <= band.upper):
            _fail(
                problem,
                f"tolerances.{name}",
                "finite deviations with lower <= 0 <= upper",
                f"[{shown(band.lower)}, {shown(band.upper)}]",
            )
        if band.relative and not (band.upper <= 0.5 and band.lower >= -0.5):
            _fail(problem, f"tolerances.{name}", "a relative tolerance of at most 50 %", f"{band.upper:.0%}")
        if band.relative and name == "hinge_position":
            _fail(problem, f"tolerances.{name}", "an angle per hinge (e.g. '0.05 deg')", f"{band.upper:.0%}")
        angle = name in ("phi", "hinge_position")
        if not band.relative and angle and max(-band.lower, band.upper) > math.radians(10):
            _fail(
                problem,
                f"tolerances.{name}",
                "an angle tolerance of at most 10 deg",
                f"{math.degrees(max(-band.lower, band.upper)):g} deg",
            )
        d = problem.design
        if not band.relative and d is not None and name not in ("phi", "hinge_position"):
            nominal = {"G": problem.torsion_bar.shear_modulus, "preload": d.k * (d.l0 - d.l_st)}.get(name)
            nominal = getattr(d, name) if nominal is None else nominal
            if max(-band.lower, band.upper) > 0.5 * abs(nominal):
                _fail(
                    problem,
                    f"tolerances.{name}",
                    f"a tolerance of at most half the nominal ({0.5 * abs(nominal):.4g} SI)",
                    f"{max(-band.lower, band.upper):.4g} SI",
                )


def _requirements(problem):
    req = problem.requirements
    check_section(problem, "requirements", req)
    if not req.min_force <= req.rated_force <= req.design_force:
        _fail(
            problem,
            "requirements",
            "min_force <= rated_force <= design_force",
            f"{req.min_force:g} N, {req.rated_force:g} N, {req.design_force:g} N",
        )
    if req.control_window > req.stroke:
        window, stroke = (
            shown_as(problem, f"requirements.{k}", getattr(req, k), "angle") for k in ("control_window", "stroke")
        )
        keys = ("control_window", "stroke")
        if any(getattr(_written(problem, f"requirements.{k}"), "at_sling", False) for k in keys):
            # a sling travel: the angles too
            stroke += f" ({math.degrees(req.control_window):g} deg > {math.degrees(req.stroke):g} deg)"
        _fail(problem, "requirements.control_window", "at most the stroke", f"{window} > {stroke}")


def _envelope(problem):
    env = problem.envelope
    check_section(problem, "envelope", env)
    if env.r_min + env.hinge_gap_min >= env.e_max:
        _fail(
            problem,
            "envelope.r_min",
            "r_min + hinge_gap_min below e_max (room for the inner and outer hinges)",
            f"{env.r_min * 1e3:g} mm + {env.hinge_gap_min * 1e3:g} mm >= {env.e_max * 1e3:g} mm",
        )


def _torsion_bar(problem):
    bar = problem.torsion_bar
    check_section(problem, "torsion_bar", bar)
    for k in ("shear_modulus", "allowable_shear_stress"):
        if getattr(bar, k) is None:
            _fail(problem, f"torsion_bar.{k}", f"{k} or a material", "neither")
    if bar.material is not None:
        _choice(problem, "torsion_bar.material", bar.material, tuple(sorted(materials.MATERIALS)))


def _springs(problem):
    spr = problem.springs
    check_section(problem, "springs", spr)
    if spr.group_limits is not None:
        limits = spr.group_limits
        if not isinstance(limits, tuple) or len(limits) != len(spr.group_counts):
            _fail(
                problem, "springs.group_limits", "one (max_load, load_window, max_compression) per group", shown(limits)
            )
        for g, own in enumerate(limits, start=1):
            if not isinstance(own, tuple) or len(own) != 3:
                _fail(problem, f"springs.max_load_{g}", "(max_load, load_window, max_compression)", shown(own))
            load, window, compression = own
            check_value(problem, f"springs.max_load_{g}", SECTIONS["springs"]["max_load"], load)
            check_value(problem, f"springs.max_compression_{g}", SECTIONS["springs"]["max_compression"], compression)
            if (
                not isinstance(window, (tuple, list))
                or len(window) != 2
                or not all(finite_number(x) for x in window)
                or not 0 <= window[0] < window[1] <= 1
            ):
                _fail(
                    problem,
                    f"springs.load_window_{g}",
                    "two fractions [low, high] with 0 <= low < high <= 1",
                    shown(window),
                )
    if isinstance(spr.count, bool) or not isinstance(spr.count, int):
        _fail(problem, "springs.count", "a whole number of springs", shown(spr.count))
    groups = spr.groups
    if not (groups is None or isinstance(groups, tuple)) or (
        groups
        and (
            len(groups) < 2
            or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in groups)
            or sum(groups) != spr.count
        )
    ):
        _fail(
            problem,
            "springs.groups",
            f"None for one group, or a tuple of two or more spring counts summing to springs.count ({spr.count})",
            shown(groups),
        )
    w = spr.load_window
    if (
        not isinstance(w, (tuple, list))
        or len(w) != 2
        or not all(finite_number(x) for x in w)
        or not 0 <= w[0] < w[1] <= 1
    ):
        _fail(problem, "springs.load_window", "two fractions [low, high] with 0 <= low < high <= 1", shown(w))


def _design(problem):
    d, req = problem.design, problem.requirements
    values = [(f"design.{n}", getattr(d, n), DESIGN_PARAMETERS[n]) for n in SHARED_PARAMETERS]
    for i, g in enumerate(d.groups, start=1):
        values += [(group_key(problem, "design", n, i), getattr(g, n), DESIGN_PARAMETERS[n]) for n in GROUP_PARAMETERS]
    for full, value, kind in values:
        try:
            check_si(value, kind)
        except UnitParseError as err:
            _fail(problem, full, err.expected, err.found)
        if not full.split(".")[1].startswith("phi") and not value > 0:
            _fail(problem, full, f"a positive value ({describe(kind)})", shown_as(problem, full, value, kind, ""))
    for i, g in enumerate(d.groups, start=1):
        phi_key, e_key = group_key(problem, "design", "phi", i), group_key(problem, "design", "e", i)
        if abs(g.phi) >= math.pi / 2:
            _fail(problem, phi_key, "an offset below 90 deg", f"{math.degrees(g.phi):g} deg")
        if g.phi != 0 and g.count % 2:
            what = "springs.count" if d.n_groups == 1 else f"number of springs in group {i}"
            _fail(
                problem,
                phi_key,
                f"an even {what} when phi != 0 (half the springs at +phi, half at -phi)",
                f"phi = {math.degrees(g.phi):g} deg with {g.count} springs",
            )
        if g.e <= g.r:
            _fail(
                problem,
                e_key,
                "e > r (outer hinge farther from the axis than the inner hinge)"
                + (f" in group {i}" if d.n_groups > 1 else ""),
                f"e = {g.e * 1e3:g} mm, r = {g.r * 1e3:g} mm",
            )
    q = np.linspace(-req.stroke, req.stroke, 2001)
    halves = [np.asarray(c, float).ravel() for c in lsm.compression(d, q)]
    entry = min(range(len(halves)), key=lambda j: float(np.min(halves[j])))
    worst = halves[entry]
    if worst.min() <= 0:
        at = math.degrees(q[int(np.argmin(worst))])
        _fail(
            problem,
            group_key(problem, "design", "l_st", lsm.group_of_entry(d)[entry]),
            "springs in compression over the whole stroke",
            f"a spring in tension (compression {worst.min() * 1e3:.3g} mm at q = {at:.3g} deg)",
        )


_POSITIVE = tuple(n for n in DESIGN_PARAMETERS if n != "phi")


def _variables(problem):
    n_groups = len(problem.springs.group_counts)
    for name, bounds in problem.variables.items():
        full = f"variables.{name}"
        base, group = split_parameter(name)
        if base not in DESIGN_PARAMETERS:
            _fail(problem, full, f"a design parameter{suggest(name, DESIGN_PARAMETERS)}", shown(name))
        if group is not None and (base not in GROUP_PARAMETERS or not 1 <= group <= n_groups or n_groups == 1):
            _fail(
                problem,
                full,
                f"a per-group parameter ({', '.join(GROUP_PARAMETERS)}) with a group number 1 to {n_groups}"
                if n_groups > 1
                else "a design parameter without a group number (springs.groups has one group)",
                shown(name),
            )
        if group is not None and base in problem.variables:
            _fail(problem, full, f"{base} for every group, or {base}_1 .. {base}_{n_groups}, not both", shown(name))
        name = base
        lo, hi, init = bounds
        fixed = lo is not None and lo == hi == init
        for part, v in (("min", lo), ("max", hi), ("init", init)):
            if v is not None:
                where = full if fixed else f"{full}.{part}"
                try:
                    check_si(v, DESIGN_PARAMETERS[name])
                except UnitParseError as err:
                    _fail(problem, where, err.expected, err.found)
                if name in _POSITIVE and not (v > 0 or (name == "q_st" and v == 0 and part == "min")):
                    _fail(
                        problem,
                        where,
                        f"a positive {name} ({describe(DESIGN_PARAMETERS[name])})",
                        shown_as(problem, where, v, DESIGN_PARAMETERS[name], ""),
                    )
                if name == "phi" and abs(v) >= math.pi / 2:
                    _fail(problem, where, "an offset below 90 deg", f"{math.degrees(v):g} deg")
        if lo is not None and hi is not None and lo > hi:
            _fail(problem, full, "min <= max", f"min {lo:g} > max {hi:g} (SI)")
    for i, count in enumerate(problem.springs.group_counts, start=1):
        full = group_key(problem, "variables", "phi", i)
        lo, hi = phi_band(problem, full.split(".")[1])
        if (lo != 0 or hi != 0) and count % 2:
            band = (
                f"fixed at {math.degrees(lo):g} deg"
                if lo == hi
                else f"from {math.degrees(lo):g} deg to {math.degrees(hi):g} deg"
            )
            what = "springs.count" if n_groups == 1 else f"number of springs in group {i}"
            _fail(
                problem,
                full,
                f"an even {what} when phi is free or not 0 (half the springs at +phi, half at -phi), or phi fixed at 0",
                f"phi {band} with {count} springs",
            )


def _objective(problem):
    obj = problem.objective
    check_section(problem, "objective", obj)
    _choice(problem, "objective.minimise", obj.minimise, ("force_error", "spring_energy", "weighted"))
    _choice(problem, "objective.force_error_measure", obj.force_error_measure, ("max", "rms", "built"))
    _choice(problem, "objective.controller", obj.controller, ("fixed", "free"))
    for name in ("force_error", "spring_energy"):
        w = getattr(obj, f"weight_{name}")
        if not finite_number(w) or not 0 <= w <= 1e6:
            _fail(problem, f"objective.weights.{name}", "a number between 0 and 1e6", shown(w))


def _coupling(problem) -> None:
    """A compliant element needs the servo drive and the inertia beyond it, less than J1; its inertia and
    damping mean nothing without it."""
    dyn = problem.dynamics
    if dyn.coupled:
        if dyn.speed_loop_gain is None:
            _fail(
                problem,
                "dynamics.speed_loop_gain",
                "a speed_loop_gain with coupling_stiffness (the speed loop acts on the drive body)",
                "nothing",
            )
        if dyn.coupling_inertia is None:
            _fail(problem, "dynamics.coupling_inertia", "the inertia beyond the compliant element", "nothing")
        if dyn.coupling_inertia >= dyn.J1:
            _fail(
                problem,
                "dynamics.coupling_inertia",
                f"less than J1 ({dyn.J1 * 1e4:.6g} kg*cm^2), which includes it",
                f"{dyn.coupling_inertia * 1e4:.6g} kg*cm^2",
            )
    elif dyn.coupling_inertia is not None or dyn.coupling_damping:
        key = "coupling_inertia" if dyn.coupling_inertia is not None else "coupling_damping"
        _fail(problem, f"dynamics.{key}", "coupling_stiffness with it (a compliant element)", "no coupling_stiffness")


def _plant(problem):
    plant = problem.plant
    check_value(problem, "plant.source", SECTIONS["plant"]["source"], plant.source)
    at = "identified_at_stiffness"
    check_value(problem, f"plant.{at}", SECTIONS["plant"][at], plant.identified_at_stiffness)
    check_value(problem, "plant.accuracy", SECTIONS["plant"]["accuracy"], plant.accuracy)
    for k in ("numerator", "denominator"):
        c = getattr(plant, k)
        if (
            not isinstance(c, (tuple, list))
            or not c
            or len(c) > MAX_PLANT_ORDER
            or not all(finite_number(x) and abs(x) < 1e30 for x in c)
        ):
            _fail(
                problem,
                f"plant.{k}",
                f"a list of 1 to {MAX_PLANT_ORDER} finite numbers (descending powers of s)",
                shown(list(c) if isinstance(c, tuple) else c),
            )
    if plant.denominator[0] == 0:
        _fail(problem, "plant.denominator", "a nonzero leading coefficient", shown(list(plant.denominator)))
    if not any(plant.numerator):
        _fail(problem, "plant.numerator", "a nonzero numerator", shown(list(plant.numerator)))
    if len(plant.numerator) > len(plant.denominator):
        _fail(
            problem,
            "plant.numerator",
            "a proper transfer function (degree <= the denominator's)",
            f"{len(plant.numerator) - 1} > {len(plant.denominator) - 1}",
        )


def scenario_steps(sc, period: float) -> float:
    """Servo periods a scenario simulates (all cells of an excitation grid together)."""
    if sc.kind == "excitation_grid":
        return sum((sc.settle_cycles + sc.cycles) / f for f in sc.frequencies) * len(sc.amplitudes) / period
    return sc.duration / period


def _scenarios(problem):
    names, total = set(), 0.0
    period = problem.dynamics.servo_period if problem.dynamics is not None else 1e-3
    for n, sc in enumerate(problem.scenarios):
        if not isinstance(sc.name, str) or not NAME.fullmatch(sc.name):
            _fail(
                problem, f"scenarios[{n}].name", "letters, digits, '-' and '_' only (1 to 64 of them)", shown(sc.name)
            )
        sec = f"scenarios.{sc.name}"
        if sc.name.lower() in RESERVED_SCENARIO_NAMES:
            _fail(
                problem,
                f"{sec}.name",
                "a name other than "
                + ", ".join(RESERVED_SCENARIO_NAMES)
                + " (the files simulate and verify write beside the scenarios')",
                shown(sc.name),
            )
        if sc.name in names:
            _fail(problem, f"{sec}.name", "a unique scenario name", shown(sc.name))
        names.add(sc.name)
        _choice(problem, f"{sec}.kind", sc.kind, SCENARIO_KINDS)
        check_section(problem, sec, sc, SCENARIO_KEYS)
        if sc.amplitude is not None:
            try:
                check_si(sc.amplitude, "length" if sc.kind == "step" else "velocity")
            except UnitParseError as err:
                _fail(problem, f"{sec}.amplitude", err.expected, err.found)
            if sc.amplitude <= 0:
                _fail(problem, f"{sec}.amplitude", "a positive amplitude", f"{sc.amplitude:g} (SI)")
        for key, kind in (("frequencies", "frequency"), ("amplitudes", "velocity")):
            values = getattr(sc, key)
            if sc.kind == "excitation_grid" and (not values or len(values) > 1000):
                _fail(problem, f"{sec}.{key}", f"a list of 1 to 1000 positive values ({describe(kind)})", shown(values))
            for v in values:
                try:
                    check_si(v, kind)
                except UnitParseError as err:
                    _fail(problem, f"{sec}.{key}", "positive values: " + err.expected, err.found)
                if v <= 0:
                    _fail(problem, f"{sec}.{key}", "positive values", _number_text(v, kind))
        if not 0 <= sc.settle < sc.duration:
            _fail(problem, f"{sec}.settle", "0 <= settle < duration", f"{sc.settle:g} s of {sc.duration:g} s")
        steps = scenario_steps(sc, period)
        total += steps
        if total > MAX_TOTAL_STEPS:
            _fail(
                problem,
                f"{sec}.duration",
                f"at most {MAX_TOTAL_STEPS:.0e} servo periods in all the scenarios together",
                f"{total:.3g} periods up to this one",
            )
        if steps > MAX_STEPS:
            _fail(
                problem,
                f"{sec}.duration",
                f"at most {MAX_STEPS:.0e} servo periods per scenario (duration / dynamics.servo_period)",
                f"{steps:.3g} periods",
            )
        if steps < 2:
            _fail(problem, f"{sec}.duration", "at least two servo periods", f"{steps:.3g} periods")
        if sc.kind == "motion_csv":
            if not sc.file:
                _fail(problem, f"{sec}.file", "a CSV file of time (s) and position (m)", "nothing")
            if "\x00" in sc.file or len(sc.file) > 4096:
                _fail(problem, f"{sec}.file", "a file path (no NUL character, at most 4096 characters)", shown(sc.file))
            p = Path(sc.file)
            try:
                regular, exists = p.is_file(), p.exists()
            except OSError as err:
                _fail(problem, f"{sec}.file", "a readable file path", err.strerror or str(err))
            if not regular:
                _fail(
                    problem,
                    f"{sec}.file",
                    "an existing regular CSV file",
                    f"{'a directory or special file' if exists else 'no such file'} {sc.file}"[:200],
                )
    check_budget(problem, total=False)  # how many scenarios and grid cells: refused at load, with the estimate
