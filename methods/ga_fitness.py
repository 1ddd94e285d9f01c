"""The fitness of bspline-ga's family: the paper's eqs. (15)-(16) over a whole population, with
the method's own feasibility check (:class:`PenaltyFitness`; :meth:`PenaltyFitness.evaluate` is
the batch API: decoded genes -> an :class:`Evaluation` of durations, maxima, fitness).

The maxima of |velocity|, |acceleration|, |jerk| on every segment are at the roots of their
critical polynomials (:mod:`methods.spline_maxima`): never above the true maxima; the velocity
exact in closed form, acceleration and jerk Newton-refined from an 8-point grid, equal to
``numpy.roots``-based maxima to 3e-14 relative on all of 1,600 random splines of this genome's
kind (docs/methods.md: and 10 of 8,000 acceleration maxima of wilder splines up to 1.5 % low, a
second hump the grid missed). With ``time_scaling`` (default) every individual is scaled onto
the limits, so the fitness ranks shapes by their shortest feasible duration. Under torque limits
each individual is then slowed further by the closed-form factor that fits its torques at the
same ``samples`` u per segment (gravity does not scale with time: :mod:`methods.torque_scaling`).
Around obstacles a sampled clearance shortfall is penalised (:meth:`PenaltyFitness.clearances`).
The winner is re-measured independently at :data:`DENSE_SAMPLES` samples per segment
(:meth:`PenaltyFitness.dense_check`). How exact, and how that was established:
``docs/methods.md#how-exact-the-fitness-is-and-how-that-was-established``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from methods import bspline, spline_maxima
from methods.ga_options import BSplineSearchOptions
from methods.problem import Problem
from methods.torque_scaling import PopulationTorque

#: u samples per segment of the winner's dense re-measurement (docs/methods.md)
DENSE_SAMPLES = 256
#: the dense re-measurement's own accuracy, relative (its parabolic refinement may also overshoot
#: by rounding-level amounts): a ratio above 1 by less than this is not an excess
DENSE_TOLERANCE = 1e-6


@functools.lru_cache(maxsize=None)
def _duration_weights(n: int) -> np.ndarray:
    """(n,) w with T @ w = t at the last knot minus t at the first (:func:`methods.bspline.knot_times`)."""
    weights = np.zeros(n)
    weights[:3] -= [1 / 6, 4 / 6, 1 / 6]
    weights[-3:] += [1 / 6, 4 / 6, 1 / 6]
    return weights


@functools.lru_cache(maxsize=None)
def _position_matrix(n: int, samples: int) -> np.ndarray:
    """(segments * samples + 1, n): control points -> positions at u = 0, 1/samples, ... per
    segment and at the very end."""
    u = np.arange(samples) / samples
    local = np.stack([u**3, u**2, u, np.ones_like(u)], axis=1) @ bspline.BASIS  # (samples, 4)
    matrix = np.zeros(((n - 3) * samples + 1, n))
    for i in range(n - 3):
        matrix[i * samples:(i + 1) * samples, i:i + 4] = local
    matrix[-1, -4:] = np.array([1.0, 1.0, 1.0, 1.0]) @ bspline.BASIS
    return matrix


@dataclass(frozen=True)
class Evaluation:
    """A population decoded and measured by the method's own check (arrays over individuals).

    Attributes
    ----------
    T : (pop, n) s, time control points (time-scaled onto the limits when the option says so)
    R : (pop, n, columns), ratio control points
    durations : (pop,) s, of T
    ratios : (3, pop), the largest exact maximum / critical value over the joints of T:
        velocity, acceleration, jerk
    fitness : (pop,), eqs. (15)-(16)
    feasible : (pop,) bool, within the critical values by the method's own check
    """

    T: np.ndarray
    R: np.ndarray
    durations: np.ndarray
    ratios: np.ndarray
    fitness: np.ndarray
    feasible: np.ndarray


class PenaltyFitness:
    """Eqs. (15)-(16) over a population, with the method's own feasibility check: the batch API
    from decoded genes to durations and constraint maxima (:meth:`evaluate`).

    Parameters
    ----------
    problem : Problem
    layout : ClampedLayout or PathPointLayout
    options : BSplineSearchOptions

    Call it with decoded genes (pop, genes) to get (fitness (pop,), feasible (pop,) bool).
    """

    def __init__(self, problem: Problem, layout, options: BSplineSearchOptions):
        self.layout = layout
        self.options = options
        self.problem = problem
        self.scale = np.abs(problem.displacement)  # ratio derivatives -> joint derivatives
        self.critical = [np.rad2deg(limit) * (1 - options.margin)
                         for limit in (problem.velocity, problem.acceleration, problem.jerk)]
        self.weights = (options.K_V, options.K_A, options.K_J)
        # torque limits act through the time scaling only (without it, as in the paper, they are ignored)
        self.torque = (PopulationTorque(problem, options.margin)
                       if problem.torque is not None and options.time_scaling else None)
        # ratio maxima -> largest joint maximum / critical value: per joint, or the worst joint
        per_joint = np.array([np.rad2deg(self.scale) / critical for critical in self.critical])  # (3, dof)
        self._column_weights = (per_joint if layout.columns > 1 else per_joint.max(axis=1, keepdims=True))[:, None]

    @staticmethod
    def durations(T: np.ndarray) -> np.ndarray:
        """(pop,) s, the sum of the segment times."""
        return T @ _duration_weights(T.shape[1])

    def sampled_maxima(self, T: np.ndarray, R: np.ndarray, samples: int) -> list[np.ndarray]:
        """Max |velocity|, |acceleration|, |jerk| sampled at ``samples`` u per segment (the dense
        re-check's independent measurement): three (pop, dof) arrays, deg/s^k."""
        return [np.rad2deg(extremum * self.scale) for extremum in bspline.population_extrema(T, R, samples)]

    def ratios(self, maxima: list[np.ndarray]) -> np.ndarray:
        """(3, pop) the largest maximum / critical value over the joints: velocity, acceleration, jerk."""
        return np.array([np.max(m / c, axis=1) for m, c in zip(maxima, self.critical)])

    @staticmethod
    def scale_factors(ratios: np.ndarray) -> np.ndarray:
        """(pop,) the factor c on T putting the maxima on the critical values (V ~ 1/c, A ~ 1/c^2,
        J ~ 1/c^3; ``ratios`` (3, pop) as :meth:`ratios`), raised by 1e-9 against rounding; inf
        where none exists."""
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = np.maximum(np.maximum(ratios[0], np.sqrt(ratios[1])), np.cbrt(ratios[2]))
        return np.where(np.isfinite(factor) & (factor > 0), factor * (1 + 1e-9), np.inf)

    def dense_check(self, T: np.ndarray, R: np.ndarray):
        """The winner re-measured independently by sampling at :data:`DENSE_SAMPLES` u per
        segment (docs/methods.md); with time scaling T is slowed down if that measurement finds
        a limit exceeded (on bspline-ga's own splines it never had to: the fitness's maxima are
        exact there), never sped up.

        Parameters
        ----------
        T : (1, n) s ;  R : (1, n, columns), as :meth:`evaluate` returns them

        Returns
        -------
        T : (1, n) s, the time control points to return
        check : dict, JSON-ready: ``samples``, ``ratios_before_rescale`` and ``ratios`` (largest
            dense maximum / critical value over the joints, per quantity; torque too where the
            fitness counts it: sampled, not exact, so it can need a slow-down), ``time_rescale``
            (the factor applied to T) and ``feasible``
        """
        before = self.ratios(self.sampled_maxima(T, R, DENSE_SAMPLES))[:, 0]
        factor = 1.0
        if self.options.time_scaling and np.max(before) > 1 + DENSE_TOLERANCE:
            found = self.scale_factors(before[:, None])[0]
            factor = found if np.isfinite(found) else 1.0
        names = ["velocity", "acceleration", "jerk"]
        after = before / factor ** np.arange(1, 4)
        if self.torque is not None:
            torque_before = self.torque.ratio(T * factor, R, DENSE_SAMPLES)
            found = self.torque.factors(T * factor, R, DENSE_SAMPLES)[0]
            if found > 1 + DENSE_TOLERANCE:
                factor *= found if np.isfinite(found) else 1.0
                after = before / factor ** np.arange(1, 4)
            names.append("torque")
            before = np.append(before, torque_before)
            after = np.append(after, self.torque.ratio(T * factor, R, DENSE_SAMPLES))
        T = T * factor
        feasible = bool(bspline.is_time_monotone(T)[0] and np.all(after <= 1 + DENSE_TOLERANCE))
        return T, {"samples": DENSE_SAMPLES, "ratios_before_rescale": dict(zip(names, before.tolist())),
                   "ratios": dict(zip(names, after.tolist())), "time_rescale": float(factor),
                   "feasible": feasible}

    def evaluate(self, values: np.ndarray) -> Evaluation:
        """Decode, measure (exact maxima), time-scale if the option says so, and rank, for a
        population of decoded genes (pop, genes)."""
        T, R = self.layout.control_points(values)
        extrema = spline_maxima.population_maxima(T, R, self.options.samples)  # (3, pop, columns)
        ratios = (extrema * self._column_weights).max(axis=2)
        monotone = np.isfinite(ratios).all(axis=0)  # the maxima are inf where t(u) is not monotone
        durations = self.durations(T)
        penalty = 0.0
        within = monotone
        if self.options.time_scaling:  # every individual onto the limits: no penalty can apply
            factor = self.scale_factors(ratios)
            if self.torque is not None:  # then slower still where the torques need it
                with np.errstate(invalid="ignore", over="ignore"):
                    factor = factor * np.maximum(1.0, self.torque.factors(T * factor[:, None], R, self.options.samples))
            T, durations = T * factor[:, None], durations * factor
            with np.errstate(invalid="ignore"):
                ratios = ratios / factor ** np.arange(1, 4)[:, None]
        else:
            for extremum, critical, weight in zip(extrema, self.critical, self.weights):
                maximum = np.rad2deg(extremum * self.scale)  # (pop, dof) deg/s^k
                exceeded = maximum > critical
                penalty += weight * np.sum(np.where(exceeded, maximum, 0.0), axis=1)
                within = within & ~np.any(exceeded, axis=1)
        if self.problem.obstacles:
            shortfall = np.maximum(self.options.clearance_m - self.clearances(R), 0.0)  # (pop,) m
            penalty = penalty + self.options.K_C * 1000.0 * shortfall
            within = within & (shortfall == 0)
        with np.errstate(invalid="ignore"):
            fitness = self.options.K / (self.options.K_t * durations + penalty)
        fitness = np.where(np.isfinite(fitness) & monotone, fitness, 0.0)
        return Evaluation(T, R, durations, ratios, fitness, within & np.isfinite(fitness) & (fitness > 0))

    def clearances(self, R: np.ndarray) -> np.ndarray:
        """(pop,) m: each individual's smallest sampled clearance to the obstacles, at
        ``collision_samples`` u per segment (exact where below clearance_m + 3 cm, else a bound)."""
        problem = self.problem
        Q = problem.q_start + R * problem.displacement  # (pop, n, dof)
        q = np.einsum("kn,pnd->pkd", _position_matrix(Q.shape[1], self.options.collision_samples), Q)
        distance, _ = problem.clearance.distances(q.reshape(-1, problem.dof), self.options.clearance_m + 0.03)
        return distance.min(axis=1).reshape(len(R), -1).min(axis=1)

    def __call__(self, values: np.ndarray):
        evaluation = self.evaluate(values)
        return evaluation.fitness, evaluation.feasible
