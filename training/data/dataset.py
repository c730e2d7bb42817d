"""Dataset preparation: BVH clips → pose-vector cache + clip-level split file.

`prepare` reads a directory of BVH files (recursively) or a .tar/.tar.xz archive of
one, takes labels from Bandai-Namco file names (`dataset-2_{content}_{style}_{id}.bvh`)
cross-checked with the JSON beside each clip, splits clips (never windows) stratified
by (content, style) with a fixed seed, fits the reference rotations on the training
split only, and writes:

  <out>/poses.npy   [N_frames, D] float32, clips concatenated
  <out>/clips.json  per clip (a `Clip`): name, content, style, split, start, frames, root0, frame_time
  <out>/meta.json   representation, skeleton, reference rotations, labels, fps, skipped files
  <out>/split.json  the split (seed, fractions, clip names per split), read by every later step;
                    its sha256 (`split_hash`) is recorded in every checkpoint trained on it
"""

from __future__ import annotations

import hashlib
import json
import os
import tarfile
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..errors import MotionLabError
from ..jsonio import json_text
from ..retarget.source import upright_dataset_clip
from .bvh import Bvh, BvhError, parse_bvh
from .pose import (
    POSE_REPRESENTATION,
    QUATERNION_ORDER,
    PoseSpec,
    encode,
    fit_reference,
    fold_root,
    max_reference_angle,
    resample_local,
)
from .skeleton import Skeleton, skeleton_mismatch

CACHE_FORMAT = "motion-lab-cache"
CACHE_VERSION = 1
SPLITS = ("train", "val", "test")


class DatasetError(MotionLabError):
    """The dataset given to `prepare` cannot be read."""


class CacheError(MotionLabError):
    """A prepared cache is missing, of another version, or not the one a checkpoint was trained on."""


@dataclass(frozen=True)
class Clip:
    """One clip of the cache, as clips.json holds it."""

    name: str  # file name, e.g. dataset-2_walk_normal_001.bvh
    content: str
    style: str
    split: str  # "train", "val" or "test"
    start: int  # first row in poses.npy
    frames: int
    root0: tuple[float, float, float]  # planar root position and heading of frame 0 (pose.encode)
    frame_time: float  # seconds

    @classmethod
    def from_json(cls, data: dict) -> Clip:
        return cls(**{**data, "root0": tuple(data["root0"])})


@dataclass
class ClipSource:
    name: str  # file name without folders, e.g. dataset-2_walk_normal_001.bvh
    text: str
    labels_json: dict | None


@dataclass
class SplitConfig:
    seed: int = 2018
    test_fraction: float = 0.20  # thesis §8.1.1 holds out 20 % for test
    val_fraction: float = 0.10
    # A leave-family-out fold (eval.folds): every clip of these contents goes to test, so the
    # reference rotations and the normalisation are fitted without them; the other clips
    # keep the split they have without the fold.
    held_out_contents: tuple[str, ...] = ()


# The evaluation suite's leave-family-out folds: name -> the contents each holds out.
FOLDS = {
    "fold-a-wave": ("wave-both-hands", "wave-left-hand", "wave-right-hand"),
    "fold-b-raise-up": ("raise-up-both-hands", "raise-up-left-hand", "raise-up-right-hand"),
    "fold-c-run": ("run",),
}
# The fold training recipes are chosen on (models/shipped.py): none of the evaluation's.
SELECTION_FOLDS = {
    "fold-d-walk-turn": ("walk-turn-left", "walk-turn-right"),
}


@dataclass
class Skipped:
    name: str
    reason: str


@dataclass
class PrepareReport:
    clips: list[Clip]
    contents: list[str]
    styles: list[str]
    skipped: list[Skipped] = field(default_factory=list)
    max_reference_angle_deg: float = 0.0
    seconds: float = 0.0
    split_hash: str = ""


