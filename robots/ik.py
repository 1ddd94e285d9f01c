"""Closed-form inverse kinematics of a UR-like arm in modified DH (AUBO-i5, UR5, ...).

Geometry (the same as Hawkins 2013 for the UR5, written here for the modified-DH table of the
paper, Table 1): joints 2, 3, 4 parallel, the wrist axes 5 and 6 offset by d5 and d6, a lateral
offset d2 (+ d3 + d4) along the shoulder axis. Required table: alpha = (any, 90, 0, 0, -90, 90)
deg and a_1 = a_4 = a_5 = 0 (a_0 and alpha_0 only move the base, and are undone first).

With ``t = q + theta_offset`` the DH angles, the derivation is

- wrist centre ``p5 = p - d6 z6`` (frame 5 origin) lies on the plane at distance
  ``lateral = d2 + d3 + d4`` from the base axis along the shoulder axis
  ``z2 = (sin t1, -cos t1, 0)``: ``r sin(t1 - phi) = lateral``, two shoulder branches;
- the orientation in the shoulder frame ``P = Rot(z, t1) Rot(x, 90 deg)`` is a ZYZ rotation,
  ``P^T R = Rot(z, t2 + t3 + t4) Rot(y, t5) Rot(z, t6)``, two wrist branches (sign of sin t5);
- the joint-4 origin ``p5 - d5 y4`` in the arm plane is reached by the two links a2, a3, two
  elbow branches.

Every branch comes from ``atan2`` of clipped arguments: no NaN, also at singular poses. Where
sin t5 is (nearly) 0 only ``theta + t6`` (or ``theta - t6``) is well determined; the split is
then moved, within ``_SPLIT_SLACK`` of orientation, to where the elbow reaches, which matters
on the workspace boundary (the paper's goal pose is one: wrist singular, arm stretched).
Each solution's FK residual is returned, so the accuracy is visible rather than assumed.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from robots.dh import DHTable
from robots.limits import Limits
from robots.transforms import invert, rot_x, rot_y, rot_z, translation

#: Branch signs (shoulder, wrist, elbow) in the order the solutions are returned.
_BRANCHES = np.array(list(itertools.product((1.0, -1.0), repeat=3)))

#: |sin| of a branch-merging angle below which a pose counts as singular.
SINGULAR_TOL = 1e-6

#: Below this |sin t5| the split between q6 and q2 + q3 + q4 is numerically free: q6 is chosen.
_WRIST_DEGENERATE = 1e-12

#: Largest orientation change (rad) allowed when moving the q6 / q2 + q3 + q4 split for reach.
_SPLIT_SLACK = np.pi * _WRIST_DEGENERATE

#: Slack (m) on the reach tests, so that a pose on the workspace boundary is still solved.
_REACH_SLACK = 1e-11

#: Joint values within this of a position limit (rad) are clipped onto it.
_RANGE_SLACK = 1e-10

#: Two solutions closer than this (rad, every joint) are one.
_SAME_SOLUTION = 1e-9


@dataclass(frozen=True)
class IKResult:
    """Every inverse-kinematics solution of one pose, and what is special about it.

    Attributes
    ----------
    solutions : (n, dof) rad, inside the joint range; n = 0 when none exists
    singular : True when some branch is within ``SINGULAR_TOL`` of a shoulder, elbow or wrist
        singularity (branches merge there; where sin q5 is numerically 0 only q6 + q2 + q3 + q4
        is determined, and q6 is the requested value, or the nearest one for which the elbow
        reaches)
    reason : what made the set special (singular, out of reach, branches outside the joint
        range), "" for a regular pose with every branch in range
    residual : (n,) max |FK(q) - T| entry for each solution (m for the translation column)
    """

    solutions: np.ndarray
    singular: bool
    reason: str
    residual: np.ndarray


def check_ur_like(dh: DHTable) -> None:
    """Raise ValueError unless ``dh`` has the geometry this solver is written for."""
    alpha_deg = np.rad2deg(dh.alpha[1:])
    if dh.dof != 6 or not np.allclose(alpha_deg, [90.0, 0.0, 0.0, -90.0, 90.0], atol=1e-9) or np.any(
        np.abs(dh.a[[1, 4, 5]]) > 1e-12
    ):
        raise ValueError(
            "closed-form IK needs a UR-like modified DH table: alpha = (any, 90, 0, 0, -90, 90) deg "
            "and a_1 = a_4 = a_5 = 0"
        )


def solve(dh: DHTable, limits: Limits, T, wrist_singular_q6: float = 0.0) -> IKResult:
    """Every closed-form solution of ``fk(q) = T`` inside the joint range.

    Parameters
    ----------
    dh : DHTable, UR-like (see :func:`check_ur_like`)
    limits : Limits, its position range keeps the solutions; a joint value is tried as
        ``q + 2 pi k`` for every integer k, and every in-range representative is kept (for a
        range narrower than 2 pi, such as +-175 deg, that is at most one per joint)
    T : (4, 4), base-to-flange pose, translation in m
    wrist_singular_q6 : rad, the q6 to use where sin q5 is numerically 0 (only q6 + q2 + q3 + q4
        is determined there); moved by the least amount that keeps the elbow within reach

    Returns
    -------
    IKResult, solutions ordered by branch (shoulder, wrist, elbow), up to 8 for a range
    narrower than 2 pi
    """
    check_ur_like(dh)
    pose = checked_pose(T)
    # Undo the base part Rot(x, alpha_0) Trans(x, a_0) of link 1: then T = Rot(z, t1) Trans(z, d1) ...
    T = invert(rot_x(dh.alpha[0]) @ translation([dh.a[0], 0.0, 0.0])) @ pose
    d1, d5, d6 = dh.d[0], dh.d[4], dh.d[5]
    a2, a3 = dh.a[2], dh.a[3]
    reach = (abs(a2 - a3), a2 + a3)
    shoulder_sign, wrist_sign, elbow_sign = _BRANCHES.T
    singular: list[str] = []
    notes: list[str] = []

    # Shoulder: the wrist centre p5 is at the lateral offset from the base axis along z2.
    p5 = T[:3, 3] - d6 * T[:3, 2]
    t1, problem = _shoulder(p5, lateral=dh.d[1] + dh.d[2] + dh.d[3], sign=shoulder_sign)
    if t1 is None:
        return _unreachable(dh, problem)
    if problem:
        singular.append(problem)

    # Wrist: M = P^T R = Rot(z, theta) Rot(y, t5) Rot(z, t6), theta = t2 + t3 + t4.
    P_t = np.swapaxes((rot_z(t1) @ rot_x(np.pi / 2))[:, :3, :3], 1, 2)
    M = P_t @ T[:3, :3]
    sin5 = np.hypot(M[:, 0, 2], M[:, 1, 2])
    t5 = np.arctan2(wrist_sign * sin5, M[:, 2, 2])
    degenerate = sin5 < _WRIST_DEGENERATE
    t6 = np.where(
        degenerate,
        wrist_singular_q6 + dh.theta_offset[5],
        np.arctan2(wrist_sign * M[:, 2, 1], -wrist_sign * M[:, 2, 0]),
    )
    N = M @ np.swapaxes(rot_z(t6)[:, :3, :3], 1, 2) @ np.swapaxes(rot_y(t5)[:, :3, :3], 1, 2)
    theta = np.arctan2(N[:, 1, 0] - N[:, 0, 1], N[:, 0, 0] + N[:, 1, 1])

    # Elbow: the joint-4 origin v = w - d5 y4 in the arm plane (shoulder-frame x, y), from a2, a3.
    w = (P_t @ (p5 - np.array([0.0, 0.0, d1])))[:, :2]
    # Near sin t5 = 0 only theta + t6 (q5 ~ 0) or theta - t6 (q5 ~ pi) is well determined: move
    # the split to where v is reachable, if that changes the orientation by less than
    # _SPLIT_SLACK (rad), as it may on the workspace boundary.
    moved = _reachable_theta(theta, w, d5, reach) - theta
    moved = np.where(sin5 * np.abs(moved) <= _SPLIT_SLACK, moved, 0.0)
    theta = theta + moved
    t6 = t6 - np.sign(M[:, 2, 2]) * moved
    v = w - d5 * np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    distance = np.hypot(v[:, 0], v[:, 1])
    reachable = (distance >= reach[0] - _REACH_SLACK) & (distance <= reach[1] + _REACH_SLACK)
    if not np.any(reachable):
        nearest_distance = distance[np.argmin(np.maximum(distance - reach[1], reach[0] - distance))]
        return _unreachable(
            dh,
            f"out of reach: wrist (joint-4 origin) {nearest_distance:.4f} m from the shoulder axis in "
            f"the nearest branch; the arm reaches {reach[0]:.4f} to {reach[1]:.4f} m",
        )
    cos3 = np.clip((distance**2 - a2**2 - a3**2) / (2.0 * a2 * a3), -1.0, 1.0)
    sin3 = elbow_sign * np.sqrt(1.0 - cos3**2)
    t3 = np.arctan2(sin3, cos3)
    t2 = np.arctan2(v[:, 1], v[:, 0]) - np.arctan2(a3 * sin3, a2 + a3 * cos3)
    t4 = theta - t2 - t3

    if np.any(reachable & (sin5 < SINGULAR_TOL)):
        chosen = f", q6 = {wrist_singular_q6:.4f} rad or the nearest value the elbow reaches"
        singular.append(
            f"wrist singular: |sin q5| = {sin5[reachable].min():.2e}; only q6 + q2 + q3 + q4 is determined"
            + (chosen if np.any(reachable & degenerate) else "")
        )
    if np.any(reachable & (np.abs(sin3) < SINGULAR_TOL)):
        singular.append(f"elbow singular: arm stretched or folded, |sin q3| < {SINGULAR_TOL:.0e}")
    if not np.all(reachable):
        notes.append(f"{np.count_nonzero(~reachable) // 2} of 4 shoulder-wrist branches out of reach")
    q = np.stack([t1, t2, t3, t4, t5, t6], axis=1)[reachable] - dh.theta_offset
    solutions, outside = _in_range(q, limits)
    if outside:
        notes.append(f"{outside} of {len(q)} branches have a joint outside the joint range")
    solutions = _distinct(solutions)
    return IKResult(
        solutions=solutions,
        singular=bool(singular),
        reason="; ".join(singular + notes),
        residual=np.max(np.abs(dh.frames(solutions)[:, -1] - pose), axis=(1, 2)),
    )


def nearest(solutions: np.ndarray, q_ref) -> np.ndarray | None:
    """The row of ``solutions`` closest to ``q_ref`` (Euclidean, rad), or None if there is none.

    Parameters
    ----------
    solutions : (n, dof) rad
    q_ref : (dof,) rad
    """
    if len(solutions) == 0:
        return None
    return solutions[np.argmin(np.linalg.norm(solutions - np.asarray(q_ref, dtype=float), axis=1))]


def checked_pose(T) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T: expected a finite (4, 4) homogeneous transform, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise ValueError("T: the upper-left 3 x 3 block is not a rotation matrix (tolerance 1e-6)")
    return T


def _shoulder(p5: np.ndarray, lateral: float, sign: np.ndarray) -> tuple[np.ndarray | None, str]:
    """Joint-1 DH angle per branch from ``r sin(t1 - phi) = lateral``.

    Returns
    -------
    t1 : (len(sign),) rad, or None when the wrist centre is inside the lateral offset
    problem : why it is out of reach (t1 None) or singular, else ""
    """
    r = np.hypot(p5[0], p5[1])
    h_squared = r**2 - lateral**2
    if h_squared < -2.0 * abs(lateral) * _REACH_SLACK:
        return None, (
            f"out of reach: wrist centre {r:.4f} m from the base axis, "
            f"less than the shoulder offset {abs(lateral):.4f} m"
        )
    h = np.sqrt(max(h_squared, 0.0))
    singular = h <= SINGULAR_TOL * r or r == 0.0
    problem = f"shoulder singular: wrist centre {h:.2e} m from the plane of the base and shoulder axes"
    return np.arctan2(p5[1], p5[0]) + np.arctan2(lateral, sign * h), problem if singular else ""


def _reachable_theta(theta: np.ndarray, w: np.ndarray, d5: float, reach: tuple[float, float]) -> np.ndarray:
    """The angle nearest to ``theta`` for which ``|w - d5 (-sin, cos)|`` is within ``reach``.

    ``|w - d5 u|^2 = |w|^2 + d5^2 - 2 d5 |w| cos(theta - theta_w)`` with ``u(theta_w) = w / |w|``,
    so the reachable angles are two arcs symmetric about ``theta_w``; ``theta`` is clipped onto
    the nearer. Where nothing is reachable, or nothing depends on theta, ``theta`` is kept.

    Parameters
    ----------
    theta : (n,) rad
    w : (n, 2) m
    d5 : m
    reach : (min, max) m
    """
    norm = np.hypot(w[:, 0], w[:, 1])
    scale = 2.0 * d5 * np.maximum(norm, np.finfo(float).tiny)
    near, far = max(reach[0] - _REACH_SLACK / 2, 0.0), reach[1] + _REACH_SLACK / 2
    cos_low = (norm**2 + d5**2 - far**2) / scale
    cos_high = (norm**2 + d5**2 - near**2) / scale
    feasible = (cos_low <= 1.0) & (cos_high >= -1.0) & (norm * d5 > 0.0)
    arc_low = np.arccos(np.clip(cos_high, -1.0, 1.0))
    arc_high = np.arccos(np.clip(cos_low, -1.0, 1.0))
    theta_w = np.arctan2(-w[:, 0], w[:, 1])
    offset = _wrap(theta - theta_w)
    clipped = np.where(offset < 0.0, -1.0, 1.0) * np.clip(np.abs(offset), arc_low, arc_high)
    return np.where(feasible, theta + _wrap(theta_w + clipped - theta), theta)


def _wrap(angle):
    """``angle`` (rad) wrapped into [-pi, pi)."""
    return np.mod(angle + np.pi, 2.0 * np.pi) - np.pi


def _unreachable(dh: DHTable, reason: str) -> IKResult:
    return IKResult(solutions=np.zeros((0, dh.dof)), singular=False, reason=reason, residual=np.zeros(0))


def _in_range(q: np.ndarray, limits: Limits) -> tuple[np.ndarray, int]:
    """Every in-range representative ``q + 2 pi k`` of each row, and how many rows had none."""
    lower, upper = limits.position_lower, limits.position_upper
    q = _wrap(q)
    turns = int(np.ceil(np.max(upper - lower) / (2.0 * np.pi))) + 1
    candidates = q[:, :, None] + 2.0 * np.pi * np.arange(-turns, turns + 1)
    inside = (candidates >= lower[:, None] - _RANGE_SLACK) & (candidates <= upper[:, None] + _RANGE_SLACK)
    rows, outside = [], 0
    for row, row_inside in zip(candidates, inside):
        per_joint = [np.clip(values[ok], lo, hi) for values, ok, lo, hi in zip(row, row_inside, lower, upper)]
        if all(len(values) for values in per_joint):
            rows.extend(itertools.product(*per_joint))
        else:
            outside += 1
    return np.array(rows, dtype=float).reshape(-1, q.shape[1]), outside


def _distinct(q: np.ndarray) -> np.ndarray:
    """``q`` without rows that repeat an earlier one (within ``_SAME_SOLUTION``)."""
    close = np.max(np.abs(q[:, None] - q[None]), axis=2) < _SAME_SOLUTION
    return q[~np.any(np.tril(close, -1), axis=1)]
