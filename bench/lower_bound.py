"""The certified lower bound on the duration of a rest-to-rest motion under box limits."""

from __future__ import annotations

import numpy as np
import ruckig

from methods.problem import Problem


def per_joint_minimum_durations(problem: Problem) -> np.ndarray:
    """Each joint's own time-optimal jerk-limited rest-to-rest duration.

    Under box limits on velocity, acceleration and jerk the joints are decoupled, so no
    trajectory can be faster than the slowest joint alone. Ruckig computes these profiles
    exactly.

    Returns
    -------
    (dof,) s
    """
    # Deliberately not shared with methods/ruckig_planner.py: the bound must not carry a
    # contestant's code (tests cross-check it against the GA's independent closed form).
    inp = ruckig.InputParameter(problem.dof)
    inp.current_position = problem.q_start
    inp.target_position = problem.q_goal
    inp.max_velocity = problem.velocity
    inp.max_acceleration = problem.acceleration
    inp.max_jerk = problem.jerk
    trajectory = ruckig.Trajectory(problem.dof)
    result = ruckig.Ruckig(problem.dof).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"Ruckig could not compute the per-joint bound: {result}")
    return np.asarray(trajectory.independent_min_durations, dtype=float)


def lower_bound(problem: Problem) -> float:
    """Certified minimum duration, s: ``max_j T_j*`` over the per-joint optimal durations."""
    return float(np.max(per_joint_minimum_durations(problem), initial=0.0))
