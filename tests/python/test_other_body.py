"""Issue 13, part 1: clips of the dataset's skeleton recorded on another body are the dataset
skeleton — other bone lengths, motion on joint_Root, other rotation orders, a root without
position channels, another frame rate, z up in metres — and `prepare` keeps them with the same
pose vectors."""

import numpy as np
import pytest

from training.data.bvh import parse_bvh, write_bvh
from training.data.dataset import load_cache, prepare
from training.data.pose import bvh_to_local, fold_root, forward_kinematics, local_to_bvh, resample_local
from training.data.quat import quat_angle, quat_exp, quat_inv, quat_mul, quat_rotate
from training.data.skeleton import Skeleton, offset_difference, skeleton_mismatch
from training.export.fixtures import synthetic_motion
from training.retarget.source import Frame, Motion, from_dataset_frame

FRAMES = 40


def with_root_motion(rotations, translations, seed=3):
    """The same world motion with a moving joint_Root: a rotation and translation on the root,
    the Hips' local transform compensating so every joint stays where it was."""
    rng = np.random.default_rng(seed)
    root_rot = quat_exp(rng.normal(scale=0.5, size=(len(rotations), 3)))  # [F, 4]
    root_pos = rng.normal(scale=30.0, size=(len(rotations), 3))  # [F, 3]
    rotations, translations = rotations.copy(), translations.copy()
    inv = quat_inv(root_rot)
    translations[:, 1] = quat_rotate(inv, translations[:, 1] - root_pos)
    rotations[:, 1] = quat_mul(inv, rotations[:, 1])
    rotations[:, 0], translations[:, 0] = root_rot, root_pos
    return rotations, translations


def test_fold_root_keeps_every_joint_in_place(dataset_skeleton):
    rotations, translations = synthetic_motion(dataset_skeleton, frames=FRAMES)
    moved = with_root_motion(rotations, translations)
    _, before = forward_kinematics(dataset_skeleton.parents, rotations, translations)
    folded = fold_root(dataset_skeleton.parents, *moved)
    _, after = forward_kinematics(dataset_skeleton.parents, *folded)
    assert np.abs(after - before).max() < 1e-9
    assert np.abs(folded[1][:, 0]).max() == 0.0 and np.allclose(folded[0][:, 0], [1, 0, 0, 0])
    assert np.abs(moved[1][:, 0]).max() > 10.0  # the fixture does move the root


def scaled_skeleton(skeleton: Skeleton, seed=5) -> Skeleton:
    """The dataset skeleton with every bone 5 % longer or shorter."""
    rng = np.random.default_rng(seed)
    scale = np.where(rng.random(len(skeleton.names)) < 0.5, 0.95, 1.05)
    scale[:2] = 1.0
    return Skeleton(
        list(skeleton.names),
        skeleton.parents.copy(),
        skeleton.offsets * scale[:, None],
        [list(c) for c in skeleton.channels],
        dict(skeleton.end_sites),
    )


def test_other_bone_lengths_and_channel_orders_are_the_dataset_skeleton(dataset_skeleton, synthetic_text):
    other = scaled_skeleton(dataset_skeleton)
    other.channels[3] = ["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"]  # Chest in XYZ
    other.channels[1] = ["Zrotation", "Xrotation", "Yrotation"]  # no Hips position channels: the OFFSET holds
    rotations, translations = synthetic_motion(other, frames=FRAMES)
    translations[:, 1] = other.offsets[1]
    bvh = parse_bvh(write_bvh(local_to_bvh(other, rotations, translations, 1 / 30)), "other-body.bvh")
    assert skeleton_mismatch(dataset_skeleton, bvh) is None
    joint, cm = offset_difference(dataset_skeleton, bvh)
    assert joint in dataset_skeleton.names and 0.3 < cm < 3.0
    assert offset_difference(dataset_skeleton, parse_bvh(synthetic_text, "synthetic.bvh")) is None
    read_rot, _ = bvh_to_local(bvh)
    assert quat_angle(quat_mul(quat_inv(read_rot), rotations)).max() < 1e-5  # every order read as written
    renamed = parse_bvh(synthetic_text.replace("JOINT Head", "JOINT Skull"), "renamed.bvh")
    assert "other skeleton: unknown joints ['Skull']" in skeleton_mismatch(dataset_skeleton, renamed)


