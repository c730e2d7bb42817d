"""World-space rotation transfer between a user's skeleton and the dataset's
(web/src/retarget/transfer.ts is the same arithmetic).

Rest-pose alignment. Each mapped dataset joint j gets a bind rotation B_j: the world
rotation j would have if the dataset's performer stood in the source's rest pose (T-pose,
A-pose, whatever the file's zero frame is). It starts from the dataset's mean pose M_j (the
training split's mean rotations, a natural standing pose whose twists are those of real
motion) and swings it so that j's bone points where the source's bone points at rest:

    B_j = S_j ⊗ M_j,   S_j = shortest rotation from M_j's bone direction to the source's
                        (the Hips and Chest also turn about it to match left → right)

Joints without a bone of their own to match (head, hands, toes) take their mapped
ancestor's swing. The source's rest world rotations are identity, so for every frame

    W_j = W_src(j) ⊗ C⁻¹ ⊗ B_j        (C: the yaw turning the source's rest pose to face +z)

puts j's bone along the source's bone, whatever extra joints (twist bones, spine links,
fingers) lie between mapped ones: their rotations are in W_src of the mapped joints below
them. A bone whose source counterpart crosses extra joints is swung once more onto the
source's actual direction. Dataset joints without a counterpart keep their mean local
rotation. The inverse is W_src(s) = W_j ⊗ B_j⁻¹ ⊗ C with extra joints at rest.

Root: the trajectory is scaled by the ratio of leg lengths about the first frame's ground
point, so heading, start point and ground height stay and steps keep their length relative
to the legs; contacts.py then pins the feet during the source's ground contacts.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.bvh import Bvh
from ..data.pose import PoseSpec, forward_kinematics, local_to_bvh, resample_local
from ..data.quat import quat_between, quat_exp, quat_from_yaw, quat_inv, quat_mul, quat_rotate
from ..data.skeleton import HIPS_NAME, Skeleton
from .contacts import detect_contacts, pin_feet
from .names import SIDES, auto_mapping, check_mapping, dataset_joints, require_humanoid
from .source import Frame, Motion, detect_frame, from_dataset_frame, leg_length, to_dataset_frame

UP = np.array([0.0, 1.0, 0.0])
# The bone each dataset joint is aligned by: its first mapped joint of these.
PRIMARY = {"Hips": ("Spine", "Chest", "Neck"), "Spine": ("Chest", "Neck"), "Chest": ("Neck", "Head"), "Neck": ("Head",),
           **{f"{a}_{s}": (f"{b}_{s}",) for s in SIDES for a, b in (
               ("Shoulder", "UpperArm"), ("UpperArm", "LowerArm"), ("LowerArm", "Hand"), ("UpperLeg", "LowerLeg"),
               ("LowerLeg", "Foot"), ("Foot", "Toes"))}}
# Joints whose turn about that bone is set by a left → right pair (the pelvis, the ribcage).
ACROSS = {"Hips": ("UpperLeg_L", "UpperLeg_R"), "Chest": ("UpperArm_L", "UpperArm_R")}


@dataclass
class Plan:
    """Everything the two transfers need, computed once per source skeleton."""
    mapping: dict[str, str]  # dataset joint → source joint
    frame: Frame  # the source file's up axis and units
    source: Skeleton  # the source's hierarchy, in its file's units and axes (for writing back)
    source_offsets: np.ndarray  # [Js, 3] the source's offsets, y up, cm
    facing: np.ndarray  # [4] C
    bind: np.ndarray  # [Jt, 4] B_j (identity where unmapped)
    primary: np.ndarray  # [Jt] int: the child whose bone j is swung onto the source's every frame, or -1
    scale: float  # dataset leg length / source leg length
    origin: np.ndarray  # [3] the clip's first Hips position (y up, cm): the trajectory scales about it
    ground: float  # the clip's floor height (y up, cm), kept
    frame_time: float  # the source's, for writing back
    same_skeleton: bool  # the dataset's joints and hierarchy: rotations are copied

    def mapped(self, target: Skeleton) -> list[tuple[int, int]]:
        """(dataset index, source index) of every mapped joint, in dataset order."""
        index = {n: i for i, n in enumerate(self.source.names)}
        return [(j, index[self.mapping[n]]) for j, n in enumerate(target.names) if n in self.mapping]


def mean_pose_world(spec: PoseSpec) -> tuple[np.ndarray, np.ndarray]:
    """World rotations [Jt, 4] and positions [Jt, 3] of the dataset's mean pose, facing +z at the origin."""
    translations = spec.skeleton.offsets.copy()
    translations[: spec.hips + 1] = 0.0
    return forward_kinematics(spec.skeleton.parents, spec.reference.copy(), translations)


