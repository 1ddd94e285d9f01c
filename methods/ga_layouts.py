"""The genome layouts of bspline-ga's family: how decoded genes (pop, genes) become the time
control points T (pop, 10) s and the ratio control points R (pop, 10, columns) of the 7-segment
cubic B-spline (a ratio r places a control point at ``q_start + r (q_goal - q_start)``, per joint).

- :class:`ClampedLayout` (rest to rest): R = (0, 0, 0, 4 interior ratios, 1, 1, 1), the interior
  ratios from :class:`ThirdDifferenceShape` (searched as third differences, ``bspline-ga``) or
  :class:`FixedShape` (``bspline-uniform``, ``bspline-random``), then 9 time increments;
- :class:`PathPointLayout` (``bspline-ga-paper``): the paper's literal 6 path-point ratios and 7
  segment times, interpolated by eq. (9) (:func:`interpolate_path_points`); not rest-to-rest.

Every layout has ``low``, ``high`` (its decoding box, (genes,)), ``columns`` (1, or dof with a
path per joint), ``control_points(values)`` and ``describe(values)``. Why these genes and how eq.
(9) is read: ``docs/methods.md#genome-layouts``.
"""

from __future__ import annotations

import functools

import numpy as np

from methods import bspline

SEGMENTS = 7
CONTROL_POINTS = SEGMENTS + 3
INTERIOR = CONTROL_POINTS - 6
#: segments whose third differences are shape genes; the others follow from the clamped ends
SHAPE_SEGMENTS = (1, 2, 4, 5)


@functools.lru_cache(maxsize=None)
def third_difference_map() -> tuple[np.ndarray, np.ndarray]:
    """Interior ratios from shape genes: ``interior = offset + genes @ matrix.T``.

    The ratio control points (0, 0, 0, r_3 .. r_6, 1, 1, 1) have third differences
    f_i = R[i+3] - 3 R[i+2] + 3 R[i+1] - R[i], i = 0..6. The genes are f_i for
    :data:`SHAPE_SEGMENTS`; the other three solve the end conditions R[7] = R[8] = R[9] = 1.

    Returns
    -------
    offset : (4,) ;  matrix : (4, 4)
    """
    # R from f with R[0..2] = 0: R[i+3] = f_i + 3 R[i+2] - 3 R[i+1] + R[i]  (linear in f)
    response = np.zeros((CONTROL_POINTS, SEGMENTS))
    for i in range(SEGMENTS):
        response[i + 3] = 3 * response[i + 2] - 3 * response[i + 1] + response[i]
        response[i + 3, i] += 1.0
    free = list(SHAPE_SEGMENTS)
    fixed = [i for i in range(SEGMENTS) if i not in free]
    ends = response[-3:]  # rows R[7], R[8], R[9], each must be 1
    solve = np.linalg.solve(ends[:, fixed], np.column_stack([np.ones(3), -ends[:, free]]))
    to_f = np.zeros((SEGMENTS, 1 + len(free)))  # f = to_f @ [1, genes]
    to_f[fixed] = solve
    to_f[free, 1:] = np.eye(len(free))
    interior = response[3:3 + INTERIOR] @ to_f
    return interior[:, 0], interior[:, 1:]


class ThirdDifferenceShape:
    """Searched interior ratios, encoded by their third differences (docs/methods.md).

    Parameters
    ----------
    columns : 1 (one shape for every joint) or dof
    half_width : decoding range [-half_width, half_width] of every shape gene
    deviation : None (each column's genes independent), or with several columns a shared
        shape (genes on [-half_width, half_width]) plus each column's deviation from it (genes on
        [-deviation, deviation]): 4 + 4 columns genes
    """

    def __init__(self, columns: int, half_width: float, deviation: float | None = None):
        self.columns = columns
        self.shared = deviation is not None and columns > 1
        count = len(SHAPE_SEGMENTS)
        widths = ([half_width] * count + [deviation] * count * columns if self.shared
                  else [half_width] * count * columns)
        self.genes = len(widths)
        self.high = np.array(widths, dtype=float)
        self.low = -self.high

    def ratios(self, genes: np.ndarray) -> np.ndarray:
        """(pop, genes) -> (pop, 4, columns) interior ratios."""
        offset, matrix = third_difference_map()
        if self.shared:
            count = len(SHAPE_SEGMENTS)
            per_column = genes[:, None, :count] + genes[:, count:].reshape(len(genes), self.columns, count)
        else:
            per_column = genes.reshape(len(genes), self.columns, -1)  # (pop, columns, 4)
        interior = per_column.reshape(-1, len(offset)) @ matrix.T + offset  # one matrix product for all columns
        return np.swapaxes(interior.reshape(per_column.shape), 1, 2)


class FixedShape:
    """Interior ratios that are not searched.

    Parameters
    ----------
    ratios : (4, columns)
    """

    genes = 0
    low = high = np.zeros(0)

    def __init__(self, ratios):
        self.fixed = np.asarray(ratios, dtype=float)
        self.columns = self.fixed.shape[1]

    def ratios(self, genes: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.fixed, (len(genes), *self.fixed.shape))


