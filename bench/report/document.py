"""The markdown report of a results folder: ``DIR/report.md`` and ``DIR/figures/*.png``.

Every duration, ratio and verdict in the report is the judge's, read from ``results.jsonl``;
planning times are the runner's measurements and the GA's convergence history is the method's
own bookkeeping (the report says so where it shows them). The same results give the same
``report.md``: nothing in it depends on the clock (only metadata's date is shown).
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np

import robots
from bench.report import cells as cell
from bench.report import figures, result_figures, segment_cost, styles
from bench.report import torque as torque_report
from bench.report import markdown as md
from bench.report.aggregate import median_duration_run, method_aggregate
from bench.report.confidence import median_interval
from bench.report.descriptions import METHOD_DESCRIPTIONS, PAPER_TASK, PAPER_TIMES, TORQUE_NOTES
from bench.report.obstacles import obstacles_section
from bench.report.pairing import nlp_labels, option
from bench.report.optimality import OptimalitySection
from bench.report.path_matters import path_section
from bench.report.per_robot import robots_section
from bench.sweep.files import write_atomic
from bench.sweep.folder import FIGURES_DIR, REPORT_FILE
from bench.sweep.results_file import STATUSES, ResultSet
from bench.sweep.trajectory_file import read_npz


#: most samples per curve in a figure (the npz holds one per ms)
PLOT_SAMPLES = 600

#: most groups listed under Failures
FAILURE_GROUPS = 30

_HOW_TO_READ = """\
How to read this:
- **gap** = duration / certified bound − 1; the bound (the slowest joint's own jerk-limited optimum, computed by Ruckig) is a duration no motion can beat, so a gap is ≥ 0 for every feasible run.
- **feasible** = passed the independent judge (velocity, acceleration, jerk, rest at both ends, consistent derivatives, joint range, and where a task has them its torque limits and obstacles); status `ok` means feasible.
- **95 % CI** = the 95 % bootstrap interval of a median: 2000 resamples that draw the tasks and, independently, the seeds with replacement (a seed draws the same random numbers on every task, so the runs of one seed are no more independent than those of one task); fixed seed, so the same results give the same interval; none when there are fewer than 6 tasks and fewer than 6 seeds. A rate such as `20/20 (83.9–100.0 %)` carries its 95 % Wilson interval over runs. Why these: `docs/report.md` of trajbench.
- Every duration, ratio and verdict is the judge's, computed from the trajectory; planning times are the wall time of `plan`, measured by the harness (not the method's own claim). Figures show angles in degrees; everything else is SI (rad, s)."""


def render(out_dir: Path) -> Path:
    """Write ``out_dir/report.md`` and ``out_dir/figures/*.png`` from the stored results.

    Parameters
    ----------
    out_dir : a results folder (``results.jsonl``; ``metadata.json`` and ``trajectories/``
        where present)

    Returns
    -------
    the path of report.md

    Raises
    ------
    InputError
        if the folder holds no readable results.
    """
    results = ResultSet(Path(out_dir))
    report = _Report(results)
    sections = [
        report.header(),
        report.paper_reproduction(),
        report.optimality(),
        path_section(results),
        report.obstacles(),
        report.segments(),
        report.planning_time(),
        report.aggregates(),
        report.robots(),
        report.failures(),
    ]
    path = results.folder / REPORT_FILE
    write_atomic(path, "\n\n".join(s for s in sections if s) + "\n")
    return path


class _Report:
    """The sections of one report; figures are written as the sections that show them are built."""

    def __init__(self, results: ResultSet):
        self.results = results
        self.styles = {label: styles.style(label, results.method_name(label)) for label in results.methods}
        self.paper_labels = [label for label in results.methods if results.method_name(label) in PAPER_TIMES]
        self.aggregated = [method_aggregate(label, results.runs(method=label)) for label in results.methods]
        self.figures_dir = results.folder / FIGURES_DIR
        self._robots: dict[str, robots.Robot | None] = {}
        self.torque_tasks = set(results.torque_tasks)
        #: the ratios the tables show: the kinematic ones, and torque where some task has torque limits
        self.ratio_names = ("velocity", "acceleration", "jerk") + (("torque",) if self.torque_tasks else ())

    # ---------------------------------------------------------------------------------- header
    def header(self) -> str:
        results, metadata = self.results, self.results.metadata
        lines = [f"# trajbench report: {results.suite}", ""]
        if metadata is None:
            lines.append("`metadata.json` not found: robot, date, versions and machine are unknown; "
                         "this report is built from `results.jsonl` alone.")
        else:
            packages = ", ".join(f"{name} {version}" for name, version in sorted((metadata.get("packages") or {}).items()))
            facts = [
                ("suite", results.suite),
                ("robot", ", ".join(results.robots) or metadata.get("robot")),
                ("date", metadata.get("date")),
                ("commit", f"`{metadata['git_commit']}`" if metadata.get("git_commit") else "unknown"),
                ("trajbench", metadata.get("trajbench_version")),
                ("packages", packages),
                ("CPU", metadata.get("cpu")),
                ("Python", metadata.get("python")),
                ("command", f"`{metadata['command']}`" if metadata.get("command") else None),
            ]
            lines.append(md.table(["", ""], [[name, str(value)] for name, value in facts if value], "ll"))
        lines += ["", f"{len(results.rows)} runs: {len(results.tasks)} task(s) x {len(results.methods)} "
                      f"method configuration(s) x seeds.", ""]
        if self.torque_tasks:
            header, bounds = torque_report.bound_rows(results)
        else:
            header, bounds = ["task", "certified lower bound (s)"], [[task, md.seconds(results.lower_bound(task))]
                                                                     for task in results.tasks]
        bound_table = md.table(header, bounds, "lr" + "lrl"[:len(header) - 2])
        if len(bounds) > 10:
            what = "Lower bound and best known" if self.torque_tasks else "Lower bound"
            bound_table = f"<details><summary>{what} per task ({len(bounds)} tasks)</summary>\n\n{bound_table}\n\n</details>"
        lines += [bound_table, "", _HOW_TO_READ]
        if self.torque_tasks:
            lines += ["", torque_report.BOUND_NOTE]
        return "\n".join(lines)

    # ------------------------------------------------------------------------ paper reproduction
    def paper_reproduction(self) -> str | None:
        results = self.results
        if PAPER_TASK not in results.tasks:
            return None
        setting = self._paper_setting(PAPER_TASK)
        paper = self.paper_labels if setting else []
        peers = [label for label in results.methods if label not in paper]
        bound = results.lower_bound(PAPER_TASK)
        lines = [
            f"## Paper reproduction (task `{PAPER_TASK}`)" if setting else
            f"## The paper's task (`{PAPER_TASK}`) under this suite's limits",
            "",
            ("The paper's Table 4 beside the judge's figures on the same task. " if paper else
             "The judge's figures on the paper's task (no method of the paper's Table 4 was run). " if setting else
             "The paper's start and goal with this suite's limits, not the paper's, so the paper's Table 4 does not "
             "apply. ")
            + "*ours*: the judged duration, "
            "median and [min, max] over seeds, of the feasible runs (of all runs, marked \\*, when none is "
            "feasible), with the 95 % CI of that median; the ratios are "
            "max |x| / limit over the whole motion and the worst of those runs (≤ 1 holds the limit); the gap "
            "is the median duration's.",
            "",
        ]
        if paper:
            header = ["method", "paper (s)", "ours (s)", "95 % CI (s)", "feasible", *self.ratio_names, "gap",
                      *self._gap_to_best_header]
            rows = [[self._display(label), md.seconds(PAPER_TIMES[results.method_name(label)])]
                    + self._judged_cells(label, bound) for label in paper]
            lines += [md.table(header, rows), ""]
            lines += self._why_not_feasible(paper) + self._descriptions(paper)
        if peers:
            if paper:
                lines += ["### Peers", "",
                          "The methods a robotics engineer would pick instead, on the same task and judge.", ""]
            header = ["method", "ours (s)", "95 % CI (s)", "feasible", *self.ratio_names, "gap",
                      *self._gap_to_best_header]
            lines += [md.table(header, [[self._display(label)] + self._judged_cells(label, bound) for label in peers]), ""]
            lines += self._why_not_feasible(peers) + self._descriptions(peers)
        lines += self._joint_figures(PAPER_TASK)
        return "\n".join(lines).rstrip()

    def _display(self, label: str) -> str:
        """The label, with the method name and options when they are not the defaults."""
        name, options = self.results.method_name(label), self.results.options(label)
        if name == "paper-table3":
            return f"{label} (paper, Table 3, as published)"
        extras = ([name] if name != label else []) + [f"{k}={v}" for k, v in sorted(options.items())]
        return f"{label} ({', '.join(extras)})" if extras else label

    def _judged_cells(self, label: str, bound: float | None) -> list[str]:
        runs = self.results.runs(PAPER_TASK, label)
        feasible = [row for row in runs if row["feasible"]]
        chosen = feasible or [row for row in runs if row["duration_s"] is not None]
        mark = "" if feasible or not chosen else " \\*"
        durations = [row["duration_s"] for row in chosen]
        if not durations:
            timing = "—"
        elif len(durations) == 1:
            timing = md.seconds(durations[0]) + mark
        else:
            timing = f"{md.seconds(statistics.median(durations))} [{md.seconds(min(durations))}, {md.seconds(max(durations))}]{mark}"
        ratios = [_worst(chosen, name) for name in self.ratio_names]
        # no gap from infeasible durations: a starred duration is shown, its gap is not
        gap = statistics.median(durations) / bound - 1 if feasible and bound else None
        best = self.results.best_known(PAPER_TASK)
        to_best = [md.percent(statistics.median(durations) / best - 1 if feasible and best else None)]
        return [timing, cell.interval(median_interval(durations, seeds=[row["seed"] for row in chosen]), md.seconds),
                cell.rate(len(feasible), len(runs)),
                *(md.ratio(r) for r in ratios), md.percent(gap), *(to_best if self.torque_tasks else [])]

    @property
    def _gap_to_best_header(self) -> list[str]:
        return ["gap to best"] if self.torque_tasks else []

    def _paper_setting(self, task: str) -> bool:
        """Whether ``task`` runs under the paper's limits (the robot's, no torque limits), so that
        the paper's Table 4 applies; assumed when the task's definition is unknown."""
        definition, robot = self.results.task_definition(task), self.robot(task)
        if definition is None or robot is None:
            return True
        return "torque" not in definition and all(
            np.array_equal(np.asarray(definition[name], dtype=float), getattr(robot.limits, name))
            for name in ("velocity", "acceleration", "jerk"))

    def _why_not_feasible(self, labels: list[str]) -> list[str]:
        lines = []
        for label in labels:
            rejected = [row for row in self.results.runs(PAPER_TASK, label) if not row["feasible"]]
            if rejected:
                row = median_duration_run(rejected) or rejected[0]
                lines.append(f"- **{label}** not feasible in {len(rejected)} run(s); {_verdict_words(row)}")
        return ["Why not feasible (the judge's words, for the median run):", "", *lines, ""] if lines else []

    def _descriptions(self, labels: list[str]) -> list[str]:
        """One bullet per method name, naming every label (config) of it."""
        by_name: dict[str, list[str]] = {}
        for label in labels:
            by_name.setdefault(self.results.method_name(label), []).append(label)
        notes = TORQUE_NOTES if self.torque_tasks else {}
        lines = [f"- {', '.join(f'**{label}**' for label in group)}: {METHOD_DESCRIPTIONS.get(name, 'no description.')}"
                 + (f" {notes[name]}" if name in notes else "") for name, group in by_name.items()]
        return ["What each row is:", "", *lines, ""]

    def _representatives(self, task: str) -> dict[str, dict]:
        """label -> arrays of the median-duration run of ``task`` that has a stored trajectory."""
        curves = {}
        for label in self.results.methods:
            stored = [row for row in self.results.runs(task, label) if self.results.trajectory_file(row)]
            row = median_duration_run(stored)
            if row is not None:
                arrays = read_npz(self.results.trajectory_file(row))
                stride = max(1, math.ceil(len(arrays["t"]) / PLOT_SAMPLES))
                keep = np.unique(np.r_[np.arange(0, len(arrays["t"]), stride), len(arrays["t"]) - 1])
                curves[label] = {key: np.asarray(value)[keep] for key, value in arrays.items()}
        return curves

    def _joint_figures(self, task: str) -> list[str]:
        definition = self.results.task_definition(task)
        robot = self.robot(task)
        if definition is None or robot is None:
            return ["*Joint and flange figures not drawn: `metadata.json` (the task's limits and the robot) is missing.*"]
        curves = self._representatives(task)
        if not curves:
            return ["*Joint and flange figures not drawn: no trajectory file is stored for this task.*"]
        limits = {name: np.asarray(definition[name], dtype=float) for name in ("velocity", "acceleration", "jerk")}
        lines = ["### Figures", "",
                 "Each method's trajectory (for a stochastic method, its median-duration seed), one column per "
                 "joint: the position in degrees, then velocity, acceleration and jerk divided by the joint's "
                 "limit, so the dashed ±1 lines are the limits and every joint shares one scale; values beyond "
                 f"±{figures.LIMIT_VIEW:g} x the limit are clipped. At most {styles.MAX_PER_AXES} methods per "
                 "figure, grouped as in the tables above; a method has the same colour and line style in every "
                 "figure.", ""]
        stem = cell.file_safe(task)
        named = self._named_groups(list(curves))
        for key, title, group in named:
            path = figures.profile_figure({label: curves[label] for label in group}, limits, self.styles,
                                          self.figures_dir / f"{stem}_profiles_{key}.png")
            lines += [f"![profiles: {title}]({FIGURES_DIR}/{path.name})", "",
                      f"*Figure: {title}: joint position, velocity, acceleration and jerk vs time.*", ""]
        if task in self.torque_tasks:
            lines += self._torque_figures(task, definition, robot, curves, named)
        paths = [{label: flange_positions(robot, curves[label]["q"]) for label in group}
                 for _, _, group in named]
        path = figures.flange_path_figure(paths, self.styles, self.figures_dir / f"{stem}_flange_path.png")
        lines += [f"![flange path]({FIGURES_DIR}/{path.name})", "",
                  "*Figure: the flange's path in 3-D (base frame, m), one panel per group of methods (the same "
                  "groups and axes), from Drake's forward kinematics (a MultibodyPlant of the robot's URDF). "
                  "Methods on the straight joint line share one curve (drawn wider for the earlier methods so "
                  "that coinciding lines stay visible); the others search the path.*", ""]
        return lines

    def _torque_figures(self, task: str, definition: dict, robot, curves: dict, named: list) -> list[str]:
        """The torque figure of each group of methods: |tau| / limit per joint against time."""
        loaded = torque_report.with_torques(robot, definition, curves)
        limits = {"torque": torque_report.torque_limit(definition)}
        lines = []
        for key, title, group in named:
            path = figures.profile_figure({label: loaded[label] for label in group}, limits, self.styles,
                                          self.figures_dir / f"{cell.file_safe(task)}_torque_{key}.png",
                                          rows=figures.TORQUE, height=3.4)
            lines += [f"![torques: {title}]({FIGURES_DIR}/{path.name})", "",
                      f"*Figure: {title}: joint torque divided by the joint's torque limit vs time (±1 dashed: the "
                      "limits), by the judge's inverse dynamics of the plotted samples with the task's payload; the "
                      "tables give the judge's maxima over all its samples.*", ""]
        return lines

    def _named_groups(self, labels: list[str]) -> list[tuple[str, str, list[str]]]:
        """``labels`` in the groups that share an axes (:func:`styles.groups`), each with a file
        name key and a title ("paper-2", "the paper's rows (2 of 2)"; "peers", "the peers")."""
        cut = styles.groups(labels, self.paper_labels)
        named = []
        for key, title, members in (("paper", "the paper's rows", [g for g in cut if g[0] in self.paper_labels]),
                                    ("peers", "the peers", [g for g in cut if g[0] not in self.paper_labels])):
            for i, group in enumerate(members):
                several = len(members) > 1
                named.append((f"{key}-{i + 1}" if several else key,
                              f"{title} ({i + 1} of {len(members)})" if several else title, group))
        return named

    def robot(self, task: str):
        """The model of ``task``'s robot, None when unknown or no longer loadable."""
        reference = self.results.robot_of(task)
        if reference not in self._robots:
            try:
                self._robots[reference] = robots.load(reference) if reference else None
            except ValueError:
                self._robots[reference] = None
        return self._robots[reference]

    # ---------------------------------------------------------------------------- optimality
    def optimality(self) -> str:
        return OptimalitySection(self).section()

    def segments(self) -> str | None:
        """Duration vs segment count for bspline-nlp configs that differ only in ``segments``
        (a curve: at least 3 segment counts; two, as in the dynamics suite's families, are
        compared in its tables)."""
        results = self.results
        nlp = nlp_labels(results, "uniform")
        if len({option(results, label, "segments") for label in nlp}) < 3:
            return None
        lines = ["## Duration vs number of segments", ""]
        for task in results.tasks:
            series, rows = {}, []
            for per_joint in (False, True):
                family = sorted((label for label in nlp if option(results, label, "per_joint") == per_joint),
                                key=lambda label: option(results, label, "segments"))
                points = []
                for label in family:
                    run = median_duration_run(results.runs(task, label))
                    if run is not None:
                        points.append((option(results, label, "segments"), run["duration_s"], run["feasible"]))
                        rows.append([label, str(points[-1][0]), md.seconds(run["duration_s"]),
                                     "yes" if run["feasible"] else "no", md.percent(run.get("gap"))])
                if len(points) >= 2:
                    segments, durations, feasible = (np.array(column) for column in zip(*points))
                    series["bspline-nlp" + (" per joint" if per_joint else "")] = (segments, durations, feasible.astype(bool))
            if not series:
                continue
            bound = results.lower_bound(task)
            series_styles = {name: styles.style(name.replace(" ", "-"), "bspline-nlp") for name in series}
            path = result_figures.segments_figure(series, bound, series_styles,
                                           self.figures_dir / f"{cell.file_safe(task)}_segments.png")
            lines += [f"### Task `{task}`", "", md.table(["method", "segments", "duration (s)", "feasible", "gap"], rows), "",
                      f"![duration vs segments]({FIGURES_DIR}/{path.name})", "",
                      "*Figure: the NLP's judged duration vs the number of B-spline segments, the certified bound "
                      "dashed (red crosses: judge-infeasible). It tests the paper's claim (its ref. 18) that 7 "
                      "segments suffice.*", ""]
        if len(lines) <= 2:
            return None
        return "\n".join(lines + segment_cost.section(results.folder, self.figures_dir)).rstrip()

    # ------------------------------------------------------------------------- planning time
    def planning_time(self) -> str:
        rows = []
        for aggregate in self.aggregated:
            runs = self.results.runs(method=aggregate.method)
            times = aggregate.planning_time
            evaluations = [row["stats"]["evaluations"] for row in runs
                           if isinstance((row.get("stats") or {}).get("evaluations"), (int, float))]
            rows.append([aggregate.method, str(len(runs)),
                         md.elapsed(times.median) if times else "—",
                         cell.interval(aggregate.time_interval, md.elapsed),
                         cell.iqr(times, md.elapsed) if times else "—",
                         f"{statistics.median(evaluations):.0f}" if evaluations else "—"])
        lines = ["## Planning time", "",
                 "Wall time of `plan` per run, measured by the harness, not the method's own claim "
                 "(it includes any one-time set-up the method does in that call); fitness evaluations where the "
                 "method counts them; *95 % CI*: of the median. "
                 "`trajbench perf` measures planning time properly (warm-up, repeats, calibration).", "",
                 md.table(["method", "runs", "median", "95 % CI", "IQR", "evaluations (median)"], rows), ""]
        lines += self._time_vs_gap()
        return "\n".join(lines).rstrip()

    def _time_vs_gap(self) -> list[str]:
        """The trade-off a user picks a planner by: planning time against gap, one point per run."""
        results = self.results
        points = {}
        for label in results.methods:
            runs = results.runs(method=label)
            ok = [row for row in runs if row["status"] == "ok" and row.get("gap") is not None
                  and row["planning_time_s"] is not None]
            points[label] = (np.array([row["planning_time_s"] for row in ok]), np.array([row["gap"] for row in ok]),
                             len(runs))
        if not any(len(times) for times, _, _ in points.values()):
            return []
        panels = [{label: points[label] for label in group} for group in styles.groups(results.methods, self.paper_labels)]
        path = result_figures.time_gap_figure(panels, self.styles, self.figures_dir / "time_vs_gap.png")
        return [f"![planning time vs gap]({FIGURES_DIR}/{path.name})", "",
                "*Figure: planning time (log axis) against the gap to the certified bound, one point per "
                "judge-feasible run (over every task and seed); the legend counts the feasible runs where some "
                "are not. Lower left is better: fast and near the optimum. The gap axis is linear up to 1 % "
                "and logarithmic above. Grouped as in the tables (paper rows, peers).*", ""]

    # ---------------------------------------------------------------------------- aggregates
    def aggregates(self) -> str:
        results = self.results
        rows = [[a.method, str(a.n), *(str(a.counts[s]) for s in STATUSES),
                 md.percent(a.success, 1, signed=False) + (f" ({cell.percent_range(a.success_interval)})" if a.n > 1 else ""),
                 md.percent(a.gap.median), cell.interval(a.gap_interval, md.percent), cell.iqr(a.gap, md.percent),
                 md.percent(a.gap.worst)]
                for a in self.aggregated]
        return "\n".join([
            "## Aggregates", "",
            f"Per method over all {len(results.tasks)} task(s) and seeds, in the OMPL / Planner Arena "
            "spirit: failures are counted, not dropped. A run without a feasible motion counts as an "
            "infinite gap (∞), so the median is ∞ when more than half the runs failed. *95 % CI*: of the "
            "median gap, ∞ counted.", "",
            md.table(["method", "n", *STATUSES, "success", "median gap", "95 % CI", "IQR", "worst"], rows)])

    # ----------------------------------------------------------------------------- obstacles
    def obstacles(self) -> str | None:
        return obstacles_section(self.results, self.robot, self.figures_dir, self.styles)

    # -------------------------------------------------------------------------------- robots
    def robots(self) -> str | None:
        return robots_section(self.results, self.figures_dir, self._joint_figures, self.styles, self.paper_labels)

    # ------------------------------------------------------------------------------ failures
    def failures(self) -> str:
        groups: dict[tuple, list[dict]] = {}
        for row in self.results.rows:
            if row["status"] != "ok":
                key = (row["method"], row["status"], tuple(row.get("violated") or ()))
                groups.setdefault(key, []).append(row)
        if not groups:
            return "## Failures\n\nNone: every run is judge-feasible."
        lines = ["## Failures", "",
                 f"{sum(len(rows) for rows in groups.values())} run(s) are not ok, grouped by method, status and "
                 "violated constraints; the example is the group's first run.", ""]
        order = self.results.methods
        ranked = sorted(groups.items(), key=lambda item: (order.index(item[0][0]), STATUSES.index(item[0][1]),
                                                          -len(item[1]), item[0][2]))
        table_rows = []
        for (method, status, violated), rows in ranked[:FAILURE_GROUPS]:
            table_rows.append([method, status, ", ".join(violated) or "—", str(len(rows)),
                               f"`{rows[0]['run_id']}`: {_first_reason(rows[0])}"])
        lines.append(md.table(["method", "status", "violated", "runs", "example"], table_rows, "lllrl"))
        if len(groups) > FAILURE_GROUPS:
            lines += ["", f"({len(groups) - FAILURE_GROUPS} more groups not listed.)"]
        return "\n".join(lines)


def flange_positions(robot, q: np.ndarray) -> np.ndarray:
    """Flange positions by Drake's forward kinematics of ``robot.plant()``.

    Parameters
    ----------
    robot : robots.Robot
    q : (M, dof) rad

    Returns
    -------
    (M, 3) m, in the base (world) frame
    """
    plant = robot.plant()
    context = plant.CreateDefaultContext()
    flange, world = plant.GetFrameByName(robot.flange_frame_name), plant.world_frame()
    out = np.empty((len(q), 3))
    for i, qi in enumerate(q):  # Drake's FK takes one configuration at a time
        plant.SetPositions(context, qi)
        out[i] = plant.CalcRelativeTransform(context, world, flange).translation()
    return out


def _worst(rows: list[dict], name: str) -> float | None:
    values = [(row.get("max_ratio") or {}).get(name) for row in rows]
    values = [v for v in values if v is not None]
    return max(values) if values else None


def _first_reason(row: dict) -> str:
    reasons = row.get("reasons") or []
    text = reasons[0] if reasons else (row.get("message") or "no reason recorded")
    more = f" (+{len(reasons) - 1} more)" if len(reasons) > 1 else ""
    return text + more


def _verdict_words(row: dict) -> str:
    if row.get("violated"):
        return f"violates {', '.join(row['violated'])}: {_first_reason(row)}"
    return f"{row['status']}: {_first_reason(row)}"
