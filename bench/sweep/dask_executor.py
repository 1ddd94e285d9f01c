"""``--executor dask``: the runs of a sweep on a Dask cluster (the optional extra
``pip install "trajbench[dask]"``, i.e. ``dask[distributed]``).

Without an address a ``distributed.LocalCluster`` of ``workers`` one-thread processes is
started on 127.0.0.1 for the run; with ``address`` (``HOST:PORT``) the runs go to that
cluster, whose workers run ``--nthreads 1 --preload bench.sweep.worker``. Like
:class:`bench.sweep.executor.LocalExecutor` it yields each run as it finishes; at most one run
per worker thread is out at a time, so a lost worker costs only its run in flight. A run past
the time limit of planning becomes a ``timeout`` (past the judging limit, once a worker has
reported it planned, ``unjudged``) and its worker is restarted by its nanny. Failures of the
cluster (a lost scheduler, workers that cannot unpickle a run) stop the sweep with
:class:`ClusterError`, never a method's row; the stored runs are kept for ``--resume``.

How retries, time limits and restarts behave in detail: ``docs/harness.md#executors``.
"""

from __future__ import annotations

import importlib
import logging
import pickle
import queue
import re
import signal
import sys
import time
import uuid
from collections import deque
from contextlib import suppress
from typing import Iterator, Mapping, Sequence

from bench.errors import EnvironmentFailure, InputError
from bench.sweep.executor import JUDGE_TIME_LIMIT_S, ExecutorError, unjudged_message
from bench.sweep.jobs import RunJob, RunResult
from bench.sweep.worker import describe, execute

#: how to install the extra, for messages
INSTALL_HINT = "pip install \"trajbench[dask]\" (or pip install \"dask[distributed]\")"
#: s to wait for the scheduler at --address to answer
CONNECT_TIMEOUT_S = 10.0
#: s a worker restart (after a timeout) may take
RESTART_TIMEOUT_S = 60.0
#: the module each worker imports (the planners and the judge)
PLANNERS = "bench.sweep.worker"
#: s between looks for newly free worker threads (a worker that joined or came back)
POLL_S = 0.5
#: s to wait for a cluster without workers to get one, before giving up
NO_WORKERS_TIMEOUT_S = 120.0
#: the Dask event topic on which a worker reports that a run is planned (its judging limit starts)
PLANNED_TOPIC = "trajbench-planned"

_ADDRESS = re.compile(r"(?:[a-z]+://)?(?:\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(\d{1,5})")


def require_dask():
    """The ``distributed`` module.

    Raises
    ------
    InputError
        when Dask is not installed, saying how to install it.
    """
    try:
        return importlib.import_module("distributed")
    except ImportError as error:
        raise InputError(f"--executor dask needs Dask, which is not installed ({error}): "
                         f"{INSTALL_HINT}") from None


def check_address(address: str) -> str:
    """``address`` if it looks like ``HOST:PORT`` (optionally ``scheme://HOST:PORT``).

    Raises
    ------
    InputError
        otherwise.
    """
    found = _ADDRESS.fullmatch(address) if isinstance(address, str) else None
    if found is None or not 0 < int(found.group(1)) < 65536:
        raise InputError(f"--address: expected HOST:PORT of a Dask scheduler (e.g. 127.0.0.1:8786), "
                         f"got {address!r}")
    return address


