"""eval/transfer.py: the style-transfer measures on data whose answer is known. The judges are
small classifiers of fixed seeds fitted for a few steps on the synthetic windows: the
identities hold whatever they predict; the fitting only makes their labels vary."""

from dataclasses import asdict

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from conftest import write_synthetic_cache
from training.data.dataset import load_cache
from training.data.pose import PoseSpec, joint_rotations
from training.eval import metrics as M
from training.eval import transfer as T
from training.models.checkpoint import STYLE_CLASSIFIER, data_signature, save_checkpoint
from training.models.model import StyleClassifier
from training.models.shipped import JUDGES, STYLE_CLASSIFIER_ID
from training.models.styleclf import StyleClassifierConfig, build_classifier

STYLES, CONTENTS = 4, 3
CLIPS, PER_CLIP, FRAMES = 12, 4, 10


def transfer_measures(judges, spec, inputs, outputs, target, content, clips, real):
    """One judge pair's measures of a transfer (transfer.by_judges with that pair alone)."""
    return T.by_judges({"x": judges}, {"x": real}, spec, inputs, outputs, target, content, clips)["x"]


@pytest.fixture(scope="module")
def spec(dataset_skeleton) -> PoseSpec:
    """The dataset skeleton with random reference rotations (so they enter every angle)."""
    reference = np.random.default_rng(0).standard_normal((len(dataset_skeleton.names), 4))
    return PoseSpec(dataset_skeleton, reference / np.linalg.norm(reference, axis=1, keepdims=True))


@pytest.fixture(scope="module")
def meta(spec) -> dict:
    return {
        "dim": spec.dim,
        "styles": [f"s{k}" for k in range(STYLES)],
        "contents": [f"c{k}" for k in range(CONTENTS)],
        "mean_pose": [0.0] * spec.dim,
        "std_pose": [1.0] * spec.dim,
    }


def fitted(model: StyleClassifier, windows: np.ndarray, labels: np.ndarray, steps: int = 8) -> StyleClassifier:
    """A few Adam steps on the windows, so that the judge's labels vary (it need not be good)."""
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-2)
    x, y = torch.as_tensor(windows, dtype=torch.float32), torch.as_tensor(labels)
    for _ in range(steps):
        loss = F.cross_entropy(model(x), y)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return model.eval()


def quick_judges(meta: dict, test_set, seed: int, sizes: tuple[int, ...]) -> T.Judges:
    windows, style, content, _ = test_set
    torch.manual_seed(seed)
    return T.Judges(
        fitted(build_classifier(meta, "style", sizes), windows, style),
        fitted(build_classifier(meta, "content", sizes), windows, content),
    )


@pytest.fixture(scope="module")
def test_set(spec):
    """CLIPS clips of PER_CLIP windows [N, FRAMES, D]; clip c has style c % 4, content c % 3,
    each shifting a part of the pose vector."""
    rng = np.random.default_rng(1)
    clip = np.repeat(np.arange(CLIPS), PER_CLIP)  # [N]
    windows = 0.6 * rng.standard_normal((len(clip), FRAMES, spec.dim))
    windows[..., 4:30] += 0.3 * (clip % STYLES)[:, None, None]
    windows[..., 30:] += 0.3 * (clip % CONTENTS)[:, None, None]
    return windows, clip % STYLES, clip % CONTENTS, np.array([f"clip{c:02d}" for c in clip])


@pytest.fixture(scope="module")
def judges(meta, test_set) -> T.Judges:
    return quick_judges(meta, test_set, 0, (16, 8))


def restyle_identity(judges, spec, test_set):
    """Every window to each other style, the output being the input."""
    windows, style, content, clips = test_set
    source, target = T.other_styles(style, STYLES)
    inputs = windows[source]
    measures = transfer_measures(
        judges,
        spec,
        inputs,
        T.identity_outputs(inputs),
        target,
        content[source],
        clips[source],
        T.features(judges.content, windows),
    )
    return measures, source, target


def test_other_styles_lays_out_each_window_to_every_other_style_in_turn():
    source, target = T.other_styles(np.array([2, 0]), 3)
    assert source.tolist() == [0, 0, 1, 1] and target.tolist() == [0, 1, 1, 2]


