"""The training loop both model families share (the autoencoders of train.py, the frame
predictors of predictor_train.py): windows of the training split in a seeded random order,
a time budget, validation after every epoch, checkpoints and the log.

The budget is counted in the training process's CPU time when it trains on the CPU (on one
thread: minutes of that thread), so a run that shares a busy machine gets the same compute
as one alone on it, only later; on a GPU it is wall-clock time.

Resumable: the last checkpoint (runs/<id>/last.pt: weights, optimisers, RNG states) is
rewritten atomically after every epoch, so a killed run resumes where that epoch ended and
goes on as if it had not stopped; the best (by the family's validation loss, weights only)
is kept beside it. Every checkpoint records its kind and the hash of the data split it was
trained on. Runs on CUDA when present, and under `torchrun` with DistributedDataParallel.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Generic, NamedTuple, TypeVar

import numpy as np
import torch
import torch.distributed as dist
from torch import nn
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from ..data.dataset import Cache, CacheError, load_cache
from ..data.windows import WindowSet
from .augment import augmented_batch, with_mirrored
from .checkpoint import (
    CheckpointError,
    check_data,
    data_signature,
    load_checkpoint,
    restore_rng,
    rng_state,
    save_checkpoint,
)
from .config import TrainConfig

# The kill-and-resume test interrupts a run at an exact step (a timer or a log line would race
# with the machine's speed): with MOTION_LAB_KILL_AT_STEP=N the process SIGKILLs itself after step N.
KILL_AT_STEP = "MOTION_LAB_KILL_AT_STEP"


def kill_step() -> int | None:
    value = os.environ.get(KILL_AT_STEP)
    return int(value) if value else None


# A resumed run keeps the checkpoint's model config but takes these from the command line,
# so a run can be extended with a longer budget.
RUN_LENGTH_FIELDS = ("epochs", "time_budget_minutes", "threads")


def masked_mse(a: torch.Tensor, b: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean squared error over real frames only; a, b [B, T, D], mask [B, T]."""
    weight = mask.unsqueeze(-1).float()
    return ((a - b) ** 2 * weight).sum() / (weight.sum() * a.shape[-1]).clamp_min(1.0)


