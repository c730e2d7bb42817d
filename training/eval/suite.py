"""The chapter-8 evaluation suite on the test split, written by `python -m training eval`.

It loads trained models (it trains nothing): the shipped ones from their weights-only
checkpoints (`checkpoints/<id>/weights.pt`), the baselines and other variants from their
runs (`runs/<id>/best.pt`) when they have been trained, and lists the others as not trained.
Each stage's numbers are written to `<work>/<stage>.json` as soon as the stage ends, so a
killed run resumes at the first unfinished stage; `docs/results/eval.json` gathers them.

Windows: 51 frames (the training window), test windows every 10 frames; clips shorter than
a window are left out of every measure (the report says how many). Distances are on pose
vectors z-scored with the training split's statistics, flattened per window.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import torch
import torch.nn.functional as F
from tqdm import tqdm

from ..data.dataset import Cache
from ..data.windows import WindowSet
from ..errors import MotionLabError
from ..export.publish import sha256_of
from ..models.checkpoint import check_data, load_checkpoint, load_trained
from ..models.config import TrainConfig
from ..models.model import Autoencoder, run_stack
from ..models.shipped import EXPORTED_MODEL_IDS, STYLE_CLASSIFIER_ID, TRAINED_BY_TRAIN_BASELINES
from ..models.styleclf import load_classifier
from . import metrics as M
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
    def quick(cls) -> "Sizes":
        return cls(generated=120, parzen_test=60, parzen_validation=40, parzen_seeds=2, prior_codes=60,
                   permutations=50, restyle_windows=20, train_stride=200, max_test=80, max_train=300,
                   skating_windows=20)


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


def _candidate(model_id: str, path: Path, cache: Cache) -> Candidate:
    saved = load_checkpoint(path)
    check_data(saved, path, cache)
    config, module = load_trained(path, cache)
    return Candidate(model_id, config, module, str(path), int(saved.get("epoch", 0)),
                     float(saved.get("elapsed", 0.0)) / 60, saved.get("step"), sha256_of(path))


def find_models(cache: Cache, checkpoints: Path, runs: Path) -> tuple[list[Candidate], list[str]]:
    """The shipped models (must all be present) and whichever baselines have been trained;
    returns them and the ids of baselines not trained yet."""
    found, missing = [], []
    for model_id in EXPORTED_MODEL_IDS:
        path = checkpoints / model_id / "weights.pt"
        if not path.exists():
            raise EvalError(f"{path}: the shipped model {model_id} has no weights-only checkpoint (python -m training promote)")
        found.append(_candidate(model_id, path, cache))
    for config in TRAINED_BY_TRAIN_BASELINES:
        path = runs / config.name / "best.pt"
        if path.exists():
            found.append(_candidate(config.name, path, cache))
        else:
            missing.append(config.name)
    return found, missing


def load_style_classifier(cache: Cache, checkpoints: Path):
    """The shipped style classifier (trained on the training split only), checked against the cache."""
    return load_classifier(checkpoints / STYLE_CLASSIFIER_ID / "weights.pt", cache)[0]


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


def full_windows(windows: WindowSet, stride: int, limit: int | None = None, seed: int = 0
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
    test, test_style, test_content, short_test = full_windows(WindowSet.from_cache(cache, "test"), TEST_STRIDE,
                                                              sizes.max_test)
    validation, _, _, short_val = full_windows(WindowSet.from_cache(cache, "val"), TEST_STRIDE, sizes.parzen_validation)
    train, train_style, _, short_train = full_windows(WindowSet.from_cache(cache, "train"), sizes.train_stride,
                                                      sizes.max_train)
    return Data(test, test_style, test_content, validation, train, train_style,
                np.asarray(cache.meta["mean_pose"]), np.asarray(cache.meta["std_pose"]),
                {"test": short_test, "val": short_val, "train": short_train})


# --------------------------------------------------------------------------- model calls


def _batched(fn: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor, size: int = 500) -> torch.Tensor:
    with torch.no_grad():
        return torch.cat([fn(x[i:i + size]) for i in range(0, len(x), size)])


def encode(ae: Autoencoder, poses: np.ndarray, styles: np.ndarray) -> list[np.ndarray]:
    """Codes of windows [N, T, D]: [content [N, Z]] or [content, style code [N, K]]."""
    pose = torch.from_numpy(poses).float()
    one_hot = F.one_hot(torch.from_numpy(styles).long(), ae.num_styles).float()
    out = []
    with torch.no_grad():
        for i in range(0, len(pose), 500):
            out.append(ae.encode(pose[i:i + 500], one_hot[i:i + 500]))
    return [torch.cat([o[k] for o in out]).numpy() for k in range(len(out[0]))]


def decode(ae: Autoencoder, content: np.ndarray, cond: np.ndarray | None, frames: int) -> np.ndarray:
    """Windows [N, frames, D] from constant codes (algorithm 4): content [N, Z], cond [N, S or K]."""
    z = torch.from_numpy(content).float()[:, None].expand(-1, frames, -1)  # [N, Z] -> [N, T, Z]
    c = None if cond is None else torch.from_numpy(cond).float()[:, None].expand(-1, frames, -1)
    with torch.no_grad():
        out = [ae.decode(z[i:i + 500], None if c is None else c[i:i + 500]) for i in range(0, len(z), 500)]
    return torch.cat(out).double().numpy()


def condition_for(m: Candidate, styles: np.ndarray, style_codes: np.ndarray | None) -> np.ndarray | None:
    """The decoder's style input for target styles [N]: one-hot labels (CASAE, ASFSAE), a style
    code (DASAE: `style_codes`, one per target), or none."""
    if m.config.kind == "dasae":
        return style_codes
    if m.config.conditional_decoder:
        return np.eye(m.module.num_styles)[styles]
    return None


def prior_samples(m: Candidate, train_codes: list[np.ndarray], train_style: np.ndarray, count: int, seed: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(codes [count, Z], decoder condition) drawn as the app draws them: SAE from the Gaussian
    fitted to its training codes (§8.1.2), the others from N(0, I); a random style for the
    conditional models, a random training window's style code for DASAE."""
    rng = np.random.default_rng(seed)
    z_dim = m.config.latent_dim
    if m.config.kind == "sae":
        codes = train_codes[0]
        chol = np.linalg.cholesky(np.cov(codes, rowvar=False) + 1e-6 * np.eye(z_dim))
        z = codes.mean(0) + rng.standard_normal((count, z_dim)) @ chol.T
    else:
        z = rng.standard_normal((count, z_dim))
    if m.config.kind == "dasae":
        cond = train_codes[1][rng.integers(0, len(train_codes[1]), count)]
    else:
        cond = condition_for(m, rng.integers(0, m.module.num_styles, count), None)
    return z, cond


