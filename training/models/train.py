"""Training of the sequence autoencoders (thesis algorithm 3 with the adversarial criteria
of eq. 6.1, §7.1.2, §7.1.3 and §7.2; SVAE's ELBO, table 8.10), and `train`, which runs any
model kind through the shared loop (loop.py; the frame predictors' steps are in
predictor_train.py).

Each batch takes two steps:
  1. discriminators (Adam): D_a tells N(0, I) samples from codes; D_s predicts style
     from the content code;
  2. autoencoder (RMSprop; D_c with Adam): reconstruction (+ Δ) loss, fool D_a, D_s's
     loss through a gradient reversal, D_c's style loss on the style code as is,
     weighted [reconstruction, D_a, D_s, D_c] as in table 8.7 (SVAE: reconstruction + KL).
Each discriminator's accuracy (D_a: codes vs prior samples, D_s, D_c) is logged with the
losses. The best checkpoint is kept by validation reconstruction.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import numpy as np
import torch
import torch.nn.functional as F

from ..data.dataset import Cache
from ..data.pose import ROTATION_START
from ..data.windows import WindowSet
from .checkpoint import AUTOENCODER, CheckpointError, load_checkpoint
from .config import ConfigError, TrainConfig
from .loop import RUN_LENGTH_FIELDS, Family, masked_mse, mean_over_windows, run_training
from .model import AdversarialAutoencoder
from .predictor_train import PREDICTOR_FAMILY
from .prior_fit import code_gaussian_kl, mmd_test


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


def autoencoder_loss(
    config: TrainConfig,
    out: dict,
    mask: torch.Tensor,
    style: torch.Tensor,
    recon_scale: float,
    content: torch.Tensor | None = None,
) -> tuple[torch.Tensor, dict]:
    """The autoencoder step's weighted loss and its logged parts. style and content [B] are the
    windows' labels, UNLABELLED (data/windows.py) where a window has none: cross_entropy skips those."""
    assert config.loss_weights is not None  # TrainConfig.__post_init__ resolves None
    w_rec, w_a, w_s, w_c = config.loss_weights
    rec, delta = reconstruction_losses(out, mask)
    loss = w_rec * recon_scale * (rec + (config.delta_weight * delta if config.delta else 0.0))
    parts = {"rec": rec.item(), "delta": delta.item()}
    if "kl" in out:  # SVAE: per element, against recon_scale, see config.kl_weight
        frames, dim = out["recon"].shape[1:]
        loss = loss + recon_scale * config.kl_weight * out["kl"] / (frames * dim)
        parts["kl"] = out["kl"].item()
    if "prior_fake" in out:
        fool = F.binary_cross_entropy_with_logits(out["prior_fake"], torch.ones_like(out["prior_fake"]))
        loss = loss + w_a * fool
        parts["fool"] = fool.item()
    if "mmd" in out:
        loss = loss + config.mmd_weight * out["mmd"]
        parts["mmd"] = out["mmd"].item()
    if "style_from_content" in out:  # reversed gradient: the encoder *raises* this loss
        loss = loss + w_s * F.cross_entropy(out["style_from_content"], style)
    if "style_from_code" in out:
        code_ce = F.cross_entropy(out["style_from_code"], style)
        loss = loss + w_c * code_ce
        parts["code_ce"] = code_ce.item()
        parts["d_c_acc"] = style_accuracy(out["style_from_code"], style)
    if "content_from_code" in out:  # reversed gradient, as D_s's
        assert content is not None, "D_k judges the content labels"
        fool_k = F.cross_entropy(out["content_from_code"], content)
        loss = loss + config.content_adversary_weight * fool_k
        parts["content_from_code"] = fool_k.item()  # the encoder raises it (reversed gradient)
    if "transfer_style" in out:  # the target window's style, the source window's content
        assert content is not None, "the transfer's content classifier reads the content labels"
        transfer_style = F.cross_entropy(out["transfer_style"], style.roll(1, dims=0))
        transfer_content = F.cross_entropy(out["transfer_content"], content)
        loss = loss + config.transfer_style_weight * transfer_style + config.transfer_content_weight * transfer_content
        parts["transfer_style"] = transfer_style.item()
        parts["transfer_content"] = transfer_content.item()
        parts["transfer_style_acc"] = style_accuracy(out["transfer_style"], style.roll(1, dims=0))
        parts["transfer_content_acc"] = style_accuracy(out["transfer_content"], content)
    if "cycle" in out:
        loss = loss + config.cycle_weight * out["cycle"]
        parts["cycle"] = out["cycle"].item()
    return loss, parts


