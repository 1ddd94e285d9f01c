"""A results folder as an OMPL Planner Arena database: ``trajbench export DIR --planner-arena FILE``.

Planner Arena (``pip install plannerarena``) reads an SQLite file with the tables
``experiments``, ``plannerConfigs``, ``enums``, ``runs`` and ``progress`` (its ``help.md``). Here:

- one ``experiments`` row per task, named after the suite (so the tasks of a suite are one
  Planner Arena problem), ``version`` = trajbench's version and commit; the task, the robot,
  its dof, the certified bound and every joint's limits are extra columns, which Planner
  Arena turns into filters;
- one ``plannerConfigs`` row per method label, its method name and options as ``settings``;
- one ``runs`` row per run: ``time`` (planning time, s, as OMPL names it), the judge's
  ``duration`` and ``gap`` (NULL unless the run is ok), ``feasible``, ``status`` (the enum
  ``status``), ``seed``, the max ratios, the evaluations where a method counts them;
- ``progress``: an optimiser's best-so-far duration at its own clock, where it records one.

Appending is the contract: an existing file must already be a Planner Arena database (anything
else is refused, never overwritten); a run already in the file (same version, sweep, task,
method, seed and measured figures; the table ``trajbenchRuns`` keeps their keys) is skipped.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from bench.errors import InputError
from bench.sweep.results_file import STATUSES, ResultSet

#: the tables Planner Arena reads, and the one that remembers which trajbench runs are in a file
TABLES = ("experiments", "plannerConfigs", "enums", "runs", "progress")
KEYS_TABLE = "trajbenchRuns"

#: Planner Arena takes the first 12 experiment columns as these and every later one as a parameter
_EXPERIMENT_COLUMNS = ("id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512), totaltime REAL, timelimit REAL, "
                       "memorylimit REAL, runcount INTEGER, version VARCHAR(128), hostname VARCHAR(1024), "
                       "cpuinfo TEXT, date DATETIME, seed INTEGER, setup TEXT")
_SCHEMA = (
    f"CREATE TABLE experiments ({_EXPERIMENT_COLUMNS})",
    "CREATE TABLE plannerConfigs (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512) NOT NULL, settings TEXT)",
    "CREATE TABLE enums (name VARCHAR(512), value INTEGER, description TEXT, PRIMARY KEY (name, value))",
    "CREATE TABLE runs (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER, "
    "FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE, "
    "FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE)",
    "CREATE TABLE progress (runid INTEGER, time REAL, PRIMARY KEY (runid, time), "
    "FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE)",
)

#: the status enum: value = position in STATUSES
STATUS_DESCRIPTIONS = {
    "ok": "ok (judge-feasible)",
    "infeasible": "infeasible (the judge rejected the motion)",
    "failed": "failed (no motion)",
    "timeout": "timeout (stopped at the time limit)",
    "unjudged": "unjudged (planned in time, judging it took longer than its limit)",
}

#: the SQL type of every column that is not REAL
_TYPES = {"task": "TEXT", "robot": "TEXT", "dof": "INTEGER", "feasible": "BOOLEAN", "status": "INTEGER",
          "seed": "INTEGER", "evaluations": "INTEGER", "name": "VARCHAR(512)", "settings": "TEXT"}

_RATIOS = ("velocity", "acceleration", "jerk", "torque")
_LIMITS = ("velocity", "acceleration", "jerk", "torque")


@dataclass(frozen=True)
class ExportSummary:
    """What one export added: experiment rows, runs, and runs skipped as already in the file."""

    experiments: int
    runs: int
    skipped: int

    def describe(self, path: Path) -> str:
        return (f"{path}: added {self.runs} run(s) in {self.experiments} new experiment row(s)"
                + (f"; {self.skipped} run(s) already there, skipped" if self.skipped else ""))


def export_planner_arena(out_dir: Path, path: Path) -> ExportSummary:
    """Append the runs of the results folder ``out_dir`` to the Planner Arena database ``path``.

    Parameters
    ----------
    out_dir : a results folder (``results.jsonl``; ``metadata.json`` for the version, the
        limits and the robot)
    path : the SQLite file: created when it does not exist, else appended to

    Returns
    -------
    ExportSummary

    Raises
    ------
    InputError
        for a folder without results, or a ``path`` that exists but is not a Planner Arena
        database (or holds another ``status`` enum), is a folder, or lies in no folder.
    OSError
        when the file cannot be written (permissions, disk full); nothing of the export is kept.
    """
    path = Path(path)
    created = _check_destination(path)
    results = ResultSet(out_dir)
    connection = None
    try:
        connection = sqlite3.connect(path)
        with connection:  # one transaction: all of the export or none of it
            if created:
                for statement in _SCHEMA:
                    connection.execute(statement)
            connection.execute(f"CREATE TABLE IF NOT EXISTS {KEYS_TABLE} (key TEXT PRIMARY KEY, runid INTEGER)")
            _write_status_enum(connection, path)
            summary = _append(connection, results)
    except BaseException as error:
        if connection is not None:
            connection.close()
        if created:
            path.unlink(missing_ok=True)
        if isinstance(error, sqlite3.OperationalError):  # cannot open or write: the disk, the permissions
            raise OSError(f"--planner-arena {path}: cannot write: {error}") from None
        if isinstance(error, sqlite3.DatabaseError):
            raise InputError(f"--planner-arena {path}: not a usable database: {error}") from None
        raise
    connection.close()
    return summary


def _check_destination(path: Path) -> bool:
    """Whether ``path`` is to be created (True) or is a Planner Arena database to append to.

    Raises
    ------
    InputError
        for anything else: a folder, a missing parent folder, a file that is not SQLite or lacks
        one of :data:`TABLES`.
    """
    if path.is_dir():
        raise InputError(f"--planner-arena {path}: is a folder, expected a database file")
    if not path.exists():
        if not path.parent.is_dir():
            raise InputError(f"--planner-arena {path}: the folder {path.parent} does not exist")
        return True
    refusal = (f"--planner-arena {path}: exists and is not a Planner Arena database; refusing to change it "
               "(give a new file name, or an existing Planner Arena database to append to)")
    try:
        with sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True) as connection:
            tables = {name for (name,) in connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError:
        raise InputError(refusal) from None
    if not set(TABLES) <= tables:
        raise InputError(refusal)
    return False


def _write_status_enum(connection: sqlite3.Connection, path: Path) -> None:
    """Insert the ``status`` enum, or check that the file's is the same one (or its beginning: the
    statuses added since are appended)."""
    wanted = [(value, STATUS_DESCRIPTIONS[status]) for value, status in enumerate(STATUSES)]
    present = [tuple(row) for row in connection.execute(
        "SELECT value, description FROM enums WHERE name = 'status' ORDER BY value")]
    if present != wanted[:len(present)]:
        raise InputError(f"--planner-arena {path}: its 'status' enum is not trajbench's (another tool's "
                         "database?); refusing to mix them")
    connection.executemany("INSERT INTO enums VALUES ('status', ?, ?)", wanted[len(present):])


def _append(connection: sqlite3.Connection, results: ResultSet) -> ExportSummary:
    metadata = results.metadata or {}
    version = _version(metadata)
    known = {key for (key,) in connection.execute(f"SELECT key FROM {KEYS_TABLE}")}
    planners: dict[str, int] = {}
    experiments = runs = skipped = 0
    for task in results.tasks:
        rows = results.runs(task)
        fresh = [(row, _run_key(row, version, metadata)) for row in rows]
        fresh = [(row, key) for row, key in fresh if key not in known]
        skipped += len(rows) - len(fresh)
        if not fresh:
            continue
        experiment, added = _experiment(connection, results, task, version, rows)
        experiments += added
        for row, key in fresh:
            label = row["method"]
            if label not in planners:
                planners[label] = _planner(connection, results, label)
            run = _insert(connection, "runs", {"experimentid": experiment, "plannerid": planners[label],
                                               **_run_columns(row)})
            connection.execute(f"INSERT INTO {KEYS_TABLE} VALUES (?, ?)", (key, run))
            for point in _progress(row):
                _insert(connection, "progress", {"runid": run, **point})
            runs += 1
    return ExportSummary(experiments, runs, skipped)


def _version(metadata: dict) -> str:
    """trajbench's version and commit: "0.1.0+g0dc97756c6" (".dirty" for a modified tree)."""
    version = metadata.get("trajbench_version") or "unknown"
    commit = metadata.get("git_commit")
    if commit:
        version += f"+g{commit[:10]}" + (".dirty" if metadata.get("git_dirty") else "")
    return version


