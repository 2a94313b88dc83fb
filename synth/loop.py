"""The model loop as a requirement on the design: the window of K_ACFS(0) where it meets [verification].

model.md section 6b states the derivation.

The loop of the bandwidth check (paper section 5.3, Fig. 21) is L(s) = C(s) Gc(s) G1(s): the force
controller (Eq. 61-62) around the plant G1 of the drive and the LSM (Eq. 53, model.md section 5).
The design enters G1 only through its torsional stiffness at the working point, K_t = R K_ACFS(0)
(the reel radius R is the envelope's): the controller, the drive and the friction are the file's.
So every loop requirement of ``[verification]`` (least crossover frequency, gain and phase margins,
closed-loop stability, longest settling time 4 / |Re p| of the slowest closed-loop pole) is a
condition on one number, K_ACFS(0), and the set of stiffnesses that meet them all is a union of
intervals found once per problem (:func:`stiffness_window`). The registry
(:mod:`synth.requirements`) holds K_ACFS(0) inside that window (``loop_stiffness_min`` and
``loop_stiffness_max``): a smooth, exact constraint for the NLP, the dense check, every sweep point
and every Monte Carlo sample of an export, without margins on a frequency grid.

The margins are python-control's (``stability_margins``, the poles of the closed loop), as in
:mod:`synth.frequency.margins`, so a design inside the window passes verify's model loop. The window
is shrunk by :data:`INSIDE` (relative) so that a design on its edge passes with round-off to spare.

The polynomials here take floats only; :mod:`synth.frequency.transfer` and
:mod:`synth.dynamics.controller` build their transfer functions from them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synth.cache import cache_root, read_private_json, write_private_json

#: The window's edges are moved inwards by this fraction, so a design on an edge meets the margins.
INSIDE = 1e-5
#: Stiffnesses scanned for the window: this many per decade over :data:`SPAN` decades each side.
PER_DECADE = 8
SPAN = 4
#: The [verification] keys of the loop, in the order of :attr:`LoopWindow.binding`.
KEYS = ("bandwidth_min", "gain_margin_min", "phase_margin_min", "settling_time_max")


def controller_polynomials(P, D, N, zero_time, pole_time) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator (descending powers of s) of C(s) Gc(s) =
    [((P + D N) s + P N)(tau_z s + 1)] / [(s + N)(tau_p s + 1)]: the PD with incomplete derivative
    (Eq. 61) times the correction link (Eq. 62); force error (N) to speed command (rad/s)."""
    return np.convolve([P + D * N, P * N], [zero_time, 1.0]), np.convolve([1.0, N], [pole_time, 1.0])


def _add(a, b) -> list:
    n = max(len(a), len(b))
    a, b = [0.0] * (n - len(a)) + list(a), [0.0] * (n - len(b)) + list(b)
    return [x + y for x, y in zip(a, b)]


def g1_coefficients(dyn, k_t, R) -> tuple[list, list]:
    """Numerator and denominator of G1 (descending powers of s) for a torsional stiffness K_t (N*m/rad)
    and reel radius R (m), the reel held (model.md section 5):

    - ideal drive (Eq. 53): Km (mu2 s + K_t) / (R s Gm_den);
    - servo drive (``speed_loop_gain`` k_v), rigid input: k_v Km (mu2 s + K_t) / (R Gm_den D1), with
      D1 = J1 s^2 + (k_v + mu1 + mu2) s + K_t;
    - servo drive with a compliant element (``coupling_stiffness`` k_c, ``coupling_damping`` c_c) between the
      drive body J_d = J1 - J_i and the input body J_i = ``coupling_inertia``:
      k_v Km (mu2 s + K_t) (c_c s + k_c) / (R Gm_den D2), with
      D2 = (J_d s + mu1 + k_v) s Dm + (c_c s + k_c) (J_i s^2 + mu2 s + K_t), Dm = J_i s^2 + (c_c + mu2) s + k_c + K_t
      (D2 -> k_c D1 as k_c -> infinity);

    and a force sensor with a first-order filter (``sensor_time_constant`` tau_s > 0) multiplies the
    denominator by (tau_s s + 1). Gm_den = Tm^2 s^2 + 2 xi_m Tm s + 1 (Eq. 52).

    Lists whose entries are floats or CasADi symbols: ``dyn`` is any object with the [dynamics] attributes
    (a CasADi fit passes its symbols); the structure, which elements are present, is read from which
    attributes are None (no speed loop, no coupling) or a number <= 0 (no sensor filter)."""
    tm = dyn.motor_time_constant
    den = [tm * tm, 2 * dyn.motor_damping * tm, 1.0]
    tau_s = getattr(dyn, "sensor_time_constant", 0.0)
    if not (isinstance(tau_s, (int, float)) and tau_s <= 0):  # a symbol, or a filter
        den = _conv(den, [tau_s, 1.0])
    lsm_path = [dyn.mu2, k_t]
    if dyn.speed_loop_gain is None:
        return [dyn.motor_gain * c / R for c in lsm_path], _conv(den, [1.0, 0.0])
    k_v = dyn.speed_loop_gain
    gain = k_v * dyn.motor_gain / R
    if getattr(dyn, "coupling_stiffness", None) is None:
        return [gain * c for c in lsm_path], _conv(den, [dyn.J1, k_v + dyn.mu1 + dyn.mu2, k_t])
    k_c, c_c, j_i = dyn.coupling_stiffness, dyn.coupling_damping, dyn.coupling_inertia
    coupling = [c_c, k_c]
    dm = [j_i, c_c + dyn.mu2, k_c + k_t]
    d2 = _add(_conv([dyn.J1 - j_i, dyn.mu1 + k_v, 0.0], dm), _conv(coupling, [j_i, dyn.mu2, k_t]))
    return [gain * c for c in _conv(lsm_path, coupling)], _conv(den, d2)


