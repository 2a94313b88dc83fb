"""Built-in torsion-bar materials: shear modulus and allowable static shear stress, with sources.

Values follow ../shared/design/components.md. Entries marked "(check)" there are typical values
that a parameter sheet must cite before it relies on them; the ``source`` says so.
"""

from __future__ import annotations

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
            "51CrV4-preset", 78.5e9, 1020e6,
            "EN 10089 hot-rolled spring steel, hardened and tempered, pre-set (scragged) bar; "
            "tau_P per DIN 2091 practice as quoted in components.md (check)"),
        TorsionBarMaterial(
            "51CrV4", 78.5e9, 700e6,
            "EN 10089 hot-rolled spring steel, not pre-set; tau_P per DIN 2091 practice as quoted "
            "in components.md (check)"),
        TorsionBarMaterial(
            "liu2018", 75.4e9, 845e6,
            "Liu et al. 2018, section 2.2.6: the values implied by its design example "
            "(T' = 2.52 N*m/deg, d = 9.4 mm, L_tor = 400 mm, Q_C = 100 N*m), model.md section 3"),
    ]
}
