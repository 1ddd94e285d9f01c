"""Robot files: a TOML file naming a URDF, its base and flange links, and the limits it lacks.

```toml
name = "my_arm"                         # optional, default the file's name
urdf = "my_arm.urdf"                    # relative to this file, or package://NAME/path
base_link = "base_link"
flange_link = "tool0"
acceleration = [5, 5, 5, 5, 5, 5]       # rad/s^2, one per joint from base to flange
jerk = [500, 500, 500, 500, 500, 500]   # rad/s^3
# position_lower, position_upper (rad), velocity (rad/s), torque (N m): from the URDF's
# <limit>; a list given here replaces the URDF's
assumed = ["acceleration", "jerk"]      # optional: limits that are assumptions
collision_urdf = "my_arm_collision.urdf"  # optional: capsules and spheres for obstacles
[sources]                               # optional: where each limit comes from, for reports
acceleration = "..."
```

``package://NAME/path`` finds the ROS package NAME shipped by the installed Python distribution
NAME (e.g. ``example-robot-data``). :func:`load_robot_file` checks everything (a missing link,
a joint on the chain that is not revolute, a missing or non-positive limit, a wrong length)
and raises ValueError with ``file:line: message``. The bundled Panda and UR5 are such files
(``robots/data/``).
"""

from __future__ import annotations

import importlib.metadata
import math
import re
import tomllib
from pathlib import Path

import numpy as np

from robots.collision import read_collision_model
from robots.limits import Limits
from robots.robot import Robot
from robots.urdf_reader import UrdfError, read_urdf

#: the limits a robot file may give, with their units
LIMIT_UNITS = {"position_lower": "rad", "position_upper": "rad", "velocity": "rad/s",
               "acceleration": "rad/s^2", "jerk": "rad/s^3", "torque": "N m"}
#: the limits a robot needs (torque may be unknown)
REQUIRED_LIMITS = ("position_lower", "position_upper", "velocity", "acceleration", "jerk")
#: what ``sources`` and ``assumed`` may name
SOURCE_NAMES = ("position", "velocity", "acceleration", "jerk", "torque")
_KEYS = ("name", "description", "urdf", "base_link", "flange_link", *LIMIT_UNITS, "assumed", "collision_urdf",
         "sources")
_PACKAGE = "package://"


