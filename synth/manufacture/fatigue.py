"""Fatigue of the built unit under the problem's ``[duty]``: the compression springs and the torsion bar.

An ACFS cycles with every step of what it carries. ``[duty]`` says how often (``cycles``) and how far: a load
cycle q = -s .. +s (``stroke``, default the full stroke q_H), or the simulated q trace of a scenario
(``scenario``), repeated ``cycles`` times and counted by rainflow (ASTM E1049-85, the ``rainflow`` package).

**Springs** (EN 13906-1, section 10.3). Each half's spring force over the q history (the model's
:func:`synth.model.lsm.spring_forces`) is counted by rainflow: a spring is longest at both ends of the stroke
and shortest near q = 0 (phi = 0), so one q cycle is two load cycles of a spring. Each load cycle's corrected
stresses tau_k = k 8 D F / (pi d^3), k = (w + 0.5)/(w - 0.75), give the lower stress tau_kU and the stroke
tau_kh. The permissible stroke at a lower stress, the Goodman-type line of the tau_kO/tau_kU diagram,
is tau_kH(tau_kU, N) = tau_r(N) (1 - tau_kU / S_su), never above the static permissible upper stress; tau_r(N)
is the permissible upper stress of a repeated cycle (tau_kU = 0) of the wire grade, shot-peened or not,
a Basquin line through its values at 1e5 and 1e7 cycles (:data:`synth.materials.SPRING_FATIGUE`), constant
beyond 1e7 (the endurance limit: life infinite), S_su = 0.67 R_m.

**Torsion bar**. T = T'(q + q_st) at the design force's setting (the largest mean stress), tau = 16 T / (pi
d^3) at the smallest diameter of the h9 bar, times the fatigue notch factor K_f at the heads. The
permissible amplitude at a mean stress is S_f(N) (1 - tau_m / S_su) (Goodman), S_f(1e7) the fully reversed
strength of Zimmerli's point for spring steel (shot-peened or not), the same Basquin exponent below 1e7.

Any other spring whose force over the q history is known (a cam's follower springs, k_f (c0 + s(q)):
:mod:`synth.manufacture.cam`) is checked the same way by :func:`force_fatigue`, which :func:`spring_fatigue` calls
with the LSM's two halves; the bar's check takes any design with ``T_prime``, ``d`` and ``R`` (the cam's too).

Both: the damage of a duty is Miner's sum over the counted cycles (cycles below the endurance limit do
none); the **life** is the duty's repetitions at which it reaches 1, the **safety factor** the factor on every
cycle's stroke (amplitude), at its lower (mean) stress, at which the duty's damage reaches 1 (one cycle:
the permissible stroke at the duty's cycles over the stroke). Each part's check fails (export exits 1) when
the duty exceeds the life, naming the part, the safety factor and the life. Under a duty the springs' block
(solid) stress is checked too (:func:`synth.manufacture.springs.block_check`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import rainflow

from synth.checks import Check
from synth.errors import ProblemError
from synth.manufacture.springs import SpringDesign, block_check, for_group, is_cyclic
from synth.manufacture.stock import iso286_it
from synth.materials import (
    BAR_HEAD_SOURCE,
    ENDURANCE_CYCLES,
    SHEAR_ULTIMATE_FRACTION,
    SPRING_FATIGUE,
    STATIC_CYCLES,
    TORSION_BAR_FATIGUE,
    ZIMMERLI,
    ZIMMERLI_SOURCE,
)
from synth.model import lsm
from synth.model import spring as en13906
from synth.report import fmt

#: The sheet's fatigue section without a ``[duty]``.
NOT_CHECKED = "no [duty]: fatigue not checked"
#: Points of q per half cycle of the default load cycle (the spring force is not monotonic in q).
POINTS = 401
#: The temperature up to which the spring data hold (Associated Spring), deg C.
DATA_TEMPERATURE = 120.0
#: The bar data the fatigue check takes for a material without its own (pre-set 51CrV4).
DEFAULT_BAR = "51CrV4-preset"
#: SI units of the fatigue section's keys (by name, as :data:`synth.manufacture.writers.KEY_UNITS`).
SHEET_UNITS = {
    **{
        k: "Pa"
        for k in (
            "stress_low",
            "stress_high",
            "stress_range",
            "stress_min",
            "stress_max",
            "stress_mean",
            "stress_amplitude",
            "permissible_stroke",
            "permissible_upper_stress",
            "endurance_stroke",
            "static_upper_limit",
            "shear_ultimate",
            "permissible_amplitude",
            "endurance_amplitude",
            "repeated_strength",
            "solid_stress_limit",
        )
    },
    **{k: "N" for k in ("force_low", "force_high", "force_setting")},
    **{k: "N*m" for k in ("torque_low", "torque_high")},
    **{k: "rad" for k in ("q_low", "q_high")},
    **{k: "m" for k in ("wire_diameter_tolerance", "wire_diameter_max", "solid_length_max", "gap_sum_static")},
}


# -- cycle counting -------------------------------------------------------------------------------
def rainflow_cycles(series) -> list:
    """The cycles of a load history by rainflow counting (ASTM E1049-85, the ``rainflow`` package): (low,
    high, count) each, count 1 for a full cycle and 0.5 for a half cycle of the residue.

    Examples
    --------
    >>> rainflow_cycles([0, 5, -1, 3, -2, 0])
    [(0.0, 5.0, 0.5), (-1.0, 3.0, 1.0), (-2.0, 5.0, 0.5), (-2.0, 0.0, 0.5)]
    """
    x = np.asarray(series, float).ravel()
    if not np.all(np.isfinite(x)):
        raise ValueError("rainflow_cycles: a load history of finite values")
    if x.size < 2:
        return []
    return [(float(m - r / 2), float(m + r / 2), float(c)) for r, m, c, *_ in rainflow.extract_cycles(x)]


def periodic_cycles(series) -> list:
    """The cycles of a history repeated without end, per repetition: the history rotated to begin and end at
    its largest value, so that the residue closes into full cycles (ASTM E1049-85 for periodic loading)."""
    x = np.asarray(series, float).ravel()
    if x.size < 2:
        return []
    i = int(np.argmax(x))
    return rainflow_cycles(np.concatenate([x[i:], x[:i], x[i : i + 1]]))


def stroke_block(stroke: float, points: int = POINTS) -> np.ndarray:
    """One load cycle of q: -s .. +s .. -s, rad (``points`` per half)."""
    up = np.linspace(-stroke, stroke, points)
    return np.concatenate([up, up[::-1][1:]])


@dataclass(frozen=True)
class DutyHistory:
    """The q history of one repetition of the duty and how often it repeats.

    Attributes
    ----------
    q : one repetition, rad
    repetitions : ``duty.cycles``
    unit : what a repetition is ("cycles" or "repetitions of scenario <name>")
    cycle : in words
    q_cycles : the rainflow cycles of q in one repetition, (low, high, count)
    """

    q: np.ndarray = field(repr=False)
    repetitions: float
    unit: str
    cycle: str
    q_cycles: list = field(repr=False)


def duty_history(problem, design, notes: bool = True, duty=None) -> DutyHistory:
    """The q history of the problem's ``[duty]`` (see the module docstring); ``notes``: a scenario's simulation
    estimated above 30 s says how long it will take, on stderr; ``duty``: the ``[duty]`` to take (default
    ``problem.duty``; a cam problem keeps its ``[duty]`` in its base)."""
    duty = problem.duty if duty is None else duty
    if duty.scenario is None:
        s = duty.stroke if duty.stroke is not None else problem.requirements.stroke
        what = "duty.stroke" if duty.stroke is not None else "the full stroke requirements.stroke"
        q = stroke_block(s)
        return DutyHistory(
            q, duty.cycles, "cycles", f"q = -{fmt(s, 'rad')} .. +{fmt(s, 'rad')} ({what})", [(-s, s, 1.0)]
        )
    if problem.dynamics is None:
        raise ProblemError(
            problem.path, "duty.scenario", "a problem with [dynamics] to simulate the scenario", repr(duty.scenario)
        )
    from synth.dynamics.simulate import scenarios_of, simulate  # lazy: python-control and the plant (start-up time)

    (sc,) = scenarios_of(problem, [duty.scenario])
    if sc.kind == "excitation_grid":
        raise ProblemError(problem.path, "duty.scenario", "a scenario of one trace (not an excitation_grid)", sc.name)
    note = (lambda line: print(f"synth export: [duty] {line}", file=sys.stderr)) if notes else None
    # the nominal trace counts the cycles (no parameter bands: a band of traces has no rainflow count)
    result = simulate(problem, design, scenarios=[sc.name], note=note, bands=False).results[0]  # simulated even with
    q = np.asarray(result.series["q"], float)  # --skip-simulation: the duty's own trace
    if not np.all(np.isfinite(q)):
        raise ProblemError(
            problem.path, "duty.scenario", "a scenario whose simulated q stays finite (to count its cycles)", sc.name
        )
    return DutyHistory(
        q,
        duty.cycles,
        f"repetitions of scenario {sc.name}",
        f"the simulated q trace of scenario {sc.name} ({len(q)} samples), rainflow counted",
        periodic_cycles(q),
    )


# -- the fatigue lines ----------------------------------------------------------------------------
def _basquin(table) -> float:
    """The exponent b of a Basquin line S ~ N^b through the first and last points of ((N, S), ...)."""
    (n1, s1), (n2, s2) = table[0], table[-1]
    return math.log(s2 / s1) / math.log(n2 / n1)


def _count(n: float) -> float:
    """N as the lines read it: at least :data:`STATIC_CYCLES`, at most the endurance count."""
    return min(max(n, STATIC_CYCLES), ENDURANCE_CYCLES)


@dataclass(frozen=True)
class SpringLine:
    """The permissible stroke of a spring wire (module docstring), SI.

    Attributes
    ----------
    repeated : tau_r(1e7), the permissible upper stress of a repeated cycle at the endurance count, Pa
    exponent : b of tau_r(N) = tau_r(1e7) (N / 1e7)^b, N >= 1e4
    shear_ultimate : S_su, Pa;  static_limit : the static permissible upper stress, Pa
    """

    repeated: float
    exponent: float
    shear_ultimate: float
    static_limit: float

    def repeated_at(self, n):
        return self.repeated * (_count(n) / ENDURANCE_CYCLES) ** self.exponent

    def stroke(self, lower, n):
        """Permissible stroke tau_kH at the lower stress ``lower`` for ``n`` cycles, Pa."""
        return min(self.repeated_at(n) * (1 - lower / self.shear_ultimate), self.static_limit - lower)

    def life(self, lower, stroke):
        """Cycles to failure of cycles of ``stroke`` at ``lower`` (arrays), inf at or below the endurance limit,
        0 above the static limit."""
        lower, stroke = np.broadcast_arrays(np.asarray(lower, float), np.asarray(stroke, float))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            need = stroke / (1 - lower / self.shear_ultimate)
            n = ENDURANCE_CYCLES * (need / self.repeated) ** (1 / self.exponent)
        n = np.where(need <= self.repeated * (1 + 1e-12), math.inf, n)
        n = np.where(stroke <= 0, math.inf, n)
        return np.where((lower + stroke > self.static_limit * (1 + 1e-12)) | (lower >= self.shear_ultimate), 0.0, n)


@dataclass(frozen=True)
class BarLine:
    """The permissible amplitude of the torsion bar at a mean stress (module docstring), SI.

    Attributes
    ----------
    endurance : S_se, the fully reversed amplitude at 1e7 cycles (Goodman through Zimmerli's point), Pa
    exponent : b of S_f(N) = S_se (N / 1e7)^b, N >= 1e4
    shear_ultimate : S_su, Pa
    """

    endurance: float
    exponent: float
    shear_ultimate: float

    def amplitude(self, mean, n):
        """Permissible amplitude at ``mean`` for ``n`` cycles, Pa."""
        return self.endurance * (_count(n) / ENDURANCE_CYCLES) ** self.exponent * (1 - mean / self.shear_ultimate)

    def life(self, mean, amplitude):
        """Cycles to failure (arrays), inf at or below the endurance limit, 0 at or above S_su."""
        mean, amplitude = np.broadcast_arrays(np.asarray(mean, float), np.asarray(amplitude, float))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            need = amplitude / (1 - mean / self.shear_ultimate)
            n = ENDURANCE_CYCLES * (need / self.endurance) ** (1 / self.exponent)
        n = np.where(need <= self.endurance * (1 + 1e-12), math.inf, n)
        n = np.where(amplitude <= 0, math.inf, n)
        return np.where(mean + amplitude >= self.shear_ultimate, 0.0, n)


def damage(life: Callable, fixed, varying, counts, scale: float = 1.0) -> float:
    """Miner's sum per repetition of cycles of ``scale * varying`` at ``fixed`` (``life(fixed, varying)``
    their cycles to failure; cycles of infinite life do no damage)."""
    n = life(fixed, scale * np.asarray(varying, float))
    with np.errstate(divide="ignore"):
        per = np.where(np.isinf(n), 0.0, np.asarray(counts, float) / n)
    return float(np.sum(per))


def safety_factor(life: Callable, fixed, varying, counts, repetitions: float) -> float:
    """The factor on every cycle's stroke (amplitude) at which ``repetitions`` of them do a damage of 1
    (bisection in log scale; inf when no factor up to 1e6 does)."""
    if not len(counts) or damage(life, fixed, varying, counts, 1e6) * repetitions < 1:
        return math.inf
    lo, hi = math.log(1e-6), math.log(1e6)
    if damage(life, fixed, varying, counts, 1e-6) * repetitions >= 1:
        return 0.0
    for _ in range(100):
        mid = (lo + hi) / 2
        if damage(life, fixed, varying, counts, math.exp(mid)) * repetitions < 1:
            lo = mid
        else:
            hi = mid
    return math.exp((lo + hi) / 2)


# -- the checks ------------------------------------------------------------------------------------
def count_text(n: float) -> str:
    """A number of cycles: ``"inf"`` or three digits (``"1.94e+06"``)."""
    return "inf" if math.isinf(n) else f"{n:.3g}"


@dataclass(frozen=True)
class FatigueCheck(Check):
    """A part's fatigue check: ``value`` the safety factor, ``limit`` 1; the text names the part, the safety
    factor and the life (:meth:`describe`).

    Attributes
    ----------
    part : "compression springs" or "torsion bar"
    life, required : the life and the duty's repetitions (``life_unit``)
    """

    part: str = ""
    life: float = math.inf
    required: float = 0.0
    life_unit: str = "cycles"

    def describe(self) -> str:
        """One line: the part, whether it survives the duty, its safety factor and its life."""
        sf = self.value if self.value is not None else math.inf
        verdict = "survives" if self.passed else "cannot survive"
        return (
            f"{self.name}: the {self.part} {verdict} the duty: safety factor {count_text(sf)} (required >= 1), "
            f"life {count_text(self.life)} {self.life_unit} against the duty's {count_text(self.required)}"
        )


@dataclass(frozen=True)
class PartFatigue:
    """One part's fatigue under the duty (SI): the check and the sheet's figures."""

    part: str
    name: str
    safety_factor: float
    life: float
    required: float
    life_unit: str
    method: str
    figures: dict
    sources: dict
    notes: tuple = ()

    @property
    def check(self) -> FatigueCheck:
        return FatigueCheck(
            self.name,
            self.safety_factor,
            1.0,
            ">=",
            "1",
            "EN 13906-1" if self.part.endswith("springs") else "Goodman",
            f"{self.part}: life {count_text(self.life)} {self.life_unit} against the duty's "
            f"{count_text(self.required)} ([duty] cycles); {self.method}",
            part=self.part,
            life=self.life,
            required=self.required,
            life_unit=self.life_unit,
        )

    def to_json(self) -> dict:
        c = self.check
        return {
            "part": self.part,
            "check": self.name,
            "passed": c.passed,
            "safety_factor": _finite(self.safety_factor),
            "life": _finite(self.life),
            "life_infinite": math.isinf(self.life),
            "required": self.required,
            "life_unit": self.life_unit,
            "method": self.method,
            **self.figures,
            "sources": dict(self.sources),
            "notes": list(self.notes),
        }


def _finite(x):
    return None if x is None or not math.isfinite(x) else float(x)


def spring_line(spring: SpringDesign, peened: bool) -> SpringLine:
    """The spring wire's line (:data:`synth.materials.SPRING_FATIGUE`) at its diameter."""
    data = SPRING_FATIGUE.get(spring.material.name)
    if data is None:
        raise ProblemError(
            "spring wire", spring.material.name, f"a wire with fatigue data ({', '.join(SPRING_FATIGUE)})", "none"
        )
    table = data.peened if peened else data.unpeened
    rm = spring.tensile_strength
    return SpringLine(
        table[-1][1] * rm, _basquin(table), SHEAR_ULTIMATE_FRACTION * rm, spring.material.allowable_fraction * rm
    )


