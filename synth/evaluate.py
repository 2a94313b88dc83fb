"""Static analysis of one design: curves, metrics, checks and adjustment settings.

The second stage of the pipeline: ``evaluate(problem)`` gives an :class:`Evaluation` whose
``to_json()`` is the contract of ``synth evaluate --json`` and whose ``report()`` is the
terminal summary.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synth.model import lsm, torsion_bar
from synth.model.design import Design
from synth.problem.types import Problem
from synth.report import DESIGN_UNITS, fmt, table

#: Relative tolerance of the equality checks (required force, torsion-bar rate agreement).
EQUALITY_RTOL = 1e-2
#: Relative tolerance of inequality checks: a limit may be exceeded by this fraction of its size
#: (solver round-off; 1 ppm).
CHECK_RTOL = 1e-6
#: Default number of points of the dense grids.
DENSE_POINTS = 2001


@dataclass(frozen=True)
class Check:
    """One requirement check: ``value`` against ``limit`` (SI ``unit``), with its sense.

    ``sense`` is ``"<="``, ``">="`` or ``"=="`` (equality within ``rtol`` of the limit).
    """

    name: str
    value: float
    limit: float
    unit: str
    sense: str
    rtol: float = 0.0
    description: str = ""

    @property
    def margin(self) -> float:
        """Distance to the limit, positive when the check holds (SI)."""
        if self.sense == "<=":
            return self.limit - self.value
        if self.sense == ">=":
            return self.value - self.limit
        return self.rtol * abs(self.limit) - abs(self.value - self.limit)

    @property
    def ok(self) -> bool:
        return bool(self.margin >= -CHECK_RTOL * max(abs(self.limit), 1e-9))

    def to_json(self) -> dict:
        return {"name": self.name, "value": self.value, "limit": self.limit, "unit": self.unit, "ok": self.ok}


@dataclass(frozen=True)
class Evaluation:
    """The static analysis of one design (model.md sections 1-4).

    Attributes
    ----------
    problem : the problem it belongs to
    design : the design, SI
    metrics : dict of the JSON contract's metrics, SI
    checks : the requirement checks
    adjustment : settings of the adjustment mechanisms (section 2.3.2-2.3.3), SI
    curve : dense curves over the stroke (q, force, force_error, stiffness, spring_energy,
        torsion_energy, spring_force), SI
    """

    problem: Problem
    design: Design
    metrics: dict
    checks: tuple
    adjustment: dict
    curve: dict = field(repr=False)

    @property
    def passed(self) -> bool:
        """True when every check holds."""
        return all(c.ok for c in self.checks)

    @property
    def failed(self) -> list:
        return [c for c in self.checks if not c.ok]

    def to_json(self) -> dict:
        """The ``synth evaluate --json`` object (all SI; stiffness in N/rad, angles in rad)."""
        return {
            "problem": self.problem.name,
            "design": self.design.to_dict(),
            "metrics": {k: float(v) for k, v in self.metrics.items()},
            "checks": [c.to_json() for c in self.checks],
            "adjustment": {k: float(v) for k, v in self.adjustment.items()},
            "curve": {k: [float(x) for x in v] for k, v in self.curve.items()},
            "passed": self.passed,
        }

    def report(self) -> str:
        """A readable summary in engineering units (mm, deg, N, N/deg, N*m/deg, MPa, J)."""
        d = self.design.to_dict()
        lines = [f"synth evaluate: {self.problem.name}" + (f" ({self.problem.title})" if self.problem.title else ""),
                 "units: lengths mm, angles deg, forces N, stiffness N/deg, stress MPa, energy J", ""]
        rows = [[k, fmt(v, DESIGN_UNITS[k])] for k, v in d.items()]
        lines += ["Design", table(["parameter", "value"], rows), ""]
        m = self.metrics
        units = METRIC_UNITS
        lines += ["Metrics", table(["metric", "value"], [[k, fmt(v, units[k])] for k, v in m.items()]), ""]
        rows = [[c.name, fmt(c.value, c.unit), c.sense + " " + fmt(c.limit, c.unit), fmt(c.margin, c.unit),
                 "ok" if c.ok else "FAIL"] for c in self.checks]
        lines += ["Checks", table(["check", "value", "limit", "margin", "result"], rows), ""]
        lines += ["Adjustment", table(["setting", "value"],
                                      [[k, fmt(v, ADJUSTMENT_UNITS[k])] for k, v in self.adjustment.items()]), ""]
        verdict = "all checks pass" if self.passed else "FAILED: " + ", ".join(c.name for c in self.failed)
        lines.append(f"Result: {verdict}")
        return "\n".join(lines)


METRIC_UNITS = {
    "max_force_error": "N", "max_force_error_window": "N", "stiffness_at_zero": "N/rad",
    "min_stiffness_window": "N/rad", "spring_energy_at_zero": "J", "spring_energy_max": "J",
    "ideal_spring_energy": "J", "energy_ratio": "1", "max_shear_stress": "Pa",
    "torsion_bar_rate_from_geometry": "N*m/rad", "spring_force_min": "N", "spring_force_max": "N",
    "required_force": "N", "spring_preload": "N", "compression_ratio_max": "1",
}
ADJUSTMENT_UNITS = {"q_st_for_rated": "rad", "q_st_for_min": "rad", "q_st_for_design": "rad",
                    "l_st_zero_stiffness": "m", "l_st_for_min_stiffness": "m"}


def stroke_grid(problem: Problem, points: int = DENSE_POINTS) -> np.ndarray:
    """Dense angles over the stroke -q_H..q_H, rad."""
    return np.linspace(-problem.requirements.stroke, problem.requirements.stroke, points)


def window_grid(problem: Problem, points: int = DENSE_POINTS) -> np.ndarray:
    """Dense angles over the control window, rad."""
    w = problem.requirements.control_window
    return np.linspace(-w, w, points)


def installed_length_for_stiffness(design: Design, q, target) -> float:
    """Least l_st with K_ACFS(q) >= target at every angle of ``q`` (exact: K is affine in l_st), m."""
    h = 1e-3
    k_a = lsm.stiffness(design, np.asarray(q, float))
    k_b = lsm.stiffness(design.replace(l_st=design.l_st + h), np.asarray(q, float))
    slope = (k_b - k_a) / h
    return float(np.max(design.l_st + (target - k_a) / slope))


def evaluate(problem: Problem, design: Design | None = None, points: int = DENSE_POINTS) -> Evaluation:
    """Analyse a design against its problem's requirements.

    Parameters
    ----------
    problem : Problem
        The problem (its ``design`` is used unless ``design`` is given).
    design : Design, optional
        The design to analyse, SI.
    points : int
        Points of the dense grids over the stroke and the control window (>= 2001 by default).

    Returns
    -------
    Evaluation
    """
    design = design if design is not None else problem.design
    if design is None:
        raise ValueError(f"{problem.path}: no [design] to evaluate")
    req, env, bar, spr = problem.requirements, problem.envelope, problem.torsion_bar, problem.springs
    q = stroke_grid(problem, points)
    c = lsm.curves(design, q)
    cw = lsm.curves(design, window_grid(problem, points))
    c0 = lsm.curves(design, np.array([0.0]))
    f_spr = np.minimum(c["spring_force_plus"], c["spring_force_minus"])
    f_spr_hi = np.maximum(c["spring_force_plus"], c["spring_force_minus"])
    q_h = req.stroke
    design_torque = req.design_force * env.reel_radius
    tau = torsion_bar.shear_stress(torsion_bar.peak_torque(design_torque, design.T_prime, q_h), design.d)
    ideal = 0.5 * design.T_prime * q_h**2
    rate_geom = torsion_bar.rate_from_geometry(bar.shear_modulus, design.d, design.L_tor)
    metrics = {
        "max_force_error": float(np.max(np.abs(c["force_error"]))),
        "max_force_error_window": float(np.max(np.abs(cw["force_error"]))),
        "stiffness_at_zero": float(c0["stiffness"][0]),
        "min_stiffness_window": float(np.min(cw["stiffness"])),
        "spring_energy_at_zero": float(c0["spring_energy"][0]),
        "spring_energy_max": float(np.max(c["spring_energy"])),
        "ideal_spring_energy": ideal,
        "energy_ratio": float(c0["spring_energy"][0]) / ideal,
        "max_shear_stress": tau,
        "torsion_bar_rate_from_geometry": rate_geom,
        "spring_force_min": float(np.min(f_spr)),
        "spring_force_max": float(np.max(f_spr_hi)),
        "required_force": float(lsm.required_force(design)),
        "spring_preload": design.k * (design.l0 - design.l_st),
        "compression_ratio_max": float(np.max(f_spr_hi)) / design.k / design.l0,
    }
    lo, hi = spr.load_window
    checks = [
        Check("required_force", metrics["required_force"], req.rated_force, "N", "==", 1e-3,
              "F_st = T' q_st / R equals the rated force (Eq. 27)"),
        Check("stability", metrics["min_stiffness_window"], req.min_stiffness, "N/rad", ">=", 0,
              "K_ACFS >= min_stiffness over the control window (Eq. 30-32)"),
        Check("shear_stress", tau, bar.allowable_shear_stress, "Pa", "<=", 0,
              "16 (Q_C + T' q_H) / (pi d^3) <= tau_P (Eq. 33)"),
        Check("torsion_bar_length", design.L_tor, env.torsion_bar_length_max, "m", "<=", 0, "Eq. 35"),
        Check("no_torque_reversal", design.T_prime,
              torsion_bar.no_reversal_rate_limit(req.min_force, env.reel_radius, q_h), "N*m/rad", "<=", 0,
              "T' <= F_min R / q_H (Eq. 36 generalised)"),
    ]
    if {"T_prime", "d", "L_tor"} <= set(problem.design_given) or design is not problem.design:
        checks.append(Check("torsion_bar_rate", design.T_prime, rate_geom, "N*m/rad", "==", EQUALITY_RTOL,
                            "T' = G pi d^4 / (32 L_tor) (Eq. 34)"))
    checks += [
        Check("spring_load_min", metrics["spring_force_min"], lo * spr.max_load, "N", ">=", 0,
              f"spring load >= {lo:g} F_max over the stroke"),
        Check("spring_load_max", metrics["spring_force_max"], hi * spr.max_load, "N", "<=", 0,
              f"spring load <= {hi:g} F_max over the stroke"),
        Check("spring_compression", metrics["compression_ratio_max"], spr.max_compression, "1", "<=", 0,
              "largest compression over the stroke / free length"),
        Check("e_max", design.e, env.e_max, "m", "<=", 0, "outer hinge radius"),
        Check("r_min", design.r, env.r_min, "m", ">=", 0, "inner hinge radius"),
        Check("hinge_gap", design.e - design.r, env.hinge_gap_min, "m", ">=", 0, "e - r"),
    ]
    if req.max_force_error is not None:
        checks.append(Check("max_force_error", metrics["max_force_error"], req.max_force_error, "N", "<=", 0,
                            "|F - F_st| over the stroke"))
    if req.max_force_error_window is not None:
        checks.append(Check("max_force_error_window", metrics["max_force_error_window"],
                            req.max_force_error_window, "N", "<=", 0, "|F - F_st| over the control window"))
    R, T = env.reel_radius, design.T_prime
    adjustment = {
        "q_st_for_rated": req.rated_force * R / T,
        "q_st_for_min": req.min_force * R / T,
        "q_st_for_design": req.design_force * R / T,
        "l_st_zero_stiffness": installed_length_for_stiffness(design, np.array([0.0]), 0.0),
        "l_st_for_min_stiffness": installed_length_for_stiffness(design, window_grid(problem, points),
                                                                 req.min_stiffness),
    }
    curve = {"q": q, "force": c["force"], "force_error": c["force_error"], "stiffness": c["stiffness"],
             "spring_energy": c["spring_energy"], "torsion_energy": c["torsion_energy"], "spring_force": f_spr}
    return Evaluation(problem, design, metrics, tuple(checks), adjustment, curve)


def fit_force_polynomial(design: Design, half_width: float, degree: int = 3, points: int = DENSE_POINTS):
    """Least-squares polynomial of F_LSM over +-half_width, q in degrees, F in N (as Eq. 41).

    Returns coefficients highest power first (numpy.polyfit order).
    """
    q = np.linspace(-half_width, half_width, points)
    return np.polyfit(np.degrees(q), lsm.curves(design, q)["force"], degree)

