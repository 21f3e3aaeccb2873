# Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
"""Rotations written once: yaw, roll-pitch-yaw and quaternion conversions, rotation angles.

Quaternions are ``(x, y, z, w)`` (ROS and PyBullet order). Roll-pitch-yaw are the URDF's,
``R = Rz(yaw) Ry(pitch) Rx(roll)`` (pinocchio's ``pin.rpy``). No rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

__all__ = [
    'matrix_to_quat',
    'quat_to_matrix',
    'rot_z',
    'rotation_angle',
    'rpy_to_matrix',
    'rpy_to_quat',
]


def rot_z(yaw: float) -> np.ndarray:
    """Rotation (3, 3) about z by ``yaw`` [rad]."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(rpy: Sequence[float]) -> np.ndarray:
    """Rotation (3, 3) of URDF roll-pitch-yaw angles [rad]."""
    return pin.rpy.rpyToMatrix(float(rpy[0]), float(rpy[1]), float(rpy[2]))


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) (4,) of a rotation matrix (3, 3), with w >= 0.

    q and -q are the same rotation, but not to every consumer: PyBullet's fixed constraints
    (the grasps) take their frame orientation as a quaternion, and their solver's result
    depends on its sign and last bits. So this is one fixed formula: each component's magnitude
    from the diagonal, the signs of x, y, z from the off-diagonal differences.
    """
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0
    y = math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0
    z = math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(x, R[2, 1] - R[1, 2])
    y = math.copysign(y, R[0, 2] - R[2, 0])
    z = math.copysign(z, R[1, 0] - R[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def rpy_to_quat(rpy: Sequence[float]) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of URDF roll-pitch-yaw angles [rad]."""
    return tuple(float(v) for v in matrix_to_quat(rpy_to_matrix(rpy)))


def quat_to_matrix(q: np.ndarray | Sequence[float]) -> np.ndarray:
    """Rotation matrices of quaternions (x, y, z, w), normalised here.

    ``q`` (4,) gives (3, 3); (T, 4) gives (T, 3, 3) (an empty list gives (0, 3, 3)).
    """
    q = np.asarray(q, dtype=float)
    single = q.shape == (4,)
    q = q.reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R[0] if single else R


def rotation_angle(R: np.ndarray) -> float | np.ndarray:
    """Angle [rad] of a rotation (3, 3), or of each of a stack (T, 3, 3) → (T,)."""
    R = np.asarray(R, dtype=float)
    cos = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    ang = np.arccos(np.clip(cos, -1.0, 1.0))
    return float(ang) if R.ndim == 2 else ang
