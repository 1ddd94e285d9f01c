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
from methods import PlanStatus


def execute(job: RunJob, registry: Mapping[str, type] | None = None) -> RunResult:
    """Plan ``job`` with its method, judge the trajectory, and encode its trajectory file.

    The row's ``planning_time_s`` is the wall time of the ``plan`` call, measured here (the
    method's own claim goes to ``stats["method_planning_time_s"]``). A method that raises or
    returns a FAILED plan gives a ``failed`` row with the message; a trajectory the judge
    rejects (including one it cannot evaluate) an ``infeasible`` row with the judge's reasons.
    Never raises for a misbehaving method.

    Parameters
    ----------
    job : RunJob
    registry : method name -> planner class; default ``methods.REGISTRY``
    """
    registry = methods.REGISTRY if registry is None else registry
    problem = job.task.problem(_robot(job.robot))
    started = time.perf_counter()
    try:
        planner = registry[job.method.name](**job.method.options)
        started = time.perf_counter()
        plan = planner.plan(problem, seed=job.seed)
    except Exception as error:  # a contestant's bug is a result, not the harness's crash
        return RunResult(job.row("failed", time.perf_counter() - started, message=describe(error)))
    planning_time_s = time.perf_counter() - started
    stats = with_method_planning_time(plan)
    if plan.status != PlanStatus.OK or plan.trajectory is None:
        message = plan.message or ("the method returned no trajectory" if plan.status == PlanStatus.OK
                                   else "the method reported a failure without a message")
        return RunResult(job.row("failed", planning_time_s, message=message, stats=stats))
    try:
        verdict = judge(problem, plan.trajectory).to_dict()
    except Exception as error:  # the judge promises not to raise; if it does, say so in the row
        return RunResult(job.row("failed", planning_time_s, stats=stats,
                                 message=f"the judge raised {describe(error)} (a trajbench bug)"))
    status = "ok" if verdict["feasible"] else "infeasible"
    message = plan.message
    npz = None
    if "evaluation" not in verdict["violated"]:
        try:
            npz = trajectory_file.encode(trajectory_file.sample(plan.trajectory))
        except Exception as error:  # the row stands without its file
            message = "; ".join(filter(None, [message, f"trajectory file not written: {describe(error)}"]))
    row = job.row(status, planning_time_s, verdict=verdict, message=message, stats=stats,
                  trajectory=npz is not None)
    return RunResult(row, npz)


def with_method_planning_time(plan) -> dict:
    """A copy of ``plan.stats`` with the method's own ``plan.planning_time_s`` (s) added as
    ``method_planning_time_s``, unless the method's stats already carry that key."""
    stats = plan.stats if isinstance(plan.stats, dict) else {}
    return {"method_planning_time_s": plan.planning_time_s, **stats}


def describe(error: BaseException) -> str:
    """One line: the exception's type and message."""
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text}" if text else type(error).__name__


@functools.lru_cache(maxsize=None)
def _robot(name: str):
    return robots.load(name)
