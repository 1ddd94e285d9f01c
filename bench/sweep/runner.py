"""The sweep: every run of a suite (tasks x method configs x seeds) into a results folder.

``run_sweep`` locks the folder, computes each task's lower bound once, records the sweep's
metadata, hands the runs not yet stored to an executor in a fixed order, and for each
finished run writes its trajectory file and then its row (committed at once, so a killed
runner loses at most the runs in flight; ``resume=True`` skips what is stored). At the end it
exports ``results.jsonl``; rendering the report is the caller's (``bench.report``).

A folder that already holds a store is refused unless ``resume`` (continue it: same tasks
and method configs, possibly more seeds or methods) or ``overwrite`` (discard it). Nothing is
written into it before the executor is ready (a Dask scheduler that cannot be reached
leaves no file behind). Ctrl-C (or SIGTERM) stops the sweep cleanly: finished runs are kept and
exported.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import methods
import robots
from bench.errors import InputError
from bench.sweep.dask_executor import DaskExecutor, check_address, require_dask
from bench.sweep.executor import ExecutorError, InProcessExecutor, LocalExecutor
from bench.sweep.files import write_atomic
from bench.sweep.jobs import STATUSES, expand
from bench.sweep.lock import FolderLock
from bench.judge import lower_bound
from bench.sweep.metadata import METADATA_FILE, merge, sweep_metadata
from bench.sweep.progress import Progress
from bench.sweep.store import RESULTS_FILE, STORE_FILE, ResultStore
from bench.sweep.suite import Suite, check_seeds, check_size

#: default per-run time limit, s
DEFAULT_TIME_LIMIT_S = 300.0
#: executors ``run_sweep`` knows
EXECUTORS = ("local", "dask")
TRAJECTORY_DIR = "trajectories"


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
    """

    out_dir: Path
    total: int
    skipped: int
    counts: Counter = field(default_factory=Counter)
    interrupted: bool = False

    def describe(self) -> str:
        """One line for the terminal."""
        done = sum(self.counts.values())
        statuses = ", ".join(f"{self.counts[s]} {s}" for s in STATUSES if self.counts[s]) or "nothing new"
        text = f"{done} of {self.total - self.skipped} runs done ({statuses})"
        if self.skipped:
            text += f", {self.skipped} already stored"
        return text + f" in {self.out_dir}"


def run_sweep(suite: Suite, out_dir: Path, *, seeds: int | None = None, resume: bool = False,
              overwrite: bool = False, workers: int | None = None,
              time_limit_s: float = DEFAULT_TIME_LIMIT_S, executor: str = "local", address: str | None = None,
              quiet: bool = False, command: str = "", registry: Mapping[str, type] | None = None,
              stream=None) -> SweepSummary:
    """Run ``suite`` into ``out_dir``.

    Parameters
    ----------
    suite : a validated Suite (``--methods`` applied)
    out_dir : the results folder (created)
    seeds : seeds per stochastic method, >= 1; default the suite's
    resume : continue the store in ``out_dir``, skipping the runs it holds
    overwrite : discard any results in ``out_dir`` first
    workers : worker processes (of the local pool, or of the Dask LocalCluster), default one
        per core; 0 runs in this process (local executor only, no time limit); must be None
        with ``address``
    time_limit_s : s per run, > 0
    executor : one of :data:`EXECUTORS`
    address : ``HOST:PORT`` of a running Dask scheduler (``executor="dask"`` only); default a
        LocalCluster started for the sweep
    quiet : no progress on ``stream``
    command : the command line, for the metadata
    registry : method name -> planner class; default ``methods.REGISTRY`` as it is in this
        process, which the workers receive (the suite must have been validated against it)
    stream : where progress goes, default stderr

    Raises
    ------
    InputError
        for bad options (Dask missing included), an output folder that cannot be used, one
        locked by another runner, one holding results (without ``resume`` / ``overwrite``) or
        holding results of a different suite definition, a Dask scheduler that cannot be
        reached, a task whose lower bound cannot be computed; and when the executor cannot go on
        (the runs finished so far are stored).
        Nothing is written to ``out_dir`` before the executor is ready.
    """
    stream = stream if stream is not None else sys.stderr
    registry = dict(methods.REGISTRY if registry is None else registry)  # what the workers run
    seeds = suite.seeds if seeds is None else seeds
    _check_options(seeds, workers, time_limit_s, executor, address, resume, overwrite)
    check_size(suite, seeds)
    if workers is None and address is None:
        workers = default_workers()
    out_dir = Path(out_dir)
    bounds = _lower_bounds(suite)
    _prepare_folder(out_dir)
    with FolderLock(out_dir):
        previous, stored_keys = _previous_sweeps(suite, out_dir, resume, overwrite)
        jobs = expand(suite, seeds, bounds)
        todo = [job for job in jobs if job.key not in stored_keys]
        summary = SweepSummary(out_dir, len(jobs), len(jobs) - len(todo))
        metadata = sweep_metadata(suite, seeds, bounds, command, executor=executor, workers=workers,
                                  address=address, time_limit_s=time_limit_s)
        try:
            with terminate_as_interrupt(), _make_executor(executor, workers, time_limit_s, registry, address) as pool:
                if overwrite:
                    _discard_results(out_dir)
                _remove_temporaries(out_dir)
                with ResultStore(out_dir) as store:
                    sweep_id = store.add_sweep(metadata)
                    write_atomic(out_dir / METADATA_FILE, json.dumps(merge(previous, metadata), indent=2) + "\n")
                    (out_dir / TRAJECTORY_DIR).mkdir(exist_ok=True)
                    if not quiet and todo:
                        print(f"trajbench: {len(todo)} runs of suite {suite.name!r} ({summary.skipped} already "
                              f"stored), {_executor_text(pool, len(todo))}", file=stream)
                    progress = Progress(len(todo), stream, enabled=not quiet)
                    try:
                        _store_results(pool.run(todo), store, sweep_id, summary, progress)
                    finally:
                        progress.close()
                        store.export(out_dir)
        except KeyboardInterrupt:
            summary.interrupted = True
        except ExecutorError as error:
            raise InputError(f"the sweep stopped: {error}; {summary.describe()}; run the same command "
                             "with --resume to go on") from None
    return summary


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


