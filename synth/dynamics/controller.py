"""The force controller: PD with incomplete derivative and the correction link (Eq. 61-62)."""

from __future__ import annotations

import functools

import control as ct
import numpy as np

from synth import loop
from synth.problem.types import ControllerSpec


def _pd(spec: ControllerSpec) -> tuple[list, list]:
    """Numerator and denominator of C(s) = P + D N s / (s + N) = ((P + D N) s + P N) / (s + N) (Eq. 61)."""
    return [spec.P + spec.D * spec.N, spec.P * spec.N], [1.0, spec.N]


def _correction(spec: ControllerSpec) -> tuple[list, list]:
    """Numerator and denominator of Gc(s) = (tau_z s + 1) / (tau_p s + 1) (Eq. 62)."""
    return [spec.correction_zero_time, 1.0], [spec.correction_pole_time, 1.0]


def pd_tf(spec: ControllerSpec) -> ct.TransferFunction:
    """C(s) = P + D N s / (s + N) (Eq. 61): force error (N) to speed command (rad/s)."""
    return ct.tf(*_pd(spec))


def correction_tf(spec: ControllerSpec) -> ct.TransferFunction:
    """Gc(s) = (tau_z s + 1) / (tau_p s + 1) (Eq. 62)."""
    return ct.tf(*_correction(spec))


def controller_polynomials(spec: ControllerSpec) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of C(s) Gc(s) = [((P + D N) s + P N)(tau_z s + 1)] / [(s + N)(tau_p s + 1)]
    (:func:`synth.loop.controller_polynomials`, which the loop's window uses)."""
    return loop.controller_polynomials(spec.P, spec.D, spec.N, spec.correction_zero_time, spec.correction_pole_time)


def controller_tf(spec: ControllerSpec) -> ct.TransferFunction:
    """The whole controller C(s) Gc(s) (Eq. 61 times Eq. 62)."""
    return ct.tf(*controller_polynomials(spec))


@functools.lru_cache(maxsize=256)
def discrete_controller(spec: ControllerSpec, period: float):
    """State-space matrices (A, B, C, D) of C(s) Gc(s) discretised by Tustin at the servo period."""
    sysd = ct.c2d(ct.ss(controller_tf(spec)), period, method="tustin")
    out = tuple(np.asarray(m, float) for m in (sysd.A, sysd.B, sysd.C, sysd.D))
    for m in out:
        m.flags.writeable = False  # shared by the cache
    return out
