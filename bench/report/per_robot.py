"""The report's per-robot section, for results with tasks on more than one robot.

Per robot: where its limits come from (assumed ones marked), the median gap of each method,
which limit binds (from the judge's ratios), and the figure set (gap box plot and the joint
and flange figures of its first task). Every number is the judge's, read from the rows.
"""

from __future__ import annotations

import statistics
from pathlib import Path

import numpy as np

import robots
from bench.report import markdown as md
from bench.report import result_figures
from bench.report import styles as method_styles

#: a judged max ratio at or above this counts as the limit binding
BINDING = 0.99
#: the limits whose binding is reported
LIMITS = ("velocity", "acceleration", "jerk")
#: the method whose judged run is the time-optimal motion of its task
TIME_OPTIMAL = "ruckig"


def robots_section(results, figures_dir, joint_figures, styles: dict, paper_labels: list[str]) -> str | None:
    """The markdown of the section, or None when every task is on one robot.

    Parameters
    ----------
    results : bench.sweep.results_file.ResultSet
    figures_dir : Path, where the figures go
    joint_figures : task name -> markdown lines of its joint and flange figures
    styles : method label -> its Style; paper_labels : the labels of the paper's methods (the
        gap figure groups them as the report's other figures do)
    """
    references = results.robots
    if len(references) < 2:
        return None
    names = [display_name(reference) for reference in references]
    tasks = {name: [task for task in results.tasks if results.robot_of(task) == reference]
             for name, reference in zip(names, references)}
    rows = {name: [row for row in results.rows if row["task"] in tasks[name]] for name in names}
    lines = ["## Robots", "",
             f"{len(names)} robots. Limits: where each robot's numbers come from (**assumed** where the vendor "
             "publishes none).", "",
             md.table(["robot", "joints", "tasks", "position", "velocity", "acceleration", "jerk", "torque"],
                      [_limit_row(reference, len(tasks[name])) for name, reference in zip(names, references)],
                      "lrrlllll"), ""]
    lines += _gap_table(results, names, rows)
    lines += _binding(results, names, tasks, rows)
    for name in names:
        lines += [f"### Figures: {name}", ""]
        gap_rows = {}
        for label in results.methods:
            runs = [row for row in rows[name] if row["method"] == label]
            gaps = [row["gap"] for row in runs if row["status"] == "ok" and row.get("gap") is not None]
            gap_rows[label] = result_figures.GapRow(label, np.array(gaps), len(runs))
        if any(len(row.gaps) for row in gap_rows.values()):
            panels = [[gap_rows[label] for label in group]
                      for group in method_styles.groups(results.methods, paper_labels)]
            path = result_figures.gap_figure(panels, styles, figures_dir / f"{name}_gap.png")
            lines += [f"![gap per method on {name}]({figures_dir.name}/{path.name})", "",
                      f"*Figure: the gap to the certified bound (%) of the feasible runs on {name}, per method, "
                      "as in the Optimality section (box: quartiles, whiskers: min and max, dots: runs).*", ""]
        lines += [line.replace("### Figures", f"#### Task `{tasks[name][0]}`", 1)
                  for line in joint_figures(tasks[name][0])]
    return "\n".join(lines).rstrip()


def display_name(reference: str) -> str:
    """A robot's name, or its robot file's stem."""
    return reference if reference in robots.ROBOTS else Path(reference).stem


def _limit_row(reference: str, task_count: int) -> list[str]:
    try:
        robot = robots.load(reference)
    except ValueError as error:
        return [display_name(reference), "—", str(task_count), f"not loadable: {error}", "", "", "", ""]
    cells = []
    for limit in ("position", *LIMITS, "torque"):
        text = robot.sources.get(limit, "—")
        cells.append(f"**assumed**: {text.removeprefix('assumed: ')}" if limit in robot.assumed else text)
    return [robot.name, str(robot.dof), str(task_count), *cells]


def _gap_table(results, names: list[str], rows: dict) -> list[str]:
    table = []
    for label in results.methods:
        cells = []
        for name in names:
            runs = [row for row in rows[name] if row["method"] == label]
            gaps = [row["gap"] for row in runs if row["status"] == "ok" and row.get("gap") is not None]
            feasible = f"{sum(row['status'] == 'ok' for row in runs)}/{len(runs)}"
            cells.append(f"{md.percent(statistics.median(gaps)) if gaps else '—'} ({feasible})" if runs else "")
        table.append([label, *cells])
    return ["### Median gap per method and robot", "",
            "Median gap to the certified bound over the feasible runs (tasks and seeds) of each robot, and "
            "feasible / all runs; — where no run is feasible.", "",
            md.table(["method", *names], table), ""]


def _binding(results, names: list[str], tasks: dict, rows: dict) -> list[str]:
    limits = LIMITS + (("torque",) if results.torque_tasks else ())
    table, verdicts = [], []
    for name in names:
        feasible = [row for row in rows[name] if row["status"] == "ok"]
        optimal = [row for row in feasible if row["method"] == TIME_OPTIMAL]
        cells = []
        for limit in limits:
            binds = sum(_ratio(row, limit) >= BINDING for row in feasible)
            text = f"{binds}/{len(feasible)} runs"
            if optimal:
                text = f"{sum(_ratio(row, limit) >= BINDING for row in optimal)}/{len(optimal)} tasks; " + text
            cells.append(text)
        table.append([name, *cells])
        source = optimal or feasible
        binding = [limit for limit in limits if any(_ratio(row, limit) >= BINDING for row in source)]
        never = [limit for limit in limits if limit not in binding]
        verdicts.append(f"- **{name}**: " + (f"{', '.join(binding)} bind{'s' if len(binding) == 1 else ''}"
                                             if binding else "no limit binds")
                        + (f"; {', '.join(never)} never" if never else "")
                        + (" (in the time-optimal motions)" if optimal else " (over the feasible runs)") + ".")
    optimal_text = (f"first the tasks whose time-optimal motion (`{TIME_OPTIMAL}`, judged) reaches it, then " if
                    any(row["method"] == TIME_OPTIMAL for row in results.rows) else "")
    return ["### Which limit binds", "",
            f"A limit binds when the judged max |x| / limit over the motion is ≥ {BINDING:g}: {optimal_text}the "
            "feasible runs of every method that reach it.", "",
            md.table(["robot", *limits], table, "l" * (1 + len(limits))), "", *verdicts, ""]


def _ratio(row: dict, limit: str) -> float:
    value = (row.get("max_ratio") or {}).get(limit)
    return -1.0 if value is None else value
