"""World-space rotation transfer between a user's skeleton and the dataset's
(web/src/retarget/transfer.ts is the same arithmetic).

Rest-pose alignment. Each mapped dataset joint j gets a bind rotation B_j: the world
rotation j would have if the dataset's performer stood in the source's rest pose (T-pose,
A-pose, whatever the file's zero frame is; for a rest pose that does not stand, the clip's
first frame that does, source.reference_pose). It starts from the dataset's mean pose M_j (the
training split's mean rotations, a natural standing pose whose twists are those of real
motion) and swings it so that j's bone points where the source's bone points at rest:

    B_j = S_j ⊗ M_j,   S_j = shortest rotation from M_j's bone direction to the source's
                        (the Hips and Chest also turn about it to match left → right)

Joints without a bone of their own to match (head, hands, toes) take their mapped
ancestor's swing. A source bone of no length (a CMU conversion's Neck sitting on its Spine1,
Blender's spine on its pelvis) has no direction of its own: it is taken at rest from the
next mapped joint down the chain that lies elsewhere (so chains of zero-length joints fold)
and turns with its joint; a forearm without a hand joint points along its End Site, the
wrist (`source_bones`). The source's rest world rotations are identity, so for every frame

    W_j = W_src(j) ⊗ C⁻¹ ⊗ B_j        (C: the yaw turning the source's rest pose to face +z)

puts j's bone along the source's bone, whatever extra joints (twist bones, spine links,
fingers) lie between mapped ones: their rotations are in W_src of the mapped joints below
them. A bone whose source counterpart crosses extra joints is swung once more onto the
source's actual direction. Dataset joints without a counterpart keep their mean local
rotation. The inverse is W_src(s) = W_j ⊗ B_j⁻¹ ⊗ C with extra joints at rest (in the
reference pose, where the rig is aligned in one).

Root: the trajectory is scaled by the ratio of leg lengths about the first frame's ground
point, so heading, start point and ground height stay and steps keep their length relative
to the legs; contacts.py then pins the feet during the source's ground contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.bvh import Bvh, finite_bvh
from ..data.finite import finite_local
from ..data.pose import PoseSpec, forward_kinematics, local_to_bvh, resample_local
from ..data.quat import quat_between, quat_exp, quat_from_yaw, quat_inv, quat_mul, quat_rotate
from ..data.skeleton import HIPS_NAME, Skeleton
from .contacts import detect_contacts, pin_feet
from .names import SIDES, auto_mapping, check_mapping, dataset_joints, handless_sides, require_humanoid
from .source import (
    Frame,
    Motion,
    detect_frame,
    from_dataset_frame,
    leg_length,
    reference_pose,
    rerest,
    to_dataset_frame,
)

UP = np.array([0.0, 1.0, 0.0])
# The bone each dataset joint is aligned by: its first mapped joint of these.
PRIMARY = {
    "Hips": ("Spine", "Chest", "Neck"),
    "Spine": ("Chest", "Neck"),
    "Chest": ("Neck", "Head"),
    "Neck": ("Head",),
    **{
        f"{a}_{s}": (f"{b}_{s}",)
        for s in SIDES
        for a, b in (
            ("Shoulder", "UpperArm"),
            ("UpperArm", "LowerArm"),
            ("LowerArm", "Hand"),
            ("UpperLeg", "LowerLeg"),
            ("LowerLeg", "Foot"),
            ("Foot", "Toes"),
        )
    },
}
# Joints whose turn about that bone is set by a left → right pair (the pelvis, the ribcage).
ACROSS = {"Hips": ("UpperLeg_L", "UpperLeg_R"), "Chest": ("UpperArm_L", "UpperArm_R")}
SHORTEST = 1e-6  # of the source's leg: a bone shorter than this has no direction


@dataclass(frozen=True)
class Bone:
    """The source's counterpart of a mapped dataset joint's bone: it ends at a point fixed in a
    source joint's frame."""

    child: str  # the dataset joint whose offset is the bone
    end: int  # the source joint carrying the bone's far end: the next mapped one, or the joint's own
    tip: np.ndarray  # [3] the far end in `end`'s frame (zero for a joint)


def _first_mapped(joints: tuple[str, ...], mapping: dict[str, str]) -> str | None:
    return next((p for p in joints if p in mapping), None)


