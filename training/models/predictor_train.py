"""Training of the frame predictors (ERD, LSTM3LR; table 8.8) through the shared loop (loop.py).

Next-frame MSE on the 51-frame training windows (z-scored units, real frames only), with
teacher forcing: every input is the true frame plus Gaussian noise whose standard deviation
rises along table 8.8's noise schedule, so the model learns to recover from its own errors
when it is later fed its predictions (Fragkiadaki et al.'s curriculum). Gradient norm clipped
at 25, learning rate 1e-3 decayed ×0.1 at table 8.8's decay steps, both schedules scaled by
`schedule_scale` to our step counts. Adam rather than the table's SGD with momentum 0.99:
see config.lr_predictor. The best checkpoint is kept by validation next-frame loss.
"""

from __future__ import annotations

import bisect

import torch

from ..data.windows import WindowSet
from .checkpoint import PREDICTOR
from .config import DECAY_RATE, DECAY_STEPS, NOISE_STDS, NOISE_STEPS, TrainConfig
from .loop import Family, masked_mse, mean_over_windows
from .predictor import FramePredictor


def build_predictor(config: TrainConfig, meta: dict) -> FramePredictor:
    return FramePredictor(
        config,
        meta["dim"],
        torch.tensor(meta["mean_pose"], dtype=torch.float32),
        torch.tensor(meta["std_pose"], dtype=torch.float32),
    )


def make_predictor_optimizers(model: FramePredictor, config: TrainConfig) -> dict[str, torch.optim.Optimizer]:
    return {"predictor": torch.optim.Adam(model.parameters(), lr=config.lr_predictor)}


def noise_std_at(config: TrainConfig, step: int) -> float:
    """Table 8.8's input noise (z-scored units) at a step: 0 before its first noise step."""
    passed = bisect.bisect_right([round(s * config.schedule_scale) for s in NOISE_STEPS], step)
    return NOISE_STDS[passed - 1] if passed else 0.0


def lr_at(config: TrainConfig, step: int) -> float:
    passed = bisect.bisect_right([round(s * config.schedule_scale) for s in DECAY_STEPS], step)
    return config.lr_predictor * DECAY_RATE**passed


def next_frame_loss(
    model: FramePredictor, prediction: torch.Tensor, pose: torch.Tensor, mask: torch.Tensor
) -> torch.Tensor:
    """MSE of prediction t against frame t+1, z-scored, where both frames are real; [B,T,D] poses."""
    norm = model.norm.normalize
    return masked_mse(norm(prediction[:, :-1]), norm(pose[:, 1:]), mask[:, 1:] & mask[:, :-1])


def predictor_step(
    net: torch.nn.Module,
    model: FramePredictor,
    optimizers: dict,
    config: TrainConfig,
    pose: torch.Tensor,
    mask: torch.Tensor,
    style: torch.Tensor,
    content: torch.Tensor,
    step: int,
) -> dict[str, float]:
    """One teacher-forced batch; `net` is the model or its DDP wrapper."""
    optimizer = optimizers["predictor"]
    for group in optimizer.param_groups:
        group["lr"] = lr_at(config, step)
    noise = noise_std_at(config, step)
    noisy = pose + noise * model.norm.std * torch.randn_like(pose)  # the noise in z-scored units, as pose units
    loss = next_frame_loss(model, net(noisy), pose, mask)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), config.grad_clip)
    optimizer.step()
    return {"next": loss.item(), "noise": noise}


@torch.no_grad()
def validate_predictor(
    model: FramePredictor, windows: WindowSet, config: TrainConfig, device: torch.device
) -> dict[str, float]:
    return mean_over_windows(
        lambda pose, mask, style: {"next": next_frame_loss(model, model(pose), pose, mask)},
        model,
        windows,
        config,
        device,
    )


PREDICTOR_FAMILY = Family(
    PREDICTOR, build_predictor, make_predictor_optimizers, predictor_step, validate_predictor, "next"
)
