"""Run metadata: what was run, with which code, on which machine (``metadata.json``)."""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
import tomllib
from datetime import datetime, timezone
from pathlib import Path


#: packages whose versions are recorded
PACKAGES = ("casadi", "drake", "toppra", "ruckig", "numpy", "example-robot-data")

_REPOSITORY = Path(__file__).resolve().parents[2]

#: the repository's folder of results (committed reports), whose changes are not code changes
RESULTS_FOLDER = "reports"


def sweep_metadata(suite, seeds: int, lower_bounds: dict[str, float], command: str, **extra) -> dict:
    """The metadata of one sweep.

    Parameters
    ----------
    suite : bench.sweep.suite.Suite (after any ``--methods`` selection)
    seeds : seeds per stochastic method
    lower_bounds : task name -> certified bound, s
    command : the command line
    extra : further JSON-safe entries (e.g. executor, workers, time limit)

    Returns
    -------
    dict with suite, robot (the suite's), robots (every task's, in order), tasks, methods, seeds,
    trajbench_version, git_commit, git_dirty, packages, cpu, python, date, command, lower_bounds
    and ``extra``; ``git_dirty`` counts changes to the code, not to ``reports/`` (a sweep that
    regenerates a committed report changes those files itself)
    """
    commit, dirty = git_state()
    return {
        "suite": suite.name,
        "robot": suite.robot,
        "robots": suite.robots,
        "tasks": [task.to_dict() for task in suite.tasks],
        "methods": [method.to_dict() for method in suite.methods],
        "seeds": seeds,
        "trajbench_version": trajbench_version(),
        "git_commit": commit,
        "git_dirty": dirty,
        "packages": {name: _version(name) for name in PACKAGES},
        "cpu": cpu_description(),
        "python": platform.python_version(),
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "command": command,
        "lower_bounds": dict(lower_bounds),
        **extra,
    }


def merge(previous: list[dict], current: dict) -> dict:
    """The metadata of a results folder filled by several sweeps (``--resume``).

    ``current`` with ``tasks`` and ``methods`` extended by those of earlier sweeps that it
    lacks (earlier ones first, in their order), ``seeds`` the largest, ``lower_bounds`` the
    union, and ``sweeps`` the number of invocations.
    """
    merged = dict(current)
    history = [*previous, current]
    for key, name in (("tasks", "name"), ("methods", "label")):
        entries = {}
        for sweep in history:
            for entry in sweep.get(key, []):
                entries.setdefault(entry[name], entry)
        merged[key] = list(entries.values())
    merged["seeds"] = max(sweep.get("seeds", 1) for sweep in history)
    merged["lower_bounds"] = {task: bound for sweep in history for task, bound in sweep.get("lower_bounds", {}).items()}
    merged["sweeps"] = len(history)
    return merged


def trajbench_version() -> str:
    """The installed distribution's version, else the one in the source tree's pyproject."""
    try:
        return importlib.metadata.version("trajbench")
    except importlib.metadata.PackageNotFoundError:
        pyproject = _REPOSITORY / "pyproject.toml"
        return tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["version"]


def cpu_description() -> str:
    """The CPU model and the number of logical cores, e.g. ``"AMD EPYC 7B13 (2 logical cores)"``."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            model = next((line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name")), model)
    except OSError:
        pass
    return f"{model} ({os.cpu_count()} logical cores)"


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def git_state() -> tuple[str | None, bool | None]:
    """(HEAD commit, whether tracked files outside :data:`RESULTS_FOLDER` differ from it) of the
    source tree, or (None, None) when it is not a git checkout (an installed package): results,
    such as a committed report a sweep regenerates, do not make the code differ from the commit."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=_REPOSITORY, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                 f":(exclude){RESULTS_FOLDER}"],
                                cwd=_REPOSITORY, capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None
    return commit, bool(status.strip())
