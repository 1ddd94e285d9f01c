"""``trajbench perf``: planning time of every method on the paper's task (or ``--task``), with a calibration.

With ``robots`` (``--robot``) each method plans instead the first task of each named robot in
the bundled ``robots`` suite, the robots taking turns run by run (so a ratio between robots
sees the same machine load); methods that count their fitness evaluations also get the time
per evaluation and its ratio to the first robot's.

Each method plans the paper's task ``warmup`` times (not measured: imports, caches, one-time
builds such as the NLP's CasADi function), then ``repeats`` times (measured). Reported per
method: median / min / max of the wall time of ``plan``, measured by the harness (what
``trajbench check`` gates on), the median of the method's self-reported
``Plan.planning_time_s`` beside it, the first call's time and stats timings (one-time builds
show there), and the median planning time as a ratio to the calibration workload
(:mod:`bench.perf.calibration`) timed in the same process before and after the methods, so that
figures from different machines compare. The judge's time per sample on the task (with and
without its torque check) is measured beside them (:mod:`bench.perf.judge_time`).
"""

from __future__ import annotations

import functools
import platform
import statistics

import numpy as np

from bench.report import markdown as md
from bench.perf.calibration import calibration_times, timed
from bench.errors import InputError
from bench.perf.judge_time import format_judge_timing, judge_timing
from bench.perf.tasks import PAPER_TASK, TASK_OF, PerfTask
from bench.sweep.metadata import cpu_description, git_state
from bench.sweep.suite import load_suite

#: what a perf JSON file says it is
PERF_KIND = "trajbench-perf"
#: version of the perf JSON layout (2: ``planning_time_s`` is the harness's wall time)
PERF_FORMAT = 2
#: calibration repeats before and after the methods
CALIBRATION_REPEATS = 5
#: the suite whose first task of each robot is that robot's perf task (``--robot``)
ROBOTS_PERF_SUITE = "robots"


def paper_problem():
    """The paper's task (the bundled ``paper`` suite's ``table4``) as a Problem."""
    return PAPER_TASK.problem()


def robot_problems(names: list[str]) -> dict:
    """Robot name -> (task name, Problem) of its perf task: the first of its tasks in the bundled
    ``robots`` suite.

    Raises
    ------
    InputError
        for a robot without a task there.
    """
    suite = load_suite(ROBOTS_PERF_SUITE)
    problems = {}
    for name in names:
        task = next((task for task in suite.tasks if task.robot == name), None)
        if task is None:
            raise InputError(f"--robot {name}: no task of it in the {ROBOTS_PERF_SUITE!r} suite "
                             f"(its robots: {', '.join(suite.robots)})")
        problems[name] = (task.name, PerfTask(ROBOTS_PERF_SUITE, task.name).problem())
    return problems


def perf_task(text: str) -> PerfTask:
    """The :class:`PerfTask` named ``suite/task``: a bundled suite (or a suite file's path) and
    one of its tasks.

    Raises
    ------
    InputError
        naming what is wrong.
    """
    suite, _, task = text.rpartition("/")
    if not suite or not task:
        raise InputError(f"--task: expected SUITE/TASK (e.g. dynamics/table4), got {text!r}")
    tasks = [spec.name for spec in load_suite(suite).tasks]
    if task not in tasks:
        raise InputError(f"--task: suite {suite!r} has no task {task!r}; its tasks: {', '.join(tasks)}")
    return PerfTask(suite, task)


