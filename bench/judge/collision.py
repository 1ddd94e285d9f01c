"""The judge's collision check: the robot's capsules against the task's obstacles, sound between
samples.

On each chunk of the judge's samples, ``robots.clearance.Clearance.certify`` bounds the clearance
everywhere between them from the samples themselves: over half a sample step tau a joint moves at
most ``|qd| tau + |qdd| tau^2/2 + J tau^3/6``, J the largest jerk the judge sees on the chunk (its
analytic jerk, the finite differences of qdd) or the limit, whichever is larger, and a capsule at
most its lever arms times that. Where the bound is not conclusive (or is further below the
smallest sample than the tolerance: :data:`CLEARANCE_TOLERANCE_M`, or a tenth of the clearance
if more) the interval is cut, at the judge's own samples first, then at new times, down to
:data:`RESOLUTION_S`. The motion is collision-free when
the certified bound is positive. The rules and why: ``docs/judge.md#collision``.
"""

from __future__ import annotations

import numpy as np

from bench.judge.sampling import evaluate_checked
from methods.problem import Problem

#: the reported min clearance is within max(CLEARANCE_TOLERANCE_M, CLEARANCE_TOLERANCE_RELATIVE x
#: |min clearance|) above the true minimum over the motion (docs/judge.md#collision), m
CLEARANCE_TOLERANCE_M = 1e-4
CLEARANCE_TOLERANCE_RELATIVE = 0.1
#: intervals this short are not cut further, s
RESOLUTION_S = 1e-9
#: the check starts from every STRIDE-th sample of the judge (and bisects towards the others)
STRIDE = 16


def check_collision(problem: Problem, trajectory, t: np.ndarray, x: np.ndarray):
    """The certified clearance on the samples ``t`` of one chunk, and what it finds.

    Parameters
    ----------
    problem : Problem with obstacles
    trajectory : the trajectory being judged (evaluated between samples where needed)
    t : (M,) s, increasing
    x : (4, M, dof) q, qd, qdd, qddd at ``t``

    Returns
    -------
    clearance : robots.clearance.CurveClearance
    findings : dict (constraint, ...) -> (severity, text): a collision, or clearance not certified
    """
    jerk = np.max(np.abs(x[3]), axis=0)
    if len(t) > 1:
        jerk = np.maximum(jerk, np.max(np.abs(np.diff(x[2], axis=0)) / np.diff(t)[:, None], axis=0))
    third = np.maximum(jerk, problem.jerk)
    result = problem.clearance.certify(
        t, x[:3], lambda s: evaluate_checked(trajectory, s, problem.dof)[:3], third,
        tolerance=CLEARANCE_TOLERANCE_M, relative_tolerance=CLEARANCE_TOLERANCE_RELATIVE,
        resolution=RESOLUTION_S, stride=STRIDE)
    findings = {}
    if result.lower_bound <= 0:
        findings[("collision",)] = (-result.lower_bound, describe(problem, result))
    return result, findings


def describe(problem: Problem, result) -> str:
    """The reason for a collision (or an uncertified clearance), with link, obstacle and time."""
    model = problem.robot.collision
    capsule = model.names[result.capsule]
    link = model.link_name(problem.robot.chain, result.capsule)
    obstacle = problem.obstacles[result.obstacle]
    where = f"{capsule} (on {link}) and obstacle {obstacle.name!r} ({obstacle.describe()})"
    if result.minimum < 0:
        return (f"collision: {where} at t = {result.at:.4f} s, the deepest penetration found: "
                f"{-1000 * result.minimum:.3g} mm")
    return (f"collision: {where} near t = {result.at:.4f} s cannot be told apart: {1000 * result.minimum:.3g} mm "
            f"at the closest sample, but only {1000 * result.lower_bound:.3g} mm is certified between samples "
            f"{RESOLUTION_S:g} s apart")
