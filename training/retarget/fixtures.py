"""Source skeletons the project writes itself, and their motion (never dataset files).

Nine skeletons a user might bring: Mixamo-named in a T-pose; CMU-named with extra joints
(hip joints, a lower back, a second neck link, fingers) facing +x; Poser-named in an
A-pose with a rotation-only root at 120 fps and mixed rotation orders; HumanIK-named with
twist bones, z up, in metres; the dataset's own skeleton with every bone 5 % longer or
shorter; CMU's MotionBuilder conversion in inches, its hip joints, lower back, neck,
shoulders and thumbs at OFFSET 0 0 0; Character Creator's, its every bone along +y at rest,
with twist, share, rib and breast bones at 60 fps; Blender's basic one in an A-pose without
hand joints (the forearm's End Site is the wrist) and its spine on the pelvis, z up, in
metres at 24 fps; a Rigify-named one with hands and toes and a rotation-only root. Their
motion is built from motion of the dataset skeleton by this module's own rule, not by the
retargeter: every source bone points along the dataset bone it stands for (world-space
directions copied down the hierarchy by FK, each joint turned by the shortest rotation from
where its parent carries it), the pelvis and ribcage also turn to match the left → right
line, joints without a bone of their own follow their parent, and the Hips travel the
dataset's path scaled by the ratio of leg lengths. A bone of no length points the way the
retargeter reads it (transfer.source_bones): towards the next mapped joint that lies
elsewhere; a skeleton whose rest pose does not stand is moved from the dataset's mean pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..data.bvh import Bvh, write_bvh
from ..data.pose import PoseSpec, forward_kinematics, local_to_bvh, resample_local
from ..data.quat import quat_between, quat_exp, quat_from_yaw, quat_inv, quat_mul, quat_rotate
from ..data.skeleton import Skeleton
from ..jsonio import write_json
from .names import auto_mapping, handless_sides, mapped_ancestor
from .source import Frame, Motion, from_dataset_frame, leg_length, rerest, stands
from .transfer import ACROSS, SHORTEST, _turn_about, source_bones

ZXY = ["Zrotation", "Xrotation", "Yrotation"]
ZYX = ["Zrotation", "Yrotation", "Xrotation"]
POSITION = ["Xposition", "Yposition", "Zposition"]
ZERO = (0.0, 0.0, 0.0)


def _mirror(joints: list[tuple], left: str, right: str) -> list[tuple]:
    """Right-side copies of left-side joints (name, parent, offset[, End Site]): names swapped, x mirrored."""
    return [
        (name.replace(left, right, 1), parent.replace(left, right, 1), *((-v[0], v[1], v[2]) for v in vectors))
        for name, parent, *vectors in joints
    ]


def _arm(prefix: str, names: tuple[str, ...], chest: str, down_deg: float, extra: Sequence[tuple] = ()) -> list[tuple]:
    """A left arm hanging `down_deg` below horizontal (0: T-pose, 45: A-pose)."""
    d = np.radians(down_deg)
    along = np.array([np.cos(d), -np.sin(d), 0.0])
    collar, upper, lower, hand = (prefix + n for n in names)
    return [
        (collar, chest, (5.0, 10.0, 0.0)),
        (upper, collar, tuple(12.0 * along)),
        (lower, upper, tuple(27.0 * along)),
        (hand, lower, tuple(24.0 * along)),
        *extra,
    ]


def _leg(prefix: str, names: tuple[str, ...], hips: str, top: tuple) -> list[tuple]:
    thigh, shin, foot, toe = (prefix + n for n in names)
    return [
        (thigh, hips, top),
        (shin, thigh, (0.0, -42.0, 0.0)),
        (foot, shin, (0.0, -41.0, 0.0)),
        (toe, foot, (0.0, -7.0, 12.0)),
    ]


def mixamo() -> list[tuple]:
    p = "mixamorig:"
    spine = [
        (p + "Hips", "", (0.0, 98.0, 0.0)),
        (p + "Spine", p + "Hips", (0.0, 10.0, 0.0)),
        (p + "Spine1", p + "Spine", (0.0, 12.0, 0.0)),
        (p + "Spine2", p + "Spine1", (0.0, 13.0, 0.0)),
        (p + "Neck", p + "Spine2", (0.0, 15.0, 0.0)),
        (p + "Head", p + "Neck", (0.0, 10.0, 0.0)),
        (p + "HeadTop_End", p + "Head", (0.0, 18.0, 0.0)),
    ]
    arm = _arm(
        p + "Left",
        ("Shoulder", "Arm", "ForeArm", "Hand"),
        p + "Spine2",
        0.0,
        [(p + "LeftHandIndex1", p + "LeftHand", (9.0, 0.0, 1.0))],
    )
    leg = _leg(p + "Left", ("UpLeg", "Leg", "Foot", "ToeBase"), p + "Hips", (9.0, -6.0, 0.0))
    return spine + arm + _mirror(arm, "Left", "Right") + leg + _mirror(leg, "Left", "Right")


def cmu() -> list[tuple]:
    spine = [
        ("Hips", "", (0.0, 96.0, 0.0)),
        ("LowerBack", "Hips", (0.0, 5.0, 0.0)),
        ("Spine", "LowerBack", (0.0, 9.0, 0.0)),
        ("Spine1", "Spine", (0.0, 12.0, 0.0)),
        ("Neck", "Spine1", (0.0, 14.0, 0.0)),
        ("Neck1", "Neck", (0.0, 4.0, 0.0)),
        ("Head", "Neck1", (0.0, 7.0, 0.0)),
    ]
    arm = _arm(
        "Left",
        ("Shoulder", "Arm", "ForeArm", "Hand"),
        "Spine1",
        0.0,
        [
            ("LeftFingerBase", "LeftHand", (5.0, 0.0, 0.0)),
            ("LeftHandIndex1", "LeftFingerBase", (3.0, 0.0, 0.0)),
            ("LThumb", "LeftHand", (2.0, 0.0, 3.0)),
        ],
    )
    leg = [("LHipJoint", "Hips", (5.0, -3.0, 0.0))] + _leg(
        "Left", ("UpLeg", "Leg", "Foot", "ToeBase"), "LHipJoint", (4.0, -4.0, 0.0)
    )
    right_arm = [
        (n.replace("Left", "Right").replace("LThumb", "RThumb"), pa.replace("Left", "Right"), (-o[0], o[1], o[2]))
        for n, pa, o in arm
    ]
    right_leg = [
        (
            n.replace("Left", "Right").replace("LHip", "RHip"),
            pa.replace("Left", "Right").replace("LHip", "RHip"),
            (-o[0], o[1], o[2]),
        )
        for n, pa, o in leg
    ]
    return spine + arm + right_arm + leg + right_leg


def poser() -> list[tuple]:
    spine = [
        ("hip", "", (0.0, 95.0, 0.0)),
        ("abdomen", "hip", (0.0, 8.0, -1.0)),
        ("chest", "abdomen", (0.0, 17.0, 1.0)),
        ("neck", "chest", (0.0, 20.0, -1.0)),
        ("head", "neck", (0.0, 8.0, 1.0)),
    ]
    arm = _arm("l", ("Collar", "Shldr", "ForeArm", "Hand"), "chest", 45.0)
    leg = _leg("l", ("Thigh", "Shin", "Foot", "Toe"), "hip", (8.0, -5.0, 0.0))
    return spine + arm + _mirror(arm, "l", "r") + leg + _mirror(leg, "l", "r")


def humanik() -> list[tuple]:
    spine = [
        ("Hips", "", (0.0, 97.0, 0.0)),
        ("Spine", "Hips", (0.0, 9.0, 0.0)),
        ("Spine1", "Spine", (0.0, 10.0, 0.0)),
        ("Spine2", "Spine1", (0.0, 11.0, 0.0)),
        ("Spine3", "Spine2", (0.0, 10.0, 0.0)),
        ("Neck", "Spine3", (0.0, 10.0, 0.0)),
        ("Head", "Neck", (0.0, 9.0, 0.0)),
    ]
    arm = [
        ("LeftShoulder", "Spine3", (5.0, 8.0, 0.0)),
        ("LeftArm", "LeftShoulder", (13.0, 0.0, 0.0)),
        ("LeftArmRoll", "LeftArm", (14.0, 0.0, 0.0)),
        ("LeftForeArm", "LeftArmRoll", (14.0, 0.0, 0.0)),
        ("LeftForeArmRoll", "LeftForeArm", (12.0, 0.0, 0.0)),
        ("LeftHand", "LeftForeArmRoll", (12.0, 0.0, 0.0)),
    ]
    leg = _leg("Left", ("UpLeg", "Leg", "Foot", "ToeBase"), "Hips", (9.0, -7.0, 0.0))
    return spine + arm + _mirror(arm, "Left", "Right") + leg + _mirror(leg, "Left", "Right")


def cmu_zero_offsets() -> list[tuple]:
    """CMU's MotionBuilder conversion: its hip joints, lower back, neck, shoulders and thumbs sit
    on their parents (OFFSET 0 0 0), so the Chest's bone runs on to the Head."""
    spine = [
        ("Hips", "", (0.0, 96.0, 0.0)),
        ("LowerBack", "Hips", ZERO),
        ("Spine", "LowerBack", (0.0, 11.0, 0.0)),
        ("Spine1", "Spine", (0.0, 13.0, 0.0)),
        ("Neck", "Spine1", ZERO),
        ("Neck1", "Neck", (0.0, 14.0, 0.0)),
        ("Head", "Neck1", (0.0, 9.0, 0.0)),
    ]
    arm = [
        ("LeftShoulder", "Spine1", ZERO),
        ("LeftArm", "LeftShoulder", (16.0, 9.0, 0.0)),
        ("LeftForeArm", "LeftArm", (27.0, 0.0, 0.0)),
        ("LeftHand", "LeftForeArm", (24.0, 0.0, 0.0)),
        ("LeftFingerBase", "LeftHand", (5.0, 0.0, 0.0)),
        ("LeftHandIndex1", "LeftFingerBase", (3.0, 0.0, 0.0)),
        ("LThumb", "LeftHand", ZERO, (2.0, 0.0, 3.0)),
    ]
    leg = [("LHipJoint", "Hips", ZERO)] + _leg(
        "Left", ("UpLeg", "Leg", "Foot", "ToeBase"), "LHipJoint", (9.0, -7.0, 0.0)
    )
    right = [
        (n.replace("LThumb", "RThumb").replace("LHip", "RHip"), pa.replace("LHip", "RHip"), *v)
        for n, pa, *v in _mirror(arm + leg, "Left", "Right")
    ]
    return spine + arm + leg + right


