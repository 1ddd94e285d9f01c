"""The judge's collision check: sound between its samples, with the worst link, obstacle and time."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from bench import judge
from methods import PiecewisePolynomial, Problem
from robots.geometry import Box, Sphere
from robots.transforms import from_xyz_rpy

Q_START = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.78])
Q_GOAL = np.array([1.5, 0.3, 0.2, -1.5, 0.3, 2.0, 0.5])
DURATION = 1.5


@pytest.fixture(scope="module")
def panda():
    return robots.load("panda")


@pytest.fixture(scope="module")
def quintic():
    """A rest-to-rest quintic along the joint line, within the Panda's limits in 1.5 s."""
    d = Q_GOAL - Q_START
    coefficients = np.zeros((1, 6, 7))
    coefficients[0, 0] = Q_START
    coefficients[0, 3:] = np.array([10, -15, 6])[:, None] * d / DURATION ** np.arange(3, 6)[:, None]
    return PiecewisePolynomial([0.0, DURATION], coefficients)


def pin_touching(panda, trajectory, t, depth, radius=0.01):
    """A sphere that the left finger's tip, moving at t, enters by ``depth`` m (only around t)."""
    finger = panda.collision.names.index("panda_leftfinger/0")

    def tip(time):
        return panda.collision.segments(panda.chain, trajectory.evaluate(np.array([time]))[0])[1][0, finger]

    a, b = (end[0, finger] for end in panda.collision.segments(panda.chain, trajectory.evaluate(np.array([t]))[0]))
    velocity = (tip(t + 1e-6) - tip(t - 1e-6)) / 2e-6
    outward = (b - a) / np.linalg.norm(b - a)
    outward -= (outward @ velocity) / (velocity @ velocity) * velocity  # across the motion, off the tip
    outward /= np.linalg.norm(outward)
    return Sphere(radius, b + outward * (panda.collision.radius[finger] + radius - depth), "pin")


def test_a_clip_shorter_than_the_sample_step_is_caught(panda, quintic):
    """The tip enters the pin by 1 um for 0.33 ms between the samples at 750 and 751 ms: every
    sample is clear, yet the judge finds the penetration, when and where."""
    problem = Problem(panda, Q_START, Q_GOAL, obstacles=[pin_touching(panda, quintic, 0.7505, 1e-6)])
    dense = np.linspace(0.7495, 0.7515, 2001)  # 1 us apart
    clearance = problem.clearance.minimum(quintic.evaluate(dense)[0])
    inside = dense[clearance < 0]
    assert 0.750 < inside.min() and inside.max() < 0.751 and 2e-4 < inside.max() - inside.min() < 1e-3
    assert problem.clearance.minimum(quintic.evaluate(np.linspace(0.0, DURATION, 1501))[0]).min() > 0
    verdict = judge(problem, quintic)
    assert not verdict.feasible and verdict.violated == ("collision",)
    assert verdict.min_clearance_m == pytest.approx(-1e-6, abs=1e-9)
    assert "panda_leftfinger/0" in verdict.reasons[0] and "'pin'" in verdict.reasons[0]
    assert "t = 0.7505 s" in verdict.reasons[0]


def test_a_clear_motion_is_feasible_with_its_clearance(panda, quintic):
    problem = Problem(panda, Q_START, Q_GOAL, obstacles=[pin_touching(panda, quintic, 0.7505, -0.003)])
    verdict = judge(problem, quintic)
    assert verdict.feasible and verdict.reasons == []
    assert verdict.min_clearance_m == pytest.approx(0.003, abs=3e-4)  # within a tenth of itself, from above
    assert verdict.min_clearance_m <= 0.003 + 1e-9


def test_a_deep_collision_names_the_deepest_point(panda, quintic):
    middle = panda.fk(quintic.evaluate(np.array([0.75]))[0][0])[:3, 3]  # the flange half-way
    table = Box([0.3, 0.3, 0.05], from_xyz_rpy(middle, [0.0, 0.0, 0.0]), "table")
    problem = Problem(panda, Q_START, Q_GOAL, obstacles=[table])
    verdict = judge(problem, quintic)
    dense = np.linspace(0.0, DURATION, 30001)
    deepest = min(problem.clearance.minimum(quintic.evaluate(part)[0]).min() for part in np.array_split(dense, 10))
    assert verdict.violated == ("collision",) and "'table'" in verdict.reasons[0]
    assert abs(verdict.min_clearance_m - deepest) <= 0.1 * abs(deepest)  # both within the tolerance of the truth
    assert deepest < -0.02


def test_no_obstacles_no_clearance(panda, quintic):
    assert judge(Problem(panda, Q_START, Q_GOAL), quintic).min_clearance_m is None


def test_a_start_in_collision_or_a_robot_without_a_model_is_refused(panda):
    with pytest.raises(ValueError, match="q_start: in collision: .* penetrates obstacle 'block'"):
        Problem(panda, Q_START, Q_GOAL, obstacles=[Box([2.0, 2.0, 2.0], np.eye(4), "block")])
    ur5 = robots.load("ur5")
    with pytest.raises(ValueError, match="obstacles: robot 'ur5' has no collision model"):
        Problem(ur5, np.zeros(6), np.full(6, 0.1), obstacles=[Sphere(0.1, [1.0, 1.0, 1.0])])
