"""Frame predictors, the forecasting baselines of thesis §8.1.2 (Fragkiadaki et al.'s ERD and
LSTM3LR, figures 3.5-3.6, tables 8.8-8.9, sizes scaled as config.PREDICTOR_SIZES says). Pure
modules: no I/O, no training loop.

Shapes: B batch, T frames, P prefix frames, D pose dim, H LSTM state size.
At each frame t the model reads x_t and predicts x_{t+1}: ERD through a per-frame FC encoder,
an LSTM stack and a per-frame FC decoder; LSTM3LR through three LSTMs and a Dense output.
The thesis's sigmoid output suited min-max scaling; with z-scored poses it is linear.
Normalisation lives inside as buffers, so both ends are in pose units.
"""

from __future__ import annotations

import torch
from torch import nn

from .config import TrainConfig
from .model import Normalizer, keras_init_, lstm_stack, mlp

LstmState = list[tuple[torch.Tensor, torch.Tensor]]  # per LSTM layer: (h, c), each [1, B, H]


def frame_encoder(input_size: int, sizes: tuple[int, ...]) -> nn.Module:
    """Table 8.9's ERD encoder, FC relu → FC linear (sizes[-1] is the linear layer); none for LSTM3LR."""
    return mlp(input_size, sizes[:-1], sizes[-1]) if sizes else nn.Identity()


class FramePredictor(nn.Module):
    """forward(pose [B,T,D]) → next-frame predictions [B,T,D] (output t predicts frame t+1);
    forecast(prefix [B,P,D], horizon) → [B,horizon,D], the frames after the prefix."""

    def __init__(self, config: TrainConfig, pose_dim: int, mean: torch.Tensor, std: torch.Tensor):
        super().__init__()
        self.kind = config.kind
        self.norm = Normalizer(mean, std)
        # TrainConfig.__post_init__ resolves None sizes to PREDICTOR_SIZES[kind]
        assert config.frame_encoder_sizes is not None and config.frame_lstm_sizes is not None
        assert config.frame_decoder_sizes is not None
        self.encoder = frame_encoder(pose_dim, config.frame_encoder_sizes)
        lstm_in = config.frame_encoder_sizes[-1] if config.frame_encoder_sizes else pose_dim
        self.layers = lstm_stack(lstm_in, config.frame_lstm_sizes)
        self.decoder = mlp(config.frame_lstm_sizes[-1], config.frame_decoder_sizes, pose_dim)
        if config.init == "keras":
            keras_init_(self)

    def step(self, x: torch.Tensor, state: LstmState | None = None) -> tuple[torch.Tensor, LstmState]:
        """Normalised frames x [B,T,D] → normalised predictions [B,T,D] and the LSTMs' final state."""
        h = self.encoder(x)  # [B,T,D] -> [B,T,E]
        new_state = []
        for k, layer in enumerate(self.layers):
            h, s = layer(h, None if state is None else state[k])  # [B,T,H]
            new_state.append(s)
        return self.decoder(h), new_state

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        return self.norm.denormalize(self.step(self.norm.normalize(pose))[0])

    def forecast(self, prefix: torch.Tensor, horizon: int) -> torch.Tensor:
        """Runs the prefix, then feeds each prediction back as the next input (autoregressive)."""
        y, state = self.step(self.norm.normalize(prefix))
        frames = [y[:, -1:]]  # [B,1,D]: the prediction of the frame after the prefix
        for _ in range(horizon - 1):
            y, state = self.step(frames[-1], state)
            frames.append(y)
        return self.norm.denormalize(torch.cat(frames, dim=1)[:, :horizon])  # [B,horizon,D]