def require_source(data: Path) -> None:
    if not data.exists():
        raise DatasetError(f"{data}: no such folder or archive")
    if not data.is_dir() and not tarfile.is_tarfile(data):
        raise DatasetError(f"{data}: neither a folder nor a tar archive")


def iter_sources(data: Path) -> Iterator[ClipSource]:
    """BVH clips (with their label JSON when present) from a folder or a tar archive."""
    require_source(data)
    if data.is_dir():
        for path in sorted(data.rglob("*.bvh")):
            json_path = path.with_suffix(".json")
            labels_json = _read_labels_json(json_path.read_text()) if json_path.exists() else None
            yield ClipSource(path.name, path.read_text(errors="replace"), labels_json)
        return
    pending: dict[str, ClipSource] = {}
    labels: dict[str, dict | None] = {}
    with tarfile.open(data, mode="r:*") as archive:
        for member in archive:  # streamed: the archive is read once, in order
            if not member.isfile():
                continue
            stem, ext = os.path.splitext(member.name)
            if ext == ".json" and "/data/" not in f"/{member.name}":
                continue  # label JSONs sit beside the clips; other JSON is not ours
            if ext not in (".bvh", ".json"):
                continue
            extracted = archive.extractfile(member)
            assert extracted is not None  # a regular file (member.isfile())
            raw = extracted.read().decode("utf-8", errors="replace")
            if ext == ".json":
                labels[stem] = _read_labels_json(raw)
                if stem in pending:
                    source = pending.pop(stem)
                    source.labels_json = labels[stem]
                    yield source
            elif stem in labels:
                yield ClipSource(os.path.basename(member.name), raw, labels[stem])
            else:
                pending[stem] = ClipSource(os.path.basename(member.name), raw, None)
    yield from pending.values()


def _read_labels_json(text: str) -> dict | None:
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        return None
    return data if isinstance(data, dict) else None


def read_label_names(data: Path) -> tuple[list[str], list[str]] | None:
    """(contents, styles) from cfg/content_label.txt and cfg/style_label.txt, prefix stripped."""

    def clean(text: str) -> list[str]:
        return [line.strip().removeprefix("dataset-2_") for line in text.splitlines() if line.strip()]

    wanted: dict[str, str | None] = {"content_label.txt": None, "style_label.txt": None}
    if data.is_dir():
        for name in wanted:
            hits = sorted(data.rglob(name))
            wanted[name] = hits[0].read_text() if hits else None
    else:
        with tarfile.open(data, mode="r:*") as archive:
            for member in archive:
                base = os.path.basename(member.name)
                if base in wanted and member.isfile():
                    extracted = archive.extractfile(member)
                    assert extracted is not None  # a regular file (member.isfile())
                    wanted[base] = extracted.read().decode()
    contents, styles = wanted["content_label.txt"], wanted["style_label.txt"]
    if contents is None or styles is None:
        return None
    return clean(contents), clean(styles)


def labels_from_name(name: str) -> tuple[str, str, str]:
    """('walk-turn-left', 'elderly', '003') from dataset-2_walk-turn-left_elderly_003.bvh."""
    stem = name.removesuffix(".bvh").removeprefix("dataset-2_")
    parts = stem.rsplit("_", 2)
    if len(parts) != 3:
        raise ValueError("file name is not <content>_<style>_<id>.bvh")
    return parts[0], parts[1], parts[2]


def split_clips(keys: list[tuple[str, str]], config: SplitConfig) -> list[str]:
    """Split name per clip, stratified by (content, style) key, deterministic for a seed."""
    rng = np.random.default_rng(config.seed)
    split = ["train"] * len(keys)
    strata: dict[tuple[str, str], list[int]] = {}
    for i, key in enumerate(keys):
        strata.setdefault(key, []).append(i)
    for key in sorted(strata):
        members = strata[key]
        order = rng.permutation(len(members))
        n = len(members)
        n_test = int(np.ceil(config.test_fraction * n)) if n >= 2 else 0
        n_val = int(np.ceil(config.val_fraction * n)) if n >= 3 else 0
        for rank, k in enumerate(order):
            held_out = key[0] in config.held_out_contents
            split[members[k]] = "test" if held_out or rank < n_test else "val" if rank < n_test + n_val else "train"
    return split


