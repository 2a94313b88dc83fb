"""Parameter samples of ``[uncertainty]`` and the bands they give (issue 20, item 3).

``[uncertainty]`` (``synth calibrate`` writes it) spreads some positive ``[dynamics]`` values: ln(value)
is normal about ln(the file's value) with the standard errors ``log_standard_errors`` and the correlation
matrix ``correlations`` (None: independent). :func:`draw` makes ``samples`` parameter sets from it,
deterministically by ``seed`` (numpy's default Generator): z ~ N(0, I), x = F z with F F^T = Sigma the
covariance of the logs (a Cholesky factor; an eigen factor sqrt(max(lambda, 0)) V when Sigma is only
semi-definite, as a correlation of +-1 makes it), value = centre * exp(x). Each set is the file's
:class:`~synth.problem.types.Dynamics` with those values replaced (the file's stays the centre).

Consistency of the inertias:

- J1 given by its parts (Eq. 44: ``J_motor``, ``J_brake``, ``gear_ratio``, ``J_reducer``, ``J_coupling``,
  ``J_in``): a sampled part changes J1 by what Eq. 44 changes by (J1 stays what its parts give, plus any
  share the file adds). A part of a J1 given whole (no ``J_motor``), or J1 sampled together with one of
  its parts, is refused (ProblemError naming ``uncertainty.parameters``).
- ``coupling_inertia`` (the input body beyond a compliant element) must stay below J1: a sample where it
  reaches :data:`COUPLING_SHARE_MAX` of its J1 is clipped there (the drive body keeps the rest);
  :attr:`Posterior.clipped` counts them.
- ``servo_period`` fixes the compiled simulation (one compilation per value): it cannot be sampled.

A band is computed one of two ways (:data:`BAND_METHODS`):

- "samples": the ``band`` percentiles (default 5 and 95) of the samples' values (:func:`percentile_band`,
  the linear interpolation of ``numpy.percentile``, with infinite values kept infinite);
- "linearised": the first-order band about the nominal (:func:`linear_band`). With x = ln(value /
  centre) ~ N(0, Sigma) and a figure m(x) ~ m(0) + g^T x, m is normal with the standard deviation
  s = sqrt(g^T Sigma g), and its band is m(0) + z_p s with z_p the standard normal's quantiles (+-1.645
  for 5-95 %). s is measured, not assumed: with Sigma = sum_i lambda_i v_i v_i^T (its principal axes,
  :func:`principal_directions`), s^2 = sum_i (g^T sqrt(lambda_i) v_i)^2, and each term is the change of m
  in a run one standard deviation along axis i (a forward difference over one standard deviation: the
  secant over the band's own scale, which a Karnopp stick or the noise's largest peak does not upset as a
  small step would). So a figure's band takes one run per axis (six or nine for a calibration's
  posterior, where the samples take 32) and is exact for a figure linear in the logs; the sampled band
  stays available to check it (tests/test_bands.py compares the two). Where a requirement comes near its
  limit, the simulation runs it again at its band's two ends along its gradient, z_p Sigma g /
  sqrt(g^T Sigma g) (:func:`synth.dynamics.simulate.refine`).

:class:`BandedCheck` is a requirement checked on the nominal and on the band, with its verdict "passed"
(the band's adverse side and the nominal pass), "failed" (the band's favourable side and the nominal
fail) or "uncertain" (the band straddles the limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from statistics import NormalDist
from typing import Any

import numpy as np

from synth.checks import Check, meets
from synth.errors import ARGUMENT, ProblemError
from synth.model.drive import INERTIA_PARTS, input_inertia
from synth.problem.types import Dynamics, Problem, Uncertainty
from synth.report import display, fmt

#: A sampled ``coupling_inertia`` is clipped to this share of its sample's J1 (the drive body keeps the rest).
COUPLING_SHARE_MAX = 0.95
#: [dynamics] values that fix the compiled plant: not sampled.
STRUCTURAL = ("servo_period",)
#: What a requirement checked on the parameter samples can be (:attr:`BandedCheck.verdict`).
VERDICTS = ("passed", "failed", "uncertain")
#: How a scenario's band is computed (the module's description); the first is the default.
BAND_METHODS = ("linearised", "samples")
#: A principal axis of Sigma whose variance is below this share of the largest is not run (a correlation
#: of +-1 leaves an axis of none).
AXIS_VARIANCE_MIN = 1e-12


def check_band_method(method) -> str:
    """``method`` if it is one of :data:`BAND_METHODS`, else a ProblemError naming ``band_method``."""
    if not isinstance(method, str) or method not in BAND_METHODS:
        raise ProblemError(ARGUMENT, "band_method", " or ".join(repr(m) for m in BAND_METHODS), repr(method)[:40])
    return method


def log_covariance(unc: Uncertainty) -> np.ndarray:
    """Sigma_ij = rho_ij s_i s_j, the covariance of the logs of ``unc.parameters`` (rho = I without
    correlations)."""
    s = np.asarray(unc.log_standard_errors, float)
    rho = np.eye(len(s)) if unc.correlations is None else np.asarray(unc.correlations, float)
    rho = (rho + rho.T) / 2
    return rho * np.outer(s, s)


def factor(cov: np.ndarray) -> np.ndarray:
    """F with F F^T = ``cov``: the Cholesky factor, or for a semi-definite ``cov`` (a zero standard error, a
    correlation of +-1) V sqrt(max(lambda, 0)) of its eigen decomposition."""
    cov = np.asarray(cov, float)
    try:
        return np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        w, v = np.linalg.eigh((cov + cov.T) / 2)
        return v * np.sqrt(np.clip(w, 0.0, None))


def log_draws(unc: Uncertainty, samples: int | None = None) -> np.ndarray:
    """``samples`` (default ``unc.samples``) rows of x = ln(value / centre), one column per parameter, drawn
    from N(0, Sigma) by ``unc.seed``: the same seed gives the same rows."""
    n = int(unc.samples if samples is None else samples)
    rng = np.random.default_rng(int(unc.seed))
    z = rng.standard_normal((n, len(unc.parameters)))
    return z @ factor(log_covariance(unc)).T


def resolve_band_method(band_method, scenario_samples=None) -> str:
    """``band_method`` checked (:func:`~synth.dynamics.posterior.check_band_method`); None: "samples" with
    ``scenario_samples`` (it counts samples), else "linearised". "linearised" with ``scenario_samples`` is a
    ProblemError naming ``scenario_samples``."""
    if band_method is None:
        band_method = BAND_METHODS[1] if scenario_samples is not None else BAND_METHODS[0]
    band_method = check_band_method(band_method)
    if scenario_samples is not None and band_method != "samples":
        raise ProblemError(
            ARGUMENT, "scenario_samples", "None with band_method='linearised' (it counts parameter samples)", "a number"
        )
    return band_method


def principal_directions(unc: Uncertainty) -> np.ndarray:
    """One row per principal axis of Sigma (:func:`log_covariance`): sqrt(lambda_i) v_i, the point one
    standard deviation along it (ln(value / centre), one column per parameter), largest axis first; axes of
    no variance (below :data:`AXIS_VARIANCE_MIN` of the largest) left out. Each row's sign puts its largest
    component positive, so the rows do not depend on the eigen solver's choice."""
    w, v = np.linalg.eigh(log_covariance(unc))
    order = np.argsort(w)[::-1]
    w, v = np.clip(w[order], 0.0, None), v[:, order]
    top = float(w[0]) if len(w) else 0.0
    rows = []
    for lam, vec in zip(w, v.T, strict=True):
        if top <= 0 or lam <= AXIS_VARIANCE_MIN * top:
            continue
        vec = vec if vec[np.argmax(np.abs(vec))] > 0 else -vec
        rows.append(math.sqrt(float(lam)) * vec)
    return np.array(rows, float).reshape(len(rows), len(unc.parameters))


