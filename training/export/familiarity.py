"""How familiar a clip is to a model (issue 11, "say it in the app"): how well the model
reconstructs the clip, placed against how well it reconstructs the test split's clips. The web
app measures a clip it encodes the same way (web/src/model/familiarity.ts); the fixture
tests/fixtures/models/familiarity.json holds the two languages to the same numbers.

The measure, shared by both languages:

- A clip is cut into windows of the model's length (51 frames, thesis §8.1.1) starting every
  FAMILIARITY_STRIDE frames from its first frame; a clip shorter than one window is one window,
  its last frame repeated to full length as the training windows are (data/windows.py).
- Each window is encoded, its code held constant over the window and decoded (algorithm 4) by
  models/drive.py's reconstruct, what the graphs the app runs compute (graphs.py). Conditional
  models get the clip's style (the app: the style chosen in the panel); DASAE decodes with its
  own style code.
- A window's error is the distance in cm between decoded and true joint positions, averaged
  over the skeleton's joints and the window's real frames, with the body in place: root
  height, planar velocity and heading rate are the clip's, so root travel is not counted and
  the hips' tilt and the joint rotations are what is measured. That is `sanity`'s cm_per_joint,
  so the readout compares with the manifest's metrics; the travel is left out because its
  error integrates over the window and would rank fast clips as unfamiliar for their speed.
- A clip reads as its median window and its worst window. The manifest carries the test
  split's per-clip distribution of both (percentiles 50, 90, 99): up to the 90th percentile a
  clip is typical for the model, up to the 99th unusual, beyond it far outside what it learned.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data.dataset import Cache
from ..data.pose import ROOT_FEATURES, PoseSpec, body_error_cm
from ..jsonio import write_json
from ..models.drive import BATCH_SIZE, reconstruct
from ..models.model import Autoencoder

FAMILIARITY_STRIDE = 25  # frames between window starts: about two windows over every frame
FAMILIARITY_SPLIT = "test"  # clips no model trained or was selected on
FAMILIARITY_PERCENTILES = (50, 90, 99)  # typical up to the 90th, unusual up to the 99th
FIXTURE_NAME = "familiarity.json"
# The fixture's clips (fixture_clips), one long enough for three windows, one shorter than a window.
FIXTURE_CLIPS = ((7, 101), (8, 40))  # (seed, frames)


def window_starts(frames: int, window: int, stride: int = FAMILIARITY_STRIDE) -> np.ndarray:
    """First frame of every window of a clip of `frames` frames (one, at 0, for a short clip)."""
    return np.arange(0, max(frames - window, 0) + 1, stride)


def cut_windows(poses: np.ndarray, window: int, stride: int = FAMILIARITY_STRIDE) -> tuple[np.ndarray, np.ndarray]:
    """Windows [N, W, D] of a clip's pose vectors [F, D] and which of their frames are real [N, W]."""
    frames = len(poses)
    t = window_starts(frames, window, stride)[:, None] + np.arange(window)[None]  # [N, W]
    return poses[np.minimum(t, frames - 1)], t < frames


def window_errors_cm(spec: PoseSpec, truth: np.ndarray, guess: np.ndarray, real: np.ndarray) -> np.ndarray:
    """[N] mean joint distance (cm) of decoded windows `guess` [N, W, D] from `truth` [N, W, D]
    over their real frames `real` [N, W], the body in place (module docstring)."""
    return (body_error_cm(spec, truth, guess) * real).sum(axis=1) / real.sum(axis=1)


@dataclass
class ClipReading:
    """One clip's windows as the readout sees them."""

    name: str
    style: int
    window_errors_cm: np.ndarray  # [N], window order

    @property
    def median_cm(self) -> float:
        return float(np.median(self.window_errors_cm))

    @property
    def worst_cm(self) -> float:
        return float(self.window_errors_cm.max())


def read_clips(
    ae: Autoencoder, spec: PoseSpec, window: int, clips: list[tuple[str, int, np.ndarray]]
) -> list[ClipReading]:
    """Readings of (name, style index, pose vectors [F, D]) clips, their windows batched."""
    cut = [cut_windows(poses, window) for _, _, poses in clips]
    pose = np.concatenate([p for p, _ in cut]).astype(np.float32)  # [ΣN, W, D], float32 as the app holds them
    real = np.concatenate([r for _, r in cut])
    style = np.concatenate([np.full(len(p), s) for (_, s, _), (p, _) in zip(clips, cut)])
    truth, guess = pose.astype(np.float64), reconstruct(ae, pose, style)
    # the joint positions a batch at a time: the test split's at once take another ~0.5 GB
    errors = np.concatenate(
        [
            window_errors_cm(spec, truth[b : b + BATCH_SIZE], guess[b : b + BATCH_SIZE], real[b : b + BATCH_SIZE])
            for b in range(0, len(pose), BATCH_SIZE)
        ]
    )
    bounds = np.cumsum([0] + [len(p) for p, _ in cut])
    return [ClipReading(name, s, errors[bounds[i] : bounds[i + 1]]) for i, (name, s, _) in enumerate(clips)]


def split_readings(ae: Autoencoder, cache: Cache, window: int) -> list[ClipReading]:
    """Readings of every clip of the familiarity split, with its own style."""
    styles = cache.meta["styles"]
    return read_clips(
        ae,
        cache.spec,
        window,
        [(c.name, styles.index(c.style), np.asarray(cache.clip_poses(c))) for c in cache.split(FAMILIARITY_SPLIT)],
    )


def percentiles(values: np.ndarray) -> dict[str, float]:
    return {f"p{q}": round(float(np.percentile(values, q)), 4) for q in FAMILIARITY_PERCENTILES}


