"""Signal analysis of simulated responses: damped-oscillation fit and first harmonics."""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit


def _overdamped(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """omega_n and xi >= 1 of a non-oscillating free response: x = A exp(-a t) + B exp(-b t) + c,
    omega_n = sqrt(a b), xi = (a + b) / (2 sqrt(a b))."""
    t = np.asarray(t, float) - t[0]
    x = np.asarray(x, float)
    scale = np.max(np.abs(x - x[-1])) or 1.0
    y = (x - x[-1]) / scale
    i_peak = int(np.argmax(np.abs(y)))
    # the slow rate from the decay after the peak, the fast one from the rise to it
    after = y[i_peak:]
    half = (
        np.argmax(np.abs(after) < 0.5 * abs(after[0]))
        if np.any(np.abs(after) < 0.5 * abs(after[0]))
        else len(after) - 1
    )
    a0 = math.log(2) / max(t[i_peak + half] - t[i_peak], t[1])
    b0 = max(10 * a0, 3.0 / max(t[i_peak], t[1]))

    def model(tt, A, B, la, lb, c):
        return A * np.exp(-np.exp(la) * tt) + B * np.exp(-np.exp(lb) * tt) + c

    A0 = y[i_peak] * math.exp(a0 * t[i_peak])
    with warnings.catch_warnings():  # a flat record has no covariance; the rates are then meaningless anyway
        warnings.simplefilter("ignore", OptimizeWarning)
        popt, _ = curve_fit(model, t, y, p0=(A0, -A0, math.log(a0), math.log(b0), 0.0), maxfev=20000)
    a, b = np.exp(popt[2]), np.exp(popt[3])
    wn = math.sqrt(a * b)
    return wn, (a + b) / (2 * wn)


def damped_oscillation(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Natural frequency (rad/s) and damping ratio of a free decaying response.

    Oscillating (three zero crossings or more): fits x(t) = A exp(-sigma t) sin(omega_d t + phase) + c
    by least squares, started from the zero crossings and the logarithmic decrement;
    omega_n = sqrt(sigma^2 + omega_d^2), xi = sigma/omega_n. Not oscillating: the sum of two decaying
    exponentials (xi >= 1).
    """
    raw = np.asarray(x, float)
    x = raw - np.mean(raw[-max(3, len(raw) // 10) :])
    crossings = t[1:][np.diff(np.signbit(x)) != 0]
    if len(crossings) < 3:
        try:
            return _overdamped(t, raw)
        except (RuntimeError, ValueError):
            raise ValueError("not an oscillation, and no two-exponential decay fits") from None
    wd0 = math.pi / np.mean(np.diff(crossings[: min(len(crossings), 8)]))
    peaks = np.abs(x)
    a0 = peaks.max()
    k_half = max(1, int(round(math.pi / wd0 / (t[1] - t[0]))))
    p1, p2 = np.max(peaks[: k_half * 2]), np.max(peaks[k_half * 2 : k_half * 4]) if len(x) > 4 * k_half else a0 / 2
    sigma0 = max(1e-6, math.log(max(p1, 1e-300) / max(p2, 1e-300)) * wd0 / (2 * math.pi))

    def model(tt, a, sigma, wd, ph, c):
        return a * np.exp(-sigma * tt) * np.sin(wd * tt + ph) + c

    guesses = [(a0, sigma0, wd0, ph, 0.0) for ph in (0.0, math.pi / 2, math.pi, -math.pi / 2)]
    best = None
    for p0 in guesses:
        try:
            popt, _ = curve_fit(model, t, x, p0=p0, maxfev=20000)
        except RuntimeError:
            continue
        err = float(np.sum((model(t, *popt) - x) ** 2))
        if best is None or err < best[0]:
            best = (err, popt)
    if best is None:
        raise ValueError("the damped-oscillation fit did not converge")
    _, (a, sigma, wd, ph, c) = best
    wn = math.hypot(sigma, wd)
    return wn, sigma / wn


def first_harmonic(t: np.ndarray, x: np.ndarray, frequency: float) -> complex:
    """Complex amplitude of the component at ``frequency`` (Hz) over whole periods of ``t``."""
    period = 1.0 / frequency
    dt = t[1] - t[0]
    # samples cover [t0, t_end + dt); a window up to one sample short of whole periods still counts
    n_per = int(np.floor((t[-1] - t[0] + 2 * dt) / period + 1e-9))
    if n_per < 1:
        raise ValueError("less than one period to analyse")
    n = min(len(t), int(round(n_per * period / dt)))
    tt, xx = t[-n:], x[-n:]
    return 2.0 / n * np.sum(xx * np.exp(-2j * math.pi * frequency * tt))
