"""toppra's ``JointTorqueConstraint`` on the problem's own inverse dynamics, evaluated in batches.

Along a path ``q(s)`` the torque is ``tau = a(s) s'' + b(s) s'^2 + c(s)`` with ``c = tau(q, 0, 0)``
(gravity), ``a = tau(q, 0, q') - c`` and ``b = tau(q, q', q'') - c``; toppra's class obtains these
by one ``inv_dyn`` call per grid point and coefficient (some 300 single-state calls, 0.15 s
here). This subclass computes the same three coefficients with three vectorised calls of
:class:`robots.dynamics.InverseDynamics` and leaves the rest (the bounds, the interpolation
discretisation) to toppra. Imported only when a problem has torque limits: importing toppra costs
~1.5 s.
"""

from __future__ import annotations

import numpy as np
from toppra.constraint import DiscretizationType, JointTorqueConstraint, canlinear_colloc_to_interpolate


class BatchedJointTorqueConstraint(JointTorqueConstraint):
    """|tau_j| <= limit_j along the path, no friction.

    Parameters
    ----------
    dynamics : robots.dynamics.InverseDynamics (the problem's, payload included)
    limit : (dof,) N m
    """

    def __init__(self, dynamics, limit):
        limit = np.asarray(limit, dtype=float)
        super().__init__(dynamics.at,
                         np.column_stack([-limit, limit]), np.zeros(len(limit)),
                         discretization_scheme=DiscretizationType.Interpolation)
        self.dynamics = dynamics

    def compute_constraint_params(self, path, gridpoints):
        """toppra's (a, b, c, F, g, None, None), interpolated between the grid points."""
        q, q1, q2 = path(gridpoints, 0), path(gridpoints, 1), path(gridpoints, 2)
        c = self.dynamics(q, None, None)
        a = self.dynamics(q, None, q1) - c
        b = self.dynamics(q, q1, q2) - c
        dof = q.shape[1]
        F = np.vstack([np.eye(dof), -np.eye(dof)])
        g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
        return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)