def make_plan(bvh: Bvh, spec: PoseSpec, source_name: str, mapping: dict[str, str] | None = None,
              up: str | None = None, units: str | None = None) -> Plan:
    """The plan for retargeting `bvh`'s skeleton onto `spec`'s; raises MappingError naming
    the limbs it cannot find."""
    target = spec.skeleton
    same = list(bvh.names) == target.names and np.array_equal(bvh.parents, target.parents)
    if mapping is None:
        mapping = {n: n for n in dataset_joints() if n in target.names} if same else \
            auto_mapping(list(bvh.names), bvh.parents.tolist())
    check_mapping(mapping, list(bvh.names), source_name)
    require_humanoid(mapping, source_name)
    raw = Motion.from_bvh(bvh)
    frame = detect_frame(raw, mapping, up, units)
    motion = to_dataset_frame(raw, frame)
    source = Skeleton.from_bvh(bvh)
    scale = _target_leg(spec) / leg_length(motion, mapping)
    bind = np.zeros((len(target.names), 4))
    bind[:, 0] = 1.0
    primary_child = np.full(len(target.names), -1, dtype=np.int64)
    _, world_pos = motion.world()
    hips = motion.names.index(mapping[HIPS_NAME])
    clip = dict(origin=world_pos[0, hips].copy(), ground=ground_height(world_pos), frame_time=bvh.frame_time)
    if same:
        return Plan(mapping, frame, source, motion.offsets, np.array([1.0, 0.0, 0.0, 0.0]), bind, primary_child, scale,
                    same_skeleton=True, **clip)
    rest = motion.rest_positions()
    index = {n: i for i, n in enumerate(motion.names)}
    facing = _facing(rest, index, mapping)
    mean_rot, mean_pos = mean_pose_world(spec)
    swings: dict[str, np.ndarray] = {}
    for j, name in enumerate(target.names):
        if name not in mapping:
            continue
        primary = next((p for p in PRIMARY.get(name, ()) if p in mapping), None)
        if primary is None:
            ancestor = _mapped_parent(target, j, mapping)
            s = swings.get(target.names[ancestor], np.array([1.0, 0.0, 0.0, 0.0])) if ancestor is not None \
                else np.array([1.0, 0.0, 0.0, 0.0])
        else:
            p = target.index(primary)
            along_t = mean_pos[p] - mean_pos[j]
            along_s = quat_rotate(facing, rest[index[mapping[primary]]] - rest[index[mapping[name]]])
            s = quat_between(along_t, along_s)
            pair = ACROSS.get(name)
            if pair is not None and all(n in mapping for n in pair):
                left, right = (target.index(n) for n in pair)
                across_t = quat_rotate(s, mean_pos[left] - mean_pos[right])
                across_s = quat_rotate(facing, rest[index[mapping[pair[0]]]] - rest[index[mapping[pair[1]]]])
                s = quat_mul(_turn_about(along_s, across_t, across_s), s)
            # A bone crossing extra source joints is swung onto the source's direction every frame.
            if pair is None and target.parents[p] == j:
                primary_child[j] = p
        swings[name] = s
        bind[j] = quat_mul(s, mean_rot[j])
    return Plan(mapping, frame, source, motion.offsets, facing, bind, primary_child, scale, same_skeleton=False, **clip)


