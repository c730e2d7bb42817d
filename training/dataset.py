"""Dataset preparation: BVH clips → pose-vector cache + clip-level split file.

`prepare` reads a directory of BVH files (recursively) or a .tar/.tar.xz archive of
one, takes labels from Bandai-Namco file names (`dataset-2_{content}_{style}_{id}.bvh`)
cross-checked with the JSON beside each clip, splits clips (never windows) stratified
by (content, style) with a fixed seed, fits the reference rotations on the training
split only, and writes:

  <out>/poses.npy   [N_frames, D] float32, clips concatenated
  <out>/clips.json  per clip: name, content, style, split, start, frames, root0
  <out>/meta.json   representation, skeleton, reference rotations, labels, fps, skipped files
  <out>/split.json  the split (seed, fractions, clip names per split), read by every later step
"""
from __future__ import annotations

import io
import json
import os
import tarfile
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
from tqdm import tqdm

from .bvh import Bvh, BvhError, parse_bvh
from .pose import (POSE_REPRESENTATION, QUATERNION_ORDER, PoseSpec, bvh_to_local, encode, fit_reference,
                   max_reference_angle)
from .skeleton import Skeleton, skeleton_mismatch

CACHE_FORMAT = "motion-lab-cache"
CACHE_VERSION = 1
SPLITS = ("train", "val", "test")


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


@dataclass
class Skipped:
    name: str
    reason: str


@dataclass
class PrepareReport:
    clips: list[dict]
    skipped: list[Skipped] = field(default_factory=list)
    max_reference_angle_deg: float = 0.0


def iter_sources(data: Path) -> Iterator[ClipSource]:
    """BVH clips (with their label JSON when present) from a folder or a tar archive."""
    if data.is_dir():
        for path in sorted(data.rglob("*.bvh")):
            json_path = path.with_suffix(".json")
            labels = _read_labels_json(json_path.read_text()) if json_path.exists() else None
            yield ClipSource(path.name, path.read_text(errors="replace"), labels)
        return
    if not tarfile.is_tarfile(data):
        raise SystemExit(f"{data}: neither a folder nor a tar archive")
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
            raw = archive.extractfile(member).read().decode("utf-8", errors="replace")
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

    wanted = {"content_label.txt": None, "style_label.txt": None}
    if data.is_dir():
        for name in wanted:
            hits = sorted(data.rglob(name))
            wanted[name] = hits[0].read_text() if hits else None
    else:
        with tarfile.open(data, mode="r:*") as archive:
            for member in archive:
                base = os.path.basename(member.name)
                if base in wanted and member.isfile():
                    wanted[base] = archive.extractfile(member).read().decode()
    if None in wanted.values():
        return None
    return clean(wanted["content_label.txt"]), clean(wanted["style_label.txt"])


def labels_from_name(name: str) -> tuple[str, str, str]:
    """('walk-turn-left', 'elderly', '003') from dataset-2_walk-turn-left_elderly_003.bvh."""
    stem = name.removesuffix(".bvh").removeprefix("dataset-2_")
    parts = stem.rsplit("_", 2)
    if len(parts) != 3:
        raise ValueError(f"file name is not <content>_<style>_<id>.bvh")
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
            split[members[k]] = "test" if rank < n_test else "val" if rank < n_test + n_val else "train"
    return split


def _majority_skeleton(parsed: list[tuple[ClipSource, Bvh]]) -> Skeleton:
    signature = Counter((tuple(b.names), tuple(b.parents.tolist()), tuple(map(tuple, b.channels)),
                         tuple(np.round(b.offsets[2:], 3).ravel().tolist())) for _, b in parsed)
    best = signature.most_common(1)[0][0]
    for _, b in parsed:
        if tuple(b.names) == best[0] and tuple(np.round(b.offsets[2:], 3).ravel().tolist()) == best[3]:
            return Skeleton.from_bvh(b)
    raise AssertionError("unreachable")


