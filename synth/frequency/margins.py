"""The bandwidth check (paper section 5.3, Fig. 21): open loop L(s) = C(s) Gc(s) G(s), its margins.

The numerics are python-control's (``stability_margins``, ``bandwidth``, ``feedback``, ``poles``).

Which loops decide (:func:`judge_loops`, the loop half of ``synth verify``'s verdict): the model's
G1 always (it is built from the design); the identified ``[plant]`` only for a design whose
K_ACFS(0) is within :data:`APPLICABLE_WITHIN` of the one it was identified at
(``plant.identified_at_stiffness``, default: that of the file's [design]; :func:`applicability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from synth import loop
from synth.checks import Check
from synth.dynamics.controller import controller_tf
from synth.errors import ProblemError
from synth.frequency.transfer import g1
from synth.model import mechanism
from synth.problem.types import ControllerSpec, Problem
from synth.report import fmt


@dataclass(frozen=True)
class BandwidthResult:
    """Margins and bandwidth of one loop.

    Attributes
    ----------
    crossover_hz : the paper's bandwidth, the gain-crossover frequency of L (Hz)
    gain_margin_db, phase_margin_deg : python-control's (smallest) margins
    gain_crossover_hz, phase_crossover_hz : where |L| = 1 and where arg L = -180 deg (Hz; None if absent)
    closed_loop_bandwidth_hz : -3 dB frequency of L/(1 + L) (Hz)
    stable : every closed-loop pole in the open left half plane
    plant : "identified" ([plant]) or "model" (G1 of Eq. 53)
    poles : closed-loop poles
    """

    crossover_hz: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    gain_crossover_hz: float | None
    phase_crossover_hz: float | None
    closed_loop_bandwidth_hz: float | None
    stable: bool
    plant: str
    poles: tuple = ()
    loop: ct.TransferFunction | None = field(default=None, repr=False, compare=False)
    plant_tf: ct.TransferFunction | None = field(default=None, repr=False, compare=False)

    @property
    def slowest_pole(self) -> complex | None:
        """The closed-loop pole with the largest real part."""
        return max(self.poles, key=lambda p: p.real) if self.poles else None

    @property
    def settling_time(self) -> float:
        """4 / |Re p| of the slowest closed-loop pole (about 2 % of an offset left), s; inf if not stable."""
        p = self.slowest_pole
        if p is None or p.real >= 0:
            return math.inf
        return 4.0 / -p.real

    def to_json(self) -> dict:
        return {
            "crossover_hz": self.crossover_hz,
            "gain_margin_db": self.gain_margin_db,
            "phase_margin_deg": self.phase_margin_deg,
            "gain_crossover_hz": self.gain_crossover_hz,
            "phase_crossover_hz": self.phase_crossover_hz,
            "closed_loop_bandwidth_hz": self.closed_loop_bandwidth_hz,
            "stable": self.stable,
            "plant": self.plant,
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "settling_time_s": _finite(self.settling_time),
        }


def plant_tf(problem: Problem, design=None) -> tuple[ct.TransferFunction, str]:
    """The plant for the bandwidth check: the identified [plant] if given, else G1 of the model."""
    if problem.plant is not None:
        return ct.tf(list(problem.plant.numerator), list(problem.plant.denominator)), "identified"
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[plant]", "an identified [plant] or a [dynamics] section for G1", "neither")
    if design is None:
        raise ProblemError(problem.path, "[design]", "a design for the model plant G1", "nothing")
    return g1(design, problem.dynamics), "model"


def _finite(x):
    return None if x is None or not np.isfinite(x) else float(x)


def analyse(
    loop: ct.TransferFunction, plant: str = "model", plant_tf=None, closed_loop_bandwidth: bool = True
) -> BandwidthResult:
    """Margins, crossovers, closed-loop bandwidth and stability of an open loop L(s) (``closed_loop_bandwidth``
    False: without the -3 dB bandwidth, which no requirement reads, for a parameter sample's loop)."""
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(loop)
    cl = ct.feedback(loop, 1)
    poles = tuple(complex(p) for p in ct.poles(cl))
    stable = bool(all(p.real < 0 for p in poles))
    bw = None
    if closed_loop_bandwidth:
        try:
            bw = float(ct.bandwidth(cl)) / (2 * math.pi)
        except (ValueError, ct.ControlMIMONotImplemented, ZeroDivisionError):
            bw = None
    gm_db = 20 * math.log10(gm) if gm is not None and np.isfinite(gm) and gm > 0 else None
    to_hz = lambda w: None if w is None or not np.isfinite(w) or w <= 0 else float(w) / (2 * math.pi)  # noqa: E731
    return BandwidthResult(
        to_hz(wgc),
        _finite(gm_db),
        _finite(pm),
        to_hz(wgc),
        to_hz(wpc),
        _finite(bw),
        stable,
        plant,
        poles,
        loop,
        plant_tf,
    )


def loops(problem: Problem, design=None, controller: ControllerSpec | None = None) -> dict:
    """Every loop that can be checked: "identified" (the [plant]) and "model" (G1 of [dynamics] and the design)."""
    c = controller_tf(controller or problem.controller)
    out = {}
    if problem.plant is not None:
        g = ct.tf(list(problem.plant.numerator), list(problem.plant.denominator))
        out["identified"] = analyse(c * g, "identified", g)
    if problem.dynamics is not None and design is not None:
        g = g1(design, problem.dynamics)
        out["model"] = analyse(c * g, "model", g)
    return out


def disagreement(identified: BandwidthResult, model: BandwidthResult) -> dict | None:
    """How far the model's plant is from the identified one over the crossover band.

    The band runs from a third of the identified crossover to the larger of three times it and the
    phase crossover (where the margins are read). Returns band_hz, max_gain_error (relative) and
    max_phase_error_deg, or None without a crossover.
    """
    fc = identified.crossover_hz
    if fc is None:
        return None
    high = max(3 * fc, identified.phase_crossover_hz or 0.0)
    f = np.logspace(math.log10(fc / 3), math.log10(high), 200)
    s = 2j * math.pi * f
    assert model.plant_tf is not None and identified.plant_tf is not None  # loops() keeps each loop's plant
    ratio = np.array([complex(model.plant_tf(x)) / complex(identified.plant_tf(x)) for x in s])
    return {
        "band_hz": [float(fc / 3), float(high)],
        "max_gain_error": float(np.max(np.abs(np.abs(ratio) - 1))),
        "max_phase_error_deg": float(np.max(np.abs(np.degrees(np.angle(ratio))))),
    }


def bandwidth_check(problem: Problem, design=None, controller: ControllerSpec | None = None) -> BandwidthResult:
    """The loop of a problem: its controller (or ``controller``) around its plant."""
    g, kind = plant_tf(problem, design)
    c = controller_tf(controller or problem.controller)
    return analyse(c * g, kind, g)


def controller_hf_gain(spec: ControllerSpec) -> float:
    """|C(jw) Gc(jw)| as w -> inf: (P + D N) tau_z / tau_p, (rad/s)/N (what sensor noise sees)."""
    return float(loop.hf_gain(spec.P, spec.D, spec.N, spec.correction_zero_time, spec.correction_pole_time))


#: The identified [plant] applies to a design whose K_ACFS(0) is within this share of the K_ACFS(0) it
#: was identified at: the loop's crossover and margins move with K_t = R K_ACFS(0) (Eq. 53); at 5 % the
#: calibrated model's margins stay within 0.3 deg and 0.05 dB of the paper's.
APPLICABLE_WITHIN = 0.05

#: What :class:`Applicability` can say of the identified plant and a design.
APPLICABILITY = ("applicable", "not applicable", "unknown")


@dataclass(frozen=True)
class Applicability:
    """Whether the identified ``[plant]`` describes the design verified.

    Attributes
    ----------
    status : "applicable", "not applicable" or "unknown" (:data:`APPLICABILITY`)
    identified_at : K_ACFS(0) the plant was identified at, N/rad (None: unknown)
    design_stiffness : K_ACFS(0) of the design verified, N/rad (None: no design)
    source : where ``identified_at`` comes from: "plant.identified_at_stiffness", "[design]" (the
        file's) or None
    within : the relative difference within which the plant applies (:data:`APPLICABLE_WITHIN`)
    """

    status: str
    identified_at: float | None
    design_stiffness: float | None
    source: str | None
    within: float = APPLICABLE_WITHIN

    @property
    def applies(self) -> bool:
        return self.status == "applicable"

    @property
    def relative_difference(self) -> float | None:
        """|K_design - K_identified| / K_identified (None when either is unknown)."""
        if self.identified_at is None or self.design_stiffness is None:
            return None
        return abs(self.design_stiffness - self.identified_at) / self.identified_at

    def describe(self) -> str:
        """One line: what was compared, in N/deg, and the outcome."""
        k = lambda x: fmt(x, "N/rad", 4)  # noqa: E731
        if self.identified_at is None:
            return (
                "applicability unknown: [plant] does not say the K_ACFS(0) it was identified at "
                "(plant.identified_at_stiffness) and the file has no [design]"
            )
        where = (
            "plant.identified_at_stiffness" if self.source == "plant.identified_at_stiffness" else "the file's [design]"
        )
        if self.design_stiffness is None:
            return (
                f"applicability unknown: no design to compare with the K_ACFS(0) = {k(self.identified_at)} of {where}"
            )
        rel = self.relative_difference
        assert rel is not None  # both stiffnesses are known here
        return (
            f"{'applies' if self.applies else 'not applicable'}: this design's K_ACFS(0) = {k(self.design_stiffness)} "
            f"is {rel * 100:.2f} % from the {k(self.identified_at)} [plant] was identified at ({where}); "
            f"{'within' if self.applies else 'more than'} {self.within * 100:g} %"
        )

    def to_json(self) -> dict:
        """SI (N/rad), with the same figures in N/deg for readers."""
        per_deg = lambda x: None if x is None else float(x) * math.pi / 180  # noqa: E731
        return {
            "status": self.status,
            "identified_at_stiffness": self.identified_at,
            "design_stiffness": self.design_stiffness,
            "identified_at_stiffness_n_per_deg": per_deg(self.identified_at),
            "design_stiffness_n_per_deg": per_deg(self.design_stiffness),
            "relative_difference": self.relative_difference,
            "within": self.within,
            "source": self.source,
            "unit": "N/rad",
            "reason": self.describe(),
        }


def applicability(problem: Problem, design=None) -> Applicability | None:
    """Whether the problem's identified [plant] applies to ``design`` (None without a [plant]).

    The plant was identified at ``plant.identified_at_stiffness``, else at the K_ACFS(0) of the file's
    own [design] (``problem.design``, whatever design is verified); it applies within
    :data:`APPLICABLE_WITHIN` of the design's K_ACFS(0). Either unknown: "unknown"."""
    plant = problem.plant
    if plant is None:
        return None
    identified = plant.identified_at_stiffness
    source: str | None = "plant.identified_at_stiffness"
    if identified is None and problem.design is not None:
        identified, source = mechanism.stiffness_at_zero(problem.design), "[design]"
    if identified is None:
        source = None
    k = None if design is None else mechanism.stiffness_at_zero(design)
    if identified is None or k is None:
        status = "unknown"
    else:
        status = "applicable" if abs(k - identified) <= APPLICABLE_WITHIN * identified else "not applicable"
    return Applicability(status, None if identified is None else float(identified), k, source)


def loop_checks(name: str, bw: BandwidthResult, ver) -> tuple:
    """The requirements of one loop as Checks (SI: Hz, dB, rad, s, 1/s)."""
    where = f"{name} loop"
    slowest = bw.slowest_pole
    worst = slowest.real if slowest is not None else -math.inf
    unstable = [p for p in bw.poles if p.real >= 0]
    note = (
        ""
        if bw.stable
        else "unstable: closed-loop poles with non-negative real part: "
        + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in unstable)
    )
    out = [Check("stable", float(worst), 0.0, "<=", "1/s", "closed-loop poles of L / (1 + L)", note, where=where)]
    if ver.bandwidth_min is not None:
        crossover, note = bw.crossover_hz, ""
        if crossover is None and bw.loop is not None and abs(complex(bw.loop(1e-6j))) < 1:
            crossover, note = 0.0, "|L| < 1 at every frequency: the loop has no gain crossover"
        out.append(
            Check(
                "bandwidth",
                crossover,
                ver.bandwidth_min,
                ">=",
                "Hz",
                "Fig. 21: gain crossover of L",
                note,
                where=where,
                key="verification.bandwidth_min",
            )
        )
    if ver.gain_margin_min is not None:
        out.append(
            Check(
                "gain_margin",
                bw.gain_margin_db,
                ver.gain_margin_min,
                ">=",
                "dB",
                "Fig. 21",
                where=where,
                key="verification.gain_margin_min",
            )
        )
    if ver.phase_margin_min is not None:
        pm = None if bw.phase_margin_deg is None else math.radians(bw.phase_margin_deg)
        out.append(
            Check(
                "phase_margin",
                pm,
                ver.phase_margin_min,
                ">=",
                "rad",
                "Fig. 21",
                where=where,
                key="verification.phase_margin_min",
            )
        )
    if ver.settling_time_max is not None:
        p = bw.slowest_pole
        note = "" if p is None else f"slowest closed-loop pole {p.real:.4g}{p.imag:+.4g}j 1/s"
        out.append(
            Check(
                "settling_time",
                bw.settling_time,
                ver.settling_time_max,
                "<=",
                "s",
                "4 / |Re p| of the slowest closed-loop pole",
                note,
                where=where,
                key="verification.settling_time_max",
            )
        )
    return tuple(out)


