"""Training loop for the sequence autoencoders (thesis algorithm 3 with the adversarial
criteria of eq. 6.1, §7.1.2, §7.1.3 and §7.2).

Each batch takes two steps:
  1. discriminators (Adam): D_a tells N(0, I) samples from codes; D_s predicts style
     from the content code;
  2. autoencoder (RMSprop; D_c with Adam): reconstruction (+ Δ) loss, fool D_a, D_s's
     loss through a gradient reversal, D_c's style loss on the style code as is,
     weighted [reconstruction, D_a, D_s, D_c] as in table 8.7.
Runs on CUDA when present, and under `torchrun` with DistributedDataParallel.
Resumable: the last checkpoint (runs/<id>/last.pt: weights, optimisers, RNG states) is
rewritten atomically after every epoch, so a killed run resumes where that epoch ended and
goes on as if it had not stopped; the best (by validation reconstruction, weights only) is
kept beside it. Every checkpoint records the hash of the data split it was trained on.
"""
from __future__ import annotations

import json
import logging
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from ..data.dataset import CacheError, load_cache
from ..data.windows import WindowSet
from .checkpoint import (AUTOENCODER, check_data, data_signature, load_checkpoint, restore_rng, rng_state,
                         save_checkpoint)
from .config import TrainConfig
from .model import AdversarialAutoencoder


# A resumed run keeps the checkpoint's model config but takes these from the command line,
# so a run can be extended with a longer budget.
RUN_LENGTH_FIELDS = ("epochs", "time_budget_minutes", "threads")


