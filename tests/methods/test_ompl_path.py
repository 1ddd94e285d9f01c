"""OMPL's path around obstacles, and the B-spline through it: deterministic, collision-free by an
independent dense check (Drake's SceneGraph)."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from bench import judge
from methods import Problem, REGISTRY
from methods.ompl_path import OmplOptions, PathFailure, plan_path
from methods.path_spline import smooth_path
from robots.drake_scene import build_scene
from robots.geometry import Box
from robots.transforms import from_xyz_rpy

#: the obstacles suite's pillar scene: the straight joint line sweeps the arm through the pillar
Q_START = np.array([0.362144, 0.163629, 0.307419, -2.088661, -0.063079, 2.243775, 0.705056])
Q_GOAL = np.array([-0.431673, 0.160469, -0.235814, -2.088822, 0.047780, 2.244366, -0.694384])
PILLAR = Box([0.1, 0.1, 1.2], from_xyz_rpy([0.5, 0.0, 0.6], [0.0, 0.0, 0.0]), "pillar")

#: Drake's capsule-box distances (FCL's GJK) are within this of the exact ones, m
DRAKE_ACCURACY = 2e-4


@pytest.fixture(scope="module")
def panda():
    return robots.load("panda")


@pytest.fixture(scope="module")
def pillar(panda):
    return Problem(panda, Q_START, Q_GOAL, obstacles=[PILLAR])


def drake_minimum(panda, obstacles, q) -> float:
    """The smallest of Drake's signed distances over the configurations ``q`` (N, dof)."""
    scene = build_scene(panda, obstacles)
    return min(float(scene.signed_distances(row).min()) for row in q)


def test_the_straight_line_collides_and_the_path_does_not(panda, pillar):
    line = Q_START + np.linspace(0, 1, 101)[:, None] * (Q_GOAL - Q_START)
    assert pillar.clearance.minimum(line).min() < -0.05
    path = plan_path(pillar, 0, OmplOptions())
    assert np.array_equal(path.waypoints[0], Q_START) and np.array_equal(path.waypoints[-1], Q_GOAL)
    dense = np.concatenate([a + np.linspace(0, 1, 60)[:, None] * (b - a)
                            for a, b in zip(path.waypoints[:-1], path.waypoints[1:])])
    assert drake_minimum(panda, [PILLAR], dense) >= 0.01 - DRAKE_ACCURACY  # the margin, every edge


def test_a_seed_gives_one_path(pillar):
    first, again, other = (plan_path(pillar, seed, OmplOptions()) for seed in (3, 3, 4))
    np.testing.assert_array_equal(first.waypoints, again.waypoints)
    assert first.waypoints.shape != other.waypoints.shape or not np.array_equal(first.waypoints, other.waypoints)


def test_the_spline_keeps_its_clearance_everywhere(panda, pillar):
    path = plan_path(pillar, 1, OmplOptions())
    spline = smooth_path(pillar, path.waypoints, 0.005)
    assert spline.clearance.lower_bound >= 0.005
    np.testing.assert_array_equal(spline.control_points[:3], np.tile(Q_START, (3, 1)))
    np.testing.assert_array_equal(spline.control_points[-3:], np.tile(Q_GOAL, (3, 1)))
    assert drake_minimum(panda, [PILLAR], spline.points(40)) >= 0.005 - DRAKE_ACCURACY


def test_without_obstacles_the_path_is_the_straight_line(panda):
    path = plan_path(Problem(panda, Q_START, Q_GOAL), 0, OmplOptions())
    np.testing.assert_array_equal(path.waypoints, np.stack([Q_START, Q_GOAL]))


def test_an_end_within_the_margin_is_refused(panda):
    near = Box([0.1, 0.1, 0.1], from_xyz_rpy(panda.fk(Q_START)[:3, 3] + [0.0, 0.0, -0.175], [0, 0, 0]), "near")
    problem = Problem(panda, Q_START, Q_GOAL, obstacles=[near])
    assert 0 < problem.clearance.minimum(Q_START[None])[0] < 0.01
    with pytest.raises(PathFailure, match="q_start is closer than margin_m"):
        plan_path(problem, 0, OmplOptions())


def test_ompl_toppra_is_collision_free_and_rejected_only_for_what_toppra_ignores(panda, pillar):
    plan = REGISTRY["ompl-toppra"]().plan(pillar, seed=0)
    verdict = judge(pillar, plan.trajectory)
    assert verdict.min_clearance_m > 0.005 and "collision" not in verdict.violated
    assert "jerk" in verdict.violated and verdict.max_ratio["velocity"] <= 1.001


@pytest.mark.parametrize("ompl, words", [({"time_budget_s": 0}, "time_budget_s must be > 0"),
                                         ({"margin": 0.1}, "unknown option 'margin'")])
def test_bad_ompl_options_are_refused(ompl, words):
    with pytest.raises(ValueError, match=f"option 'ompl': .*{words}"):
        REGISTRY["ompl-toppra"](ompl=ompl)