def _refuse(path: str, expected: str, found: str):
    raise ProblemError(path, "uncertainty.parameters", expected, found)


def check_parameters(dyn: Dynamics, unc: Uncertainty, path: str = "<python>") -> None:
    """Refuse (ProblemError naming ``uncertainty.parameters``) what cannot be sampled consistently: a
    structural value (:data:`STRUCTURAL`), a part of Eq. 44 when J1 is given whole, J1 with its parts."""
    names = tuple(unc.parameters)
    for n in names:
        if n in STRUCTURAL:
            _refuse(path, f"[dynamics] values other than {', '.join(STRUCTURAL)} (it fixes the compiled plant)", n)
    parts = [n for n in names if n in INERTIA_PARTS]
    if parts and dyn.J_motor is None:
        _refuse(path, "J1 (given whole: its Eq. 44 parts are not used)", parts[0])
    if parts and "J1" in names:
        _refuse(path, "J1 or its Eq. 44 parts, not both", f"J1 and {parts[0]}")


def sample_dynamics(dyn: Dynamics, names: tuple, logs: np.ndarray) -> tuple[Dynamics, bool]:
    """``dyn`` with ``names`` scaled by exp(``logs``), J1 following its sampled parts (Eq. 44) and
    ``coupling_inertia`` clipped below J1; and whether it was clipped."""
    # a name whose value this variant lacks (None or 0: no coupling, an ideal drive) has nothing to scale
    values: dict[str, Any] = {
        n: float(getattr(dyn, n)) * math.exp(float(x)) for n, x in zip(names, logs, strict=True) if getattr(dyn, n)
    }
    if any(n in INERTIA_PARTS for n in values):
        old = tuple(float(getattr(dyn, k)) for k in INERTIA_PARTS)
        new = tuple(values.get(k, v) for k, v in zip(INERTIA_PARTS, old, strict=True))
        values["J1"] = dyn.J1 + input_inertia(*new) - input_inertia(*old)
    clipped = False
    j_i = values.get("coupling_inertia", dyn.coupling_inertia)
    j1 = values.get("J1", dyn.J1)
    if dyn.coupled and j_i is not None and j_i > COUPLING_SHARE_MAX * j1:
        values["coupling_inertia"], clipped = COUPLING_SHARE_MAX * j1, True
    return replace(dyn, **values), clipped


