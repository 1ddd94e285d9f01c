"""The slowest-down factor a motion needs to meet torque limits, in closed form.

Played ``c`` times slower, a motion has qd / c and qdd / c^2 at the same path points, so its
torque there is ``tau(c) = g + h / c^2``: ``g(q)`` the gravity torque, which does not scale, and
``h = M(q) qdd + C(q, qd) qd`` the inertial part at c = 1. With ``x = 1 / c^2 > 0`` each sample and
joint asks ``-L <= g + h x <= L``, i.e. ``x <= (L - sign(h) g) / |h|`` once ``|g| <= L``: the
smallest admissible c is ``sqrt(max |h| / (L - sign(h) g))`` over the samples, and none exists
where gravity alone reaches the limit. ``bspline-ga`` applies it to every individual
(:class:`PopulationTorque`) and ``ruckig`` with ``torque = "scale"`` to its jerk-limited optimum.
"""

from __future__ import annotations

import numpy as np

from methods import bspline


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


def rest_violation(problem) -> str:
    """Why no motion of ``problem`` meets its torque limits because gravity alone exceeds them at
    rest at the start or the goal; "" when it does not."""
    dynamics = problem.inverse_dynamics()
    for name, q in (("start", problem.q_start), ("goal", problem.q_goal)):
        gravity = dynamics(q[None], None, None)
        if np.any(np.abs(gravity) > problem.torque):
            return gravity_violation(gravity, problem.torque, f" at the {name}",
                                     "no rest-to-rest motion can meet it")
    return ""


def gravity_violation(gravity: np.ndarray, limit: np.ndarray, where: str = "",
                      consequence: str = "no time scaling can make the motion fit") -> str:
    """Words for the worst sample where gravity alone exceeds the limit (for a failed plan).

    Parameters
    ----------
    gravity : (M, dof) N m ;  limit : (dof,) N m
    where : e.g. " at t = 0.1000 s" ;  consequence : what follows from it
    """
    ratio = np.abs(gravity) / limit
    i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
    return (f"gravity alone exceeds the torque limit of joint {j + 1}{where} ({abs(gravity[i, j]):.4g} N m > "
            f"{limit[j]:.4g} N m): {consequence}")


class PopulationTorque:
    """Torque factors of whole populations of clamped B-splines on one problem.

    Parameters
    ----------
    problem : Problem with torque limits
    margin : the limits are taken as (1 - margin) x torque
    ratios : the control points R passed to the methods are ratios (q = q_start + R (q_goal -
        q_start), the GA's); False: joint angles, rad
    """

    def __init__(self, problem, margin: float, ratios: bool = True):
        self.dynamics = problem.inverse_dynamics()
        self.critical = problem.torque * (1.0 - margin)
        self.q_start, self.displacement = (problem.q_start, problem.displacement) if ratios else (0.0, 1.0)

    def _parts(self, T, R, samples: int):
        """Gravity and inertial torques (pop, M, dof) N m at ``samples`` u per segment, a knot
        once and the two ends of the motion left out (at rest there, the torque is gravity's
        alone, which does not depend on the individual: :func:`rest_violation`)."""
        states = bspline.population_states(T, R, samples)  # each (pop, S*m, columns)
        pop, columns = states[0].shape[0], states[0].shape[2]
        segments = states[0].shape[1] // samples
        value, velocity, acceleration = (x.reshape(pop, segments, samples, columns)[:, :, :-1]
                                         .reshape(pop, -1, columns)[:, 1:] for x in states)
        count = value.shape[1]
        q, qd, qdd = (x * self.displacement for x in (value, velocity, acceleration))  # (pop, M, dof)
        q = q + self.q_start
        flat = [x.reshape(pop * count, -1) for x in (q, qd, qdd)]
        gravity = self.dynamics(flat[0], None, None).reshape(pop, count, -1)
        inertial = self.dynamics(*flat, gravity=False).reshape(pop, count, -1)
        return gravity, inertial

    def factors(self, T, R, samples: int) -> np.ndarray:
        """(pop,) the factor c on each individual's T that puts its torques at the samples onto the
        critical values (:func:`torque_time_scale`; > 1 slows it down, inf: none fits).

        Parameters
        ----------
        T : (pop, n) s ;  R : (pop, n, columns) ratio control points (or (pop, n, dof) rad)
        samples : u per segment, both ends included
        """
        return torque_time_scale(*self._parts(T, R, samples), self.critical)

    def ratio(self, T, R, samples: int) -> np.ndarray:
        """(pop,) the largest |tau| / critical value over the samples and joints."""
        gravity, inertial = self._parts(T, R, samples)
        return np.max(np.abs(gravity + inertial) / self.critical, axis=(1, 2))