def character_creator() -> list[tuple]:
    """Reallusion Character Creator's: `CC_Base_` names, every bone along +y at rest (the legs and
    arms point up), the legs below a Pelvis on the Hip, the neck two twist links, and twist,
    share, rib and breast bones beside the limbs. The extra links inside a chain (Spine01,
    NeckTwist02) lie in line at rest, as the round trip's goal needs: the inverse writes them
    at rest."""
    p = "CC_Base_"
    spine = [
        (p + "Hip", "", (0.0, 100.0, 0.0)),
        (p + "Pelvis", p + "Hip", ZERO),
        (p + "Waist", p + "Hip", (0.0, 8.0, 1.4)),
        (p + "Spine01", p + "Waist", (0.0, 5.0, -0.6)),
        (p + "Spine02", p + "Spine01", (0.0, 15.0, -1.8)),
        (p + "NeckTwist01", p + "Spine02", (0.0, 25.0, -0.1)),
        (p + "NeckTwist02", p + "NeckTwist01", (0.0, 4.0, 0.3)),
        (p + "Head", p + "NeckTwist02", (0.0, 4.0, 0.3), (0.0, 18.0, 0.0)),
    ]
    side = p + "L_"
    arm = [
        (side + "Clavicle", p + "Spine02", (5.6, 21.0, 0.0)),
        (side + "Upperarm", side + "Clavicle", (0.4, 13.0, 0.8)),
        (side + "UpperarmTwist01", side + "Upperarm", ZERO),
        (side + "UpperarmTwist02", side + "UpperarmTwist01", (0.0, 12.6, 0.0)),
        (side + "Forearm", side + "Upperarm", (-0.8, 25.2, -0.2)),
        (side + "ForearmTwist01", side + "Forearm", ZERO),
        (side + "ForearmTwist02", side + "ForearmTwist01", (0.0, 12.8, 0.0)),
        (side + "ElbowShareBone", side + "Forearm", ZERO),
        (side + "Hand", side + "Forearm", (-0.7, 25.7, -0.3)),
        (side + "Mid1", side + "Hand", (0.0, 9.0, 0.0)),
        (side + "RibsTwist", p + "Spine02", (10.8, 7.0, 10.3)),
        (side + "Breast", side + "RibsTwist", (0.0, 3.0, 0.0)),
    ]
    leg = [
        (side + "Thigh", p + "Pelvis", (9.7, -2.2, 0.2)),
        (side + "ThighTwist01", side + "Thigh", ZERO),
        (side + "ThighTwist02", side + "ThighTwist01", (0.0, 21.0, 0.0)),
        (side + "Calf", side + "Thigh", (-0.2, 42.0, -0.3)),
        (side + "KneeShareBone", side + "Calf", ZERO),
        (side + "Foot", side + "Calf", (-0.3, 41.0, 0.3)),
        (side + "ToeBase", side + "Foot", (-0.2, 13.3, 0.5)),
        (side + "ToeBaseShareBone", side + "Foot", (-0.2, 13.4, 0.6)),
    ]
    return spine + arm + _mirror(arm, "_L_", "_R_") + leg + _mirror(leg, "_L_", "_R_")


