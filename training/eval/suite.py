"""The chapter-8 evaluation suite on the test split, written by `python -m training eval`.

It loads trained models (it trains nothing): the shipped ones from their weights-only
checkpoints (`checkpoints/<id>/weights.pt`), the baselines and other variants from their
runs (`runs/<id>/best.pt`), the content classifier (`runs/content-classifier`) and the
leave-family-out fold runs (`runs/folds/<fold>/<id>`) when they have been trained. Each
stage's shared numbers and each model's row are written to `<work>/<stage>/` as soon as
they are computed, so a killed run resumes where it stopped and a new model costs only its
own rows. Run folders are not committed, so rows of a baseline trained in another session
are carried over from the previous report, marked with the commit that measured them.

Windows: 51 frames (the training window), test windows every 10 frames; clips shorter than
a window are left out of every measure (the report says how many). Distances are on pose
vectors z-scored with the training split's statistics, flattened per window.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TypeVar

import numpy as np
import torch
from tqdm import tqdm

from ..data.dataset import FOLDS, Cache, Clip, load_cache
from ..data.pose import joint_rotations
from ..data.quat import quat_angle, quat_inv, quat_mul
from ..data.windows import WindowSet
from ..errors import MotionLabError
from ..export.publish import sha256_of
from ..jsonio import json_text
from ..models import styleclf
from ..models.checkpoint import check_data, load_checkpoint, load_trained
from ..models.config import RECIPE_FIELDS, TrainConfig, style_input
from ..models.drive import batched, condition, decode, encode, reconstruct, sample_prior
from ..models.loop import run_finished
from ..models.model import Autoencoder, run_stack
from ..models.predictor import FramePredictor
from ..models.prior_fit import code_gaussian_kl, mmd_test
from ..models.shipped import EXPORTED_MODEL_IDS, FOLD_MODEL_IDS, STYLE_CLASSIFIER_ID, TRAINED_BY_TRAIN_BASELINES
from . import metrics as M
from . import perturb as P
from .sanity import world_positions

WINDOW = 51
TEST_STRIDE = 10
PREFIX = 15  # 0.5 s at 30 fps (table 8.3)
HORIZONS = (2, 7, 9, 15, 23, 30)  # frames after the prefix: 67, 233, 300, 500, 767, 1000 ms
FOOT_NAMES = ("Foot_L", "Foot_R")


@dataclass(frozen=True)
class Sizes:
    """How much of everything: the issue's full sizes, or a tiny run that checks the pipeline."""

    generated: int = 10_000  # windows decoded per model (tables 8.1, 8.2)
    parzen_test: int = 5_000
    parzen_validation: int = 1_000  # to choose the bandwidth
    parzen_seeds: int = 5
    prior_codes: int = 2_000  # MMD: encoded test codes vs prior samples
    permutations: int = 1_000
    restyle_windows: int = 1_000  # test windows restyled to each of the other styles
    train_stride: int = 20  # training windows for the memorisation check and the codes SAE/DASAE sample from
    max_test: int | None = None  # caps on the windows of each split (quick runs)
    max_train: int | None = None
    skating_windows: int = 300

    @classmethod
    def quick(cls) -> Sizes:
        return cls(
            generated=120,
            parzen_test=60,
            parzen_validation=40,
            parzen_seeds=2,
            prior_codes=60,
            permutations=50,
            restyle_windows=20,
            train_stride=200,
            max_test=80,
            max_train=300,
            skating_windows=20,
        )


class EvalError(MotionLabError):
    pass


# --------------------------------------------------------------------------- models


@dataclass
class Candidate:
    """A model the suite evaluates, wherever its checkpoint lives."""

    id: str
    config: TrainConfig
    module: torch.nn.Module  # Autoencoder or FramePredictor, eval mode
    source: str  # the checkpoint's path, as given
    epochs: int
    minutes: float
    steps: int | None
    digest: str  # sha256 of the checkpoint file: saved stages and samples belong to these bytes

    @property
    def generative(self) -> bool:
        return isinstance(self.module, Autoencoder)

    @property
    def ae(self) -> Autoencoder:
        """The module of a generative candidate."""
        if not isinstance(self.module, Autoencoder):
            raise EvalError(f"{self.id} ({self.config.kind}, {self.source}): not an autoencoder")
        return self.module

    @property
    def predictor(self) -> FramePredictor:
        """The module of a frame-predictor candidate."""
        if not isinstance(self.module, FramePredictor):
            raise EvalError(f"{self.id} ({self.config.kind}, {self.source}): not a frame predictor")
        return self.module


