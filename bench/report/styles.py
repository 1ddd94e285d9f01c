"""How figures tell methods apart: one fixed style per method label, and the groups that share an axes.

A label's style depends on nothing but the label and its method name, so a method looks the same
in every figure of every report. The colour is the method's (:data:`FAMILY_COLORS`); a variant
(a label other than the method name) keeps its method's colour and gets a line style and marker,
from :data:`VARIANTS` or else a stable hash of the label; "<name>-<N>seg" segment-count variants
are a series, coloured along viridis by N. A new method gets one line in :data:`FAMILY_COLORS` (until then
a hashed colour from :data:`SPARE_COLORS`).
"""

from __future__ import annotations

import math
import re
import zlib
from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import to_hex

#: most methods drawn on one axes
MAX_PER_AXES = 6

#: the colour of every registered method, by method name
FAMILY_COLORS = {
    "paper-table3": "#8c564b",
    "bspline-ga": "#ff7f0e",
    "bspline-ga-paper": "#d62728",
    "bspline-uniform": "#9467bd",
    "bspline-random": "#e377c2",
    "poly3": "#bcbd22",
    "poly5": "#7f7f7f",
    "bspline-nlp": "#1f77b4",
    "toppra": "#17becf",
    "ruckig": "#2ca02c",
    "drake-kto": "#7b4173",
    "bspline-cmaes": "#393b79",
    "bspline-de": "#e7ba52",
    "ompl-nlp": "#bd9e39",
    "ompl-toppra": "#ce6dbd",
}

#: colours for method names not (yet) in FAMILY_COLORS, picked by a hash of the name
SPARE_COLORS = ("#637939", "#843c39", "#3182bd", "#31a354", "#636363", "#ad494a", "#8c6d31", "#9edae5")

#: (dashes, marker) of the bundled suites' variant labels; dashes are on/off lengths in points
VARIANTS = {
    "bspline-ga-literal": ((5.0, 2.0), "s"),
    "bspline-ga-per-joint": ((1.2, 1.6), "^"),
    "bspline-nlp-from-ga": ((5.0, 2.0), "s"),
    "bspline-nlp-per-joint": ((1.2, 1.6), "^"),
    "bspline-nlp-multistart": ((6.0, 1.5, 1.2, 1.5), "D"),
    "bspline-cmaes-wide": ((5.0, 2.0), "s"),
    "bspline-de-wide": ((5.0, 2.0), "s"),
    "bspline-nlp-from-ompl": ((6.0, 1.5, 1.2, 1.5), "D"),
    "drake-kto-from-ompl": ((6.0, 1.5, 1.2, 1.5), "D"),
}

#: dashes and markers a variant label not in VARIANTS is hashed onto
_SPARE_DASHES = ((5.0, 2.0), (1.2, 1.6), (6.0, 1.5, 1.2, 1.5), (9.0, 3.0), (3.0, 1.5, 1.2, 1.5, 1.2, 1.5))
_SPARE_MARKERS = ("s", "^", "D", "v", "P", "X")

#: "<name>-<N>seg": a series over the segment count N, coloured by N (the ends of the scale)
_SEGMENTS = re.compile(r"-(\d+)seg$")
_FEWEST_SEGMENTS, _MOST_SEGMENTS = 3, 40


@dataclass(frozen=True)
class Style:
    """How one method label is drawn.

    Attributes
    ----------
    color : hex colour
    dashes : on/off dash lengths in points; () for a solid line
    marker : matplotlib marker of its points
    """

    color: str
    dashes: tuple = ()
    marker: str = "o"

    @property
    def linestyle(self):
        """The matplotlib linestyle."""
        return "-" if not self.dashes else (0, self.dashes)


def style(label: str, name: str | None = None) -> Style:
    """The style of the method config ``label`` of method ``name`` (default: the label)."""
    name = name or label
    color = FAMILY_COLORS.get(name) or SPARE_COLORS[_hash(name) % len(SPARE_COLORS)]
    if label == name:
        return Style(color)
    if label in VARIANTS:
        dashes, marker = VARIANTS[label]
        return Style(color, dashes, marker)
    segments = _SEGMENTS.search(label)
    if segments and label[:segments.start()] == name:
        return Style(_series_color(int(segments.group(1))), (), "o")
    code = _hash(label)
    return Style(color, _SPARE_DASHES[code % len(_SPARE_DASHES)], _SPARE_MARKERS[code // 7 % len(_SPARE_MARKERS)])


def groups(labels: list[str], first: list[str]) -> list[list[str]]:
    """Methods that share an axes: ``first`` (those of ``labels`` in it), then the rest, each cut
    into as few balanced chunks of at most :data:`MAX_PER_AXES` as possible, in ``labels`` order."""
    head = [label for label in labels if label in first]
    tail = [label for label in labels if label not in first]
    return [chunk for part in (head, tail) for chunk in _chunks(part)]


def _chunks(labels: list[str]) -> list[list[str]]:
    count = math.ceil(len(labels) / MAX_PER_AXES)
    return [list(part) for part in np.array_split(np.array(labels, dtype=object), count)] if labels else []


def _series_color(segments: int) -> str:
    """The colour of an N-segment variant: viridis by log N from 3 (dark) to 40 (light green)."""
    position = math.log(max(segments, 1) / _FEWEST_SEGMENTS) / math.log(_MOST_SEGMENTS / _FEWEST_SEGMENTS)
    return to_hex(colormaps["viridis"](0.9 * min(max(position, 0.0), 1.0)))


def _hash(text: str) -> int:
    return zlib.crc32(text.encode("utf-8"))
