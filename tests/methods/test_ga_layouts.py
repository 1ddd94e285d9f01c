"""The genome layouts of bspline-ga's family (methods/ga_layouts.py)."""

from __future__ import annotations

import numpy as np
import pytest

from methods import bspline, ga_layouts


def test_shape_genes_are_the_third_differences_and_the_ends_stay_clamped():
    genes = np.random.default_rng(1).uniform(-0.2, 0.2, (3, 4))
    ratios = ga_layouts.ThirdDifferenceShape(1, 0.2).ratios(genes)  # (3, 4, 1)
    R = bspline.clamped_control_points(np.zeros(1), np.ones(1), ratios)[:, :, 0]
    third = R[:, 3:] - 3 * R[:, 2:-1] + 3 * R[:, 1:-2] - R[:, :-3]
    np.testing.assert_allclose(third[:, list(ga_layouts.SHAPE_SEGMENTS)], genes, atol=1e-12)


def test_eq_9_interpolates_the_path_points():
    V = np.array([0.0, 0.1, 0.3, 0.5, 0.6, 0.8, 0.9, 1.0])
    P = ga_layouts.interpolate_path_points(V)
    np.testing.assert_allclose(bspline.knot_times(P), V, atol=1e-12)  # (P_k + 4 P_k+1 + P_k+2) / 6 = V_k
    assert P[0] == pytest.approx(P[1]) and P[-1] == pytest.approx(P[-2])  # boundary rows as printed
