"""Ruckig's time-optimal, jerk-limited rest-to-rest motion (time- or phase-synchronised)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import numpy as np
import ruckig

from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.trajectory import PiecewisePolynomial

_SYNCHRONIZATION = {"time": ruckig.Synchronization.Time, "phase": ruckig.Synchronization.Phase}


@dataclass(frozen=True)
class RuckigOptions:
    """Options of :class:`RuckigPlanner`.

    Attributes
    ----------
    synchronization : "time" (every joint ends together; the default) or "phase" (every joint
        also shares its phase timing, which keeps the motion on the straight joint line)
    """

    synchronization: Literal["time", "phase"] = "time"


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
        trajectory = profiles_to_polynomial(result_trajectory.profiles[0], result_trajectory.duration)
        stats = {"calculation_time_s": calculation_s,
                 "independent_min_durations_s": list(result_trajectory.independent_min_durations)}
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)


def profiles_to_polynomial(profiles, duration: float) -> PiecewisePolynomial:
    """Ruckig's per-joint constant-jerk phases as one piecewise cubic on the union of their
    phase boundaries.

    Parameters
    ----------
    profiles : sequence of ruckig.Profile, one per joint (rest start: no brake phases)
    duration : float, s
    """
    phase_ends = [np.cumsum(profile.t) for profile in profiles]
    knots = np.unique(np.concatenate([[0.0, duration], *phase_ends]))
    knots = knots[knots <= duration]
    knots = knots[np.concatenate([[True], np.diff(knots) > 1e-12])]
    knots[-1] = duration
    if len(knots) == 1:
        knots = np.array([0.0, duration])
    coefficients = np.zeros((len(knots) - 1, 4, len(profiles)))
    for joint, (profile, ends) in enumerate(zip(profiles, phase_ends)):
        starts = ends - np.asarray(profile.t)
        p, v, a, j = (np.asarray(x, dtype=float) for x in (profile.p, profile.v, profile.a, profile.j))
        # the phase holding each piece's midpoint: robust to phase ends merged into one knot
        midpoints = (knots[:-1] + knots[1:]) / 2
        phase = np.clip(np.searchsorted(ends, midpoints, side="right"), 0, len(ends) - 1)
        tau = knots[:-1] - starts[phase]
        jp = j[phase]
        coefficients[:, 0, joint] = p[phase] + v[phase] * tau + a[phase] * tau**2 / 2 + jp * tau**3 / 6
        coefficients[:, 1, joint] = v[phase] + a[phase] * tau + jp * tau**2 / 2
        coefficients[:, 2, joint] = (a[phase] + jp * tau) / 2
        coefficients[:, 3, joint] = jp / 6
    return PiecewisePolynomial(knots, coefficients)
