"""What the modules of the cam's export share: a CasADi value (a float, a DM, an SX evaluated) as numbers."""

from __future__ import annotations

import casadi as ca
import numpy as np


def column(x) -> np.ndarray:
    """``x`` evaluated as a flat float array."""
    return np.asarray(ca.evalf(ca.DM(x)), float).ravel()