def _previous_sweeps(suite: Suite, out_dir: Path, resume: bool, overwrite: bool) -> tuple[list, set]:
    """The metadata of the sweeps stored in ``out_dir`` and the keys of their runs (none when
    there is no store or it is to be overwritten), after checking that they may be continued."""
    if not (out_dir / STORE_FILE).exists() or overwrite:
        return [], set()
    if not resume:
        raise InputError(f"{out_dir} already holds results ({STORE_FILE}); pass --resume to continue "
                         "that sweep, --overwrite to discard it, or choose another --out")
    with ResultStore(out_dir) as store:
        previous, configs, keys = store.sweeps(), store.configs(), store.keys()
    _check_same_definition(suite, previous, configs, out_dir)
    return previous, keys


def _store_results(results, store: ResultStore, sweep_id: int, summary: SweepSummary, progress: Progress) -> None:
    """Write each finished run: its trajectory file, then its row (committed at once)."""
    for result in results:
        if result.npz is not None:
            write_atomic(summary.out_dir / result.row["trajectory"], result.npz)
        store.insert(result.row, sweep_id)
        summary.counts[result.row["status"]] += 1
        progress.update(result.row)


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
        raise InputError(f"--out {out_dir}: cannot create the folder: {error.strerror or error}") from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise InputError(f"--out {out_dir}: the folder is not writable")


def _discard_results(out_dir: Path) -> None:
    """Remove what a sweep writes, so ``overwrite`` starts afresh."""
    for name in (STORE_FILE, f"{STORE_FILE}-wal", f"{STORE_FILE}-shm", RESULTS_FILE, METADATA_FILE):
        (out_dir / name).unlink(missing_ok=True)
    shutil.rmtree(out_dir / TRAJECTORY_DIR, ignore_errors=True)


def _remove_temporaries(out_dir: Path) -> None:
    """Remove the temporary files of a writer that was killed mid-write (``write_atomic``'s
    ``.<name>.<pid>.tmp``); safe under the folder's lock, which no other writer holds."""
    for folder in (out_dir, out_dir / TRAJECTORY_DIR):
        for path in folder.glob(".*.tmp"):
            path.unlink(missing_ok=True)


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


def _make_executor(executor: str, workers: int | None, time_limit_s: float, registry, address: str | None):
    if executor == "dask":
        return DaskExecutor(time_limit_s, registry, workers=workers, address=address)
    if workers == 0:
        return InProcessExecutor(registry)
    return LocalExecutor(workers, time_limit_s, registry)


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

