"""The report of results on several robots: the per-robot section (limit sources, median gap per
method and robot, which limit binds, figures per robot)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import robots
from bench.report.controller_csv import write_csv
from bench.report.document import render
from methods import Problem
from methods.polynomial import QuinticPlanner
from methods.ruckig_planner import RuckigPlanner

from results_builder import build_folder

CONFIGS = [("ruckig", RuckigPlanner, {}), ("poly5", QuinticPlanner, {})]


@pytest.fixture(scope="module")
def report(tmp_path_factory, paper_problem):
    folder = tmp_path_factory.mktemp("robots")
    panda = robots.load("panda")
    lower, upper = panda.limits.position_lower, panda.limits.position_upper
    tasks = {"table4": paper_problem, "panda-long": Problem(panda, lower + 0.2, upper - 0.2),
             "panda-short": Problem(panda, (lower + upper) / 2, (lower + upper) / 2 + 0.05)}
    rows = build_folder(folder, "handmade", tasks, CONFIGS, seeds=1)
    text = render(folder).read_text(encoding="utf-8")
    return folder, rows, text


def test_the_section_tables_every_robot(report):
    _, rows, text = report
    section = text.split("## Robots", 1)[1].split("\n## ", 1)[0]
    assert "| aubo_i5 | 6 | 1 |" in section and "| panda | 7 | 2 |" in section
    assert "libfranka rate_limiting.h kMaxJointJerk" in section
    poly5 = [row for row in rows if row["method"] == "poly5" and row["robot"] == "panda"]
    median = np.median([row["gap"] for row in poly5])
    assert re.search(rf"\| poly5 \| [^|]+ \| {re.escape(f'{100 * median:+.2f} %')} \(2/2\) \|", section)


def test_the_section_says_which_limit_binds(report):
    _, _, text = report
    assert "- **aubo_i5**: acceleration, jerk bind; velocity never (in the time-optimal motions)." in text
    # the long Panda move cruises at the velocity limit, the short one does not
    assert re.search(r"\| panda \| 1/2 tasks; \d/4 runs \|", text)


def test_figures_per_robot(report):
    folder, _, text = report
    for name in ("aubo_i5_gap.png", "panda_gap.png", "panda-long_profiles_peers.png", "panda-long_flange_path.png"):
        assert (folder / "figures" / name).is_file()
        assert f"figures/{name}" in text


def test_a_seven_joint_run_exports_seven_joints(report):
    folder, rows, _ = report
    run = next(row["run_id"] for row in rows if row["robot"] == "panda" and row["method"] == "ruckig")
    header = write_csv(folder, run, 100.0, controller=True).read_text().splitlines()[0].split(",")
    assert header == ["t_s", *(f"q{j}_rad" for j in range(1, 8)), *(f"qd{j}_rad_per_s" for j in range(1, 8))]


def test_one_robot_has_no_section(tmp_path, paper_problem):
    build_folder(tmp_path, "handmade", {"table4": paper_problem}, CONFIGS, seeds=1)
    assert "## Robots" not in render(tmp_path).read_text(encoding="utf-8")
