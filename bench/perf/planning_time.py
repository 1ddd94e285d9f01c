"""``trajbench perf``: planning time of every method on the paper's task, with a calibration.

Each method plans the paper's task ``warmup`` times (not measured: imports, caches, one-time
builds such as the NLP's CasADi function), then ``repeats`` times (measured). Reported per
method: median / min / max of the wall time of ``plan``, measured by the harness (what
``trajbench check`` gates on), the median of the method's self-reported
``Plan.planning_time_s`` beside it, the first call's time and stats timings (one-time builds
show there), and the median planning time as a ratio to the calibration workload
(:mod:`bench.perf.calibration`) timed in the same process before and after the methods, so that
figures from different machines compare.
"""

from __future__ import annotations

import platform
import statistics

import numpy as np

from bench.report import markdown as md
from bench.perf.calibration import calibration_times, timed
from bench.errors import InputError
from bench.perf.tasks import PAPER_TASK
from bench.sweep.metadata import cpu_description, git_state

#: what a perf JSON file says it is
PERF_KIND = "trajbench-perf"
#: version of the perf JSON layout (2: ``planning_time_s`` is the harness's wall time)
PERF_FORMAT = 2
#: the suite and task perf runs on
PERF_SUITE, PERF_TASK = PAPER_TASK.suite, PAPER_TASK.task
#: calibration repeats before and after the methods
CALIBRATION_REPEATS = 5


def paper_problem():
    """The paper's task (the bundled ``paper`` suite's ``table4``) as a Problem."""
    return PAPER_TASK.problem()


def run_perf(methods: list[str] | None = None, repeats: int = 10, warmup: int = 1) -> dict:
    """Time the planners on the paper's task.

    Parameters
    ----------
    methods : registered method names (default: every one in ``methods.REGISTRY``)
    repeats : measured runs per method, >= 1
    warmup : unmeasured runs before them, >= 0

    Returns
    -------
    JSON-safe dict: ``kind``, ``format``, ``task``, ``git_commit`` and ``git_dirty`` (the
    commit of the timed code, and whether its files, ``reports/`` aside, differ from it; None
    outside a git checkout), ``repeats``, ``warmup``, ``calibration_s`` (median of the
    calibration workload), ``calibration`` (its runs before and after), ``machine``, and
    ``methods`` {name: figures, see :func:`measure`}

    Raises
    ------
    InputError
        for an unknown method or a repeat count out of range.
    """
    from methods import REGISTRY

    for name, value, least in (("repeats", repeats, 1), ("warmup", warmup, 0)):
        if not isinstance(value, int) or isinstance(value, bool) or value < least:
            raise InputError(f"--{name}: expected an integer >= {least}, got {value!r}")
    names = list(REGISTRY) if methods is None else list(methods)
    unknown = [name for name in names if name not in REGISTRY]
    if unknown:
        raise InputError(f"unknown method(s) {', '.join(unknown)}; registered: {', '.join(REGISTRY)}")
    problem = paper_problem()
    before = calibration_times(CALIBRATION_REPEATS)
    figures = {name: measure(REGISTRY[name](), problem, repeats, warmup) for name in names}
    after = calibration_times(CALIBRATION_REPEATS)
    calibration = statistics.median(before + after)
    commit, dirty = git_state(ignore=("reports",))
    for entry in figures.values():
        if entry["planning_time_s"] is not None:
            entry["ratio_to_calibration"] = entry["planning_time_s"]["median"] / calibration
    return {
        "kind": PERF_KIND,
        "format": PERF_FORMAT,
        "task": {"suite": PERF_SUITE, "name": PERF_TASK},
        "git_commit": commit,
        "git_dirty": dirty,
        "repeats": repeats,
        "warmup": warmup,
        "calibration_s": calibration,
        "calibration": {"before_s": statistics.median(before), "after_s": statistics.median(after),
                        "repeats": CALIBRATION_REPEATS},
        "machine": machine_info(),
        "methods": figures,
    }


