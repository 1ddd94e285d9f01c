"""The results store (SQLite), its export, the folder lock, JSON-safe rows."""

from __future__ import annotations

import dataclasses
import json
import sqlite3

import numpy as np
import pytest

from bench.errors import InputError
from bench.sweep.jobs import RunJob, jsonable
from bench.sweep.lock import FolderLock
from bench.sweep.store import FIELDS, RESULTS_FILE, STORE_FILE, ResultStore
from bench.sweep.suite import MethodConfig, TaskSpec

_TASK = TaskSpec("a", (0.0,) * 6, (1.0,) * 6, (1.0,) * 6, (1.0,) * 6, (1.0,) * 6, "aubo_i5")


def _job(task="a", label="m", seed=0, options=None) -> RunJob:
    method = MethodConfig(label, "ruckig", options or {}, stochastic=True)
    return RunJob("s", "aubo_i5", dataclasses.replace(_TASK, name=task), method, seed, 2.0)


def _row(**kwargs) -> dict:
    verdict = {"feasible": True, "duration_s": 2.5, "max_ratio": {"velocity": 0.5, "acceleration": 1.0,
                                                                   "jerk": float("inf")},
               "boundary_error": {"position": 0.0, "velocity": 0.0, "acceleration": 0.0},
               "reasons": [], "violated": []}
    return _job(**kwargs).row("ok", 0.1, verdict=verdict, stats={"history": np.arange(3.0)}, trajectory=True)


def test_rows_round_trip_and_export_sorted(tmp_path):
    with ResultStore.create(tmp_path) as store:
        sweep = store.add_sweep({"suite": "s"})
        for kwargs in ({"task": "b"}, {"task": "a", "seed": 1}, {"task": "a", "seed": 0}, {"label": "l"}):
            store.insert(_row(**kwargs), sweep)
        assert store.count() == 4
        rows = store.rows()
        assert [(r["task"], r["method"], r["seed"]) for r in rows] == [("a", "l", 0), ("a", "m", 0), ("a", "m", 1),
                                                                      ("b", "m", 0)]
        assert rows[1] == _row()
        assert rows[1]["gap"] == pytest.approx(0.25)
        assert rows[1]["max_ratio"]["jerk"] is None  # strict JSON: inf has no literal
        assert rows[1]["stats"] == {"history": [0.0, 1.0, 2.0]}
        assert store.sweeps() == [{"suite": "s"}]
        store.export(tmp_path)
    lines = (tmp_path / RESULTS_FILE).read_text().splitlines()
    assert [json.loads(line) for line in lines] == rows
    assert list(json.loads(lines[0])) == list(FIELDS)


def test_a_run_is_stored_once(tmp_path):
    with ResultStore.create(tmp_path) as store:
        sweep = store.add_sweep({})
        store.insert(_row(), sweep)
        with pytest.raises(sqlite3.IntegrityError):
            store.insert(_row(), sweep)
        store.insert(_row(options={"synchronization": "phase"}, label="m2"), sweep)
        assert store.keys() == {_job().key, _job(label="m2", options={"synchronization": "phase"}).key}


def test_rows_survive_reopening_and_the_journal_is_wal(tmp_path):
    with ResultStore.create(tmp_path) as store:
        store.insert(_row(), store.add_sweep({}))
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    with ResultStore.open(tmp_path) as store:
        assert store.rows() == [_row()]
        assert store.configs() == {"m": '{"name":"ruckig","options":{}}'}


def test_a_file_that_is_not_a_store_is_refused(tmp_path):
    (tmp_path / STORE_FILE).write_text("not a database, just text " * 100)
    with pytest.raises(InputError, match="not a trajbench results store"):
        ResultStore.open(tmp_path)


def test_a_newer_schema_is_refused(tmp_path):
    with ResultStore.create(tmp_path):
        pass
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        db.execute("PRAGMA user_version = 99")
    with pytest.raises(InputError, match="schema version 99, this trajbench reads versions 1 to 4"):
        ResultStore.open(tmp_path)


@pytest.mark.parametrize("version, lacking", [(1, ("robot", "min_clearance_m")), (3, ("min_clearance_m",))])
def test_an_older_store_gets_the_columns_it_lacks(tmp_path, version, lacking):
    """A store written before rows carried their robot (version 1) or their clearance (3) opens,
    its rows with None there, and is migrated to the current schema when written to."""
    from bench.sweep.store import _SCHEMA, APPLICATION_ID, SCHEMA_VERSION

    old = _SCHEMA.replace(f"user_version = {SCHEMA_VERSION}", f"user_version = {version}")
    if version < 3:
        old = old.replace(f"PRAGMA application_id = {APPLICATION_ID};", "")
    for name in lacking:
        old = old.replace(f"    {name} {'TEXT' if name == 'robot' else 'REAL'},\n", "")
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        db.executescript(old)
        db.execute("INSERT INTO sweeps (started_at, metadata) VALUES ('then', '{}')")
        columns = [name for name in FIELDS if name not in lacking]
        old_row = _row(task="old")
        db.execute(f"INSERT INTO runs ({', '.join(columns)}, sweep_id, finished_at) VALUES "
                   f"({', '.join('?' * (len(columns) + 2))})",
                   [json.dumps(old_row[name], sort_keys=True, separators=(",", ":")) if isinstance(old_row[name], (dict, list))
                    else old_row[name] for name in columns] + [1, "then"])
    with ResultStore.open(tmp_path) as store:  # read as it is
        assert [[row[name] for name in lacking] for row in store.rows()] == [[None] * len(lacking)]
    with ResultStore.open(tmp_path, writable=True) as store:
        store.insert(_row(task="new"), store.add_sweep({}))
        rows = {row["task"]: row for row in store.rows()}
    assert all(rows["old"][name] is None for name in lacking) and rows["new"]["robot"] == "aubo_i5"
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


def test_the_lock_is_exclusive(tmp_path):
    with FolderLock(tmp_path):
        with pytest.raises(InputError, match=f"{tmp_path} is in use by another trajbench run; wait"):
            with FolderLock(tmp_path):
                pass
    with FolderLock(tmp_path):  # released
        pass


def test_jsonable():
    assert jsonable({1: (np.float64(1.5), np.int64(2), float("nan")), "x": {"y": np.array([True])}}) == \
        {"1": [1.5, 2, None], "x": {"y": [True]}}
    assert jsonable(object).startswith("<class")
