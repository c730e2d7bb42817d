"""The chapter-8 evaluation suite on the test split, written by `python -m training eval`.

It loads trained models (it trains nothing): the shipped ones from their weights-only
checkpoints (`checkpoints/<id>/weights.pt`), the baselines and other variants from their
runs (`runs/<id>/best.pt`), the style-transfer judges from theirs (shipped.JUDGES,
`checkpoints/<judge>/weights.pt`) and the leave-family-out fold runs
(`runs/folds/<fold>/<id>`) when they have been trained. Each
stage's shared numbers and each model's row are written to `<work>/<stage>/` as soon as
they are computed, so a killed run resumes where it stopped and a new model costs only its
own rows. Run folders are not committed, so rows of a baseline trained in another session
are carried over from the previous report, marked with the commit that measured them.

Windows: 51 frames (the training window), test windows every 10 frames; clips shorter than
a window are left out of every measure (the report says how many).

Spaces (eval/space.py): every verdict is decided in the primary space, joint positions in cm
with the body in place, the same for every model, baseline and floor; the root's height,
planar velocity and heading rate are rows of their own. The thesis's tables are also given
in z-scores with one normaliser for all models (the training spread, rotation channels
floored at 5°). Intervals are 95 % and by clip (a block bootstrap over the clips the windows
come from: a clip's overlapping windows are not independent draws); the MMD test takes one
window per clip; reference rows are measured at the models' set sizes.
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
from ..data.pose import body_error_cm, residual_edit
from ..data.windows import WindowSet
from ..errors import MotionLabError
from ..export.publish import sha256_of
from ..jsonio import json_text
from ..models.checkpoint import check_data, load_checkpoint, load_trained
from ..models.config import RECIPE_FIELDS, TrainConfig, style_input
from ..models.drive import batched, condition, decode, encode, reconstruct, sample_prior
from ..models.loop import run_finished
from ..models.model import Autoencoder
from ..models.predictor import FramePredictor
from ..models.prior_fit import code_gaussian_kl, mmd_test
from ..models.shipped import EXPORTED_MODEL_IDS, FOLD_MODEL_IDS, TRAINED_BY_TRAIN_BASELINES
from . import metrics as M
from . import performers as OP
from . import perturb as P
from . import space as S
from . import transfer as T
from .sanity import world_positions

WINDOW = 51
TEST_STRIDE = 10
PREFIX = 15  # 0.5 s at 30 fps (table 8.3)
HORIZONS = (2, 7, 9, 15, 23, 30)  # frames after the prefix: 67, 233, 300, 500, 767, 1000 ms
# The points foot skating is measured on: ankles and toes (a rolling foot moves its ankle
# forward while the toe is planted, so the ankle alone calls heel strike and toe-off skating).
SKATING_POINTS = ("Foot_L", "Toes_L", "Foot_R", "Toes_R")
SUITE_VERSION = 3  # saved stages and reports of another version are neither reused nor carried


@dataclass(frozen=True)
class Sizes:
    """How much of everything: the issue's full sizes, or a tiny run that checks the pipeline."""

    generated: int = 10_000  # windows decoded per model (tables 8.1, 8.2)
    parzen_test: int = 5_000
    parzen_validation: int = 1_000  # to choose the bandwidth
    distance_windows: int = 3_000  # G2T/T2G: validation windows (the reference) and generated windows alike
    parzen_seeds: int = 5
    prior_codes: int = 2_000  # MMD: encoded test codes vs prior samples
    permutations: int = 1_000
    restyle_windows: int = 1_000  # test windows restyled to each of the other styles
    train_stride: int = 20  # training windows for the memorisation check and the codes SAE/DASAE sample from
    max_test: int | None = None  # caps on the windows of each split (quick runs)
    max_train: int | None = None
    performer_clips: int | None = None  # other performers: the first clips of each part (quick runs)

    @classmethod
    def quick(cls) -> Sizes:
        return cls(
            generated=120,
            parzen_test=60,
            parzen_validation=40,
            distance_windows=60,
            parzen_seeds=2,
            prior_codes=60,
            permutations=50,
            restyle_windows=20,
            train_stride=200,
            max_test=80,
            max_train=300,
            performer_clips=3,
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


def load_judges(cache: Cache, checkpoints: Path) -> tuple[dict[str, T.Judges], list[str]]:
    """The style-transfer judges (shipped.JUDGES, trained on the training split only, used in no
    loss) whose checkpoints are promoted, and the paths of those that are not. Pair "a" (the
    shipped style classifier and its content twin) is required: the transfer and quality
    tables read it."""
    judges, missing = T.load_judges(checkpoints, cache)
    if "a" not in judges:
        raise EvalError(
            f"judge pair a is missing ({', '.join(map(str, missing))}): python -m training train-judges, then promote"
        )
    return judges, [str(p) for p in missing]


# --------------------------------------------------------------------------- data


@dataclass
class Windows:
    """One split's windows, as pose vectors (pose units) with their labels."""

    poses: np.ndarray  # [N, 51, D]
    style: np.ndarray  # [N]
    content: np.ndarray  # [N]
    clip: np.ndarray  # [N] the clip each window is cut from: intervals resample clips
    short_clips: int  # clips shorter than a window, left out

    def __len__(self) -> int:
        return len(self.poses)

    def take(self, index: np.ndarray) -> Windows:
        return Windows(self.poses[index], self.style[index], self.content[index], self.clip[index], self.short_clips)


@dataclass
class Data:
    """The suite's windows and the one z normaliser every model is measured with."""

    test: Windows
    validation: Windows
    train: Windows
    mean: np.ndarray  # [D] training-split mean
    std: np.ndarray  # [D] training-split spread, rotation channels floored at 5° (space.floored_std)

    def z(self, poses: np.ndarray) -> np.ndarray:
        return S.z_scored(poses, self.mean, self.std)

    @property
    def left_out(self) -> dict[str, int]:
        return {"test": self.test.short_clips, "val": self.validation.short_clips, "train": self.train.short_clips}


def full_windows(windows: WindowSet, stride: int, limit: int | None = None, seed: int = 0) -> Windows:
    """Every `WINDOW`-frame window of the clips at least that long, every `stride` frames; at
    most `limit`, drawn at random (seeded), never the first ones: windows are in clip order."""
    ids, offsets = windows.starts(WINDOW, stride)
    long_enough = windows.clip_frames[ids] >= WINDOW
    ids, offsets = ids[long_enough], offsets[long_enough]
    if limit is not None and len(ids) > limit:
        keep = np.sort(np.random.default_rng(seed).choice(len(ids), limit, replace=False))
        ids, offsets = ids[keep], offsets[keep]
    pose, _, style, content = windows.gather(ids, offsets, WINDOW)
    short = int((windows.clip_frames < WINDOW).sum())
    return Windows(pose.double().numpy(), style.numpy(), content.numpy(), np.asarray(ids), short)


def load_data(cache: Cache, sizes: Sizes) -> Data:
    return Data(
        full_windows(WindowSet.from_cache(cache, "test"), TEST_STRIDE, sizes.max_test),
        full_windows(WindowSet.from_cache(cache, "val"), TEST_STRIDE, sizes.distance_windows),
        full_windows(WindowSet.from_cache(cache, "train"), sizes.train_stride, sizes.max_train),
        np.asarray(cache.meta["mean_pose"]),
        S.floored_std(np.asarray(cache.meta["std_pose"])),
    )


def by_clip(values: np.ndarray, windows: Windows | None) -> dict:
    """The mean of per-window `values` [N] with its 95 % interval resampled by clip; by window
    for generated windows (`windows` None: independent draws, no clips)."""
    return (M.bootstrap_mean(values) if windows is None else M.clip_bootstrap_mean(values, windows.clip)).to_dict()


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
    judges: dict[str, T.Judges]
    sizes: Sizes
    work: Path
    performers: Path | None  # other-performers.tar.xz, when there is one
    samples: dict[str, np.ndarray] = field(default_factory=dict)  # model id -> generated windows
    train_codes: dict[str, list[np.ndarray]] = field(default_factory=dict)
    memo: dict[str, object] = field(default_factory=dict)  # what a stage's shared part and its rows both use

    def once(self, name: str, compute: Callable[[], object]):
        if name not in self.memo:
            self.memo[name] = compute()
        return self.memo[name]

    def codes_of(self, m: Candidate) -> list[np.ndarray]:
        if m.id not in self.train_codes:
            self.train_codes[m.id] = encode(m.ae, self.data.train.poses, self.data.train.style)
        return self.train_codes[m.id]

    def reconstructed(self, m: Candidate) -> np.ndarray:
        """The model's reconstructions [N, W, D] of the test windows (reconstruction and skating)."""
        test = self.data.test
        return self.once(f"reconstructed-{m.id}", lambda: reconstruct(m.ae, test.poses, test.style))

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
    judged: bool = False  # its numbers depend on the judges' checkpoints
    performers: bool = False  # its numbers depend on the other-performers archive


def cm_error(ctx: Context, truth: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Per-window reconstruction error in the primary space (cm per joint, the body in place)
    against `truth` [N, W, D]: poses [N, W, D] -> [N]."""
    return partial(S.cm_per_joint, ctx.cache.spec, truth)


def z_mse(ctx: Context, truth: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """[N] mean squared error per pose number in the secondary space (the one floored z)."""
    return ((ctx.data.z(poses) - ctx.data.z(truth)) ** 2).mean(axis=(1, 2))


def _mean_pose(ctx: Context, shape: tuple[int, ...]) -> np.ndarray:
    return np.broadcast_to(ctx.data.mean, shape)


def _reconstruction_floor(ctx: Context) -> np.ndarray:
    """[N] the training-mean pose's error on every test window (cm per joint)."""
    test = ctx.data.test.poses
    return ctx.once("reconstruction_floor", lambda: S.mean_pose_cm(ctx.cache.spec, test, ctx.data.mean))


def reconstruction_shared(ctx: Context) -> dict:
    """Test-split reconstruction: the training-mean pose (the floor)."""
    test = ctx.data.test
    return {
        "space": "cm per joint, the body in place",
        "mean_pose_cm": by_clip(_reconstruction_floor(ctx), test),
        "mean_pose_z_mse": by_clip(z_mse(ctx, test.poses, _mean_pose(ctx, test.poses.shape)), test),
    }


def reconstruction_row(ctx: Context, m: Candidate) -> dict | None:
    """The model's test-window reconstructions (algorithms 3 and 6): cm per joint beside the
    floor, the root's own rows, and the z-scored error (secondary)."""
    if not m.generative:
        return None
    test = ctx.data.test
    guess = ctx.reconstructed(m)
    cm = S.cm_per_joint(ctx.cache.spec, test.poses, guess)
    root = S.root_errors(test.poses, guess, float(ctx.cache.meta["fps"]))
    return {
        "cm_per_joint": by_clip(cm, test),
        "ratio_to_mean_pose": by_clip(cm / _reconstruction_floor(ctx).mean(), test),
        "root": {name: by_clip(values, test) for name, values in root.items()},
        "z_mse": by_clip(z_mse(ctx, test.poses, guess), test),
    }


def perturbed_windows(cache: Cache, clips: list[Clip], perturbation: str, limit: int | None) -> Windows:
    """Test-stride windows of the clips under a perturbation of the generalisation benchmark
    (perturb.py)."""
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
    return full_windows(windows, TEST_STRIDE, limit)


def perturbation_sets(cache: Cache, clips: list[Clip], limit: int | None) -> dict[str, Windows]:
    """The windows the benchmark measures, computed once for every model: the clips' own
    ("unperturbed") and each perturbation's. With a window cap (quick runs) only a spread of
    about cap / 4 clips is perturbed, not every clip."""
    if limit is not None:
        clips = clips[:: max(1, len(clips) // max(limit // 4, 1))]
    unperturbed = full_windows(WindowSet.from_clips(cache, clips), TEST_STRIDE, limit)
    return {"unperturbed": unperturbed} | {
        name: perturbed_windows(cache, clips, name, limit) for name in P.PERTURBATIONS
    }


def perturbation_errors(m: Candidate, cache: Cache, sets: dict[str, Windows]) -> dict:
    """m's reconstruction error (cm per joint) on `sets` (perturbation_sets) under each
    perturbation, as a ratio to the same clips' unperturbed error and to the perturbed clips'
    training-mean floor (the unperturbed error is taken as exact in the first ratio's interval)."""
    spec, mean_pose = cache.spec, np.asarray(cache.meta["mean_pose"])
    plain = sets["unperturbed"]
    unperturbed = S.cm_per_joint(spec, plain.poses, reconstruct(m.ae, plain.poses, plain.style)).mean()
    out: dict[str, float | dict] = {"unperturbed_cm_per_joint": float(unperturbed)}
    for name in P.PERTURBATIONS:
        changed = sets[name]
        err = S.cm_per_joint(spec, changed.poses, reconstruct(m.ae, changed.poses, changed.style))
        floor = S.mean_pose_cm(spec, changed.poses, mean_pose)
        out[name] = {
            "windows": len(changed),
            "cm_per_joint": by_clip(err, changed),
            "mean_pose_cm": by_clip(floor, changed),
            "ratio_to_unperturbed": by_clip(err / unperturbed, changed),
            "ratio_to_mean_pose": by_clip(err / floor.mean(), changed),
        }
    return out


def perturbation_shared(ctx: Context) -> dict:
    return {"settings": P.settings(), "perturbations": list(P.PERTURBATIONS), "space": "cm per joint"}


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
        test = M.flatten_windows(ctx.data.z(ctx.data.test.poses))
        test = test[rng.choice(len(test), min(ctx.sizes.parzen_test, len(test)), replace=False)]
        validation = M.flatten_windows(ctx.data.z(ctx.data.validation.poses))
        validation = validation[
            rng.choice(len(validation), min(ctx.sizes.parzen_validation, len(validation)), replace=False)
        ]
        return test, validation

    return ctx.once("parzen", compute)


def parzen_shared(ctx: Context) -> dict:
    test, validation = _parzen_sets(ctx)
    return {"space": "z (floored at 5°)", "test_windows": len(test), "validation_windows": len(validation)}


def parzen_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.1 (a thesis table, `--thesis-tables`): log-likelihood (nats per window) of test
    windows under a Gaussian Parzen window on the model's generated windows, z-scored and
    flattened; the bandwidth is the one that gives validation windows the highest likelihood;
    spread over seeds (a fresh set of generated windows per seed). Parzen estimates in 3,400
    dimensions rank models but are not calibrated likelihoods (Theis et al. 2016)."""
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


@dataclass(frozen=True)
class Spaces:
    """A set of windows in both spaces, as the distance measures take them: per-frame
    features [N, W, K] (cm: K = J·3 joint coordinates; z: K = D)."""

    cm: np.ndarray
    z: np.ndarray


def _spaces(ctx: Context, poses: np.ndarray) -> Spaces:
    return Spaces(S.body_features(ctx.cache.spec, poses), ctx.data.z(poses))


def _distance_sets(ctx: Context) -> dict[str, Spaces]:
    return ctx.once(
        "distance_sets",
        lambda: {
            name: _spaces(ctx, w.poses)
            for name, w in (("test", ctx.data.test), ("validation", ctx.data.validation), ("train", ctx.data.train))
        },
    )


def _joints(ctx: Context) -> int:
    return len(ctx.cache.spec.skeleton.names)


def _four_distances(ctx: Context, queries: Spaces, queries_from: Windows | None) -> dict:
    """Table 8.2's G2T, T2G and their Δ versions between `queries` (generated windows, or the
    validation windows `queries_from` for the reference row) and the test windows: in cm, the
    RMS joint distance to the nearest window of the other set; in z, the thesis's squared
    distance per frame."""
    test, test_windows, joints = _distance_sets(ctx)["test"], ctx.data.test, _joints(ctx)
    g_cm, t_cm = M.first_differences(queries.cm), M.first_differences(test.cm)
    g_z, t_z = M.first_differences(queries.z), M.first_differences(test.z)
    return {
        "g2t_cm": by_clip(S.nearest_cm(queries.cm, test.cm, joints), queries_from),
        "t2g_cm": by_clip(S.nearest_cm(test.cm, queries.cm, joints), test_windows),
        "g2t_delta_cm": by_clip(S.nearest_cm(g_cm, t_cm, joints), queries_from),
        "t2g_delta_cm": by_clip(S.nearest_cm(t_cm, g_cm, joints), test_windows),
        "g2t_z": by_clip(M.generated_to_true(queries.z, test.z), queries_from),
        "t2g_z": by_clip(M.true_to_generated(queries.z, test.z), test_windows),
        "g2t_delta_z": by_clip(M.generated_to_true(g_z, t_z), queries_from),
        "t2g_delta_z": by_clip(M.true_to_generated(g_z, t_z), test_windows),
    }


def _test_to_train(ctx: Context) -> np.ndarray:
    """[N] each test window's RMS joint distance (cm) to its nearest training window."""
    sets = _distance_sets(ctx)
    return ctx.once("test_to_train", lambda: S.nearest_cm(sets["test"].cm, sets["train"].cm, _joints(ctx)))


def distances_shared(ctx: Context) -> dict:
    """Table 8.2's reference row: validation windows against the test windows (what a model
    that generates real motion reaches), as many as each model's generated set; and a test
    window's distance to its nearest training window (the memorisation check's yardstick)."""
    return {
        "space": "cm: RMS joint distance to the nearest window; z: squared distance per frame",
        "windows": len(ctx.data.validation),
        "validation_vs_test": _four_distances(ctx, _distance_sets(ctx)["validation"], ctx.data.validation),
        "test_to_train_cm": by_clip(_test_to_train(ctx), ctx.data.test),
    }


def distances_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.2 between the model's generated windows (as many as the reference row's) and
    the test windows, and the memorisation check: a generated window's distance to its
    nearest training window against a test window's."""
    if not m.generative:
        return None
    generated = _spaces(ctx, ctx.generated(m)[: len(ctx.data.validation)])
    to_train = S.nearest_cm(generated.cm, _distance_sets(ctx)["train"].cm, _joints(ctx))
    return _four_distances(ctx, generated, None) | {
        "generated_to_train_cm": M.bootstrap_mean(to_train).to_dict(),
        "memorisation_ratio": float(to_train.mean() / _test_to_train(ctx).mean()),
    }


def prior_fit_shared(ctx: Context) -> dict:
    return {"codes": len(np.unique(ctx.data.test.clip)), "permutations": ctx.sizes.permutations}


def prior_fit_row(ctx: Context, m: Candidate) -> dict | None:
    """Does the code distribution match what the app samples from? The Gaussian KL of encoded
    test codes to the sampling distribution (SAE: the Gaussian fitted to its training codes),
    and an MMD two-sample test between encoded test codes and as many prior samples (Gaussian
    kernel, median-heuristic bandwidth). One test window per clip: the test assumes
    independent samples, and a clip's overlapping windows are not."""
    if not m.generative:
        return None
    test = ctx.data.test.take(M.one_window_per_clip(ctx.data.test.clip, np.random.default_rng(1)))
    codes = encode(m.ae, test.poses, test.style)[0]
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


@dataclass(frozen=True)
class Forecast:
    """The forecasting benchmark's windows: prefixes [N, 15, D] and the truth after them
    [N, 30, D] (pose units), and zero-velocity's errors [N, H] in both spaces."""

    prefix: np.ndarray
    truth: np.ndarray
    zero_cm: np.ndarray
    zero_z: np.ndarray


def _horizon_errors(ctx: Context, predicted: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """([N, H] cm per joint, [N, H] z MSE per pose number) at the horizons; predicted, truth
    [N, 30, D] hold the frames after the prefix."""
    cm = body_error_cm(ctx.cache.spec, truth, predicted)[:, np.asarray(HORIZONS) - 1]
    return cm, M.forecast_errors(ctx.data.z(predicted), ctx.data.z(truth), HORIZONS)


def _forecast_data(ctx: Context) -> Forecast:
    def compute():
        windows = ctx.data.test.poses[:, : PREFIX + HORIZONS[-1]]
        prefix, truth = windows[:, :PREFIX], windows[:, PREFIX:]
        return Forecast(prefix, truth, *_horizon_errors(ctx, np.repeat(prefix[:, -1:], HORIZONS[-1], axis=1), truth))

    return ctx.once("forecast", compute)


def _forecast_entry(ctx: Context, cm: np.ndarray, z: np.ndarray) -> dict:
    """A forecaster's errors (cm, z [N, H]) per horizon and their differences from
    zero-velocity, paired by window and resampled by clip."""
    data, clips = _forecast_data(ctx), ctx.data.test.clip
    horizons = range(len(HORIZONS))
    return {
        "cm": [by_clip(cm[:, k], ctx.data.test) for k in horizons],
        "cm_minus_zero_velocity": [
            M.clip_difference_interval(cm[:, k], data.zero_cm[:, k], clips).to_dict() for k in horizons
        ],
        "z_mse": [by_clip(z[:, k], ctx.data.test) for k in horizons],
        "z_minus_zero_velocity": [
            M.clip_difference_interval(z[:, k], data.zero_z[:, k], clips).to_dict() for k in horizons
        ],
    }


def forecast_shared(ctx: Context) -> dict:
    """Table 8.3: after a 15-frame (0.5 s) prefix, the error at frames 2 … 30 after it, in cm
    per joint (the body in place) and as the thesis's mean squared error of z-scored pose
    numbers; zero-velocity holds the last prefix frame."""
    data = _forecast_data(ctx)
    return {
        "horizons_frames": list(HORIZONS),
        "horizons_ms": [round(1000 * h / ctx.cache.meta["fps"]) for h in HORIZONS],
        "windows": len(data.prefix),
        "models": {"zero-velocity": _forecast_entry(ctx, data.zero_cm, data.zero_z)},
    }


def forecast_row(ctx: Context, m: Candidate) -> dict | None:
    """ASAE (encode the prefix, decode prefix + 30 frames from its code, §8.2.3) and the frame
    predictors (ERD, LSTM3LR)."""
    data = _forecast_data(ctx)
    if m.config.kind == "asae":
        codes = encode(m.ae, data.prefix, ctx.data.test.style)
        forecast = decode(m.ae, codes[0], None, PREFIX + HORIZONS[-1])[:, PREFIX:]
    elif not m.generative:
        predicted = batched(lambda x: m.predictor.forecast(x, HORIZONS[-1]), torch.from_numpy(data.prefix).float())
        forecast = predicted.double().numpy()
    else:
        return None
    return _forecast_entry(ctx, *_horizon_errors(ctx, forecast, data.truth))


def _transfer_sources(ctx: Context) -> Windows:
    """The test windows every transfer restyles (and the reference rows): a seeded draw."""
    test = ctx.data.test
    count = min(ctx.sizes.restyle_windows, len(test))
    return ctx.once(
        "transfer_sources", lambda: test.take(np.sort(np.random.default_rng(3).choice(len(test), count, replace=False)))
    )


def _real_content_features(ctx: Context) -> dict[str, np.ndarray]:
    return ctx.once("real_content_features", lambda: T.reference_features(ctx.judges, ctx.data.test.poses))


# The style-transfer issue's strength control: DASAE's style code moved from the source's own
# (0: its reconstruction) toward the target's by these fractions (1 is the plain transfer), as
# the page's Transfer strength does (explorer_state.ts transfer_style_code).
STRENGTHS = (0.0, 0.25, 0.5, 0.75)


@dataclass(frozen=True)
class Transfer:
    """Source windows restyled to each of the other styles (window i's S − 1 targets
    consecutive): inputs, the plain decodes and the residual edits [N·(S−1), W, D] (each input
    ⊕ (its transfer ⊖ its reconstruction): data/pose.residual_edit), target style, source
    content and clip [N·(S−1)]; DASAE's plain decodes at each of STRENGTHS (else empty)."""

    inputs: np.ndarray
    outputs: np.ndarray
    residual: np.ndarray
    target: np.ndarray
    content: np.ndarray
    clip: np.ndarray
    at_strength: dict[float, np.ndarray]


def transferred(
    ctx: Context,
    m: Candidate,
    windows: np.ndarray,
    styles: np.ndarray,
    source: np.ndarray,
    target: np.ndarray,
    rng: np.random.Generator,
    strengths: tuple[float, ...] = (),
) -> tuple[np.ndarray, np.ndarray, dict[float, np.ndarray]]:
    """Windows [N, W, D] (encoded with styles [N]) restyled: window source[i] to style
    target[i], both [K]. CASAE/ASFSAE decode the content code with the target label; DASAE with
    the style code of a random training window of the target style (algorithms 4 and 7). The
    plain decodes and the residual edits [K, W, D] (each input ⊕ (its transfer ⊖ its
    reconstruction): data/pose.residual_edit), and DASAE's plain decodes [K, W, D] at each of
    `strengths`: the style code (1 − k)·own + k·target."""
    codes = encode(m.ae, windows, styles)
    style_codes = None
    if style_input(m.config.kind) == "code":
        train_style_codes, train_style = ctx.codes_of(m)[1], ctx.data.train.style
        style_codes = np.stack([train_style_codes[rng.choice(np.flatnonzero(train_style == t))] for t in target])
    outputs = decode(m.ae, codes[0][source], condition(m.ae, target, style_codes), WINDOW)
    reconstructed = decode(m.ae, codes[0], condition(m.ae, styles, *codes[1:]), WINDOW)[source]
    at_strength: dict[float, np.ndarray] = {}
    if style_codes is not None:
        own = codes[1][source]  # [K, k]
        at_strength = {  # strength 0 is the own style code: the reconstruction above
            k: reconstructed if k == 0 else decode(m.ae, codes[0][source], own + k * (style_codes - own), WINDOW)
            for k in strengths
        }
    return outputs, residual_edit(windows[source], reconstructed, outputs), at_strength


def restyled(ctx: Context, m: Candidate, rng: np.random.Generator) -> Transfer:
    """The transfer sources, each window restyled to each of the other styles (transferred)."""
    src = _transfer_sources(ctx)
    source, target = T.other_styles(src.style, m.ae.num_styles)  # [N·(S−1)] each
    outputs, residual, at_strength = transferred(ctx, m, src.poses, src.style, source, target, rng, STRENGTHS)
    return Transfer(src.poses[source], outputs, residual, target, src.content[source], src.clip[source], at_strength)


def style_shared(ctx: Context) -> dict:
    """The references of the transfer table (GenMoStyle's protocol, eval/transfer.py): each
    judge pair's accuracy on the real source windows, chance, and the identity (output =
    input) and replace (output = a random real window of the target style) rows."""
    src, num_styles = _transfer_sources(ctx), len(ctx.cache.meta["styles"])
    real = {
        pair: {
            "style": by_clip((T.labels(j.style, src.poses) == src.style).astype(float), src),
            "content": by_clip((T.labels(j.content, src.poses) == src.content).astype(float), src),
        }
        for pair, j in ctx.judges.items()
    }
    rows = T.reference_rows(
        ctx.judges, _real_content_features(ctx), ctx.cache.spec, src.poses, src.style, src.content, src.clip,
        num_styles, np.random.default_rng(4),
    )  # fmt: skip
    return {
        "source_windows": len(src),
        "judges": sorted(ctx.judges),
        "real": real,
        "chance": {"style": 1.0 / num_styles, "content": 1.0 / len(ctx.cache.meta["contents"])},
        "models": {"identity": rows["identity"], "replace": rows["replace"]},
    }


def style_row(ctx: Context, m: Candidate) -> dict | None:
    """Table 8.4 and the field's measures beyond it: a conditional model's transfer of every
    source window to each of the other styles, under every judge pair, as the plain decode
    and as a residual edit of the source (what the page will do to a user's clip); and the
    foot skating of its plain outputs per target style and per source content."""
    if style_input(m.config.kind) == "none":
        return None
    t = restyled(ctx, m, np.random.default_rng(3))
    real, spec = _real_content_features(ctx), ctx.cache.spec
    judged = T.by_judges(ctx.judges, real, spec, t.inputs, t.outputs, t.target, t.content, t.clip)
    parts = skating_of(ctx, t.outputs)
    strengths = {
        str(k): T.by_judges(ctx.judges, real, spec, t.inputs, outputs, t.target, t.content, t.clip)
        for k, outputs in t.at_strength.items()
    }
    return judged | {
        "residual": T.by_judges(ctx.judges, real, spec, t.inputs, t.residual, t.target, t.content, t.clip),
        **({"strengths": strengths} if strengths else {}),
        "skating": {
            "by_target_style": per_label(parts, t.target, ctx.cache.meta["styles"]),
            "by_content": per_label(parts, t.content, ctx.cache.meta["contents"]),
        },
    }


def codes_shared(ctx: Context) -> dict:
    """The probes' chance levels (a label's share of the test windows, the most common's)."""
    test = ctx.data.test
    return {
        "chance": {
            "style": float(np.bincount(test.style).max() / len(test)),
            "content": float(np.bincount(test.content).max() / len(test)),
        },
        "train_windows": len(ctx.data.train),
        "test_windows": len(test),
    }


def codes_row(ctx: Context, m: Candidate) -> dict | None:
    """Why a transfer loses the content (issue: style transfer that keeps what the person did):
    how well a linear probe fitted on the training windows' codes names the test windows'
    style and content from each part of the code. A content code that names the style carries
    it past the decoder's style input; a style code that names the content drags the source's
    content along, or (as DASAE's transfers show) brings the style clip's."""
    if not m.generative:
        return None
    train, test = ctx.data.train, ctx.data.test
    parts = {"content_code": 0} | ({"style_code": 1} if style_input(m.config.kind) == "code" else {})
    fitted, measured = ctx.codes_of(m), encode(m.ae, test.poses, test.style)
    return {
        part: {
            label: by_clip(T.probe_hits(fitted[i], getattr(train, label), measured[i], getattr(test, label)), test)
            for label in ("style", "content")
        }
        for part, i in parts.items()
    }


def skating_of(ctx: Context, windows: np.ndarray) -> list[M.Skating]:
    """Foot skating (metrics.skating: GMD's rule) of each window [N, W, D], on the ankles and
    toes in world space (the root trajectory integrated from the window's first frame)."""
    spec, fps = ctx.cache.spec, float(ctx.cache.meta["fps"])
    points = [spec.skeleton.names.index(n) for n in SKATING_POINTS]
    return [M.skating(world_positions(spec, w)[:, points], fps) for w in windows]


def pooled(parts: list[M.Skating]) -> dict:
    return M.pooled_skating(parts).to_dict() | {"windows": len(parts)}


def per_label(parts: list[M.Skating], labels: np.ndarray, names: list[str]) -> dict:
    """Skating pooled over the windows of each label present: name -> pooled."""
    return {names[k]: pooled([p for p, label in zip(parts, labels) if label == k]) for k in np.unique(labels)}


def _real_skating(ctx: Context) -> list[M.Skating]:
    return ctx.once("real_skating", lambda: skating_of(ctx, ctx.data.test.poses))


def skating_shared(ctx: Context) -> dict:
    """Real motion's skating: every test window, overall and per content (the reference a
    model's windows are read against; standing contents skate near 0, runs most)."""
    parts = _real_skating(ctx)
    return {
        "rule": {
            "points": list(SKATING_POINTS),
            "contact_height_cm": M.SKATE_CONTACT_HEIGHT_CM,
            "skate_speed_cm_s": M.SKATE_SPEED_CM_S,
            "fps": float(ctx.cache.meta["fps"]),
        },
        "real": pooled(parts),
        "real_by_content": per_label(parts, ctx.data.test.content, ctx.cache.meta["contents"]),
    }


def skating_row(ctx: Context, m: Candidate) -> dict | None:
    """A generative model's skating: its generated windows, and its reconstructions of the
    test windows overall and per content (beside the real windows' own)."""
    if not m.generative:
        return None
    decoded = skating_of(ctx, ctx.reconstructed(m))
    return {
        "generated": pooled(skating_of(ctx, ctx.generated(m))),
        "reconstructed": pooled(decoded),
        "reconstructed_by_content": per_label(decoded, ctx.data.test.content, ctx.cache.meta["contents"]),
    }


def quality_shared(ctx: Context) -> dict:
    return {"judges": sorted(ctx.judges), "real_windows": len(ctx.data.test)}


def quality_row(ctx: Context, m: Candidate) -> dict | None:
    """Beyond the thesis: the Fréchet distance between real test windows and the model's
    generated windows in each judge pair's content-classifier features (the field's FID)."""
    if not m.generative:
        return None
    generated, real = ctx.generated(m), _real_content_features(ctx)
    return {
        "fid": {
            pair: M.frechet_distance(real[pair], T.features(j.content, generated)) for pair, j in ctx.judges.items()
        }
    }


PERFORMER_PARTS = ("validation", "test")  # the train-allowed part is for training, not measuring


def _performer_sets(ctx: Context) -> dict[str, tuple[list[OP.PerformerClip], list[OP.LeftOut], np.ndarray]]:
    """Each measured part's clips through the retargeter, those left out, and the mean-pose
    floor of its windows [N] (cm): part -> (clips, left out, floor)."""

    def compute():
        assert ctx.performers is not None
        spec, fps, out = ctx.cache.spec, float(ctx.cache.meta["fps"]), {}
        for part in PERFORMER_PARTS:
            clips, left_out = OP.performer_clips(ctx.performers, spec, part, fps, WINDOW, ctx.sizes.performer_clips)
            windows, _ = OP.clip_windows(clips, WINDOW, TEST_STRIDE)
            out[part] = (clips, left_out, OP.mean_pose_floor_cm(spec, ctx.data.mean, windows))
        return out

    return ctx.once("performers", compute)


def performers_shared(ctx: Context) -> dict:
    """Other performers (other-performers.tar.xz through the retargeter, eval/performers.py):
    which clips each part holds and which are left out; nothing when the archive is absent."""
    if ctx.performers is None:
        return {"archive": None}
    return {
        "archive": ctx.performers.name,
        "parts": {
            part: {
                "clips": OP.clip_list(clips, OP.clip_windows(clips, WINDOW, TEST_STRIDE)[1], floor),
                "left_out": [lo.to_dict() for lo in left_out],
                "windows": len(floor),
            }
            for part, (clips, left_out, floor) in _performer_sets(ctx).items()
        },
    }


def _performer_walks(ctx: Context, part: str) -> tuple[np.ndarray, np.ndarray]:
    """Up to restyle_windows windows [N, W, D] of the part's walks (OP.is_walk: the one content
    the training data shares with it), seeded, and each window's clip [N]."""

    def compute():
        clips = [c for c in _performer_sets(ctx)[part][0] if OP.is_walk(c.name)]
        windows, index = OP.clip_windows(clips, WINDOW, TEST_STRIDE)
        count = min(ctx.sizes.restyle_windows, len(windows))
        keep = np.sort(np.random.default_rng(5).choice(len(windows), count, replace=False))
        return windows[keep], index[keep]

    return ctx.once(f"performer_walks_{part}", compute)


def performer_transfer(ctx: Context, m: Candidate, part: str) -> dict | None:
    """The residual editing a user's clip gets (issue: your motion, not the training actors'),
    measured on the part's walks: each window restyled to every style (an unlabelled clip has no
    style of its own; encoded with OP.DEFAULT_STYLE, as the page does), as the plain decode and
    as the residual edit, under every judge pair (content kept: the content judge reads `walk`),
    with the identity row (the walks as they are) for the judges' own reading of them."""
    windows, clip = _performer_walks(ctx, part)
    if len(windows) == 0:
        return None
    num_styles, spec, real = m.ae.num_styles, ctx.cache.spec, _real_content_features(ctx)
    source = np.repeat(np.arange(len(windows)), num_styles)  # [N·S], window i's S targets consecutive
    target = np.tile(np.arange(num_styles), len(windows))  # [N·S]
    styles = np.full(len(windows), OP.DEFAULT_STYLE, dtype=np.int64)
    outputs, residual, _ = transferred(ctx, m, windows, styles, source, target, np.random.default_rng(3))
    walk = np.full(len(source), list(ctx.cache.meta["contents"]).index("walk"))
    inputs, clips = windows[source], clip[source]
    return {
        "windows": len(windows),
        "plain": T.by_judges(ctx.judges, real, spec, inputs, outputs, target, walk, clips),
        "residual": T.by_judges(ctx.judges, real, spec, inputs, residual, target, walk, clips),
        "identity": T.by_judges(ctx.judges, real, spec, inputs, inputs, target, walk, clips),
    }


def performers_row(ctx: Context, m: Candidate) -> dict | None:
    """A generative model on other performers' validation and test parts: reconstruction in cm
    beside the mean-pose floor (overall, per source folder, the walks), the familiarity
    readout's verdicts on the clips against the model's own scale, and a conditional model's
    plain and residual transfer of the walks (performer_transfer)."""
    if not m.generative or ctx.performers is None:
        return None
    spec, scale = ctx.cache.spec, OP.model_scale(m.ae, ctx.cache, WINDOW)
    transfers = style_input(m.config.kind) != "none" and bool(ctx.judges)
    return {
        part: OP.performer_rows(m.ae, spec, clips, left_out, ctx.data.mean, WINDOW, TEST_STRIDE, floor_cm=floor)
        | {"familiarity": OP.familiarity_distribution(m.ae, spec, clips, scale)}
        | ({"transfer": performer_transfer(ctx, m, part)} if transfers else {})
        for part, (clips, left_out, floor) in _performer_sets(ctx).items()
    }


def stages(thesis_tables: bool) -> dict[str, Stage]:
    """The stages a run computes, in order; Parzen (table 8.1, the costliest, a thesis table
    only) with `thesis_tables`."""
    every = {
        "reconstruction": Stage(reconstruction_shared, reconstruction_row),
        "parzen": Stage(parzen_shared, parzen_row),
        "distances": Stage(distances_shared, distances_row),
        "prior_fit": Stage(prior_fit_shared, prior_fit_row),
        "forecast": Stage(forecast_shared, forecast_row),
        "style": Stage(style_shared, style_row, judged=True),
        "codes": Stage(codes_shared, codes_row),
        "skating": Stage(skating_shared, skating_row),
        "quality": Stage(quality_shared, quality_row, judged=True),
        "perturbation": Stage(perturbation_shared, perturbation_row),
        "performers": Stage(performers_shared, performers_row, judged=True, performers=True),
    }
    return {name: stage for name, stage in every.items() if thesis_tables or name != "parzen"}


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
    pose of `cache` (the cache m was trained on), in cm per joint with intervals by clip."""
    w = full_windows(WindowSet.from_clips(cache, clips), TEST_STRIDE, sizes.max_test)
    err = S.cm_per_joint(cache.spec, w.poses, reconstruct(m.ae, w.poses, w.style))
    floor = S.mean_pose_cm(cache.spec, w.poses, np.asarray(cache.meta["mean_pose"]))
    return {
        "windows": len(w),
        "cm_per_joint": by_clip(err, w),
        "mean_pose_cm": by_clip(floor, w),
        "ratio_to_mean_pose": by_clip(err / floor.mean(), w),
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
    with the commit that measured them, when the version, split and sizes are the same."""
    same = ("version", "split_hash", "sizes")
    if not previous or any(previous.get(k) != report[k] for k in same):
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
    thesis_tables: bool = False,
    performers: Path | None = None,
) -> dict:
    """Every stage's shared part and every model's row, each kept when saved under the same
    key (split, sizes, the checkpoint's and classifiers' bytes); the report. `caches`: where
    the fold caches are (default: beside `cache`); `fold_runs`: the fold run folders (default
    runs/folds); `performers`: other-performers.tar.xz (its stage is empty without);
    `previous`: the last report, whose rows of
    models not found here are carried over; `only`: these models' rows alone (a second
    process can work on other models in the same `work` folder; a last run without `only`
    gathers every saved row); `thesis_tables`: Parzen's table 8.1 too."""
    work.mkdir(parents=True, exist_ok=True)
    models, missing = find_models(cache, checkpoints, runs)
    selected = [m for m in models if only is None or m.id in only]
    judges, missing_judges = load_judges(cache, checkpoints)
    ctx = Context(cache, load_data(cache, sizes), models, judges, sizes, work, performers)
    base = {"version": SUITE_VERSION, "split_hash": cache.split_hash, "sizes": sizes.__dict__}
    judge_digests = {
        f"{pair}/{role}": sha256_of(path)
        for pair, paths in T.judge_paths(checkpoints).items()
        if pair in judges
        for role, path in paths.items()
    }
    tables, seconds = {}, {}
    run_stages = stages(thesis_tables)
    for name, stage in tqdm(run_stages.items(), desc="evaluation", total=len(run_stages)):
        key = base | ({"judges": judge_digests} if stage.judged else {})
        if stage.performers:
            key |= {"performers": sha256_of(performers) if performers is not None else None}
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
        "version": SUITE_VERSION,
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
        "judges": sorted(judges),
        "missing_judges": missing_judges,
        "not_trained": missing,
        "stage_seconds": seconds,
        "tables": tables,
        "generalisation": generalisation,
    }
    carried_rows(previous, report)
    return report
