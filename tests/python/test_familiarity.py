"""The familiarity scale (training/export/familiarity.py): the windows a clip is cut into, the
fixture the TypeScript measure is held to (what the committed weights compute), and the
manifest's percentiles (what the test split gives)."""

import json

import numpy as np
import pytest
import torch

from conftest import REPO
from training.data.pose import read_pose_spec
from training.export.familiarity import (
    FAMILIARITY_SPLIT,
    FAMILIARITY_STRIDE,
    cut_windows,
    read_clips,
    scale_entry,
    split_readings,
    synthetic_entries,
    window_starts,
)
from training.models.checkpoint import load_checkpoint, model_from_checkpoint
from training.models.shipped import EXPORTED_MODEL_IDS

MANIFEST = json.loads((REPO / "public/models/manifest.json").read_text())
ENTRIES = {entry["id"]: entry for entry in MANIFEST["models"]}
FIXTURE = json.loads((REPO / "tests/fixtures/models/familiarity.json").read_text())


def shipped(model_id):
    saved = load_checkpoint(REPO / "checkpoints" / model_id / "weights.pt")
    torch.set_num_threads(1)
    return model_from_checkpoint(saved).ae, saved["config"]


def verdict(reading, scale):
    """The app's verdict (web/src/model/familiarity.ts): the further out of median and worst window."""

    def place(value, p):
        return 0 if value <= p["p90"] else 1 if value <= p["p99"] else 2

    return ("typical", "unusual", "far-outside")[
        max(place(reading.median_cm, scale["median_window_cm"]), place(reading.worst_cm, scale["worst_window_cm"]))
    ]


def test_windows_start_every_stride_frames_and_a_short_clip_is_one_padded_window():
    assert window_starts(101, 51, 25).tolist() == [0, 25, 50]
    assert window_starts(100, 51, 25).tolist() == [0, 25]
    assert window_starts(40, 51, 25).tolist() == [0]
    poses = np.arange(6.0).reshape(3, 2)
    windows, real = cut_windows(poses, 5, 25)
    assert windows.reshape(-1).tolist() == [0, 1, 2, 3, 4, 5, 4, 5, 4, 5]
    assert real.tolist() == [[True, True, True, False, False]]


def test_every_shipped_model_has_a_scale_and_a_fixture():
    for model_id in EXPORTED_MODEL_IDS:
        scale = ENTRIES[model_id]["familiarity"]
        assert scale["window"] == ENTRIES[model_id]["window"] and scale["stride"] == FAMILIARITY_STRIDE
        assert scale["clips"]["split"] == FAMILIARITY_SPLIT
        for key in ("median_window_cm", "worst_window_cm"):
            assert scale[key]["p50"] <= scale[key]["p90"] <= scale[key]["p99"], (model_id, key)
        assert FIXTURE["models"][model_id]["window"] == scale["window"]


@pytest.mark.parametrize("model_id", EXPORTED_MODEL_IDS)
def test_fixture_is_what_the_committed_weights_compute(model_id):
    ae, config = shipped(model_id)
    spec = read_pose_spec(REPO / "public/skeleton.json")
    again = synthetic_entries(ae, spec, config.window, ENTRIES[model_id]["styles"], FIXTURE["clips"])
    committed = FIXTURE["models"][model_id]["synthetic"]
    assert [e["clip"] for e in again] == [e["clip"] for e in committed] == [c["name"] for c in FIXTURE["clips"]]
    for mine, theirs in zip(again, committed):
        assert mine["style"] == theirs["style"]
        assert np.allclose(mine["window_errors_cm"], theirs["window_errors_cm"], rtol=1e-5, atol=1e-5), model_id


@pytest.mark.parametrize("model_id", EXPORTED_MODEL_IDS)
def test_the_test_clip_reads_typical_and_shuffled_in_time_far_outside(model_id, real_cache):
    """What the browser test checks in the page (tests/e2e/familiarity.mjs), here from the cache."""
    from training.data.dataset import load_cache

    cache = load_cache(real_cache)
    ae, config = shipped(model_id)
    scale, expected = ENTRIES[model_id]["familiarity"], FIXTURE["models"][model_id]["test_clip"]
    assert scale["clips"]["split_hash"] == cache.split_hash, "the scale was measured on another split"
    clip = next(c for c in cache.split(FAMILIARITY_SPLIT) if c.name == expected["name"])
    poses = np.asarray(cache.clip_poses(clip))
    style = cache.meta["styles"].index(expected["style"])
    shuffled = poses[np.random.default_rng(0).permutation(len(poses))]
    reading, mixed = read_clips(
        ae, cache.spec, config.window, [(clip.name, style, poses), ("shuffled", style, shuffled)]
    )
    assert np.allclose(reading.window_errors_cm, expected["window_errors_cm"], rtol=1e-5, atol=1e-5)
    assert verdict(reading, scale) == "typical"
    assert verdict(mixed, scale) == "far-outside", (mixed.median_cm, mixed.worst_cm, scale)


def test_the_manifests_percentiles_are_the_test_splits(real_cache):
    """One model's scale recomputed in full (the others are computed by the same code)."""
    from training.data.dataset import load_cache

    cache = load_cache(real_cache)
    model_id = EXPORTED_MODEL_IDS[0]
    ae, config = shipped(model_id)
    readings = split_readings(ae, cache, config.window)
    assert scale_entry(readings, cache, config.window) == ENTRIES[model_id]["familiarity"]
