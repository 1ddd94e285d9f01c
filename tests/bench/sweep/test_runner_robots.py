"""A sweep over tasks on several robots: each run on its task's robot, every feasible run at or
above its bound, the robots recorded in the rows and the metadata; a resume of a folder written
before rows carried their robot."""

from __future__ import annotations

import json
import sqlite3

from bench.sweep.results_file import ResultSet
from bench.sweep.runner import run_sweep
from bench.sweep.store import STORE_FILE
from bench.sweep.suite import load_suite, parse_suite

from harness_helpers import TOY_REGISTRY


def test_a_sweep_on_three_robots(tmp_path):
    full = load_suite("robots")
    first = {robot: next(task for task in full.tasks if task.robot == robot) for robot in full.robots}
    text = 'name = "three"\nrobot = "aubo_i5"\n' + "".join(
        f'[[tasks]]\nname = "{task.name}"\nrobot = "{task.robot}"\nq_start = {list(task.q_start)}\n'
        f"q_goal = {list(task.q_goal)}\n" for task in first.values())
    text += ('[[methods]]\nname = "ruckig"\n[[methods]]\nname = "poly5"\n'
             '[[methods]]\nname = "bspline-ga"\npopulation = 20\ngenerations = 10\n')
    suite = parse_suite(text, "three.toml", TOY_REGISTRY)
    summary = run_sweep(suite, tmp_path, seeds=2, workers=0, quiet=True, registry=TOY_REGISTRY)
    assert summary.counts["ok"] == 3 * 4
    results = ResultSet(tmp_path)
    assert results.robots == ["aubo_i5", "panda", "ur5"]
    for row in results.rows:
        assert row["robot"] == first[row["robot"]].robot and row["task"] == first[row["robot"]].name
        assert row["feasible"] and row["duration_s"] >= row["lower_bound_s"] * (1 - 1e-9)
    metadata = json.loads((tmp_path / "metadata.json").read_text())
    assert metadata["robots"] == ["aubo_i5", "panda", "ur5"]
    assert [task["robot"] for task in metadata["tasks"]] == ["aubo_i5", "panda", "ur5"]
    # a store whose sweeps list tasks without their robot (written before per-task robots) resumes
    with sqlite3.connect(tmp_path / STORE_FILE) as db:
        for sweep_id, text_ in db.execute("SELECT id, metadata FROM sweeps").fetchall():
            old = json.loads(text_)
            for task in old["tasks"]:
                del task["robot"]
            db.execute("UPDATE sweeps SET metadata = ? WHERE id = ?", (json.dumps(old), sweep_id))
    aubo_only = parse_suite(text.split("[[tasks]]")[0] + "[[tasks]]" + text.split("[[tasks]]")[1]
                            + '[[methods]]\nname = "ruckig"\n', "three.toml", TOY_REGISTRY)
    assert run_sweep(aubo_only, tmp_path, resume=True, workers=0, quiet=True, registry=TOY_REGISTRY).skipped == 1