def _majority_skeleton(parsed: list[tuple[ClipSource, Bvh]]) -> Skeleton:
    signature = Counter(
        (
            tuple(b.names),
            tuple(b.parents.tolist()),
            tuple(map(tuple, b.channels)),
            tuple(np.round(b.offsets[2:], 3).ravel().tolist()),
        )
        for _, b in parsed
    )
    best = signature.most_common(1)[0][0]
    for _, b in parsed:
        if tuple(b.names) == best[0] and tuple(np.round(b.offsets[2:], 3).ravel().tolist()) == best[3]:
            return Skeleton.from_bvh(b)
    raise AssertionError("unreachable")


def prepare(
    data: Path,
    out: Path,
    config: SplitConfig = SplitConfig(),
    quiet: bool = False,
    up: str | None = None,
    units: str | None = None,
) -> PrepareReport:
    """`up`, `units`: every clip's up axis and unit, instead of detecting each clip's."""
    start_time = time.time()
    require_source(data)
    label_names = read_label_names(data)
    parsed: list[tuple[ClipSource, Bvh]] = []
    skipped: list[Skipped] = []
    total_hint = 2902 if "bandai" in data.name.lower() else None
    for source in tqdm(iter_sources(data), desc="reading BVH", unit="clip", total=total_hint, disable=quiet):
        try:
            parsed.append((source, parse_bvh(source.text, source.name)))
        except BvhError as error:
            skipped.append(
                Skipped(source.name, error.reason if error.line is None else f"line {error.line}: {error.reason}")
            )
    if not parsed:
        raise DatasetError(f"{data}: no readable BVH clips ({len(skipped)} skipped)")
    skeleton = _majority_skeleton(parsed)

    kept: list[tuple[ClipSource, Bvh, str, str]] = []
    for source, bvh in parsed:
        reason = skeleton_mismatch(skeleton, bvh)
        if reason is None and bvh.num_frames < 2:
            reason = "fewer than 2 frames"
        try:
            content, style, _ = labels_from_name(source.name)
        except ValueError as error:
            reason = reason or str(error)
        if reason is None and source.labels_json is not None and label_names is not None:
            j = source.labels_json
            try:
                if label_names[0][j["content"]] != content or label_names[1][j["style"]] != style:
                    reason = f"labels in the JSON ({label_names[0][j['content']]}, {label_names[1][j['style']]}) disagree with the file name"
            except (KeyError, IndexError, TypeError):
                reason = "label JSON has no valid content/style indices"
        if reason is not None:
            skipped.append(Skipped(source.name, reason))
            continue
        kept.append((source, bvh, content, style))
    kept.sort(key=lambda item: item[0].name)

    contents = label_names[0] if label_names else sorted({k[2] for k in kept})
    styles = label_names[1] if label_names else sorted({k[3] for k in kept})
    unknown = sorted(set(config.held_out_contents) - set(contents))
    if unknown:
        raise DatasetError(f"{data}: held-out content(s) {unknown} are not in the dataset ({', '.join(contents)})")
    splits = split_clips([(c, s) for _, _, c, s in kept], config)

    fps = round(1.0 / float(np.median([bvh.frame_time for _, bvh, _, _ in kept])))
    local = [
        _clip_local(skeleton, bvh, fps, up, units)
        for _, bvh, _, _ in tqdm(kept, desc="rotations", unit="clip", disable=quiet)
    ]
    reference = fit_reference(skeleton, [rot for (rot, _), split in zip(local, splits) if split == "train"])
    spec = PoseSpec(skeleton, reference)

    clips: list[Clip] = []
    blocks: list[np.ndarray] = []
    start = 0
    worst_angle = 0.0
    for (source, bvh, content, style), (rot, trans), split in zip(kept, local, splits):
        poses, root0 = encode(spec, rot, trans)
        worst_angle = max(worst_angle, max_reference_angle(spec, poses))
        blocks.append(poses.astype(np.float32))
        clips.append(
            Clip(
                source.name,
                content,
                style,
                split,
                start,
                int(poses.shape[0]),
                tuple(root0.tolist()),
                bvh.frame_time if abs(bvh.frame_time * fps - 1.0) < 1e-3 else 1.0 / fps,
            )
        )
        start += poses.shape[0]
    all_poses = np.concatenate(blocks, axis=0)
    train_rows = np.concatenate([all_poses[c.start : c.start + c.frames] for c in clips if c.split == "train"])

    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "poses.npy", all_poses)
    meta = {
        "format": CACHE_FORMAT,
        "version": CACHE_VERSION,
        "representation": POSE_REPRESENTATION,
        "quaternion_order": QUATERNION_ORDER,
        "dim": spec.dim,
        "fps": fps,
        "source": str(data.name),
        "contents": contents,
        "styles": styles,
        "skeleton": skeleton.to_json(),
        "reference_rotations": reference.tolist(),
        "mean_pose": train_rows.mean(axis=0).astype(np.float64).tolist(),
        "std_pose": train_rows.std(axis=0).astype(np.float64).tolist(),
        "min_pose": train_rows.min(axis=0).astype(np.float64).tolist(),
        "max_pose": train_rows.max(axis=0).astype(np.float64).tolist(),
        "max_reference_angle_deg": float(np.degrees(worst_angle)),
        "skipped": [{"name": s.name, "reason": s.reason} for s in skipped],
    }
    _write_json(out / "meta.json", meta)
    _write_json(out / "clips.json", [asdict(c) for c in clips])
    _write_json(
        out / "split.json",
        {
            "seed": config.seed,
            "test_fraction": config.test_fraction,
            "val_fraction": config.val_fraction,
            "stratified_by": ["content", "style"],
            **({"held_out_contents": list(config.held_out_contents)} if config.held_out_contents else {}),
            **{name: [c.name for c in clips if c.split == name] for name in SPLITS},
        },
    )
    return PrepareReport(
        clips, contents, styles, skipped, float(np.degrees(worst_angle)), time.time() - start_time, split_hash(out)
    )