def g1_polynomials(dyn, k_t: float, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of G1 (descending powers of s) as arrays of numbers (:func:`g1_coefficients`)."""
    num, den = g1_coefficients(dyn, k_t, R)
    return np.array(num, float), np.array(den, float)


@dataclass(frozen=True)
class LoopLimits:
    """What the model loop must achieve (SI; None: not asked): the loop part of ``[verification]``.

    Attributes
    ----------
    bandwidth_min : least gain-crossover frequency, Hz
    gain_margin_min : dB;  phase_margin_min : deg
    settling_time_max : longest 4 / |Re p| of the slowest closed-loop pole, s
    """

    bandwidth_min: float | None
    gain_margin_min: float | None
    phase_margin_min: float | None
    settling_time_max: float | None

    @classmethod
    def of(cls, verification) -> LoopLimits:
        pm = verification.phase_margin_min
        return cls(
            verification.bandwidth_min,
            verification.gain_margin_min,
            None if pm is None else math.degrees(pm),
            verification.settling_time_max,
        )

    @property
    def asked(self) -> bool:
        asked = (self.bandwidth_min, self.gain_margin_min, self.phase_margin_min, self.settling_time_max)
        return any(v is not None for v in asked)


@dataclass(frozen=True)
class LoopWindow:
    """The stiffnesses K_ACFS(0) (N/rad) at which the model loop meets its limits.

    Attributes
    ----------
    low, high : the window's edges, N/rad (moved inwards by :data:`INSIDE`); ``low > high`` when no
        stiffness meets the limits (then both are the stiffness closest to meeting them)
    binding : (the [verification] key that sets ``low``, the one that sets ``high``); None at an end of
        the scanned span (no loop limit there)
    intervals : every interval of the scanned span that meets the limits, N/rad
    """

    low: float
    high: float
    binding: tuple
    intervals: tuple

    @property
    def empty(self) -> bool:
        return self.low > self.high


def _open_loop(dyn, R: float, stiffness: float, controller: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of L = C Gc G1 at K_ACFS(0) = ``stiffness`` (floats; ``controller`` is
    (P, D, N, tau_z, tau_p))."""
    n, d = g1_polynomials(dyn, R * stiffness, R)
    cnum, cden = controller_polynomials(*controller)
    return np.convolve(cnum, n), np.convolve(cden, d)


def _margins(num, den) -> tuple:
    """(gain margin, phase margin deg, phase crossover, gain crossover rad/s, real part of the slowest
    closed-loop pole) of the open loop num/den: python-control's margins, numpy's roots of den + num."""
    import control as ct  # lazy: python-control is needed only by problems with a loop

    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(ct.tf(num, den))
    return gm, pm, wpc, wgc, float(np.max(np.roots(np.polyadd(den, num)).real))


def slacks(limits: LoopLimits, num, den) -> dict:
    """Each loop limit's relative slack (>= 0: met) for an open loop num/den, with ``stable``."""
    gm, pm, _wpc, wgc, slowest = _margins(num, den)
    out = {"stable": -slowest}
    if limits.bandwidth_min is not None:
        fc = float(wgc) / (2 * math.pi) if wgc is not None and np.isfinite(wgc) and wgc > 0 else 0.0
        out["bandwidth_min"] = fc / limits.bandwidth_min - 1.0
    if limits.gain_margin_min is not None:
        gm_db = 20 * math.log10(gm) if gm is not None and np.isfinite(gm) and gm > 0 else math.inf
        out["gain_margin_min"] = (gm_db - limits.gain_margin_min) / max(abs(limits.gain_margin_min), 1.0)
    if limits.phase_margin_min is not None:
        pm = float(pm) if pm is not None and np.isfinite(pm) else -180.0
        out["phase_margin_min"] = (pm - limits.phase_margin_min) / max(abs(limits.phase_margin_min), 1.0)
    if limits.settling_time_max is not None:
        ts = 4.0 / -slowest if slowest < 0 else math.inf
        out["settling_time_max"] = 1.0 - ts / limits.settling_time_max
    return out


def _worst(s: dict) -> float:
    return min(s.values())


#: Golden-section steps between two scanned stiffnesses when none meets the limits (1e-10 of the span left).
BETWEEN_STEPS = 48


def _best_between(f, a: float, b: float) -> float:
    """The K in [a, b] with the largest f(K) (golden section in log K), stopped at the first K with f >= 0."""
    g = (math.sqrt(5) - 1) / 2
    la, lb = math.log(a), math.log(b)
    x1, x2 = lb - g * (lb - la), la + g * (lb - la)
    f1, f2 = f(math.exp(x1)), f(math.exp(x2))
    for _ in range(BETWEEN_STEPS):
        if max(f1, f2) >= 0:
            break
        if f1 > f2:
            lb, x2, f2 = x2, x1, f1
            x1 = lb - g * (lb - la)
            f1 = f(math.exp(x1))
        else:
            la, x1, f1 = x1, x2, f2
            x2 = la + g * (lb - la)
            f2 = f(math.exp(x2))
    return math.exp(x1 if f1 >= f2 else x2)


def window(dyn, controller, limits: LoopLimits, R: float, reference: float, hint: float | None = None) -> LoopWindow:
    """The K_ACFS(0) window of a loop: scanned on a log grid around ``reference`` (N/rad), each
    interval's edges found by bisection on the worst slack (to 1e-10 relative). When no scanned point
    meets the limits, the best one's neighbourhood is searched (:func:`_best_between`): a controller tuned
    at one design may meet them on a band narrower than the scan's step.

    The interval kept is the one that holds ``hint`` (the stiffness the controller was designed for,
    a point of the scan), else the one reaching highest above ``reference`` (the least stiffness the
    problem asks for); when none reaches it, the highest.
    """

    def worst(K: float) -> tuple[float, str]:
        s = slacks(limits, *_open_loop(dyn, R, K, controller))
        key = min(s, key=lambda k: s[k])
        return s[key], key

    ks = reference * np.logspace(-SPAN, SPAN, 2 * SPAN * PER_DECADE + 1)
    if hint is not None and ks[0] < hint < ks[-1]:
        ks = np.unique(np.append(ks, hint))
    values = [worst(float(k)) for k in ks]
    if not any(v >= 0 for v, _ in values):  # a band narrower than the scan's step (a tuned controller's)
        i = int(np.argmax([v for v, _ in values]))
        k = _best_between(lambda K: worst(K)[0], float(ks[max(i - 1, 0)]), float(ks[min(i + 1, len(ks) - 1)]))
        if worst(k)[0] >= 0:
            j = int(np.searchsorted(ks, k))
            ks = np.insert(ks, j, k)
            values.insert(j, worst(k))
    ok = [v >= 0 for v, _ in values]

    def edge(a: float, b: float) -> tuple[float, str]:
        """The boundary between a (meets) and b (does not), bisected in log K."""
        fa = True
        la, lb = math.log(a), math.log(b)
        while abs(lb - la) > 1e-10:
            m = 0.5 * (la + lb)
            if (worst(math.exp(m))[0] >= 0) == fa:
                la = m
            else:
                lb = m
        return math.exp(la), worst(math.exp(lb))[1]

    intervals = []
    i = 0
    while i < len(ks):
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(ks) and ok[j + 1]:
            j += 1
        lo, lo_key = (ks[i], None) if i == 0 else edge(ks[i], ks[i - 1])
        hi, hi_key = (ks[j], None) if j == len(ks) - 1 else edge(ks[j], ks[j + 1])
        if i == 0:
            lo = 0.0
        if j == len(ks) - 1:
            hi = math.inf
        intervals.append((float(lo), float(hi), lo_key, hi_key))
        i = j + 1
    if not intervals:
        best = float(ks[int(np.argmax([v for v, _ in values]))])
        key = min(values, key=lambda v: -v[0])[1]
        return LoopWindow(best * (1 + INSIDE), best, (key, key), ())
    holding = [iv for iv in intervals if hint is not None and iv[0] <= hint <= iv[1]]
    above = [iv for iv in intervals if iv[1] >= reference]
    lo, hi, lo_key, hi_key = max(holding or above or intervals, key=lambda iv: iv[1])
    return LoopWindow(lo * (1 + INSIDE), hi * (1 - INSIDE), (lo_key, hi_key), tuple((a, b) for a, b, _, _ in intervals))


def _controller_tuple(spec) -> tuple:
    return (spec.P, spec.D, spec.N, spec.correction_zero_time, spec.correction_pole_time)


@functools.lru_cache(maxsize=256)
def _cached_window(
    dyn, controller: tuple, limits: LoopLimits, R: float, reference: float, hint: float | None
) -> LoopWindow:
    """:func:`window`, remembered in this process and across runs (:func:`_memo`): a run whose window is
    known imports no python-control (about 1.5 s)."""
    key = _memo_key(dyn, controller, limits, R, reference, hint)
    known = _memo().get(key)
    if known is not None:
        return known
    found = window(dyn, controller, limits, R, reference, hint)
    _remember(key, found)
    return found


# -- windows remembered across runs: <cache root>/loop.json, JSON only, trusted only when private --------
#: Largest memo read, bytes; entries beyond :data:`MEMO_ENTRIES` are dropped oldest first.
MEMO_BYTES = 1 << 20
MEMO_ENTRIES = 200


@functools.cache
def _source_digest() -> str:
    """What a remembered window depends on besides its inputs: this module's source and python-control's version."""
    import hashlib  # lazy: only the memo hashes
    import importlib.metadata  # lazy: the version without importing python-control

    try:
        version = importlib.metadata.version("control")
    except importlib.metadata.PackageNotFoundError:
        version = "?"
    return hashlib.sha256(Path(__file__).read_bytes() + version.encode()).hexdigest()


def _memo_key(dyn, controller, limits, R, reference, hint) -> str:
    import hashlib  # lazy: only the memo hashes

    text = repr((_source_digest(), repr(dyn), tuple(map(float, controller)), repr(limits), R, reference, hint))
    return hashlib.sha256(text.encode()).hexdigest()


@functools.cache
def _memo_path() -> Path | None:
    root = cache_root()
    return None if root is None else root / "loop.json"


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _from_json(entry) -> LoopWindow | None:
    """A remembered window, or None when the entry is not well formed (then it is computed again)."""
    if not isinstance(entry, dict):
        return None
    low, high = entry.get("low"), entry.get("high")
    binding, intervals = entry.get("binding"), entry.get("intervals")
    if not (_number(low) and (high is None or _number(high))):
        return None
    if not (isinstance(binding, list) and len(binding) == 2 and all(b is None or isinstance(b, str) for b in binding)):
        return None
    if not (isinstance(intervals, list) and all(isinstance(iv, list) and len(iv) == 2 for iv in intervals)):
        return None
    pairs = []
    for a, b in intervals:
        if not (_number(a) and (b is None or _number(b))):
            return None
        pairs.append((float(a), math.inf if b is None else float(b)))
    assert low is not None  # _number(low) held
    return LoopWindow(float(low), math.inf if high is None else float(high), tuple(binding), tuple(pairs))


def _to_json(w: LoopWindow) -> dict:
    finite = lambda x: None if not math.isfinite(x) else float(x)  # noqa: E731
    return {
        "low": float(w.low),
        "high": finite(w.high),
        "binding": list(w.binding),
        "intervals": [[float(a), finite(b)] for a, b in w.intervals],
    }


@functools.cache
def _memo() -> dict:
    """The remembered windows {key: LoopWindow}: read once per process, trusted only when private to this
    user, small and well formed (:func:`synth.cache.read_private_json`)."""
    data = read_private_json(_memo_path(), MEMO_BYTES)
    out = {}
    for k, v in data.items():
        w = _from_json(v)
        if isinstance(k, str) and w is not None:
            out[k] = w
    return out


def _remember(key: str, w: LoopWindow) -> None:
    memo = _memo()
    memo[key] = w
    while len(memo) > MEMO_ENTRIES:
        memo.pop(next(iter(memo)))
    path = _memo_path()
    if path is None:
        return
    try:
        write_private_json(path, {k: _to_json(v) for k, v in memo.items()})
    except OSError:
        pass


def problem_window(problem) -> LoopWindow | None:
    """The model loop's K_ACFS(0) window of a problem, or None when it asks for no loop: it needs
    ``[dynamics]``, ``[controller]`` and a crossover, margin or settling time in ``[verification]``.
    With ``[objective] controller = "free"`` the window any controller opens (:func:`codesigned_window`)."""
    if getattr(problem.objective, "controller", "fixed") == "free":
        return codesigned_window(problem)
    return _fixed_window(problem)


def margins_at(problem, stiffness: float) -> dict:
    """The model loop's figures at K_ACFS(0) = ``stiffness`` (N/rad): crossover_hz, gain_margin_db,
    phase_margin_deg, settling_time_s (python-control's, as :mod:`synth.frequency.margins`)."""
    R = float(problem.envelope.reel_radius)
    controller = _controller_tuple(problem.controller)
    gm, pm, _wpc, wgc, slowest = _margins(*_open_loop(problem.dynamics, R, stiffness, controller))
    return {
        "crossover_hz": float(wgc) / (2 * math.pi),
        "gain_margin_db": 20 * math.log10(gm) if gm and np.isfinite(gm) and gm > 0 else math.inf,
        "phase_margin_deg": float(pm),
        "settling_time_s": 4.0 / -slowest if slowest < 0 else math.inf,
    }


def limit_at(problem, key: str, stiffness: float) -> float:
    """The value of the [verification] loop ``key`` (SI: Hz, dB, rad, s) the model loop has at
    K_ACFS(0) = ``stiffness``: the key's limit that would admit that stiffness."""
    m = margins_at(problem, stiffness)
    return {
        "bandwidth_min": m["crossover_hz"],
        "gain_margin_min": m["gain_margin_db"],
        "phase_margin_min": math.radians(m["phase_margin_deg"]),
        "settling_time_max": m["settling_time_s"],
    }[key]


#: No [verification] limit: the model loop closed-loop stable, nothing more (:func:`stable_window`).
STABLE_ONLY = LoopLimits(None, None, None, None)


def stable_window(problem) -> LoopWindow | None:
    """The stiffnesses K_ACFS (N/rad) at which the model loop, its G1 frozen there, still settles within
    ``[verification] settling_time_max`` (closed-loop stable, when no settling time is asked; no margin asked): the
    interval that holds the top of the K(0) window of :func:`problem_window`.

    The margins hold at q = 0 only (the design enters G1 through K_ACFS(0)); away from it the loop sees the
    local stiffness K_ACFS(q). With liu2018's loop it settles up to 7.56 N/deg and is stable up to 8.29 N/deg. The
    cam's registry holds its K_ACFS below this top over the stroke (``loop_stiffness_stable``): with the built
    friction of [cam], its NLP found a cam whose K(0) sat on the margin window's top while K_ACFS reached 69 N/deg
    at 2 deg; that loop diverged in every scenario that moved q there. Held over the control window only, the
    next optimum put 7.5 N/deg over the window and 54 N/deg at 7.5 deg, and the 2 Hz sine, at which the calibrated
    drive saturates, carried q past the window and diverged. The springs' registry does not ask it: their K_ACFS
    rises smoothly with |q| (liu2018's to 7.1 N/deg at 15 deg), and a loop started at 14 deg on a 350 mm bar's
    optimum (9.2 N/deg there) returns to the working point (docs/model.md section 6b).

    None where :func:`problem_window` is (no loop asked: no [dynamics], [controller] or loop limit in
    [verification]), and with ``[objective] controller = "free"`` (the controller then depends on the design)."""
    if getattr(problem.objective, "controller", "fixed") == "free":
        return None
    base = _fixed_window(problem)
    if base is None:
        return None
    dyn, spec, settle = problem.dynamics, problem.controller, problem.verification.settling_time_max
    hint = spec.designed_at_stiffness if base.empty else float(base.high)
    limits = STABLE_ONLY if settle is None else LoopLimits(None, None, None, settle)
    R = float(problem.envelope.reel_radius)
    return _cached_window(dyn, _controller_tuple(spec), limits, R, _reference(problem), hint)


# -- the controller designed with the mechanism ([objective] controller = "free") -----------------
#: The margins the co-design NLP asks for exceed [verification]'s by this fraction (round-off room).
FREE_MARGIN = 1e-4
#: A co-designed controller's static error and high-frequency gain may exceed their bounds by this fraction.
FREE_ROUNDING = 1e-6
#: IPOPT iterations of a co-design NLP (those that converge take under 60; one that does not finds none).
FREE_MAX_ITER = 300


def controller_bounds(servo_period: float) -> tuple:
    """(lowest, highest) of P ((rad/s)/N), D ((rad/s)/(N/s)), N (rad/s, up to a quarter of the Nyquist
    frequency of the servo period), tau_z and tau_p (s): the controllers ``synth tune`` and the co-design
    search among."""
    return ((1e-3, 1e3), (1e-6, 1.0), (10.0, 0.25 * math.pi / servo_period), (1e-4, 10.0), (1e-3, 100.0))


def hf_gain(P, D, N, zero_time, pole_time):
    """|C(jw) Gc(jw)| as w -> inf: (P + D N) tau_z / tau_p, (rad/s)/N (what the sensor noise sees)."""
    return (P + D * N) * zero_time / pole_time


@dataclass(frozen=True)
class FreeSpec:
    """What a co-designed controller must meet besides the loop limits.

    Attributes
    ----------
    bounds : :func:`controller_bounds`
    least_dc_gain : least DC loop gain L(0) = P G1(0) (the static error F_ref / (1 + L(0)) of each fixed-end
        scenario within steady_state_error_max), or None (an integrating drive, or no such requirement)
    hf_gain_max : largest :func:`hf_gain`: [verification] controller_hf_gain_max, else the file controller's
    """

    bounds: tuple
    least_dc_gain: float | None
    hf_gain_max: float

    @classmethod
    def of(cls, problem) -> FreeSpec:
        dyn, ver, spec = problem.dynamics, problem.verification, problem.controller
        least = None
        if dyn.speed_loop_gain is not None and ver.steady_state_error_max:
            refs = [
                abs(sc.setpoint if sc.setpoint is not None else problem.requirements.rated_force)
                for sc in problem.scenarios
                if sc.kind == "fixed_end" and sc.controller
            ]
            if refs:
                least = max(refs) / ver.steady_state_error_max - 1.0
        hf = ver.controller_hf_gain_max
        return cls(
            controller_bounds(dyn.servo_period),
            least,
            float(hf) if hf is not None else float(hf_gain(*_controller_tuple(spec))),
        )


def _conv(a: list, b: list) -> list:
    """The product of two polynomials (descending coefficients; floats or CasADi expressions)."""
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] = out[i + j] + x * y
    return out


