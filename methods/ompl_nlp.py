"""``ompl-nlp``: the decoupled pipeline, path first, time second, as MoveIt plans with OMPL.

OMPL's RRT-Connect and shortcutting give a collision-free polyline (:mod:`methods.ompl_path`),
:mod:`methods.path_spline` the clamped B-spline of ``segments`` segments through it (twice as
many where that would cut a corner into an obstacle), certified collision-free, and the NLP over
the time control points only (:func:`methods.nlp_time_law.time_law`: bspline-nlp's formulation
with the path fixed) the jerk-limited time-optimal law along that path. The path never changes
once OMPL has it; ``bspline-nlp`` with ``init = "ompl"`` starts from this solution and searches
path and time together.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

from methods import bspline
from methods.bspline_nlp import BsplineNlpPlanner
from methods.nlp_time_law import ompl_time_law
from methods.ompl_path import OmplOptions
from methods.options import build_options
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem


@dataclass(frozen=True)
class OmplNlpOptions:
    """Options of :class:`OmplNlpPlanner`.

    Attributes
    ----------
    ompl : the OMPL path's options (``methods.ompl_path.OmplOptions``)
    segments : B-spline segments through the path (doubled while the spline cuts into an obstacle)
    samples, margin, solver, tolerance, max_iter : the time law's NLP, as in ``bspline-nlp`` (8
        samples: half bspline-nlp's 16 rows for 0.4-0.7 % of duration; docs/methods.md#ompl-nlp)
    """

    ompl: dict = field(default_factory=dict)
    segments: int = 20
    samples: int = 8
    margin: float = 1e-3
    solver: Literal["auto", "sqp", "ipopt"] = "auto"
    tolerance: float = 1e-9
    max_iter: int = 500


class OmplNlpPlanner:
    """OMPL path, B-spline through it, the NLP's time law along it."""

    name = "ompl-nlp"
    stochastic = True
    Options = OmplNlpOptions
    #: it plans around obstacles: suites without a [[methods]] list skip it
    default_in_suites = False

    def __init__(self, **options):
        self.options = build_options(OmplNlpOptions, options)
        o = self.options
        self.ompl = OmplOptions.from_option(o.ompl)
        # the time law's options, checked as bspline-nlp checks them
        self._nlp = BsplineNlpPlanner(segments=o.segments, samples=o.samples, margin=o.margin, solver=o.solver,
                                      tolerance=o.tolerance, max_iter=o.max_iter).options

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        started = time.perf_counter()
        if problem.is_stationary:
            return stationary_plan(problem, started)
        timed = ompl_time_law(problem, seed, self.ompl, self._nlp)
        if isinstance(timed, str):
            return Plan(None, time.perf_counter() - started, PlanStatus.FAILED, {}, timed)
        trajectory = bspline.ParametricBSplineTrajectory(timed.T, timed.Q)
        return Plan(trajectory, time.perf_counter() - started, PlanStatus.OK, {**timed.stats, "duration_s": trajectory.duration})
