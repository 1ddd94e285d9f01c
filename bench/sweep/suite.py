"""Suite files: which tasks, which method configurations, how many seeds.

A suite is a TOML file (read with the standard library): top-level ``name``, ``robot`` (a
robot's name or the path of a robot file, relative to the suite file), optional ``seeds`` and
``description``; one or more ``[[tasks]]`` (``name``, ``q_start`` and ``q_goal`` in rad, or
``start_pose`` / ``goal_pose`` flange poses solved by inverse kinematics, optional
``velocity`` / ``acceleration`` / ``jerk`` limits, ``torque`` limits and a ``payload``,
``obstacles`` and a ``robot`` of their own); optional
``[[methods]]`` (``name``, ``label`` and the method's options; default every registered method;
an entry ``name = "*"`` stands for that default list among others).
The format in full, with an example: ``docs/harness.md#suite-files``.

:func:`load_suite` validates everything a run would trip on (names, types, lengths, finite numbers,
positive limits, the joint range, reachable poses, the robot, the method names, labels and their
options, and the size of the sweep) and raises :class:`bench.errors.InputError` with
``file:line: message``.
"""

from __future__ import annotations

import json
import math
import re
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import robots
from bench.errors import InputError
from bench.sweep.scene import build_obstacles, parse_obstacles
from methods import REGISTRY, Problem
from robots.transforms import from_xyz_rpy

#: the folder of the bundled suites (package data)
SUITES_DIR = Path(__file__).resolve().parents[1] / "suites"

#: names of tasks, method labels and suites: they become parts of file names and run ids,
#: whose parts are joined by "__"; a letter or digit first (never "." or "..", never hidden)
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9.+-]*(?:_[A-Za-z0-9.+-]+)*")
#: longest name: a run id (two names, a seed) and its temporary file stay within the 255 bytes of a file name
MAX_NAME_LENGTH = 100
#: most seeds per stochastic method (the suite's ``seeds`` and ``--seeds``)
MAX_SEEDS = 100_000
#: most tasks in a suite, and most runs in a sweep (tasks x method configs x seeds)
MAX_TASKS = 10_000
MAX_RUNS = 1_000_000

_TOP_KEYS = ("name", "robot", "seeds", "description", "tasks", "methods")
#: the name of a ``[[methods]]`` entry that stands for every registered method with its defaults
EVERY_METHOD = "*"
_LIMITS = ("velocity", "acceleration", "jerk")
_TASK_KEYS = ("name", "q_start", "q_goal", *_LIMITS)
#: optional dynamics keys of a task: torque limits (N m) and a payload welded to the flange
_DYNAMICS = ("torque", "payload")
#: optional keys of a task besides its fields and poses
_TASK_ROBOT = "robot"
_TASK_OBSTACLES = "obstacles"
#: an end given as a flange pose instead of joint angles: (its key, the joint-angle key it
#: replaces, the other end, whose nearest inverse-kinematics solution is taken)
_POSES = (("start_pose", "q_start", "q_goal"), ("goal_pose", "q_goal", "q_start"))
_UNITS = {"q_start": "rad", "q_goal": "rad", "velocity": "rad/s", "acceleration": "rad/s^2",
          "jerk": "rad/s^3", "torque": "N m"}
#: a payload's keys: (how many numbers, unit); mass is required, com and inertia default to zero
_PAYLOAD = {"mass": (1, "kg"), "com": (3, "m, flange frame"),
            "inertia": (6, "Ixx, Iyy, Izz, Ixy, Ixz, Iyz about the centre of mass, kg m^2")}
_PAYLOAD_TEXT = "{ mass = kg, com = [x, y, z], inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] }"
_POSE_TEXT = "{ xyz = [x, y, z], rpy = [roll, pitch, yaw] } (m, rad)"
#: an integer beyond this cannot become a float
_LARGEST_FLOAT = int(sys.float_info.max)


