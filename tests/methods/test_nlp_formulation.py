"""The bspline-nlp formulation: rows equal the B-spline's own derivatives at the samples, the
Jacobian is banded, blocks assemble with their bounds, the time scale is exact."""

from __future__ import annotations

import casadi
import numpy as np
import pytest

from methods import bspline
from methods.nlp_formulation import Formulation, NlpShape, sample_points


def _point(shape: NlpShape, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ratios = np.sort(rng.uniform(0, 1, (shape.free, shape.ratio_columns)), axis=0)
    return np.concatenate([rng.uniform(0.3, 0.7, shape.increments), ratios.ravel(order="F")])


@pytest.mark.parametrize("per_joint", [False, True])
def test_kinematic_rows_are_the_splines_derivatives_at_the_samples(paper_problem, per_joint):
    shape = NlpShape(paper_problem.dof, 5, 4, per_joint)
    form = Formulation.build(shape)
    x = _point(shape)
    g = np.asarray(casadi.Function("g", [form.x, form.p], [form.g])(x, form.parameters(paper_problem))).ravel()
    increments = x[:shape.increments]
    ratios = x[shape.increments:].reshape((shape.free, shape.ratio_columns), order="F")
    T = bspline.time_control_points(increments)
    Q = bspline.clamped_control_points(paper_problem.q_start, paper_problem.q_goal,
                                       paper_problem.q_start + ratios * paper_problem.displacement)
    expected = ([], [], [])
    limits = (paper_problem.velocity, paper_problem.acceleration, paper_problem.jerk)
    for segment, sampled in enumerate(sample_points(shape)):
        for u, orders in sampled:
            _, t1, t2, t3 = bspline.power_derivatives(bspline.segment_coefficients(T)[segment][:, None], np.array([[u]]))
            _, q1, q2, q3 = bspline.power_derivatives(bspline.segment_coefficients(Q)[segment], np.array([[u]]))
            derivatives = bspline.parametric_derivatives(t1, t2, t3, q1, q2, q3)  # (1, dof) rad/s^k
            for order in orders:
                normalised = derivatives[order][0] / limits[order]
                # shared ratios: one row, the ratio's derivative times max_j |d_j| / limit_j
                slowest = np.argmax(np.abs(paper_problem.displacement) / limits[order])
                expected[order].append(normalised if per_joint
                                       else normalised[slowest] * np.sign(paper_problem.displacement[slowest]))
    kinematic = np.concatenate([np.ravel(np.array(rows), order="F") for rows in expected])
    np.testing.assert_allclose(g[:len(kinematic)], kinematic, rtol=1e-10, atol=1e-12)
    interior = paper_problem.q_start + ratios * paper_problem.displacement
    np.testing.assert_allclose(g[len(kinematic):], interior.ravel(order="F"))
    lower, upper = form.bounds(paper_problem, 1e-3)["lbg"], form.bounds(paper_problem, 1e-3)["ubg"]
    assert len(lower) == len(upper) == len(g)


def test_every_kinematic_row_depends_on_its_own_segment_only(paper_problem):
    """3 time increments and 4 ratio control points per segment: a banded Jacobian."""
    shape = NlpShape(paper_problem.dof, 12, 6, False)
    form = Formulation.build(shape)
    kinematic = form.blocks[0]
    pattern = np.array(casadi.jacobian(kinematic.rows, form.x).sparsity())  # (rows, variables) bool
    assert pattern.shape == (kinematic.rows.shape[0], shape.variables)
    assert pattern[:, :shape.increments].sum(axis=1).max() <= 3
    assert pattern[:, shape.increments:].sum(axis=1).max() <= 4
    assert pattern.sum() <= 7 * pattern.shape[0]


def test_the_time_scale_puts_the_sampled_maxima_on_the_limits(paper_problem):
    shape = NlpShape(paper_problem.dof, 7, 16, False)
    form = Formulation.build(shape)
    g_of = casadi.Function("g", [form.x, form.p], [form.g])
    p = form.parameters(paper_problem)
    x = _point(shape, seed=2)
    scale = form.time_scale(np.asarray(g_of(x, p)).ravel(), margin=1e-3)
    x[:shape.increments] *= scale
    kinematic = np.abs(np.asarray(g_of(x, p)).ravel()[:form.blocks[0].rows.shape[0]])
    assert kinematic.max() == pytest.approx(1 - 1e-3, rel=1e-12)


@pytest.mark.parametrize("per_joint", [False, True])
def test_phase_one_keeps_the_rows_that_impose_every_other(paper_problem, per_joint):
    shape = NlpShape(paper_problem.dof, 5, 6, per_joint)
    form = Formulation.build(shape)
    x = _point(shape)
    x[:shape.increments] = 0.4  # every increment equal: t(u) linear
    g = np.asarray(casadi.Function("g", [form.x, form.p], [form.g])(x, form.parameters(paper_problem))).ravel()
    kept = form.common_time_rows()
    stands = form._common_time_map
    velocity = shape.segments * (shape.samples - 2) + shape.segments - 1  # interior samples, knots once
    knots, columns = shape.segments - 1, shape.ratio_columns  # acceleration: the knots; jerk: 1 a segment
    assert len(kept) == (velocity + knots + shape.segments) * columns + shape.free * paper_problem.dof
    assert np.all(stands[kept] == kept)
    twins = stands >= 0
    np.testing.assert_allclose(g[twins], g[stands[twins]], rtol=0, atol=1e-12)  # identical rows
    assert np.all(np.abs(g[~twins]) <= np.max(np.abs(g[kept])) + 1e-12)  # implied rows
    # the reduced phase 1 has the same rows as the full one at kept indices
    step_x, _, reduced = form.common_time(reduced=True)
    values = casadi.Function("g1", [step_x, form.p], [reduced])(np.concatenate([[0.4], x[shape.increments:]]),
                                                                form.parameters(paper_problem))
    np.testing.assert_allclose(np.asarray(values).ravel(), g[kept], rtol=0, atol=1e-12)
    lam = np.linspace(1.0, 2.0, len(kept))
    full = form.common_time_multipliers(lam)
    assert full.shape == g.shape and full.sum() == pytest.approx(lam.sum()) and np.all(full[~twins] == 0)