def at_jw(coefficients: list, w) -> tuple:
    """(Re, Im) of a polynomial at s = j w (descending coefficients; CasADi-friendly)."""
    re, im = 0, 0
    n = len(coefficients) - 1
    for i, a in enumerate(coefficients):
        k = n - i
        term = a * w**k
        if k % 4 == 0:
            re = re + term
        elif k % 4 == 1:
            im = im + term
        elif k % 4 == 2:
            re = re - term
        else:
            im = im - term
    return re, im


def _loop_polynomials(dyn, R: float, stiffness, controller) -> tuple[list, list]:
    """Numerator and denominator of L = C Gc G1 as coefficient lists (CasADi-friendly)."""
    P, D, N, tz, tp = controller
    cnum = _conv([P + D * N, P * N], [tz, 1.0])
    cden = _conv([1.0, N], [tp, 1.0])
    gnum, gden = g1_coefficients(dyn, R * stiffness, R)
    return _conv(cnum, gnum), _conv(cden, gden)


def loop_at_jw(dyn, R: float, stiffness, controller, w) -> tuple:
    """(Re, Im) of L(j w) = C Gc G1 at K_ACFS(0) = stiffness, for CasADi or float arguments; ``controller``
    is (P, D, N, tau_z, tau_p)."""
    num, den = _loop_polynomials(dyn, R, stiffness, controller)
    nr, ni = at_jw(num, w)
    dr, di = at_jw(den, w)
    d2 = dr * dr + di * di
    return (nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2


def _shifted(coefficients: list, sigma: float) -> list:
    """The coefficients of p(s - sigma) (descending): its roots are those of p moved right by sigma."""
    n = len(coefficients) - 1
    out = [0] * (n + 1)
    for i, a in enumerate(coefficients):
        k = n - i  # a s^k -> a (s - sigma)^k
        for j in range(k + 1):
            out[n - j] = out[n - j] + a * math.comb(k, j) * (-sigma) ** (k - j)
    return out


def hurwitz_rows(coefficients: list, sigma: float, w0: float) -> list:
    """Rows that are all >= 0 exactly when every root of the polynomial has real part <= -sigma (Routh-Hurwitz
    on p(s - sigma), with s scaled by w0 and the leading coefficient divided out): asinh of the leading
    principal minors of its Hurwitz matrix and its constant term (asinh keeps the sign, tames the size)."""
    import casadi as ca  # lazy: only the co-design builds an NLP here

    c = _shifted(coefficients, sigma)
    n = len(c) - 1
    b = [c[i] * w0 ** (n - i) / (c[0] * w0**n) for i in range(n + 1)]

    def a(k):
        return b[k] if 0 <= k <= n else 0

    H = ca.SX(n, n)
    for i in range(n):
        for j in range(n):
            H[i, j] = a(2 * (j + 1) - (i + 1))
    return [ca.asinh(ca.det(H[:k, :k])) for k in range(1, n)] + [ca.asinh(b[n])]


@dataclass(frozen=True)
class CoDesign:
    """A stiffness and a controller that meet the loop limits together.

    Attributes
    ----------
    stiffness : K_ACFS(0), N/rad;  controller : (P, D, N, tau_z, tau_p) (SI)
    """

    stiffness: float
    controller: tuple


def _crossovers(dyn, R, stiffness, controller) -> tuple[float, float]:
    """(gain crossover, phase crossover) of the loop, rad/s (python-control)."""
    _gm, _pm, wpc, wgc, _slowest = _margins(*_open_loop(dyn, R, stiffness, controller))
    return float(wgc), float(wpc)


def _codesign(
    dyn, R, limits: LoopLimits, free: FreeSpec, start_controller: tuple, start: float, fixed: float | None
) -> CoDesign | None:
    """The co-design NLP (CasADi, IPOPT, exact derivatives): variables log K, log P, log D, log N, log tau_z,
    log tau_p and the log gain and phase crossovers w_g, w_p, with

        |L(j w_g)| = 1,  Im L(j w_p) = 0,  Re L(j w_p) >= -10^(-GM/20),  Re L(j w_g) >= -cos PM,
        Im L(j w_g) <= 0,  w_g >= 2 pi f_min,  w_p >= w_g,
        every closed-loop pole's real part <= -4 / settling_time_max (Routh-Hurwitz, :func:`hurwitz_rows`),
        P G1(0) >= least_dc_gain (the static error),  (P + D N) tau_z / tau_p <= hf_gain_max

    (the margins FREE_MARGIN above [verification]'s), the controller within :func:`controller_bounds`.
    ``fixed`` None: maximise K (the top of the window a controller opens); else K = fixed and the
    controller nearest ``start_controller`` (least squares in log). Started at ``start_controller`` and
    K = ``start``; None when IPOPT does not converge."""
    import casadi as ca  # lazy: only the co-design builds an NLP here

    c0 = np.array(start_controller, float)
    wg0, wp0 = _crossovers(dyn, R, start, start_controller)
    if not (np.isfinite(wg0) and np.isfinite(wp0) and wg0 > 0 and wp0 > 0):
        return None
    z = ca.SX.sym("z", 8)
    K = start * ca.exp(z[0])
    c = tuple(c0[i] * ca.exp(z[1 + i]) for i in range(5))
    wg, wp = wg0 * ca.exp(z[6]), wp0 * ca.exp(z[7])
    gr, gi = loop_at_jw(dyn, R, K, c, wg)
    pr, pi = loop_at_jw(dyn, R, K, c, wp)
    rows = [(ca.log(gr * gr + gi * gi), 0.0, 0.0), (pi / ca.sqrt(pr * pr + pi * pi), 0.0, 0.0), (gi, -ca.inf, 0.0)]
    if limits.gain_margin_min is not None:
        rows.append((pr, -(10 ** (-limits.gain_margin_min * (1 + FREE_MARGIN) / 20)), 0.0))
    if limits.phase_margin_min is not None:
        rows.append((gr, -math.cos(math.radians(limits.phase_margin_min * (1 + FREE_MARGIN))), ca.inf))
    rows.append((z[7] - z[6] + math.log(wp0 / wg0), 0.0, ca.inf))
    num, den = _loop_polynomials(dyn, R, K, c)
    sigma = 0.0 if limits.settling_time_max is None else 4.0 * (1 + FREE_MARGIN) / limits.settling_time_max
    closed = [0] * (len(den) - len(num)) + num
    closed = [d + n for d, n in zip(den, closed)]
    rows.extend((h, 0.0, ca.inf) for h in hurwitz_rows(closed, sigma, wg0))
    if free.least_dc_gain is not None:
        dc = c[0] * dyn.speed_loop_gain * dyn.motor_gain / R  # L(0) = P G1(0), G1(0) = k_v Km / R
        rows.append((ca.log(dc / free.least_dc_gain), 0.0, ca.inf))
    rows.append((ca.log(hf_gain(*c) / free.hf_gain_max), -ca.inf, 0.0))
    lbx = [-5.0] + [math.log(lo / v) for (lo, _), v in zip(free.bounds, c0)] + [-5.0, -5.0]
    ubx = [5.0] + [math.log(hi / v) for (_, hi), v in zip(free.bounds, c0)] + [5.0, 5.0]
    if limits.bandwidth_min is not None:
        lbx[6] = math.log(2 * math.pi * limits.bandwidth_min * (1 + FREE_MARGIN) / wg0)
    x0 = [0.0] * 8
    if fixed is None:
        f = -z[0]
    else:
        lbx[0] = ubx[0] = x0[0] = math.log(fixed / start)
        f = ca.sumsqr(z[1:6])
    if any(lo > hi for lo, hi in zip(lbx, ubx)):
        return None
    solver = ca.nlpsol(
        "codesign",
        "ipopt",
        {"x": z, "f": f, "g": ca.vertcat(*[r[0] for r in rows])},
        {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.sb": "yes",
            "error_on_fail": False,
            "ipopt.tol": 1e-10,
            "ipopt.max_iter": FREE_MAX_ITER,
            "show_eval_warnings": False,
        },
    )
    x0 = list(np.clip(x0, lbx, ubx))
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=ca.vertcat(*[r[1] for r in rows]), ubg=ca.vertcat(*[r[2] for r in rows]))
    if not solver.stats()["success"]:
        return None
    zs = np.clip(np.asarray(sol["x"], float).ravel(), lbx, ubx)  # IPOPT may relax a bound by 1e-8
    controller = tuple(float(c0[i] * math.exp(zs[1 + i])) for i in range(5))
    return CoDesign(float(start * math.exp(zs[0])), controller)


