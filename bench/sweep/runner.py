"""The sweep: every run of a suite (tasks x method configs x seeds) into a results folder.

``run_sweep`` locks the folder, computes each task's lower bound once, records the sweep's
metadata, hands the runs not yet stored to an executor in a fixed order, and for each
finished run writes its trajectory file and then its row (committed at once, so a killed
runner loses at most the runs in flight; ``resume=True`` skips what is stored). At the end it
exports ``results.jsonl``; rendering the report is the caller's (``bench.report``).

A folder that already holds results (any of ``bench.sweep.folder.RESULT_NAMES``) is refused
unless ``resume`` (continue it: same tasks and method configs, possibly more seeds or methods;
a folder with ``results.jsonl`` and ``metadata.json`` but no store is continued from them) or
``overwrite`` (discard trajbench's own files in it, once the new sweep has stored a run).
Nothing is written into it before the executor is ready (a Dask scheduler that cannot be reached
leaves no file behind). Ctrl-C (or SIGTERM) stops the sweep cleanly: finished runs are kept and
exported. A full disk, a file that cannot be written, workers that cannot start or a lost
cluster stop it with :class:`bench.errors.EnvironmentFailure`: the stored runs stay consistent
and ``resume`` finishes the sweep once the cause is gone.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from collections import Counter
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Mapping

import methods
import robots
from bench.errors import EnvironmentFailure, HarnessDefect, InputError, os_failure
from bench.judge import lower_bound
from bench.judge.bound import below_bound
from bench.sweep.dask_executor import DaskExecutor, check_address, require_dask
from bench.sweep.executor import JUDGE_TIME_LIMIT_S, ExecutorError, InProcessExecutor, LocalExecutor
from bench.sweep.files import write_atomic
from bench.sweep.folder import TRAJECTORY_DIR, Backup, check_export, held_results, own_files, recover, \
    remove_temporaries
from bench.sweep.jobs import STATUSES, expand
from bench.sweep.lock import FolderLock
from bench.sweep.metadata import merge, sweep_metadata
from bench.sweep.progress import Progress
from bench.sweep.results_file import METADATA_FILE, RESULTS_FILE, read_metadata, read_rows
from bench.sweep.store import STORE_FILE, ResultStore
from bench.sweep.suite import Suite, check_seeds, check_size

#: default per-run time limit of planning, s
DEFAULT_TIME_LIMIT_S = 300.0
#: executors ``run_sweep`` knows
EXECUTORS = ("local", "dask")


@dataclass
class SweepSummary:
    """What a sweep did.

    Attributes
    ----------
    out_dir : the results folder
    total : runs in the sweep
    skipped : runs already stored (resume), not run again
    counts : status -> runs finished in this invocation
    interrupted : the sweep was stopped before the end
    restored : ``overwrite`` put the previous results back (nothing new was stored)
    """

    out_dir: Path
    total: int
    skipped: int
    counts: Counter = field(default_factory=Counter)
    interrupted: bool = False
    restored: bool = False

    def describe(self) -> str:
        """One line for the terminal."""
        done = sum(self.counts.values())
        statuses = ", ".join(f"{self.counts[s]} {s}" for s in STATUSES if self.counts[s]) or "nothing new"
        text = f"{done} of {self.total - self.skipped} runs done ({statuses})"
        if self.skipped:
            text += f", {self.skipped} already stored"
        return text + f" in {self.out_dir}"


@dataclass
class _Existing:
    """What a results folder holds before a sweep, read (and checked) without writing.

    Attributes
    ----------
    previous : the metadata of the sweeps stored there, oldest first
    keys : (task, label, seed, config JSON) of its stored runs
    rebuild : rows of a results.jsonl to rebuild the missing store from, or None
    own : trajbench's files to move aside (``overwrite``)
    """

    previous: list = field(default_factory=list)
    keys: set = field(default_factory=set)
    rebuild: list | None = None
    own: list = field(default_factory=list)


def run_sweep(suite: Suite, out_dir: Path, *, seeds: int | None = None, resume: bool = False,
              overwrite: bool = False, workers: int | None = None,
              time_limit_s: float = DEFAULT_TIME_LIMIT_S, executor: str = "local", address: str | None = None,
              quiet: bool = False, command: str = "", registry: Mapping[str, type] | None = None,
              stream=None, judge_time_limit_s: float = JUDGE_TIME_LIMIT_S) -> SweepSummary:
    """Run ``suite`` into ``out_dir``.

    Parameters
    ----------
    suite : a validated Suite (``--methods`` applied)
    out_dir : the results folder (created)
    seeds : seeds per stochastic method, 1 .. ``MAX_SEEDS``; default the suite's
    resume : continue the results in ``out_dir``, skipping the runs they hold
    overwrite : discard trajbench's results in ``out_dir`` (and nothing else)
    workers : worker processes (of the local pool, or of the Dask LocalCluster), default one
        per core; 0 runs in this process (local executor only, no time limit); must be None
        with ``address``
    time_limit_s : s of planning per run, > 0 (past it the run is a ``timeout``)
    executor : one of :data:`EXECUTORS`
    address : ``HOST:PORT`` of a running Dask scheduler (``executor="dask"`` only); default a
        LocalCluster started for the sweep
    quiet : no progress on ``stream``
    command : the command line, for the metadata
    registry : method name -> planner class; default ``methods.REGISTRY`` as it is in this
        process, which the workers receive (the suite must have been validated against it)
    stream : where progress goes, default stderr
    judge_time_limit_s : s to judge a run and encode its trajectory file once it is planned, > 0
        (past it the run is ``unjudged``); like ``time_limit_s``, not applied with ``workers=0``

    Raises
    ------
    InputError
        for bad options (Dask missing included), an output folder that cannot be used, one
        locked by another runner, one holding results (without ``resume`` / ``overwrite``) or
        holding results of a different suite definition, a store that is not trajbench's, a
        task whose lower bound cannot be computed. Nothing is written to ``out_dir`` before the
        executor is ready.
    EnvironmentFailure
        when the environment fails during the sweep (a full disk, a file that cannot be
        written, workers that cannot start, a lost cluster); the runs stored so far are kept.
    HarnessDefect
        when a run is judged feasible below its certified bound (never stored).
    """
    stream = stream if stream is not None else sys.stderr
    registry = dict(methods.REGISTRY if registry is None else registry)  # what the workers run
    seeds = suite.seeds if seeds is None else seeds
    _check_options(seeds, workers, time_limit_s, executor, address, resume, overwrite)
    if not (isinstance(judge_time_limit_s, (int, float)) and 0 < judge_time_limit_s < float("inf")):
        raise InputError(f"--judge-time-limit: expected a positive number of seconds, got {judge_time_limit_s!r}")
    check_size(suite, seeds)
    if workers is None and address is None:
        workers = default_workers()
    out_dir = Path(out_dir)
    bounds = _lower_bounds(suite)
    _prepare_folder(out_dir)
    with FolderLock(out_dir):
        _guarded(recover, out_dir)
        existing = _existing_results(suite, out_dir, resume, overwrite)
        jobs = expand(suite, seeds, bounds)
        todo = [job for job in jobs if job.key not in existing.keys]
        summary = SweepSummary(out_dir, len(jobs), len(jobs) - len(todo))
        metadata = sweep_metadata(suite, seeds, bounds, command, executor=executor, workers=workers,
                                  address=address, time_limit_s=time_limit_s, judge_time_limit_s=judge_time_limit_s)
        started = False
        try:
            with terminate_as_interrupt(), _make_executor(executor, workers, (time_limit_s, judge_time_limit_s),
                                                           registry, address) as pool:
                started = True
                backup = _guarded(Backup.move_aside, out_dir, existing.own) if overwrite and existing.own else None
                try:
                    _guarded(_sweep, pool, todo, existing, metadata, summary, backup, quiet, stream)
                except BaseException:
                    if backup is not None and not backup.done:
                        _guarded(backup.restore)
                        summary.restored = True
                    raise
        except KeyboardInterrupt:
            summary.interrupted = True
        except (ExecutorError, EnvironmentFailure) as error:
            if not started:  # the executor could not start: nothing was written
                raise EnvironmentFailure(str(error)) from None
            raise EnvironmentFailure(_stopped(str(error), summary)) from None
    return summary


def _sweep(pool, todo: list, existing: _Existing, metadata: dict, summary: SweepSummary, backup: Backup | None,
           quiet: bool, stream) -> None:
    """Open (or create, or rebuild) the store, record the sweep, and store each run as it finishes."""
    out_dir = summary.out_dir
    remove_temporaries(out_dir)
    if existing.rebuild is not None:
        _rebuild_store(out_dir, existing.rebuild, existing.previous[0])
    store = ResultStore.open(out_dir, writable=True) if (out_dir / STORE_FILE).exists() else ResultStore.create(out_dir)
    with store:
        sweep_id = store.add_sweep(metadata)
        _write(out_dir / METADATA_FILE, json.dumps(merge(existing.previous, metadata), indent=2) + "\n")
        (out_dir / TRAJECTORY_DIR).mkdir(exist_ok=True)
        if not quiet and todo:
            print(f"trajbench: {len(todo)} runs of suite {metadata['suite']!r} ({summary.skipped} already "
                  f"stored), {_executor_text(pool, len(todo))}", file=stream)
        progress = Progress(len(todo), stream, enabled=not quiet)
        try:
            _store_results(pool.run(todo), store, sweep_id, summary, progress, backup)
        except BaseException:
            progress.close()
            with suppress(Exception):  # the first error is the one to report; the store stays the truth
                store.export(out_dir)
            raise
        progress.close()
        store.export(out_dir)


def _store_results(results, store: ResultStore, sweep_id: int, summary: SweepSummary, progress: Progress,
                   backup: Backup | None) -> None:
    """Write each finished run: its trajectory file, then its row (committed at once). The first
    stored row makes an ``overwrite`` final (the previous results are deleted)."""
    for result in results:
        row = result.row
        if row["feasible"] and row["lower_bound_s"] is not None and below_bound(row["duration_s"], row["lower_bound_s"]):
            raise HarnessDefect(f"run {row['run_id']!r} is judged feasible in {row['duration_s']:.6g} s, below its "
                                f"certified lower bound {row['lower_bound_s']:.6g} s (gap {row['gap']:.2%}): a defect "
                                "of trajbench's judge or bound, not a result; it was not stored. Please report it")
        if result.npz is not None:
            _write(summary.out_dir / row["trajectory"], result.npz)
        store.insert(row, sweep_id)
        if backup is not None:
            backup.discard()
        summary.counts[row["status"]] += 1
        progress.update(row)


def _write(path: Path, data: bytes | str) -> None:
    """``write_atomic(path, data)``; a failure (a full disk ...) is one line naming ``path``."""
    try:
        write_atomic(path, data)
    except OSError as error:
        raise os_failure(error, f"cannot write {path}") from None


def _stopped(reason: str, summary: SweepSummary) -> str:
    if summary.restored:
        return (f"{reason}; the sweep stopped before storing a run, and the previous results in {summary.out_dir} "
                "are back in place; run the same command again once the cause is gone")
    return (f"{reason}; the sweep stopped: {summary.describe()}; run the same command with --resume once the "
            "cause is gone")


def _guarded(action, *args):
    """``action(*args)``, an OSError (a full disk, a missing permission ...) becoming the
    one-line error it calls for."""
    try:
        return action(*args)
    except OSError as error:
        target = f"{error.filename}" if error.filename else "the results folder"
        raise os_failure(error, f"cannot write {target}") from None


def _rebuild_store(out_dir: Path, rows: list[dict], metadata: dict) -> None:
    """Create the store of ``out_dir`` from the rows of its results.jsonl (all or nothing)."""
    store = ResultStore.create(out_dir)
    try:
        with store:
            sweep_id = store.add_sweep({**metadata, "rebuilt_from": RESULTS_FILE})
            store.insert_all(rows, sweep_id, datetime.now(timezone.utc).isoformat(timespec="milliseconds"))
    except BaseException:
        for name in (STORE_FILE, f"{STORE_FILE}-wal", f"{STORE_FILE}-shm"):
            (out_dir / name).unlink(missing_ok=True)
        raise


def _lower_bounds(suite: Suite) -> dict[str, float]:
    """Task name -> its certified lower bound, s; InputError naming the task when there is none."""
    models = {reference: robots.load(reference) for reference in suite.robots}
    bounds = {}
    for task in suite.tasks:
        try:
            bounds[task.name] = lower_bound(task.problem(models[task.robot]))
        except ValueError as error:
            raise InputError(f"task {task.name!r}: cannot compute the lower bound: {error}") from None
    return bounds


def _existing_results(suite: Suite, out_dir: Path, resume: bool, overwrite: bool) -> _Existing:
    """What ``out_dir`` holds, read without writing, after checking that this sweep may go on
    with it (see the module docstring)."""
    held = held_results(out_dir)
    if not held:
        return _Existing()
    if not (resume or overwrite):
        raise InputError(f"{out_dir} already holds results ({', '.join(held)}); pass --resume to continue that "
                         "sweep, --overwrite to discard it (only trajbench's own files), or choose another --out")
    has_store = (out_dir / STORE_FILE).exists()
    if overwrite:
        if has_store:
            ResultStore.open(out_dir).close()  # a database that is not trajbench's is never touched
        return _Existing(own=own_files(out_dir))
    existing = _Existing()
    if has_store:
        with ResultStore.open(out_dir) as store:
            existing.previous, configs, existing.keys, rows = store.sweeps(), store.configs(), store.keys(), store.rows()
        check_export(out_dir, rows)
    elif (out_dir / RESULTS_FILE).exists():
        metadata = read_metadata(out_dir)
        if metadata is None:
            raise InputError(f"{out_dir} holds {RESULTS_FILE} but neither {STORE_FILE} nor {METADATA_FILE}: "
                             "without them trajbench cannot tell which suite the runs belong to; --overwrite to "
                             "start again, or choose another --out")
        existing.rebuild = read_rows(out_dir)
        existing.previous = [metadata]
        existing.keys = {_key(row) for row in existing.rebuild}
        configs = {row["method"]: _config_json(row) for row in existing.rebuild}
    else:
        metadata = read_metadata(out_dir)
        existing.previous, configs = [metadata] if metadata else [], {}
    _check_same_definition(suite, existing.previous, configs, out_dir)
    return existing


def _config_json(row: dict) -> str:
    return json.dumps(row.get("config"), sort_keys=True, separators=(",", ":"))


def _key(row: dict) -> tuple:
    return row["task"], row["method"], row["seed"], _config_json(row)


def default_workers() -> int:
    """One worker per core available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _check_options(seeds, workers, time_limit_s, executor, address, resume, overwrite) -> None:
    check_seeds(seeds)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise InputError(f"--workers: expected an integer >= 0, got {workers!r}")
    if not (isinstance(time_limit_s, (int, float)) and time_limit_s > 0 and time_limit_s != float("inf")):
        raise InputError(f"--time-limit: expected a positive number of seconds, got {time_limit_s!r}")
    if executor not in EXECUTORS:
        raise InputError(f"--executor: unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if resume and overwrite:
        raise InputError("--resume and --overwrite contradict each other: pick one")
    if executor != "dask":
        if address is not None:
            raise InputError("--address is the Dask scheduler of --executor dask; add --executor dask")
        return
    require_dask()
    if address is not None:
        check_address(address)
        if workers is not None:
            raise InputError("--workers sizes the LocalCluster trajbench starts; with --address the "
                             "scheduler's own workers run (start more there instead)")
    elif workers == 0:
        raise InputError("--workers 0 (runs in this process) is for --executor local; a Dask "
                         "LocalCluster needs >= 1 worker")


def _prepare_folder(out_dir: Path) -> None:
    """Create ``out_dir`` and check that it is a writable folder."""
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise os_failure(error, f"--out {out_dir}: cannot create the folder") from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise EnvironmentFailure(f"--out {out_dir}: the folder is not writable (permission denied)")


def _check_same_definition(suite: Suite, previous: list[dict], stored_configs: dict[str, str],
                           out_dir: Path) -> None:
    """Refuse to mix runs of different task definitions or method configs under one name (the
    run ids would collide)."""
    hint = "choose another --out, or --overwrite to discard the stored runs"
    current_tasks = {task.name: task.to_dict() for task in suite.tasks}
    for sweep in previous:
        if (sweep.get("suite"), sweep.get("robot")) != (suite.name, suite.robot):
            raise InputError(f"{out_dir} holds runs of suite {sweep.get('suite')!r} on robot "
                             f"{sweep.get('robot')!r}, not of suite {suite.name!r} on {suite.robot!r}; {hint}")
        for task in sweep.get("tasks", []):
            task = {"robot": sweep.get("robot"), **task}  # a sweep from before per-task robots
            if task["name"] in current_tasks and current_tasks[task["name"]] != task:
                raise InputError(f"{out_dir} holds runs of task {task['name']!r} with another definition "
                                 f"(start, goal or limits differ from the suite's); {hint}")
    for method in suite.methods:
        stored = stored_configs.get(method.label)
        if stored is not None and stored != method.config_json:
            raise InputError(f"{out_dir} holds runs of method {method.label!r} with config {stored}, the "
                             f"suite now gives {method.config_json}; {hint}")


def _make_executor(executor: str, workers: int | None, limits: tuple[float, float], registry, address: str | None):
    """The executor; ``limits`` are the planning and the judging time limits, s."""
    time_limit_s, judge_time_limit_s = limits
    if executor == "dask":
        return DaskExecutor(time_limit_s, registry, workers=workers, address=address,
                            judge_time_limit_s=judge_time_limit_s)
    if workers == 0:
        return InProcessExecutor(registry)
    return LocalExecutor(workers, time_limit_s, registry, judge_time_limit_s=judge_time_limit_s)


def _executor_text(pool, runs: int) -> str:
    if isinstance(pool, DaskExecutor):
        return pool.describe()
    if isinstance(pool, InProcessExecutor):
        return "in this process (no time limit)"
    count = min(pool.workers, runs)
    return f"{count} worker process{'es' if count > 1 else ''}"


@contextmanager
def terminate_as_interrupt():
    """Within the block, SIGTERM raises KeyboardInterrupt, as Ctrl-C does, so that the same
    clean-up runs (a sweep keeps its finished runs)."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave SIGTERM alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)

