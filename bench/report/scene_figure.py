"""The 3-D figure of an obstacle scene: the obstacles, the robot at start and goal, flange paths.

Two views of the same scene (oblique and from above). Boxes are drawn as translucent faces,
spheres as translucent surfaces, the robot's capsules as thick segments (start dark, goal light),
and each method's flange path in its report style. Takes plain arrays; computes nothing it shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench.report.figures import legend_handles, plt, save
from bench.report.styles import Style
from robots.geometry import Box, Sphere

#: (elevation, azimuth) of the two views, deg
VIEWS = ((22.0, -58.0), (89.0, -90.0))
#: colours of the robot at the start and at the goal, and of the obstacles
START_COLOR, GOAL_COLOR, OBSTACLE_COLOR = "0.25", "0.65", "#c49c94"
#: the unit cube's faces, as corner indices (corner k has coordinates from the bits of k)
_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def scene_figure(obstacles, postures: dict[str, tuple], paths: dict[str, np.ndarray], styles: dict[str, Style],
                 path: Path, title: str = "") -> Path:
    """Write the scene figure.

    Parameters
    ----------
    obstacles : tuple of robots.geometry Box / Sphere (base frame)
    postures : "start" / "goal" -> (a, b, radius): capsule ends (C, 3) m and radii (C,) m
    paths : method label -> (M, 3) flange positions, m
    styles : label -> Style, for every label of ``paths``
    path : the PNG
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    every = [np.concatenate([a, b]) for a, b, _ in postures.values()] + list(paths.values())
    every += [_corners(item) for item in obstacles if isinstance(item, Box)]
    every += [item.center + item.radius * np.array([[-1, -1, -1], [1, 1, 1]]) for item in obstacles
              if isinstance(item, Sphere)]
    points = np.concatenate(every)
    low, high = points.min(axis=0), points.max(axis=0)
    middle, half = (low + high) / 2, (high - low).max() / 2 * 1.02
    figure = plt.figure(figsize=(11.0, 5.6))
    for index, (elevation, azimuth) in enumerate(VIEWS):
        ax = figure.add_subplot(1, 2, index + 1, projection="3d")
        for item in obstacles:
            if isinstance(item, Box):
                corners = _corners(item)
                ax.add_collection3d(Poly3DCollection([corners[list(face)] for face in _FACES], facecolor=OBSTACLE_COLOR,
                                                     edgecolor="0.45", linewidth=0.4, alpha=0.22))
            else:
                u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
                ax.plot_surface(*(item.center[:, None, None] + item.radius * np.array(
                    [np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])), color=OBSTACLE_COLOR, alpha=0.3,
                    linewidth=0)
        for name, color in (("start", START_COLOR), ("goal", GOAL_COLOR)):
            if name in postures:
                a, b, radius = postures[name]
                for c in range(len(a)):
                    ax.plot(*np.stack([a[c], b[c]]).T, color=color, lw=max(1.5, 90 * radius[c]),
                            solid_capstyle="round", alpha=0.55)
        for (label, xyz), width in zip(paths.items(), np.linspace(3.0, 1.4, max(len(paths), 1))):
            ax.plot(*xyz.T, color=styles[label].color, linestyle=styles[label].linestyle, lw=width)
        ax.set(xlim=(middle[0] - half, middle[0] + half), ylim=(middle[1] - half, middle[1] + half),
               zlim=(middle[2] - half, middle[2] + half))
        ax.set_box_aspect((1, 1, 1), zoom=1.05 if index == 0 else 1.25)
        ax.view_init(elev=elevation, azim=azimuth)
        if index == 1:
            ax.set_proj_type("ortho")  # a plan view without perspective
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.set_zlabel("z (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        if index == 1:
            ax.set_zticks([])
            ax.set_zlabel("")
    handles = legend_handles(styles, list(paths))
    handles += [plt.Line2D([], [], color=color, lw=5, alpha=0.55, label=f"robot at {name}")
                for name, color in (("start", START_COLOR), ("goal", GOAL_COLOR)) if name in postures]
    figure.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=9, frameon=False)
    if title:
        figure.suptitle(title, fontsize=11, y=0.97)
    figure.subplots_adjust(left=0.0, right=0.98, bottom=0.1 + 0.04 * ((len(handles) - 1) // 4), top=0.97,
                           wspace=0.02)
    return save(figure, path)


def _corners(box: Box) -> np.ndarray:
    """(8, 3) the box's corners in the base frame, corner k from the bits of k."""
    signs = np.array([[(k >> 2) & 1, (k >> 1) & 1, k & 1] for k in range(8)]) * 2.0 - 1.0
    return (signs * box.half) @ box.pose[:3, :3].T + box.pose[:3, 3]
