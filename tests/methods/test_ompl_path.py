"""OMPL's path around obstacles, and the B-spline through it: deterministic, collision-free by an
independent dense check (Drake's SceneGraph)."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge
from methods import Problem, REGISTRY
from methods.ompl_path import OmplOptions, PathFailure, plan_path
from methods.path_spline import smooth_path
from robots.geometry import Box
from robots.transforms import from_xyz_rpy


def test_the_straight_line_collides_and_the_path_does_not(pillar, drake_clearance):
    line = pillar.q_start + np.linspace(0, 1, 101)[:, None] * pillar.displacement
    assert pillar.clearance.minimum(line).min() < -0.05
    path = plan_path(pillar, 0, OmplOptions())
    assert np.array_equal(path.waypoints[0], pillar.q_start) and np.array_equal(path.waypoints[-1], pillar.q_goal)
    dense = np.concatenate([a + np.linspace(0, 1, 60)[:, None] * (b - a)
                            for a, b in zip(path.waypoints[:-1], path.waypoints[1:])])
    assert drake_clearance(pillar, dense) >= 0.01 - drake_clearance.accuracy  # the margin, every edge


def test_a_seed_gives_one_path(pillar):
    first, again, other = (plan_path(pillar, seed, OmplOptions()) for seed in (3, 3, 4))
    np.testing.assert_array_equal(first.waypoints, again.waypoints)
    assert first.waypoints.shape != other.waypoints.shape or not np.array_equal(first.waypoints, other.waypoints)


def test_the_spline_keeps_its_clearance_everywhere(pillar, drake_clearance):
    path = plan_path(pillar, 1, OmplOptions())
    spline = smooth_path(pillar, path.waypoints, 0.005)
    assert spline.clearance.lower_bound >= 0.005
    np.testing.assert_array_equal(spline.control_points[:3], np.tile(pillar.q_start, (3, 1)))
    np.testing.assert_array_equal(spline.control_points[-3:], np.tile(pillar.q_goal, (3, 1)))
    assert drake_clearance(pillar, spline.points(40)) >= 0.005 - drake_clearance.accuracy


def test_without_obstacles_the_path_is_the_straight_line(panda, pillar):
    path = plan_path(Problem(panda, pillar.q_start, pillar.q_goal), 0, OmplOptions())
    np.testing.assert_array_equal(path.waypoints, np.stack([pillar.q_start, pillar.q_goal]))


def test_an_end_within_the_margin_is_refused(panda, pillar):
    below = panda.fk(pillar.q_start)[:3, 3] + [0.0, 0.0, -0.175]
    problem = Problem(panda, pillar.q_start, pillar.q_goal, obstacles=[Box([0.1, 0.1, 0.1], from_xyz_rpy(below, [0, 0, 0]))])
    assert 0 < problem.clearance.minimum(pillar.q_start[None])[0] < 0.01
    with pytest.raises(PathFailure, match="q_start is closer than margin_m"):
        plan_path(problem, 0, OmplOptions())


def test_ompl_toppra_is_collision_free_and_rejected_only_for_what_toppra_ignores(pillar):
    plan = REGISTRY["ompl-toppra"]().plan(pillar, seed=0)
    verdict = judge(pillar, plan.trajectory)
    assert verdict.min_clearance_m > 0.005 and "collision" not in verdict.violated
    assert "jerk" in verdict.violated and verdict.max_ratio["velocity"] <= 1.001


@pytest.mark.parametrize("ompl, words", [({"time_budget_s": 0}, "time_budget_s must be > 0"),
                                         ({"margin": 0.1}, "unknown option 'margin'"),
                                         ({"time_budget_s": 1e9}, "time_budget_s <= 3600"),
                                         ({"range_rad": 1e300}, "range_rad <= 100"),
                                         ({"margin_m": 1e6}, "margin_m <= 10")])
def test_bad_ompl_options_are_refused(ompl, words):
    with pytest.raises(ValueError, match=f"option 'ompl': .*{words}"):
        REGISTRY["ompl-toppra"](ompl=ompl)
