"""Model parity fixtures, tests/fixtures/models/<id>.json: what PyTorch computes for inputs the
fixture names by seed and shape (drawn with fixture_random, the same generator in both
languages). pytest runs onnxruntime on the shipped ONNX graphs against them (PyTorch vs ORT);
the TypeScript tests rebuild the inputs and run onnxruntime-web (ORT vs the browser's).

Layout: {"model", "generator", "decoder": [case, case], "encoder": case}; a case holds its seed,
batch, frames and inputs ({name: {"dims", "kind"}} in the manifest's input order; input k is
drawn with seed + k). A decoder's output [B, T, D] is summarised: every value of the frames
t % SAMPLE_EVERY == 0 of the batch items b % SAMPLE_BATCH_EVERY == 0 (b, t, d order) and the
sum and absolute sum over d of every frame (b-major). The encoder case also holds the pose
normalisation that "pose" inputs are drawn with (mean + std · normal) and its outputs in full.
Floats are written with 7 significant digits.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ..jsonio import write_json
from ..models.model import Autoencoder
from .fixture_random import GENERATOR, fill, normal, uniform
from .graphs import EncoderGraph, io_names

DECODER_CASES = ((11, 2, 30), (12, 25, 120))  # (seed, batch, frames)
ENCODER_CASE = (13, 4, 51)  # one training window (51 frames, thesis §8.1.1)
SAMPLE_EVERY = 10
SAMPLE_BATCH_EVERY = 5
GOLDEN_VALUES = 8


def _round(values: np.ndarray) -> list[float]:
    return [float(f"{x:.7g}") for x in np.asarray(values, dtype=np.float64).ravel()]


def input_kinds(ae: Autoencoder, kind: str, part: str, batch: int, frames: int) -> dict[str, dict]:
    """{name: {"dims", "kind"}} of the decoder's or encoder's inputs, in the manifest's order."""
    width = {
        "latent": ae.decoder.input_size - ae.cond_dim,
        "style": ae.num_styles,
        "style_code": ae.cond_dim,
        "pose": int(ae.norm.mean.numel()),
    }
    width["content"] = width["latent"]
    draw = {"latent": "normal", "content": "normal", "style_code": "normal", "style": "one_hot", "pose": "pose"}
    names = io_names(kind)["decoder_inputs" if part == "decoder" else "encoder_inputs"]
    return {name: {"dims": [batch, frames, width[name]], "kind": draw[name]} for name in names}


def draw_inputs(
    inputs: dict[str, dict], seed: int, mean: list[float] | None = None, std: list[float] | None = None
) -> dict[str, np.ndarray]:
    """The tensors a fixture's inputs describe (input k from seed + k)."""
    return {
        name: fill(spec["kind"], spec["dims"], seed + k, mean, std) for k, (name, spec) in enumerate(inputs.items())
    }


def summarise(name: str, out: np.ndarray) -> dict:
    """A decoder output [B, T, D] as the fixture stores it."""
    frames = out.astype(np.float64)
    return {
        "name": name,
        "dims": list(out.shape),
        "sample_every": SAMPLE_EVERY,
        "sampled": _round(frames[::SAMPLE_BATCH_EVERY, ::SAMPLE_EVERY]),  # [B/5, T/10, D], b, t, d order
        "frame_sums": _round(frames.sum(axis=-1)),
        "frame_abs_sums": _round(np.abs(frames).sum(axis=-1)),
    }


@torch.no_grad()
def model_fixture(ae: Autoencoder, kind: str, model_id: str) -> dict:
    """The parity fixture of one model; `ae` in eval mode."""
    decoder = []
    for seed, batch, frames in DECODER_CASES:
        inputs = input_kinds(ae, kind, "decoder", batch, frames)
        tensors = [torch.from_numpy(t) for t in draw_inputs(inputs, seed).values()]
        pose = ae.decode(*tensors).numpy()  # [B, T, D]
        decoder.append(
            {"seed": seed, "batch": batch, "frames": frames, "inputs": inputs, "output": summarise("pose", pose)}
        )
    seed, batch, frames = ENCODER_CASE
    inputs = input_kinds(ae, kind, "encoder", batch, frames)
    mean, std = _round(ae.norm.mean.numpy()), _round(ae.norm.std.numpy())
    tensors = [torch.from_numpy(t) for t in draw_inputs(inputs, seed, mean, std).values()]
    codes = EncoderGraph(ae)(*tensors)
    codes = codes if isinstance(codes, tuple) else (codes,)
    outputs = {
        name: {"dims": list(code.shape), "data": _round(code.numpy())}
        for name, code in zip(io_names(kind)["encoder_outputs"], codes)
    }
    return {
        "model": model_id,
        "generator": GENERATOR,
        "decoder": decoder,
        "encoder": {
            "seed": seed,
            "batch": batch,
            "frames": frames,
            "inputs": inputs,
            "mean": mean,
            "std": std,
            "outputs": outputs,
        },
    }


def write_model_fixture(ae: Autoencoder, kind: str, model_id: str, fixtures: Path) -> Path:
    path = fixtures / f"{model_id}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, model_fixture(ae, kind, model_id), separators=(",", ":"))
    return path


def write_random_golden(path: Path, seed: int = 1) -> Path:
    """The generator's first values, pinned by the tests of both languages."""
    u, n = uniform(seed), normal(seed)
    write_json(
        path,
        {
            "uniform": {"seed": seed, "values": [next(u) for _ in range(GOLDEN_VALUES)]},
            "normal": {"seed": seed, "values": [next(n) for _ in range(GOLDEN_VALUES)]},
        },
        indent=1,
    )
    return path
