"""Calibration of ``[dynamics]`` to an identified plant or to swept-sine data (``synth calibrate``).

Stage 1, the frequency response. The model's G1 (reel held; :mod:`synth.frequency.transfer`) is
fitted to the target response H(j w) over a band by nonlinear least squares on log |G1/H| and
arg(G1/H) at every frequency, within physical bounds, in log-scaled parameters:

- servo drive (``speed_loop_gain`` given): Km, Tm, xi_m, k_v, J1, mu2, with
  G1 = k_v Gm (mu2 s + K_t) / (R (J1 s^2 + (k_v + mu1 + mu2) s + K_t)), the form of Eq. 60
  (four poles, one zero);
- ideal drive (the paper's Eq. 53): Km, Tm, xi_m, mu2.

K_t = R K_ACFS(0) comes from the design (the LSM model); R from the envelope. G1 holds only the
combinations k_v + mu1 + mu2 and Km k_v, so mu1 is kept from the file (the fitted k_v carries its
error); J2, mu3 and the Coulomb friction do not enter G1 (the reel is held) and are kept too.
The start comes from an unconstrained rational fit (:func:`synth.frequency.identify.fit`, one zero
and four or three poles) read as the model's poles and zero: the complex pair gives Tm and xi_m;
the real poles p_s, p_f give J1 = K_t / (p_s p_f) and k_v + mu1 + mu2 = J1 (p_s + p_f); the zero z
gives mu2 = K_t / z; the gain gives Km. Both drive models are fitted; the servo drive is kept unless
the ideal one fits as well (within 10 % of its cost).

A measured static error e at the fixed end (closed loop, Fig. 24) fixes what a swept sine from
0.1 Hz up cannot see, the DC gain: the servo drive holds the LSM torque (F_ref - e) R with the
command P e, so G1(0) = Km k_v / R = (F_ref - e) / (P e); Km then follows k_v and the rest is fitted
in the band as above (the ideal drive, with G1(0) infinite, is not tried).

Stage 2 (optional), measured sinusoidal force errors (Fig. 27): the linear fit says nothing about
what happens at large amplitude, so one more parameter is fitted by simulating the measured cells
(least squares on log(simulated / measured) over the "=" points; the "<=" points are bounds that may
not be exceeded): the drive's ``torque_limit``. A drive that saturates at large amplitude stops
following and the loop opens: the paper's "motor hysteresis" that sets in from 2 Hz at large
amplitude (section 6.2.2). (:func:`fit_errors` can fit the reel's Coulomb friction ``coulomb_output``
instead, the paper's "constant force ... opposite to the moving direction of the payload".) With a
few numbers, one parameter is what the data allow; everything else stays as the file gives it.

Uncertainty (:func:`estimate_uncertainty`): at stage 1's optimum, the covariance of the log parameters
sigma^2 (J^T J)^-1 (J the Jacobian of the residuals, sigma their RMS but at least DATA_ACCURACY), each
fitted value's standard error, the correlations, and whether the data identify it (relative standard
error below RELATIVE_SE_MAX, not at a bound, not correlated above TRADE_OFF with another fitted one, not in
a direction of J^T J with an eigenvalue below
EIGENVALUE_MIN of the largest). Plain least squares today; priors (a MAP fit) add rows to J.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from synth.dynamics.plant import fastest_rate
from synth.dynamics.scenarios import about, cell_seconds, run_steps
from synth.dynamics.simulate import Simulator, grid_workers
from synth.errors import ARGUMENT, ProblemError
from synth.frequency import physical
from synth.frequency.identify import check_response, check_spread, read_frequency_response
from synth.frequency.identify import fit as rational_fit
from synth.frequency.transfer import g1_coefficients, torsional_stiffness
from synth.io import read_text_file
from synth.model import lsm
from synth.model.design import Design
from synth.model.drive import INERTIA_PARTS
from synth.problem.loader import read_file
from synth.problem.schema import MAX_QUIET_SECONDS, MAX_SIMULATION_SECONDS, SECTIONS
from synth.problem.serialise import section_table
from synth.problem.types import Dynamics, Problem, Scenario
from synth.report import table
from synth.result import ResultMixin, json_result, pick_frame

#: Parameters fitted to the frequency response, per drive model.
FITTED = {
    "servo": ("motor_gain", "motor_time_constant", "motor_damping", "speed_loop_gain", "J1", "mu2"),
    "ideal": ("motor_gain", "motor_time_constant", "motor_damping", "mu2"),
}
#: Physical bounds of the fitted parameters (SI).
BOUNDS = {
    "motor_gain": (1e-4, 1e3),
    "motor_time_constant": (1e-4, 0.5),
    "motor_damping": (5e-3, 5.0),
    "speed_loop_gain": (1e-3, 1e5),
    "J1": (1e-5, 1e3),
    "mu2": (1e-6, 1e3),
}
#: SI unit of every [dynamics] value with one that a calibrated file writes (J1 whole: not Eq. 44's
#: parts, :data:`~synth.model.drive.INERTIA_PARTS`).
UNITS = {
    name: spec.si_unit()
    for name, spec in SECTIONS["dynamics"].items()
    if spec.units_kind is not None and name not in INERTIA_PARTS
}
#: The band fitted to an identified [plant] by default: the paper's swept sine, 0.1-15 Hz (section 5.2).
DEFAULT_BAND_HZ = (0.1, 15.0)
#: The band a calibration may fit, Hz: LOW at least BAND_HZ[0], HIGH at most BAND_HZ[1] and at least 2 LOW
#: (:func:`check_band`); data to calibrate to lie within it.
BAND_HZ = (0.01, 1000.0)
#: Least number of distinct frequencies of data to calibrate to (within the band; they must also span
#: an octave, see :func:`synth.frequency.identify.check_spread`).
MIN_FREQUENCIES = 8
RELATIONS = ("=", "<=")


@dataclass(frozen=True)
class Measurement:
    """A measured force error: max |F - F_ref| at a frequency (Hz) and velocity amplitude (m/s) of the
    sling end, or (frequency and amplitude 0) the static error at the fixed end.

    ``relation`` "=" (a value) or "<=" (an upper bound, as the paper's "< 10 N at 1 Hz").
    """

    frequency: float
    amplitude: float
    force_error: float
    relation: str = "="

    @property
    def static(self) -> bool:
        return self.frequency == 0


@dataclass(frozen=True)
class ErrorFit:
    """Stage 2: the one parameter fitted to measured sinusoidal errors, each measurement beside the simulation.

    Attributes
    ----------
    parameter : the [dynamics] key fitted ("coulomb_output" or "torque_limit")
    value, before : its fitted and its previous value, SI
    rows : (Measurement, simulated before, simulated after) per measurement
    candidates : value and cost of the fit, by parameter
    evaluations : values of the parameter simulated (each distinct cell at each value once at most)
    simulations : runs of a cell (those a value cannot change are reused)
    """

    parameter: str
    value: float
    before: float
    rows: tuple
    candidates: dict
    evaluations: int
    simulations: int = 0

    def to_json(self) -> dict:
        return {
            "parameter": self.parameter,
            "value": self.value,
            "before": self.before,
            "candidates": self.candidates,
            "evaluations": self.evaluations,
            "simulations": self.simulations,
            "measurements": [
                {
                    "frequency_hz": m.frequency,
                    "amplitude": m.amplitude,
                    "force_error": m.force_error,
                    "relation": m.relation,
                    "simulated_before": b,
                    "simulated": a,
                }
                for m, b, a in self.rows
            ],
        }


#: The data's assumed accuracy, the floor of sigma: 1 % in gain (log |G1/H|) and 0.01 rad (0.57 deg) in
#: phase. An identified [plant] is a rational function the model matches to 1e-13, so its residuals alone
#: would give every parameter a standard error of nothing; a swept sine is no better than about this.
DATA_ACCURACY = 0.01
#: A fitted parameter is identified when the standard error of its log (its relative standard error)
#: is below RELATIVE_SE_MAX, it is not at a bound, and no direction of J^T J whose eigenvalue is below
#: EIGENVALUE_MIN of the largest carries it (a component above WEAK_COMPONENT in that eigenvector).
RELATIVE_SE_MAX = 0.3
EIGENVALUE_MIN = 1e-8
WEAK_COMPONENT = 0.1
#: Pairs reported as trading off against each other: |r| above this.
CORRELATED = 0.9
#: Two fitted parameters correlated above this are not identified each on its own (the data fix a combination).
TRADE_OFF = 0.99
#: Central-difference step of the Jacobian, in the log parameters.
JACOBIAN_STEP = 1e-6


@dataclass(frozen=True)
class Uncertainty:
    """Standard errors, correlations and identifiability of the frequency-response fit (stage 1), by
    :func:`estimate_uncertainty`: the covariance sigma^2 (J^T J)^-1 of the log parameters, J the Jacobian
    of the weighted residuals (log |G1/H|, arg(G1/H) in rad, weight 1) at the optimum.

    Attributes
    ----------
    names : the parameters with a standard error (those fitted, and motor_gain when a static error
        holds G1(0): it follows k_v)
    values : their values, SI
    relative : standard error of the natural log of each (the relative standard error)
    correlations : {name: {name: r}}
    identified : name -> bool, by the rule of :data:`RELATIVE_SE_MAX` and :data:`EIGENVALUE_MIN`
    reasons : name -> why, in words
    sigma : the residual standard deviation used (at least :data:`DATA_ACCURACY`)
    sigma_residual : sqrt(sum r^2 / dof) of the fit itself
    residuals, dof : number of residuals, residuals - parameters
    eigenvalues : of J^T J, relative to the largest, ascending
    dc_gain_relative : relative standard error of G1(0) = Km k_v / R (servo drive, G1(0) fitted; else None)
    method : "least squares" (a MAP fit with priors adds the prior rows to J; the keys stay)
    """

    names: tuple
    values: dict
    relative: dict
    correlations: dict
    identified: dict
    reasons: dict
    sigma: float
    sigma_residual: float
    residuals: int
    dof: int
    eigenvalues: tuple
    dc_gain_relative: float | None = None
    method: str = "least squares"

    def standard_error(self, name: str) -> float:
        """The absolute standard error of ``name``, SI (its value times its relative standard error)."""
        return self.values[name] * self.relative[name]

    def trades_off_with(self, name: str) -> tuple | None:
        """(other parameter, r) of the largest |r| with ``name`` (None: no other)."""
        others = [(b, r) for b, r in self.correlations.get(name, {}).items() if b != name]
        return max(others, key=lambda br: abs(br[1])) if others else None

    def correlated_pairs(self) -> list:
        """[(a, b, r)] of the pairs with |r| above :data:`CORRELATED`, largest |r| first."""
        pairs = [
            (a, b, self.correlations[a][b])
            for i, a in enumerate(self.names)
            for b in self.names[i + 1 :]
            if abs(self.correlations[a][b]) > CORRELATED
        ]
        return sorted(pairs, key=lambda t: -abs(t[2]))

    def rule(self) -> str:
        """The rule that marks a parameter identified, in words."""
        return (
            f"fitted and its relative standard error (of its log, from sigma^2 (J^T J)^-1 of the residuals "
            f"log|G1/H| and arg(G1/H) at the optimum, sigma the residual RMS over {self.dof} degrees of freedom "
            f"and at least {DATA_ACCURACY:g}, the data's assumed accuracy) below {RELATIVE_SE_MAX:g}, not at a "
            f"bound, no eigenvalue of J^T J below {EIGENVALUE_MIN:g} of the largest in its direction, and no "
            f"correlation above {TRADE_OFF:g} with another fitted parameter; "
            "a value kept from the file, or fitted by simulating the measured errors, is not identified"
        )

    def to_json(self) -> dict:
        """The ``identifiability`` object of ``calibrate --json`` (the correlations are beside it)."""
        unidentified = {}
        for name in self.names:
            if not self.identified[name]:
                other = self.trades_off_with(name)
                unidentified[name] = {
                    "reason": self.reasons[name],
                    "trades_off_with": None if other is None else other[0],
                    "r": None if other is None else other[1],
                }
        return {
            "method": self.method,
            "rule": self.rule(),
            "relative_standard_error_max": RELATIVE_SE_MAX,
            "eigenvalue_min": EIGENVALUE_MIN,
            "data_accuracy": DATA_ACCURACY,
            "sigma": self.sigma,
            "sigma_residual": self.sigma_residual,
            "residuals": self.residuals,
            "degrees_of_freedom": self.dof,
            "eigenvalues": list(self.eigenvalues),
            "dc_gain_relative_standard_error": self.dc_gain_relative,
            "correlated": [{"parameters": [a, b], "r": r} for a, b, r in self.correlated_pairs()],
            "not_identified": unidentified,
        }


def estimate_uncertainty(fit: _ResponseFit) -> Uncertainty:
    """Standard errors, correlations and identifiability of a frequency-response fit at its optimum.

    J is the central-difference Jacobian of the residuals with respect to the log parameters; the
    covariance of the logs is sigma^2 (J^T J)^+ (pseudo-inverse, cut at :data:`EIGENVALUE_MIN` of the
    largest eigenvalue), sigma = max(sqrt(r.r / (m - n)), :data:`DATA_ACCURACY`). The standard error of a
    log is the relative standard error of the value (first order). A static error that holds G1(0)
    makes ln Km = ln(G1(0) R) - ln k_v: Km gets k_v's spread (G1(0) taken as exact).
    """
    names, x, residual = fit.names, np.asarray(fit.x, float), fit.residual
    r = np.asarray(residual(x), float)
    n, m = len(names), len(r)
    step = JACOBIAN_STEP
    jac = np.column_stack(
        [(np.asarray(residual(x + step * e)) - np.asarray(residual(x - step * e))) / (2 * step) for e in np.eye(n)]
    )
    dof = max(m - n, 1)
    sigma_res = float(math.sqrt(float(r @ r) / dof))
    sigma = max(sigma_res, DATA_ACCURACY)
    jtj = jac.T @ jac
    w, vecs = np.linalg.eigh(jtj)
    top = float(w.max()) if w.size and w.max() > 0 else 1.0
    rel_eig = w / top
    cov = sigma**2 * np.linalg.pinv(jtj, rcond=EIGENVALUE_MIN, hermitian=True)
    # the reported parameters as linear maps of the fitted logs (motor_gain follows k_v under a held G1(0))
    report = [n_ for n_ in FITTED[fit.drive] if n_ in names or (n_ == "motor_gain" and fit.dc_gain is not None)]
    rows = []
    for name in report:
        row = np.zeros(n)
        if name in names:
            row[names.index(name)] = 1.0
        else:
            row[names.index("speed_loop_gain")] = -1.0
        rows.append(row)
    a = np.array(rows)
    c = a @ cov @ a.T
    c = (c + c.T) / 2  # symmetric to the last bit
    se = np.sqrt(np.clip(np.diag(c), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.where(np.outer(se, se) > 0, c / np.outer(se, se), 0.0)
    corr = np.clip(corr, -1.0, 1.0)
    np.fill_diagonal(corr, 1.0)
    weak = rel_eig < EIGENVALUE_MIN
    values = {name: float(getattr(fit.dynamics, name)) for name in report}
    identified, reasons = {}, {}
    for i, name in enumerate(report):
        row = a[i]
        along = float(np.sum((row @ vecs[:, weak]) ** 2) / (row @ row)) if weak.any() else 0.0
        bound = [int(fit.active[k]) for k in np.flatnonzero(row) if fit.active[k] != 0]
        if bound:
            ok, why = False, f"at its {'lower' if bound[0] < 0 else 'upper'} bound (or a parameter it follows is)"
        elif along > WEAK_COMPONENT**2:
            smallest = float(rel_eig[weak].min())
            ok, why = False, f"in a near-singular direction of J^T J (eigenvalue {smallest:.2g} of the largest)"
        elif se[i] >= RELATIVE_SE_MAX:
            ok, why = False, f"relative standard error {se[i]:.3g} >= {RELATIVE_SE_MAX:g}"
        else:
            ok, why = True, f"relative standard error {se[i]:.3g} < {RELATIVE_SE_MAX:g}"
        partner = max(
            ((other, float(corr[i, j])) for j, other in enumerate(report) if j != i and other in names),
            key=lambda t: abs(t[1]),
            default=None,
        )
        if ok and name in names and partner is not None and abs(partner[1]) > TRADE_OFF:
            ok, why = (
                False,
                (
                    f"trades off with {partner[0]} (r = {partner[1]:+.4f}): the data fix their combination, not each "
                    f"(relative standard error {se[i]:.3g})"
                ),
            )
        if name not in names:
            why += " (follows speed_loop_gain: G1(0) held by the static error, taken as exact)"
        identified[name], reasons[name] = ok, why
    dc_rel = None
    if fit.drive == "servo" and fit.dc_gain is None:
        g = np.zeros(n)
        g[names.index("motor_gain")] = g[names.index("speed_loop_gain")] = 1.0
        dc_rel = float(math.sqrt(max(float(g @ cov @ g), 0.0)))
    return Uncertainty(
        names=tuple(report),
        values=values,
        relative={name: float(se[i]) for i, name in enumerate(report)},
        correlations={a_: {b: float(corr[i, j]) for j, b in enumerate(report)} for i, a_ in enumerate(report)},
        identified=identified,
        reasons=reasons,
        sigma=sigma,
        sigma_residual=sigma_res,
        residuals=m,
        dof=m - n,
        eigenvalues=tuple(float(v) for v in rel_eig),
        dc_gain_relative=dc_rel,
    )


@dataclass(frozen=True, repr=False)
class Calibration(ResultMixin):
    """A calibrated problem and how well its model matches the data.

    Attributes
    ----------
    problem : the input problem with ``dynamics`` replaced
    original : the input problem
    design : the design whose K_t was used
    drive : "servo" or "ideal"
    fitted : names of the [dynamics] values fitted to the frequency response
    data_source : what was fitted ("[plant] (...)" or the CSV path)
    band_hz : (low, high), the band fitted and where the errors are measured
    frequency_hz, target : the data fitted (Hz, complex N/(rad/s))
    max_gain_error : max | |G1| / |H| - 1 | over the band (relative)
    max_phase_error_deg : max |arg(G1 / H)| over the band, deg
    fit_error : relative RMS error sqrt(mean |G1 - H|^2 / |H|^2)
    errors_fit : stage 2 (or None)
    seconds : wall time
    alternatives : cost of each drive model's fit
    dc_gain : G1(0) held by a measured static error (None: free), N per rad/s
    static : that measurement
    uncertainty : standard errors, correlations and identifiability of the frequency-response fit
        (:func:`estimate_uncertainty`)

    Examples
    --------
    >>> import synth
    >>> cal = synth.calibrate("problems/liu2018_example.toml")  # doctest: +SKIP
    >>> cal.max_gain_error < 0.01  # doctest: +SKIP
    True
    """

    problem: Problem
    original: Problem
    design: Design
    drive: str
    fitted: tuple
    data_source: str
    band_hz: tuple
    frequency_hz: np.ndarray = field(repr=False)
    target: np.ndarray = field(repr=False)
    max_gain_error: float = 0.0
    max_phase_error_deg: float = 0.0
    fit_error: float = 0.0
    errors_fit: ErrorFit | None = None
    seconds: float = 0.0
    alternatives: dict = field(default_factory=dict)
    dc_gain: float | None = None
    static: Measurement | None = None
    uncertainty: Uncertainty | None = None
    map_fit: physical.MapFit | None = None
    structures: tuple = ()

    @property
    def accuracy(self) -> float:
        """The data's accuracy a MAP calibration weighed them by.

        Returns
        -------
        float
            ``[plant] accuracy`` for an identified [plant], :data:`DATA_ACCURACY` for data: relative in gain and
            in rad of phase.

        Examples
        --------
        >>> cal.accuracy  # doctest: +SKIP
        0.01
        """
        plant = self.original.plant
        return plant.accuracy if plant is not None and self.data_source.startswith("[plant]") else DATA_ACCURACY

    @property
    def dynamics(self) -> Dynamics:
        """The calibrated [dynamics] (of :attr:`problem`).

        Examples
        --------
        >>> cal.dynamics.J1  # doctest: +SKIP
        12.5
        """
        dyn = self.problem.dynamics
        assert dyn is not None  # calibrate() puts the fitted [dynamics] in
        return dyn

    def __repr__(self) -> str:
        low, high = self.band_hz
        return (
            f"<Calibration {self.problem.name}: calibrated ({self.drive} {'structure' if self.map_fit else 'drive'}); "
            f"G1 within {self.max_gain_error:.2%} "
            "in gain and "
            f"{self.max_phase_error_deg:.3g} deg over {low:g}-{high:g} Hz of {self.data_source}>"
        )

    def _summary(self) -> tuple:
        low, high = self.band_hz
        figures = [
            ("drive model", self.drive),
            ("band", f"{low:g}-{high:g} Hz of {self.data_source}"),
            ("max gain error", f"{self.max_gain_error:.2%}"),
            ("max phase error", f"{self.max_phase_error_deg:.3g} deg"),
            ("fit error (relative RMS)", f"{self.fit_error:.2%}"),
            ("fitted", ", ".join(self.fitted) or "-"),
            ("time", f"{self.seconds:.3g} s"),
        ]
        if self.errors_fit is not None:
            fr = self.errors_fit
            figures.append(
                ("fitted to the measured errors", f"{fr.parameter} = {fr.value:.4g} {UNITS.get(fr.parameter, '')}")
            )
        return f"Calibration {self.problem.name}", "calibrated", None, figures, []

    def to_pandas(self, what: str = "dynamics"):
        """The calibration as a table.

        Parameters
        ----------
        what : {"dynamics", "response"}
            ``"dynamics"``: the calibrated [dynamics] values (SI) with their standard error (SI, None: not
            estimated), whether the data identify them, and where each comes from;
            ``"response"``: the data fitted and the calibrated G1 at its frequencies (gain, phase in deg).

        Returns
        -------
        pandas.DataFrame
            The table.

        Raises
        ------
        ValueError
            For any other ``what``.

        Examples
        --------
        >>> cal.to_pandas().loc["J1", "value"]  # doctest: +SKIP
        12.5
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def dynamics():
            where = self.provenance()
            spread = {k: self.parameter_uncertainty(k) for k in where}
            return pd.DataFrame(
                {
                    "value": {k: getattr(self.dynamics, k) for k in where},
                    "standard_error": {k: u["standard_error"] for k, u in spread.items()},
                    "identified": {k: u["identified"] for k, u in spread.items()},
                    "source": where,
                }
            )

        def response():
            f = np.asarray(self.frequency_hz, float)
            h, model = np.asarray(self.target), self.response(f)
            return pd.DataFrame(
                {
                    "frequency_hz": f,
                    "data_gain": np.abs(h),
                    "data_phase_deg": np.degrees(np.unwrap(np.angle(h))),
                    "model_gain": np.abs(model),
                    "model_phase_deg": np.degrees(np.unwrap(np.angle(model))),
                }
            ).set_index("frequency_hz")

        return pick_frame(what, {"dynamics": dynamics, "response": response})

    def plot(self) -> dict:
        """The Bode plot of the calibrated model's G1 against the data.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``{"bode": figure}``, a figure of its own (not pyplot's).

        Examples
        --------
        >>> cal.plot()['bode']  # doctest: +SKIP
        <Figure size 700x650 with 2 Axes>
        """
        from synth.plots import bode_fit  # lazy: matplotlib (start-up time)

        return {
            "bode": bode_fit(
                self.frequency_hz, self.target, self, f"{self.problem.name}: calibrated G1 and {self.data_source}"
            )
        }

    def response(self, freq_hz) -> np.ndarray:
        """The calibrated model's G1 at ``freq_hz`` (complex, N per rad/s).

        Parameters
        ----------
        freq_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        numpy.ndarray
            Complex G1, N per rad/s of the speed command.

        Examples
        --------
        >>> abs(cal.response([1.0]))  # doctest: +SKIP
        array([...])
        """
        return physical.response(self.dynamics, torsional_stiffness(self.design), self.design.R, freq_hz)

    def provenance(self) -> dict:
        """Where each [dynamics] value comes from.

        Returns
        -------
        dict of str to str
            [dynamics] key -> its source in words.

        Examples
        --------
        >>> cal.provenance()["mu2"]  # doctest: +SKIP
        'fitted to [plant] ...'
        """
        low, high = self.band_hz
        out = {}
        mf = self.map_fit
        for f in dataclasses.fields(Dynamics):
            if f.name == "source" or f.name in INERTIA_PARTS:
                continue
            if mf is not None and f.name in mf.names:
                prior = mf.priors[f.name]
                where = prior.source or "no source given"
                out[f.name] = (
                    f"MAP fit to {self.data_source} over {low:g}-{high:g} Hz"
                    + (" and the static error" if self.static is not None else "")
                    + f" with its prior {prior.value:.4g} x/ {prior.spread:g} ({where})"
                    if f.name in mf.fitted
                    else f"at its prior {prior.value:.4g} x/ {prior.spread:g} ({where}): not identified by the data"
                )
            elif mf is not None and f.name in physical.BOUNDS:
                out[f.name] = f"not in the {mf.structure} structure " + (
                    "asked for (structure=)" if len(self.structures) == 1 else "the data prefer"
                )
            elif f.name == "motor_gain" and self.dc_gain is not None:
                assert self.static is not None  # dc_gain comes from the static measurement
                out[f.name] = (
                    f"set by the static error {self.static.force_error:g} N at the fixed end "
                    f"(G1(0) = {self.dc_gain:.4g} N per rad/s)"
                )
            elif f.name in self.fitted:
                out[f.name] = f"fitted to {self.data_source} over {low:g}-{high:g} Hz"
            elif self.errors_fit is not None and f.name == self.errors_fit.parameter:
                out[f.name] = "fitted to the measured sinusoidal force errors"
            elif f.name == "substeps" and (self.drive == "servo" or mf is not None):
                out[f.name] = "kept, raised if the fitted speed loop needs more"
            elif f.name == "speed_loop_gain" and self.drive == "ideal":
                out[f.name] = "none: the ideal speed source of Eq. 52-53 fits as well"
            else:
                out[f.name] = f"kept from {Path(self.original.path).name}" + (
                    " (not in G1 with the reel held)"
                    if f.name in ("J2", "mu3", "coulomb_input", "coulomb_output", "coulomb_relative")
                    else " (G1 holds only k_v + mu1 + mu2)"
                    if f.name == "mu1"
                    else ""
                )
        return out

    def source_text(self) -> str:
        """The ``source`` string of the calibrated [dynamics]: each value's provenance, grouped.

        Returns
        -------
        str
            ``"synth calibrate: ..."``.

        Examples
        --------
        >>> cal.source_text()[:16]  # doctest: +SKIP
        'synth calibrate:'
        """
        groups: dict = {}
        for name, where in self.provenance().items():
            groups.setdefault(where, []).append(name)
        return "synth calibrate: " + "; ".join(f"{', '.join(names)}: {where}" for where, names in groups.items())

    def dynamics_table(self) -> dict:
        """The calibrated [dynamics] as a TOML table (values with their SI units), J1 whole.

        Returns
        -------
        dict
            The table, ``source`` first.

        Examples
        --------
        >>> cal.dynamics_table()["source"][:16]  # doctest: +SKIP
        'synth calibrate:'
        """
        table = section_table(self.dynamics, "dynamics")
        for name in ("source", *INERTIA_PARTS):
            table.pop(name, None)
        return {"source": self.source_text(), **table}

    @json_result
    def to_json(self, problem_file=None) -> dict:
        """The ``synth calibrate --json`` object.

        Parameters
        ----------
        problem_file : str or path, optional
            The calibrated problem file written (None: none).

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null): errors, band, drive, parameters with unit and source, ...

        Examples
        --------
        >>> cal.to_json()["drive"]  # doctest: +SKIP
        'servo'
        """
        dyn = self.dynamics
        return {
            "problem_file": None if problem_file is None else str(problem_file),
            "max_gain_error": self.max_gain_error,
            "max_phase_error_deg": self.max_phase_error_deg,
            "band_hz": [float(self.band_hz[0]), float(self.band_hz[1])],
            "fit_error": self.fit_error,
            "drive": self.drive,
            "data": self.data_source,
            "seconds": self.seconds,
            "parameters": {
                name: {
                    "value": getattr(dyn, name),
                    "unit": UNITS.get(name, ""),
                    "source": where,
                    **self.parameter_uncertainty(name),
                }
                for name, where in self.provenance().items()
            },
            "alternatives": self.alternatives,
            "dc_gain": self.dc_gain,
            "errors_fit": None if self.errors_fit is None else self.errors_fit.to_json(),
            "correlations": (
                self.map_fit.correlations
                if self.map_fit is not None
                else {}
                if self.uncertainty is None
                else self.uncertainty.correlations
            ),
            "identifiability": self._identifiability(),
            "method": "MAP" if self.map_fit is not None else "least squares",
            "structure": None if self.map_fit is None else self.map_fit.structure,
            "structures": [m.to_json() for m in self.structures],
            "forced": [] if self.map_fit is None else list(self.map_fit.forced),
        }

    def parameter_uncertainty(self, name: str) -> dict:
        """What ``calibrate --json`` adds to ``parameters.<name>``: its standard error and whether it is identified.

        Parameters
        ----------
        name : str
            A [dynamics] key.

        Returns
        -------
        dict
            ``standard_error`` (SI, the value's unit; None: not estimated), ``relative_standard_error``
            (of its log), ``identified`` (True or False, by :meth:`Uncertainty.rule`) and
            ``uncertainty_from``: "fit" (the frequency-response fit's Jacobian), "errors" (fitted by
            simulating the measured errors: no standard error estimated) or "file" (not fitted); after a MAP
            calibration ([priors]) "posterior" (fitted: the Laplace posterior's spread) or "prior" (left at
            its prior: the prior's spread), with ``prior`` (value, spread, log_sd, source) and ``prior_z``.

        Examples
        --------
        >>> cal.parameter_uncertainty("J1")["identified"]  # doctest: +SKIP
        True
        """
        unc = self.uncertainty
        mf = self.map_fit
        if mf is not None and name in mf.names:
            value = mf.values[name]
            return {
                "standard_error": value * mf.log_sd[name],
                "relative_standard_error": mf.log_sd[name],
                "identified": mf.identified[name],
                "uncertainty_from": "posterior" if name in mf.fitted else "prior",
                "prior": mf.priors[name].to_json(),
                "prior_z": mf.z[name],  # (ln value - ln prior) / prior log sd
            }
        if unc is not None and name in unc.names:
            return {
                "standard_error": unc.standard_error(name),
                "relative_standard_error": unc.relative[name],
                "identified": unc.identified[name],
                "uncertainty_from": "fit",
            }
        fitted_to_errors = self.errors_fit is not None and name == self.errors_fit.parameter
        return {
            "standard_error": None,
            "relative_standard_error": None,
            "identified": False,
            "uncertainty_from": "errors" if fitted_to_errors else "file",
        }

    def _identifiability(self) -> dict:
        unc = self.uncertainty
        mf = self.map_fit
        if mf is not None:
            return {
                "method": "MAP",
                "rule": (
                    f"identified when the posterior standard deviation of its log (Laplace, (J^T J)^-1 of the data "
                    f"residuals weighted by the accuracy {self.accuracy:g} and the prior rows) is below "
                    f"{physical.IDENTIFIED_FRACTION:g} of its prior's; the others are left at their priors unless "
                    "the fit at the priors is worse than the parameters it saves (then fitted, not identified)"
                ),
                "data_accuracy": self.accuracy,
                "not_identified": {n: {"reason": mf.reasons[n]} for n in mf.names if not mf.identified[n]},
                "not_fitted": [n for n in self.provenance() if n not in mf.names],
            }
        out = {} if unc is None else unc.to_json()
        out["not_fitted"] = [
            n for n in self.provenance() if self.parameter_uncertainty(n)["uncertainty_from"] == "file"
        ]
        if self.errors_fit is not None:
            out["fitted_to_errors"] = {
                self.errors_fit.parameter: "fitted by simulating the measured errors (a one-parameter scan): "
                "no standard error estimated, not identified by this rule"
            }
        return out

    def _identifiability_lines(self) -> list:
        unc = self.uncertainty
        mf = self.map_fit
        if mf is not None:
            lines = [
                "",
                f"MAP calibration (data weighed at {self.accuracy:g} in log gain and rad of phase); the structures "
                "the data could be (score = chi2 + prior cost + k ln n, k the parameters fitted; lowest preferred):",
                table(
                    [
                        "structure",
                        "chi2",
                        "prior cost",
                        "k fitted (identified)",
                        "AIC",
                        "BIC",
                        "score",
                        "max gain / phase",
                    ],
                    [
                        [
                            m.structure + (" (preferred)" if m is mf else ""),
                            f"{m.chi2:.4g}",
                            f"{m.prior_cost:.4g}",
                            f"{m.k} ({m.n_identified})",
                            f"{m.aic:.4g}",
                            f"{m.bic:.4g}",
                            f"{m.score:.4g}",
                            f"{m.max_gain_error:.2%} / {m.max_phase_error_deg:.2f} deg",
                        ]
                        for m in self.structures
                    ],
                ),
            ]
            k0 = float(lsm.stiffness(self.design, 0.0))
            lines.append(
                f"fitted at K_ACFS(0) = {k0 * math.pi / 180:.4g} N/deg (K_t = {torsional_stiffness(self.design):.4g} "
                "N*m/rad): the rig the data were measured on"
                + ("" if self.original.design is None or self.original.design == self.design else " (re-installed)")
            )
            tried = {m.structure for m in self.structures}
            skipped = [name for name in physical.STRUCTURES if name not in tried]
            if skipped and len(self.structures) > 1:
                base = self.original.dynamics
                assert base is not None  # a calibration starts from one
                missing = sorted({n for name in skipped for n in physical.missing_priors(name, mf.priors, base)})
                lines.append(
                    f"not tried: {', '.join(skipped)} (no prior and no positive [dynamics] value for "
                    f"{', '.join(missing)})"
                )
            by_data = min(self.structures, key=lambda m: m.bic)
            if by_data is not mf:
                lines.append(
                    f"preferred on the priors: the data alone (BIC) prefer {by_data.structure} "
                    f"({by_data.bic:.4g} against {mf.bic:.4g}), at a prior cost of {by_data.prior_cost:.4g} against "
                    f"{mf.prior_cost:.4g}"
                )
            if self.dc_gain is not None:
                num, den = g1_coefficients(self.dynamics, torsional_stiffness(self.design), self.design.R)
                lines.append(
                    f"static error: G1(0) = {self.dc_gain:.4g} N per rad/s from it (weighed at "
                    f"{physical.STATIC_ACCURACY:.0%}); the calibrated model's G1(0) = {num[-1] / den[-1]:.4g} "
                    "N per rad/s"
                )
            for n in mf.names:
                if not mf.identified[n]:
                    lines.append(f"not identified: {n}: {mf.reasons[n]}")
            for statement in mf.forced:
                lines.append(f"forced by the data: {statement}")
            return lines
        if unc is None:
            return []
        lines = [
            "",
            f"identifiability ({unc.method}): sigma {unc.sigma:.3g} (the fit's residual RMS {unc.sigma_residual:.3g} "
            f"over {unc.dof} degrees of freedom, at least the data's assumed accuracy {DATA_ACCURACY:g}); "
            f"eigenvalues of J^T J relative to the largest: {', '.join(f'{v:.2g}' for v in unc.eigenvalues)}",
            f"identified: {unc.rule()}",
        ]
        if unc.dc_gain_relative is not None:
            lines.append(
                f"G1(0) = Km k_v / R, extrapolated below the band: relative std. error {unc.dc_gain_relative:.3g}"
            )
        for a, b, r in unc.correlated_pairs():
            lines.append(f"trade off: {a} and {b}, r = {r:+.4f} (the data fix a combination, not each)")
        for name in unc.names:
            if not unc.identified[name]:
                other = unc.trades_off_with(name)
                with_ = "" if other is None else f"; trades off against {other[0]} (r = {other[1]:+.3f})"
                lines.append(f"not identified: {name}: {unc.reasons[name]}{with_}")
        return lines

    def report(self) -> str:
        """The calibrated [dynamics] beside the file's, how well G1 fits, and the errors fitted.

        Returns
        -------
        str
            Text whose tables are Markdown.

        Examples
        --------
        >>> print(cal.report())  # doctest: +SKIP
        synth calibrate: liu2018_example against ...
        """
        dyn, old = self.dynamics, self.original.dynamics
        rows = []
        for name, where in self.provenance().items():
            v, v0 = getattr(dyn, name), getattr(old, name)
            if isinstance(v, bool) or isinstance(v, str):
                continue
            unit = UNITS.get(name, "")
            show = lambda x: "-" if x is None else f"{x:.5g}"  # noqa: E731
            u = self.parameter_uncertainty(name)
            se = (
                "-"
                if u["standard_error"] is None
                else f"{u['standard_error']:.3g} ({u['relative_standard_error']:.1%})"
            )
            ident = "yes" if u["identified"] else "no" if u["uncertainty_from"] != "file" else "no (kept)"
            rows.append([name, show(v), show(v0), se, ident, unit, where])
        low, high = self.band_hz
        alts = self.alternatives.items()
        lines = [
            f"synth calibrate: {self.problem.name} against {self.data_source}",
            "",
            (
                f"structure: {self.drive} (MAP; score {', '.join(f'{k} {v:.4g}' for k, v in alts)})"
                if self.map_fit is not None
                else f"drive model: {self.drive} ({', '.join(f'{k} cost {v:.3g}' for k, v in alts)})"
            ),
            f"over {low:g}-{high:g} Hz: max gain error {self.max_gain_error:.2%}, max phase error "
            f"{self.max_phase_error_deg:.3g} deg, RMS {self.fit_error:.2%}",
            "",
            table(["[dynamics]", "calibrated", "before", "std. error", "identified", "unit (SI)", "source"], rows),
            *self._identifiability_lines(),
        ]
        if self.errors_fit is not None:
            fr = self.errors_fit
            lines += [
                "",
                f"fitted to the measured errors: {fr.parameter} = {fr.value:.4g} {UNITS.get(fr.parameter, '')} "
                f"(was {fr.before:.4g}; cost {fr.candidates[fr.parameter]['cost']:.3g})",
                table(
                    ["frequency", "amplitude", "measured", "simulated before", "simulated"],
                    [
                        [
                            f"{m.frequency:g} Hz",
                            f"{m.amplitude * 1e3:.3g} mm/s",
                            f"{m.relation} {m.force_error:.3g} N",
                            f"{b:.3g} N",
                            f"{a:.3g} N",
                        ]
                        for m, b, a in fr.rows
                    ],
                ),
            ]
        if self.static is None:
            lines += [
                "",
                "note: no measured static error (--errors with a frequency-0 row): the DC gain is the "
                f"fitted response's, an extrapolation below {low:g} Hz, so the fixed-end error follows from it; "
                "the shipped liu2018 files were calibrated with --errors problems/liu2018_fig27.csv",
            ]
        return "\n".join(lines)


# -- stage 1: the frequency response ------------------------------------------------------------
def response_errors(model: np.ndarray, target: np.ndarray) -> tuple[float, float, float]:
    """Max relative gain error, max phase error (deg) and relative RMS error of a response."""
    ratio = model / target
    return (
        float(np.max(np.abs(np.abs(ratio) - 1))),
        float(np.max(np.abs(np.degrees(np.angle(ratio))))),
        float(np.sqrt(np.mean(np.abs(ratio - 1) ** 2))),
    )


def _starts(drive: str, f, h, k_t: float, R: float, base: Dynamics) -> list:
    """Start points (dicts of the fitted values) read from a rational fit, and the file's values."""
    starts = []
    n_poles = 4 if drive == "servo" else 3
    try:
        ident = rational_fit(f, h, 1, n_poles)
    except (ValueError, np.linalg.LinAlgError):
        ident = None
    if ident is not None:
        poles, zeros = ident.poles, ident.zeros
        pair = [p for p in poles if p.imag > 1e-9 * abs(p)]
        real = sorted(-p.real for p in poles if abs(p.imag) <= 1e-9 * abs(p))
        z = -zeros[0].real if len(zeros) and abs(zeros[0].imag) < 1e-9 * abs(zeros[0]) else None
        if len(pair) == 1 and z is not None and z > 0:
            wn = abs(pair[0])
            start = {"motor_time_constant": 1 / wn, "motor_damping": -pair[0].real / wn, "mu2": k_t / z}
            lead = ident.numerator[0]  # G = lead (s + z) / monic denominator
            if drive == "servo" and len(real) == 2 and real[0] > 0:
                ps, pf = real
                j1 = k_t / (ps * pf)
                kv = max(j1 * (ps + pf) - base.mu1 - start["mu2"], 1e-3)
                start.update(
                    J1=j1,
                    speed_loop_gain=kv,
                    motor_gain=lead * start["motor_time_constant"] ** 2 * j1 * R / (kv * start["mu2"]),
                )
                starts.append(start)
            elif drive == "ideal":
                start["motor_gain"] = lead * R * start["motor_time_constant"] ** 2 / start["mu2"]
                starts.append(start)
    file_start = {n: getattr(base, n) for n in FITTED[drive] if getattr(base, n) is not None}
    if drive == "servo" and "speed_loop_gain" not in file_start:
        file_start["speed_loop_gain"] = 10 * base.J1 / max(base.motor_time_constant, 1e-3)
    starts.append(file_start)
    return starts


def fit_response(
    design: Design, base: Dynamics, freq_hz, target, drive: str, dc_gain: float | None = None
) -> tuple[Dynamics, float, int]:
    """Least-squares fit of one drive model's G1 to ``target``; returns (dynamics, cost, evaluations).

    ``dc_gain`` (servo drive only), N per rad/s: G1(0) = Km k_v / R is held there (Km follows k_v),
    as a measured static error fixes it (see :func:`static_dc_gain`).
    """
    fit = _fit_response(design, base, freq_hz, target, drive, dc_gain)
    return fit.dynamics, fit.cost, fit.nfev


@dataclass(frozen=True)
class _ResponseFit:
    """One drive model's least-squares fit (:func:`_fit_response`): what :func:`estimate_uncertainty` needs.

    ``names`` the log parameters fitted (motor_gain left out when ``dc_gain`` holds it), ``x`` their
    optimum, ``residual`` the weighted residuals of x (log |G1/H| then arg(G1/H), rad), ``active`` the
    bound each sits at (-1 lower, 1 upper, 0 none).
    """

    dynamics: Dynamics
    cost: float
    nfev: int
    drive: str
    names: tuple
    x: np.ndarray
    residual: Callable[[np.ndarray], np.ndarray]
    active: np.ndarray
    dc_gain: float | None


def _fit_response(
    design: Design, base: Dynamics, freq_hz, target, drive: str, dc_gain: float | None = None
) -> _ResponseFit:
    """:func:`fit_response` with the optimum, the residual function and the active bounds."""
    names = FITTED[drive]
    if dc_gain is not None:
        names = tuple(n for n in names if n != "motor_gain")
    k_t, R = torsional_stiffness(design), design.R
    f = np.asarray(freq_hz, float)
    h = np.asarray(target, complex)
    lo = np.log([BOUNDS[n][0] for n in names])
    hi = np.log([BOUNDS[n][1] for n in names])
    if drive == "ideal":
        base = dataclasses.replace(base, speed_loop_gain=None)

    def dyn_of(x):
        values = {n: float(math.exp(v)) for n, v in zip(names, x)}
        if dc_gain is not None:
            values["motor_gain"] = dc_gain * R / values["speed_loop_gain"]
        return dataclasses.replace(base, **values)

    def residual(x):
        ratio = physical.response(dyn_of(x), k_t, R, f) / h
        return np.concatenate([np.log(np.abs(ratio)), np.angle(ratio)])

    best, nfev = None, 0
    for start in _starts(drive, f, h, k_t, R, base):
        if any(n not in start or not start[n] > 0 for n in names):
            continue
        x0 = np.clip(np.log([start[n] for n in names]), lo + 1e-9, hi - 1e-9)
        sol = least_squares(
            residual, x0, bounds=(lo, hi), x_scale=1.0, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000
        )
        nfev += sol.nfev
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:  # no start had a positive value of every fitted parameter (e.g. mu2 = 0, no rational fit)
        raise ValueError(f"no start point for the {drive} drive with positive {', '.join(names)}")
    return _ResponseFit(
        dyn_of(best.x), float(best.cost), nfev, drive, names, np.array(best.x), residual, best.active_mask, dc_gain
    )


def static_dc_gain(problem: Problem, error: float) -> float:
    """G1(0) that a measured static error at the fixed end implies, N per rad/s.

    At rest the servo drive holds the LSM torque (F_ref - e) R with the speed command u = C(0) Gc(0) e
    = P e (Eq. 61-62 at s = 0): k_v Km P e = (F_ref - e) R, so G1(0) = Km k_v / R = (F_ref - e) / (P e).
    Friction is neglected (a stuck drive side moves e by at most F_C1 / (k_v Km P)).
    """
    f_ref = problem.requirements.rated_force
    return (f_ref - error) / (problem.controller.P * error)


def check_band(band_hz) -> tuple | None:
    """The band of a calibration, (low, high) in Hz, by the one rule: finite, BAND_HZ[0] <= low,
    high <= BAND_HZ[1], high at least twice low (None: the default band); a ProblemError naming
    ``band_hz`` otherwise."""
    if band_hz is None:
        return None
    try:
        if isinstance(band_hz, (str, bytes)):
            raise TypeError
        low, high = (float(x) for x in band_hz)
    except (TypeError, ValueError):
        raise ProblemError(ARGUMENT, "band_hz", "two frequencies (low, high) in Hz", repr(band_hz)[:80]) from None
    lo, hi = BAND_HZ
    if not (math.isfinite(low) and math.isfinite(high) and lo <= low and high <= hi and high >= 2 * low):
        raise ProblemError(
            ARGUMENT, "band_hz", f"{lo:g} Hz <= low, high <= {hi:g} Hz, high at least 2 low", f"{low:g}, {high:g}"
        )
    return low, high


def check_arguments(problem: Problem, data=None, band_hz=None) -> tuple | None:
    """What :func:`calibrate` needs, checked before any work: a ``[dynamics]`` (the start), a ``[plant]``
    unless ``data`` is given, a band by :func:`check_band` (returned)."""
    if problem.dynamics is None:
        raise ProblemError(
            problem.path, "[dynamics]", "a [dynamics] section to calibrate (the starting values)", "nothing"
        )
    if data is None and problem.plant is None:
        raise ProblemError(problem.path, "[plant]", "an identified [plant] to calibrate to (or data=...)", "nothing")
    return check_band(band_hz)


def _target(problem: Problem, data, band_hz):
    """(frequencies, response, description, band) of what to fit (the band checked by :func:`check_band`)."""
    if data is None:
        plant = problem.plant
        assert plant is not None  # refused by check_arguments
        band = tuple(band_hz) if band_hz is not None else DEFAULT_BAND_HZ
        f = np.logspace(math.log10(band[0]), math.log10(band[1]), 80)
        s = 2j * math.pi * f
        h = np.polyval(plant.numerator, s) / np.polyval(plant.denominator, s)
        src = plant.source or "the file's [plant]"
        return f, h, f"[plant] ({src})", band
    if isinstance(data, (str, Path)):
        f, h = read_frequency_response(data)
        src = str(data)
    else:
        f, h = (np.asarray(a) for a in data)
        src = "frequency-response data"

    f, h = check_response(f, h, 0, 1, src, spread=False)
    if f.min() < BAND_HZ[0] or f.max() > BAND_HZ[1]:
        raise ProblemError(
            src,
            "frequency",
            f"frequencies of {BAND_HZ[0]:g} to {BAND_HZ[1]:g} Hz to calibrate to",
            f"{f.min():g} to {f.max():g} Hz",
        )
    order = np.argsort(f)
    f, h = f[order], h[order]
    band = tuple(band_hz) if band_hz is not None else (float(f[0]), float(f[-1]))
    keep = (f >= band[0] * (1 - 1e-9)) & (f <= band[1] * (1 + 1e-9))
    if not keep.any():
        raise ProblemError(
            src, "frequency", f"at least {MIN_FREQUENCIES} frequencies in {band[0]:g}-{band[1]:g} Hz", "none"
        )
    # the servo drive's six parameters (and the rational start's 1 zero and 4 poles) need a spread
    check_spread(
        f[keep],
        MIN_FREQUENCIES,
        src,
        f"the {len(FITTED['servo'])} parameters of G1" + ("" if band_hz is None else f" in {band[0]:g}-{band[1]:g} Hz"),
    )
    return f[keep], h[keep], src, band


# -- stage 2: measured sinusoidal errors -----------------------------------------------------------
def read_errors(path) -> tuple:
    """Read measured force errors: CSV with ``frequency`` (Hz), ``amplitude`` (m/s), ``force_error`` (N)
    and optionally ``relation`` ("=" or "<="). A row with frequency and amplitude 0 is the static error
    at the fixed end (closed loop, Fig. 24)."""

    text = read_text_file(path, "CSV file of measured errors", 1024 * 1024)
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if len(rows) > 201:
        raise ProblemError(path, None, "at most 200 measured errors", f"{len(rows) - 1} rows")
    if len(rows) < 2:
        raise ProblemError(path, None, "a header and at least one row", f"{len(rows)} rows")
    head = [c.strip().lower() for c in rows[0]]
    for col in ("frequency", "amplitude", "force_error"):
        if col not in head:
            raise ProblemError(
                path, "header", "columns frequency (Hz), amplitude (m/s), force_error (N)[, relation]", ", ".join(head)
            )
    out = []
    for n, r in enumerate(rows[1:], start=2):
        try:
            vals = {c: r[head.index(c)].strip() for c in head}
            m = Measurement(
                float(vals["frequency"]),
                float(vals["amplitude"]),
                float(vals["force_error"]),
                vals.get("relation", "=") or "=",
            )
        except (ValueError, IndexError):
            raise ProblemError(
                path, f"line {n}", "numbers in frequency, amplitude and force_error", ",".join(r)
            ) from None
        if m.relation not in RELATIONS:
            raise ProblemError(path, f"line {n}", 'relation "=" or "<="', repr(m.relation))
        static = m.frequency == 0 and m.amplitude == 0
        finite = all(math.isfinite(x) for x in (m.frequency, m.amplitude, m.force_error))
        if not (
            finite
            and (static or (0.05 <= m.frequency <= 50 and 1e-5 <= m.amplitude <= 1.0))
            and 0 < m.force_error < 1e5
        ):
            raise ProblemError(
                path,
                f"line {n}",
                "a frequency of 0.05 to 50 Hz, a velocity amplitude of 1e-5 to 1 m/s "
                "and a force error of 0 to 1e5 N (or frequency and amplitude 0 for the static error "
                "at the fixed end)",
                ",".join(r)[:80],
            )
        out.append(m)
    return tuple(out)


#: Stage 2's search: a scan of the span at this many points, then bounded Brent (at most
#: BRENT_MAXITER evaluations) between the best point's neighbours.
SCAN_POINTS = 11
BRENT_MAXITER = 40
#: Evaluations of the cost a fit typically takes (the scan, Brent's ten or so, the file's own value):
#: the estimate of its time before it runs.
TYPICAL_EVALUATIONS = 23


def _grid_scenario(problem: Problem) -> Scenario:
    grid = next((s for s in problem.scenarios if s.kind == "excitation_grid"), None)
    return grid or Scenario("calibration", "excitation_grid")


def _distinct_cells(measurements) -> list:
    """The distinct (frequency, amplitude) cells of the measurements, in order of appearance."""
    return list(dict.fromkeys((m.frequency, m.amplitude) for m in measurements))


def errors_seconds(problem: Problem, measurements) -> float:
    """Estimated seconds of :func:`fit_errors` on ``measurements``: TYPICAL_EVALUATIONS runs of each
    distinct cell of the file's excitation grid scenario (its cycles), at the scenarios' cost model
    (:mod:`synth.dynamics.scenarios`). Runs a torque limit cannot change are reused, so it is an
    upper estimate."""

    sc, dyn = _grid_scenario(problem), problem.dynamics
    if dyn is None:
        raise ProblemError(
            problem.path, "[dynamics]", "a [dynamics] section to simulate the measured errors", "nothing"
        )
    per_evaluation = sum(
        (
            cell_seconds(run_steps((sc.settle_cycles + sc.cycles) / f, dyn.servo_period), dyn.substeps)
            for f, _ in _distinct_cells(measurements)
            if f > 0
        ),
        0.0,
    )
    return TYPICAL_EVALUATIONS * per_evaluation


def check_errors_budget(problem: Problem, measurements, where=None, note=None) -> float:
    """Refuse measured errors whose fit is estimated above ``MAX_SIMULATION_SECONDS`` (ProblemError on
    ``errors``); tell ``note`` how long a fit estimated above ``MAX_QUIET_SECONDS`` takes. Returns
    the estimate, s."""

    seconds = errors_seconds(problem, measurements)
    cells = len(_distinct_cells([m for m in measurements if not m.static]))
    if seconds > MAX_SIMULATION_SECONDS:
        raise ProblemError(
            where or problem.path,
            "errors",
            f"measured errors that fit in "
            f"{about(MAX_SIMULATION_SECONDS)} at most (each distinct frequency and amplitude is "
            f"simulated about {TYPICAL_EVALUATIONS} times, {_grid_scenario(problem).settle_cycles} + "
            f"{_grid_scenario(problem).cycles} periods each: fewer distinct cells, fewer low "
            "frequencies)",
            f"{len(measurements)} rows, {cells} distinct cells: {about(seconds)}",
        )
    if note is not None and seconds > MAX_QUIET_SECONDS:
        note(f"{where or problem.path}: fitting to {cells} measured cells will take {about(seconds)} (estimate)")
    return seconds


class _Cells:
    """The measured cells simulated at values of one [dynamics] parameter: each distinct (frequency,
    amplitude) once per value, each value once.

    For the torque limit, a run that never meets the limit is the same run under any higher limit:
    the cells are first run at the top of the span, and a cell whose drive torque there stays below
    a limit (its peak plus 2 %, or plus twice its largest change between two servo periods, for the
    RK4 stages between the samples) keeps that run's error for every limit above it.
    """

    def __init__(self, problem: Problem, design: Design, measurements, parameter: str, top: float | None = None):
        self.problem, self.design, self.parameter = problem, design, parameter
        self.keys = _distinct_cells(measurements)
        index = {k: i for i, k in enumerate(self.keys)}
        self.where = [index[(m.frequency, m.amplitude)] for m in measurements]
        self.scenario = dataclasses.replace(_grid_scenario(problem), coulomb=True)
        self.top = top if parameter == "torque_limit" else None
        self.values: dict = {}  # parameter value -> error per distinct cell
        self.free: dict = {}  # cell -> (limit from which the top run holds, its error)
        self.simulations = 0
        self.workers = grid_workers()  # the cores this process may use, at most 4 (as an excitation grid)

    def errors(self, x: float) -> tuple:

        x = float(x)
        if x in self.values:
            return self.values[x]
        if self.top is not None and x != self.top and self.top not in self.values:
            self.errors(self.top)
        dyn = self.problem.dynamics
        assert dyn is not None  # fit_errors has estimated its cost from it
        p = dataclasses.replace(self.problem, dynamics=_with_value(dyn, self.parameter, x))
        sim = Simulator(p, self.design)
        todo = [i for i in range(len(self.keys)) if not (i in self.free and x >= self.free[i][0])]
        runs = dict(zip(todo, self._run(sim, todo), strict=True))
        self.simulations += len(todo)
        out = []
        for i in range(len(self.keys)):
            if i not in runs:
                out.append(self.free[i][1])
                continue
            cell = runs[i]
            out.append(float(cell["force_error_max"]))
            if x == self.top:
                peak, step = cell["peak_motor_torque"], cell["motor_torque_step"]
                bound = max(1.02 * peak, peak + 2.0 * step)
                if bound < x:
                    self.free[i] = (bound, out[-1])
        self.values[x] = tuple(out)
        return self.values[x]

    def _run(self, sim, todo) -> list:
        """The cells ``todo`` simulated, on the cores (threads: the compiled loop runs without the GIL;
        each run is independent, so the numbers are those of a serial run). The first runs alone, so
        the compiled plant is built once."""
        run = lambda i: sim.cell_error(self.scenario, *self.keys[i])  # noqa: E731
        if len(todo) < 2 or self.workers < 2:
            return [run(i) for i in todo]
        done = {todo[0]: run(todo[0])}
        longest_first = sorted(todo[1:], key=lambda i: self.keys[i][0])  # low frequencies run longest
        pool = ThreadPoolExecutor(self.workers)
        try:
            done.update(zip(longest_first, pool.map(run, longest_first), strict=True))
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return [done[i] for i in todo]

    def simulated(self, x: float) -> list:
        """The simulated error of each measurement at the parameter value ``x``."""
        errors = self.errors(x)
        return [errors[i] for i in self.where]


def _with_value(dyn: Dynamics, parameter: str, value: float) -> Dynamics:
    """``dyn`` with the value that stage 2 fits (``parameter``: torque_limit or coulomb_output) set."""
    if parameter == "torque_limit":
        return dataclasses.replace(dyn, torque_limit=value)
    if parameter == "coulomb_output":
        return dataclasses.replace(dyn, coulomb_output=value)
    raise ValueError(f"parameter must be one of ['coulomb_output', 'torque_limit'], not {parameter!r}")


def _errors_cost(measurements, simulated) -> float:
    c = 0.0
    for m, v in zip(measurements, simulated):
        r = math.log(max(v, 1e-12) / m.force_error)
        c += r * r if m.relation == "=" else 100.0 * max(0.0, r) ** 2
    return c


def fit_errors(
    problem: Problem, design: Design, measurements, parameter: str = "torque_limit", note=None, where=None
) -> tuple[Problem, ErrorFit]:
    """Stage 2: one [dynamics] value fitted to measured sinusoidal force errors by simulating them.

    ``parameter`` "torque_limit" (the default): the drive's torque limit, from 5 % above the torque
    that holds the rated force to the larger of the file's limit and twice that torque. A drive that
    saturates at large amplitude stops following and the loop opens: the paper's "motor hysteresis"
    that sets in "from 2 Hz" with a large amplitude (section 6.2.2). Or "coulomb_output": the reel's
    Coulomb friction, 0 to R times the largest error (friction cannot exceed the whole error), the
    paper's "constant force ... opposite to the moving direction of the payload" (section 6.3).
    The span is scanned (11 points) and the best refined by bounded Brent.

    Each distinct (frequency, amplitude) is simulated once per value tried, each value once, and runs
    the torque limit cannot change are reused (:class:`_Cells`). Refused before anything runs when
    estimated above ``MAX_SIMULATION_SECONDS`` (:func:`check_errors_budget`; ``note`` is told the
    estimate above ``MAX_QUIET_SECONDS``; ``where`` names the measurements' file).
    """
    if not measurements:
        raise ProblemError(problem.path, "errors", "at least one measured sinusoidal error", "none")
    dyn0 = problem.dynamics
    if dyn0 is None:
        raise ProblemError(problem.path, "[dynamics]", "a [dynamics] section whose value to fit", "nothing")
    hold = problem.requirements.rated_force * design.R
    spans = {
        "coulomb_output": (0.0, design.R * max(m.force_error for m in measurements)),
        "torque_limit": (1.05 * hold, max(dyn0.torque_limit, 2.0 * hold)),
    }
    if parameter not in spans:
        raise ValueError(f"parameter must be one of {sorted(spans)}, not {parameter!r}")
    check_errors_budget(problem, measurements, where, note)
    lo, hi = spans[parameter]
    grid = np.linspace(lo, hi, SCAN_POINTS)
    cells = _Cells(problem, design, measurements, parameter, top=float(grid[-1]))

    def cost(x):
        return _errors_cost(measurements, cells.simulated(x))

    costs = [cost(x) for x in grid]
    i = int(np.argmin(costs))
    res = minimize_scalar(
        cost,
        bounds=(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]),
        method="bounded",
        options={"xatol": 1e-3 * (hi - lo), "maxiter": BRENT_MAXITER},
    )
    value, c = (float(res.x), float(res.fun)) if res.fun <= costs[i] else (float(grid[i]), float(costs[i]))
    fitted = dataclasses.replace(problem, dynamics=_with_value(dyn0, parameter, value))
    before = cells.simulated(getattr(dyn0, parameter))
    after = cells.simulated(value)
    return fitted, ErrorFit(
        parameter,
        value,
        getattr(dyn0, parameter),
        tuple(zip(measurements, before, after)),
        {parameter: {"value": value, "cost": c}},
        len(cells.values),
        cells.simulations,
    )


