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
    loop: object = field(default=None, repr=False, compare=False)
    plant_tf: object = field(default=None, repr=False, compare=False)

    def to_json(self) -> dict:
        return {"crossover_hz": self.crossover_hz, "gain_margin_db": self.gain_margin_db,
                "phase_margin_deg": self.phase_margin_deg, "gain_crossover_hz": self.gain_crossover_hz,
                "phase_crossover_hz": self.phase_crossover_hz,
                "closed_loop_bandwidth_hz": self.closed_loop_bandwidth_hz, "stable": self.stable,
                "plant": self.plant, "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.poles]}


def plant_tf(problem: Problem, design=None) -> tuple[ct.TransferFunction, str]:
    """The plant for the bandwidth check: the identified [plant] if given, else G1 of the model."""
    if problem.plant is not None:
        return ct.tf(list(problem.plant.numerator), list(problem.plant.denominator)), "identified"
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[plant]", "an identified [plant] or a [dynamics] section for G1",
                           "neither")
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
    return BandwidthResult(to_hz(wgc), _finite(gm_db), _finite(pm), to_hz(wgc), to_hz(wpc), _finite(bw), stable, plant,
                           poles, loop, plant_tf)


def bandwidth_check(problem: Problem, design=None, controller: ControllerSpec | None = None) -> BandwidthResult:
    """The loop of a problem: its controller (or ``controller``) around its plant."""
    g, kind = plant_tf(problem, design)
    c = controller_tf(controller or problem.controller)
    return analyse(c * g, kind, g)


def controller_hf_gain(spec: ControllerSpec) -> float:
    """|C(jw) Gc(jw)| as w -> inf: (P + D N) tau_z / tau_p, (rad/s)/N (what sensor noise sees)."""
    return (spec.P + spec.D * spec.N) * spec.correction_zero_time / spec.correction_pole_time