def blender_basic() -> list[tuple]:
    """Blender's basic human: `.L`/`.R` names, the spine on the pelvis (OFFSET 0 0 0) with
    `spine.001` as the chest, `face` for the head, zero-length `pelvis.L`/`.R` leaves, and no
    hand or toe joints: the forearm's End Site is the wrist. An A-pose."""
    spine = [
        ("pelvis", "", (0.0, 95.0, 0.0)),
        ("spine", "pelvis", ZERO),
        ("spine.001", "spine", (0.0, 23.0, 1.2)),
        ("neck", "spine.001", (0.0, 23.0, -2.8)),
        ("face", "neck", (0.0, 17.6, -0.3), (0.0, -0.7, 3.1)),
    ]
    down = np.radians(45.0)
    along = np.array([np.cos(down), -np.sin(down), 0.0])
    arm = [
        ("shoulder.L", "spine.001", (0.0, 23.0, -2.8)),
        ("upper_arm.L", "shoulder.L", (16.0, 0.0, 0.0)),
        ("forearm.L", "upper_arm.L", tuple(26.0 * along), tuple(23.0 * along)),
    ]
    leg = [
        ("pelvis.L", "pelvis", ZERO, (9.7, 0.0, 0.0)),
        ("thigh.L", "pelvis", (9.7, 0.0, 0.0)),
        ("shin.L", "thigh.L", (1.7, -42.0, 0.0)),
        ("foot.L", "shin.L", (1.7, -41.0, 0.0), (1.5, -6.2, 14.8)),
    ]
    return spine + arm + _mirror(arm, ".L", ".R") + leg + _mirror(leg, ".L", ".R")