def peening_feasible(spring: SpringDesign) -> bool:
    """EN 13906-1 10.3: shot-peening is feasible as a rule for d > 1 mm, w < 15 and a coil gap a0 > d."""
    return (
        spring.wire_diameter > 1e-3 and spring.index < 15 and spring.pitch - spring.wire_diameter > spring.wire_diameter
    )


def spring_fatigue(problem, design, spring: SpringDesign, history: DutyHistory) -> PartFatigue:
    """The springs' fatigue under the duty (module docstring): the worse half governs."""
    halves = zip(("+phi", "-phi"), lsm.spring_forces(design, history.q))
    return force_fatigue(problem.duty, spring, tuple(halves), history)


#: How the springs' LSM counts a spring's load cycles (the sheet's ``spring_cycles_per``).
SPRING_CYCLES_PER = "per repetition of the duty (a q cycle is two load cycles of a spring at phi = 0)"


def force_fatigue(
    duty,
    spring: SpringDesign,
    halves,
    history: DutyHistory,
    part: str = "compression springs",
    name: str = "spring_fatigue",
    cycles_per: str = SPRING_CYCLES_PER,
) -> PartFatigue:
    """A spring's fatigue under the duty (module docstring) from its forces over ``history.q``: ``halves`` is
    ((label, forces), ...), one force history per group of springs that share one (the LSM's two halves; a cam's
    followers, one), each counted by rainflow; the worst governs. ``part`` and ``name`` name the part and its
    check, ``cycles_per`` says how a q cycle maps to its load cycles."""
    notes = []
    peened = bool(duty.shot_peened)
    if peened and not peening_feasible(spring):
        peened = False
        notes.append(
            "shot-peening is not feasible as a rule for this spring (EN 13906-1 10.3: d > 1 mm, w < 15 and a coil "
            "gap a0 > d): the figures are those not shot-peened"
        )
    line = spring_line(spring, peened)
    k_b = float(en13906.bergstraesser_factor(spring.index))
    counted = []
    for label, forces in halves:
        f = np.asarray(forces, float).ravel()
        cycles = periodic_cycles(f)
        low = np.array([c[0] for c in cycles])
        high = np.array([c[1] for c in cycles])
        counts = np.array([c[2] for c in cycles])
        U = np.asarray(en13906.corrected_stress(low, spring.wire_diameter, spring.mean_diameter), float).ravel()
        O = np.asarray(en13906.corrected_stress(high, spring.wire_diameter, spring.mean_diameter), float).ravel()
        H = O - U
        sf = safety_factor(line.life, U, H, counts, history.repetitions)
        d = damage(line.life, U, H, counts)
        counted.append((sf, d, label, low, high, U, O, H, counts))
    sf, d, label, low, high, U, O, H, counts = min(counted, key=lambda h: h[0])
    life = math.inf if d == 0 else 1 / d
    # the governing cycle: the largest stroke against its endurance stroke
    worst = int(np.argmax(H / np.array([line.stroke(u, ENDURANCE_CYCLES) for u in U]))) if len(H) else 0
    u, h = (float(U[worst]), float(H[worst])) if len(H) else (0.0, 0.0)
    n_duty = history.repetitions * float(np.sum(counts))  # the spring's load cycles over the duty
    if duty.temperature > DATA_TEMPERATURE:
        notes.append(
            f"service temperature {duty.temperature:g} deg C above the {DATA_TEMPERATURE:g} deg C of the fatigue "
            "data: the figures do not cover it (check)"
        )
    fat = SPRING_FATIGUE[spring.material.name]
    if not fat.dynamic_grade:
        notes.append(
            f"{spring.material.name} is a static-duty grade: EN 10270-1 calls for a dynamic-duty (D) grade under a "
            "cyclic duty"
        )
    figures = {
        "material": spring.material.name,
        "shot_peened": peened,
        "half": label,
        "force_low": float(low[worst]) if len(low) else None,
        "force_high": float(high[worst]) if len(high) else None,
        "stress_correction_factor": k_b,
        "stress_low": u,
        "stress_high": u + h,
        "stress_range": h,
        "spring_cycles": float(np.sum(counts)),
        "spring_cycles_per": cycles_per,
        "permissible_stroke": line.stroke(u, n_duty),
        "permissible_upper_stress": u + line.stroke(u, n_duty),
        "endurance_stroke": line.stroke(u, ENDURANCE_CYCLES),
        "repeated_strength": line.repeated,
        "static_upper_limit": line.static_limit,
        "tensile_strength": spring.tensile_strength,
        "shear_ultimate": line.shear_ultimate,
        "basquin_exponent": line.exponent,
        "load_cycles": n_duty,
    }
    method = (
        "EN 13906-1 10.3: corrected stroke tau_kh at the lower stress tau_kU against the permissible stroke "
        "tau_kH = tau_r(N) (1 - tau_kU/S_su) <= tau_zul - tau_kU, S_su = 0.67 R_m, Basquin below 1e7 cycles, "
        "Miner's sum over the rainflow cycles of the spring force"
    )
    return PartFatigue(
        part,
        name,
        sf,
        life,
        history.repetitions,
        history.unit,
        method,
        figures,
        {"fatigue": fat.source, "mean_stress": "Goodman line to S_su = 0.67 R_m (Shigley, Eq. 10-30)"},
        tuple(notes),
    )


