"""``--executor dask``: the same rows (and trajectories) as the local executor for the same
seeds, a crash and a run past the time limit become rows, an existing scheduler through
``--address``, Ctrl-C, and bad Dask options. Skipped when Dask is not installed.

Two clusters serve every test: the 2-worker LocalCluster a sweep starts for itself, and a
1-worker one started here, whose address the tests pass."""

from __future__ import annotations

import json
import socket
import sys
import time
import types
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")
import dask

from bench.errors import EnvironmentFailure, InputError
from bench.sweep.dask_executor import DaskExecutor, _stop_outcome
from bench.sweep.jobs import expand, reproducible
from bench.sweep.runner import run_sweep
from bench.sweep.suite import parse_suite
from bench.sweep.trajectory_file import read_npz

from harness_helpers import PAPER_SUITE, TOY_REGISTRY, with_methods
from sweep_helpers import SHORT_TASK, group_is_gone, interrupt_group, trajbench, wait_for_rows, with_toys

#: deterministic and seeded methods, a failing one, and the paper's GA on a tiny budget
WELL_BEHAVED = ['name = "ruckig"', 'name = "toy-seeded"', 'name = "toy-fail"', 'name = "poly5"',
                'name = "bspline-ga"\npopulation = 12\ngenerations = 4']


def _suite(*methods: str, extra: str = SHORT_TASK):
    return parse_suite(with_methods(PAPER_SUITE + extra, *methods), "t.toml", TOY_REGISTRY)


def _rows(out: Path) -> dict:
    return {row["run_id"]: row for row in map(json.loads, (out / "results.jsonl").read_text().splitlines())}


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """The same suite in this process and on the Dask LocalCluster of the sweep (plus a method
    that crashes its worker there)."""
    tmp = tmp_path_factory.mktemp("dask")
    options = {"seeds": 2, "quiet": True, "registry": TOY_REGISTRY}
    run_sweep(_suite(*WELL_BEHAVED), tmp / "local", workers=0, **options)
    summary = run_sweep(_suite(*WELL_BEHAVED, 'name = "toy-crash"'), tmp / "dask", executor="dask", workers=2,
                        **options)
    return tmp / "local", tmp / "dask", summary


def test_dask_gives_the_rows_and_trajectories_of_the_local_executor(sweeps):
    local, dask, _ = sweeps
    expected = _rows(local)
    rows = _rows(dask)
    assert len(expected) >= 12 and set(expected) <= set(rows)
    for run_id, row in expected.items():
        assert reproducible(rows[run_id]) == reproducible(row), run_id
        assert rows[run_id]["stats"].get("history") == row["stats"].get("history"), run_id  # the GA's search
        if row["trajectory"]:
            a, b = read_npz(local / row["trajectory"]), read_npz(dask / row["trajectory"])
            assert sorted(a) == sorted(b) and all((a[name] == b[name]).all() for name in a), run_id
    assert sum(bool(row["stats"].get("history")) for row in expected.values()) == 4  # bspline-ga, 2 tasks x 2 seeds
    seeded = [expected[f"table4__toy-seeded__s{seed}"]["duration_s"] for seed in (0, 1)]
    assert seeded[0] != seeded[1]  # the seeds matter, and match across executors


def test_on_dask_a_method_that_kills_its_worker_is_a_failed_row(sweeps):
    _, dask, summary = sweeps
    rows = _rows(dask)
    for task in ("table4", "short"):
        crash = rows[f"{task}__toy-crash__s0"]
        assert crash["status"] == "failed" and crash["message"].startswith(
            "the Dask worker process died while running it (KilledWorker)"), crash
    assert summary.counts["failed"] == 4 and sum(summary.counts.values()) == len(rows)  # toy-fail's too


def _one_worker_cluster():
    """A running 1-worker Dask cluster (a context manager); a run on a worker that dies fails at
    once, as on trajbench's own LocalCluster."""
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        return distributed.LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                                        dashboard_address=None, silence_logs=50)


