"""Other performers as a second test set (issue 23): clips of other-performers.tar.xz, people the
training data never saw on rigs it never saw, reconstructed by a model after reaching it through
the retargeter exactly as a user's clip does. The dataset's own test split shares performers and
sessions with training; these clips do not, so they measure what a model knows of motion rather
than of its performers.

A part of the archive (data/performers.py: test, validation, train-allowed, split by person)
becomes pose vectors as a user's BVH does: parsed, planned and retargeted onto the dataset
skeleton (retarget/corpus.py's check_clip without its judge), resampled to the dataset's frame
rate (as `prepare` and `retarget --fps` resample: data/pose.py's resample_local on the local
transforms), encoded. The archive's README says every Character Creator clip (`cmu-on-cc-rig/`)
starts with a T-pose frame, so that frame is dropped before resampling (measured, only CMU
subject 7's trials 3–12 start with one, a 25–33 cm jump of the body into frame 1; in the other
clips of the folder the dropped frame is one ordinary 60 fps frame). A clip shorter than one
window after that, or one the parser or retargeter refuses, is listed as left out.

Measures, per window of W frames every `stride` frames (full windows only, as the suite's):

- reconstruction error in cm per joint with the body in place (export/familiarity.py's
  window_errors_cm of models/drive.py's reconstruct: root travel is not counted);
- the mean-pose floor: the same error of predicting every frame as the training split's mean
  pose (suite.py's floor, in cm instead of radians), and the ratio of the two;
- means with 95 % intervals by clip (metrics.clip_bootstrap_mean: a clip's overlapping windows
  are not independent draws), overall, per archive folder and for the walks;
- the familiarity readout's verdict per clip (typical / unusual / far-outside), against the
  model's familiarity scale.

These clips carry no style label. The conditional models get the style the app's familiarity
readout gives a user's clip by default, index 0 (the panel's initial choice; the fixture's
synthetic clips use it too); DASAE decodes with its own style code, the others take none.

Numpy in, dicts out; only performer_clips reads the archive.
"""

from __future__ import annotations

import re
import tarfile
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data.bvh import parse_bvh
from ..data.dataset import Cache
from ..data.performers import PARTS, part_of, performer_of
from ..data.pose import PoseSpec, encode, resample_local
from ..data.windows import UNLABELLED_FILE
from ..errors import MotionLabError
from ..export.familiarity import (
    FAMILIARITY_STRIDE,
    cut_windows,
    read_clips,
    scale_entry,
    split_readings,
    window_errors_cm,
)
from ..models import drive
from ..models.model import Autoencoder
from ..retarget.transfer import make_plan, retarget
from .metrics import clip_bootstrap_mean

PERFORMER_STRIDE = 10  # frames between window starts: the suite's test stride (suite.TEST_STRIDE)
DEFAULT_STYLE = 0  # the style the app's readout gives an unlabelled clip (module docstring)
FOLDERS = ("cmu-on-cc-rig", "reactidle", "cmu-dance-on-daz-rig")
T_POSE_FOLDER = "cmu-on-cc-rig"  # the README: each of its clips starts with one T-pose frame
# CMU subject → its walking trials (None: every trial); see is_walk.
WALK_TRIALS: dict[int, frozenset[int] | None] = {2: frozenset({1, 2}), 7: None}
VERDICTS = ("typical", "unusual", "far-outside")  # web/src/model/familiarity.ts's names
_CMU = re.compile(r"(\d{3})_(\d{2})\.bvh")


@dataclass
class PerformerClip:
    """One archive clip on the dataset skeleton at the dataset's frame rate."""

    name: str  # the archive member, `other-performers/<folder>/<file>.bvh`
    folder: str  # the archive sub-folder: the source and rig
    performer: str | None  # performers.performer_of (None for the dance clips: unnamed dancers)
    source_frames: int  # frames in the file, at its own rate
    source_fps: float
    poses: np.ndarray  # [F, D] pose vectors

    @property
    def frames(self) -> int:
        return len(self.poses)


