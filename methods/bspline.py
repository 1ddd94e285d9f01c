"""The paper's parametric cubic uniform B-spline (sec. 4, eqs. 6-14), shared by every B-spline method.

Time and joint angles are both uniform cubic B-splines of one parameter u: with n control
points ``T`` (n,) s and ``Q`` (n, dof) rad there are n - 3 segments; segment i uses control
points i..i+3 and the local parameter u in [0, 1]:

    t_i(u) = [u^3 u^2 u 1] @ BASIS @ T[i:i+4],   q_i(u) = [u^3 u^2 u 1] @ BASIS @ Q[i:i+4]

and the motion in time follows from eqs. (12)-(14) (:func:`parametric_derivatives`).

Backends. The core functions (:func:`segment_coefficient_list`, :func:`power_derivatives`,
:func:`parametric_derivatives`, :func:`clamped_control_points`, :func:`time_control_points`)
use only ``@ + - * /`` and indexing, so they accept CasADi SX/MX matrices as well as NumPy
arrays. The rest (:func:`segment_coefficients`, :func:`knot_times`, :func:`is_time_monotone`,
:func:`population_extrema`, :class:`ParametricBSplineTrajectory`) is NumPy only.
"""

from __future__ import annotations

import functools

import numpy as np

#: (4, 4) the uniform cubic B-spline matrix M of eq. (10) in the power basis; rows are the
#: coefficients of u^3, u^2, u, 1 and columns the weights of control points i..i+3.
BASIS = np.array([[-1.0, 3.0, -3.0, 1.0],
                  [3.0, -6.0, 3.0, 0.0],
                  [-3.0, 0.0, 3.0, 0.0],
                  [1.0, 4.0, 1.0, 0.0]]) / 6.0

#: (3, 3) the u-derivative rows of :data:`BASIS` (u^3, u^2, u) acting on the increments
#: T[i+1] - T[i], T[i+2] - T[i+1], T[i+3] - T[i+2] instead of on T[i:i+4] (each row sums to
#: zero, so its weights are the suffix sums of the row): the derivatives of t on segment i then
#: depend on 3 increments only, not on every earlier one through the cumulative sum
INCREMENT_BASIS = np.array([[row[k:].sum() for k in (1, 2, 3)] for row in BASIS[:3]])


# ----------------------------------------------------------------------------------------------
# Backend-agnostic core (NumPy arrays or CasADi matrices)
# ----------------------------------------------------------------------------------------------

def segment_coefficient_list(P) -> list:
    """Power-basis coefficients of every segment, one (4, k) matrix per segment.

    Parameters
    ----------
    P : (n, k) NumPy array or CasADi matrix of control points (for the time control points
        pass a column, (n, 1))

    Returns
    -------
    list of n - 3 matrices (4, k), rows the coefficients of u^3, u^2, u, 1; same backend as P
    """
    return [BASIS @ P[i:i + 4, :] for i in range(P.shape[0] - 3)]


def power_derivatives(C, u):
    """Value and first three u-derivatives of a cubic in power form.

    Parameters
    ----------
    C : (4, k) coefficients, rows u^3, u^2, u, 1 (NumPy or CasADi)
    u : scalar, a CasADi scalar, or a NumPy column (m, 1) in [0, 1]

    Returns
    -------
    p, p', p'', p''' : each broadcast of u against a (1, k) row, e.g. (m, k)
    """
    return _cubic_derivatives(C[0, :], C[1, :], C[2, :], C[3, :], u)


def _cubic_derivatives(c3, c2, c1, c0, u):
    """Value and u-derivatives 1-3 of c3 u^3 + c2 u^2 + c1 u + c0 (elementwise, any backend)."""
    return (((c3 * u + c2) * u + c1) * u + c0,
            (3 * c3 * u + 2 * c2) * u + c1,
            6 * c3 * u + 2 * c2,
            6 * c3 + 0 * u)


