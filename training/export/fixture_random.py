"""The seeded generator the model parity fixtures draw their inputs from, implemented the same
way in TypeScript (mulberry32 is web/src/math/random.ts's `rng`), so a fixture stores seeds and
shapes instead of its inputs.

  uniform(seed)  mulberry32 in exact uint32 arithmetic: floats in [0, 1)
  normal(seed)   Box–Muller, one value per pair of uniforms: u1 = 1 − next(), u2 = next(),
                 value = √(−2 ln u1) · cos(2π u2)
  fill(...)      a tensor in C order from one generator: "normal" values, a "one_hot" style per
                 batch item (⌊next() · S⌋, the same for every frame), or a "pose", mean + std · normal
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

GENERATOR = "mulberry32+box-muller"
MASK = 0xFFFFFFFF


def _imul(a: int, b: int) -> int:
    return (a * b) & MASK  # Math.imul on the uint32 representations


def uniform(seed: int) -> Iterator[float]:
    a = seed & MASK
    while True:
        a = (a + 0x6D2B79F5) & MASK
        t = _imul(a ^ (a >> 15), a | 1)
        t ^= (t + _imul(t ^ (t >> 7), t | 61)) & MASK
        yield ((t ^ (t >> 14)) & MASK) / 4294967296


def normal(seed: int) -> Iterator[float]:
    draw = uniform(seed)
    while True:
        u1 = 1.0 - next(draw)  # in (0, 1]: the log is finite
        u2 = next(draw)
        yield math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def fill(
    kind: str, dims: list[int], seed: int, mean: list[float] | None = None, std: list[float] | None = None
) -> np.ndarray:
    """A float32 tensor of shape dims ([B, T, C]) filled from one generator seeded with `seed`."""
    count = math.prod(dims)
    if kind == "normal":
        draw = normal(seed)
        return np.array([next(draw) for _ in range(count)], dtype=np.float64).astype(np.float32).reshape(dims)
    if kind == "one_hot":
        batch, _frames, styles = dims
        draw = uniform(seed)
        out = np.zeros(dims, dtype=np.float32)
        for b in range(batch):
            out[b, :, math.floor(next(draw) * styles)] = 1.0
        return out
    if kind == "pose":
        draw = normal(seed)
        values = np.array([next(draw) for _ in range(count)], dtype=np.float64).reshape(dims)  # [B, T, D]
        return (np.asarray(mean) + np.asarray(std) * values).astype(np.float32)
    raise ValueError(f"unknown fixture input kind {kind!r}")
