"""Numeric inverse kinematics with Drake's ``InverseKinematics``, for arms without a closed form.

The program: flange position and orientation equal to the target, joint limits, and the cost
``|q - q_ref|^2``, solved from ``q_ref`` and then from :data:`STARTS` seeded random
configurations. Drake's orientation constraint holds the angle only to ~1e-5 rad (it bounds
a cosine), so each answer is polished by Gauss-Newton steps on the model's own NumPy forward
kinematics and Jacobian (:data:`POLISH_STEPS`, minimum-norm steps, so it stays where Drake put
it); every answer that then meets the pose within :data:`TOLERANCE` inside the joint range is
kept, the nearest to ``q_ref`` first. A
redundant arm (the Panda) has infinitely many solutions; this returns the ones it found.
pydrake is imported only when an IK is solved.
"""

from __future__ import annotations

import functools

import numpy as np

from robots.ik import IKResult, checked_pose

#: seeded random starts tried after ``q_ref``
STARTS = 8
#: generator seed of those starts (fixed: the same pose gives the same solutions)
SEED = 0
#: largest accepted flange error: m for the position, rad for the orientation
TOLERANCE = 1e-9
#: most Gauss-Newton steps of the polish
POLISH_STEPS = 20
#: two solutions closer than this (rad, every joint) are one
_SAME_SOLUTION = 1e-6


def solve(robot, T, q_ref=None) -> IKResult:
    """The solutions found for the flange pose ``T``, nearest to ``q_ref`` first.

    Parameters
    ----------
    robot : Robot
    T : (4, 4) base-to-flange pose, translation in m
    q_ref : (dof,) rad, the configuration to stay close to; default the middle of the range

    Raises
    ------
    ValueError
        for a ``T`` that is not a finite rigid transform.

    Returns
    -------
    IKResult with ``singular`` False (not analysed), ``reason`` "" when a solution was found,
    else why not (the closest the solver came); ``residual`` the max |FK(q) - T| entry per
    solution
    """
    lower, upper = robot.limits.position_lower, robot.limits.position_upper
    q_ref = (lower + upper) / 2 if q_ref is None else np.clip(np.asarray(q_ref, dtype=float), lower, upper)
    pose = checked_pose(T)
    starts = np.vstack([q_ref, np.random.default_rng(SEED).uniform(lower, upper, size=(STARTS, robot.dof))])
    found, closest = [], (np.inf, np.inf)
    for q in _solve_from(_plant(robot.urdf(), robot.chain.base_link), robot.chain.flange_link, pose, q_ref, starts):
        q = polish(robot.chain, q, pose)
        position, orientation = pose_error(robot.fk(q), pose)
        if position <= TOLERANCE and orientation <= TOLERANCE and np.all((q >= lower) & (q <= upper)):
            found.append(q)
        closest = min(closest, (position, orientation))
    if not found:
        return IKResult(np.zeros((0, robot.dof)), False,
                        f"unreachable: Drake's InverseKinematics from q_ref and {STARTS} seeded starts found no "
                        f"configuration in the joint range; closest flange {closest[0]:.3g} m and "
                        f"{closest[1]:.3g} rad from the pose", np.zeros(0))
    solutions = np.array(found)
    solutions = solutions[np.argsort(np.linalg.norm(solutions - q_ref, axis=1), kind="stable")]
    close = np.max(np.abs(solutions[:, None] - solutions[None]), axis=2) < _SAME_SOLUTION
    solutions = solutions[~np.any(np.tril(close, -1), axis=1)]
    residual = np.max(np.abs(robot.fk(solutions) - pose), axis=(1, 2))
    return IKResult(solutions, False, "", residual)


def polish(chain, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """``q`` moved by minimum-norm Gauss-Newton steps until the flange meets ``pose`` (or the
    step budget ends), (dof,) rad."""
    for _ in range(POLISH_STEPS):
        error = twist_error(chain.fk(q[None])[0], pose)
        if np.max(np.abs(error)) < 1e-14:
            break
        q = q + np.linalg.lstsq(chain.jacobian(q[None])[0], error, rcond=None)[0]
    return q


def twist_error(X: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(6,) the displacement from pose X to pose T: position (m), then rotation vector (rad),
    both in the base frame (the rotation vector is exact only for small angles' direction, and
    its length is sin of the angle, which is all a Newton step needs)."""
    R = T[:3, :3] @ X[:3, :3].T
    return np.concatenate([T[:3, 3] - X[:3, 3], 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])])


def pose_error(X, T) -> tuple[float, float]:
    """Position (m) and rotation-angle (rad) distance between two (4, 4) poses."""
    R = X[:3, :3].T @ T[:3, :3]
    sine = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return float(np.linalg.norm(X[:3, 3] - T[:3, 3])), float(np.arctan2(sine, (np.trace(R) - 1.0) / 2.0))


def _solve_from(plant, flange_link: str, pose: np.ndarray, q_ref: np.ndarray, starts: np.ndarray):
    """The solver's answer (converged or not, (dof,) rad) from each start, one program for the pose."""
    from pydrake.math import RotationMatrix
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve

    ik = InverseKinematics(plant, with_joint_limits=True)
    flange, world = plant.GetFrameByName(flange_link), plant.world_frame()
    ik.AddPositionConstraint(flange, np.zeros(3), world, pose[:3, 3], pose[:3, 3])
    ik.AddOrientationConstraint(world, RotationMatrix(pose[:3, :3]), flange, RotationMatrix(), 0.0)
    ik.get_mutable_prog().AddQuadraticErrorCost(np.eye(len(q_ref)), q_ref, ik.q())
    for start in starts:
        yield np.asarray(Solve(ik.prog(), start).GetSolution(ik.q()), dtype=float)


@functools.lru_cache(maxsize=8)
def _plant(urdf: str, base_link: str):
    """The Drake plant of a URDF, built once (IK only reads it)."""
    from robots.plant import build_plant

    return build_plant(urdf, base_link)