def parametric_derivatives(t1, t2, t3, q1, q2, q3):
    """Velocity, acceleration and jerk in time from the u-derivatives, eqs. (12)-(14).

    V = q'/t',  A = (q'' t' - q' t'')/t'^3,  J = (q''' t'^2 - q' t' t''' + 3 q' t''^2 - 3 q'' t' t'')/t'^5,
    evaluated here in the equivalent form A = (q'' - V t'')/t'^2, J = ((q''' - V t''')/t' - 3 A t'')/t'^2,
    which needs fewer operations. Elementwise only: broadcastable NumPy arrays or CasADi
    expressions.

    Parameters
    ----------
    t1, t2, t3 : dt/du, d2t/du2, d3t/du3, s (t1 > 0)
    q1, q2, q3 : dq/du, d2q/du2, d3q/du3, rad

    Returns
    -------
    V, A, J : rad/s, rad/s^2, rad/s^3
    """
    inverse = 1 / t1
    velocity = q1 * inverse
    inverse_sq = inverse * inverse
    acceleration = (q2 - velocity * t2) * inverse_sq
    jerk = ((q3 - velocity * t3) * inverse - 3 * acceleration * t2) * inverse_sq
    return velocity, acceleration, jerk


def clamped_control_points(q_start, q_goal, interior):
    """Rest-to-rest joint control points: three copies of each end around the free ones.

    Q[0] = Q[1] = Q[2] = q_start and Q[-3] = Q[-2] = Q[-1] = q_goal give dq/du = d2q/du2 = 0
    at both ends, hence zero velocity and acceleration there whenever dt/du > 0.

    Parameters
    ----------
    q_start, q_goal : (dof,) rad (NumPy)
    interior : (..., n - 6, dof) rad, NumPy (any leading batch axes) or a CasADi matrix

    Returns
    -------
    Q : (..., n, dof) rad, same backend as ``interior``
    """
    free = interior.shape[-2]
    start_rows, interior_rows, goal_rows = _clamp_matrices(free)
    ends = start_rows * np.asarray(q_start, float) + goal_rows * np.asarray(q_goal, float)
    return interior_rows @ interior + ends


def uniform_ratios(count: int) -> np.ndarray:
    """Evenly spaced ratios ``1/(count+1) .. count/(count+1)`` of the interior control points.

    Returns
    -------
    (count,), a control point at ratio r lies at q_start + r (q_goal - q_start)
    """
    return np.arange(1, count + 1) / (count + 1)


def time_control_points(increments):
    """Time control points T from positive increments, with t = 0 at the start.

    T[k+1] - T[k] = increments[k] and T[0] + 4 T[1] + T[2] = 0 (t(u = 0) of segment 0 is 0).
    Positive increments give a strictly increasing T, hence dt/du > 0 everywhere. The duration
    is then (T[-3] + 4 T[-2] + T[-1]) / 6 (see :func:`knot_times`).

    Parameters
    ----------
    increments : (n - 1,) or (pop, n - 1) s as NumPy, or a CasADi column (n - 1, 1)

    Returns
    -------
    T : (n,) or (pop, n) s, or a CasADi column (n, 1)
    """
    if hasattr(increments, "sparsity"):  # CasADi
        return _cumulation_matrix(increments.shape[0]) @ increments
    increments = np.asarray(increments, dtype=float)
    return increments @ _cumulation_matrix(increments.shape[-1]).T


@functools.lru_cache(maxsize=None)
def _clamp_matrices(free: int):
    n = free + 6
    start_rows = np.zeros((n, 1))
    start_rows[:3] = 1.0
    goal_rows = np.zeros((n, 1))
    goal_rows[-3:] = 1.0
    interior_rows = np.zeros((n, free))
    interior_rows[3:-3] = np.eye(free)
    return start_rows, interior_rows, goal_rows