@dataclass(frozen=True, repr=False)
class Posterior:
    """The parameter samples of a problem's ``[uncertainty]`` (:func:`posterior`).

    Attributes
    ----------
    uncertainty : the ``[uncertainty]`` section
    centre : the file's [dynamics] (the nominal)
    logs : ln(value / centre) of each sample, samples x parameters
    samples : one :class:`~synth.problem.types.Dynamics` per sample
    clipped : the indices of the samples whose ``coupling_inertia`` was clipped below J1
        (:data:`COUPLING_SHARE_MAX`)
    """

    uncertainty: Uncertainty
    centre: Dynamics
    logs: np.ndarray
    samples: tuple
    clipped: tuple = ()

    def first(self, n: int | None) -> Posterior:
        """The first ``n`` samples (all for None): independent draws, so a smaller sample of the same spread."""
        if n is None or n >= len(self.samples):
            return self
        n = max(1, int(n))
        return replace(
            self, logs=self.logs[:n], samples=self.samples[:n], clipped=tuple(i for i in self.clipped if i < n)
        )

    def __repr__(self) -> str:
        return f"<Posterior: {self.describe()}>"

    @property
    def percentiles(self) -> tuple[float, float]:
        """The band's percentiles (low, high), e.g. (5.0, 95.0)."""
        lo, hi = self.uncertainty.band
        return float(lo), float(hi)

    def band(self, values, sense: str = "<=") -> tuple[float, float] | None:
        """The band (:func:`percentile_band`) of the samples' ``values`` for a requirement of ``sense``."""
        return percentile_band(values, self.percentiles, sense)

    def describe(self) -> str:
        """One line: the percentiles, the samples and the parameters spread."""
        lo, hi = self.percentiles
        names = ", ".join(self.uncertainty.parameters)
        return f"{lo:g}-{hi:g} % of {len(self.samples)} parameter samples of [uncertainty] ({names})"

    def directions(self) -> tuple[np.ndarray, tuple]:
        """The points of a linearised band (:func:`principal_directions`): their logs (axes x parameters) and
        one :class:`~synth.problem.types.Dynamics` each (:func:`sample_dynamics`, as a sample is made)."""
        logs = principal_directions(self.uncertainty)
        names = tuple(self.uncertainty.parameters)
        return logs, tuple(sample_dynamics(self.centre, names, row)[0] for row in logs)

    def describe_linear(self) -> str:
        """One line on a linearised band: the percentiles, the axes and the parameters spread."""
        lo, hi = self.percentiles
        names = ", ".join(self.uncertainty.parameters)
        n = len(principal_directions(self.uncertainty))
        return (
            f"{lo:g}-{hi:g} % to first order: the nominal +- {NormalDist().inv_cdf(hi / 100):.4g} sd from {n} runs "
            f"one sd along the principal axes of [uncertainty] ({names})"
        )

    def to_json(self) -> dict:
        """Parameters, log standard errors, samples, seed, band percentiles, source, clipped."""
        unc = self.uncertainty
        return {
            "parameters": list(unc.parameters),
            "log_standard_errors": [float(x) for x in unc.log_standard_errors],
            "correlations": None if unc.correlations is None else [list(map(float, r)) for r in unc.correlations],
            "samples": len(self.samples),
            "seed": int(unc.seed),
            "band_percentiles": list(self.percentiles),
            "source": unc.source,
            "coupling_inertia_clipped": len(self.clipped),
        }


