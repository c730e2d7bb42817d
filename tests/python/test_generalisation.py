"""Mirroring, training augmentation, the generalisation benchmark's perturbations and the MMD
prior penalty (the generalisation issue)."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from training.data.mirror import WORLD_MIRROR, mirror_local, mirror_map, mirror_poses
from training.data.pose import PoseSpec, decode, encode, forward_kinematics
from training.data.quat import quat_angle, quat_exp, quat_from_matrix, quat_inv, quat_mul, quat_to_matrix
from training.data.skeleton import Skeleton
from training.data.windows import WindowSet
from training.eval import perturb
from training.models import augment
from training.models.config import ConfigError, TrainConfig
from training.models.model import mmd_to_standard_normal

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def spec() -> PoseSpec:
    """The dataset skeleton and its training-mean reference rotations, as the app ships them."""
    data = json.loads((REPO / "public/skeleton.json").read_text())
    skeleton = Skeleton.from_json({k: data[k] for k in ("names", "parents", "offsets", "channels", "end_sites")})
    reference = (
        np.array([data["reference_rotations"][n] for n in data["names"]])
        if isinstance(data["reference_rotations"], dict)
        else np.array(data["reference_rotations"])
    )
    return PoseSpec(skeleton, reference)


def random_clip(spec: PoseSpec, frames: int = 40, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pose vectors near the reference pose, travelling forward."""
    rng = np.random.default_rng(seed)
    poses = np.zeros((frames, spec.dim))
    poses[:, 0] = 90 + rng.normal(0, 1, frames)
    poses[:, 2] = 3.0
    poses[:, 3] = 0.01
    poses[:, 4:] = 0.2 * np.sin(np.linspace(0, 3, frames))[:, None] * rng.normal(size=spec.dim - 4)
    return encode(spec, *decode(spec, poses, np.array([10.0, -5.0, 0.3])))  # as a BVH would give them


def test_quat_from_matrix_inverts_quat_to_matrix():
    q = quat_exp(np.random.default_rng(0).normal(size=(200, 3)) * 1.5)
    back = quat_from_matrix(quat_to_matrix(q))
    assert np.abs(np.minimum(np.abs(back - q).max(-1), np.abs(back + q).max(-1))).max() < 1e-9


def test_mirror_frames_map_offsets_exactly(spec):
    sigma, frames = mirror_map(spec)
    skeleton = spec.skeleton
    pairs = {"joint_Root": "joint_Root", "Hips": "Hips", "Neck": "Neck", "Shoulder_L": "Shoulder_R", "Toes_R": "Toes_L"}
    for name, image in pairs.items():
        assert skeleton.names[sigma[skeleton.index(name)]] == image
    for j in range(1, len(skeleton.names)):  # the root's child Hips has position channels, not its offset
        for c in np.flatnonzero(skeleton.parents == j):
            assert np.abs(frames[j] @ skeleton.offsets[sigma[c]] - skeleton.offsets[c]).max() < 0.05  # cm


def test_mirrored_positions_are_the_reflection_and_mirroring_twice_is_identity(spec):
    poses, root0 = random_clip(spec)
    mirrored, mirrored_root0 = mirror_poses(spec, poses, root0)
    twice, twice_root0 = mirror_poses(spec, mirrored, mirrored_root0)
    assert np.abs(twice - poses).max() < 1e-8 and np.abs(twice_root0 - root0).max() < 1e-8
    sigma, _ = mirror_map(spec)
    parents = spec.skeleton.parents
    original = forward_kinematics(parents, *decode(spec, poses, root0))[1]
    reflected = forward_kinematics(parents, *decode(spec, mirrored, mirrored_root0))[1][:, sigma]
    assert np.abs(reflected - original @ WORLD_MIRROR).max() < 0.1  # cm, the skeleton's own asymmetry (0.04)


def test_the_reference_pose_mirrors_onto_itself(spec):
    frames = len(spec.skeleton.names)
    rotations = spec.reference[None].copy()
    mirrored, _ = mirror_local(spec, rotations, np.broadcast_to(spec.skeleton.offsets, (1, frames, 3)).copy())
    below_hips = spec.rotating
    angles = np.degrees(quat_angle(quat_mul(quat_inv(rotations[0, below_hips]), mirrored[0, below_hips])))
    assert np.median(angles) < 5.0  # the training mean is nearly, not exactly, symmetric