@functools.lru_cache(maxsize=None)
def _cumulation_matrix(count: int) -> np.ndarray:
    """(count + 1, count) L with T = L @ increments: cumulative sums shifted so that t(0) = 0."""
    matrix = np.tril(np.ones((count + 1, count)), -1)
    matrix[:, 0] -= 5.0 / 6.0
    matrix[:, 1] -= 1.0 / 6.0
    return matrix


# ----------------------------------------------------------------------------------------------
# NumPy conveniences
# ----------------------------------------------------------------------------------------------

def segment_coefficients(P) -> np.ndarray:
    """Power-basis coefficients of every segment.

    Parameters
    ----------
    P : (n, ...) control points, e.g. T (n,) s or Q (n, dof) rad

    Returns
    -------
    (n - 3, 4, ...) : row r of segment i is the coefficient of u^(3 - r)
    """
    P = np.asarray(P, dtype=float)
    windows = np.stack([P[k:len(P) - 3 + k] for k in range(4)], axis=1)  # (n-3, 4, ...)
    return np.einsum("rk,sk...->sr...", BASIS, windows)


def knot_times(T) -> np.ndarray:
    """t at the segment joins, t_i(0) for every segment and t_{last}(1).

    Parameters
    ----------
    T : (..., n) s

    Returns
    -------
    (..., n - 2) s
    """
    T = np.asarray(T, dtype=float)
    return (T[..., :-2] + 4 * T[..., 1:-1] + T[..., 2:]) / 6


def is_time_monotone(T) -> np.ndarray:
    """Whether dt/du > 0 on every segment (an exact test on the quadratic t'(u), not sampled).

    Parameters
    ----------
    T : (..., n) s

    Returns
    -------
    (...) bool
    """
    T = np.asarray(T, dtype=float)
    if (T[..., 1:] > T[..., :-1]).all():  # sufficient: t'(u) is a positive combination of increments
        return np.ones(T.shape[:-1], dtype=bool)
    window = np.stack([T[..., k:T.shape[-1] - 3 + k] for k in range(4)], axis=-1)  # (..., S, 4)
    a, b, c = 3 * (window @ BASIS[0]), 2 * (window @ BASIS[1]), window @ BASIS[2]
    # t'(u) = a u^2 + b u + c on [0, 1]: minimum at an end or at the vertex of a convex parabola
    ends = np.minimum(c, a + b + c)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = -b / (2 * a)
        inside = (a > 0) & (vertex > 0) & (vertex < 1)
        at_vertex = np.where(inside, c - b * b / (4 * a), np.inf)
    return np.all(np.minimum(ends, at_vertex) > 0, axis=-1)


@functools.lru_cache(maxsize=None)
def _sampling_matrices(n: int, samples_per_segment: int):
    """(3, S*m, n): rows map control points to d/du, d2/du2, d3/du3 at the samples, m per
    segment, u = 0 .. 1 inclusive, segment-major."""
    segments = n - 3
    u = np.linspace(0.0, 1.0, samples_per_segment)
    powers = np.stack([np.stack([3 * u**2, 2 * u, np.ones_like(u), 0 * u], axis=1),
                       np.stack([6 * u, 2 + 0 * u, 0 * u, 0 * u], axis=1),
                       np.stack([6 + 0 * u, 0 * u, 0 * u, 0 * u], axis=1)])  # (3, m, 4)
    local = powers @ BASIS  # (3, m, 4): weights of control points i..i+3
    matrices = np.zeros((3, segments, samples_per_segment, n))
    for i in range(segments):
        matrices[:, i, :, i:i + 4] = local
    return matrices.reshape(3, segments * samples_per_segment, n)