@dataclass(frozen=True)
class TaskSpec:
    """One planning task, limits resolved to the robot's where the suite gave none.

    Attributes
    ----------
    name : str
    q_start, q_goal : (dof,) tuples, rad
    velocity, acceleration, jerk : (dof,) tuples, rad/s, rad/s^2, rad/s^3
    robot : the robot's name, or the absolute path of its robot file (``robots.load(robot)``)
    torque : (dof,) tuple, N m, or None: no torque limit (a kinematic task)
    payload : {"mass": kg, "com": [3] m, "inertia": [6] kg m^2} (flange frame), or None
    obstacles : tuple of canonical obstacle specs (``bench.sweep.scene``), empty for none
    """

    name: str
    q_start: tuple
    q_goal: tuple
    velocity: tuple
    acceleration: tuple
    jerk: tuple
    robot: str
    torque: tuple | None = None
    payload: dict | None = None
    obstacles: tuple = ()

    def problem(self, robot) -> Problem:
        """The :class:`methods.Problem` of this task on ``robot``."""
        return Problem(robot, self.q_start, self.q_goal, self.velocity, self.acceleration, self.jerk,
                       torque=self.torque, payload=self.payload, obstacles=build_obstacles(self.obstacles))

    def to_dict(self) -> dict:
        """{name, robot, q_start, q_goal, velocity, acceleration, jerk} with lists of floats, and
        ``torque``, ``payload`` and ``obstacles`` (their specs) where the task has them (a
        kinematic task's dict is as it was before torque limits and obstacles existed)."""
        task = {"name": self.name, "robot": self.robot, **{key: list(getattr(self, key)) for key in _TASK_KEYS[1:]}}
        if self.torque is not None:
            task["torque"] = list(self.torque)
        if self.payload is not None:
            task["payload"] = {key: value if key == "mass" else list(value) for key, value in self.payload.items()}
        if self.obstacles:
            task["obstacles"] = [dict(spec) for spec in self.obstacles]
        return task


@dataclass(frozen=True)
class MethodConfig:
    """One method configuration of a suite.

    Attributes
    ----------
    label : str, unique in the suite, how the report names it
    name : str, the key of ``methods.REGISTRY``
    options : dict, option name -> value, as given in the suite (the method's defaults fill
        the rest)
    stochastic : bool, whether the planner built with these options depends on the seed
    """

    label: str
    name: str
    options: dict = field(default_factory=dict)
    stochastic: bool = False

    @property
    def config(self) -> dict:
        """{name, options}: what the results store keys a run on, with the label."""
        return {"name": self.name, "options": dict(self.options)}

    @property
    def config_json(self) -> str:
        """:attr:`config` as canonical JSON (sorted keys, no spaces)."""
        return json.dumps(self.config, sort_keys=True, separators=(",", ":"))

    def to_dict(self) -> dict:
        """{label, name, options, stochastic}."""
        return {"label": self.label, "name": self.name, "options": dict(self.options),
                "stochastic": self.stochastic}


@dataclass(frozen=True)
class Suite:
    """A validated suite.

    Attributes
    ----------
    name : str
    robot : str, the suite's robot (a name, or the absolute path of a robot file); a task may
        have its own (``TaskSpec.robot``)
    tasks : tuple of TaskSpec, in file order
    methods : tuple of MethodConfig, in file order (or registry order for the default)
    seeds : int >= 1, seeds per stochastic method
    source : str, the path of the suite file (``<suite>`` for text parsed directly)
    """

    name: str
    robot: str
    tasks: tuple
    methods: tuple
    seeds: int
    source: str

    @property
    def robots(self) -> list[str]:
        """The robots of the tasks, in order of first appearance."""
        return list(dict.fromkeys(task.robot for task in self.tasks))

    def run_count(self, seeds: int | None = None) -> int:
        """Runs of a sweep of this suite with ``seeds`` seeds per stochastic method (default the
        suite's)."""
        seeds = self.seeds if seeds is None else seeds
        return len(self.tasks) * sum(seeds if method.stochastic else 1 for method in self.methods)

    def select_methods(self, wanted: list[str]) -> "Suite":
        """The suite restricted to the method configs whose label or name is in ``wanted``.

        Raises
        ------
        InputError
            for an entry of ``wanted`` that matches no method config of the suite.
        """
        unknown = [w for w in wanted if not any(w in (m.label, m.name) for m in self.methods)]
        if unknown:
            raise InputError(f"--methods: {', '.join(unknown)} not in suite {self.name!r}; "
                             f"its methods are: {', '.join(m.label for m in self.methods)}")
        chosen = tuple(m for m in self.methods if m.label in wanted or m.name in wanted)
        return Suite(self.name, self.robot, self.tasks, chosen, self.seeds, self.source)