def _clip_local(
    skeleton: Skeleton, bvh: Bvh, fps: int, up: str | None, units: str | None
) -> tuple[np.ndarray, np.ndarray]:
    """A kept clip's local transforms as the pose vectors read them: y up in centimetres (a z-up
    file in metres is turned and scaled, retarget/source.py), joint_Root's motion folded into
    Hips, at the dataset's frame rate (a 60 or 120 fps clip is resampled)."""
    upright, _ = upright_dataset_clip(bvh, up, units)
    rotations, translations = fold_root(skeleton.parents, upright.rotations, upright.translations)
    return resample_local(rotations, translations, bvh.frame_time, fps)


def split_hash(cache_dir: Path) -> str:
    """sha256 of the cache's split.json: which clips are train, val and test. Every checkpoint
    records the hash of the split it was trained on."""
    path = cache_dir / "split.json"
    if not path.exists():
        raise CacheError(f"{cache_dir}: no split.json; run `python -m training prepare`")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json_text(data, str(path), indent=1))
    tmp.replace(path)


def report_document(report: PrepareReport, source: str) -> dict:
    """The prepare report as docs/results/dataset.json holds it: clips per content × style, per
    split, the largest rotation from the reference, skipped files, time and the split's hash."""
    counts = Counter((c.content, c.style) for c in report.clips)
    total = max(len(report.clips), 1)
    splits = {}
    for name in SPLITS:
        members = [c for c in report.clips if c.split == name]
        splits[name] = {
            "clips": len(members),
            "frames": sum(c.frames for c in members),
            "share": round(len(members) / total, 3),
        }
    return {
        "source": source,
        "contents": report.contents,
        "styles": report.styles,
        "counts": {c: {s: counts[(c, s)] for s in report.styles} for c in report.contents},
        "splits": splits,
        "largest_rotation_deg": round(report.max_reference_angle_deg, 1),
        "skipped": [{"file": s.name, "reason": s.reason} for s in report.skipped],
        "seconds": round(report.seconds, 1),
        "clips": len(report.clips),
        "split_hash": report.split_hash,
    }