# -- the whole calibration ------------------------------------------------------------------------
#: Within this of plant.identified_at_stiffness the file's [design] is taken as the rig itself (a stated
#: stiffness is rounded: the paper's 0.45 N/deg for the hand design's 0.4501).
IDENTIFIED_DESIGN_RTOL = 1e-3


def identified_design(problem: Problem, design: Design) -> Design:
    """The design the ``[plant]`` (and its measured errors) was identified on: ``design`` re-installed (l_st,
    Eq. 24 is affine in it) for K_ACFS(0) = ``plant.identified_at_stiffness`` when the file states one. The
    data belong to that rig, so a file whose [design] changed calibrates the same drive, inertias and damping:
    only K_t = R K_ACFS(0) and J2 move with the design, in the loop and the simulator, never the fitted values."""
    at = None if problem.plant is None else problem.plant.identified_at_stiffness
    if at is None or abs(float(lsm.stiffness(design, 0.0)) - at) <= IDENTIFIED_DESIGN_RTOL * abs(at):
        return design  # the file's design is the rig (its stated stiffness rounded)
    return design.replace(l_st=lsm.installed_length_for_stiffness(design, 0.0, at))


def calibrate(
    problem: Problem,
    design: Design | None = None,
    data=None,
    errors=None,
    band_hz=None,
    note=None,
    design_given: bool | None = None,
    structure: str | None = None,
) -> Calibration:
    """Fit a problem's ``[dynamics]`` to its identified ``[plant]`` (or to ``data``).

    Parameters
    ----------
    problem : Problem
        With ``[dynamics]`` (the start and every value not fitted) and a design.
    design : Design, optional
        The LSM whose K_t the model uses (default: the problem's [design]).
    data : path or (frequency_hz, complex response), optional
        Swept-sine data F/omega_cmd instead of the [plant] (a CSV as ``synth identify`` reads).
    errors : path or sequence of Measurement, optional
        Measured sinusoidal force errors (stage 2: the reel friction or the torque limit).
    band_hz : (low, high), optional
        The band fitted and checked (default: 0.1-15 Hz for a [plant], the data's range for data).
    note : callable, optional
        Told (one line) how long stage 2 will take when it is estimated above ``MAX_QUIET_SECONDS``;
        an estimate above ``MAX_SIMULATION_SECONDS`` is refused before anything runs.
    structure : str, optional
        With ``[priors]``: fit this structure of :data:`synth.frequency.physical.STRUCTURES` only (default:
        all, the best score chosen).
    design_given : bool, optional
        Whether ``design`` is one the caller chose (fitted to as it is) or the problem's own (the optimum of
        a file without [design]: re-installed for ``plant.identified_at_stiffness`` like the file's
        [design]); default: whether ``design`` is given.

    Returns
    -------
    Calibration
    """
    t0 = time.perf_counter()
    band_hz = check_arguments(problem, data, band_hz)
    start = problem.dynamics
    assert start is not None  # refused by check_arguments
    given = design is not None if design_given is None else bool(design_given)
    design = design if design is not None else problem.design
    if design is None:
        raise ProblemError(problem.path, "[design]", "a design (its K_ACFS sets the model's stiffness)", "nothing")
    if not given and data is None:
        design = identified_design(problem, design)
    f, h, source, band = _target(problem, data, band_hz)
    measurements = () if errors is None else (read_errors(errors) if isinstance(errors, (str, Path)) else tuple(errors))
    static = [m for m in measurements if m.static]
    dynamic = tuple(m for m in measurements if not m.static)
    where = str(errors) if isinstance(errors, (str, Path)) else None
    if dynamic:
        check_errors_budget(problem, dynamic, where, note)
    priors = physical.read_priors(problem)
    if structure is not None and structure not in physical.STRUCTURES:
        raise ProblemError(ARGUMENT, "structure", f"one of {', '.join(physical.STRUCTURES)}", repr(structure)[:80])
    if structure is not None and not priors:
        raise ProblemError(problem.path, "[priors]", "a [priors] section to fit a structure by MAP", "nothing")
    if priors:
        return _calibrate_map(problem, design, f, h, source, band, static, dynamic, where, priors, t0, structure)
    dc_gain = None
    if static:  # a static error fixes G1(0), which a swept sine from 0.1 Hz up cannot see
        dc_gain = static_dc_gain(problem, static[0].force_error)
        fits = {"servo": _fit_response(design, start, f, h, "servo", dc_gain)}
        free = _fit_response(design, start, f, h, "servo")
        unconstrained = free.dynamics
        assert unconstrained.speed_loop_gain is not None  # the servo fit fits it
        g0 = unconstrained.motor_gain * unconstrained.speed_loop_gain / design.R
        if static[0].relation == "<=" and g0 >= dc_gain:  # the bound holds already
            fits["servo"], dc_gain = free, None
    else:
        fits = {d: _fit_response(design, start, f, h, d) for d in ("servo", "ideal")}
    drive = "ideal" if "ideal" in fits and fits["ideal"].cost <= 1.1 * fits["servo"].cost + 1e-12 else "servo"
    dyn = fits[drive].dynamics
    uncertainty = estimate_uncertainty(fits[drive])
    if drive == "servo":  # RK4 needs the speed loop's pole well inside its stability region
        assert dyn.speed_loop_gain is not None  # the servo fit fits it
        need = math.ceil(dyn.speed_loop_gain * dyn.servo_period / dyn.J1)
        dyn = dataclasses.replace(dyn, substeps=max(dyn.substeps, need))
    calibrated = dataclasses.replace(problem, dynamics=dyn)
    errors_fit = None
    if dynamic:
        calibrated, errors_fit = fit_errors(calibrated, design, dynamic, where=where)
        assert calibrated.dynamics is not None  # fit_errors puts its fitted value in
        dyn = calibrated.dynamics
    g_err, p_err, rms = response_errors(physical.response(dyn, torsional_stiffness(design), design.R, f), h)
    cal = Calibration(
        problem=calibrated,
        original=problem,
        design=design,
        drive=drive,
        fitted=FITTED[drive],
        data_source=source,
        band_hz=band,
        frequency_hz=f,
        target=h,
        max_gain_error=g_err,
        max_phase_error_deg=p_err,
        fit_error=rms,
        errors_fit=errors_fit,
        seconds=time.perf_counter() - t0,
        alternatives={d: fits[d].cost for d in fits},
        dc_gain=dc_gain,
        static=static[0] if static else None,
        uncertainty=uncertainty,
    )
    calibrated = dataclasses.replace(calibrated, dynamics=dataclasses.replace(dyn, source=cal.source_text()))
    return dataclasses.replace(cal, problem=calibrated)


