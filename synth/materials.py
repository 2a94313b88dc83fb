"""Built-in torsion-bar materials: shear modulus and allowable static shear stress, with sources.

Values follow ../shared/design/components.md. Entries marked "(check)" there are typical values
that a parameter sheet must cite before it relies on them; the ``source`` says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TorsionBarMaterial:
    """A torsion-bar material.

    Attributes
    ----------
    name : key used in problem files (``[torsion_bar] material = "..."``)
    shear_modulus : G, Pa
    allowable_shear_stress : tau_P, static, Pa
    source : where the numbers come from; "(check)" marks values awaiting a citation
    """

    name: str
    shear_modulus: float
    allowable_shear_stress: float
    source: str


MATERIALS = {
    m.name: m
    for m in [
        TorsionBarMaterial(
            "51CrV4-preset",
            78.5e9,
            1020e6,
            "EN 10089 hot-rolled spring steel, hardened and tempered, pre-set (scragged) bar; "
            "tau_P per DIN 2091 practice as quoted in components.md (check)",
        ),
        TorsionBarMaterial(
            "51CrV4",
            78.5e9,
            700e6,
            "EN 10089 hot-rolled spring steel, not pre-set; tau_P per DIN 2091 practice as quoted "
            "in components.md (check)",
        ),
        TorsionBarMaterial(
            "liu2018",
            75.4e9,
            845e6,
            "Liu et al. 2018, section 2.2.6: the values implied by its design example "
            "(T' = 2.52 N*m/deg, d = 9.4 mm, L_tor = 400 mm, Q_C = 100 N*m), model.md section 3",
        ),
    ]
}


@dataclass(frozen=True)
class SpringWire:
    """A spring-wire material for helical compression springs (components.md, EN 10270).

    Attributes
    ----------
    name : key (``"EN10270-1-SH"``)
    shear_modulus, youngs_modulus : G, E, Pa
    density : kg/m^3
    strength : (cap, a, b): minimum tensile strength R_m = min(cap, a - b log10(d / 1 mm)) MPa
    allowable_fraction : permissible static shear stress as a fraction of R_m (0.5 patented
        cold-drawn, 0.6 oil-tempered)
    solid_fraction : permissible uncorrected stress at solid length as a fraction of R_m
    diameter_range : (min, max) wire diameters of the grade, m
    source : where the numbers come from; "(check)" marks values awaiting a citation
    """

    name: str
    shear_modulus: float
    youngs_modulus: float
    density: float
    strength: tuple
    allowable_fraction: float
    solid_fraction: float
    diameter_range: tuple
    source: str

    def tensile_strength(self, d):
        """Minimum tensile strength R_m at wire diameter ``d`` (m), Pa."""

        cap, a, b = self.strength
        return min(cap, a - b * math.log10(d * 1e3)) * 1e6

    def allowable_stress(self, d):
        """Permissible static shear stress tau_allow = fraction R_m(d), Pa."""
        return self.allowable_fraction * self.tensile_strength(d)


SPRING_WIRES = {
    w.name: w
    for w in [
        SpringWire(
            "EN10270-1-SH",
            81.5e9,
            206e9,
            7850.0,
            (2660, 2220, 820),
            0.5,
            0.56,
            (0.3e-3, 20e-3),
            "EN 10270-1 SH patented cold-drawn spring wire: G, E and R_m(d) approximation as quoted in "
            "components.md; tau_allow = 0.5 R_m and 0.56 R_m at solid length per EN 13906-1 practice (check)",
        ),
        SpringWire(
            "EN10270-1-DH",
            81.5e9,
            206e9,
            7850.0,
            (2800, 2218, 817),
            0.5,
            0.56,
            (0.05e-3, 20e-3),
            "EN 10270-1 DH patented cold-drawn spring wire: G, E and R_m(d) approximation as quoted in "
            "components.md; tau_allow = 0.5 R_m and 0.56 R_m at solid length per EN 13906-1 practice (check)",
        ),
        SpringWire(
            "EN10270-2-VDSiCr",
            79.5e9,
            206e9,
            7850.0,
            (2080, 2125, 466),
            0.6,
            0.56,
            (0.5e-3, 10e-3),
            "EN 10270-2 VDSiCr oil-tempered valve-spring wire: G, E and R_m(d) approximation as quoted in "
            "components.md; tau_allow = 0.6 R_m (oil-tempered) per EN 13906-1 practice (check)",
        ),
    ]
}
