"""Reading a results folder: ``results.jsonl`` (one run per line) and ``metadata.json``.

A folder stays usable from ``results.jsonl`` alone (a committed baseline can be just that
file); :class:`ResultSet` falls back on the rows wherever ``metadata.json`` is missing.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from bench.errors import InputError
from bench.judge.bound import below_bound

RESULTS_FILE = "results.jsonl"
METADATA_FILE = "metadata.json"

#: every run ends in one of these: "ok" planned and judged feasible; "infeasible" a trajectory
#: the judge rejects; "failed" the method returned a FAILED plan, raised or crashed; "timeout"
#: planning past the time limit; "unjudged" planned in time, but judging it took longer than
#: the judge's own limit
STATUSES = ("ok", "infeasible", "failed", "timeout", "unjudged")

#: fields every row must carry (the report, the gate and the export rely on them)
REQUIRED_FIELDS = ("run_id", "task", "method", "seed", "status", "feasible", "duration_s",
                   "planning_time_s", "stochastic")

_NUMBER_OR_NULL = ("duration_s", "planning_time_s")


def results_path(path: Path) -> Path:
    """``path/results.jsonl`` for a folder, ``path`` itself for a file.

    Raises
    ------
    InputError
        if that file does not exist.
    """
    path = Path(path)
    file = path / RESULTS_FILE if path.is_dir() else path
    if not file.is_file():
        raise InputError(f"{path}: no results here (expected a results folder or a {RESULTS_FILE} file)")
    return file


def read_rows(path: Path) -> list[dict]:
    """The runs of a results folder or ``results.jsonl`` file, in file order.

    Raises
    ------
    InputError
        naming the file and line, for a line that is not a JSON object, a missing field, a
        field of the wrong type, an unknown status, a run with status ``ok`` or ``feasible``
        true but no finite duration_s >= 0 (0 is a stationary task), a repeated run_id, or a
        file without runs.
    """
    file = results_path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{file}: cannot read results: {error}") from None
    rows, seen = [], set()
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{file}:{number}"
        try:
            row = strict_json(line)
        except ValueError as error:
            raise InputError(f"{where}: not a JSON line of results ({getattr(error, 'msg', error)})") from None
        _check_row(row, where)
        if row["run_id"] in seen:
            raise InputError(f"{where}: run_id {row['run_id']!r} appears twice")
        seen.add(row["run_id"])
        rows.append(row)
    if not rows:
        raise InputError(f"{file}: holds no runs")
    return rows


def _check_row(row, where: str) -> None:
    if not isinstance(row, dict):
        raise InputError(f"{where}: expected a JSON object per line, got {type(row).__name__}")
    missing = [name for name in REQUIRED_FIELDS if name not in row]
    if missing:
        raise InputError(f"{where}: not a results row, missing {', '.join(missing)}")
    if row["status"] not in STATUSES:
        raise InputError(f"{where}: status {row['status']!r} is not one of {', '.join(STATUSES)}")
    for name in ("feasible", "stochastic"):
        if not isinstance(row[name], bool):
            raise InputError(f"{where}: {name} must be true or false, got {row[name]!r}")
    if not isinstance(row["seed"], int) or isinstance(row["seed"], bool):
        raise InputError(f"{where}: seed must be an integer, got {row['seed']!r}")
    for name in _NUMBER_OR_NULL:
        value = row[name]
        if value is not None and (not isinstance(value, (int, float)) or isinstance(value, bool)):
            raise InputError(f"{where}: {name} must be a number or null, got {value!r}")
    duration = row["duration_s"]
    if (row["status"] == "ok" or row["feasible"]) and (duration is None or not math.isfinite(duration)
                                                       or duration < 0):
        raise InputError(f"{where}: a feasible run needs a finite duration_s >= 0, got {duration!r}")
    bound = row.get("lower_bound_s")
    if row["feasible"] and isinstance(bound, (int, float)) and below_bound(duration, bound):
        raise InputError(f"{where}: run {row['run_id']!r} is feasible in {duration:.6g} s, below its certified "
                         f"lower bound {bound:.6g} s: no such run exists (the judge or bound that wrote it was "
                         "wrong)")
    trajectory = row.get("trajectory")
    if trajectory is not None and (not isinstance(trajectory, str) or Path(trajectory).is_absolute()
                                   or ".." in Path(trajectory).parts):
        raise InputError(f"{where}: trajectory {trajectory!r} is not a path inside the results folder")


def strict_json(text: str):
    """``json.loads(text)``, refusing NaN and infinities (which trajbench never writes).

    Raises
    ------
    ValueError
        for text that is not strict JSON.
    """
    def refuse(constant):
        raise ValueError(f"{constant} is not a JSON number")

    return json.loads(text, parse_constant=refuse)


def inside(folder: Path, relative) -> Path | None:
    """``folder / relative`` if ``relative`` is a relative path that stays inside ``folder``
    (no absolute path, no ``..``, no link out of it), else None."""
    if not isinstance(relative, str) or not relative:
        return None
    given = Path(relative)
    if given.is_absolute() or ".." in given.parts:
        return None
    path = Path(folder) / given
    try:
        path.resolve().relative_to(Path(folder).resolve())
    except (ValueError, OSError):
        return None
    return path


def read_metadata(folder: Path) -> dict | None:
    """``folder/metadata.json``, or None when the folder has none (or ``folder`` is a file).

    Raises
    ------
    InputError
        if the file exists but is not a JSON object.
    """
    file = Path(folder) / METADATA_FILE
    if not file.is_file():
        return None
    try:
        metadata = strict_json(file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise InputError(f"{file}: not readable as JSON: {error}") from None
    if not isinstance(metadata, dict):
        raise InputError(f"{file}: expected a JSON object")
    return metadata


def run_key(row: dict) -> tuple[str, str, int]:
    """(task, method label, seed): what identifies a run across two results folders."""
    return row["task"], row["method"], row["seed"]


class ResultSet:
    """The runs of one results folder, with the orders and facts the report needs.

    Parameters
    ----------
    folder : a results folder (``results.jsonl``, optionally ``metadata.json`` and
        ``trajectories/``)
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.rows = read_rows(self.folder)
        self.metadata = read_metadata(self.folder)

    @property
    def suite(self) -> str:
        return (self.metadata or {}).get("suite") or self.rows[0].get("suite") or self.folder.name

    @property
    def tasks(self) -> list[str]:
        """Task names: the suite's order when metadata has it, else order of appearance."""
        listed = [task["name"] for task in (self.metadata or {}).get("tasks", [])]
        return _ordered(listed, (row["task"] for row in self.rows))

    @property
    def methods(self) -> list[str]:
        """Method labels: the suite's order when metadata has it, else order of appearance."""
        listed = [method["label"] for method in (self.metadata or {}).get("methods", [])]
        return _ordered(listed, (row["method"] for row in self.rows))

    def runs(self, task: str | None = None, method: str | None = None) -> list[dict]:
        """Rows of one task and/or method label, sorted by seed."""
        chosen = [row for row in self.rows
                  if (task is None or row["task"] == task) and (method is None or row["method"] == method)]
        return sorted(chosen, key=lambda row: row["seed"])

    def method_name(self, label: str) -> str:
        """The registered method name behind a label (the label itself when unknown)."""
        for row in self.rows:
            if row["method"] == label:
                return (row.get("config") or {}).get("name", label)
        return label

    def options(self, label: str) -> dict:
        """The options of the method config called ``label`` ({} when unknown)."""
        for row in self.rows:
            if row["method"] == label:
                return (row.get("config") or {}).get("options") or {}
        return {}

    def lower_bound(self, task: str) -> float | None:
        """The certified bound of ``task``, s: metadata's, else the rows'."""
        bounds = (self.metadata or {}).get("lower_bounds") or {}
        if task in bounds:
            return bounds[task]
        return next((row["lower_bound_s"] for row in self.runs(task) if row.get("lower_bound_s") is not None), None)

    def best_known(self, task: str) -> float | None:
        """The shortest judge-feasible duration any run of ``task`` found, s (None: no feasible run)."""
        return min((row["duration_s"] for row in self.runs(task) if row["feasible"]), default=None)

    @property
    def torque_tasks(self) -> list[str]:
        """The tasks with torque limits (metadata's definitions, else rows with a torque ratio)."""
        return [task for task in self.tasks
                if "torque" in (self.task_definition(task) or {})
                or any("torque" in (row.get("max_ratio") or {}) for row in self.runs(task))]

    def task_definition(self, task: str) -> dict | None:
        """metadata's {name, q_start, q_goal, velocity, acceleration, jerk} of ``task`` (and its
        torque and payload where it has them)."""
        return next((t for t in (self.metadata or {}).get("tasks", []) if t["name"] == task), None)

    def robot_of(self, task: str) -> str | None:
        """The robot of ``task``: metadata's task definition, else its rows', else the suite's."""
        definition = self.task_definition(task) or {}
        from_rows = next((row["robot"] for row in self.runs(task) if row.get("robot")), None)
        return definition.get("robot") or from_rows or (self.metadata or {}).get("robot")

    @property
    def robots(self) -> list[str]:
        """The robots of the tasks, in task order (first appearance)."""
        return list(dict.fromkeys(robot for robot in map(self.robot_of, self.tasks) if robot))

    def trajectory_file(self, row: dict) -> Path | None:
        """The npz of a run, when the row names one inside the folder and it exists (a path that
        leads out of the folder is never followed)."""
        path = inside(self.folder, row.get("trajectory"))
        return path if path is not None and path.is_file() else None


def _ordered(listed: list[str], seen) -> list[str]:
    """``listed`` (those that have runs), then names seen in the rows that it lacks."""
    present = list(dict.fromkeys(seen))
    return [name for name in listed if name in present] + [name for name in present if name not in listed]
