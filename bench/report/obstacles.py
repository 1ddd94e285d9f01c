"""The report's obstacles section, for results whose tasks have obstacles.

Per method: how many runs the judge found collision-free and their clearance; per scene: coupled
against decoupled (each coupled run against the decoupled run of the same seed, which it starts
from); per scene a 3-D figure of the obstacles, the robot at start and goal and the flange path of
each method's median run. Every number is the judge's (``min_clearance_m``, ``duration_s``).
"""

from __future__ import annotations

import statistics
from pathlib import Path

import numpy as np

from bench.report import markdown as md
from bench.report.aggregate import median_duration_run
from bench.report.confidence import median_interval
from bench.report.scene_figure import scene_figure
from bench.report.styles import MAX_PER_AXES
from bench.sweep.folder import FIGURES_DIR
from bench.sweep.scene import build_obstacles
from bench.sweep.trajectory_file import read_npz

#: the decoupled pipeline every coupled configuration (init "ompl") is compared with
DECOUPLED = "ompl-nlp"
#: the target: coupled at least this much faster than decoupled in the median over scenes
TARGET = 0.10
#: methods not drawn in the scene figures, with the method whose path is theirs
SAME_PATH = {"toppra": "ruckig", "poly5": "ruckig", "ompl-toppra": "ompl-nlp"}
#: flange points per path in a figure
PATH_POINTS = 300


def obstacles_section(results, robot_of, figures_dir: Path, styles: dict) -> str | None:
    """The markdown of the section, or None when no task has obstacles.

    Parameters
    ----------
    results : bench.sweep.results_file.ResultSet
    robot_of : task name -> its robots.Robot (or None)
    figures_dir : where the figures go
    styles : method label -> Style
    """
    scenes = [task for task in results.tasks if (results.task_definition(task) or {}).get("obstacles")]
    if not scenes:
        return None
    lines = ["## Obstacles", "",
             f"{len(scenes)} scene(s) with obstacles. The judge checks the robot's collision model (capsules) "
             "against every obstacle between its samples, not only at them (docs/judge.md), and reports the "
             "smallest signed distance over the motion, *min clearance* (negative: the deepest penetration). "
             "A run is feasible only if it is also collision-free.", ""]
    lines += _clearance_table(results, scenes)
    lines += _coupled_vs_decoupled(results, scenes)
    lines += _scene_figures(results, scenes, robot_of, figures_dir, styles)
    return "\n".join(lines).rstrip()


def _clearance_table(results, scenes: list[str]) -> list[str]:
    rows = []
    for label in results.methods:
        runs = [row for row in results.runs(method=label) if row["task"] in scenes]
        judged = [row for row in runs if row.get("min_clearance_m") is not None]
        clear = [row for row in judged if "collision" not in (row.get("violated") or [])]
        clearances = [row["min_clearance_m"] for row in judged]
        rows.append([label, str(len(runs)), f"{len(clear)}/{len(runs)}", f"{sum(r['feasible'] for r in runs)}/{len(runs)}",
                     _mm(statistics.median(clearances)) if clearances else "—",
                     _mm(min(clearances)) if clearances else "—"])
    return ["### Collisions and clearance per method", "",
            "*collision-free*: runs the judge found clear of every obstacle (failed runs have no trajectory); "
            "*feasible*: collision-free and within every limit; clearances over the judged runs, in mm.", "",
            md.table(["method", "runs", "collision-free", "feasible", "median min clearance", "worst min clearance"],
                     rows), ""]


