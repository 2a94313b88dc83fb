"""Calibration as estimation: the physical plant of the ACFS fitted by maximum a posteriori (issue 20).

The plant's parameters are physical quantities, each with a prior from the parts (``[priors]``): the
input inertia J1 of Eq. 44, the drive's speed loop k_v and its command filter (Km, Tm, xi_m of Eq. 52),
viscous friction mu1 and mu2, and, as the data demand them, a compliant element between the drive body
and the LSM input body (``coupling_stiffness``, ``coupling_damping``, ``coupling_inertia``: a two-mass
mode) and the force sensor's filter (``sensor_time_constant``). G1 is :func:`synth.loop.g1_polynomials`;
K_t = R K_ACFS(0) comes from the design the data were measured on and is the only thing a new design
changes (with J2): no parameter is derived from K_t.

MAP in the natural logs x of the parameters, within physical bounds:

    minimise  sum_f (log|G1/H| / s_d)^2 + (arg(G1/H) / s_d)^2  +  ((log G1(0) - log G1_static(0)) / s_s)^2
              + sum_i ((x_i - ln p0_i) / s_i)^2

with s_d = DATA_ACCURACY (1 % and 0.57 deg), s_s = STATIC_ACCURACY (a measured static error) and
s_i = ln(spread_i) the prior's log standard deviation. The posterior covariance of x is (J^T J)^-1 of
these stacked, weighted residuals at the optimum (Laplace). A parameter is identified when its
posterior standard deviation is below IDENTIFIED_FRACTION of its prior's; the others are left at their
priors and the identified ones fitted again. Structures (the rigid input or the two-mass mode, with
or without a sensor filter) are compared by their data misfit, their prior cost and a penalty for the
parameters it fits: AIC = chi2 + 2 k, BIC = chi2 + k ln n, and the score used to choose,
chi2 + prior cost + k ln n (BIC on the MAP objective).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from synth import jit, loop, units
from synth.errors import ProblemError
from synth.frequency.transfer import torsional_stiffness
from synth.model.design import Design
from synth.problem.schema import SECTIONS
from synth.problem.types import Dynamics, Problem
from synth.problem.values import shown, suggest

#: The parameters of the rigid input (a speed loop on J1), then of each optional element. mu1 (the drive
#: body's viscous friction) enters G1 only as k_v + mu1: it is kept at the file's value and its error is
#: carried by k_v (fitted separately, its spread would be the prior's along a direction the data do fix).
BASE = ("motor_gain", "motor_time_constant", "motor_damping", "speed_loop_gain", "J1", "mu2")
ELEMENTS = {
    "coupling": ("coupling_inertia", "coupling_stiffness", "coupling_damping"),
    "sensor": ("sensor_time_constant",),
}
#: The structures compared, by name: the elements each adds to BASE.
STRUCTURES = {
    "rigid": (),
    "rigid+sensor": ("sensor",),
    "two_mass": ("coupling",),
    "two_mass+sensor": ("coupling", "sensor"),
}
#: Physical bounds of every parameter a MAP fit may move (SI).
BOUNDS = {
    "motor_gain": (1e-4, 1e3),
    "motor_time_constant": (1e-4, 0.5),
    "motor_damping": (5e-3, 5.0),
    "speed_loop_gain": (1e-3, 1e5),
    "J1": (1e-5, 1e3),
    "mu2": (1e-6, 1e3),
    "coupling_inertia": (1e-7, 1e2),
    "coupling_stiffness": (1e-2, 1e8),
    "coupling_damping": (1e-7, 1e4),
    "sensor_time_constant": (1e-5, 10.0),
}
#: The data's assumed accuracy (log gain and phase in rad), as in :mod:`synth.frequency.calibrate`.
DATA_ACCURACY = 0.01
#: A measured static error fixes G1(0) within this (relative): 0.5 N read to about 0.05 N.
STATIC_ACCURACY = 0.1
#: Identified: the posterior standard deviation of the log below this fraction of the prior's.
IDENTIFIED_FRACTION = 0.5
#: The spread (a factor at one standard deviation) of a parameter [priors] does not name: its centre is
#: the file's [dynamics] value.
DEFAULT_SPREAD = 10.0
#: How many prior standard deviations away a value is called forced by the data.
FORCED_Z = 2.0
#: The measurement that would settle each parameter, for the report.
SETTLES = {
    "motor_gain": "the drive's command scaling (speed per command unit) from its manual or a no-load run",
    "motor_time_constant": "the drive's speed-reference filter setting (its commissioning tool)",
    "motor_damping": "the drive's speed-reference filter setting (its commissioning tool)",
    "speed_loop_gain": "the drive's own speed-loop response (its commissioning tool's Bode plot)",
    "J1": "an acceleration run of the drive side alone (torque over angular acceleration)",
    "mu2": (
        "a swept sine at two amplitudes: a Coulomb friction's describing function moves the zero as 1/amplitude, "
        "a viscous mu2 does not"
    ),
    "coupling_inertia": "the parts' masses and drawings (the LSM input body and what moves with it)",
    "coupling_stiffness": (
        "a swept sine of the drive side's speed against the LSM input's angle to 50 Hz with the reel held "
        "(the compliant element's pole and zero)"
    ),
    "coupling_damping": "the same sweep (the zero k_c / c_c)",
    "sensor_time_constant": "a step of the force sensor alone, or its amplifier's filter setting",
}


@dataclass(frozen=True)
class Prior:
    """A prior of one parameter: log-normal with median ``value`` (SI) and ``spread`` (the factor at one
    standard deviation, > 1), and where it comes from."""

    name: str
    value: float
    spread: float
    source: str

    @property
    def log_sd(self) -> float:
        return math.log(self.spread)

    def to_json(self) -> dict:
        return {"value": self.value, "spread": self.spread, "log_sd": self.log_sd, "source": self.source}


def read_priors(problem: Problem) -> dict:
    """The ``[priors]`` of a problem: {name: Prior}; each entry a table ``{value = "...", spread = 2.0,
    source = "..."}`` (value with units, of the [dynamics] key's kind; spread a factor above 1). A
    ProblemError names the file and the key of anything else."""
    table = problem.extras.get("priors")
    if table is None:
        return {}
    out = {}
    for name, entry in table.items():
        key = f"priors.{name}"
        if name not in BOUNDS:
            raise ProblemError(
                problem.path, key, f"one of {', '.join(BOUNDS)}{suggest(name, tuple(BOUNDS))}", shown(name)
            )
        if not isinstance(entry, dict) or set(entry) - {"value", "spread", "source"} or "value" not in entry:
            raise ProblemError(
                problem.path,
                key,
                '{ value = "<number with units>", spread = <factor > 1>, source = "..." }',
                shown(entry),
            )
        spec = SECTIONS["dynamics"][name]
        kind = spec.units_kind or "float"
        what = units.describe(kind) if spec.units_kind else "a number"
        if isinstance(entry["value"], bool):
            raise ProblemError(problem.path, f"{key}.value", what, shown(entry["value"]))
        try:
            value = float(units.to_si(entry["value"], kind)) if spec.units_kind else float(entry["value"])
        except (TypeError, ValueError) as exc:
            raise ProblemError(problem.path, f"{key}.value", what, shown(entry["value"])) from exc
        lo, hi = BOUNDS[name]
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ProblemError(
                problem.path, f"{key}.value", f"between {lo:g} and {hi:g} (SI, {spec.si_unit()})", shown(entry["value"])
            )
        spread = entry.get("spread", DEFAULT_SPREAD)
        if isinstance(spread, bool) or not isinstance(spread, (int, float)) or not (1.0 < spread <= 1e3):
            raise ProblemError(problem.path, f"{key}.spread", "a factor above 1 and at most 1000", shown(spread))
        source = entry.get("source", "")
        if not isinstance(source, str):
            raise ProblemError(problem.path, f"{key}.source", "a string", shown(source))
        out[name] = Prior(name, value, float(spread), source)
    return out


def names_of(structure: str) -> tuple:
    """The parameters of a structure (:data:`STRUCTURES`)."""
    return BASE + tuple(n for e in STRUCTURES[structure] for n in ELEMENTS[e])


def priors_for(structure: str, priors: dict, base: Dynamics) -> dict | None:
    """A prior for every parameter of ``structure``: the given one, or the file's [dynamics] value with
    :data:`DEFAULT_SPREAD`; None when a parameter has neither (the structure is not tried)."""
    out = {}
    for name in names_of(structure):
        if name in priors:
            out[name] = priors[name]
            continue
        value = getattr(base, name, None)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            return None
        out[name] = Prior(
            name, float(value), DEFAULT_SPREAD, f"the file's [dynamics] value, spread x{DEFAULT_SPREAD:g}"
        )
    return out


def missing_priors(structure: str, priors: dict, base: Dynamics) -> list:
    """The parameters of ``structure`` with neither a prior nor a positive [dynamics] value (why
    :func:`priors_for` does not try it)."""
    out = []
    for name in names_of(structure):
        value = getattr(base, name, None)
        if name not in priors and (not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0):
            out.append(name)
    return out


def dynamics_of(base: Dynamics, structure: str, values: dict) -> Dynamics:
    """``base`` with ``values`` set and the elements ``structure`` lacks removed (rigid: no coupling; no
    sensor filter: 0)."""
    elements = STRUCTURES[structure]
    changes = dict(values)
    if "coupling" not in elements:
        changes.update(coupling_stiffness=None, coupling_damping=0.0, coupling_inertia=None)
    if "sensor" not in elements:
        changes["sensor_time_constant"] = 0.0
    return dataclasses.replace(base, **changes)


def response(dyn: Dynamics, k_t: float, R: float, freq_hz) -> np.ndarray:
    """G1(j 2 pi f) of a [dynamics] (:func:`synth.loop.g1_polynomials`)."""
    num, den = loop.g1_polynomials(dyn, k_t, R)
    s = 2j * math.pi * np.asarray(freq_hz, float)
    return np.polyval(num, s) / np.polyval(den, s)


@dataclass(frozen=True)
class MapFit:
    """One structure's MAP fit.

    Attributes
    ----------
    structure : its name;  names : its parameters;  fitted : those fitted (identified), the rest at priors
    dynamics : the calibrated [dynamics]
    priors : {name: Prior}
    values : {name: SI value}
    log_sd : {name: posterior standard deviation of ln value} (the prior's for a parameter left at it)
    correlations : {name: {name: r}} of the fitted ones
    identified : {name: bool};  reasons : {name: str}
    z : {name: (ln value - ln prior) / prior log sd}
    chi2 : the data misfit (weighted sum of squares);  prior_cost : the priors' sum of squares (with a
        coupling, the drive body's too: :func:`drive_body_prior`)
    n_data : residuals of the data;  k : parameters fitted (the penalty's count);  n_identified : of them
        identified
    aic, bic, score : chi2 + 2k, chi2 + k ln n, chi2 + prior_cost + k ln n
    max_gain_error, max_phase_error_deg : of G1 over the band
    forced : statements of the values the data push beyond FORCED_Z prior standard deviations
    """

    structure: str
    names: tuple
    fitted: tuple
    dynamics: Dynamics
    priors: dict
    values: dict
    log_sd: dict
    correlations: dict
    identified: dict
    reasons: dict
    z: dict
    chi2: float
    prior_cost: float
    n_data: int
    k: int
    n_identified: int
    aic: float
    bic: float
    score: float
    max_gain_error: float
    max_phase_error_deg: float
    forced: tuple

    def to_json(self) -> dict:
        return {
            "structure": self.structure,
            "parameters": list(self.names),
            "fitted": list(self.fitted),
            "chi2": self.chi2,
            "prior_cost": self.prior_cost,
            "residuals": self.n_data,
            "parameters_fitted": self.k,
            "identified": self.n_identified,
            "aic": self.aic,
            "bic": self.bic,
            "score": self.score,
            "max_gain_error": self.max_gain_error,
            "max_phase_error_deg": self.max_phase_error_deg,
            "forced": list(self.forced),
        }


_RESIDUALS: dict = {}


def _structured(structure: str, values: dict, mu1):
    """The attributes :func:`synth.loop.g1_coefficients` reads for ``structure``: ``values`` (numbers, arrays or
    CasADi symbols), mu1, and the elements the structure lacks marked absent (no coupling, no sensor filter)."""
    elements = STRUCTURES[structure]
    return SimpleNamespace(
        **values,
        mu1=mu1,
        **({} if "coupling" in elements else {"coupling_stiffness": None}),
        **({} if "sensor" in elements else {"sensor_time_constant": 0.0}),
    )


def _residual_function(structure: str, m: int) -> ca.Function:
    """The data residuals of a structure at ``m`` frequencies and their exact Jacobian (CasADi, compiled to C
    where a compiler works), in the logs of all its parameters. Inputs: x (names_of(structure)), w (rad/s,
    m), the target's log gain and phase (m each), K_t, R, mu1 (kept, not fitted). Outputs:
    r = [log|G1| - log|H| (m), arg(G1 / H) (m), log G1(0)] and dr/dx."""
    key = (structure, m)
    fn = _RESIDUALS.get(key)
    if fn is not None:
        return fn
    names = names_of(structure)
    x = ca.SX.sym("x", len(names))
    w, lg, ph = ca.SX.sym("w", m), ca.SX.sym("log_gain", m), ca.SX.sym("phase", m)
    k_t, R, mu1 = ca.SX.sym("k_t"), ca.SX.sym("R"), ca.SX.sym("mu1")
    dyn = _structured(structure, {n: ca.exp(x[i]) for i, n in enumerate(names)}, mu1)
    num, den = loop.g1_coefficients(dyn, k_t, R)
    nr, ni = loop.at_jw(num, w)
    dr, di = loop.at_jw(den, w)
    gain = 0.5 * ca.log(nr**2 + ni**2) - 0.5 * ca.log(dr**2 + di**2) - lg
    # arg(N conj(D) e^{-j phase}): the phase of G1 / H without wrapping for misfits below 180 deg
    pr, pi_ = nr * dr + ni * di, ni * dr - nr * di
    c, sn = ca.cos(ph), ca.sin(ph)
    phase = ca.atan2(pi_ * c - pr * sn, pr * c + pi_ * sn)
    r = ca.vertcat(gain, phase, ca.log(num[-1] / den[-1]))
    f = ca.Function(
        f"g1_residual_{structure.replace('+', '_')}_{m}",
        [x, w, lg, ph, k_t, R, mu1],
        [r, ca.densify(ca.jacobian(r, x))],
    )
    fn = _RESIDUALS[key] = (jit.compiled(f) if jit.enabled() else None) or f
    return fn


class _Evaluator:
    """One residual function (:func:`_residual_function`) evaluated at many x with the rest of its inputs fixed:
    CasADi reads and writes numpy buffers (a FunctionBuffer, no conversion to and from DM per call: a tenth of the
    time of ``fn(...)``), the same numbers. One per :func:`_solve` (its buffers are its own: not shared by threads).
    """

    def __init__(self, fn: ca.Function, x0, fixed: tuple):
        self.ins = [np.array(x0, float)] + [np.array(np.ravel(a), float) for a in fixed]
        self.r = np.empty(fn.nnz_out(0))
        self.jac = np.empty(fn.nnz_out(1))
        self.shape = (fn.size1_out(1), fn.size2_out(1))
        self.buf, self.run = fn.buffer()
        # the ignores: casadi's stub asks for the byte size its SWIG wrapper takes from the memoryview itself,
        # and numpy's stub gives ndarray the buffer protocol only for Python >= 3.12
        for i, b in enumerate(self.ins):
            self.buf.set_arg(i, memoryview(b))  # type: ignore[call-arg, arg-type]  # wrong stubs: see above
        for i, b in enumerate((self.r, self.jac)):
            self.buf.set_res(i, memoryview(b))  # type: ignore[call-arg, arg-type]  # wrong stubs: see above

    def __call__(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(r, dr/dx) at x: views of the buffers, overwritten by the next call (copy what is kept)."""
        self.ins[0][:] = x
        self.run()
        return self.r, self.jac.reshape(self.shape, order="F")


def drive_body_prior(priors: dict) -> tuple[float, float] | None:
    """(ln value, log sd) of the drive body's inertia J1 - coupling_inertia: Eq. 44's motor side (motor, brake,
    reducer), the priors' J1 less their coupling_inertia with J1's spread (None without a coupling). Without
    it the drive body could vanish: a basin of Eq. 60 puts nearly all of J1 beyond the compliant element."""
    if "coupling_inertia" not in priors or "J1" not in priors:
        return None
    j1, j_i = priors["J1"].value, priors["coupling_inertia"].value
    return (math.log(j1 - j_i), priors["J1"].log_sd) if j1 > j_i else None


def _drive_row(x_j1, x_ji, body):
    """The drive body's prior residual and its derivatives in ln J1 and ln J_i."""
    j1, j_i = math.exp(x_j1), math.exp(x_ji)
    j_d = max(j1 - j_i, 1e-3 * j1)
    mu_d, sd_d = body
    return (math.log(j_d) - mu_d) / sd_d, j1 / j_d / sd_d, -j_i / j_d / sd_d


def _solve(base, structure, names, priors, fixed, f, h, k_t, R, acc, starts):
    """The MAP optimum of ``names`` (the rest at ``fixed``); ``acc`` = (data accuracy, static DC gain or None).
    Returns (x, data residual, residual, dynamics of x, result)."""
    accuracy, static_dc = acc
    lo = np.log([BOUNDS[n][0] for n in names])
    hi = np.log([BOUNDS[n][1] for n in names])
    mu = np.log([priors[n].value for n in names])
    sd = np.array([priors[n].log_sd for n in names])

    every = names_of(structure)

    def dyn_of(x):
        return dynamics_of(base, structure, {n: float(math.exp(v)) for n, v in zip(every, full(x))})

    fn = _residual_function(structure, len(f))
    m = len(f)
    w, lg, ph = 2 * math.pi * f, np.log(np.abs(h)), np.angle(h)
    cols = [every.index(n) for n in names]
    fixed_x = np.array([math.log(fixed[n]) if n in fixed else 0.0 for n in every])

    def full(x):
        xf = fixed_x.copy()
        xf[cols] = x
        if "coupling_inertia" in every:  # the drive body keeps an inertia
            i, j = every.index("coupling_inertia"), every.index("J1")
            xf[i] = min(xf[i], xf[j] + math.log(0.999))
        return xf

    evaluate = _Evaluator(fn, fixed_x, (w, lg, ph, k_t, R, base.mu1))

    def data_and_jacobian(x):
        r, jac = evaluate(full(x))
        jac = jac[:, cols]
        res = [r[: 2 * m] / accuracy]
        jacs = [jac[: 2 * m] / accuracy]
        if static_dc is not None:
            res.append(np.array([(r[2 * m] - math.log(static_dc)) / STATIC_ACCURACY]))
            jacs.append(jac[2 * m :] / STATIC_ACCURACY)
        return np.concatenate(res), np.vstack(jacs)

    memo: dict = {}

    def data_and_jacobian_memo(x):
        key = x.tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = data_and_jacobian(x)
        return memo[key]

    def data_residual(x):
        return data_and_jacobian_memo(x)[0]

    body = drive_body_prior(priors) if "coupling_inertia" in every else None
    i_j1, i_ji = (every.index("J1"), every.index("coupling_inertia")) if body is not None else (0, 0)

    def residual(x):
        rows = [data_residual(x), (x - mu) / sd]
        if body is not None:
            xf = full(x)
            rows.append(np.array([_drive_row(xf[i_j1], xf[i_ji], body)[0]]))
        return np.concatenate(rows)

    def jacobian(x):
        rows = [data_and_jacobian_memo(x)[1], np.diag(1 / sd)]
        if body is not None:
            xf = full(x)
            _, d1, di = _drive_row(xf[i_j1], xf[i_ji], body)
            row = np.zeros((1, len(names)))
            for col, d in ((i_j1, d1), (i_ji, di)):
                if col in cols:
                    row[0, cols.index(col)] = d
            rows.append(row)
        return np.vstack(rows)

    residual.jacobian = jacobian  # the exact Jacobian travels with it

    if not starts:  # the functions only
        return np.zeros(len(names)), data_residual, residual, dyn_of, None

    def run(x0, max_nfev):
        return least_squares(
            residual,
            x0,
            jac=jacobian,
            bounds=(lo, hi),
            x_scale=1.0,
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-10,
            max_nfev=max_nfev,
        )

    # a race: every start a few iterations, the best RACE_KEPT of them on to convergence
    firsts = []
    for start in starts:
        x0 = np.clip(np.log([start.get(n, priors[n].value) for n in names]), lo + 1e-9, hi - 1e-9)
        firsts.append(run(x0, RACE_ITERATIONS) if len(starts) > RACE_KEPT else None)
        if firsts[-1] is None:
            firsts[-1] = run(x0, MAX_ITERATIONS)
    if len(starts) > RACE_KEPT:
        leaders = sorted(firsts, key=lambda r: r.cost)[:RACE_KEPT]
        firsts = [r if r.status != 0 else run(r.x, MAX_ITERATIONS) for r in leaders]
    best = min(firsts, key=lambda r: r.cost)
    return np.array(best.x), data_residual, residual, dyn_of, best


#: The starts of one fit race RACE_ITERATIONS iterations each; the best RACE_KEPT go on to MAX_ITERATIONS.
RACE_ITERATIONS = 8
RACE_KEPT = 2
MAX_ITERATIONS = 300
#: Candidates screened (the MAP objective evaluated at once, vectorised) and how many of the best are
#: refined by least squares beside the given starts.
SCREENED = 1000
REFINED = 2
#: The screened box: +- this many prior standard deviations; the seed of its Latin hypercube.
SCREEN_WIDTH = 2.0
SCREEN_SEED = 0


def _screened(base, structure, names, priors, f, h, k_t, R, acc, starts) -> list:
    """The given starts and the REFINED best of SCREENED candidates: a Latin hypercube over +-SCREEN_WIDTH prior
    standard deviations (seeded), each scored by the MAP objective in one vectorised evaluation of G1
    (:func:`synth.loop.g1_coefficients` on arrays); the objective of a two-mass structure has local minima."""
    accuracy, static_dc = acc
    rng = np.random.default_rng(SCREEN_SEED)
    n = len(names)
    cells = np.array([rng.permutation(SCREENED) for _ in range(n)]).T
    u = (cells + rng.random((SCREENED, n))) / SCREENED
    mu = np.log([priors[nm].value for nm in names])
    sd = np.array([priors[nm].log_sd for nm in names])
    lo = np.log([BOUNDS[nm][0] for nm in names])
    hi = np.log([BOUNDS[nm][1] for nm in names])
    x = np.clip(mu + (2 * u - 1) * SCREEN_WIDTH * sd, lo, hi)  # (candidates, names)
    values = {nm: np.exp(x[:, i]) for i, nm in enumerate(names)}
    if "coupling_inertia" in values:
        values["coupling_inertia"] = np.minimum(values["coupling_inertia"], 0.999 * values["J1"])
    num, den = loop.g1_coefficients(_structured(structure, values, base.mu1), k_t, R)
    w = 2 * math.pi * np.asarray(f, float)[None, :]

    def at(c):  # each candidate's polynomial (a row) at every frequency (a column)
        re, im = loop.at_jw([np.reshape(coef, (-1, 1)) for coef in c], w)
        return re + 1j * im

    with np.errstate(all="ignore"):
        ratio = at(num) / at(den) / np.asarray(h, complex)[None, :]
        cost = np.sum((np.log(np.abs(ratio)) ** 2 + np.angle(ratio) ** 2), axis=1) / accuracy**2
        if static_dc is not None:
            g0 = np.asarray(num[-1], float) / np.asarray(den[-1], float)
            cost = cost + (np.log(g0 / static_dc) / STATIC_ACCURACY) ** 2
        cost = cost + np.sum(((x - mu) / sd) ** 2, axis=1)
        body = drive_body_prior(priors) if "coupling_inertia" in values else None
        if body is not None:
            j_d = np.maximum(values["J1"] - values["coupling_inertia"], 1e-3 * values["J1"])
            cost = cost + ((np.log(j_d) - body[0]) / body[1]) ** 2
    cost = np.where(np.isfinite(cost), cost, np.inf)
    best = np.argsort(cost)[:REFINED]
    return list(starts) + [{nm: float(values[nm][k]) for nm in names} for k in best]


def _starts(structure: str, priors: dict, f, h, k_t: float | None = None) -> list:
    """The priors' centres, and starts read from the data's poles and zero (the complex pair as the two-mass
    mode or the command filter, the middle real pole as the sensor filter or, with the zero, as a compliant
    element in series with mu2)."""
    from synth.frequency.identify import fit as rational_fit  # lazy: only for the start points

    starts: list = [{}]
    try:
        ident = rational_fit(f, h, 1, 4)
    except (ValueError, np.linalg.LinAlgError):
        return starts
    pair = [p for p in ident.poles if p.imag > 1e-9 * abs(p)]
    real = sorted(-p.real for p in ident.poles if abs(p.imag) <= 1e-9 * abs(p) and p.real < 0)
    start: dict = {}
    if pair:
        wn, zeta = abs(pair[0]), -pair[0].real / abs(pair[0])
        if "coupling" in STRUCTURES[structure]:
            j_i = priors["coupling_inertia"].value
            start.update(coupling_stiffness=wn * wn * j_i, coupling_damping=max(2 * zeta * wn * j_i, 1e-6))
        else:
            start.update(motor_time_constant=1 / wn, motor_damping=max(zeta, 6e-3))
    if "sensor" in STRUCTURES[structure] and len(real) >= 2:
        start["sensor_time_constant"] = 1 / real[-1]
    if start:
        starts.append(start)
    zero = [-z.real for z in ident.zeros if abs(z.imag) <= 1e-9 * abs(z) and z.real < 0]
    if "coupling" in STRUCTURES[structure] and pair and zero and len(real) >= 2 and k_t is not None:
        # the compliant element in series with mu2: the zero K_t / mu2 and the middle real pole (k_c + K_t) / mu2,
        # the complex pair as the command filter, the input body light (its pole (c_c + mu2) / J_i above the band)
        mu2 = k_t / zero[0]
        wn, zeta = abs(pair[0]), -pair[0].real / abs(pair[0])
        starts.append(
            {
                "mu2": mu2,
                "coupling_stiffness": max(real[-1] * mu2 - k_t, 1e-2),
                "coupling_inertia": 0.1 * priors["coupling_inertia"].value,
                "motor_time_constant": 1 / wn,
                "motor_damping": max(zeta, 6e-3),
            }
        )
    return starts


def fit_map(
    design: Design,
    base: Dynamics,
    freq_hz,
    target,
    structure: str,
    priors: dict,
    static_dc: float | None = None,
    starts=(),
    accuracy: float = DATA_ACCURACY,
    screen: bool = True,
) -> MapFit:
    """The MAP fit of one structure to a frequency response (and a static DC gain), with its posterior.

    ``starts`` (dicts of values) are tried beside the priors' centres, the data's poles and the screened
    candidates; with ``screen`` False only they are (a structure that nests a fitted one starts from it).

    Pass 1 fits every parameter; the ones whose posterior spread stays above IDENTIFIED_FRACTION of the
    prior's are put back at their priors, and pass 2 fits the rest. ``priors``: :func:`priors_for`.
    """
    f = np.asarray(freq_hz, float)
    h = np.asarray(target, complex)
    k_t, R = torsional_stiffness(design), design.R
    names = names_of(structure)
    if screen:
        starts = _starts(structure, priors, f, h, k_t) + list(starts)
        starts = _screened(base, structure, names, priors, f, h, k_t, R, (accuracy, static_dc), starts)
    elif not starts:  # no screening asked, and nothing given: the priors' centres and the data's poles
        starts = _starts(structure, priors, f, h, k_t)
    acc = (accuracy, static_dc)
    x, data_res, res, _, _ = _solve(base, structure, names, priors, {}, f, h, k_t, R, acc, starts)
    post = _posterior(res, x)
    prior_sd = np.array([priors[n].log_sd for n in names])
    ratio = np.sqrt(np.diag(post)) / prior_sd
    fitted = tuple(n for n, r in zip(names, ratio) if r < IDENTIFIED_FRACTION)
    fixed = {n: priors[n].value for n in names if n not in fitted}
    n_data = len(data_res(x))
    score_all = 2 * _cost(res, x) + len(names) * math.log(n_data)
    kept_all = True
    if len(fitted) < len(names):  # the unidentified ones back at their priors, the rest fitted again
        start = {n: float(math.exp(v)) for n, v in zip(names, x) if n in fitted}
        x2, data_res2, res2, dyn_of2, _ = _solve(base, structure, fitted, priors, fixed, f, h, k_t, R, acc, [start])
        if 2 * _cost(res2, x2) + len(fitted) * math.log(n_data) <= score_all:
            kept_all = False
            data_res, res, dyn_of = data_res2, res2, dyn_of2
            # the marginal posterior of the fitted ones from pass 1: it carries the spread of those left at
            # their priors (the conditional one of pass 2 would not, and would be too narrow)
            idx = [names.index(n) for n in fitted]
            post2 = post[np.ix_(idx, idx)]
    if kept_all:  # at their priors they fit worse than the penalty saved: the data fix them in combination
        fitted, x2, post2 = names, x, post
        _, data_res, res, dyn_of, _ = _solve(base, structure, names, priors, {}, f, h, k_t, R, acc, [])
    dyn = dyn_of(x2)
    values = {n: float(getattr(dyn, n)) for n in names}
    sd2 = np.sqrt(np.clip(np.diag(post2), 0.0, None))
    log_sd, identified, reasons = {}, {}, {}
    for i, n in enumerate(names):
        if n in fitted:
            j = fitted.index(n)
            log_sd[n] = float(sd2[j])
            frac = sd2[j] / priors[n].log_sd
            identified[n] = bool(frac < IDENTIFIED_FRACTION)
            reasons[n] = f"posterior sd {sd2[j]:.3g} is {frac:.2f} of the prior's {priors[n].log_sd:.3g}" + (
                ""
                if identified[n]
                else ": the data fix it only in combination with others; put back at its prior, the score "
                "(chi2 + prior cost + k ln n) would be worse, so it stays fitted, not identified"
            )
        else:
            log_sd[n] = priors[n].log_sd
            identified[n] = False
            reasons[n] = (
                f"the data leave it near its prior (posterior sd {ratio[i]:.2f} of the prior's, at least "
                f"{IDENTIFIED_FRACTION:g}): kept at the prior {priors[n].value:.4g}"
            )
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = post2 / np.outer(sd2, sd2) if len(fitted) else post2
    corr = np.nan_to_num(np.clip(corr, -1.0, 1.0))
    if len(fitted):
        np.fill_diagonal(corr, 1.0)
    correlations = {a: {b: float(corr[i, j]) for j, b in enumerate(fitted)} for i, a in enumerate(fitted)}
    z = {n: (math.log(values[n]) - math.log(priors[n].value)) / priors[n].log_sd for n in names}
    r_data = data_res(x2)
    chi2 = float(r_data @ r_data)
    prior_cost = float(sum(v * v for v in z.values()))
    body = drive_body_prior(priors) if "coupling_inertia" in names else None
    z_body = None
    if body is not None:
        z_body = _drive_row(math.log(values["J1"]), math.log(values["coupling_inertia"]), body)[0]
        prior_cost += z_body * z_body
    k = len(fitted)
    model = response(dyn, k_t, R, f)
    ratio_c = model / h
    forced = tuple(_forced(n, values[n], priors[n], z[n], structure) for n in names if abs(z[n]) > FORCED_Z)
    if z_body is not None and body is not None and abs(z_body) > FORCED_Z:
        j_d = values["J1"] - values["coupling_inertia"]
        forced += (
            f"the drive body J1 - coupling_inertia = {j_d:.4g} kg*m^2 is {j_d / math.exp(body[0]):.3g} times its prior "
            f"{math.exp(body[0]):.4g} ({z_body:+.1f} prior sd; Eq. 44's motor side): forced by the split of J1 across "
            f"the compliant element; what would settle it: {SETTLES['J1']}",
        )
    return MapFit(
        structure=structure,
        names=names,
        fitted=fitted,
        dynamics=dyn,
        priors=priors,
        values=values,
        log_sd=log_sd,
        correlations=correlations,
        identified=identified,
        reasons=reasons,
        z=z,
        chi2=chi2,
        prior_cost=prior_cost,
        n_data=n_data,
        k=k,
        n_identified=sum(1 for n in names if identified[n]),
        aic=chi2 + 2 * k,
        bic=chi2 + k * math.log(n_data),
        score=chi2 + prior_cost + k * math.log(n_data),
        max_gain_error=float(np.max(np.abs(np.abs(ratio_c) - 1))),
        max_phase_error_deg=float(np.max(np.abs(np.degrees(np.angle(ratio_c))))),
        forced=forced,
    )


def _cost(res, x) -> float:
    r = res(x)
    return 0.5 * float(r @ r)


def _posterior(res, x) -> np.ndarray:
    """(J^T J)^-1 of the stacked weighted residuals at x: the Laplace covariance of the logs."""
    if len(x) == 0:
        return np.zeros((0, 0))
    jac = res.jacobian(x)
    return np.linalg.pinv(jac.T @ jac, rcond=1e-12, hermitian=True)


#: What in Eq. 60-like data each parameter answers to, for the statement of a forced value.
ANSWERS_TO = {
    "mu2": "the zero K_t / mu2",
    "sensor_time_constant": "the real pole 1 / tau_s",
    "speed_loop_gain": "the slow pole K_t / k_v and, with G1(0) held, the gain",
    "J1": "the real poles of J1 s^2 + (k_v + mu1 + mu2) s + K_t",
    "coupling_stiffness": "the real pole near (k_c + K_t) / mu2 (the compliant element in series with mu2)",
    "coupling_damping": "the zero k_c / c_c and the input body's pole (c_c + mu2) / J_i",
    "coupling_inertia": "the input body's pole (c_c + mu2) / J_i, above the band",
    "motor_time_constant": "the complex pair 1 / Tm",
    "motor_damping": "the damping of the complex pair",
    "motor_gain": "the gain",
}


def _forced(name: str, value: float, prior: Prior, z: float, structure: str) -> str:
    factor = value / prior.value
    unit = SECTIONS["dynamics"][name].si_unit("")
    unit = f" {unit}" if unit else ""
    return (
        f"{name} = {value:.4g}{unit} is {factor:.3g} times its prior {prior.value:.4g}{unit} ({z:+.1f} prior sd; "
        f"{prior.source or 'no source given'}): forced by {ANSWERS_TO.get(name, 'the data')}; "
        f"what would settle it: {SETTLES.get(name, 'a measurement of it alone')}"
    )


def compare(
    design: Design,
    base: Dynamics,
    freq_hz,
    target,
    priors: dict,
    static_dc: float | None = None,
    structures=None,
    accuracy: float = DATA_ACCURACY,
) -> list:
    """The MAP fit of each structure that has a prior for every parameter, best score first. The rigid
    structures go first; a two-mass structure also starts from the best rigid fit with its command-filter
    pair moved into the mode (the pair's frequency and damping on the prior coupling_inertia)."""
    fits: list = []
    for name in structures or STRUCTURES:
        pri = priors_for(name, priors, base)
        if pri is None:
            continue
        extra = [{n: v for n, v in m.values.items() if n in pri} for m in fits]  # a nested fit's optimum
        if "coupling" in STRUCTURES[name]:
            for rigid in [m for m in fits if "coupling" not in STRUCTURES[m.structure]]:
                start = {n: v for n, v in rigid.values.items() if n in pri}
                tm, zeta = rigid.values["motor_time_constant"], rigid.values["motor_damping"]
                j_i = pri["coupling_inertia"].value
                start.update(
                    coupling_inertia=j_i,
                    coupling_stiffness=j_i / tm**2,
                    coupling_damping=max(2 * zeta * j_i / tm, 1e-6),
                    motor_time_constant=pri["motor_time_constant"].value,
                    motor_damping=pri["motor_damping"].value,
                )
                extra.append(start)
        # a structure that adds the sensor filter to one fitted already starts from that optimum (the filter
        # at its prior): no screening
        nested = any(
            set(STRUCTURES[m.structure]) < set(STRUCTURES[name]) and "sensor" in STRUCTURES[name] for m in fits
        )
        if nested:
            extra = [
                {**{n: v for n, v in m.values.items() if n in pri}, "sensor_time_constant": tau}
                for m in fits
                if set(STRUCTURES[m.structure]) < set(STRUCTURES[name])
                for tau in (pri["sensor_time_constant"].value, 1e-4)
            ]
        fits.append(fit_map(design, base, freq_hz, target, name, pri, static_dc, extra, accuracy, screen=not nested))
    return sorted(fits, key=lambda m: m.score)