def _run_key(row: dict, version: str, metadata: dict) -> str:
    """What makes a run the same run in two exports: its sweep, identity and measured figures."""
    identity = [version, metadata.get("date"), row.get("suite"), row["task"], row["method"], row["seed"],
                row.get("config"), row["status"], row["duration_s"], row["planning_time_s"]]
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode("utf-8")).hexdigest()


def _experiment(connection, results: ResultSet, task: str, version: str, rows: list[dict]) -> tuple[int, int]:
    """The id of the experiment row of ``task`` in this sweep (inserted unless there), and 1 if inserted."""
    metadata = results.metadata or {}
    parameters = _task_parameters(results, task)
    _add_columns(connection, "experiments", parameters)
    found = connection.execute('SELECT id FROM experiments WHERE name = ? AND version = ? AND date IS ? AND "task" = ?',
                               (results.suite, version, metadata.get("date"), task)).fetchone()
    if found:
        return found[0], 0
    per_planner: dict[str, int] = {}
    for row in rows:
        per_planner[row["method"]] = per_planner.get(row["method"], 0) + 1
    setup = {"suite": results.suite, "task": results.task_definition(task) or {"name": task},
             "command": metadata.get("command"), "packages": metadata.get("packages"),
             "executor": metadata.get("executor"), "workers": metadata.get("workers"),
             "note": "totaltime is the sum of the runs' planning times; seeds are per run (runs.seed)"}
    experiment = {
        "name": results.suite, "totaltime": sum(row["planning_time_s"] or 0.0 for row in rows),
        "timelimit": metadata.get("time_limit_s"), "memorylimit": None, "runcount": max(per_planner.values()),
        "version": version, "hostname": None, "cpuinfo": metadata.get("cpu"), "date": metadata.get("date"),
        "seed": None, "setup": json.dumps(setup, indent=1, default=str), **parameters}
    return _insert(connection, "experiments", experiment), 1


