"""``trajbench perf --collision``: the judge's collision check, time per judge sample.

On the ten-obstacle scene of the obstacles suite (:data:`bench.perf.tasks.COLLISION_TASK`),
``ompl-nlp`` (seed 0) plans a collision-free motion that passes near the obstacles; the judge's
samples of it are taken once, then :func:`bench.judge.collision.check_collision` (the Panda's
capsules against every obstacle, certified between samples, refined where needed) is timed
``repeats`` times, and so are the whole judgement with and without the obstacles. Reported: the
median and min wall time per judge sample (amortised: the check computes distances at a stride
of the samples and refines, docs/judge.md#collision).
"""

from __future__ import annotations

import statistics
import time

from bench.judge import judge
from bench.judge.collision import check_collision
from bench.judge.sampling import evaluate_checked, read_breakpoints, sample_times
from bench.perf.tasks import COLLISION_TASK


def run_collision_perf(repeats: int = 10) -> dict:
    """Time the collision check; JSON-safe dict (see :func:`format_collision_perf`)."""
    from methods import Problem, REGISTRY

    problem = COLLISION_TASK.problem()
    plan = REGISTRY["ompl-nlp"]().plan(problem, seed=0)
    trajectory = plan.trajectory
    t = sample_times(trajectory.duration, read_breakpoints(trajectory))
    x = evaluate_checked(trajectory, t, problem.dof)
    free = Problem(problem.robot, problem.q_start, problem.q_goal)
    check_collision(problem, trajectory, t, x)  # warm-up

    def wall(call) -> list[float]:
        times = []
        for _ in range(repeats):
            started = time.perf_counter()
            call()
            times.append(time.perf_counter() - started)
        return times

    check = wall(lambda: check_collision(problem, trajectory, t, x))
    whole = wall(lambda: judge(problem, trajectory))
    kinematic = wall(lambda: judge(free, trajectory))
    clearance, _ = check_collision(problem, trajectory, t, x)
    per_sample = {name: {"median": statistics.median(values) / len(t), "min": min(values) / len(t)}
                  for name, values in (("collision_check", check), ("judge", whole), ("judge_without_obstacles", kinematic))}
    return {"task": COLLISION_TASK.label, "obstacles": len(problem.obstacles), "capsules": len(problem.robot.collision),
            "samples": len(t), "duration_s": trajectory.duration, "repeats": repeats,
            "distance_evaluations": clearance.samples, "min_clearance_m": clearance.minimum,
            "per_sample_s": per_sample}


def format_collision_perf(result: dict) -> str:
    """Terminal lines of :func:`run_collision_perf`'s result."""
    rows = [f"trajbench perf --collision: {result['task']} ({result['obstacles']} obstacles, {result['capsules']} "
            f"capsules), ompl-nlp's motion of {result['duration_s']:.3f} s, {result['samples']} judge samples, "
            f"{result['repeats']} runs",
            f"configurations whose distances the check computed: {result['distance_evaluations']} "
            f"({result['distance_evaluations'] / result['samples']:.2f} per sample); min clearance "
            f"{1000 * result['min_clearance_m']:.2f} mm"]
    for name, value in result["per_sample_s"].items():
        rows.append(f"{name}: {1e6 * value['median']:.2f} µs per sample (median), {1e6 * value['min']:.2f} µs (min)")
    return "\n".join(rows)