def run_perf(methods: list[str] | None = None, repeats: int = 10, warmup: int = 1,
             robot_names: list[str] | None = None, task: PerfTask | None = None) -> dict:
    """Time the planners on the paper's task, on ``task`` or on one task of each robot of
    ``robot_names``.

    Parameters
    ----------
    methods : registered method names (default: every one in ``methods.REGISTRY``); with
        ``task``, labels or names of its suite's method configurations (default: all of them)
    repeats : measured runs per method (and robot), >= 1
    warmup : unmeasured runs before them, >= 0
    robot_names : None (the paper's task, or ``task``), or robots of the ``robots`` suite
    task : a suite's task, timed with that suite's method configurations (their options), each
        under its label

    Returns
    -------
    JSON-safe dict: ``kind``, ``format``, ``task``, ``git_commit`` and ``git_dirty`` (the
    commit of the timed code, and whether its files, ``reports/`` aside, differ from it; None
    outside a git checkout), ``repeats``, ``warmup``, ``calibration_s`` (median of the
    calibration workload), ``calibration`` (its runs before and after), ``machine``, ``judge``
    (:func:`bench.perf.judge_time.judge_timing` on the task; None with ``robot_names``), and
    ``methods`` {name (a label with ``task``): figures, see :func:`measure`; without ``task`` the
    methods of ``tasks.TASK_OF`` are timed on their own task, named in their entry's ``task``};
    with ``robot_names`` the ``methods``
    keys are ``name@robot``, each entry has its ``robot`` and ``task``, ``task`` is None and
    ``robots`` lists them, and ``per_evaluation_ratio`` {name: {robot: {median, min}}} (time per
    evaluation / the first robot's) covers the methods that count evaluations

    Raises
    ------
    InputError
        for an unknown method or robot, or a repeat count out of range.
    """
    for name, value, least in (("repeats", repeats, 1), ("warmup", warmup, 0)):
        if not isinstance(value, int) or isinstance(value, bool) or value < least:
            raise InputError(f"--{name}: expected an integer >= {least}, got {value!r}")
    planners = _planners(methods, task)
    names = list(planners)
    timed_task = PAPER_TASK if task is None else task
    if robot_names is None:
        problems = {None: (timed_task.task, timed_task.problem())}
    else:
        problems = robot_problems(list(dict.fromkeys(robot_names)))
    before = calibration_times(CALIBRATION_REPEATS)
    figures = {}
    for name in names:
        timed_on = problems
        if robot_names is None and task is None and name in TASK_OF:  # a pipeline around obstacles: on its scene
            timed_on = {None: (TASK_OF[name].label, TASK_OF[name].problem())}
        entries = measure_each(planners[name](), [problem for _, problem in timed_on.values()], repeats, warmup)
        for (robot, (task_name, _)), entry in zip(timed_on.items(), entries):
            if robot is None:
                figures[name] = entry if timed_on is problems else {"task": task_name, **entry}
            else:
                figures[f"{name}@{robot}"] = {"robot": robot, "task": task_name, **entry}
    after = calibration_times(CALIBRATION_REPEATS)
    calibration = statistics.median(before + after)
    commit, dirty = git_state()
    for entry in figures.values():
        if entry["planning_time_s"] is not None:
            entry["ratio_to_calibration"] = entry["planning_time_s"]["median"] / calibration
    result = {
        "kind": PERF_KIND,
        "format": PERF_FORMAT,
        "task": {"suite": timed_task.suite, "name": timed_task.task} if robot_names is None else None,
        "git_commit": commit,
        "git_dirty": dirty,
        "repeats": repeats,
        "warmup": warmup,
        "calibration_s": calibration,
        "calibration": {"before_s": statistics.median(before), "after_s": statistics.median(after),
                        "repeats": CALIBRATION_REPEATS},
        "machine": machine_info(),
        "judge": judge_timing(problems[None][1], repeats) if robot_names is None else None,
        "methods": figures,
    }
    if robot_names is not None:
        result["robots"] = list(problems)
        result["per_evaluation_ratio"] = per_evaluation_ratios(figures, names, list(problems))
    return result


def _planners(methods: list[str] | None, task: PerfTask | None) -> dict:
    """{key: () -> a new planner}: registered methods by name (default all), or ``task``'s suite's
    method configurations by label (``methods`` selects labels or names)."""
    from methods import REGISTRY

    if task is None:
        names = list(REGISTRY) if methods is None else list(methods)
        unknown = [name for name in names if name not in REGISTRY]
        if unknown:
            raise InputError(f"unknown method(s) {', '.join(unknown)}; registered: {', '.join(REGISTRY)}")
        return {name: REGISTRY[name] for name in names}
    suite = load_suite(task.suite)
    configs = suite.select_methods(list(methods)).methods if methods else suite.methods
    return {config.label: functools.partial(REGISTRY[config.name], **config.options) for config in configs}


def per_evaluation_ratios(figures: dict, names: list[str], robot_names: list[str]) -> dict:
    """{method: {robot: {median, min}}}: its time per evaluation / the first robot's, for the
    methods that count evaluations on every robot (the min is the least disturbed run of each, the
    better estimate on a loaded machine)."""
    ratios = {}
    for name in names:
        per_evaluation = [figures[f"{name}@{robot}"].get("per_evaluation_s") for robot in robot_names]
        if all(per_evaluation):
            ratios[name] = {robot: {key: value[key] / per_evaluation[0][key] for key in ("median", "min")}
                            for robot, value in zip(robot_names, per_evaluation)}
    return ratios


