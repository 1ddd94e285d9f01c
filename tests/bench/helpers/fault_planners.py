"""A planner for the fault tests whose trajectory runs backwards in time (a negative duration),
which the judge cannot evaluate. It lives in an importable module so that worker processes can
unpickle it; ``FAULT_REGISTRY`` is ``harness_helpers.TOY_REGISTRY`` plus it."""

from __future__ import annotations

import numpy as np

from harness_helpers import TOY_REGISTRY, _NoOptions
from methods import Plan
from methods.options import build_options


class BackwardsPlanner:
    name = "toy-backwards"
    stochastic = False
    Options = _NoOptions

    def __init__(self, **options):
        self.options = build_options(self.Options, options)

    def plan(self, problem, seed=0):
        return Plan(_Backwards(problem.q_start, problem.q_goal), 0.01)


class _Backwards:
    """From q_goal at t = -2 s back to q_start at t = 0: time runs the wrong way."""

    def __init__(self, q_start, q_goal):
        self._q_start, self._q_goal = np.asarray(q_start), np.asarray(q_goal)
        self.duration = -2.0
        self.breakpoints = np.array([-1.0])

    def evaluate(self, t):
        share = (np.asarray(t) / self.duration)[:, None]
        q = self._q_start + share * (self._q_goal - self._q_start)
        qd = np.broadcast_to((self._q_goal - self._q_start) / self.duration, q.shape)
        return q, qd, np.zeros_like(q), np.zeros_like(q)


#: the toys of harness_helpers plus BackwardsPlanner
FAULT_REGISTRY = {**TOY_REGISTRY, BackwardsPlanner.name: BackwardsPlanner}
