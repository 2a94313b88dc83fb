"""Signal analysis of simulated responses: damped-oscillation fit and first harmonics."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import curve_fit


def damped_oscillation(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Natural frequency (rad/s) and damping ratio of a free decaying oscillation.

    Fits x(t) = A exp(-sigma t) sin(omega_d t + phase) + c by least squares, started from the zero
    crossings and the logarithmic decrement; omega_n = sqrt(sigma^2 + omega_d^2), xi = sigma/omega_n.
    """
    x = np.asarray(x, float) - np.mean(x[-max(3, len(x) // 10):])
    crossings = t[1:][np.diff(np.signbit(x)) != 0]
    if len(crossings) < 3:
        raise ValueError("fewer than three zero crossings: not an oscillation")
    wd0 = math.pi / np.mean(np.diff(crossings[: min(len(crossings), 8)]))
    peaks = np.abs(x)
    a0 = peaks.max()
    k_half = max(1, int(round(math.pi / wd0 / (t[1] - t[0]))))
    p1, p2 = np.max(peaks[:k_half * 2]), np.max(peaks[k_half * 2: k_half * 4]) if len(x) > 4 * k_half else a0 / 2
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
    n_per = int(np.floor((t[-1] - t[0] + dt) / period + 1e-9))  # samples cover [t0, t_end + dt)
    if n_per < 1:
        raise ValueError("less than one period to analyse")
    n = int(round(n_per * period / dt))
    tt, xx = t[-n:], x[-n:]
    return 2.0 / n * np.sum(xx * np.exp(-2j * math.pi * frequency * tt))