def style_accuracy(logits: torch.Tensor, labels: torch.Tensor) -> float:
    """Accuracy over the labelled windows (labels ≥ 0; UNLABELLED ones are not counted)."""
    labelled = labels >= 0
    return (logits.argmax(-1) == labels)[labelled].float().mean().item() if labelled.any() else float("nan")


def prior_accuracy(fake: torch.Tensor, real: torch.Tensor) -> float:
    """D_a's accuracy: codes called codes (logit < 0) and prior samples called samples, half each."""
    return 0.5 * ((fake < 0).float().mean().item() + (real > 0).float().mean().item())


def discriminator_loss(
    out: dict, style: torch.Tensor, content: torch.Tensor | None = None
) -> tuple[torch.Tensor | None, dict]:
    terms: list[torch.Tensor] = []
    parts: dict[str, float] = {}
    if "prior_fake" in out:
        d_a = F.binary_cross_entropy_with_logits(
            out["prior_fake"], torch.zeros_like(out["prior_fake"])
        ) + F.binary_cross_entropy_with_logits(out["prior_real"], torch.ones_like(out["prior_real"]))
        terms.append(d_a)
        parts["d_a"] = d_a.item()
        parts["d_a_acc"] = prior_accuracy(out["prior_fake"], out["prior_real"])
    if "style_from_content" in out:
        d_s = F.cross_entropy(out["style_from_content"], style)
        terms.append(d_s)
        parts["d_s"] = d_s.item()
        parts["d_s_acc"] = style_accuracy(out["style_from_content"], style)
    if "content_from_code" in out:
        assert content is not None, "D_k learns the content labels"
        d_k = F.cross_entropy(out["content_from_code"], content)
        terms.append(d_k)
        parts["d_k"] = d_k.item()
        parts["d_k_acc"] = style_accuracy(out["content_from_code"], content)
    # sum() of a non-empty list of tensors is a tensor, never its start value 0
    return (cast(torch.Tensor, sum(terms)) if terms else None), parts


def build_model(config: TrainConfig, cache_meta: dict) -> AdversarialAutoencoder:
    mean = torch.tensor(cache_meta["mean_pose"], dtype=torch.float32)
    std = torch.tensor(cache_meta["std_pose"], dtype=torch.float32)
    std[ROTATION_START:] = std[ROTATION_START:].clamp_min(math.radians(config.std_floor_deg))
    return AdversarialAutoencoder(
        config,
        cache_meta["dim"],
        len(cache_meta["styles"]),
        mean,
        std,
        recon_scale_of(cache_meta),
        num_contents=len(cache_meta["contents"]),
    )


def warm_start_(model: AdversarialAutoencoder, state: dict) -> None:
    """Loads another run's weights (same architecture) into `model`, which may normalise with
    other rotation spreads (config.std_floor_deg). The decoder's output layer is rescaled by
    old std / new std per channel, so the decoded poses are the source's exactly. The encoder
    keeps its input weights: on a floored channel the input shrinks by the same ratio (up to
    ~100 ×), so the channels that barely moved in training, and that carried another
    performer's offsets into the code at hundreds of standard deviations, start near-silent.
    A DASAE warm-started with D_k added keeps the source's weights and a fresh D_k."""
    state = dict(state)
    old_std, new_std = state["ae.norm.std"], model.ae.norm.std
    if not torch.equal(state["ae.norm.mean"], model.ae.norm.mean):
        raise CheckpointError("warm start: the source normalises around another mean pose (other data)")
    ratio = (old_std / new_std).to(state["ae.decoder.out.weight"].dtype)  # [D]
    state["ae.decoder.out.weight"] = state["ae.decoder.out.weight"] * ratio[:, None]  # rows: output channels
    state["ae.decoder.out.bias"] = state["ae.decoder.out.bias"] * ratio
    state["ae.norm.std"] = new_std.clone()
    # An adversary the source did not have (D_k, config.content_adversary_weight) starts fresh
    fresh = {k: v for k, v in model.state_dict().items() if k.startswith("disc.content_from_code.") and k not in state}
    model.load_state_dict(state | fresh)


