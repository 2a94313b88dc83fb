"""Controller tuning beyond the paper: the largest crossover at the required margins.

Maximises the gain-crossover frequency of L = C Gc G over P, D, N, tau_z, tau_p (log-scaled,
seeded differential evolution started from the file's controller) subject to the gain and phase
margins, closed-loop stability and a bound on the controller's high-frequency gain
(P + D N) tau_z / tau_p, which sets how much sensor noise reaches the speed command (default: that
of the file's controller). N stays below a quarter of the servo's Nyquist frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import differential_evolution

import control as ct

from synth.dynamics.controller import controller_polynomials, controller_tf
from synth.frequency.margins import BandwidthResult, analyse, controller_hf_gain, plant_tf
from synth.problem.types import ControllerSpec, Problem

_FIELDS = ("P", "D", "N", "correction_zero_time", "correction_pole_time")


@dataclass(frozen=True)
class Tuning:
    """The tuned controller and its loop, beside the file's."""

    controller: ControllerSpec
    result: BandwidthResult
    baseline: BandwidthResult
    gain_margin_min_db: float
    phase_margin_min_deg: float
    hf_gain_max: float
    evaluations: int

    def controller_section(self) -> dict:
        """The tuned controller as problem-file tables: ``{"controller": {...}}`` (written with tomli-w)."""
        c = self.controller
        table = {"P": c.P, "D": c.D, "N": f"{c.N!r} rad/s", "correction_zero_time": f"{c.correction_zero_time!r} s",
                 "correction_pole_time": f"{c.correction_pole_time!r} s"}
        return {"controller": table}

    def report(self) -> str:
        """The tuned loop beside the file's own controller and the requirements."""
        b, b0 = self.result, self.baseline
        c = self.controller

        def loop(x):
            return f"crossover {x.crossover_hz:.4g} Hz, GM {x.gain_margin_db:.4g} dB, PM {x.phase_margin_deg:.4g} deg"

        return (f"synth tune ({b.plant} plant)\n"
                f"tuned:             {loop(b)}\n"
                f"file's controller: {loop(b0)}\n"
                f"required: GM >= {self.gain_margin_min_db:.4g} dB, PM >= {self.phase_margin_min_deg:.4g} deg, "
                f"controller HF gain <= {self.hf_gain_max:.4g} (rad/s)/N\n"
                f"tuned controller: P = {c.P:.6g}, D = {c.D:.6g}, N = {c.N:.6g} rad/s, tau_z = "
                f"{c.correction_zero_time:.6g} s, tau_p = {c.correction_pole_time:.6g} s")

    def to_json(self) -> dict:
        c = self.controller
        return {"controller": {k: getattr(c, k) for k in _FIELDS}, "bandwidth": self.result.to_json(),
                "baseline": self.baseline.to_json(), "gain_margin_min_db": self.gain_margin_min_db,
                "phase_margin_min_deg": self.phase_margin_min_deg, "hf_gain_max": self.hf_gain_max,
                "hf_gain": controller_hf_gain(c), "evaluations": self.evaluations}


def tune(problem: Problem, design=None, seed: int = 0, maxiter: int = 60, progress=None) -> Tuning:
    """Tune the controller of a problem (margins from [verification], default 6 dB and 30 deg)."""
    g, kind = plant_tf(problem, design)
    ver = problem.verification
    gm_min = ver.gain_margin_min if ver and ver.gain_margin_min is not None else 6.0
    pm_min = math.degrees(ver.phase_margin_min) if ver and ver.phase_margin_min is not None else 30.0
    base = problem.controller
    hf_max = ver.controller_hf_gain_max if ver and ver.controller_hf_gain_max is not None else controller_hf_gain(base)
    period = problem.dynamics.servo_period if problem.dynamics else 1e-3
    n_max = 0.25 * math.pi / period
    bounds = [(math.log(1e-3), math.log(1e3)), (math.log(1e-6), math.log(1.0)), (math.log(10.0), math.log(n_max)),
              (math.log(1e-4), math.log(10.0)), (math.log(1e-3), math.log(100.0))]
    count = [0]

    def spec(x):
        return replace(base, **{k: float(math.exp(v)) for k, v in zip(_FIELDS, x)})

    g_num, g_den = (np.asarray(v, float).ravel() for v in (g.num[0][0], g.den[0][0]))

    def cost(x):
        count[0] += 1
        c = spec(x)
        c_num, c_den = controller_polynomials(c)
        num, den = np.convolve(c_num, g_num), np.convolve(c_den, g_den)
        char = np.polyadd(den, num)  # closed-loop characteristic polynomial
        if not np.all(np.roots(char).real < 0):
            return 1e3
        try:
            gm, pm, _, _, wgc, _ = ct.stability_margins(ct.tf(num, den))
        except (ValueError, np.linalg.LinAlgError):
            return 1e6
        if not np.isfinite(wgc) or wgc <= 0:
            return 1e3
        gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else 1e3
        pm = pm if np.isfinite(pm) else -180.0
        penalty = max(0.0, gm_min - gm_db) + max(0.0, pm_min - pm) + 100 * max(0.0, controller_hf_gain(c) / hf_max - 1)
        return -wgc / (2 * math.pi) + 10.0 * penalty

    x0 = np.clip([math.log(getattr(base, k)) for k in _FIELDS], [b[0] for b in bounds], [b[1] for b in bounds])
    res = differential_evolution(cost, bounds, x0=x0, seed=seed, maxiter=maxiter, popsize=12, tol=1e-8,
                                 polish=False, init="latinhypercube",
                                 callback=(lambda *a, **k: progress(1)) if progress else None)
    best = spec(res.x)
    result = analyse(controller_tf(best) * g, kind, g)
    baseline = analyse(controller_tf(base) * g, kind, g)
    if cost(res.x) > cost(x0):  # never return worse than the file's controller
        best, result = base, baseline
    return Tuning(best, result, baseline, gm_min, pm_min, hf_max, count[0])
