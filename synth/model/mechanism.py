"""The LSM's mechanism, whichever it is: one dispatch point for the dynamics, the loops, the verification and the
tuning (issue 22).

A design is either the springs' LSM (:class:`synth.model.design.Design`, :mod:`synth.model.lsm`) or the cam LSM
(:class:`synth.model.cam.CamDesign`, :mod:`synth.model.cam`). The functions below dispatch on that and leave the
springs' path exactly as it was (each calls the :mod:`synth.model.lsm` or :mod:`synth.model.friction` function it
replaces, with the same arguments: the same numbers, bit for bit).

The cam's functions take floats (then return a float), numpy arrays (an array of their shape) and a CasADi
expression for ``q`` (an expression: the simulator's q = theta1 - theta2, the spline evaluated piecewise by
:func:`synth.model.cam.lift_symbolic`).

Friction. The springs' pins and guides have :func:`synth.model.friction.friction_torque` (with ``[hinges]``, its
numbers the ``pin_friction`` and ``guide_friction`` arguments). The cam's rollers roll on the cam and turn on their
bearings, and the followers slide in their guides: :func:`synth.model.cam.friction_torque`, whose coefficients are
the design's own fields (``rolling_friction``, ``bearing_friction``, ``guide_friction``, from ``[cam]``), so
for a cam the two arguments are not used. Either way T_f(q) >= 0 is the friction torque between the terminals,
opposing their relative motion; the simulator adds it to the relative pair's Coulomb friction (with
``coulomb_relative``), and H = T_f / R is the built unit's force band at the sling.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from synth.model import cam, friction, lsm
from synth.model.cam import CamDesign
from synth.model.design import Design

#: A design of either mechanism.
Mechanism = Design | CamDesign


def is_cam(design) -> bool:
    """True for a design of the cam LSM."""
    return isinstance(design, CamDesign)


def kind(design) -> str:
    """``"cam"`` or ``"springs"``, as ``[mechanism] kind`` says it."""
    return "cam" if is_cam(design) else "springs"


def _numbers(column, q):
    """A CasADi column at the numbers ``q`` as a float (``q`` a number) or an array of q's shape; an expression
    (symbolic design fields) as it is."""
    if not isinstance(column, ca.DM):
        return column
    values = np.asarray(column, float).ravel()
    qa = np.asarray(q, float)
    return float(values[0]) if qa.ndim == 0 else values.reshape(qa.shape)


def _of_cam(function, design: CamDesign, q):
    if cam.is_symbolic(q):
        return function(design, q)
    return _numbers(function(design, np.ravel(np.asarray(q, float))), q)


def torque(design, q):
    """T_LSM(q) = dV_LSM/dq, N*m (:func:`synth.model.lsm.torque`; of the cam :func:`synth.model.cam.torque`)."""
    if not is_cam(design):
        return lsm.torque(design, q)
    return _of_cam(cam.torque, design, q)


def energy(design, q):
    """V_LSM(q), the torsion bar's and the springs' energy, J (:func:`synth.model.lsm.energy`; of the cam
    :func:`synth.model.cam.energy`)."""
    if not is_cam(design):
        return lsm.energy(design, q)
    return _of_cam(cam.energy, design, q)


def force(design, q):
    """F_LSM(q) = T_LSM / R, N."""
    if not is_cam(design):
        return lsm.force(design, q)
    return _of_cam(cam.force, design, q)


def force_error(design, q):
    """FE(q) = F_LSM(q) - F_st, N."""
    if not is_cam(design):
        return lsm.force_error(design, q)
    return _of_cam(cam.force_error, design, q)


def stiffness(design, q):
    """K_ACFS(q) = dFE/dq, N/rad (:func:`synth.model.lsm.stiffness`; of the cam :func:`synth.model.cam.stiffness`,
    [T' + N k_f (s'^2 + x s'')] / R)."""
    if not is_cam(design):
        return lsm.stiffness(design, q)
    return _of_cam(cam.stiffness, design, q)


def stiffness_at_zero(design) -> float:
    """K_ACFS(0), N/rad: what the linear loop (G1, Eq. 53) and the identified plant's applicability use."""
    return float(stiffness(design, 0.0))


def torsional_stiffness_at_zero(design):
    """K_t = R K_ACFS(0) (Eq. 53), N*m/rad (:func:`synth.model.lsm.torsional_stiffness_at_zero`)."""
    if not is_cam(design):
        return lsm.torsional_stiffness_at_zero(design)
    return design.R * stiffness_at_zero(design)


def pretwist_for_force(design, force):
    """q_st = F R / T' (Eq. 27, 40): the pre-twist that sets the required force, rad. The cam's force at q = 0
    is T' q_st / R too (its followers' torque is zero there: s'(0) = 0)."""
    return lsm.pretwist_for_force(design, force)  # the same law for both: R and T' are fields of both


def friction_torque(design, q, pin_friction, guide_friction, smoothing=0.0):
    """T_f(q) between the terminals, N*m: of the hinges (:func:`synth.model.friction.friction_torque`); of the cam's
    rollers and guides :func:`synth.model.cam.friction_torque`, with the design's own coefficients (the arguments
    are the hinges': not used; the cam's terms are smooth, ``smoothing`` too)."""
    if not is_cam(design):
        return friction.friction_torque(design, q, pin_friction, guide_friction, smoothing)
    return _of_cam(cam.friction_torque, design, q)


def has_friction(design, pin_friction: float = 0.0, guide_friction: float = 0.0) -> bool:
    """The mechanism adds friction between the terminals: the cam when a coefficient of its design is above 0
    (:func:`synth.model.cam.has_friction`), the springs' LSM when a hinge number given is."""
    if is_cam(design):
        return cam.has_friction(design)
    return pin_friction > 0 or guide_friction > 0


def hysteresis_curve(design, q, pin_friction: float, guide_friction: float) -> np.ndarray:
    """H(q) = T_f / R at the angles ``q`` (numpy), N (:func:`synth.model.friction.hysteresis_curve`; of the cam
    :func:`synth.model.cam.hysteresis`, its own coefficients)."""
    if not is_cam(design):
        return friction.hysteresis_curve(design, q, pin_friction, guide_friction)
    qa = np.atleast_1d(np.asarray(q, dtype=float))
    return np.asarray(_numbers(cam.hysteresis(design, qa.ravel()), qa), float).reshape(qa.shape)