def make_optimizers(model: AdversarialAutoencoder, config: TrainConfig) -> dict[str, torch.optim.Optimizer]:
    optimizers: dict[str, torch.optim.Optimizer] = {
        "autoencoder": torch.optim.RMSprop(model.ae.parameters(), lr=config.lr_autoencoder)
    }
    adversaries = [
        m for m in (model.disc.prior, model.disc.style_from_content, model.disc.content_from_code) if m is not None
    ]
    if adversaries:
        optimizers["discriminators"] = torch.optim.Adam(
            [p for m in adversaries for p in m.parameters()], lr=config.lr_discriminator
        )
    if model.disc.style_from_code is not None:
        optimizers["style_classifier"] = torch.optim.Adam(
            model.disc.style_from_code.parameters(), lr=config.lr_discriminator
        )
    return optimizers


def train_step(
    net: torch.nn.Module,
    model: AdversarialAutoencoder,
    optimizers: dict,
    config: TrainConfig,
    pose: torch.Tensor,
    mask: torch.Tensor,
    style: torch.Tensor,
    content: torch.Tensor,
) -> dict[str, float]:
    """One batch: the discriminator step, then the autoencoder (and D_c) step (algorithm 3).

    The discriminator step leaves the encoder unchanged, so both steps can share one encoder
    pass: the discriminators learn on its detached codes, then the updated discriminators judge
    the same codes for the autoencoder's loss. Same gradients as encoding twice, one fewer
    encoder pass per batch (about 16 % of a DASAE step on the 2-core machine). Under DDP, which
    allows one backward per forward, the discriminator step takes its own forward."""
    if net is not model:
        return train_step_two_passes(net, model, optimizers, config, pose, mask, style, content)
    parts: dict[str, float] = {}
    codes, one_hot = model.encode(pose, style)
    if "discriminators" in optimizers:
        for _ in range(config.discriminator_steps):  # each on fresh prior samples, the codes detached
            d_loss, parts = discriminator_loss(model.discriminator_outputs(codes), style, content)
            assert d_loss is not None, "a model with discriminators gives them outputs to learn on"
            _step(optimizers["discriminators"], d_loss)
    return parts | _autoencoder_step(
        model, optimizers, config, model.autoencoder_outputs(pose, codes, one_hot), mask, style, content
    )


def train_step_two_passes(
    net: torch.nn.Module,
    model: AdversarialAutoencoder,
    optimizers: dict,
    config: TrainConfig,
    pose: torch.Tensor,
    mask: torch.Tensor,
    style: torch.Tensor,
    content: torch.Tensor,
) -> dict[str, float]:
    """train_step with an encoder pass per step, each through `net` (the DDP wrapper)."""
    parts: dict[str, float] = {}
    if "discriminators" in optimizers:
        for _ in range(config.discriminator_steps):
            d_loss, parts = discriminator_loss(net(pose, style, "discriminator"), style, content)
            assert d_loss is not None, "a model with discriminators gives them outputs to learn on"
            _step(optimizers["discriminators"], d_loss)
    return parts | _autoencoder_step(model, optimizers, config, net(pose, style, "autoencoder"), mask, style, content)


def _step(optimizer: torch.optim.Optimizer, loss: torch.Tensor) -> None:
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()


def _autoencoder_step(
    model: AdversarialAutoencoder,
    optimizers: dict,
    config: TrainConfig,
    out: dict,
    mask: torch.Tensor,
    style: torch.Tensor,
    content: torch.Tensor,
) -> dict[str, float]:
    for opt in optimizers.values():  # also drops the discriminators' gradients from the fooling terms
        opt.zero_grad(set_to_none=True)
    loss, parts = autoencoder_loss(config, out, mask, style, model.recon_scale, content)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.ae.parameters(), config.grad_clip)
    optimizers["autoencoder"].step()
    if "style_classifier" in optimizers:
        optimizers["style_classifier"].step()
    return parts


@torch.no_grad()
def validate(model: AdversarialAutoencoder, windows: WindowSet, config: TrainConfig, device: torch.device) -> dict:
    def losses(pose: torch.Tensor, mask: torch.Tensor, style: torch.Tensor) -> dict[str, torch.Tensor]:
        rec, delta = reconstruction_losses(model(pose, style, "autoencoder"), mask)
        return {"rec": rec, "delta": delta}

    out = mean_over_windows(losses, model, windows, config, device)
    return out | (prior_fit(model, windows, config, device) if model.disc.prior is not None else {})


