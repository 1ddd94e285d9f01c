"""The time-optimal law of a fixed B-spline path (:func:`time_law`) and the decoupled pipeline
around obstacles (:func:`ompl_time_law`: OMPL's path, the B-spline through it, its time law).

:func:`time_law` is bspline-nlp's NLP with the path's control points as parameters and only the
time increments free: the same phases, solvers, margin and re-check onto the limits
(:mod:`methods.nlp_phases`, :mod:`methods.nlp_recheck`). :func:`ompl_time_law` is ``ompl-nlp``
(:mod:`methods.ompl_nlp`) and the start of ``bspline-nlp`` with ``init="ompl"``; both return a
:class:`TimedSpline`, or why not in words. Measurements: ``docs/methods.md#ompl-nlp``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from methods.nlp_decision_vector import control_points
from methods.nlp_formulation import NlpShape
from methods.nlp_options import BsplineNlpOptions
from methods.nlp_phases import Run, cached_solvers
from methods.nlp_recheck import Candidate
from methods.ompl_path import OmplOptions, PathFailure, plan_path
from methods.path_spline import SplineFailure, smooth_path
from methods.problem import Problem


@dataclass(frozen=True)
class TimedSpline:
    """A B-spline path and its time law: T (n,) s, Q (n, dof) rad, its duration (s), and what
    made them."""

    T: np.ndarray
    Q: np.ndarray
    duration: float
    stats: dict


def time_law(problem: Problem, Q: np.ndarray, options: BsplineNlpOptions) -> TimedSpline | str:
    """The shortest time law of the fixed path with joint control points ``Q`` (n, dof) under the
    problem's limits: the NLP over the time increments only (both phases, the same solvers and
    margin as bspline-nlp). Returns why not, in words, if it fails."""
    shape = NlpShape(problem.dof, len(Q) - 3, options.samples, False, joint_space=True, fixed_path=True)
    solvers, fresh = cached_solvers(shape, problem, options)
    run = Run(solvers, problem, options, built_now=fresh, path=Q[3:-3] - problem.q_start)
    start_point = run.common_time_start()
    if isinstance(start_point, str):
        return start_point
    # from the tilted phase-1 optimum, without its multipliers: IPOPT's warm start took 300
    # iterations where a cold one takes 40 (docs/methods.md#ompl-nlp)
    solution, message = run.phase("free_time", lambda solver: start_point(solver)[:1])
    if message:
        return message
    T, _ = control_points(problem, shape, solution.x, run.path)
    found = Candidate.measured(problem, T, Q, solution.solver, solution.status)
    return TimedSpline(found.T, Q, found.duration, {**run.finish(), "solver": solution.solver,
                                                    "status": solution.status, **found.checks})


def ompl_time_law(problem: Problem, seed: int, ompl: OmplOptions, options: BsplineNlpOptions) -> TimedSpline | str:
    """``ompl-nlp``: OMPL's path for ``seed``, the B-spline through it (``options.segments``
    segments, or 2, 4, ... times as many), and its time law. Returns why not, in words."""
    started = time.perf_counter()
    try:
        path = plan_path(problem, seed, ompl)
        spline = smooth_path(problem, path.waypoints, ompl.margin_m / 2, segments=options.segments)
    except (PathFailure, SplineFailure) as error:
        return str(error)
    path_time = time.perf_counter() - started
    timed = time_law(problem, spline.control_points, options)
    if isinstance(timed, str):
        return f"the time law of the OMPL path failed: {timed}"
    stats = {**path.stats, "spline_time_s": path_time - path.stats["path_time_s"], "segments": spline.segments,
             "path_clearance_m": None if spline.clearance is None else spline.clearance.lower_bound,
             "time_law": timed.stats, "duration_s": timed.duration}
    return TimedSpline(timed.T, timed.Q, timed.duration, stats)
