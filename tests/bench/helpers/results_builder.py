"""Results folders built by hand for the report, gate and export tests: real plans from real
planners, judged by the real judge, written in the harness contract's layout (results.jsonl,
metadata.json, trajectories/*.npz) without the runner, so these tests do not depend on it."""

from __future__ import annotations

import json
from pathlib import Path

from bench.judge import judge
from bench.judge import lower_bound
from bench.sweep.trajectory_file import write_npz
from methods.plan import PlanStatus


def run_row(folder: Path, suite: str, task: str, problem, label: str, planner, options: dict, seed: int,
            store_trajectory: bool = True) -> dict:
    """Plan, judge and store one run; returns its row."""
    plan = planner.plan(problem, seed=seed)
    bound = lower_bound(problem)
    run_id = f"{task}__{label}__s{seed}"
    row = {"run_id": run_id, "suite": suite, "task": task, "robot": problem.robot.name, "method": label, "seed": seed,
           "lower_bound_s": bound, "planning_time_s": plan.planning_time_s,
           "config": {"name": planner.name, "options": options}, "stats": plan.stats,
           "message": plan.message, "stochastic": bool(planner.stochastic), "trajectory": None}
    if plan.status is PlanStatus.FAILED or plan.trajectory is None:
        row.update(status="failed", feasible=False, duration_s=None, gap=None,
                   max_ratio=dict.fromkeys(("velocity", "acceleration", "jerk")), boundary_error=None,
                   reasons=[plan.message], violated=[])
        return row
    verdict = judge(problem, plan.trajectory).to_dict()
    row.update(verdict)
    row["status"] = "ok" if verdict["feasible"] else "infeasible"
    row["gap"] = verdict["duration_s"] / bound - 1 if bound else None
    if store_trajectory:
        (folder / "trajectories").mkdir(parents=True, exist_ok=True)
        write_npz(folder / "trajectories" / f"{run_id}.npz", plan.trajectory)
        row["trajectory"] = f"trajectories/{run_id}.npz"
    return row


def build_folder(folder: Path, suite: str, tasks: dict, configs: list[tuple], seeds: int = 2,
                 metadata: bool = True, store_trajectories: bool = True) -> list[dict]:
    """Run every config on every task and write the folder.

    Parameters
    ----------
    tasks : task name -> Problem
    configs : (label, planner class, options) in suite order
    seeds : seeds 0..seeds-1 for stochastic planners (deterministic ones: seed 0)

    Returns
    -------
    the rows, as written to results.jsonl (sorted by task, method, seed)
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for task, problem in tasks.items():
        for label, planner_class, options in configs:
            planner = planner_class(**options)
            for seed in range(seeds) if planner.stochastic else [0]:
                rows.append(run_row(folder, suite, task, problem, label, planner, options, seed, store_trajectories))
    write_rows(folder, rows)
    if metadata:
        robot = next(iter(tasks.values())).robot
        (folder / "metadata.json").write_text(json.dumps({
            "suite": suite, "robot": robot.name, "seeds": seeds,
            "tasks": [task_definition(name, p) for name, p in tasks.items()],
            "methods": [{"label": label, "name": cls.name, "options": options, "stochastic": bool(cls.stochastic)}
                        for label, cls, options in configs],
            "trajbench_version": "0.1.0", "git_commit": None, "packages": {"numpy": "test"},
            "cpu": "test cpu", "python": "3.11", "date": "2025-01-01T00:00:00Z", "command": "handmade",
            "lower_bounds": {name: lower_bound(p) for name, p in tasks.items()},
        }), encoding="utf-8")
    return rows


def task_definition(name: str, p) -> dict:
    """The metadata's definition of task ``name``, the Problem ``p`` (torque and payload where set)."""
    definition = {"name": name, "robot": p.robot.name, "q_start": p.q_start.tolist(), "q_goal": p.q_goal.tolist(),
                  "velocity": p.velocity.tolist(), "acceleration": p.acceleration.tolist(), "jerk": p.jerk.tolist()}
    if p.torque is not None:
        definition["torque"] = p.torque.tolist()
    if p.payload is not None:
        I = p.payload.inertia
        definition["payload"] = {"mass": p.payload.mass, "com": p.payload.com.tolist(),
                                 "inertia": [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]}
    return definition


def write_rows(folder: Path, rows: list[dict]) -> Path:
    """Write ``rows`` as ``folder/results.jsonl``, sorted by (task, method, seed)."""
    Path(folder).mkdir(parents=True, exist_ok=True)
    path = Path(folder) / "results.jsonl"
    ordered = sorted(rows, key=lambda row: (row["task"], row["method"], row["seed"]))
    path.write_text("".join(json.dumps(row) + "\n" for row in ordered), encoding="utf-8")
    return path


def hand_row(task, method, seed, duration, feasible=True, name=None, options=None, stochastic=False, bound=3.4853):
    """A row as the runner writes it, with made-up judged figures (to test the report's arithmetic)."""
    return {"run_id": f"{task}__{method}__s{seed}", "suite": "hand", "task": task, "method": method, "seed": seed,
            "status": "ok" if feasible else "infeasible", "feasible": feasible, "duration_s": duration,
            "lower_bound_s": bound, "gap": duration / bound - 1, "planning_time_s": 0.01,
            "max_ratio": {"velocity": 0.5, "acceleration": 1.0, "jerk": 1.0 if feasible else 1.5},
            "boundary_error": None, "trajectory": None, "config": {"name": name or method, "options": options or {}},
            "reasons": [] if feasible else ["jerk limit exceeded on joint 4"], "violated": [] if feasible else ["jerk"],
            "message": "", "stats": {}, "stochastic": stochastic}
