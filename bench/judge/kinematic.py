"""The judge's kinematic checks: boundary state, joint range, velocity, acceleration and jerk
limits, and derivative consistency, per joint, on the judge's samples.

Each limit is seen both through the method's analytic derivative and through the finite
difference of the next-lower derivative (the judge's *view*): an acceleration jump shows as a
huge jerk ratio even if the method's ``qddd`` says 0. The rules and their tolerances are
explained in ``docs/judge.md``.
"""

from __future__ import annotations

import numpy as np

from methods.problem import Problem

#: relative tolerance on the velocity, acceleration and jerk limits, the boundary velocity and
#: acceleration (as a fraction of the limit) and on derivative consistency (also of the limit)
RELATIVE_TOLERANCE = 1e-3
#: tolerance on the boundary positions and the joint range, rad
POSITION_TOLERANCE = 1e-6

#: (limit name, derivative symbol, next-lower symbol, unit, next-lower unit) for derivatives 1..3
DERIVATIVES = (
    ("velocity", "qd", "q", "rad/s", "rad"),
    ("acceleration", "qdd", "qd", "rad/s^2", "rad/s"),
    ("jerk", "qddd", "qdd", "rad/s^3", "rad/s^2"),
)
RATIO_NAMES = tuple(d[0] for d in DERIVATIVES)
BOUNDARY_NAMES = ("position", "velocity", "acceleration")


def check_boundary(problem: Problem, ends: np.ndarray) -> tuple[dict, dict]:
    """Boundary errors and findings from ``ends`` (4, 2, dof): the state at t = 0 and t = T."""
    findings = {}
    targets = np.stack([problem.q_start, problem.q_goal])
    position_error = np.abs(ends[0] - targets)  # (2, dof) rad
    velocity = np.abs(ends[1]) / problem.velocity
    acceleration = np.abs(ends[2]) / problem.acceleration
    words = (("starts", "start", "from"), ("ends", "goal", "to"))
    for end, j in np.argwhere(position_error > POSITION_TOLERANCE):
        verb, target_name, _ = words[end]
        findings[("boundary", j, end, 0)] = (
            position_error[end, j],
            f"boundary: joint {j + 1} {verb} at {ends[0, end, j]:.6f} rad, {position_error[end, j]:.3g} rad "
            f"from the {target_name} {targets[end, j]:.6f} rad (tolerance {POSITION_TOLERANCE:g} rad)")
    for order, (ratio, name, unit, impulse) in enumerate(
            ((velocity, "velocity", "rad/s", "acceleration"), (acceleration, "acceleration", "rad/s^2", "jerk")),
            start=1):
        for end, j in np.argwhere(ratio > RELATIVE_TOLERANCE):
            verb, _, preposition = words[end]
            findings[("boundary", j, end, order)] = (
                ratio[end, j],
                f"boundary: joint {j + 1} {verb} with {name} {ends[order, end, j]:.4g} {unit} "
                f"({ratio[end, j]:.3g} x limit) instead of 0: a jump {preposition} rest, i.e. an "
                f"unbounded {impulse}")
    errors = {"position": float(position_error.max()), "velocity": float(velocity.max()),
              "acceleration": float(acceleration.max())}
    return errors, findings