def bundled_suites() -> list[str]:
    """Names of the suites shipped in ``bench/suites/``, sorted."""
    return sorted(path.stem for path in SUITES_DIR.glob("*.toml"))


def load_suite(suite: str | Path, registry: Mapping[str, type] | None = None) -> Suite:
    """The suite called ``suite`` (a bundled name) or read from the ``.toml`` file at ``suite``.

    Parameters
    ----------
    suite : a bundled suite name (see :func:`bundled_suites`) or a path to a TOML file
    registry : method name -> planner class; default ``methods.REGISTRY``

    Raises
    ------
    InputError
        ``file:line: message`` for anything invalid, or when ``suite`` is neither.
    """
    path = Path(suite)
    if str(suite) in bundled_suites() and not path.is_file():  # a folder called "robots" is no suite
        path = SUITES_DIR / f"{suite}.toml"
        source, text = str(path), path.read_text(encoding="utf-8")
    elif path.suffix == ".toml" or path.exists():
        source = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise InputError(f"{path}: cannot read the suite file: {getattr(error, 'strerror', None) or error}") from None
    else:
        raise InputError(f"unknown suite {str(suite)!r}: neither a bundled suite "
                         f"({', '.join(bundled_suites())}) nor a .toml file")
    return parse_suite(text, source, registry)


def parse_suite(text: str, source: str = "<suite>", registry: Mapping[str, type] | None = None) -> Suite:
    """Validate the TOML ``text`` of a suite; see :func:`load_suite`.

    Parameters
    ----------
    text : the file's content
    source : how messages name the file
    registry : method name -> planner class; default ``methods.REGISTRY``
    """
    registry = REGISTRY if registry is None else registry
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{source}:{_decode_error_line(error, text)}: not valid TOML: {error}") from None
    lines = _KeyLines(text)

    def fail(message: str, table: str | None = None, index: int | None = None, key: str | None = None):
        raise InputError(f"{source}:{lines.find(table, index, key)}: {message}")

    for key in data:
        if key not in _TOP_KEYS:
            fail(f"unknown key {key!r}; a suite has: {', '.join(_TOP_KEYS)}", key=key)
    name = _required_name(data, "name", "suite name", fail)
    robot_name = data.get("robot")
    if not isinstance(robot_name, str):
        fail("missing robot = \"...\" (the robot's name, e.g. \"aubo_i5\", or a robot file)" if robot_name is None
             else f"robot: expected a string, got {robot_name!r}", key="robot")
    robot_loader = _RobotLoader(source)
    robot_name = robot_loader.load(robot_name, lambda message: fail(message, key="robot"))
    seeds = data.get("seeds", 1)
    try:
        check_seeds(seeds, "seeds")
    except InputError as error:
        fail(str(error), key="seeds")
    if not isinstance(data.get("description", ""), str):
        fail("description: expected a string", key="description")
    tasks = _tasks(data.get("tasks"), robot_name, robot_loader, fail)
    if "methods" in data:
        methods = _methods(data["methods"], registry, fail)
    else:
        methods = default_methods(registry)
    suite = Suite(name, robot_name, tasks, methods, seeds, source)
    try:
        check_size(suite)
    except InputError as error:
        fail(str(error), key="seeds")
    return suite


