"""The markdown report of a results folder: ``DIR/report.md`` and ``DIR/figures/*.png``.

Every duration, ratio and verdict in the report is the judge's, read from ``results.jsonl``;
planning times are the runner's measurements and the GA's convergence history is the method's
own bookkeeping (the report says so where it shows them). The same results give the same
``report.md``: nothing in it depends on the clock (only metadata's date is shown).
"""

from __future__ import annotations

import math
import re
import statistics
from pathlib import Path

import numpy as np

import robots
from bench.report import figures
from bench.report import markdown as md
from bench.report.aggregate import gap_or_infinity, median_duration_run, method_aggregate, spread
from bench.report.pairing import nlp_labels, nlp_partner, option, per_seed_excess
from bench.sweep.results_file import STATUSES, ResultSet
from bench.sweep.trajectory_file import read_npz

REPORT_FILE = "report.md"
FIGURES_DIR = "figures"

#: the task of the paper's experiments (sec. 6.2)
PAPER_TASK = "table4"

#: motion times the paper reports, s, by method name: Table 4, and Table 3's last path-point
#: time for its published solution (the literal reading of the paper's method is the method
#: the paper ran, so it carries Table 4's 3.7341 s too)
PAPER_TIMES = {
    "bspline-ga": 3.7341,
    "bspline-ga-paper": 3.7341,
    "bspline-uniform": 3.9238,
    "bspline-random": 5.3460,
    "poly3": 3.9485,
    "poly5": 3.7954,
    "paper-table3": 3.73,
}

#: what kind of result each method gives, one or two sentences, by method name
METHOD_DESCRIPTIONS = {
    "bspline-ga": (
        "The paper's genetic algorithm over the 7-segment parametric cubic uniform B-spline, with the "
        "control points clamped so the motion starts and ends at rest; stochastic, one run per seed."),
    "bspline-ga-paper": (
        "The paper's method as literally written (path points interpolated with its eq. 9): that "
        "interpolation cannot give zero velocity and zero acceleration at both ends, so the judge "
        "is expected to find a jump from rest."),
    "bspline-uniform": (
        "Table 4, experiment 2: path points at uniformly spaced ratios along the joint line; the GA "
        "searches only the segment times."),
    "bspline-random": (
        "Table 4, experiment 3: path points at random ratios drawn from the seed; the GA searches "
        "only the segment times."),
    "poly3": (
        "Table 4, experiment 4: one cubic polynomial per joint from rest to rest, slowed until the "
        "limits hold; its acceleration jumps at t = 0 and T, an unbounded jerk, so no duration makes "
        "it jerk-feasible."),
    "poly5": (
        "Table 4, experiment 5: one quintic polynomial per joint from rest to rest (zero velocity "
        "and acceleration at both ends), the shortest duration that meets all three limits."),
    "paper-table3": (
        "The paper's own published solution (Table 3: path points and times, given to 2 decimals) "
        "rebuilt with the eq. 9 interpolation and rescored by the judge."),
    "bspline-nlp": (
        "CasADi + IPOPT over the same B-spline parameters as bspline-ga: a local optimum of the "
        "GA's own parametrization, the yardstick for how well the GA searches; with more segments "
        "it approaches the certified bound."),
    "toppra": (
        "TOPP-RA: the velocity/acceleration-only time optimum on a fixed path (the straight joint "
        "line by default). It ignores the jerk limit, so the judge rejects it; it is a bound of a "
        "different kind, not a contender."),
    "ruckig": (
        "Ruckig: the exact jerk-limited time-optimal profile of every joint, synchronised so that all "
        "joints finish together (synchronization \"time\", the default, leaves the straight joint line; "
        "\"phase\" keeps to it); its duration is normally the slowest joint's optimum, i.e. the "
        "certified bound."),
    "drake-kto": (
        "Drake's KinematicTrajectoryOptimization: a B-spline path and its duration optimised "
        "together under velocity, acceleration and jerk bounds; it searches the path freely, not "
        "only the straight line."),
}

#: (NLP init, what the NLP run is, how to read the GA's excess over it)
_GA_VS_NLP = (
    ("uniform", "the NLP optimum of its parametrization",
     "The NLP started from the uniform path. Near 0: the GA found the optimum of its own family (the "
     "rest of the gap to the bound is the family's); below 0: the GA found a better basin than the NLP's."),
    ("ga", "its own polish",
     "The NLP started from that seed's GA solution. Near 0: the GA's answer was already the optimum of "
     "its basin; above 0: how far short of it the GA stopped."),
)

