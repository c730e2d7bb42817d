"""`python -m training chmm-export`: the CHMMs the app's Analyse panel uses, and the parity fixture.

One CHMM per content with learned 2-D and 3-D style vectors, trained by algorithm 2 on the whole
training split (no missing pairs: the app should know every style), written to
public/chmm/chmm-d<k>.json with a manifest entry (sha256, attribution), and
tests/fixtures/chmm_golden.json: clips drawn from the exported CHMM with Python's scores, which
web/src/model/chmm.ts must reproduce to 1e-6 relative (no dataset frame is committed).

File layout (arrays flattened row-major; shapes as in ChmmParams): start [C·M], trans [C·M·M],
offset [C·M·d], weights [C·M·d·k], cov [C·M·d·d], theta [S·k]; features.mean [63],
features.components [d·63], features.scale [d].
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..data.bvh import parse_bvh
from ..data.dataset import Cache, Clip
from ..data.pose import PoseSpec, bvh_to_local, encode
from ..export.fixtures import synthetic_motion
from ..export.publish import ATTRIBUTION, current_commit, read_manifest, sha256_of, write_manifest
from ..jsonio import write_json
from .em import score_all
from .features import ANGLE_COLUMNS, Pca, fit_pca
from .params import ChmmParams
from .sequences import MIN_FRAMES, ChmmError, check_sequences, pack
from .summary import predictions
from .train import EmConfig, fit_chmms, fit_clip_theta, fit_hmms, random_theta

CHMM_FORMAT = "motion-lab-chmm"
CHMM_VERSION = 1
APP_THETA_DIMS = (2, 3)
FRAME_STEP = 2  # as the experiment: 15 model frames per second
PCA_DIM = 20
THETA_STEPS = 5  # EM steps of eq. 4.7 when fitting θ to one clip (web/src/model/chmm.ts: the same)
OUT_OF_SET_QUANTILE = 0.05  # a clip scoring below 95 % of validation clips (per frame) is "unlike any trained content"
ATTRIBUTION_NOTE = (
    "Fitted on the training split of Bandai-Namco-Research-Motiondataset-2 (CC BY-NC 4.0); the same terms apply."
)


def clip_features(poses: np.ndarray, pca: Pca, frame_step: int) -> np.ndarray:
    """Pose vectors [F, 67] → model frames [⌈F / step⌉, d]; refuses what the CHMMs cannot score
    (every pose frame is checked, also those the step skips)."""
    poses = np.asarray(poses, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(poses).all(axis=1))
    if bad.size:
        raise ChmmError(f"frame {bad[0]} of the clip is not finite (NaN or inf)")
    if len(poses) < (MIN_FRAMES - 1) * frame_step + 1:
        raise ChmmError(
            f"the clip has {len(poses)} frame(s); the CHMMs need at least {(MIN_FRAMES - 1) * frame_step + 1}"
        )
    features = pca.transform(poses[::frame_step])
    check_sequences([features], pca.components.shape[0])
    return features


def content_posterior(scores: np.ndarray) -> np.ndarray:
    """P(content | x) [C] with the style unknown (eq. 4.5: each content's best style) and a
    uniform prior over contents, from log-likelihoods [C, S]."""
    best = scores.max(1)
    weights = np.exp(best - best.max())
    return weights / weights.sum()


def _labels(clips: list[Clip], contents: list[str], styles: list[str]) -> tuple[np.ndarray, np.ndarray]:
    return np.array([contents.index(c.content) for c in clips]), np.array([styles.index(c.style) for c in clips])


def train_app_models(cache: Cache, config: EmConfig, log: Callable[[str], None]) -> tuple[Pca, dict[int, ChmmParams]]:
    contents = sorted({c.content for c in cache.clips})
    styles = sorted({c.style for c in cache.clips})
    train = cache.split("train")
    pca, _ = fit_pca(np.concatenate([cache.clip_poses(c) for c in train]), PCA_DIM)
    content, style = _labels(train, contents, styles)
    seqs = pack([clip_features(cache.clip_poses(c), pca, FRAME_STEP) for c in train], content, style)
    hmms, _ = fit_hmms(replace(seqs, context=np.zeros_like(seqs.context)), len(contents), config, log)
    log("content HMMs trained")
    models = {}
    for dim in APP_THETA_DIMS:
        models[dim], _ = fit_chmms(hmms, seqs, random_theta(len(styles), dim, config.seed), True, config, log)
        log(f"chmm-d{dim} trained")
    return pca, models


def model_document(params: ChmmParams, pca: Pca, cache: Cache, threshold: float, val_accuracy: float) -> dict:
    contents = sorted({c.content for c in cache.clips})
    styles = sorted({c.style for c in cache.clips})
    return {
        "format": CHMM_FORMAT,
        "version": CHMM_VERSION,
        "id": f"chmm-d{params.context_dim}",
        "contents": contents,
        "styles": styles,
        "states": params.states,
        "dim": params.dim,
        "theta_dim": params.context_dim,
        "frame_step": FRAME_STEP,
        "min_pose_frames": (MIN_FRAMES - 1) * FRAME_STEP + 1,
        "features": {
            "pose_columns": [ANGLE_COLUMNS.start, cache.spec.dim],
            "mean": pca.mean.tolist(),
            "components": pca.components.ravel().tolist(),
            "scale": pca.scale.tolist(),
        },
        "start": params.start.ravel().tolist(),
        "trans": params.trans.ravel().tolist(),
        "offset": params.offset.ravel().tolist(),
        "weights": params.weights.ravel().tolist(),
        "cov": params.cov.ravel().tolist(),
        "theta": params.theta.ravel().tolist(),
        "out_of_set": {
            "per_frame_threshold": threshold,
            "rule": f"the {OUT_OF_SET_QUANTILE:.0%} quantile of validation clips' best log-likelihood per model frame",
        },
        "val_content_accuracy": val_accuracy,
        "split_hash": cache.split_hash,
        "commit": current_commit(),
        "attribution": ATTRIBUTION_NOTE,
    }


def _validation(params: ChmmParams, pca: Pca, cache: Cache) -> tuple[float, float]:
    """Out-of-set threshold and content accuracy (eq. 4.5) on the validation clips."""
    contents = sorted({c.content for c in cache.clips})
    val = cache.split("val")
    features = [clip_features(cache.clip_poses(c), pca, FRAME_STEP) for c in val]
    scores = score_all(params, pack(features))  # [K, C, S]
    per_frame = scores.reshape(len(val), -1).max(1) / np.array([len(f) for f in features])
    content, _ = predictions(scores)
    truth = np.array([contents.index(c.content) for c in val])
    return float(np.quantile(per_frame, OUT_OF_SET_QUANTILE)), float((content == truth).mean())


def clip_theta(params: ChmmParams, features: np.ndarray, scores: np.ndarray) -> tuple[int, np.ndarray]:
    """The most probable content (eq. 4.5) and the θ fitted to the clip under its CHMM, starting
    from the θ of that content's best style (what the Analyse panel shows)."""
    content = int(scores.max(1).argmax())
    start = params.theta[int(scores[content].argmax())]
    return content, fit_clip_theta(params, content, features, start, THETA_STEPS)


def _clip_entry(name: str, content: str, style: str, poses: np.ndarray, params: ChmmParams, pca: Pca) -> dict:
    features = clip_features(poses, pca, FRAME_STEP)
    scores = score_all(params, pack([features]))[0]  # [C, S]
    _, theta = clip_theta(params, features, scores)
    return {
        "name": name,
        "content": content,
        "style": style,
        "poses": poses.ravel().tolist(),
        "frames": len(poses),
        "log_likelihood": scores.ravel().tolist(),
        "posterior": content_posterior(scores).tolist(),
        "theta": theta.tolist(),
    }


# The parity fixture's clips: (content, style, seed). Their motion is the project's own, never the
# dataset's (CC BY-NC: no frame of it is committed): the joint angles are drawn from the shipped
# CHMM of that content and style, so the content they were drawn from should rank first.
FIXTURE_CLIPS = (("walk", "normal", 1), ("wave-left-hand", "feminine", 2), ("run", "exhausted", 3))
FIXTURE_POSE_FRAMES = 41  # 21 model frames at FRAME_STEP 2


def sample_clip(
    params: ChmmParams, pca: Pca, spec: PoseSpec, content: int, style: int, frames: int, seed: int
) -> np.ndarray:
    """Pose vectors [frames, D] whose model frames are drawn from CHMM `content` with θ of
    `style` (eq. 4.1: state path from π and A, x_t ~ N(μ̄ⱼ + Wⱼθ_s, Σⱼ)) and mapped back through
    the PCA (its axes are orthonormal, so clip_features gives back exactly the drawn x_t). The
    rows the frame step skips interpolate their neighbours; the root columns, which the CHMMs
    do not read, are those of the synthetic walk (export/fixtures.py synthetic_motion)."""
    rng = np.random.default_rng(seed)
    steps = (frames - 1) // FRAME_STEP + 1
    means = params.means()[content, style]  # [M, d]
    chol = np.linalg.cholesky(params.cov[content])  # [M, d, d]
    state = rng.choice(params.states, p=params.start[content])
    drawn = np.empty((steps, params.dim))
    for t in range(steps):
        drawn[t] = means[state] + chol[state] @ rng.standard_normal(params.dim)
        state = rng.choice(params.states, p=params.trans[content, state])
    angles = pca.mean + (drawn * pca.scale) @ pca.components  # [steps, D_angles]
    rows = np.arange(frames) / FRAME_STEP  # interpolate the skipped rows
    poses, _ = encode(spec, *synthetic_motion(spec.skeleton, frames, seed))
    poses[:, ANGLE_COLUMNS] = np.stack([np.interp(rows, np.arange(steps), a) for a in angles.T], axis=1)
    return poses


def write_fixtures(model_path: Path, cache: Cache, fixture: Path) -> Path:
    """tests/fixtures/chmm_golden.json: three clips drawn from the shipped CHMM (FIXTURE_CLIPS;
    their pose vectors and Python's scores) for the parity test, and the name of one real test
    clip — never its frames — that the browser test unpacks from the dataset archive and has
    Python score at test time (`python -m training chmm-score`)."""
    doc = json.loads(model_path.read_text())
    params, pca = load_params(doc)
    spec = cache.spec
    clips = []
    for content, style, seed in FIXTURE_CLIPS:
        poses = sample_clip(
            params, pca, spec, doc["contents"].index(content), doc["styles"].index(style), FIXTURE_POSE_FRAMES, seed
        )
        clips.append(_clip_entry(f"{content}-{style}-sampled", content, style, poses, params, pca))
    shown = next(
        c for c in cache.split("test") if c.content == "walk" and c.frames >= 120
    )  # long enough for bench:chmm
    out = {
        "model": model_path.as_posix(),
        "sha256": sha256_of(model_path),
        "pose_dim": spec.dim,
        "clips": clips,
        "test_clip": {"file": shown.name, "content": shown.content, "style": shown.style, "split": "test"},
    }
    write_json(fixture, out)
    return fixture


def score_file(model_path: Path, spec: PoseSpec, path: Path) -> dict:
    """What the Analyse panel computes for a clip, in Python: log-likelihoods [C·S], content
    posteriors (eq. 4.5) and the fitted θ (eq. 4.7). The clip is a BVH file (→ pose vectors by
    data/pose.py encode, as the page does) or a JSON file of pose vectors as the page's test
    hook gives them ({"frames", "pose_dim", "poses": [frames·pose_dim]}).
    `python -m training chmm-score` prints it for the browser test."""
    params, pca = load_params(json.loads(model_path.read_text()))
    if path.suffix == ".json":
        doc = json.loads(path.read_text())
        poses = np.reshape(np.asarray(doc["poses"], dtype=np.float64), (doc["frames"], doc["pose_dim"]))
    else:
        poses, _ = encode(spec, *bvh_to_local(parse_bvh(path.read_text(), path.name)))
    entry = _clip_entry(path.name, "", "", poses, params, pca)
    del entry["poses"], entry["content"], entry["style"]
    return {"model": model_path.as_posix(), "sha256": sha256_of(model_path), **entry}


def export_app_models(
    cache: Cache, public: Path, fixture: Path, config: EmConfig, log: Callable[[str], None]
) -> list[Path]:
    pca, models = train_app_models(cache, config, log)
    folder = public / "chmm"
    folder.mkdir(parents=True, exist_ok=True)
    written, entries = [], []
    for dim, params in models.items():
        threshold, accuracy = _validation(params, pca, cache)
        path = folder / f"chmm-d{dim}.json"
        write_json(path, model_document(params, pca, cache, threshold, accuracy))
        written.append(path)
        entries.append(
            {
                "id": f"chmm-d{dim}",
                "file": f"../chmm/{path.name}",
                "sha256": sha256_of(path),
                "theta_dim": dim,
                "val_content_accuracy": accuracy,
            }
        )
        log(f"chmm-d{dim}: validation content accuracy {accuracy:.3f}, out-of-set threshold {threshold:.3f}")
    manifest = read_manifest(public)
    manifest["chmm"] = {"models": entries, "attribution": ATTRIBUTION_NOTE, "license": ATTRIBUTION["license"]}
    written.append(write_manifest(public, manifest))
    return written + [write_fixtures(written[0], cache, fixture)]


def load_params(doc: dict) -> tuple[ChmmParams, Pca]:
    """An exported file back into ChmmParams and its Pca (what the tests and the fixture use)."""
    c, m, d, k = len(doc["contents"]), doc["states"], doc["dim"], doc["theta_dim"]
    if doc.get("format") != CHMM_FORMAT or doc.get("version") != CHMM_VERSION:
        raise ChmmError(f"not a {CHMM_FORMAT} v{CHMM_VERSION} file")
    params = ChmmParams(
        start=np.reshape(doc["start"], (c, m)),
        trans=np.reshape(doc["trans"], (c, m, m)),
        offset=np.reshape(doc["offset"], (c, m, d)),
        weights=np.reshape(doc["weights"], (c, m, d, k)),
        cov=np.reshape(doc["cov"], (c, m, d, d)),
        theta=np.reshape(doc["theta"], (len(doc["styles"]), k)),
    )
    features = doc["features"]
    pca = Pca(np.array(features["mean"]), np.reshape(features["components"], (d, -1)), np.array(features["scale"]))
    return params, pca