def _target_leg(spec: PoseSpec) -> float:
    names = spec.skeleton.names
    mapping = {n: n for n in names}
    motion = Motion(names, spec.skeleton.parents, spec.skeleton.offsets, np.zeros((0, len(names), 4)),
                    np.zeros((0, len(names), 3)), 1.0)
    return leg_length(motion, mapping)


def _facing(rest: np.ndarray, index: dict[str, int], mapping: dict[str, str]) -> np.ndarray:
    """The yaw C that turns the source's rest pose to face +z (left → right across the hips)."""
    across = rest[index[mapping["UpperLeg_L"]]] - rest[index[mapping["UpperLeg_R"]]]
    forward = np.cross(across, UP)
    return quat_from_yaw(-np.arctan2(forward[0], forward[2]))


def _turn_about(axis: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation about `axis` taking a's component across the axis onto b's."""
    n = axis / np.linalg.norm(axis)
    a = a - np.dot(a, n) * n
    b = b - np.dot(b, n) * n
    angle = np.arctan2(np.dot(n, np.cross(a, b)), np.dot(a, b))
    return quat_exp(n * angle)


def _mapped_parent(target: Skeleton, j: int, mapping: dict[str, str]) -> int | None:
    p = int(target.parents[j])
    while p >= 0 and target.names[p] not in mapping:
        p = int(target.parents[p])
    return p if p >= 0 else None


def ground_height(world_pos: np.ndarray) -> float:
    """The floor under a clip: its lowest joint over all frames."""
    return float(world_pos[..., 1].min())


def retarget(plan: Plan, spec: PoseSpec, bvh: Bvh, contacts: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The source clip on the dataset skeleton: local rotations [F, Jt, 4] and translations
    [F, Jt, 3] at the source's frame rate (joint_Root at identity and the origin)."""
    target = spec.skeleton
    motion = to_dataset_frame(Motion.from_bvh(bvh), plan.frame)
    src_rot, src_pos = motion.world()  # [F, Js, 4], [F, Js, 3]
    frames = src_rot.shape[0]
    pairs = plan.mapped(target)
    wanted = np.zeros((frames, len(target.names), 4))
    facing_inv = quat_inv(plan.facing)
    for j, s in pairs:
        wanted[:, j] = quat_mul(quat_mul(src_rot[:, s], facing_inv), plan.bind[j])
        p = plan.primary[j]
        if p >= 0:
            current = quat_rotate(wanted[:, j], target.offsets[p])
            source_bone = src_pos[:, _source_index(plan, target.names[p])] - src_pos[:, s]
            wanted[:, j] = quat_mul(quat_between(current, source_bone), wanted[:, j])
    hips_pos = src_pos[:, _source_index(plan, HIPS_NAME)].copy()  # [F, 3]
    hips_pos[:, [0, 2]] = plan.origin[[0, 2]] + plan.scale * (hips_pos[:, [0, 2]] - plan.origin[[0, 2]])
    hips_pos[:, 1] = plan.ground + plan.scale * (hips_pos[:, 1] - plan.ground)
    mapped = np.zeros(len(target.names), dtype=bool)
    mapped[[j for j, _ in pairs]] = True
    world_rot = _compose(target, spec.reference, wanted, mapped, frames)
    if contacts:
        feet = src_pos[:, [_source_index(plan, f"Foot_{s}") for s in SIDES]]  # [F, 2, 3]
        found = detect_contacts(feet, motion.frame_time)
        legs = [tuple(target.index(f"{part}_{s}") for part in ("UpperLeg", "LowerLeg", "Foot")) for s in SIDES]
        pin_feet(target, world_rot, hips_pos, legs, found, motion.frame_time, mean_pose_world(spec)[0])
    return _locals(target, world_rot, hips_pos, spec.hips)


def _source_index(plan: Plan, joint: str) -> int:
    return plan.source.names.index(plan.mapping[joint])


def _compose(target: Skeleton, reference: np.ndarray, wanted: np.ndarray, mapped: np.ndarray, frames: int) -> np.ndarray:
    """World rotations [F, Jt, 4]: the wanted ones where mapped, the parent's ⊗ the mean local elsewhere."""
    world = np.zeros((frames, len(target.names), 4))
    world[:, 0] = [1.0, 0.0, 0.0, 0.0]
    for j in range(1, len(target.names)):
        world[:, j] = wanted[:, j] if mapped[j] else quat_mul(world[:, target.parents[j]], reference[j])
    return world


def _locals(target: Skeleton, world_rot: np.ndarray, hips_pos: np.ndarray, hips: int) -> tuple[np.ndarray, np.ndarray]:
    frames = world_rot.shape[0]
    rotations = world_rot.copy()
    for j in range(1, len(target.names)):
        rotations[:, j] = quat_mul(quat_inv(world_rot[:, target.parents[j]]), world_rot[:, j])
    translations = np.broadcast_to(target.offsets, (frames, len(target.names), 3)).copy()
    translations[:, :hips] = 0.0
    translations[:, hips] = hips_pos
    return rotations, translations


def unretarget(plan: Plan, spec: PoseSpec, rotations: np.ndarray, translations: np.ndarray, frame_time: float) -> Bvh:
    """Dataset-skeleton motion (local transforms, any frame rate) back on the source's skeleton,
    in its units, up axis and frame rate; the trajectory's scaling is undone about the same
    origin and floor."""
    target = spec.skeleton
    world_rot, world_pos = forward_kinematics(target.parents, rotations, translations)
    frames = world_rot.shape[0]
    names, parents = plan.source.names, plan.source.parents
    wanted = np.zeros((frames, len(names), 4))
    mapped = np.zeros(len(names), dtype=bool)
    for j, s in plan.mapped(target):
        wanted[:, s] = quat_mul(quat_mul(world_rot[:, j], quat_inv(plan.bind[j])), plan.facing)
        mapped[s] = True
    src_world = np.zeros((frames, len(names), 4))
    local = np.zeros((frames, len(names), 4))
    for s in range(len(names)):
        parent_rot = src_world[:, parents[s]] if parents[s] >= 0 else np.array([1.0, 0.0, 0.0, 0.0])
        local[:, s] = quat_mul(quat_inv(parent_rot), wanted[:, s]) if mapped[s] else [1.0, 0.0, 0.0, 0.0]
        src_world[:, s] = quat_mul(parent_rot, local[:, s])
    hips = _source_index(plan, HIPS_NAME)
    position = world_pos[:, spec.hips].copy()
    position[:, [0, 2]] = plan.origin[[0, 2]] + (position[:, [0, 2]] - plan.origin[[0, 2]]) / plan.scale
    position[:, 1] = plan.ground + (position[:, 1] - plan.ground) / plan.scale
    trans = np.broadcast_to(plan.source_offsets, (frames, len(names), 3)).copy()
    _, rest_pos = forward_kinematics(parents, local, trans)
    parent = parents[hips]
    if parent >= 0:  # extra joints above the Hips (a dummy root) stay at rest: undo them
        trans[:, hips] = quat_rotate(quat_inv(src_world[:, parent]), position - rest_pos[:, parent])
    else:
        trans[:, hips] = position
    back = from_dataset_frame(Motion(list(names), parents, plan.source_offsets, local, trans, frame_time), plan.frame)
    rot, pos = resample_local(back.rotations, back.translations, frame_time, 1.0 / plan.frame_time)
    return local_to_bvh(plan.source, rot, pos, plan.frame_time)