def prepare(data: Path, out: Path, config: SplitConfig = SplitConfig(), quiet: bool = False) -> PrepareReport:
    label_names = read_label_names(data)
    parsed: list[tuple[ClipSource, Bvh]] = []
    skipped: list[Skipped] = []
    total_hint = 2902 if "bandai" in data.name.lower() else None
    for source in tqdm(iter_sources(data), desc="reading BVH", unit="clip", total=total_hint, disable=quiet):
        try:
            parsed.append((source, parse_bvh(source.text, source.name)))
        except BvhError as error:
            skipped.append(Skipped(source.name, error.reason if error.line is None else f"line {error.line}: {error.reason}"))
    if not parsed:
        raise SystemExit(f"{data}: no readable BVH clips ({len(skipped)} skipped)")
    skeleton = _majority_skeleton(parsed)

    kept: list[tuple[ClipSource, Bvh, str, str]] = []
    for source, bvh in parsed:
        reason = skeleton_mismatch(skeleton, bvh)
        if reason is None and bvh.num_frames < 2:
            reason = "fewer than 2 frames"
        if reason is None and np.abs(bvh.motion[:, :6]).max() > 1e-6:
            reason = "joint_Root channels are not zero"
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
    splits = split_clips([(c, s) for _, _, c, s in kept], config)

    local = [bvh_to_local(bvh) for _, bvh, _, _ in tqdm(kept, desc="rotations", unit="clip", disable=quiet)]
    reference = fit_reference(skeleton, [rot for (rot, _), split in zip(local, splits) if split == "train"])
    spec = PoseSpec(skeleton, reference)

    clips: list[dict] = []
    blocks: list[np.ndarray] = []
    start = 0
    worst_angle = 0.0
    for (source, bvh, content, style), (rot, trans), split in zip(kept, local, splits):
        poses, root0 = encode(spec, rot, trans)
        worst_angle = max(worst_angle, max_reference_angle(spec, poses))
        blocks.append(poses.astype(np.float32))
        clips.append({"name": source.name, "content": content, "style": style, "split": split,
                      "start": start, "frames": int(poses.shape[0]), "root0": root0.tolist(),
                      "frame_time": bvh.frame_time})
        start += poses.shape[0]
    all_poses = np.concatenate(blocks, axis=0)
    train_rows = np.concatenate([all_poses[c["start"]:c["start"] + c["frames"]] for c in clips if c["split"] == "train"])

    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "poses.npy", all_poses)
    meta = {
        "format": CACHE_FORMAT, "version": CACHE_VERSION,
        "representation": POSE_REPRESENTATION, "quaternion_order": QUATERNION_ORDER,
        "dim": spec.dim, "fps": round(1.0 / float(np.median([c["frame_time"] for c in clips]))),
        "source": str(data.name), "contents": contents, "styles": styles,
        "skeleton": skeleton.to_json(), "reference_rotations": reference.tolist(),
        "mean_pose": train_rows.mean(axis=0).astype(np.float64).tolist(),
        "std_pose": train_rows.std(axis=0).astype(np.float64).tolist(),
        "min_pose": train_rows.min(axis=0).astype(np.float64).tolist(),
        "max_pose": train_rows.max(axis=0).astype(np.float64).tolist(),
        "max_reference_angle_deg": float(np.degrees(worst_angle)),
        "skipped": [{"name": s.name, "reason": s.reason} for s in skipped],
    }
    _write_json(out / "meta.json", meta)
    _write_json(out / "clips.json", clips)
    _write_json(out / "split.json", {
        "seed": config.seed, "test_fraction": config.test_fraction, "val_fraction": config.val_fraction,
        "stratified_by": ["content", "style"],
        **{name: [c["name"] for c in clips if c["split"] == name] for name in SPLITS},
    })
    return PrepareReport(clips, skipped, float(np.degrees(worst_angle)))


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)


def format_report(report: PrepareReport, contents: list[str], styles: list[str]) -> str:
    """Counts per content × style and per split, then every skipped file with its reason."""
    lines = []
    table = Counter((c["content"], c["style"]) for c in report.clips)
    width = max(len(c) for c in contents) + 2
    lines.append("clips per content × style")
    lines.append(" " * width + " ".join(f"{s[:9]:>9}" for s in styles) + f" {'total':>7}")
    for content in contents:
        row = [table[(content, s)] for s in styles]
        lines.append(f"{content:<{width}}" + " ".join(f"{n:>9}" for n in row) + f" {sum(row):>7}")
    lines.append(f"{'total':<{width}}" + " ".join(f"{sum(table[(c, s)] for c in contents):>9}" for s in styles)
                 + f" {len(report.clips):>7}")
    lines.append("")
    frames = Counter()
    counts = Counter()
    for c in report.clips:
        counts[c["split"]] += 1
        frames[c["split"]] += c["frames"]
    total = max(len(report.clips), 1)
    lines.append("split   clips  share   frames")
    for name in SPLITS:
        lines.append(f"{name:<6} {counts[name]:>6}  {100 * counts[name] / total:4.1f} % {frames[name]:>8}")
    lines.append("")
    lines.append(f"largest rotation from the reference: {report.max_reference_angle_deg:.1f}° (exp-map is continuous below 180°)")
    lines.append(f"skipped {len(report.skipped)} file(s)" + (":" if report.skipped else ""))
    for s in report.skipped:
        lines.append(f"  {s.name}: {s.reason}")
    return "\n".join(lines)


class CacheError(ValueError):
    pass


@dataclass
class Cache:
    """A prepared dataset, as every later step reads it."""
    path: Path
    meta: dict
    clips: list[dict]
    poses: np.ndarray  # [N_frames, D] float32

    @property
    def spec(self) -> PoseSpec:
        return PoseSpec(Skeleton.from_json(self.meta["skeleton"]), np.array(self.meta["reference_rotations"]))

    def clip_poses(self, clip: dict) -> np.ndarray:
        return self.poses[clip["start"]:clip["start"] + clip["frames"]]  # [F, D]

    def split(self, name: str) -> list[dict]:
        return [c for c in self.clips if c["split"] == name]


def load_cache(path: Path) -> Cache:
    meta_path = path / "meta.json"
    if not meta_path.exists():
        raise CacheError(f"{path}: not a prepared cache (no meta.json); run `python -m training prepare`")
    meta = json.loads(meta_path.read_text())
    if meta.get("format") != CACHE_FORMAT or meta.get("version") != CACHE_VERSION:
        raise CacheError(f"{meta_path}: cache format {meta.get('format')!r} v{meta.get('version')!r}, "
                         f"expected {CACHE_FORMAT!r} v{CACHE_VERSION}; re-run prepare")
    if meta.get("representation") != POSE_REPRESENTATION:
        raise CacheError(f"{meta_path}: pose representation {meta.get('representation')!r}, expected "
                         f"{POSE_REPRESENTATION!r}; re-run prepare")
    clips = json.loads((path / "clips.json").read_text())
    poses = np.load(path / "poses.npy", mmap_mode="r")
    if poses.ndim != 2 or poses.shape[1] != meta["dim"]:
        raise CacheError(f"{path / 'poses.npy'}: shape {poses.shape}, expected [N, {meta['dim']}]")
    return Cache(path, meta, clips, np.asarray(poses))
