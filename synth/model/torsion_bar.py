"""Solid round torsion bar (paper section 2.2.3, Eq. 33-36; model.md section 3)."""

from __future__ import annotations

import math


def rate_from_geometry(shear_modulus, d, length):
    """T' = G pi d^4 / (32 L) (Eq. 34), N*m/rad."""
    return shear_modulus * math.pi * d**4 / (32 * length)


def length_for_rate(shear_modulus, d, T_prime):
    """L = G pi d^4 / (32 T') (Eq. 34), m."""
    return shear_modulus * math.pi * d**4 / (32 * T_prime)


def peak_torque(design_torque, T_prime, half_stroke):
    """Largest torque on the bar, Q_C + T' q_H (at q = +q_H at the design setting), N*m."""
    return design_torque + T_prime * half_stroke


def shear_stress(torque, d):
    """tau = 16 M / (pi d^3), Pa."""
    return 16 * torque / (math.pi * d**3)


def min_diameter(torque, allowable_shear_stress):
    """Least diameter for a torque, d = (16 M / (pi tau_P))^(1/3) (Eq. 33), m."""
    return (16 * torque / (math.pi * allowable_shear_stress)) ** (1.0 / 3.0)


def no_reversal_rate_limit(min_force, reel_radius, half_stroke):
    """Largest T' with no torque reversal at the smallest setting, F_min R / q_H (model.md 3), N*m/rad."""
    return min_force * reel_radius / half_stroke


def complete(shear_modulus, allowable_shear_stress, design_torque, half_stroke, T_prime=None, d=None, length=None):
    """Complete a torsion bar from what is given (model.md section 3), SI.

    - T' absent: T' from d and the length (Eq. 34); both are then needed;
    - d and the length absent: d is the least diameter for the stress limit at the peak torque
      Q_C + T' q_H (Eq. 33) and the length follows from T' (Eq. 34);
    - one of d and the length absent: it follows from T' and the other (Eq. 34).

    Returns
    -------
    (T_prime, d, length)
    """
    G = shear_modulus
    if T_prime is None:
        if d is None or length is None:
            raise ValueError("T_prime, or both d and the length, are needed")
        return rate_from_geometry(G, d, length), d, length
    if d is None and length is None:
        d = min_diameter(peak_torque(design_torque, T_prime, half_stroke), allowable_shear_stress)
        return T_prime, d, length_for_rate(G, d, T_prime)
    if d is None:
        return T_prime, (32 * T_prime * length / (G * math.pi)) ** 0.25, length
    if length is None:
        return T_prime, d, length_for_rate(G, d, T_prime)
    return T_prime, d, length