def test_resample_local_slerps_to_the_new_rate(dataset_skeleton):
    rotations, translations = synthetic_motion(dataset_skeleton, frames=121)
    fast_rot, fast_pos = resample_local(rotations, translations, 1 / 30, 120)
    assert fast_rot.shape[0] == 481
    assert np.allclose(fast_rot[::4], rotations, atol=1e-12) and np.allclose(fast_pos[::4], translations)
    back_rot, back_pos = resample_local(fast_rot, fast_pos, 1 / 120, 30)
    assert back_rot.shape[0] == 121 and np.allclose(back_pos, translations)
    middle = fast_rot[2::4]  # halfway between two 30 fps frames: as far from both
    a, b = quat_angle(quat_mul(quat_inv(rotations[:-1]), middle)), quat_angle(quat_mul(quat_inv(rotations[1:]), middle))
    assert np.allclose(a, b, atol=1e-9)


def write_dataset(folder, skeleton, clips):
    folder.mkdir(parents=True)
    for name, bvh_text in clips.items():
        (folder / name).write_text(bvh_text)
    return folder


def test_prepare_keeps_other_bodies_moving_roots_and_other_rates_with_the_same_poses(tmp_path, dataset_skeleton):
    clips, motions = {}, {}
    for k in range(6):
        name = f"dataset-2_walk_normal_{k:03d}.bvh"
        motions[name] = synthetic_motion(dataset_skeleton, frames=FRAMES, seed=k)
        clips[name] = write_bvh(local_to_bvh(dataset_skeleton, *motions[name], 1 / 30))
    prepare(write_dataset(tmp_path / "plain", dataset_skeleton, clips), tmp_path / "plain-cache", quiet=True)

    rot, trans = motions["dataset-2_walk_normal_001.bvh"]
    clips["dataset-2_walk_normal_001.bvh"] = write_bvh(
        local_to_bvh(dataset_skeleton, *with_root_motion(rot, trans), 1 / 30)
    )
    other = scaled_skeleton(dataset_skeleton)
    rot, trans = motions["dataset-2_walk_normal_002.bvh"]
    body = trans.copy()
    body[:, 2:] = other.offsets[2:]
    clips["dataset-2_walk_normal_002.bvh"] = write_bvh(local_to_bvh(other, rot, body, 1 / 30))
    rot, trans = motions["dataset-2_walk_normal_003.bvh"]
    clips["dataset-2_walk_normal_003.bvh"] = write_bvh(
        local_to_bvh(dataset_skeleton, *resample_local(rot, trans, 1 / 30, 120), 1 / 120)
    )
    rot, trans = motions["dataset-2_walk_normal_004.bvh"]  # z up, in metres, with joint_Root moving as well
    rot, trans = with_root_motion(rot, trans, seed=4)
    z_up = from_dataset_frame(
        Motion(dataset_skeleton.names, dataset_skeleton.parents, dataset_skeleton.offsets, rot, trans, 1 / 30),
        Frame("z", "m"),
    )
    in_metres = Skeleton(dataset_skeleton.names, dataset_skeleton.parents, z_up.offsets, dataset_skeleton.channels, {})
    clips["dataset-2_walk_normal_004.bvh"] = write_bvh(
        local_to_bvh(in_metres, z_up.rotations, z_up.translations, 1 / 30)
    )
    mixed_folder = write_dataset(tmp_path / "mixed", dataset_skeleton, clips)
    mixed = prepare(mixed_folder, tmp_path / "mixed-cache", quiet=True)

    assert mixed.skipped == [] and len(mixed.clips) == 6
    a, b = load_cache(tmp_path / "plain-cache"), load_cache(tmp_path / "mixed-cache")
    assert b.meta["fps"] == 30
    for clip_a, clip_b in zip(a.clips, b.clips):
        assert clip_b.frames == clip_a.frames and clip_b.frame_time == pytest.approx(1 / 30, abs=1e-6)
        # the 120 fps clip goes through a 6-decimal BVH at 4× the rate, the z-up one in metres: the same to 1e-3
        assert np.abs(b.clip_poses(clip_b) - a.clip_poses(clip_a)).max() < 1e-3, clip_a.name

    # Told that every clip is y up in centimetres, prepare reads the z-up clip as it is: lying down, 1 % of its size.
    prepare(mixed_folder, tmp_path / "forced-cache", quiet=True, up="y", units="cm")
    forced = load_cache(tmp_path / "forced-cache")
    z_clip = next(c for c in forced.clips if c.name.endswith("004.bvh"))
    plain_clip = next(c for c in a.clips if c.name.endswith("004.bvh"))
    assert np.abs(forced.clip_poses(z_clip) - a.clip_poses(plain_clip)).max() > 0.5
