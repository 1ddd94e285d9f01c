"""One run of a sweep (task x method config x seed) and the results row it becomes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bench.sweep.folder import TRAJECTORY_DIR
from bench.sweep.results_file import STATUSES
from bench.sweep.suite import MethodConfig, Suite, TaskSpec

#: the ratios of a row's ``max_ratio`` (and ``torque`` where the task has torque limits)
RATIOS = ("velocity", "acceleration", "jerk")
#: fields of a row that depend on the clock, the machine or the worker process's history (a
#: method's stats hold timings, and e.g. whether a solver was built in this call or cached),
#: not only on the run's inputs: every other field is the same wherever and however it ran
UNREPRODUCIBLE = ("planning_time_s", "stats")


@dataclass(frozen=True)
class RunJob:
    """Everything a worker needs for one run; picklable, so it can go to another process.

    Attributes
    ----------
    suite : str, the suite's name
    robot : str, the task's robot (a name, or a robot file's path)
    task : TaskSpec
    method : MethodConfig
    seed : int
    lower_bound_s : float, the task's certified bound, s
    """

    suite: str
    robot: str
    task: TaskSpec
    method: MethodConfig
    seed: int
    lower_bound_s: float

    @property
    def run_id(self) -> str:
        """``<task>__<label>__s<seed>``: unique in a results folder and file-name safe."""
        return f"{self.task.name}__{self.method.label}__s{self.seed}"

    @property
    def key(self) -> tuple[str, str, int, str]:
        """(task, method label, seed, config JSON): what the store keeps unique."""
        return self.task.name, self.method.label, self.seed, self.method.config_json

    @property
    def trajectory_path(self) -> str:
        """Where its trajectory file goes, relative to the results folder."""
        return f"{TRAJECTORY_DIR}/{self.run_id}.npz"

    def row(self, status: str, planning_time_s: float | None, *, verdict: dict | None = None,
            message: str = "", reasons=None, stats: dict | None = None, trajectory: bool = False) -> dict:
        """The results row of this run (the fields of the harness contract, JSON-safe).

        Parameters
        ----------
        status : one of :data:`STATUSES`
        planning_time_s : s, wall time of ``plan`` measured by the harness (to the failure or the kill
            for a run that raised or timed out)
        verdict : the judge's ``Verdict.to_dict()``; None when there is no trajectory to judge
        message : the plan's message or the error
        reasons : list of str; default the verdict's reasons, else ``[message]``
        stats : the Plan's stats
        trajectory : whether its trajectory file is written
        """
        if status not in STATUSES:
            raise ValueError(f"unknown status {status!r}")
        verdict = verdict or {}
        duration = verdict.get("duration_s")
        gap = duration / self.lower_bound_s - 1 if duration is not None and self.lower_bound_s > 0 else None
        if reasons is None:
            reasons = verdict.get("reasons") or ([message] if message and status != "ok" else [])
        return jsonable({
            "run_id": self.run_id,
            "suite": self.suite,
            "task": self.task.name,
            "robot": self.robot,
            "method": self.method.label,
            "seed": self.seed,
            "status": status,
            "feasible": status == "ok",
            "duration_s": duration,
            "lower_bound_s": self.lower_bound_s,
            "gap": gap,
            "planning_time_s": planning_time_s,
            "max_ratio": verdict.get("max_ratio") or dict.fromkeys(RATIOS + (("torque",) if self.task.torque else ())),
            "boundary_error": verdict.get("boundary_error"),
            "min_clearance_m": verdict.get("min_clearance_m"),
            "trajectory": self.trajectory_path if trajectory else None,
            "config": self.method.config,
            "reasons": list(reasons),
            "violated": list(verdict.get("violated") or []),
            "message": message,
            "stats": stats or {},
            "stochastic": self.method.stochastic,
        })


@dataclass
class RunResult:
    """A finished run, as an executor hands it back.

    Attributes
    ----------
    row : dict, the results row (see :meth:`RunJob.row`)
    npz : bytes, the content of its trajectory file (see :func:`bench.sweep.trajectory_file.encode`),
        None when there is none to write
    """

    row: dict
    npz: bytes | None = None


def expand(suite: Suite, seeds: int, lower_bounds: dict[str, float]) -> list[RunJob]:
    """The runs of a sweep in their fixed order: tasks, then method configs, then seeds.

    Parameters
    ----------
    suite : Suite
    seeds : int >= 1; stochastic methods run seeds 0..seeds-1, deterministic ones seed 0
    lower_bounds : task name -> certified bound, s
    """
    return [RunJob(suite.name, task.robot, task, method, seed, lower_bounds[task.name])
            for task in suite.tasks
            for method in suite.methods
            for seed in range(seeds if method.stochastic else 1)]


def reproducible(row: dict) -> dict:
    """``row`` less the :data:`UNREPRODUCIBLE` fields: what two executors must agree on."""
    return {key: value for key, value in row.items() if key not in UNREPRODUCIBLE}


def jsonable(value):
    """``value`` made strictly JSON-serialisable: numpy scalars and arrays become Python
    numbers and lists, tuples lists, dict keys strings, NaN and infinities None, and anything
    else its ``str``."""
    if isinstance(value, dict):
        return {str(key): jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, (bool, int, str)):
        return value
    return str(value)


__all__ = ["RATIOS", "STATUSES", "UNREPRODUCIBLE", "RunJob", "RunResult", "expand", "jsonable", "reproducible"]
