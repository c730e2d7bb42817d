"""Training-time augmentation of pose windows: how another performer's clips of the same
motion differ from the training clips (the generalisation benchmark's perturbations,
eval/perturb.py, at milder settings, so the benchmark is not passed by construction).

  mirror        the training clips' left-right mirror images join the training set
                (data/mirror.py): every style also performed the other way round
  offsets       a constant rotation per joint and window, q ← q ⊗ δ with |δ| ≤ `offset_max_deg`
                on a random `offset_joint_fraction` of the 20 joints below Hips: another
                calibration or build puts a joint's rest frame elsewhere
  time scale    the window replayed at a speed factor drawn from `time_scale`
                (linear interpolation between frames; per-frame velocities scaled with it)
  bone scale    a body `bone_scale` times as large: root height and travel scale, rotations do not

Targets are the augmented windows: the autoencoder learns to reproduce what it is given.
"""

from __future__ import annotations

import numpy as np
import torch

from ..data.dataset import Cache
from ..data.mirror import mirror_map, mirror_poses
from ..data.pose import ROOT_FEATURES
from ..data.quat import quat_exp, quat_log, quat_mul
from ..data.windows import WindowSet

# The widest settings training may use; the benchmark's (eval/perturb.py) lie outside them.
MAX_OFFSET_DEG = 15.0
TIME_SCALE_LIMITS = (0.87, 1.15)
BONE_SCALE_LIMITS = (0.95, 1.05)


def with_mirrored(windows: WindowSet, cache: Cache) -> WindowSet:
    """`windows` plus the mirror image of each of its clips (same style and content labels)."""
    spec = cache.spec
    mirrored, starts = [], []
    row = len(windows.poses)
    root0 = {c.name: np.array(c.root0) for c in cache.clips}
    mapping = mirror_map(spec)
    for start, frames, name in zip(windows.clip_start, windows.clip_frames, windows.clip_names):
        poses, _ = mirror_poses(spec, cache.poses[start : start + frames].astype(np.float64), root0[name], mapping)
        mirrored.append(poses.astype(np.float32))
        starts.append(row)
        row += frames
    return WindowSet(
        torch.cat([windows.poses, torch.from_numpy(np.concatenate(mirrored))]),
        np.concatenate([windows.clip_start, starts]),
        np.concatenate([windows.clip_frames] * 2),
        np.concatenate([windows.content] * 2),
        np.concatenate([windows.style] * 2),
        windows.clip_names + [f"{n} (mirrored)" for n in windows.clip_names],
    )


def gather_time_scaled(
    windows: WindowSet, clip_ids: np.ndarray, offsets: np.ndarray, window: int, speed: np.ndarray
) -> tuple[torch.Tensor, torch.Tensor]:
    """Windows replayed `speed` [B] times as fast: pose [B, W, D], mask [B, W] (frames past the
    clip's end are masked, as WindowSet.gather masks them)."""
    frames = windows.clip_frames[clip_ids][:, None]  # [B, 1]
    x = offsets[:, None] + speed[:, None] * np.arange(window)[None]  # [B, W] source frame, fractional
    mask = x <= frames - 1
    x = np.minimum(x, frames - 1)
    base = np.floor(x).astype(np.int64)
    upper = np.minimum(base + 1, frames - 1)
    weight = torch.from_numpy((x - base)[..., None].astype(np.float32))  # [B, W, 1]
    start = windows.clip_start[clip_ids][:, None]
    pose = (
        windows.poses[torch.from_numpy(start + base)] * (1 - weight)
        + windows.poses[torch.from_numpy(start + upper)] * weight
    )
    pose[..., 1:4] *= torch.from_numpy(speed.astype(np.float32))[:, None, None]  # per-frame travel and turn
    return pose, torch.from_numpy(mask)


def offset_joints(pose: torch.Tensor, max_deg: float, fraction: float, rng: np.random.Generator) -> torch.Tensor:
    """pose [B, W, D] with a constant offset q ⊗ δ on a random subset of each window's joints
    below Hips; r = log(ref⁻¹ q), so the offset pose is log(exp(r) ⊗ δ), whatever the reference."""
    batch, frames, dim = pose.shape
    joints = (dim - ROOT_FEATURES) // 3
    axis = rng.normal(size=(batch, joints, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.radians(rng.uniform(0.0, max_deg, size=(batch, joints))) * (rng.random((batch, joints)) < fraction)
    delta = quat_exp(axis * angle[..., None])  # [B, J, 4]
    r = pose[..., ROOT_FEATURES:].double().numpy().reshape(batch, frames, joints, 3)  # [B, W, 60] -> [B, W, J, 3]
    shifted = quat_log(quat_mul(quat_exp(r), delta[:, None]))
    out = pose.clone()
    out[..., ROOT_FEATURES:] = torch.from_numpy(shifted.reshape(batch, frames, -1).astype(np.float32))
    return out


def augmented_batch(
    windows: WindowSet, clip_ids: np.ndarray, offsets: np.ndarray, config, rng: np.random.Generator
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """A training batch (pose [B, W, D], mask [B, W], style [B], content [B]) with config's augmentation."""
    batch = len(clip_ids)
    low, high = config.time_scale
    if high > low:
        pose, mask = gather_time_scaled(windows, clip_ids, offsets, config.window, rng.uniform(low, high, batch))
        style = torch.from_numpy(windows.style[clip_ids]).long()
        content = torch.from_numpy(windows.content[clip_ids]).long()
    else:
        pose, mask, style, content = windows.gather(clip_ids, offsets, config.window)
    if config.offset_max_deg > 0:
        pose = offset_joints(pose, config.offset_max_deg, config.offset_joint_fraction, rng)
    low, high = config.bone_scale
    if high > low:
        scale = torch.from_numpy(rng.uniform(low, high, batch).astype(np.float32))[:, None]  # [B, 1]
        pose[..., 0] *= scale
        pose[..., 1:3] *= scale[..., None]
    return pose, mask, style, content


def check_limits(config) -> list[str]:
    """What in config's augmentation lies outside the training limits (empty when none)."""
    problems = []
    if not 0.0 <= config.offset_max_deg <= MAX_OFFSET_DEG:
        problems.append(f"offset_max_deg {config.offset_max_deg} (at most {MAX_OFFSET_DEG})")
    for name, (low, high), (lo, hi) in (
        ("time_scale", config.time_scale, TIME_SCALE_LIMITS),
        ("bone_scale", config.bone_scale, BONE_SCALE_LIMITS),
    ):
        if not lo <= low <= high <= hi:
            problems.append(f"{name} {low}-{high} (within {lo}-{hi})")
    return problems
