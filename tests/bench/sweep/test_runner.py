"""The sweep: rows of every status, seeds, resume, overwrite, the lock, the worker pool's
time limit and crash isolation, independence of the worker count, metadata, progress."""

from __future__ import annotations

import io
import json
import sqlite3
from pathlib import Path

import pytest

from bench.errors import InputError
from bench.sweep.jobs import reproducible
from bench.sweep.lock import FolderLock
from bench.sweep.metadata import PACKAGES, git_state, merge
from bench.sweep.progress import Progress
from bench.sweep.runner import run_sweep
from bench.sweep.store import FIELDS, STORE_FILE
from bench.sweep.suite import parse_suite
from bench.sweep.trajectory_file import read_npz

from harness_helpers import PAPER_SUITE, TOY_REGISTRY, UnderstatingPlanner, with_methods
from sweep_helpers import SHORT_TASK



def _suite(*methods: str, extra: str = ""):
    """The paper's task (plus ``extra``) with the given [[methods]] bodies."""
    return parse_suite(with_methods(PAPER_SUITE + extra, *methods), "t.toml", TOY_REGISTRY)


def _sweep(suite, out: Path, **options):
    options = {"workers": 0, "quiet": True, "registry": TOY_REGISTRY, **options}
    return run_sweep(suite, out, **options)


def _rows(out: Path) -> dict:
    return {row["run_id"]: row for row in map(json.loads, (out / "results.jsonl").read_text().splitlines())}


EVERY_STATUS = ('name = "ruckig"', 'name = "toy-raise"', 'name = "toy-fail"', 'name = "toy-nan"',
                'name = "toy-seeded"')


def test_a_sweep_records_every_run_with_its_status(tmp_path):
    summary = _sweep(_suite(*EVERY_STATUS), tmp_path, seeds=3, command="trajbench run t.toml")
    rows = _rows(tmp_path)
    assert sorted(rows) == ["table4__ruckig__s0", "table4__toy-fail__s0", "table4__toy-nan__s0",
                            "table4__toy-raise__s0", "table4__toy-seeded__s0", "table4__toy-seeded__s1",
                            "table4__toy-seeded__s2"]
    assert dict(summary.counts) == {"ok": 4, "failed": 2, "infeasible": 1} and not summary.interrupted
    assert all(list(row) == list(FIELDS) for row in rows.values())

    ruckig = rows["table4__ruckig__s0"]
    assert ruckig["status"] == "ok" and ruckig["feasible"] is True and ruckig["stochastic"] is False
    assert ruckig["duration_s"] == pytest.approx(3.4853, abs=1e-4)
    assert ruckig["lower_bound_s"] == pytest.approx(ruckig["duration_s"], rel=1e-9)
    assert abs(ruckig["gap"]) < 1e-9
    assert ruckig["config"] == {"name": "ruckig", "options": {}} and ruckig["reasons"] == []
    assert 0.99 < ruckig["max_ratio"]["jerk"] < 1.001
    samples = read_npz(tmp_path / ruckig["trajectory"])
    assert samples["t"][-1] == ruckig["duration_s"]

    raised = rows["table4__toy-raise__s0"]
    assert raised["status"] == "failed" and raised["duration_s"] is None and raised["trajectory"] is None
    assert raised["message"] == "RuntimeError: the toy planner's deliberate failure"
    assert raised["reasons"] == [raised["message"]] and raised["gap"] is None

    failed = rows["table4__toy-fail__s0"]
    assert failed["status"] == "failed" and failed["message"] == "no solution found (toy)"
    assert failed["stats"] == {"iterations": 3, "method_planning_time_s": 0.01}
    assert failed["planning_time_s"] >= 0

    nan = rows["table4__toy-nan__s0"]
    assert nan["status"] == "infeasible" and nan["feasible"] is False and nan["trajectory"] is None
    assert nan["violated"] == ["evaluation"] and "nan" in nan["reasons"][0]

    seeded = [rows[f"table4__toy-seeded__s{seed}"] for seed in range(3)]
    assert all(row["stochastic"] and row["status"] == "ok" for row in seeded)
    assert len({row["duration_s"] for row in seeded}) == 3
    assert sorted(p.name for p in (tmp_path / "trajectories").iterdir()) == [
        "table4__ruckig__s0.npz", *(f"table4__toy-seeded__s{seed}.npz" for seed in range(3))]

    metadata = json.loads((tmp_path / "metadata.json").read_text())
    assert metadata["suite"] == "t" and metadata["robot"] == "aubo_i5" and metadata["seeds"] == 3
    assert metadata["command"] == "trajbench run t.toml"
    assert [m["label"] for m in metadata["methods"]] == ["ruckig", "toy-raise", "toy-fail", "toy-nan", "toy-seeded"]
    assert metadata["tasks"][0]["velocity"][0] == pytest.approx(2.6179938779914944)
    assert metadata["lower_bounds"] == {"table4": ruckig["lower_bound_s"]}
    assert set(metadata["packages"]) == set(PACKAGES) and metadata["packages"]["ruckig"]
    for key in ("trajbench_version", "git_commit", "cpu", "python", "date"):
        assert key in metadata
    assert (metadata["git_commit"], metadata["git_dirty"]) == git_state()  # results are not code
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        assert json.loads(db.execute("SELECT metadata FROM sweeps").fetchone()[0])["suite"] == "t"


