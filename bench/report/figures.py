"""The report's figures (matplotlib, Agg backend, PNG). Angles are shown in degrees.

Every function takes plain arrays already chosen by the report (SI units, rad) and writes one
PNG; none of them computes a figure of merit.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

#: (array name in the npz, title, display unit, name of the limit that bounds it or None)
QUANTITIES = (
    ("q", "position", "deg", None),
    ("qd", "velocity", "deg/s", "velocity"),
    ("qdd", "acceleration", "deg/s²", "acceleration"),
    ("qddd", "jerk", "deg/s³", "jerk"),
)

#: derivative panels show at most +-this many times the joint's limit; larger values are clipped
LIMIT_VIEW = 1.6

_DPI = 100


def method_colors(labels: list[str]) -> dict[str, tuple]:
    """One colour per method label, stable for a given label order: the ten strong colours of
    tab20 first, then their light partners (tab20 pairs them, and neighbours would look alike)."""
    palette = plt.get_cmap("tab20")
    return {label: palette((2 * i) % 20 + (i // 10) % 2) for i, label in enumerate(labels)}


def _save(figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=_DPI, metadata={"Software": None})
    plt.close(figure)
    return path


def joint_figure(quantity: str, curves: dict[str, dict], limits: dict[str, np.ndarray],
                 colors: dict[str, tuple], path: Path) -> Path:
    """One panel per joint: ``quantity`` vs time for every method, limits dashed.

    Parameters
    ----------
    quantity : one of the array names of :data:`QUANTITIES` ("q", "qd", "qdd", "qddd")
    curves : label -> {"t": (M,) s, quantity: (M, dof) rad-based}
    limits : limit name -> (dof,) rad-based ("velocity", "acceleration", "jerk")
    colors : label -> colour
    path : the PNG to write
    """
    _, title, unit, limit_name = next(spec for spec in QUANTITIES if spec[0] == quantity)
    dof = next(iter(curves.values()))[quantity].shape[1]
    columns = 3
    rows = math.ceil(dof / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(13, 3.2 * rows), sharex=True, squeeze=False)
    for joint, ax in enumerate(axes.flat):
        if joint >= dof:
            ax.set_visible(False)
            continue
        for label, curve in curves.items():
            ax.plot(curve["t"], np.degrees(curve[quantity][:, joint]), color=colors[label], lw=1.2, label=label)
        if limit_name is not None:
            bound = np.degrees(limits[limit_name][joint])
            for sign in (-1, 1):
                ax.axhline(sign * bound, color="0.35", ls="--", lw=0.9)
            peak = max(float(np.max(np.abs(np.degrees(c[quantity][:, joint])))) for c in curves.values())
            view = min(LIMIT_VIEW * bound, max(1.1 * bound, 1.05 * peak))
            ax.set_ylim(-view, view)
        # a label inside the axes is much cheaper to lay out than an axes title
        ax.text(0.02, 0.96, f"joint {joint + 1}", transform=ax.transAxes, fontsize=10, va="top",
                bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.7, "pad": 1.5})
        ax.grid(alpha=0.3)
        if joint % columns == 0:
            ax.set_ylabel(f"{title} ({unit})")
        if joint >= dof - columns:
            ax.set_xlabel("t (s)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="upper center", ncol=min(len(labels), 6), fontsize=9, frameon=False)
    figure.subplots_adjust(left=0.06, right=0.99, bottom=0.08 if rows > 1 else 0.14, top=0.9 if rows > 1 else 0.82,
                           wspace=0.2, hspace=0.12)
    return _save(figure, path)


def convergence_figure(histories: dict[str, np.ndarray], bound: float | None,
                       colors: dict[str, tuple], path: Path) -> Path:
    """Best duration per generation: median line and 10-90 % band over seeds, per method.

    Parameters
    ----------
    histories : label -> (seeds, generations) s; NaN where a generation had no value
    bound : the certified lower bound, s (drawn dashed), or None
    """
    figure, ax = plt.subplots(figsize=(8, 4.5))
    for label, history in histories.items():
        generation = np.arange(history.shape[1])
        low, median, high = np.nanpercentile(history, [10, 50, 90], axis=0)
        ax.fill_between(generation, low, high, color=colors[label], alpha=0.2, lw=0)
        ax.plot(generation, median, color=colors[label], lw=1.6, label=f"{label} ({history.shape[0]} seeds)")
    return _finish_duration_plot(figure, ax, bound, "generation", "best duration (s)", path)


def flange_path_figure(paths: dict[str, np.ndarray], colors: dict[str, tuple], path: Path) -> Path:
    """The flange position in 3-D, one line per method, start and goal marked.

    Parameters
    ----------
    paths : label -> (M, 3) m, in the robot's base frame
    """
    figure = plt.figure(figsize=(8, 5.5))
    ax = figure.add_subplot(projection="3d")
    widths = np.linspace(3.2, 1.2, len(paths))  # earlier lines wider, so coinciding paths stay visible
    for (label, xyz), width in zip(paths.items(), widths):
        ax.plot(*xyz.T, color=colors[label], lw=width, label=label)
    first = next(iter(paths.values()))
    ax.scatter(*first[0], color="k", marker="o", s=25, label="start")
    ax.scatter(*first[-1], color="k", marker="x", s=35, label="goal")
    every = np.concatenate(list(paths.values()))
    ax.set_box_aspect(np.maximum(np.ptp(every, axis=0), 1e-3), zoom=1.15)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8, loc="upper left")
    figure.subplots_adjust(left=0.0, right=0.95, bottom=0.05, top=0.98)
    return _save(figure, path)


def gap_boxplot(gaps: dict[str, list[float]], failures: dict[str, int], path: Path) -> Path:
    """Box plot of the gap to the bound (in %) per method over the feasible runs.

    Parameters
    ----------
    gaps : label -> gaps of its ok runs (fractions)
    failures : label -> number of runs without a feasible motion (shown in the tick label)
    """
    labels = list(gaps)
    figure, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(labels)), 4.5))
    data = [100 * np.asarray(gaps[label], dtype=float) for label in labels]
    ax.boxplot(data, whis=(0, 100))
    ax.set_xticks(range(1, len(labels) + 1),
                  [f"{label}\n({failures[label]} not ok)" if failures[label] else label for label in labels],
                  rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("gap to the certified bound (%)")
    ax.grid(alpha=0.3, axis="y")
    figure.subplots_adjust(left=0.12, right=0.98, bottom=0.3, top=0.97)
    return _save(figure, path)


def segments_figure(series: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], bound: float | None,
                    colors: dict[str, tuple], path: Path) -> Path:
    """Duration vs number of segments, the bound as a line; infeasible runs as crosses.

    Parameters
    ----------
    series : name -> (segments (k,), duration (k,) s, feasible (k,) bool), sorted by segments
    """
    figure, ax = plt.subplots(figsize=(7, 4.5))
    for name, (segments, duration, feasible) in series.items():
        ax.plot(segments, duration, color=colors[name], lw=1.2, marker="o", label=name)
        if not feasible.all():
            ax.scatter(segments[~feasible], duration[~feasible], color="red", marker="x", s=60, zorder=3,
                       label=f"{name}: judge-infeasible")
    return _finish_duration_plot(figure, ax, bound, "segments", "duration (s)", path)


def _finish_duration_plot(figure, ax, bound: float | None, xlabel: str, ylabel: str, path: Path) -> Path:
    """The bound as a dashed line, labels, grid and legend of a duration plot; then save it."""
    if bound is not None:
        ax.axhline(bound, color="k", ls="--", lw=1.0, label=f"certified bound {bound:.4f} s")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    figure.subplots_adjust(left=0.11, right=0.98, bottom=0.12, top=0.97)
    return _save(figure, path)
