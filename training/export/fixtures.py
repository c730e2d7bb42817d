"""Golden fixtures written by Python and asserted by the TypeScript tests, so the two
implementations of the pose representation cannot drift apart silently."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..data.bvh import write_bvh
from ..data.dataset import Cache
from ..data.pose import (
    POSE_REPRESENTATION,
    QUATERNION_ORDER,
    decode,
    encode,
    forward_kinematics,
    local_to_bvh,
    residual_edit,
)
from ..data.quat import quat_exp, quat_mul
from ..data.skeleton import Skeleton
from ..jsonio import write_json

FK_GOLDEN_SEEDS = (7, 8, 9)  # three synthetic clips (synthetic_motion), the project's own motion
FK_GOLDEN_FRAMES = 6
FK_SYNTHETIC_FRAMES = 40
# Validation clips whose poses tests/web/ik_solvers.test.ts reads from the dataset archive at test
# time (the priors never saw them); only their names and frame numbers are committed.
FK_REAL_CLIPS = ("dataset-2_walk-turn-left_", "dataset-2_run_", "dataset-2_raise-up-both-hands_")


def write_fk_golden(cache: Cache, path: Path) -> Path:
    """Pose vectors → local transforms → world positions of a few frames of three synthetic
    clips, and the names and frame numbers of three validation clips for the tests that need
    real poses. No frame of the dataset (CC BY-NC) goes into the fixture."""
    spec = cache.spec
    clips = []
    for seed in FK_GOLDEN_SEEDS:
        poses, root0 = encode(spec, *synthetic_motion(spec.skeleton, FK_SYNTHETIC_FRAMES, seed))
        poses = poses[:: FK_SYNTHETIC_FRAMES // FK_GOLDEN_FRAMES][
            :FK_GOLDEN_FRAMES
        ]  # [6, D]; velocities keep their meaning per frame
        rotations, translations = decode(spec, poses, root0)
        _, positions = forward_kinematics(spec.skeleton.parents, rotations, translations)
        clips.append(
            {
                "name": f"synthetic-seed{seed}",
                "frame_time": 1.0 / 30.0,
                "root0": root0.tolist(),
                "poses": poses.tolist(),
                "local_rotations": rotations.tolist(),
                "local_translations": translations.tolist(),
                "world_positions": positions.tolist(),
            }
        )
    real = []
    for prefix in FK_REAL_CLIPS:
        clip = next(c for c in cache.split("val") if c.name.startswith(prefix))
        stride = max(1, clip.frames // FK_GOLDEN_FRAMES)
        real.append({"file": clip.name, "frames": list(range(0, clip.frames, stride))[:FK_GOLDEN_FRAMES]})
    # Residual editing (pose.residual_edit): the first clip changed by the second's change to the third.
    source, before, after = (np.asarray(c["poses"]) for c in clips)
    residual = {
        "clip": clips[0]["name"],
        "before": clips[1]["name"],
        "after": clips[2]["name"],
        "edited": residual_edit(source, before, after).tolist(),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(
        path,
        {
            "representation": POSE_REPRESENTATION,
            "quaternion_order": QUATERNION_ORDER,
            "clips": clips,
            "residual_edit": residual,
            "validation_clips": real,
        },
        end="",
    )
    return path


def synthetic_motion(skeleton: Skeleton, frames: int = 40, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """A smooth made-up walk-like motion on `skeleton` (not dataset data): the Hips travel
    along +Z and every joint swings sinusoidally around a fixed random rotation."""
    rng = np.random.default_rng(seed)
    joints = len(skeleton.names)
    t = np.arange(frames)[:, None] / 30.0
    base = quat_exp(rng.normal(scale=0.3, size=(joints, 3)))
    base[0] = [1.0, 0.0, 0.0, 0.0]
    # Hips stand the rest pose (spine along +X) upright: rotate +X onto +Y.
    base[1] = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    amplitude = rng.normal(scale=0.4, size=(joints, 3))
    phase = rng.uniform(0, 2 * np.pi, size=(joints, 3))
    swing = quat_exp(amplitude[None] * np.sin(2 * np.pi * 1.2 * t[..., None] + phase[None]))  # [F, J, 4]
    rotations = quat_mul(base[None], swing)
    rotations[:, 0] = [1.0, 0.0, 0.0, 0.0]
    translations = np.broadcast_to(skeleton.offsets, (frames, joints, 3)).copy()
    translations[:, 0] = 0.0
    translations[:, 1] = np.stack(
        [2.0 * np.sin(t[:, 0]), 88.0 + np.sin(2 * np.pi * 2.4 * t[:, 0]), 120.0 * t[:, 0]], axis=-1
    )
    return rotations, translations


def write_synthetic_bvh(skeleton: Skeleton, path: Path) -> Path:
    rotations, translations = synthetic_motion(skeleton)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(write_bvh(local_to_bvh(skeleton, rotations, translations, 1.0 / 30.0)))
    return path
