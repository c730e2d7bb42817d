"""`python -m training promote <run folder or best.pt>`: the weights-only checkpoint of a
shipped model, checkpoints/<id>/weights.pt, which `export` and `model-fixtures` read and
git tracks (training state stays in runs/, untracked).

It keeps the config, the weights (the state dict, pose normalisation included), the data
signature, the split's hash and the numbers the manifest reports (epoch, minutes, best
validation score); no optimiser, RNG or history. The run's train.log is copied beside it,
as finetune.log for a run that warm-started (config.warm_start) from the weights it replaces,
so the train.log of the run those weights came from stays beside them (`--log release.log`:
the release's fine-tune, beside both).
A checkpoint written before split hashes existed takes the hash of the cache given with
--data, after checking that it is the split the model was trained on: the same data
signature and the same pose normalisation, which prepare fits on the training split alone.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import torch

from ..data.dataset import Cache
from ..models.checkpoint import (
    AUTOENCODER,
    PREDICTOR,
    STYLE_CLASSIFIER,
    CheckpointError,
    check_data,
    data_signature,
    load_checkpoint,
    save_checkpoint,
)
from ..models.styleclf import saved_run_name

WEIGHTS_FILE = "weights.pt"
KEPT = {
    AUTOENCODER: ("config", "data", "model", "epoch", "elapsed", "best_val"),
    PREDICTOR: ("config", "data", "model", "epoch", "elapsed", "best_val"),
    STYLE_CLASSIFIER: ("config", "styles", "data", "model", "epoch", "elapsed", "best_val_accuracy"),
}
NORMALISATION_KEYS = {
    AUTOENCODER: ("ae.norm.mean", "ae.norm.std"),
    PREDICTOR: ("norm.mean", "norm.std"),
    STYLE_CLASSIFIER: ("norm.mean", "norm.std"),
}
NORMALISATION_TOLERANCE = 1e-6  # float32 of the same float64 statistics; another split moves them ~1e-3


def check_legacy_split(saved: dict, path: Path, cache: Cache) -> float:
    """For a checkpoint without a split hash: fails unless the cache's data signature and
    training-split normalisation are the checkpoint's; returns the largest normalisation gap."""
    check_data(saved, path, cache)
    mean_key, std_key = NORMALISATION_KEYS[saved["kind"]]
    mean = torch.tensor(cache.meta["mean_pose"], dtype=torch.float32)
    std = torch.tensor(cache.meta["std_pose"], dtype=torch.float32).clamp_min(1e-4)  # as model.Normalizer stores it
    gap = max(float((saved["model"][mean_key] - mean).abs().max()), float((saved["model"][std_key] - std).abs().max()))
    if gap > NORMALISATION_TOLERANCE:
        raise CheckpointError(
            f"{path}: its pose normalisation differs from {cache.path}'s training split by up to "
            f"{gap:.2e}: not the split it was trained on"
        )
    return gap


def promote(source: Path, out: Path, cache: Cache | None = None, log_name: str | None = None) -> Path:
    """Writes out/<id>/weights.pt from a run folder (its best.pt) or a checkpoint file, and
    copies the run's train.log beside it as `log_name` (default: finetune.log for a warm start,
    else train.log)."""
    path = source / "best.pt" if source.is_dir() else source
    saved = load_checkpoint(path)
    if "split_hash" in saved:
        if cache is not None:
            check_data(saved, path, cache)
        split_hash = saved["split_hash"]
    elif cache is None:
        raise CheckpointError(
            f"{path}: records no split hash (written before checkpoints had one); pass --data "
            "<the cache it was trained on>"
        )
    else:
        check_legacy_split(saved, path, cache)
        split_hash = cache.split_hash
    kind = saved["kind"]
    weights = {
        "kind": kind,
        **{k: saved[k] for k in KEPT[kind] if k in saved},
        "split_hash": split_hash,
        "promoted_from": f"{path.parent.name}/{path.name}",
    }
    if kind in (AUTOENCODER, PREDICTOR):
        weights["config"] = saved["config"].to_dict()
    if "data" not in weights:  # style classifiers written before they recorded it
        if cache is None:
            raise CheckpointError(
                f"{path}: records no data signature (written before checkpoints had one); pass "
                "--data <the cache it was trained on>"
            )
        weights["data"] = data_signature(cache.meta)
    model_id = saved_run_name(saved["config"]) if kind == STYLE_CLASSIFIER else saved["config"].name
    target = out / model_id / WEIGHTS_FILE
    save_checkpoint(target, weights)
    log = path.parent / "train.log"
    warm = kind in (AUTOENCODER, PREDICTOR) and bool(saved["config"].warm_start)
    kept = target.parent / (log_name or ("finetune.log" if warm else "train.log"))
    if log.exists() and log.resolve() != kept.resolve():
        shutil.copyfile(log, kept)
    return target