def rigify() -> list[tuple]:
    """Rigify-style names with hands, fingers and toes: `upper_arm.L`, `hand.L`, `thigh.L`, `toe.L`."""
    spine = [
        ("pelvis", "", (0.0, 97.0, 0.0)),
        ("spine", "pelvis", (0.0, 10.0, 0.0)),
        ("spine.001", "spine", (0.0, 14.0, 0.0)),
        ("neck", "spine.001", (0.0, 20.0, 0.0)),
        ("head", "neck", (0.0, 9.0, 0.0)),
    ]
    arm = _arm(
        "",
        ("shoulder.L", "upper_arm.L", "forearm.L", "hand.L"),
        "spine.001",
        0.0,
        [("f_index.01.L", "hand.L", (8.0, 0.0, 1.0))],
    )
    leg = _leg("", ("thigh.L", "shin.L", "foot.L", "toe.L"), "pelvis", (9.0, -5.0, 0.0))
    return spine + arm + _mirror(arm, ".L", ".R") + leg + _mirror(leg, ".L", ".R")


def _depth_first(joints: list[tuple]) -> list[tuple]:
    """The rows in the order a BVH file lists its joints (each subtree before the next sibling),
    the order write_bvh's motion columns follow."""
    children: dict[str, list[tuple]] = {}
    for row in joints:
        children.setdefault(row[1], []).append(row)
    ordered: list[tuple] = []

    def visit(parent: str) -> None:
        for row in children.get(parent, []):
            ordered.append(row)
            visit(row[0])

    visit("")
    return ordered