def check_seeds(seeds, what: str = "--seeds") -> int:
    """``seeds`` if it is an integer in 1 .. :data:`MAX_SEEDS`.

    Raises
    ------
    InputError
        naming ``what`` otherwise.
    """
    if not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 1:
        raise InputError(f"{what}: expected a positive integer, got {_short(seeds)}")
    if seeds > MAX_SEEDS:
        raise InputError(f"{what}: expected at most {MAX_SEEDS:,} seeds, got {_short(seeds)}")
    return seeds


def check_size(suite: Suite, seeds: int | None = None) -> int:
    """The number of runs of a sweep of ``suite`` with ``seeds`` (default the suite's), if it is
    at most :data:`MAX_RUNS`.

    Raises
    ------
    InputError
        otherwise, with the count.
    """
    runs = suite.run_count(seeds)
    if runs > MAX_RUNS:
        raise InputError(f"the sweep would have {runs:,} runs ({len(suite.tasks)} tasks x {len(suite.methods)} "
                         f"method configs, {suite.seeds if seeds is None else seeds:,} seeds of each stochastic "
                         f"one), more than the {MAX_RUNS:,} trajbench runs in one sweep")
    return runs


def _short(value) -> str:
    """``repr(value)``, cut to 60 characters (an integer of thousands of digits as its size)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def default_methods(registry: Mapping[str, type]) -> tuple:
    """Every registered method with its default options, except those whose class sets
    ``default_in_suites = False`` (e.g. a replay of one published solution)."""
    configs = []
    for name, planner_class in registry.items():
        if getattr(planner_class, "default_in_suites", True):
            configs.append(MethodConfig(name, name, {}, bool(planner_class().stochastic)))
    return tuple(configs)


class _RobotLoader:
    """Robots by reference, each loaded once; a robot file's path is taken relative to the suite."""

    def __init__(self, source: str):
        self.folder = Path(source).parent
        self.models: dict[str, robots.Robot] = {}

    def load(self, reference: str, fail) -> str:
        """The canonical reference of ``reference`` (a name, or a robot file's absolute path),
        its model loaded; ``fail(message)`` when it is neither."""
        if reference not in robots.ROBOTS and (reference.endswith(".toml") or Path(reference).suffix):
            reference = str((self.folder / reference).resolve())
        if reference not in self.models:
            try:
                self.models[reference] = robots.load(reference)
            except ValueError as error:
                fail(str(error))
        return reference


def _tasks(entries, default_robot: str, robot_loader: _RobotLoader, fail) -> tuple:
    if entries is None:
        fail("no [[tasks]]: a suite needs at least one task")
    if isinstance(entries, list) and len(entries) > MAX_TASKS:
        fail(f"{len(entries):,} tasks: a suite holds at most {MAX_TASKS:,}", key="tasks")
    known = (*_TASK_KEYS, *_DYNAMICS, _TASK_ROBOT, _TASK_OBSTACLES, *(pose_key for pose_key, _, _ in _POSES))
    tasks, seen = [], {}
    for index, entry, task_fail in _tables(entries, "tasks", fail):
        for key in entry:
            if key not in known:
                task_fail(f"task {index + 1}: unknown key {key!r}; a task has: {', '.join(known)}", key)
        name = _required_name(entry, "name", f"task {index + 1}: name", task_fail)
        if name in seen:
            task_fail(f"task name {name!r} appears twice (first as task {seen[name] + 1})", "name")
        seen[name] = index
        reference = entry.get(_TASK_ROBOT, default_robot)
        if not isinstance(reference, str):
            task_fail(f"task {name!r}: robot: expected a string (a robot's name or a robot file), got {reference!r}",
                      _TASK_ROBOT)
        reference = robot_loader.load(reference, lambda message: task_fail(f"task {name!r}: {message}", _TASK_ROBOT))
        robot = robot_loader.models[reference]
        given = {key: _numbers(entry[key], robot.dof, f"task {name!r}: {key}", _UNITS[key], task_fail, key)
                 for key in (*_TASK_KEYS[1:], "torque") if key in entry}
        if "payload" in entry:
            given["payload"] = _payload(entry["payload"], f"task {name!r}: payload", task_fail)
        obstacles = ()
        if _TASK_OBSTACLES in entry:
            obstacles = parse_obstacles(entry[_TASK_OBSTACLES], f"task {name!r}: obstacles",
                                        lambda message: task_fail(message, _TASK_OBSTACLES))
        _solve_poses(robot, entry, given, name, task_fail)
        problem = _problem(robot, given, given["q_start"], given["q_goal"], name, task_fail, obstacles)
        tasks.append(TaskSpec(name, *(tuple(float(x) for x in getattr(problem, key)) for key in _TASK_KEYS[1:]),
                              reference, torque=None if problem.torque is None else tuple(map(float, problem.torque)),
                              payload=given.get("payload"), obstacles=obstacles))
    return tuple(tasks)


