"""A batch of variable-length sequences, packed longest first so that the forward–backward
recursion at time t works on the contiguous prefix of sequences still running."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MotionLabError

MIN_FRAMES = 2  # one transition: a shorter sequence says nothing about the Markov chain


class ChmmError(MotionLabError):
    """Input that the HMMs cannot score, or parameters that cannot be used."""


def check_sequences(sequences: list[np.ndarray], dim: int) -> None:
    """Raise a ChmmError naming the first sequence that is too short, of the wrong width or not finite."""
    if not sequences:
        raise ChmmError("no sequences to score")
    for k, x in enumerate(sequences):
        if x.ndim != 2 or x.shape[1] != dim:
            raise ChmmError(f"sequence {k}: shape {x.shape}, expected [frames, {dim}]")
        if len(x) < MIN_FRAMES:
            raise ChmmError(f"sequence {k}: {len(x)} frame(s); the HMMs need at least {MIN_FRAMES}")
        bad = np.flatnonzero(~np.isfinite(x).all(axis=1))
        if bad.size:
            raise ChmmError(f"sequence {k}: frame {bad[0]} is not finite (NaN or inf)")


@dataclass(frozen=True)
class Sequences:
    """Sequences with the model that scores each and its context (style) index, longest first."""

    frames: np.ndarray  # [N, d] all frames, sequences concatenated in packed order
    starts: np.ndarray  # [K] first row of each sequence in `frames`
    lengths: np.ndarray  # [K] non-increasing
    model: np.ndarray  # [K] model index
    context: np.ndarray  # [K] context index (a row of θ)
    order: np.ndarray  # [K] the caller's index of each packed sequence

    @property
    def count(self) -> int:
        return len(self.lengths)

    def pad_index(self, first: int = 0, stop: int | None = None) -> np.ndarray:
        """[k, T] rows of `frames` for each (sequence, time) of packed sequences first..stop, T
        the longest of them; N (one past the last frame) marks padding."""
        starts, lengths = self.starts[first:stop], self.lengths[first:stop]
        t = np.arange(lengths[0])
        index = starts[:, None] + t[None, :]
        return np.where(t[None, :] < lengths[:, None], index, len(self.frames))

    def chunks(self, size: int) -> list[tuple[int, int]]:
        """Consecutive ranges of at most `size` packed sequences: as they are sorted by length,
        each range pads little, so the time loop runs on nearly dense arrays."""
        return [(lo, min(lo + size, self.count)) for lo in range(0, self.count, size)]

    def frame_labels(self) -> tuple[np.ndarray, np.ndarray]:
        """Model and context of every frame, [N] each."""
        return np.repeat(self.model, self.lengths), np.repeat(self.context, self.lengths)

    def unpack(self, per_sequence: np.ndarray) -> np.ndarray:
        """Per-sequence values [K, ...] in packed order → the caller's order."""
        out = np.empty_like(per_sequence)
        out[self.order] = per_sequence
        return out


def pack(sequences: list[np.ndarray], model: np.ndarray | int = 0, context: np.ndarray | int = 0) -> Sequences:
    """Check and pack sequences ([F_k, d] each); `model` and `context` per sequence (or one for all)."""
    check_sequences(sequences, sequences[0].shape[1] if sequences and sequences[0].ndim == 2 else -1)
    k = len(sequences)
    model = np.broadcast_to(np.asarray(model, dtype=np.int64), (k,))
    context = np.broadcast_to(np.asarray(context, dtype=np.int64), (k,))
    lengths = np.array([len(x) for x in sequences])
    order = np.argsort(-lengths, kind="stable")
    packed_lengths = lengths[order]
    starts = np.concatenate([[0], np.cumsum(packed_lengths)[:-1]])
    frames = np.concatenate([np.asarray(sequences[i], dtype=np.float64) for i in order])
    return Sequences(frames, starts, packed_lengths, model[order].copy(), context[order].copy(), order)