def build_skeleton(
    joints: list[tuple], root_channels: list[str], orders: dict[str, list[str]] | None = None, yaw: float = 0.0
) -> Skeleton:
    """A Skeleton (y up, cm) from (name, parent, offset[, End Site]) rows in parent-first order;
    leaves without an End Site of their own get a short one along their bone; `yaw` turns the
    whole rest pose about +y."""
    joints = _depth_first(joints)
    names = [j[0] for j in joints]
    parents = np.array([names.index(j[1]) if j[1] else -1 for j in joints], dtype=np.int64)
    turn = quat_from_yaw(np.array(yaw))
    offsets = quat_rotate(turn, np.array([j[2] for j in joints], dtype=np.float64))
    channels = [list(root_channels) if p < 0 else list((orders or {}).get(n, ZXY)) for n, p in zip(names, parents)]
    leaves = [j for j in range(len(names)) if j not in set(parents.tolist())]
    end_sites = {
        j: quat_rotate(turn, np.array(joints[j][3], dtype=np.float64))
        if len(joints[j]) > 3
        else 0.3 * offsets[j] / max(np.linalg.norm(offsets[j]), 1e-9) * 10.0
        for j in leaves
    }
    return Skeleton(names, parents, offsets, channels, end_sites)


def _chain_child(skeleton: Skeleton, s: int, descendant: int) -> int:
    """The child of s on the way down to `descendant`."""
    j = descendant
    while skeleton.parents[j] != s:
        j = int(skeleton.parents[j])
    return j