def _problem(robot, given: dict, q_start, q_goal, name: str, fail, obstacles: tuple = ()) -> Problem:
    """The task's Problem with ``given``'s limits and payload and ``obstacles`` (specs); its
    ValueError becomes ``fail(...)`` pointing at the field it names."""
    try:
        return Problem(robot, q_start, q_goal, *(given.get(limit) for limit in _LIMITS),
                       torque=given.get("torque"), payload=given.get("payload"), obstacles=build_obstacles(obstacles))
    except ValueError as error:
        field_name = str(error).split(":", 1)[0]
        fail(f"task {name!r}: {error}",
             field_name if field_name in (*_TASK_KEYS, *_DYNAMICS, _TASK_OBSTACLES) else None)


def _payload(value, what: str, fail) -> dict:
    """A payload table checked for its keys and numbers, com and inertia filled with zeros where
    not given; whether it is a rigid body's is :class:`methods.Problem`'s check."""
    if not isinstance(value, dict):
        fail(f"{what}: expected {_PAYLOAD_TEXT}, got {value!r}", "payload")
    for key in value:
        if key not in _PAYLOAD:
            fail(f"{what}: unknown key {key!r}; a payload has: {', '.join(_PAYLOAD)}", "payload")
    if "mass" not in value:
        fail(f"{what}: missing mass (kg); expected {_PAYLOAD_TEXT}", "payload")
    payload = {}
    for key, (count, unit) in _PAYLOAD.items():
        if key == "mass":
            mass = value["mass"]
            if isinstance(mass, bool) or not isinstance(mass, (int, float)) or (
                    isinstance(mass, int) and abs(mass) > _LARGEST_FLOAT):
                fail(f"{what}: mass: expected a number (kg), got {_short(mass)}", "payload")
            payload["mass"] = float(mass)
        else:
            numbers = _numbers(value.get(key, [0.0] * count), count, f"{what}: {key}", unit, fail, "payload",
                               "x, y, z" if count == 3 else "Ixx, Iyy, Izz, Ixy, Ixz, Iyz")
            payload[key] = [float(x) for x in numbers]
    return payload


def _solve_poses(robot, entry: dict, given: dict, name: str, fail) -> None:
    """Fill ``given["q_start"]`` / ``given["q_goal"]`` of an end given as a flange pose with
    ``robot.ik_nearest(pose, other end)``; the other end and the limits are validated first, so
    that their own message is the one shown."""
    posed = {}
    for pose_key, joint_key, _ in _POSES:
        if pose_key in entry and joint_key in given:
            fail(f"task {name!r}: give {joint_key} or {pose_key}, not both", pose_key)
        if pose_key in entry:
            posed[pose_key] = _pose(entry[pose_key], f"task {name!r}: {pose_key}", fail, pose_key)
        elif joint_key not in given:
            fail(f"task {name!r}: missing {joint_key} (a list of {robot.dof} joint angles, rad; or "
                 f"{pose_key} = {_POSE_TEXT})")
    if len(posed) == len(_POSES):
        fail(f"task {name!r}: start_pose and goal_pose: give one end as joint angles (q_start or "
             "q_goal); the other pose's inverse-kinematics solution nearest to it is used", "goal_pose")
    for pose_key, joint_key, reference_key in _POSES:
        if pose_key in posed:
            reference = given[reference_key]
            _problem(robot, given, reference, reference, name, fail)
            try:
                given[joint_key] = robot.ik_nearest(posed[pose_key], reference)
            except ValueError as error:
                fail(f"task {name!r}: {pose_key}: {error}", pose_key)


