"""The explorer's residual transfer of a user's clip, computed in PyTorch as the page computes it
with its ONNX files: the reference the end-to-end test holds the page's numbers against (the
other-people issue: a clip of someone else, restyled residually, keeps its content).

The page (web/src/ui/explorer/controller.ts encodeText, scene.ts decode_batch and
residual_clip, explorer_state.ts transfer_style_code):
1. encodes the clip's central window (the model's window, or the whole clip when shorter):
   content code c and, for DASAE, the clip's own style code s;
2. decodes `frames` frames of (c, s) — the reconstruction — and of (c, s′), where
   s′ = s + strength · (target − s) interpolates the style code toward the target's;
3. shows the clip from the window's first frame ⊕ (D(c, s′) ⊖ D(c, s)) (data/pose.py
   residual_edit), as long as both the decode and the rest of the clip;
4. reads the shown motion's central classifier window with the style and the content
   classifier (models/shipped.py PAGE_CLASSIFIER_IDS).

Pose vectors [F, D] in pose units. No I/O: the command (eval/cli.py transfer-clip) reads the
page's clip and writes these numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..data.pose import residual_edit
from ..models.config import style_input
from ..models.drive import decode
from ..models.model import Autoencoder, StyleClassifier


@dataclass(frozen=True)
class PageTransfer:
    """What the page shows for a residual transfer, and how it got there."""

    start: int  # the clip's frame where its encoded window starts
    content_code: np.ndarray  # [Z]
    own_style_code: np.ndarray  # [K] the clip's own, from the encoder
    style_code: np.ndarray  # [K] the one decoded: own → target by the strength
    poses: np.ndarray  # [frames', D] the clip ⊕ the change, frames' = min(frames, F − start)

    def to_dict(self) -> dict:
        return {
            "start": self.start,
            "content_code": self.content_code.tolist(),
            "own_style_code": self.own_style_code.tolist(),
            "style_code": self.style_code.tolist(),
            "poses": self.poses.tolist(),
        }


def central_window(frames: int, window: int) -> tuple[int, int]:
    """(start, length) of the window the page encodes or classifies: the central `window`
    frames, or all of a shorter clip (the page's floor((F − w) / 2))."""
    w = min(window, frames)
    return (frames - w) // 2, w


def residual_transfer(
    ae: Autoencoder, window: int, poses: np.ndarray, target: np.ndarray, strength: float, frames: int
) -> PageTransfer:
    """The page's residual transfer of clip poses [F, D] toward the target style code [K] at
    `strength`, decoded over `frames` frames (DASAE: the only kind whose style is a code)."""
    if style_input(ae.kind) != "code":
        raise ValueError(f"a {ae.kind} model has no style code to transfer with; the page's transfer here is DASAE's")
    start, w = central_window(len(poses), window)
    clip = poses.astype(np.float32)  # the page's feeds are float32
    with torch.no_grad():
        content, own = ae.encode(torch.from_numpy(clip[None, start : start + w]))  # [1, Z], [1, K]
    c, s = content.numpy()[0], own.numpy()[0]
    moved = (s + strength * (target - s)).astype(np.float32)  # latent.ts trajectory's (1 − w)·a + w·b
    before, after = decode(ae, np.stack([c, c]), np.stack([s, moved]), frames)  # [2, frames, D]
    shown = min(frames, len(poses) - start)
    edited = residual_edit(poses[start : start + shown].astype(np.float64), before[:shown], after[:shown])
    return PageTransfer(start, c, s, moved, edited)


def read_classifier(classifier: StyleClassifier, window: int, poses: np.ndarray, labels: list[str]) -> dict[str, float]:
    """Every label's probability for the central `window` (the exported classifier's,
    manifest `<label>_classifier.window`) of poses [F, D], as the page reads the motion it shows."""
    start, w = central_window(len(poses), window)
    with torch.no_grad():
        logits = classifier(torch.from_numpy(poses[None, start : start + w].astype(np.float32)))  # [1, L]
    return dict(zip(labels, torch.softmax(logits, -1)[0].double().tolist()))