def bar_line(problem, peened: bool) -> tuple:
    """The torsion bar's line, its data and a note when the material has none of its own."""
    name = problem.torsion_bar.material or ""
    data = TORSION_BAR_FATIGUE.get(name)
    note = None
    if data is None:
        data = TORSION_BAR_FATIGUE[DEFAULT_BAR]
        note = f"the bar's material has no fatigue data: {DEFAULT_BAR} taken (check)"
    s_sa, s_sm = ZIMMERLI[peened]
    s_su = SHEAR_ULTIMATE_FRACTION * data.tensile_strength
    table = SPRING_FATIGUE["EN10270-1-DH"].peened if peened else SPRING_FATIGUE["EN10270-1-DH"].unpeened
    return BarLine(s_sa / (1 - s_sm / s_su), _basquin(table), s_su), data, note


def bar_fatigue(problem, design, history: DutyHistory) -> PartFatigue:
    """The torsion bar's fatigue under the duty (module docstring)."""
    duty = problem.duty
    peened = bool(duty.shot_peened)
    line, data, note = bar_line(problem, peened)
    force = problem.requirements.design_force
    q_st = float(lsm.pretwist_for_force(design, force))
    d_min = design.d - iso286_it(design.d, 9)
    kf = data.stress_concentration
    low = np.array([c[0] for c in history.q_cycles])
    high = np.array([c[1] for c in history.q_cycles])
    counts = np.array([c[2] for c in history.q_cycles])
    t_low, t_high = design.T_prime * (low + q_st), design.T_prime * (high + q_st)
    s_low, s_high = 16 * t_low / (math.pi * d_min**3), 16 * t_high / (math.pi * d_min**3)
    mean, amp = kf * (s_low + s_high) / 2, kf * (s_high - s_low) / 2
    sf = safety_factor(line.life, mean, amp, counts, history.repetitions)
    d = damage(line.life, mean, amp, counts)
    life = math.inf if d == 0 else 1 / d
    worst = int(np.argmax(amp / np.array([line.amplitude(m, ENDURANCE_CYCLES) for m in mean]))) if len(amp) else 0
    m, a = (float(mean[worst]), float(amp[worst])) if len(amp) else (0.0, 0.0)
    n_duty = history.repetitions * float(np.sum(counts))
    notes = [note] if note else []
    if design.d > 10e-3:
        notes.append("Zimmerli's data are for spring steel under 10 mm: the bar is thicker (check)")
    if data.pre_set:
        notes.append("the bar is pre-set: its residual stresses raise the fatigue strength, not counted here")
    figures = {
        "material": problem.torsion_bar.material or "problem file",
        "fatigue_data": data.name,
        "shot_peened": peened,
        "pre_set": data.pre_set,
        "force_setting": force,
        "diameter": d_min,
        "q_low": float(low[worst]) if len(low) else None,
        "q_high": float(high[worst]) if len(high) else None,
        "torque_low": float(t_low[worst]) if len(t_low) else None,
        "torque_high": float(t_high[worst]) if len(t_high) else None,
        "stress_min": float(s_low[worst]) if len(s_low) else None,
        "stress_max": float(s_high[worst]) if len(s_high) else None,
        "stress_concentration": kf,
        "stress_mean": m,
        "stress_amplitude": a,
        "permissible_amplitude": line.amplitude(m, n_duty),
        "endurance_amplitude": line.endurance,
        "shear_ultimate": line.shear_ultimate,
        "tensile_strength": data.tensile_strength,
        "basquin_exponent": line.exponent,
        "load_cycles": n_duty,
    }
    method = (
        f"shank stress 16 T/(pi d^3) at the smallest h9 diameter, T = T'(q + q_st) at the design force, times K_f "
        f"= {kf:g} at the heads; Goodman: amplitude <= S_f(N) (1 - tau_m/S_su), S_f(1e7) = S_sa/(1 - S_sm/S_su) "
        "(Zimmerli), Basquin below 1e7 cycles, Miner's sum over the rainflow cycles of q"
    )
    return PartFatigue(
        "torsion bar",
        "torsion_bar_fatigue",
        sf,
        life,
        history.repetitions,
        history.unit,
        method,
        figures,
        {
            "fatigue": ZIMMERLI_SOURCE,
            "stress_concentration": BAR_HEAD_SOURCE,
            "material": data.source,
            "basquin": "exponent of the patented-wire line of synth.materials.SPRING_FATIGUE (Associated Spring) "
            "(check)",
        },
        tuple(notes),
    )