def format_report(doc: dict) -> str:
    """report_document as text: counts per content × style and per split, then every skipped
    file with its reason."""
    contents, styles, counts = doc["contents"], doc["styles"], doc["counts"]
    width = max(len(c) for c in contents) + 2
    lines = ["clips per content × style", " " * width + " ".join(f"{s[:9]:>9}" for s in styles) + f" {'total':>7}"]
    for content in contents:
        row = [counts[content][s] for s in styles]
        lines.append(f"{content:<{width}}" + " ".join(f"{n:>9}" for n in row) + f" {sum(row):>7}")
    lines.append(
        f"{'total':<{width}}"
        + " ".join(f"{sum(counts[c][s] for c in contents):>9}" for s in styles)
        + f" {doc['clips']:>7}"
    )
    lines += ["", "split   clips  share   frames"]
    for name, split in doc["splits"].items():
        lines.append(f"{name:<6} {split['clips']:>6}  {100 * split['share']:4.1f} % {split['frames']:>8}")
    lines += [
        "",
        f"largest rotation from the reference: {doc['largest_rotation_deg']:.1f}° (exp-map is continuous below 180°)",
        f"skipped {len(doc['skipped'])} file(s)" + (":" if doc["skipped"] else ""),
    ]
    lines += [f"  {s['file']}: {s['reason']}" for s in doc["skipped"]]
    return "\n".join(lines)


@dataclass
class Cache:
    """A prepared dataset, as every later step reads it."""

    path: Path
    meta: dict
    clips: list[Clip]
    poses: np.ndarray  # [N_frames, D] float32

    @property
    def spec(self) -> PoseSpec:
        return PoseSpec(Skeleton.from_json(self.meta["skeleton"]), np.array(self.meta["reference_rotations"]))

    @property
    def split_file(self) -> Path:
        return self.path / "split.json"

    @property
    def split_hash(self) -> str:
        return split_hash(self.path)

    def clip_poses(self, clip: Clip) -> np.ndarray:
        return self.poses[clip.start : clip.start + clip.frames]  # [F, D]

    def split(self, name: str) -> list[Clip]:
        return [c for c in self.clips if c.split == name]


def load_cache(path: Path) -> Cache:
    meta_path = path / "meta.json"
    if not meta_path.exists():
        raise CacheError(f"{path}: not a prepared cache (no meta.json); run `python -m training prepare`")
    meta = json.loads(meta_path.read_text())
    if meta.get("format") != CACHE_FORMAT or meta.get("version") != CACHE_VERSION:
        raise CacheError(
            f"{meta_path}: cache format {meta.get('format')!r} v{meta.get('version')!r}, "
            f"expected {CACHE_FORMAT!r} v{CACHE_VERSION}; re-run prepare"
        )
    if meta.get("representation") != POSE_REPRESENTATION:
        raise CacheError(
            f"{meta_path}: pose representation {meta.get('representation')!r}, expected "
            f"{POSE_REPRESENTATION!r}; re-run prepare"
        )
    clips = [Clip.from_json(c) for c in json.loads((path / "clips.json").read_text())]
    poses = np.load(path / "poses.npy", mmap_mode="r")
    if poses.ndim != 2 or poses.shape[1] != meta["dim"]:
        raise CacheError(f"{path / 'poses.npy'}: shape {poses.shape}, expected [N, {meta['dim']}]")
    return Cache(path, meta, clips, np.asarray(poses))
