"""The results store: an SQLite database in the results folder, one row per run.

Schema (``PRAGMA application_id`` = :data:`APPLICATION_ID`, ``PRAGMA user_version`` =
:data:`SCHEMA_VERSION`)::

    sweeps(id INTEGER PRIMARY KEY, started_at TEXT, metadata TEXT)   -- one per invocation
    runs(run_id TEXT UNIQUE, suite, task, robot, method, seed, status, feasible, duration_s,
         lower_bound_s, gap, planning_time_s, max_ratio, boundary_error, min_clearance_m, trajectory, config,
         reasons, violated, message, stats, stochastic,               -- the row's fields
         sweep_id INTEGER REFERENCES sweeps(id), finished_at TEXT,
         UNIQUE(task, method, seed, config))

Nested fields (``max_ratio``, ``boundary_error``, ``config``, ``reasons``, ``violated``,
``stats``) are canonical JSON text; booleans are 0/1. The journal is a write-ahead log and
every row is committed on its own, so a killed process loses at most the run in flight. Only
one process writes (the runner's parent); readers may come and go.

A file is opened only once it is identified as a store (:func:`identify`): anything else (an
empty file, another program's database, a damaged one) is refused with one line naming it and
never modified. Older stores are read as they are and migrated when a sweep resumes them:
version 1 (no ``robot``: NULL for its rows), version 2 (``robot``), neither with the application
id nor ``unjudged`` among its statuses; version 3 (no ``min_clearance_m``: NULL for its rows).
"""

from __future__ import annotations

import json
import sqlite3
from datetime import datetime, timezone
from pathlib import Path

from bench.errors import EnvironmentFailure, InputError
from bench.sweep.files import write_atomic
from bench.sweep.results_file import RESULTS_FILE, STATUSES

#: the store's file name in a results folder
STORE_FILE = "results.sqlite"
#: the files SQLite keeps beside it
COMPANION_SUFFIXES = ("-wal", "-shm")
#: ``PRAGMA application_id`` of a store: "trjb"
APPLICATION_ID = 0x74726A62
SCHEMA_VERSION = 4
#: the first schema version with the application id
_IDENTIFIED_FROM = 3

#: a row's fields, in the order of results.jsonl
FIELDS = ("run_id", "suite", "task", "robot", "method", "seed", "status", "feasible", "duration_s",
          "lower_bound_s", "gap", "planning_time_s", "max_ratio", "boundary_error", "min_clearance_m",
          "trajectory", "config", "reasons", "violated", "message", "stats", "stochastic")
#: fields a row from an older results file may lack (None then)
_NEWER_FIELDS = ("min_clearance_m",)
_JSON = frozenset({"max_ratio", "boundary_error", "config", "reasons", "violated", "stats"})
_BOOL = frozenset({"feasible", "stochastic"})
#: the columns of each table, by schema version (as sets: a version-1 store migrated to 2 got
#: ``robot`` at the end)
_SWEEP_COLUMNS = frozenset({"id", "started_at", "metadata"})
_RUN_COLUMNS = frozenset({*FIELDS, "sweep_id", "finished_at"})
_COLUMNS = {1: _RUN_COLUMNS - {"robot", "min_clearance_m"}, 2: _RUN_COLUMNS - {"min_clearance_m"},
            3: _RUN_COLUMNS - {"min_clearance_m"}, 4: _RUN_COLUMNS}

_RUNS_TABLE = f"""
CREATE TABLE {{name}} (
    run_id TEXT NOT NULL UNIQUE,
    suite TEXT NOT NULL,
    task TEXT NOT NULL,
    robot TEXT,
    method TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({", ".join(f"'{status}'" for status in STATUSES)})),
    feasible INTEGER NOT NULL,
    duration_s REAL,
    lower_bound_s REAL,
    gap REAL,
    planning_time_s REAL,
    max_ratio TEXT NOT NULL,
    boundary_error TEXT NOT NULL,
    min_clearance_m REAL,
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
"""
_SCHEMA = f"""
CREATE TABLE sweeps (
    id INTEGER PRIMARY KEY,
    started_at TEXT NOT NULL,
    metadata TEXT NOT NULL
);
{_RUNS_TABLE.format(name="runs")}
PRAGMA application_id = {APPLICATION_ID};
PRAGMA user_version = {SCHEMA_VERSION};
"""