class DaskExecutor:
    """Runs jobs on a Dask cluster; see the module docstring.

    Parameters
    ----------
    time_limit_s : float > 0, s of planning per run, counted from when it is handed to the cluster
    registry : method name -> planner class, sent with each run (classes are pickled by
        reference: they must be importable on the workers); default: the workers'
        ``methods.REGISTRY``
    workers : int >= 1, worker processes of the LocalCluster started when ``address`` is None
    address : ``HOST:PORT`` of a running scheduler, or None
    judge_time_limit_s : float > 0, s to judge a run once its worker reports it planned

    Raises
    ------
    InputError
        on entry, when Dask is missing.
    EnvironmentFailure
        on entry, when the scheduler cannot be reached or the workers cannot import trajbench.
    """

    def __init__(self, time_limit_s: float, registry: Mapping[str, type] | None = None, *,
                 workers: int | None = None, address: str | None = None,
                 judge_time_limit_s: float = JUDGE_TIME_LIMIT_S):
        if address is None and (workers is None or workers < 1):
            raise ValueError(f"a LocalCluster needs workers >= 1, got {workers}")
        if not time_limit_s > 0 or not judge_time_limit_s > 0:
            raise ValueError(f"the time limits must be > 0 s, got {time_limit_s} and {judge_time_limit_s}")
        self.time_limit_s = float(time_limit_s)
        self.judge_time_limit_s = float(judge_time_limit_s)
        self._planned: queue.SimpleQueue = queue.SimpleQueue()  # (time, {key, planning_time_s}) events
        self.workers = workers
        self.address = None if address is None else check_address(address)
        self._registry = dict(registry) if registry is not None else None
        self._client = None
        self._cluster = None
        self._log_levels: dict = {}

    def __enter__(self) -> "DaskExecutor":
        distributed = require_dask()
        # Dask's own error logs (e.g. tracebacks when the scheduler is lost) give way to one line
        self._log_levels = {handler: handler.level for handler in logging.getLogger("distributed").handlers}
        for handler in self._log_levels:
            handler.setLevel(logging.CRITICAL)
        try:
            if self.address is None:
                self._cluster = _local_cluster(distributed, self.workers)
                self._client = distributed.Client(self._cluster, set_as_default=False)
            else:
                self._client = _connect(distributed, self.address)
            _check_workers(self._client, self.address)
            self._client.subscribe_topic(PLANNED_TOPIC, self._planned.put)
        except BaseException:
            self._close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._close()

    def describe(self) -> str:
        """Where the runs go, for the progress line."""
        if self.address is None:
            return f"a Dask LocalCluster of {self.workers} worker process{'es' if self.workers > 1 else ''}"
        return f"the Dask scheduler at {self.address} ({self._threads()} worker threads now)"

    def run(self, jobs: Sequence[RunJob]) -> Iterator:
        pending = deque(jobs)
        in_flight: dict = {}  # future -> _Flight
        done: queue.SimpleQueue = queue.SimpleQueue()  # futures, as they finish
        try:
            while pending or in_flight:
                self._hand_out(pending, in_flight, done)
                future = _next_done(done, in_flight)
                self._note_planned(in_flight)
                if future is not None:
                    flight = in_flight.pop(future)
                    result = _finished(future, flight.job, flight.elapsed())
                    future.release()
                    self._hand_out(pending, in_flight, done)  # the next run computes while this one is stored
                    yield result
                now = time.monotonic()
                overdue = [(future, flight) for future, flight in in_flight.items() if now >= flight.deadline]
                for future, _ in overdue:
                    del in_flight[future]
                yield from self._stop(overdue)
        except OSError as error:  # the connection to the scheduler is lost
            raise ClusterError(f"lost the Dask scheduler ({describe(error)})") from None
        except BaseException:
            with suppress(Exception):
                self._client.cancel(list(in_flight))
            raise

    def _hand_out(self, pending: deque, in_flight: dict, done: queue.SimpleQueue) -> None:
        """Submit pending runs while worker threads are free (waiting for a worker if the
        cluster has none and nothing runs)."""
        if not pending:
            return
        threads = self._threads()
        while threads == 0 and not in_flight:
            self._replace_lost_workers()
            try:
                self._client.wait_for_workers(1, timeout=NO_WORKERS_TIMEOUT_S)
            except TimeoutError:
                raise ClusterError(f"the Dask cluster has had no worker for {NO_WORKERS_TIMEOUT_S:g} s") from None
            threads = self._threads()
        while pending and len(in_flight) < threads:
            job = pending.popleft()
            future = self._client.submit(_execute_pickled, pickle.dumps((job, self._registry)), pure=False,
                                         key=f"trajbench-{job.run_id}-{uuid.uuid4().hex}")
            future.add_done_callback(done.put)
            in_flight[future] = _Flight(job, time.monotonic() + self.time_limit_s)

    def _note_planned(self, in_flight: dict) -> None:
        """Start the judging limit of the runs whose workers reported them planned."""
        by_key = {future.key: flight for future, flight in in_flight.items()}
        while True:
            try:
                _, message = self._planned.get_nowait()
            except queue.Empty:
                return
            flight = by_key.get(message.get("key")) if isinstance(message, dict) else None
            if flight is not None:
                flight.planned(message["planning_time_s"], self.judge_time_limit_s)

    def _stop(self, overdue: list) -> Iterator:
        """A ``timeout`` (or ``unjudged``) row for each (future, flight) past its limit; cancel
        them and restart the workers running them (together: each restart takes a few seconds)."""
        if not overdue:
            return
        processing = self._client.processing()
        holders = {future: next((w for w, keys in processing.items() if future.key in keys), None)
                   for future, _ in overdue}
        self._client.cancel([future for future, _ in overdue], force=True)
        workers = sorted({worker for worker in holders.values() if worker is not None})
        states = {}
        if workers:
            try:
                states = self._client.restart_workers(workers, timeout=RESTART_TIMEOUT_S, raise_for_error=False)
            except Exception as error:  # the rows stand; say what happened
                states = dict.fromkeys(workers, describe(error))
            self._replace_lost_workers()
        for future, flight in overdue:
            outcome = _stop_outcome(states.get(holders[future]) if holders[future] else None,
                                    replaced=self._cluster is not None)
            if flight.planning_time_s is None:
                yield RunResult(flight.job.row("timeout", flight.elapsed(), message=(
                    f"no result within the time limit of {self.time_limit_s:g} s; the run was {outcome}")))
            else:
                yield RunResult(flight.job.row("unjudged", flight.planning_time_s, message=unjudged_message(
                    flight.planning_time_s, self.judge_time_limit_s, f"the run was {outcome}")))

    def _replace_lost_workers(self) -> None:
        """On trajbench's own LocalCluster, start a worker in place of each one a restart lost
        (a nanny restarting a worker it restarted before can close for good, dask/distributed
        issue 7312; the cluster then drops it from its spec). A cluster at ``address`` is the
        deployment's to heal."""
        if self._cluster is not None:
            self._cluster.scale(self.workers)

    def _threads(self) -> int:
        return sum(self._client.nthreads().values())

    def _close(self) -> None:
        for resource in (self._client, self._cluster):
            if resource is not None:
                with suppress(Exception):
                    resource.close()
        self._client = self._cluster = None
        for handler, level in self._log_levels.items():
            handler.setLevel(level)
        self._log_levels = {}


