"""Quaternion and rotation helpers on numpy arrays.

Project convention (the same in web/src/math/quat.ts): quaternions are stored
**w, x, y, z** in the last axis, Hamilton product, rotating column vectors
(v' = q v q*). three.js stores x, y, z, w; web/src/render converts in one place.
Angles are radians except where a name says `deg`.
"""

from __future__ import annotations

import numpy as np

AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_inv(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion (its conjugate)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q: np.ndarray) -> np.ndarray:
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotates vectors v [..., 3] by unit quaternions q [..., 4]."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_from_axis_angle(axis: int, angle: np.ndarray) -> np.ndarray:
    half = 0.5 * np.asarray(angle, dtype=np.float64)
    q = np.zeros(half.shape + (4,))
    q[..., 0] = np.cos(half)
    q[..., 1 + axis] = np.sin(half)
    return q


def quat_from_yaw(yaw: np.ndarray) -> np.ndarray:
    """Rotation about +Y (up) by `yaw`; yaw 0 faces +Z, yaw π/2 faces +X."""
    return quat_from_axis_angle(1, yaw)


def quat_from_euler(angles: np.ndarray, order: str) -> np.ndarray:
    """angles [..., 3] radians, applied as R = R_order[0](a0) R_order[1](a1) R_order[2](a2),
    the BVH convention for a CHANNELS line listing rotations in `order` (e.g. "ZXY")."""
    q = quat_from_axis_angle(AXIS_INDEX[order[0]], angles[..., 0])
    for k in (1, 2):
        q = quat_mul(q, quat_from_axis_angle(AXIS_INDEX[order[k]], angles[..., k]))
    return q


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )  # [..., 3, 3]


def quat_to_euler(q: np.ndarray, order: str) -> np.ndarray:
    """Inverse of quat_from_euler for any Tait-Bryan order; returns [..., 3] radians.
    At gimbal lock the third angle is set to 0 and the first absorbs the rotation."""
    i, j, k = (AXIS_INDEX[c] for c in order)
    sign = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    m = quat_to_matrix(q)
    cos_b = np.hypot(m[..., i, i], m[..., i, j])
    b = np.arctan2(sign * m[..., i, k], cos_b)
    locked = cos_b < 1e-7
    a = np.where(locked, np.arctan2(sign * m[..., k, j], m[..., j, j]), np.arctan2(-sign * m[..., j, k], m[..., k, k]))
    c = np.where(locked, 0.0, np.arctan2(-sign * m[..., i, j], m[..., i, i]))
    return np.stack([a, b, c], axis=-1)


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis × angle, radians) of unit quaternions, angle in [0, π]."""
    q = np.where(q[..., :1] < 0.0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    w = q[..., :1]
    angle = 2.0 * np.arctan2(s, w)
    safe = s > 1e-12
    scale = np.where(safe, angle / np.where(safe, s, 1.0), 2.0 / np.maximum(w, 1e-300))
    return v * scale


def quat_exp(r: np.ndarray) -> np.ndarray:
    """Unit quaternion of rotation vectors r [..., 3]."""
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    small = angle < 1e-8
    # sin(θ/2)/θ → 1/2 - θ²/48 as θ → 0
    scale = np.where(small, 0.5 - angle * angle / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([np.cos(half), r * scale], axis=-1)


def quat_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in [0, π] of unit quaternions."""
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def quat_mean(q: np.ndarray) -> np.ndarray:
    """Average rotation of q [N, 4]: the principal eigenvector of Σ q qᵀ (Markley et al. 2007),
    which is sign-invariant, so q and -q count as the same rotation."""
    m = np.einsum("ni,nj->ij", q, q)
    _, vectors = np.linalg.eigh(m)
    mean = vectors[:, -1]
    return mean if mean[0] >= 0 else -mean


def quat_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The shortest rotation taking the directions a [..., 3] onto b [..., 3] (any lengths);
    for opposite directions, a half turn about an axis perpendicular to a."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    w = 1.0 + (a * b).sum(-1, keepdims=True)
    axis = np.cross(a, b)
    opposite = w[..., 0] < 1e-9
    if np.any(opposite):
        helper = np.where(np.abs(a[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
        axis = np.where(opposite[..., None], np.cross(a, helper), axis)
        w = np.where(opposite[..., None], 0.0, w)
    q = np.concatenate([w, axis], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    """Rotation matrices [..., 3, 3] → unit quaternions [..., 4] with w ≥ 0 (Shepperd's
    method: the largest of w, x, y, z is taken from the diagonal, the others from it)."""
    m = np.asarray(m, dtype=np.float64)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    candidates = np.stack(
        [
            np.stack(
                [1 + trace, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1
            ),
            np.stack(
                [
                    m[..., 2, 1] - m[..., 1, 2],
                    1 + 2 * m[..., 0, 0] - trace,
                    m[..., 0, 1] + m[..., 1, 0],
                    m[..., 0, 2] + m[..., 2, 0],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 0, 2] - m[..., 2, 0],
                    m[..., 0, 1] + m[..., 1, 0],
                    1 + 2 * m[..., 1, 1] - trace,
                    m[..., 1, 2] + m[..., 2, 1],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 1, 0] - m[..., 0, 1],
                    m[..., 0, 2] + m[..., 2, 0],
                    m[..., 1, 2] + m[..., 2, 1],
                    1 + 2 * m[..., 2, 2] - trace,
                ],
                -1,
            ),
        ],
        -2,
    )  # [..., 4 candidates, 4]: candidate k is 4·q_k·q
    pick = np.argmax(np.stack([trace, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1), axis=-1)
    q = np.take_along_axis(candidates, pick[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)
