"""Executors: where the runs of a sweep execute.

An executor has one method, ``run(jobs) -> iterator of RunResult``, yielding each run as it
finishes (in completion order), and is a context manager that releases its resources. The
caller (the runner) is the only one that writes results. Every executor runs
:func:`bench.sweep.worker.execute`, so a run's row does not depend on the executor or the number of
workers (only the fields of :data:`bench.sweep.jobs.UNREPRODUCIBLE` vary). An executor that cannot
go on (not a method's fault) raises :class:`ExecutorError`.

- :class:`InProcessExecutor` runs in the calling process, one run after the other, without a
  time limit (``--workers 0``: for debugging and tests).
- :class:`LocalExecutor` keeps a pool of long-lived worker processes (each imports the
  planners once), sends each a run at a time (its next one as soon as it hands a result
  back, so it computes while the runner stores), kills and replaces a worker past the time
  limit of planning (the run becomes a ``timeout`` row) or of judging (``unjudged``), or one
  that died (a ``failed`` row), and goes on.
- :class:`bench.sweep.dask_executor.DaskExecutor` (``--executor dask``) does the same on a Dask
  cluster.

The time limit bounds ``plan`` alone: a worker reports when planning is done, and from then
the judging limit (:data:`JUDGE_TIME_LIMIT_S` by default, generous) bounds judging the
trajectory and encoding its file.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import pickle
import signal
import threading
import time
from collections import deque
from typing import Iterator, Mapping, Sequence

from bench.sweep.jobs import RunJob, RunResult

#: how a LocalExecutor starts its workers. "forkserver" forks them from a clean server
#: process that has imported the planners once (fast to replace a killed worker); unlike
#: "fork" the parent's threads and native library state (Drake, CasADi) are never copied.
START_METHOD = "forkserver"
#: modules the fork server imports before forking workers
PRELOAD = ["bench.sweep.worker"]
#: s a worker gets to finish after it is asked to stop, before it is killed
_STOP_GRACE_S = 5.0
#: default s to judge a run and encode its trajectory file once it is planned (the judge takes
#: trajectories up to an hour long: a few million samples)
JUDGE_TIME_LIMIT_S = 600.0


class InProcessExecutor:
    """Runs every job in this process, in order; no time limit.

    Parameters
    ----------
    registry : method name -> planner class; default ``methods.REGISTRY``
    """

    def __init__(self, registry: Mapping[str, type] | None = None):
        self._registry = registry

    def run(self, jobs: Sequence[RunJob]) -> Iterator:
        from bench.sweep.worker import execute

        for job in jobs:
            yield execute(job, self._registry)

    def __enter__(self) -> "InProcessExecutor":
        return self

    def __exit__(self, *exc) -> None:
        pass


class ExecutorError(RuntimeError):
    """An executor cannot go on (not a method's fault); the runs stored so far are kept."""


class WorkerStartError(ExecutorError):
    """A worker process could not start (it could not import the planners)."""


class LocalExecutor:
    """A pool of worker processes on this machine.

    Parameters
    ----------
    workers : int >= 1, processes (at most one per job is started)
    time_limit_s : float > 0, s of planning per run, counted from when the run is handed to a worker
    registry : method name -> planner class, sent to each worker (classes are pickled by
        reference: they must be importable there); default: each worker uses
        ``methods.REGISTRY``
    start_method : multiprocessing start method ("forkserver" or "spawn")
    judge_time_limit_s : float > 0, s to judge a run once it is planned
    """

    def __init__(self, workers: int, time_limit_s: float, registry: Mapping[str, type] | None = None,
                 start_method: str = START_METHOD, judge_time_limit_s: float = JUDGE_TIME_LIMIT_S):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if not time_limit_s > 0 or not judge_time_limit_s > 0:
            raise ValueError(f"the time limits must be > 0 s, got {time_limit_s} and {judge_time_limit_s}")
        self.workers = workers
        self.time_limit_s = float(time_limit_s)
        self.judge_time_limit_s = float(judge_time_limit_s)
        self._registry = dict(registry) if registry is not None else None
        self._context = multiprocessing.get_context(start_method)
        if start_method == "forkserver":
            self._context.set_forkserver_preload(PRELOAD)
        self._pool: list[_Worker] = []

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self._stop_all(graceful=exc_type is None)

    def run(self, jobs: Sequence[RunJob]) -> Iterator:
        pending = deque(jobs)
        try:
            while len(self._pool) < min(self.workers, len(pending)):
                self._pool.append(self._start_worker())
            while pending or any(worker.job for worker in self._pool):
                for worker in self._pool:
                    if worker.ready and worker.job is None and pending:
                        worker.assign(pending.popleft())
                yield from self._collect(pending)
        except BaseException:
            self._stop_all(graceful=False)
            raise
        self._stop_all(graceful=True)

    def _collect(self, pending: deque) -> Iterator:
        """Wait for the next event (a message, a death, a deadline) and handle it."""
        busy = [worker for worker in self._pool if worker.job]
        deadline = min((worker.deadline for worker in busy), default=None)
        timeout = None if deadline is None else max(deadline - time.monotonic(), 0.0)
        handles = [worker.conn for worker in self._pool] + [worker.process.sentinel for worker in self._pool]
        multiprocessing.connection.wait(handles, timeout)
        for worker in list(self._pool):
            message = worker.receive()
            if message is not None:
                kind, payload = message
                if kind == "ready":
                    worker.ready = True
                elif kind == "error":
                    raise WorkerStartError(f"a worker process could not start: {payload}")
                elif kind == "planned":
                    worker.planned(payload, self.judge_time_limit_s)
                else:
                    worker.job = None
                    if pending:  # its next run first, so that it computes while the result is stored
                        worker.assign(pending.popleft())
                    yield payload
            elif not worker.process.is_alive():
                if not worker.ready:
                    raise WorkerStartError(f"a worker process exited while starting ({_exit_text(worker.process)})")
                job, planning_time_s = worker.job, worker.planning_time_s
                elapsed = worker.elapsed() if planning_time_s is None else planning_time_s
                self._replace(worker, pending)
                if job:
                    when = "while running it" if planning_time_s is None else "while its trajectory was judged"
                    yield _unfinished(job, "failed", elapsed, f"the worker process died {when} "
                                                              f"({_exit_text(worker.process)}): {_death(worker.process)}")
            elif worker.job and time.monotonic() >= worker.deadline:
                job, planning_time_s, elapsed = worker.job, worker.planning_time_s, worker.elapsed()
                worker.process.kill()
                worker.process.join()
                self._replace(worker, pending)
                if planning_time_s is None:
                    yield _unfinished(job, "timeout", elapsed, f"no result within the time limit of "
                                                               f"{self.time_limit_s:g} s; the worker was killed")
                else:
                    yield _unfinished(job, "unjudged", planning_time_s,
                                      unjudged_message(planning_time_s, self.judge_time_limit_s))

    def _start_worker(self) -> "_Worker":
        parent_end, child_end = self._context.Pipe()
        process = self._context.Process(target=_serve, args=(child_end, pickle.dumps(self._registry), os.getpid()),
                                        daemon=True, name="trajbench-worker")
        process.start()
        child_end.close()
        return _Worker(process, parent_end, self.time_limit_s)

    def _replace(self, worker: "_Worker", pending: deque) -> None:
        """Drop a dead or killed worker; start a new one if there is work left for it."""
        worker.conn.close()
        self._pool.remove(worker)
        if len(pending) > sum(1 for other in self._pool if other.job is None):
            self._pool.append(self._start_worker())

    def _stop_all(self, graceful: bool) -> None:
        for worker in self._pool:
            if graceful and worker.process.is_alive():
                try:
                    worker.conn.send(None)
                except OSError:
                    pass
        for worker in self._pool:
            if graceful:
                worker.process.join(_STOP_GRACE_S)
            if worker.process.is_alive():
                worker.process.kill()
            worker.process.join()
            worker.conn.close()
        self._pool.clear()


class _Worker:
    """The parent's view of one worker process."""

    def __init__(self, process, conn, time_limit_s: float):
        self.process = process
        self.conn = conn
        self.ready = False
        self.job: RunJob | None = None
        self.planning_time_s: float | None = None  # once the worker says its run is planned
        self.deadline = 0.0
        self._time_limit_s = time_limit_s
        self._started = 0.0

    def assign(self, job: RunJob) -> None:
        self.conn.send(job)
        self.job = job
        self.planning_time_s = None
        self._started = time.monotonic()
        self.deadline = self._started + self._time_limit_s

    def planned(self, planning_time_s: float, judge_time_limit_s: float) -> None:
        """Its run is planned (in ``planning_time_s``): judging has ``judge_time_limit_s`` from now."""
        self.planning_time_s = planning_time_s
        self.deadline = time.monotonic() + judge_time_limit_s

    def elapsed(self) -> float:
        return time.monotonic() - self._started

    def receive(self):
        """The next message if one is waiting, else None (also when the pipe is closed)."""
        try:
            return self.conn.recv() if self.conn.poll() else None
        except (EOFError, OSError):
            return None


def _unfinished(job: RunJob, status: str, elapsed_s: float, message: str) -> RunResult:
    return RunResult(job.row(status, elapsed_s, message=message))


def unjudged_message(planning_time_s: float, judge_time_limit_s: float, outcome: str = "the worker was killed") -> str:
    """The message of a run planned in time whose judging took too long; ``outcome`` what became of it."""
    return (f"planned in {planning_time_s:.3g} s, but judging its trajectory (and writing its file) took longer "
            f"than the judging limit of {judge_time_limit_s:g} s; {outcome}")


def _exit_text(process) -> str:
    """How a worker process ended: its exit code or the signal that killed it."""
    code = process.exitcode
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _death(process) -> str:
    """Why a worker process that ran a method's code died, in words."""
    if process.exitcode is not None and process.exitcode < 0:
        return "the method crashed the interpreter (or the process was killed)"
    return "the method ended its process (e.g. os._exit), or the interpreter aborted"


def _serve(conn, registry_payload: bytes, runner_pid: int) -> None:
    """A worker process: import the planners, then run jobs from ``conn`` until told to stop, or
    until the runner is gone (quietly: nobody is left to read a traceback)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    _exit_with(runner_pid)
    try:
        try:
            from bench.sweep.worker import execute

            registry = pickle.loads(registry_payload)
        except BaseException as error:  # report why, instead of dying with a traceback
            conn.send(("error", f"{type(error).__name__}: {error}"))
            return
        conn.send(("ready", None))
        while True:
            job = conn.recv()
            if job is None:
                return
            result = execute(job, registry, on_planned=lambda seconds: conn.send(("planned", seconds)),
                             interruptible=False)
            conn.send(("done", result))
    except (EOFError, OSError):  # the runner closed the pipe or is gone
        return


def _exit_with(runner_pid: int, poll_s: float = 1.0) -> None:
    """Exit this process soon after the runner is gone (e.g. killed), instead of finishing a
    long run nobody will read. (The runner, not the parent: with "forkserver" the parent is
    the fork server, which outlives the runner while workers run.)"""
    def watch():
        while True:
            time.sleep(poll_s)
            try:
                os.kill(runner_pid, 0)
            except (ProcessLookupError, PermissionError):  # gone (or the pid reused by another user)
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="trajbench-runner-watch").start()
