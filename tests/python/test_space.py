"""The evaluation's metric spaces (training/eval/space.py) on known poses: the dataset skeleton
of public/skeleton.json and pose vectors drawn around its mean rotations."""

import math

import numpy as np
import pytest

from conftest import REPO
from training.data.pose import ROTATION_START, body_positions, read_pose_spec
from training.eval import space

SPEC = read_pose_spec(REPO / "public/skeleton.json")
DIM = 7 + 3 * len(SPEC.rotating)


def windows(n=4, w=9, seed=0, spread=0.3):
    """Pose vectors [n, w, D]: the body near its mean rotations, standing 90 cm high, moving."""
    rng = np.random.default_rng(seed)
    poses = rng.normal(scale=spread, size=(n, w, DIM))
    poses[..., 0] = 90.0
    return poses


def test_the_floor_lifts_only_rotation_spreads_under_five_degrees():
    std = np.full(DIM, 0.5)
    std[:ROTATION_START] = 1e-3  # root channels: kept however small
    std[[48, 60]] = 0.0007  # the knee twists' real spread
    floored = space.floored_std(std)
    assert np.array_equal(floored[:ROTATION_START], std[:ROTATION_START])
    assert floored[48] == floored[60] == pytest.approx(math.radians(5.0))
    others = np.setdiff1d(np.arange(ROTATION_START, DIM), [48, 60])
    assert np.array_equal(floored[others], std[others])


def test_a_model_that_returns_its_input_is_at_zero_cm_and_root_motion_is_not_body_error():
    truth = windows()
    assert np.array_equal(space.cm_per_joint(SPEC, truth, truth.copy()), np.zeros(len(truth)))
    moved = truth.copy()
    moved[..., 0] += 12.0  # height
    moved[..., 1:3] += 3.0  # planar velocity
    moved[..., 3] += 0.1  # heading rate
    assert np.abs(space.cm_per_joint(SPEC, truth, moved)).max() < 1e-9
    root = space.root_errors(truth, moved, fps=30.0)
    assert root["height_cm"] == pytest.approx(np.full(len(truth), 12.0))
    assert root["planar_velocity_cm_s"] == pytest.approx(np.full(len(truth), 30.0 * 3.0 * math.sqrt(2)))
    assert root["heading_rate_deg_s"] == pytest.approx(np.full(len(truth), 30.0 * math.degrees(0.1)))


def test_turning_the_knee_moves_the_lower_leg_rigidly_and_nothing_else():
    truth = windows(n=1, w=3)
    names = SPEC.skeleton.names
    knee = names.index("LowerLeg_L")
    turned = truth.copy()
    turned[..., 7 + 3 * SPEC.rotating.index(knee)] += 0.4  # the knee's exp-map x
    before, after = body_positions(SPEC, truth[0]), body_positions(SPEC, turned[0])  # [W, J, 3]
    moved = np.linalg.norm(after - before, axis=-1)  # [W, J]
    below = [j for j in range(len(names)) if moved[0, j] > 1e-9]
    assert names.index("Foot_L") in below and knee not in below and names.index("Foot_R") not in below

    # the subtree turns about the knee: every moved joint keeps its distance to it
    def radius(p):
        return np.linalg.norm(p[:, below] - p[:, knee : knee + 1], axis=-1)  # [W, moved]

    assert np.allclose(radius(after), radius(before), atol=1e-9)
    assert space.cm_per_joint(SPEC, truth, turned)[0] == pytest.approx(moved.mean())


def test_nearest_distance_is_the_rms_joint_distance_in_cm():
    features = space.body_features(SPEC, windows(n=5))  # [N, W, J·3]
    joints = features.shape[-1] // 3
    # squared distances come from |a|² + |b|² − 2ab, and the square root magnifies its rounding
    assert np.allclose(space.nearest_cm(features, features, joints), 0.0, atol=1e-4)
    shifted = features + 2.0  # every joint 2 cm further along x, y and z
    assert np.allclose(space.nearest_cm(shifted, features, joints), 2.0 * math.sqrt(3))
    assert np.all(space.nearest_cm(features, features, joints, exclude_self=True) > 0)


def test_z_scores_use_one_floored_normaliser():
    poses = windows()
    mean, std = poses.reshape(-1, DIM).mean(0), np.full(DIM, 1e-4)
    z = space.z_scored(poses, mean, space.floored_std(std))
    assert np.allclose(z[..., ROTATION_START:], (poses - mean)[..., ROTATION_START:] / math.radians(5.0))
