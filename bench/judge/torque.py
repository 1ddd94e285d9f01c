"""The judge's torque check: |tau| / limit per joint on the judge's samples, where the task has
torque limits.

The torques are the judge's own inverse dynamics (``robots.dynamics``, the payload included) of
the trajectory's q, qd and qdd at the same samples as the kinematic checks (uniform, plus both
sides of every breakpoint); a method's own torque claims are never read. That qd and qdd belong
to q is the consistency check's business (``bench.judge.kinematic``). Rules and tolerance:
``docs/judge.md#torque``.
"""

from __future__ import annotations

import numpy as np

from bench.judge.kinematic import RELATIVE_TOLERANCE
from methods.problem import Problem

#: the name of the check's ratio in ``Verdict.max_ratio`` and of its constraint
TORQUE = "torque"


class TorqueCheck:
    """``check(t, x)`` on chunks of samples of one trajectory, for one problem with torque limits.

    Parameters
    ----------
    problem : Problem whose ``torque`` is not None
    """

    names = (TORQUE,)

    def __init__(self, problem: Problem):
        self.limit = problem.torque
        self.dynamics = problem.inverse_dynamics()

    def __call__(self, t: np.ndarray, x: np.ndarray) -> tuple[dict, dict]:
        """Torque ratios and findings on samples ``t``.

        Parameters
        ----------
        t : (M,) s
        x : (4, M, dof), q, qd, qdd, qddd at ``t``

        Returns
        -------
        ratios : {"torque": (dof,) max over the samples of |tau| / limit}
        findings : {("torque", joint): (ratio, text)} for each joint above the limit (tolerance
            :data:`RELATIVE_TOLERANCE`), at its worst sample
        """
        tau = self.dynamics(x[0], x[1], x[2])  # (M, dof) N m
        ratio = np.abs(tau) / self.limit
        at = ratio.argmax(axis=0)
        joints = np.arange(ratio.shape[1])
        worst = ratio[at, joints]
        findings = {}
        for j in np.flatnonzero(worst > 1 + RELATIVE_TOLERANCE):
            i = at[j]
            gravity = self.dynamics(x[0, i:i + 1], None, None)[0, j]
            findings[(TORQUE, j)] = (
                worst[j],
                f"torque limit exceeded on joint {j + 1} at t = {t[i]:.4f} s: {worst[j]:.5g} x limit "
                f"(|tau| = {abs(tau[i, j]):.4g} N m > {self.limit[j]:.4g} N m; gravity alone {gravity:.4g} N m)")
        return {TORQUE: worst}, findings
