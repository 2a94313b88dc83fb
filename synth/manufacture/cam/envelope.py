"""The follower assembly's envelope: each follower's roller, spring and guide along its radial line, and the
housing radius they need (:data:`FOLLOWER_ASSEMBLY_MODEL`, the check ``follower_envelope``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from synth.checks import Check
from synth.manufacture.cam.common import column
from synth.manufacture.springs import SpringDesign
from synth.model import cam as cam_model
from synth.problem.cam import CamProblem

#: What the follower assembly's envelope models (the sheet states it).
FOLLOWER_ASSEMBLY_MODEL = (
    "each follower along its radial line, at q = 0: the roller, its centre at the pitch radius rho(0); the follower "
    "spring from the roller's outer edge rho + r_r (the carrier's seat taken as thin, as the moving parts' inertia "
    "takes it) outward over its installed length L(q) = L0 - c0 - s(q) to its seat on the housing, at rho(q) + r_r + "
    "L(q) = R_b + 2 r_r + L0 - c0 whatever q (the seat is fixed); the follower's plunger guided over cam.guide_length "
    "from cam.guide_overhang beyond the roller's centre, inside the spring's coils, so the guide ends at rho(0) + "
    "guide_overhang + guide_length; the housing needs the farther of the guide's end and the spring seat's outer "
    "corner, hypot(seat radius, D_e / 2). Not counted: the seat's, the carrier's and the cap's thickness, the guide's "
    "own diameter (add them)"
)


@dataclass(frozen=True)
class FollowerAssembly:
    """A follower's roller, spring and guide along its radial line (:data:`FOLLOWER_ASSEMBLY_MODEL`), SI.

    Attributes
    ----------
    roller_centre : rho(0), m;  roller_outer : rho(0) + r_r, the spring's inner seat, m
    installed_length : the spring's length at q = 0, m;  spring_seat : its outer seat's radius, m (fixed over the
        stroke);  spring_corner : the seat's outer corner's distance from the axis, hypot(spring_seat, D_e / 2), m
    guide_end : rho(0) + guide_overhang + guide_length, m;  outer_end : the assembly's outer end on its axis, the
        farther of the spring seat and the guide's end, m
    housing_radius_needed : the farthest point from the axis, m;  housing_radius : ``[envelope] housing_radius``
        (None: not given, not checked)
    """

    roller_centre: float
    roller_outer: float
    installed_length: float
    spring_seat: float
    spring_corner: float
    guide_end: float
    outer_end: float
    housing_radius_needed: float
    housing_radius: float | None

    @classmethod
    def of(cls, problem: CamProblem, design: cam_model.CamDesign, spring: SpringDesign) -> FollowerAssembly:
        rho0 = float(column(cam_model.pitch_radius(design, [0.0]))[0])
        x0 = float(column(cam_model.compression(design, [0.0]))[0])
        r_r, length = float(design.roller_radius), float(spring.free_length - x0)
        seat = rho0 + r_r + length
        corner = math.hypot(seat, spring.outer_diameter / 2)
        guide = rho0 + float(problem.cam.guide_overhang) + float(problem.cam.guide_length)
        return cls(
            roller_centre=rho0,
            roller_outer=rho0 + r_r,
            installed_length=length,
            spring_seat=seat,
            spring_corner=corner,
            guide_end=guide,
            outer_end=max(seat, guide),
            housing_radius_needed=max(corner, guide),
            housing_radius=problem.envelope.housing_radius,
        )

    def check(self) -> Check:
        """``follower_envelope``: the farthest point within ``[envelope] housing_radius``; without one the radius the
        housing needs, passing (a limit of inf)."""
        given = self.housing_radius is not None
        return Check(
            "follower_envelope",
            self.housing_radius_needed,
            math.inf if self.housing_radius is None else float(self.housing_radius),
            "<=",
            "m",
            "",
            "the follower assemblies' farthest point from the LSM axis (the spring seat's outer corner or the guide's "
            "end, sheet follower_assembly) "
            + ("inside the housing" if given else "not checked: no [envelope] housing_radius; the housing needs it"),
            key="envelope.housing_radius",
        )

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["model"] = FOLLOWER_ASSEMBLY_MODEL
        return out