def _meets(dyn, R, limits: LoopLimits, stiffness: float, controller: tuple, free: FreeSpec | None = None) -> bool:
    """The loop limits (python-control, :func:`slacks`) and, for a co-designed controller, its bounds,
    static error and high-frequency gain."""
    if not all(v >= 0 for v in slacks(limits, *_open_loop(dyn, R, stiffness, controller)).values()):
        return False
    if free is None:
        return True
    inside = all(lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9) for (lo, hi), v in zip(free.bounds, controller))
    # the static error and the high-frequency gain within IPOPT's tolerance (the file's own controller is on
    # the static error's bound to 1e-8)
    least = free.least_dc_gain
    dc_ok = least is None or controller[0] * dyn.speed_loop_gain * dyn.motor_gain / R >= least * (1 - FREE_ROUNDING)
    return inside and dc_ok and hf_gain(*controller) <= free.hf_gain_max * (1 + FREE_ROUNDING)


#: Starts of the co-design's search for the window's top, besides the file's controller: the file's with its
#: derivative action and correction link moved (log-spaced), deterministic.
FREE_STARTS = ((1.0, 10.0, 0.1, 1.0, 1.0), (1.0, 100.0, 0.03, 1.0, 5.0), (2.0, 30.0, 0.1, 1.0, 3.0))