def _migration(columns: frozenset) -> str:
    """The script that brings a store whose runs table has ``columns`` to this schema: the runs
    copied into a table with the current status check (NULL for a column it lacks)."""
    names = [*FIELDS, "sweep_id", "finished_at"]
    copied = ", ".join(name if name in columns else f"NULL AS {name}" for name in names)
    return f"""
{_RUNS_TABLE.format(name="runs_new")}
INSERT INTO runs_new ({", ".join(names)}) SELECT {copied} FROM runs;
DROP TABLE runs;
ALTER TABLE runs_new RENAME TO runs;
PRAGMA application_id = {APPLICATION_ID};
PRAGMA user_version = {SCHEMA_VERSION};
"""


def identify(path: Path) -> tuple[int, frozenset]:
    """The schema version (1 to :data:`SCHEMA_VERSION`) and the run columns of the store at
    ``path``, read without modifying it.

    Raises
    ------
    InputError
        naming the file when it is empty, not an SQLite database, damaged, another program's
        database, or a store of a newer trajbench.
    """
    path = Path(path)
    refuse = f"{path}: not a trajbench results store"
    try:
        with open(path, "rb") as file:
            header = file.read(16)
    except OSError as error:
        raise InputError(f"{path}: cannot read the results store: {error.strerror or error}") from None
    if not header:
        raise InputError(f"{refuse} (an empty file)")
    if header != b"SQLite format 3\x00":
        raise InputError(f"{refuse} (not an SQLite database)")
    try:
        db = sqlite3.connect(_read_only(path), uri=True)
        try:
            application_id = db.execute("PRAGMA application_id").fetchone()[0]
            version = db.execute("PRAGMA user_version").fetchone()[0]
            tables = {name: frozenset(column[1] for column in db.execute(f"PRAGMA table_info('{name}')"))
                      for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            check = [problem for (problem,) in db.execute("PRAGMA quick_check")]
        finally:
            db.close()
    except sqlite3.DatabaseError as error:
        raise InputError(f"{refuse} (SQLite cannot read it: {error})") from None
    if application_id == APPLICATION_ID and version > SCHEMA_VERSION:
        raise InputError(f"{path}: store schema version {version}, this trajbench reads versions 1 to "
                         f"{SCHEMA_VERSION}: a newer trajbench wrote it")
    ours = application_id == (APPLICATION_ID if version >= _IDENTIFIED_FROM else 0) and version in _COLUMNS
    if not ours or set(tables) != {"sweeps", "runs"} or tables["sweeps"] != _SWEEP_COLUMNS \
            or tables["runs"] != _COLUMNS[version]:
        found = ", ".join(sorted(tables)) or "no tables"
        raise InputError(f"{refuse} (an SQLite database with {found}, application id {application_id}, "
                         f"version {version}); trajbench does not touch it")
    if check != ["ok"]:
        raise InputError(f"{path}: the results store is damaged ({'; '.join(check[:2])})")
    return version, tables["runs"]


class ResultStore:
    """The store of one results folder: :meth:`create` a new one, :meth:`open` an existing one.

    Raises
    ------
    EnvironmentFailure
        from any method, when the database cannot be written (disk full, read-only, I/O error).
    InputError
        from the readers, when the file turns out to be damaged.
    """

    def __init__(self, path: Path, db: sqlite3.Connection, columns: frozenset = _RUN_COLUMNS):
        self.path = path
        self._db = db
        self._columns = columns  # of its runs table (an older store read as it is lacks some)

    @classmethod
    def create(cls, folder: Path) -> "ResultStore":
        """A new, empty store ``folder/results.sqlite`` (which must not exist); a failed
        creation leaves no file behind."""
        path = Path(folder) / STORE_FILE
        if path.exists():
            raise FileExistsError(f"{path} exists")
        db = None
        try:
            db = sqlite3.connect(path, isolation_level=None)
            db.execute("PRAGMA journal_mode = WAL")
            db.executescript(f"BEGIN; {_SCHEMA} COMMIT;")
        except sqlite3.Error as error:
            if db is not None:
                db.close()
            for name in (path, *(path.with_name(path.name + suffix) for suffix in COMPANION_SUFFIXES)):
                name.unlink(missing_ok=True)
            raise EnvironmentFailure(f"{path}: cannot create the results store: {error}") from None
        return cls._ready(path, db)

    @classmethod
    def open(cls, folder: Path, writable: bool = False) -> "ResultStore":
        """The existing store of ``folder``, identified first (:func:`identify`); ``writable``
        migrates a version-1 store to the current schema.

        Raises
        ------
        InputError
            naming the file, if it is not a store trajbench can read.
        """
        path = Path(folder) / STORE_FILE
        version, columns = identify(path)
        try:
            if not writable:
                return cls(path, sqlite3.connect(_read_only(path), uri=True, isolation_level=None), columns)
            db = sqlite3.connect(path, isolation_level=None)
            if version < SCHEMA_VERSION:
                db.executescript(f"BEGIN; {_migration(columns)} COMMIT;")
            return cls._ready(path, db)
        except sqlite3.OperationalError as error:
            raise EnvironmentFailure(f"{path}: cannot open the results store: {error}") from None

    @classmethod
    def _ready(cls, path: Path, db: sqlite3.Connection) -> "ResultStore":
        db.execute("PRAGMA journal_mode = WAL")
        db.execute("PRAGMA synchronous = NORMAL")  # durable against a killed process
        return cls(path, db)

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def add_sweep(self, metadata: dict) -> int:
        """Record one invocation's metadata; returns its sweep id."""
        cursor = self._execute("INSERT INTO sweeps (started_at, metadata) VALUES (?, ?)",
                               (_now(), json.dumps(metadata, sort_keys=True)))
        return int(cursor.lastrowid)

    def sweeps(self) -> list[dict]:
        """The metadata of every recorded sweep, oldest first."""
        return [json.loads(text) for (text,) in self._execute("SELECT metadata FROM sweeps ORDER BY id")]

    def insert(self, row: dict, sweep_id: int) -> None:
        """Store one finished run and commit.

        Raises
        ------
        sqlite3.IntegrityError
            if (task, method, seed, config) or the run_id is stored already.
        """
        self._execute(*_insert(row, sweep_id, _now()))

    def insert_all(self, rows: list[dict], sweep_id: int, finished_at: str) -> None:
        """Store ``rows`` in one transaction (all or none), each finished at ``finished_at``."""
        try:
            self._execute("BEGIN")
            for row in rows:
                self._execute(*_insert(row, sweep_id, finished_at))
            self._execute("COMMIT")
        except BaseException:
            if self._db.in_transaction:
                self._db.execute("ROLLBACK")
            raise

    def keys(self) -> set[tuple[str, str, int, str]]:
        """(task, method label, seed, config JSON) of every stored run."""
        return set(self._execute("SELECT task, method, seed, config FROM runs"))

    def configs(self) -> dict[str, str]:
        """Method label -> config JSON, over the stored runs."""
        return dict(self._execute("SELECT DISTINCT method, config FROM runs"))

    def count(self) -> int:
        return int(self._execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def rows(self) -> list[dict]:
        """Every stored run as a results row, sorted by (task, method, seed)."""
        selected = ", ".join(name if name in self._columns else f"NULL AS {name}" for name in FIELDS)
        cursor = self._execute(f"SELECT {selected} FROM runs ORDER BY task, method, seed")
        return [{name: _decode(name, value) for name, value in zip(FIELDS, record)} for record in cursor]

    def export(self, folder: Path) -> Path:
        """Write ``folder/results.jsonl`` from the store (atomically); returns its path."""
        lines = [json.dumps(row, allow_nan=False) for row in self.rows()]
        return write_atomic(Path(folder) / RESULTS_FILE, "".join(line + "\n" for line in lines))

    def _execute(self, sql: str, parameters=()):
        """``sql`` on the database; what SQLite cannot do becomes a one-line error naming the file."""
        try:
            return self._db.execute(sql, parameters)
        except sqlite3.IntegrityError:
            raise
        except sqlite3.OperationalError as error:  # full, read-only, locked, I/O
            raise EnvironmentFailure(f"{self.path}: {error}") from None
        except sqlite3.DatabaseError as error:  # malformed pages met while reading
            raise InputError(f"{self.path}: the results store is damaged ({error})") from None


def _read_only(path: Path) -> str:
    """The URI that opens ``path`` without writing: read-only, and immutable (no lock, no
    ``-wal`` / ``-shm`` files created beside it) unless a write-ahead log is there to be read
    (a writer is at work, or was killed)."""
    uri = f"{path.resolve().as_uri()}?mode=ro"
    return uri if path.with_name(path.name + "-wal").exists() else uri + "&immutable=1"


def _insert(row: dict, sweep_id: int, finished_at: str) -> tuple[str, tuple]:
    """The INSERT statement and parameters of one row."""
    row = {**dict.fromkeys(_NEWER_FIELDS), **row}
    missing = [name for name in FIELDS if name not in row]
    if missing:
        raise InputError(f"run {row.get('run_id')!r}: not a results row, missing {', '.join(missing)}")
    columns = (*FIELDS, "sweep_id", "finished_at")
    values = (*(_encode(name, row[name]) for name in FIELDS), sweep_id, finished_at)
    return f"INSERT INTO runs ({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})", values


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
