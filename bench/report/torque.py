"""The report's parts for tasks with torque limits: the best-known duration beside the bound, and
the judge's torques of a stored trajectory for the torque figure.

Under torque limits the certified bound (kinematic, per joint) stays a valid lower bound, since
torque limits only add constraints, but no motion may reach it; the best-known duration (the
shortest judge-feasible one of the sweep) is then the figure to be measured against.
"""

from __future__ import annotations

import numpy as np

from bench.report import markdown as md
from robots.dynamics import InverseDynamics, payload_inertial

#: what the report says about the bound of a torque task
BOUND_NOTE = (
    "**Torque limits.** Tasks marked with a torque limit also bound |τ| = |M(q) q̈ + C(q, q̇) q̇ + g(q)| "
    "(the judge's inverse dynamics of the trajectory, payload included, on the same samples). The certified "
    "bound stays valid there (torque limits only add constraints) but it is a bound, not a target: it ignores "
    "the torques, and no motion may reach it. **best known** is the shortest judge-feasible duration any method "
    "found for the task in this sweep, and **gap to best** = duration / best known − 1, so the distance to the "
    "best is always shown.")


def best_by(results, task: str) -> str:
    """The label(s) of the method(s) whose feasible run has the task's best-known duration."""
    best = results.best_known(task)
    if best is None:
        return "—"
    return ", ".join(dict.fromkeys(row["method"] for row in results.runs(task)
                                   if row["feasible"] and row["duration_s"] == best))


def bound_rows(results) -> tuple[list[str], list[list[str]]]:
    """The header and rows of the bound table with the best-known columns: task, bound,
    whether the task has torque limits, best known, by whom."""
    torque = set(results.torque_tasks)
    rows = [[task, md.seconds(results.lower_bound(task)), "yes" if task in torque else "no",
             md.seconds(results.best_known(task)), best_by(results, task)] for task in results.tasks]
    return ["task", "certified lower bound (s)", "torque limits", "best known (s)", "best known by"], rows


def gap_to_best(results, row: dict) -> float | None:
    """duration / best known − 1 of a feasible run (None otherwise)."""
    best = results.best_known(row["task"])
    if not row["feasible"] or not best:
        return None
    return row["duration_s"] / best - 1


def with_torques(robot, definition: dict, curves: dict[str, dict]) -> dict[str, dict]:
    """``curves`` with ``"tau"`` (M, dof) N m added: the judge's inverse dynamics of each
    curve's q, qd, qdd with the task's payload.

    Parameters
    ----------
    robot : robots.Robot
    definition : the task's definition from the metadata (with ``payload`` where it has one)
    curves : label -> {"t", "q", "qd", "qdd", ...} as the report samples them
    """
    payload = definition.get("payload")
    dynamics = InverseDynamics(robot.chain, None if payload is None else payload_inertial(**payload))
    return {label: {**curve, "tau": dynamics(curve["q"], curve["qd"], curve["qdd"])} for label, curve in curves.items()}


def torque_limit(definition: dict) -> np.ndarray:
    """(dof,) N m, the task's torque limits."""
    return np.asarray(definition["torque"], dtype=float)
