"""Shared fixtures of the planner tests around obstacles: the obstacles suite's pillar scene."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from methods import Problem
from robots.geometry import Box
from robots.transforms import from_xyz_rpy

#: the obstacles suite's pillar scene: the straight joint line sweeps the arm through the pillar
PILLAR_START = np.array([0.362144, 0.163629, 0.307419, -2.088661, -0.063079, 2.243775, 0.705056])
PILLAR_GOAL = np.array([-0.431673, 0.160469, -0.235814, -2.088822, 0.047780, 2.244366, -0.694384])


@pytest.fixture(scope="session")
def panda():
    return robots.load("panda")


@pytest.fixture(scope="session")
def pillar(panda):
    """The pillar scene as a Problem (the Panda's limits)."""
    box = Box([0.1, 0.1, 1.2], from_xyz_rpy([0.5, 0.0, 0.6], [0.0, 0.0, 0.0]), "pillar")
    return Problem(panda, PILLAR_START, PILLAR_GOAL, obstacles=[box])


@pytest.fixture(scope="session")
def drake_clearance():
    """``f(problem, q (N, dof)) -> m``: the smallest of Drake's signed distances over ``q``; its
    capsule-box distances (FCL's GJK) are within ``f.accuracy`` = 2e-4 m of the exact ones."""
    from robots.drake_scene import build_scene

    def smallest(problem, q) -> float:
        scene = build_scene(problem.robot, problem.obstacles)
        return min(float(scene.signed_distances(row).min()) for row in q)

    smallest.accuracy = 2e-4
    return smallest
