"""Shared by the harness tests: the paper's task as suite text, and misbehaving planners (one
that raises, one that fails, one whose trajectory is NaN, one that sleeps, one that understates
its planning time, one that kills its interpreter, one that calls sys.exit, one that returns no
Plan, one whose trajectory is slow to judge, a seeded one, one that is not a default method).

The planners live in an importable module (not in a test file) so that worker processes can
unpickle them; ``TOY_REGISTRY`` is ``methods.REGISTRY`` plus these, passed to the runner
explicitly. ``register()`` adds them to ``methods.REGISTRY`` of the calling process (for a
subprocess that runs the command line).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

import numpy as np

import methods
from methods import Plan, PlanStatus, PiecewisePolynomial
from methods.options import build_options


#: a suite (named "t") holding the paper's task (sec. 6.2), no [[methods]]
PAPER_SUITE = """\
name = "t"
robot = "aubo_i5"

[[tasks]]
name = "table4"
q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]
q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]
"""


def with_methods(text: str, *bodies: str) -> str:
    """``text`` followed by one ``[[methods]]`` table per body (its key = value lines)."""
    return text + "".join(f"\n[[methods]]\n{body}\n" for body in bodies)


@dataclass(frozen=True)
class _NoOptions:
    pass


@dataclass(frozen=True)
class _SleepOptions:
    seconds: float = 60.0


class _Toy:
    stochastic = False
    Options = _NoOptions

    def __init__(self, **options):
        self.options = build_options(self.Options, options)


class RaisingPlanner(_Toy):
    name = "toy-raise"

    def plan(self, problem, seed=0):
        raise RuntimeError("the toy planner's deliberate\nfailure")


class FailingPlanner(_Toy):
    name = "toy-fail"

    def plan(self, problem, seed=0):
        return Plan(None, 0.01, PlanStatus.FAILED, {"iterations": 3}, "no solution found (toy)")


class NanPlanner(_Toy):
    """A straight line whose evaluation is NaN from the middle on."""

    name = "toy-nan"

    def plan(self, problem, seed=0):
        return Plan(_NanTrajectory(problem.q_start, problem.q_goal), 0.01)


class SleepingPlanner(_Toy):
    name = "toy-sleep"
    Options = _SleepOptions

    def plan(self, problem, seed=0):
        time.sleep(self.options.seconds)
        return Plan(None, self.options.seconds, PlanStatus.FAILED, {}, "woke up")


class UnderstatingPlanner(_Toy):
    """Ruckig's motion after a 0.2 s sleep, claiming it planned in 1 ns."""

    name = "toy-understate"
    #: how long it sleeps, s
    SLEEP_S = 0.2

    def plan(self, problem, seed=0):
        time.sleep(self.SLEEP_S)
        plan = methods.REGISTRY["ruckig"]().plan(problem)
        return Plan(plan.trajectory, 1e-9, stats={"claim": "instant"})


class CrashingPlanner(_Toy):
    name = "toy-crash"

    def plan(self, problem, seed=0):
        os._exit(3)


class ExitingPlanner(_Toy):
    name = "toy-exit"

    def plan(self, problem, seed=0):
        sys.exit(3)


class NotAPlanPlanner(_Toy):
    name = "toy-not-a-plan"

    def plan(self, problem, seed=0):
        return {"duration": 1.0}


class SlowJudgePlanner(_Toy):
    """Ruckig's motion at once, but its trajectory takes ``seconds`` per evaluation: slow to judge."""

    name = "toy-slow-judge"
    Options = _SleepOptions

    def plan(self, problem, seed=0):
        plan = methods.REGISTRY["ruckig"]().plan(problem)
        return Plan(_Slow(plan.trajectory, self.options.seconds), plan.planning_time_s)


class SeededPlanner(_Toy):
    """Ruckig's motion, slowed down by a factor drawn from the seed: stochastic and feasible."""

    name = "toy-seeded"
    stochastic = True

    def plan(self, problem, seed=0):
        plan = methods.REGISTRY["ruckig"]().plan(problem)
        factor = 1.0 + np.random.default_rng(seed).uniform(0.0, 0.5)
        return Plan(_Slowed(plan.trajectory, factor), plan.planning_time_s, stats={"factor": factor})


class HiddenPlanner(_Toy):
    """Not part of the default methods of a suite."""

    name = "toy-hidden"
    default_in_suites = False

    def plan(self, problem, seed=0):
        return methods.REGISTRY["ruckig"]().plan(problem)


class _NanTrajectory:
    def __init__(self, q_start, q_goal):
        self._line = PiecewisePolynomial([0.0, 2.0], [[q_start, q_goal - q_start]])
        self.duration = 2.0
        self.breakpoints = np.zeros(0)

    def evaluate(self, t):
        values = [np.array(x) for x in self._line.evaluate(t)]
        for x in values:
            x[t > 1.0] = np.nan
        return tuple(values)


class _Slow:
    """``trajectory``, sleeping ``seconds`` in every evaluation."""

    def __init__(self, trajectory, seconds: float):
        self._trajectory, self._seconds = trajectory, seconds
        self.duration, self.breakpoints = trajectory.duration, trajectory.breakpoints

    def evaluate(self, t):
        time.sleep(self._seconds)
        return self._trajectory.evaluate(t)


class _Slowed:
    """``trajectory`` played ``factor`` times slower."""

    def __init__(self, trajectory, factor: float):
        self._trajectory, self._factor = trajectory, factor
        self.duration = trajectory.duration * factor
        self.breakpoints = np.asarray(trajectory.breakpoints) * factor

    def evaluate(self, t):
        q, qd, qdd, qddd = self._trajectory.evaluate(np.asarray(t) / self._factor)
        return q, qd / self._factor, qdd / self._factor**2, qddd / self._factor**3


TOYS = (RaisingPlanner, FailingPlanner, NanPlanner, SleepingPlanner, CrashingPlanner, SeededPlanner,
        HiddenPlanner, UnderstatingPlanner, ExitingPlanner, NotAPlanPlanner, SlowJudgePlanner)

#: methods.REGISTRY plus the toys
TOY_REGISTRY = {**methods.REGISTRY, **{toy.name: toy for toy in TOYS}}


def register() -> None:
    """Add the toys to ``methods.REGISTRY`` of this process."""
    methods.REGISTRY.update({toy.name: toy for toy in TOYS})