@dataclass(frozen=True)
class FatigueResult:
    """The fatigue of the built unit: None parts without a ``[duty]``.

    With more than one spring group ``springs`` and ``block`` are the first group's, ``groups`` every group's
    (springs, block) pair, each group's springs under their own loads (its checks named ``<check>_<group>``)."""

    springs: PartFatigue | None = None
    bar: PartFatigue | None = None
    block: Check | None = None
    history: DutyHistory | None = None
    groups: tuple = ()

    @property
    def checks(self) -> tuple:
        """The export's checks: each part's fatigue and the springs' block stress (none without a duty)."""
        if self.groups:
            out: list = []
            for g, (springs, _block) in enumerate(self.groups, start=1):
                out += for_group([springs.check], g)
            out += [self.bar.check] if self.bar is not None else []
            for g, (_springs, block) in enumerate(self.groups, start=1):
                out += for_group([block], g)
            return tuple(out)
        out = [p.check for p in (self.springs, self.bar) if p is not None]
        return tuple(out + ([self.block] if self.block is not None else []))

    def to_json(self) -> dict:
        """The sheet's ``fatigue`` section, SI."""
        if self.springs is None or self.bar is None or self.history is None:
            return {"checked": False, "note": NOT_CHECKED}
        h = self.history
        return {
            "checked": True,
            "passed": all(c.passed for c in self.checks),
            "cycle": h.cycle,
            "repetitions": h.repetitions,
            "life_unit": h.unit,
            "q_cycles_per_repetition": float(sum(c[2] for c in h.q_cycles)),
            "rule": "each part fails when the duty's repetitions exceed its life (its safety factor < 1); the "
            "springs' block stress is checked too (EN 13906-1, a dynamically loaded spring)",
            "springs": self.springs.to_json(),
            "torsion_bar": self.bar.to_json(),
            "block_stress": self.block.to_json() if self.block is not None else None,
            **(
                {
                    "groups": [
                        {"group": g, "springs": p.to_json(), "block_stress": b.to_json()}
                        for g, (p, b) in enumerate(self.groups, start=1)
                    ]
                }
                if self.groups
                else {}
            ),
        }