def classifier_features(classifier, poses: np.ndarray) -> np.ndarray:
    """The style classifier's penultimate features: its LSTM states averaged over time [N, H]."""
    def features(x: torch.Tensor) -> torch.Tensor:
        return run_stack(classifier.layers, classifier.norm.normalize(x)).mean(dim=1)
    classifier.eval()
    return _batched(features, torch.from_numpy(poses).float()).double().numpy()


def classify(classifier, poses: np.ndarray) -> np.ndarray:
    classifier.eval()
    return _batched(lambda x: classifier(x).argmax(-1), torch.from_numpy(poses).float()).numpy()


# --------------------------------------------------------------------------- stages


@dataclass
class Context:
    cache: Cache
    data: Data
    models: list[Candidate]
    classifier: torch.nn.Module
    sizes: Sizes
    work: Path
    samples: dict[str, np.ndarray] = field(default_factory=dict)  # model id -> generated windows
    train_codes: dict[str, list[np.ndarray]] = field(default_factory=dict)

    def generative(self) -> list[Candidate]:
        return [m for m in self.models if m.generative]

    def codes_of(self, m: Candidate) -> list[np.ndarray]:
        if m.id not in self.train_codes:
            self.train_codes[m.id] = encode(m.module, self.data.train, self.data.train_style)
        return self.train_codes[m.id]

    def generated(self, m: Candidate, seed: int = 0) -> np.ndarray:
        """`sizes.generated` windows from the model's prior; seed 0 cached on disk for every stage."""
        key = f"{m.id}-{seed}"
        if key not in self.samples:
            path = self.work / f"samples-{key}-{m.digest[:12]}-{self.sizes.generated}.npy"
            if path.exists():
                self.samples[key] = np.load(path)
            else:
                z, cond = prior_samples(m, self.codes_of(m), self.data.train_style, self.sizes.generated, seed)
                self.samples[key] = decode(m.module, z, cond, WINDOW)
                if seed == 0:
                    np.save(path, self.samples[key])
        return self.samples[key]


