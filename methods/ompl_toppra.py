"""``ompl-toppra``: the MoveIt-style pipeline with TOPP-RA's time law (velocity and acceleration only).

OMPL's RRT-Connect and shortcutting give a collision-free polyline (:mod:`methods.ompl_path`),
:mod:`methods.path_spline` a collision-free clamped B-spline through it, and TOPP-RA the fastest
timing of that curve under the velocity and acceleration limits (:mod:`methods.toppra_planner`,
on the curve sampled ``samples_per_segment`` times a segment). TOPP-RA has no jerk limit, so the
judge rejects it for jerk: it is the velocity/acceleration reference of the decoupled pipeline.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from methods.ompl_path import OmplOptions, PathFailure, plan_path
from methods.options import build_options, check_ranges
from methods.path_spline import SplineFailure, smooth_path
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem
from methods.toppra_planner import GRIDPOINTS, ToppraPlanner


@dataclass(frozen=True)
class OmplToppraOptions:
    """Options of :class:`OmplToppraPlanner`.

    Attributes
    ----------
    ompl : the OMPL path's options (``methods.ompl_path.OmplOptions``: time_budget_s, range_rad,
        margin_m), e.g. ``{ time_budget_s = 2.0 }``
    samples_per_segment : points of the B-spline per segment handed to TOPP-RA as waypoints
    gridpoints : TOPP-RA's grid intervals (the waypoints are added to the grid)
    """

    ompl: dict = field(default_factory=dict)
    samples_per_segment: int = 8
    gridpoints: int = 100


class OmplToppraPlanner:
    """OMPL path, B-spline through it, TOPP-RA along it."""

    name = "ompl-toppra"
    stochastic = True
    Options = OmplToppraOptions
    #: it plans around obstacles: suites without a [[methods]] list (none of whose tasks have any) skip it
    default_in_suites = False

    def __init__(self, **options):
        self.options = build_options(OmplToppraOptions, options)
        self.ompl = OmplOptions.from_option(self.options.ompl)
        # samples_per_segment: TOPP-RA's waypoints (each joins its grid) per B-spline segment
        check_ranges(self.options, {"samples_per_segment": (1, 1024), "gridpoints": GRIDPOINTS})

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        started = time.perf_counter()
        if problem.is_stationary:
            return stationary_plan(problem, started)
        try:
            path = plan_path(problem, seed, self.ompl)
            spline = smooth_path(problem, path.waypoints, self.ompl.margin_m / 2)
        except (PathFailure, SplineFailure) as error:
            return Plan(None, time.perf_counter() - started, PlanStatus.FAILED, {}, str(error))
        timed = ToppraPlanner(path=spline.points(self.options.samples_per_segment).tolist(),
                              gridpoints=self.options.gridpoints).plan(problem)
        stats = {**path.stats, "segments": spline.segments,
                 "path_clearance_m": None if spline.clearance is None else spline.clearance.minimum, **timed.stats}
        return Plan(timed.trajectory, time.perf_counter() - started, timed.status, stats, timed.message)
