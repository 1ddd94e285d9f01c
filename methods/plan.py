"""What a planner returns."""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field

from methods.trajectory import Trajectory, at_rest


class PlanStatus(str, enum.Enum):
    """Outcome of ``plan`` as the method itself sees it (the judge has the last word)."""

    OK = "ok"
    FAILED = "failed"


@dataclass
class Plan:
    """A planner's answer.

    Attributes
    ----------
    trajectory : Trajectory or None (None only when ``status`` is FAILED)
    planning_time_s : float, wall time spent in ``plan``, s
    status : PlanStatus
    stats : dict, method-specific figures (iterations, evaluations, history ...), JSON-serialisable
    message : str, why it failed, or a remark
    """

    trajectory: Trajectory | None
    planning_time_s: float
    status: PlanStatus = PlanStatus.OK
    stats: dict = field(default_factory=dict)
    message: str = ""


def stationary_plan(problem, started: float) -> Plan:
    """The plan of a task whose goal is its start: no motion, zero duration.

    Parameters
    ----------
    problem : Problem with ``is_stationary``
    started : float, ``time.perf_counter()`` when ``plan`` began, s
    """
    return Plan(at_rest(problem.q_start), time.perf_counter() - started, PlanStatus.OK, {},
                "q_start equals q_goal: a zero-duration motion")
