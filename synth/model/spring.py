"""Helical compression spring of round wire, EN 13906-1 (../shared/design/components.md).

Pure functions of the wire diameter ``d``, mean coil diameter ``D``, active coils ``n`` and the
material, all SI (m, N, Pa, kg/m^3). They use only ``casadi`` operations, so they accept floats,
numpy arrays (then return CasADi DM; use ``np.asarray``) and CasADi symbols, like
:mod:`synth.model.lsm`.

EN 13906-1 writes its formulas in mm, N and N/mm^2; the ones below are dimensionally homogeneous
and hold in SI as written, except the surge frequency (given here in its homogeneous form) and the
EN 15800 tolerances (which the standard defines in mm and N; converted inside). Values that
components.md marks "(check)" are flagged where used.
"""

from __future__ import annotations

import math

import casadi as ca


def rate(shear_modulus, d, D, n):
    """Spring rate k = G d^4 / (8 D^3 n) (EN 13906-1), N/m."""
    return shear_modulus * d**4 / (8 * D**3 * n)


def active_coils_for_rate(shear_modulus, d, D, k):
    """Active coils for a rate, n = G d^4 / (8 D^3 k) (EN 13906-1 rearranged)."""
    return shear_modulus * d**4 / (8 * D**3 * k)


def mean_diameter_for_rate(shear_modulus, d, n, k):
    """Mean coil diameter for a rate, D = (G d^4 / (8 n k))^(1/3), m."""
    return (shear_modulus * d**4 / (8 * n * k)) ** (1.0 / 3.0)


def index(d, D):
    """Spring index w = D / d."""
    return D / d


def bergstraesser_factor(w):
    """Stress correction factor k_B = (w + 0.5) / (w - 0.75) (Bergstraesser, EN 13906-1)."""
    return (w + 0.5) / (w - 0.75)


def wahl_factor(w):
    """Wahl factor K_W = (4w - 1)/(4w - 4) + 0.615/w (the alternative correction)."""
    return (4 * w - 1) / (4 * w - 4) + 0.615 / w


def shear_stress(force, d, D):
    """Uncorrected torsional stress tau = 8 D F / (pi d^3) (EN 13906-1), Pa."""
    return 8 * D * force / (math.pi * d**3)


def corrected_stress(force, d, D):
    """Corrected stress tau_k = k_B tau (EN 13906-1; the one for fatigue), Pa."""
    return bergstraesser_factor(D / d) * shear_stress(force, d, D)


def max_load(d, D, allowable_stress):
    """Load at the allowable stress, F_max = pi d^3 tau_allow / (8 D) (static, uncorrected), N."""
    return math.pi * d**3 * allowable_stress / (8 * D)


def total_coils(n, dead_coils=2.0):
    """Total coils n_t = n + 2 (cold-coiled, ends closed and ground; EN 13906-1)."""
    return n + dead_coils


def solid_length(n_t, d, ground=True):
    """Solid length L_c = n_t d with ground ends, (n_t + 1.5) d unground (EN 13906-1, upper bound), m."""
    return n_t * d if ground else (n_t + 1.5) * d


def minimum_gap_sum(n, d, D, dynamic=False):
    """Least sum of the gaps between active coils at the least working length, m.

    S_a = n (0.0015 D^2 / d + 0.1 d) for cold-coiled springs under static load, times 1.5 for
    dynamic loading (EN 13906-1). The formula is homogeneous in length, so it holds in SI.
    """
    s = n * (0.0015 * D * D / d + 0.1 * d)
    return 1.5 * s if dynamic else s


def least_working_length(n, d, D, dead_coils=2.0, ground=True, dynamic=False):
    """Least working length L_n = L_c + S_a (EN 13906-1), m."""
    return solid_length(total_coils(n, dead_coils), d, ground) + minimum_gap_sum(n, d, D, dynamic)


def buckling_argument(L0, D, shear_modulus, youngs_modulus, seating=1.0):
    """The radicand's subtrahend of the buckling formula, ((1 - G/E)/(0.5 + G/E)) (pi D/(nu L0))^2.

    Above 1 the square root has no real value: the spring does not buckle at any deflection.
    ``seating`` is nu: 1 both ends hinged (the LSM's), 0.5 both fixed, 2 fixed-free.
    """
    g = shear_modulus / youngs_modulus
    return (1 - g) / (0.5 + g) * (math.pi * D / (seating * L0)) ** 2


def buckling_deflection(L0, D, shear_modulus, youngs_modulus, seating=1.0):
    """Critical deflection s_K (EN 13906-1), m; +inf where the spring cannot buckle.

    s_K = L0 [1 - sqrt(1 - ((1 - G/E)/(0.5 + G/E)) (pi D/(nu L0))^2)] / (2 (1 - G/E)).
    """
    g = shear_modulus / youngs_modulus
    a = buckling_argument(L0, D, shear_modulus, youngs_modulus, seating)
    s = L0 * (1 - ca.sqrt(ca.fmax(1 - a, 0))) / (2 * (1 - g))
    return ca.if_else(a > 1, math.inf, s)


def surge_frequency(d, D, n, shear_modulus, density):
    """First natural (surge) frequency, both ends seated, f_e = d/(2 pi n D^2) sqrt(G/(2 rho)), Hz.

    This is EN 13906-1's f_e = 3560 d/(n D^2) sqrt(G/rho) (d, D in mm, G in N/mm^2, rho in kg/dm^3)
    in homogeneous form.
    """
    return d / (2 * math.pi * n * D * D) * ca.sqrt(shear_modulus / (2 * density))


# -- EN 15800 (tolerances of cold-coiled compression springs) ------------------------------------
#: Grade factor Q of EN 15800 for grades 1, 2 and 3.
EN15800_GRADE_FACTOR = {1: 0.63, 2: 1.0, 3: 1.6}


def en15800_alpha(d, D):
    """alpha_F = 65.92 d^3.3 / D^1.6 (-0.84 x^3 + 3.781 x^2 - 4.244 x + 2.274), x = w/10, N.

    EN 15800 in mm and N (components.md, "(check)"); ``d`` and ``D`` are given in m here.
    """
    dm, Dm = d * 1e3, D * 1e3
    x = Dm / dm / 10
    return 65.92 * dm**3.3 / Dm**1.6 * (-0.84 * x**3 + 3.781 * x**2 - 4.244 * x + 2.274)


def en15800_coil_factor(n):
    """k_F = 1/(3 n^2) + 8/(5 n) + 0.803 (EN 15800)."""
    return 1 / (3 * n * n) + 8 / (5 * n) + 0.803


def en15800_load_tolerance(force, d, D, n, grade=2):
    """Permissible deviation of a spring force, A_F = (alpha_F k_F + 0.015 F) Q (EN 15800), +-N."""
    return (en15800_alpha(d, D) * en15800_coil_factor(n) + 0.015 * force) * EN15800_GRADE_FACTOR[grade]


def en15800_free_length_tolerance(d, D, n, k, grade=2):
    """Permissible deviation of the free length, A_L0 = alpha_F k_F Q / k (EN 15800, "(check)"), +-m.

    ``k`` in N/m; alpha_F k_F Q is in N, so the quotient is in m.
    """
    return en15800_alpha(d, D) * en15800_coil_factor(n) * EN15800_GRADE_FACTOR[grade] / k