def stage_reconstruction(ctx: Context) -> dict:
    """Test-split reconstruction (radians per joint, exact geodesic angle) of every
    autoencoder, beside the training-mean pose (the floor), with bootstrap intervals."""
    from .sanity import joint_rotations
    from ..data.quat import quat_angle, quat_inv, quat_mul
    spec = ctx.cache.spec
    truth = joint_rotations(spec, ctx.data.test)  # [N, W, 21, 4]

    def error(poses: np.ndarray) -> np.ndarray:
        return quat_angle(quat_mul(quat_inv(truth), joint_rotations(spec, poses))).mean(axis=(1, 2))  # [N]

    floor = error(np.broadcast_to(ctx.data.mean, ctx.data.test.shape))
    out = {"mean_pose": M.bootstrap_mean(floor).to_dict(), "models": {}}
    for m in tqdm(ctx.generative(), desc="reconstruction", leave=False):
        codes = encode(m.module, ctx.data.test, ctx.data.test_style)
        cond = codes[1] if m.config.kind == "dasae" else condition_for(m, ctx.data.test_style, None)
        err = error(decode(m.module, codes[0], cond, WINDOW))
        out["models"][m.id] = {"rad_per_joint": M.bootstrap_mean(err).to_dict(),
                               "ratio_to_mean_pose": M.bootstrap_mean(err / floor.mean()).to_dict()}
    return out


def stage_parzen(ctx: Context) -> dict:
    """Table 8.1: log-likelihood (nats per window) of test windows under a Gaussian Parzen
    window on each model's generated windows, z-scored and flattened; the bandwidth is the
    one that gives validation windows the highest likelihood; spread over seeds (a fresh set
    of generated windows per seed). Parzen estimates in 3,400 dimensions rank models but are
    not calibrated likelihoods (Theis et al. 2016)."""
    rng = np.random.default_rng(0)
    test = M.flatten_windows(ctx.data.z(ctx.data.test))
    test = test[rng.choice(len(test), min(ctx.sizes.parzen_test, len(test)), replace=False)]
    validation = M.flatten_windows(ctx.data.z(ctx.data.validation))
    grid = np.geomspace(0.1, 3.0, 12)
    out = {"test_windows": len(test), "validation_windows": len(validation), "models": {}}
    for m in tqdm(ctx.generative(), desc="parzen", leave=False):
        per_seed, sigmas = [], []
        for seed in range(ctx.sizes.parzen_seeds):
            centres = M.flatten_windows(ctx.data.z(ctx.generated(m, seed)))
            sigma, _ = M.choose_parzen_sigma(centres, validation, grid)
            per_seed.append(float(M.parzen_log_likelihood(centres, test, sigma).mean()))
            sigmas.append(sigma)
        out["models"][m.id] = {"log_likelihood": M.seed_interval(np.array(per_seed)).to_dict(),
                               "per_seed": per_seed, "sigma": sigmas}
    return out


