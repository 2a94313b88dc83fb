"""The bandwidth check (paper section 5.3, Fig. 21): open loop L(s) = C(s) Gc(s) G(s), its margins.

The numerics are python-control's (``stability_margins``, ``bandwidth``, ``feedback``, ``poles``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from synth.dynamics.controller import controller_tf
from synth.errors import ProblemError
from synth.frequency.transfer import g1
from synth.problem.types import ControllerSpec, Problem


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


def analyse(loop: ct.TransferFunction, plant: str = "model", plant_tf=None) -> BandwidthResult:
    """Margins, crossovers, closed-loop bandwidth and stability of an open loop L(s)."""
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(loop)
    cl = ct.feedback(loop, 1)
    poles = tuple(complex(p) for p in ct.poles(cl))
    stable = bool(all(p.real < 0 for p in poles))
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
    return (spec.P + spec.D * spec.N) * spec.correction_zero_time / spec.correction_pole_time
