"""Sequence autoencoders of thesis chapters 6-7 (SAE, ASAE, CASAE, ASFSAE, DASAE) and the
SVAE baseline (table 8.10), their discriminators and the style classifier of §8.2.4. Pure
modules: no I/O, no training loop.

Shapes: B batch, T frames, D pose dim, Z latent dim, S number of styles, K style-code dim.
Normalisation (per-channel mean/std of the training split) lives inside the modules as
buffers, so the exported graphs take and return pose vectors in pose units.
"""

from __future__ import annotations

from typing import cast

import torch
import torch.nn.functional as F
from torch import nn

from .config import TrainConfig, style_input


class Normalizer(nn.Module):
    mean: torch.Tensor  # buffers, registered in __init__
    std: torch.Tensor

    def __init__(self, mean: torch.Tensor, std: torch.Tensor):
        super().__init__()
        self.register_buffer("mean", mean.clone().float())
        self.register_buffer("std", std.clone().float().clamp_min(1e-4))

    def normalize(self, pose: torch.Tensor) -> torch.Tensor:
        return (pose - self.mean) / self.std

    def denormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.std + self.mean


def keras_init_(module: nn.Module) -> None:
    """The initialisation of Keras, with which the thesis's models were built (§8.1, ref. [22]):
    Glorot-uniform input weights, orthogonal recurrent weights, zero biases except a forget-gate
    bias of 1 (Keras's unit_forget_bias), Glorot-uniform Dense weights. PyTorch's default
    (uniform ±1/√H everywhere) leaves the LSTM decoder on a long plateau where it outputs a
    window's mean pose before it learns to move."""
    for m in module.modules():
        if isinstance(m, nn.LSTM):
            for name, p in m.named_parameters():
                if name.startswith("weight_ih"):
                    for gate in p.data.chunk(4, 0):  # PyTorch gate order: input, forget, cell, output
                        nn.init.xavier_uniform_(gate)
                elif name.startswith("weight_hh"):
                    for gate in p.data.chunk(4, 0):
                        nn.init.orthogonal_(gate)
                else:
                    nn.init.zeros_(p)
                    if name.startswith("bias_ih"):
                        p.data[m.hidden_size : 2 * m.hidden_size] = 1.0
        elif isinstance(m, nn.Linear):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)


def lstm_stack(input_size: int, sizes: tuple[int, ...]) -> nn.ModuleList:
    layers = []
    for size in sizes:
        layers.append(nn.LSTM(input_size, size, batch_first=True))
        input_size = size
    return nn.ModuleList(layers)


def run_stack(layers: nn.ModuleList, x: torch.Tensor) -> torch.Tensor:
    for layer in layers:
        x, _ = layer(x)
    return x


class SequenceEncoder(nn.Module):
    """Table 8.5 layers 1-4: LSTM 100 → LSTM 100 → LSTM 50 (final state) → Dense (codes).
    `code_sizes` splits the final Dense into several codes (DASAE: content and style).

    `standardize_content` adds a BatchNorm without affine parameters on the first code, so
    the content code has zero mean and unit variance per dimension by construction. D_a then
    only has the shape of the N(0, I) prior left to enforce (eq. 6.1), not its first two
    moments, and fights reconstruction far less. It is an invertible per-dimension affine map
    at inference (running statistics), so no information is lost; not in table 8.5."""

    def __init__(
        self,
        input_size: int,
        sizes: tuple[int, ...],
        code_sizes: tuple[int, ...],
        standardize_content: bool = False,
        segments: int = 1,
    ):
        super().__init__()
        self.segments = segments
        self.layers = lstm_stack(input_size, sizes)
        self.heads = nn.ModuleList(nn.Linear(sizes[-1], n) for n in code_sizes)
        self.content_norm = nn.BatchNorm1d(code_sizes[0] * segments, affine=False) if standardize_content else None

    def final_state(self, x: torch.Tensor) -> torch.Tensor:
        return run_stack(self.layers, x)[:, -1]  # [B, T, H] -> [B, H], the state after the last frame

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        states = run_stack(self.layers, x)  # [B, T, H]
        h = states[:, -1]  # [B, H], the state after the last frame
        codes = [head(h) for head in self.heads]  # each [B, code size]
        if self.segments > 1:  # config.code_segments: the content code from each segment's last state
            ends = segment_ends(x.shape[1], self.segments).to(x.device)
            codes[0] = self.heads[0](states[:, ends]).flatten(1)  # [B, S, H] -> [B, S, Z] -> [B, S·Z]
        if self.content_norm is not None:
            codes[0] = self.content_norm(codes[0])
        return codes