def draw(dyn: Dynamics, unc: Uncertainty, path: str = "<python>") -> Posterior:
    """The ``unc.samples`` parameter sets of ``[uncertainty]`` about the [dynamics] ``dyn`` (the module's
    description), deterministic by ``unc.seed``."""
    check_parameters(dyn, unc, path)
    names = tuple(unc.parameters)
    logs = log_draws(unc)
    made = [sample_dynamics(dyn, names, row) for row in logs]
    return Posterior(unc, dyn, logs, tuple(d for d, _ in made), tuple(i for i, (_, c) in enumerate(made) if c))


def posterior(problem: Problem) -> Posterior | None:
    """The parameter samples of ``problem`` (:func:`draw`), or None without ``[uncertainty]`` or [dynamics]."""
    if problem.uncertainty is None or problem.dynamics is None:
        return None
    return draw(problem.dynamics, problem.uncertainty, problem.path)


def _as_number(x, sense: str) -> float:
    """A sample's value as a number to rank: None (the quantity does not exist: an infinite gain margin, no
    crossover) as +inf, as :class:`~synth.checks.Check` reads it (passing a lower limit, failing an upper
    one); NaN (a diverged run) as the adverse infinity."""
    if x is None:
        return math.inf
    x = float(x)
    if math.isnan(x):
        return -math.inf if sense == ">=" else math.inf
    return x


def _percentile(ordered: list, p: float) -> float:
    """numpy's linear percentile of sorted numbers, infinities kept (inf between inf and inf)."""
    pos = p / 100.0 * (len(ordered) - 1)
    i = int(math.floor(pos))
    j = min(i + 1, len(ordered) - 1)
    a, b, w = ordered[i], ordered[j], pos - i
    if a == b or w == 0:
        return a
    if math.isinf(a) or math.isinf(b):
        return b if w > 0 and math.isinf(b) else a
    return a + (b - a) * w


def percentile_band(values, percentiles=(5.0, 95.0), sense: str = "<=") -> tuple[float, float] | None:
    """(low, high): the ``percentiles`` of ``values`` (numpy's linear interpolation), None and NaN read by
    ``sense`` (None as +inf; NaN as the adverse infinity); None when there are no values."""
    ordered = sorted(_as_number(x, sense) for x in values)
    if not ordered:
        return None
    lo, hi = percentiles
    return _percentile(ordered, float(lo)), _percentile(ordered, float(hi))


def quantiles(percentiles=(5.0, 95.0)) -> tuple[float, float]:
    """The standard normal's quantiles z of the band's percentiles (-1.645, 1.645 for 5-95 %)."""
    lo, hi = percentiles
    return NormalDist().inv_cdf(float(lo) / 100.0), NormalDist().inv_cdf(float(hi) / 100.0)


