"""Screens on validation data: transfer losses (issue 25, `screen-transfer`) and remedies for other
people (issue 24, `screen-people`).

Transfer losses (issue: style transfer that keeps what the person did): run folders trained at an equal budget, each measured as the evaluation measures
the test split — reconstruction in cm, the transfer protocol under every judge pair (plain and
residual), the codes' linear probes — but on validation windows, so a choice made here leaves
the test split for reporting.

    python -m training screen-transfer --runs runs/screen --ids dasae-ds-0.0005 dasae-ds-0.005

Remedies for other people: runs trained at an equal budget (more people as unlabelled motion)
and per-clip calibration at test time, each measured on the other-performers archive's
validation part and the training data's validation split (people_screen).

    python -m training screen-people --runs runs/people --ids asae-base asae-unlabelled-0.25
"""

from __future__ import annotations

import functools
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..data.dataset import Cache
from ..data.pose import offset_rotations, rotation_offsets
from ..data.quat import quat_exp, quat_log
from ..data.windows import WindowSet
from ..models.drive import reconstruct
from ..models.model import Autoencoder
from . import performers as P
from . import space as S
from . import transfer as T
from .suite import (
    TEST_STRIDE,
    WINDOW,
    Context,
    EvalError,
    Sizes,
    by_clip,
    candidate,
    codes_row,
    full_windows,
    load_data,
    style_row,
)


def transfer_screen(
    cache: Cache, checkpoints: Path, runs: Path, ids: list[str], sizes: Sizes, log: Callable[[str], None]
) -> dict:
    """Each run's validation rows: reconstruction (cm per joint, by clip), style_row's transfer
    measures and codes_row's probes, with the suite's own functions on the validation windows."""
    data = load_data(cache, sizes)
    validation = replace(data, test=data.validation)  # the suite's "test" windows are the validation ones here
    judges, missing = T.load_judges(checkpoints, cache)
    if missing:
        raise EvalError(f"judges missing: {', '.join(map(str, missing))} (python -m training train-judges)")
    out: dict = {"split": "val", "windows": len(validation.test), "judges": sorted(judges), "runs": {}}
    with tempfile.TemporaryDirectory() as work:
        ctx = Context(cache, validation, [], judges, sizes, Path(work), None)
        for run_id in ids:
            m = candidate(run_id, runs / run_id / "best.pt", cache)
            val = validation.test
            error = S.cm_per_joint(cache.spec, val.poses, reconstruct(m.ae, val.poses, val.style))
            reconstruction, transfer = by_clip(error, val), style_row(ctx, m)
            a = transfer["a"] if transfer else None
            log(
                f"{run_id}: {reconstruction['value']:.2f} cm"
                + (
                    f"; style {a['style_accuracy']['value']:.3f}, content {a['content_accuracy']['value']:.3f}"
                    if a
                    else ""
                )
            )
            row = {
                "loss_weights": list(m.config.loss_weights or ()),
                "cycle_weight": m.config.cycle_weight,
                "content_adversary_weight": m.config.content_adversary_weight,
                "transfer_content_weight": m.config.transfer_content_weight,
                "transfer_style_weight": m.config.transfer_style_weight,
                "warm_start": m.config.warm_start,
                "style_code_dim": m.config.style_code_dim,
                "minutes": m.minutes,
                "epochs": m.epochs,
                "reconstruction_cm": reconstruction,
                "transfer": transfer,
                "codes": codes_row(ctx, m),
            }
            out["runs"][run_id] = row
    return out


# Per-clip calibration (issue 24), screened in two forms. "mean-s": each joint's mean rotation
# over the clip, slerped from identity by s (data/pose.rotation_offsets) — it removes a rig's
# offsets and also the clip's average posture. "outside-k": only the part of that mean no
# training clip's mean explains, its residual off the top k principal components of the training
# clips' mean rotations (rotation vectors) — a training clip keeps its posture, another
# performer's constant offsets along directions the training data never takes are removed.
MEAN_STRENGTHS = (0.5, 1.0)
OUTSIDE_COMPONENTS = (10, 20)


def clip_mean_rotations(poses: np.ndarray) -> np.ndarray:
    """[63] the clip's per-joint mean rotation (rotation_offsets at full strength) as rotation vectors."""
    return quat_log(rotation_offsets(poses)).reshape(-1)  # [21, 3] -> [63]


def outside_span(train_means: np.ndarray, k: int) -> Callable[[np.ndarray], np.ndarray]:
    """The offsets function of "outside-k": train_means [C, 63] (clip_mean_rotations of the
    training clips) give the mean and the top k components; a clip's offsets [21, 4] are the
    exp-map of its mean's residual off them."""
    centre = train_means.mean(0)
    _, _, vt = np.linalg.svd(train_means - centre, full_matrices=False)
    basis = vt[:k]  # [k, 63]

    def offsets(poses: np.ndarray) -> np.ndarray:
        d = clip_mean_rotations(poses) - centre
        return quat_exp((d - basis.T @ (basis @ d)).reshape(-1, 3))  # [63] -> [21, 3] -> [21, 4]

    return offsets


