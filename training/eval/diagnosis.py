"""Why other people reconstruct badly, measured (issue: your motion, not the training actors').

Two measures on the other-performers archive's validation part beside the training data's
test split, both in cm per joint with the body in place (space.cm_per_joint):

- **The decoder's reach.** Each window's code optimised directly, the decoder frozen (Adam on
  the code, the decoder's own training loss: the squared error of the normalised pose), from
  the encoder's code. If the encoder were the problem, a better code would close most of the
  gap; if the decoder cannot produce the pose, it will not. The codes' norm before and after
  says how far outside the prior the better codes lie.
- **The training poses' span.** A per-frame linear PCA fitted on the training split's joint
  rotations (exp-maps, radians), each frame's rotations rebuilt from their first k components:
  how much of a frame lies outside what the training actors' poses span, whatever the model.

Model-free numbers are the same for every model; the code optimisation runs for the models
named (SAE and ASAE-Δ by default: the plain and the adversarial autoencoder).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import torch

from ..data.dataset import Cache
from ..data.pose import ROTATION_START
from ..models.drive import BATCH_SIZE, condition, decode, encode
from ..models.model import Autoencoder, hold
from . import performers as OP
from . import space as S

PCA_COMPONENTS = (20, 40)


@dataclass(frozen=True)
class DiagnosisSizes:
    windows: int = 600  # per set, seeded
    steps: int = 300  # Adam steps on the codes
    learning_rate: float = 0.05
    pca_frames: int = 20_000  # training frames the PCA is fitted on

    @classmethod
    def quick(cls) -> DiagnosisSizes:
        return cls(windows=8, steps=5, pca_frames=2_000)


def sample_windows(windows: np.ndarray, count: int, seed: int) -> np.ndarray:
    """Up to `count` of windows [N, W, D], seeded, in their order."""
    keep = np.sort(np.random.default_rng(seed).choice(len(windows), min(count, len(windows)), replace=False))
    return windows[keep]


def optimise_codes(
    ae: Autoencoder, windows: np.ndarray, codes: np.ndarray, cond: np.ndarray | None, steps: int, lr: float
) -> np.ndarray:
    """Codes [N, Z] moved by Adam to decode windows [N, W, D] better, the decoder frozen: the
    decoder's training loss (squared error of the normalised pose), BATCH_SIZE windows at a time."""
    out = []
    frames = windows.shape[1]
    for b in range(0, len(windows), BATCH_SIZE):
        target = ae.norm.normalize(torch.from_numpy(windows[b : b + BATCH_SIZE]).float())  # [B, W, D]
        z = torch.from_numpy(codes[b : b + BATCH_SIZE]).float().clone().requires_grad_(True)  # [B, Z]
        c = None if cond is None else hold(torch.from_numpy(cond[b : b + BATCH_SIZE]).float(), frames)
        opt = torch.optim.Adam([z], lr=lr)
        for _ in range(steps):
            opt.zero_grad()
            loss = ((ae.decode_normalized(ae.hold_content(z, frames), c) - target) ** 2).mean()
            loss.backward()
            opt.step()
        out.append(z.detach().numpy())
    return np.concatenate(out)


def decoder_reach(ae: Autoencoder, cache: Cache, windows: np.ndarray, sizes: DiagnosisSizes) -> dict:
    """The windows' error (cm per joint) decoded from the encoder's codes and from optimised
    codes, and the codes' mean norm before and after. Conditional models keep their style input
    (style 0 for windows without a label, as the page reads a user's clip; DASAE its own code)."""
    styles = np.full(len(windows), OP.DEFAULT_STYLE, dtype=np.int64)
    content, *style_code = encode(ae, windows, styles)
    cond = condition(ae, styles, *style_code)
    frames = windows.shape[1]
    before = S.cm_per_joint(cache.spec, windows, decode(ae, content, cond, frames))
    ae.requires_grad_(False)
    try:
        better = optimise_codes(ae, windows, content, cond, sizes.steps, sizes.learning_rate)
    finally:
        ae.requires_grad_(True)
    after = S.cm_per_joint(cache.spec, windows, decode(ae, better, cond, frames))
    return {
        "encoded_cm": float(before.mean()),
        "optimised_cm": float(after.mean()),
        "code_norm_encoded": float(np.linalg.norm(content, axis=1).mean()),
        "code_norm_optimised": float(np.linalg.norm(better, axis=1).mean()),
    }