def _task_parameters(results: ResultSet, task: str) -> dict:
    """The experiment's extra columns: task, robot, dof, certified bound, per-joint limits."""
    definition = results.task_definition(task) or {}
    parameters = {"task": task, "robot": definition.get("robot") or (results.metadata or {}).get("robot"),
                  "lower_bound": results.lower_bound(task)}
    if definition.get("q_start") is not None:
        parameters["dof"] = len(definition["q_start"])
    for name in _LIMITS:
        for joint, value in enumerate(definition.get(name) or []):
            parameters[f"{name}_limit_{joint + 1}"] = float(value)
    payload = definition.get("payload") or {}
    if payload.get("mass") is not None:
        parameters["payload_mass"] = float(payload["mass"])
    return parameters


def _planner(connection, results: ResultSet, label: str) -> int:
    """The id of the planner config ``label`` with its settings (inserted unless there)."""
    options = results.options(label)
    settings = f"method = {results.method_name(label)}" + "".join(
        f"; {key} = {json.dumps(value)}" for key, value in sorted(options.items()))
    settings += "; every other option at the method's default" if options else "; every option at its default"
    found = connection.execute("SELECT id FROM plannerConfigs WHERE name = ? AND settings = ?",
                               (label, settings)).fetchone()
    return found[0] if found else _insert(connection, "plannerConfigs", {"name": label, "settings": settings})


def _run_columns(row: dict) -> dict:
    """A run's attributes: the judge's figures, the harness's planning time, the seed."""
    ok = row["status"] == "ok"
    ratios = row.get("max_ratio") or {}
    columns = {"time": row["planning_time_s"], "duration": row["duration_s"] if ok else None,
               "gap": row.get("gap") if ok else None, "feasible": int(bool(row["feasible"])),
               "status": STATUSES.index(row["status"]), "seed": row["seed"]}
    for name in _RATIOS:
        if name in ratios:
            columns[f"max_{name}_ratio"] = ratios[name]
    evaluations = (row.get("stats") or {}).get("evaluations")
    if isinstance(evaluations, (int, float)) and not isinstance(evaluations, bool):
        columns["evaluations"] = int(evaluations)
    return columns


def _progress(row: dict) -> list[dict]:
    """An optimiser's best-so-far duration (s) and evaluations at its own clock (s since its
    search began), from its history; nothing when it records no clock."""
    stats = row.get("stats") or {}
    history = stats.get("history") or {}
    clock = stats.get("generation_clock_s")
    best, evaluations = history.get("best_feasible_duration_s"), history.get("evaluations")
    if not clock or not best or len(best) != len(clock):
        return []
    counts = evaluations if evaluations and len(evaluations) == len(clock) else [None] * len(clock)
    points, seen = [], set()
    for time, duration, count in zip(clock, best, counts):
        if time not in seen:  # the table's key is (run, time)
            seen.add(time)
            points.append({"time": time, "best_duration": duration, "evaluations": count})
    return points


def _insert(connection, table: str, values: dict) -> int:
    """Insert one row (adding any missing column first); returns its rowid."""
    _add_columns(connection, table, values)
    names = ", ".join(f'"{name}"' for name in values)
    cursor = connection.execute(f"INSERT INTO {table} ({names}) VALUES ({', '.join('?' * len(values))})",
                                list(values.values()))
    return cursor.lastrowid


def _add_columns(connection, table: str, values: dict) -> None:
    """Add to ``table`` the columns of ``values`` it lacks (types from :data:`_TYPES`, else REAL)."""
    present = {row[1] for row in connection.execute(f"PRAGMA table_info({table})")}
    for name in values:
        if name not in present:
            connection.execute(f'ALTER TABLE {table} ADD COLUMN "{name}" {_TYPES.get(name, "REAL")}')
            present.add(name)