def calibrations(cache: Cache) -> dict[str, Callable[[np.ndarray], np.ndarray]]:
    """Each screened calibration's clip poses [F, D] → offsets [21, 4]."""
    train_means = np.stack([clip_mean_rotations(cache.clip_poses(c)) for c in cache.split("train")])  # [C, 63]
    out: dict[str, Callable[[np.ndarray], np.ndarray]] = {
        f"mean-{s}": functools.partial(rotation_offsets, strength=s) for s in MEAN_STRENGTHS
    }
    return out | {f"outside-{k}": outside_span(train_means, k) for k in OUTSIDE_COMPONENTS}


def calibrated_reconstruction(
    ae: Autoencoder, windows: np.ndarray, offsets: np.ndarray, styles: np.ndarray | None = None
) -> np.ndarray:
    """Windows [N, W, D] reconstructed with per-clip calibration: each window's clip offsets
    [N, 21, 4] removed before encoding and restored after decoding (issue 24's remedy). styles
    [N]: what a conditional model is given (None: DEFAULT_STYLE, as for an unlabelled clip)."""
    if styles is None:
        styles = np.full(len(windows), P.DEFAULT_STYLE, dtype=np.int64)
    calibrated = offset_rotations(windows, offsets[:, None], inverse=True)  # offsets over the frames
    return offset_rotations(reconstruct(ae, calibrated, styles), offsets[:, None])


def people_screen(
    cache: Cache, archive: Path, models: dict[str, Path], log: Callable[[str], None], limit: int | None = None
) -> dict:
    """Remedies for other people (issue 24) on the validation part of the other-performers
    archive and the training data's validation split: each model's reconstruction in cm per
    joint (body in place, intervals by clip) overall, per folder and on the walks, as it is and
    with each per-clip calibration of `calibrations`. `models`: id → checkpoint (a screened
    run's best.pt, a shipped model's weights.pt); `limit`: that many archive clips (quick runs)."""
    fps, spec = float(cache.meta["fps"]), cache.spec
    clips, left_out = P.performer_clips(archive, spec, "validation", fps, WINDOW, limit)
    windows, index = P.clip_windows(clips, WINDOW, P.PERFORMER_STRIDE)
    mean_pose = np.asarray(cache.meta["mean_pose"])
    floor = P.mean_pose_floor_cm(spec, mean_pose, windows)
    val = full_windows(WindowSet.from_cache(cache, "val"), TEST_STRIDE, limit and 20 * limit)
    kinds = calibrations(cache)
    offsets = {name: np.stack([f(c.poses) for c in clips])[index] for name, f in kinds.items()}
    val_offsets = {
        name: np.stack([f(cache.clip_poses(c)) for c in cache.split("val")])[val.clip] for name, f in kinds.items()
    }
    out: dict = {
        "split": "validation",
        "measure": "reconstruction error, cm per joint, body in place",
        "clips": len(clips),
        "windows": len(windows),
        "left_out": [lo.to_dict() for lo in left_out],
        "calibrations": list(kinds),
        "models": {},
    }
    for model_id, path in models.items():
        m = candidate(model_id, path, cache)
        plain = P.reconstruction_cm(m.ae, spec, windows)
        row: dict = {
            "source": str(path),
            "recipe": {k: getattr(m.config, k) for k in ("kind", "unlabelled_fraction", "time_budget_minutes")},
            "minutes": m.minutes,
            "epochs": m.epochs,
            "training_val_cm": by_clip(S.cm_per_joint(spec, val.poses, reconstruct(m.ae, val.poses, val.style)), val),
            "performers": P.group_rows(clips, index, plain, floor),
            "calibrated": {},
        }
        for name in kinds:
            error = P.errors_cm(spec, windows, calibrated_reconstruction(m.ae, windows, offsets[name]))
            val_error = S.cm_per_joint(
                spec, val.poses, calibrated_reconstruction(m.ae, val.poses, val_offsets[name], val.style)
            )
            row["calibrated"][name] = {
                "performers": P.group_rows(clips, index, error, floor),
                "training_val_cm": by_clip(val_error, val),
            }
        log(
            f"{model_id}: val / performers {row['training_val_cm']['value']:.2f} / "
            f"{row['performers']['overall']['error_cm']['value']:.2f} cm; calibrated "
            + ", ".join(
                f"{n} {c['training_val_cm']['value']:.2f} / {c['performers']['overall']['error_cm']['value']:.2f}"
                for n, c in row["calibrated"].items()
            )
        )
        out["models"][model_id] = row
    return out