class ClampedLayout:
    """Rest-to-rest genome: shape genes (or none) + 9 time increments.

    Parameters
    ----------
    shape : ThirdDifferenceShape or FixedShape
    time_range : (low, high) s, decoding range of a time increment
    """

    def __init__(self, shape, time_range):
        self.shape = shape
        self.columns = shape.columns
        times = CONTROL_POINTS - 1
        self.low = np.concatenate([shape.low, np.full(times, time_range[0])])
        self.high = np.concatenate([shape.high, np.full(times, time_range[1])])

    def control_points(self, values: np.ndarray):
        """Decoded genes (pop, genes) -> T (pop, 10) s and ratio control points R (pop, 10, columns):
        R = (0, 0, 0, interior ratios, 1, 1, 1), :func:`methods.bspline.clamped_control_points`
        from 0 to 1 written out."""
        R = np.zeros((len(values), CONTROL_POINTS, self.columns))
        R[:, 3:3 + INTERIOR] = self.shape.ratios(values[:, :self.shape.genes])
        R[:, 3 + INTERIOR:] = 1.0
        return bspline.time_control_points(values[:, self.shape.genes:]), R

    def describe(self, values: np.ndarray) -> dict:
        """The decoded genome of one individual, JSON-ready (times before any time scaling)."""
        return {"interior_ratios": self.shape.ratios(values[None, :self.shape.genes])[0].tolist(),
                "time_increments_s": values[self.shape.genes:].tolist()}


class PathPointLayout:
    """The paper's literal genome: 6 path-point ratios + 7 segment times, eq. (9).

    Path points V_1 .. V_8 (ratios 0, r_2 .. r_7, 1) at times t_1 = 0, t_{k+1} = t_k + h_k are
    interpolated by 10 control points P solving eq. (9). Eq. (9) is printed as
    ``P = 6 M [0, V_1 .. V_8, 0]``; its interior rows (1, 4, 1) are the interpolation conditions
    (P_k + 4 P_{k+1} + P_{k+2}) / 6 = V_k, so the equation that makes sense is
    ``M P = 6 [0, V, 0]`` (the printed form omits the inverse). The boundary rows are read as
    printed: ``6 P_1 - 6 P_2 = 0`` and ``-6 P_9 + 6 P_10 = 0``, i.e. P_1 = P_2, P_9 = P_10.
    The same system gives the time control points from the path times. Since the same rows
    apply to T and Q, the curve (t(u), q(u)) starts and ends along a straight line (dq/du and
    dt/du, d2q/du2 and d2t/du2 are proportional there): the acceleration (eq. 13) is zero at
    both ends, but the velocity is not, dq/dt(0) = (P_3 - P_1) / (T_3 - T_1) for Q and T: the
    motion jumps from rest. The other reading an engineer might want, zero dq/du (P_1 = P_3),
    is impossible for the time coordinate (it makes dt/du = 0 at u = 0, so eqs. 12-14 are
    singular). One boundary row per end cannot give zero velocity and zero acceleration (that
    needs P_1 = P_2 = P_3 = V_1, which pins the first path segment too), so this layout is not
    rest-to-rest: the judge rejects its boundary, and that is the finding.

    Parameters
    ----------
    ratio_range : (low, high) decoding range of a path-point ratio
    time_range : (low, high) s, decoding range of a segment time
    """

    columns = 1

    def __init__(self, ratio_range, time_range):
        self.low = np.concatenate([np.full(SEGMENTS - 1, ratio_range[0]), np.full(SEGMENTS, time_range[0])])
        self.high = np.concatenate([np.full(SEGMENTS - 1, ratio_range[1]), np.full(SEGMENTS, time_range[1])])

    def control_points(self, values: np.ndarray):
        """Decoded genes (pop, 13) -> T (pop, 10) s and ratio control points R (pop, 10, 1)."""
        ratios, times = self.path_points(values)
        return interpolate_path_points(times), interpolate_path_points(ratios)[:, :, None]

    @staticmethod
    def path_points(values: np.ndarray):
        """(pop, 8) path-point ratios and (pop, 8) path times, s."""
        count = len(values)
        ratios = np.concatenate([np.zeros((count, 1)), values[:, :SEGMENTS - 1], np.ones((count, 1))], axis=1)
        times = np.concatenate([np.zeros((count, 1)), np.cumsum(values[:, SEGMENTS - 1:], axis=1)], axis=1)
        return ratios, times

    def describe(self, values: np.ndarray) -> dict:
        ratios, times = self.path_points(values[None])
        return {"path_ratios": ratios[0].tolist(), "path_times_s": times[0].tolist()}


def interpolation_matrix() -> np.ndarray:
    """(10, 10) the matrix M of eq. (9): boundary rows (6, -6) and (-6, 6), interior (1, 4, 1)."""
    matrix = np.zeros((CONTROL_POINTS, CONTROL_POINTS))
    matrix[0, :2] = 6.0, -6.0
    matrix[-1, -2:] = -6.0, 6.0
    for row in range(1, CONTROL_POINTS - 1):
        matrix[row, row - 1:row + 2] = 1.0, 4.0, 1.0
    return matrix


def interpolate_path_points(V) -> np.ndarray:
    """Control points through 8 path points by eq. (9) (reading: :class:`PathPointLayout`).

    Parameters
    ----------
    V : (..., 8) path points of one coordinate (times in s, ratios, or angles in rad) along
        the last axis

    Returns
    -------
    (..., 10) control points, same unit
    """
    right = 6 * np.linalg.inv(interpolation_matrix())[:, 1:-1]  # (10, 8)
    return np.asarray(V, dtype=float) @ right.T