class SequenceDecoder(nn.Module):
    """Table 8.5 layers 6-8: a latent *sequence* [B, T, Z (+S or +K)] → LSTM 100 → LSTM 100 →
    Dense → [B, T, D]. Algorithm 4 repeats a constant code; algorithm 5 passes a trajectory.
    The thesis's sigmoid output suited min-max scaling; with z-scored poses it is linear."""

    def __init__(self, input_size: int, sizes: tuple[int, ...], output_size: int):
        super().__init__()
        self.layers = lstm_stack(input_size, sizes)
        self.out = nn.Linear(sizes[-1], output_size)

    @property
    def input_size(self) -> int:
        """The width of the latent sequence it takes (Z, + S or K with a style input)."""
        first = self.layers[0]
        assert isinstance(first, nn.LSTM)  # lstm_stack's layers
        return first.input_size

    def forward(self, z_seq: torch.Tensor) -> torch.Tensor:
        return self.out(run_stack(self.layers, z_seq))


def hold(code: torch.Tensor, frames: int) -> torch.Tensor:
    """A code held constant over `frames` frames, the decoder's latent sequence (algorithm 4)."""
    return code[:, None].expand(-1, frames, -1)  # [B, C] -> [B, T, C]


def segment_ends(frames: int, segments: int) -> torch.Tensor:
    """The last frame of each of `segments` near-equal segments of `frames` frames [S]:
    segment j holds the frames t with ⌊t·S / T⌋ = j."""
    return (torch.arange(1, segments + 1) * frames + segments - 1) // segments - 1


def hold_segments(code: torch.Tensor, frames: int, segments: int) -> torch.Tensor:
    """A code of `segments` parts [B, S·Z] as a latent sequence [B, T, Z], each part held over
    its segment (segment_ends'); hold() when segments is 1."""
    if segments == 1:
        return hold(code, frames)
    parts = code.reshape(code.shape[0], segments, -1)  # [B, S·Z] -> [B, S, Z]
    which = torch.arange(frames, device=code.device) * segments // frames  # [T] frame -> its segment
    return parts[:, which]  # [B, T, Z]


def mlp(input_size: int, sizes: tuple[int, ...], output_size: int) -> nn.Sequential:
    """Tables 8.5/8.6 discriminators: Dense relu 100 → Dense relu 40 → output (logits)."""
    layers: list[nn.Module] = []
    for size in sizes:
        layers += [nn.Linear(input_size, size), nn.ReLU()]
        input_size = size
    layers.append(nn.Linear(input_size, output_size))
    return nn.Sequential(*layers)


class GradientReversal(torch.autograd.Function):
    """Identity forward, −grad backward (Ganin & Lempitsky), thesis §7.1.3's reversed gradient."""

    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        return -grad


def reverse_gradient(x: torch.Tensor) -> torch.Tensor:
    return GradientReversal.apply(x)