def candidate(model_id: str, path: Path, cache: Cache) -> Candidate:
    saved = load_checkpoint(path)
    check_data(saved, path, cache)
    config, module = load_trained(path, cache)
    return Candidate(
        model_id,
        config,
        module,
        str(path),
        int(saved.get("epoch", 0)),
        float(saved.get("elapsed", 0.0)) / 60,
        saved.get("step"),
        sha256_of(path),
    )


def find_models(cache: Cache, checkpoints: Path, runs: Path) -> tuple[list[Candidate], list[str]]:
    """The shipped models (must all be present) and whichever baselines have finished
    training; returns them and the ids of baselines not trained (or still training)."""
    found, missing = [], []
    for model_id in EXPORTED_MODEL_IDS:
        path = checkpoints / model_id / "weights.pt"
        if not path.exists():
            raise EvalError(
                f"{path}: the shipped model {model_id} has no weights-only checkpoint (python -m training promote)"
            )
        found.append(candidate(model_id, path, cache))
    for config in TRAINED_BY_TRAIN_BASELINES:
        if run_finished(runs / config.name):
            found.append(candidate(config.name, runs / config.name / "best.pt", cache))
        else:
            missing.append(config.name)
    return found, missing


def load_style_classifier(cache: Cache, checkpoints: Path):
    """The shipped style classifier (trained on the training split only), checked against the cache."""
    return styleclf.load_classifier(checkpoints / STYLE_CLASSIFIER_ID / "weights.pt", cache)[0]


# --------------------------------------------------------------------------- data


@dataclass
class Data:
    """The suite's windows, as pose vectors [N, 51, D] (pose units) with labels."""

    test: np.ndarray
    test_style: np.ndarray
    test_content: np.ndarray
    validation: np.ndarray
    train: np.ndarray
    train_style: np.ndarray
    mean: np.ndarray  # [D] training-split statistics
    std: np.ndarray
    left_out: dict  # split -> clips shorter than a window

    def z(self, poses: np.ndarray) -> np.ndarray:
        return (poses - self.mean) / self.std