def test_resume_skips_stored_runs_and_adds_new_seeds(tmp_path):
    suite = _suite('name = "ruckig"', 'name = "toy-seeded"')
    _sweep(suite, tmp_path, seeds=1)
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        first = dict(db.execute("SELECT run_id, finished_at FROM runs"))
    with pytest.raises(InputError, match="already holds results .* pass --resume"):
        _sweep(suite, tmp_path, seeds=1)
    again = _sweep(suite, tmp_path, seeds=1, resume=True)
    assert sum(again.counts.values()) == 0 and again.skipped == 2
    more = _sweep(suite, tmp_path, seeds=3, resume=True)
    assert dict(more.counts) == {"ok": 2} and more.skipped == 2
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        finished = dict(db.execute("SELECT run_id, finished_at FROM runs"))
        assert db.execute("SELECT COUNT(*) FROM sweeps").fetchone()[0] == 3
    assert {run: finished[run] for run in first} == first  # not recomputed
    assert sorted(_rows(tmp_path)) == ["table4__ruckig__s0", *(f"table4__toy-seeded__s{s}" for s in range(3))]
    metadata = json.loads((tmp_path / "metadata.json").read_text())
    assert metadata["seeds"] == 3 and metadata["sweeps"] == 3


def test_resume_refuses_another_definition_under_the_same_name(tmp_path):
    _sweep(_suite('name = "ruckig"'), tmp_path)
    with pytest.raises(InputError, match="holds runs of method 'ruckig' with config"):
        _sweep(_suite('name = "ruckig"\nsynchronization = "phase"'), tmp_path, resume=True)
    moved = PAPER_SUITE.replace("q_goal = [0.0,", "q_goal = [0.1,")
    with pytest.raises(InputError, match="holds runs of task 'table4' with another definition"):
        _sweep(parse_suite(moved + '[[methods]]\nname = "ruckig"\n', "t.toml", TOY_REGISTRY), tmp_path, resume=True)
    renamed = PAPER_SUITE.replace('name = "t"', 'name = "u"')
    with pytest.raises(InputError, match="holds runs of suite 't' on robot 'aubo_i5', not of suite 'u'"):
        _sweep(parse_suite(renamed + '[[methods]]\nname = "ruckig"\n', "u.toml", TOY_REGISTRY), tmp_path, resume=True)
    other = _sweep(_suite('name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"', extra=SHORT_TASK),
                   tmp_path, resume=True)  # new labels and tasks are fine
    assert other.total == 2 and sum(other.counts.values()) == 2


def test_overwrite_discards_the_stored_runs(tmp_path):
    _sweep(_suite('name = "ruckig"', 'name = "toy-seeded"'), tmp_path, seeds=2)
    summary = _sweep(_suite('name = "ruckig"'), tmp_path, overwrite=True)
    assert sum(summary.counts.values()) == 1
    assert list(_rows(tmp_path)) == ["table4__ruckig__s0"]
    assert [p.name for p in (tmp_path / "trajectories").iterdir()] == ["table4__ruckig__s0.npz"]


def test_a_folder_in_use_is_refused(tmp_path):
    with FolderLock(tmp_path):
        with pytest.raises(InputError, match="is in use by another trajbench run"):
            _sweep(_suite('name = "ruckig"'), tmp_path)
    assert not (tmp_path / STORE_FILE).exists()


@pytest.mark.parametrize("options, message", [
    ({"seeds": 0}, "--seeds: expected a positive integer"),
    ({"workers": -1}, "--workers: expected an integer >= 0"),
    ({"time_limit_s": 0.0}, "--time-limit: expected a positive number"),
    ({"executor": "mars"}, "--executor: unknown executor 'mars'"),
    ({"resume": True, "overwrite": True}, "contradict"),
])
def test_bad_options_are_refused_before_anything_is_written(tmp_path, options, message):
    with pytest.raises(InputError, match=message):
        _sweep(_suite('name = "ruckig"'), tmp_path / "out", **options)
    assert not (tmp_path / "out").exists()


def test_an_output_path_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="exists and is not a folder"):
        _sweep(_suite('name = "ruckig"'), tmp_path / "file")


