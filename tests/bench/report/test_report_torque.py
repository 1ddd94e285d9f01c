"""The report of a suite with torque limits: best known beside the bound, the torque column and
figure, the paper's task under other limits, and the "does the path matter" table."""

from __future__ import annotations

import re

import pytest

from bench.report.document import render
from methods import Problem
from methods.bspline_ga import BSplineGAPlanner
from methods.ruckig_planner import RuckigPlanner

from results_builder import build_folder, hand_row as _hand, write_rows

CONFIGS = [
    ("bspline-ga", BSplineGAPlanner, {"population": 10, "generations": 3}),
    ("bspline-ga-per-joint", BSplineGAPlanner, {"population": 10, "generations": 3, "per_joint": True}),
    ("ruckig", RuckigPlanner, {}),
    ("ruckig-torque-scaled", RuckigPlanner, {"torque": "scale"}),
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory, dynamics_problem):
    folder = tmp_path_factory.mktemp("torque")
    short = Problem(dynamics_problem.robot, [0.0, 0.3, 0.6, -0.2, 0.4, 0.0], [0.2, 0.1, 0.9, 0.1, 0.3, 0.4],
                    torque=dynamics_problem.torque)
    rows = build_folder(folder, "torque", {"table4": dynamics_problem, "short": short}, CONFIGS, seeds=2)
    return folder, rows, render(folder).read_text()


def test_the_bound_table_gives_the_best_known_duration_and_says_it_is_a_bound(folder):
    _, rows, text = folder
    best = min(row["duration_s"] for row in rows if row["task"] == "table4" and row["feasible"])
    by = sorted({row["method"] for row in rows if row["task"] == "table4" and row["feasible"]
                 and row["duration_s"] == best})
    assert re.search(rf"^\| table4 \| \d\.\d{{4}} \| yes \| {best:.4f} \| {re.escape(', '.join(by))} \|$", text, re.M)
    assert "it is a bound, not a target" in text and "**gap to best**" in text


def test_the_paper_task_under_other_limits_has_a_torque_column_and_no_paper_times(folder):
    _, rows, text = folder
    section = text.split("## The paper's task (`table4`) under this suite's limits")[1].split("\n## ")[0]
    assert "paper (s)" not in section and "3.7341" not in section
    assert "| method | ours (s) | 95 % CI (s) | feasible | velocity | acceleration | jerk | torque | gap | gap to best |" \
        in section
    ruckig = next(row for row in rows if row["run_id"] == "table4__ruckig__s0")
    assert ruckig["max_ratio"]["torque"] > 1  # the kinematic optimum breaks the torque limit
    assert re.search(rf"^\| ruckig \| .* \| {ruckig['max_ratio']['torque']:.3f} \| — \| — \|$", section, re.M)
    assert "violates torque: torque limit exceeded on joint 4" in section
    for key in ("paper", "peers"):
        assert f"![torques: the {'paper' if key == 'paper' else 'peers'}" in section
    assert (folder[0] / "figures" / "table4_torque_peers.png").is_file()
    assert (folder[0] / "figures" / "table4_torque_paper.png").is_file()


def test_optimality_has_the_gap_to_best(folder):
    _, rows, text = folder
    section = text.split("## Optimality")[1].split("\n## ")[0]
    assert "| median gap to best |" in section.splitlines()[4]


def test_a_kinematic_report_has_no_torque_parts(tmp_path, paper_problem):
    build_folder(tmp_path, "kinematic", {"table4": paper_problem}, [("ruckig", RuckigPlanner, {})], seeds=1)
    text = render(tmp_path).read_text()
    assert "| torque |" not in text and "Torque limits" not in text
    assert "best known" not in text and "gap to best" not in text and "## Paper reproduction (task `table4`)" in text


def test_does_the_path_matter_compares_each_free_path_with_its_twin(tmp_path):
    ga = "bspline-ga"
    rows = [_hand("a", "ga", s, d, name=ga, stochastic=True, bound=1.0) for s, d in enumerate([2.00, 2.10, 2.20])]
    rows += [_hand("a", "ga-pj", s, d, name=ga, options={"per_joint": True}, stochastic=True, bound=1.0)
             for s, d in enumerate([1.90, 1.95, 2.40])]
    rows += [_hand("b", "ga", 0, 3.0, name=ga, stochastic=True, bound=1.0),
             _hand("b", "ga-pj", 0, 3.3, name=ga, options={"per_joint": True}, stochastic=True, bound=1.0)]
    rows += [_hand("a", "other-pj", 0, 1.0, name=ga, options={"per_joint": True, "samples": 16}, bound=1.0)]  # no twin
    write_rows(tmp_path, rows)
    text = render(tmp_path).read_text()
    section = text.split("## Does the path matter?")[1].split("\n## ")[0]
    # a: median 1.95 against 2.10 -> -7.14 %; b: 3.3 against 3.0 -> +10.00 %
    assert "| ga-pj | ga | 2/2 | 1/2 | +1.43 % | -7.14 % to +10.00 % |" in section
    assert "| a | 1.9500 [1.9000, 2.4000] | 2.1000 [2.0000, 2.2000] | -7.14 % |" in section
    assert "other-pj" not in section