@dataclass(frozen=True)
class LeftOut:
    """A clip of the part that no measure sees, and why: listed, not an error."""

    name: str
    frames: int | None  # frames at the dataset's rate; None when it never got that far
    reason: str

    def to_dict(self) -> dict:
        return {"name": self.name, "frames": self.frames, "reason": self.reason}


def folder_of(member: str) -> str:
    """The archive sub-folder of a member name (`cmu-on-cc-rig` of `…/cmu-on-cc-rig/003_01.bvh`)."""
    parts = member.strip("/").split("/")
    return parts[-2] if len(parts) >= 2 else ""


WALK_CONTENTS = ("walk", "walk-turn-left", "walk-turn-right")  # the training data's contents a walk is


def is_walk(member: str) -> bool:
    """Whether a clip is a walk, the content of the archive the training data also has.

    The rule: CMU subject 7 (every trial) and CMU subject 2's trials 1 and 2, in
    `cmu-on-cc-rig/`. The archive's README names subjects only ("1, 2, 3, 5, 6, 7 (climbing,
    walking, jumping, uneven terrain, modern dance, basketball, walking)": 2 is walking and
    jumping, 7 walking). The trials are CMU's database listing, which the archive does not
    hold: 07_01–07_12 walk (07_04 slow, 07_12 brisk), 02_01–02_02 walk, 02_03 run/jog, 02_04
    on jumps, punches, bending, swordplay, washing. Checked on the retargeted clips: those walks
    move their hips 90–180 cm/s on average, 02_03 245 cm/s (a run; shorter than a window at
    30 fps anyway), subject 2's other trials 10–22 cm/s. Subject 3's walks on uneven terrain
    are not in it: the training data walks on the flat."""
    match = _CMU.fullmatch(member.split("/")[-1])
    if folder_of(member) != "cmu-on-cc-rig" or match is None:
        return False
    subject, trial = int(match[1]), int(match[2])
    if subject not in WALK_TRIALS:
        return False
    trials = WALK_TRIALS[subject]
    return trials is None or trial in trials


# --------------------------------------------------------------------------- clips


def _clip_from_file(path: Path, name: str, spec: PoseSpec, fps: float, window: int) -> PerformerClip | LeftOut:
    """One extracted member as pose vectors at `fps`, or why it is left out. Only the project's
    named refusals (MotionLabError: a malformed file, a skeleton it cannot map, non-finite
    poses) make a LeftOut; anything else is a bug and is raised."""
    folder = folder_of(name)
    try:
        source = parse_bvh(path.read_text(errors="replace"), name)
        plan = make_plan(source, spec, name)
        rotations, translations = retarget(plan, spec, source)  # [F, J, 4], [F, J, 3] at the file's rate
        if folder == T_POSE_FOLDER:
            rotations, translations = rotations[1:], translations[1:]  # the T-pose frame, not motion
        rotations, translations = resample_local(rotations, translations, source.frame_time, fps)
        if len(rotations) < window:
            reason = f"{len(rotations)} frames at {fps:g} fps, shorter than one window of {window}"
            return LeftOut(name, len(rotations), reason)
        poses, _ = encode(spec, rotations, translations)  # [F, D]
    except MotionLabError as error:
        return LeftOut(name, None, str(error))
    return PerformerClip(name, folder, performer_of(name), source.num_frames, 1.0 / source.frame_time, poses)


