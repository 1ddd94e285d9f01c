"""Homogeneous transforms (4 x 4), vectorised over leading axes."""

from __future__ import annotations

import numpy as np


def _plane_rotation(angle, i: int, j: int) -> np.ndarray:
    """Rotation by ``angle`` (...) rad turning axis i towards axis j, as (..., 4, 4)."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    T = np.zeros(angle.shape + (4, 4))
    T[..., range(4), range(4)] = 1.0
    T[..., i, i], T[..., i, j] = c, -s
    T[..., j, i], T[..., j, j] = s, c
    return T


def rot_x(angle) -> np.ndarray:
    """Rotation about x.

    Parameters
    ----------
    angle : (...) rad

    Returns
    -------
    (..., 4, 4)
    """
    return _plane_rotation(angle, 1, 2)


def rot_y(angle) -> np.ndarray:
    """Rotation about y, (...) rad -> (..., 4, 4)."""
    return _plane_rotation(angle, 2, 0)


def rot_z(angle) -> np.ndarray:
    """Rotation about z, (...) rad -> (..., 4, 4)."""
    return _plane_rotation(angle, 0, 1)


def translation(xyz) -> np.ndarray:
    """Pure translation, (..., 3) m -> (..., 4, 4)."""
    xyz = np.asarray(xyz, dtype=float)
    T = np.zeros(xyz.shape[:-1] + (4, 4))
    T[..., :3, :3] = np.eye(3)
    T[..., :3, 3] = xyz
    T[..., 3, 3] = 1.0
    return T


def from_xyz_rpy(xyz, rpy) -> np.ndarray:
    """URDF origin: ``Trans(xyz) Rot(z, yaw) Rot(y, pitch) Rot(x, roll)``.

    Parameters
    ----------
    xyz : (3,) m
    rpy : (3,) rad, roll, pitch, yaw about the fixed axes x, y, z

    Returns
    -------
    (4, 4)
    """
    roll, pitch, yaw = rpy
    return translation(xyz) @ rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rpy_of(T) -> np.ndarray:
    """Roll, pitch, yaw (rad) with ``T[:3, :3] = Rot(z, yaw) Rot(y, pitch) Rot(x, roll)``.

    At gimbal lock (pitch = +-pi/2) the roll is set to 0.

    Parameters
    ----------
    T : (4, 4) or (3, 3), a proper rotation in the upper-left block

    Returns
    -------
    (3,) rad
    """
    R = np.asarray(T, dtype=float)[:3, :3]
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[0, 0], R[1, 0]) > 1e-12:
        roll = np.arctan2(R[2, 1], R[2, 2])
        yaw = np.arctan2(R[1, 0], R[0, 0])
    else:
        roll = 0.0
        yaw = np.arctan2(-R[0, 1], R[1, 1])
    return np.array([roll, pitch, yaw])


def invert(T) -> np.ndarray:
    """Inverse of rigid transforms, (..., 4, 4) -> (..., 4, 4)."""
    T = np.asarray(T, dtype=float)
    R_t = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = R_t
    out[..., :3, 3] = -(R_t @ T[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def chain(links: np.ndarray) -> np.ndarray:
    """Cumulative products along a serial chain.

    Parameters
    ----------
    links : (N, n, 4, 4), entry j is frame j+1 in frame j

    Returns
    -------
    (N, n, 4, 4), entry j is frame j+1 in the base frame
    """
    out = np.empty_like(links)
    out[:, 0] = links[:, 0]
    for j in range(1, links.shape[1]):
        out[:, j] = out[:, j - 1] @ links[:, j]
    return out
