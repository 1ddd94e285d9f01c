"""The trajectory protocol every method returns, and a piecewise-polynomial implementation."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Trajectory(Protocol):
    """A joint trajectory on ``[0, duration]``.

    Attributes
    ----------
    duration : float, s
    breakpoints : (K,) s, times where pieces join (the judge samples both sides of each)
    """

    duration: float
    breakpoints: np.ndarray

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at the times ``t``.

        Parameters
        ----------
        t : (M,) s, inside ``[0, duration]``

        Returns
        -------
        q, qd, qdd, qddd : each (M, dof), in rad, rad/s, rad/s^2, rad/s^3
        """
        ...


class PiecewisePolynomial:
    """Piecewise polynomial in time, one polynomial per piece and joint.

    Parameters
    ----------
    breakpoints : (K+1,) s, strictly increasing, starting at 0
    coefficients : (K, order+1, dof), piece k is ``sum_p c[k, p] * (t - breakpoints[k])**p``
    """

    def __init__(self, breakpoints, coefficients):
        self._knots = np.asarray(breakpoints, dtype=float)
        self._coefficients = np.asarray(coefficients, dtype=float)
        if self._knots.ndim != 1 or len(self._knots) != len(self._coefficients) + 1:
            raise ValueError("breakpoints must have one entry more than there are pieces")
        if np.any(np.diff(self._knots) < 0):
            raise ValueError("breakpoints must be non-decreasing")
        self.duration = float(self._knots[-1] - self._knots[0])
        self.breakpoints = self._knots[1:-1].copy()

    @property
    def dof(self) -> int:
        return self._coefficients.shape[2]

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        piece = np.clip(np.searchsorted(self._knots, t, side="right") - 1, 0, len(self._coefficients) - 1)
        tau = (t - self._knots[piece])[:, None]
        c = self._coefficients[piece]  # (M, order+1, dof)
        order = c.shape[1] - 1
        out = []
        for _ in range(4):
            value = np.zeros((len(t), c.shape[2]))
            for p in range(c.shape[1] - 1, -1, -1):  # Horner
                value = value * tau + c[:, p]
            out.append(value)
            powers = np.arange(1, c.shape[1])[None, :, None]
            c = c[:, 1:] * powers if order > 0 else np.zeros_like(c[:, :1])
            order = max(order - 1, 0)
        return tuple(out)