def check_samples(problem: Problem, t: np.ndarray, x: np.ndarray) -> tuple[dict, dict]:
    """Per-joint limit ratios and findings (position, limits, consistency) on samples ``t``.

    Parameters
    ----------
    problem : Problem
    t : (M,) s, increasing
    x : (4, M, dof), q, qd, qdd, qddd at ``t``

    Returns
    -------
    ratios : dict limit name -> (dof,) max over the samples of the judge's view of |x| / limit
    findings : dict (constraint, joint, ...) -> (severity, text) for every violation
    """
    findings = {}
    joints = np.arange(problem.dof)
    limits = (problem.velocity, problem.acceleration, problem.jerk)
    lower, upper = problem.robot.limits.position_lower, problem.robot.limits.position_upper
    outside = np.maximum(x[0] - upper, lower - x[0])  # (M, dof) rad
    at = outside.argmax(axis=0)
    for j in np.flatnonzero(outside[at, joints] > POSITION_TOLERANCE):
        i = at[j]
        bound = f"> upper limit {upper[j]:.6g}" if x[0, i, j] > upper[j] else f"< lower limit {lower[j]:.6g}"
        findings[("position", j)] = (
            outside[i, j],
            f"position limit exceeded on joint {j + 1} at t = {t[i]:.4f} s: {x[0, i, j]:.6g} rad {bound} rad")

    h = np.diff(t)[:, None]  # (M-1, 1) s
    ratios = {}
    for order, (name, symbol, lower_symbol, unit, lower_unit) in enumerate(DERIVATIVES, start=1):
        limit = limits[order - 1]
        analytic = np.abs(x[order]) / limit  # (M, dof)
        at_analytic = analytic.argmax(axis=0)
        worst_analytic = analytic[at_analytic, joints]
        change = np.diff(x[order - 1], axis=0)  # (M-1, dof)
        rate = change / h
        difference = np.abs(rate) / limit
        ends_low = np.minimum(x[order, :-1], x[order, 1:])
        ends_high = np.maximum(x[order, :-1], x[order, 1:])
        excess = np.maximum(np.maximum(ends_low - rate, rate - ends_high), 0.0) / limit
        excess[difference > 1 + RELATIVE_TOLERANCE] = 0.0  # reported as a limit violation instead
        if len(h):
            at_difference = difference.argmax(axis=0)
            worst_difference = difference[at_difference, joints]
            at_excess = excess.argmax(axis=0)
            worst_excess = excess[at_excess, joints]
        else:
            at_difference = at_excess = joints * 0
            worst_difference = worst_excess = np.zeros(problem.dof)
        ratios[name] = np.maximum(worst_analytic, worst_difference)

        for j in np.flatnonzero(ratios[name] > 1 + RELATIVE_TOLERANCE):
            if worst_difference[j] <= worst_analytic[j] * (1 + RELATIVE_TOLERANCE):
                i = at_analytic[j]
                detail = (f"at t = {t[i]:.4f} s: {worst_analytic[j]:.5g} x limit "
                          f"({abs(x[order, i, j]):.4g} {unit} > {limit[j]:.4g} {unit})")
            else:
                i = at_difference[j]
                detail = (f"at t = {(t[i] + t[i + 1]) / 2:.4f} s: {worst_difference[j]:.5g} x limit "
                          f"({lower_symbol} changes by {change[i, j]:.4g} {lower_unit} in {h[i, 0]:.3g} s: "
                          f"{abs(rate[i, j]):.4g} {unit} > {limit[j]:.4g} {unit}; the trajectory's own "
                          f"{symbol} is at most {max(abs(x[order, i, j]), abs(x[order, i + 1, j])):.4g} "
                          f"{unit} there)")
            findings[(name, j)] = (ratios[name][j], f"{name} limit exceeded on joint {j + 1} {detail}")

        for j in np.flatnonzero(worst_excess > RELATIVE_TOLERANCE):
            i = at_excess[j]
            findings[("consistency", j, order)] = (
                worst_excess[j],
                f"consistency: {symbol} disagrees with {lower_symbol} on joint {j + 1} at "
                f"t = {(t[i] + t[i + 1]) / 2:.4f} s: {lower_symbol} changes by {change[i, j]:.4g} {lower_unit} "
                f"in {h[i, 0]:.3g} s ({rate[i, j]:.5g} {unit}), but {symbol} goes from {x[order, i, j]:.5g} "
                f"to {x[order, i + 1, j]:.5g} {unit} (tolerance {RELATIVE_TOLERANCE * limit[j]:.2g} {unit})")
    return ratios, findings
