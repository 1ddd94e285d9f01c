"""``trajbench perf --scaling segments``: planning time and iterations against the segment count.

On the paper's task, ``bspline-nlp`` with each solver ("sqp", "ipopt") and ``drake-kto`` with
the same number of B-spline control points (segments + 3), on its default graded knots and on
KTO's uniform ones (its first default, the faster one per call), are planned at every count of
:data:`SEGMENT_COUNTS`, the configurations taking turns call by call (so that the machine's
load falls on all of them alike), after ``warmup`` untimed calls each (one-time builds). Per
configuration: the median, min and max wall time of ``plan``, the median of the method's own
iteration count (``stats["iterations"]``; Drake reports none), failed calls, the planned
duration; the calibration workload and the load average beside them. The segments report shows
the result when it is saved as ``perf-segments.json`` in the results folder.
"""

from __future__ import annotations

import os
import statistics

from bench.perf.calibration import calibration_times, timed
from bench.perf.planning_time import CALIBRATION_REPEATS, machine_info
from bench.perf.tasks import PAPER_TASK
from bench.report import markdown as md
from bench.report.segment_cost import SEGMENT_PERF_KIND, cell

#: the segment counts timed (those of the bundled ``segments`` suite)
SEGMENT_COUNTS = (4, 7, 10, 15, 20, 30)

#: (label, method, options of a segment count)
CONFIGS = (
    ("bspline-nlp sqp", "bspline-nlp", lambda segments: {"segments": segments, "solver": "sqp"}),
    ("bspline-nlp ipopt", "bspline-nlp", lambda segments: {"segments": segments, "solver": "ipopt"}),
    ("drake-kto", "drake-kto", lambda segments: {"control_points": segments + 3}),
    ("drake-kto uniform", "drake-kto", lambda segments: {"control_points": segments + 3, "knots": "uniform"}),
)


def run_segment_scaling(repeats: int = 5, warmup: int = 1, counts=SEGMENT_COUNTS) -> dict:
    """Time every configuration of :data:`CONFIGS` at every segment count.

    Returns
    -------
    JSON-safe dict: ``kind``, ``task``, ``repeats``, ``warmup``, ``calibration_s``, ``machine``
    (with ``load_average_before`` / ``_after``) and ``rows``: one per (configuration, count) with
    ``label``, ``method``, ``options``, ``segments``, ``control_points``, ``planning_time_s``
    {median, min, max} (None if every call failed), ``iterations`` (median, or None), ``failed``,
    ``duration_s`` (of the last successful plan, the method's own) and ``solver`` (the solver
    the NLP's last plan used)
    """
    from methods import REGISTRY

    problem = PAPER_TASK.problem()
    load_before = os.getloadavg()
    before = calibration_times(CALIBRATION_REPEATS)
    entries = [(label, method, options(count), count, REGISTRY[method](**options(count)))
               for count in counts for label, method, options in CONFIGS]
    calls = [[] for _ in entries]
    for _ in range(warmup + repeats):
        for k, (*_, planner) in enumerate(entries):
            try:
                calls[k].append(timed(lambda: planner.plan(problem)))
            except Exception as exc:  # reported as a failed call, the benchmark goes on
                calls[k].append((exc, None))
    after = calibration_times(CALIBRATION_REPEATS)
    rows = [_row(label, method, options, count, runs[warmup:])
            for (label, method, options, count, _), runs in zip(entries, calls)]
    machine = {**machine_info(), "load_average_before": list(load_before), "load_average_after": list(os.getloadavg())}
    return {"kind": SEGMENT_PERF_KIND, "task": PAPER_TASK.label, "repeats": repeats, "warmup": warmup,
            "calibration_s": statistics.median(before + after), "machine": machine, "rows": rows}


def _row(label: str, method: str, options: dict, segments: int, measured: list) -> dict:
    plans = [(plan, wall) for plan, wall in measured if wall is not None and plan.status.value == "ok"]
    walls = [wall for _, wall in plans]
    iterations = [plan.stats["iterations"] for plan, _ in plans if isinstance(plan.stats.get("iterations"), int)]
    last = plans[-1][0] if plans else None
    return {"label": label, "method": method, "options": options, "segments": segments,
            "control_points": segments + 3,
            "planning_time_s": {"median": statistics.median(walls), "min": min(walls), "max": max(walls)} if walls else None,
            "iterations": statistics.median(iterations) if iterations else None,
            "failed": len(measured) - len(plans),
            "duration_s": None if last is None else last.trajectory.duration,
            "solver": None if last is None else last.stats.get("solver")}


def format_segment_scaling(result: dict) -> str:
    """A terminal table of :func:`run_segment_scaling`'s result: one row per segment count."""
    machine = result["machine"]
    load = ", ".join(f"{a:.2f} -> {b:.2f}" for a, b in zip(machine["load_average_before"], machine["load_average_after"]))
    labels = list(dict.fromkeys(row["label"] for row in result["rows"]))
    counts = sorted({row["segments"] for row in result["rows"]})
    cells = {(row["label"], row["segments"]): row for row in result["rows"]}
    rows = [[str(count), str(count + 3)] + [cell(cells.get((label, count))) for label in labels] for count in counts]
    return "\n".join([
        f"trajbench perf --scaling segments: task {result['task']}, median of {result['repeats']} calls per "
        f"configuration after {result['warmup']} warm-up, the configurations taking turns",
        f"machine: {machine['cpu']}; calibration workload {md.elapsed(result['calibration_s'])}; load average "
        f"(1, 5, 15 min) before -> after: {load}", "",
        md.table(["segments", "control points", *(f"{label}: time (iterations)" for label in labels)], rows,
                 "rr" + "r" * len(labels)),
        "", "drake-kto has as many control points as the NLP's B-spline (segments + 3), on its default "
            "graded knots or (drake-kto uniform) on uniform ones; Drake reports no iteration count. A failed "
            "call is counted, not timed."])