def _stop_outcome(state: str | None, replaced: bool = False) -> str:
    """What became of a cancelled run, from ``Client.restart_workers``' state of its worker
    (None: it had not started); ``replaced``: a worker that could not be restarted was replaced
    by a new one (trajbench's own LocalCluster)."""
    if state is None:
        return "cancelled before it started"
    lost = "a new worker took its place" if replaced else "may still be computing it"
    return {"OK": "cancelled and its Dask worker restarted",
            "removed": "cancelled and its Dask worker (without a nanny) closed"}.get(
        state, f"cancelled; its Dask worker could not be restarted ({state}) and {lost}")


class _Flight:
    """A run handed to the cluster: its job, when, its deadline, and its planning time once its
    worker reported it planned."""

    def __init__(self, job: RunJob, deadline: float):
        self.job = job
        self.submitted = time.monotonic()
        self.deadline = deadline
        self.planning_time_s: float | None = None

    def planned(self, planning_time_s: float, judge_time_limit_s: float) -> None:
        self.planning_time_s = planning_time_s
        self.deadline = time.monotonic() + judge_time_limit_s

    def elapsed(self) -> float:
        return time.monotonic() - self.submitted


def _next_done(done: queue.SimpleQueue, in_flight: dict):
    """The next future of ``in_flight`` to finish, or None once the earliest deadline (or
    :data:`POLL_S`: workers may have joined, runs may have been planned) passes. Futures that
    finish after they were given up (cancelled) are skipped."""
    while in_flight:
        timeout = max(min(flight.deadline for flight in in_flight.values()) - time.monotonic(), 0.0)
        try:
            future = done.get(timeout=min(timeout, POLL_S))
        except queue.Empty:
            return None
        if future in in_flight:
            return future
    return None


