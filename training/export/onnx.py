"""Export of shipped models into public/models/: decoder and encoder ONNX graphs (see
graphs.py for their inputs and outputs), a latent atlas per model, a parity fixture per
model for the tests (model_fixtures.py), the test split's familiarity scale with its fixture
(familiarity.py), and the manifest entries. Reads the weights-only checkpoints written by
`promote` and refuses one trained on another split than the cache's.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ..data.dataset import Cache
from ..data.windows import WindowSet
from ..jsonio import write_json
from ..models.checkpoint import CheckpointError, check_data, load_checkpoint, model_from_checkpoint
from ..models.config import RECIPE_FIELDS, style_input
from ..models.drive import encode_windows
from ..models.model import Autoencoder
from ..models.shipped import MODEL_LABELS
from ..models.styleclf import load_classifier
from .familiarity import familiarity_scale
from .graphs import DecoderGraph, EncoderGraph, StyleClassifierGraph, io_names
from .model_fixtures import write_model_fixture
from .publish import (
    current_commit,
    manifest_attribution,
    model_attribution,
    read_manifest,
    sha256_of,
    write_manifest,
)

OPSET = 17
ATLAS_STRIDE = 15  # frames between atlas windows used for scatter plots


def decoder_example(ae: Autoencoder, kind: str, batch: int, frames: int, seed: int = 0) -> tuple[torch.Tensor, ...]:
    """Random inputs in the decoder's input order: codes ~ N(0, I), one-hot styles."""
    g = torch.Generator().manual_seed(seed)
    latent = torch.randn(batch, 1, ae.decoder.input_size - ae.cond_dim, generator=g).expand(-1, frames, -1)
    if style_input(kind) == "one-hot":
        style = torch.nn.functional.one_hot(torch.randint(0, ae.num_styles, (batch,), generator=g), ae.num_styles)
        return latent.contiguous(), style.float()[:, None].expand(-1, frames, -1).contiguous()
    if style_input(kind) == "code":
        return latent.contiguous(), torch.randn(batch, 1, ae.cond_dim, generator=g).expand(-1, frames, -1).contiguous()
    return (latent.contiguous(),)


def export_onnx(
    module: nn.Module, example: tuple, inputs: list[str], outputs: list[str], path: Path, dynamic_time_outputs: bool
) -> None:
    dynamic = {name: {0: "B", 1: "T"} for name in inputs}
    dynamic.update({name: ({0: "B", 1: "T"} if dynamic_time_outputs else {0: "B"}) for name in outputs})
    buffer = io.BytesIO()
    module.eval()  # the exporter restores the wrapper's mode afterwards, recursively: a fresh wrapper is in train
    # mode and would leave the model there (BatchNorm on batch statistics for the atlas and fixture after it)
    with warnings.catch_warnings():
        # The legacy exporter maps nn.LSTM to one ONNX LSTM node with zero initial state built
        # from Shape, so batch and time stay dynamic (its batch-size warning does not apply).
        warnings.simplefilter("ignore")
        # torch's annotation names a path; the legacy exporter writes to any binary file object.
        torch.onnx.export(
            module,
            example,
            buffer,  # type: ignore[arg-type]
            input_names=inputs,
            output_names=outputs,
            dynamic_axes=dynamic,
            opset_version=OPSET,
            dynamo=False,
        )
    path.write_bytes(buffer.getvalue())


def atlas_codes(ae: Autoencoder, windows: WindowSet, ids: np.ndarray, offsets: np.ndarray, window: int) -> np.ndarray:
    """Codes [N, Z] (DASAE: [N, Zc + k], content then style code) of the given windows."""
    return np.concatenate(encode_windows(ae, windows, ids, offsets, window), axis=-1)