def stage_distances(ctx: Context) -> dict:
    """Table 8.2: G2T, T2G and their Δ versions (per-frame squared distances on z-scored
    windows) between each model's generated windows and the test windows, beside validation
    windows against the test windows (what a model that generates real motion reaches), and
    the memorisation check: a generated window's distance to its nearest training window
    against a test window's."""
    test = ctx.data.z(ctx.data.test)
    train = ctx.data.z(ctx.data.train)

    def four(generated: np.ndarray) -> dict:
        g_delta, t_delta = M.first_differences(generated), M.first_differences(test)
        return {"g2t": M.bootstrap_mean(M.generated_to_true(generated, test)).to_dict(),
                "t2g": M.bootstrap_mean(M.true_to_generated(generated, test)).to_dict(),
                "g2t_delta": M.bootstrap_mean(M.generated_to_true(g_delta, t_delta)).to_dict(),
                "t2g_delta": M.bootstrap_mean(M.true_to_generated(g_delta, t_delta)).to_dict()}

    test_to_train = M.per_frame_nearest(test, train)
    out = {"validation_vs_test": four(ctx.data.z(ctx.data.validation)),
           "test_to_train": M.bootstrap_mean(test_to_train).to_dict(), "models": {}}
    for m in tqdm(ctx.generative(), desc="G2T / T2G", leave=False):
        generated = ctx.data.z(ctx.generated(m))
        to_train = M.per_frame_nearest(generated, train)
        out["models"][m.id] = four(generated) | {
            "generated_to_train": M.bootstrap_mean(to_train).to_dict(),
            "memorisation_ratio": float(to_train.mean() / test_to_train.mean())}
    return out


def stage_prior_fit(ctx: Context) -> dict:
    """Does the code distribution match what the app samples from? For every model that
    samples: the Gaussian KL of encoded test codes to the sampling distribution (SAE: the
    Gaussian fitted to its training codes), and an MMD two-sample test between encoded test
    codes and prior samples (Gaussian kernel, median-heuristic bandwidth)."""
    out = {}
    n = ctx.sizes.prior_codes
    rng = np.random.default_rng(1)
    pick = rng.choice(len(ctx.data.test), min(n, len(ctx.data.test)), replace=False)
    for m in tqdm(ctx.generative(), desc="prior fit", leave=False):
        codes = encode(m.module, ctx.data.test[pick], ctx.data.test_style[pick])[0]
        prior, _ = prior_samples(m, ctx.codes_of(m), ctx.data.train_style, len(codes), seed=2)
        if m.config.kind == "sae":
            train = ctx.codes_of(m)[0]
            kl = M.code_gaussian_kl(codes, train.mean(0), np.cov(train, rowvar=False))
        else:
            kl = M.code_gaussian_kl(codes)
        test = M.mmd_test(codes, prior, permutations=ctx.sizes.permutations)
        eigen = np.linalg.eigvalsh(np.cov(codes, rowvar=False))
        out[m.id] = {"gaussian_kl_nats": kl, "mmd": test.to_dict(), "codes": len(codes),
                     "covariance_eigenvalues": [float(eigen.min()), float(eigen.max())],
                     "prior": "code_gaussian" if m.config.kind == "sae" else "standard_normal"}
    return out