def _coupled_vs_decoupled(results, scenes: list[str]) -> list[str]:
    decoupled = next((label for label in results.methods if results.method_name(label) == DECOUPLED), None)
    coupled = [label for label in results.methods if results.options(label).get("init") == "ompl"]
    if decoupled is None or not coupled:
        return []
    lines = ["### Coupled vs decoupled", "",
             f"Each coupled configuration starts from `{decoupled}`'s solution of the same seed (its OMPL path "
             "and time law) and searches path and time together; *ratio* = duration(coupled) / "
             f"duration({decoupled}) of the same scene and seed, both judge-feasible (below 1: the coupled "
             "motion is faster), its median over the seeds per scene. Durations are medians over the feasible "
             "seeds (s); *line clearance*: the judged min clearance of the straight joint line (ruckig), "
             "negative where it collides.", ""]
    header = ["scene", "bound (s)", "line clearance (mm)", decoupled] + [part for label in coupled
                                                                          for part in (label, "ratio")]
    table, lengths, pairs = [], [], {label: [] for label in coupled}
    for task in scenes:
        base = {row["seed"]: row for row in results.runs(task, decoupled) if row["feasible"]}
        line = [row.get("min_clearance_m") for row in results.runs(task, "ruckig")]
        cells = [task, md.seconds(results.lower_bound(task)), _mm(line[0]) if line and line[0] is not None else "—",
                 _median_duration(base.values())]
        length_cells = [task, _median_length(results, base.values()), _median_length(results, results.runs(task, "ruckig"))]
        for label in coupled:
            runs = {row["seed"]: row for row in results.runs(task, label) if row["feasible"]}
            ratios = [runs[seed]["duration_s"] / base[seed]["duration_s"] for seed in sorted(runs) if seed in base]
            pairs[label] += [(task, seed, runs[seed]["duration_s"] / base[seed]["duration_s"])
                             for seed in sorted(runs) if seed in base]
            cells += [_median_duration(runs.values()), f"{statistics.median(ratios):.3f}" if ratios else "—"]
            length_cells.append(_median_length(results, runs.values()))
        table.append(cells)
        lengths.append(length_cells)
    lines += [md.table(header, table), ""]
    summary = []
    for label in coupled:
        per_scene = [statistics.median(v for t, _, v in pairs[label] if t == task) for task in scenes
                     if any(t == task for t, _, _ in pairs[label])]
        if not per_scene:
            summary.append([label, "0", "—", "—", "—", "—"])
            continue
        median = statistics.median(per_scene)
        interval = median_interval([v for _, _, v in pairs[label]], [t for t, _, _ in pairs[label]],
                                   [s for _, s, _ in pairs[label]])
        summary.append([label, f"{len(per_scene)}/{len(scenes)}", f"{median:.3f}",
                        "—" if interval is None else f"{interval[0]:.3f} – {interval[1]:.3f}",
                        md.percent(1 - median, 1, signed=False),
                        "met" if 1 - median >= TARGET else "**not met**"])
    lines += [f"Over the scenes: the median of the per-scene ratios; *95 % CI*: of the median ratio over every "
              f"pair (scenes and seeds resampled); *faster*: 1 − that median; the target is at least "
              f"{md.percent(TARGET, 0, signed=False)} faster.", "",
              md.table(["coupled", "scenes", "median ratio", "95 % CI", "faster", f"target (≥ {TARGET:.0%})"], summary),
              ""]
    lines += ["Why: the joint-space length of each path (rad, sum over the motion of |dq|; median over the "
              "feasible seeds), beside the straight line's. The decoupled path is OMPL's, shortened by its "
              "simplifier, then fixed; the coupled ones start there and may straighten it.", "",
              md.table(["scene", decoupled, "straight line", *coupled], lengths), ""]
    return lines


def _scene_figures(results, scenes: list[str], robot_of, figures_dir: Path, styles: dict) -> list[str]:
    lines = ["### Scenes", "",
             "Per scene: the obstacles, the robot at its start (dark) and goal (light), and the flange path of each "
             "method's median-duration run (feasible runs first; ruckig's is the straight joint line, which "
             f"toppra and poly5 share, and ompl-toppra's path is ompl-nlp's), at most {MAX_PER_AXES} methods; "
             "oblique view and plan view from above, base frame, m.", ""]
    for task in scenes:
        robot = robot_of(task)
        definition = results.task_definition(task)
        if robot is None or robot.collision is None:
            lines += [f"*{task}: figure not drawn: the robot's collision model is not available.*", ""]
            continue
        paths = {}
        for label in results.methods:
            if results.method_name(label) in SAME_PATH or len(paths) == MAX_PER_AXES:
                continue
            stored = [row for row in results.runs(task, label) if results.trajectory_file(row)]
            row = median_duration_run([r for r in stored if r["feasible"]] or stored)
            if row is not None:
                q = np.asarray(read_npz(results.trajectory_file(row))["q"])
                q = q[np.unique(np.linspace(0, len(q) - 1, PATH_POINTS).astype(int))]
                paths[label] = robot.fk(q)[:, :3, 3]
        postures = {}
        for name, key in (("start", "q_start"), ("goal", "q_goal")):
            a, b = robot.collision.segments(robot.chain, np.asarray(definition[key])[None])
            postures[name] = (a[0], b[0], robot.collision.radius)
        path = scene_figure(build_obstacles(definition["obstacles"]), postures, paths, styles,
                            figures_dir / f"scene_{task}.png", title=task)
        lines += [f"![scene {task}]({FIGURES_DIR}/{path.name})", "", f"*Figure: scene `{task}`.*", ""]
    return lines


def _median_length(results, rows) -> str:
    """The median joint-space length of the rows' stored trajectories, rad; "—" without any."""
    lengths = []
    for row in rows:
        path = results.trajectory_file(row)
        if path is not None:
            q = np.asarray(read_npz(path)["q"])
            lengths.append(float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum()))
    return f"{statistics.median(lengths):.2f}" if lengths else "—"


def _median_duration(rows) -> str:
    durations = [row["duration_s"] for row in rows]
    return md.seconds(statistics.median(durations)) if durations else "—"


def _mm(value: float) -> str:
    return f"{1000 * value:.1f}"

