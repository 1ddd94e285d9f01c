"""The judge's kinematic checks: boundary state, joint range, velocity, acceleration and jerk
limits, and derivative consistency, per joint, on the judge's samples.

Each limit is seen both through the method's analytic derivative and through the finite
difference of the next-lower derivative (the judge's *view*): an acceleration jump shows as a
huge jerk ratio even if the method's ``qddd`` says 0. A jump from rest at either end is judged
as one at a breakpoint would be, over the judge's resolution; end positions within a tolerance
scaled to each joint's move. Where a derivative seems to disagree with the next-lower one, the
interval is split until it agrees or is as narrow as the judge's resolution, so a smooth
trajectory never fails the consistency check. The rules and their tolerances are explained in
``docs/judge.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods.problem import Problem

#: relative tolerance on the velocity, acceleration and jerk limits (also seen in a jump from
#: rest) and on derivative consistency (as a fraction of the limit); the end positions' tolerance
#: as a fraction of each joint's move
RELATIVE_TOLERANCE = 1e-3
#: tolerance on the boundary positions (at most) and on the joint range, rad
POSITION_TOLERANCE = 1e-6
#: the end positions' tolerance is never below this many units in the last place of the angle
#: (float noise: a joint that does not move must stay put)
POSITION_ULPS = 16
#: most intervals split at once when derivatives seem to disagree (bounds the work on a
#: trajectory whose derivatives disagree everywhere)
MAX_SPLITS = 8192

#: (limit name, derivative symbol, next-lower symbol, unit, next-lower unit) for derivatives 1..3
DERIVATIVES = (
    ("velocity", "qd", "q", "rad/s", "rad"),
    ("acceleration", "qdd", "qd", "rad/s^2", "rad/s"),
    ("jerk", "qddd", "qdd", "rad/s^3", "rad/s^2"),
)
RATIO_NAMES = tuple(d[0] for d in DERIVATIVES)
BOUNDARY_NAMES = ("position", "velocity", "acceleration")


def end_tolerance(problem: Problem) -> np.ndarray:
    """(dof,) rad: how far each joint may end from its start and goal: :data:`RELATIVE_TOLERANCE`
    of its move, at most :data:`POSITION_TOLERANCE`, at least :data:`POSITION_ULPS` float steps."""
    noise = POSITION_ULPS * np.spacing(np.maximum(np.maximum(np.abs(problem.q_start), np.abs(problem.q_goal)), 1.0))
    return np.minimum(POSITION_TOLERANCE, np.maximum(RELATIVE_TOLERANCE * np.abs(problem.displacement), noise))


def check_boundary(problem: Problem, ends: np.ndarray, resolution_s: float) -> tuple[dict, dict]:
    """Boundary errors and findings from ``ends`` (4, 2, dof): the state at t = 0 and t = T.

    A velocity (acceleration) at an end is a jump from rest: over the judge's ``resolution_s``
    (the width it straddles a breakpoint with) it is an acceleration (jerk) of
    ``|value| / resolution_s``, infeasible above the limit.
    """
    findings = {}
    targets = np.stack([problem.q_start, problem.q_goal])
    position_error = np.abs(ends[0] - targets)  # (2, dof) rad
    tolerance = end_tolerance(problem)
    words = (("starts", "start", "from"), ("ends", "goal", "to"))
    for end, j in np.argwhere(position_error > tolerance):
        verb, target_name, _ = words[end]
        findings[("boundary", j, end, 0)] = (
            position_error[end, j],
            f"boundary: joint {j + 1} {verb} at {ends[0, end, j]:.6f} rad, {position_error[end, j]:.3g} rad "
            f"from the {target_name} {targets[end, j]:.6f} rad (tolerance {tolerance[j]:.3g} rad)")
    jumps = ((1, "velocity", "rad/s", problem.acceleration, "acceleration"),
             (2, "acceleration", "rad/s^2", problem.jerk, "jerk"))
    for order, name, unit, next_limit, impulse in jumps:
        seen = np.abs(ends[order]) / (next_limit * resolution_s) if resolution_s > 0 else \
            np.where(ends[order] != 0, np.inf, 0.0)  # (2, dof): the jump's rate / the next limit
        for end, j in np.argwhere(seen > 1 + RELATIVE_TOLERANCE):
            verb, _, preposition = words[end]
            findings[("boundary", j, end, order)] = (
                seen[end, j],
                f"boundary: joint {j + 1} {verb} with {name} {ends[order, end, j]:.4g} {unit} instead of 0: a jump "
                f"{preposition} rest, i.e. an unbounded {impulse} ({seen[end, j]:.3g} x the {impulse} limit over the "
                f"judge's resolution of {resolution_s:.3g} s)")
    errors = {"position": float(position_error.max()),
              "velocity": float((np.abs(ends[1]) / problem.velocity).max()),
              "acceleration": float((np.abs(ends[2]) / problem.acceleration).max())}
    return errors, findings


@dataclass
class _Intervals:
    """Sample intervals [a, b] with the state at both ends and, per derivative order, the
    finite difference of the next-lower derivative (``rate``), its ratio to the limit
    (``difference``) and how far it lies outside the derivative's range at the two ends
    (``excess``, as a ratio to the limit; 0 where ``difference`` is reported as a limit
    violation instead).

    Attributes
    ----------
    a, b : (K,) s
    xa, xb : (4, K, dof)
    rate, difference, excess : (3, K, dof)
    """

    a: np.ndarray
    b: np.ndarray
    xa: np.ndarray
    xb: np.ndarray
    rate: np.ndarray = None
    difference: np.ndarray = None
    excess: np.ndarray = None

    def measure(self, limits: np.ndarray) -> "_Intervals":
        """Fill ``rate``, ``difference`` and ``excess`` (``limits`` (3, dof))."""
        h = (self.b - self.a)[None, :, None]
        self.rate = (self.xb[:3] - self.xa[:3]) / h
        self.difference = np.abs(self.rate) / limits[:, None, :]
        # the distance of the rate from the range [min, max] of the two ends: |rate - middle| - half width
        excess = np.abs(self.rate - (self.xa[1:] + self.xb[1:]) * 0.5)
        excess -= np.abs(self.xa[1:] - self.xb[1:]) * 0.5
        np.maximum(excess, 0.0, out=excess)
        excess /= limits[:, None, :]
        excess[self.difference > 1 + RELATIVE_TOLERANCE] = 0.0  # reported as a limit violation instead
        self.excess = excess
        return self

    def take(self, chosen: np.ndarray) -> "_Intervals":
        """The intervals at the indices ``chosen``."""
        return _Intervals(self.a[chosen], self.b[chosen], self.xa[:, chosen], self.xb[:, chosen],
                          self.rate[:, chosen], self.difference[:, chosen], self.excess[:, chosen])

    def worst(self, name: str, order: int) -> tuple[np.ndarray, np.ndarray]:
        """(dof,) the largest ``name`` ("difference" or "excess") of derivative ``order`` per joint,
        and (dof,) the interval where it is (-inf and 0 without intervals)."""
        values = getattr(self, name)[order - 1]  # (K, dof)
        if not len(values):
            return np.full(values.shape[1], -np.inf), np.zeros(values.shape[1], dtype=int)
        at = values.argmax(axis=0)
        return values[at, np.arange(values.shape[1])], at


def _split(t: np.ndarray, x: np.ndarray, limits: np.ndarray, evaluate, min_width: float):
    """The intervals between samples ``t`` (``x`` (4, M, dof)), those whose derivatives seem to
    disagree split at their middle (evaluated by ``evaluate``) until they agree or are no wider
    than ``min_width`` s.

    Returns
    -------
    parts : list of _Intervals: the intervals between the samples, then the halves of each round
        of splits; a split interval keeps its finite differences (its halves' are at least as
        large) but not its excess, which its halves replace. Nothing wider than ``min_width`` is
        left disagreeing, but for more than :data:`MAX_SPLITS` intervals in one round.
    t_new : (N,) s, and x_new (4, N, dof): the samples added
    """
    intervals = _Intervals(t[:-1], t[1:], x[:, :-1], x[:, 1:]).measure(limits)
    parts, added_t, added_x = [intervals], [np.zeros(0)], [np.zeros((4, 0, x.shape[2]))]
    while evaluate is not None:
        split = np.unique(np.nonzero(intervals.excess > RELATIVE_TOLERANCE)[1])
        split = split[intervals.b[split] - intervals.a[split] > min_width]
        if not len(split):
            break
        worst = intervals.excess[:, split].max(axis=(0, 2))
        split = split[np.argsort(-worst, kind="stable")[:MAX_SPLITS]]
        parents = intervals.take(split)
        intervals.excess[:, split] = 0.0  # its halves have the say
        middle = (parents.a + parents.b) / 2
        by_time = np.argsort(middle, kind="stable")
        x_middle = np.empty((4, len(middle), x.shape[2]))
        x_middle[:, by_time] = evaluate(middle[by_time])  # in time order, as a trajectory may expect
        added_t.append(middle)
        added_x.append(x_middle)
        intervals = _Intervals(np.concatenate([parents.a, middle]), np.concatenate([middle, parents.b]),
                               np.concatenate([parents.xa, x_middle], axis=1),
                               np.concatenate([x_middle, parents.xb], axis=1)).measure(limits)
        parts.append(intervals)
    return parts, np.concatenate(added_t), np.concatenate(added_x, axis=1)


def _worst(parts: list[_Intervals], name: str, order: int):
    """Over ``parts``: (dof,) the largest ``name`` of derivative ``order`` per joint (0 without
    intervals) and, per joint, (part, interval index) where it is."""
    best, where = None, None
    for part in parts:
        values, at = part.worst(name, order)
        if best is None:
            best, where = values, [(part, i) for i in at]
            continue
        for j in np.flatnonzero(values > best):
            best[j], where[j] = values[j], (part, at[j])
    return np.maximum(best, 0.0), where


def check_samples(problem: Problem, t: np.ndarray, x: np.ndarray, evaluate=None,
                  min_width: float = 0.0) -> tuple[dict, dict]:
    """Per-joint limit ratios and findings (position, limits, consistency) on samples ``t``.

    Parameters
    ----------
    problem : Problem
    t : (M,) s, increasing
    x : (4, M, dof), q, qd, qdd, qddd at ``t``
    evaluate : ``evaluate(t) -> (4, K, dof)``, the trajectory at more times: where a derivative
        disagrees with the finite difference of the next-lower one, the judge looks inside the
        interval (None: it does not)
    min_width : s, intervals are not split below this width (the judge's resolution)

    Returns
    -------
    ratios : dict limit name -> (dof,) max over the samples of the judge's view of |x| / limit
    findings : dict (constraint, joint, ...) -> (severity, text) for every violation
    """
    limits = np.stack([problem.velocity, problem.acceleration, problem.jerk])  # (3, dof)
    parts, t_added, x_added = _split(t, x, limits, evaluate, min_width)
    t_all, x_all = (np.concatenate([t, t_added]), np.concatenate([x, x_added], axis=1)) if len(t_added) else (t, x)
    findings = _position_findings(problem, t_all, x_all)
    joints = np.arange(problem.dof)
    ratios = {}
    for order, (name, symbol, lower_symbol, unit, lower_unit) in enumerate(DERIVATIVES, start=1):
        limit = limits[order - 1]
        analytic = np.abs(x_all[order]) / limit  # (M, dof)
        at_analytic = analytic.argmax(axis=0)
        worst_analytic = analytic[at_analytic, joints]
        worst_difference, at_difference = _worst(parts, "difference", order)
        worst_excess, at_excess = _worst(parts, "excess", order)
        ratios[name] = np.maximum(worst_analytic, worst_difference)

        def where(at: tuple, j: int) -> tuple[float, float, float, float, float, float]:
            """(middle time, change of the lower derivative, width, its rate, the derivative at
            both ends) of the interval ``at`` = (part, index), joint ``j``."""
            part, i = at
            a, b = part.a[i], part.b[i]
            return ((a + b) / 2, part.xb[order - 1, i, j] - part.xa[order - 1, i, j], b - a,
                    part.rate[order - 1, i, j], part.xa[order, i, j], part.xb[order, i, j])

        for j in np.flatnonzero(ratios[name] > 1 + RELATIVE_TOLERANCE):
            if worst_difference[j] <= worst_analytic[j] * (1 + RELATIVE_TOLERANCE):
                i = at_analytic[j]
                detail = (f"at t = {t_all[i]:.4f} s: {worst_analytic[j]:.5g} x limit "
                          f"({abs(x_all[order, i, j]):.4g} {unit} > {limit[j]:.4g} {unit})")
            else:
                middle, change, width, rate, start, end = where(at_difference[j], j)
                detail = (f"at t = {middle:.4f} s: {worst_difference[j]:.5g} x limit "
                          f"({lower_symbol} changes by {change:.4g} {lower_unit} in {width:.3g} s: "
                          f"{abs(rate):.4g} {unit} > {limit[j]:.4g} {unit}; the trajectory's own "
                          f"{symbol} is at most {max(abs(start), abs(end)):.4g} {unit} there)")
            findings[(name, j)] = (ratios[name][j], f"{name} limit exceeded on joint {j + 1} {detail}")

        for j in np.flatnonzero(worst_excess > RELATIVE_TOLERANCE):
            middle, change, width, rate, start, end = where(at_excess[j], j)
            findings[("consistency", j, order)] = (
                worst_excess[j],
                f"consistency: {symbol} disagrees with {lower_symbol} on joint {j + 1} at "
                f"t = {middle:.4f} s: {lower_symbol} changes by {change:.4g} {lower_unit} "
                f"in {width:.3g} s ({rate:.5g} {unit}), but {symbol} goes from {start:.5g} "
                f"to {end:.5g} {unit} (tolerance {RELATIVE_TOLERANCE * limit[j]:.2g} {unit})")
    return ratios, findings


def _position_findings(problem: Problem, t: np.ndarray, x: np.ndarray) -> dict:
    """Findings of samples outside the joint range (``x`` (4, M, dof) at ``t`` (M,))."""
    findings = {}
    joints = np.arange(problem.dof)
    lower, upper = problem.robot.limits.position_lower, problem.robot.limits.position_upper
    outside = np.maximum(x[0] - upper, lower - x[0])  # (M, dof) rad
    at = outside.argmax(axis=0)
    for j in np.flatnonzero(outside[at, joints] > POSITION_TOLERANCE):
        i = at[j]
        bound = f"> upper limit {upper[j]:.6g}" if x[0, i, j] > upper[j] else f"< lower limit {lower[j]:.6g}"
        findings[("position", j)] = (
            outside[i, j],
            f"position limit exceeded on joint {j + 1} at t = {t[i]:.4f} s: {x[0, i, j]:.6g} rad {bound} rad")
    return findings
