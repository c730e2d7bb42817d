"""The project's one pose representation (documented in docs/pose-representation.md;
web/src/skeleton/pose.ts implements the same layout).

A pose vector has D = 7 + 3 * (J_rot - 1) numbers per frame; for the dataset's 21
rotating joints D = 67:

  [0]      root height: Hips world y, cm
  [1:3]    root planar velocity (x, z) from this frame to the next, in this frame's
           heading frame, cm per frame
  [3]      heading rate: yaw change to the next frame, radians per frame
  [4:7]    Hips rotation with the heading removed, as exp-map relative to its reference
  [7:67]   the 20 other joints' local rotations, exp-map relative to their references

Every rotation is stored as r = log(ref⁻¹ ⊗ q), so q = ref ⊗ exp(r), where ref is the
training split's mean rotation of that joint (not the rest pose: the upper legs sit more
than 170° from rest, where an exp-map wraps). Heading is the yaw of the pelvis's forward
axis ((UpperLeg_L − UpperLeg_R) × up). A clip keeps its first frame's root transform
(x, z, heading) so a reconstruction lands where the clip was; integrating velocities
and heading rates from there lets generated locomotion travel.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MotionLabError
from .bvh import ROTATION_CHANNELS, Bvh
from .finite import refuse_non_finite
from .quat import (
    AXIS_INDEX,
    quat_exp,
    quat_from_axis_angle,
    quat_from_yaw,
    quat_inv,
    quat_log,
    quat_mean,
    quat_mul,
    quat_rotate,
    quat_to_euler,
)
from .skeleton import ACROSS_JOINTS, HIPS_NAME, ROOT_NAME, Skeleton

POSE_REPRESENTATION = "bn2-expmap-meanref-v1"
QUATERNION_ORDER = "wxyz"
ROOT_FEATURES = 7
ROTATION_START = ROOT_FEATURES - 3  # pose[4:7], the Hips rotation: the first rotation channel
UP = np.array([0.0, 1.0, 0.0])


def rotation_order(channels: list[str]) -> str:
    """'ZXY' for channels [..., 'Zrotation', 'Xrotation', 'Yrotation']."""
    return "".join(c[0] for c in channels if c in ROTATION_CHANNELS)


def bvh_to_local(bvh: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """Local joint rotations [F, J, 4] and translations [F, J, 3] of any BVH: position
    channels replace the OFFSET where present (as three.js's BVHLoader and Blender do)."""
    frames, joints = bvh.num_frames, len(bvh.names)
    rotations = np.zeros((frames, joints, 4))
    rotations[..., 0] = 1.0
    translations = np.broadcast_to(bvh.offsets, (frames, joints, 3)).copy()
    start = bvh.channel_offsets()
    for j, channels in enumerate(bvh.channels):
        columns = {c: start[j] + k for k, c in enumerate(channels)}
        for axis, name in enumerate(("Xposition", "Yposition", "Zposition")):
            if name in columns:
                translations[:, j, axis] = bvh.motion[:, columns[name]]
        order = rotation_order(channels)
        q = rotations[:, j]
        for a in order:  # R = R_first · R_second · R_third, the BVH channel order
            q = quat_mul(q, quat_from_axis_angle(AXIS_INDEX[a], np.radians(bvh.motion[:, columns[f"{a}rotation"]])))
        rotations[:, j] = q
    return rotations, translations


def fold_root(parents: np.ndarray, rotations: np.ndarray, translations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local transforms [F, J, 4] / [F, J, 3] with the root's motion composed into its
    children, the root left at identity and the origin. The pose representation reads the
    Hips as world transforms (joint_Root is a dummy), so a file that moves joint_Root
    instead of, or as well as, Hips keeps its world motion this way."""
    rotations, translations = rotations.copy(), translations.copy()
    root_rot, root_pos = rotations[:, 0].copy(), translations[:, 0].copy()
    for child in np.flatnonzero(parents == 0):
        translations[:, child] = root_pos + quat_rotate(root_rot, translations[:, child])
        rotations[:, child] = quat_mul(root_rot, rotations[:, child])
    rotations[:, 0] = [1.0, 0.0, 0.0, 0.0]
    translations[:, 0] = 0.0
    return rotations, translations


def slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit quaternions [..., 4] the short way round, t [...];
    the formula of web/src/skeleton/resample.ts (linear and renormalised when nearly equal)."""
    dot = (a * b).sum(-1)
    sign = np.where(dot < 0.0, -1.0, 1.0)
    dot = np.minimum(dot * sign, 1.0)
    angle = np.arccos(dot)
    near = dot > 0.9995
    s = np.where(near, 1.0, np.sin(angle))
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * angle) / s)
    wb = np.where(near, t, np.sin(t * angle) / s) * sign
    q = wa[..., None] * a + wb[..., None] * b
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def resample_local(
    rotations: np.ndarray, translations: np.ndarray, frame_time: float, fps: float
) -> tuple[np.ndarray, np.ndarray]:
    """Local transforms sampled every `frame_time` seconds → the same motion at `fps`, frame k
    at time k / fps (web/src/skeleton/resample.ts); the inputs themselves when the rate matches."""
    frames = rotations.shape[0]
    if abs(frame_time * fps - 1.0) < 1e-3 or frames < 2:
        return rotations, translations
    out = int(np.floor((frames - 1) * frame_time * fps + 1e-3)) + 1  # BVH prints frame times to 7 decimals
    x = np.arange(out) / fps / frame_time
    f = np.minimum(frames - 2, np.floor(x).astype(np.int64))
    t = x - f  # [K]
    rot = slerp(rotations[f], rotations[f + 1], np.broadcast_to(t[:, None], (out, rotations.shape[1])))
    pos = translations[f] + t[:, None, None] * (translations[f + 1] - translations[f])
    return rot, pos


