"""The planning problem: rest-to-rest motion of one robot between two joint configurations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots import Robot


def _vector(name: str, value, dof: int) -> np.ndarray:
    """``value`` as a finite float vector of length ``dof``; ValueError naming ``name`` if not."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {dof} numbers, got {value!r}") from None
    if array.shape != (dof,):
        raise ValueError(f"{name}: expected a vector of length {dof}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: every entry must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, init=False)
class Problem:
    """Rest-to-rest, time-optimal motion from ``q_start`` to ``q_goal``.

    Parameters
    ----------
    robot : Robot
    q_start, q_goal : (dof,) rad, inside the robot's joint range
    velocity, acceleration, jerk : (dof,) rad/s, rad/s^2, rad/s^3, positive; default the robot's

    Raises
    ------
    ValueError
        naming the field, for a wrong length, a non-finite entry, a limit <= 0, or a start or
        goal outside the joint range.
    """

    robot: Robot
    q_start: np.ndarray
    q_goal: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def __init__(self, robot: Robot, q_start, q_goal, velocity=None, acceleration=None, jerk=None):
        dof = robot.dof
        limits = robot.limits
        fields = {
            "q_start": _vector("q_start", q_start, dof),
            "q_goal": _vector("q_goal", q_goal, dof),
        }
        for name, given in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
            value = _vector(name, getattr(limits, name) if given is None else given, dof)
            if np.any(value <= 0):
                raise ValueError(f"{name}: every limit must be positive, got {value.tolist()}")
            fields[name] = value
        for name in ("q_start", "q_goal"):
            q = fields[name]
            outside = np.flatnonzero((q < limits.position_lower) | (q > limits.position_upper))
            if outside.size:
                j = int(outside[0])
                raise ValueError(
                    f"{name}: joint {j + 1} = {q[j]:.6g} rad is outside the joint range "
                    f"[{limits.position_lower[j]:.6g}, {limits.position_upper[j]:.6g}] rad"
                )
        object.__setattr__(self, "robot", robot)
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    @property
    def dof(self) -> int:
        return self.robot.dof

    @property
    def displacement(self) -> np.ndarray:
        """``q_goal - q_start``, (dof,) rad."""
        return self.q_goal - self.q_start

    @property
    def is_stationary(self) -> bool:
        """True when the goal is the start: the time-optimal motion is no motion at all."""
        return bool(np.array_equal(self.q_start, self.q_goal))
