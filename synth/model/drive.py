"""The drive train of the ACFS (paper section 4.1, Eq. 44)."""

from __future__ import annotations

#: The parts of J1 in Eq. 44, the arguments of :func:`input_inertia` in order (the [dynamics] keys that
#: give J1 in parts instead of whole).
INERTIA_PARTS = ("J_motor", "J_brake", "gear_ratio", "J_reducer", "J_coupling", "J_in")


def input_inertia(J_motor, J_brake, gear_ratio, J_reducer, J_coupling, J_in):
    """J1 = (J_motor + J_brake) i^2 + J_reducer + J_coupling + J_in (Eq. 44), kg*m^2.

    The motor-side inertias are reflected through the reducer (ratio i, motor turns per LSM input
    turn) to the LSM input terminal.
    """
    return (J_motor + J_brake) * gear_ratio**2 + J_reducer + J_coupling + J_in