def test_augmentation_limits_are_disjoint_from_the_benchmark():
    low, _high = perturb.CALIBRATION_DEG
    assert low > augment.MAX_OFFSET_DEG
    assert all(
        not augment.TIME_SCALE_LIMITS[0] <= s <= augment.TIME_SCALE_LIMITS[1] for s in perturb.TIME_SCALES.values()
    )
    assert all(
        not augment.BONE_SCALE_LIMITS[0] <= s <= augment.BONE_SCALE_LIMITS[1] for s in perturb.BONE_SCALES.values()
    )
    for bad in ({"offset_max_deg": 20.0}, {"time_scale": (0.8, 1.0)}, {"bone_scale": (1.0, 1.08)}):
        with pytest.raises(ConfigError, match="outside the training limits"):
            TrainConfig(**bad)


def _windows(spec, clips=3, frames=80) -> WindowSet:
    poses = np.concatenate([random_clip(spec, frames, seed)[0] for seed in range(clips)]).astype(np.float32)
    return WindowSet(
        torch.from_numpy(poses),
        np.arange(clips) * frames,
        np.full(clips, frames),
        np.zeros(clips, dtype=int),
        np.arange(clips),
        [f"clip{k}" for k in range(clips)],
    )


def test_no_augmentation_is_the_plain_batch(spec):
    windows = _windows(spec)
    ids, offsets = np.array([0, 1, 2]), np.array([0, 5, 29])
    pose, mask, style, _ = augment.augmented_batch(windows, ids, offsets, TrainConfig(), np.random.default_rng(0))
    plain, plain_mask, plain_style, _ = windows.gather(ids, offsets, 51)
    assert torch.equal(pose, plain) and torch.equal(mask, plain_mask) and torch.equal(style, plain_style)


def test_each_augmentation_does_what_it_says(spec):
    windows = _windows(spec)
    ids, offsets = np.array([0, 1, 2]), np.array([0, 5, 25])
    plain, _, _, _ = windows.gather(ids, offsets, 51)
    rng = np.random.default_rng(0)
    config = TrainConfig(offset_max_deg=15.0, offset_joint_fraction=1.0)
    shifted, _, _, _ = augment.augmented_batch(windows, ids, offsets, config, rng)
    assert torch.equal(shifted[..., :7], plain[..., :7])
    r0, r1 = (x[..., 7:].double().numpy().reshape(3, 51, -1, 3) for x in (plain, shifted))
    angle = np.degrees(quat_angle(quat_mul(quat_inv(quat_exp(r0)), quat_exp(r1))))  # [B, W, J]
    assert angle.max() <= 15.0 + 1e-3 and angle.max() > 5.0
    assert np.abs(angle - angle[:, :1]).max() < 1e-3  # one offset per joint and window, constant in time
    scaled, _, _, _ = augment.augmented_batch(windows, ids, offsets, TrainConfig(bone_scale=(1.05 - 1e-9, 1.05)), rng)
    assert torch.allclose(scaled[..., :3], plain[..., :3] * 1.05, rtol=1e-6, atol=1e-5) and torch.equal(
        scaled[..., 3:], plain[..., 3:]
    )
    slow, mask = augment.gather_time_scaled(windows, ids, offsets, 51, np.array([1.0, 1.0, 1.0]))
    assert torch.allclose(slow, plain) and bool(mask.all())
    fast, mask = augment.gather_time_scaled(windows, ids, offsets, 51, np.array([1.15, 1.15, 1.15]))
    assert torch.allclose(
        fast[:, 20],
        plain[:, 23] * 0
        + windows.poses[windows.clip_start[ids] + offsets + 23] * torch.tensor([1, 1.15, 1.15, 1.15] + [1] * 63),
    )
    assert not bool(mask[2].all())  # 25 + 1.15 * 50 runs past the 80-frame clip's end


def test_perturbations_change_what_they_say(spec):
    poses, root0 = random_clip(spec, frames=60)
    offset = perturb.perturb_clip(spec, "calibration", poses, root0, 30.0)
    names = spec.skeleton.names
    moved = {}
    for k, j in enumerate(spec.rotating):
        a, b = (quat_exp(p[:, 7 + 3 * k : 10 + 3 * k]) for p in (poses, offset))
        moved[names[j]] = np.degrees(quat_angle(quat_mul(quat_inv(a), b)))
    expected = {o.joint: o.degrees for o in perturb.calibration_offsets()}
    for name, angle in moved.items():
        assert np.allclose(angle, expected.get(name, 0.0), atol=1e-6), name
    assert len(perturb.perturb_clip(spec, "time x1.25", poses, root0, 30.0)) == 74  # 59 frame steps × 1.25 + 1
    assert len(perturb.perturb_clip(spec, "time x0.8", poses, root0, 30.0)) == 48
    bigger = perturb.perturb_clip(spec, "bones +8 %", poses, root0, 30.0)
    assert np.allclose(bigger[:, :3], poses[:, :3] * 1.08) and np.array_equal(bigger[:, 3:], poses[:, 3:])