def source_bones(
    mapping: dict[str, str],
    names: list[str],
    parents: np.ndarray,
    offsets: np.ndarray,
    end_sites: dict[int, np.ndarray],
    handless: list[str],
    shortest: float,
) -> dict[str, Bone]:
    """The bone of each mapped dataset joint that has one, from the source's rest pose
    (`offsets` [Js, 3] and `end_sites` in one frame). It runs to the source joint of the
    joint's first mapped PRIMARY joint. Where that joint lies within `shortest` of it, the
    positions cannot tell the bone's direction in any frame: the bone is fixed in the joint's
    own frame, pointing where the next mapped joint down the PRIMARY chain that lies elsewhere
    is at rest (chains of zero-length joints fold); a forearm of a `handless` side is fixed
    the same way along its End Site, the wrist. A joint with nothing elsewhere has no bone."""
    rest = forward_kinematics(parents, np.tile([1.0, 0.0, 0.0, 0.0], (len(names), 1)), offsets)[1]  # [Js, 3]
    index = {n: i for i, n in enumerate(names)}
    bones = {}
    for joint, source in mapping.items():
        s = index[source]
        child = along = _first_mapped(PRIMARY.get(joint, ()), mapping)
        while along is not None and np.linalg.norm(rest[index[mapping[along]]] - rest[s]) < shortest:
            along = _first_mapped(PRIMARY.get(along, ()), mapping)
        site = end_sites.get(s)
        if along == child and child is not None:
            bones[joint] = Bone(child, index[mapping[child]], np.zeros(3))
        elif along is not None and child is not None:  # along starts at child: one set means both are
            bones[joint] = Bone(child, s, rest[index[mapping[along]]] - rest[s])
        elif (
            joint[:-2] == "LowerArm" and joint[-1] in handless and site is not None and np.linalg.norm(site) >= shortest
        ):
            bones[joint] = Bone(f"Hand_{joint[-1]}", s, site.copy())
    return bones


@dataclass
class Plan:
    """Everything the two transfers need, computed once per source skeleton."""

    mapping: dict[str, str]  # dataset joint → source joint
    frame: Frame  # the source file's up axis and units
    source: Skeleton  # the source's hierarchy, in its file's units and axes (for writing back)
    source_offsets: np.ndarray  # [Js, 3] the source's offsets, y up, cm, turned by `reference`
    facing: np.ndarray  # [4] C
    bind: np.ndarray  # [Jt, 4] B_j (identity where unmapped)
    reference: (
        np.ndarray | None
    )  # [Js, 4] world rotations (y up) of the pose the rig is aligned in, None for its rest pose
    reference_frame: int  # that pose's frame of the clip, or -1 for the rest pose
    bone_child: np.ndarray  # [Jt] int: the dataset child whose offset is j's bone (source_bones), or -1
    bone_end: np.ndarray  # [Jt] int: the source joint carrying the far end of the source's bone, or -1
    bone_tip: np.ndarray  # [Jt, 3] that far end in bone_end's frame (y up, cm): zero, or an End Site
    swung: np.ndarray  # [Jt] bool: j's bone is swung onto the source's every frame
    shortest: float  # cm: a source bone shorter than this has no direction
    handless: list[str]  # the sides without hand joints, whose forearm's End Site is the wrist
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