def full_windows(
    windows: WindowSet, stride: int, limit: int | None = None, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Every `WINDOW`-frame window of the clips at least that long, every `stride` frames;
    (poses [N, W, D], style [N], content [N], clips left out)."""
    ids, offsets = windows.starts(WINDOW, stride)
    long_enough = windows.clip_frames[ids] >= WINDOW
    ids, offsets = ids[long_enough], offsets[long_enough]
    if limit is not None and len(ids) > limit:
        keep = np.sort(np.random.default_rng(seed).choice(len(ids), limit, replace=False))
        ids, offsets = ids[keep], offsets[keep]
    pose, _, style, content = windows.gather(ids, offsets, WINDOW)
    return pose.double().numpy(), style.numpy(), content.numpy(), int((windows.clip_frames < WINDOW).sum())


def load_data(cache: Cache, sizes: Sizes) -> Data:
    test, test_style, test_content, short_test = full_windows(
        WindowSet.from_cache(cache, "test"), TEST_STRIDE, sizes.max_test
    )
    validation, _, _, short_val = full_windows(WindowSet.from_cache(cache, "val"), TEST_STRIDE, sizes.parzen_validation)
    train, train_style, _, short_train = full_windows(
        WindowSet.from_cache(cache, "train"), sizes.train_stride, sizes.max_train
    )
    return Data(
        test,
        test_style,
        test_content,
        validation,
        train,
        train_style,
        np.asarray(cache.meta["mean_pose"]),
        np.asarray(cache.meta["std_pose"]),
        {"test": short_test, "val": short_val, "train": short_train},
    )


# --------------------------------------------------------------------------- model calls


def classifier_features(classifier, poses: np.ndarray) -> np.ndarray:
    """The style classifier's penultimate features: its LSTM states averaged over time [N, H]."""

    def features(x: torch.Tensor) -> torch.Tensor:
        return run_stack(classifier.layers, classifier.norm.normalize(x)).mean(dim=1)

    classifier.eval()
    return batched(features, torch.from_numpy(poses).float()).double().numpy()


def classify(classifier, poses: np.ndarray) -> np.ndarray:
    return styleclf.classify(classifier, torch.from_numpy(poses).float()).numpy()


# --------------------------------------------------------------------------- stages
#
# A stage is split in two: `shared`, the numbers of the data alone (the mean-pose floor, real
# windows, zero-velocity), and `row`, one model's numbers. Each is saved on its own, keyed by
# what it depends on, so adding a model computes only its rows.


@dataclass
class Context:
    cache: Cache
    data: Data
    models: list[Candidate]
    classifier: torch.nn.Module
    content_classifier: torch.nn.Module | None
    sizes: Sizes
    work: Path
    samples: dict[str, np.ndarray] = field(default_factory=dict)  # model id -> generated windows
    train_codes: dict[str, list[np.ndarray]] = field(default_factory=dict)
    memo: dict[str, object] = field(default_factory=dict)  # what a stage's shared part and its rows both use

    def once(self, name: str, compute: Callable[[], object]):
        if name not in self.memo:
            self.memo[name] = compute()
        return self.memo[name]

    def codes_of(self, m: Candidate) -> list[np.ndarray]:
        if m.id not in self.train_codes:
            self.train_codes[m.id] = encode(m.ae, self.data.train, self.data.train_style)
        return self.train_codes[m.id]

    def generated(self, m: Candidate, seed: int = 0) -> np.ndarray:
        """`sizes.generated` windows from the model's prior; seed 0 cached on disk for every stage."""
        key = f"{m.id}-{seed}"
        if key not in self.samples:
            path = self.work / f"samples-{key}-{m.digest[:12]}-{self.sizes.generated}.npy"
            if path.exists():
                self.samples[key] = np.load(path)
            else:
                drawn = sample_prior(m.ae, self.codes_of(m), self.sizes.generated, np.random.default_rng(seed))
                self.samples[key] = decode(m.ae, *drawn, WINDOW)
                if seed == 0:
                    np.save(path, self.samples[key])
        return self.samples[key]


@dataclass(frozen=True)
class Stage:
    shared: Callable[[Context], dict]
    row: Callable[[Context, Candidate], dict | None]  # None: the stage does not apply to this model
    classifiers: tuple[str, ...] = ()  # the classifiers ("style", "content") its numbers depend on


def rotation_error(ctx_spec, truth_poses: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Per-window reconstruction error (radians per joint, exact geodesic angle) against
    `truth_poses` [N, W, D]: poses [N, W, D] -> [N]."""
    truth = joint_rotations(ctx_spec, truth_poses)  # [N, W, 21, 4]

    def error(poses: np.ndarray, spec=ctx_spec) -> np.ndarray:
        return quat_angle(quat_mul(quat_inv(truth), joint_rotations(spec, poses))).mean(axis=(1, 2))

    return error


def _reconstruction_floor(ctx: Context) -> tuple[Callable, np.ndarray]:
    def compute():
        error = rotation_error(ctx.cache.spec, ctx.data.test)
        return error, error(np.broadcast_to(ctx.data.mean, ctx.data.test.shape))

    return ctx.once("reconstruction", compute)


def reconstruction_shared(ctx: Context) -> dict:
    """Test-split reconstruction: the training-mean pose (the floor) with a bootstrap interval."""
    return {"mean_pose": M.bootstrap_mean(_reconstruction_floor(ctx)[1]).to_dict()}


def reconstruction_row(ctx: Context, m: Candidate) -> dict | None:
    if not m.generative:
        return None
    error, floor = _reconstruction_floor(ctx)
    err = error(reconstruct(m.ae, ctx.data.test, ctx.data.test_style))
    return {
        "rad_per_joint": M.bootstrap_mean(err).to_dict(),
        "ratio_to_mean_pose": M.bootstrap_mean(err / floor.mean()).to_dict(),
    }


def perturbed_windows(
    cache: Cache, clips: list[Clip], perturbation: str, limit: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """Test-stride windows (poses [N, W, D], style [N]) of the clips under a perturbation of the
    generalisation benchmark (perturb.py)."""
    spec, fps = cache.spec, float(cache.meta["fps"])
    changed = [
        P.perturb_clip(spec, perturbation, cache.clip_poses(c).astype(np.float64), np.array(c.root0), fps)
        for c in clips
    ]
    frames = np.array([len(p) for p in changed])
    contents, styles = cache.meta["contents"], cache.meta["styles"]
    windows = WindowSet(
        torch.from_numpy(np.concatenate(changed).astype(np.float32)),
        np.concatenate([[0], np.cumsum(frames)[:-1]]),
        frames,
        np.array([contents.index(c.content) for c in clips]),
        np.array([styles.index(c.style) for c in clips]),
        [c.name for c in clips],
    )
    poses, style, _, _ = full_windows(windows, TEST_STRIDE, limit)
    return poses, style


def perturbation_sets(cache: Cache, clips: list[Clip], limit: int | None) -> dict:
    """The windows the benchmark measures, computed once for every model: the clips' own
    ("unperturbed") and each perturbation's (poses [N, W, D], style [N]). With a window cap
    (quick runs) only a spread of about cap / 4 clips is perturbed, not every clip."""
    if limit is not None:
        clips = clips[:: max(1, len(clips) // max(limit // 4, 1))]
    poses, style, _, _ = full_windows(WindowSet.from_clips(cache, clips), TEST_STRIDE, limit)
    return {"unperturbed": (poses, style)} | {
        name: perturbed_windows(cache, clips, name, limit) for name in P.PERTURBATIONS
    }


def perturbation_errors(m: Candidate, cache: Cache, sets: dict) -> dict:
    """m's reconstruction error on `sets` (perturbation_sets) under each perturbation, as a
    ratio to the same clips' unperturbed error and to the perturbed clips' training-mean floor
    (the unperturbed error is taken as exact in the first ratio's interval)."""
    poses, style = sets["unperturbed"]
    unperturbed = rotation_error(cache.spec, poses)(reconstruct(m.ae, poses, style)).mean()
    mean_pose = np.asarray(cache.meta["mean_pose"])
    out: dict[str, float | dict] = {"unperturbed_rad_per_joint": float(unperturbed)}
    for name in P.PERTURBATIONS:
        changed, changed_style = sets[name]
        error = rotation_error(cache.spec, changed)
        err = error(reconstruct(m.ae, changed, changed_style))
        floor = error(np.broadcast_to(mean_pose, changed.shape))
        out[name] = {
            "windows": len(changed),
            "rad_per_joint": M.bootstrap_mean(err).to_dict(),
            "mean_pose": M.bootstrap_mean(floor).to_dict(),
            "ratio_to_unperturbed": M.bootstrap_mean(err / unperturbed).to_dict(),
            "ratio_to_mean_pose": M.bootstrap_mean(err / floor.mean()).to_dict(),
        }
    return out


def perturbation_shared(ctx: Context) -> dict:
    return {"settings": P.settings(), "perturbations": list(P.PERTURBATIONS)}


def perturbation_row(ctx: Context, m: Candidate) -> dict | None:
    """The generalisation benchmark: the test split's clips perturbed as other performers'
    clips differ (perturb.py)."""
    if not m.generative:
        return None
    sets = ctx.once("perturbation", lambda: perturbation_sets(ctx.cache, ctx.cache.split("test"), ctx.sizes.max_test))
    return perturbation_errors(m, ctx.cache, sets)


def _parzen_sets(ctx: Context) -> tuple[np.ndarray, np.ndarray]:
    def compute():
        rng = np.random.default_rng(0)
        test = M.flatten_windows(ctx.data.z(ctx.data.test))
        test = test[rng.choice(len(test), min(ctx.sizes.parzen_test, len(test)), replace=False)]
        return test, M.flatten_windows(ctx.data.z(ctx.data.validation))

    return ctx.once("parzen", compute)


def parzen_shared(ctx: Context) -> dict:
    test, validation = _parzen_sets(ctx)
    return {"test_windows": len(test), "validation_windows": len(validation)}


def parzen_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.1: log-likelihood (nats per window) of test windows under a Gaussian Parzen
    window on the model's generated windows, z-scored and flattened; the bandwidth is the
    one that gives validation windows the highest likelihood; spread over seeds (a fresh set
    of generated windows per seed). Parzen estimates in 3,400 dimensions rank models but are
    not calibrated likelihoods (Theis et al. 2016)."""
    if not m.generative:
        return None
    test, validation = _parzen_sets(ctx)
    grid = np.geomspace(0.1, 3.0, 12)
    per_seed, sigmas = [], []
    for seed in range(ctx.sizes.parzen_seeds):
        centres = M.flatten_windows(ctx.data.z(ctx.generated(m, seed)))
        sigma, _ = M.choose_parzen_sigma(centres, validation, grid)
        per_seed.append(float(M.parzen_log_likelihood(centres, test, sigma).mean()))
        sigmas.append(sigma)
    return {"log_likelihood": M.seed_interval(np.array(per_seed)).to_dict(), "per_seed": per_seed, "sigma": sigmas}


def _four_distances(generated: np.ndarray, test: np.ndarray) -> dict:
    g_delta, t_delta = M.first_differences(generated), M.first_differences(test)
    return {
        "g2t": M.bootstrap_mean(M.generated_to_true(generated, test)).to_dict(),
        "t2g": M.bootstrap_mean(M.true_to_generated(generated, test)).to_dict(),
        "g2t_delta": M.bootstrap_mean(M.generated_to_true(g_delta, t_delta)).to_dict(),
        "t2g_delta": M.bootstrap_mean(M.true_to_generated(g_delta, t_delta)).to_dict(),
    }


def _test_to_train(ctx: Context) -> np.ndarray:
    return ctx.once("test_to_train", lambda: M.per_frame_nearest(ctx.data.z(ctx.data.test), ctx.data.z(ctx.data.train)))


def distances_shared(ctx: Context) -> dict:
    """Table 8.2's reference row: validation windows against the test windows (what a model
    that generates real motion reaches), and a test window's distance to its nearest
    training window (the memorisation check's yardstick)."""
    return {
        "validation_vs_test": _four_distances(ctx.data.z(ctx.data.validation), ctx.data.z(ctx.data.test)),
        "test_to_train": M.bootstrap_mean(_test_to_train(ctx)).to_dict(),
    }


def distances_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.2: G2T, T2G and their Δ versions (per-frame squared distances on z-scored
    windows) between the model's generated windows and the test windows, and the
    memorisation check: a generated window's distance to its nearest training window
    against a test window's."""
    if not m.generative:
        return None
    generated = ctx.data.z(ctx.generated(m))
    to_train = M.per_frame_nearest(generated, ctx.data.z(ctx.data.train))
    return _four_distances(generated, ctx.data.z(ctx.data.test)) | {
        "generated_to_train": M.bootstrap_mean(to_train).to_dict(),
        "memorisation_ratio": float(to_train.mean() / _test_to_train(ctx).mean()),
    }


def prior_fit_shared(ctx: Context) -> dict:
    return {"codes": min(ctx.sizes.prior_codes, len(ctx.data.test)), "permutations": ctx.sizes.permutations}


def prior_fit_row(ctx: Context, m: Candidate) -> dict | None:
    """Does the code distribution match what the app samples from? The Gaussian KL of encoded
    test codes to the sampling distribution (SAE: the Gaussian fitted to its training codes),
    and an MMD two-sample test between encoded test codes and prior samples (Gaussian
    kernel, median-heuristic bandwidth)."""
    if not m.generative:
        return None
    rng = np.random.default_rng(1)
    pick = rng.choice(len(ctx.data.test), min(ctx.sizes.prior_codes, len(ctx.data.test)), replace=False)
    codes = encode(m.ae, ctx.data.test[pick], ctx.data.test_style[pick])[0]
    prior, _ = sample_prior(m.ae, ctx.codes_of(m), len(codes), np.random.default_rng(2))
    if m.config.kind == "sae":
        train = ctx.codes_of(m)[0]
        kl = code_gaussian_kl(codes, train.mean(0), np.cov(train, rowvar=False))
    else:
        kl = code_gaussian_kl(codes)
    eigen = np.linalg.eigvalsh(np.cov(codes, rowvar=False))
    return {
        "gaussian_kl_nats": kl,
        "mmd": mmd_test(codes, prior, permutations=ctx.sizes.permutations).to_dict(),
        "codes": len(codes),
        "covariance_eigenvalues": [float(eigen.min()), float(eigen.max())],
        "prior": "code_gaussian" if m.config.kind == "sae" else "standard_normal",
    }


def _forecast_data(ctx: Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(prefixes [N, 15, D] in pose units, z-scored truth [N, 30, D], zero-velocity errors [N, H])."""

    def compute():
        windows = ctx.data.test[:, : PREFIX + HORIZONS[-1]]
        prefix, truth = windows[:, :PREFIX], ctx.data.z(windows[:, PREFIX:])
        zero = M.forecast_errors(ctx.data.z(np.repeat(prefix[:, -1:], HORIZONS[-1], axis=1)), truth, HORIZONS)
        return prefix, truth, zero

    return ctx.once("forecast", compute)


def _forecast_entry(errors: np.ndarray, zero: np.ndarray) -> dict:
    """errors, zero [N, H] -> the MSE per horizon and its difference from zero-velocity."""
    return {
        "mse": [M.bootstrap_mean(errors[:, k]).to_dict() for k in range(len(HORIZONS))],
        "minus_zero_velocity": [
            M.difference_interval(errors[:, k], zero[:, k]).to_dict() for k in range(len(HORIZONS))
        ],
    }


def forecast_shared(ctx: Context) -> dict:
    """Table 8.3: after a 15-frame (0.5 s) prefix, the mean squared error per frame (z-scored
    pose vectors) at frames 2 … 30 after it; zero-velocity holds the last prefix frame."""
    prefix, _, zero = _forecast_data(ctx)
    return {
        "horizons_frames": list(HORIZONS),
        "horizons_ms": [round(1000 * h / ctx.cache.meta["fps"]) for h in HORIZONS],
        "windows": len(prefix),
        "models": {"zero-velocity": _forecast_entry(zero, zero)},
    }


def forecast_row(ctx: Context, m: Candidate) -> dict | None:
    """ASAE (encode the prefix, decode prefix + 30 frames from its code, §8.2.3) and the frame
    predictors (ERD, LSTM3LR)."""
    prefix, truth, zero = _forecast_data(ctx)
    if m.config.kind == "asae":
        codes = encode(m.ae, prefix, ctx.data.test_style)
        forecast = decode(m.ae, codes[0], None, PREFIX + HORIZONS[-1])[:, PREFIX:]
    elif not m.generative:
        predicted = batched(lambda x: m.predictor.forecast(x, HORIZONS[-1]), torch.from_numpy(prefix).float())
        forecast = predicted.double().numpy()
    else:
        return None
    return _forecast_entry(M.forecast_errors(ctx.data.z(forecast), truth, HORIZONS), zero)


def restyled(ctx: Context, m: Candidate, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Test windows restyled to each of the other styles: (windows [N·(S−1), W, D], target
    style, source content). CASAE/ASFSAE decode their code with the target label; DASAE with
    the style code of a random training window of the target style."""
    pick = rng.choice(len(ctx.data.test), min(ctx.sizes.restyle_windows, len(ctx.data.test)), replace=False)
    poses, styles, contents = ctx.data.test[pick], ctx.data.test_style[pick], ctx.data.test_content[pick]
    codes = encode(m.ae, poses, styles)
    num_styles = m.ae.num_styles
    targets = np.array([[t for t in range(num_styles) if t != s] for s in styles])  # [N, S-1]
    content = np.repeat(codes[0], num_styles - 1, axis=0)  # [N, Z] -> [N·(S−1), Z]
    target = targets.reshape(-1)  # [N, S-1] -> [N·(S−1)]
    style_codes = None
    if style_input(m.config.kind) == "code":
        train_style_codes = ctx.codes_of(m)[1]
        style_codes = np.stack(
            [train_style_codes[rng.choice(np.flatnonzero(ctx.data.train_style == t))] for t in target]
        )
    cond = condition(m.ae, target, style_codes)
    return decode(m.ae, content, cond, WINDOW), target, np.repeat(contents, num_styles - 1)


def _real_features(ctx: Context) -> np.ndarray:
    return ctx.once("real_features", lambda: classifier_features(ctx.classifier, ctx.data.test))


def style_shared(ctx: Context) -> dict:
    """Table 8.4's reference: the style (and content) classifier's accuracy on real test windows."""
    real = classify(ctx.classifier, ctx.data.test) == ctx.data.test_style
    out = {"real": M.bootstrap_mean(real.astype(float)).to_dict(), "chance": 1.0 / len(ctx.cache.meta["styles"])}
    if ctx.content_classifier is not None:
        real_content = classify(ctx.content_classifier, ctx.data.test) == ctx.data.test_content
        out |= {
            "real_content": M.bootstrap_mean(real_content.astype(float)).to_dict(),
            "content_chance": 1.0 / len(ctx.cache.meta["contents"]),
        }
    return out


def style_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.4: the style classifier's accuracy on test windows restyled by a conditional
    model (every window to each of the other styles), the Fréchet distance of its features
    to real test windows', and (beyond the thesis) whether the content classifier still
    recognises the source window's content."""
    if style_input(m.config.kind) == "none":
        return None
    windows, target, content = restyled(ctx, m, np.random.default_rng(3))
    hit = (classify(ctx.classifier, windows) == target).astype(float)
    out = {
        "restyle_accuracy": M.bootstrap_mean(hit).to_dict(),
        "windows": len(hit),
        "frechet_to_real": M.frechet_distance(_real_features(ctx), classifier_features(ctx.classifier, windows)),
    }
    if ctx.content_classifier is not None:
        kept = (classify(ctx.content_classifier, windows) == content).astype(float)
        out["content_kept"] = M.bootstrap_mean(kept).to_dict()
    return out


def _skating(ctx: Context, windows: np.ndarray) -> float:
    spec = ctx.cache.spec
    feet = [spec.skeleton.names.index(n) for n in FOOT_NAMES]
    return float(
        np.mean(
            [
                M.foot_skating(world_positions(spec, w)[:, feet], float(ctx.cache.meta["fps"]))
                for w in windows[: ctx.sizes.skating_windows]
            ]
        )
    )


def quality_shared(ctx: Context) -> dict:
    return {"real_foot_skating_cm_s": _skating(ctx, ctx.data.test)}


def quality_row(ctx: Context, m: Candidate) -> dict | None:
    """Beyond the thesis: the Fréchet distance of the style classifier's features between real
    test windows and the model's generated windows, and foot skating (horizontal foot speed
    during ground contact, cm/s) of generated windows."""
    if not m.generative:
        return None
    generated = ctx.generated(m)
    return {
        "frechet_to_real": M.frechet_distance(_real_features(ctx), classifier_features(ctx.classifier, generated)),
        "foot_skating_cm_s": _skating(ctx, generated),
    }


STAGES: dict[str, Stage] = {
    "reconstruction": Stage(reconstruction_shared, reconstruction_row),
    "parzen": Stage(parzen_shared, parzen_row),
    "distances": Stage(distances_shared, distances_row),
    "prior_fit": Stage(prior_fit_shared, prior_fit_row),
    "forecast": Stage(forecast_shared, forecast_row),
    "style": Stage(style_shared, style_row, classifiers=("style", "content")),
    "quality": Stage(quality_shared, quality_row, classifiers=("style",)),
    "perturbation": Stage(perturbation_shared, perturbation_row),
}


# --------------------------------------------------------------------------- generalisation


@dataclass
class Fold:
    """A leave-family-out fold: its cache (the family held out, normalisation refit) and the
    models trained on it."""

    name: str
    cache: Cache
    models: list[Candidate]


def find_folds(caches: Path, runs: Path) -> list[Fold]:
    """The folds whose cache is prepared and whose runs have finished (train-folds)."""
    folds = []
    for name in FOLDS:
        if not (caches / name / "meta.json").exists():
            continue
        cache = load_cache(caches / name)
        models = [
            candidate(model_id, runs / name / model_id / "best.pt", cache)
            for model_id in FOLD_MODEL_IDS
            if run_finished(runs / name / model_id)
        ]
        if models:
            folds.append(Fold(name, cache, models))
    return folds


def fold_groups(fold: Fold, main: Cache) -> dict[str, list[Clip]]:
    """The fold's clips the generalisation row measures: the held-out family (every clip;
    those in the main test split are what the shipped model is compared on) and the other
    contents' test clips."""
    held = set(FOLDS[fold.name])
    main_test = {c.name for c in main.split("test")}
    return {
        "held_out": [c for c in fold.cache.clips if c.content in held],
        "held_out_main_test": [c for c in fold.cache.clips if c.content in held and c.name in main_test],
        "seen_contents_test": [c for c in fold.cache.split("test") if c.content not in held],
    }


def reconstruction_vs_floor(m: Candidate, cache: Cache, clips: list[Clip], sizes: Sizes) -> dict:
    """m's reconstruction error on the clips' test-stride windows beside the training-mean
    pose of `cache` (the cache m was trained on), each with a bootstrap interval."""
    poses, styles, _, _ = full_windows(WindowSet.from_clips(cache, clips), TEST_STRIDE, sizes.max_test)
    error = rotation_error(cache.spec, poses)
    err = error(reconstruct(m.ae, poses, styles))
    floor = error(np.broadcast_to(np.asarray(cache.meta["mean_pose"]), poses.shape))
    return {
        "windows": len(poses),
        "rad_per_joint": M.bootstrap_mean(err).to_dict(),
        "mean_pose": M.bootstrap_mean(floor).to_dict(),
        "ratio_to_mean_pose": M.bootstrap_mean(err / floor.mean()).to_dict(),
    }


def fold_row(ctx: Context, fold: Fold, m: Candidate) -> dict:
    """Leave-family-out generalisation: the fold model's reconstruction error on the held-out
    family and on the other contents' test clips, each beside its own training-mean floor;
    and the shipped model of the same config on the held-out clips of the main test split
    (it has seen the content, not the clips), in the main cache's pose vectors."""
    groups = fold_groups(fold, ctx.cache)
    out = {"fold": fold.name, "held_out_contents": list(FOLDS[fold.name]), "model": m.id} | {
        group: reconstruction_vs_floor(m, fold.cache, clips, ctx.sizes) for group, clips in groups.items()
    }
    shipped = next((s for s in ctx.models if s.id == m.id), None)
    if shipped is not None:
        names = {c.name for c in groups["held_out_main_test"]}
        out["shipped_on_held_out_main_test"] = reconstruction_vs_floor(
            shipped, ctx.cache, [c for c in ctx.cache.split("test") if c.name in names], ctx.sizes
        )
    return out


# --------------------------------------------------------------------------- the run


Result = TypeVar("Result")


def saved_result(
    path: Path, key: dict, compute: Callable[[], Result], log: Callable[[str], None]
) -> tuple[Result, float]:
    """compute()'s result, or the one saved at `path` under the same key; saved atomically."""
    if path.exists():
        saved = json.loads(path.read_text())
        if saved.get("key") == key:
            return saved["result"], saved["seconds"]
    start = time.time()
    result = compute()
    seconds = round(time.time() - start, 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json_text({"key": key, "result": result, "seconds": seconds}, str(path)))
    tmp.replace(path)
    log(f"{path.parent.name}/{path.stem}: {seconds} s")
    return result, seconds


def _model_entry(m: Candidate, commit: str) -> dict:
    return {
        "kind": m.config.kind,
        "delta": m.config.delta,
        "shipped": m.id in EXPORTED_MODEL_IDS,
        "source": m.source,
        "digest": m.digest,
        "epochs": m.epochs,
        "minutes": round(m.minutes, 1),
        "steps": m.steps,
        "budget_minutes": m.config.time_budget_minutes,
        "threads": m.config.threads,
        "measured_at": commit,
        "recipe": {k: getattr(m.config, k) for k in RECIPE_FIELDS},
    }


def carried_rows(previous: dict | None, report: dict) -> None:
    """Rows of models the previous report measured and this checkout has no checkpoint of (a
    baseline or fold run trained in another session: run folders are not committed) are kept,
    with the commit that measured them, when the split and the sizes are the same."""
    if not previous or previous.get("split_hash") != report["split_hash"] or previous.get("sizes") != report["sizes"]:
        return
    for model_id, entry in previous["models"].items():
        if model_id in report["models"] or model_id in EXPORTED_MODEL_IDS:
            continue
        report["models"][model_id] = entry
        report["not_trained"] = [i for i in report["not_trained"] if i != model_id]
        for name, table in previous["tables"].items():
            if model_id in table.get("models", {}) and name in report["tables"]:
                report["tables"][name]["models"][model_id] = table["models"][model_id]
    for fold_id, row in previous.get("generalisation", {}).get("folds", {}).items():
        if fold_id not in report["generalisation"]["folds"]:
            report["generalisation"]["folds"][fold_id] = row
            report["fold_models"][fold_id] = previous["fold_models"][fold_id]


def run_suite(
    cache: Cache,
    checkpoints: Path,
    runs: Path,
    work: Path,
    sizes: Sizes,
    commit: str,
    log: Callable[[str], None] = print,
    caches: Path | None = None,
    previous: dict | None = None,
    only: set[str] | None = None,
    fold_runs: Path | None = None,
) -> dict:
    """Every stage's shared part and every model's row, each kept when saved under the same
    key (split, sizes, the checkpoint's and classifiers' bytes); the report. `caches`: where
    the fold caches are (default: beside `cache`); `fold_runs`: the fold run folders (default
    runs/folds); `previous`: the last report, whose rows of
    models not found here are carried over; `only`: these models' rows alone (a second
    process can work on other models in the same `work` folder; a last run without `only`
    gathers every saved row)."""
    work.mkdir(parents=True, exist_ok=True)
    models, missing = find_models(cache, checkpoints, runs)
    selected = [m for m in models if only is None or m.id in only]
    content_path = runs / "content-classifier" / "best.pt"
    content = styleclf.load_classifier(content_path, cache, "content")[0] if run_finished(content_path.parent) else None
    ctx = Context(
        cache, load_data(cache, sizes), models, load_style_classifier(cache, checkpoints), content, sizes, work
    )
    base = {"split_hash": cache.split_hash, "sizes": sizes.__dict__}
    digests = {
        "style": sha256_of(checkpoints / STYLE_CLASSIFIER_ID / "weights.pt"),
        "content": sha256_of(content_path) if content is not None else None,
    }
    tables, seconds = {}, {}
    for name, stage in tqdm(STAGES.items(), desc="evaluation", total=len(STAGES)):
        key = base | ({"classifiers": {k: digests[k] for k in stage.classifiers}} if stage.classifiers else {})
        shared, seconds[name] = saved_result(work / name / "_shared.json", key, partial(stage.shared, ctx), log)
        rows = {}
        for m in tqdm(selected, desc=name, leave=False):
            row, took = saved_result(
                work / name / f"{m.id}.json", key | {"model": m.digest}, partial(stage.row, ctx, m), log
            )
            seconds[name] += took
            if row is not None:
                rows[m.id] = row
        tables[name] = shared | {"models": {**shared.get("models", {}), **rows}}
    folds = find_folds(caches or cache.path.parent, fold_runs or runs / "folds")
    if only is not None:
        folds = [Fold(f.name, f.cache, [m for m in f.models if f"{f.name}/{m.id}" in only]) for f in folds]
    generalisation: dict[str, dict[str, dict]] = {"folds": {}}
    for fold in tqdm(folds, desc="folds", leave=False):
        for m in fold.models:
            key = base | {"model": m.digest, "fold_split": fold.cache.split_hash}
            generalisation["folds"][f"{fold.name}/{m.id}"], _ = saved_result(
                work / "folds" / f"{fold.name}-{m.id}.json", key, partial(fold_row, ctx, fold, m), log
            )
    report = {
        "format": "motion-lab-eval",
        "version": 2,
        "commit": commit,
        "split_hash": cache.split_hash,
        "quick": sizes.max_test is not None,
        "sizes": sizes.__dict__,
        "windows": {
            "frames": WINDOW,
            "test_stride": TEST_STRIDE,
            "test": len(ctx.data.test),
            "validation": len(ctx.data.validation),
            "train": len(ctx.data.train),
            "clips_shorter_than_a_window": ctx.data.left_out,
        },
        "models": {m.id: _model_entry(m, commit) for m in models},
        "fold_models": {f"{f.name}/{m.id}": _model_entry(m, commit) for f in folds for m in f.models},
        "content_classifier": content is not None,
        "not_trained": missing,
        "stage_seconds": seconds,
        "tables": tables,
        "generalisation": generalisation,
    }
    carried_rows(previous, report)
    return report