def test_the_pool_kills_a_run_past_the_time_limit_and_survives_a_crash(tmp_path):
    suite = _suite('name = "toy-crash"', 'name = "toy-sleep"\nseconds = 30.0', 'name = "ruckig"')
    summary = _sweep(suite, tmp_path, workers=1, time_limit_s=1.0)
    rows = _rows(tmp_path)
    assert dict(summary.counts) == {"failed": 1, "timeout": 1, "ok": 1}
    crash = rows["table4__toy-crash__s0"]
    assert crash["status"] == "failed" and "worker process died" in crash["message"] and "exit code 3" in crash["message"]
    timeout = rows["table4__toy-sleep__s0"]
    assert timeout["status"] == "timeout" and timeout["planning_time_s"] >= 1.0
    assert timeout["message"] == "no result within the time limit of 1 s; the worker was killed"
    assert timeout["reasons"] == [timeout["message"]] and timeout["duration_s"] is None
    assert rows["table4__ruckig__s0"]["status"] == "ok"


def test_rows_do_not_depend_on_the_number_of_workers(tmp_path):
    suite = _suite('name = "ruckig"', 'name = "toy-seeded"', 'name = "toy-fail"', extra=SHORT_TASK)
    _sweep(suite, tmp_path / "serial", seeds=2, workers=0)
    _sweep(suite, tmp_path / "pool", seeds=2, workers=2)

    def comparable(folder):  # everything but the clock
        return {run: reproducible(row) for run, row in _rows(folder).items()}

    serial = comparable(tmp_path / "serial")
    assert len(serial) == 8 and serial == comparable(tmp_path / "pool")
    for run in serial:
        a, b = (read_npz(tmp_path / folder / "trajectories" / f"{run}.npz") for folder in ("serial", "pool")) \
            if serial[run]["trajectory"] else ({}, {})
        assert all((a[name] == b[name]).all() for name in a)


def test_metadata_of_several_sweeps_is_merged():
    first = {"tasks": [{"name": "a"}], "methods": [{"label": "x"}, {"label": "y"}], "seeds": 5,
             "lower_bounds": {"a": 1.0}, "date": "old"}
    second = {"tasks": [{"name": "b"}, {"name": "a"}], "methods": [{"label": "y"}], "seeds": 2,
              "lower_bounds": {"b": 2.0}, "date": "new"}
    merged = merge([first], second)
    assert [t["name"] for t in merged["tasks"]] == ["a", "b"]
    assert [m["label"] for m in merged["methods"]] == ["x", "y"]
    assert merged["seeds"] == 5 and merged["lower_bounds"] == {"a": 1.0, "b": 2.0}
    assert merged["date"] == "new" and merged["sweeps"] == 2


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _progress_output(stream, total: int, times: list[float]) -> str:
    clock = iter([0.0, *times])
    progress = Progress(total, stream, clock=lambda: next(clock), interval_s=60.0)
    for seed in range(len(times)):
        progress.update({"method": "ruckig", "task": "table4", "seed": seed, "status": "ok"})
    return stream.getvalue()


def test_progress_redraws_one_line_on_a_terminal():
    text = _progress_output(_Terminal(), 2, [10.0, 20.0])
    assert text == ("\r[1/2 50%] ruckig on table4 seed 0: ok | elapsed 0:00:10, ETA 0:00:10"
                    "\r[2/2 100%] ruckig on table4 seed 1: ok | elapsed 0:00:20, ETA 0:00:00\n")


def test_progress_prints_occasional_lines_elsewhere():
    lines = _progress_output(io.StringIO(), 100, [float(i) for i in range(1, 101)]).splitlines()
    assert len(lines) == 10 and lines[-1].startswith("[100/100 100%]")  # every tenth
    lines = _progress_output(io.StringIO(), 1000, [i / 10 for i in range(1, 51)] + [100.0]).splitlines()
    assert lines == ["[51/1000 5%] ruckig on table4 seed 50: ok | elapsed 0:01:40, ETA 0:31:01"]  # interval
    assert _progress_output(io.StringIO(), 0, []) == ""


def test_a_task_without_motion_gives_a_zero_duration_row(tmp_path):
    still = PAPER_SUITE.replace("q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
                                "q_goal = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]")
    _sweep(parse_suite(with_methods(still, 'name = "ruckig"'), "t.toml", TOY_REGISTRY), tmp_path)
    row = _rows(tmp_path)["table4__ruckig__s0"]
    assert row["status"] == "ok" and row["duration_s"] == 0.0
    assert row["lower_bound_s"] == 0.0 and row["gap"] is None
    assert read_npz(tmp_path / row["trajectory"])["t"].tolist() == [0.0, 0.0]


def test_a_row_records_the_harness_wall_time_not_the_method_s_claim(tmp_path):
    _sweep(_suite('name = "toy-understate"'), tmp_path)
    row = _rows(tmp_path)["table4__toy-understate__s0"]
    assert row["status"] == "ok" and row["planning_time_s"] >= UnderstatingPlanner.SLEEP_S
    assert row["stats"] == {"method_planning_time_s": 1e-9, "claim": "instant"}