#: A calibrated file's substeps keep the fastest rate times the substep below this (RK4's limit is 2.8): the
#: parameter samples of its [uncertainty] stay stable up to 1 / SUBSTEP_RATE times the nominal rate.
SUBSTEP_RATE = 0.5


def _substeps(dyn: Dynamics) -> Dynamics:
    """``dyn`` with enough RK4 substeps for its fastest rate (:func:`synth.dynamics.plant.fastest_rate`) times
    the substep to stay below SUBSTEP_RATE."""
    rate, _ = fastest_rate(dyn)
    need = math.ceil(rate * dyn.servo_period / SUBSTEP_RATE)
    return dataclasses.replace(dyn, substeps=max(dyn.substeps, need))


def _calibrate_map(
    problem, design, f, h, source, band, static, dynamic, where, priors, t0, structure=None
) -> Calibration:
    """:func:`calibrate` by MAP (:mod:`synth.frequency.physical`): every structure with priors for its
    parameters fitted and compared; the preferred one's values and posterior are the calibration."""
    start = problem.dynamics
    plant = problem.plant
    accuracy = plant.accuracy if plant is not None and source.startswith("[plant]") else DATA_ACCURACY
    dc_gain = static_dc_gain(problem, static[0].force_error) if static else None
    only = None if structure is None else (structure,)
    fits = physical.compare(design, start, f, h, priors, dc_gain, structures=only, accuracy=accuracy)
    if not fits:
        asked = only or tuple(physical.STRUCTURES)
        missing = sorted({n for name in asked for n in physical.missing_priors(name, priors, start)})
        raise ProblemError(
            problem.path,
            "[priors]",
            f"a prior (or a positive [dynamics] value) for every parameter of {' or '.join(asked)}",
            f"none for {', '.join(missing)}",
        )
    best = fits[0]
    dyn = _substeps(best.dynamics)
    calibrated = dataclasses.replace(problem, dynamics=dyn)
    errors_fit = None
    if dynamic:
        calibrated, errors_fit = fit_errors(calibrated, design, dynamic, where=where)
        assert calibrated.dynamics is not None  # fit_errors puts its fitted value in
        dyn = calibrated.dynamics
    g_err, p_err, rms = response_errors(physical.response(dyn, torsional_stiffness(design), design.R, f), h)
    cal = Calibration(
        problem=calibrated,
        original=problem,
        design=design,
        drive=best.structure,
        fitted=best.fitted,
        data_source=source,
        band_hz=band,
        frequency_hz=f,
        target=h,
        max_gain_error=g_err,
        max_phase_error_deg=p_err,
        fit_error=rms,
        errors_fit=errors_fit,
        seconds=time.perf_counter() - t0,
        alternatives={m.structure: m.score for m in fits},
        dc_gain=dc_gain,
        static=static[0] if static else None,
        map_fit=best,
        structures=tuple(fits),
    )
    calibrated = dataclasses.replace(calibrated, dynamics=dataclasses.replace(dyn, source=cal.source_text()))
    return dataclasses.replace(cal, problem=calibrated)


