"""`python -m training chmm-missing`: where the confusable pair's missing-pair test clips go, and why.

docs/results/chmm.json has the two contents of the pair setting at about 0 % on missing pairs,
far below a two-class task's 50 %. This retrains one task of that experiment (the pair of
chmm.json, split 0, the full training set; the same code, configuration and seed) with the
per-pair HMMs and the one-hot CHMMs and, for the test clips of seen and of missing pairs,
counts: content right (eq. 4.5), style right (§4.4.5), and sent to the *other* content's model
of the clip's own style — which exists, because missing_pairs never lets two consecutive
contents miss the same style. A control scores the same clips with their own style taken from
both contents (neither has it): if the content is then near chance for seen pairs too, the
content signal was in the (content, style) model all along, and a style missing from one
content hands its clips to the other. Writes docs/results/chmm-missing-pairs.json; the
renderer (scripts/render/chmm.mjs `chmm_missing`) states the finding by rule.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..data.dataset import Cache
from .experiment import ExperimentConfig, make_task, run_stage
from .features import fit_pca
from .summary import counts, predictions

MODELS = ("hmm-pairs", "chmm-onehot")


def _groups(
    scores: np.ndarray, frames: np.ndarray, content: np.ndarray, style: np.ndarray, missing: np.ndarray
) -> dict:
    """Counts per group ("seen", "missing") of clips scored [K, C, S] with true labels [K]."""
    k = np.arange(len(scores))
    predicted_content, predicted_style = predictions(scores)
    control = scores.copy()
    control[k, :, style] = -np.inf  # the clip's own style, for every content
    control_content, _ = predictions(control)
    other = 1 - content  # two contents
    margin = (scores[k, other, style] - scores[k, content].max(1)) / frames  # per model frame
    out = {}
    for group, mask in (("seen", ~missing), ("missing", missing)):
        out[group] = {
            "content": counts((predicted_content == content)[mask]),
            "style": counts((predicted_style == style)[mask]),
            "to_other_content_own_style": counts(((predicted_content == other) & (predicted_style == style))[mask]),
            "control_content": counts((control_content == content)[mask]),
            "median_margin_per_frame": float(np.median(margin[mask])) if mask.any() else None,
        }
    return out


def diagnose_missing_pairs(cache: Cache, pair: list[str], config: ExperimentConfig, log: Callable[[str], None]) -> dict:
    styles = sorted({c.style for c in cache.clips})
    train_poses = np.concatenate([cache.clip_poses(c) for c in cache.split("train")])  # as run_experiment
    pca, _ = fit_pca(train_poses, config.pca_dim)
    task = make_task(cache, "pair", pair, styles, 0, 1.0, config)
    labels = {c.name: (c.content, c.style) for c in cache.clips}
    doc: dict[str, Any] = {
        "format": "motion-lab-chmm-missing",
        "version": 1,
        "command": "python -m training chmm-missing",
        "split_hash": cache.split_hash,
        "task": task.key,
        "contents": pair,
        "missing_pairs": sorted(map(list, task.missing)),
        "train_clips": len(task.clips["train"]),
        "models": {},
    }
    started = time.process_time()
    init = None
    for model in MODELS:
        if model.startswith("chmm-") and init is None:
            _, init = run_stage(cache, pca, task, "hmm-content", config, log, None)
        result, _ = run_stage(cache, pca, task, model, config, log, init)
        test = result["scored"]["test"]
        names = test["clips"]
        doc["models"][model] = _groups(
            np.asarray(test["scores"]),
            np.asarray(test["frames"], dtype=np.float64),
            np.array([pair.index(labels[n][0]) for n in names]),
            np.array([styles.index(labels[n][1]) for n in names]),
            np.array([labels[n] in task.missing for n in names], dtype=bool),
        )
        log(f"{model}: {json.dumps(doc['models'][model])}")
    doc["seconds"] = round(time.process_time() - started, 1)
    return doc
