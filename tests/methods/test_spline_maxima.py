"""Per-segment maxima: equal to the maxima over the roots of the critical polynomials (built from
their definitions, solved by numpy.roots) on random and degenerate splines, the velocity on every
one, never above them, inf for a reversed time law."""

from __future__ import annotations

import numpy as np
import pytest

from methods import bspline, spline_maxima


def _reference(T: np.ndarray, R: np.ndarray) -> np.ndarray:
    """(3, pop, columns): max of |V|, |A|, |J| over u in {0, 1} and the real roots in [0, 1] of
    P, M, K, built from their definitions with numpy's polynomial arithmetic and solved by
    numpy.roots, one segment at a time."""
    pop, n, columns = R.shape
    D = spline_maxima._derivative_rows(n)
    out = np.zeros((3, pop, columns))
    for i in range(pop):
        time = (D @ T[i]).reshape(3, -1).T
        for j in range(columns):
            for rho1, t1 in zip((D @ R[i, :, j]).reshape(3, -1).T, time):
                t2 = np.polyder(t1)
                P = np.polysub(np.polymul(np.polyder(rho1), t1), np.polymul(rho1, t2))
                M = np.polysub(np.polymul(np.polyder(P), t1), 3 * np.polymul(P, t2))
                K = np.polysub(np.polymul(np.polyder(M), t1), 5 * np.polymul(M, t2))
                for quantity, (numerator, critical, power) in enumerate(((rho1, P, 1), (P, M, 3), (M, K, 5))):
                    u = [0.0, 1.0]
                    nonzero = np.flatnonzero(critical)
                    if len(nonzero) and len(critical) - nonzero[0] > 1:
                        u += [r.real for r in np.roots(critical[nonzero[0]:]) if abs(r.imag) < 1e-9 and 0 <= r.real <= 1]
                    u = np.array(u)
                    value = np.max(np.abs(np.polyval(numerator, u)) / np.polyval(t1, u) ** power)
                    out[quantity, i, j] = max(out[quantity, i, j], value)
    return out


def _population(kind: str, rng: np.random.Generator, pop: int = 40):
    """T (pop, 10), R (pop, 10, columns) of random clamped splines: "ga" as bspline-ga searches
    them (increments within 5 %, ratios in [0, 1]), "wide" (increments 0.25-1, ratios in
    [-0.2, 1.2]), "uniform time" (t(u) linear on every segment: the jerk is constant on each),
    "per joint" (wide, 3 independent columns)."""
    if kind == "uniform time":
        increments = np.full((pop, 9), 0.5)
    elif kind == "ga":
        increments = rng.uniform(0.475, 0.525, (pop, 9))
    else:
        increments = rng.uniform(0.25, 1.0, (pop, 9))
    columns = 3 if kind == "per joint" else 1
    interior = rng.uniform(*((0.0, 1.0) if kind == "ga" else (-0.2, 1.2)), (pop, 4, columns))
    R = bspline.clamped_control_points(np.zeros(columns), np.ones(columns), interior)
    return bspline.time_control_points(increments), R


@pytest.mark.parametrize("kind", ["ga", "wide", "uniform time", "per joint"])
def test_maxima_equal_the_roots_of_the_critical_polynomials(kind):
    T, R = _population(kind, np.random.default_rng(7))
    found = spline_maxima.population_maxima(T, R)
    reference = _reference(T, R)
    np.testing.assert_allclose(found, reference, rtol=1e-12)


def test_velocity_is_exact_in_closed_form_and_nothing_is_above_the_roots():
    """The velocity from the roots of P is exact on every spline (no grid to miss a hump); no
    maximum is above the reference by more than rounding."""
    T, R = _population("per joint", np.random.default_rng(11), pop=150)
    found = spline_maxima.population_maxima(T, R)
    reference = _reference(T, R)
    np.testing.assert_allclose(found[0], reference[0], rtol=1e-12)
    assert np.all(found <= reference * (1 + 1e-12))


def test_maxima_agree_with_dense_sampling():
    """2048 samples with a parabolic refinement: within 1e-9 (the refinement may overshoot a
    maximum by ~1e-10, which is why the exact values are not tested against it as a bound)."""
    T, R = _population("wide", np.random.default_rng(8), pop=20)
    found = spline_maxima.population_maxima(T, R)
    dense = np.array(bspline.population_extrema(T, R, 2048))
    np.testing.assert_allclose(found, dense, rtol=1e-9)


def test_a_reversed_time_law_gives_infinite_maxima():
    T, R = _population("wide", np.random.default_rng(9), pop=3)
    T[1] = T[1][::-1].copy()
    found = spline_maxima.population_maxima(T, R)
    assert np.all(np.isinf(found[:, 1])) and np.all(np.isfinite(found[:, [0, 2]]))
