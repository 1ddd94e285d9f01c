"""The report's "does the path matter" section: each free-path configuration (``per_joint``
true) against its straight-line twin, task by task, from the judged durations."""

from __future__ import annotations

import statistics

from bench.report import markdown as md
from bench.report.pairing import straight_twin

#: per-task tables longer than this go into a collapsed block
_OPEN_ROWS = 3


def path_section(results) -> str | None:
    """The section's markdown, or None when no configuration has a straight-line twin."""
    pairs = [(label, twin) for label in results.methods if (twin := straight_twin(results, label))]
    if not pairs:
        return None
    summary, details = [], []
    for free, straight in pairs:
        rows, differences = [], []
        for task in results.tasks:
            free_runs, straight_runs = (_feasible(results.runs(task, label)) for label in (free, straight))
            if not results.runs(task, free) and not results.runs(task, straight):
                continue
            difference = (statistics.median(free_runs) / statistics.median(straight_runs) - 1
                          if free_runs and straight_runs else None)
            if difference is not None:
                differences.append(difference)
            rows.append([task, _durations(free_runs, results.runs(task, free)),
                         _durations(straight_runs, results.runs(task, straight)), md.percent(difference)])
        faster = sum(d < 0 for d in differences)
        summary.append([free, straight, f"{len(differences)}/{len(rows)}", f"{faster}/{len(differences)}",
                        md.percent(statistics.median(differences)) if differences else "—",
                        f"{md.percent(min(differences))} to {md.percent(max(differences))}" if differences else "—"])
        table = md.table(["task", f"{free} (s)", f"{straight} (s)", "difference"], rows)
        if len(rows) > _OPEN_ROWS:
            table = f"<details><summary>{free} against {straight}, per task</summary>\n\n{table}\n\n</details>"
        details += [f"**{free}** (free path) against **{straight}** (straight line):", "", table, ""]
    return "\n".join([
        "## Does the path matter?", "",
        "Each configuration that searches a path per joint (`per_joint = true`) against its straight-line twin "
        "(the same configuration with `per_joint = false`: one path shape shared by every joint, i.e. the "
        "straight joint line). Per task: the judged durations of the feasible runs, median [min, max] over "
        "seeds, and *difference* = median(free path) / median(straight line) − 1 (negative: the free path is "
        "faster). Under box limits on velocity, acceleration and jerk the straight line is (nearly) optimal, so "
        "the difference is near 0; torque limits couple the joints through the arm's dynamics, and a path "
        "away from high-gravity postures can then be faster.", "",
        md.table(["free path", "straight line", "tasks compared", "free path faster", "median difference",
                  "range"], summary, "llrrrl"), "", *details]).rstrip()


def _feasible(runs: list[dict]) -> list[float]:
    return [row["duration_s"] for row in runs if row["feasible"]]


def _durations(feasible: list[float], runs: list[dict]) -> str:
    """median [min, max] (n/N feasible) of one config on one task."""
    if not feasible:
        return f"— (0/{len(runs)} feasible)"
    text = md.seconds(statistics.median(feasible))
    if len(feasible) > 1:
        text += f" [{md.seconds(min(feasible))}, {md.seconds(max(feasible))}]"
    return text + (f" ({len(feasible)}/{len(runs)} feasible)" if len(feasible) < len(runs) else "")
