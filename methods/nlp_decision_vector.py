"""bspline-nlp's decision vector in numbers: built from, and turned back into, control points.

x is ``[increments, path]``: the ``NlpShape.increments`` time-control-point increments (s, at
least :data:`methods.nlp_formulation.MIN_INCREMENT_S`), then the free control points
(``free`` x ``ratio_columns``, column-major): ratios of q_goal - q_start, or joint offsets
from q_start (rad) with ``joint_space``; none for a fixed path. :func:`decision_vector` builds
x, :func:`control_points` gives the spline's T and Q of it, :func:`ga_parameters` the
increments and ratios of a ``bspline-ga`` solution (the start of ``init="ga"``).
"""

from __future__ import annotations

import numpy as np

from methods import bspline
from methods.nlp_formulation import MIN_INCREMENT_S, NlpShape
from methods.problem import Problem


def decision_vector(increments: np.ndarray, ratios: np.ndarray | None) -> np.ndarray:
    """x from increments (s) and ratios (free, ratio_columns; None for a fixed path)."""
    path = np.zeros(0) if ratios is None else np.asarray(ratios, dtype=float).ravel(order="F")
    return np.concatenate([np.maximum(increments, MIN_INCREMENT_S), path])


def control_points(problem: Problem, shape: NlpShape, x: np.ndarray,
                   path: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """T (n,) s and Q (n, dof) rad of the free-time decision vector ``x`` (and ``path``, the
    ratios of a fixed path)."""
    increments = x[:shape.increments]
    ratios = path if shape.fixed_path else x[shape.increments:].reshape((shape.free, shape.ratio_columns), order="F")
    unit = 1.0 if shape.joint_space else problem.displacement
    interior = problem.q_start + ratios * unit  # (free, dof), ratios broadcast if shared
    return bspline.time_control_points(increments), bspline.clamped_control_points(problem.q_start, problem.q_goal, interior)


def ga_parameters(problem: Problem, shape: NlpShape, trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Increments (s) and ratios (free, ratio_columns) of a GA solution
    (a ParametricBSplineTrajectory of this shape).

    Shared ratios are the least-squares projection of the free control points on the line.
    """
    increments = np.diff(trajectory.T)
    offsets = trajectory.Q[3:-3] - problem.q_start  # (free, dof)
    d = problem.displacement
    if shape.per_joint:
        ratios = np.divide(offsets, d, out=np.zeros_like(offsets), where=d != 0)
    else:
        ratios = (offsets @ d / max(d @ d, np.finfo(float).tiny))[:, None]
    return increments, ratios