def kl_to_standard_normal(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(μ, diag σ²) ‖ N(0, I)) in nats per code, summed over the Z dims: [B,Z] → [B]
    (Kingma & Welling, appendix B)."""
    return 0.5 * (mu**2 + logvar.exp() - 1.0 - logvar).sum(dim=-1)


def mmd_to_standard_normal(codes: torch.Tensor, scales: tuple[float, ...] = (1.0, 4.0)) -> torch.Tensor:
    """Unbiased MMD² (Gretton et al. 2012) between codes [B, Z] and B samples of N(0, I), with a
    sum of Gaussian kernels exp(-d² / (c·Z)), c in `scales`: pairs of N(0, I) samples lie about
    √(2Z) apart, so c = 4 is the median-heuristic kernel of the evaluation's MMD test and c = 1
    a sharper one for the shape within. A penalty on the whole batch's distribution, where D_a
    judges one code at a time (the Wasserstein autoencoder's MMD criterion, Tolstikhin et al. 2018)."""
    prior = torch.randn_like(codes)
    batch, dim = codes.shape

    def kernel(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        # squared distances by expansion, not cdist, whose gradient is NaN at distance 0
        d2 = ((a * a).sum(1)[:, None] + (b * b).sum(1)[None] - 2 * a @ b.T).clamp_min(0.0)  # [B, B]
        # a tensor, not sum()'s start value 0: scales is never empty
        return cast(torch.Tensor, sum(torch.exp(-d2 / (c * dim)) for c in scales))

    off_diagonal = 1.0 - torch.eye(batch, device=codes.device)
    within = ((kernel(codes, codes) + kernel(prior, prior)) * off_diagonal).sum() / (batch * (batch - 1))
    return within - 2.0 * kernel(codes, prior).mean()


class Autoencoder(nn.Module):
    """Encoder + decoder of any autoencoder kind, in pose units at both ends.

    encode(pose [B,T,D], style [B,S] | None) → codes: [content [B,Z]] or [content, style_code [B,K]]
        (SVAE: [μ [B,Z]], the posterior's mean; posterior() gives μ and log σ²)
    decode(latent [B,T,Z], cond [B,T,S or K] | None) → pose [B,T,D]
    (models/drive.py runs them on arrays in batches, for everything after training)
    """

    def __init__(self, config: TrainConfig, pose_dim: int, num_styles: int, mean: torch.Tensor, std: torch.Tensor):
        super().__init__()
        self.kind = config.kind
        self.num_styles = num_styles
        self.norm = Normalizer(mean, std)
        encoder_in = pose_dim + (num_styles if config.conditional_encoder else 0)
        code_sizes = (config.latent_dim, config.style_code_dim) if config.kind == "dasae" else (config.latent_dim,)
        assert config.standardize_code is not None  # TrainConfig.__post_init__ resolves None
        self.segments = config.code_segments
        self.encoder = SequenceEncoder(
            encoder_in, config.encoder_sizes, code_sizes, config.standardize_code, config.code_segments
        )
        # SVAE: the encoder's head is μ (table 8.10 layer 4), so everything that encodes sees μ;
        # log σ² has its own Dense (layer 5), used only by posterior() in training.
        self.logvar_head = nn.Linear(config.encoder_sizes[-1], config.latent_dim) if config.kind == "svae" else None
        cond = {"one-hot": num_styles, "code": config.style_code_dim, "none": 0}[style_input(config.kind)]
        self.cond_dim = cond
        self.decoder = SequenceDecoder(config.latent_dim + cond, config.decoder_sizes, pose_dim)
        if config.init == "keras":
            keras_init_(self)

    def encode(self, pose: torch.Tensor, style: torch.Tensor | None = None) -> list[torch.Tensor]:
        x = self.norm.normalize(pose)
        if self.kind == "casae":
            assert style is not None, "CASAE's encoder takes the style one-hot"
            x = torch.cat([x, hold(style, x.shape[1])], dim=-1)  # [B,T,D] -> [B,T,D+S]: algorithm 6
        return self.encoder(x)

    def posterior(self, pose: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """SVAE: the approximate posterior's μ [B,Z] and log σ² [B,Z]."""
        assert self.logvar_head is not None, f"{self.kind} has no posterior: only SVAE's encoder has a log σ² head"
        h = self.encoder.final_state(self.norm.normalize(pose))  # [B,H]
        return self.encoder.heads[0](h), self.logvar_head(h)

    def hold_content(self, content: torch.Tensor, frames: int) -> torch.Tensor:
        """Content codes [B, Z·segments] as the decoder's latent sequence [B, T, Z] (algorithm 4)."""
        return hold_segments(content, frames, self.segments)

    def decode_normalized(self, latent: torch.Tensor, cond: torch.Tensor | None = None) -> torch.Tensor:
        z = latent if cond is None else torch.cat([latent, cond], dim=-1)  # [B,T,Z] -> [B,T,Z+S|K]
        return self.decoder(z)

    def decode(self, latent: torch.Tensor, cond: torch.Tensor | None = None) -> torch.Tensor:
        return self.norm.denormalize(self.decode_normalized(latent, cond))


class Discriminators(nn.Module):
    """D_a (codes vs N(0, I), eq. 6.1), D_s (style from the content code, reversed into the
    encoder, §7.1.3 and §7.2) and D_c (style from the style code, §7.2), as the kind needs;
    D_k (content from the style code, reversed; config.content_adversary_weight, not in the thesis)."""

    def __init__(self, config: TrainConfig, num_styles: int, num_contents: int = 0):
        super().__init__()
        sizes = config.discriminator_sizes
        self.prior = mlp(config.code_dim, sizes, 1) if config.kind not in ("sae", "svae") else None
        self.style_from_content = (
            mlp(config.code_dim, sizes, num_styles) if config.kind in ("asfsae", "dasae") else None
        )
        self.style_from_code = mlp(config.style_code_dim, sizes, num_styles) if config.kind == "dasae" else None
        self.content_from_code = (
            mlp(config.style_code_dim, sizes, num_contents) if config.content_adversary_weight > 0 else None
        )
        if config.init == "keras":
            keras_init_(self)


class StyleClassifier(nn.Module):
    """An LSTM sequence classifier for the style of real or generated windows (thesis §8.2.4:
    'a similar architecture as the encoder'): pose [B,T,D] → style logits [B,S]."""

    def __init__(
        self, pose_dim: int, num_styles: int, mean: torch.Tensor, std: torch.Tensor, sizes: tuple[int, ...] = (100, 100)
    ):
        super().__init__()
        self.norm = Normalizer(mean, std)
        self.layers = lstm_stack(pose_dim, sizes)
        self.head = mlp(sizes[-1], (40,), num_styles)

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        h = run_stack(self.layers, self.norm.normalize(pose))  # [B,T,H]
        return self.head(h.mean(dim=1))  # mean over time: [B,H] -> [B,S]


class AdversarialAutoencoder(nn.Module):
    """The trainable pair (autoencoder + discriminators), with forward() entry points so
    DistributedDataParallel can wrap it. `recon_scale` weighs the reconstruction loss (see
    train.recon_scale_of); a checkpoint's state dict is this module's."""

    def __init__(
        self,
        config: TrainConfig,
        pose_dim: int,
        num_styles: int,
        mean: torch.Tensor,
        std: torch.Tensor,
        recon_scale: float = 1.0,
        num_contents: int = 0,
    ):
        super().__init__()
        self.config = config
        self.recon_scale = recon_scale
        self.ae = Autoencoder(config, pose_dim, num_styles, mean, std)
        self.disc = Discriminators(config, num_styles, num_contents)
        self.loss_classifiers: tuple[StyleClassifier, StyleClassifier] | tuple[()] = ()

    def encode(self, pose: torch.Tensor, style: torch.Tensor) -> tuple[list[torch.Tensor], torch.Tensor]:
        """The codes to decode (SVAE: [z, μ, log σ²], z sampled in training and μ in eval), and the
        style one-hot (zero for an UNLABELLED window)."""
        labelled = style >= 0
        one_hot = F.one_hot(style.clamp_min(0), self.ae.num_styles).float() * labelled[:, None]  # [B] -> [B, S]
        if self.config.kind != "svae":
            return self.ae.encode(pose, one_hot), one_hot
        mu, logvar = self.ae.posterior(pose)
        z = mu + torch.randn_like(mu) * (0.5 * logvar).exp() if self.training else mu  # table 8.10 layer 6: sampling
        return [z, mu, logvar], one_hot

    def discriminator_outputs(self, codes: list[torch.Tensor]) -> dict[str, torch.Tensor]:
        """The discriminators' step: D_a on codes vs N(0, I) samples, D_s on the content code,
        both on detached codes so only the discriminators learn from it."""
        content = codes[0].detach()
        disc, out = self.disc, {}
        if disc.prior is not None:
            out["prior_fake"] = disc.prior(content)
            out["prior_real"] = disc.prior(torch.randn_like(content))
        if disc.style_from_content is not None:
            out["style_from_content"] = disc.style_from_content(content)
        if disc.content_from_code is not None:
            out["content_from_code"] = disc.content_from_code(codes[1].detach())
        return out

    def autoencoder_outputs(
        self, pose: torch.Tensor, codes: list[torch.Tensor], one_hot: torch.Tensor
    ) -> dict[str, torch.Tensor]:
        """The autoencoder's step: the reconstruction and what the adversaries make of the codes."""
        content, frames, disc = codes[0], pose.shape[1], self.disc
        source = style_input(self.config.kind)
        style = codes[1] if source == "code" else one_hot if source == "one-hot" else None  # [B, K or S]
        cond = None if style is None else hold(style, frames)
        out = {
            "recon": self.ae.decode_normalized(self.ae.hold_content(content, frames), cond),  # [B, T, D]
            "target": self.ae.norm.normalize(pose),
        }
        if self.config.kind == "svae":
            out["kl"] = kl_to_standard_normal(codes[1], codes[2]).mean()
        if disc.prior is not None:
            out["prior_fake"] = disc.prior(content)
        if self.config.mmd_weight > 0:
            out["mmd"] = mmd_to_standard_normal(content)
        if disc.style_from_content is not None:
            out["style_from_content"] = disc.style_from_content(reverse_gradient(content))
        if disc.style_from_code is not None:
            out["style_from_code"] = disc.style_from_code(codes[1])
        if disc.content_from_code is not None:
            out["content_from_code"] = disc.content_from_code(reverse_gradient(codes[1]))
        if self.training and (self.config.cycle_weight > 0 or self.loss_classifiers):  # validation: reconstruction
            target = codes[1].roll(1, dims=0)  # [B, K]: the previous window's, mostly of another style
            transfer = self.ae.decode_normalized(self.ae.hold_content(content, frames), hold(target, frames))
            if self.config.cycle_weight > 0:
                out["cycle"] = self.cycle_distance(transfer, content, target)
            if self.loss_classifiers:
                style_classifier, content_classifier = self.loss_classifiers
                pose_units = self.ae.norm.denormalize(transfer)  # [B, T, D]: the classifiers normalise their own
                out["transfer_style"] = style_classifier(pose_units)  # [B, S], against the target window's style
                out["transfer_content"] = content_classifier(pose_units)  # [B, C], against the source's content
        return out

    def attach_loss_classifiers(self, style: StyleClassifier, content: StyleClassifier) -> None:
        """Frozen classifiers that read each training transfer (config.transfer_style_weight,
        transfer_content_weight). Held in a tuple, not as submodules: they stay out of the state
        dict (a checkpoint holds the autoencoder alone) and out of every optimiser."""
        device = next(self.parameters()).device
        # train mode, as cuDNN's RNN backward requires; they hold no dropout or BatchNorm, so it
        # computes what eval mode would
        style, content = (c.to(device).requires_grad_(False).train() for c in (style, content))
        self.loss_classifiers = (style, content)

    def cycle_distance(self, transfer: torch.Tensor, content: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Cycle consistency of a transfer (config.cycle_weight): the z-scored transfer [B, T, D]
        of each window's content code [B, Z] with the previous window's style code [B, K]
        (`target`), re-encoded; the mean squared distance of the codes it gives to the source's
        content code and the target style code, both detached. The re-encoding leaves the
        content BatchNorm's running statistics (the ones inference uses) to the real windows;
        like the source's code it is standardised by its own batch."""
        norm = self.ae.encoder.content_norm
        momentum = None if norm is None else norm.momentum
        if norm is not None:
            norm.momentum = 0.0  # running = (1 − 0) · running: not updated
        try:
            again_content, again_style = self.ae.encoder(transfer)  # the encoder's own input is z-scored
        finally:
            if norm is not None:
                norm.momentum = momentum
        return F.mse_loss(again_content, content.detach()) + F.mse_loss(again_style, target.detach())

    def forward(self, pose: torch.Tensor, style: torch.Tensor, step: str) -> dict[str, torch.Tensor]:
        codes, one_hot = self.encode(pose, style)
        if step == "discriminator":
            return self.discriminator_outputs(codes)
        return self.autoencoder_outputs(pose, codes, one_hot)