def drive(
    skeleton: Skeleton, spec: PoseSpec, rotations: np.ndarray, translations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Local transforms of `skeleton` (y up, cm) whose bones point as the dataset motion's
    (local rotations/translations of the dataset skeleton) do."""
    target = spec.skeleton
    mapping = auto_mapping(skeleton.names, skeleton.parents.tolist())
    source_of = {s: d for d, s in mapping.items()}
    _, world = forward_kinematics(target.parents, rotations, translations)  # [F, Jt, 3]
    frames = world.shape[0]
    rest = forward_kinematics(
        skeleton.parents, np.tile([1.0, 0.0, 0.0, 0.0], (len(skeleton.names), 1)), skeleton.offsets
    )[1]
    index = {n: i for i, n in enumerate(skeleton.names)}
    shortest = SHORTEST * leg_length(_rest_motion(skeleton), mapping)
    bones = source_bones(
        mapping,
        skeleton.names,
        skeleton.parents,
        skeleton.offsets,
        skeleton.end_sites,
        handless_sides(mapping, skeleton.names, skeleton.parents.tolist()),
        shortest,
    )
    at = lambda joint: world[:, target.index(joint)]  # noqa: E731
    src_world = np.zeros((frames, len(skeleton.names), 4))
    local = np.zeros_like(src_world)
    for s, name in enumerate(skeleton.names):
        parent_rot = src_world[:, skeleton.parents[s]] if skeleton.parents[s] >= 0 else np.array([1.0, 0.0, 0.0, 0.0])
        rule = _rule(name, source_of, mapping, bones, skeleton, rest, index, shortest)
        if rule is None:
            w = np.broadcast_to(parent_rot, (frames, 4))
        else:
            a, b, bone = rule
            carried = quat_rotate(parent_rot, bone)
            w = quat_mul(quat_between(carried, at(b) - at(a)), parent_rot)
            pair = ACROSS.get(source_of.get(name, ""))
            if pair is not None and all(n in mapping for n in pair):
                left, right = (index[mapping[n]] for n in pair)
                across = quat_rotate(w, rest[left] - rest[right])
                w = quat_mul(
                    np.stack(
                        [_turn_about(d, c, t) for d, c, t in zip(at(b) - at(a), across, at(pair[0]) - at(pair[1]))]
                    ),
                    w,
                )
        src_world[:, s] = w
        local[:, s] = quat_mul(quat_inv(parent_rot), w)
    ratio = leg_length(_rest_motion(skeleton), mapping) / leg_length(_rest_motion(target), {n: n for n in target.names})
    trans = np.broadcast_to(skeleton.offsets, (frames, len(skeleton.names), 3)).copy()
    hips = at("Hips").copy()
    hips[:, [0, 2]] = hips[0, [0, 2]] + ratio * (hips[:, [0, 2]] - hips[0, [0, 2]])
    hips[:, 1] *= ratio
    trans[:, 0] = hips  # the source root is its Hips in every fixture skeleton
    return local, trans


def drive_from_standing(
    skeleton: Skeleton, spec: PoseSpec, rotations: np.ndarray, translations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """drive's motion; a skeleton whose rest pose does not stand (Character Creator's) is first
    stood in the dataset's mean pose by drive's rule and moved from there, so that no bone swings
    about half a turn from where its parent carries it (the twist of such a shortest rotation
    jumps from frame to frame)."""
    mapping = auto_mapping(skeleton.names, skeleton.parents.tolist())
    index = {n: i for i, n in enumerate(skeleton.names)}
    rest = _rest_motion(skeleton)
    if stands(rest.rest_positions(), index, mapping):
        return drive(skeleton, spec, rotations, translations)
    standing, _ = drive(skeleton, spec, *sway_motion(spec, 1))
    pose = forward_kinematics(skeleton.parents, standing[0], skeleton.offsets)[0]  # [Js, 4] world
    stood = rerest(rest, pose)
    sites = {j: quat_rotate(pose[j], v) for j, v in skeleton.end_sites.items()}
    local, trans = drive(
        Skeleton(skeleton.names, skeleton.parents, stood.offsets, skeleton.channels, sites),
        spec,
        rotations,
        translations,
    )
    moved = rerest(Motion(skeleton.names, skeleton.parents, stood.offsets, local, trans, 1.0), quat_inv(pose))
    return moved.rotations, moved.translations


def _rule(
    name: str,
    source_of: dict,
    mapping: dict,
    bones: dict,
    skeleton: Skeleton,
    rest: np.ndarray,
    index: dict,
    shortest: float,
) -> tuple[str, str, np.ndarray] | None:
    """(dataset joint a, dataset joint b, source bone [3] at rest) such that the bone from `name`
    points along a → b, or None for a joint that follows its parent. The bone is `name`'s own
    (to the next joint on the way to the one standing for b) unless that has no length; then it
    is the retargeter's (transfer.source_bones), to that joint itself or an End Site."""
    s = index[name]
    joint = source_of.get(name)
    if joint is not None:
        bone = bones.get(joint)
        if bone is None:
            return None
        far = rest[bone.end] + bone.tip - rest[s]
        if bone.end == s:
            return joint, bone.child, far
        along = _first_long([rest[_chain_child(skeleton, s, bone.end)] - rest[s], far], shortest)
        return None if along is None else (joint, bone.child, along)
    below = [d for d, src in mapping.items() if _is_below(skeleton, index[src], s)]
    if not below:
        return None  # fingers, end joints
    nearest = min(below, key=lambda d: _depth(skeleton, index[mapping[d]]))
    a = mapped_ancestor(nearest, mapping)
    end = index[mapping[nearest]]
    bone = _first_long([rest[_chain_child(skeleton, s, end)] - rest[s], rest[end] - rest[s]], shortest)
    return None if a is None or bone is None else (a, nearest, bone)


def _first_long(vectors: list[np.ndarray], shortest: float) -> np.ndarray | None:
    return next((v for v in vectors if np.linalg.norm(v) >= shortest), None)


def _is_below(skeleton: Skeleton, j: int, ancestor: int) -> bool:
    j = int(skeleton.parents[j])
    while j >= 0 and j != ancestor:
        j = int(skeleton.parents[j])
    return j == ancestor


def _depth(skeleton: Skeleton, j: int) -> int:
    depth = 0
    while skeleton.parents[j] >= 0:
        j, depth = int(skeleton.parents[j]), depth + 1
    return depth