@functools.lru_cache(maxsize=64)
def _free_top(dyn, controller: tuple, limits: LoopLimits, free: FreeSpec, R: float, start: float) -> CoDesign | None:
    """The largest K_ACFS(0) some controller meets the limits at, with that controller (checked by
    python-control), from the file's controller and :data:`FREE_STARTS`; None when none is above ``start``."""
    best = None
    for factors in ((1.0,) * 5, *FREE_STARTS):
        c = tuple(
            float(np.clip(v * f, lo, hi)) for v, f, (lo, hi) in zip(controller, factors, free.bounds, strict=True)
        )
        found = _codesign(dyn, R, limits, free, c, start, None)
        if found is None:
            continue
        K = found.stiffness * (1 - INSIDE)
        if K > start and (best is None or K > best.stiffness) and _meets(dyn, R, limits, K, found.controller, free):
            best = CoDesign(K, found.controller)
    return best


def _reference(problem) -> float:
    """The stiffness the window's scan is centred on, N/rad: the least the problem asks for, else 1 % of the
    rated force per rad."""
    reference = problem.requirements.min_stiffness
    if not reference or reference <= 0:
        reference = 0.01 * problem.requirements.rated_force  # N/rad: 1 % of the rated force per rad
    return float(reference)


def _fixed_window(problem) -> LoopWindow | None:
    dyn, spec, ver = problem.dynamics, problem.controller, problem.verification
    if dyn is None or spec is None or ver is None:
        return None
    limits = LoopLimits.of(ver)
    if not limits.asked:
        return None
    R = float(problem.envelope.reel_radius)
    return _cached_window(dyn, _controller_tuple(spec), limits, R, _reference(problem), spec.designed_at_stiffness)


