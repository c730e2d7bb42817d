"""Fixed-length training windows cut from the prepared cache.

A window never straddles clips. Clips shorter than the window (the shortest has 19
frames) are kept: the window repeats the clip's last frame to full length and a mask
marks the real frames, so losses ignore the padding (we chose masking over dropping
them because they are the raise-up clips' fastest performances).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .dataset import Cache, CacheError, Clip

# The label of a window with no content or style (other performers' motion, issue 24): torch's
# cross_entropy ignores it by default (ignore_index), so a labelled loss skips those windows.
UNLABELLED = -100
# Other performers' clips (the other-performers archive's train-allowed part) as the training
# data's pose vectors, written beside the cache by `python -m training prepare-performers`.
UNLABELLED_FILE = "train-allowed.npz"


@dataclass
class WindowSet:
    poses: torch.Tensor  # [N_frames, D] float32, the whole cache
    clip_start: np.ndarray  # [C] first row of each clip
    clip_frames: np.ndarray  # [C]
    content: np.ndarray  # [C] content index
    style: np.ndarray  # [C] style index
    clip_names: list[str]

    @classmethod
    def from_cache(cls, cache: Cache, split: str | tuple[str, ...]) -> WindowSet:
        splits = (split,) if isinstance(split, str) else split
        return cls.from_clips(cache, [c for c in cache.clips if c.split in splits])

    @classmethod
    def from_clips(cls, cache: Cache, clips: list[Clip]) -> WindowSet:
        contents, styles = cache.meta["contents"], cache.meta["styles"]
        return cls(
            torch.from_numpy(np.array(cache.poses, dtype=np.float32)),  # a private, writable copy
            np.array([c.start for c in clips]),
            np.array([c.frames for c in clips]),
            np.array([contents.index(c.content) for c in clips]),
            np.array([styles.index(c.style) for c in clips]),
            [c.name for c in clips],
        )

    @classmethod
    def unlabelled(cls, cache_dir: Path, dim: int) -> WindowSet:
        """The clips of <cache>/train-allowed.npz (poses [N, D], clip_frames [C], names [C]),
        every label UNLABELLED."""
        path = Path(cache_dir) / UNLABELLED_FILE
        if not path.exists():
            raise CacheError(
                f"{path}: no other performers' clips beside the cache (unlabelled_fraction > 0 trains on "
                f"them): python -m training prepare-performers --data {cache_dir} --performers <archive>"
            )
        with np.load(path) as data:
            poses, frames, names = data["poses"], data["clip_frames"], [str(n) for n in data["names"]]
        if poses.ndim != 2 or poses.shape[1] != dim or int(frames.sum()) != len(poses):
            raise CacheError(
                f"{path}: poses {poses.shape} with {int(frames.sum())} frames listed do not fit this cache's "
                f"{dim}-D poses; write it again with prepare-performers"
            )
        none = np.full(len(frames), UNLABELLED)
        starts = np.concatenate([[0], np.cumsum(frames)[:-1]]).astype(np.int64)
        return cls(torch.from_numpy(poses.astype(np.float32)), starts, frames.astype(np.int64), none, none, names)

    def starts(self, window: int, stride: int, rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(clip index, offset in clip) of every window; a random phase per clip when rng is given."""
        clip_ids, offsets = [], []
        for c, frames in enumerate(self.clip_frames):
            last = max(int(frames) - window, 0)
            phase = int(rng.integers(0, stride)) if rng is not None and last >= stride else 0
            starts = np.arange(min(phase, last), last + 1, stride)
            clip_ids.append(np.full(len(starts), c))
            offsets.append(starts)
        if not clip_ids:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return np.concatenate(clip_ids), np.concatenate(offsets)

    def central(self, window: int) -> tuple[np.ndarray, np.ndarray]:
        """One window per clip, centred."""
        ids = np.arange(len(self.clip_frames))
        return ids, np.maximum(self.clip_frames - window, 0) // 2

    def gather(
        self, clip_ids: np.ndarray, offsets: np.ndarray, window: int
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """pose [B, W, D], mask [B, W] (True on real frames), style [B], content [B]."""
        t = np.arange(window)
        frames = self.clip_frames[clip_ids][:, None]
        rows = self.clip_start[clip_ids][:, None] + np.minimum(offsets[:, None] + t[None], frames - 1)  # [B, W]
        pose = self.poses[torch.from_numpy(rows)]  # [B, W] rows -> [B, W, D]
        mask = torch.from_numpy(offsets[:, None] + t[None] < frames)
        return (
            pose,
            mask,
            torch.from_numpy(self.style[clip_ids]).long(),
            torch.from_numpy(self.content[clip_ids]).long(),
        )
