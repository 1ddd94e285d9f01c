"""Joint limits of a serial manipulator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Limits:
    """Per-joint box limits, SI units.

    Attributes
    ----------
    position_lower, position_upper : (dof,) rad
    velocity : (dof,) rad/s
    acceleration : (dof,) rad/s^2
    jerk : (dof,) rad/s^3
    torque : (dof,) N m, or None where unknown
    """

    position_lower: np.ndarray
    position_upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque: np.ndarray | None = None

    def __post_init__(self):
        for name in ("position_lower", "position_upper", "velocity", "acceleration", "jerk", "torque"):
            value = getattr(self, name)
            if value is not None:
                array = np.asarray(value, dtype=float)
                array.setflags(write=False)
                object.__setattr__(self, name, array)
