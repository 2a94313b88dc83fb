"""The paper's experiments (section 6, Fig. 23-28) on the simulated ACFS, beside the paper's numbers.

Each experiment is run as the paper describes it and compared with what the paper's text states:

- static test (Fig. 23): sling end fixed, controller off, the input rotated slowly across the working
  area (the control window); the largest |F - F_ref| there against "500 +- 3 N";
- steady state (Fig. 24): sling end fixed, closed loop, the file's fixed_end scenario with its sensor
  noise and quantisation; the mean |F - F_ref| after the transient against "0.5 N";
- sinusoidal grid (Fig. 27): the file's excitation_grid scenario; the worst error at 1 Hz against
  "< 10 N", at 2 Hz and 17.3 mm/s against "20 N", at 5 Hz against "< 20 N", and where the worst cell is
  against "2 Hz and 17 mm/s";
- phase lag (Fig. 28, the sign of :meth:`synth.dynamics.simulate.Simulator.cell`): the frequency where
  the smallest amplitude's lag passes 180 deg, against "beyond about 3 Hz";
- payload mode: the file's payload scenario (a walking payload at 1 Hz) against "a force error less
  than 10 N at 1 Hz" (section 6.3, said of walking simulation).

A value row is "within" when simulated / paper lies in [1/1.5, 1.5]; a bound row ("<") when the
simulated value is below the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from synth.dynamics.plant import N_INPUTS
from synth.dynamics.posterior import percentile_band, posterior
from synth.dynamics.scenarios import check_budget
from synth.dynamics.simulate import Simulator, run_samples
from synth.errors import ProblemError
from synth.model import mechanism
from synth.problem.types import Problem
from synth.report import table

#: Factor within which a simulated value counts as reproducing the paper's.
FACTOR = 1.5


@dataclass(frozen=True)
class Row:
    """One experiment: the paper's statement and value beside the simulated one.

    ``relation``: "=" (a value), "<" (an upper bound) or ">" (a lower bound). ``fitted``: the
    calibration used this number, so agreement here is by construction, not a prediction.
    """

    key: str
    experiment: str
    paper: str
    relation: str
    paper_value: float
    simulated: float | None
    unit: str
    note: str = ""
    fitted: bool = False
    band: tuple | None = None  # (low, high) over the [uncertainty] samples, the file's percentiles

    @property
    def shortfall(self) -> float | None:
        """How far the prediction falls short of a lower bound ("> x"): x - simulated at the band's upper end
        (None: not a lower bound, or met)."""
        if self.relation != ">" or self.simulated is None:
            return None
        top = self.simulated if self.band is None or self.band[1] is None else max(self.simulated, self.band[1])
        return max(self.paper_value - top, 0.0) or None

    @property
    def ratio(self) -> float | None:
        return None if self.simulated is None else self.simulated / self.paper_value

    @property
    def within(self) -> bool:
        if self.simulated is None:
            return False
        if self.relation == "<":
            return self.simulated < self.paper_value
        if self.relation == ">":
            return self.simulated > self.paper_value
        return 1 / FACTOR <= self.simulated / self.paper_value <= FACTOR  # the ratio

    def to_json(self) -> dict:
        return {
            "key": self.key,
            "experiment": self.experiment,
            "paper": self.paper,
            "fitted": self.fitted,
            "relation": self.relation,
            "paper_value": self.paper_value,
            "simulated": self.simulated,
            "unit": self.unit,
            "ratio": self.ratio,
            "within": self.within,
            "note": self.note,
            "band": None if self.band is None else list(self.band),
            "shortfall": self.shortfall,
        }


@dataclass(frozen=True)
class Experiments:
    """The paper-vs-simulation table, and the raw results behind it."""

    problem: Problem
    rows: tuple
    static: dict
    grid: tuple
    results: dict

    def to_json(self) -> dict:
        return {
            "problem": self.problem.name,
            "rows": [r.to_json() for r in self.rows],
            "static": self.static,
            "grid": list(self.grid),
        }

    def table(self) -> str:

        def show(v):
            return "-" if v is None else f"{v:.3g}"

        def band(r):
            if r.band is None:
                return "-"
            if all(v is not None and math.isinf(v) for v in r.band):
                return "none reaches it"
            return f"{show(r.band[0])}-{show(r.band[1])}"

        rows = [
            [
                r.experiment,
                r.paper,
                f"{show(r.simulated)} {r.unit}",
                band(r),
                show(r.ratio),
                "yes" if r.within else "NO",
                "fitted" if r.fitted else "predicted",
                r.note + ("" if r.shortfall is None else f" ({r.shortfall:.3g} {r.unit})"),
            ]
            for r in self.rows
        ]
        return table(
            [
                "experiment",
                "paper",
                "simulated",
                "5-95 % band",
                "sim / paper",
                f"within {FACTOR:g}x",
                "calibration",
                "note",
            ],
            rows,
        )


def static_test(problem: Problem, design, speed: float = math.radians(1.0), window: float | None = None) -> dict:
    """Fig. 23: sling end fixed, controller off, the input swung slowly across the working area,
    q = window sin(2 pi f t) with the peak speed ``speed`` (rad/s), one period; returns q (rad),
    force (N) and the largest |F - F_ref| with |q| <= window.

    The paper turns the input with the motor; the drive's own dynamics do not matter at such speeds,
    so the input is driven as a speed source (the ideal drive, unit gain) and the sling force shows the
    LSM's curve with its internal damping and friction: F = [T_LSM(q) + mu2 q' + f_rel] / R.
    """
    if problem.dynamics is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section to simulate", "nothing")
    dyn = replace(
        problem.dynamics,
        sensor_noise=0.0,
        sensor_resolution=0.0,
        speed_loop_gain=None,
        motor_gain=1.0,
        torque_limit=1e7,
        coupling_stiffness=None,  # the input rotated slowly: a compliant element carries the torque unchanged
        coupling_damping=0.0,
        coupling_inertia=None,
    )  # no limit that matters
    window = problem.requirements.control_window if window is None else window
    sim = Simulator(problem.replace(dynamics=dyn), design)
    plant = sim.plant("prescribed", True)
    f_ref = problem.requirements.rated_force
    q_st = mechanism.pretwist_for_force(design, f_ref)
    params = sim.parameters(q_st, enabled=False)
    T = dyn.servo_period
    w = speed / window
    t = np.arange(int(round(2 * math.pi / w / T)) + 1) * T
    u = np.zeros((N_INPUTS, len(t)))
    u[6] = f_ref
    u[8] = speed * np.cos(w * t)  # a smooth swing: no corner to ring the drive's filter
    out = plant.simulate(plant.initial_state(params, 0.0, f_ref=f_ref), u, params)
    q, force = out["q"], out["force"]
    inside = np.abs(q) <= window * (1 + 1e-3)
    return {
        "t": t,
        "q": q,
        "force": force,
        "window": window,
        "speed": speed,
        "max_error": float(np.max(np.abs(force[inside] - f_ref))) if inside.any() else None,
    }


def _lag_crossing(cells, amplitude) -> float | None:
    """The first frequency where the lag at ``amplitude`` passes 180 deg (linear interpolation), Hz."""
    row = sorted((c for c in cells if c["amplitude"] == amplitude), key=lambda c: c["frequency_hz"])
    for a, b in zip(row, row[1:]):
        if a["phase_lag_deg"] < 180 <= b["phase_lag_deg"]:
            return float(
                np.interp(180, [a["phase_lag_deg"], b["phase_lag_deg"]], [a["frequency_hz"], b["frequency_hz"]])
            )
    return None


def fitted_keys(measurements) -> tuple:
    """The rows a calibration to these measured errors (synth.frequency.calibrate.Measurement) used."""
    keys = []
    for m in measurements:
        if m.static:
            keys.append("steady_state")
        elif m.relation == "=":
            keys.append(f"sine_{m.frequency:g}hz")
    return tuple(keys)


#: How a missing value reads in a band, by the row's relation (an upper bound: adverse is high).
_SENSE = {"<": "<=", "=": "<=", ">": ">="}


def _rows(static, fixed, grid_r, payload, payload_scenario, series: bool = True) -> list:
    """The table's rows from the results of the static test, the fixed end, the grid and the payload
    (``series``: the results carry their time series)."""
    cells = grid_r.grid
    amps = sorted({c["amplitude"] for c in cells})
    freqs = sorted({c["frequency_hz"] for c in cells})

    def worst(f):
        vals = [c["force_error_max"] for c in cells if abs(c["frequency_hz"] - f) < 1e-9]
        return max(vals) if vals else None

    def cell(f, a):
        return next((c for c in cells if abs(c["frequency_hz"] - f) < 1e-9 and abs(c["amplitude"] - a) < 1e-9), None)

    top = max(cells, key=lambda c: c["force_error_max"])
    big = cell(2.0, max(amps))
    m = fixed.metrics
    payload_sc = payload_scenario
    rows = [
        Row(
            "static",
            "static test, end fixed, open loop (Fig. 23)",
            "500 +- 3 N in the working area",
            "=",
            3.0,
            static["max_error"],
            "N",
            f"largest |F - F_ref| for |q| <= {math.degrees(static['window']):.3g} deg at "
            f"{math.degrees(static['speed']):.3g} deg/s",
        ),
        Row(
            "steady_state",
            "steady state, end fixed, closed loop (Fig. 24)",
            "0.5 N",
            "=",
            0.5,
            m["steady_state_error"],
            "N",
            "mean |F - F_ref| over the last 20 %"
            + (
                f"; ripple (peak-to-peak) {np.ptp(fixed.series['force'][fixed.t >= fixed.t[-1] * 0.8]):.3g} N"
                if series
                else ""
            ),
        ),
        Row("sine_1hz_bound", "sine, 1 Hz, worst amplitude (Fig. 27)", "< 10 N at 1 Hz", "<", 10.0, worst(1.0), "N"),
        Row(
            "sine_2hz",
            f"sine, 2 Hz, {max(amps) * 1e3:.3g} mm/s (Fig. 27)",
            "20 N at 2 Hz and 17 mm/s",
            "=",
            20.0,
            None if big is None else big["force_error_max"],
            "N",
            "" if big is None or big["within_limits"] else "the drive reaches its torque limit",
        ),
        Row("sine_5hz_bound", "sine, 5 Hz, worst amplitude (Fig. 27)", "< 20 N at 5 Hz", "<", 20.0, worst(5.0), "N"),
        Row(
            "worst_cell",
            "sine, frequency of the worst cell (Fig. 27)",
            "2 Hz (at 17 mm/s)",
            "=",
            2.0,
            top["frequency_hz"],
            "Hz",
            f"worst {top['force_error_max']:.3g} N at {top['amplitude'] * 1e3:.3g} mm/s",
        ),
        Row(
            "phase_lag",
            f"phase lag passes 180 deg, {min(amps) * 1e3:.3g} mm/s (Fig. 28)",
            "beyond about 3 Hz",
            "=",
            3.0,
            _lag_crossing(cells, min(amps)),
            "Hz",
            "lag at the highest frequency "
            + ", ".join(
                f"{c['phase_lag_deg']:.0f} deg"
                for c in cells
                if c["frequency_hz"] == max(freqs) and c["amplitude"] == min(amps)
            ),
        ),
        *[
            Row(
                f"phase_lag_{f:g}hz",
                f"phase lag at {f:g} Hz, {min(amps) * 1e3:.3g} mm/s (Fig. 28)",
                "beyond 180 deg after about 3 Hz",
                ">",
                180.0,
                None if cell(f, min(amps)) is None else cell(f, min(amps))["phase_lag_deg"],
                "deg",
                "shortfall: 180 deg less the band's upper end",
            )
            for f in (3.0, 5.0)
        ],
        Row(
            "payload",
            "payload mode: walking payload, 1 Hz",
            "< 10 N at 1 Hz (walking, section 6.3)",
            "<",
            10.0,
            payload.metrics["max_force_error"],
            "N",
            f"{payload_sc.mass:g} kg at {payload_sc.gravity_target:.3g} m/s^2, push "
            f"{payload_sc.external_force:g} N; gravity error {payload.metrics['gravity_error_max']:.3g} m/s^2",
        ),
    ]
    return rows


def reproduce(problem: Problem, design=None, controller=None, fitted=(), bands: bool = True) -> Experiments:
    """Run the paper's experiments on a problem (its fixed_end, excitation_grid and payload scenarios).

    ``fitted``: keys of the rows whose paper value the calibration used (see :func:`fitted_keys`).
    ``bands``: with ``[uncertainty]``, each row (but the static test, the LSM's alone) gets the band of its
    value over the parameter samples, run as one batch (:func:`synth.dynamics.simulate.run_samples`).
    """
    design = design if design is not None else problem.design
    if problem.dynamics is None or design is None:
        raise ProblemError(problem.path, "[dynamics]", "[dynamics] and a design to simulate", "not both")
    by_kind = {s.kind: s for s in reversed(problem.scenarios)}
    missing = [k for k in ("fixed_end", "excitation_grid", "payload") if k not in by_kind]
    if missing:
        raise ProblemError(
            problem.path,
            "[[scenarios]]",
            "fixed_end, excitation_grid and payload scenarios",
            f"none of kind {', '.join(missing)}",
        )
    check_budget(problem, [by_kind[k] for k in ("fixed_end", "excitation_grid", "payload")])
    sim = Simulator(problem, design, controller=controller)
    static = static_test(problem, design)
    fixed = sim.run(by_kind["fixed_end"])
    grid_r = sim.run(by_kind["excitation_grid"])
    payload = sim.run(by_kind["payload"])
    rows = _rows(static, fixed, grid_r, payload, by_kind["payload"])
    post = posterior(problem) if bands else None
    if post is not None:  # the same experiments on each parameter sample, one batch (the static test is the LSM's)
        scen = [by_kind[k] for k in ("fixed_end", "excitation_grid", "payload")]
        per_sample = run_samples(problem, design, scen, post.samples)
        values = [
            {r.key: r.simulated for r in _rows(static, f_, g_, p_, by_kind["payload"], series=False)}
            for f_, g_, p_ in per_sample
        ]
        pct = post.uncertainty.band
        rows = [
            r
            if r.key == "static"
            else replace(r, band=percentile_band([v[r.key] for v in values], pct, _SENSE.get(r.relation, "<=")))
            for r in rows
        ]
    rows = [replace(r, fitted=r.key in fitted) for r in rows]
    return Experiments(
        problem,
        tuple(rows),
        {k: v for k, v in static.items() if k in ("window", "speed", "max_error")},
        grid_r.grid,
        {"fixed_end": fixed, "excitation_grid": grid_r, "payload": payload, "static": static},
    )
