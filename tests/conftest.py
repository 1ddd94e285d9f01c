"""Shared fixtures: the AUBO-i5 model and the paper's task (sec. 6.2)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from methods import Problem

#: the paper's task, rad
PAPER_Q_START = (0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472)
PAPER_Q_GOAL = (0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0)


@pytest.fixture(scope="session")
def robot():
    """The AUBO-i5 model (immutable, so shared by every test)."""
    return robots.load("aubo_i5")


@pytest.fixture(scope="session")
def paper_problem(robot):
    """The paper's rest-to-rest task with the robot's limits (Table 2)."""
    return Problem(robot, PAPER_Q_START, PAPER_Q_GOAL)


@pytest.fixture(scope="session")
def random_problem(robot):
    """``random_problem(seed)``: a task with start and goal uniform in the joint range."""

    def make(seed: int) -> Problem:
        rng = np.random.default_rng(seed)
        lower, upper = robot.limits.position_lower, robot.limits.position_upper
        return Problem(robot, rng.uniform(lower, upper), rng.uniform(lower, upper))

    return make


#: joint 1 limits this motion (a 4 rad swing at its velocity limit), not joint 4 as in the paper's task
JOINT1_TASK = ([-2.0, 0.3, 1.0, 0.0, 1.0, 0.0], [2.0, 0.6, 0.5, 0.5, 0.2, 1.0])
#: a short move, far below the velocity and acceleration limits
SHORT_TASK = ([0.1, 0.2, 0.3, 0.0, 0.5, 0.0], [0.12, 0.17, 0.32, 0.01, 0.5, -0.03])


@pytest.fixture(scope="session")
def short_problem(robot):
    """A short move, far below the velocity and acceleration limits."""
    return Problem(robot, *SHORT_TASK)


@pytest.fixture(scope="session", params=["paper", "joint1", "short"])
def three_problems(request, robot, paper_problem, short_problem):
    """The paper's task, a move limited by joint 1, and a short move (one test each)."""
    return {"paper": paper_problem, "joint1": Problem(robot, *JOINT1_TASK), "short": short_problem}[request.param]


@pytest.fixture(scope="session")
def dynamics_problem(robot):
    """The dynamics suite's paper task: the paper's velocities, acceleration and jerk x 10, the
    rated effort (133 / 13.5 N m) and the suite's 5 kg payload; torque binds on joint 4."""
    from bench.sweep.tasks import DYNAMICS_PAYLOAD, dynamics_limits

    return Problem(robot, PAPER_Q_START, PAPER_Q_GOAL, **dynamics_limits(robot), payload=DYNAMICS_PAYLOAD)