#: a GA run this close to its NLP partner (relative) counts as having found that optimum
GA_CLOSE = 0.005

#: most samples per curve in a figure (the npz holds one per ms)
PLOT_SAMPLES = 600

#: most groups listed under Failures
FAILURE_GROUPS = 30

_HOW_TO_READ = """\
How to read this:
- **gap** = duration / certified bound − 1; the bound (the slowest joint's own jerk-limited optimum, computed by Ruckig) is a duration no motion can beat, so a gap is ≥ 0 for every feasible run.
- **feasible** = passed the independent judge (velocity, acceleration, jerk, rest at both ends, consistent derivatives, joint range); status `ok` means feasible.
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
        report.segments(),
        report.planning_time(),
        report.aggregates(),
        report.failures(),
    ]
    path = results.folder / REPORT_FILE
    path.write_text("\n\n".join(s for s in sections if s) + "\n", encoding="utf-8")
    return path


class _Report:
    """The sections of one report; figures are written as the sections that show them are built."""

    def __init__(self, results: ResultSet):
        self.results = results
        self.colors = figures.method_colors(results.methods)
        self.figures_dir = results.folder / FIGURES_DIR
        metadata = results.metadata or {}
        self.robot = robots.load(metadata["robot"]) if metadata.get("robot") else None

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
                ("robot", metadata.get("robot")),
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
        bounds = [[task, md.seconds(results.lower_bound(task))] for task in results.tasks]
        bound_table = md.table(["task", "certified lower bound (s)"], bounds)
        if len(bounds) > 10:
            bound_table = f"<details><summary>Lower bound per task ({len(bounds)} tasks)</summary>\n\n{bound_table}\n\n</details>"
        lines += [bound_table, "", _HOW_TO_READ]
        return "\n".join(lines)

    # ------------------------------------------------------------------------ paper reproduction
    def paper_reproduction(self) -> str | None:
        results = self.results
        if PAPER_TASK not in results.tasks:
            return None
        labels = results.methods
        paper = [label for label in labels if results.method_name(label) in PAPER_TIMES]
        peers = [label for label in labels if label not in paper]
        bound = results.lower_bound(PAPER_TASK)
        lines = [
            f"## Paper reproduction (task `{PAPER_TASK}`)",
            "",
            ("The paper's Table 4 beside the judge's figures on the same task. " if paper else
             "The judge's figures on the paper's task (no method of the paper's Table 4 was run). ")
            + "*ours*: the judged duration, "
            "median and [min, max] over seeds, of the feasible runs (of all runs, marked \\*, when none is "
            "feasible); the ratios are max |x| / limit over the whole motion and the worst of those runs "
            "(≤ 1 holds the limit); the gap is the median duration's.",
            "",
        ]
        if paper:
            header = ["method", "paper (s)", "ours (s)", "feasible", "velocity", "acceleration", "jerk", "gap"]
            rows = [[self._display(label), md.seconds(PAPER_TIMES[results.method_name(label)])]
                    + self._judged_cells(label, bound) for label in paper]
            lines += [md.table(header, rows), ""]
            lines += self._why_not_feasible(paper) + self._descriptions(paper)
        if peers:
            lines += ["### Peers", "",
                      "The methods a robotics engineer would pick instead, on the same task and judge.", ""]
            header = ["method", "ours (s)", "feasible", "velocity", "acceleration", "jerk", "gap"]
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
        ratios = [_worst(chosen, name) for name in ("velocity", "acceleration", "jerk")]
        # no gap from infeasible durations: a starred duration is shown, its gap is not
        gap = statistics.median(durations) / bound - 1 if feasible and bound else None
        return [timing, f"{len(feasible)}/{len(runs)}", *(md.ratio(r) for r in ratios), md.percent(gap)]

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
        lines = [f"- {', '.join(f'**{label}**' for label in group)}: {METHOD_DESCRIPTIONS.get(name, 'no description.')}"
                 for name, group in by_name.items()]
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
        if definition is None or self.robot is None:
            return ["*Joint and flange figures not drawn: `metadata.json` (the task's limits and the robot) is missing.*"]
        curves = self._representatives(task)
        if not curves:
            return ["*Joint and flange figures not drawn: no trajectory file is stored for this task.*"]
        limits = {name: np.asarray(definition[name], dtype=float) for name in ("velocity", "acceleration", "jerk")}
        lines = ["### Figures", "",
                 "Each method's trajectory (for a stochastic method, its median-duration seed), one panel per "
                 "joint, in degrees; dashed lines are the task's limits; derivative panels show at most "
                 f"±{figures.LIMIT_VIEW:g} x the limit, so an excursion beyond that is clipped. The position "
                 "range (±175°) is off-scale and not drawn.", ""]
        stem = _file_safe(task)
        for quantity, title, unit, limit in figures.QUANTITIES:
            path = figures.joint_figure(quantity, curves, limits, self.colors,
                                        self.figures_dir / f"{stem}_{title}.png")
            what = f"joint {title} ({unit}) vs time" + (f", with the ±{limit} limits dashed" if limit else "")
            lines += [f"![{title}]({FIGURES_DIR}/{path.name})", "", f"*Figure: {what}, every method overlaid.*", ""]
        paths = {label: flange_positions(self.robot, curve["q"]) for label, curve in curves.items()}
        path = figures.flange_path_figure(paths, self.colors, self.figures_dir / f"{stem}_flange_path.png")
        lines += [f"![flange path]({FIGURES_DIR}/{path.name})", "",
                  "*Figure: the flange's path in 3-D (base frame, m), one line per method, from Drake's forward "
                  "kinematics (a MultibodyPlant of the robot's URDF). Methods on the straight joint line share "
                  "one curve (drawn wider for the earlier methods so that coinciding lines stay visible); the "
                  "others search the path.*", ""]
        return lines

    # ---------------------------------------------------------------------------- optimality
    def optimality(self) -> str:
        results = self.results
        lines = ["## Optimality", "",
                 "Gap to the certified bound of every feasible run, pooled over tasks and seeds. An infeasible "
                 "run has no gap (a motion that breaks a limit can beat the bound); its count is in the "
                 "*feasible* column.", ""]
        rows = []
        for label in results.methods:
            runs = results.runs(method=label)
            gaps = spread(row["gap"] for row in runs if row["status"] == "ok" and row.get("gap") is not None)
            cells = ["—"] * 4 if gaps is None else [md.percent(gaps.median), _iqr(gaps, md.percent),
                                                   md.percent(gaps.best), md.percent(gaps.worst)]
            rows.append([label, f"{sum(row['status'] == 'ok' for row in runs)}/{len(runs)}", *cells])
        lines += [md.table(["method", "feasible", "median gap", "IQR", "best", "worst"], rows), ""]
        lines += self._ga_vs_nlp()
        lines += self._convergence()
        return "\n".join(lines).rstrip()

    def _ga_vs_nlp(self) -> list[str]:
        results = self.results
        lines = []
        for ga in (label for label in results.methods if results.method_name(label) == "bspline-ga"):
            for init, title, meaning in _GA_VS_NLP:
                nlp = nlp_partner(results, ga, init)
                if nlp is None:
                    continue
                excess = per_seed_excess(results.runs(method=ga), results.runs(method=nlp))
                lines += [f"### GA vs NLP: `{ga}` against {title} (`{nlp}`)", "",
                          f"Per seed and task: duration({ga}) / duration({nlp}) − 1, both judge-feasible. {meaning}", ""]
                values = [value for _, value in excess]
                summary = spread(values)
                if summary is None:
                    lines += ["No pair of feasible runs to compare.", ""]
                    continue
                within = sum(v <= GA_CLOSE for v in values)
                lines += [md.table(["pairs", "median", "IQR", "best", "worst", f"within {md.percent(GA_CLOSE, 1, False)}"],
                                   [[str(summary.n), md.percent(summary.median),
                                     _iqr(summary, md.percent),
                                     md.percent(summary.best), md.percent(summary.worst), f"{within}/{summary.n}"]]), ""]
                if len(excess) <= 40:
                    lines += ["Per seed: " + ", ".join(f"{key} {md.percent(value)}" for key, value in excess) + ".", ""]
        return lines

    def _convergence(self) -> list[str]:
        results = self.results
        task = PAPER_TASK if PAPER_TASK in results.tasks else results.tasks[0]
        histories = {}
        for label in results.methods:
            series = [((row.get("stats") or {}).get("history") or {}).get("best_duration_s")
                      for row in results.runs(task, label)]
            series = [s for s in series if s]
            if series:
                length = max(len(s) for s in series)
                padded = np.full((len(series), length), np.nan)
                for i, s in enumerate(series):
                    padded[i, :len(s)] = [np.nan if v is None else v for v in s]
                histories[label] = padded
        if not histories:
            return []
        path = figures.convergence_figure(histories, results.lower_bound(task), self.colors,
                                          self.figures_dir / f"{_file_safe(task)}_convergence.png")
        return [f"### Convergence (task `{task}`)", "",
                f"![GA convergence]({FIGURES_DIR}/{path.name})", "",
                "*Figure: the best duration per generation, median line and 10–90 % band over seeds, with the "
                "certified bound dashed. These values are the GA's own bookkeeping (its penalised best "
                "individual), not the judge's; the judged result is in the tables above.*", ""]

    # ------------------------------------------------------------------------------ segments
    def segments(self) -> str | None:
        """Duration vs segment count for bspline-nlp configs that differ only in ``segments``."""
        results = self.results
        nlp = nlp_labels(results, "uniform")
        if len({option(results, label, "segments") for label in nlp}) < 2:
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
            colors = figures.method_colors(list(series))
            path = figures.segments_figure(series, bound, colors,
                                           self.figures_dir / f"{_file_safe(task)}_segments.png")
            lines += [f"### Task `{task}`", "", md.table(["method", "segments", "duration (s)", "feasible", "gap"], rows), "",
                      f"![duration vs segments]({FIGURES_DIR}/{path.name})", "",
                      "*Figure: the NLP's judged duration vs the number of B-spline segments, the certified bound "
                      "dashed (red crosses: judge-infeasible). It tests the paper's claim (its ref. 18) that 7 "
                      "segments suffice.*", ""]
        return "\n".join(lines).rstrip() if len(lines) > 2 else None

    # ------------------------------------------------------------------------- planning time
    def planning_time(self) -> str:
        rows = []
        for label in self.results.methods:
            runs = self.results.runs(method=label)
            times = spread(row["planning_time_s"] for row in runs if row["planning_time_s"] is not None)
            evaluations = [row["stats"]["evaluations"] for row in runs
                           if isinstance((row.get("stats") or {}).get("evaluations"), (int, float))]
            rows.append([label, str(len(runs)),
                         md.elapsed(times.median) if times else "—",
                         _iqr(times, md.elapsed) if times else "—",
                         f"{statistics.median(evaluations):.0f}" if evaluations else "—"])
        return "\n".join(["## Planning time", "",
                          "Wall time of `plan` per run, measured by the harness, not the method's own claim "
                          "(it includes any one-time set-up the method does in that call); fitness evaluations where the method counts them. "
                          "`trajbench perf` measures planning time properly (warm-up, repeats, calibration).", "",
                          md.table(["method", "runs", "median", "IQR", "evaluations (median)"], rows)])

    # ---------------------------------------------------------------------------- aggregates
    def aggregates(self) -> str:
        results = self.results
        aggregates = [method_aggregate(label, results.runs(method=label)) for label in results.methods]
        rows = [[a.method, str(a.n), *(str(a.counts[s]) for s in STATUSES), md.percent(a.success, 1, signed=False),
                 md.percent(a.gap.median), _iqr(a.gap, md.percent), md.percent(a.gap.worst)]
                for a in aggregates]
        lines = ["## Aggregates", "",
                 f"Per method over all {len(results.tasks)} task(s) and seeds, in the OMPL / Planner Arena "
                 "spirit: failures are counted, not dropped. A run without a feasible motion counts as an "
                 "infinite gap (∞), so the median is ∞ when more than half the runs failed.", "",
                 md.table(["method", "n", *STATUSES, "success", "median gap", "IQR", "worst"], rows)]
        if len(results.tasks) > 1:
            gaps = {a.method: [g for g in map(gap_or_infinity, results.runs(method=a.method)) if math.isfinite(g)]
                    for a in aggregates}
            drawn = {label: values for label, values in gaps.items() if values}
            if drawn:
                failures = {a.method: a.n - a.counts["ok"] for a in aggregates}
                path = figures.gap_boxplot(drawn, failures, self.figures_dir / "gap_boxplot.png")
                lines += ["", f"![gap per method]({FIGURES_DIR}/{path.name})", "",
                          "*Figure: box plots of the gap to the certified bound (%) of the feasible runs per "
                          "method over every task and seed (whiskers: min and max); the tick label counts "
                          "the runs that gave no feasible motion"
                          + "".join(f"; {label} has no feasible run and is not drawn" for label in gaps if not gaps[label])
                          + ".*"]
        return "\n".join(lines)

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


def _iqr(summary, form) -> str:
    """The interquartile range of a Spread as "q25 – q75", each formatted by ``form``."""
    return f"{form(summary.q25)} – {form(summary.q75)}"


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


def _file_safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name)