def measure(planner, problem, repeats: int, warmup: int) -> dict:
    """Planning-time figures of one planner.

    Returns
    -------
    dict: ``stochastic``; ``runs`` (measured), ``failed`` (measured runs whose plan FAILED or
    raised); ``planning_time_s`` (wall time of ``plan``, measured here, s) and
    ``method_planning_time_s`` (the method's own ``Plan.planning_time_s``, s) {median, min,
    max} over the measured runs that returned a plan (None if none did); ``first_call``
    {planning_time_s, method_planning_time_s, stats_time_s} of the very first call; ``stats_time_s`` {stats key: median} for the numeric stats whose
    key ends in ``_time_s``; ``ratio_to_calibration`` (filled by :func:`run_perf`); ``error``
    (the first exception text, or None)
    """
    calls, error = [], None
    for _ in range(warmup + repeats):
        try:
            calls.append(timed(lambda: planner.plan(problem, seed=0)))
        except Exception as exc:  # a planner that raises is reported, not fatal to the benchmark
            error = error or f"{type(exc).__name__}: {exc}"
            calls.append((None, None))
    measured = calls[warmup:]
    plans = [(plan, wall) for plan, wall in measured if plan is not None]
    first_plan, first_wall = calls[0]
    return {
        "stochastic": bool(planner.stochastic),
        "runs": repeats,
        "failed": sum(plan is None or plan.status.value != "ok" for plan, _ in measured),
        "planning_time_s": _spread([wall for _, wall in plans]),
        "method_planning_time_s": _spread([plan.planning_time_s for plan, _ in plans]),
        "first_call": None if first_plan is None else {
            "planning_time_s": first_wall, "method_planning_time_s": first_plan.planning_time_s,
            "stats_time_s": _stats_times(first_plan.stats)},
        "stats_time_s": _median_stats_times([plan.stats for plan, _ in plans]),
        "ratio_to_calibration": None,
        "error": error,
    }


def _spread(values: list[float]) -> dict | None:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)} if values else None


def _stats_times(stats: dict) -> dict:
    return {key: float(value) for key, value in sorted(stats.items())
            if key.endswith("_time_s") and isinstance(value, (int, float)) and not isinstance(value, bool)}


def _median_stats_times(all_stats: list[dict]) -> dict:
    per_key: dict[str, list[float]] = {}
    for stats in all_stats:
        for key, value in _stats_times(stats).items():
            per_key.setdefault(key, []).append(value)
    return {key: statistics.median(values) for key, values in per_key.items()}


def machine_info() -> dict:
    """CPU model and cores, platform, Python and NumPy versions."""
    return {"cpu": cpu_description(), "platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__}


def format_perf(result: dict) -> str:
    """A terminal table of :func:`run_perf`'s result."""
    machine = result["machine"]
    lines = [f"trajbench perf: task {result['task']['name']}, {result['repeats']} runs per method after "
             f"{result['warmup']} warm-up",
             f"machine: {machine['cpu']}, Python {machine['python']}, NumPy {machine['numpy']}",
             f"calibration workload: {md.elapsed(result['calibration_s'])} (median; before "
             f"{md.elapsed(result['calibration']['before_s'])}, after {md.elapsed(result['calibration']['after_s'])})",
             ""]
    rows = []
    for name, entry in result["methods"].items():
        times, claimed = entry["planning_time_s"], entry["method_planning_time_s"]
        first = entry["first_call"]
        stats = ", ".join(f"{key} {md.elapsed(value)}" for key, value in entry["stats_time_s"].items())
        if entry["failed"]:
            stats = f"{entry['failed']} failed" + (f" ({entry['error']})" if entry["error"] else "") + (f"; {stats}" if stats else "")
        rows.append([name,
                     *(md.elapsed(times[k]) if times else "—" for k in ("median", "min", "max")),
                     md.elapsed(claimed["median"]) if claimed else "—",
                     f"{entry['ratio_to_calibration']:.4g}" if entry["ratio_to_calibration"] is not None else "—",
                     md.elapsed(first["planning_time_s"]) if first else "—",
                     stats or ""])
    lines.append(md.table(["method", "median", "min", "max", "method's own (median)", "x calibration",
                           "first call", "stats (median)"], rows, "lrrrrrrl"))
    return "\n".join(lines)