def make_plan(
    bvh: Bvh,
    spec: PoseSpec,
    source_name: str,
    mapping: dict[str, str] | None = None,
    up: str | None = None,
    units: str | None = None,
) -> Plan:
    """The plan for retargeting `bvh`'s skeleton onto `spec`'s; raises MappingError naming
    the limbs it cannot find."""
    target = spec.skeleton
    same = list(bvh.names) == target.names and np.array_equal(bvh.parents, target.parents)
    if mapping is None:
        mapping = (
            {n: n for n in dataset_joints() if n in target.names}
            if same
            else auto_mapping(list(bvh.names), bvh.parents.tolist())
        )
    check_mapping(mapping, list(bvh.names), source_name)
    handless = handless_sides(mapping, list(bvh.names), bvh.parents.tolist())
    require_humanoid(mapping, source_name, handless)
    raw = Motion.from_bvh(bvh)
    frame = detect_frame(raw, mapping, up, units)
    upright = to_dataset_frame(raw, frame)
    found = None if same else reference_pose(upright, mapping)  # the same skeleton copies rotations: no bind
    reference = None if found is None else found[1]
    motion = upright if reference is None else rerest(upright, reference)
    source = Skeleton.from_bvh(bvh)
    leg = leg_length(motion, mapping)
    scale = _target_leg(spec) / leg
    jt = len(target.names)
    bind = np.zeros((jt, 4))
    bind[:, 0] = 1.0
    sites = {j: frame.scale * quat_rotate(frame.rotation, v) for j, v in bvh.end_sites.items()}
    if reference is not None:
        sites = {j: quat_rotate(reference[j], v) for j, v in sites.items()}
    bones = source_bones(mapping, motion.names, motion.parents, motion.offsets, sites, handless, SHORTEST * leg)
    bone_child, bone_end, bone_tip = np.full(jt, -1, dtype=np.int64), np.full(jt, -1, dtype=np.int64), np.zeros((jt, 3))
    for name, bone in bones.items():
        j = target.index(name)
        bone_child[j], bone_end[j], bone_tip[j] = target.index(bone.child), bone.end, bone.tip
    _, world_pos = motion.world()
    hips = motion.names.index(mapping[HIPS_NAME])
    swung = np.zeros(jt, dtype=bool)
    common = dict(
        mapping=mapping,
        frame=frame,
        source=source,
        source_offsets=motion.offsets,
        bind=bind,
        reference=reference,
        reference_frame=-1 if found is None else found[0],
        bone_child=bone_child,
        bone_end=bone_end,
        bone_tip=bone_tip,
        swung=swung,
        shortest=SHORTEST * leg,
        handless=handless,
        scale=scale,
        origin=world_pos[0, hips].copy(),
        ground=ground_height(world_pos),
        frame_time=bvh.frame_time,
    )
    if same:
        return Plan(facing=np.array([1.0, 0.0, 0.0, 0.0]), same_skeleton=True, **common)
    rest = motion.rest_positions()
    index = {n: i for i, n in enumerate(motion.names)}
    facing = _facing(rest, index, mapping)
    mean_rot, mean_pos = mean_pose_world(spec)
    swings: dict[str, np.ndarray] = {}
    for j, name in enumerate(target.names):
        if name not in mapping:
            continue
        if name not in bones:
            ancestor = _mapped_parent(target, j, mapping)
            s = (
                swings.get(target.names[ancestor], np.array([1.0, 0.0, 0.0, 0.0]))
                if ancestor is not None
                else np.array([1.0, 0.0, 0.0, 0.0])
            )
        else:
            p = bone_child[j]
            along_t = mean_pos[p] - mean_pos[j]
            along_s = quat_rotate(facing, rest[bone_end[j]] + bone_tip[j] - rest[index[mapping[name]]])
            s = quat_between(along_t, along_s)
            pair = ACROSS.get(name)
            if pair is not None and all(n in mapping for n in pair):
                left, right = (target.index(n) for n in pair)
                across_t = quat_rotate(s, mean_pos[left] - mean_pos[right])
                across_s = quat_rotate(facing, rest[index[mapping[pair[0]]]] - rest[index[mapping[pair[1]]]])
                s = quat_mul(_turn_about(along_s, across_t, across_s), s)
            # A bone to another source joint, crossing extra ones, is swung onto its direction every frame.
            swung[j] = pair is None and target.parents[p] == j and bone_end[j] != index[mapping[name]]
        swings[name] = s
        bind[j] = quat_mul(s, mean_rot[j])
    return Plan(facing=facing, same_skeleton=False, **common)


def plan_notes(plan: Plan, target: Skeleton) -> list[str]:
    """What the plan makes of the source beyond the mapping, for the report: a rest pose that
    does not stand, bones of no length, a rig without hand joints."""
    notes = []
    if plan.reference is not None:
        notes.append(
            f"the rest pose does not stand (its feet are not below its hips): aligned in frame "
            f"{plan.reference_frame + 1}, the first that does"
        )
    folded = [
        f"{n} ({plan.mapping[target.names[plan.bone_child[j]]]} on {plan.mapping[n]})"
        for j, n in enumerate(target.names)
        if plan.bone_child[j] >= 0
        and target.names[plan.bone_child[j]] in plan.mapping
        and plan.source.names[plan.bone_end[j]] == plan.mapping[n]
    ]
    if folded:
        notes.append(
            f"bones of no length, turned with their joint towards the next joint elsewhere: {', '.join(folded)}"
        )
    if plan.handless:
        sides = " and ".join({"L": "left", "R": "right"}[s] for s in plan.handless)
        notes.append(
            f"no hand joints ({sides}): the forearm's end site is the wrist, the hand is held at the training mean"
        )
    return notes