@pytest.fixture(scope="module")
def scheduler():
    """The address (tcp://127.0.0.1:PORT) of a 1-worker cluster shared by the tests that never
    restart its worker."""
    with _one_worker_cluster() as cluster:
        yield cluster.scheduler_address


@pytest.fixture
def restartable():
    """The address of a 1-worker cluster of this test alone, for a test that restarts its worker
    (a nanny asked to restart a worker it restarted before can close for good, dask/distributed
    issue 7312: the shared cluster would be left without a worker)."""
    with _one_worker_cluster() as cluster:
        yield cluster.scheduler_address


def test_on_dask_a_run_past_the_limit_is_a_timeout_and_its_worker_is_restarted(restartable, tmp_path):
    suite = _suite('name = "toy-sleep"\nseconds = 30.0', 'name = "ruckig"', extra="")
    summary = run_sweep(suite, tmp_path, executor="dask", address=restartable, time_limit_s=1.0, quiet=True,
                        registry=TOY_REGISTRY)
    rows = _rows(tmp_path)
    sleep = rows["table4__toy-sleep__s0"]
    assert sleep["status"] == "timeout" and sleep["planning_time_s"] >= 1.0 and sleep["duration_s"] is None
    assert sleep["message"] == ("no result within the time limit of 1 s; the run was cancelled and its Dask "
                                "worker restarted")
    assert rows["table4__ruckig__s0"]["status"] == "ok"  # on the restarted worker
    assert dict(summary.counts) == {"timeout": 1, "ok": 1}


def test_on_dask_judging_has_its_own_limit(restartable, tmp_path):
    suite = _suite('name = "toy-slow-judge"\nseconds = 0.6', 'name = "toy-slow-judge"\nlabel = "slower"\nseconds = 30.0',
                   extra="")
    summary = run_sweep(suite, tmp_path, executor="dask", address=restartable, time_limit_s=0.5, judge_time_limit_s=3.0,
                        quiet=True, registry=TOY_REGISTRY)
    rows = _rows(tmp_path)
    assert rows["table4__toy-slow-judge__s0"]["status"] == "ok"  # judged in about 2 s: not a timeout
    slower = rows["table4__slower__s0"]
    assert slower["status"] == "unjudged" and slower["message"].startswith("planned in "), slower
    assert "took longer than the judging limit of 3 s; the run was cancelled" in slower["message"]  # (restarting
    # its worker may time out on a loaded machine: the message says so)
    assert dict(summary.counts) == {"ok": 1, "unjudged": 1}


def test_the_own_local_cluster_replaces_a_worker_it_lost(tmp_path):
    """A restart that loses its worker for good (dask/distributed issue 7312), here the worker
    removed by hand: trajbench's own LocalCluster starts a new one and the sweep goes on."""
    suite = _suite('name = "ruckig"', 'name = "poly5"', extra="")
    with DaskExecutor(time_limit_s=60.0, registry=TOY_REGISTRY, workers=1) as executor:
        executor._cluster.scale(0)  # as a nanny that closed instead of restarting
        deadline = time.monotonic() + 30
        while executor._client.nthreads() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not executor._client.nthreads()
        rows = [result.row for result in executor.run(expand(suite, 1, {"table4": 3.4853}))]
    assert [(row["run_id"], row["status"]) for row in rows] == [("table4__ruckig__s0", "ok"),
                                                                ("table4__poly5__s0", "ok")]
    assert _stop_outcome("timed out", replaced=True) == ("cancelled; its Dask worker could not be restarted "
                                                         "(timed out) and a new worker took its place")


def test_a_killed_dask_runner_leaves_no_process_and_prints_nothing(tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, 'name = "ruckig"', *(f'name = "toy-sleep"\nlabel = "s{n}"\nseconds = 1.5'
                                                                    for n in range(3))))
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--executor", "dask", "--workers", "2", "--quiet", "--no-report")
    wait_for_rows(out, 1, process)
    process.kill()  # the runner alone, as the OOM killer would
    _, stderr = process.communicate(timeout=60)
    assert group_is_gone(process, timeout=60)
    assert stderr == "", stderr  # no traceback, no "leaked semaphore" warning