def _rest_motion(skeleton: Skeleton) -> Motion:
    joints = len(skeleton.names)
    return Motion(
        skeleton.names, skeleton.parents, skeleton.offsets, np.zeros((0, joints, 4)), np.zeros((0, joints, 3)), 1.0
    )


def scaled_dataset(target: Skeleton, seed: int = 13) -> Skeleton:
    """The dataset skeleton with each bone 5 % longer or shorter."""
    rng = np.random.default_rng(seed)
    scale = np.where(rng.random(len(target.names)) < 0.5, 0.95, 1.05)
    scale[:2] = 1.0
    return Skeleton(
        list(target.names),
        target.parents.copy(),
        target.offsets * scale[:, None],
        [list(c) for c in target.channels],
        {k: v.copy() for k, v in target.end_sites.items()},
    )


POSER_ORDERS = {
    "hip": ZXY,
    "lThigh": ["Xrotation", "Yrotation", "Zrotation"],
    "rThigh": ["Xrotation", "Yrotation", "Zrotation"],
    "lShin": ["Zrotation", "Yrotation", "Xrotation"],
    "rShin": ["Zrotation", "Yrotation", "Xrotation"],
    "lShldr": ["Yrotation", "Zrotation", "Xrotation"],
    "rShldr": ["Yrotation", "Zrotation", "Xrotation"],
}
# name: (joints, root channels, rotation orders, yaw of the rest pose, file frame, frame rate)
SOURCES = {
    "mixamo-tpose": (mixamo, POSITION + ZXY, None, 0.0, Frame("y", "cm"), 30),
    "cmu-extra-joints": (
        cmu,
        POSITION + ["Zrotation", "Yrotation", "Xrotation"],
        None,
        np.pi / 2,
        Frame("y", "cm"),
        30,
    ),
    "poser-apose-120fps": (poser, ZXY, POSER_ORDERS, 0.0, Frame("y", "cm"), 120),
    "humanik-zup-metres": (humanik, POSITION + ZXY, None, 0.0, Frame("z", "m"), 30),
    "cmu-zero-offsets-inches": (cmu_zero_offsets, POSITION + ZYX, None, 0.0, Frame("y", "in"), 30),
    "cc-twist-bones-60fps": (character_creator, POSITION + ZYX, None, 0.0, Frame("y", "cm"), 60),
    "blender-no-hands-zup": (
        blender_basic,
        POSITION + ["Xrotation", "Yrotation", "Zrotation"],
        None,
        0.0,
        Frame("z", "m"),
        24,
    ),
    "rigify-rotation-root": (rigify, ZXY, None, 0.0, Frame("y", "cm"), 30),
}


def source_bvh(name: str, spec: PoseSpec, rotations: np.ndarray, translations: np.ndarray, frame_time: float) -> Bvh:
    """Fixture `name` (a key of SOURCES, or "other-body-5pc") driven by dataset-skeleton motion."""
    if name == "other-body-5pc":
        body = scaled_dataset(spec.skeleton)
        trans = translations.copy()
        trans[:, 2:] = body.offsets[2:]
        return local_to_bvh(body, rotations, trans, frame_time)
    joints, root_channels, orders, yaw, frame, fps = SOURCES[name]
    skeleton = build_skeleton(joints(), root_channels, orders, yaw)
    local, trans = drive_from_standing(skeleton, spec, rotations, translations)
    local, trans = resample_local(local, trans, frame_time, fps)
    motion = from_dataset_frame(
        Motion(skeleton.names, skeleton.parents, skeleton.offsets, local, trans, 1.0 / fps), frame
    )
    sites = {k: quat_rotate(quat_inv(frame.rotation), v) / frame.scale for k, v in skeleton.end_sites.items()}
    in_file = Skeleton(skeleton.names, skeleton.parents, motion.offsets, skeleton.channels, sites)
    return local_to_bvh(in_file, motion.rotations, motion.translations, 1.0 / fps)


