"""The paper's published solution (Table 3), rebuilt and returned as a trajectory (``paper-table3``).

Table 3 lists the 8 path points V1..V8 (rad, rounded to 0.01) and their times (s) of the
paper's best result (3.7341 s, Table 4, exp. 1). The trajectory is rebuilt exactly as
``bspline-ga-paper`` builds its individuals: eq. (9) interpolates the path points and the path
times into 10 control points each (reading of eq. (9): :class:`methods.ga_layouts.PathPointLayout`),
joint by joint. V1 and V8 are the rounded start and goal: the problem's exact q_start and
q_goal replace them, the interior points are the published ones. The result is judged like any
method; it exists only for the paper's task, so another problem gets a FAILED plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from methods.bspline import ParametricBSplineTrajectory
from methods.ga_layouts import interpolate_path_points
from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.problem import Problem

#: Table 3: path points V1..V8 (rows), joints 1..6 (columns), rad
PATH_POINTS = np.array([
    [0.52, 0.00, 2.09, 1.05, 1.57, 1.05],
    [0.37, 0.47, 1.47, 0.27, 1.10, 0.74],
    [0.18, 1.03, 0.73, -0.66, 0.55, 0.36],
    [0.08, 1.32, 0.34, -1.15, 0.25, 0.17],
    [0.04, 1.45, 0.17, -1.36, 0.12, 0.08],
    [0.01, 1.53, 0.05, -1.50, 0.04, 0.03],
    [0.00, 1.56, 0.01, -1.56, 0.00, 0.00],
    [0.00, 1.57, 0.00, -1.57, 0.00, 0.00],
])
#: Table 3: the times of V1..V8, s
PATH_TIMES = np.array([0.0, 0.64, 1.42, 2.03, 2.47, 2.89, 3.28, 3.73])
#: largest difference between the problem's start/goal and V1/V8 accepted as the paper's task, rad
TASK_TOLERANCE = 0.01


@dataclass(frozen=True)
class PaperTable3Options:
    """``paper-table3`` has no options."""


class PaperTable3Planner:
    """The paper's Table 3 solution as published, for the paper's task only."""

    name = "paper-table3"
    stochastic = False
    default_in_suites = False
    Options = PaperTable3Options

    def __init__(self, **options):
        self.options = build_options(self.Options, options)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        if problem.dof != PATH_POINTS.shape[1]:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {},
                        f"the published solution (Table 3) has {PATH_POINTS.shape[1]} joints, "
                        f"the problem {problem.dof}")
        offset = max(np.max(np.abs(problem.q_start - PATH_POINTS[0])), np.max(np.abs(problem.q_goal - PATH_POINTS[-1])))
        if offset > TASK_TOLERANCE:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {"offset_rad": float(offset)},
                        "the published solution (Table 3) exists only for the paper's task: start or goal "
                        f"differs from V1 / V8 by {offset:.3g} rad (> {TASK_TOLERANCE} rad)")
        points = PATH_POINTS.copy()
        points[0], points[-1] = problem.q_start, problem.q_goal
        T = interpolate_path_points(PATH_TIMES)
        Q = interpolate_path_points(points.T).T
        try:
            trajectory = ParametricBSplineTrajectory(T, Q)
        except ValueError as error:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {}, str(error))
        stats = {"path_points_rad": points.tolist(), "path_times_s": PATH_TIMES.tolist(),
                 "time_control_points_s": T.tolist()}
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)