def stage_forecast(ctx: Context) -> dict:
    """Table 8.3: after a 15-frame (0.5 s) prefix, the mean squared error per frame (z-scored
    pose vectors) at frames 2 … 30 after it, for ASAE-Δ (encode the prefix, decode prefix +
    30 frames from its code, §8.2.3), the frame predictors (ERD, LSTM3LR) and zero-velocity
    (the last prefix frame held)."""
    total = PREFIX + HORIZONS[-1]
    windows = ctx.data.test[:, :total]
    prefix, truth = windows[:, :PREFIX], ctx.data.z(windows[:, PREFIX:])
    forecasts = {"zero-velocity": np.repeat(prefix[:, -1:], HORIZONS[-1], axis=1)}
    for m in ctx.models:
        if m.config.kind == "asae":
            codes = encode(m.module, prefix, ctx.data.test_style)
            forecasts[m.id] = decode(m.module, codes[0], None, total)[:, PREFIX:]
        elif not m.generative:
            pose = torch.from_numpy(prefix).float()
            with torch.no_grad():
                forecasts[m.id] = torch.cat([m.module.forecast(pose[i:i + 500], HORIZONS[-1])
                                             for i in range(0, len(pose), 500)]).double().numpy()
    out = {"horizons_frames": list(HORIZONS), "horizons_ms": [round(1000 * h / ctx.cache.meta["fps"]) for h in HORIZONS],
           "windows": len(windows), "models": {}}
    for name, forecast in forecasts.items():
        errors = M.forecast_errors(ctx.data.z(forecast), truth, HORIZONS)  # [N, H]
        out["models"][name] = {"mse": [M.bootstrap_mean(errors[:, k]).to_dict() for k in range(len(HORIZONS))],
                               "per_window": errors}
    zero = out["models"]["zero-velocity"]["per_window"]
    for name, entry in out["models"].items():
        entry["minus_zero_velocity"] = [M.difference_interval(entry["per_window"][:, k], zero[:, k]).to_dict()
                                        for k in range(len(HORIZONS))]
    for entry in out["models"].values():
        del entry["per_window"]
    return out


def restyled(ctx: Context, m: Candidate, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Test windows restyled to each of the other styles: (windows [N·(S−1), W, D], target
    style, source content). CASAE/ASFSAE decode their code with the target label; DASAE with
    the style code of a random training window of the target style."""
    pick = rng.choice(len(ctx.data.test), min(ctx.sizes.restyle_windows, len(ctx.data.test)), replace=False)
    poses, styles, contents = ctx.data.test[pick], ctx.data.test_style[pick], ctx.data.test_content[pick]
    codes = encode(m.module, poses, styles)
    num_styles = m.module.num_styles
    targets = np.array([[t for t in range(num_styles) if t != s] for s in styles])  # [N, S-1]
    content = np.repeat(codes[0], num_styles - 1, axis=0)  # [N, Z] -> [N·(S−1), Z]
    target = targets.reshape(-1)
    if m.config.kind == "dasae":
        train_style_codes = ctx.codes_of(m)[1]
        cond = np.stack([train_style_codes[rng.choice(np.flatnonzero(ctx.data.train_style == t))] for t in target])
    else:
        cond = condition_for(m, target, None)
    return decode(m.module, content, cond, WINDOW), target, np.repeat(contents, num_styles - 1)


def stage_style(ctx: Context) -> dict:
    """Table 8.4: the style classifier's accuracy on real test windows and on test windows
    restyled by the conditional models (every window to each of the other styles), and the
    Fréchet distance of its features between real test windows and restyled ones."""
    real_pred = classify(ctx.classifier, ctx.data.test)
    real_features = classifier_features(ctx.classifier, ctx.data.test)
    out = {"real": M.bootstrap_mean((real_pred == ctx.data.test_style).astype(float)).to_dict(), "models": {},
           "chance": 1.0 / len(ctx.cache.meta["styles"])}
    rng = np.random.default_rng(3)
    for m in tqdm([m for m in ctx.generative() if m.config.kind in ("casae", "asfsae", "dasae")], desc="style", leave=False):
        windows, target, _ = restyled(ctx, m, rng)
        hit = (classify(ctx.classifier, windows) == target).astype(float)
        out["models"][m.id] = {"restyle_accuracy": M.bootstrap_mean(hit).to_dict(), "windows": len(hit),
                               "frechet_to_real": M.frechet_distance(real_features, classifier_features(ctx.classifier, windows))}
    return out


def stage_quality(ctx: Context) -> dict:
    """Beyond the thesis: the Fréchet distance of the style classifier's features between
    real test windows and each model's generated windows, and foot skating (horizontal foot
    speed during ground contact, cm/s) of generated windows beside the real test windows'."""
    spec = ctx.cache.spec
    feet = [spec.skeleton.names.index(n) for n in FOOT_NAMES]
    fps = float(ctx.cache.meta["fps"])

    def skating(windows: np.ndarray) -> float:
        return float(np.mean([M.foot_skating(world_positions(spec, w)[:, feet], fps)
                              for w in windows[:ctx.sizes.skating_windows]]))

    real_features = classifier_features(ctx.classifier, ctx.data.test)
    out = {"real_foot_skating_cm_s": skating(ctx.data.test), "models": {}}
    for m in tqdm(ctx.generative(), desc="quality", leave=False):
        generated = ctx.generated(m)
        out["models"][m.id] = {"frechet_to_real": M.frechet_distance(real_features, classifier_features(ctx.classifier, generated)),
                               "foot_skating_cm_s": skating(generated)}
    return out