PRIOR_FIT_CODES = 1000


@torch.no_grad()
def prior_fit(model: AdversarialAutoencoder, windows: WindowSet, config: TrainConfig, device: torch.device) -> dict:
    """How far validation codes are from N(0, I), each epoch: the Gaussian KL and the MMD test
    of the evaluation (eval/suite.prior_fit_row; 200 permutations) on up to 1,000 windows."""
    ids, offsets = windows.starts(config.window, max(config.window // 2, 1))
    pick = np.random.default_rng(0).permutation(len(ids))[:PRIOR_FIT_CODES]
    pose, _, style, _ = windows.gather(ids[pick], offsets[pick], config.window)
    model.eval()
    codes = model.encode(pose.to(device), style.to(device))[0][0].double().cpu().numpy()  # [N, Z]
    model.train()
    prior = np.random.default_rng(1).normal(size=codes.shape)
    test = mmd_test(codes, prior, permutations=200)
    return {"prior_kl": code_gaussian_kl(codes), "prior_mmd2": test.mmd2, "prior_p": test.p_value}


def _autoencoder_batch(
    net: torch.nn.Module,
    model: AdversarialAutoencoder,
    optimizers: dict,
    config: TrainConfig,
    pose: torch.Tensor,
    mask: torch.Tensor,
    style: torch.Tensor,
    content: torch.Tensor,
    step: int,
) -> dict[str, float]:
    return train_step(net, model, optimizers, config, pose, mask, style, content)


def attach_loss_classifiers_(model: AdversarialAutoencoder, config: TrainConfig, cache: Cache) -> None:
    """Gives a run whose loss reads classifiers (config.transfer_*_weight) the frozen ones of
    shipped.LOSS_CLASSIFIERS from config.loss_classifiers, checked to be of this split."""
    if not (config.transfer_style_weight or config.transfer_content_weight):
        return
    from .shipped import LOSS_CLASSIFIERS
    from .styleclf import load_classifier

    loaded = {}
    for label, fields in LOSS_CLASSIFIERS.items():
        path = Path(config.loss_classifiers) / fields["name"] / "weights.pt"
        if not path.exists():
            raise CheckpointError(f"{path}: the {label} classifier of the transfer loss is missing (train-judges)")
        loaded[label] = load_classifier(path, cache, label)[0]
    model.attach_loss_classifiers(loaded["style"], loaded["content"])


AUTOENCODER_FAMILY = Family(
    AUTOENCODER,
    build_model,
    make_optimizers,
    _autoencoder_batch,
    validate,
    "rec",
    warm_start_,
    attach_loss_classifiers_,
)


def train(config: TrainConfig, cache_dir: Path, runs_dir: Path, quiet: bool = False) -> Path:
    """Trains (or resumes) `config.name` under runs_dir, any model kind; returns the run folder."""
    if config.predictor:
        return run_training(PREDICTOR_FAMILY, config, cache_dir, runs_dir, quiet)
    return run_training(AUTOENCODER_FAMILY, config, cache_dir, runs_dir, quiet)


def train_queue(configs: list[TrainConfig], cache_dir: Path, runs_dir: Path) -> list[dict]:
    """Trains, resumes or (when finished) skips each run in turn; returns each run's summary.
    Refuses a run folder that holds another model under the same name before training any."""
    for config in configs:
        last = runs_dir / config.name / "last.pt"
        if last.exists():
            saved, ours = load_checkpoint(last)["config"].to_dict(), config.to_dict()
            differ = [k for k in ours if k not in RUN_LENGTH_FIELDS and saved[k] != ours[k]]
            if differ:
                raise ConfigError(
                    f"{last} is a run of another config ({', '.join(f'{k} {saved[k]!r}' for k in differ)},"
                    f" not {', '.join(f'{k} {ours[k]!r}' for k in differ)}); pass another --runs"
                )
    summaries = []
    for config in configs:
        saved = load_checkpoint(train(config, cache_dir, runs_dir) / "last.pt")
        summaries.append(
            {
                "name": config.name,
                "kind": config.kind,
                "epochs": saved["epoch"],
                "steps": saved["step"],
                "minutes": saved["elapsed"] / 60,
                "best_val": saved["best_val"],
            }
        )
    return summaries