def _pose(value, what: str, fail, key: str):
    """The (4, 4) base-to-flange transform of ``{xyz = [...], rpy = [...]}`` (m, rad)."""
    if not isinstance(value, dict) or sorted(value) != ["rpy", "xyz"]:
        fail(f"{what}: expected {_POSE_TEXT}, got {value!r}", key)
    xyz = _numbers(value["xyz"], 3, f"{what}: xyz", "m", fail, key, "x, y, z")
    rpy = _numbers(value["rpy"], 3, f"{what}: rpy", "rad", fail, key, "roll, pitch, yaw")
    for part, numbers in (("xyz", xyz), ("rpy", rpy)):
        if not all(math.isfinite(x) for x in numbers):
            fail(f"{what}: {part}: every entry must be finite, got {numbers}", key)
    return from_xyz_rpy(xyz, rpy)


def _numbers(value, length: int, what: str, unit: str, fail, key: str, each: str = "one per joint") -> list:
    """``value`` if it is a list of ``length`` real numbers (int or float, not bool or string)."""
    if not isinstance(value, list):
        fail(f"{what}: expected a list of {length} numbers ({unit}), got {value!r}", key)
    for position, entry in enumerate(value, start=1):
        if isinstance(entry, bool) or not isinstance(entry, (int, float)):
            fail(f"{what}: entry {position} is {_short(entry)}, expected a number ({unit})", key)
        if isinstance(entry, int) and abs(entry) > _LARGEST_FLOAT:
            fail(f"{what}: entry {position} is {_short(entry)}, too large for a number ({unit})", key)
    if len(value) != length:
        fail(f"{what}: expected {length} numbers ({each}), got {len(value)}", key)
    return value


def _methods(entries, registry, fail) -> tuple:
    configs, seen = [], {}
    for index, entry, method_fail in _tables(entries, "methods", fail):
        name = entry.get("name")
        if name == EVERY_METHOD:  # every registered method with its defaults, here in the list
            if set(entry) != {"name"}:
                method_fail(f'method {index + 1}: name = "{EVERY_METHOD}" (every registered method with its '
                            "defaults) takes no label or options", next(key for key in entry if key != "name"))
            for config in default_methods(registry):
                if config.label in seen:
                    method_fail(f"method label {config.label!r} appears twice (first as method {seen[config.label] + 1}, "
                                f'then in name = "{EVERY_METHOD}"); give each configuration its own label', "name")
                seen[config.label] = index
                configs.append(config)
            continue
        if not isinstance(name, str):
            method_fail(f"method {index + 1}: missing name = \"...\" (one of: {', '.join(registry)})"
                        if name is None else f"method {index + 1}: name: expected a string, got {name!r}",
                        "name")
        if name not in registry:
            method_fail(f"unknown method {name!r}; registered methods: {', '.join(registry) or 'none'}", "name")
        label = _required_name(entry, "label", f"method {name!r}: label", method_fail) if "label" in entry else name
        if label in seen:
            method_fail(f"method label {label!r} appears twice (first as method {seen[label] + 1}); "
                        "give each configuration its own label", "label" if "label" in entry else "name")
        if label != name and label in registry:
            method_fail(f"method {name!r}: label {label!r} is the name of another method (--methods {label} "
                        "would select both); choose another label", "label")
        seen[label] = index
        options = {key: value for key, value in entry.items() if key not in ("name", "label")}
        for key, value in options.items():
            if not _finite(value):
                method_fail(f"method {label!r}: option {key!r}: NaN and infinity are not valid values, "
                            f"got {value!r}", key)
        try:
            planner = registry[name](**options)
        except (ValueError, TypeError) as error:
            named = re.search(r"option '([^']+)'", str(error))
            method_fail(f"method {label!r}: {error}", named.group(1) if named else None)
        except Exception as error:  # a plugin's constructor: its failure is still about these options
            method_fail(f"method {label!r}: cannot be built with these options: {type(error).__name__}: {error}")
        configs.append(MethodConfig(label, name, options, bool(planner.stochastic)))
    return tuple(configs)