def scale_entry(readings: list[ClipReading], cache: Cache, window: int) -> dict:
    """The manifest's `familiarity` of one model: the test split's per-clip distribution, and
    which clips and windows it was measured on (the split file by its hash; the windows follow
    from window and stride)."""
    return {
        "measure": "reconstruction error, cm per joint, body in place (root travel excluded)",
        "window": window,
        "stride": FAMILIARITY_STRIDE,
        "clips": {
            "split": FAMILIARITY_SPLIT,
            "split_hash": cache.split_hash,
            "count": len(readings),
            "windows": int(sum(len(r.window_errors_cm) for r in readings)),
        },
        "median_window_cm": percentiles(np.array([r.median_cm for r in readings])),
        "worst_window_cm": percentiles(np.array([r.worst_cm for r in readings])),
    }


def example_clip(readings: list[ClipReading], cache: Cache) -> ClipReading:
    """The browser test's clip: of the test clips of three or more windows that read within the
    middle half of both distributions, the one whose pose changes most over time, so that the
    same clip shuffled in time (the test's far-outside clip) is as unlike motion as a shuffle
    makes it; a shuffled wave, whose body hardly moves, is still a plausible pose sequence."""

    def rank(values: np.ndarray) -> np.ndarray:
        return np.argsort(np.argsort(values)) / max(len(values) - 1, 1)

    middle = (
        (np.abs(rank(np.array([r.median_cm for r in readings])) - 0.5) <= 0.25)
        & (np.abs(rank(np.array([r.worst_cm for r in readings])) - 0.5) <= 0.25)
        & np.array([len(r.window_errors_cm) >= 3 for r in readings])
    )
    clips = {c.name: c for c in cache.split(FAMILIARITY_SPLIT)}
    spread = [
        np.var(cache.clip_poses(clips[r.name])[:, ROOT_FEATURES:], axis=0).sum() if keep else -np.inf
        for r, keep in zip(readings, middle)
    ]  # rad² of the joint rotations about the clip's mean
    return readings[int(np.argmax(spread))]


def _round(values: np.ndarray) -> list[float]:
    return [float(f"{x:.7g}") for x in np.asarray(values, dtype=np.float64).ravel()]


def fixture_clips(mean_pose: np.ndarray, std_pose: np.ndarray) -> list[dict]:
    """The fixture's clips as pose vectors, rounded as stored so both languages read the same:
    the training data's mean pose with every feature swinging by half its standard deviation at
    a frequency and phase of its own (seeded). Statistics of the data, no frame of it, and near
    enough to what the models learned that their windows decode to different errors."""
    clips = []
    for seed, frames in FIXTURE_CLIPS:
        rng = np.random.default_rng(seed)
        hertz, phase = rng.uniform(0.3, 1.5, len(mean_pose)), rng.uniform(0, 2 * np.pi, len(mean_pose))
        t = np.arange(frames)[:, None] / 30.0  # [F, 1] seconds at the models' 30 fps
        poses = mean_pose + 0.5 * std_pose * np.sin(2 * np.pi * hertz * t + phase)  # [F, D]
        clips.append({"name": f"swing-seed{seed}", "frames": frames, "poses": _round(poses)})
    return clips


def reading_entry(reading: ClipReading, styles: list[str]) -> dict:
    return {
        "style": styles[reading.style],
        "window_errors_cm": _round(reading.window_errors_cm),
        "median_cm": reading.median_cm,
        "worst_cm": reading.worst_cm,
    }


def synthetic_entries(ae: Autoencoder, spec: PoseSpec, window: int, styles: list[str], clips: list[dict]) -> list[dict]:
    """The fixture clips' readings (style 0 for the conditional models)."""
    readings = read_clips(
        ae, spec, window, [(c["name"], 0, np.array(c["poses"]).reshape(c["frames"], spec.dim)) for c in clips]
    )
    return [{"clip": r.name, **reading_entry(r, styles)} for r in readings]


def model_fixture(
    ae: Autoencoder, spec: PoseSpec, window: int, example: ClipReading, styles: list[str], clips: list[dict]
) -> dict:
    """What the tests check one model against: the fixture clips' window errors, and the test
    clip the browser test reads typical, with its numbers."""
    return {
        "window": window,
        "synthetic": synthetic_entries(ae, spec, window, styles, clips),
        "test_clip": {"name": example.name, **reading_entry(example, styles)},
    }


def update_fixture(path: Path, clips: list[dict], pose_dim: int, model_id: str, model_entry: dict) -> Path:
    """Writes `model_id`'s part of the fixture, keeping the other models' (export may ship some only)."""
    doc = json.loads(path.read_text()) if path.exists() else {"models": {}}
    doc.update({"stride": FAMILIARITY_STRIDE, "pose_dim": pose_dim, "clips": clips})
    doc["models"][model_id] = model_entry
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, doc, separators=(",", ":"))
    return path


def familiarity_scale(ae: Autoencoder, model_id: str, cache: Cache, window: int, fixtures: Path) -> dict:
    """The manifest's `familiarity` for one model (`ae` in eval mode), its part of the fixture
    written into the folder `fixtures`."""
    readings = split_readings(ae, cache, window)
    spec = cache.spec
    clips = fixture_clips(np.array(cache.meta["mean_pose"]), np.array(cache.meta["std_pose"]))
    fixture = model_fixture(ae, spec, window, example_clip(readings, cache), cache.meta["styles"], clips)
    update_fixture(fixtures / FIXTURE_NAME, clips, spec.dim, model_id, fixture)
    return scale_entry(readings, cache, window)
