"""The spaces the evaluation measures in, one for every model, baseline and floor.

**Primary: joint positions in cm, the body in place.** Each frame's 22 joints (and End Sites
as the skeleton has them) by forward kinematics of its rotations with the root trajectory
zeroed (data/pose.body_positions), so a decoder's error is what a viewer sees of the body,
whichever coordinates it came from. Root travel (height, planar speed) and heading have
their own rows (`root_errors`): in the body-in-place space they are zeroed, and in a z-score
they are three numbers among 67.

**Secondary, for the thesis's tables: z-scores with one normaliser** for every model: the
training split's mean and spread, each rotation channel's spread floored at 5°. Several
channels barely move in the training data (the knee twists, pose dims 48 and 60, by
~0.04°), so with the raw spread a decoder's fraction of a degree there is hundreds of
z-units and those two dims dominate every z-scored distance; the shipped models train with
the same 5° floor (models/train.py build_model, `std_floor_deg`).

Distances between windows follow the thesis's table 8.2 (squared distance per frame, to the
nearest window of the other set) and are reported in cm as the RMS joint distance to that
nearest window: sqrt(per-frame squared distance / joints).
"""

from __future__ import annotations

import math

import numpy as np

from ..data.pose import ROTATION_START, PoseSpec, body_error_cm, body_positions
from . import metrics as M

Z_STD_FLOOR_DEG = 5.0


def floored_std(std: np.ndarray, floor_deg: float = Z_STD_FLOOR_DEG) -> np.ndarray:
    """The training spread [D] with every rotation channel's floored at `floor_deg` (radians
    after); the root channels (height, planar velocity, heading rate) keep theirs."""
    out = np.array(std, dtype=np.float64)
    out[ROTATION_START:] = np.maximum(out[ROTATION_START:], math.radians(floor_deg))
    return out


def z_scored(poses: np.ndarray, mean: np.ndarray, std_floored: np.ndarray) -> np.ndarray:
    """Pose vectors [..., D] in the secondary space (floored_std's spread)."""
    return (poses - mean) / std_floored


def body_cm(spec: PoseSpec, windows: np.ndarray) -> np.ndarray:
    """Joint positions [N, W, J, 3] (cm, the body in place) of windows [N, W, D]."""
    n, w, d = windows.shape
    # body_positions zeroes the root trajectory, so each frame's positions depend on that frame
    # alone and every window goes through it as one sequence.
    positions = body_positions(spec, windows.reshape(n * w, d))  # [N·W, J, 3]
    return positions.reshape(n, w, -1, 3)  # [N·W, J, 3] -> [N, W, J, 3]


def body_features(spec: PoseSpec, windows: np.ndarray) -> np.ndarray:
    """Windows [N, W, D] as per-frame features [N, W, J·3] of the primary space, for the
    distance measures of metrics.py (G2T, T2G, Parzen, memorisation)."""
    positions = body_cm(spec, windows)  # [N, W, J, 3]
    return positions.reshape(positions.shape[0], positions.shape[1], -1)  # [N, W, J, 3] -> [N, W, J·3]


def cm_per_joint(spec: PoseSpec, truth: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """[N] mean joint distance (cm) of windows `guess` [N, W, D] from `truth` [N, W, D], the
    body in place (root height too: it is a root row): the reconstruction and forecasting
    measure, the familiarity readout's window error over whole windows."""
    return body_error_cm(spec, truth, guess).mean(axis=1)


def mean_pose_cm(spec: PoseSpec, windows: np.ndarray, mean_pose: np.ndarray) -> np.ndarray:
    """[N] cm_per_joint of predicting every frame of windows [N, W, D] as the training split's
    mean pose [D]: the floor a reconstruction must beat."""
    return cm_per_joint(spec, windows, np.broadcast_to(np.asarray(mean_pose, dtype=np.float64), windows.shape))


def nearest_cm(queries: np.ndarray, pool: np.ndarray, joints: int, exclude_self: bool = False) -> np.ndarray:
    """[N] RMS joint distance (cm) of each query window [N, W, J·3] to its nearest pool window
    [M, W, J·3] (metrics.per_frame_nearest's squared distance per frame, over the joints)."""
    return np.sqrt(M.per_frame_nearest(queries, pool, exclude_self) / joints)


def root_errors(truth: np.ndarray, guess: np.ndarray, fps: float) -> dict[str, np.ndarray]:
    """The root's own rows, per window [N] of `guess` against `truth` (both [N, W, D]): height
    (cm), planar velocity (cm/s, the heading frame's x, z) and heading rate (degrees/s), each
    the mean absolute (vector) difference over frames."""
    height = np.abs(guess[..., 0] - truth[..., 0]).mean(axis=1)
    planar = np.linalg.norm(guess[..., 1:3] - truth[..., 1:3], axis=-1).mean(axis=1) * fps
    heading = np.degrees(np.abs(guess[..., 3] - truth[..., 3])).mean(axis=1) * fps
    return {"height_cm": height, "planar_velocity_cm_s": planar, "heading_rate_deg_s": heading}