def priors_table(cal: Calibration) -> dict:
    """The ``[priors]`` a MAP calibration writes: the input's, and for every other parameter of a structure
    tried the prior it took (its [dynamics] value before the calibration, spread DEFAULT_SPREAD), so that a
    calibrated file calibrates to the same values (its [dynamics] are the posterior, not a prior)."""
    table = dict(cal.original.extras.get("priors", {}))
    for m in cal.structures:
        for name, prior in m.priors.items():
            if name not in table:
                unit = SECTIONS["dynamics"][name].si_unit("")
                value = f"{prior.value!r} {unit}" if unit else prior.value
                table[name] = {"value": value, "spread": prior.spread, "source": prior.source}
    return table


def uncertainty_table(cal: Calibration) -> dict | None:
    """The ``[uncertainty]`` a MAP calibration writes: every parameter of its structure with the standard
    error of its log (the posterior's, or the prior's for one left at its prior) and their correlations."""
    mf = cal.map_fit
    if mf is None:
        return None
    names = list(mf.names)
    corr = np.eye(len(names))
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if a in mf.correlations and b in mf.correlations[a] and i != j:
                corr[i, j] = mf.correlations[a][b]
    corr = (corr + corr.T) / 2
    w, v = np.linalg.eigh(corr)  # round-off may leave it a hair off semi-definite
    corr = (v * np.clip(w, 0.0, None)) @ v.T
    d = np.sqrt(np.diag(corr))
    corr = corr / np.outer(d, d)
    return {
        "source": f"synth calibrate (MAP, {mf.structure}): posterior of the fitted, prior of the others",
        "parameters": names,
        "log_standard_errors": [float(mf.log_sd[n]) for n in names],
        "correlations": [[round(float(x), 12) for x in row] for row in corr],
    }


