"""What a worker does with one run: plan, judge, sample and encode the trajectory.

:func:`execute` is a plain function of its arguments, so every executor (in-process, the
local process pool, a Dask cluster) runs the same code and a run's row does not depend on
where it ran. Importing this module imports every planner and the judge once.
"""

from __future__ import annotations

import functools
import time
from typing import Mapping

import methods
import robots
from bench.sweep import trajectory_file
from bench.sweep.jobs import RunJob, RunResult
from bench.judge import judge
from methods import Plan, PlanStatus


def execute(job: RunJob, registry: Mapping[str, type] | None = None, on_planned=None,
            interruptible: bool = True) -> RunResult:
    """Plan ``job`` with its method, judge the trajectory, and encode its trajectory file.

    The row's ``planning_time_s`` is the wall time of the ``plan`` call, measured here (the
    method's own claim goes to ``stats["method_planning_time_s"]``). Whatever the method does
    (raise, call ``sys.exit``, return something other than a :class:`methods.Plan` or a FAILED
    one) gives a ``failed`` row saying so; a trajectory the judge rejects (including one it
    cannot evaluate) an ``infeasible`` row with the judge's reasons. Never raises for a
    misbehaving method.

    Parameters
    ----------
    job : RunJob
    registry : method name -> planner class; default ``methods.REGISTRY``
    on_planned : called with the planning time (s) once ``plan`` has returned, before judging
        (the executors' time limit stops there; judging has its own)
    interruptible : a KeyboardInterrupt is the user's Ctrl-C and propagates (True, in the
        runner's process); False in a worker process, which ignores Ctrl-C, where it can only be
        the method's and becomes its ``failed`` row
    """
    try:
        return _execute(job, methods.REGISTRY if registry is None else registry, on_planned)
    except KeyboardInterrupt as error:
        if interruptible:
            raise
        return RunResult(job.row("failed", None, message=f"the method raised {describe(error)}"))


def _execute(job: RunJob, registry: Mapping[str, type], on_planned) -> RunResult:
    """:func:`execute` but for a KeyboardInterrupt, which it lets through."""
    problem = job.task.problem(_robot(job.robot))
    started = time.perf_counter()
    try:
        planner = registry[job.method.name](**job.method.options)
        started = time.perf_counter()
        plan = planner.plan(problem, seed=job.seed)
    except _MISBEHAVIOUR as error:  # a contestant's bug (sys.exit included) is a result, not the harness's crash
        return RunResult(job.row("failed", time.perf_counter() - started, message=describe(error)))
    planning_time_s = time.perf_counter() - started
    if on_planned is not None:
        on_planned(planning_time_s)
    if not isinstance(plan, Plan):
        return RunResult(job.row("failed", planning_time_s, message=f"plan returned {_kind(plan)}, not a methods.Plan"))
    stats = with_method_planning_time(plan)
    if plan.status not in (PlanStatus.OK, PlanStatus.FAILED):
        return RunResult(job.row("failed", planning_time_s, stats=stats,
                                 message=f"the plan's status is {_kind(plan.status)}, not a methods.PlanStatus"))
    message = plan.message if isinstance(plan.message, str) else _kind(plan.message)
    if plan.status != PlanStatus.OK or plan.trajectory is None:
        message = message or ("the method returned no trajectory" if plan.status == PlanStatus.OK
                              else "the method reported a failure without a message")
        return RunResult(job.row("failed", planning_time_s, message=message, stats=stats))
    try:
        verdict = judge(problem, plan.trajectory).to_dict()
    except _MISBEHAVIOUR as error:  # the judge survives any bad trajectory, but not the trajectory's sys.exit
        return RunResult(job.row("failed", planning_time_s, stats=stats,
                                 message=f"judging the trajectory failed: {describe(error)} (the method's "
                                         "trajectory, or a trajbench bug)"))
    status = "ok" if verdict["feasible"] else "infeasible"
    npz = None
    if "evaluation" not in verdict["violated"]:
        try:
            npz = trajectory_file.encode(trajectory_file.sample(plan.trajectory))
        except _MISBEHAVIOUR as error:  # the row stands without its file
            message = "; ".join(filter(None, [message, f"trajectory file not written: {describe(error)}"]))
    row = job.row(status, planning_time_s, verdict=verdict, message=message, stats=stats,
                  trajectory=npz is not None)
    return RunResult(row, npz)


#: what a method's code may raise that must not end the harness (KeyboardInterrupt aside)
_MISBEHAVIOUR = (Exception, SystemExit, GeneratorExit)


def with_method_planning_time(plan) -> dict:
    """A copy of ``plan.stats`` with the method's own ``plan.planning_time_s`` (s) added as
    ``method_planning_time_s``, unless the method's stats already carry that key."""
    stats = plan.stats if isinstance(plan.stats, dict) else {}
    return {"method_planning_time_s": plan.planning_time_s, **stats}


def describe(error: BaseException) -> str:
    """One line: the exception's type and message (``sys.exit(3)`` as "the method called
    sys.exit(3)")."""
    if isinstance(error, SystemExit):
        return f"the method called sys.exit({error.code!r})"
    try:
        text = " ".join(str(error).split())
    except Exception:  # an exception whose message cannot be made
        text = ""
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


def _kind(value) -> str:
    """What ``value`` is, for a message: its type and a short repr."""
    try:
        text = repr(value)
    except Exception:
        text = "?"
    return f"{type(value).__name__} {text[:60] + '...' if len(text) > 60 else text}"


@functools.lru_cache(maxsize=None)
def _robot(name: str):
    return robots.load(name)