@dataclass(frozen=True)
class LoopVerdict:
    """One loop: its margins, its checks, and whether it decides the verdict (and why).

    ``passed`` is the loop's own checks, whether it decides or not."""

    name: str
    bandwidth: BandwidthResult
    checks: tuple
    decides: bool = True
    why: str = ""

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_json(self, simulation=None) -> dict:
        return {
            "bandwidth": self.bandwidth.to_json(),
            "simulation": simulation,
            "requirements": [c.to_json() for c in self.checks],
            "passed": self.passed,
            "decides": self.decides,
            "why": self.why,
        }


#: The loops in the order they are reported; "identified" leads.
LOOP_NAMES = ("identified", "model")


@dataclass(frozen=True)
class LoopJudgement:
    """Every loop of a design, which of them decide, and the verdict of the loops.

    ``checks`` are the deciding loops' requirements, plus ``identified_plant_applies`` (failing) when no
    loop can decide: a [plant] that does not apply and no [dynamics] for the model loop."""

    loops: dict
    applicability: Applicability | None
    extra: tuple = ()

    @property
    def deciding(self) -> tuple:
        """The names of the loops that decide, in :data:`LOOP_NAMES` order."""
        return tuple(n for n in LOOP_NAMES if n in self.loops and self.loops[n].decides)

    @property
    def checks(self) -> tuple:
        return tuple(c for n in self.deciding for c in self.loops[n].checks) + self.extra

    @property
    def informative(self) -> tuple:
        """The checks of the loops that do not decide (reported, not counted)."""
        return tuple(
            c for n in LOOP_NAMES if n in self.loops and not self.loops[n].decides for c in self.loops[n].checks
        )

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def decision(self) -> str:
        """One line: which loops decide, and why."""
        names = self.deciding
        if not names:
            return "no loop decides: the identified loop does not apply to this design and there is no model loop"
        which = " and ".join(names) + (" loops" if len(names) > 1 else " loop")
        ident, app = self.loops.get("identified"), self.applicability
        if ident is None or app is None:
            return f"decided on the {which}"
        if ident.decides:
            return f"decided on the {which}" + (
                "" if app.applies else " (the identified loop's applicability is unknown)"
            )
        return f"decided on the {which}; the identified loop is not counted: " + (
            "its applicability is unknown" if app.status == "unknown" else "not applicable to this design"
        )


