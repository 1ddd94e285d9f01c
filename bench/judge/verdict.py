"""The verdict: what the judge finds on one trajectory, and ``judge`` itself."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bench.judge.collision import check_collision
from bench.judge.kinematic import BOUNDARY_NAMES, RATIO_NAMES, check_boundary, check_samples
from bench.judge.sampling import (CHUNK_SAMPLES, Unusable, evaluate_checked, read_breakpoints, read_duration,
                                  resolution, sample_times)
from bench.judge.torque import TorqueCheck
from methods.problem import Problem
from methods.trajectory import Trajectory

#: every constraint name that can appear in ``Verdict.violated``, in report order
CONSTRAINTS = ("evaluation", "boundary", "position", "collision", "velocity", "acceleration", "jerk", "torque",
               "consistency")


def task_checks(problem: Problem) -> list:
    """The checks on the judge's samples that ``problem`` asks for beyond the kinematic ones:
    each a callable ``(t, x) -> (ratios, findings)`` with the ``names`` of its ratios (torque
    where the problem has torque limits)."""
    return [TorqueCheck(problem)] if problem.torque is not None else []


@dataclass(frozen=True)
class Verdict:
    """The judge's findings on one trajectory.

    Attributes
    ----------
    feasible : bool, every constraint holds
    duration_s : float, the trajectory's duration, s (None if it is not a finite number)
    max_ratio : dict with keys velocity, acceleration, jerk: max over joints and time of
        ``|x| / limit`` in the judge's view (the larger of the method's analytic derivative and
        the finite difference of the next-lower one), and torque (``|tau| / limit``, the judge's
        inverse dynamics) where the problem has torque limits; None where the trajectory could
        not be evaluated
    boundary_error : dict with keys ``position`` (rad: max over joints and both ends of
        ``|q(0) - q_start|`` and ``|q(T) - q_goal|``), ``velocity`` and ``acceleration``
        (dimensionless: max over joints and both ends of ``|qd| / velocity limit`` and
        ``|qdd| / acceleration limit``); None values where the trajectory could not be evaluated
    reasons : list of str, what failed, in words, with the joint (1-based) and the time
    violated : tuple of the violated constraint names, from :data:`CONSTRAINTS`, in that order
    min_clearance_m : m, the smallest signed distance between the robot's collision model and
        the task's obstacles over the motion (negative: the deepest penetration found), above the
        true minimum by at most 0.1 mm or a tenth of itself (``collision``); None without obstacles or
        when the trajectory could not be evaluated
    """

    feasible: bool
    duration_s: float | None
    max_ratio: dict
    boundary_error: dict
    reasons: list
    violated: tuple
    min_clearance_m: float | None = None

    def to_dict(self) -> dict:
        """JSON-serialisable fields for the results store."""
        return {
            "feasible": self.feasible,
            "duration_s": self.duration_s,
            "max_ratio": dict(self.max_ratio),
            "boundary_error": dict(self.boundary_error),
            "reasons": list(self.reasons),
            "violated": list(self.violated),
            "min_clearance_m": self.min_clearance_m,
        }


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
    checks = task_checks(problem)
    ratio_names = RATIO_NAMES + tuple(name for check in checks for name in check.names)
    try:
        duration = read_duration(trajectory)
        times = sample_times(duration, read_breakpoints(trajectory))
        offset = resolution(duration)
        ends = evaluate_checked(trajectory, np.array([0.0, duration]), problem.dof)
        # a jump from rest is seen over the width the judge straddles a breakpoint with
        boundary_error, findings = check_boundary(problem, ends, 2 * offset)
        worst = {name: np.zeros(problem.dof) for name in ratio_names}
        clearance = None

        def evaluate(t: np.ndarray) -> np.ndarray:
            return evaluate_checked(trajectory, t, problem.dof)

        for start in range(0, max(len(times) - 1, 1), CHUNK_SAMPLES):
            t = times[start:start + CHUNK_SAMPLES + 1]
            x = evaluate(t)
            for ratios, chunk_findings in ([check_samples(problem, t, x, evaluate, offset)]
                                           + [check(t, x) for check in checks]):
                for name, ratio in ratios.items():
                    worst[name] = np.maximum(worst[name], ratio)
                _keep_worst(findings, chunk_findings)
            if problem.obstacles:
                chunk_clearance, collision_findings = check_collision(problem, trajectory, t, x)
                _keep_worst(findings, collision_findings)
                if clearance is None or chunk_clearance.minimum < clearance.minimum:
                    clearance = chunk_clearance
    except Unusable as error:
        return Verdict(False, duration, dict.fromkeys(ratio_names), dict.fromkeys(BOUNDARY_NAMES),
                       [f"evaluation: {error}"], ("evaluation",))
    ordered = sorted(findings, key=lambda key: (CONSTRAINTS.index(key[0]), key[1:]))
    violated = tuple(name for name in CONSTRAINTS if any(key[0] == name for key in findings))
    return Verdict(
        feasible=not findings,
        duration_s=duration,
        max_ratio={name: float(np.max(worst[name])) for name in ratio_names},
        boundary_error=boundary_error,
        reasons=[findings[key][1] for key in ordered],
        violated=violated,
        min_clearance_m=None if clearance is None else clearance.minimum,
    )


def _keep_worst(findings: dict, new: dict) -> None:
    """Merge ``new`` findings ``{key: (severity, text)}`` into ``findings``, keeping the more severe."""
    for key, (severity, text) in new.items():
        if key not in findings or severity > findings[key][0]:
            findings[key] = (severity, text)