def population_extrema(T, Q, samples_per_segment: int):
    """Max |velocity|, |acceleration|, |jerk| per individual and joint, sampled in u.

    Each of the n - 3 segments is sampled at ``samples_per_segment`` equally spaced u in
    [0, 1], both ends included (so both sides of every knot, where the jerk jumps), and each
    segment's largest sample is refined by the vertex of a parabola through it and its
    neighbours. Against 2048 samples on 8000 random clamped splines the result was never
    above and at most 2.5e-4 (velocity), 1.0e-3 (acceleration) and 2.6e-3 (jerk) below,
    relative, with 16 samples, 3e-5 with 64 and 5e-7 with 256. An individual whose t(u) is not strictly increasing at some sample gets ``inf``.

    Parameters
    ----------
    T : (pop, n) s
    Q : (pop, n, dof) rad
    samples_per_segment : int >= 3

    Returns
    -------
    velocity, acceleration, jerk : each (pop, dof), rad/s, rad/s^2, rad/s^3
    """
    T = np.asarray(T, dtype=float)
    Q = np.asarray(Q, dtype=float)
    pop, n, dof = Q.shape
    segments = n - 3
    # layout (dof, pop, S*m): the samples are the last (contiguous) axis
    joints = Q.transpose(2, 0, 1).reshape(dof * pop, n)
    q1, q2, q3 = ((joints @ W.T).reshape(dof, pop, -1) for W in _sampling_matrices(n, samples_per_segment))
    t1, t2, t3 = (T @ W.T for W in _sampling_matrices(n, samples_per_segment))  # (pop, S*m)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        V, A, J = parametric_derivatives(t1, t2, t3, q1, q2, q3)
        extrema = [_refined_maximum(np.abs(x).reshape(-1, samples_per_segment))
                   .reshape(dof, pop, segments).max(axis=2).T for x in (V, A, J)]
    valid = np.all(t1 > 0, axis=1)
    return tuple(np.where(valid[:, None], x, np.inf) for x in extrema)


@functools.lru_cache(maxsize=None)
def _position_matrix(n: int, samples_per_segment: int) -> np.ndarray:
    """(S*m, n): rows map control points to the value at the samples of :func:`_sampling_matrices`."""
    u = np.linspace(0.0, 1.0, samples_per_segment)
    local = np.stack([u**3, u**2, u, np.ones_like(u)], axis=1) @ BASIS  # (m, 4)
    matrix = np.zeros((n - 3, samples_per_segment, n))
    for i in range(n - 3):
        matrix[i, :, i:i + 4] = local
    return matrix.reshape(-1, n)


def population_states(T, R, samples_per_segment: int):
    """Value, velocity and acceleration in time at ``samples_per_segment`` u per segment (u = 0
    .. 1 inclusive, segment-major), for a whole population.

    Parameters
    ----------
    T : (pop, n) s, strictly increasing t(u)
    R : (pop, n, columns), control points of the coordinates (ratios, or rad)
    samples_per_segment : int >= 2

    Returns
    -------
    value, velocity, acceleration : each (pop, S*m, columns), in R's unit per s^0, s^1, s^2
    """
    T = np.asarray(T, dtype=float)
    R = np.asarray(R, dtype=float)
    n = T.shape[1]
    W1, W2, _ = _sampling_matrices(n, samples_per_segment)
    t1, t2 = (T @ W1.T)[..., None], (T @ W2.T)[..., None]  # (pop, S*m, 1)
    value = _position_matrix(n, samples_per_segment) @ R  # (S*m, n) @ (pop, n, columns)
    velocity = (W1 @ R) / t1
    acceleration = (W2 @ R - velocity * t2) / (t1 * t1)
    return value, velocity, acceleration