def performer_clips(
    archive: Path, spec: PoseSpec, part: str, fps: float, window: int, limit: int | None = None
) -> tuple[list[PerformerClip], list[LeftOut]]:
    """Every BVH of `part` of the archive (performers.part_of) through the retargeter
    onto `spec`'s skeleton at `fps`: the clips of at least one `window`, and those left out,
    both sorted by member name. The members are unpacked to a temporary folder for the read.
    A BVH the split does not place raises PerformerSplitError (a changed archive). `limit`: that
    many members only, spread evenly over the sorted names (quick runs: every folder)."""
    if part not in PARTS:
        raise ValueError(f"part {part!r}: expected one of {', '.join(PARTS)}")
    with tarfile.open(archive) as tar, tempfile.TemporaryDirectory() as tmp:
        members = []
        # One pass in the archive's order, each member unpacked as it is reached: a compressed
        # archive seeks back by decompressing again from its start, so unpacking in name order
        # after a listing takes over a minute for the real archive's validation part, not 6 s.
        for member in tar:
            if member.isfile() and member.name.endswith(".bvh") and part_of(member.name) == part:
                tar.extract(member, tmp, filter="data")
                members.append(member.name)
        names = sorted(members)
        if limit is not None:
            names = names[:: max(1, len(names) // limit)][:limit]
        read = [_clip_from_file(Path(tmp) / m, m, spec, fps, window) for m in names]
    return [r for r in read if isinstance(r, PerformerClip)], [r for r in read if isinstance(r, LeftOut)]


def write_train_allowed(archive: Path, cache: Cache, cache_dir: Path) -> dict:
    """The archive's train-allowed part (performers.PARTS), retargeted as performer_clips reads
    it, written beside the cache as windows.UNLABELLED_FILE for config.unlabelled_fraction:
    poses [N, D] float32 (clips concatenated), clip_frames [C], names [C]. Only this part is
    ever trained on; its clips carry no labels. Returns what was written, per folder."""
    clips, left_out = performer_clips(archive, cache.spec, "train-allowed", float(cache.meta["fps"]), 1)
    if not clips:
        raise MotionLabError(f"{archive}: no clip of its train-allowed part could be read")
    path = Path(cache_dir) / UNLABELLED_FILE
    np.savez(
        path,
        poses=np.concatenate([c.poses for c in clips]).astype(np.float32),  # [N, D]
        clip_frames=np.array([c.frames for c in clips], dtype=np.int64),
        names=np.array([c.name for c in clips]),
    )
    folders = {f: [c for c in clips if c.folder == f] for f in FOLDERS}
    return {
        "path": str(path),
        "clips": len(clips),
        "frames": sum(c.frames for c in clips),
        "folders": {f: {"clips": len(cs), "frames": sum(c.frames for c in cs)} for f, cs in folders.items()},
        "left_out": [lo.to_dict() for lo in left_out],
    }


# --------------------------------------------------------------------------- windows and errors


def clip_windows(clips: Sequence[PerformerClip], window: int, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Windows [N, W, D] of the clips, every `stride` frames from each clip's first frame, full
    windows only (familiarity.cut_windows of a clip at least a window long pads nothing), and
    each window's clip [N] (an index into `clips`). A clip shorter than a window gives none:
    a padded window would score the repeated last frame as motion."""
    cut = [cut_windows(c.poses, window, stride)[0] if c.frames >= window else None for c in clips]  # [n_c, W, D]
    kept = [(i, w) for i, w in enumerate(cut) if w is not None]
    if not kept:
        dim = clips[0].poses.shape[1] if clips else 0
        return np.zeros((0, window, dim)), np.zeros(0, dtype=np.int64)
    windows = np.concatenate([w for _, w in kept])  # [N, W, D]
    index = np.concatenate([np.full(len(w), i, dtype=np.int64) for i, w in kept])  # [N]
    return windows, index


def errors_cm(spec: PoseSpec, truth: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """window_errors_cm [N] of full windows, BATCH_SIZE windows at a time: the joint positions
    of a few thousand windows at once take gigabytes."""
    real = np.ones(truth.shape[:2], dtype=bool)  # [N, W]: every frame of a full window is real
    parts = [
        window_errors_cm(
            spec, truth[b : b + drive.BATCH_SIZE], guess[b : b + drive.BATCH_SIZE], real[b : b + drive.BATCH_SIZE]
        )
        for b in range(0, len(truth), drive.BATCH_SIZE)
    ]
    return np.concatenate(parts) if parts else np.zeros(0)


def reconstruction_cm(
    ae: Autoencoder, spec: PoseSpec, windows: np.ndarray, styles: np.ndarray | None = None
) -> np.ndarray:
    """[N] reconstruction error (cm per joint, body in place) of windows [N, W, D] encoded and
    decoded by drive.reconstruct. `styles` [N]: the style index each window's conditional model
    gets; None gives every window DEFAULT_STYLE, as the readout gives an unlabelled clip
    (config.style_input: one-hot kinds take it, DASAE its own code, the others nothing)."""
    if len(windows) == 0:
        return np.zeros(0)
    styles = np.full(len(windows), DEFAULT_STYLE, dtype=np.int64) if styles is None else np.asarray(styles)
    return errors_cm(spec, windows, drive.reconstruct(ae, windows, styles))


def mean_pose_floor_cm(spec: PoseSpec, mean_pose: np.ndarray, windows: np.ndarray) -> np.ndarray:
    """[N] the error (cm per joint, body in place) of predicting every frame of windows
    [N, W, D] as the training split's mean pose [D] (cache.meta["mean_pose"]): the floor a model
    must beat, suite.py's, in the same cm as reconstruction_cm. The body in place takes root
    height and travel from the window, so the floor is the mean hips tilt and joint rotations."""
    return errors_cm(spec, windows, np.broadcast_to(np.asarray(mean_pose, dtype=np.float64), windows.shape))


# --------------------------------------------------------------------------- rows


def _summary(error_cm: np.ndarray, floor_cm: np.ndarray, clip_index: np.ndarray) -> dict:
    """Means with 95 % intervals by clip of a group's windows. The ratio is each window's error
    over the group's mean floor, suite.py's ratio_to_mean_pose (the floor's own spread is not in
    its interval); None where the floor is 0 (every window the mean pose)."""
    if len(error_cm) == 0:
        return {"clips": 0, "windows": 0}
    floor = float(floor_cm.mean())
    return {
        "clips": len(np.unique(clip_index)),
        "windows": len(error_cm),
        "error_cm": clip_bootstrap_mean(error_cm, clip_index).to_dict(),
        "mean_pose_cm": clip_bootstrap_mean(floor_cm, clip_index).to_dict(),
        "ratio_to_mean_pose": clip_bootstrap_mean(error_cm / floor, clip_index).to_dict() if floor > 0 else None,
    }


def group_rows(
    clips: Sequence[PerformerClip], clip_index: np.ndarray, error_cm: np.ndarray, floor_cm: np.ndarray
) -> dict:
    """The summaries of all windows, of each archive folder's and of the walks' (is_walk), from
    per-window errors and floors [N] and each window's clip [N]. Model-free, so a caller can
    reuse one floor for every model. Each value is a mean over windows (the intervals resample
    clips), so the long idle clips of reactidle/ hold most of `overall`'s windows (about 63 %
    of the validation part's, 77 % of the test part's): the folders' rows say more."""

    def of(chosen: np.ndarray) -> dict:  # [C] bool over clips
        keep = chosen[clip_index] if len(clip_index) else np.zeros(0, dtype=bool)  # [N]
        return _summary(error_cm[keep], floor_cm[keep], clip_index[keep])

    folder = np.array([c.folder for c in clips])
    return {
        "overall": of(np.ones(len(clips), dtype=bool)),
        "folders": {f: of(folder == f) for f in FOLDERS},
        "walks": of(np.array([is_walk(c.name) for c in clips], dtype=bool)),
    }


def _clip_means(values: np.ndarray, clip_index: np.ndarray, count: int) -> list[float | None]:
    """Each clip's mean of per-window `values` [N], to 1e-3 (None for a clip with no window)."""
    return [round(float(values[clip_index == i].mean()), 3) if (clip_index == i).any() else None for i in range(count)]


def clip_list(clips: Sequence[PerformerClip], clip_index: np.ndarray, floor_cm: np.ndarray) -> list[dict]:
    """Each clip with its folder, performer, frames, windows and mean floor over its windows:
    what every model's row shares (the report lists which clips are in which part)."""
    floors = _clip_means(floor_cm, clip_index, len(clips))
    return [
        {
            "name": c.name,
            "folder": c.folder,
            "performer": c.performer,
            "walk": is_walk(c.name),
            "source_frames": c.source_frames,
            "source_fps": round(c.source_fps, 3),
            "frames": c.frames,
            "windows": int((clip_index == i).sum()),
            "mean_pose_cm": floor,
        }
        for i, (c, floor) in enumerate(zip(clips, floors))
    ]


def performer_rows(
    ae: Autoencoder,
    spec: PoseSpec,
    clips: Sequence[PerformerClip],
    left_out: Sequence[LeftOut],
    mean_pose: np.ndarray,
    window: int,
    stride: int = PERFORMER_STRIDE,
    style: int = DEFAULT_STYLE,
    floor_cm: np.ndarray | None = None,
) -> dict:
    """One model's row on a part's clips: reconstruction error, mean-pose floor and their ratio
    (overall, per folder, walks: group_rows), each clip's mean error and the left-out clips. `floor_cm`: the
    windows' mean_pose_floor_cm when the caller has it (the same for every model)."""
    windows, index = clip_windows(clips, window, stride)
    error = reconstruction_cm(ae, spec, windows, np.full(len(windows), style, dtype=np.int64))
    floor = mean_pose_floor_cm(spec, mean_pose, windows) if floor_cm is None else np.asarray(floor_cm)
    if floor.shape != error.shape:
        raise ValueError(f"floor_cm of shape {floor.shape} for {len(error)} windows")
    return {
        "measure": "reconstruction error, cm per joint, body in place (root travel excluded)",
        "window": window,
        "stride": stride,
        "style": style,
        **group_rows(clips, index, error, floor),
        "clip_error_cm": dict(zip((c.name for c in clips), _clip_means(error, index, len(clips)))),
        "left_out": [lo.to_dict() for lo in left_out],
    }


# --------------------------------------------------------------------------- familiarity


def model_scale(ae: Autoencoder, cache: Cache, window: int) -> dict:
    """The model's familiarity scale as the export computes it for the manifest (its test
    split's per-clip percentiles: familiarity.scale_entry of split_readings); a shipped model's
    manifest entry holds the same under `familiarity`."""
    return scale_entry(split_readings(ae, cache, window), cache, window)


def familiarity_verdict(median_cm: float, worst_cm: float, scale: dict) -> str:
    """The readout's verdict on a clip (web/src/model/familiarity.ts, the only other place it is
    written): each of its median and worst window placed against the scale's percentiles of the
    same (typical ≤ p90 < unusual ≤ p99 < far-outside); the further out of the two."""

    def place(value: float, p: dict) -> int:
        return 0 if value <= p["p90"] else 1 if value <= p["p99"] else 2

    return VERDICTS[max(place(median_cm, scale["median_window_cm"]), place(worst_cm, scale["worst_window_cm"]))]


def _shares(verdicts: list[str]) -> dict:
    counts = {v: verdicts.count(v) for v in VERDICTS}
    return {
        "clips": len(verdicts),
        "counts": counts,
        "shares": {v: n / len(verdicts) if verdicts else None for v, n in counts.items()},
    }


def familiarity_distribution(
    ae: Autoencoder, spec: PoseSpec, clips: Sequence[PerformerClip], scale: dict, style: int = DEFAULT_STYLE
) -> dict:
    """The share of clips (the readout reads clips, not windows) the familiarity readout calls
    typical / unusual / far-outside, overall and per folder, with each clip's reading. Each clip
    is read as the app reads a user's (familiarity.read_clips: its windows every
    FAMILIARITY_STRIDE frames, with style `style`), against `scale` (model_scale, or the
    manifest's `familiarity` of the model), whose window it takes."""
    if scale.get("stride", FAMILIARITY_STRIDE) != FAMILIARITY_STRIDE:
        raise ValueError(
            f"a scale measured every {scale['stride']} frames; the readout cuts every {FAMILIARITY_STRIDE}"
        )
    readings = read_clips(ae, spec, scale["window"], [(c.name, style, c.poses) for c in clips]) if clips else []
    verdicts = [familiarity_verdict(r.median_cm, r.worst_cm, scale) for r in readings]
    return {
        "unit": "clips",
        "window": scale["window"],
        "stride": FAMILIARITY_STRIDE,
        "style": style,
        "scale": {k: scale[k] for k in ("median_window_cm", "worst_window_cm")},
        "overall": _shares(verdicts),
        "folders": {f: _shares([v for v, c in zip(verdicts, clips) if c.folder == f]) for f in FOLDERS},
        "clips": {
            r.name: {"median_cm": round(r.median_cm, 3), "worst_cm": round(r.worst_cm, 3), "verdict": v}
            for r, v in zip(readings, verdicts)
        },
    }
