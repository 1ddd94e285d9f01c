"""AUBO-i5: the paper's modified DH table (Table 1) and joint limits (Table 2)."""

from __future__ import annotations

import numpy as np

from robots.dh import DHTable
from robots.limits import Limits
from robots.robot import Robot

_DEG = np.pi / 180.0

#: Modified DH, paper Table 1 (lengths converted to m, angles to rad).
DH = DHTable(
    alpha=np.array([0.0, 90.0, 0.0, 0.0, -90.0, 90.0]) * _DEG,
    a=np.array([0.0, 0.0, 408.0, 376.0, 0.0, 0.0]) * 1e-3,
    d=np.array([121.5, 121.5, 0.0, 0.0, 102.5, 94.0]) * 1e-3,
    theta_offset=np.array([0.0, 90.0, 0.0, -90.0, 0.0, 0.0]) * _DEG,
)

#: Paper Table 2 (deg-based there), the +-175 deg range of the standard arm, AUBO's effort limits.
LIMITS = Limits(
    position_lower=np.full(6, -175.0 * _DEG),
    position_upper=np.full(6, 175.0 * _DEG),
    velocity=np.array([150.0, 150.0, 150.0, 180.0, 180.0, 180.0]) * _DEG,
    acceleration=np.array([70.0, 70.0, 70.0, 80.0, 80.0, 80.0]) * _DEG,
    jerk=np.array([100.0, 100.0, 100.0, 120.0, 120.0, 120.0]) * _DEG,
    torque=np.array([133.0, 133.0, 133.0, 13.5, 13.5, 13.5]),
)

#: AUBO's controller turns joint 3 the other way (no angle offsets).
CONTROLLER_SIGN = np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0])


def build() -> Robot:
    """The AUBO-i5 model used throughout trajbench."""
    return Robot(name="aubo_i5", dh=DH, limits=LIMITS, controller_sign=CONTROLLER_SIGN)