def pose_span(cache: Cache, sets: dict[str, np.ndarray], sizes: DiagnosisSizes) -> dict:
    """Each set's windows [N, W, D] rebuilt frame by frame from the first k principal components
    of the training split's joint rotations (the exp-maps from pose[ROTATION_START:], radians,
    centred), the root channels kept from the frame: cm per joint by k."""
    train = np.concatenate([cache.clip_poses(c) for c in cache.split("train")])  # [F, D]
    pick = np.random.default_rng(11).choice(len(train), min(sizes.pca_frames, len(train)), replace=False)
    rotations = train[np.sort(pick), ROTATION_START:]  # [F', R]
    centre = rotations.mean(0)
    _, _, vt = np.linalg.svd(rotations - centre, full_matrices=False)  # rows: principal directions
    out: dict = {}
    for name, windows in sets.items():
        offset = windows[..., ROTATION_START:] - centre  # [N, W, R]
        out[name] = {}
        for k in PCA_COMPONENTS:
            basis = vt[:k]  # [k, R]
            rebuilt = windows.copy()
            rebuilt[..., ROTATION_START:] = (offset @ basis.T) @ basis + centre  # each frame onto the span
            out[name][str(k)] = float(S.cm_per_joint(cache.spec, windows, rebuilt).mean())
    return out


def diagnose(
    cache: Cache,
    models: dict[str, Autoencoder],
    test_windows: np.ndarray,
    performer_windows: np.ndarray,
    sizes: DiagnosisSizes,
    log: Callable[[str], None],
) -> dict:
    """Both measures on the test split's and the other performers' windows (each sampled to
    sizes.windows), every model's decoder reach."""
    sets = {
        "test_split": sample_windows(test_windows, sizes.windows, 1),
        "other_performers_validation": sample_windows(performer_windows, sizes.windows, 2),
    }
    reach = {}
    for model_id, ae in models.items():
        reach[model_id] = {name: decoder_reach(ae, cache, w, sizes) for name, w in sets.items()}
        log(f"{model_id}: {reach[model_id]}")
    return {
        "windows": {name: len(w) for name, w in sets.items()},
        "sizes": {"steps": sizes.steps, "learning_rate": sizes.learning_rate, "pca_frames": sizes.pca_frames},
        "mean_pose_cm": {
            name: float(S.mean_pose_cm(cache.spec, w, np.asarray(cache.meta["mean_pose"])).mean())
            for name, w in sets.items()
        },
        "decoder_reach": reach,
        "pose_span": pose_span(cache, sets, sizes),
    }


# --------------------------------------------------------------------------- the judges on other people

CALIBRATIONS = (0.0, 0.5, 1.0)  # each clip's mean rotations removed at this strength (0: as it is)


def judges_on_walks(judges: dict, contents: list[str], clips: list, window: int, stride: int) -> dict:
    """What the content judges (eval/transfer.py load_judges, trained on the 3 actors; `contents`
    their labels) call other people's walks (performers.is_walk), per judge pair: the share of
    windows [95 % by clip] read as one of the training data's walk contents, and every label's
    count, as the clip is and with its mean rotations removed at each of CALIBRATIONS
    (data/pose.py rotation_offsets: the rig's calibration and the person's average posture,
    the people screen's per-clip calibration). If removing them turns waves into walks, the
    judges read the rig and the posture before the motion, and their content verdict on a
    user's clip says little."""
    from ..data.pose import offset_rotations, rotation_offsets
    from . import metrics as M
    from . import transfer as T

    walks = [c for c in clips if OP.is_walk(c.name)]
    out: dict = {"clips": [c.name for c in walks], "calibrations": {}}
    if not walks:
        return out
    for strength in CALIBRATIONS:
        moved = [
            c
            if strength == 0
            else replace(c, poses=offset_rotations(c.poses, rotation_offsets(c.poses, strength), inverse=True))
            for c in walks
        ]
        windows, index = OP.clip_windows(moved, window, stride)  # [N, W, D], [N]
        rows = {}
        for pair, j in judges.items():
            names = np.asarray(contents)[T.labels(j.content, windows)]  # [N]
            hits = np.isin(names, OP.WALK_CONTENTS).astype(float)
            counts = {str(n): int(k) for n, k in zip(*np.unique(names, return_counts=True))}
            rows[pair] = {"walk_share": M.clip_bootstrap_mean(hits, index).to_dict(), "read_as": counts}
        out["calibrations"][str(strength)] = {"windows": len(windows), "judges": rows}
    return out
