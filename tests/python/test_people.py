"""Remedies for other people (issue 24) and the transfer losses (issue 25) in training: other
performers' clips as unlabelled windows beside the labelled ones, per-clip calibration, DASAE's
cycle consistency and its content adversary on the style code."""

import numpy as np
import pytest
import torch
from test_models import TINY as MODEL_TINY

from conftest import write_synthetic_cache
from training.data.dataset import CacheError, load_cache
from training.data.pose import offset_rotations, rotation_offsets
from training.data.quat import quat_exp, quat_log, quat_mul
from training.data.windows import UNLABELLED, UNLABELLED_FILE, WindowSet
from training.models.config import ConfigError, TrainConfig
from training.models.loop import _with_unlabelled, unlabelled_draws
from training.models.train import build_model, make_optimizers, style_accuracy, train, train_step

TINY = {**MODEL_TINY, "batch_size": 16}  # test_models.py's tiny model, in smaller batches


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory, dataset_skeleton):
    return write_synthetic_cache(tmp_path_factory.mktemp("people") / "data", 12, 80, dataset_skeleton)


def write_unlabelled(cache_dir, frames=(90, 40, 60)):
    """Three clips of the cache's own poses, offset, under two archive folders."""
    cache = load_cache(cache_dir)
    poses = np.asarray(cache.poses[: sum(frames)], dtype=np.float32) + 0.05
    names = ["other-performers/reactidle/a.bvh", "other-performers/reactidle/b.bvh", "other-performers/cmu/c.bvh"]
    np.savez(cache_dir / UNLABELLED_FILE, poses=poses, clip_frames=np.array(frames), names=np.array(names))
    return poses


def test_unlabelled_clips_load_without_labels_and_refuse_another_cache(cache_dir):
    poses = write_unlabelled(cache_dir)
    dim = load_cache(cache_dir).meta["dim"]
    windows = WindowSet.unlabelled(cache_dir, dim)
    assert list(windows.clip_start) == [0, 90, 130] and list(windows.clip_frames) == [90, 40, 60]
    assert (windows.style == UNLABELLED).all() and (windows.content == UNLABELLED).all()
    np.testing.assert_array_equal(windows.poses.numpy(), poses)
    with pytest.raises(CacheError, match=f"{UNLABELLED_FILE}.*do not fit"):
        WindowSet.unlabelled(cache_dir, dim + 3)
    with pytest.raises(CacheError, match="prepare-performers"):
        WindowSet.unlabelled(cache_dir / "elsewhere", dim)


def test_unlabelled_windows_join_each_batch_with_every_folder_alike(cache_dir):
    write_unlabelled(cache_dir, frames=(150, 150, 40))  # reactidle/ has most of the windows
    cache = load_cache(cache_dir)
    unlabelled = WindowSet.unlabelled(cache_dir, cache.meta["dim"])
    labelled = WindowSet.from_cache(cache, "train").gather(np.zeros(4, dtype=np.int64), np.zeros(4, dtype=np.int64), 31)
    config = TrainConfig(kind="asae", unlabelled_fraction=600 / 604, **TINY)  # 600 unlabelled beside the 4
    rng = np.random.default_rng(0)
    pose, mask, style, content = _with_unlabelled(
        labelled, unlabelled, unlabelled_draws(unlabelled, config, rng), config, rng
    )
    assert pose.shape[0] == mask.shape[0] == 604 and (style[4:] == UNLABELLED).all() and (content[:4] >= 0).all()
    few = TrainConfig(kind="asae", unlabelled_fraction=0.01, **TINY)
    assert len(_with_unlabelled(labelled, unlabelled, unlabelled_draws(unlabelled, few, rng), few, rng)[0]) == 5
    # each window's first frame tells its clip: clip c (a rows, b rows, c rows) starts at row 0, 150, 300
    firsts = pose[4:, 0]
    from_cmu = sum(bool(torch.isclose(f, unlabelled.poses[300:340]).all(-1).any()) for f in firsts)
    assert 0.4 < from_cmu / 600 < 0.6, from_cmu  # half, though it has 1 window of every 13


