"""The judge's time per sample on a perf task, with and without its torque check.

Ruckig's plan of the task (deterministic) is judged ``repeats`` times under the task's limits
and as often under the same task without torque limits, the two alternating; the difference of
the medians per judge sample is the torque check's cost (its inverse dynamics included).
"""

from __future__ import annotations

import statistics

from bench.judge import judge, sample_times
from bench.perf.calibration import timed
from methods import Problem
from methods.ruckig_planner import RuckigPlanner


def judge_timing(problem: Problem, repeats: int) -> dict:
    """{samples, judge_s, kinematic_judge_s (None without torque limits), per_sample_s,
    torque_per_sample_s (None without torque limits)}: medians over ``repeats`` judgements."""
    trajectory = RuckigPlanner().plan(problem).trajectory
    samples = len(sample_times(trajectory.duration, trajectory.breakpoints))
    kinematic = None if problem.torque is None else Problem(
        problem.robot, problem.q_start, problem.q_goal, problem.velocity, problem.acceleration, problem.jerk)
    full, bare = [], []
    for _ in range(repeats + 1):  # the first round warms up
        full.append(timed(lambda: judge(problem, trajectory))[1])
        if kinematic is not None:
            bare.append(timed(lambda: judge(kinematic, trajectory))[1])
    judge_s = statistics.median(full[1:])
    kinematic_s = statistics.median(bare[1:]) if bare else None
    return {"samples": samples, "judge_s": judge_s, "kinematic_judge_s": kinematic_s,
            "per_sample_s": judge_s / samples,
            "torque_per_sample_s": None if kinematic_s is None else (judge_s - kinematic_s) / samples}


def format_judge_timing(timing: dict) -> str:
    """One line for the terminal."""
    text = (f"judge: {timing['per_sample_s'] * 1e6:.2f} us per sample ({timing['samples']} samples, "
            f"{timing['judge_s'] * 1e3:.2f} ms)")
    if timing["torque_per_sample_s"] is not None:
        text += (f"; of which the torque check {timing['torque_per_sample_s'] * 1e6:.2f} us per sample "
                 f"(the judge without it {timing['kinematic_judge_s'] * 1e3:.2f} ms)")
    return text
