"""A results folder holds the user's data, through the command line: any trajbench result file
makes a folder a results folder; ``--resume`` continues from ``results.jsonl`` alone;
``--overwrite`` removes only trajbench's own files, and only once the new sweep has stored a
run (a killed overwrite is recovered); ``report`` never loses a run; a store that is not
trajbench's, or damaged, is refused and never modified."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import time
from pathlib import Path

import pytest

from bench.cli import main
from bench.sweep.folder import BACKUP_DIR
from bench.sweep.store import APPLICATION_ID, SCHEMA_VERSION, STORE_FILE

from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import stored, trajbench, with_toys

METHODS = ('name = "ruckig"', 'name = "poly5"')


def _snapshot(folder: Path) -> dict:
    """Relative path -> bytes of every file under ``folder``."""
    return {str(path.relative_to(folder)): path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file()}


def _rows(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]


def _suite(folder: Path, *methods: str, name: str = "suite.toml") -> Path:
    path = folder / name
    path.write_text(with_methods(PAPER_SUITE, *methods))
    return path


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """A results folder of ruckig and poly5 on the paper's task, made by the command line, with
    its report; and its suite file."""
    folder = tmp_path_factory.mktemp("template")
    suite = _suite(folder, *METHODS)
    done = trajbench("run", suite, "--out", folder / "out", "--workers", "0", "--quiet")
    assert done.returncode == 0, done.stderr
    return folder / "out", suite


def _copy(template, tmp_path: Path, drop=()) -> Path:
    out = tmp_path / "out"
    shutil.copytree(template[0], out)
    for name in drop:
        target = out / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
    return out


def _refused(capsys, argv, fragment: str, code: int = 2) -> str:
    assert main([str(a) for a in argv]) == code
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("kept", ["results.sqlite", "results.jsonl", "metadata.json", "report.md", "trajectories"])
def test_a_folder_with_any_result_file_is_refused_and_left_alone(template, tmp_path, capsys, kept):
    out = _copy(template, tmp_path)
    for path in out.iterdir():
        if path.name != kept and not path.name.startswith(kept):
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    before = _snapshot(out)
    _refused(capsys, ["run", template[1], "--out", out, "--workers", "0"],
             f"{out} already holds results ({kept}{'/' if kept == 'trajectories' else ''}); pass --resume")
    assert _snapshot(out) == before


def test_a_fresh_clone_s_results_are_continued_from_results_jsonl(template, tmp_path, capsys):
    out = _copy(template, tmp_path, drop=[STORE_FILE])  # as committed: no store
    before = _rows(out)
    more = _suite(tmp_path, *METHODS, 'name = "poly3"')
    assert main(["run", str(more), "--out", str(out), "--resume", "--workers", "0", "--no-report"]) == 0
    assert "1 of 1 runs done (1 infeasible), 2 already stored" in capsys.readouterr().err
    rows = _rows(out)
    assert [row["method"] for row in rows] == ["poly3", "poly5", "ruckig"]
    assert [row for row in rows if row["method"] != "poly3"] == before  # the stored runs, unchanged
    with sqlite3.connect(out / STORE_FILE) as db:
        sweeps = [json.loads(text) for (text,) in db.execute("SELECT metadata FROM sweeps ORDER BY id")]
    assert sweeps[0]["rebuilt_from"] == "results.jsonl" and len(sweeps) == 2

    alone = _copy(template, tmp_path / "alone", drop=[STORE_FILE, "metadata.json"])
    before = _snapshot(alone)
    _refused(capsys, ["run", more, "--out", alone, "--resume", "--workers", "0"],
             "holds results.jsonl but neither results.sqlite nor metadata.json")
    assert _snapshot(alone) == before


def test_report_never_loses_a_run(template, tmp_path, capsys):
    # an empty store beside a good results.jsonl: refused, naming both; nothing rewritten
    out = _copy(template, tmp_path / "empty")
    (out / STORE_FILE).write_bytes(b"")
    before = _snapshot(out)
    _refused(capsys, ["report", out], f"{out / STORE_FILE}: not a trajbench results store (an empty file) (next to "
                                      f"{out / 'results.jsonl'}; move the store away")
    assert _snapshot(out) == before

    # a damaged store
    out = _copy(template, tmp_path / "damaged")
    data = bytearray((out / STORE_FILE).read_bytes())
    data[4096:8192] = b"\xff" * 4096
    (out / STORE_FILE).write_bytes(bytes(data))
    before = _snapshot(out)
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(out / STORE_FILE) in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert _snapshot(out) == before

    # results.jsonl holds a run the store lacks: they do not belong together
    out = _copy(template, tmp_path / "foreign")
    rows = _rows(out)
    rows.append({**rows[0], "run_id": "table4__other__s0", "method": "other"})
    (out / "results.jsonl").write_text("".join(json.dumps(row) + "\n" for row in rows))
    before = _snapshot(out)
    _refused(capsys, ["report", out], "holds 1 run(s) that")
    assert _snapshot(out) == before

    # results.jsonl behind the store (a runner killed before exporting): only runs are added
    out = _copy(template, tmp_path / "behind")
    first, *_ = (out / "results.jsonl").read_text().splitlines(keepends=True)
    (out / "results.jsonl").write_text(first)
    assert main(["report", str(out)]) == 0
    capsys.readouterr()
    assert (out / "results.jsonl").read_text() == (template[0] / "results.jsonl").read_text()


def test_overwrite_removes_only_trajbench_s_files(template, tmp_path, capsys):
    out = _copy(template, tmp_path)
    (out / "trajectories" / "notes.txt").write_text("mine")
    (out / "mine.csv").write_text("mine too")
    (out / ".notes.1.tmp").write_text("and this")
    only_ruckig = _suite(tmp_path, 'name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"')
    assert main(["run", str(only_ruckig), "--out", str(out), "--overwrite", "--workers", "0", "--no-report"]) == 0
    capsys.readouterr()
    assert [row["run_id"] for row in _rows(out)] == ["table4__phase__s0"]
    assert sorted(path.name for path in (out / "trajectories").iterdir()) == ["notes.txt", "table4__phase__s0.npz"]
    assert (out / "mine.csv").read_text() == "mine too" and (out / ".notes.1.tmp").read_text() == "and this"
    assert not (out / BACKUP_DIR).exists() and not (out / "report.md").exists()  # the old report went too


#: ``python -c`` prelude: a planner whose module exists only in the runner's process, so that no
#: worker process can unpickle the registry (as with another software environment there)
GHOST = """
import sys, types
import methods
from harness_helpers import TOY_REGISTRY
module = types.ModuleType("trajbench_ghost")
module.Ghost = type("Ghost", (TOY_REGISTRY["toy-fail"],), {"name": "ghost", "__module__": "trajbench_ghost"})
sys.modules["trajbench_ghost"] = module
methods.REGISTRY["ghost"] = module.Ghost
"""


def test_overwrite_keeps_the_results_when_the_workers_cannot_start(template, tmp_path):
    out = _copy(template, tmp_path)
    before = _snapshot(out)
    ghost = _suite(tmp_path, 'name = "ghost"')
    here = Path(__file__).resolve().parents[1] / "helpers"
    done = trajbench("run", ghost, "--out", out, "--overwrite", "--workers", "1", "--quiet",
                     prelude=f"import sys; sys.path.insert(0, {str(here)!r})\n{GHOST}")
    assert done.returncode == 3, done.stderr  # the environment's failure
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert "a worker process could not start: ModuleNotFoundError: No module named 'trajbench_ghost'" in done.stderr
    assert "the previous results in" in done.stderr and "are back in place" in done.stderr
    assert _snapshot(out) == before


def test_a_killed_overwrite_is_recovered_by_the_next_run(template, tmp_path):
    out = _copy(template, tmp_path)
    before = _snapshot(out)
    sleeper = _suite(tmp_path, 'name = "toy-sleep"\nseconds = 60.0', name="sleep.toml")
    process = with_toys("run", sleeper, "--out", out, "--overwrite", "--workers", "1", "--quiet")
    try:
        deadline = time.monotonic() + 60
        while not (out / BACKUP_DIR).exists() or '"toy-sleep"' not in _text(out / "metadata.json"):
            assert process.poll() is None and time.monotonic() < deadline, process.communicate()
            time.sleep(0.05)
        os.killpg(process.pid, signal.SIGKILL)  # before it stored a run
        process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert (out / BACKUP_DIR).exists() and not stored(out)
    done = trajbench("run", template[1], "--out", out, "--resume", "--workers", "0", "--no-report")
    assert done.returncode == 0, done.stderr
    assert "0 of 0 runs done (nothing new), 2 already stored" in done.stderr  # the previous sweep is back
    changed = ("metadata.json", STORE_FILE)  # the resumed sweep is recorded in them
    after = _snapshot(out)
    assert {name: data for name, data in after.items() if name not in changed} == \
        {name: data for name, data in before.items() if name not in changed}
    assert not (out / BACKUP_DIR).exists()


def _text(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def _foreign(path: Path, sql: str) -> None:
    with sqlite3.connect(path) as db:
        db.executescript(sql)
    db.close()


@pytest.mark.parametrize("sql, found", [
    ("CREATE TABLE runs (x); INSERT INTO runs VALUES (1);", "an SQLite database with runs, application id 0"),
    ("CREATE TABLE notes (text); INSERT INTO notes VALUES ('mine');", "an SQLite database with notes"),
])
def test_another_program_s_database_is_refused_and_never_modified(template, tmp_path, capsys, sql, found):
    out = tmp_path / "out"
    out.mkdir()
    _foreign(out / STORE_FILE, sql)
    before = _snapshot(out)
    for flags in (["--resume"], ["--overwrite"]):
        _refused(capsys, ["run", template[1], "--out", out, "--workers", "0", *flags],
                 f"{out / STORE_FILE}: not a trajbench results store ({found}")
    _refused(capsys, ["report", out], f"{out / STORE_FILE}: not a trajbench results store ({found}")
    assert _snapshot(out) == before


def test_a_store_that_is_not_sqlite_is_refused(template, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / STORE_FILE).write_bytes(b"SQLite format 3\x00" + os.urandom(8192))  # a damaged header
    before = _snapshot(out)
    _refused(capsys, ["run", template[1], "--out", out, "--resume", "--workers", "0"],
             f"{out / STORE_FILE}: not a trajbench results store (SQLite cannot read it")
    assert _snapshot(out) == before


#: the store of trajbench 0.1 (schema version 1: no application id, four statuses)
VERSION_1 = """
CREATE TABLE sweeps (id INTEGER PRIMARY KEY, started_at TEXT NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE runs (run_id TEXT NOT NULL UNIQUE, suite TEXT NOT NULL, task TEXT NOT NULL, method TEXT NOT NULL,
    seed INTEGER NOT NULL, status TEXT NOT NULL CHECK (status IN ('ok', 'infeasible', 'failed', 'timeout')),
    feasible INTEGER NOT NULL, duration_s REAL, lower_bound_s REAL, gap REAL, planning_time_s REAL,
    max_ratio TEXT NOT NULL, boundary_error TEXT NOT NULL, trajectory TEXT, config TEXT NOT NULL,
    reasons TEXT NOT NULL, violated TEXT NOT NULL, message TEXT NOT NULL, stats TEXT NOT NULL,
    stochastic INTEGER NOT NULL, sweep_id INTEGER NOT NULL REFERENCES sweeps(id), finished_at TEXT NOT NULL,
    UNIQUE (task, method, seed, config));
PRAGMA user_version = 1;
"""


def test_a_version_1_store_is_read_and_migrated_on_resume(template, tmp_path, capsys):
    """A folder of trajbench 0.1: its rows have no robot (nor a clearance)."""
    out = _copy(template, tmp_path, drop=[STORE_FILE])
    rows = [{key: value for key, value in row.items() if key not in ("robot", "min_clearance_m")} for row in _rows(out)]
    (out / "results.jsonl").write_text("".join(json.dumps(row) + "\n" for row in rows))
    metadata = (out / "metadata.json").read_text()
    with sqlite3.connect(out / STORE_FILE) as db:
        db.executescript(VERSION_1)
        db.execute("INSERT INTO sweeps (started_at, metadata) VALUES ('then', ?)", (metadata,))
        for row in rows:
            values = [json.dumps(row[k], sort_keys=True, separators=(",", ":")) if isinstance(row[k], (dict, list))
                      else row[k] for k in row]
            db.execute(f"INSERT INTO runs ({', '.join(row)}, sweep_id, finished_at) VALUES "
                       f"({', '.join('?' * len(row))}, 1, 'then')", values)
    db.close()
    assert main(["report", str(out)]) == 0  # read as it is
    capsys.readouterr()
    with sqlite3.connect(out / STORE_FILE) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == 1
    db.close()
    more = _suite(tmp_path, *METHODS, 'name = "poly3"')
    assert main(["run", str(more), "--out", str(out), "--resume", "--workers", "0", "--no-report"]) == 0
    assert "2 already stored" in capsys.readouterr().err
    with sqlite3.connect(out / STORE_FILE) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    db.close()
    assert [row for row in _rows(out) if row["method"] != "poly3"] == [{**row, "robot": None, "min_clearance_m": None}
                                                                       for row in rows]
