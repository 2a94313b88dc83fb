"""Transfer-function fit to frequency-response data (paper section 5.2; the job of MATLAB's invfreqs).

Sanathanan-Koerner iteration: linearised weighted least squares B(s) - H A(s) = 0 with weights
1 / (|A_prev(s)| |H|) (relative error), repeated until A settles; then unstable poles are reflected
into the left half plane, the numerator refitted, and the whole fit refined by nonlinear least
squares on the relative error, kept only if it stays stable and fits better. Frequencies are
normalised internally so the powers of s stay of order one.

What data can be fitted (:func:`check_response`, shared by ``synth identify`` and ``synth calibrate``):
the frequencies must span at least a factor of :data:`MIN_SPAN` (an octave) from the lowest to the
highest, and hold at least zeros + poles + 1 distinct values (the fit's free parameters: the numerator's
zeros + 1 coefficients and the monic denominator's poles; each frequency gives two equations, so this
is twice what the algebra needs), frequencies within a relative :data:`FREQUENCY_RESOLUTION` of each
other counting once (a CSV's rounding). A fit whose zeros or poles lie in the right half plane says so
(``rhp_zeros``, ``rhp_poles``, ``warnings``): a non-minimum-phase or unstable plant is rarely what a
rig has and usually means too little or inconsistent data.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from synth.errors import ARGUMENT, ProblemError
from synth.io import read_numeric_csv
from synth.result import ResultMixin, json_result, pick_frame

#: A relative RMS fit error above which identify warns that the fit does not describe the data.
POOR_FIT = 0.10


@dataclass(frozen=True, repr=False)
class Identification(ResultMixin):
    """A fitted transfer function, descending powers of s, denominator monic.

    Attributes
    ----------
    numerator : numpy.ndarray
        Numerator coefficients, descending powers of s.
    denominator : numpy.ndarray
        Denominator coefficients (monic), descending powers of s.
    zeros : numpy.ndarray
        Roots of the numerator.
    poles : numpy.ndarray
        Roots of the denominator.
    fit_error : float
        Relative RMS error sqrt(mean |H_fit - H|^2 / |H|^2).
    iterations : int
        SK iterations used.

    Examples
    --------
    >>> import synth
    >>> fit = synth.identify("response.csv", zeros=1, poles=4)  # doctest: +SKIP
    >>> fit.fit_error < 0.01  # doctest: +SKIP
    True
    """

    numerator: np.ndarray
    denominator: np.ndarray
    zeros: np.ndarray
    poles: np.ndarray
    fit_error: float
    iterations: int

    def response(self, freq_hz) -> np.ndarray:
        """The fitted transfer function at some frequencies.

        Parameters
        ----------
        freq_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        numpy.ndarray
            Complex response (the data's unit, e.g. N per rad/s).

        Examples
        --------
        >>> abs(fit.response([1.0]))  # doctest: +SKIP
        array([...])
        """
        s = 2j * math.pi * np.asarray(freq_hz, float)
        return np.polyval(self.numerator, s) / np.polyval(self.denominator, s)

    @property
    def rhp_zeros(self) -> int:
        """Zeros in the right half plane (non-minimum phase).

        Examples
        --------
        >>> fit.rhp_zeros  # doctest: +SKIP
        0
        """
        return _rhp(self.zeros)

    @property
    def rhp_poles(self) -> int:
        """Poles in the right half plane (an unstable plant).

        Examples
        --------
        >>> fit.rhp_poles  # doctest: +SKIP
        0
        """
        return _rhp(self.poles)

    @property
    def warnings(self) -> tuple:
        """What a user should know about the fit (right-half-plane zeros or poles, a fit that misses the
        data by more than :data:`POOR_FIT`), one line each.

        Examples
        --------
        >>> fit.warnings  # doctest: +SKIP
        ()
        """
        out = []
        if self.fit_error > POOR_FIT:
            out.append(
                f"the fit misses the data by {self.fit_error:.1%} (relative RMS): the data may come from an "
                "unstable plant (the fit is kept stable, so a right-half-plane pole cannot show), have the phase "
                "sign flipped, or need other orders"
            )
        for count, what, means in ((self.rhp_zeros, "zero", "non-minimum phase"), (self.rhp_poles, "pole", "unstable")):
            if count:
                out.append(
                    f"the fit has {count} right-half-plane {what}{'s' if count > 1 else ''} ({means}): "
                    "check the data (phase sign, spread, noise) and the orders"
                )
        return tuple(out)

    @json_result
    def to_json(self) -> dict:
        """The ``synth identify --json`` object.

        Returns
        -------
        dict
            JSON-able: coefficients, zeros and poles as [re, im], fit error, iterations, warnings.

        Examples
        --------
        >>> fit.to_json()["rhp_poles"]  # doctest: +SKIP
        0
        """
        return {
            "numerator": [float(x) for x in self.numerator],
            "denominator": [float(x) for x in self.denominator],
            "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
            "poles": [[float(p.real), float(p.imag)] for p in self.poles],
            "fit_error": float(self.fit_error),
            "iterations": self.iterations,
            "rhp_zeros": self.rhp_zeros,
            "rhp_poles": self.rhp_poles,
            "warnings": list(self.warnings),
        }

    def __repr__(self) -> str:
        return (
            f"<Identification: {'fitted' if not self.warnings else 'fitted, with WARNINGS'}; "
            f"{len(self.zeros)} zeros, {len(self.poles)} poles, fit error {self.fit_error:.3%}; "
            f"poles {', '.join(f'{p:.4g}' for p in self.poles)}>"
        )

    def _summary(self) -> tuple:
        figures = [
            ("orders", f"{len(self.zeros)} zeros, {len(self.poles)} poles"),
            ("fit error (relative RMS)", f"{self.fit_error:.3%}"),
            ("poles", ", ".join(f"{p:.4g}" for p in self.poles) + " rad/s"),
            ("zeros", (", ".join(f"{z:.4g}" for z in self.zeros) or "-") + " rad/s"),
        ]
        failing = [("warning", w) for w in self.warnings]
        status = "fitted" if not self.warnings else "fitted, with WARNINGS"
        return "Identification", status, not self.warnings, figures, failing

    def plot(self, freq_hz=None, response=None, title: str = "data and fit") -> dict:
        """The Bode plot of this fit, over the data when given.

        Parameters
        ----------
        freq_hz : array_like, optional
            The data's frequencies, Hz (default: the fit alone over 0.1-15 Hz).
        response : array_like, optional
            The data's complex response at ``freq_hz``.
        title : str
            The figure's title.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``{"bode": figure}``, a figure of its own (not pyplot's).

        Examples
        --------
        >>> fit.plot(f, h)['bode']  # doctest: +SKIP
        <Figure size 700x650 with 2 Axes>
        """
        from synth.plots import bode_fit, subplots  # lazy: matplotlib (start-up time)

        if freq_hz is not None and response is not None:
            return {"bode": bode_fit(freq_hz, response, self, title)}
        f = np.logspace(-1, math.log10(15), 400)
        h = self.response(f)
        fig, (a1, a2) = subplots(2, 1, figsize=(7, 6.5), sharex=True)
        a1.semilogx(f, 20 * np.log10(np.abs(h)), label=f"fit (error {self.fit_error:.2%})")
        a2.semilogx(f, np.degrees(np.unwrap(np.angle(h))))
        a1.set_ylabel("gain (dB re 1 N per rad/s)")
        a2.set_ylabel("phase (deg)")
        a2.set_xlabel("frequency (Hz)")
        a1.set_title("fit" if title == "data and fit" else title)
        a1.legend(fontsize=8)
        for a in (a1, a2):
            a.grid(True, which="both", alpha=0.3)
        return {"bode": fig}

    def plant_section(self, source: str = "") -> dict:
        """The fit as problem-file tables ``{"plant": {...}}`` (written with tomli-w).

        Parameters
        ----------
        source : str
            The ``source`` text of the [plant] ("" : none).

        Returns
        -------
        dict
            ``{"plant": {"numerator": [...], "denominator": [...]}}``.

        Examples
        --------
        >>> fit.plant_section()["plant"]["denominator"][0]  # doctest: +SKIP
        1.0
        """
        table: dict[str, list[float] | str] = {
            "numerator": [float(x) for x in self.numerator],
            "denominator": [float(x) for x in self.denominator],
        }
        if source:
            table["source"] = source
        return {"plant": table}

    def report(self) -> str:
        """Orders, fit error, coefficients, zeros and poles.

        Returns
        -------
        str
            Text, one figure a line, then the warnings.

        Examples
        --------
        >>> print(fit.report())  # doctest: +SKIP
        synth identify: 1 zeros, 4 poles, ...
        """
        fmt = ", ".join
        return (
            f"synth identify: {len(self.zeros)} zeros, {len(self.poles)} poles, fit error {self.fit_error:.3%}\n"
            f"numerator:   [{fmt(f'{x:.10g}' for x in self.numerator)}]\n"
            f"denominator: [{fmt(f'{x:.10g}' for x in self.denominator)}]\n"
            f"zeros: {fmt(f'{z:.5g}' for z in self.zeros) or '-'}\n"
            f"poles: {fmt(f'{p:.5g}' for p in self.poles)}" + "".join(f"\nwarning: {w}" for w in self.warnings)
        )

    def to_pandas(self, what="response", freq_hz=None):
        """The fit as a table.

        Parameters
        ----------
        what : {"response", "roots"}
            ``"response"``: gain and phase (deg) at ``freq_hz``; ``"roots"``: the zeros and poles (rad/s).
            An array here is taken as ``freq_hz`` (the former signature ``to_pandas(freq_hz)``).
        freq_hz : array_like, optional
            Frequencies of the response, Hz (default: 200 from 0.1 to 15 Hz).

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
        >>> fit.to_pandas("roots")  # doctest: +SKIP
        """
        import pandas as pd  # lazy: pandas (start-up time)

        if not isinstance(what, str):  # to_pandas(freq_hz), as before
            what, freq_hz = "response", what

        def response():
            f = np.logspace(-1, math.log10(15), 200) if freq_hz is None else np.asarray(freq_hz, float)
            h = self.response(f)
            return pd.DataFrame(
                {"frequency_hz": f, "gain": np.abs(h), "phase_deg": np.degrees(np.unwrap(np.angle(h)))}
            ).set_index("frequency_hz")

        def roots():
            rows = [("zero", z) for z in self.zeros] + [("pole", p) for p in self.poles]
            return pd.DataFrame(
                [{"kind": k, "real": float(np.real(r)), "imag": float(np.imag(r))} for k, r in rows],
                columns=["kind", "real", "imag"],
            )

        return pick_frame(what, {"response": response, "roots": roots})


def _rhp(roots) -> int:
    """Roots with a positive real part (beyond rounding: Re > 1e-9 |root|)."""
    r = np.asarray(roots, complex)
    return int(np.count_nonzero(r.real > 1e-9 * np.abs(r)))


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
    return x[: m + 1], np.concatenate([[1.0], x[m + 1 :]])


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
        nn, dd = x[: n_zeros + 1], np.concatenate([[1.0], x[n_zeros + 1 :]])
        r = (np.polyval(nn, s) / np.polyval(dd, s) - h) / np.abs(h)
        return np.concatenate([r.real, r.imag])

    try:
        sol = least_squares(residual, np.concatenate([num, den[1:]]), method="lm", xtol=1e-14, ftol=1e-14)
        nn, dd = sol.x[: n_zeros + 1], np.concatenate([[1.0], sol.x[n_zeros + 1 :]])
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
#: Least ratio of the highest to the lowest frequency of data to fit (an octave).
MIN_SPAN = 2.0
#: Frequencies within this relative distance of each other count as one (the rounding of a CSV).
FREQUENCY_RESOLUTION = 1e-6
#: Largest disagreement of two columns that give one quantity (gain and gain_db; f and frequency).
GAIN_TOLERANCE_DB = 0.01
PHASE_TOLERANCE_DEG = 0.01
FREQUENCY_TOLERANCE = 1e-6


def distinct_frequencies(freq_hz) -> int:
    """How many distinct frequencies: in increasing order, a frequency counts when it lies more than a
    relative :data:`FREQUENCY_RESOLUTION` above the last one counted (the rounding of a CSV)."""
    count, last = 0, -math.inf
    for x in np.sort(np.asarray(freq_hz, float)):
        if x > last * (1 + FREQUENCY_RESOLUTION):
            count, last = count + 1, x
    return count


def check_spread(freq_hz, need: int, where, purpose: str) -> None:
    """Frequencies spread enough to fit ``need`` distinct ones for ``purpose``: at least ``need``
    distinct values (:func:`distinct_frequencies`) spanning at least a factor of :data:`MIN_SPAN`."""
    f = np.asarray(freq_hz, float)
    n = distinct_frequencies(f)
    if n < need:
        raise ProblemError(
            where,
            "frequency",
            f"at least {need} distinct frequencies for {purpose} (frequencies "
            f"within a relative {FREQUENCY_RESOLUTION:g} count once)",
            f"{n} in {f.min():.13g} to {f.max():.13g} Hz",
        )
    if f.max() < MIN_SPAN * f.min():
        raise ProblemError(
            where,
            "frequency",
            f"frequencies spanning at least a factor of {MIN_SPAN:g} (highest / lowest) for {purpose}",
            f"{f.min():.13g} to {f.max():.13g} Hz (a factor of {f.max() / f.min():.6g})",
        )


#: The largest denominator degree :func:`fit` takes.
MAX_POLES = 12


def check_orders(n_zeros, n_poles) -> None:
    """Whole numbers 0 <= zeros <= poles, 1 <= poles <= :data:`MAX_POLES` (a ProblemError naming
    ``zeros/poles`` otherwise)."""
    if not (_whole(n_zeros) and _whole(n_poles) and 0 <= n_zeros <= n_poles and 1 <= n_poles <= MAX_POLES):
        raise ProblemError(
            ARGUMENT,
            "zeros/poles",
            f"0 <= zeros <= poles and 1 <= poles <= {MAX_POLES}",
            f"{str(n_zeros)[:20]} zeros, {str(n_poles)[:20]} poles",
        )


def _whole(value) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_response(freq_hz, response, n_zeros: int, n_poles: int, where="<data>", spread: bool = True):
    """Frequencies (Hz) and a complex response fit to identify from: 1-D, the same length, finite,
    positive frequencies, a nonzero response of plausible size and (``spread``, see
    :func:`check_spread`) enough distinct frequencies for the orders over at least an octave."""
    try:
        f = np.asarray(freq_hz, float)
        h = np.asarray(response, complex)
    except (TypeError, ValueError):
        raise ProblemError(where, None, "frequencies (Hz) and a complex response as numbers", "other data") from None
    check_orders(n_zeros, n_poles)
    if f.ndim != 1 or h.shape != f.shape:
        raise ProblemError(
            where, None, "frequencies and responses as two 1-D arrays of one length", f"shapes {f.shape} and {h.shape}"
        )
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ProblemError(where, None, "finite frequencies and responses", "NaN or infinity")
    if np.any(f <= 0) or np.any(f > 1e6):
        raise ProblemError(where, "frequency", "frequencies in Hz above 0 and at most 1e6", "a value out of range")
    if np.any(h == 0) or np.any(np.abs(h) > 1e30) or np.any(np.abs(h) < 1e-30):
        raise ProblemError(where, "gain", "nonzero gains between 1e-30 and 1e30", "a zero or absurd gain")
    if spread:
        check_spread(f, n_zeros + n_poles + 1, where, f"{n_zeros} zeros and {n_poles} poles")
    return f, h


#: The column names of each quantity a frequency-response CSV may give (any one of them).
COLUMNS = {
    "frequency": ("frequency", "frequency_hz", "f"),
    "gain": ("gain", "magnitude"),
    "gain_db": ("gain_db", "magnitude_db"),
    "phase": ("phase", "phase_deg"),
    "real": ("real", "re"),
    "imag": ("imag", "im"),
}


def _disagree(a, b, quantity):
    """Rows where two columns of one quantity (or gain and gain_db) disagree beyond their tolerance."""
    if quantity == "frequency":
        return np.abs(a - b) > FREQUENCY_TOLERANCE * np.maximum(np.abs(a), np.abs(b))
    if quantity in ("gain_db",):
        return np.abs(a - b) > GAIN_TOLERANCE_DB
    if quantity == "gain":  # linear gains compared in dB (0.01 dB is 1.2e-3 relative)
        with np.errstate(divide="ignore", invalid="ignore"):
            return ~(np.abs(20 * np.log10(np.abs(a) / np.abs(b))) <= GAIN_TOLERANCE_DB)
    if quantity == "phase":  # the same angle, in deg, whatever the wrapping
        return np.abs((a - b + 180.0) % 360.0 - 180.0) > PHASE_TOLERANCE_DEG
    return np.abs(a - b) > 1e-6 * np.maximum(np.abs(a), np.abs(b))


def read_frequency_response(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a CSV: a header with ``frequency`` (Hz) and either ``gain`` (linear) or ``gain_db``, and
    ``phase`` (deg), or ``real`` and ``imag``. Returns (frequency in Hz, complex response).

    Every column given is used: two columns of one quantity (``f`` and ``frequency``, ``phase`` and
    ``phase_deg``, ...) must agree, ``gain`` and ``gain_db`` within 0.01 dB (1.2e-3 relative), gain and
    phase with real and imag within 1e-6; otherwise the file is refused as ambiguous. The spread of
    the frequencies is checked by :func:`check_response`."""

    head, data = read_numeric_csv(path, min_columns=2, min_rows=1, max_rows=MAX_ROWS)
    if head is None:
        raise ProblemError(path, "header", "a header row naming the columns (frequency, gain, phase, ...)", "none")
    if len(set(head)) != len(head):
        raise ProblemError(path, "header", "each column named once", ", ".join(head)[:80])
    given = {q: [n for n in names if n in head] for q, names in COLUMNS.items()}

    def agreed(quantity):
        """The one column of a quantity (None when absent), after checking its aliases agree."""
        names = given[quantity]
        if not names:
            return None
        first = data[:, head.index(names[0])]
        for other in names[1:]:
            bad = _disagree(first, data[:, head.index(other)], quantity)
            if np.any(bad):
                k = int(np.argmax(bad))
                raise ProblemError(
                    path,
                    other,
                    f"the same values as {names[0]} (or only one of the columns)",
                    f"row {k + 1}: {names[0]} {first[k]:.10g}, {other} {data[k, head.index(other)]:.10g}",
                )
        return first

    f = agreed("frequency")
    if f is None:
        raise ProblemError(path, "header", "a 'frequency' column (Hz)", ", ".join(head)[:80])
    if len(f) < 2:
        raise ProblemError(path, None, "at least two rows of data", str(len(f)))
    if np.any(f <= 0) or np.any(f > 1e6):
        raise ProblemError(path, "frequency", "frequencies in Hz above 0 and at most 1e6", "a value out of range")
    gain, gain_db, phase = agreed("gain"), agreed("gain_db"), agreed("phase")
    re, im = agreed("real"), agreed("imag")
    if gain_db is not None and np.any(np.abs(gain_db) > 400):
        raise ProblemError(path, given["gain_db"][0], "gains within +-400 dB", "a larger value")
    if gain is not None and np.any(gain <= 0):
        raise ProblemError(path, given["gain"][0], "positive linear gains", "a value <= 0")
    if gain is not None and gain_db is not None:
        bad = _disagree(gain, 10 ** (gain_db / 20), "gain")
        if np.any(bad):
            k = int(np.argmax(bad))
            raise ProblemError(
                path,
                given["gain_db"][0],
                f"gain and gain_db that agree within {GAIN_TOLERANCE_DB:g} dB (or only one of them)",
                f"row {k + 1}: gain {gain[k]:.10g} ({20 * math.log10(gain[k]):.6g} dB), gain_db {gain_db[k]:.10g}",
            )
    polar = None
    if (gain is not None or gain_db is not None) and phase is not None:
        g = gain if gain is not None else 10 ** (gain_db / 20)
        polar = g * np.exp(1j * np.radians(phase))
    if re is not None and im is not None:
        h = re + 1j * im
        if polar is not None and np.any(np.abs(polar - h) > 1e-6 * np.abs(h) + 1e-300):
            raise ProblemError(
                path,
                "header",
                "gain and phase that agree with real and imag (or only one pair)",
                "columns that disagree",
            )
    elif polar is not None:
        h = polar
    else:
        raise ProblemError(
            path, "header", "columns gain (or gain_db) and phase (deg), or real and imag", ", ".join(head)[:80]
        )
    if np.any(h == 0) or not np.all(np.isfinite(h)):
        raise ProblemError(path, "gain", "a finite nonzero response", "a zero or non-finite value")
    return f, h
