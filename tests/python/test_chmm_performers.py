"""training/chmm/performers.py: the Analyse panel's reading of a clip, on clips whose answer is
known — the training data's own test walks (in set, called a walk) and the same frames
shuffled in time (out of set) — and the part counts over readings."""

import json

import numpy as np

from conftest import REPO
from training.chmm.export import load_params
from training.chmm.performers import clip_reading, part_summary
from training.data.dataset import load_cache
from training.eval.performers import PerformerClip

MODEL = REPO / "public/chmm/chmm-d2.json"


def _reading(clip: PerformerClip) -> dict:
    doc = json.loads(MODEL.read_text())
    params, pca = load_params(doc)
    return clip_reading(clip, params, pca, list(doc["contents"]), doc["out_of_set"]["per_frame_threshold"])


def test_a_test_split_walk_is_a_walk_in_set_and_shuffled_it_is_out_of_set(real_cache):
    cache = load_cache(real_cache)
    walk = next(c for c in cache.split("test") if c.content == "walk")
    poses = cache.clip_poses(walk)
    as_is = PerformerClip("cmu-on-cc-rig/007_01.bvh", "cmu-on-cc-rig", "7", len(poses), 30.0, poses)
    reading = _reading(as_is)
    assert reading["walk"] and reading["content"] in ("walk", "walk-turn-left", "walk-turn-right")
    assert not reading["out_of_set"] and 0 < reading["posterior"] <= 1
    shuffled = PerformerClip(
        "reactidle/x.bvh", "reactidle", "1", len(poses), 30.0, np.random.default_rng(0).permutation(poses)
    )
    other = _reading(shuffled)
    assert not other["walk"] and other["out_of_set"]
    assert other["log_likelihood_per_frame"] < reading["log_likelihood_per_frame"]

    summary = part_summary([reading, other])
    assert summary["clips"] == 2 and summary["out_of_set"] == 1
    assert summary["walks"]["clips"] == 1 and summary["walks"]["called_a_walk_content"] == 1
    assert summary["walks"]["out_of_set"] == 0 and sum(summary["walks"]["called"].values()) == 1
