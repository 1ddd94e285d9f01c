"""The results store: an SQLite database in the results folder, one row per run.

Schema (``PRAGMA user_version`` = :data:`SCHEMA_VERSION`)::

    sweeps(id INTEGER PRIMARY KEY, started_at TEXT, metadata TEXT)   -- one per invocation
    runs(run_id TEXT UNIQUE, suite, task, robot, method, seed, status, feasible, duration_s,
         lower_bound_s, gap, planning_time_s, max_ratio, boundary_error, trajectory, config,
         reasons, violated, message, stats, stochastic,               -- the row's fields
         sweep_id INTEGER REFERENCES sweeps(id), finished_at TEXT,
         UNIQUE(task, method, seed, config))

Nested fields (``max_ratio``, ``boundary_error``, ``config``, ``reasons``, ``violated``,
``stats``) are canonical JSON text; booleans are 0/1. A version-1 store (before ``robot``) gets
the column on opening, NULL for its rows. The journal is a write-ahead log and
every row is committed on its own, so a killed process loses at most the run in flight. Only
one process writes (the runner's parent); readers may come and go.
"""

from __future__ import annotations

import json
import sqlite3
from datetime import datetime, timezone
from pathlib import Path

from bench.errors import InputError
from bench.sweep.files import write_atomic

#: the store's file name in a results folder
STORE_FILE = "results.sqlite"
#: the export of the store, one JSON object per line
RESULTS_FILE = "results.jsonl"
SCHEMA_VERSION = 2

#: a row's fields, in the order of results.jsonl
FIELDS = ("run_id", "suite", "task", "robot", "method", "seed", "status", "feasible", "duration_s",
          "lower_bound_s", "gap", "planning_time_s", "max_ratio", "boundary_error", "trajectory",
          "config", "reasons", "violated", "message", "stats", "stochastic")
_JSON = frozenset({"max_ratio", "boundary_error", "config", "reasons", "violated", "stats"})
_BOOL = frozenset({"feasible", "stochastic"})

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS sweeps (
    id INTEGER PRIMARY KEY,
    started_at TEXT NOT NULL,
    metadata TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT NOT NULL UNIQUE,
    suite TEXT NOT NULL,
    task TEXT NOT NULL,
    robot TEXT,
    method TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'infeasible', 'failed', 'timeout')),
    feasible INTEGER NOT NULL,
    duration_s REAL,
    lower_bound_s REAL,
    gap REAL,
    planning_time_s REAL,
    max_ratio TEXT NOT NULL,
    boundary_error TEXT NOT NULL,
    trajectory TEXT,
    config TEXT NOT NULL,
    reasons TEXT NOT NULL,
    violated TEXT NOT NULL,
    message TEXT NOT NULL,
    stats TEXT NOT NULL,
    stochastic INTEGER NOT NULL,
    sweep_id INTEGER NOT NULL REFERENCES sweeps(id),
    finished_at TEXT NOT NULL,
    UNIQUE (task, method, seed, config)
);
PRAGMA user_version = {SCHEMA_VERSION};
"""


class ResultStore:
    """The store of one results folder (created if missing).

    Parameters
    ----------
    folder : the results folder; the database is ``folder/results.sqlite``

    Raises
    ------
    InputError
        if the file exists but is not a trajbench store of this schema version.
    """

    def __init__(self, folder: Path):
        self.path = Path(folder) / STORE_FILE
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None)
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = NORMAL")  # durable against a killed process
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
            if version not in (0, 1, SCHEMA_VERSION):
                raise InputError(f"{self.path}: store schema version {version}, this trajbench "
                                 f"reads versions 1 and {SCHEMA_VERSION}")
            if version == 1:
                self._db.executescript(f"ALTER TABLE runs ADD COLUMN robot TEXT; PRAGMA user_version = {SCHEMA_VERSION};")
            self._db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as error:
            raise InputError(f"{self.path}: not a trajbench results store ({error})") from None

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def add_sweep(self, metadata: dict) -> int:
        """Record one invocation's metadata; returns its sweep id."""
        cursor = self._db.execute("INSERT INTO sweeps (started_at, metadata) VALUES (?, ?)",
                                  (_now(), json.dumps(metadata, sort_keys=True)))
        return int(cursor.lastrowid)

    def sweeps(self) -> list[dict]:
        """The metadata of every recorded sweep, oldest first."""
        return [json.loads(text) for (text,) in self._db.execute("SELECT metadata FROM sweeps ORDER BY id")]

    def insert(self, row: dict, sweep_id: int) -> None:
        """Store one finished run and commit.

        Raises
        ------
        sqlite3.IntegrityError
            if (task, method, seed, config) or the run_id is stored already.
        """
        values = [_encode(name, row[name]) for name in FIELDS]
        columns = ", ".join((*FIELDS, "sweep_id", "finished_at"))
        marks = ", ".join("?" * (len(FIELDS) + 2))
        self._db.execute(f"INSERT INTO runs ({columns}) VALUES ({marks})", (*values, sweep_id, _now()))

    def keys(self) -> set[tuple[str, str, int, str]]:
        """(task, method label, seed, config JSON) of every stored run."""
        return set(self._db.execute("SELECT task, method, seed, config FROM runs"))

    def configs(self) -> dict[str, str]:
        """Method label -> config JSON, over the stored runs."""
        return dict(self._db.execute("SELECT DISTINCT method, config FROM runs"))

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def rows(self) -> list[dict]:
        """Every stored run as a results row, sorted by (task, method, seed)."""
        cursor = self._db.execute(f"SELECT {', '.join(FIELDS)} FROM runs ORDER BY task, method, seed")
        return [{name: _decode(name, value) for name, value in zip(FIELDS, record)} for record in cursor]

    def export(self, folder: Path) -> Path:
        """Write ``folder/results.jsonl`` from the store (atomically); returns its path."""
        lines = [json.dumps(row, allow_nan=False) for row in self.rows()]
        return write_atomic(Path(folder) / RESULTS_FILE, "".join(line + "\n" for line in lines))


def _encode(name: str, value):
    if name in _JSON:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    if name in _BOOL:
        return int(bool(value))
    return value


def _decode(name: str, value):
    if name in _JSON:
        return json.loads(value)
    if name in _BOOL:
        return bool(value)
    return value


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")
