"""bspline-nlp from the decoupled start (``init="ompl"``): the coupled solution made safe.

Phase 2 starts from ``ompl-nlp``'s solution (:func:`methods.nlp_time_law.ompl_time_law`), a
feasible point, so an unconverged search still gives its last iterate. :func:`from_decoupled`
takes that iterate back to the decoupled path where it leaves the joint range; the collision
rows hold only at the collision samples, so where the coupled path, certified between its
samples (:func:`methods.path_spline.certified_clearance`), comes closer to an obstacle than
:data:`PATH_CLEARANCE_M`, it is moved back towards the decoupled one by the largest fraction
of :data:`BACKTRACK` that is clear and re-timed (:func:`methods.nlp_time_law.time_law`). The
result is re-measured onto the limits (:class:`methods.nlp_recheck.Candidate`), and the
decoupled start is kept where it is faster. Measurements:
``docs/methods.md#bspline-nlp-around-obstacles``.
"""

from __future__ import annotations

import numpy as np

from methods.nlp_decision_vector import control_points
from methods.nlp_formulation import NlpShape
from methods.nlp_options import BsplineNlpOptions
from methods.nlp_recheck import Candidate
from methods.nlp_solvers import Solution
from methods.nlp_time_law import TimedSpline, time_law
from methods.path_spline import certified_clearance
from methods.problem import Problem

#: a coupled path must be certified at least this far from the obstacles between its samples, m
PATH_CLEARANCE_M = 1e-4
#: the fractions of the way from the decoupled path to the coupled one tried, largest first
BACKTRACK = (0.75, 0.5, 0.25, 0.1)


def from_decoupled(problem: Problem, shape: NlpShape, decoupled: TimedSpline, solution: Solution, message: str,
                   stats: dict, options: BsplineNlpOptions) -> Candidate:
    """The coupled solution from the decoupled start: a local search from a feasible point, so
    an unconverged phase 2 (``message``) still gives its last iterate, made safe (the decoupled
    path where it leaves the joint range; kept clear between samples, slowed onto the limits),
    and a result slower than the start gives the start (``kept_decoupled``)."""
    stats["converged"] = not message
    T, Q = control_points(problem, shape, solution.x)
    if message and not _inside_joint_range(problem, Q):
        T, Q = decoupled.T, decoupled.Q
    T, Q = _kept_clear(problem, decoupled, T, Q, stats, options)
    found = Candidate.measured(problem, T, Q, solution.solver, solution.status)
    stats["kept_decoupled"] = found.duration > decoupled.stats["duration_s"]
    if stats["kept_decoupled"]:
        found = Candidate.measured(problem, decoupled.T, decoupled.Q, solution.solver, solution.status)
    return found


def _kept_clear(problem: Problem, decoupled: TimedSpline, T: np.ndarray, Q: np.ndarray, stats: dict,
                options: BsplineNlpOptions):
    """(T, Q) if the path Q is certified clear of the obstacles between its samples, else the
    path moved back towards the decoupled one, Q(a) = Q_d + a (Q - Q_d) with the largest a of
    BACKTRACK that is, re-timed by :func:`time_law` (a = 0 is the decoupled solution)."""
    stats["path_clearance_m"] = certified_clearance(problem, Q, PATH_CLEARANCE_M).lower_bound
    if stats["path_clearance_m"] >= PATH_CLEARANCE_M:
        stats["backtrack"] = 1.0
        return T, Q
    for fraction in BACKTRACK:
        moved = decoupled.Q + fraction * (Q - decoupled.Q)
        clearance = certified_clearance(problem, moved, PATH_CLEARANCE_M).lower_bound
        if clearance >= PATH_CLEARANCE_M:
            timed = time_law(problem, moved, options)
            if not isinstance(timed, str):
                stats.update(backtrack=fraction, path_clearance_m=clearance)
                return timed.T, moved
    stats.update(backtrack=0.0, path_clearance_m=certified_clearance(problem, decoupled.Q, PATH_CLEARANCE_M).lower_bound)
    return decoupled.T, decoupled.Q


def _inside_joint_range(problem: Problem, Q: np.ndarray) -> bool:
    """Whether every control point of ``Q`` (n, dof) is inside the joint range (so is the path)."""
    limits = problem.robot.limits
    return bool(np.all((Q >= limits.position_lower) & (Q <= limits.position_upper)))
