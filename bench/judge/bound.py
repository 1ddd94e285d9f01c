"""The certified lower bound on the duration of a rest-to-rest motion under box limits."""

from __future__ import annotations

import numpy as np
import ruckig

from bench.judge.kinematic import RELATIVE_TOLERANCE
from methods.problem import Problem


def per_joint_minimum_durations(problem: Problem) -> np.ndarray:
    """Each joint's own time-optimal jerk-limited rest-to-rest duration.

    Under box limits on velocity, acceleration and jerk the joints are decoupled, so no
    trajectory can be faster than the slowest joint alone. Ruckig computes these profiles
    exactly.

    Returns
    -------
    (dof,) s

    Raises
    ------
    ValueError
        when Ruckig finds no profile (e.g. a valid but tiny limit outside its numerical range)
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
    try:
        result = ruckig.Ruckig(problem.dof).calculate(inp, trajectory)
    except ruckig.RuckigError as error:
        raise ValueError(f"Ruckig found no per-joint profile ({_first_line(error)}); a limit may be too "
                         "small or too large for its numerics") from None
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise ValueError(f"Ruckig found no per-joint profile: {result.name}")
    return np.asarray(trajectory.independent_min_durations, dtype=float)


def lower_bound(problem: Problem) -> float:
    """Certified minimum duration, s: ``max_j T_j*`` over the per-joint optimal durations."""
    return float(np.max(per_joint_minimum_durations(problem), initial=0.0))


def _first_line(error: Exception) -> str:
    """The first non-empty line of Ruckig's message, without its tag and its dump of the input."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[0].removeprefix("[ruckig] ").removesuffix(" input:") if lines else type(error).__name__


#: how far below the certified bound a judge-feasible duration can fall, relative: the judge
#: accepts limits exceeded by its tolerance (a time scale of 1 / (1 + tol)) and end positions
#: within tol of each joint's move (a move shorter by tol), together at most 2 tol
BOUND_TOLERANCE = 2 * RELATIVE_TOLERANCE


def below_bound(duration_s: float, bound_s: float) -> bool:
    """Whether a judge-feasible duration (s) is below the certified bound (s) by more than the
    judge's tolerances allow: a defect of the judge or of the bound, never a result."""
    return duration_s < bound_s * (1 - BOUND_TOLERANCE)
