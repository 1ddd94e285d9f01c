"""The judge: the single source of truth for every number trajbench reports.

It trusts nothing a method says about its own trajectory. It samples the trajectory densely
(uniform steps of at most :data:`MAX_STEP_S` plus both sides of every breakpoint) and checks,
per joint:

- the limits on velocity, acceleration and jerk, each seen both through the method's analytic
  derivative and through the finite difference of the next-lower derivative (the judge's
  *view*): the mean of ``qddd`` over a sample interval is ``(qdd(t2) - qdd(t1)) / (t2 - t1)``,
  which can never exceed the true jerk, so an acceleration jump shows as a huge jerk ratio (an
  unbounded jerk) even if the method's ``qddd`` says 0;
- the boundary state: q(0) = q_start and q(T) = q_goal, zero velocity and acceleration at both
  ends (a rest-to-rest motion that starts with an acceleration jumps from rest: an unbounded
  jerk);
- derivative consistency: over every sample interval the finite difference of each derivative
  must lie within the range of the next derivative at the interval's two ends (the mean value
  theorem for a derivative that is monotone between samples), so a ``qddd`` that says half the
  true jerk is caught. An interval whose finite difference already exceeds the limit is
  reported under that limit, not here;
- the joint position range;
- that the trajectory can be evaluated at all: a non-finite or negative duration, values of the
  wrong shape, NaN or inf, or an ``evaluate`` that raises make an infeasible verdict with the
  reason; the judge never raises for a bad trajectory.

Each ratio is reported exactly; a constraint is violated when its ratio exceeds
``1 + RELATIVE_TOLERANCE``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods.problem import Problem
from methods.trajectory import Trajectory

#: relative tolerance on the velocity, acceleration and jerk limits, the boundary velocity and
#: acceleration (as a fraction of the limit) and on derivative consistency (also of the limit)
RELATIVE_TOLERANCE = 1e-3
#: tolerance on the boundary positions and the joint range, rad
POSITION_TOLERANCE = 1e-6
#: largest step of the uniform sampling, s
MAX_STEP_S = 1e-3
#: distance of the two samples on either side of a breakpoint, s. Large enough that float noise
#: in a continuous derivative (~1e-12 of its size) changes its finite difference by far less
#: than the tolerance; small enough that a jump shows: a jump in qdd of more than
#: jerk limit * 2e-6 s exceeds the jerk limit.
BREAKPOINT_OFFSET_S = 1e-6
#: samples closer than this to the previous sample are dropped, s
MIN_SPACING_S = BREAKPOINT_OFFSET_S / 2
#: the judge refuses longer trajectories (no rest-to-rest arm motion takes an hour), s
MAX_DURATION_S = 3600.0
#: samples evaluated at once (bounds the memory for long trajectories)
CHUNK_SAMPLES = 1 << 16

#: every constraint name that can appear in ``Verdict.violated``, in report order
CONSTRAINTS = ("evaluation", "boundary", "position", "velocity", "acceleration", "jerk", "consistency")

#: (limit name, derivative symbol, next-lower symbol, unit, next-lower unit) for derivatives 1..3
_DERIVATIVES = (
    ("velocity", "qd", "q", "rad/s", "rad"),
    ("acceleration", "qdd", "qd", "rad/s^2", "rad/s"),
    ("jerk", "qddd", "qdd", "rad/s^3", "rad/s^2"),
)
_RATIO_NAMES = tuple(d[0] for d in _DERIVATIVES)
_BOUNDARY_NAMES = ("position", "velocity", "acceleration")


@dataclass(frozen=True)
class Verdict:
    """The judge's findings on one trajectory.

    Attributes
    ----------
    feasible : bool, every constraint holds
    duration_s : float, the trajectory's duration, s (None if it is not a finite number)
    max_ratio : dict with keys velocity, acceleration, jerk: max over joints and time of
        ``|x| / limit`` in the judge's view (the larger of the method's analytic derivative and
        the finite difference of the next-lower one); None where the trajectory could not be
        evaluated
    boundary_error : dict with keys ``position`` (rad: max over joints and both ends of
        ``|q(0) - q_start|`` and ``|q(T) - q_goal|``), ``velocity`` and ``acceleration``
        (dimensionless: max over joints and both ends of ``|qd| / velocity limit`` and
        ``|qdd| / acceleration limit``); None values where the trajectory could not be evaluated
    reasons : list of str, what failed, in words, with the joint (1-based) and the time
    violated : tuple of the violated constraint names, from :data:`CONSTRAINTS`, in that order
    """

    feasible: bool
    duration_s: float | None
    max_ratio: dict
    boundary_error: dict
    reasons: list
    violated: tuple

    def to_dict(self) -> dict:
        """JSON-serialisable fields for the results store."""
        return {
            "feasible": self.feasible,
            "duration_s": self.duration_s,
            "max_ratio": dict(self.max_ratio),
            "boundary_error": dict(self.boundary_error),
            "reasons": list(self.reasons),
            "violated": list(self.violated),
        }


class _Unusable(Exception):
    """The trajectory cannot be judged; the message says why."""


def judge(problem: Problem, trajectory: Trajectory) -> Verdict:
    """Judge ``trajectory`` as a solution of ``problem``.

    Parameters
    ----------
    problem : Problem, whose limits and joint range apply
    trajectory : Trajectory (anything with ``duration``, ``breakpoints`` and ``evaluate``)

    Returns
    -------
    Verdict; never raises for a bad trajectory (the verdict is infeasible with the reason).
    """
    duration = None
    try:
        duration = _duration(trajectory)
        times = sample_times(duration, _breakpoints(trajectory))
        ends = _evaluate(trajectory, np.array([0.0, duration]), problem.dof)
        boundary_error, findings = _boundary(problem, ends)
        worst = {name: np.zeros(problem.dof) for name in _RATIO_NAMES}
        for start in range(0, max(len(times) - 1, 1), CHUNK_SAMPLES):
            t = times[start:start + CHUNK_SAMPLES + 1]
            ratios, chunk_findings = _inspect(problem, t, _evaluate(trajectory, t, problem.dof))
            for name in _RATIO_NAMES:
                worst[name] = np.maximum(worst[name], ratios[name])
            for key, (severity, text) in chunk_findings.items():
                if key not in findings or severity > findings[key][0]:
                    findings[key] = (severity, text)
    except _Unusable as error:
        return Verdict(False, duration, dict.fromkeys(_RATIO_NAMES), dict.fromkeys(_BOUNDARY_NAMES),
                       [f"evaluation: {error}"], ("evaluation",))
    ordered = sorted(findings, key=lambda key: (CONSTRAINTS.index(key[0]), key[1:]))
    violated = tuple(name for name in CONSTRAINTS if any(key[0] == name for key in findings))
    return Verdict(
        feasible=not findings,
        duration_s=duration,
        max_ratio={name: float(np.max(worst[name])) for name in _RATIO_NAMES},
        boundary_error=boundary_error,
        reasons=[findings[key][1] for key in ordered],
        violated=violated,
    )


def sample_times(duration: float, breakpoints: np.ndarray) -> np.ndarray:
    """The judge's sample times: uniform with step <= :data:`MAX_STEP_S` from 0 to ``duration``,
    plus ``b -+ BREAKPOINT_OFFSET_S`` for every breakpoint ``b`` inside, no two closer than
    :data:`MIN_SPACING_S` (both ends always kept).

    Parameters
    ----------
    duration : float >= 0, s
    breakpoints : (K,) s

    Returns
    -------
    (M,) s, increasing, ``[0, ..., duration]`` (just ``[0]`` for a zero duration)
    """
    if duration == 0:
        return np.zeros(1)
    grid = np.linspace(0.0, duration, int(np.ceil(duration / MAX_STEP_S)) + 1)
    sides = np.concatenate([breakpoints - BREAKPOINT_OFFSET_S, breakpoints + BREAKPOINT_OFFSET_S])
    sides = sides[(sides >= MIN_SPACING_S) & (sides <= duration - MIN_SPACING_S)]
    t = np.unique(np.concatenate([grid, sides]))
    keep = np.diff(t, prepend=-np.inf) >= MIN_SPACING_S
    keep[-1] = True
    return t[keep]


def _duration(trajectory) -> float:
    try:
        duration = float(trajectory.duration)
    except Exception as error:  # the judge must survive any bad trajectory
        raise _Unusable(f"cannot read the duration: {type(error).__name__}: {error}") from None
    if not np.isfinite(duration):
        raise _Unusable(f"the duration is {duration} s, not a finite number")
    if duration < 0:
        raise _Unusable(f"the duration is {duration:.6g} s, negative")
    if duration > MAX_DURATION_S:
        raise _Unusable(f"the duration is {duration:.6g} s, longer than the judge accepts "
                        f"({MAX_DURATION_S:.0f} s)")
    return duration


def _breakpoints(trajectory) -> np.ndarray:
    try:
        breakpoints = np.asarray(getattr(trajectory, "breakpoints", ()), dtype=float).ravel()
    except Exception as error:  # the judge must survive any bad trajectory
        raise _Unusable(f"cannot read the breakpoints: {type(error).__name__}: {error}") from None
    if not np.all(np.isfinite(breakpoints)):
        raise _Unusable("the breakpoints contain NaN or inf")
    return breakpoints


def _evaluate(trajectory, t: np.ndarray, dof: int) -> np.ndarray:
    """``trajectory.evaluate(t)`` checked: (4, M, dof) finite floats, or _Unusable saying why."""
    try:
        values = tuple(trajectory.evaluate(t.copy()))  # a copy: the judge's samples stay its own
    except Exception as error:  # the judge must survive any bad trajectory
        raise _Unusable(f"trajectory.evaluate raised {type(error).__name__}: {error}") from None
    symbols = ("q",) + tuple(d[1] for d in _DERIVATIVES)
    if len(values) != 4:
        raise _Unusable(f"trajectory.evaluate returned {len(values)} arrays, expected 4 (q, qd, qdd, qddd)")
    arrays = []
    for symbol, value in zip(symbols, values):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise _Unusable(f"trajectory.evaluate returned a {symbol} that is not numeric: {error}") from None
        if array.shape != (len(t), dof):
            raise _Unusable(f"trajectory.evaluate returned {symbol} of shape {array.shape}, "
                            f"expected {(len(t), dof)}")
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            i, j = bad[0]
            raise _Unusable(f"trajectory.evaluate returned {array[i, j]} in {symbol} on joint {j + 1} "
                            f"at t = {t[i]:.4f} s")
        arrays.append(array)
    return np.stack(arrays)


def _boundary(problem: Problem, ends: np.ndarray) -> tuple[dict, dict]:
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


def _inspect(problem: Problem, t: np.ndarray, x: np.ndarray) -> tuple[dict, dict]:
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
    for order, (name, symbol, lower_symbol, unit, lower_unit) in enumerate(_DERIVATIVES, start=1):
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
