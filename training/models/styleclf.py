"""The style classifier of thesis §8.2.4 (table 8.4): an LSTM over pose windows trained on
real training windows, evaluated on real validation windows and on windows restyled by
CASAE, ASFSAE and DASAE. Exported to ONNX so the app can show the style it recognises.
The same network trained on the content labels is the evaluation's content classifier (is
a restyled window still a walk?); with another seed and width, the second pair of judges
(shipped.JUDGES). Checkpoints as train.py's: runs/<name>/last.pt (with optimiser and RNG
states) and best.pt, both recording the split's hash and the config (its widths included)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from ..data.dataset import Cache, load_cache
from ..data.windows import WindowSet
from .checkpoint import (
    STYLE_CLASSIFIER,
    CheckpointError,
    check_data,
    data_signature,
    load_checkpoint,
    restore_rng,
    rng_state,
    save_checkpoint,
)
from .drive import batched
from .model import StyleClassifier


@dataclass
class StyleClassifierConfig:
    window: int = 51
    stride: int = 8
    batch_size: int = 200
    lr: float = 1e-3  # Adam, table 8.7's style-classifier optimiser
    epochs: int = 60
    time_budget_minutes: float = 10.0
    threads: int = 0
    seed: int = 0
    label: str = "style"  # what it learns to tell apart: "style" or "content"
    sizes: tuple[int, ...] = (100, 100)  # the LSTM layers' widths (§8.2.4: as the encoder's)
    name: str = ""  # the run folder's and promoted checkpoint's name; "" is "<label>-classifier"

    def __post_init__(self) -> None:
        if self.label not in ("style", "content"):
            raise ValueError(f"label {self.label!r}: expected 'style' or 'content'")

    @property
    def run_name(self) -> str:
        return self.name or f"{self.label}-classifier"


def build_classifier(meta: dict, label: str = "style", sizes: tuple[int, ...] = (100, 100)) -> StyleClassifier:
    return StyleClassifier(
        meta["dim"],
        len(meta[label + "s"]),
        torch.tensor(meta["mean_pose"]),
        torch.tensor(meta["std_pose"]),
        tuple(sizes),
    )


def saved_run_name(config: dict) -> str:
    """The name of a saved classifier config (checkpoints written before names: "<label>-classifier")."""
    return config.get("name") or f"{config.get('label', 'style')}-classifier"


def classify(model: StyleClassifier, pose: torch.Tensor) -> torch.Tensor:
    """Predicted style index [B] of pose windows [B, T, D]."""
    model.eval()
    return batched(lambda x: model(x).argmax(-1), pose)


def labelled(
    windows: WindowSet, ids: np.ndarray, offsets: np.ndarray, window: int, label: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """Pose windows [B, T, D] and their style or content labels [B]."""
    pose, _, style, content = windows.gather(ids, offsets, window)
    return pose, style if label == "style" else content


def accuracy_on(model: StyleClassifier, windows: WindowSet, window: int, label: str = "style") -> float:
    ids, offsets = windows.starts(window, max(window // 2, 1))
    pose, target = labelled(windows, ids, offsets, window, label)
    return float((classify(model, pose) == target).float().mean())


def train_style_classifier(config: StyleClassifierConfig, cache_dir: Path, runs_dir: Path) -> Path:
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    window_rng = np.random.default_rng(config.seed)
    cache = load_cache(cache_dir)
    run = runs_dir / config.run_name
    model = build_classifier(cache.meta, config.label, config.sizes)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    state: dict[str, Any] = {"epoch": 0, "elapsed": 0.0, "best_val_accuracy": 0.0, "history": []}
    last = run / "last.pt"
    if last.exists():
        saved = _load(last, cache)
        model.load_state_dict(saved["model"])
        optimizer.load_state_dict(saved["optimizer"])
        state = {k: saved[k] for k in state}
        if "rng" in saved:
            restore_rng(saved["rng"], window_rng)
    train_windows = WindowSet.from_cache(cache, "train")
    val_windows = WindowSet.from_cache(cache, "val")
    while state["epoch"] < config.epochs and state["elapsed"] < config.time_budget_minutes * 60:
        start = time.process_time()  # CPU time, as the autoencoders' budget (loop.py)
        ids, offsets = train_windows.starts(config.window, config.stride, window_rng)
        order = window_rng.permutation(len(ids))
        model.train()
        bar = tqdm(
            range(0, len(order), config.batch_size),
            desc=f"{config.label} classifier epoch {state['epoch'] + 1}",
            leave=False,
        )
        for begin in bar:
            batch = order[begin : begin + config.batch_size]
            pose, target = labelled(train_windows, ids[batch], offsets[batch], config.window, config.label)
            loss = F.cross_entropy(model(pose), target)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            bar.set_postfix(loss=f"{loss.item():.3f}")
        state["elapsed"] += time.process_time() - start
        state["epoch"] += 1
        val = accuracy_on(model, val_windows, config.window, config.label)
        improved = val > state["best_val_accuracy"]
        state["best_val_accuracy"] = max(val, state["best_val_accuracy"])
        state["history"].append({"epoch": state["epoch"], "val_accuracy": val})
        checkpoint = {
            "kind": STYLE_CLASSIFIER,
            "config": asdict(config),
            "styles": cache.meta["styles"],
            "data": data_signature(cache.meta),
            "split_hash": cache.split_hash,
            "model": model.state_dict(),
            **state,
        }
        save_checkpoint(last, checkpoint | {"optimizer": optimizer.state_dict(), "rng": rng_state(window_rng)})
        if improved:
            save_checkpoint(run / "best.pt", checkpoint)
        print(
            f"{config.label} classifier epoch {state['epoch']}: val accuracy {val:.3f}{'  *best' if improved else ''}",
            flush=True,
        )
    return run


def _load(path: Path, cache: Cache) -> dict:
    saved = load_checkpoint(path)
    if saved["kind"] != STYLE_CLASSIFIER:
        raise CheckpointError(f"{path}: not a style-classifier checkpoint")
    check_data(saved, path, cache)
    return saved


def load_classifier(path: Path, cache: Cache, label: str = "style") -> tuple[StyleClassifier, dict]:
    """The classifier of a checkpoint (training state or weights only) trained on `cache`'s
    split to tell `label`s apart, in eval mode, and the checkpoint."""
    saved = _load(path, cache)
    if saved["config"].get("label", "style") != label:
        raise CheckpointError(f"{path}: a {saved['config'].get('label', 'style')} classifier, not a {label} one")
    return _built(saved, cache.meta, label), saved


def _built(saved: dict, meta: dict, label: str) -> StyleClassifier:
    """The classifier of a loaded checkpoint, in eval mode; `meta` gives its shapes (its pose
    normaliser comes from the weights)."""
    model = build_classifier(meta, label, tuple(saved["config"].get("sizes", (100, 100))))
    model.load_state_dict(saved["model"])
    return model.eval()


def classifier_from_weights(path: Path, label: str) -> tuple[StyleClassifier, list[str]]:
    """The classifier of a checkpoint without its cache (the pose normaliser is in its weights),
    in eval mode, and its labels in output order: for a reference computed where the dataset
    is not prepared (eval/page_transfer.py)."""
    saved = load_checkpoint(path)
    if saved["kind"] != STYLE_CLASSIFIER or saved["config"].get("label", "style") != label:
        raise CheckpointError(f"{path}: not a {label}-classifier checkpoint")
    dim = saved["data"]["dim"]
    meta = {**saved["data"], "mean_pose": [0.0] * dim, "std_pose": [1.0] * dim}  # overwritten by the weights
    return _built(saved, meta, label), list(saved["data"][label + "s"])
