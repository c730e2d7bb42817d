"""Atomic, versioned checkpoints that record their kind, config, data signature and split hash.

Three kinds of model share the format: "autoencoder" (SAE ... DASAE, SVAE), "predictor"
(ERD, LSTM3LR) and "style-classifier". Two kinds of file:
  runs/<id>/last.pt, best.pt       training state (loop.py, styleclf.py); last.pt also holds the
                                   optimisers and the RNG states, so a killed run resumes exactly
  checkpoints/<id>/weights.pt      weights only (export/promote.py): config, weights, split hash
load_trained(path, cache) gives the trained module of an autoencoder or predictor checkpoint.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist

from ..data.dataset import Cache
from ..errors import MotionLabError
from .config import TrainConfig
from .model import AdversarialAutoencoder, Autoencoder
from .predictor import FramePredictor

CHECKPOINT_FORMAT = "motion-lab-checkpoint"
CHECKPOINT_VERSION = 1
AUTOENCODER = "autoencoder"
PREDICTOR = "predictor"
STYLE_CLASSIFIER = "style-classifier"
CHECKPOINT_KINDS = (AUTOENCODER, PREDICTOR, STYLE_CLASSIFIER)


class CheckpointError(MotionLabError):
    pass


def save_checkpoint(path: Path, state: dict) -> None:
    """Writes to a temporary file then renames, so a kill mid-write never corrupts `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path) -> dict:
    """A checkpoint of either kind; an autoencoder's config comes back as a TrainConfig."""
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as error:  # torch raises several types for truncated or foreign files
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(error).__name__}: {error})") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a Motion Lab checkpoint")
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint version {state.get('version')!r}, this code reads version {CHECKPOINT_VERSION}"
        )
    state.setdefault("kind", AUTOENCODER)  # written before the style classifier shared the format
    if state["kind"] not in CHECKPOINT_KINDS:
        raise CheckpointError(
            f"{path}: unknown checkpoint kind {state['kind']!r}; this code reads {', '.join(CHECKPOINT_KINDS)}"
        )
    if state["kind"] == STYLE_CLASSIFIER:
        return state
    try:
        state["config"].setdefault("standardize_code", False)  # written before these fields existed
        state["config"].setdefault("init", "torch")
        state["config"] = TrainConfig.from_dict(state["config"], f"{path} config")
    except (KeyError, TypeError) as error:
        raise CheckpointError(f"{path}: checkpoint has no valid config ({error})") from None
    if state["config"].predictor != (state["kind"] == PREDICTOR):
        raise CheckpointError(f"{path}: a {state['kind']} checkpoint of model kind {state['config'].kind!r}")
    return state


def data_signature(meta: dict) -> dict:
    """What a model's shapes and labels depend on in a cache's meta.json."""
    return {
        "representation": meta["representation"],
        "dim": meta["dim"],
        "styles": meta["styles"],
        "contents": meta["contents"],
        "fps": meta["fps"],
    }


def check_data(saved: dict, path: Path, cache: Cache) -> None:
    """Fails unless `saved` was trained on the split of `cache` (same split.json hash) and the
    same kind of data. Checkpoints written before split hashes existed only have the signature."""
    ours = data_signature(cache.meta)
    if "data" in saved and saved["data"] != ours:
        differ = [k for k in ours if saved["data"].get(k) != ours[k]]
        theirs = ", ".join(f"{k} {saved['data'].get(k)}" for k in differ)
        raise CheckpointError(
            f"{path}: trained on other data ({theirs}), not on {cache.path} "
            f"({', '.join(f'{k} {ours[k]}' for k in differ)})"
        )
    if "split_hash" in saved and saved["split_hash"] != cache.split_hash:
        raise CheckpointError(
            f"{path} was trained on the split with hash {saved['split_hash']}, but "
            f"{cache.split_file} hashes to {cache.split_hash}: another split; re-prepare "
            f"with the seed the model was trained with, or retrain"
        )


def model_from_checkpoint(saved: dict) -> AdversarialAutoencoder:
    """The trained model of an autoencoder checkpoint, in eval mode. Shapes come from the
    checkpoint's config and data signature, the pose normalisation from its weights."""
    data = saved["data"]
    model = AdversarialAutoencoder(
        saved["config"],
        data["dim"],
        len(data["styles"]),
        torch.zeros(data["dim"]),
        torch.ones(data["dim"]),
        num_contents=len(data.get("contents", ())),
    )
    model.load_state_dict(saved["model"])
    return model.eval()


def load_trained(path: Path, cache: Cache | None = None) -> tuple[TrainConfig, Autoencoder | FramePredictor]:
    """The config and trained module (eval mode) of an autoencoder or predictor checkpoint
    (training state or weights only); checked against `cache`'s data and split when given."""
    saved = load_checkpoint(path)
    if saved["kind"] == STYLE_CLASSIFIER:
        raise CheckpointError(f"{path}: a style-classifier checkpoint; load it with styleclf.load_classifier")
    if cache is not None:
        check_data(saved, path, cache)
    if saved["kind"] == AUTOENCODER:
        return saved["config"], model_from_checkpoint(saved).ae
    dim = saved["data"]["dim"]
    model = FramePredictor(saved["config"], dim, torch.zeros(dim), torch.ones(dim))
    model.load_state_dict(saved["model"])
    return saved["config"], model.eval()


def rng_state(windows: np.random.Generator, world: int = 1) -> dict:
    """Every random stream training draws from: torch's (per rank: D_a's N(0, I) samples), the
    window-order generator, and numpy's and Python's global ones for completeness."""
    own = {"cpu": torch.get_rng_state(), "cuda": torch.cuda.get_rng_state() if torch.cuda.is_available() else None}
    per_rank: list[dict[str, torch.Tensor | None] | None] = [own]  # None: a rank's entry, before the gather
    if world > 1:
        per_rank = [None] * world
        dist.all_gather_object(per_rank, own)
    return {
        "torch": per_rank,
        "windows": windows.bit_generator.state,
        "numpy": np.random.get_state(),
        "python": random.getstate(),
    }


def restore_rng(state: dict, windows: np.random.Generator, rank: int = 0) -> None:
    torch_state = state["torch"][rank % len(state["torch"])]
    torch.set_rng_state(torch_state["cpu"])
    if torch_state["cuda"] is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state(torch_state["cuda"])
    windows.bit_generator.state = state["windows"]
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])
