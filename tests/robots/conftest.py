"""Helpers for the robot-model tests."""

from __future__ import annotations

import numpy as np
import pytest


def composite(inertials, frames):
    """Total mass (kg), centre of mass (3,) m and inertia about the origin (3, 3) kg m^2.

    ``frames`` (n, 4, 4) is the pose of each inertial's frame in the common frame.
    """
    moved = [inertial.transformed(X) for inertial, X in zip(inertials, frames, strict=True)]
    mass = sum(m.mass for m in moved)
    com = sum(m.mass * m.com for m in moved) / mass
    inertia = sum(m.inertia + m.mass * (m.com @ m.com * np.eye(3) - np.outer(m.com, m.com)) for m in moved)
    return mass, com, inertia


@pytest.fixture(scope="session")
def random_configurations(robot):
    """``f(n, seed) -> (n, dof)`` rad, seeded, uniform in the joint range."""
    lower, upper = robot.limits.position_lower, robot.limits.position_upper

    def draw(n: int, seed: int) -> np.ndarray:
        return np.random.default_rng(seed).uniform(lower, upper, size=(n, robot.dof))

    return draw


@pytest.fixture(scope="session")
def composite_inertial():
    """:func:`composite`, for tests in this folder."""
    return composite
