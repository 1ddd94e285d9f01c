"""One side of ``trajbench perf --against``: a process that times the planners of one source tree.

Run as a script (``python -P timing_worker.py``) with that tree first on ``PYTHONPATH``, so
that *its* ``robots`` and ``methods`` are imported; it imports nothing of ``bench`` (an older
revision's harness may differ) and uses only the stable API: ``robots.load``,
``methods.Problem`` and ``methods.REGISTRY``. It speaks JSON lines: it reads a setup line
``{"root", "tasks": [spec, ...]}`` (see :meth:`bench.perf.tasks.PerfTask.spec`) and answers
``{"methods": [...], "tasks": {label: null or error}}`` (or ``{"error": ...}`` when its code
cannot be imported); then for each request ``{"task", "method", "min_seconds"}`` it plans the
task with seed 0 again and again for at least ``min_seconds`` (at least once) and answers
``{"seconds": wall time per plan, "plans", "failed", "error"}``. It exits at the end of its
input. Whatever the planners print goes to stderr, so
that stdout carries only the answers.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from pathlib import Path


def _answer(channel, message: dict) -> None:
    channel.write(json.dumps(message) + "\n")
    channel.flush()


def _error_text(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _imported_from(root: Path, *modules) -> str | None:
    """None when every module's file is under ``root``, else what was imported instead."""
    for module in modules:
        origin = Path(module.__file__).resolve()
        if root not in origin.parents:
            return f"its {module.__name__} package is missing ({module.__name__} came from {origin})"
    return None


def _setup(setup: dict):
    """(REGISTRY, {label: Problem or error text}) of this tree, or raise."""
    import methods
    import robots

    misplaced = _imported_from(Path(setup["root"]).resolve(), methods, robots)
    if misplaced:
        raise ImportError(misplaced)
    problems = {}
    for spec in setup["tasks"]:
        try:
            problems[spec["label"]] = methods.Problem(robots.load(spec["robot"]), **spec["problem"])
        except Exception as exc:  # this revision cannot state the task (e.g. an unknown keyword)
            problems[spec["label"]] = _error_text(exc)
    return methods.REGISTRY, problems


def _time(registry: dict, planners: dict, problem, method: str, min_seconds: float) -> dict:
    """Plan with seed 0 again and again until ``min_seconds`` have passed (at least once):
    {seconds: the wall time per plan, plans, failed: plans whose status was not "ok", error}."""
    try:
        if method not in planners:
            planners[method] = registry[method]()
        planner = planners[method]
        plans, failed, start = 0, 0, time.perf_counter()
        while True:
            status = planner.plan(problem, seed=0).status
            plans, failed = plans + 1, failed + (getattr(status, "value", status) != "ok")
            elapsed = time.perf_counter() - start
            if elapsed >= min_seconds:
                break
    except Exception as exc:  # a planner that raises is reported, not fatal
        return {"seconds": None, "plans": 1, "failed": 1, "error": _error_text(exc)}
    return {"seconds": elapsed / plans, "plans": plans, "failed": failed, "error": None}


def main() -> int:
    channel = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # planners' own output (C libraries too) -> stderr
    setup = json.loads(sys.stdin.readline())
    try:
        registry, problems = _setup(setup)
    except Exception as exc:
        traceback.print_exc()
        _answer(channel, {"error": _error_text(exc)})
        return 1
    _answer(channel, {"methods": list(registry), "tasks": {label: value if isinstance(value, str) else None
                                                           for label, value in problems.items()}})
    planners: dict = {}
    for line in sys.stdin:
        request = json.loads(line)
        _answer(channel, _time(registry, planners, problems[request["task"]], request["method"],
                               request["min_seconds"]))
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except (KeyboardInterrupt, BrokenPipeError):  # the driver stopped: nothing to report
        raise SystemExit(1)