def test_identity_keeps_the_content_accuracy_of_real_windows_and_moves_no_joint(judges, spec, test_set):
    windows, style, content, _ = test_set
    measures, _, _ = restyle_identity(judges, spec, test_set)
    real_content = (T.labels(judges.content, windows) == content).mean()
    assert measures["content_accuracy"]["value"] == real_content
    assert all(abs(measures["geodesic_rad"][k]) <= 1e-9 for k in ("value", "low", "high"))
    assert measures["windows"] == len(windows) * (STYLES - 1)
    # a window is called one style: a hit for one of its S − 1 targets if that is not its own
    real_style = (T.labels(judges.style, windows) == style).mean()
    assert measures["style_accuracy"]["value"] == pytest.approx((1 - real_style) / (STYLES - 1), abs=1e-12)
    # the real windows themselves are at FID 0 from themselves
    same = T.judge_measures(judges, windows, style, content, test_set[3], T.features(judges.content, windows))
    assert abs(same["content_fid"]) < 1e-6


def test_replace_outputs_are_real_windows_of_the_target_style(judges, spec, test_set):
    windows, style, content, clips = test_set
    source, target = T.other_styles(style, STYLES)
    chosen = T.replace_indices(style, target, np.random.default_rng(5))
    outputs = T.replace_outputs(windows, style, target, np.random.default_rng(5))
    assert np.array_equal(outputs, windows[chosen]) and np.array_equal(style[chosen], target)
    assert len(np.unique(chosen)) > STYLES  # drawn among each style's windows, not one per style
    measures = transfer_measures(
        judges,
        spec,
        windows[source],
        outputs,
        target,
        content[source],
        clips[source],
        T.features(judges.content, windows),
    )
    own = (T.labels(judges.style, windows) == style)[chosen].mean()  # the classifier on those real windows
    assert measures["style_accuracy"]["value"] == own
    assert measures["geodesic_rad"]["low"] > 0.1
    with pytest.raises(ValueError, match="no window of style 3"):
        T.replace_indices(np.array([0, 1, 2]), np.array([3]), np.random.default_rng(0))


def test_geodesic_distance_of_one_joint_turned_about_its_axis_is_the_angle_over_the_joints(spec):
    rng = np.random.default_rng(2)
    inputs = 0.5 * rng.standard_normal((6, FRAMES, spec.dim))
    joints = (spec.dim - 4) // 3  # the Hips tilt and the rotating joints: 21
    k, angle = 7, 0.7
    r = inputs[..., 4 + 3 * k : 7 + 3 * k]  # [N, W, 3] joint k's exp-map
    outputs = inputs.copy()
    outputs[..., 4 + 3 * k : 7 + 3 * k] = r + angle * r / np.linalg.norm(r, axis=-1, keepdims=True)
    outputs[..., :4] += 1.0  # root height, velocity and heading rate are not rotations
    np.testing.assert_allclose(T.geodesic_distance(spec, inputs, outputs), angle / joints, rtol=0, atol=1e-12)
    # the angle is 2·acos(|⟨q1, q2⟩|), here on unrelated poses
    other = rng.standard_normal(inputs.shape)
    dot = (joint_rotations(spec, inputs) * joint_rotations(spec, other)).sum(-1)
    np.testing.assert_allclose(
        T.rotation_angles(spec, inputs, other), 2 * np.arccos(np.clip(np.abs(dot), 0, 1)), rtol=0, atol=1e-6
    )


