"""Per-segment maxima of |velocity|, |acceleration|, |jerk| of parametric cubic B-splines, for
whole populations, from the segments' critical polynomials.

On a segment write t'(u) = d u^2 + e u + f (> 0) and rho'(u) = a u^2 + b u + c (rho: a ratio
or joint coordinate). Then, with ' = d/du,

    V = rho'/t',  A = P/t'^3,  J = M/t'^5,   P = rho'' t' - rho' t''  (quadratic),
    M = P' t' - 3 P t''  (cubic),   K = M' t' - 5 M t''  (quartic),

and V' = P/t'^2, A' = M/t'^4, J' = K/t'^6: the interior extrema of V, A, J are the roots in
(0, 1) of P, M, K. :func:`population_maxima` takes |V| at both ends and at the roots of the
quadratic P in closed form (exact), and |A|, |J| on a grid of ``samples`` u per segment (both
ends included), moving the largest sample of every segment by :data:`NEWTON_STEPS` Newton steps
onto the nearby root of M or K and keeping the larger value. The result is never above the true
maximum (every point is in [0, 1]); for A and J it equals it whenever the grid's largest sample
lies in the hump of the true maximum, otherwise it is low by less than the grid's error on that
hump. How exact it is, measured against the roots of P, M, K (``numpy.roots``):
``docs/methods.md#how-exact-the-fitness-is``.

Everything is a few whole-population array operations; the cost does not depend on the data.
"""

from __future__ import annotations

import functools

import numpy as np

from methods import bspline

#: grid points per segment for |A| and |J|, both ends included (docs/methods.md: the error measurement)
SAMPLES = 8
#: Newton steps from the grid's largest sample to the critical point
NEWTON_STEPS = 3
#: (4, 1) the powers of a quartic's terms: its derivative's coefficients, highest first
_SLOPE_WEIGHTS = np.arange(4.0, 0.0, -1.0)[:, None]


@functools.lru_cache(maxsize=None)
def _derivative_rows(n: int) -> np.ndarray:
    """(3 S, n) D: (D @ X)[r S + i] is the coefficient of u^(2 - r) of dX/du on segment i, for
    control points X (n, ...) of an n-point cubic B-spline with S = n - 3 segments."""
    segments = n - 3
    rows = np.stack([3 * bspline.BASIS[0], 2 * bspline.BASIS[1], bspline.BASIS[2]])  # (3, 4): u^2, u, 1
    matrix = np.zeros((3, segments, n))
    for i in range(segments):
        matrix[:, i, i:i + 4] = rows
    return matrix.reshape(3 * segments, n)


@functools.lru_cache(maxsize=None)
def _chain_matrix(degree: int, m: int) -> np.ndarray:
    """(degree + 2, 3 (degree + 1)) G: G @ (X (x) t') are the coefficients, highest first, of
    X' t' - m X t'' for X of ``degree`` and the quadratic t', with X (x) t' the rows X[i] t'[j]
    at 3 i + j (u^p times u^q gives (p - m q) u^(p + q - 1))."""
    matrix = np.zeros((degree + 2, degree + 1, 3))
    for i in range(degree + 1):
        for j in range(3):
            p, q = degree - i, 2 - j
            if p + q:
                matrix[degree + 2 - p - q, i, j] = p - m * q
    return matrix.reshape(degree + 2, -1)


def _critical_polynomials(rho1: np.ndarray, t1: np.ndarray):
    """The numerators and critical polynomials of A and J, coefficients highest first, from those
    of rho' and t' (each (3, N)): numerators (2, 4, N) P and M, critical (5, 2 N) M and K side by
    side (P's u^3 terms cancel and M has no u^4 term: leading zeros)."""
    count = t1.shape[1]
    numerators, critical = np.empty((2, 4, count)), np.empty((5, 2 * count))

    def chain(X, degree, m, out):
        return np.matmul(_chain_matrix(degree, m), (X[:, None] * t1[None]).reshape(-1, count), out=out)

    P = chain(rho1, 2, 1, numerators[0])
    M = chain(P, 3, 3, critical[:, :count])
    numerators[1] = M[1:]
    chain(M[1:], 3, 5, critical[:, count:])
    return numerators, critical


@functools.lru_cache(maxsize=None)
def _grid(samples: int) -> np.ndarray:
    """(samples, 4) u^3, u^2, u, 1 on the grid u = 0 .. 1."""
    u = np.linspace(0.0, 1.0, samples)
    return np.stack([u ** 3, u ** 2, u, np.ones_like(u)], axis=1)


def _horner(coefficients, u: np.ndarray) -> np.ndarray:
    """sum_k coefficients[k] u^(K - k) for K + 1 coefficient arrays broadcasting with u."""
    value = coefficients[0] * u
    value += coefficients[1]
    for row in coefficients[2:]:
        value *= u
        value += row
    return value


