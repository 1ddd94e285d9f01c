"""One rest-to-rest polynomial per joint, all sharing the shortest duration that meets the
limits (Table 4, exps. 4 and 5: ``poly3`` cubic, ``poly5`` quintic).

Each joint follows q(t) = q_start + d p(t / T), d = q_goal - q_start, with the normalised
profile p on [0, 1] (p(0) = 0, p(1) = 1, p' = 0 at both ends; the quintic also has p'' = 0 at
both ends). The k-th time derivative scales as d p^(k)(s) / T^k, so with the peaks
P_k = max |p^(k)| on [0, 1] the shortest duration is the closed form

    T = max_j max(P_1 |d_j| / v_j, sqrt(P_2 |d_j| / a_j), cbrt(P_3 |d_j| / j_j)).

Cubic p = 3 s^2 - 2 s^3: P = (3/2, 6, 12); its acceleration jumps from 0 to 6 d / T^2 at the
start (and back at the end), an unbounded jerk that the judge rejects. Quintic
p = 10 s^3 - 15 s^4 + 6 s^5: P = (15/8, 10/sqrt(3), 60).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.trajectory import PiecewisePolynomial


def peak_derivatives(profile: np.ndarray) -> np.ndarray:
    """Max |p'|, |p''|, |p'''| on [0, 1] of a polynomial, exactly (ends and critical points).

    Parameters
    ----------
    profile : (order + 1,) coefficients of s^0 .. s^order

    Returns
    -------
    (3,) peaks of the first three derivatives
    """
    polynomial = np.polynomial.Polynomial(profile)
    peaks = []
    for order in (1, 2, 3):
        derivative = polynomial.deriv(order)
        critical = derivative.deriv().roots() if derivative.degree() > 0 else np.zeros(0)
        critical = critical.real[(np.abs(critical.imag) < 1e-12) & (critical.real >= 0) & (critical.real <= 1)]
        peaks.append(np.max(np.abs(derivative(np.concatenate([[0.0, 1.0], critical])))))
    return np.array(peaks)


def shortest_duration(problem: Problem, profile: np.ndarray) -> float:
    """The closed-form shortest duration of ``profile`` on every joint of ``problem``, s."""
    peak = peak_derivatives(profile)
    distance = np.abs(problem.displacement)
    per_joint = np.maximum.reduce([peak[0] * distance / problem.velocity,
                                   np.sqrt(peak[1] * distance / problem.acceleration),
                                   np.cbrt(peak[2] * distance / problem.jerk)])
    return float(np.max(per_joint))


@dataclass(frozen=True)
class PolynomialOptions:
    """The polynomial planners have no options."""


class PolynomialPlanner:
    """Rest-to-rest polynomial of a fixed normalised profile, shortest feasible duration.

    Subclasses set ``name`` and ``profile`` ((order + 1,) coefficients of s^0 .. s^order).
    """

    stochastic = False
    Options = PolynomialOptions
    profile: np.ndarray

    def __init__(self, **options):
        self.options = build_options(self.Options, options)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        duration = shortest_duration(problem, self.profile)
        if duration == 0:  # start equals goal: stand still
            coefficients = np.zeros((1, len(self.profile), problem.dof))
            coefficients[0, 0] = problem.q_start
            return Plan(PiecewisePolynomial([0.0, 0.0], coefficients), time.perf_counter() - start,
                        PlanStatus.OK, {"peak_factors": peak_derivatives(self.profile).tolist()})
        powers = duration ** np.arange(len(self.profile))
        coefficients = (self.profile / powers)[:, None] * problem.displacement[None, :]
        coefficients[0] += problem.q_start
        trajectory = PiecewisePolynomial([0.0, duration], coefficients[None])
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK,
                    {"peak_factors": peak_derivatives(self.profile).tolist()})


class CubicPlanner(PolynomialPlanner):
    """Cubic rest-to-rest polynomial (``poly3``); its acceleration jumps at both ends."""

    name = "poly3"
    profile = np.array([0.0, 0.0, 3.0, -2.0])


class QuinticPlanner(PolynomialPlanner):
    """Quintic rest-to-rest polynomial with zero end accelerations (``poly5``)."""

    name = "poly5"
    profile = np.array([0.0, 0.0, 0.0, 10.0, -15.0, 6.0])