#: Steps per decade of the co-design's walk up from the file controller's window, and how many times a step
#: that finds no controller is halved before the walk ends there (:func:`_free_path`).
FREE_STEPS_PER_DECADE = 8
FREE_HALVINGS = 5


def _free_step(dyn, R, limits: LoopLimits, free: FreeSpec, K0: float, c0: tuple, K: float) -> tuple | None:
    """The controller nearest ``c0`` (which meets the limits at ``K0``) that meets them at ``K`` (co-design NLP
    at a fixed K, checked by python-control), or None."""
    found = _codesign(dyn, R, limits, free, c0, K0, K)
    if found is not None and _meets(dyn, R, limits, K, found.controller, free):
        return found.controller
    return None


@functools.lru_cache(maxsize=64)
def _free_path(dyn, controller: tuple, limits: LoopLimits, free: FreeSpec, R: float, start: float, top) -> tuple:
    """The co-design's walk up in K_ACFS(0) from ``start`` (where ``controller`` meets the limits) toward the
    stiffness of ``top`` (:func:`_free_top`): ((K, controller), ...), :data:`FREE_STEPS_PER_DECADE` steps a
    decade, each step's controller co-designed from the previous step's (else from the top's); a step that
    finds none is halved, and after :data:`FREE_HALVINGS` halvings the walk ends there. The stiffnesses
    some controller meets need not be one interval (with the bounds of :class:`FreeSpec`, liu2018_phi has
    none from about 6.5 to 45 N/deg): the walk keeps to the one that holds ``start``."""
    path = [(start, controller)]
    full = math.log(10) / FREE_STEPS_PER_DECADE
    step = full
    while path[-1][0] < top.stiffness * (1 - 1e-12) and step > full / 2**FREE_HALVINGS:
        K0, c0 = path[-1]
        K = min(K0 * math.exp(step), top.stiffness)
        c = _free_step(dyn, R, limits, free, K0, c0, K) or _free_step(
            dyn, R, limits, free, top.stiffness, top.controller, K
        )
        if c is None:
            step /= 2
        else:
            path.append((K, c))
            step = min(2 * step, full)
    return tuple(path)


