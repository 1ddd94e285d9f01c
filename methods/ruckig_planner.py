"""Ruckig's time-optimal, jerk-limited rest-to-rest motion (time- or phase-synchronised).

Ruckig knows no torque limits. With ``torque = "scale"`` and a problem that has them, the
jerk-limited optimum is slowed uniformly by the smallest factor that fits the torques
(:mod:`methods.torque_scaling`, on :data:`TORQUE_STEP_S` samples and the phase boundaries): what a
practitioner does today. With ``"ignore"`` (the default) the judge reports the violations.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
import ruckig

from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.torque_scaling import gravity_violation, torque_time_scale
from methods.trajectory import PiecewisePolynomial, TimeScaled

_SYNCHRONIZATION = {"time": ruckig.Synchronization.Time, "phase": ruckig.Synchronization.Phase}

#: step of the samples the torque scale is computed on, s (plus every phase boundary)
TORQUE_STEP_S = 2e-4
#: the torque scale is raised by this relative amount against rounding
_TORQUE_SLACK = 1e-9


@dataclass(frozen=True)
class RuckigOptions:
    """Options of :class:`RuckigPlanner`.

    Attributes
    ----------
    synchronization : "time" (every joint ends together; the default) or "phase" (every joint
        also shares its phase timing, which keeps the motion on the straight joint line)
    torque : "ignore" (the default: the motion ignores torque limits) or "scale" (slowed
        uniformly until it meets the problem's torque limits, if it has any)
    """

    synchronization: Literal["time", "phase"] = "time"
    torque: Literal["ignore", "scale"] = "ignore"


class RuckigPlanner:
    """Jerk-limited time-optimal point-to-point motion by Ruckig (Berscheid & Kroeger 2021)."""

    name = "ruckig"
    stochastic = False
    Options = RuckigOptions

    def __init__(self, **options):
        self.options = build_options(RuckigOptions, options)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        inp = ruckig.InputParameter(problem.dof)
        inp.current_position = problem.q_start
        inp.target_position = problem.q_goal
        inp.max_velocity = problem.velocity
        inp.max_acceleration = problem.acceleration
        inp.max_jerk = problem.jerk
        inp.synchronization = _SYNCHRONIZATION[self.options.synchronization]
        result_trajectory = ruckig.Trajectory(problem.dof)
        solve_start = time.perf_counter()
        result = ruckig.Ruckig(problem.dof).calculate(inp, result_trajectory)
        calculation_s = time.perf_counter() - solve_start
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {"result": str(result)},
                        f"Ruckig returned {result}")
        trajectory = RuckigTrajectory(result_trajectory)
        stats = {"calculation_time_s": calculation_s,
                 "independent_min_durations_s": list(result_trajectory.independent_min_durations)}
        if self.options.torque == "scale" and problem.torque is not None and trajectory.duration > 0:
            factor, message = torque_scale(problem, trajectory)
            stats["torque_scale"] = factor
            if message:
                return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, message)
            if factor > 1.0:
                trajectory = TimeScaled(trajectory, factor)
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)


def torque_scale(problem: Problem, trajectory) -> tuple[float, str]:
    """The factor >= 1 that slows ``trajectory`` onto the problem's torque limits, and "" (or
    None and why there is none: gravity alone over a limit)."""
    t = np.union1d(np.linspace(0.0, trajectory.duration, int(np.ceil(trajectory.duration / TORQUE_STEP_S)) + 1),
                   trajectory.polynomial.knots)
    q, qd, qdd, _ = trajectory.evaluate(t)
    dynamics = problem.inverse_dynamics()
    gravity = dynamics(q, None, None)
    factor = float(torque_time_scale(gravity, dynamics(q, qd, qdd, gravity=False), problem.torque))
    if not np.isfinite(factor):
        ratio = np.max(np.abs(gravity) / problem.torque, axis=1)
        return None, gravity_violation(gravity, problem.torque, f" at t = {t[np.argmax(ratio)]:.4f} s")
    return max(1.0, factor * (1.0 + _TORQUE_SLACK)), ""


class RuckigTrajectory:
    """Ruckig's own result as a :class:`~methods.trajectory.Trajectory`.

    Ruckig's trajectory is complete once ``calculate`` returns; its piecewise-cubic form (what
    ``evaluate`` and ``breakpoints`` read) is built on first use, so that the planning time is
    Ruckig's, not that of a change of representation (~0.1 ms, the same for every use).

    Parameters
    ----------
    trajectory : ruckig.Trajectory, from a rest-to-rest ``Ruckig.calculate``
    """

    def __init__(self, trajectory):
        self._trajectory = trajectory
        self.duration = float(trajectory.duration)

    @functools.cached_property
    def polynomial(self) -> PiecewisePolynomial:
        return profiles_to_polynomial(self._trajectory.profiles[0], self.duration)

    @property
    def breakpoints(self) -> np.ndarray:
        return self.polynomial.breakpoints

    def evaluate(self, t):
        return self.polynomial.evaluate(t)

    def __reduce__(self):  # ruckig.Trajectory does not pickle; its polynomial does
        return PiecewisePolynomial, (self.polynomial.knots, self.polynomial.coefficients)


def profiles_to_polynomial(profiles, duration: float) -> PiecewisePolynomial:
    """Ruckig's per-joint constant-jerk phases as one piecewise cubic on the union of their
    phase boundaries.

    Parameters
    ----------
    profiles : sequence of ruckig.Profile, one per joint (rest start: no brake phases)
    duration : float, s
    """
    phase_times = np.array([profile.t for profile in profiles])  # (dof, 7) s
    p, v, a = (np.array([getattr(profile, x) for profile in profiles]) for x in "pva")  # (dof, 8)
    j = np.array([profile.j for profile in profiles])  # (dof, 7)
    ends = np.cumsum(phase_times, axis=1)
    knots = np.unique(np.concatenate(([0.0, duration], ends.ravel())))
    knots = knots[knots <= duration]
    knots = knots[np.concatenate(([True], np.diff(knots) > 1e-12))]
    knots[-1] = duration
    if len(knots) == 1:
        knots = np.array([0.0, duration])
    # the phase holding each piece's midpoint: robust to phase ends merged into one knot
    midpoints = (knots[:-1] + knots[1:]) / 2
    phase = np.minimum((ends[:, None, :] <= midpoints[None, :, None]).sum(axis=2), ends.shape[1] - 1)
    rows = np.arange(len(profiles))[:, None]
    tau = knots[:-1] - (ends - phase_times)[rows, phase]  # (dof, K) time into the phase
    pp, vp, ap, jp = p[rows, phase], v[rows, phase], a[rows, phase], j[rows, phase]
    coefficients = np.stack([
        pp + tau * (vp + tau * (ap / 2 + tau * jp / 6)),
        vp + tau * (ap + tau * jp / 2),
        (ap + jp * tau) / 2,
        jp / 6,
    ], axis=1)  # (dof, 4, K)
    return PiecewisePolynomial(knots, coefficients.transpose(2, 1, 0))
