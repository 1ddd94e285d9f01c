"""Per-segment maxima of |velocity|, |acceleration|, |jerk| of parametric cubic B-splines, for
whole populations, from the segments' critical polynomials.

On a segment write t'(u) = d u^2 + e u + f (> 0) and rho'(u) = a u^2 + b u + c (rho: a ratio
or joint coordinate). Then, with ' = d/du,

    V = rho'/t',  A = P/t'^3,  J = M/t'^5,   P = rho'' t' - rho' t''  (quadratic),
    M = P' t' - 3 P t''  (cubic),   K = M' t' - 5 M t''  (quartic),

and V' = P/t'^2, A' = M/t'^4, J' = K/t'^6: the interior extrema of V, A, J are the roots in
(0, 1) of P, M, K. :func:`population_maxima` evaluates |V|, |A|, |J| on a grid of ``samples``
u per segment (both ends included), moves the largest sample of every segment by
:data:`NEWTON_STEPS` Newton steps onto the nearby root of its critical polynomial and keeps the
larger value. The result is never above the true maximum (every point is in [0, 1]) and equals
it whenever the grid's largest sample lies in the hump of the true maximum; otherwise it is low
by less than the grid's error on that hump. How exact it is, measured against the roots of P,
M, K (``numpy.roots``): ``docs/methods.md#how-exact-the-fitness-is``.

Everything is a few whole-population array operations (matrix products for the coefficients
and the grid, elementwise Newton steps on V, A and J stacked); the cost does not depend on the
data.
"""

from __future__ import annotations

import functools

import numpy as np

from methods import bspline

#: grid points per segment, both ends included (docs/methods.md: the error measurement)
SAMPLES = 8
#: Newton steps from the grid's largest sample to the critical point
NEWTON_STEPS = 3


@functools.lru_cache(maxsize=None)
def _derivative_coefficients(n: int) -> np.ndarray:
    """(n, 3 S) C with (P @ C)[..., 3 i + r] the coefficient of u^(2 - r) of dP/du on segment i."""
    segments = n - 3
    rows = np.stack([3 * bspline.BASIS[0], 2 * bspline.BASIS[1], bspline.BASIS[2]])  # (3, 4): u^2, u, 1
    matrix = np.zeros((n, segments, 3))
    for i in range(segments):
        matrix[i:i + 4, i, :] = rows.T
    return matrix.reshape(n, 3 * segments)


def _critical_polynomials(a, b, c, d, e, f):
    """Coefficients (highest first) of P, M, K from rho' = a u^2 + b u + c, t' = d u^2 + e u + f
    (each coefficient an array of the same shape): the expansions of the definitions above."""
    p2, p1, p0 = a * e - b * d, 2 * (a * f - c * d), b * f - c * e
    m3, m2 = -4 * p2 * d, -p2 * e - 5 * p1 * d
    m1, m0 = 2 * p2 * f - 2 * p1 * e - 6 * p0 * d, p1 * f - 3 * p0 * e
    k4, k3 = -7 * m3 * d, -2 * m3 * e - 8 * m2 * d
    k2, k1, k0 = 3 * m3 * f - 3 * m2 * e - 9 * m1 * d, 2 * m2 * f - 4 * m1 * e - 10 * m0 * d, m1 * f - 5 * m0 * e
    return (p2, p1, p0), (m3, m2, m1, m0), (k4, k3, k2, k1, k0)


@functools.lru_cache(maxsize=None)
def _grid(samples: int) -> np.ndarray:
    """(samples, 4) u^3, u^2, u, 1 on the grid u = 0 .. 1."""
    u = np.linspace(0.0, 1.0, samples)
    return np.stack([u ** 3, u ** 2, u, np.ones_like(u)], axis=1)


def _horner(coefficients: np.ndarray, u: np.ndarray) -> np.ndarray:
    """sum_k coefficients[k] u^(K - k) for coefficients (K + 1, N), u (N,)."""
    value = coefficients[0]
    for row in coefficients[1:]:
        value = value * u + row
    return value


def population_maxima(T, R, samples: int = SAMPLES):
    """Max |velocity|, |acceleration|, |jerk| over the whole motion, per individual and column.

    Parameters
    ----------
    T : (pop, n) s, time control points; where t(u) is not strictly increasing
        (:func:`methods.bspline.is_time_monotone`) the result is ``inf``
    R : (pop, n, columns), control points of the coordinate (ratios, or rad)
    samples : grid points per segment (>= 2), both ends included

    Returns
    -------
    velocity, acceleration, jerk : each (pop, columns), per s, s^2, s^3 in R's unit
    """
    T = np.asarray(T, dtype=float)
    R = np.asarray(R, dtype=float)
    pop, n, columns = R.shape
    segments = n - 3
    C = _derivative_coefficients(n)
    # one column per (segment, individual, column), segment-major: rho' = a u^2 + b u + c,
    # t' = d u^2 + e u + f
    count = segments * pop * columns
    rho1 = (np.swapaxes(R, 1, 2) @ C).reshape(pop, columns, segments, 3).transpose(3, 2, 0, 1).reshape(3, count)
    t1 = (T @ C).reshape(pop, segments, 3).transpose(2, 1, 0)[..., None]
    t1 = np.broadcast_to(t1, (3, segments, pop, columns)).reshape(3, count)
    # V, A, J side by side (3 N columns): numerators rho', P, M as cubics, critical P, M, K as quartics
    numerators, critical = np.zeros((4, 3 * count)), np.zeros((5, 3 * count))
    numerators[1:, :count] = rho1
    P, M, K = _critical_polynomials(*rho1, *t1)
    for rows, block in ((P, 1), (M, 2)):
        numerators[4 - len(rows):, block * count:(block + 1) * count] = rows
    for rows, block in ((P, 0), (M, 1), (K, 2)):
        critical[5 - len(rows):, block * count:(block + 1) * count] = rows
    grid = _grid(samples)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inverse = _odd_powers(1.0 / (grid[:, 1:] @ t1))  # 1 / t'^(1, 3, 5) on the grid
        sampled = np.abs(grid @ numerators)
        sampled *= inverse
        u = grid[sampled.argmax(axis=0), 2]
        slope = critical[:-1] * np.arange(4.0, 0.0, -1.0)[:, None]
        for _ in range(NEWTON_STEPS):
            u = np.minimum(np.maximum(u - _horner(critical, u) / _horner(slope, u), 0.0), 1.0)
        by_quantity = u.reshape(3, count)
        denominator = (t1[0] * by_quantity + t1[1]) * by_quantity + t1[2]  # t' at u, then t'^(1, 3, 5)
        square = denominator * denominator
        denominator[1] *= square[1]
        denominator[2] *= square[2] * square[2]
        value = np.abs(_horner(numerators, u)) / denominator.reshape(-1)
    exact = np.fmax(sampled.max(axis=0), value).reshape(3, segments, pop, columns).max(axis=1)  # NaN steps drop out
    return tuple(np.where(bspline.is_time_monotone(T)[None, :, None], exact, np.inf))


def _odd_powers(x: np.ndarray) -> np.ndarray:
    """(samples, 3 N): x, x^3, x^5 side by side for x (samples, N), by multiplication."""
    square = x * x
    cube = square * x
    return np.concatenate([x, cube, cube * square], axis=1)