# -- the calibrated problem file ------------------------------------------------------------------
def _drop_none(obj):
    if isinstance(obj, dict):
        return {k: _drop_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_drop_none(v) for v in obj if v is not None]
    return obj


def problem_file_table(cal: Calibration) -> dict:
    """The calibrated problem file as TOML tables: the input file with ``[dynamics]`` replaced.

    Recorded-motion files of ``[[scenarios]]`` are made absolute so the file works from anywhere.
    """

    data = read_file(cal.original.path)
    data["dynamics"] = cal.dynamics_table()
    unc = uncertainty_table(cal)
    if unc is not None:
        data["uncertainty"] = unc
        data["priors"] = priors_table(cal)  # every prior used, the defaulted ones too: calibrating again is the same
    else:
        data.pop("uncertainty", None)  # the spread of values this calibration replaced
    title = data.get("problem", {}).get("title", "")
    data.setdefault("problem", {})["title"] = (title + " " if title else "") + "(dynamics calibrated)"
    scenarios = data.get("scenarios")
    if isinstance(scenarios, list):
        by_name = {s.name: s for s in cal.original.scenarios}
        for entry in scenarios:
            if isinstance(entry, dict) and "file" in entry and entry.get("name") in by_name:
                entry["file"] = str(Path(by_name[entry["name"]].file).resolve())
    return _drop_none(data)