def test_a_run_the_workers_cannot_unpickle_stops_the_sweep_and_is_not_stored(scheduler, tmp_path, monkeypatch):
    """A planner class the workers cannot import (as with another software environment there):
    the cluster's failure, not the method's, so no row."""
    module = types.ModuleType("trajbench_only_in_the_runner")
    ghost = type("Ghost", (TOY_REGISTRY["toy-fail"],), {"name": "ghost", "__module__": module.__name__})
    module.Ghost = ghost
    monkeypatch.setitem(sys.modules, module.__name__, module)
    registry = {**TOY_REGISTRY, "ghost": ghost}
    suite = parse_suite(with_methods(PAPER_SUITE, 'name = "ghost"'), "t.toml", registry)
    with pytest.raises(EnvironmentFailure, match=r"^the Dask cluster could not run table4__ghost__s0 \(.+\); the "
                                                r"sweep stopped: 0 of 1 runs done \(nothing new\) in .+ with --resume "
                                                r"once the cause is gone$"):
        run_sweep(suite, tmp_path, executor="dask", address=scheduler, quiet=True, registry=registry)
    assert _rows(tmp_path) == {}


def test_the_command_line_runs_on_an_existing_scheduler(scheduler, tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, 'name = "ruckig"', 'name = "poly5"'))
    out = tmp_path / "out"
    done = trajbench("run", suite, "--out", out, "--executor", "dask", "--address",
                     scheduler.removeprefix("tcp://"), "--no-report")
    assert done.returncode == 0, done.stderr
    assert "runs of suite 't' (0 already stored), the Dask scheduler at 127.0.0.1:" in done.stderr
    rows = _rows(out)
    assert sorted(rows) == ["table4__poly5__s0", "table4__ruckig__s0"]
    assert rows["table4__ruckig__s0"]["duration_s"] == pytest.approx(3.4853, abs=1e-4)
    metadata = json.loads((out / "metadata.json").read_text())
    assert metadata["executor"] == "dask" and metadata["address"] == scheduler.removeprefix("tcp://")


def test_ctrl_c_stops_a_dask_sweep_cleanly(tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, 'name = "ruckig"', 'name = "toy-sleep"\nseconds = 60.0'))
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--executor", "dask", "--workers", "2", "--no-report")
    wait_for_rows(out, 1, process)
    interrupt_group(process)  # the runner and its Dask workers
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted; 1 of 2 runs done (1 ok)" in stderr, stderr
    assert list(_rows(out)) == ["table4__ruckig__s0"]
    assert group_is_gone(process)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.parametrize("options, message", [
    ({"address": "no-port"}, "--address: expected HOST:PORT of a Dask scheduler"),
    ({"workers": 0}, "--workers 0 (runs in this process) is for --executor local"),
    ({"address": "127.0.0.1:8786", "workers": 2}, "--workers sizes the LocalCluster trajbench starts"),
])
def test_bad_dask_options_are_refused_before_anything_is_written(tmp_path, options, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        run_sweep(_suite('name = "ruckig"', extra=""), tmp_path / "out", executor="dask", quiet=True, **options)
    assert not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_is_one_line_and_leaves_no_file(tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, 'name = "ruckig"'))
    out = tmp_path / "out"
    address = f"127.0.0.1:{_free_port()}"
    done = trajbench("run", suite, "--out", out, "--executor", "dask", "--address", address,
                     prelude="import bench.sweep.dask_executor as d; d.CONNECT_TIMEOUT_S = 1.0")
    assert done.returncode == 3 and "Traceback" not in done.stderr and done.stderr.count("\n") == 1, done.stderr
    assert f"--address {address}: cannot reach a Dask scheduler there" in done.stderr  # the environment's failure
    assert not any(out.iterdir())
