"""The slowest-down factor a motion needs to meet torque limits, in closed form.

Played ``c`` times slower, a motion has qd / c and qdd / c^2 at the same path points, so its
torque there is ``tau(c) = g + h / c^2``: ``g(q)`` the gravity torque, which does not scale, and
``h = M(q) qdd + C(q, qd) qd`` the inertial part at c = 1. With ``x = 1 / c^2 > 0`` each sample and
joint asks ``-L <= g + h x <= L``, i.e. ``x <= (L - sign(h) g) / |h|`` once ``|g| <= L``: the
smallest admissible c is ``sqrt(max |h| / (L - sign(h) g))`` over the samples, and none exists
where gravity alone reaches the limit. ``bspline-ga`` applies it to every individual and
``ruckig`` with ``torque = "scale"`` to its jerk-limited optimum.
"""

from __future__ import annotations

import numpy as np


def torque_time_scale(gravity: np.ndarray, inertial: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """The smallest factor c > 0 with ``|gravity + inertial / c^2| <= limit`` at every sample.

    Parameters
    ----------
    gravity : (..., M, dof) N m, g(q) at the samples
    inertial : (..., M, dof) N m, M(q) qdd + C(q, qd) qd at the samples, at c = 1
    limit : (dof,) N m, positive

    Returns
    -------
    (...) the factor; 0 where the motion exerts no inertial torque, ``inf`` where gravity alone
    reaches the limit at some sample with an inertial torque pushing it further (or beyond it)
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        room = limit - np.sign(inertial) * gravity  # (..., M, dof) N m left before the limit
        need = np.where(inertial != 0.0, np.abs(inertial) / room, 0.0)
        need = np.where((room <= 0.0) & (inertial != 0.0), np.inf, need)
    squared = np.max(need, axis=(-2, -1), initial=0.0)
    gravity_over = np.any(np.abs(gravity) > limit, axis=(-2, -1))
    return np.where(gravity_over, np.inf, np.sqrt(squared))


def gravity_violation(gravity: np.ndarray, limit: np.ndarray, t: np.ndarray | None = None) -> str:
    """Words for the worst sample where gravity alone exceeds the limit (for a failed plan).

    Parameters
    ----------
    gravity : (M, dof) N m ;  limit : (dof,) N m ;  t : (M,) s of the samples, or None
    """
    ratio = np.abs(gravity) / limit
    i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
    where = f" at t = {t[i]:.4f} s" if t is not None else ""
    return (f"gravity alone exceeds the torque limit of joint {j + 1}{where} ({abs(gravity[i, j]):.4g} N m > "
            f"{limit[j]:.4g} N m): no time scaling can make the motion fit")
