"""Obstacles in suite files: a task's ``obstacles`` list, validated, and the shapes it describes.

```toml
obstacles = [
  { box = [0.6, 0.8, 0.02], xyz = [0.5, 0.0, 0.35], rpy = [0, 0, 0], name = "table" },
  { sphere = 0.08, xyz = [0.45, 0.25, 0.55] },
]
```

In the robot's base frame: ``box`` the full side lengths and ``sphere`` the radius (m), ``xyz``
the centre (m), ``rpy`` a box's orientation (rad, URDF convention; default 0), ``name`` how
reasons and figures call it (default ``box-2``, ``sphere-3``: the kind and its 1-based place).
:func:`parse_obstacles` returns the canonical specs (what ``TaskSpec`` stores and the results
folder's metadata records); :func:`build_obstacles` the ``robots.geometry`` shapes.
"""

from __future__ import annotations

import math
import re

from robots.geometry import Box, Sphere
from robots.transforms import from_xyz_rpy

_FORMAT = ("{ box = [x, y, z], xyz = [x, y, z], rpy = [roll, pitch, yaw] } or "
           "{ sphere = radius, xyz = [x, y, z] } (m, rad)")
_KEYS = {"box": ("box", "xyz", "rpy", "name"), "sphere": ("sphere", "xyz", "name")}
_NAME = re.compile(r"[A-Za-z0-9_. +-]{1,40}")


def parse_obstacles(value, what: str, fail) -> tuple:
    """The canonical specs of a task's ``obstacles`` value.

    Parameters
    ----------
    value : the TOML value (a list of tables)
    what : how messages name it, e.g. ``task 'shelf': obstacles``
    fail : callable(message) raising the suite's InputError

    Returns
    -------
    tuple of dicts ``{"box": [...], "xyz": [...], "rpy": [...], "name": ...}`` or
    ``{"sphere": r, "xyz": [...], "name": ...}`` with floats
    """
    if not isinstance(value, list) or not all(isinstance(entry, dict) for entry in value):
        fail(f"{what}: expected a list of obstacles, each {_FORMAT}; got {value!r}")
    specs, names = [], set()
    for number, entry in enumerate(value, start=1):
        here = f"{what}: obstacle {number}"
        kinds = [kind for kind in _KEYS if kind in entry]
        if len(kinds) != 1:
            fail(f"{here}: expected {_FORMAT}, got {entry!r}")
        kind = kinds[0]
        for key in entry:
            if key not in _KEYS[kind]:
                fail(f"{here}: unknown key {key!r}; a {kind} has: {', '.join(_KEYS[kind])}")
        if "xyz" not in entry:
            fail(f"{here}: missing xyz = [x, y, z] (its centre in the robot's base frame, m)")
        spec = {kind: (_vector(entry[kind], f"{here}: box", "m", fail, positive=True) if kind == "box"
                       else _positive(entry[kind], f"{here}: sphere radius", fail)),
                "xyz": _vector(entry["xyz"], f"{here}: xyz", "m", fail)}
        if kind == "box":
            spec["rpy"] = _vector(entry.get("rpy", [0.0, 0.0, 0.0]), f"{here}: rpy", "rad", fail)
        name = entry.get("name", f"{kind}-{number}")
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            fail(f"{here}: name: expected 1-40 letters, digits, spaces or '_.+-', got {name!r}")
        if name in names:
            fail(f"{here}: name {name!r} appears twice")
        names.add(name)
        spec["name"] = name
        specs.append(spec)
    return tuple(specs)


def build_obstacles(specs) -> tuple:
    """The ``robots.geometry`` Box / Sphere of each canonical spec, in order."""
    return tuple(Box(spec["box"], from_xyz_rpy(spec["xyz"], spec["rpy"]), spec["name"]) if "box" in spec
                 else Sphere(spec["sphere"], spec["xyz"], spec["name"]) for spec in specs)


def _vector(value, what: str, unit: str, fail, positive: bool = False) -> list:
    if (not isinstance(value, list) or len(value) != 3
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value)):
        fail(f"{what}: expected 3 numbers ({unit}), got {value!r}")
    if not all(math.isfinite(x) for x in value):
        fail(f"{what}: every entry must be finite, got {value}")
    if positive and any(x <= 0 for x in value):
        fail(f"{what}: every side length must be positive, got {value}")
    return [float(x) for x in value]


def _positive(value, what: str, fail) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        fail(f"{what}: expected a positive number (m), got {value!r}")
    return float(value)
