"""A trained autoencoder at work, for everything that runs one after training (the evaluation,
the sanity report, the export's atlas and familiarity scale): encode windows, give the decoder
its style input, decode codes held over a window, reconstruct, sample the prior. Arrays in and
out, in batches, without gradients; no I/O.

Shapes: N windows, T frames, D pose dim, Z content-code dim, S styles, K style-code dim.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast, overload

import numpy as np
import torch
import torch.nn.functional as F

from ..data.windows import WindowSet
from .config import style_input
from .model import Autoencoder, hold

# Windows per forward pass. LSTM activations grow with the batch: 500 windows of 51 frames take
# ~40 MB, the evaluation's 10,000 generated windows in one pass ~600 MB, beside other work on a
# shared 2-core machine; smaller batches would only add passes.
BATCH_SIZE = 500

Tensors = torch.Tensor | list[torch.Tensor]


@overload
def batched(fn: Callable[..., torch.Tensor], first: torch.Tensor, *rest: torch.Tensor | None) -> torch.Tensor: ...
@overload
def batched(
    fn: Callable[..., list[torch.Tensor]], first: torch.Tensor, *rest: torch.Tensor | None
) -> list[torch.Tensor]: ...
def batched(fn: Callable[..., Tensors], first: torch.Tensor, *rest: torch.Tensor | None) -> Tensors:
    """fn on BATCH_SIZE rows of every input at a time (a None input stays None; the first,
    whose rows are counted, is a tensor), without gradients; its outputs, a tensor or a list
    of tensors, concatenated over the rows."""
    inputs = (first, *rest)
    with torch.no_grad():
        parts = [
            fn(*(None if x is None else x[i : i + BATCH_SIZE] for x in inputs))
            for i in range(0, len(first), BATCH_SIZE)
        ]
    # fn gives the same kind of output for every batch: the first one's says which
    if isinstance(parts[0], torch.Tensor):
        return torch.cat(cast(list[torch.Tensor], parts))
    return [torch.cat(part) for part in zip(*cast(list[list[torch.Tensor]], parts))]


@overload
def _floats(x: np.ndarray) -> torch.Tensor: ...
@overload
def _floats(x: np.ndarray | None) -> torch.Tensor | None: ...
def _floats(x: np.ndarray | None) -> torch.Tensor | None:
    return None if x is None else torch.from_numpy(x).float()


def encode(ae: Autoencoder, poses: np.ndarray, styles: np.ndarray) -> list[np.ndarray]:
    """Codes (float32) of windows poses [N, T, D] of styles [N], which CASAE's encoder takes
    too (algorithm 6): [content [N, Z]], DASAE's [content, style code [N, K]]."""
    one_hot = F.one_hot(torch.from_numpy(styles).long(), ae.num_styles).float()  # [N] -> [N, S]
    return [code.numpy() for code in batched(ae.encode, _floats(poses), one_hot)]


def encode_windows(
    ae: Autoencoder, windows: WindowSet, ids: np.ndarray, offsets: np.ndarray, frames: int
) -> list[np.ndarray]:
    """encode() of a WindowSet's windows (clip ids, first frames), gathered a batch at a time."""
    parts = []
    for i in range(0, len(ids), BATCH_SIZE):
        pose, _, style, _ = windows.gather(ids[i : i + BATCH_SIZE], offsets[i : i + BATCH_SIZE], frames)
        parts.append(encode(ae, pose.numpy(), style.numpy()))
    return [np.concatenate(part) for part in zip(*parts)]


def condition(ae: Autoencoder, styles: np.ndarray, style_codes: np.ndarray | None = None) -> np.ndarray | None:
    """The decoder's style input for windows of target styles [N] (config.style_input): their
    one-hot [N, S] (CASAE, ASFSAE), `style_codes` [N, K] (DASAE: its encoder's codes of windows
    of those styles), or None (SAE, SVAE, ASAE)."""
    source = style_input(ae.kind)
    if source == "one-hot":
        return np.eye(ae.num_styles)[styles]  # [N] -> [N, S]
    return style_codes if source == "code" else None


def decode(ae: Autoencoder, content: np.ndarray, cond: np.ndarray | None, frames: int) -> np.ndarray:
    """Windows [N, frames, D] (float64) from codes held constant over them (algorithm 4, with a
    style input algorithm 7): content [N, Z], cond [N, S or K] (condition's) or None."""

    def run(z: torch.Tensor, c: torch.Tensor | None) -> torch.Tensor:
        return ae.decode(ae.hold_content(z, frames), None if c is None else hold(c, frames))

    return batched(run, _floats(content), _floats(cond)).double().numpy()


def reconstruct(ae: Autoencoder, poses: np.ndarray, styles: np.ndarray) -> np.ndarray:
    """Windows poses [N, T, D] of styles [N] encoded and decoded (algorithms 3 and 6): CASAE
    and ASFSAE with their own style, DASAE with its own style code. Float64."""
    content, *style_code = encode(ae, poses, styles)
    return decode(ae, content, condition(ae, styles, *style_code), poses.shape[1])


def sample_prior(
    ae: Autoencoder, train_codes: list[np.ndarray], count: int, rng
) -> tuple[np.ndarray, np.ndarray | None]:
    """(codes [count, Z], decoder style input) drawn as the app draws them: SAE's from the
    Gaussian fitted to its training codes (thesis §8.1.2), the others' from N(0, I); a random
    style for CASAE and ASFSAE, a random training window's style code for DASAE. `train_codes`:
    encode() of training windows; `rng`: a numpy Generator, or an object with its
    standard_normal(shape) and integers(low, high, size)."""
    content = train_codes[0]
    z_dim = content.shape[1]
    if ae.kind == "sae":
        chol = np.linalg.cholesky(np.cov(content, rowvar=False) + 1e-6 * np.eye(z_dim))
        z = content.mean(0) + rng.standard_normal((count, z_dim)) @ chol.T
    else:
        z = rng.standard_normal((count, z_dim))
    if style_input(ae.kind) == "code":
        return z, train_codes[1][rng.integers(0, len(train_codes[1]), count)]
    return z, condition(ae, rng.integers(0, ae.num_styles, count))
