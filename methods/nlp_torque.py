"""bspline-nlp's torque block: |tau_j| <= (1 - margin) x limit_j at the sample points.

The torque is the problem's inverse dynamics (:class:`robots.dynamics.InverseDynamics`, payload
included) written in CasADi SX on the spline's q, qd and qdd at every sample where the
velocity is imposed (:func:`methods.nlp_formulation.sample_points`: a knot once, not the two
ends of the motion, where the torque is gravity's and fixed). One row per joint and sample,
normalised by the limits (the block's parameters). Gravity does not scale with time, so the
block has no ``time_orders``; the start point's time scaling and the solution's re-check handle
it in closed form (:mod:`methods.torque_scaling`).
"""

from __future__ import annotations

import casadi
import numpy as np

from methods.nlp_formulation import ConstraintBlock, SplineVariables
from methods.problem import Problem


#: IPOPT settings of a problem with the torque block: MUMPS with the approximate minimum degree
#: ordering (its default automatic choice took ~15 % longer per iteration, the same iterates)
TORQUE_IPOPT = {"ipopt.mumps_pivot_order": 0}

#: ... and in phase 1 a quasi-Newton Hessian (a start only: 13 iterations instead of 25 on the
#: dynamics task, without the torque rows' exact Hessian; docs/methods.md#torque-limits)
TORQUE_IPOPT_COMMON_TIME = {**TORQUE_IPOPT, "ipopt.hessian_approximation": "limited-memory"}


def torque_ipopt_settings(phase: str) -> dict:
    """The IPOPT settings :data:`TORQUE_IPOPT` (and :data:`TORQUE_IPOPT_COMMON_TIME` for
    ``phase`` "common_time") of a problem with the torque block."""
    return TORQUE_IPOPT_COMMON_TIME if phase == "common_time" else TORQUE_IPOPT


def torque_samples(segments: int, samples: int) -> list[list[float]]:
    """Per segment, the u where torques are imposed: ``samples`` equally spaced in [0, 1], a knot
    once (as u = 0 of the later segment), not the two ends of the motion."""
    u = np.linspace(0.0, 1.0, samples)
    return [[float(value) for i, value in enumerate(u) if 0 < i < len(u) - 1 or (i == 0 and segment > 0)]
            for segment in range(segments)]


def torque_limits(dynamics, samples: int):
    """The block builder (SplineVariables -> ConstraintBlock) of ``dynamics``, an
    :class:`robots.dynamics.InverseDynamics`, at ``samples`` u per segment
    (:func:`torque_samples`); the rows are joint-major within each sample."""

    def build(variables: SplineVariables) -> ConstraintBlock:
        shape = variables.shape
        q_start = variables.data_rows()[0]
        displacement = variables.unit()  # (1, dof): joint motion per unit of ratio
        limit = casadi.SX.sym("torque", shape.dof)
        rows, gravity_rows = [], []
        for segment, sampled in enumerate(torque_samples(shape.segments, samples)):
            expressions = variables.segment(segment)
            for u in sampled:
                rho = expressions.position(u)  # (1, k)
                velocity, acceleration, _ = expressions.derivatives(u)
                q, qd, qdd = (q_start + rho * displacement, velocity * displacement, acceleration * displacement)
                state = [[x[j] for j in range(shape.dof)] for x in (q, qd, qdd)]
                tau = dynamics.expressions(*state, casadi.sin, casadi.cos)
                gravity = dynamics.expressions(state[0], [0.0] * shape.dof, [0.0] * shape.dof, casadi.sin, casadi.cos)
                rows += [t / limit[j] for j, t in enumerate(tau)]
                gravity_rows += [g / limit[j] for j, g in enumerate(gravity)]

        def bounds(problem: Problem, margin: float):
            return np.full(len(rows), margin - 1.0), np.full(len(rows), 1.0 - margin)

        return ConstraintBlock("torque limits", casadi.vertcat(*rows), bounds, None, limit,
                               lambda problem: np.asarray(problem.torque, dtype=float),
                               static_rows=casadi.vertcat(*gravity_rows))

    return build