class ClusterError(ExecutorError):
    """The Dask cluster cannot run the sweep (not a method's fault)."""


def _execute_pickled(payload: bytes) -> RunResult:
    """What a Dask worker runs: :func:`bench.sweep.worker.execute` of the pickled (job, registry)."""
    job, registry = pickle.loads(payload)
    return execute(job, registry, on_planned=_report_planned, interruptible=False)


def _report_planned(planning_time_s: float) -> None:
    """Tell the runner (an event on :data:`PLANNED_TOPIC`) that this worker's run is planned."""
    from distributed import get_worker

    worker = get_worker()
    worker.log_event(PLANNED_TOPIC, {"key": worker.get_current_task(), "planning_time_s": planning_time_s})


def _finished(future, job: RunJob, elapsed_s: float) -> RunResult:
    """The RunResult of a finished future; a ``failed`` row when its worker process died
    (``elapsed_s`` since it was handed out).

    Raises
    ------
    ClusterError
        for any other outcome: :func:`bench.sweep.worker.execute` turns whatever a method does into
        a row, so an error here is the cluster's (e.g. a worker that cannot unpickle the run: a
        different software environment), not the method's, and must not be stored as its
        result.
    """
    if future.status == "finished":
        return future.result()
    error = future.exception() if future.status == "error" else None
    if type(error).__name__ == "KilledWorker":
        return RunResult(job.row("failed", elapsed_s, message=(
            "the Dask worker process died while running it (KilledWorker): the method crashed the "
            "interpreter, or the worker was lost")))
    what = describe(error) if error is not None else f"{future.status}: was the scheduler restarted or lost?"
    raise ClusterError(f"the Dask cluster could not run {job.run_id} ({what})")


def _local_cluster(distributed, workers: int):
    import dask

    _quiet_resource_tracker()
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        host="127.0.0.1", dashboard_address=None, preload=[__name__],
                                        scheduler_kwargs={"dashboard_address": ":0"},  # its health routes: any free port
                                        silence_logs=logging.CRITICAL)


def _quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (a helper process of the runner) with its
    "leaked semaphore" warning filtered: when the runner is killed, the tracker cleans up the
    LocalCluster's semaphores, and the user, who killed it, needs no warning about that. (The
    tracker takes its warning filters from ``sys.warnoptions`` when it starts.)"""
    from multiprocessing import resource_tracker

    if _TRACKER_WARNING not in sys.warnoptions:
        sys.warnoptions.append(_TRACKER_WARNING)
    resource_tracker.ensure_running()


#: the warning filter of :func:`_quiet_resource_tracker`
_TRACKER_WARNING = "ignore:resource_tracker:UserWarning"


def _connect(distributed, address: str):
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError) as error:
        raise EnvironmentFailure(f"--address {address}: cannot reach a Dask scheduler there "
                                 f"({' '.join(str(error).split()) or type(error).__name__})") from None


def _check_workers(client, address: str | None) -> None:
    """Every current worker imports the planners (at once, before the sweep starts)."""
    try:
        client.run(_import_planners)
    except Exception as error:
        where = f"at {address}" if address else "of the LocalCluster"
        raise EnvironmentFailure(f"the Dask workers {where} cannot import trajbench's planners "
                                 f"({describe(error)}); install trajbench on them") from None


def _import_planners() -> None:
    """Run on each worker by :func:`_check_workers`."""
    importlib.import_module(PLANNERS)


def dask_setup(worker) -> None:
    """Dask's preload hook, for the workers of trajbench's own LocalCluster (not meant for the
    workers of another cluster): Ctrl-C in the terminal reaches every process of the group,
    and is the runner's to handle; then import the planners."""
    with suppress(ValueError):  # not the main thread of the worker process
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    importlib.import_module(PLANNERS)


__all__ = ["CONNECT_TIMEOUT_S", "ClusterError", "DaskExecutor", "INSTALL_HINT", "check_address", "require_dask"]
