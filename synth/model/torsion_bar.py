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
