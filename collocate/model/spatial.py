"""Small 3-D helpers on CasADi SX values (3-vectors are 3x1, rotations 3x3): rotations from MuJoCo quaternions
(w first), axis–angle rotations, and constant clean-up so that structural zeros stay zeros in SX graphs."""

from __future__ import annotations

import casadi as ca
import numpy as np

_TINY = 1e-14


def clean(values) -> np.ndarray:
    """A constant array with round-off below 1e-14 set to exact 0 (and ±1 snapped), so SX drops those terms."""
    a = np.array(values, dtype=float)
    a[np.abs(a) < _TINY] = 0.0
    a[np.abs(np.abs(a) - 1.0) < _TINY] = np.sign(a[np.abs(np.abs(a) - 1.0) < _TINY])
    return a


def quat_to_mat(quat) -> np.ndarray:
    """Rotation matrix (3x3) of a unit quaternion given w-first, as MuJoCo stores it (numeric)."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return clean(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_to_mat_sx(q):
    """Rotation matrix (3x3 SX) of a symbolic unit quaternion q = (w, x, y, z), normalised as MuJoCo does."""
    n = ca.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def axis_angle_sx(axis, angle):
    """Rotation (3x3 SX) by ``angle`` (rad, symbolic) about the constant unit ``axis`` (Rodrigues)."""
    a = clean(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
    c, s = ca.cos(angle), ca.sin(angle)
    skew = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    outer = np.outer(a, a)
    rows = []
    for i in range(3):
        row = []
        for j in range(3):
            entry = 0
            if i == j:
                entry = c + (1 - c) * outer[i, j] if outer[i, j] != 0 else c
            elif outer[i, j] != 0:
                entry = (1 - c) * outer[i, j]
            if skew[i, j] != 0:
                entry = entry + s * skew[i, j]
            row.append(entry)
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def mat_vec(R, v):
    """R @ v for SX or constant operands, skipping structural zeros."""
    return ca.mtimes(R, v)
