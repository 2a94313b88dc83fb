"""Transfer-function fit to frequency-response data (paper section 5.2; the job of MATLAB's invfreqs).

Sanathanan-Koerner iteration: linearised weighted least squares B(s) - H A(s) = 0 with weights
1 / (|A_prev(s)| |H|) (relative error), repeated until A settles; then unstable poles are reflected
into the left half plane, the numerator refitted, and the whole fit refined by nonlinear least
squares on the relative error, kept only if it stays stable and fits better. Frequencies are
normalised internally so the powers of s stay of order one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from synth.errors import ProblemError


@dataclass(frozen=True, repr=False)
class Identification:
    """A fitted transfer function, descending powers of s, denominator monic.

    Attributes
    ----------
    numerator, denominator : coefficients
    zeros, poles : roots
    fit_error : relative RMS error sqrt(mean |H_fit - H|^2 / |H|^2)
    iterations : SK iterations used
    """

    numerator: np.ndarray
    denominator: np.ndarray
    zeros: np.ndarray
    poles: np.ndarray
    fit_error: float
    iterations: int

    def response(self, freq_hz) -> np.ndarray:
        s = 2j * math.pi * np.asarray(freq_hz, float)
        return np.polyval(self.numerator, s) / np.polyval(self.denominator, s)

    def to_json(self) -> dict:
        return {"numerator": [float(x) for x in self.numerator], "denominator": [float(x) for x in self.denominator],
                "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
                "poles": [[float(p.real), float(p.imag)] for p in self.poles], "fit_error": float(self.fit_error),
                "iterations": self.iterations}

    def __repr__(self) -> str:
        return (f"<Identification: {len(self.zeros)} zeros, {len(self.poles)} poles, fit error {self.fit_error:.3%}; "
                f"poles {', '.join(f'{p:.4g}' for p in self.poles)}>")

    def plot(self, freq_hz, response, title: str = "data and fit"):
        """Bode plot of data (``freq_hz``, complex ``response``) and this fit."""
        from synth.plots import bode_fit

        return bode_fit(freq_hz, response, self, title)

    def plant_section(self, source: str = "") -> dict:
        """The fit as problem-file tables ``{"plant": {...}}`` (written with tomli-w)."""
        table = {"numerator": [float(x) for x in self.numerator], "denominator": [float(x) for x in self.denominator]}
        if source:
            table["source"] = source
        return {"plant": table}

    def report(self) -> str:
        """Orders, fit error, coefficients, zeros and poles."""
        fmt = ", ".join
        return (f"synth identify: {len(self.zeros)} zeros, {len(self.poles)} poles, fit error {self.fit_error:.3%}\n"
                f"numerator:   [{fmt(f'{x:.10g}' for x in self.numerator)}]\n"
                f"denominator: [{fmt(f'{x:.10g}' for x in self.denominator)}]\n"
                f"zeros: {fmt(f'{z:.5g}' for z in self.zeros) or '-'}\n"
                f"poles: {fmt(f'{p:.5g}' for p in self.poles)}")

    def to_pandas(self, freq_hz=None):
        """The fitted response (gain, phase in deg) at ``freq_hz`` (default 0.1-15 Hz) as a DataFrame."""
        import pandas as pd

        f = np.logspace(-1, math.log10(15), 200) if freq_hz is None else np.asarray(freq_hz, float)
        h = self.response(f)
        return pd.DataFrame({"frequency_hz": f, "gain": np.abs(h), "phase_deg": np.degrees(np.unwrap(np.angle(h)))}
                            ).set_index("frequency_hz")


def _solve_sk(s, h, w, m, n):
    """One weighted linear LS: unknowns b_m..b_0, a_{n-1}..a_0 (a_n = 1)."""
    cols = [s**k for k in range(m, -1, -1)] + [-h * s**k for k in range(n - 1, -1, -1)]
    A = np.column_stack(cols) * w[:, None]
    rhs = h * s**n * w
    Ar = np.vstack([A.real, A.imag])
    br = np.concatenate([rhs.real, rhs.imag])
    norms = np.linalg.norm(Ar, axis=0)
    norms[norms == 0] = 1
    x, *_ = np.linalg.lstsq(Ar / norms, br, rcond=None)
    x /= norms
    return x[: m + 1], np.concatenate([[1.0], x[m + 1:]])


def _numerator_for(s, h, den, m):
    """Least-squares numerator for a fixed denominator (relative error)."""
    a = np.polyval(den, s)
    w = 1 / np.abs(h)
    cols = np.column_stack([s**k / a for k in range(m, -1, -1)]) * w[:, None]
    Ar, br = np.vstack([cols.real, cols.imag]), np.concatenate([(h * w).real, (h * w).imag])
    norms = np.linalg.norm(Ar, axis=0)
    norms[norms == 0] = 1
    x, *_ = np.linalg.lstsq(Ar / norms, br, rcond=None)
    return x / norms


def _stabilise(den):
    roots = np.roots(den)
    roots = np.where(roots.real > 0, -roots.real + 1j * roots.imag, roots)
    return np.real(np.poly(roots))


def _rel_error(s, h, num, den):
    return float(np.sqrt(np.mean(np.abs(np.polyval(num, s) / np.polyval(den, s) - h) ** 2 / np.abs(h) ** 2)))


def fit(freq_hz, response, n_zeros: int, n_poles: int, iterations: int = 50) -> Identification:
    """Fit B(s)/A(s) (deg B = n_zeros, deg A = n_poles, A monic, stable) to a frequency response.

    Parameters
    ----------
    freq_hz : array
        Frequencies, Hz.
    response : complex array
        Measured H(j 2 pi f).
    """
    f, h = check_response(freq_hz, response, n_zeros, n_poles)
    w0 = float(np.exp(np.mean(np.log(2 * math.pi * f))))  # normalisation of s
    s = 2j * math.pi * f / w0
    den = np.ones(1)
    weight = 1 / np.abs(h)
    it = 0
    for it in range(1, iterations + 1):
        num, new = _solve_sk(s, h, weight / np.abs(np.polyval(den, s)) if it > 1 else weight, n_zeros, n_poles)
        change = np.max(np.abs(new - np.pad(den, (len(new) - len(den), 0)))) if len(den) == len(new) else np.inf
        den = new
        if change < 1e-12:
            break
    den = _stabilise(den)
    num = _numerator_for(s, h, den, n_zeros)
    best = (num, den, _rel_error(s, h, num, den))

    def residual(x):
        nn, dd = x[: n_zeros + 1], np.concatenate([[1.0], x[n_zeros + 1:]])
        r = (np.polyval(nn, s) / np.polyval(dd, s) - h) / np.abs(h)
        return np.concatenate([r.real, r.imag])

    try:
        sol = least_squares(residual, np.concatenate([num, den[1:]]), method="lm", xtol=1e-14, ftol=1e-14)
        nn, dd = sol.x[: n_zeros + 1], np.concatenate([[1.0], sol.x[n_zeros + 1:]])
        if np.all(np.roots(dd).real < 0):
            err = _rel_error(s, h, nn, dd)
            if err < best[2]:
                best = (nn, dd, err)
    except (ValueError, np.linalg.LinAlgError):
        pass
    num, den, err = best
    # undo the normalisation: multiply B and A by w0^n so A stays monic in s
    num_s = np.array([c * w0 ** (n_poles - k) for c, k in zip(num, range(n_zeros, -1, -1))])
    den_s = np.array([c * w0 ** (n_poles - k) for c, k in zip(den, range(n_poles, -1, -1))])
    return Identification(num_s, den_s, np.roots(num_s) if n_zeros else np.zeros(0, complex), np.roots(den_s), err, it)


#: Most frequencies of a frequency response read from a file.
MAX_ROWS = 10_000


def check_response(freq_hz, response, n_zeros: int, n_poles: int, where="<data>"):
    """Frequencies (Hz) and a complex response fit to identify from: 1-D, the same length, finite,
    positive distinct frequencies, a nonzero response of plausible size, enough points for the orders."""
    try:
        f = np.asarray(freq_hz, float)
        h = np.asarray(response, complex)
    except (TypeError, ValueError):
        raise ProblemError(where, None, "frequencies (Hz) and a complex response as numbers", "other data") from None
    if isinstance(n_zeros, bool) or isinstance(n_poles, bool) or not (
            isinstance(n_zeros, int) and isinstance(n_poles, int) and 0 <= n_zeros <= n_poles and 1 <= n_poles <= 12):
        raise ProblemError(where, "--zeros/--poles", "0 <= zeros <= poles and 1 <= poles <= 12",
                           f"{n_zeros} zeros, {n_poles} poles")
    if f.ndim != 1 or h.shape != f.shape:
        raise ProblemError(where, None, "frequencies and responses as two 1-D arrays of one length",
                           f"shapes {f.shape} and {h.shape}")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ProblemError(where, None, "finite frequencies and responses", "NaN or infinity")
    if np.any(f <= 0) or np.any(f > 1e6):
        raise ProblemError(where, "frequency", "frequencies in Hz above 0 and at most 1e6", "a value out of range")
    if np.any(h == 0) or np.any(np.abs(h) > 1e30) or np.any(np.abs(h) < 1e-30):
        raise ProblemError(where, "gain", "nonzero gains between 1e-30 and 1e30", "a zero or absurd gain")
    need = n_zeros + n_poles + 1
    if len(np.unique(f)) < need:
        raise ProblemError(where, "frequency", f"at least {need} distinct frequencies for {n_zeros} zeros and "
                           f"{n_poles} poles", str(len(np.unique(f))))
    return f, h


def read_frequency_response(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a CSV: a header with ``frequency`` (Hz) and either ``gain`` (linear) or ``gain_db``, and
    ``phase`` (deg), or ``real`` and ``imag``. Returns (frequency in Hz, complex response)."""
    from synth.io import read_numeric_csv

    head, data = read_numeric_csv(path, min_columns=2, min_rows=1, max_rows=MAX_ROWS)
    if head is None:
        raise ProblemError(path, "header", "a header row naming the columns (frequency, gain, phase, ...)", "none")

    def col(*names):
        for n in names:
            if n in head:
                return head.index(n)
        return None

    i_f = col("frequency", "frequency_hz", "f")
    if i_f is None:
        raise ProblemError(path, "header", "a 'frequency' column (Hz)", ", ".join(head)[:80])
    f = data[:, i_f]
    if len(f) < 2:
        raise ProblemError(path, None, "at least two rows of data", str(len(f)))
    if np.any(f <= 0) or np.any(f > 1e6):
        raise ProblemError(path, "frequency", "frequencies in Hz above 0 and at most 1e6", "a value out of range")
    if len(set(head)) != len(head):
        raise ProblemError(path, "header", "each column named once", ", ".join(head)[:80])
    i_re, i_im = col("real", "re"), col("imag", "im")
    i_g, i_gdb, i_p = col("gain", "magnitude"), col("gain_db", "magnitude_db"), col("phase", "phase_deg")
    if i_gdb is not None and np.any(np.abs(data[:, i_gdb]) > 400):
        raise ProblemError(path, "gain_db", "gains within +-400 dB", "a larger value")
    polar = None
    if (i_g is not None or i_gdb is not None) and i_p is not None:
        if i_gdb is None and np.any(data[:, i_g] <= 0):
            raise ProblemError(path, "gain", "positive linear gains", "a value <= 0")
        g = data[:, i_g] if i_g is not None else 10 ** (data[:, i_gdb] / 20)
        polar = g * np.exp(1j * np.radians(data[:, i_p]))
    if i_re is not None and i_im is not None:
        h = data[:, i_re] + 1j * data[:, i_im]
        if polar is not None and np.any(np.abs(polar - h) > 1e-6 * np.abs(h) + 1e-300):
            raise ProblemError(path, "header", "gain and phase that agree with real and imag (or only one pair)",
                               "columns that disagree")
    elif polar is not None:
        h = polar
    else:
        raise ProblemError(path, "header", "columns gain (or gain_db) and phase (deg), or real and imag",
                           ", ".join(head)[:80])
    if np.any(h == 0) or not np.all(np.isfinite(h)):
        raise ProblemError(path, "gain", "a finite nonzero response", "a zero or non-finite value")
    return f, h