def forward_kinematics(
    parents: np.ndarray, rotations: np.ndarray, translations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World rotations [..., J, 4] and positions [..., J, 3] from local ones; parents root-first."""
    world_rot = np.empty_like(rotations)
    world_pos = np.empty_like(translations)
    world_rot[..., 0, :] = rotations[..., 0, :]
    world_pos[..., 0, :] = translations[..., 0, :]
    for j in range(1, len(parents)):
        p = parents[j]
        world_pos[..., j, :] = world_pos[..., p, :] + quat_rotate(world_rot[..., p, :], translations[..., j, :])
        world_rot[..., j, :] = quat_mul(world_rot[..., p, :], rotations[..., j, :])
    return world_rot, world_pos


@dataclass
class PoseSpec:
    """Everything needed to map BVH frames of one skeleton to pose vectors and back."""

    skeleton: Skeleton
    reference: np.ndarray  # [J, 4] reference rotation per joint (joint_Root: identity)

    @property
    def hips(self) -> int:
        return self.skeleton.index(HIPS_NAME)

    @property
    def rotating(self) -> list[int]:
        """Joints below Hips whose rotations fill pose[7:], in skeleton order."""
        return list(range(self.hips + 1, len(self.skeleton.names)))

    @property
    def dim(self) -> int:
        return ROOT_FEATURES + 3 * len(self.rotating)

    def across_local(self) -> np.ndarray:
        left, right = (self.skeleton.index(n) for n in ACROSS_JOINTS)
        return self.skeleton.offsets[left] - self.skeleton.offsets[right]


def read_pose_spec(skeleton_file: Path) -> PoseSpec:
    """The pose representation public/skeleton.json publishes (export/publish.py skeleton_document):
    the dataset skeleton and its mean rotations."""
    doc = json.loads(Path(skeleton_file).read_text())
    return PoseSpec(Skeleton.from_json(doc), np.array(doc["reference_rotations"], dtype=np.float64))


def heading_of(spec_or_skeleton: PoseSpec | Skeleton, hips_world: np.ndarray) -> np.ndarray:
    """Yaw [...] of the pelvis forward axis for world Hips rotations [..., 4]."""
    skeleton = spec_or_skeleton.skeleton if isinstance(spec_or_skeleton, PoseSpec) else spec_or_skeleton
    left, right = (skeleton.index(n) for n in ACROSS_JOINTS)
    across = quat_rotate(hips_world, skeleton.offsets[left] - skeleton.offsets[right])
    forward = np.cross(across, UP)
    return np.arctan2(forward[..., 0], forward[..., 2])


def heading_free_hips(skeleton: Skeleton, rotations: np.ndarray) -> np.ndarray:
    """Hips world rotations [F, 4] with their heading removed (joint_Root is identity)."""
    hips = rotations[:, skeleton.index(HIPS_NAME)]
    return quat_mul(quat_from_yaw(-heading_of(skeleton, hips)), hips)


def fit_reference(skeleton: Skeleton, rotation_sets: list[np.ndarray]) -> np.ndarray:
    """Mean rotation per joint over all frames of the given clips' local rotations [F, J, 4]."""
    stacked = np.concatenate(rotation_sets, axis=0)  # [N, J, 4]
    reference = np.zeros((len(skeleton.names), 4))
    reference[:, 0] = 1.0
    hips = skeleton.index(HIPS_NAME)
    reference[hips] = quat_mean(heading_free_hips(skeleton, stacked))
    for j in range(hips + 1, len(skeleton.names)):
        reference[j] = quat_mean(stacked[:, j])
    return reference


def wrap_angle(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def encode(spec: PoseSpec, rotations: np.ndarray, translations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations [F, J, 4] and translations [F, J, 3] → pose vectors [F, D] and the
    first frame's root transform [3] = (x, z, heading)."""
    hips = spec.hips
    frames = rotations.shape[0]
    hips_rot = rotations[:, hips]  # joint_Root is identity, so local = world
    position = translations[:, hips]  # [F, 3]
    heading = heading_of(spec, hips_rot)  # [F]
    poses = np.zeros((frames, spec.dim))
    poses[:, 0] = position[:, 1]
    if frames > 1:
        step = position[1:] - position[:-1]  # [F-1, 3] world displacement
        step[:, 1] = 0.0
        local_step = quat_rotate(quat_from_yaw(-heading[:-1]), step)
        poses[:-1, 1] = local_step[:, 0]
        poses[:-1, 2] = local_step[:, 2]
        poses[:-1, 3] = wrap_angle(heading[1:] - heading[:-1])
        poses[-1, 1:4] = poses[-2, 1:4]  # the last frame has no successor; repeat the previous
    tilt = quat_mul(quat_from_yaw(-heading), hips_rot)
    poses[:, 4:7] = quat_log(quat_mul(quat_inv(spec.reference[hips]), tilt))
    joints = spec.rotating
    relative = quat_mul(quat_inv(spec.reference[joints]), rotations[:, joints])  # [F, 20, 4]
    poses[:, ROOT_FEATURES:] = quat_log(relative).reshape(frames, -1)  # [F, 20, 3] -> [F, 60]
    root0 = np.array([position[0, 0], position[0, 2], heading[0]])
    return finite_poses(spec, poses, root0)


def residual_edit(clip: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """A clip's pose vectors [..., D] changed by what a model changed, clip ⊕ (after ⊖ before):
    each rotation q ⊗ (q_before⁻¹ ⊗ q_after), the root's height, planar velocity and heading
    rate by their differences. `before` is the model's decode of the clip (its reconstruction),
    `after` its decode of the edit (another code, a transfer), both [..., D]: the clip keeps all
    the model cannot represent and takes only the change. With q = ref ⊗ exp(r) the reference
    cancels, r′ = log(exp(r) ⊗ exp(−r_before) ⊗ exp(r_after)), so no skeleton is needed."""
    out = clip + (after - before)  # the root channels: height, planar velocity, heading rate
    shape = clip.shape[:-1] + (-1, 3)
    r, rb, ra = (x[..., ROTATION_START:].reshape(shape) for x in (clip, before, after))  # [..., 21, 3]
    change = quat_mul(quat_inv(quat_exp(rb)), quat_exp(ra))  # [..., 21, 4]
    out[..., ROTATION_START:] = quat_log(quat_mul(quat_exp(r), change)).reshape(clip.shape[:-1] + (-1,))
    return out


def rotation_offsets(poses: np.ndarray, strength: float = 1.0) -> np.ndarray:
    """A clip's constant per-joint rotation offsets [21, 4], what per-clip calibration (issue 24)
    removes before encoding: each joint's mean rotation over the clip's frames poses [F, D],
    relative to its reference (the training split's mean rotation, so a training clip's offsets
    are near identity), slerped from identity by `strength`. Another performer's rest-pose and
    calibration offsets (a rig's shoulders set lower, a person's feet turned out) sit here —
    and so does a clip's average posture (a crouch), which is why it is restored after decoding."""
    r = poses[:, ROTATION_START:].reshape(len(poses), -1, 3)  # [F, D] -> [F, 21, 3]
    mean = np.stack([quat_mean(q) for q in quat_exp(r).transpose(1, 0, 2)])  # [21, 4]
    return quat_exp(strength * quat_log(mean))


def offset_rotations(poses: np.ndarray, offsets: np.ndarray, inverse: bool = False) -> np.ndarray:
    """poses [..., D] with each joint's rotation q ⊗ o (inverse: q ⊗ o⁻¹), offsets [..., 21, 4]
    broadcast over the frames: offset_rotations(offset_rotations(p, o, inverse=True), o) == p."""
    shape = poses.shape[:-1] + (-1, 3)
    r = poses[..., ROTATION_START:].reshape(shape)  # [..., D] -> [..., 21, 3]
    o = quat_inv(offsets) if inverse else offsets
    out = poses.copy()
    out[..., ROTATION_START:] = quat_log(quat_mul(quat_exp(r), o)).reshape(poses.shape[:-1] + (-1,))
    return out


ROOT_FEATURE_NAMES = ("root height", "root velocity (x)", "root velocity (z)", "heading rate")


def pose_feature(spec: PoseSpec, k: int) -> str:
    """What pose-vector number k holds, in words: 'root height', 'joint Neck (rotation z)'."""
    if k < len(ROOT_FEATURE_NAMES):
        return ROOT_FEATURE_NAMES[k]
    joint = spec.hips if k < ROOT_FEATURES else spec.rotating[(k - ROOT_FEATURES) // 3]
    return f"joint {spec.skeleton.names[joint]} (rotation {'xyz'[(k - len(ROOT_FEATURE_NAMES)) % 3]})"


def finite_poses(
    spec: PoseSpec, poses: np.ndarray, root0: np.ndarray, where: str = "pose vectors"
) -> tuple[np.ndarray, np.ndarray]:
    """Pose vectors [F, D] and root0, unchanged when finite; else a NonFiniteError naming the
    frame (from 1) and the feature: a NaN would flow silently through every model and plot."""
    refuse_non_finite(where, poses, lambda f, k: f"frame {f + 1}, {pose_feature(spec, k)}")
    refuse_non_finite(where, root0, lambda k: f"the first frame's root {('x', 'z', 'heading')[k]}")
    return poses, root0


def integrate_root(poses: np.ndarray, root0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World Hips positions [F, 3] and headings [F] from pose vectors and the first frame's
    (x, z, heading); frame t+1 = frame t + R_yaw(heading_t) · velocity_t."""
    frames = poses.shape[0]
    heading = root0[2] + np.concatenate([[0.0], np.cumsum(poses[:-1, 3])])
    step = np.zeros((frames, 3))
    step[:, 0] = poses[:, 1]
    step[:, 2] = poses[:, 2]
    world_step = quat_rotate(quat_from_yaw(heading), step)
    position = np.zeros((frames, 3))
    position[:, 0] = root0[0] + np.concatenate([[0.0], np.cumsum(world_step[:-1, 0])])
    position[:, 2] = root0[1] + np.concatenate([[0.0], np.cumsum(world_step[:-1, 2])])
    position[:, 1] = poses[:, 0]
    return position, heading


def decode(spec: PoseSpec, poses: np.ndarray, root0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose vectors [F, D] → local rotations [F, J, 4] and translations [F, J, 3]."""
    frames = poses.shape[0]
    skeleton = spec.skeleton
    hips = spec.hips
    position, heading = integrate_root(poses, root0)
    rotations = np.zeros((frames, len(skeleton.names), 4))
    rotations[..., 0] = 1.0
    tilt = quat_mul(spec.reference[hips], quat_exp(poses[:, 4:7]))
    rotations[:, hips] = quat_mul(quat_from_yaw(heading), tilt)
    joints = spec.rotating
    local = quat_exp(poses[:, ROOT_FEATURES:].reshape(frames, len(joints), 3))  # [F, 60] -> [F, 20, 3]
    rotations[:, joints] = quat_mul(spec.reference[joints], local)
    translations = np.broadcast_to(skeleton.offsets, (frames, len(skeleton.names), 3)).copy()
    translations[:, skeleton.index(ROOT_NAME) if ROOT_NAME in skeleton.names else 0] = 0.0
    translations[:, hips] = position
    return rotations, translations


def joint_rotations(spec: PoseSpec, poses: np.ndarray) -> np.ndarray:
    """Hips tilt and the 20 local rotations [..., 21, 4] of pose vectors [..., D]."""
    r = poses[..., 4:].reshape(poses.shape[:-1] + (-1, 3))  # [..., 63] -> [..., 21, 3]
    joints = [spec.hips] + spec.rotating
    return quat_mul(spec.reference[joints], quat_exp(r))


def body_positions(spec: PoseSpec, poses: np.ndarray) -> np.ndarray:
    """Joint positions [F, J, 3] of one pose sequence [F, D] with the root trajectory zeroed,
    so position error measures the body's pose, not the integrated drift."""
    still = poses.copy()
    still[:, 1:4] = 0.0
    _, positions = forward_kinematics(spec.skeleton.parents, *decode(spec, still, np.zeros(3)))
    return positions


def body_error_cm(spec: PoseSpec, truth: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """[N, W] mean joint distance (cm) on each frame of windows `guess` [N, W, D] from `truth`
    [N, W, D], the body in place: the root's height, planar velocity and heading rate are
    taken from `truth` (the evaluation measures them as rows of their own)."""
    n, w, d = truth.shape
    placed = guess.copy()
    placed[..., :4] = truth[..., :4]
    # body_positions zeroes the planar velocity and heading rate, so a frame's joint positions
    # depend on that frame alone: every window goes through it as one sequence.
    distance = np.linalg.norm(
        body_positions(spec, placed.reshape(n * w, d)) - body_positions(spec, truth.reshape(n * w, d)), axis=-1
    )  # [N·W, J]
    return distance.mean(axis=-1).reshape(n, w)  # [N·W] -> [N, W]


def local_to_bvh(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray, frame_time: float) -> Bvh:
    """Local rotations/translations → a Bvh with the skeleton's channels (Euler in their order)."""
    frames = rotations.shape[0]
    columns = []
    for j, channels in enumerate(skeleton.channels):
        order = rotation_order(channels)
        euler = np.degrees(quat_to_euler(rotations[:, j], order)) if len(order) == 3 else None
        for c in channels:
            if c.endswith("position"):
                columns.append(translations[:, j, "XYZ".index(c[0])])
            elif euler is None:
                raise MotionLabError(
                    f"joint {skeleton.names[j]} has {len(order)} rotation channels "
                    f"({' '.join(channels)}); a rotation needs 0 or 3"
                )
            else:
                columns.append(euler[:, order.index(c[0])])
    motion = np.stack(columns, axis=1) if columns else np.zeros((frames, 0))
    offsets = skeleton.offsets.copy()
    return Bvh(
        list(skeleton.names),
        skeleton.parents.copy(),
        offsets,
        [list(c) for c in skeleton.channels],
        {k: v.copy() for k, v in skeleton.end_sites.items()},
        frame_time,
        motion,
    )


def max_reference_angle(spec: PoseSpec, poses: np.ndarray) -> float:
    """Largest rotation angle (radians) away from the reference in pose vectors [F, D];
    an exp-map is continuous only while this stays below π."""
    frames = poses.shape[0]
    rotations = poses[:, 4:].reshape(frames, -1, 3)  # [F, 21, 3]
    return float(np.linalg.norm(rotations, axis=-1).max()) if frames else 0.0
