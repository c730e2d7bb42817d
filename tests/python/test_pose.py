import numpy as np
import pytest

from training.data.bvh import parse_bvh, write_bvh
from training.data.pose import (
    PoseSpec,
    bvh_to_local,
    decode,
    encode,
    fit_reference,
    forward_kinematics,
    local_to_bvh,
    residual_edit,
)
from training.data.quat import (
    quat_exp,
    quat_from_euler,
    quat_log,
    quat_mul,
    quat_normalize,
    quat_rotate,
    quat_to_euler,
    quat_to_matrix,
)
from training.export.fixtures import synthetic_motion

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


@pytest.mark.parametrize("order", ORDERS)
def test_euler_round_trip_every_order(order):
    rng = np.random.default_rng(0)
    angles = rng.uniform(-np.pi, np.pi, size=(500, 3))
    angles[:50, 1] = np.pi / 2  # gimbal lock
    angles[50:100, 1] = -np.pi / 2
    q = quat_from_euler(angles, order)
    back = quat_from_euler(quat_to_euler(q, order), order)
    assert np.allclose(quat_to_matrix(q), quat_to_matrix(back), atol=1e-9)


def test_euler_matches_matrix_product():
    def rot(axis, a):
        c, s = np.cos(a), np.sin(a)
        return {
            "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
        }[axis]

    a = np.array([0.3, -1.1, 2.0])
    expected = rot("Z", a[0]) @ rot("X", a[1]) @ rot("Y", a[2])
    assert np.allclose(quat_to_matrix(quat_from_euler(a, "ZXY")), expected)


def test_exp_log_inverse_and_rotation():
    rng = np.random.default_rng(1)
    r = rng.normal(size=(1000, 3))
    r *= (np.pi - 1e-6) / np.maximum(np.linalg.norm(r, axis=-1, keepdims=True), np.pi)
    assert np.allclose(quat_log(quat_exp(r)), r, atol=1e-9)
    tiny = np.array([[1e-12, 0.0, 0.0]])
    assert np.allclose(quat_log(quat_exp(tiny)), tiny)
    q = quat_normalize(rng.normal(size=(100, 4)))
    v = rng.normal(size=(100, 3))
    assert np.allclose(quat_rotate(q, v), np.einsum("nij,nj->ni", quat_to_matrix(q), v))
    assert np.allclose(quat_to_matrix(quat_mul(q, q)), quat_to_matrix(q) @ quat_to_matrix(q))


def test_pose_round_trip_synthetic(dataset_skeleton):
    rotations, translations = synthetic_motion(dataset_skeleton, frames=60)
    spec = PoseSpec(dataset_skeleton, fit_reference(dataset_skeleton, [rotations]))
    poses, root0 = encode(spec, rotations, translations)
    assert poses.shape == (60, 67)
    back_rot, back_trans = decode(spec, poses, root0)
    _, expected = forward_kinematics(dataset_skeleton.parents, rotations, translations)
    _, got = forward_kinematics(dataset_skeleton.parents, back_rot, back_trans)
    assert np.abs(got - expected).max() < 1e-9
    # Through BVH text (6 decimals) the positions still agree far below 0.01 cm.
    text = write_bvh(local_to_bvh(dataset_skeleton, back_rot, back_trans, 1 / 30))
    _, reread = forward_kinematics(dataset_skeleton.parents, *bvh_to_local(parse_bvh(text, "rt.bvh")))
    assert np.abs(reread - expected).max() < 0.01


def test_pose_channels_are_continuous_near_180_degrees(dataset_skeleton):
    """A joint sweeping through ±180° in Euler angles (as the dataset's legs do) gives
    pose channels without 2π jumps, because rotations are taken relative to the mean."""
    rotations, translations = synthetic_motion(dataset_skeleton, frames=90)
    knee = dataset_skeleton.index("UpperLeg_L")
    angles = np.zeros((90, 3))
    angles[:, 0] = np.radians(np.linspace(170, 190, 90))
    rotations[:, knee] = quat_from_euler(angles, "ZXY")
    euler = np.degrees(quat_to_euler(rotations[:, knee], "ZXY"))
    assert np.abs(np.diff(euler[:, 0])).max() > 300  # the raw channel wraps
    spec = PoseSpec(dataset_skeleton, fit_reference(dataset_skeleton, [rotations]))
    poses, _ = encode(spec, rotations, translations)
    assert np.abs(np.diff(poses[:, 4:], axis=0)).max() < 1.0  # a wrap would jump by ~2π


def test_heading_faces_the_direction_of_travel(dataset_skeleton):
    rotations, translations = synthetic_motion(dataset_skeleton, frames=60)
    spec = PoseSpec(dataset_skeleton, fit_reference(dataset_skeleton, [rotations]))
    poses, root0 = encode(spec, rotations, translations)
    position, _ = __import__("training.data.pose", fromlist=["integrate_root"]).integrate_root(poses, root0)
    assert np.allclose(position, translations[:, 1], atol=1e-9)


def test_a_residual_edit_keeps_the_clip_and_takes_only_the_models_change():
    rng = np.random.default_rng(3)
    clip, before = rng.normal(scale=0.4, size=(2, 6, 67))
    assert np.allclose(residual_edit(clip, before, before), clip, atol=1e-12)  # no change: the clip itself
    assert np.allclose(residual_edit(before, before, clip), clip, atol=1e-12)  # a perfect model: the edit itself
    # One joint turned by the model about its own x axis: the clip's rotation turned the same way, on its right.
    after = before.copy()
    after[:, 10:13] = quat_log(quat_mul(quat_exp(before[:, 10:13]), quat_exp(np.array([0.3, 0.0, 0.0]))))
    edited = residual_edit(clip, before, after)
    expected = quat_mul(quat_exp(clip[:, 10:13]), quat_exp(np.array([0.3, 0.0, 0.0])))
    assert np.allclose(np.abs((quat_exp(edited[:, 10:13]) * expected).sum(-1)), 1.0, atol=1e-12)
    untouched = np.r_[4:10, 13:67]
    assert np.allclose(edited[:, untouched], clip[:, untouched], atol=1e-12)
    root = np.zeros(67)
    root[:4] = (5.0, 1.0, -2.0, 0.1)  # height, planar velocity, heading rate changed
    assert np.allclose(residual_edit(clip, before, before + root)[:, :4], clip[:, :4] + root[:4])