def write_atlas(ae: Autoencoder, config, cache: Cache, out: Path, model_id: str) -> dict:
    """Codes of train/validation clips (test clips stay out): one central window per clip and
    windows every ATLAS_STRIDE frames, float16; labels and clip ids; PCA basis and stats."""
    windows = WindowSet.from_cache(cache, ("train", "val"))
    central_ids, central_offsets = windows.central(config.window)
    central = atlas_codes(ae, windows, central_ids, central_offsets, config.window)
    strided_ids, strided_offsets = windows.starts(config.window, ATLAS_STRIDE)
    strided = atlas_codes(ae, windows, strided_ids, strided_offsets, config.window)
    content_dim = config.latent_dim
    content = strided[:, :content_dim]
    mean = content.mean(axis=0)
    _, singular, vt = np.linalg.svd(content - mean, full_matrices=False)
    variance = singular**2 / max(len(content) - 1, 1)
    cov = np.cov(content, rowvar=False)
    binary = out / f"{model_id}.atlas.bin"
    binary.write_bytes(np.concatenate([central.ravel(), strided.ravel()]).astype("<f2").tobytes())
    split_of = {c.name: c.split for c in cache.clips}
    header = {
        "format": "motion-lab-atlas",
        "version": 1,
        "model": model_id,
        "code_layout": {"content": [0, content_dim]}
        | ({"style_code": [content_dim, content_dim + config.style_code_dim]} if config.kind == "dasae" else {}),
        "code_dim": int(central.shape[1]),
        "window": config.window,
        "binary": {
            "file": binary.name,
            "sha256": sha256_of(binary),
            "dtype": "float16",
            "byte_order": "little",
            "blocks": [{"name": "central", "rows": len(central)}, {"name": "strided", "rows": len(strided)}],
        },
        "clips": [
            {
                "name": n,
                "content": cache.meta["contents"][int(c)],
                "style": cache.meta["styles"][int(s)],
                "split": split_of[n],
            }
            for n, c, s in zip(windows.clip_names, windows.content, windows.style)
        ],
        "central_offsets": central_offsets.tolist(),
        "strided_clip": strided_ids.tolist(),
        "strided_offset": strided_offsets.tolist(),
        "stats": {
            "mean": central.mean(0).tolist(),
            "std": central.std(0).tolist(),
            "min": central.min(0).tolist(),
            "max": central.max(0).tolist(),
        },
        "pca": {
            "mean": mean.tolist(),
            "components": vt[:10].tolist(),
            "variance": variance[:10].tolist(),
            "explained": (variance[:10] / variance.sum()).tolist(),
        },
        # Thesis §8.1.2: models without a prior (SAE) generate from a Gaussian fitted to training codes.
        "code_gaussian": {
            "mean": mean.tolist(),
            "cholesky": np.linalg.cholesky(cov + 1e-6 * np.eye(content_dim)).tolist(),
        },
    }
    path = out / f"{model_id}.atlas.json"
    write_json(path, header, end="")
    return {"file": path.name, "sha256": sha256_of(path)}


def require_split_hash(saved: dict, path: Path) -> None:
    if "split_hash" not in saved:
        raise CheckpointError(
            f"{path}: records no split hash; export reads the weights-only checkpoints that "
            "`python -m training promote` writes"
        )


def load_weights(path: Path, cache: Cache) -> dict:
    """A weights-only checkpoint (`promote`'s) trained on the split of `cache`."""
    saved = load_checkpoint(path)
    require_split_hash(saved, path)
    check_data(saved, path, cache)
    return saved