def judge_loops(problem: Problem, design=None, controller: ControllerSpec | None = None) -> LoopJudgement:
    """Every loop of ``design`` (:func:`loops`) against ``[verification]`` (:func:`loop_checks`), with the
    rule of which decide: the model loop always; the identified loop when :func:`applicability` says
    it applies, or when its applicability is unknown and there is no model loop to decide instead."""
    found = loops(problem, design, controller)
    ver = problem.verification
    app = applicability(problem, design) if "identified" in found else None
    out: dict[str, LoopVerdict] = {}
    extra: tuple = ()
    for name, bw in found.items():
        decides, why = True, "the model's G1 with this design's K_t"
        if name == "identified":
            assert app is not None  # an identified loop has a [plant]
            why = app.describe()
            if app.status == "not applicable":
                decides = False
            elif app.status == "unknown":
                decides = "model" not in found
                why += "; " + ("the only loop, so it decides" if decides else "the model loop decides")
        out[name] = LoopVerdict(name, bw, loop_checks(name, bw, ver), decides, why)
    if out and not any(v.decides for v in out.values()):
        assert app is not None and app.relative_difference is not None  # only a known, non-applicable [plant]
        extra = (
            Check(
                "identified_plant_applies",
                app.relative_difference,
                app.within,
                "<=",
                "1",
                "[plant] identified_at_stiffness",
                app.describe() + "; no model loop to decide on: give [dynamics], or identify the plant on this design",
                where="identified loop",
                key="plant.identified_at_stiffness",
            ),
        )
    return LoopJudgement(out, app, extra)
