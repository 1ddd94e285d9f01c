"""Robot models: kinematics, limits, URDF and Drake plant. Knows nothing of planning."""

from __future__ import annotations

import functools
from pathlib import Path

from robots import aubo_i5
from robots.chain import Joint, SerialChain
from robots.dh import DHTable
from robots.ik import IKResult
from robots.inertial import Inertial
from robots.limits import Limits
from robots.robot import Robot
from robots.robot_file import load_robot_file

#: the bundled robot files (the Panda and the UR5 from example-robot-data)
DATA_DIR = Path(__file__).resolve().parent / "data"

#: name -> builder of the robot model
ROBOTS = {
    "aubo_i5": aubo_i5.build,
    "panda": functools.partial(load_robot_file, DATA_DIR / "panda.toml"),
    "ur5": functools.partial(load_robot_file, DATA_DIR / "ur5.toml"),
}


def load(name_or_robot_file) -> Robot:
    """The robot called ``name_or_robot_file``, or the one a robot file (``.toml``) describes.

    Raises
    ------
    ValueError
        for an unknown name (the message lists the known ones) or a bad robot file
        (``file:line: message``).
    """
    if isinstance(name_or_robot_file, str) and name_or_robot_file in ROBOTS:
        return ROBOTS[name_or_robot_file]()
    if isinstance(name_or_robot_file, (str, Path)) and (str(name_or_robot_file).endswith(".toml")
                                                        or Path(name_or_robot_file).is_file()):
        return load_robot_file(name_or_robot_file)
    raise ValueError(f"unknown robot {name_or_robot_file!r}; known robots: {', '.join(sorted(ROBOTS))}, "
                     "or the path of a robot file (.toml)")


__all__ = ["DHTable", "IKResult", "Inertial", "Joint", "Limits", "Robot", "ROBOTS", "SerialChain", "load",
           "load_robot_file"]
