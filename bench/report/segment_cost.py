"""How the solvers' cost grows with the segment count: the segments report's section from
``trajbench perf --scaling segments --json DIR/perf-segments.json`` (warm calls, configurations
timed in turn in one process), with its figure.

These are planning-time measurements (the harness's wall time of ``plan``) and the methods' own
iteration counts, not judged figures; the section says so.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bench.report import markdown as md
from bench.report.figures import LINE_WIDTH, save
from bench.report.styles import style

#: what the perf file says it is
SEGMENT_PERF_KIND = "trajbench-perf-segments"
#: its name inside a results folder
SEGMENT_PERF_FILE = "perf-segments.json"


def read(folder: Path) -> dict | None:
    """The segment-scaling perf result saved in ``folder``, or None (absent or not one)."""
    path = Path(folder) / SEGMENT_PERF_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) and data.get("kind") == SEGMENT_PERF_KIND else None


def section(folder: Path, figures_dir: Path) -> list[str]:
    """Markdown lines (a table and a figure) of the file in ``folder``; a hint when there is none."""
    result = read(folder)
    if result is None:
        return ["### Planning time vs segments", "",
                f"Not measured for this folder: `trajbench perf --scaling segments --json {folder}/{SEGMENT_PERF_FILE}` "
                "times every solver at every segment count, and `trajbench report` then shows it here."]
    labels = list(dict.fromkeys(row["label"] for row in result["rows"]))
    counts = sorted({row["segments"] for row in result["rows"]})
    cells = {(row["label"], row["segments"]): row for row in result["rows"]}
    table = [[str(count), str(count + 3)] + [cell(cells.get((label, count))) for label in labels] for count in counts]
    path = segment_cost_figure(result["rows"], figures_dir / "segments_planning_time.png")
    load = result["machine"]["load_average_before"][0]
    return ["### Planning time vs segments", "",
            f"`trajbench perf --scaling segments` on task `{result['task']}`: median wall time of `plan` over "
            f"{result['repeats']} warm calls (after {result['warmup']} untimed, which hold the one-time CasADi "
            f"builds), the configurations taking turns; the methods' own iteration counts in brackets. "
            f"Calibration workload {md.elapsed(result['calibration_s'])}, load average {load:.2f} at the start; "
            "`drake-kto` has as many control points as the NLP's B-spline (segments + 3), on its default graded "
            "knots and, as `drake-kto uniform`, on KTO's uniform ones (faster per call, worse where a motion is "
            "velocity-bound: docs/methods.md); it reports no iterations.",
            "", md.table(["segments", "control points", *labels], table, "rr" + "r" * len(labels)), "",
            f"![planning time vs segments]({figures_dir.name}/{path.name})", "",
            "*Figure: left, planning time (log scale) against the segment count for each solver; right, the "
            "solvers' own iteration counts (both phases). A failed configuration is left out of the lines and "
            "counted in the table.*"]


def cell(row: dict | None) -> str:
    """One configuration at one count: "median (iterations)", or how many calls failed."""
    if row is None:
        return "—"
    if row["planning_time_s"] is None:
        return f"failed ({row['failed']} calls)"
    text = md.elapsed(row["planning_time_s"]["median"])
    if row["iterations"] is not None:
        text += f" ({row['iterations']:g})"
    return text + (f", {row['failed']} failed" if row["failed"] else "")


def segment_cost_figure(rows: list[dict], path: Path) -> Path:
    """Planning time (log) and iterations against the segment count, one line per configuration."""
    figure, (time_ax, iteration_ax) = plt.subplots(1, 2, figsize=(10, 4.2))
    for label in dict.fromkeys(row["label"] for row in rows):
        drawn = [row for row in rows if row["label"] == label and row["planning_time_s"] is not None]
        if not drawn:
            continue
        look = style(label, drawn[0]["method"])
        segments = np.array([row["segments"] for row in drawn])
        line = dict(color=look.color, linestyle=look.linestyle, marker=look.marker, lw=LINE_WIDTH, label=label)
        time_ax.plot(segments, [row["planning_time_s"]["median"] * 1e3 for row in drawn], **line)
        counted = [row for row in drawn if row["iterations"] is not None]
        if counted:
            iteration_ax.plot([row["segments"] for row in counted], [row["iterations"] for row in counted], **line)
    time_ax.set_yscale("log")
    time_ax.set_ylabel("planning time (ms)")
    iteration_ax.set_ylabel("iterations")
    iteration_ax.set_ylim(bottom=0)
    for ax in (time_ax, iteration_ax):
        ax.set_xlabel("segments")
        ax.grid(alpha=0.3, which="both")
    time_ax.legend(fontsize=9)
    figure.subplots_adjust(left=0.08, right=0.98, bottom=0.13, top=0.96, wspace=0.25)
    return save(figure, path)
