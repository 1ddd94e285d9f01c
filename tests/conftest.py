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
