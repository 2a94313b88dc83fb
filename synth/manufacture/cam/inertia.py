"""The cam unit's moving parts in the two-inertia model (model.md section 1e).

**The moving parts** (:func:`cam_inertia`, the sheet's ``inertia``): the followers' rollers and springs, whose
guides are on the output frame with the reel, add their inertia about the LSM axis at q = 0 to ``[dynamics] J2``;
the followers' radial motion m_f s'(q)^2 is a term in q' alone, zero at q = 0, and adds nothing to either row
(:attr:`CamInertia.RULE`, as the springs' assemblies: :mod:`synth.model.assembly`). The cam disc (its outline x the
roller width, steel, no bore) turns with the input shaft: it is part of the LSM input terminal, ``J_in`` of Eq. 44,
which the file's ``J1`` holds as given (liu2018's is calibrated to the identified plant); the sheet reports it.
``buildable.json`` carries the J2 with the followers (their share in ``J2_assemblies``), so that ``synth verify
buildable.json`` verifies the built unit; the reel's inertia does not enter the loop's G1 (the reel held), so
the sheet's requirements, checked with the file's ``[dynamics]``, are those of the buildable file too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from synth.manufacture.cam.common import column
from synth.manufacture.cam.geometry import Outline, outline_samples
from synth.manufacture.springs import SpringDesign
from synth.model import assembly
from synth.model import cam as cam_model
from synth.requirements import DENSE_POINTS

#: Density of the cam and the rollers (steel), kg/m^3.
STEEL_DENSITY = 7850.0
#: Points of each arc (fillets and dwell arcs) in the cam's section (its area and polar moment).
ARC_POINTS = 181


@dataclass(frozen=True)
class CamInertia:
    """The cam unit's moving parts in the two-inertia model (model.md section 1e), SI.

    Which terminal carries which part, as for the springs' LSM (:mod:`synth.model.assembly`): the cam sits on the
    LSM's input shaft (theta1, where the springs' inner hinges sit; the torsion bar inside it), the followers'
    radial guides on the output frame with the reel (theta2, the outer hinges'). The parts enter by rows of their
    inertia matrix at q = 0 (:data:`RULE`): the followers add to J2; the cam disc is part of the LSM input
    terminal, ``[dynamics] J_in`` of Eq. 44, which the file's J1 holds (as given or calibrated): it is reported
    (``cam_inertia``), not added.

    Attributes
    ----------
    cam_mass, cam_inertia : the cam disc (its outline x the roller width, steel, no bore), kg; about the LSM axis,
        kg*m^2
    roller_mass, spring_mass : one follower's roller (a steel cylinder r_r x b) and spring, kg
    followers_inertia : every follower's roller and spring about the LSM axis at q = 0 (the spring along the
        follower's line from the roller outward, its installed length at q = 0), kg*m^2
    J2_added : the followers';  J2_held : what the reel sees with theta1 held (J2_added plus the followers' radial
        motion at q = 0, which is zero: s'(0) = 0), kg*m^2
    reflected_max : the followers' radial motion reflected to q, N m_f s'(q)^2 with m_f the roller and a third of
        the spring (Rayleigh), its largest over the stroke (0 at q = 0), kg*m^2
    roller_spin : the rollers' spin as they roll on the cam reflected to q, N m_r rho_c^2 / 4 (rho_c the cam
        surface's radius at q = 0; a solid roller), kg*m^2: not counted (:data:`NOT_COUNTED`)
    """

    cam_mass: float
    cam_inertia: float
    roller_mass: float
    spring_mass: float
    followers_inertia: float
    J2_added: float
    J2_held: float
    reflected_max: float
    roller_spin: float

    #: How the parts enter the two-inertia model, in words.
    RULE = (
        "lumped by rows of the parts' inertia matrix at q = 0, as the springs' assemblies (synth.model.assembly): "
        "J2 += the followers' rollers and springs about the LSM axis (their guides on the output frame with the reel, "
        "theta2); the cam disc turns with the input shaft (theta1): it is part of the LSM input terminal J_in of "
        "Eq. 44, which [dynamics] J1 holds as the file gives it (reported as cam_inertia, not added); a term in q' "
        "alone (the followers' radial motion m_f s'(q)^2, zero at q = 0) adds nothing to either row "
        "(M11 + M12 = M22 + M12 = 0)"
    )
    #: What is not counted (the sheet says so).
    NOT_COUNTED = (
        "not counted: the follower carriers, roller axles and bearings and the guides (not designed here; add their "
        "inertia about the LSM axis to [dynamics] J2), a shaft bore (it lessens the cam's) and the rollers' spin as "
        "they roll on the cam (roller_spin, a term in q' alone as the radial motion)"
    )

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.update(rule=self.RULE, not_counted=self.NOT_COUNTED, density=STEEL_DENSITY)
        return out


def section(shape: Outline) -> tuple:
    """(area, polar second moment about the shaft's axis) of the closed outline, the lobes' surface points, the
    fillets and the dwell arcs (polygon formulas), m^2, m^4."""
    x, y = outline_samples(shape, ARC_POINTS)
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * float(np.sum(cross))
    polar = float(np.sum(cross * (x * x + x * x1 + x1 * x1 + y * y + y * y1 + y1 * y1))) / 12
    return area, polar


def cam_disc(design: cam_model.CamDesign, shape: Outline) -> tuple:
    """(mass, polar inertia about the axis) of the cam disc: its outline x the roller's width, steel, kg, kg*m^2."""
    area, polar = section(shape)
    b = float(design.roller_width)
    return STEEL_DENSITY * b * area, STEEL_DENSITY * b * polar


def cam_inertia(design: cam_model.CamDesign, shape: Outline, spring: SpringDesign) -> CamInertia:
    """The moving parts of a realised cam (:class:`CamInertia`) with its follower spring."""
    b, r_r, n = float(design.roller_width), float(design.roller_radius), int(design.followers)
    cam_mass, cam_polar = cam_disc(design, shape)
    q = grid_stroke(design)
    _, ds, _ = (column(v) for v in cam_model.lift_at(design, q))
    rho0 = float(column(cam_model.pitch_radius(design, [0.0]))[0])
    x0 = float(column(cam_model.compression(design, [0.0]))[0])
    m_r = STEEL_DENSITY * math.pi * r_r * r_r * b
    m_s = float(spring.mass)
    a, length = rho0 + r_r, spring.free_length - x0  # the spring from the roller outward, installed at q = 0
    roller = m_r * (rho0 * rho0 + r_r * r_r / 2)
    coil = m_s * (
        a * a + a * length + length * length / 3 + assembly.coil_spread(spring.wire_diameter, spring.mean_diameter)
    )
    followers = n * (roller + coil)
    return CamInertia(
        cam_mass=cam_mass,
        cam_inertia=cam_polar,
        roller_mass=m_r,
        spring_mass=m_s,
        followers_inertia=followers,
        J2_added=followers,
        J2_held=followers,
        reflected_max=float(n * (m_r + m_s / 3) * np.max(ds * ds)),
        roller_spin=n * m_r * (rho0 - r_r) ** 2 / 4,
    )


def grid_stroke(design: cam_model.CamDesign) -> np.ndarray:
    """The dense grid over 0..q_H (the profile is even), rad."""
    return np.linspace(0.0, float(design.stroke), DENSE_POINTS)


def with_cam_inertia(dynamics, inertia: CamInertia):
    """``[dynamics]`` with the followers in J2 (:attr:`CamInertia.RULE`): a share the file already holds
    (``J2_assemblies``: a buildable file exported again) replaced, not added twice, as the springs'
    (:func:`synth.manufacture.hinges.with_inertia`)."""
    return dataclasses.replace(
        dynamics, J2=dynamics.J2 - dynamics.J2_assemblies + inertia.J2_added, J2_assemblies=inertia.J2_added
    )
