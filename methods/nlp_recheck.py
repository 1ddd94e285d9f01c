"""bspline-nlp's solutions re-measured between the samples and slowed onto the limits they exceed.

The NLP imposes its limits only at ``samples`` u per segment (and the torques at
``torque_samples``). :func:`onto_exact_limits` re-measures the velocity, acceleration and jerk
maxima (:mod:`methods.spline_maxima`, on :data:`EXACT_CHECK_SAMPLES` u per segment,
Newton-refined) and :func:`onto_torque_limits` the torques (on :data:`TORQUE_CHECK_SAMPLES`,
:mod:`methods.torque_scaling`); where a limit is exceeded, the time law is slowed uniformly just
onto it. :class:`Candidate` is one solution so re-measured, as the planner compares and returns
it. Why the grids: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods import bspline, spline_maxima
from methods.nlp_decision_vector import control_points
from methods.nlp_formulation import NlpShape
from methods.nlp_solvers import Solution
from methods.problem import Problem
from methods.torque_scaling import PopulationTorque

#: u grid per segment of the solution's re-check of its maxima (8, the fitness's grid, missed a
#: jerk hump of a segment whose time law nearly stalls: 3 % over the limit, judged)
EXACT_CHECK_SAMPLES = 64
#: u samples per segment of the solution's torque re-check (the torques are imposed at ``samples``)
TORQUE_CHECK_SAMPLES = 256


@dataclass(frozen=True)
class Candidate:
    """One phase-2 solution as a trajectory's control points, re-measured with its exact maxima
    (and, under torque limits, densely for the torques), slowed onto any limit it exceeds."""

    T: np.ndarray
    Q: np.ndarray
    duration: float
    exact_check: dict
    torque_check: dict | None
    solver: str
    status: str

    @classmethod
    def of(cls, problem: Problem, shape: NlpShape, solution: Solution) -> "Candidate":
        T, Q = control_points(problem, shape, solution.x)
        return cls.measured(problem, T, Q, solution.solver, solution.status)

    @classmethod
    def measured(cls, problem: Problem, T: np.ndarray, Q: np.ndarray, solver: str, status: str) -> "Candidate":
        """Control points T (n,) s and Q (n, dof) rad re-measured and slowed onto the limits."""
        T, exact_check = onto_exact_limits(problem, T, Q)
        torque_check = None
        if problem.torque is not None:
            T, torque_check = onto_torque_limits(problem, T, Q)
        knots = bspline.knot_times(T)
        return cls(T, Q, float(knots[-1] - knots[0]), exact_check, torque_check, solver, status)

    @property
    def checks(self) -> dict:
        """The re-checks for a plan's stats: ``exact_check``, and ``torque_check`` where there is one."""
        return {"exact_check": self.exact_check, **({} if self.torque_check is None else
                                                     {"torque_check": self.torque_check})}


def onto_exact_limits(problem: Problem, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, dict]:
    """The solution re-measured with its maxima (:mod:`methods.spline_maxima` on a grid of
    :data:`EXACT_CHECK_SAMPLES` u per segment, Newton-refined): the limits are imposed only at the
    samples, so where a maximum between them exceeds a limit, T is slowed down just onto it
    (velocity, acceleration, jerk scale as 1/c, 1/c^2, 1/c^3).

    Returns
    -------
    T : (n,) s ;  check : dict, JSON-ready: ``ratios`` (exact maximum / limit over the joints,
        before any rescale) and ``time_rescale`` (the factor applied, 1 when none was needed)
    """
    maxima = spline_maxima.population_maxima(T[None], Q[None], EXACT_CHECK_SAMPLES)  # each (1, dof), rad/s^k
    ratios = [float(np.max(m[0] / limit)) for m, limit in zip(maxima, (problem.velocity, problem.acceleration, problem.jerk))]
    factor = max(1.0, ratios[0], np.sqrt(ratios[1]), np.cbrt(ratios[2]))
    return T * factor, {"ratios": dict(zip(("velocity", "acceleration", "jerk"), ratios)), "time_rescale": factor}


def onto_torque_limits(problem: Problem, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, dict]:
    """The solution's torques re-measured at :data:`TORQUE_CHECK_SAMPLES` u per segment; where they
    exceed a limit between the samples, T is slowed down just onto it (closed form,
    :mod:`methods.torque_scaling`).

    Returns
    -------
    T : (n,) s ;  check : dict, JSON-ready: ``samples``, ``ratio`` (largest |tau| / limit before
        any rescale) and ``time_rescale`` (1 when none was needed)
    """
    torque = PopulationTorque(problem, 0.0, ratios=False)
    ratio = float(torque.ratio(T[None], Q[None], TORQUE_CHECK_SAMPLES)[0])
    factor = float(torque.factors(T[None], Q[None], TORQUE_CHECK_SAMPLES)[0]) if ratio > 1.0 else 1.0
    factor = max(1.0, factor) if np.isfinite(factor) else 1.0
    return T * factor, {"samples": TORQUE_CHECK_SAMPLES, "ratio": ratio, "time_rescale": factor}
