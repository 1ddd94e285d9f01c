"""Figures take any number of joints and methods grouped by six, and stay legible with an outlier
100x worse than the rest (the PNG is written at the size the layout asks for)."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from bench.report import figures, result_figures
from bench.report.styles import style
from methods.ruckig_planner import RuckigPlanner


def _curves(problem, labels):
    """Real curves (Ruckig, time-stretched per label so that they differ)."""
    trajectory = RuckigPlanner().plan(problem).trajectory
    curves = {}
    for k, label in enumerate(labels):
        t = np.linspace(0.0, trajectory.duration, 200)
        q, qd, qdd, qddd = trajectory.evaluate(t)
        curves[label] = {"t": t * (1 + 0.1 * k), "q": q, "qd": qd, "qdd": qdd, "qddd": qddd}
    return curves


@pytest.mark.parametrize("dof", [6, 7, 2])
def test_the_profile_figure_has_a_column_per_joint(tmp_path, paper_problem, dof):
    labels = ["ruckig", "toppra", "poly5"]
    joints = np.arange(dof) % 6  # a 7-joint arm's figure from the AUBO's curves, a joint repeated
    curves = {label: {key: value if key == "t" else value[:, joints] for key, value in curve.items()}
              for label, curve in _curves(paper_problem, labels).items()}
    limits = {name: getattr(paper_problem, name)[joints] for name in ("velocity", "acceleration", "jerk")}
    path = figures.profile_figure(curves, limits, {label: style(label) for label in labels}, tmp_path / "profiles.png")
    height, width, _ = matplotlib.image.imread(path).shape
    assert width == round(figures.DPI * (1.0 + 2.1 * dof)) and height == 800


def test_the_gap_figure_takes_an_outlier_and_a_method_without_feasible_runs(tmp_path):
    rng = np.random.default_rng(0)
    rows = [result_figures.GapRow("ruckig", np.zeros(50), 50),
            result_figures.GapRow("bspline-ga", 0.02 + 0.003 * rng.standard_normal(250), 250),
            result_figures.GapRow("bspline-random", 1.5 + 0.2 * rng.standard_normal(250), 250),
            result_figures.GapRow("toppra", np.zeros(0), 50)]
    path = result_figures.gap_figure([rows[:2], rows[2:]], {row.label: style(row.label) for row in rows},
                                     tmp_path / "gap.png")
    assert matplotlib.image.imread(path).shape[1] == 950


def test_the_convergence_figure_takes_several_optimisers_per_panel(tmp_path):
    evaluations = np.arange(1, 11) * 100.0
    seeds = [(evaluations, 3.6 + np.exp(-evaluations / (300 + 50 * s))) for s in range(4)]
    late = [(evaluations, np.r_[np.nan, np.nan, 3.7 + np.exp(-evaluations[2:] / 400)]) for _ in range(3)]
    panel = result_figures.ConvergencePanel("7-segment B-spline", 3.4853, {"bspline-ga": seeds, "other-optimiser": late},
                                            ("best known 3.5644 s", 3.5644, style("bspline-nlp")))
    alone = result_figures.ConvergencePanel("bspline-uniform", 3.4853, {"bspline-uniform": seeds})
    labels = ["bspline-ga", "other-optimiser", "bspline-uniform", "bspline-nlp"]
    path = result_figures.convergence_figure([panel, alone], {label: style(label) for label in labels},
                                             tmp_path / "convergence.png")
    assert path.is_file()
    grid, (low, median, high) = result_figures.quantiles_over_seeds(late)
    assert np.isnan(median[:2]).all() and np.isfinite(median[2:]).all()  # none feasible yet, then found
    assert np.all(low[2:] <= median[2:]) and np.all(median[2:] <= high[2:])
    grid, (low, median, high) = result_figures.quantiles_over_seeds(seeds)
    np.testing.assert_allclose(median, np.median([best for _, best in seeds], axis=0))
    assert np.all(low < median) and np.all(median < high)  # four seeds apart: a band


def test_the_excess_axis_keeps_the_bound_a_short_way_below_zero():
    """Linear within 0.01 % of 0, a decade per unit beyond, and the bound's excess at -0.6 units
    whatever the family's gap; the inverse undoes it."""
    forward, inverse = result_figures._excess_transform(-2.22)
    y = np.array([-2.22, -1.0, 0.0, 0.005, 0.01, 0.1, 10.0])
    np.testing.assert_allclose(forward(y), [-0.6, -0.6 / 2.22, 0.0, 0.3, 0.6, 1.6, 3.6])
    np.testing.assert_allclose(inverse(forward(y)), y)
    assert result_figures._excess_transform(-40.0)[0](np.array([-40.0]))[0] == -0.6