def mean_over_windows(
    losses: Callable[[torch.Tensor, torch.Tensor, torch.Tensor], dict[str, torch.Tensor]],
    model: nn.Module,
    windows: WindowSet,
    config: TrainConfig,
    device: torch.device,
) -> dict[str, float]:
    """Each of `losses(pose, mask, style)`'s entries, averaged over windows at half-window
    stride, with the model in eval mode (validation)."""
    model.eval()
    ids, offsets = windows.starts(config.window, max(config.window // 2, 1))
    totals: dict[str, float] = {}
    for begin in range(0, len(ids), 500):
        pose, mask, style, _ = windows.gather(ids[begin : begin + 500], offsets[begin : begin + 500], config.window)
        for k, v in losses(pose.to(device), mask.to(device), style.to(device)).items():
            totals[k] = totals.get(k, 0.0) + v.item() * len(style)
    model.train()
    return {k: v / max(len(ids), 1) for k, v in totals.items()}


Model = TypeVar("Model", bound=nn.Module)


class Family(NamedTuple, Generic[Model]):
    """What the loop needs of a model family, whose trainable module is a Model."""

    checkpoint_kind: str
    build: Callable[[TrainConfig, dict], Model]  # (config, cache meta) → the trainable module
    make_optimizers: Callable[[Model, TrainConfig], dict[str, torch.optim.Optimizer]]
    # (net, model, optimizers, config, pose, mask, style, content, step index) → the batch's
    # losses; net is model or its DDP wrapper; style and content UNLABELLED for other people's windows
    step: Callable[..., dict[str, float]]
    validate: Callable[[Model, WindowSet, TrainConfig, torch.device], dict[str, float]]
    best_key: str  # the validation entry the best checkpoint is kept by (lower is better)
    # (fresh model, a checkpoint's state dict) → loads those weights into it (config.warm_start)
    warm_start: Callable[[Model, dict], None] | None = None
    # (model, config, cache) → gives the model what its loss reads beside its own weights
    # (frozen classifiers), before a fresh or resumed run's first step
    attach: Callable[[Model, TrainConfig, Cache], None] | None = None


@dataclass
class Distributed:
    rank: int = 0
    world: int = 1
    device: torch.device = torch.device("cpu")

    @property
    def main(self) -> bool:
        return self.rank == 0


def setup_distributed() -> Distributed:
    """This process's place under torchrun (world 1 without it); joins the process group unless
    the caller already has."""
    if "WORLD_SIZE" not in os.environ or int(os.environ["WORLD_SIZE"]) <= 1:
        return Distributed(device=torch.device("cuda" if torch.cuda.is_available() else "cpu"))
    backend = "nccl" if torch.cuda.is_available() else "gloo"
    if not dist.is_initialized():
        dist.init_process_group(backend)
    rank, world = dist.get_rank(), dist.get_world_size()
    device = torch.device(f"cuda:{int(os.environ.get('LOCAL_RANK', 0))}") if backend == "nccl" else torch.device("cpu")
    if device.type == "cuda":
        torch.cuda.set_device(device)
    return Distributed(rank, world, device)


def finished(state: dict, config: TrainConfig) -> bool:
    return state["epoch"] >= config.epochs or state["elapsed"] >= config.time_budget_minutes * 60.0


def run_finished(run: Path) -> bool:
    """Whether the run in this folder has spent its budget (or epochs): its best.pt is final.
    A run still training (or killed before its end) is not."""
    last = run / "last.pt"
    if not last.exists():
        return False
    saved = load_checkpoint(last)
    config = saved["config"]
    if isinstance(config, dict):  # the classifiers keep their config as a plain dict
        return saved["epoch"] >= config["epochs"] or saved["elapsed"] >= config["time_budget_minutes"] * 60.0
    return finished(saved, config)


def run_training(
    family: Family[Model], config: TrainConfig, cache_dir: Path, runs_dir: Path, quiet: bool = False
) -> Path:
    """Trains (or resumes) `config.name` under runs_dir; returns the run folder."""
    env = setup_distributed()
    if config.threads:
        torch.set_num_threads(config.threads)
    cache = load_cache(cache_dir)
    run = runs_dir / config.name
    last_path, best_path = run / "last.pt", run / "best.pt"
    log = _logger(run / "train.log", env.main)

    saved = load_checkpoint(last_path) if last_path.exists() else None
    if saved is not None:
        check_data(saved, last_path, cache)
        if saved["kind"] != family.checkpoint_kind:
            raise CheckpointError(
                f"{last_path}: a {saved['kind']} run, not a {family.checkpoint_kind} one "
                f"({saved['config'].kind}, not {config.kind})"
            )
        schedule = {k: getattr(config, k) for k in RUN_LENGTH_FIELDS}
        if {k: v for k, v in saved["config"].to_dict().items() if k not in RUN_LENGTH_FIELDS} != {
            k: v for k, v in config.to_dict().items() if k not in RUN_LENGTH_FIELDS
        }:
            log.info("resuming with the checkpoint's model config (it differs from the one given)")
        config = replace(saved["config"], **schedule)
        if finished(saved, config):
            log.info(f"{config.name} has finished: epoch {saved['epoch']}, {saved['elapsed'] / 60:.1f} min trained")
            if env.world > 1:
                dist.destroy_process_group()
            return run

    torch.manual_seed(config.seed + env.rank)
    window_rng = np.random.default_rng(config.seed)  # the same on every rank: DDP shards one order
    model = family.build(config, cache.meta).to(env.device)
    optimizers = family.make_optimizers(model, config)
    state: dict[str, Any] = {"epoch": 0, "step": 0, "elapsed": 0.0, "best_val": float("inf"), "history": []}
    if saved is None:
        log.info(f"training {config.name} on {env.world} process(es): {json.dumps(config.to_dict())}")
        if config.warm_start:
            if family.warm_start is None:
                raise CheckpointError(f"{config.name}: {family.checkpoint_kind} runs cannot warm-start")
            source = load_checkpoint(Path(config.warm_start))
            check_data(source, Path(config.warm_start), cache)
            family.warm_start(model, source["model"])
            log.info(
                f"weights from {config.warm_start} ({source['epoch']} epochs, "
                f"{source['elapsed'] / 60:.1f} min trained there)"
            )
    else:
        model.load_state_dict(saved["model"])
        for name, opt in optimizers.items():
            opt.load_state_dict(saved["optimizers"][name])
        state = {k: saved[k] for k in state}
        if "rng" in saved:
            restore_rng(saved["rng"], window_rng, env.rank)
        else:
            log.info(
                "the checkpoint has no RNG states (written before they were saved): from here the window "
                "order and the prior samples differ from an uninterrupted run's"
            )
        log.info(f"resumed {config.name} at epoch {state['epoch']} ({state['elapsed'] / 60:.1f} min trained)")

    if family.attach is not None:
        family.attach(model, config, cache)
    net = DistributedDataParallel(model, find_unused_parameters=True) if env.world > 1 else model
    train_windows = WindowSet.from_cache(cache, "train")
    if config.mirror:
        train_windows = with_mirrored(train_windows, cache)
    # Other people's motion (config.unlabelled_fraction), drawn at random for every batch
    unlabelled = WindowSet.unlabelled(cache_dir, cache.meta["dim"]) if config.unlabelled_fraction > 0 else None
    val_windows = WindowSet.from_cache(cache, "val")
    if len(val_windows.clip_frames) == 0:
        raise CacheError(f"{cache_dir}: the split has no validation clips; best-checkpoint keeping needs some")
    budget = config.time_budget_minutes * 60.0
    clock = time.process_time if env.device.type == "cpu" else time.time
    run_bar = tqdm(
        total=budget / 60,
        initial=state["elapsed"] / 60,
        desc=config.name,
        disable=quiet or not env.main,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} min",
    )

    kill_at = kill_step()
    while not finished(state, config):
        epoch_start = clock()
        ids, offsets = train_windows.starts(config.window, config.stride, window_rng)
        order = window_rng.permutation(len(ids))
        order = order[: len(order) // env.world * env.world][
            env.rank :: env.world
        ]  # equal shards: DDP steps in lockstep
        batches = [order[i : i + config.batch_size] for i in range(0, len(order), config.batch_size)]
        draws = None if unlabelled is None else unlabelled_draws(unlabelled, config, window_rng)
        bar = tqdm(
            batches,
            desc=f"{config.name} epoch {state['epoch'] + 1}/{config.epochs}",
            disable=quiet or not env.main,
            leave=False,
        )
        sums: dict[str, float] = {}
        done = 0
        for batch in bar:
            tensors = augmented_batch(train_windows, ids[batch], offsets[batch], config, window_rng)
            if unlabelled is not None and draws is not None:
                tensors = _with_unlabelled(tensors, unlabelled, draws, config, window_rng)
            pose, mask, style, content = (t.to(env.device) for t in tensors)
            parts = family.step(net, model, optimizers, config, pose, mask, style, content, state["step"])
            state["step"] += 1
            if state["step"] == kill_at:
                os.kill(os.getpid(), signal.SIGKILL)
            done += 1
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + v
            bar.set_postfix({k: f"{v:.4f}" for k, v in parts.items()})
            if env.world == 1 and state["elapsed"] + clock() - epoch_start > budget:
                break  # under DDP every rank finishes the epoch, so collectives stay matched
        state["elapsed"] += clock() - epoch_start
        state["epoch"] += 1
        run_bar.update(min(state["elapsed"], budget) / 60 - run_bar.n)
        train_means = {k: v / max(done, 1) for k, v in sums.items()}
        val = family.validate(model, val_windows, config, env.device)
        improved = val[family.best_key] < state["best_val"]
        state["best_val"] = min(state["best_val"], val[family.best_key])
        state["history"].append(
            {"epoch": state["epoch"], "elapsed_min": state["elapsed"] / 60, "train": train_means, "val": val}
        )
        rng = rng_state(window_rng, env.world)  # under DDP a collective: every rank takes part
        if env.main:
            checkpoint = {
                "kind": family.checkpoint_kind,
                "config": config.to_dict(),
                "data": data_signature(cache.meta),
                "split_hash": cache.split_hash,
                "model": model.state_dict(),
                **state,
            }
            save_checkpoint(
                last_path, checkpoint | {"optimizers": {k: o.state_dict() for k, o in optimizers.items()}, "rng": rng}
            )
            if improved:  # no optimiser or RNG state: resuming always starts from last.pt
                save_checkpoint(best_path, checkpoint)
            log.info(
                f"epoch {state['epoch']:3d}  {state['elapsed'] / 60:5.1f} min  "
                + "  ".join(f"{k} {v:.4f}" for k, v in train_means.items())
                + "  | val "
                + " ".join(f"{k} {v:.4f}" for k, v in val.items())
                + ("  *best" if improved else "")
            )
    run_bar.close()
    if env.main:
        log.info(
            f"stopped {config.name} after epoch {state['epoch']} ({state['elapsed'] / 60:.1f} min, "
            f"{state['step']} steps); best val {family.best_key} {state['best_val']:.4f}"
        )
    if env.world > 1:
        dist.destroy_process_group()
    return run


Batch = tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]  # pose, mask, style, content


