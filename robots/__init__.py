"""Robot models: kinematics, limits, URDF and Drake plant. Knows nothing of planning."""

from __future__ import annotations

from robots import aubo_i5
from robots.dh import DHTable
from robots.ik import IKResult
from robots.inertial import Inertial
from robots.limits import Limits
from robots.robot import Robot

#: name -> builder of the robot model
ROBOTS = {"aubo_i5": aubo_i5.build}


def load(name: str) -> Robot:
    """The robot model called ``name``.

    Raises
    ------
    ValueError
        for an unknown name (the message lists the known ones).
    """
    try:
        builder = ROBOTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown robot {name!r}; known robots: {', '.join(sorted(ROBOTS))}") from None
    return builder()


__all__ = ["DHTable", "IKResult", "Inertial", "Limits", "Robot", "ROBOTS", "load"]
