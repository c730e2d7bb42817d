"""The generalisation benchmark's perturbations: test clips changed the way another
performer's or another capture session's clips of the same motion differ, with settings
fixed here once and recorded in the report. Each lies outside what training augmentation
may use (models/augment.py: offsets ≤ 15°, time scales 0.87-1.15, bone scales 0.95-1.05),
so a recipe cannot pass the benchmark by construction.

  calibration   a constant rotation offset q ← q ⊗ δ of 20-25° on the shoulders, the neck
                and the feet (angles and axes drawn once from a fixed seed, listed below)
  bones ±8 %    a body 8 % larger or smaller: root height and travel scale, rotations do not
  time ×0.8 / ×1.25   the clip replayed in 0.8 or 1.25 times its duration (resampled at 30 fps)

Mirrored clips are not among them: the shipped recipe trains on mirror images (augment.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.pose import ROOT_FEATURES, PoseSpec, decode, encode, resample_local
from ..data.quat import quat_exp, quat_log, quat_mul

CALIBRATION_JOINTS = ("Shoulder_L", "Shoulder_R", "Neck", "Foot_L", "Foot_R")
CALIBRATION_DEG = (20.0, 25.0)
CALIBRATION_SEED = 2018
BONE_SCALES = {"bones +8 %": 1.08, "bones -8 %": 0.92}
TIME_SCALES = {"time x0.8": 0.8, "time x1.25": 1.25}
PERTURBATIONS = ("calibration",) + tuple(BONE_SCALES) + tuple(TIME_SCALES)


@dataclass(frozen=True)
class CalibrationOffset:
    joint: str
    degrees: float
    axis: tuple[float, float, float]  # unit, in the joint's local frame

    def to_dict(self) -> dict:
        return {"joint": self.joint, "degrees": round(self.degrees, 2), "axis": [round(a, 4) for a in self.axis]}


def calibration_offsets() -> list[CalibrationOffset]:
    rng = np.random.default_rng(CALIBRATION_SEED)
    out = []
    for joint in CALIBRATION_JOINTS:
        axis = rng.normal(size=3)
        out.append(CalibrationOffset(joint, float(rng.uniform(*CALIBRATION_DEG)), tuple(axis / np.linalg.norm(axis))))
    return out


def settings() -> dict:
    """What the report records of the benchmark."""
    return {
        "calibration": [o.to_dict() for o in calibration_offsets()],
        "bone_scales": BONE_SCALES,
        "time_scales": TIME_SCALES,
        "mirrored": "not measured: the shipped recipe trains on mirror images",
    }


def offset_clip(spec: PoseSpec, poses: np.ndarray) -> np.ndarray:
    """A clip's pose vectors [F, D] with the calibration offsets: r = log(ref⁻¹ q) becomes
    log(exp(r) ⊗ δ) on each offset joint's three channels."""
    out = poses.copy()
    names = spec.skeleton.names
    for offset in calibration_offsets():
        k = ROOT_FEATURES + 3 * spec.rotating.index(names.index(offset.joint))
        delta = quat_exp(np.radians(offset.degrees) * np.asarray(offset.axis))
        out[:, k : k + 3] = quat_log(quat_mul(quat_exp(poses[:, k : k + 3]), delta))
    return out


def scale_body(poses: np.ndarray, scale: float) -> np.ndarray:
    out = poses.copy()
    out[:, :3] *= scale  # root height and planar travel per frame; rotations and turning unchanged
    return out


def time_scale_clip(
    spec: PoseSpec, poses: np.ndarray, root0: np.ndarray, duration_scale: float, fps: float
) -> np.ndarray:
    """The clip replayed in `duration_scale` times its duration, resampled at `fps`."""
    rotations, translations = decode(spec, poses, root0)
    slowed = resample_local(rotations, translations, duration_scale / fps, fps)
    return encode(spec, *slowed)[0]


def perturb_clip(spec: PoseSpec, name: str, poses: np.ndarray, root0: np.ndarray, fps: float) -> np.ndarray:
    """Clip pose vectors [F, D] under perturbation `name` (one of PERTURBATIONS) → [F', D]."""
    if name == "calibration":
        return offset_clip(spec, poses)
    if name in BONE_SCALES:
        return scale_body(poses, BONE_SCALES[name])
    if name in TIME_SCALES:
        return time_scale_clip(spec, poses, root0, TIME_SCALES[name], fps)
    raise ValueError(f"unknown perturbation {name!r}; expected one of {', '.join(PERTURBATIONS)}")