class UnlabelledDraws(NamedTuple):
    """An epoch's windows of the unlabelled clips (clip index, first frame) and the chance of each."""

    ids: np.ndarray
    offsets: np.ndarray
    p: np.ndarray


def unlabelled_draws(unlabelled: WindowSet, config: TrainConfig, rng: np.random.Generator) -> UnlabelledDraws:
    """The unlabelled windows of an epoch (a random phase per clip, as the labelled ones), each
    archive folder (a source and rig: `other-performers/<folder>/<file>`) an equal share: by
    windows alone the long idle clips of one folder would be three quarters of them."""
    ids, offsets = unlabelled.starts(config.window, config.stride, rng)
    folder = np.array([name.split("/")[-2] if "/" in name else "" for name in unlabelled.clip_names])[ids]  # [N]
    _, group, sizes = np.unique(folder, return_inverse=True, return_counts=True)
    weight = 1.0 / sizes[group]  # [N]: every folder sums to 1
    return UnlabelledDraws(ids, offsets, weight / weight.sum())


def _with_unlabelled(
    tensors: Batch, unlabelled: WindowSet, draws: UnlabelledDraws, config: TrainConfig, rng: np.random.Generator
) -> Batch:
    """A batch's (pose, mask, style, content) with unlabelled windows appended, augmented alike:
    unlabelled_fraction of the whole, at least one."""
    share = config.unlabelled_fraction
    count = max(1, round(len(tensors[0]) * share / (1.0 - share)))
    pick = rng.choice(len(draws.ids), count, p=draws.p)
    more = augmented_batch(unlabelled, draws.ids[pick], draws.offsets[pick], config, rng)
    pose, mask, style, content = (torch.cat([a, b]) for a, b in zip(tensors, more))  # [B, ...] + [count, ...]
    return pose, mask, style, content


def _logger(path: Path, main: bool) -> logging.Logger:
    log = logging.getLogger(f"motion-lab:{path.resolve()}")  # one per log file, even for two runs of one name
    log.setLevel(logging.INFO)
    log.propagate = False
    if main and not log.handlers:
        path.parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(path)
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%Y-%m-%d %H:%M:%S"))
        log.addHandler(handler)
        console = _ConsoleHandler()
        console.setFormatter(logging.Formatter("%(message)s"))
        log.addHandler(console)
    return log


class _ConsoleHandler(logging.Handler):
    """Prints above the progress bars instead of through them."""

    def emit(self, record: logging.LogRecord) -> None:
        tqdm.write(self.format(record), file=sys.stderr)