def analyse(problem, design, spring) -> FatigueResult:
    """The fatigue of the built unit (the buildable design and its spring) under the problem's ``[duty]``;
    an empty result without one. A design of more than one spring group: ``spring`` is a sequence of one spring
    per group, each group's springs counted under their own loads over the q history of the whole unit."""
    if not is_cyclic(problem):
        return FatigueResult()
    history = duty_history(problem, design)
    if design.more_groups:
        springs = tuple(spring)
        groups = tuple(
            (spring_fatigue(problem, design.group(i), sp, history), block_check(sp)) for i, sp in enumerate(springs)
        )
        return FatigueResult(groups[0][0], bar_fatigue(problem, design, history), groups[0][1], history, groups)
    return FatigueResult(
        spring_fatigue(problem, design, spring, history),
        bar_fatigue(problem, design, history),
        block_check(spring),
        history,
    )


# -- the sheets' text --------------------------------------------------------------------------------
def table_rows(section) -> list:
    """Rows (part, quantity, value with its unit) of the Markdown, PDF and XLSX sheets."""
    if not section or not section.get("checked"):
        return [["-", "fatigue", (section or {}).get("note", NOT_CHECKED)]]
    rows = [["duty", "load cycle", section["cycle"]], ["duty", "repetitions", f"{section['repetitions']:.4g}"]]
    springs = "springs" if section["springs"].get("part", "compression springs") == "compression springs" else None
    springs = springs or section["springs"]["part"]  # a part of its own name (a cam's follower springs)
    parts = [(section["springs"], "springs", springs), (section["torsion_bar"], "torsion_bar", "torsion bar")]
    if section.get("groups"):  # each spring group's springs
        parts = [(g["springs"], "springs", f"springs of group {g['group']}") for g in section["groups"]] + parts[1:]
    for p, key, title in parts:
        life = "infinite (above the endurance limit)" if p["life_infinite"] else f"{p['life']:.4g} {p['life_unit']}"
        sf = "inf" if p["safety_factor"] is None else f"{p['safety_factor']:.4g}"
        rows += [
            [title, "result", ("ok" if p["passed"] else "FAIL") + f": safety factor {sf}, life {life}"],
            [title, "shot-peened", "yes" if p["shot_peened"] else "no"],
        ]
        if key == "springs":
            rows += [
                [title, "load cycles per repetition", f"{p['spring_cycles']:g} ({_governs(p['half'])})"],
                [title, "force of the governing cycle", f"{fmt(p['force_low'], 'N')} .. {fmt(p['force_high'], 'N')}"],
                [title, "stress correction factor k", f"{p['stress_correction_factor']:.4f}"],
                [
                    title,
                    "corrected stress tau_kU .. tau_kO (stroke)",
                    f"{fmt(p['stress_low'], 'Pa')} .. {fmt(p['stress_high'], 'Pa')} ({fmt(p['stress_range'], 'Pa')})",
                ],
                [
                    title,
                    "permissible stroke at the duty / at 1e7",
                    f"{fmt(p['permissible_stroke'], 'Pa')} / {fmt(p['endurance_stroke'], 'Pa')}",
                ],
                [
                    title,
                    "static upper limit / R_m",
                    f"{fmt(p['static_upper_limit'], 'Pa')} / {fmt(p['tensile_strength'], 'Pa')}",
                ],
            ]
        else:
            rows += [
                [title, "force setting", fmt(p["force_setting"], "N")],
                [title, "shank stress min .. max", f"{fmt(p['stress_min'], 'Pa')} .. {fmt(p['stress_max'], 'Pa')}"],
                [title, "K_f at the heads", f"{p['stress_concentration']:g}"],
                [
                    title,
                    "local mean / amplitude",
                    f"{fmt(p['stress_mean'], 'Pa')} / {fmt(p['stress_amplitude'], 'Pa')}",
                ],
                [
                    title,
                    "permissible amplitude at the duty / endurance S_se",
                    f"{fmt(p['permissible_amplitude'], 'Pa')} / {fmt(p['endurance_amplitude'], 'Pa')}",
                ],
                [title, "S_su / R_m", f"{fmt(p['shear_ultimate'], 'Pa')} / {fmt(p['tensile_strength'], 'Pa')}"],
            ]
        rows.append([title, "method", p["method"]])
        rows += [[title, f"source ({k})", v] for k, v in p["sources"].items()]
        rows += [[title, "note", n] for n in p["notes"]]
    blocks = [(springs, section.get("block_stress"))]
    if section.get("groups"):
        blocks = [(f"springs of group {g['group']}", g["block_stress"]) for g in section["groups"]]
    for title, b in blocks:
        if b:
            rows.append(
                [
                    title,
                    "block stress",
                    f"{fmt(b['value'], 'Pa')} <= {fmt(b['limit'], 'Pa')}: {'ok' if b['ok'] else 'FAIL'} ({b['note']})",
                ]
            )
    return rows


def _governs(label: str) -> str:
    """Which force history governs, in words: a half of the LSM's springs (``+phi``, ``-phi``), or a part named."""
    return f"{label} half governs" if label in ("+phi", "-phi") else label


def text_lines(section) -> list:
    """The fatigue section as lines of text (the PDF)."""
    return [f"{part}: {quantity}: {value}" for part, quantity, value in table_rows(section)]