@functools.lru_cache(maxsize=64)
def _free_start(dyn, controller: tuple, limits: LoopLimits, free: FreeSpec, R: float, stiffness: float):
    """A controller that meets the limits at ``stiffness`` (the co-design at a fixed K from the file's controller
    and :data:`FREE_STARTS`), for a file controller that meets them nowhere; None if none is found."""
    for factors in ((1.0,) * 5, *FREE_STARTS):
        c = tuple(
            float(np.clip(v * f, lo, hi)) for v, f, (lo, hi) in zip(controller, factors, free.bounds, strict=True)
        )
        found = _free_step(dyn, R, limits, free, stiffness, c, stiffness)
        if found is not None:
            return found
    return None


def _free_plan(problem) -> tuple | None:
    """(the co-designed window's low end, its binding key, the walk of :func:`_free_path`) of a problem with a
    loop, or None when no controller is found. The walk starts at the top of the file controller's window
    with the file's controller; when that controller meets the limits nowhere, at the top of the window of a
    controller co-designed at the stiffness closest to meeting them."""
    base = _fixed_window(problem)
    if base is None:
        return None
    dyn, R, limits = problem.dynamics, float(problem.envelope.reel_radius), LoopLimits.of(problem.verification)
    free = FreeSpec.of(problem)
    file_c = _controller_tuple(problem.controller)
    low, key, start, c = base.low, base.binding[0], float(base.high), file_c
    if base.empty:
        c = _free_start(dyn, file_c, limits, free, R, start)
        if c is None:
            return None
        own = _cached_window(dyn, c, limits, R, _reference(problem), start)
        if own.empty:
            return None
        low, key, start = own.low, own.binding[0], float(own.high)
    top = _free_top(dyn, file_c, limits, free, R, start)
    path = ((start, c),) if top is None else _free_path(dyn, c, limits, free, R, start, top)
    return low, key, path