STAGES: dict[str, Callable[[Context], dict]] = {
    "reconstruction": stage_reconstruction,
    "parzen": stage_parzen,
    "distances": stage_distances,
    "prior_fit": stage_prior_fit,
    "forecast": stage_forecast,
    "style": stage_style,
    "quality": stage_quality,
}


def _key(cache: Cache, models: list[Candidate], sizes: Sizes) -> dict:
    """What a stage's saved numbers depend on (the split, each checkpoint's bytes, the sizes):
    a saved stage with another key is recomputed."""
    return {"split_hash": cache.split_hash, "models": {m.id: m.digest for m in models},
            "sizes": sizes.__dict__}


def run_suite(cache: Cache, checkpoints: Path, runs: Path, work: Path, sizes: Sizes, commit: str,
              log: Callable[[str], None] = print) -> dict:
    """Every stage, skipping those whose saved numbers match the models and sizes; the report."""
    work.mkdir(parents=True, exist_ok=True)
    models, missing = find_models(cache, checkpoints, runs)
    ctx = Context(cache, load_data(cache, sizes), models, load_style_classifier(cache, checkpoints), sizes, work)
    key = _key(cache, models, sizes)
    tables, seconds = {}, {}
    for name, stage in tqdm(STAGES.items(), desc="evaluation", total=len(STAGES)):
        path = work / f"{name}.json"
        if path.exists():
            saved = json.loads(path.read_text())
            if saved.get("key") == key:
                tables[name], seconds[name] = saved["result"], saved["seconds"]
                log(f"{name}: kept from {path}")
                continue
        start = time.time()
        tables[name] = stage(ctx)
        seconds[name] = round(time.time() - start, 1)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps({"key": key, "result": tables[name], "seconds": seconds[name]}))
        tmp.replace(path)
        log(f"{name}: {seconds[name]} s")
    return {
        "format": "motion-lab-eval", "version": 1, "commit": commit, "split_hash": key["split_hash"],
        "quick": sizes.max_test is not None, "sizes": sizes.__dict__,
        "windows": {"frames": WINDOW, "test_stride": TEST_STRIDE, "test": len(ctx.data.test),
                    "validation": len(ctx.data.validation), "train": len(ctx.data.train),
                    "clips_shorter_than_a_window": ctx.data.left_out},
        "models": {m.id: {"kind": m.config.kind, "delta": m.config.delta, "source": m.source, "epochs": m.epochs,
                          "minutes": round(m.minutes, 1), "steps": m.steps,
                          "budget_minutes": m.config.time_budget_minutes, "threads": m.config.threads}
                   for m in models},
        "not_trained": missing, "stage_seconds": seconds, "tables": tables,
    }