def masked_mse(a: torch.Tensor, b: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean squared error over real frames only; a, b [B, T, D], mask [B, T]."""
    weight = mask.unsqueeze(-1).float()
    return ((a - b) ** 2 * weight).sum() / (weight.sum() * a.shape[-1]).clamp_min(1.0)


def reconstruction_losses(out: dict, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    recon, target = out["recon"], out["target"]
    rec = masked_mse(recon, target, mask)
    both = mask[:, 1:] & mask[:, :-1]
    delta = masked_mse(recon[:, 1:] - recon[:, :-1], target[:, 1:] - target[:, :-1], both)  # Δ loss, §6.5
    return rec, delta


def recon_scale_of(meta: dict) -> float:
    """The thesis's reconstruction distance is on poses min-max scaled to (0, 1) (§8.1.1), and
    table 8.7's loss weights balance against that scale. We z-score poses (min-max starves
    channels with rare spikes), so the z-scored MSE is multiplied by the channel mean of
    (std / range)², which puts it on the thesis's scale and keeps the weights' balance."""
    std = np.asarray(meta["std_pose"])
    spread = np.asarray(meta["max_pose"]) - np.asarray(meta["min_pose"])
    return float(np.mean((std / np.maximum(spread, 1e-6)) ** 2))


def autoencoder_loss(config: TrainConfig, out: dict, mask: torch.Tensor, style: torch.Tensor,
                     recon_scale: float) -> tuple[torch.Tensor, dict]:
    w_rec, w_a, w_s, w_c = config.loss_weights
    rec, delta = reconstruction_losses(out, mask)
    loss = w_rec * recon_scale * (rec + (config.delta_weight * delta if config.delta else 0.0))
    parts = {"rec": rec.item(), "delta": delta.item()}
    if "prior_fake" in out:
        fool = F.binary_cross_entropy_with_logits(out["prior_fake"], torch.ones_like(out["prior_fake"]))
        loss = loss + w_a * fool
        parts["fool"] = fool.item()
    if "style_from_content" in out:  # reversed gradient: the encoder *raises* this loss
        loss = loss + w_s * F.cross_entropy(out["style_from_content"], style)
    if "style_from_code" in out:
        code_ce = F.cross_entropy(out["style_from_code"], style)
        loss = loss + w_c * code_ce
        parts["code_ce"] = code_ce.item()
    return loss, parts


def discriminator_loss(out: dict, style: torch.Tensor) -> tuple[torch.Tensor | None, dict]:
    terms, parts = [], {}
    if "prior_fake" in out:
        d_a = (F.binary_cross_entropy_with_logits(out["prior_fake"], torch.zeros_like(out["prior_fake"]))
               + F.binary_cross_entropy_with_logits(out["prior_real"], torch.ones_like(out["prior_real"])))
        terms.append(d_a)
        parts["d_a"] = d_a.item()
    if "style_from_content" in out:
        d_s = F.cross_entropy(out["style_from_content"], style)
        terms.append(d_s)
        parts["d_s"] = d_s.item()
    return (sum(terms) if terms else None), parts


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


def build_model(config: TrainConfig, cache_meta: dict) -> AdversarialAutoencoder:
    mean = torch.tensor(cache_meta["mean_pose"], dtype=torch.float32)
    std = torch.tensor(cache_meta["std_pose"], dtype=torch.float32)
    return AdversarialAutoencoder(config, cache_meta["dim"], len(cache_meta["styles"]), mean, std,
                                  recon_scale_of(cache_meta))


def make_optimizers(model: AdversarialAutoencoder, config: TrainConfig) -> dict[str, torch.optim.Optimizer]:
    optimizers = {"autoencoder": torch.optim.RMSprop(model.ae.parameters(), lr=config.lr_autoencoder)}
    adversaries = [m for m in (model.disc.prior, model.disc.style_from_content) if m is not None]
    if adversaries:
        optimizers["discriminators"] = torch.optim.Adam([p for m in adversaries for p in m.parameters()],
                                                        lr=config.lr_discriminator)
    if model.disc.style_from_code is not None:
        optimizers["style_classifier"] = torch.optim.Adam(model.disc.style_from_code.parameters(),
                                                          lr=config.lr_discriminator)
    return optimizers


def train_step(net: torch.nn.Module, model: AdversarialAutoencoder, optimizers: dict, config: TrainConfig,
               pose: torch.Tensor, mask: torch.Tensor, style: torch.Tensor) -> dict[str, float]:
    """One batch: the discriminator step, then the autoencoder (and D_c) step (algorithm 3).

    The discriminator step leaves the encoder unchanged, so both steps can share one encoder
    pass: the discriminators learn on its detached codes, then the updated discriminators judge
    the same codes for the autoencoder's loss. Same gradients as encoding twice, one fewer
    encoder pass per batch (about 16 % of a DASAE step on the 2-core machine). Under DDP, which
    allows one backward per forward, the discriminator step takes its own forward."""
    if net is not model:
        return train_step_two_passes(net, model, optimizers, config, pose, mask, style)
    parts: dict[str, float] = {}
    codes, one_hot = model.encode(pose, style)
    if "discriminators" in optimizers:
        d_loss, parts = discriminator_loss(model.discriminator_outputs(codes), style)
        _step(optimizers["discriminators"], d_loss)
    return parts | _autoencoder_step(model, optimizers, config, model.autoencoder_outputs(pose, codes, one_hot),
                                     mask, style)


def train_step_two_passes(net: torch.nn.Module, model: AdversarialAutoencoder, optimizers: dict, config: TrainConfig,
                          pose: torch.Tensor, mask: torch.Tensor, style: torch.Tensor) -> dict[str, float]:
    """train_step with an encoder pass per step, each through `net` (the DDP wrapper)."""
    parts: dict[str, float] = {}
    if "discriminators" in optimizers:
        d_loss, parts = discriminator_loss(net(pose, style, "discriminator"), style)
        _step(optimizers["discriminators"], d_loss)
    return parts | _autoencoder_step(model, optimizers, config, net(pose, style, "autoencoder"), mask, style)


def _step(optimizer: torch.optim.Optimizer, loss: torch.Tensor) -> None:
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()


def _autoencoder_step(model: AdversarialAutoencoder, optimizers: dict, config: TrainConfig, out: dict,
                      mask: torch.Tensor, style: torch.Tensor) -> dict[str, float]:
    for opt in optimizers.values():  # also drops the discriminators' gradients from the fooling terms
        opt.zero_grad(set_to_none=True)
    loss, parts = autoencoder_loss(config, out, mask, style, model.recon_scale)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.ae.parameters(), config.grad_clip)
    optimizers["autoencoder"].step()
    if "style_classifier" in optimizers:
        optimizers["style_classifier"].step()
    return parts


@torch.no_grad()
def validate(model: AdversarialAutoencoder, windows: WindowSet, config: TrainConfig, device: torch.device) -> dict:
    model.eval()
    ids, offsets = windows.starts(config.window, max(config.window // 2, 1))
    totals = {"rec": 0.0, "delta": 0.0}
    count = 0
    for begin in range(0, len(ids), 500):
        pose, mask, style, _ = windows.gather(ids[begin:begin + 500], offsets[begin:begin + 500], config.window)
        out = model(pose.to(device), style.to(device), "autoencoder")
        rec, delta = reconstruction_losses(out, mask.to(device))
        n = len(style)
        totals["rec"] += rec.item() * n
        totals["delta"] += delta.item() * n
        count += n
    model.train()
    return {k: v / max(count, 1) for k, v in totals.items()}


def train(config: TrainConfig, cache_dir: Path, runs_dir: Path, quiet: bool = False) -> Path:
    """Trains (or resumes) `config.name` under runs_dir; returns the run folder."""
    env = setup_distributed()
    if config.threads:
        torch.set_num_threads(config.threads)
    cache = load_cache(cache_dir)
    run = runs_dir / config.name
    last_path, best_path = run / "last.pt", run / "best.pt"
    log = _logger(run / "train.log", env.main)

    torch.manual_seed(config.seed + env.rank)
    window_rng = np.random.default_rng(config.seed)  # the same on every rank: DDP shards one order
    model = build_model(config, cache.meta).to(env.device)
    optimizers = make_optimizers(model, config)
    state = {"epoch": 0, "step": 0, "elapsed": 0.0, "best_val": float("inf"), "history": []}
    if last_path.exists():
        saved = load_checkpoint(last_path)
        check_data(saved, last_path, cache)
        schedule = {k: getattr(config, k) for k in RUN_LENGTH_FIELDS}
        if {k: v for k, v in saved["config"].to_dict().items() if k not in RUN_LENGTH_FIELDS} != \
                {k: v for k, v in config.to_dict().items() if k not in RUN_LENGTH_FIELDS}:
            log.info("resuming with the checkpoint's model config (it differs from the one given)")
        config = replace(saved["config"], **schedule)
        model.load_state_dict(saved["model"])
        for name, opt in optimizers.items():
            opt.load_state_dict(saved["optimizers"][name])
        state = {k: saved[k] for k in state}
        if "rng" in saved:
            restore_rng(saved["rng"], window_rng, env.rank)
        else:
            log.info("the checkpoint has no RNG states (written before they were saved): from here the window "
                     "order and the prior samples differ from an uninterrupted run's")
        log.info(f"resumed {config.name} at epoch {state['epoch']} ({state['elapsed'] / 60:.1f} min trained)")
    else:
        log.info(f"training {config.name} on {env.world} process(es): {json.dumps(config.to_dict())}")

    net = DistributedDataParallel(model, find_unused_parameters=True) if env.world > 1 else model
    train_windows = WindowSet.from_cache(cache, "train")
    val_windows = WindowSet.from_cache(cache, "val")
    if len(val_windows.clip_frames) == 0:
        raise CacheError(f"{cache_dir}: the split has no validation clips; best-checkpoint keeping needs some")
    budget = config.time_budget_minutes * 60.0

    while state["epoch"] < config.epochs and state["elapsed"] < budget:
        epoch_start = time.time()
        ids, offsets = train_windows.starts(config.window, config.stride, window_rng)
        order = window_rng.permutation(len(ids))
        order = order[: len(order) // env.world * env.world][env.rank::env.world]  # equal shards: DDP steps in lockstep
        batches = [order[i:i + config.batch_size] for i in range(0, len(order), config.batch_size)]
        bar = tqdm(batches, desc=f"{config.name} epoch {state['epoch'] + 1}/{config.epochs}", disable=quiet or not env.main,
                   leave=False)
        sums: dict[str, float] = {}
        done = 0
        for batch in bar:
            pose, mask, style, _ = train_windows.gather(ids[batch], offsets[batch], config.window)
            pose, mask, style = pose.to(env.device), mask.to(env.device), style.to(env.device)
            parts = train_step(net, model, optimizers, config, pose, mask, style)
            state["step"] += 1
            done += 1
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + v
            bar.set_postfix({k: f"{v:.4f}" for k, v in parts.items()})
            if env.world == 1 and state["elapsed"] + time.time() - epoch_start > budget:
                break  # under DDP every rank finishes the epoch, so collectives stay matched
        state["elapsed"] += time.time() - epoch_start
        state["epoch"] += 1
        train_means = {k: v / max(done, 1) for k, v in sums.items()}
        val = validate(model, val_windows, config, env.device)
        improved = val["rec"] < state["best_val"]
        state["best_val"] = min(state["best_val"], val["rec"])
        state["history"].append({"epoch": state["epoch"], "elapsed_min": state["elapsed"] / 60, "train": train_means,
                                 "val": val})
        rng = rng_state(window_rng, env.world)  # under DDP a collective: every rank takes part
        if env.main:
            checkpoint = {"kind": AUTOENCODER, "config": config.to_dict(), "data": data_signature(cache.meta),
                          "split_hash": cache.split_hash, "model": model.state_dict(), **state}
            save_checkpoint(last_path, checkpoint | {"optimizers": {k: o.state_dict() for k, o in optimizers.items()},
                                                     "rng": rng})
            if improved:  # no optimiser or RNG state: resuming always starts from last.pt
                save_checkpoint(best_path, checkpoint)
            log.info(f"epoch {state['epoch']:3d}  {state['elapsed'] / 60:5.1f} min  "
                     + "  ".join(f"{k} {v:.4f}" for k, v in train_means.items())
                     + f"  | val rec {val['rec']:.4f} delta {val['delta']:.4f}" + ("  *best" if improved else ""))
    if env.main:
        log.info(f"stopped {config.name} after epoch {state['epoch']} ({state['elapsed'] / 60:.1f} min); "
                 f"best val rec {state['best_val']:.4f}")
    if env.world > 1:
        dist.destroy_process_group()
    return run


def _logger(path: Path, main: bool) -> logging.Logger:
    log = logging.getLogger(f"motion-lab.{path.parent.name}")
    log.setLevel(logging.INFO)
    log.propagate = False
    if main and not log.handlers:
        path.parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(path)
        handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%Y-%m-%d %H:%M:%S"))
        log.addHandler(handler)
        console = logging.StreamHandler()
        console.setFormatter(logging.Formatter("%(message)s"))
        log.addHandler(console)
    return log
