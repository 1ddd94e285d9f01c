"""What a planner returns."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from methods.trajectory import Trajectory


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