def _target_leg(spec: PoseSpec) -> float:
    names = spec.skeleton.names
    mapping = {n: n for n in names}
    motion = Motion(
        names,
        spec.skeleton.parents,
        spec.skeleton.offsets,
        np.zeros((0, len(names), 4)),
        np.zeros((0, len(names), 3)),
        1.0,
    )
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
    motion = source_motion(plan, bvh)
    src_rot, src_pos = motion.world()  # [F, Js, 4], [F, Js, 3]
    frames = src_rot.shape[0]
    pairs = plan.mapped(target)
    wanted = np.zeros((frames, len(target.names), 4))
    facing_inv = quat_inv(plan.facing)
    for j, s in pairs:
        wanted[:, j] = quat_mul(quat_mul(src_rot[:, s], facing_inv), plan.bind[j])
        if plan.swung[j]:
            current = quat_rotate(wanted[:, j], target.offsets[plan.bone_child[j]])
            wanted[:, j] = quat_mul(
                _swing(current, source_bone(plan, src_rot, src_pos, j, s), plan.shortest), wanted[:, j]
            )
    hips_pos = src_pos[:, _source_index(plan, HIPS_NAME)].copy()  # [F, 3]
    hips_pos[:, [0, 2]] = plan.origin[[0, 2]] + plan.scale * (hips_pos[:, [0, 2]] - plan.origin[[0, 2]])
    hips_pos[:, 1] = plan.ground + plan.scale * (hips_pos[:, 1] - plan.ground)
    mapped = np.zeros(len(target.names), dtype=bool)
    mapped[[j for j, _ in pairs]] = True
    world_rot = _compose(target, spec.reference, wanted, mapped, frames)
    if contacts:
        feet = src_pos[:, [_source_index(plan, f"Foot_{s}") for s in SIDES]]  # [F, 2, 3]
        found = detect_contacts(feet, motion.frame_time)
        legs = [
            (target.index(f"UpperLeg_{s}"), target.index(f"LowerLeg_{s}"), target.index(f"Foot_{s}")) for s in SIDES
        ]
        pin_feet(target, world_rot, hips_pos, legs, found, motion.frame_time, mean_pose_world(spec)[0])
    return finite_local(target.names, *_locals(target, world_rot, hips_pos, spec.hips), "retargeted clip")


def source_motion(plan: Plan, bvh: Bvh) -> Motion:
    """A clip of the plan's source skeleton as the plan reads it: y up, cm, rested in the plan's reference pose."""
    motion = to_dataset_frame(Motion.from_bvh(bvh), plan.frame)
    return motion if plan.reference is None else rerest(motion, plan.reference)


def source_bone(plan: Plan, src_rot: np.ndarray, src_pos: np.ndarray, j: int, s: int) -> np.ndarray:
    """[F, 3] the source's bone of dataset joint j (mapped to source joint s) every frame, from
    world rotations [F, Js, 4] and positions [F, Js, 3] (y up, cm)."""
    end = plan.bone_end[j]
    return src_pos[:, end] + quat_rotate(src_rot[:, end], plan.bone_tip[j]) - src_pos[:, s]


def _swing(current: np.ndarray, wanted: np.ndarray, shortest: float) -> np.ndarray:
    """[F, 4] the shortest rotations taking `current` [F, 3] onto `wanted` [F, 3]; none in a frame
    where `wanted` is shorter than `shortest` (a bone that has no direction there)."""
    has_length = np.linalg.norm(wanted, axis=-1) >= shortest
    q = quat_between(current, np.where(has_length[:, None], wanted, current))
    return np.where(has_length[:, None], q, np.array([1.0, 0.0, 0.0, 0.0]))


def _source_index(plan: Plan, joint: str) -> int:
    return plan.source.names.index(plan.mapping[joint])


def _compose(
    target: Skeleton, reference: np.ndarray, wanted: np.ndarray, mapped: np.ndarray, frames: int
) -> np.ndarray:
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
    back = Motion(list(names), parents, plan.source_offsets, local, trans, frame_time)
    if plan.reference is not None:  # extra joints then stand as in the reference pose
        back = rerest(back, quat_inv(plan.reference))
    back = from_dataset_frame(back, plan.frame)
    rot, pos = resample_local(back.rotations, back.translations, frame_time, 1.0 / plan.frame_time)
    return finite_bvh(local_to_bvh(plan.source, rot, pos, plan.frame_time), "clip back on the source skeleton")