def _finite(value) -> bool:
    """False if ``value`` is, or holds (in lists or tables), a NaN or an infinity."""
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, list):
        return all(map(_finite, value))
    if isinstance(value, dict):
        return all(map(_finite, value.values()))
    return True


def _tables(entries, table: str, fail):
    """(index, entry, fail pointing into that entry) for each entry of ``[[table]]``."""
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict) for e in entries):
        fail(f"{table}: expected one or more [[{table}]] tables", key=table)
    for index, entry in enumerate(entries):
        def entry_fail(message: str, key: str | None = None, index: int = index):
            fail(message, table, index, key)

        yield index, entry, entry_fail


def _required_name(table: dict, key: str, what: str, fail) -> str:
    """``table[key]`` if it is a file-name safe string."""
    value = table.get(key)
    if value is None:
        fail(f"{what}: missing {key} = \"...\"")
    if not isinstance(value, str) or not _SAFE_NAME.fullmatch(value) or len(value) > MAX_NAME_LENGTH:
        fail(f"{what}: expected 1 to {MAX_NAME_LENGTH} letters, digits, '.', '+', '-' and single '_', a letter "
             f"or digit first (it becomes part of file names), got {_short(value)}"
             + (f" ({len(value)} characters)" if isinstance(value, str) and len(value) > MAX_NAME_LENGTH else ""),
             key=key)
    return value


def _decode_error_line(error: tomllib.TOMLDecodeError, text: str) -> int:
    """The line tomllib's message points at (Python 3.11's error has no ``lineno``)."""
    lineno = getattr(error, "lineno", None)
    if lineno:
        return lineno
    found = re.search(r"at line (\d+)", str(error))
    return int(found.group(1)) if found else max(text.count("\n") + (not text.endswith("\n")), 1)


class _KeyLines:
    """Line numbers of the tables and keys of a suite file, to point messages at them.

    Understands what suite files use: top-level ``key = ...``, ``[[tasks]]`` / ``[[methods]]``
    headers and ``key = ...`` inside them (bare or quoted keys); anything else falls back to
    the enclosing table's header, then to line 1.
    """

    _ARRAY_HEADER = re.compile(r"\s*\[\[\s*([A-Za-z0-9_-]+)\s*\]\]")
    _HEADER = re.compile(r"\s*\[")
    _KEY = re.compile(r"""\s*(?:"([^"]+)"|'([^']+)'|([A-Za-z0-9_-]+))\s*=""")

    def __init__(self, text: str):
        self._lines: dict[tuple, int] = {}
        counts: dict[str, int] = {}
        table, index = None, None
        for number, line in enumerate(text.splitlines(), start=1):
            header = self._ARRAY_HEADER.match(line)
            if header:
                table = header.group(1)
                index = counts[table] = counts.get(table, -1) + 1
                self._lines.setdefault((table, index, None), number)
                continue
            if self._HEADER.match(line):
                table, index = "", None  # another table: its keys are not ours
                continue
            key = self._KEY.match(line)
            if key:
                self._lines.setdefault((table, index, next(g for g in key.groups() if g)), number)

    def find(self, table: str | None, index: int | None, key: str | None) -> int:
        """Line of ``key`` in entry ``index`` of ``[[table]]`` (table None: top level), else the
        entry's header line, else the top-level ``table = ...`` line, else 1."""
        for candidate in ((table, index, key), (table, index, None), (None, None, table)):
            if candidate in self._lines:
                return self._lines[candidate]
        return 1


__all__ = ["MAX_NAME_LENGTH", "MAX_RUNS", "MAX_SEEDS", "MAX_TASKS", "MethodConfig", "Suite", "TaskSpec",
           "bundled_suites", "check_seeds", "check_size", "default_methods", "load_suite", "parse_suite"]
