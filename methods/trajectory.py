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
    breakpoints : (K+1,) s, non-decreasing, starting at 0 (``[0, 0]`` makes a zero-duration motion)
    coefficients : (K, order+1, dof), piece k is ``sum_p c[k, p] * (t - breakpoints[k])**p``
    """

    def __init__(self, breakpoints, coefficients):
        self._knots = np.asarray(breakpoints, dtype=float)
        self._coefficients = np.asarray(coefficients, dtype=float)
        if self._coefficients.ndim != 3 or len(self._coefficients) == 0:
            raise ValueError(f"coefficients must have shape (pieces, order+1, dof), got {self._coefficients.shape}")
        if self._knots.ndim != 1 or len(self._knots) != len(self._coefficients) + 1:
            raise ValueError("breakpoints must have one entry more than there are pieces")
        if self._knots[0] != 0:
            raise ValueError(f"breakpoints must start at 0, got {self._knots[0]}")
        if np.any(np.diff(self._knots) < 0):
            raise ValueError("breakpoints must be non-decreasing")
        self.duration = float(self._knots[-1])
        self.breakpoints = self._knots[1:-1].copy()

    @property
    def dof(self) -> int:
        return self._coefficients.shape[2]

    @property
    def knots(self) -> np.ndarray:
        """(K+1,) s, every piece boundary including 0 and the duration."""
        return self._knots

    @property
    def coefficients(self) -> np.ndarray:
        """(K, order+1, dof), see the class docstring."""
        return self._coefficients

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


def at_rest(q) -> PiecewisePolynomial:
    """The zero-duration trajectory that stays at ``q``, (dof,) rad: the plan of a stationary task."""
    return PiecewisePolynomial([0.0, 0.0], np.asarray(q, dtype=float)[None, None, :])


class TimeScaled:
    """``trajectory`` played ``factor`` times slower (``factor`` < 1: faster).

    With k = ``factor``, the scaled motion is ``q(t / k)``, so its n-th derivative is the
    original's divided by ``k**n`` and it takes ``k * duration``.

    Parameters
    ----------
    trajectory : Trajectory
    factor : float > 0, k
    """

    def __init__(self, trajectory: Trajectory, factor: float):
        factor = float(factor)
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"factor must be a positive number, got {factor}")
        self.trajectory = trajectory
        self.factor = factor
        self.duration = factor * trajectory.duration
        self.breakpoints = factor * np.asarray(trajectory.breakpoints, dtype=float)

    def evaluate(self, t):
        k = self.factor
        q, qd, qdd, qddd = self.trajectory.evaluate(np.asarray(t, dtype=float) / k)
        return q, qd / k, qdd / k**2, qddd / k**3