FIXTURE_NAMES = tuple(SOURCES) + ("other-body-5pc",)
# file name → (fixture skeleton, motion): the synthetic walk on every skeleton but Character
# Creator's, a sway on Mixamo's (the walk's feet never stand still; a sway's do, so contacts
# have work to do), and a shifting stance on Character Creator's: its rest pose does not stand
# and the walk's legs swing above the hips, so only a standing clip has a frame to align it in
FIXTURE_FILES = {
    **{name: (name, "stand" if name == "cc-twist-bones-60fps" else "walk") for name in FIXTURE_NAMES},
    "mixamo-sway": ("mixamo-tpose", "sway"),
}


def sway_motion(spec: PoseSpec, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """The dataset's mean pose standing still, the Hips swaying 2 cm side to side at 0.8 Hz
    (the feet go with them, slowly enough to count as on the ground)."""
    joints = len(spec.skeleton.names)
    rotations = np.broadcast_to(spec.reference, (frames, joints, 4)).copy()
    translations = np.broadcast_to(spec.skeleton.offsets, (frames, joints, 3)).copy()
    translations[:, 0] = 0.0
    t = np.arange(frames) / 30.0
    _, rest = forward_kinematics(
        spec.skeleton.parents, rotations[0], translations[0] * (np.arange(joints) != 1)[:, None]
    )
    translations[:, 1] = np.stack(
        [2.0 * np.sin(2 * np.pi * 0.8 * t), np.full(frames, -rest[:, 1].min() + 2.0), np.zeros(frames)], axis=-1
    )
    return rotations, translations


def stand_motion(spec: PoseSpec, frames: int, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """The sway with every joint also turning, up to about 10°, about its mean rotation, each
    at its own phase: a stance that moves."""
    rotations, translations = sway_motion(spec, frames)
    rng = np.random.default_rng(seed)
    joints = len(spec.skeleton.names)
    t = np.arange(frames)[:, None, None] / 30.0
    phase = rng.uniform(0.0, 2 * np.pi, size=(joints, 3))
    turn = quat_exp(rng.normal(scale=0.1, size=(joints, 3)) * np.sin(2 * np.pi * 0.8 * t + phase))  # [F, J, 4]
    turn[:, 0] = [1.0, 0.0, 0.0, 0.0]  # joint_Root stays put
    return quat_mul(rotations, turn), translations


FIXTURE_FRAMES = 24


def write_retarget_fixtures(
    out: Path, skeleton_file: Path = Path("public/skeleton.json"), every: int = 4
) -> list[Path]:
    """<out>/<name>.bvh for each fixture skeleton, driven by the project's synthetic motion on
    the dataset skeleton (`skeleton_file`, so no dataset is needed), and, beside <out>,
    retarget_golden.json: what the Python retargeter makes of each (every `every`-th frame),
    which the TypeScript tests assert."""
    from ..data.bvh import parse_bvh
    from ..data.pose import read_pose_spec
    from ..export.fixtures import synthetic_motion
    from .transfer import make_plan, retarget, unretarget

    spec = read_pose_spec(skeleton_file)
    motions = {
        "walk": synthetic_motion(spec.skeleton, frames=FIXTURE_FRAMES),
        "sway": sway_motion(spec, FIXTURE_FRAMES),
        "stand": stand_motion(spec, FIXTURE_FRAMES),
    }
    out.mkdir(parents=True, exist_ok=True)
    written, golden = [], {}
    for name, (skeleton, motion) in FIXTURE_FILES.items():
        path = out / f"{name}.bvh"
        path.write_text(write_bvh(source_bvh(skeleton, spec, *motions[motion], 1.0 / 30.0)))
        bvh = parse_bvh(path.read_text(), path.name)
        plan = make_plan(bvh, spec, path.name)
        rot, trans = retarget(plan, spec, bvh)
        back = unretarget(plan, spec, rot, trans, bvh.frame_time)
        golden[name] = {
            "mapping": plan.mapping,
            "up": plan.frame.up,
            "units": plan.frame.units,
            "scale": plan.scale,
            "frames": list(range(0, rot.shape[0], every)),
            "rotations": np.round(rot[::every, 1:], 10).tolist(),  # joint_Root is identity
            "hips": np.round(trans[::every, 1], 8).tolist(),
            "back_motion": np.round(back.motion[::every], 6).tolist(),
        }
        written.append(path)
    golden_path = out.parent / "retarget_golden.json"
    write_json(golden_path, golden, end="", separators=(",", ":"))
    return written + [golden_path]