def test_intervals_are_by_clip(judges, spec, test_set):
    """Windows identical within each clip, as many per clip: the interval is bootstrap_mean's of
    the clip means, draw for draw, and wider than the window bootstrap's."""
    windows, style, content, clips = test_set
    first = windows[::PER_CLIP]  # [C, W, D] one window per clip
    inputs = np.repeat(first, PER_CLIP, axis=0)  # [C, W, D] -> [N, W, D]
    turned = first + np.random.default_rng(3).uniform(0, 1, (CLIPS, 1, 1))  # a different change per clip
    outputs = np.repeat(turned, PER_CLIP, axis=0)
    real = T.features(judges.content, windows)
    measures = transfer_measures(judges, spec, inputs, outputs, style, content, clips, real)
    by_clip = M.bootstrap_mean(T.geodesic_distance(spec, first, turned)).to_dict()
    assert measures["geodesic_rad"] == pytest.approx(by_clip, rel=1e-12)
    per_window = M.bootstrap_mean(T.geodesic_distance(spec, inputs, outputs))
    assert measures["geodesic_rad"]["high"] - measures["geodesic_rad"]["low"] > 1.5 * (per_window.high - per_window.low)
    hit = (T.labels(judges.content, outputs) == content).astype(float)
    assert measures["content_accuracy"] == M.clip_bootstrap_mean(hit, clips).to_dict()


def test_every_row_is_measured_by_every_judge_pair(judges, meta, spec, test_set):
    windows, style, content, clips = test_set
    pairs = {"a": judges, "b": quick_judges(meta, test_set, 1, (12, 6))}
    real = T.reference_features(pairs, windows)
    rows = T.reference_rows(pairs, real, spec, windows, style, content, clips, STYLES, np.random.default_rng(0))
    assert set(rows) == {"identity", "replace"} and all(set(row) == {"a", "b"} for row in rows.values())
    for pair in pairs:
        assert rows["identity"][pair]["geodesic_rad"]["high"] <= 1e-9
        assert rows["replace"][pair]["geodesic_rad"]["low"] > 0.1
    assert rows["identity"]["a"] == restyle_identity(judges, spec, test_set)[0]


def write_judge(path, cache, fields: dict) -> None:
    """A promoted judge checkpoint (what promote keeps), of an untrained classifier."""
    config = StyleClassifierConfig(**fields)
    model = build_classifier(cache.meta, config.label, config.sizes)
    save_checkpoint(
        path,
        {
            "kind": STYLE_CLASSIFIER,
            "config": asdict(config),
            "styles": cache.meta["styles"],
            "data": data_signature(cache.meta),
            "split_hash": cache.split_hash,
            "model": model.state_dict(),
        },
    )


def test_a_judge_pair_with_a_missing_checkpoint_is_reported_by_path(tmp_path, dataset_skeleton):
    cache = load_cache(write_synthetic_cache(tmp_path / "data", 6, 60, dataset_skeleton))
    checkpoints = tmp_path / "checkpoints"
    paths = T.judge_paths(checkpoints)
    assert paths["a"]["style"] == checkpoints / STYLE_CLASSIFIER_ID / "weights.pt"
    assert paths["b"]["content"] == checkpoints / "judge-b-content" / "weights.pt"
    found, missing = T.load_judges(checkpoints, cache)
    assert found == {} and missing == [paths[p][r] for p in ("a", "b") for r in ("style", "content")]
    for pair, role in (("a", "style"), ("a", "content"), ("b", "style")):
        write_judge(paths[pair][role], cache, JUDGES[pair][role])
    found, missing = T.load_judges(checkpoints, cache)
    assert set(found) == {"a"} and missing == [paths["b"]["content"]]
    assert [layer.hidden_size for layer in found["a"].style.layers] == [100, 100]
    write_judge(paths["b"]["content"], cache, JUDGES["b"]["content"])
    found, missing = T.load_judges(checkpoints, cache)
    assert set(found) == {"a", "b"} and missing == []
    assert [layer.hidden_size for layer in found["b"].content.layers] == [64, 64]


def test_a_linear_probe_names_a_label_the_code_carries_and_not_one_it_does_not():
    rng = np.random.default_rng(0)
    labels = rng.integers(0, 4, 400)
    carrying = np.eye(4)[labels] + 0.1 * rng.standard_normal((400, 4))  # [N, 4]: the label, a little noise
    blind = rng.standard_normal((400, 4))  # [N, 4]: nothing of it
    assert T.probe_hits(carrying[:300], labels[:300], carrying[300:], labels[300:]).mean() == 1.0
    assert T.probe_hits(blind[:300], labels[:300], blind[300:], labels[300:]).mean() < 0.45  # chance 0.25
