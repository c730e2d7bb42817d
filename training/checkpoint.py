"""Atomic, versioned checkpoints that record their config and data signature."""
from __future__ import annotations

import os
from pathlib import Path

import torch

from .config import TrainConfig

CHECKPOINT_FORMAT = "motion-lab-checkpoint"
CHECKPOINT_VERSION = 1


class CheckpointError(ValueError):
    pass


def save_checkpoint(path: Path, state: dict) -> None:
    """Writes to a temporary file then renames, so a kill mid-write never corrupts `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path) -> dict:
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as error:  # torch raises several types for truncated or foreign files
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(error).__name__}: {error})") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a Motion Lab checkpoint")
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {state.get('version')!r}, this code reads version "
                              f"{CHECKPOINT_VERSION}")
    try:
        state["config"].setdefault("standardize_code", False)  # written before these fields existed
        state["config"].setdefault("init", "torch")
        state["config"] = TrainConfig.from_dict(state["config"], f"{path} config")
    except (KeyError, TypeError) as error:
        raise CheckpointError(f"{path}: checkpoint has no valid config ({error})") from None
    return state
