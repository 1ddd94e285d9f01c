"""A sweep of a torque suite: torque in every row's ratios, the judge's torque verdicts, every
feasible run at or above its bound, the report's torque parts."""

from __future__ import annotations

from bench.report.document import render
from bench.sweep.results_file import ResultSet
from bench.sweep.runner import run_sweep
from bench.sweep.suite import load_suite, parse_suite

from harness_helpers import TOY_REGISTRY


def test_a_sweep_of_the_dynamics_paper_task(tmp_path):
    table4 = load_suite("dynamics").tasks[0]
    payload = ", ".join(f"{key} = {value}" for key, value in table4.payload.items())
    text = (f'name = "torque"\nrobot = "aubo_i5"\n[[tasks]]\nname = "table4"\nq_start = {list(table4.q_start)}\n'
            f"q_goal = {list(table4.q_goal)}\nacceleration = {list(table4.acceleration)}\njerk = {list(table4.jerk)}\n"
            f"torque = {list(table4.torque)}\npayload = {{ {payload} }}\n"
            '[[methods]]\nname = "ruckig"\n[[methods]]\nname = "ruckig"\nlabel = "ruckig-torque-scaled"\ntorque = "scale"\n'
            '[[methods]]\nname = "toppra"\n'
            '[[methods]]\nname = "bspline-ga"\nlabel = "bspline-ga-per-joint"\nper_joint = true\njoint_deviation = 0.05\n'
            "population = 20\ngenerations = 10\n")
    suite = parse_suite(text, "torque.toml", TOY_REGISTRY)
    run_sweep(suite, tmp_path, seeds=2, workers=0, quiet=True, registry=TOY_REGISTRY)
    results = ResultSet(tmp_path)
    rows = {row["run_id"]: row for row in results.rows}
    assert all("torque" in row["max_ratio"] for row in rows.values())
    assert rows["table4__ruckig__s0"]["violated"] == ["torque"]  # the kinematic optimum breaks joint 4's torque
    assert rows["table4__ruckig-torque-scaled__s0"]["feasible"]
    assert "torque" not in rows["table4__toppra__s0"]["violated"]  # toppra holds the torques, not the jerk
    for row in rows.values():
        if row["feasible"]:
            assert row["duration_s"] >= row["lower_bound_s"] and row["max_ratio"]["torque"] <= 1 + 1e-3
    assert sum(row["feasible"] for row in rows.values()) >= 3
    text = render(tmp_path).read_text()
    assert "| torque |" in text and "best known" in text and "table4_torque_peers.png" in text
