"""Left-right mirroring of clips of the dataset skeleton: the motion as its reflection in a
vertical plane would show it, with left and right joints swapped by name (`_L` ↔ `_R`).

A reflection M = diag(-1, 1, 1) of the world maps joint j's world rotation W_j to the
mirrored joint σ(j)'s as W'_σ(j) = M · W_j · N_j, where N_j (a reflection in j's own frame)
takes the offsets of σ(j)'s children onto j's children's: N_j · o_σ(c) = o_c. Locally that
is L'_σ(j) = N_parent(j)ᵀ · L_j · N_j. This skeleton's rest frames are not mirror images of
each other by one world reflection (the Hips' lateral axis is its local y, the Chest's its
local z), so each N_j is read off the training-mean pose (the reference rotations, which
are nearly symmetric) and rounded to the signed axis permutation it is close to: the
offsets then map exactly and the mean pose mirrors onto itself to within its asymmetry.
"""

from __future__ import annotations

import re

import numpy as np

from .pose import PoseSpec, decode, encode, forward_kinematics
from .quat import quat_from_matrix, quat_to_matrix

WORLD_MIRROR = np.diag([-1.0, 1.0, 1.0])  # heading 0 faces +z (pose.heading_of), so x is lateral


def mirrored_name(name: str) -> str:
    return re.sub(r"_([LR])$", lambda m: "_R" if m.group(1) == "L" else "_L", name)


def mirror_map(spec: PoseSpec) -> tuple[np.ndarray, np.ndarray]:
    """σ [J] (each joint's mirror image by name) and N [J, 3, 3] (the frame reflections)."""
    skeleton = spec.skeleton
    sigma = np.array([skeleton.index(mirrored_name(n)) for n in skeleton.names])
    offsets = np.broadcast_to(skeleton.offsets, (1,) + skeleton.offsets.shape).copy()  # [1, J, 3]
    world = quat_to_matrix(forward_kinematics(skeleton.parents, spec.reference[None], offsets)[0][0])  # [J, 3, 3]
    exact = np.einsum("jba,bc,jcd->jad", world, WORLD_MIRROR, world[sigma])  # W_jᵀ · M · W_σ(j)
    frames = np.zeros_like(exact)
    for j, n in enumerate(exact):  # round to the signed permutation it is closest to
        rows = np.argmax(np.abs(n), axis=1)
        frames[j, np.arange(3), rows] = np.sign(n[np.arange(3), rows])
    assert np.allclose(np.abs(np.linalg.det(frames)), 1.0), "mirror frames must be signed permutations"
    return sigma, frames


def mirror_local(
    spec: PoseSpec,
    rotations: np.ndarray,
    translations: np.ndarray,
    mapping: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations [F, J, 4] and translations [F, J, 3] of the mirrored motion; `mapping`:
    mirror_map(spec), when the caller mirrors many clips."""
    sigma, frames = mapping or mirror_map(spec)
    parents = spec.skeleton.parents
    parent_frames = np.where((parents >= 0)[:, None, None], frames[np.maximum(parents, 0)], WORLD_MIRROR)  # [J, 3, 3]
    local = quat_to_matrix(rotations)  # [F, J, 3, 3]
    mirrored = np.einsum("jba,fjbc,jcd->fjad", parent_frames, local, frames)  # N_pᵀ · L_j · N_j
    out_rot = np.empty_like(rotations)
    out_rot[:, sigma] = quat_from_matrix(mirrored)
    out_pos = np.empty_like(translations)
    out_pos[:, sigma] = np.einsum("jba,fjb->fja", parent_frames, translations)  # N_pᵀ · t_j
    return out_rot, out_pos


def mirror_poses(
    spec: PoseSpec, poses: np.ndarray, root0: np.ndarray, mapping: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Pose vectors [F, D] (and the first frame's root transform) of the mirrored clip."""
    rotations, translations = decode(spec, poses, root0)
    return encode(spec, *mirror_local(spec, rotations, translations, mapping))