def linear_band(
    nominal, values, percentiles=(5.0, 95.0), sense: str = "<=", floor: float | None = None, period: float | None = None
) -> tuple[float, float] | None:
    """(low, high): the first-order band nominal + z_p s (the module's description), s^2 the sum of the squared
    changes ``values`` - ``nominal`` (each value the figure of the run one standard deviation along one
    principal axis, :func:`principal_directions`).

    None when the nominal is None (the figure does not apply). A run whose value is None or NaN (a diverged
    run), or a NaN nominal, makes the band's adverse end that infinity (as :func:`percentile_band` reads them),
    the favourable end staying the finite runs'. ``floor``: neither end below it (a figure that cannot be
    negative, as a peak or an error's magnitude). ``period``: an angle's changes taken within half a period
    (a phase lag in 0-360 deg).
    """
    if nominal is None:
        return None
    adverse = -math.inf if sense == ">=" else math.inf
    m0 = float(nominal)
    if math.isnan(m0):
        return adverse, adverse
    diffs, broken = [], False
    for v in values:
        if v is None or math.isnan(float(v)) or math.isinf(float(v)):
            broken = True
            continue
        d = float(v) - m0
        if period is not None:
            d = (d + period / 2) % period - period / 2
        diffs.append(d)
    s = math.sqrt(sum(d * d for d in diffs))
    z_lo, z_hi = quantiles(percentiles)
    lo, hi = m0 + z_lo * s, m0 + z_hi * s
    if floor is not None:
        lo, hi = max(floor, lo), max(floor, hi)
    if broken:
        lo, hi = (adverse, hi) if sense == ">=" else (lo, adverse)
    return lo, hi


def _ends(sense: str, limit: float, lo: float, hi: float) -> tuple[float, float]:
    """(adverse, favourable) ends of the band [lo, hi] against ``limit`` for ``sense``."""
    if sense == ">=":
        return lo, hi
    if sense == "<=":
        return hi, lo
    if sense == "|<=|":
        return max(abs(lo), abs(hi)), (0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi)))
    far = lo if abs(lo - limit) >= abs(hi - limit) else hi  # "=="
    return far, (limit if lo <= limit <= hi else (lo if abs(lo - limit) < abs(hi - limit) else hi))


def _span(lo: float, hi: float, unit: str) -> str:
    """ "27.1-33.4 deg" (" to " when an end is negative): the band in the engineering unit."""
    (a, b), shown = display(np.array([lo, hi]), unit) if unit != "1" else (np.array([lo, hi]), "")
    text = lambda v: "inf" if v == math.inf else ("-inf" if v == -math.inf else f"{v:.4g}")  # noqa: E731
    sep = " to " if (a < 0 or b < 0) else "-"
    return f"{text(a)}{sep}{text(b)}" + (f" {shown}" if shown else "")