def test_a_run_with_unlabelled_windows_trains_every_kind_and_skips_their_labels(cache_dir, tmp_path):
    write_unlabelled(cache_dir)
    for kind in ("asae", "casae", "dasae"):
        run = train(
            TrainConfig(kind=kind, unlabelled_fraction=0.3, name=kind, time_budget_minutes=0.05, **TINY),
            cache_dir,
            tmp_path,
            quiet=True,
        )
        history = torch.load(run / "last.pt", weights_only=False)["history"]
        assert all(np.isfinite(v) for v in history[-1]["train"].values()), history[-1]
    logits = torch.tensor([[2.0, 0.0], [0.0, 2.0], [2.0, 0.0]])
    assert style_accuracy(logits, torch.tensor([0, 0, UNLABELLED])) == 0.5  # the unlabelled one is not counted
    model = build_model(TrainConfig(kind="casae", **TINY), load_cache(cache_dir).meta)
    _, one_hot = model.encode(torch.zeros(2, 31, model.ae.norm.mean.shape[0]), torch.tensor([1, UNLABELLED]))
    assert one_hot.tolist()[1] == [0.0] * model.ae.num_styles and one_hot[0, 1] == 1.0


def steps_on_one_batch(model, config: TrainConfig, cache, steps: int = 30) -> tuple[dict, dict, tuple]:
    """The logged losses of the first and the last of `steps` + 1 training steps on one batch of
    16 windows, and the batch (pose, mask, style, content)."""
    optimizers = make_optimizers(model, config)
    windows = WindowSet.from_cache(cache, "train")
    ids, offsets = windows.starts(config.window, config.stride)
    pose, mask, style, content = windows.gather(ids[:16], offsets[:16], config.window)
    first = last = train_step(model, model, optimizers, config, pose, mask, style, content)
    for _ in range(steps):
        last = train_step(model, model, optimizers, config, pose, mask, style, content)
    return first, last, (pose, mask, style, content)


def test_dasae_cycle_and_content_adversary_train_and_are_dasae_s_alone(cache_dir):
    torch.manual_seed(0)
    cache = load_cache(cache_dir)
    config = TrainConfig(kind="dasae", style_code_dim=3, cycle_weight=0.01, content_adversary_weight=0.01, **TINY)
    model = build_model(config, cache.meta)
    first, last, _ = steps_on_one_batch(model, config, cache)
    assert {"cycle", "d_k", "d_k_acc"} <= set(first) and last["cycle"] < first["cycle"], (first, last)
    assert model.disc.content_from_code is not None and model.disc.content_from_code[-1].out_features == len(
        cache.meta["contents"]
    )
    for field in ("cycle_weight", "content_adversary_weight", "transfer_content_weight", "transfer_style_weight"):
        with pytest.raises(ConfigError, match="DASAE"):
            TrainConfig(kind="asae", **{field: 0.1})
    with pytest.raises(ConfigError, match="unlabelled_fraction"):
        TrainConfig(kind="asae", unlabelled_fraction=1.0)


def test_classifiers_in_the_transfer_loss_are_read_frozen_and_stay_out_of_the_checkpoint(cache_dir, tmp_path):
    from training.models.checkpoint import CheckpointError
    from training.models.shipped import LOSS_CLASSIFIERS
    from training.models.styleclf import build_classifier
    from training.models.train import attach_loss_classifiers_

    torch.manual_seed(0)
    cache = load_cache(cache_dir)
    config = TrainConfig(
        kind="dasae",
        style_code_dim=3,
        transfer_content_weight=1.0,
        transfer_style_weight=1.0,
        loss_classifiers=str(tmp_path),
        **TINY,
    )
    model = build_model(config, cache.meta)
    with pytest.raises(CheckpointError, match=r"loss-style/weights\.pt"):
        attach_loss_classifiers_(model, config, cache)
    assert {LOSS_CLASSIFIERS["style"]["name"], LOSS_CLASSIFIERS["content"]["name"]} == {"loss-style", "loss-content"}
    style_clf, content_clf = (build_classifier(cache.meta, label, (8,)) for label in ("style", "content"))
    frozen = {k: v.clone() for k, v in content_clf.state_dict().items()}
    model.attach_loss_classifiers(style_clf, content_clf)
    first, last, (pose, _, style, _) = steps_on_one_batch(model, config, cache)
    # the autoencoder learns to please the frozen classifiers, which do not learn (the synthetic
    # walks are of one content: its cross-entropy is 0 there)
    assert last["transfer_style"] < first["transfer_style"], (first, last)
    assert last["transfer_content"] == 0.0 and len(cache.meta["contents"]) == 1
    for key, value in content_clf.state_dict().items():
        assert torch.equal(value, frozen[key]), key
    assert not any("classifier" in key or "loss" in key for key in model.state_dict())
    model.eval()
    assert "transfer_content" not in model(pose, style, "autoencoder")  # validation: reconstruction alone


