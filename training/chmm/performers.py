"""The Analyse panel's CHMMs on other people (the other-performers archive).

Each clip of the archive's validation and test parts reaches the shipped CHMM as a user's clip
reaches the panel: through the retargeter onto the dataset skeleton at its frame rate
(eval/performers.py performer_clips, the Character Creator clips' T-pose frame dropped), then
scored against every (content, style) pair (eq. 4.5, export.py's _clip_entry). Per clip: the
content it is called, that content's posterior, and its best log-likelihood per model frame
against the model's out-of-set threshold (the validation clips' 1 % quantile, which the panel
flags below).

What it measures: on the walks (the one content the archive shares with the training data:
eval/performers.py is_walk) how often the panel calls a walk a walk (`walk`, or a walk that
turns), and how often it says the clip is unlike its training data; on every clip, how often
the out-of-set flag fires (most of the archive is climbing, dance and idling, which the
training data lacks, so there it should).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path

from ..data.dataset import Cache
from ..eval.performers import WALK_CONTENTS, PerformerClip, is_walk, performer_clips
from .em import score_all
from .export import FRAME_STEP, clip_features, content_posterior, load_params
from .features import Pca
from .params import ChmmParams
from .sequences import MIN_FRAMES, pack

PARTS = ("validation", "test")  # the train-allowed part is for training, not measuring


def clip_reading(clip: PerformerClip, params: ChmmParams, pca: Pca, contents: list[str], threshold: float) -> dict:
    """What the panel says of one clip: the content called, its posterior, the best
    log-likelihood per model frame and whether that is below the out-of-set threshold."""
    features = clip_features(clip.poses, pca, FRAME_STEP)  # [K, d] model frames
    scores = score_all(params, pack([features]))[0]  # [C, S] log-likelihoods
    posterior = content_posterior(scores)  # [C], eq. 4.5
    called = int(posterior.argmax())
    per_frame = float(scores.max() / len(features))
    return {
        "name": clip.name,
        "folder": clip.folder,
        "walk": is_walk(clip.name),
        "frames": clip.frames,
        "content": contents[called],
        "posterior": float(posterior[called]),
        "log_likelihood_per_frame": per_frame,
        "out_of_set": per_frame < threshold,
    }


def part_summary(readings: list[dict]) -> dict:
    """Counts over a part's readings: every clip's out-of-set flags, and on the walks how many
    are called a walk (exactly, or any walk that turns), flagged out of set, and what they are called."""
    walks = [r for r in readings if r["walk"]]
    return {
        "clips": len(readings),
        "out_of_set": sum(r["out_of_set"] for r in readings),
        "walks": {
            "clips": len(walks),
            "called_walk": sum(r["content"] == "walk" for r in walks),
            "called_a_walk_content": sum(r["content"] in WALK_CONTENTS for r in walks),
            "out_of_set": sum(r["out_of_set"] for r in walks),
            "called": dict(Counter(r["content"] for r in walks).most_common()),
        },
    }


def chmm_performers(
    cache: Cache,
    models: list[Path],
    archive: Path,
    log: Callable[[str], None],
    limit: int | None = None,
) -> dict:
    """Every model's readings and part summaries on the archive's validation and test parts.
    `limit`: that many clips per part (performer_clips's, a quick check)."""
    spec, fps = cache.spec, float(cache.meta["fps"])
    # The shortest clip the CHMMs score (the model document's min_pose_frames).
    shortest = (MIN_FRAMES - 1) * FRAME_STEP + 1
    sets = {part: performer_clips(archive, spec, part, fps, shortest, limit) for part in PARTS}
    out: dict = {"archive": archive.name, "models": {}}
    for path in models:
        doc = json.loads(path.read_text())
        params, pca = load_params(doc)
        threshold = float(doc["out_of_set"]["per_frame_threshold"])
        row: dict = {"file": path.as_posix(), "per_frame_threshold": threshold, "parts": {}}
        for part, (clips, left_out) in sets.items():
            readings = [clip_reading(c, params, pca, list(doc["contents"]), threshold) for c in clips]
            row["parts"][part] = {
                **part_summary(readings),
                "readings": readings,
                "left_out": [lo.to_dict() for lo in left_out],
            }
            s = row["parts"][part]
            log(
                f"{path.stem} {part}: {s['out_of_set']} of {s['clips']} clips out of set; walks: "
                f"{s['walks']['called_a_walk_content']} of {s['walks']['clips']} called a walk, {s['walks']['out_of_set']} out of set"
            )
        out["models"][path.stem] = row
    return out