@dataclass(frozen=True)
class BandedCheck(Check):
    """A requirement checked on the nominal (``value``) and on every parameter sample (``band``).

    Attributes
    ----------
    band : (low, high) of the samples' values, SI as ``value`` (None: not sampled, e.g. the identified
        [plant]'s loop; the verdict is then the nominal's)
    percentiles : the band's percentiles
    samples : how many samples the band is of (0 for a linearised band)
    samples_passed : how many of them meet the limit
    method : how the band was computed, "samples" or "linearised" (:data:`BAND_METHODS`)
    directions : the principal axes a linearised band was run along (0 for a sampled one)
    caveat : why a linearised band may be poor here ("" when nothing says so), e.g. a limit reached
    refined : a linearised band whose ends were simulated at the band's ends along the gradient (near the
        limit: :func:`synth.dynamics.simulate.refine`), not extrapolated
    """

    band: tuple | None = None
    percentiles: tuple = (5.0, 95.0)
    samples: int = 0
    samples_passed: int = 0
    method: str = "samples"
    directions: int = 0
    caveat: str = ""
    refined: bool = False

    @property
    def nominal_passed(self) -> bool:
        """The nominal meets the limit (:attr:`Check.passed` of the value alone)."""
        return super().passed

    @property
    def verdict(self) -> str:
        """ "passed" (the band's adverse side and the nominal pass), "failed" (its favourable side and the
        nominal fail) or "uncertain" (the band straddles the limit); the nominal's without a band."""
        nominal = self.nominal_passed
        if self.band is None:
            return "passed" if nominal else "failed"
        adverse, favourable = _ends(self.sense, self.limit, *self.band)
        if nominal and bool(meets(self.sense, adverse, self.limit, self.tolerance)):
            return "passed"
        if not nominal and not bool(meets(self.sense, favourable, self.limit, self.tolerance)):
            return "failed"
        return "uncertain"

    @property
    def passed(self) -> bool:
        """The verdict is "passed"."""
        return self.verdict == "passed"

    ok = passed

    @property
    def status(self) -> str:
        """``"FAIL"``, ``"UNCERTAIN"``, ``"active"`` or ``"ok"``."""
        v = self.verdict
        if v == "uncertain":
            return "UNCERTAIN"
        return "FAIL" if v == "failed" else ("active" if self.active else "ok")

    def band_text(self) -> str:
        """ "27.1-33.4 deg (5-95 %)", or "" without a band."""
        if self.band is None:
            return ""
        lo, hi = self.band
        how = ", linearised" if self.method == "linearised" else ""
        return f"{_span(lo, hi, self.unit)} ({self.percentiles[0]:g}-{self.percentiles[1]:g} %{how})"

    def to_json(self) -> dict:
        """:meth:`Check.to_json` with ``band`` ([low, high], SI as ``value``, or None), ``verdict``,
        ``nominal_ok``, ``band_percentiles``, ``samples``, ``samples_passed``, ``band_method`` ("samples" or
        "linearised"; None without a band) and ``band_directions`` (the axes of a linearised band, else 0)."""
        out = super().to_json()
        out.update(
            band=None if self.band is None else [float(self.band[0]), float(self.band[1])],
            verdict=self.verdict,
            nominal_ok=self.nominal_passed,
            band_percentiles=[float(p) for p in self.percentiles],
            samples=self.samples,
            samples_passed=self.samples_passed,
            band_method=None if self.band is None else self.method,
            band_directions=self.directions,
            band_caveat=self.caveat or None,
            band_refined=self.refined,
        )
        return out

    def cells(self) -> list:
        """:meth:`Check.cells` with the band after the value and the verdict as the result."""
        row = super().cells()
        if self.band is not None:
            row[1] = f"{row[1]} [{self.band_text()}]"
        row[4] = self.status
        return row

    def describe(self) -> str:
        """One line: the verdict, the requirement, the band and the limit (e.g. "uncertain: phase margin
        27.1-33.4 deg (5-95 %) straddles 29.9 deg")."""
        if self.band is None:
            return super().describe()
        label = self.name.split(":")[0].replace("_", " ")
        limit = fmt(self.limit, self.unit, 4) if self.unit != "1" else f"{self.limit:g}"
        nominal = "passes" if self.nominal_passed else "fails"
        if self.method == "linearised":
            caveat = f"; {self.caveat}" if self.caveat else ""
            how = "its ends simulated along its gradient" if self.refined else "to first order"
            tail = f" ({how}, {self.directions} axes of [uncertainty]; nominal {nominal}{caveat})"
        else:
            tail = f" ({self.samples_passed} of {self.samples} samples pass; nominal {nominal})"
        v = self.verdict
        if v == "uncertain":
            return f"uncertain: {label} {self.band_text()} straddles {limit}{tail}"
        if v == "failed":
            side = {">=": "below", "<=": "above"}.get(self.sense, "outside")
            return f"failed: {label} {self.band_text()} {side} {limit}{tail}"
        return f"passed: {label} {self.band_text()} within {self.sense} {limit}"


def banded(check: Check, values, percentiles=(5.0, 95.0)) -> BandedCheck:
    """``check`` (the nominal) with the band of the samples' ``values`` of the same requirement (None: not
    sampled)."""
    fields = {k: getattr(check, k) for k in Check.__dataclass_fields__}
    if values is None:
        return BandedCheck(**fields, percentiles=tuple(percentiles))
    values = list(values)
    band = percentile_band(values, percentiles, check.sense)
    good = sum(1 for v in values if Check(**dict(fields, value=v)).passed)
    return BandedCheck(**fields, band=band, percentiles=tuple(percentiles), samples=len(values), samples_passed=good)


def banded_linear(
    check: Check, band, directions: int, percentiles=(5.0, 95.0), caveat: str = "", refined: bool = False
) -> BandedCheck:
    """``check`` (the nominal) with a linearised ``band`` ((low, high), :func:`linear_band`; None: none) of
    ``directions`` axes, its ``caveat``, and whether its ends were simulated (``refined``)."""
    fields = {k: getattr(check, k) for k in Check.__dataclass_fields__}
    return BandedCheck(
        **fields,
        band=None if band is None else (float(band[0]), float(band[1])),
        percentiles=tuple(percentiles),
        method="linearised",
        directions=int(directions),
        caveat=caveat,
        refined=refined,
    )