def test_calibration_removes_a_clip_s_constant_offsets_and_restores_them(cache_dir):
    cache = load_cache(cache_dir)
    clip = np.asarray(cache.clip_poses(cache.clips[0]), dtype=np.float64)  # [F, D]
    joints = (clip.shape[1] - 4) // 3
    tilt = quat_exp(np.random.default_rng(0).normal(scale=0.3, size=(joints, 3)))  # [21, 4] a rig's offsets
    offset_clip = offset_rotations(clip, tilt)
    found = rotation_offsets(offset_clip)
    # the mean of q ⊗ t is the mean of q, then ⊗ t: the rig's offsets are found on top of the clip's own mean
    own = rotation_offsets(clip)
    np.testing.assert_allclose(quat_log(found), quat_log(quat_mul(own, tilt)), atol=1e-9)
    calibrated = offset_rotations(offset_clip, found, inverse=True)
    left = np.linalg.norm(quat_log(rotation_offsets(calibrated)), axis=-1)  # nothing constant is left
    assert left.max() < 1e-6, left.max()
    np.testing.assert_allclose(offset_rotations(calibrated, found), offset_clip, atol=1e-9)
    half = quat_log(rotation_offsets(offset_clip, 0.5))
    np.testing.assert_allclose(half, 0.5 * quat_log(found), atol=1e-9)
    np.testing.assert_allclose(calibrated[:, :4], clip[:, :4])  # the root's height, travel, turn untouched


def test_a_code_per_segment_holds_each_part_over_its_frames_and_trains(cache_dir, tmp_path):
    from training.models.model import hold_segments, segment_ends

    assert segment_ends(51, 3).tolist() == [16, 33, 50] and segment_ends(7, 1).tolist() == [6]
    code = torch.arange(6.0).reshape(1, 6)  # 3 segments of Z = 2
    held = hold_segments(code, 7, 3)  # frames 0-2 segment 0, 3-4 segment 1, 5-6 segment 2
    assert held[0, :, 0].tolist() == [0, 0, 0, 2, 2, 4, 4] and held.shape == (1, 7, 2)
    assert torch.equal(hold_segments(code, 4, 1), code[:, None].expand(-1, 4, -1))
    config = TrainConfig(kind="asae", code_segments=3, name="segments", time_budget_minutes=0.05, **TINY)
    model = build_model(config, load_cache(cache_dir).meta)
    pose = torch.randn(4, 31, model.ae.norm.mean.shape[0])
    content = model.ae.encode(pose)[0]
    assert content.shape == (4, 3 * TINY["latent_dim"]) and model.disc.prior[0].in_features == 3 * TINY["latent_dim"]
    # the first segment's code sees only its own frames (the encoder runs forward in time)
    later = pose.clone()
    later[:, 20:] += 1.0
    model.eval()
    first, changed = model.ae.encode(pose)[0], model.ae.encode(later)[0]
    z = TINY["latent_dim"]
    assert torch.allclose(first[:, :z], changed[:, :z]) and not torch.allclose(first[:, z:], changed[:, z:])
    run = train(config, cache_dir, tmp_path, quiet=True)
    assert np.isfinite(torch.load(run / "last.pt", weights_only=False)["history"][-1]["val"]["rec"])
    with pytest.raises(ConfigError, match="code_segments"):
        TrainConfig(kind="svae", code_segments=2)
