"""How well a retarget kept the source's motion: limb directions, planted feet, and what a
round trip back onto the source's skeleton returns (issue 13's three numbers)."""

from __future__ import annotations

import numpy as np

from ..data.bvh import Bvh
from ..data.pose import PoseSpec, forward_kinematics
from ..data.quat import quat_angle, quat_inv, quat_mul
from .contacts import contact_drift, detect_contacts
from .names import SIDES, mapped_ancestor
from .source import Motion
from .transfer import Plan, source_bone, source_motion


def limb_angles(plan: Plan, spec: PoseSpec, source: Bvh, rotations: np.ndarray, translations: np.ndarray) -> np.ndarray:
    """Angles (degrees) between each mapped bone of the result and the source's, every frame
    → [F, L]; the bones are the plan's (transfer.source_bones): a mapped joint to its first
    mapped PRIMARY child, or, where that child's source joint lies on the joint's, fixed in the
    joint's frame towards the next one elsewhere; a forearm without a hand along its End Site.
    A source bone with no length in a frame counts as 90° off."""
    target = spec.skeleton
    _, result = forward_kinematics(target.parents, rotations, translations)
    src_rot, src_pos = source_motion(plan, source).world()
    index = {n: i for i, n in enumerate(plan.source.names)}
    angles = []
    for j, joint in enumerate(target.names):
        child = plan.bone_child[j]
        if child < 0:
            continue
        a = result[:, child] - result[:, j]
        b = source_bone(plan, src_rot, src_pos, j, index[plan.mapping[joint]])
        lengths = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
        cos = (a * b).sum(-1) / np.maximum(lengths, np.finfo(np.float64).tiny)
        angles.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.stack(angles, axis=1)


def foot_drift(
    plan: Plan, spec: PoseSpec, source: Bvh, rotations: np.ndarray, translations: np.ndarray
) -> tuple[np.ndarray, int]:
    """Horizontal drift (cm) of the result's ankles during each contact the source shows, and
    the number of contacts."""
    _, src = source_motion(plan, source).world()
    index = {n: i for i, n in enumerate(plan.source.names)}
    contacts = detect_contacts(src[:, [index[plan.mapping[f"Foot_{s}"]] for s in SIDES]], source.frame_time)
    _, result = forward_kinematics(spec.skeleton.parents, rotations, translations)
    feet = result[:, [spec.skeleton.index(f"Foot_{s}") for s in SIDES]]
    return (contact_drift(feet, contacts) if contacts else np.zeros(0)), len(contacts)


def chain_rotations(plan: Plan, bvh: Bvh) -> np.ndarray:
    """Per mapped source joint, its world rotation relative to its nearest mapped ancestor's
    (the composed rotation of the chain between them, extra joints included) → [F, M, 4];
    the Hips' own world rotation first."""
    world, _ = Motion.from_bvh(bvh).world()
    index = {n: i for i, n in enumerate(bvh.names)}
    out = []
    for joint, source in plan.mapping.items():
        ancestor = mapped_ancestor(joint, plan.mapping)
        w = world[:, index[source]]
        out.append(w if ancestor is None else quat_mul(quat_inv(world[:, index[plan.mapping[ancestor]]]), w))
    return np.stack(out, axis=1)


def round_trip_degrees(plan: Plan, source: Bvh, back: Bvh) -> np.ndarray:
    """Angle (degrees) between each mapped chain's composed rotation in the source and after a
    round trip → [F, M]."""
    a, b = chain_rotations(plan, source), chain_rotations(plan, back)
    return np.degrees(quat_angle(quat_mul(quat_inv(a), b)))