def export_model(weights: Path, cache: Cache, public: Path, fixtures: Path, metrics: dict | None = None) -> dict:
    saved = load_weights(weights, cache)
    config = saved["config"]
    if config.code_segments != 1:
        raise CheckpointError(
            f"{weights}: {config.code_segments} codes per window (code_segments, a screened variant); "
            f"the page decodes one code per window"
        )
    ae = model_from_checkpoint(saved).ae
    model_id = config.name
    out = public / "models"
    out.mkdir(parents=True, exist_ok=True)
    names = io_names(config.kind)
    decoder_path = out / f"{model_id}.decoder.onnx"
    encoder_path = out / f"{model_id}.encoder.onnx"
    export_onnx(
        DecoderGraph(ae),
        decoder_example(ae, config.kind, 2, 7),
        names["decoder_inputs"],
        ["pose"],
        decoder_path,
        dynamic_time_outputs=True,
    )
    encoder_example = (torch.zeros(2, 7, cache.meta["dim"]),) + (
        (torch.zeros(2, 7, ae.num_styles),) if config.kind == "casae" else ()
    )
    export_onnx(
        EncoderGraph(ae),
        encoder_example,
        names["encoder_inputs"],
        names["encoder_outputs"],
        encoder_path,
        dynamic_time_outputs=False,
    )
    write_model_fixture(ae, config.kind, model_id, fixtures)
    atlas = write_atlas(ae, config, cache, out, model_id)
    familiarity = familiarity_scale(ae, model_id, cache, config.window, fixtures)
    return {
        "id": model_id,
        # The name the page shows in the thesis's name's place (DASAE+), for a model that is
        # its kind with losses the thesis lacks
        **({"label": MODEL_LABELS[model_id]} if model_id in MODEL_LABELS else {}),
        "kind": config.kind,
        "delta": config.delta,
        "latent_dim": config.latent_dim,
        "style_code_dim": config.style_code_dim if config.kind == "dasae" else 0,
        "styles": cache.meta["styles"],
        "contents": cache.meta["contents"],
        "fps": cache.meta["fps"],
        "window": config.window,
        "pose_dim": cache.meta["dim"],
        "prior": "code_gaussian" if config.kind == "sae" else "standard_normal",
        "decoder": {
            "file": decoder_path.name,
            "sha256": sha256_of(decoder_path),
            "inputs": names["decoder_inputs"],
            "outputs": ["pose"],
        },
        "encoder": {
            "file": encoder_path.name,
            "sha256": sha256_of(encoder_path),
            "inputs": names["encoder_inputs"],
            "outputs": names["encoder_outputs"],
        },
        "atlas": atlas,
        "familiarity": familiarity,
        # How it was trained beyond the architecture: augmentation, normaliser floor, prior
        # penalty and the weights it was fine-tuned from (models/shipped.py's recipes).
        "recipe": {field: getattr(config, field) for field in RECIPE_FIELDS},
        "metrics": metrics or {},
        "training": {
            "commit": current_commit(),
            "epochs": saved["epoch"],
            "minutes": round(saved["elapsed"] / 60, 1),
            "best_val_rec_normalized": saved["best_val"],
            "config": config.to_dict(),
        },
        "attribution": model_attribution(config.unlabelled_fraction),
    }


def register_models(public: Path, entries: list[dict]) -> Path:
    manifest = read_manifest(public)
    keep = [m for m in manifest.get("models", []) if m["id"] not in {e["id"] for e in entries}]
    manifest["models"] = keep + entries
    manifest["attribution"] = manifest_attribution(manifest["models"])
    return write_manifest(public, manifest)


def refresh_familiarity(
    checkpoints: Path, cache: Cache, public: Path, fixtures: Path, report: Callable[[str], None]
) -> Path:
    """Recomputes the familiarity scale (and its fixture) of every model in the manifest from
    checkpoints/<id>/weights.pt, the weights it was exported from, leaving its other fields and
    files as they are; `report` hears each model's percentiles."""
    manifest = read_manifest(public)
    for entry in manifest["models"]:
        saved = load_weights(checkpoints / entry["id"] / "weights.pt", cache)
        config = saved["config"]
        scale = familiarity_scale(model_from_checkpoint(saved).ae, entry["id"], cache, config.window, fixtures)
        entry["familiarity"] = scale
        report(
            f"{entry['id']}: {scale['clips']['count']} {scale['clips']['split']} clips, {scale['clips']['windows']} windows; "
            f"median window {scale['median_window_cm']} cm, worst window {scale['worst_window_cm']} cm"
        )
    return write_manifest(public, manifest)


def export_classifier(weights: Path, cache: Cache, public: Path, label: str = "style") -> dict:
    """A classifier of `label` ("style" or "content") as public/models/<label>-classifier.onnx
    (pose [B, T, D] → <label>_probabilities [B, C]) and its manifest entry, which names the
    labels in output order under "styles" or "contents"."""
    classifier, saved = load_classifier(weights, cache, label)
    require_split_hash(saved, weights)
    path = public / "models" / f"{label}-classifier.onnx"
    outputs = [f"{label}_probabilities"]
    export_onnx(
        StyleClassifierGraph(classifier),
        (torch.zeros(2, 7, cache.meta["dim"]),),
        ["pose"],
        outputs,
        path,
        dynamic_time_outputs=False,
    )
    return {
        "file": path.name,
        "sha256": sha256_of(path),
        "inputs": ["pose"],
        "outputs": outputs,
        f"{label}s": cache.meta[f"{label}s"],
        "window": saved["config"]["window"],
        "val_accuracy": saved["best_val_accuracy"],
    }