def measure(planner, problem, repeats: int, warmup: int) -> dict:
    """Planning-time figures of one planner on one problem (see :func:`measure_each`)."""
    return measure_each(planner, [problem], repeats, warmup)[0]


def measure_each(planner, problems: list, repeats: int, warmup: int) -> list[dict]:
    """Planning-time figures of one planner on each problem, the problems taking turns call by call.

    Returns
    -------
    dict: ``stochastic``; ``runs`` (measured), ``failed`` (measured runs whose plan FAILED or
    raised); ``planning_time_s`` (wall time of ``plan``, measured here, s) and
    ``method_planning_time_s`` (the method's own ``Plan.planning_time_s``, s) {median, min,
    max} over the measured runs that returned a plan (None if none did); ``first_call``
    {planning_time_s, method_planning_time_s, stats_time_s} of the very first call;
    ``stats_time_s`` {stats key: median} for the numeric stats whose key ends in ``_time_s``;
    ``per_evaluation_s`` {median, min} of wall time / ``stats["evaluations"]`` where the method
    counts them, else None; ``ratio_to_calibration`` (filled by :func:`run_perf`); ``error`` (the
    first exception text, or None); one dict per problem
    """
    calls, errors = [[] for _ in problems], [None] * len(problems)
    for _ in range(warmup + repeats):
        for k, problem in enumerate(problems):
            try:
                calls[k].append(timed(lambda: planner.plan(problem, seed=0)))
            except Exception as exc:  # a planner that raises is reported, not fatal to the benchmark
                errors[k] = errors[k] or f"{type(exc).__name__}: {exc}"
                calls[k].append((None, None))
    return [_figures(planner, runs, repeats, warmup, error) for runs, error in zip(calls, errors)]


def _figures(planner, calls: list, repeats: int, warmup: int, error: str | None) -> dict:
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
        "per_evaluation_s": _per_evaluation(plans),
        "ratio_to_calibration": None,
        "error": error,
    }


def _per_evaluation(plans: list) -> dict | None:
    """{median, min} of wall time / fitness evaluations over the plans, where every plan counts them."""
    counts = [(plan.stats or {}).get("evaluations") for plan, _ in plans]
    if not plans or not all(isinstance(c, (int, float)) and not isinstance(c, bool) and c > 0 for c in counts):
        return None
    return _spread([wall / count for (_, wall), count in zip(plans, counts)])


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
    if result.get("robots"):
        tasks = ", ".join(sorted({f"{entry['task']} ({entry['robot']})" for entry in result["methods"].values()}))
        subject = f"tasks {tasks}, the robots taking turns"
    else:
        subject = f"task {result['task']['name']}"
    lines = [f"trajbench perf: {subject}, {result['repeats']} runs per method after {result['warmup']} warm-up",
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
        own_task = f" (on {entry['task']})" if entry.get("task") and not entry.get("robot") else ""
        rows.append([name + own_task,
                     *(md.elapsed(times[k]) if times else "—" for k in ("median", "min", "max")),
                     md.elapsed(claimed["median"]) if claimed else "—",
                     f"{entry['ratio_to_calibration']:.4g}" if entry["ratio_to_calibration"] is not None else "—",
                     md.elapsed(first["planning_time_s"]) if first else "—",
                     md.elapsed((entry.get("per_evaluation_s") or {}).get("median")),
                     stats or ""])
    lines.append(md.table(["method", "median", "min", "max", "method's own (median)", "x calibration",
                           "first call", "per evaluation", "stats (median)"], rows, "lrrrrrrrl"))
    if result.get("judge"):
        lines += ["", format_judge_timing(result["judge"])]
    for name, ratios in (result.get("per_evaluation_ratio") or {}).items():
        first = next(iter(ratios))
        lines.append(f"{name}: time per evaluation / {first}'s (median, min): "
                     + ", ".join(f"{robot} {ratio['median']:.3f}, {ratio['min']:.3f}"
                                 for robot, ratio in ratios.items() if robot != first))
    return "\n".join(lines)
