"""Exact per-segment maxima: equal to the maxima over the roots of the critical polynomials
(numpy.roots) on random and degenerate splines, never above them, inf for a reversed time law."""

from __future__ import annotations

import numpy as np
import pytest

from methods import bspline, spline_maxima


def _reference(T: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(3, pop, columns): max of |V|, |A|, |J| over u in {0, 1} and the real roots in [0, 1] of
    P, M, K, found by numpy.roots one segment at a time."""
    pop, n, columns = R.shape
    C = spline_maxima._derivative_coefficients(n)
    out = np.zeros((3, pop, columns))
    for i in range(pop):
        time = (T[i] @ C).reshape(-1, 3)
        for j in range(columns):
            for (a, b, c), (d, e, f) in zip((R[i, :, j] @ C).reshape(-1, 3), time):
                P, M, K = (np.array(x, dtype=float) for x in spline_maxima._critical_polynomials(a, b, c, d, e, f))
                for quantity, (numerator, critical, power) in enumerate((([a, b, c], P, 1), (P, M, 3), (M, K, 5))):
                    u = [0.0, 1.0]
                    nonzero = np.flatnonzero(critical)
                    if len(nonzero) and len(critical) - nonzero[0] > 1:
                        u += [r.real for r in np.roots(critical[nonzero[0]:]) if abs(r.imag) < 1e-9 and 0 <= r.real <= 1]
                    u = np.array(u)
                    value = np.max(np.abs(np.polyval(numerator, u)) / np.polyval([d, e, f], u) ** power)
                    out[quantity, i, j] = max(out[quantity, i, j], value)
    return out


def _population(kind: str, rng: np.random.Generator, pop: int = 40):
    if kind == "uniform time":  # t(u) linear on every segment: the jerk is constant on each
        increments = np.full((pop, 9), 0.5)
    else:
        increments = rng.uniform(0.25, 1.0, (pop, 9))
    columns = 3 if kind == "per joint" else 1
    interior = rng.uniform(-0.2, 1.2, (pop, 4, columns))
    R = bspline.clamped_control_points(np.zeros(columns), np.ones(columns), interior)
    return bspline.time_control_points(increments), R


@pytest.mark.parametrize("kind", ["wide", "uniform time", "per joint"])
def test_maxima_equal_the_roots_of_the_critical_polynomials(kind):
    T, R = _population(kind, np.random.default_rng(7))
    found = np.array(spline_maxima.population_maxima(T, R))
    reference = _reference(T, R)
    np.testing.assert_allclose(found, reference, rtol=1e-12)


def test_maxima_agree_with_dense_sampling():
    """2048 samples with a parabolic refinement: within 1e-9 (the refinement may overshoot a
    maximum by ~1e-10, which is why the exact values are not tested against it as a bound)."""
    T, R = _population("wide", np.random.default_rng(8), pop=20)
    found = np.array(spline_maxima.population_maxima(T, R))
    dense = np.array(bspline.population_extrema(T, R, 2048))
    np.testing.assert_allclose(found, dense, rtol=1e-9)


def test_a_reversed_time_law_gives_infinite_maxima():
    T, R = _population("wide", np.random.default_rng(9), pop=3)
    T[1] = T[1][::-1].copy()
    found = np.array(spline_maxima.population_maxima(T, R))
    assert np.all(np.isinf(found[:, 1])) and np.all(np.isfinite(found[:, [0, 2]]))