def _refined_maximum(rows: np.ndarray) -> np.ndarray:
    """Maximum of every row of samples, refined by a parabola.

    Parameters
    ----------
    rows : (R, m) samples of |x| on one segment each, equally spaced, m >= 3

    Returns
    -------
    (R,) : the largest sample, raised to the vertex of the parabola through it and its two
        nearest others (the end pair when it is an end sample) when that vertex lies between
        them. This removes most of the sampling error (O(du^2) -> O(du^3)) and never lowers
        a sample.
    """
    index = np.arange(len(rows))
    at = rows.argmax(axis=1)
    centre = np.clip(at, 1, rows.shape[1] - 2)
    left, mid, right = rows[index, centre - 1], rows[index, centre], rows[index, centre + 1]
    curvature = np.minimum(left - 2 * mid + right, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = (left - right) / (2 * curvature)  # vertex position relative to the centre sample
        vertex = mid - (right - left) ** 2 / (8 * curvature)
    sampled = rows[index, at]
    return np.where((curvature < 0) & (np.abs(offset) <= 1), np.maximum(vertex, sampled), sampled)


class ParametricBSplineTrajectory:
    """A parametric cubic uniform B-spline as a :class:`~methods.trajectory.Trajectory`.

    Time is measured from the start of segment 0 (t_0(u = 0) is time 0).

    Parameters
    ----------
    T : (n,) s, time control points
    Q : (n, dof) rad, joint control points

    Raises
    ------
    ValueError
        if the shapes disagree, n < 4, or t(u) is not strictly increasing on every segment.
    """

    def __init__(self, T, Q):
        T = np.array(T, dtype=float)
        Q = np.array(Q, dtype=float)
        if T.ndim != 1 or Q.ndim != 2 or len(T) != len(Q) or len(T) < 4:
            raise ValueError(f"need T (n,) and Q (n, dof) with n >= 4, got {T.shape} and {Q.shape}")
        if not is_time_monotone(T):
            raise ValueError("t(u) is not strictly increasing: dt/du <= 0 somewhere")
        self.T, self.Q = T, Q
        self._time_coefficients = segment_coefficients(T)  # (S, 4)
        self._joint_coefficients = segment_coefficients(Q)  # (S, 4, dof)
        self._knots = knot_times(T)  # (S + 1,)
        self.duration = float(self._knots[-1] - self._knots[0])
        self.breakpoints = self._knots[1:-1] - self._knots[0]

    @property
    def dof(self) -> int:
        return self.Q.shape[1]

    def parameter_at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and local u of the times ``t``, by safeguarded Newton on t_i(u) = t.

        Parameters
        ----------
        t : (M,) s, clipped to [0, duration]

        Returns
        -------
        segment : (M,) int;  u : (M,) in [0, 1]
        """
        target = np.clip(np.asarray(t, dtype=float), 0.0, self.duration) + self._knots[0]
        segment = np.clip(np.searchsorted(self._knots, target, side="right") - 1, 0, len(self._knots) - 2)
        c3, c2, c1, c0 = self._time_coefficients[segment].T
        low, high = np.zeros_like(target), np.ones_like(target)
        u = (target - self._knots[segment]) / (self._knots[segment + 1] - self._knots[segment])
        tolerance = 1e-13 * max(1.0, self.duration)
        for _ in range(60):
            residual = ((c3 * u + c2) * u + c1) * u + c0 - target
            if np.all(np.abs(residual) <= tolerance):
                break
            high = np.where(residual > 0, u, high)
            low = np.where(residual <= 0, u, low)
            step = u - residual / ((3 * c3 * u + 2 * c2) * u + c1)
            u = np.where((step > low) & (step < high), step, 0.5 * (low + high))
        return segment, u

    def evaluate(self, t):
        segment, u = self.parameter_at(t)
        u = u[:, None]
        time = self._time_coefficients[segment][:, :, None]  # (M, 4, 1)
        joint = self._joint_coefficients[segment]  # (M, 4, dof)
        _, t1, t2, t3 = _cubic_derivatives(*time.transpose(1, 0, 2), u)
        q, q1, q2, q3 = _cubic_derivatives(*joint.transpose(1, 0, 2), u)
        qd, qdd, qddd = parametric_derivatives(t1, t2, t3, q1, q2, q3)
        return q, qd, qdd, qddd