def population_maxima(T, R, samples: int = SAMPLES):
    """Max |velocity|, |acceleration|, |jerk| over the whole motion, per individual and column.

    Parameters
    ----------
    T : (pop, n) s, time control points; where t(u) is not strictly increasing
        (:func:`methods.bspline.is_time_monotone`) the result is ``inf``
    R : (pop, n, columns), control points of the coordinate (ratios, or rad)
    samples : grid points per segment (2 .. 1000) for |A| and |J|, both ends included

    Returns
    -------
    (3, pop, columns) velocity, acceleration, jerk, per s, s^2, s^3 in R's unit
    """
    T = np.asarray(T, dtype=float)
    R = np.asarray(R, dtype=float)
    pop, n, columns = R.shape
    segments = n - 3
    D = _derivative_rows(n)
    # rows: rho' = a u^2 + b u + c and t' = d u^2 + e u + f; one column per (segment, individual,
    # column), segment-major
    count = segments * pop * columns
    rho1 = (D @ np.swapaxes(R, 0, 1).reshape(n, pop * columns)).reshape(3, count)
    t1 = D @ T.T
    t1 = (np.repeat(t1, columns, axis=1) if columns > 1 else t1).reshape(3, count)
    numerators, critical = _critical_polynomials(rho1, t1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        velocity = _velocity_maxima(rho1, t1, numerators[0, 1:])
        refined = _refined_maxima(numerators, critical, t1, samples)
    maxima = np.concatenate([velocity, refined]).reshape(3, segments, pop, columns).max(axis=1)
    monotone = bspline.is_time_monotone(T)
    return maxima if monotone.all() else np.where(monotone[None, :, None], maxima, np.inf)


def _velocity_maxima(rho1: np.ndarray, t1: np.ndarray, P) -> np.ndarray:
    """(1, N) max |rho'/t'| on [0, 1]: at u = 0, 1 and the roots of the quadratic P (the stable
    closed form; a root outside [0, 1] is clipped onto it, a complex pair gives the vertex, a
    0/0 is NaN and drops out). rho1, t1 : (3, N); P : (3, N)."""
    p2, p1, p0 = P
    q = -0.5 * (p1 + np.copysign(np.sqrt(np.maximum(p1 * p1 - 4 * p2 * p0, 0.0)), p1))
    u = np.empty((4, len(q)))
    u[0], u[1] = 0.0, 1.0
    np.divide(q, p2, out=u[2])
    np.divide(p0, q, out=u[3])
    np.clip(u[2:], 0.0, 1.0, out=u[2:])
    velocity = _horner(rho1, u)
    velocity /= _horner(t1, u)
    return np.fmax.reduce(np.abs(velocity, out=velocity), axis=0)[None]


def _refined_maxima(numerators: np.ndarray, critical: np.ndarray, t1: np.ndarray, samples: int) -> np.ndarray:
    """(2, N) max |P/t'^3| (acceleration) and |M/t'^5| (jerk) on [0, 1]: the grid's largest
    sample of each, Newton-refined onto the nearby root of M or K. numerators (2, 4, N) and
    critical (5, 2 N) as :func:`_critical_polynomials` returns them, t1 (3, N)."""
    count = t1.shape[1]
    grid = _grid(samples)
    inverse = 1.0 / (grid[:, 1:] @ t1)  # 1 / t' on the grid, then 1 / t'^3, 1 / t'^5
    square = inverse * inverse
    powers = np.empty((2, samples, count))
    np.multiply(square, inverse, out=powers[0])
    np.multiply(powers[0], square, out=powers[1])
    sampled = grid @ numerators  # (2, samples, N)
    np.abs(sampled, out=sampled)
    sampled *= powers
    largest = sampled.max(axis=1)
    # u of each column's first largest sample, without argmax (slow along a short axis): the
    # weights 2^-k of the samples equal to the largest sum to a number of binary exponent 1 - k
    tied = np.equal(sampled, largest[:, None], out=powers, casting="unsafe")
    u = (1 - np.frexp(2.0 ** -np.arange(samples) @ tied)[1].reshape(-1)) / (samples - 1)
    slope = critical[:-1] * _SLOPE_WEIGHTS
    for _ in range(NEWTON_STEPS):  # unclipped until the end: a maximum at u = 0 or 1 is a grid sample
        step = _horner(critical, u)
        step /= _horner(slope, u)
        u -= step
    u = np.clip(u, 0.0, 1.0, out=u).reshape(2, count)
    denominator = _horner(t1, u)  # t' at u, then t'^(3, 5)
    square = denominator * denominator
    denominator *= square
    denominator[1] *= square[1]
    value = _horner(np.swapaxes(numerators, 0, 1), u)
    np.abs(value, out=value)
    value /= denominator
    return np.fmax(largest, value)  # NaN steps drop out
