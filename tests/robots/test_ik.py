"""Closed-form inverse kinematics: completeness, accuracy, singular and unreachable poses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from robots.ik import SINGULAR_TOL


def assert_reproduces(robot, solutions: np.ndarray, T: np.ndarray, atol: float = 1e-9) -> None:
    """FK of every row of ``solutions`` is ``T``."""
    np.testing.assert_allclose(robot.fk(solutions), np.broadcast_to(T, (len(solutions), 4, 4)), atol=atol)


def test_every_solution_reproduces_the_pose_and_the_original_is_among_them(robot, random_configurations):
    for q in random_configurations(200, seed=0):
        T = robot.fk(q)
        report = robot.ik_report(T)
        assert not report.singular, report.reason
        assert 1 <= len(report.solutions) <= 8
        assert_reproduces(robot, report.solutions, T)
        assert np.max(report.residual) < 1e-9
        assert np.min(np.max(np.abs(report.solutions - q), axis=1)) < 1e-9


#: A pose with all eight branches in reach and in range (many poses have only four: with the
#: wrist flipped, the 102.5 mm wrist offset puts joint 4 out of the arm's reach).
Q_EIGHT = np.array([-0.6, -0.23, -1.42, -1.13, 0.51, 0.44])


def test_a_generic_pose_has_eight_distinct_solutions(robot):
    q = Q_EIGHT
    solutions = robot.ik(robot.fk(q))
    assert solutions.shape == (8, robot.dof)
    distance = np.max(np.abs(solutions[:, None] - solutions[None]), axis=2)
    assert np.all(distance[~np.eye(8, dtype=bool)] > 1e-3)


def test_solutions_are_inside_the_joint_range(robot, random_configurations):
    limits = robot.limits
    for q in random_configurations(100, seed=1):
        solutions = robot.ik(robot.fk(q))
        assert np.all(solutions >= limits.position_lower) and np.all(solutions <= limits.position_upper)


@pytest.mark.parametrize(
    "q",
    [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),  # shoulder, elbow and wrist singular
        (0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0),  # the paper's goal: wrist and elbow singular
        (0.4, -0.3, 1.1, 0.6, 0.0, 0.7),  # wrist singular, q5 = 0
        (0.4, -0.3, 1.1, 0.6, 1e-9, 0.7),  # wrist nearly singular
        (0.4, -0.3, 1e-10, 0.6, 1.0, 0.7),  # elbow nearly stretched
    ],
)
def test_singular_pose_is_reported_and_solved_without_nan(robot, q):
    T = robot.fk(q)
    report = robot.ik_report(T, wrist_singular_q6=q[5])
    assert report.singular
    assert "singular" in report.reason
    assert len(report.solutions) >= 1
    assert np.all(np.isfinite(report.solutions))
    assert_reproduces(robot, report.solutions, T)
    # the given configuration is (up to the ill-conditioned split at the singularity) among them
    assert np.min(np.linalg.norm(report.solutions - np.asarray(q), axis=1)) < 1e-6


def test_wrist_singular_q6_is_the_requested_one(robot):
    T = robot.fk([0.4, -0.3, 1.1, 0.6, 0.0, 0.7])
    for q6 in (0.0, 0.7, 2.5):
        report = robot.ik_report(T, wrist_singular_q6=q6)
        at_singularity = np.abs(np.sin(report.solutions[:, 4])) < SINGULAR_TOL
        assert np.count_nonzero(at_singularity) == 2  # the two elbow branches
        np.testing.assert_allclose(report.solutions[at_singularity, 5], q6, atol=1e-12)
        assert np.max(report.residual) < 1e-12


def test_wrist_singular_q6_moves_where_the_elbow_would_be_out_of_reach(robot):
    # the paper's goal: wrist singular with the arm stretched, so q6 = 0 is the only choice
    goal = np.array([0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0])
    report = robot.ik_report(robot.fk(goal), wrist_singular_q6=0.8)
    assert report.singular
    assert np.min(np.max(np.abs(report.solutions - goal), axis=1)) < 1e-6
    assert np.max(report.residual) < 1e-9


def test_pose_beyond_reach_is_empty_with_a_reason(robot):
    T = robot.fk(np.zeros(robot.dof))
    T[:3, 3] = (1.5, 0.2, 0.6)
    report = robot.ik_report(T)
    assert report.solutions.shape == (0, robot.dof)
    assert robot.ik(T).shape == (0, robot.dof)
    assert report.reason.startswith("out of reach:")
    assert "0.7840 m" in report.reason  # a2 + a3


def test_wrist_centre_inside_the_shoulder_offset_is_out_of_reach(robot):
    T = np.eye(4)
    T[:3, 3] = (0.0, 0.0, 0.8)  # flange z up, so the wrist centre is on the base axis
    report = robot.ik_report(T)
    assert report.solutions.shape == (0, robot.dof)
    assert "0.0000 m from the base axis, less than the shoulder offset 0.1215 m" in report.reason


def test_branches_outside_a_narrow_range_are_dropped_and_said(robot):
    narrow = dataclasses.replace(
        robot,
        limits=dataclasses.replace(
            robot.limits, position_lower=np.full(6, -1.6), position_upper=np.full(6, 1.6)
        ),
    )
    q = Q_EIGHT
    report = narrow.ik_report(narrow.fk(q))
    assert 1 <= len(report.solutions) < 8
    assert np.all(np.abs(report.solutions) <= 1.6)
    assert "outside the joint range" in report.reason
    assert np.min(np.max(np.abs(report.solutions - q), axis=1)) < 1e-9


def test_a_range_wider_than_a_turn_gives_every_representative(robot):
    wide = dataclasses.replace(
        robot,
        limits=dataclasses.replace(
            robot.limits, position_lower=np.full(6, -2 * np.pi), position_upper=np.full(6, 2 * np.pi)
        ),
    )
    T = wide.fk(Q_EIGHT)
    solutions = wide.ik(T)
    assert len(solutions) == 8 * 2**6  # every joint has two representatives in [-2 pi, 2 pi]
    assert_reproduces(wide, solutions, T)


def test_nearest_solution_to_a_reference(robot):
    q = np.array([-0.7, 0.5, -1.2, 0.4, -0.9, 2.0])
    T = robot.fk(q)
    np.testing.assert_allclose(robot.ik_nearest(T, q + 0.05), q, atol=1e-9)
    far = robot.ik(T)[np.argmax(np.linalg.norm(robot.ik(T) - q, axis=1))]
    np.testing.assert_allclose(robot.ik_nearest(T, far), far, atol=1e-12)


def test_nearest_keeps_the_reference_q6_at_a_wrist_singularity(robot):
    q = np.array([0.4, -0.3, 1.1, 0.6, 0.0, 0.7])
    T = robot.fk(q)
    best = robot.ik_nearest(T, q + 0.05)
    assert best[5] == pytest.approx(0.75, abs=1e-12)
    np.testing.assert_allclose(robot.fk(best), T, atol=1e-9)


def test_nearest_of_an_unreachable_pose_raises_with_the_reason(robot):
    T = np.eye(4)
    T[:3, 3] = (3.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="out of reach"):
        robot.ik_nearest(T, np.zeros(robot.dof))


@pytest.mark.parametrize(
    "T", [np.eye(3), np.full((4, 4), np.nan), np.diag([1.0, 1.0, -1.0, 1.0]), 2 * np.eye(4)]
)
def test_bad_pose_is_a_value_error(robot, T):
    with pytest.raises(ValueError, match="T:"):
        robot.ik(T)