def load_robot_file(path) -> Robot:
    """The robot described by the TOML file at ``path`` (see the module docstring).

    Raises
    ------
    ValueError
        ``file:line: message`` for anything the file or its URDF gets wrong.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: cannot read the robot file: {getattr(error, 'strerror', None) or error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None

    def fail(message: str, key: str | None = None, table: str | None = None):
        raise ValueError(f"{path}:{_line(text, key, table)}: {message}")

    for key in data:
        if key not in _KEYS:
            fail(f"unknown key {key!r}; a robot file has: {', '.join(_KEYS)}", key)
    name = data.get("name", path.stem)
    for key in ("name", "base_link", "flange_link", "urdf"):
        value = name if key == "name" else data.get(key)
        if not isinstance(value, str) or not value:
            fail(f"missing {key} = \"...\"" if value is None else f"{key}: expected a non-empty string, got {value!r}",
                 key if key in data else None)
    urdf_path = _urdf_path(data["urdf"], path.parent, lambda message: fail(f"urdf: {message}", "urdf"))
    try:
        urdf_text = urdf_path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        fail(f"urdf: cannot read {urdf_path}: {getattr(error, 'strerror', None) or error}", "urdf")
    try:
        arm = read_urdf(urdf_text, data["base_link"], data["flange_link"], str(urdf_path))
    except UrdfError as error:
        fail(str(error), error.key)
    joints = ", ".join(arm.chain.joint_names)
    values, sources = {}, dict(_sources(data, fail))
    for limit, unit in LIMIT_UNITS.items():
        source_name = "position" if limit.startswith("position") else limit
        if limit in data:
            values[limit] = _vector(data[limit], arm.chain.dof, limit, unit, joints, fail)
            sources.setdefault(source_name, f"{path.name}")
            continue
        from_urdf = arm.limits.get(limit, [None] * arm.chain.dof)
        lacking = [joint for joint, value in zip(arm.chain.joint_names, from_urdf) if value is None]
        if lacking and (limit in REQUIRED_LIMITS or len(lacking) < len(from_urdf)):
            fail(f"{limit}: the URDF gives none for joint(s) {', '.join(lacking)}: add {limit} = "
                 f"[{arm.chain.dof} numbers] ({unit}), one per joint {joints}", "urdf")
        values[limit] = None if lacking else np.array(from_urdf, dtype=float)
        if not lacking:
            sources.setdefault(source_name, f"the URDF's <limit> ({urdf_path.name})")
    _check_limits(values, arm.chain.joint_names, lambda message, limit: fail(message, limit if limit in data else "urdf"))
    assumed = data.get("assumed", [])
    if not isinstance(assumed, list) or any(item not in SOURCE_NAMES for item in assumed):
        fail(f"assumed: expected a list of limit names ({', '.join(SOURCE_NAMES)}), got {assumed!r}", "assumed")
    return Robot(name=name, chain=arm.chain, limits=Limits(**values), source_urdf=urdf_text,
                 sources=sources, assumed=tuple(assumed), collision=_collision_model(data, path, arm.chain, fail))


def _collision_model(data: dict, path: Path, chain, fail):
    """The collision model ``collision_urdf`` names, or None."""
    value = data.get("collision_urdf")
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        fail(f"collision_urdf: expected a non-empty string, got {value!r}", "collision_urdf")
    collision_path = _urdf_path(value, path.parent, lambda message: fail(f"collision_urdf: {message}", "collision_urdf"))
    try:
        return read_collision_model(collision_path.read_text(encoding="utf-8"), chain, str(collision_path))
    except (OSError, UnicodeDecodeError) as error:
        fail(f"collision_urdf: cannot read {collision_path}: {getattr(error, 'strerror', None) or error}",
             "collision_urdf")
    except UrdfError as error:
        fail(f"collision_urdf: {error}", "collision_urdf")


def _urdf_path(value: str, folder: Path, fail) -> Path:
    """The file ``urdf = value`` names: relative to ``folder``, or inside an installed ROS package."""
    if not value.startswith(_PACKAGE):
        return folder / value
    package, _, rest = value[len(_PACKAGE):].partition("/")
    try:
        distribution = importlib.metadata.distribution(package)
    except importlib.metadata.PackageNotFoundError:
        fail(f"{value}: no installed Python distribution {package!r} (pip install {package})")
    for file in distribution.files or ():
        if file.name == "package.xml" and file.parent.name == package:
            return Path(distribution.locate_file(file)).parent / rest
    fail(f"{value}: the distribution {package!r} ships no ROS package {package!r} (no {package}/package.xml)")


def _vector(value, dof: int, limit: str, unit: str, joints: str, fail) -> np.ndarray:
    """``value`` as ``dof`` finite numbers, else ``fail`` pointing at ``limit``."""
    if not isinstance(value, list) or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value):
        fail(f"{limit}: expected a list of {dof} numbers ({unit}), got {value!r}", limit)
    if len(value) != dof:
        fail(f"{limit}: expected {dof} numbers, one per joint {joints}; got {len(value)}", limit)
    if not all(math.isfinite(x) for x in value):
        fail(f"{limit}: every entry must be finite, got {value}", limit)
    return np.array(value, dtype=float)


def _check_limits(values: dict, joint_names: tuple, fail) -> None:
    for limit in ("velocity", "acceleration", "jerk", "torque"):
        value = values[limit]
        if value is not None and np.any(value <= 0):
            j = int(np.flatnonzero(value <= 0)[0])
            fail(f"{limit}: every limit must be positive; joint {joint_names[j]} has {value[j]:g}", limit)
    lower, upper = values["position_lower"], values["position_upper"]
    if np.any(lower >= upper):
        j = int(np.flatnonzero(lower >= upper)[0])
        fail(f"position range of joint {joint_names[j]}: lower {lower[j]:g} rad is not below upper {upper[j]:g} rad",
             "position_lower")


def _sources(data: dict, fail):
    sources = data.get("sources", {})
    if not isinstance(sources, dict):
        fail("sources: expected a table [sources] of limit name = \"where it comes from\"", "sources")
    for key, value in sources.items():
        if key not in SOURCE_NAMES or not isinstance(value, str):
            fail(f"sources: {key} = {value!r}: expected one of {', '.join(SOURCE_NAMES)} = \"text\"", key, "sources")
        yield key, value


def _line(text: str, key: str | None, table: str | None = None) -> int:
    """The line of ``key = ...`` at the top level (or in ``[table]``), else 1."""
    current = None
    for number, line in enumerate(text.splitlines(), start=1):
        header = re.match(r"\s*\[\s*([A-Za-z0-9_-]+)\s*\]", line)
        if header:
            current = header.group(1)
            if key is None and current == table:
                return number
            continue
        found = re.match(r"\s*([A-Za-z0-9_-]+)\s*=", line)
        if key is not None and found and found.group(1) == key and current == table:
            return number
    return 1
