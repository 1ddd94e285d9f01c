"""The report's motion figures (matplotlib, Agg backend, PNG) and what every figure shares.

Every function takes plain arrays already chosen by the report (SI units, rad) and the
:class:`~bench.report.styles.Style` of each method, and writes one PNG; none of them computes a
figure of merit. Any number of joints: one column per joint.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from bench.report.styles import Style  # noqa: E402

#: rows of the profile figure: (array name in the npz, row label, limit name or None)
QUANTITIES = (
    ("q", "position (deg)", None),
    ("qd", "velocity / limit", "velocity"),
    ("qdd", "acceleration / limit", "acceleration"),
    ("qddd", "jerk / limit", "jerk"),
)

#: derivative rows show at most +-this many times the limit; larger values are clipped
LIMIT_VIEW = 1.6

DPI = 100
LINE_WIDTH = 1.3


def save(figure, path: Path) -> Path:
    """Write ``figure`` as PNG (no timestamp, so the same data give the same bytes) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(figure)
    return path


def legend_handles(styles: dict[str, Style], labels: list[str], texts: dict[str, str] | None = None,
                   markers: bool = False) -> list[Line2D]:
    """Legend entries for ``labels`` (text: ``texts[label]``, else the label), as lines or markers."""
    texts = texts or {}
    return [Line2D([], [], color=styles[label].color, linestyle="none" if markers else styles[label].linestyle,
                   marker=styles[label].marker if markers else None, lw=LINE_WIDTH + 0.4,
                   label=texts.get(label, label)) for label in labels]


#: the row of the torque figure (the report puts the judge's torques under "tau", N m)
TORQUE = (("tau", "torque / limit", "torque"),)


def profile_figure(curves: dict[str, dict], limits: dict[str, np.ndarray], styles: dict[str, Style],
                   path: Path, rows=QUANTITIES, height: float = 8.0) -> Path:
    """Position, velocity, acceleration and jerk of up to six methods: one column per joint.

    The derivative rows are divided by the joint's limit (±1 dashed), so every row shares one
    scale and a value beyond 1 breaks the limit.

    Parameters
    ----------
    curves : label -> {"t": (M,) s, "q", "qd", "qdd", "qddd": (M, dof) rad-based}
    limits : "velocity", "acceleration", "jerk" -> (dof,) rad-based
    styles : label -> Style
    path : the PNG to write
    rows : the rows to draw, as in :data:`QUANTITIES` (:data:`TORQUE`: the torque figure, with
        ``curves[label]["tau"]`` in N m and ``limits["torque"]``)
    height : of the figure, in
    """
    dof = next(iter(curves.values()))[rows[0][0]].shape[1]
    figure, axes = plt.subplots(len(rows), dof, figsize=(1.0 + 2.1 * dof, height), sharex=True,
                                squeeze=False)
    for row, (quantity, title, limit_name) in enumerate(rows):
        scale = np.ones(dof) if limit_name is None else np.asarray(limits[limit_name], dtype=float)
        values = {label: curve[quantity] / scale for label, curve in curves.items()}
        if limit_name is None:
            values = {label: np.degrees(value) for label, value in values.items()}
        else:
            peak = max(float(np.max(np.abs(value))) for value in values.values())
            view = min(LIMIT_VIEW, max(1.15, 1.05 * peak))
        for joint in range(dof):
            ax = axes[row, joint]
            for label, value in values.items():
                ax.plot(curves[label]["t"], value[:, joint], color=styles[label].color,
                        linestyle=styles[label].linestyle, lw=LINE_WIDTH)
            if limit_name is not None:
                for sign in (-1, 1):
                    ax.axhline(sign, color="0.35", ls="--", lw=0.8)
                ax.set_ylim(-view, view)
                if joint:
                    ax.tick_params(labelleft=False)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=8)
            if row == 0:
                ax.set_title(f"joint {joint + 1}", fontsize=10)
            if row == len(rows) - 1:
                ax.set_xlabel("t (s)", fontsize=9)
        axes[row, 0].set_ylabel(title, fontsize=9)
    labels = list(curves)
    width, height = figure.get_size_inches()
    columns = max(1, min(len(labels), int(width / 2.2)))  # a legend entry takes about 2.2 in
    figure.legend(handles=legend_handles(styles, labels), loc="upper center", ncol=columns, fontsize=9,
                  frameon=False)
    legend_rows = -(-len(labels) // columns)
    figure.subplots_adjust(left=0.6 / width + 0.02, right=0.99, bottom=0.56 / height, top=1 - (0.5 + 0.25 * legend_rows) / height,
                           wspace=0.3, hspace=0.12)
    return save(figure, path)


def flange_path_figure(groups: list[dict[str, np.ndarray]], styles: dict[str, Style], path: Path) -> Path:
    """The flange position in 3-D: one panel per group of methods, start and goal marked.

    Parameters
    ----------
    groups : per panel, label -> (M, 3) m in the robot's base frame
    """
    figure = plt.figure(figsize=(5.6 * len(groups), 4.4))
    every = np.concatenate([xyz for group in groups for xyz in group.values()])
    low, high = every.min(axis=0), every.max(axis=0)
    for index, group in enumerate(groups):
        ax = figure.add_subplot(1, len(groups), index + 1, projection="3d")
        # earlier lines wider, so coinciding paths stay visible
        for (label, xyz), width in zip(group.items(), np.linspace(3.2, 1.2, len(group))):
            ax.plot(*xyz.T, color=styles[label].color, linestyle=styles[label].linestyle, lw=width, label=label)
        first = next(iter(group.values()))
        ax.scatter(*first[0], color="k", marker="o", s=25, label="start")
        ax.scatter(*first[-1], color="k", marker="x", s=35, label="goal")
        ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]))
        extent = high - low  # a nearly flat path (the UR5's) keeps a readable height and its ticks apart
        box = np.maximum(extent, 0.2 * extent.max() + 1e-3)
        ax.set_box_aspect(box, zoom=1.12 if box[2] <= 0.5 * box[:2].max() else 0.95)  # a tall box zoomed less
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("z (m)", fontsize=8, labelpad=2)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0.02), ncol=2, frameon=False)
    figure.subplots_adjust(left=0.01, right=1 - 1.0 / figure.get_figwidth(), bottom=0.2, top=1.06, wspace=0.22)
    return save(figure, path)