def codesigned_window(problem) -> LoopWindow | None:
    """With ``[objective] controller = "free"``: the stiffnesses at which *some* controller (within
    :func:`controller_bounds`, the static error and high-frequency gain of :class:`FreeSpec`) meets the loop
    limits. Because the design enters the loop only through K_ACFS(0), designing mechanism and controller
    together is the mechanism's NLP with this window: its low end is the file controller's (a bound some
    controller reaches, kept; a co-designed controller's when the file's meets the limits nowhere), its high
    end where the controllers followed up from there end (:func:`_free_path`), at most the co-design NLP's
    largest stiffness (:func:`_free_top`)."""
    base = _fixed_window(problem)
    plan = None if base is None else _free_plan(problem)
    if base is None or plan is None:
        return base
    low, key, path = plan
    top = path[-1][0]
    if not base.empty and top <= base.high:
        return base
    return LoopWindow(low, top, (key, "controller (co-design)"), base.intervals)


def controller_for(problem, stiffness: float) -> tuple | None:
    """The controller (P, D, N, tau_z, tau_p) of a co-designed problem at K_ACFS(0) = ``stiffness``: the
    file's when its loop meets the limits there, else the nearest (least squares in log) to a controller of
    the co-design's walk (:func:`_free_path`) next to it that does; None if none is found."""
    base = _fixed_window(problem)
    if base is None:
        return None
    file_c = _controller_tuple(problem.controller)
    if not base.empty and base.low <= stiffness <= base.high:
        return file_c
    plan = _free_plan(problem)
    if plan is None:
        return None
    dyn, R, limits = problem.dynamics, float(problem.envelope.reel_radius), LoopLimits.of(problem.verification)
    free = FreeSpec.of(problem)
    path = plan[2]
    i = max([j for j, (K, _c) in enumerate(path) if K <= stiffness] or [0])
    near = [path[i], *path[i + 1 : i + 2], *path[max(i - 1, 0) : i]]  # the steps below and above it
    for K0, c0 in near:
        c = c0 if K0 == stiffness else _free_step(dyn, R, limits, free, K0, c0, float(stiffness))
        if c is not None:
            return c
    return next((c for _K, c in near if _meets(dyn, R, limits, stiffness, c, free)), None)