def test_mmd_penalty_tells_the_prior_from_other_codes():
    torch.manual_seed(0)
    matched = torch.stack([mmd_to_standard_normal(torch.randn(200, 50)) for _ in range(20)])
    assert abs(matched.mean().item()) < 2e-3
    squeezed = torch.randn(200, 50) * torch.linspace(0.1, 2.0, 50)
    squeezed.requires_grad_(True)
    penalty = mmd_to_standard_normal(squeezed)
    penalty.backward()
    assert penalty.item() > 10 * matched.std().item() and torch.isfinite(squeezed.grad).all()


@pytest.fixture(scope="module")
def small_cache(tmp_path_factory, dataset_skeleton):
    from conftest import write_synthetic_cache

    return write_synthetic_cache(tmp_path_factory.mktemp("warm") / "data", 12, 120, dataset_skeleton)


SMALL = dict(
    latent_dim=8,
    encoder_sizes=(16, 16, 8),
    decoder_sizes=(16, 16),
    discriminator_sizes=(16, 8),
    window=31,
    stride=4,
    batch_size=32,
    threads=1,
)


def test_a_warm_start_decodes_as_its_source_under_a_floored_normaliser(small_cache):
    from training.data.dataset import load_cache
    from training.models.train import build_model, warm_start_

    meta = load_cache(small_cache).meta
    for kind in ("sae", "asae", "casae", "dasae"):
        source = build_model(TrainConfig(kind=kind, **SMALL), meta).eval()
        target = build_model(TrainConfig(kind=kind, std_floor_deg=5.0, **SMALL), meta)
        floored = target.ae.norm.std.clone()
        assert (floored > source.ae.norm.std).any(), "the synthetic data should have channels under the floor"
        warm_start_(target, source.state_dict())
        target.eval()
        assert torch.equal(target.ae.norm.std, floored)
        latent = torch.randn(2, 31, source.ae.decoder.layers[0].input_size)  # [B, T, Z + cond]
        torch.testing.assert_close(
            target.ae.decode(latent[..., :8], latent[..., 8:] if source.ae.cond_dim else None),
            source.ae.decode(latent[..., :8], latent[..., 8:] if source.ae.cond_dim else None),
            atol=1e-5,
            rtol=1e-5,
        )
        for name in ("ae.encoder.layers.0.weight_ih_l0", "ae.decoder.layers.0.weight_ih_l0"):
            assert torch.equal(target.state_dict()[name], source.state_dict()[name]), (kind, name)


def test_a_dasae_warm_started_with_the_content_adversary_keeps_its_source_and_a_fresh_d_k(small_cache):
    from training.data.dataset import load_cache
    from training.models.train import build_model, warm_start_

    meta = load_cache(small_cache).meta
    source = build_model(TrainConfig(kind="dasae", **SMALL), meta)
    target = build_model(TrainConfig(kind="dasae", content_adversary_weight=0.05, **SMALL), meta)
    fresh = {k: v.clone() for k, v in target.state_dict().items() if k.startswith("disc.content_from_code.")}
    assert fresh and not any(k.startswith("disc.content_from_code.") for k in source.state_dict())
    warm_start_(target, source.state_dict())
    for name, value in target.state_dict().items():
        assert torch.equal(value, fresh[name] if name in fresh else source.state_dict()[name]), name


def test_a_run_warm_starts_from_a_weights_file_and_says_so(small_cache, tmp_path):
    from training.models.checkpoint import load_checkpoint
    from training.models.train import train

    source_run = train(TrainConfig(kind="asae", epochs=1, name="source", **SMALL), small_cache, tmp_path, quiet=True)
    warm = train(
        TrainConfig(
            kind="asae", epochs=1, std_floor_deg=5.0, warm_start=str(source_run / "best.pt"), name="warm", **SMALL
        ),
        small_cache,
        tmp_path,
        quiet=True,
    )
    assert f"weights from {source_run / 'best.pt'}" in (warm / "train.log").read_text()
    saved = load_checkpoint(warm / "last.pt")
    assert saved["config"].warm_start == str(source_run / "best.pt")
    from training.export.promote import promote

    shipped = tmp_path / "checkpoints"
    promote(source_run, shipped)  # the source's log sits beside its weights as train.log ...
    promote(warm, shipped / "warm-as-source")  # ... and a fine-tune's as finetune.log
    assert (shipped / "source" / "train.log").exists()
    assert (shipped / "warm-as-source" / "warm" / "finetune.log").exists()
    assert not (shipped / "warm-as-source" / "warm" / "train.log").exists()
    with pytest.raises(Exception, match=r"no such|not found|No such"):
        train(
            TrainConfig(kind="asae", epochs=1, warm_start=str(tmp_path / "missing.pt"), name="missing", **SMALL),
            small_cache,
            tmp_path,
            quiet=True,
        )
