"""Style transfer as the field measures it: the GenMoStyle evaluate_xia_l.py protocol (Guo et
al. 2024), as also reported for Motion Puzzle (Jang et al. 2022), Aberman et al. 2020 and
Park et al. 2021. The thesis (§8.2.4, table 8.4) measured only the first of these: the style
accuracy of restyled windows under a style classifier.

Per output window, against the input window it was made from:
- style accuracy: a frozen style classifier labels the output with the target style;
- content accuracy: a frozen content classifier labels it with the source window's content;
- content FID: Fréchet distance between the content classifier's penultimate features (its
  LSTM states averaged over time) of the output windows and of real test windows;
- geodesic distance: the mean over frames × joints of the exact rotation angle (radians)
  between the input's and the output's joint rotations (the Hips tilt and the 20 local
  rotations of pose.joint_rotations; root height, velocity and heading rate are not rotations).
Every accuracy and mean has a 95 % interval by clip (metrics.clip_bootstrap_mean with the
source window's clip): a clip's windows overlap, and a restyled set repeats each source window
once per target style, so windows are not independent draws.

Two reference rows bracket the scale: identity (the output is the input: content kept, style
accuracy near 0, geodesic 0) and replace (the output is a random real test window of the target
style: style accuracy the classifier's own, content near chance, geodesic large). Every row is
measured by each judge pair of shipped.JUDGES, frozen classifiers trained on the training split
and used in no model's loss, so a model tuned against one classifier's quirks shows it.

Windows are pose vectors [N, W, D] in pose units (the classifiers normalise them). No I/O but
load_judges.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ..data.dataset import Cache
from ..data.pose import PoseSpec, joint_rotations
from ..data.quat import quat_angle, quat_inv, quat_mul
from ..export.promote import WEIGHTS_FILE
from ..models.drive import BATCH_SIZE, batched
from ..models.model import StyleClassifier, run_stack
from ..models.shipped import JUDGES
from ..models.styleclf import StyleClassifierConfig, load_classifier
from . import metrics as M

# --------------------------------------------------------------------------- judges


@dataclass(frozen=True)
class Judges:
    """A frozen pair of classifiers that judge a transfer: style and content, eval mode."""

    style: StyleClassifier
    content: StyleClassifier


def judge_paths(checkpoints: Path) -> dict[str, dict[str, Path]]:
    """Where each judge of shipped.JUDGES is promoted: pair -> {"style", "content"} ->
    checkpoints/<run_name>/weights.pt (the names train-judges trains and promote writes)."""
    return {
        pair: {
            role: checkpoints / StyleClassifierConfig(**fields).run_name / WEIGHTS_FILE
            for role, fields in roles.items()
        }
        for pair, roles in JUDGES.items()
    }


def load_judges(checkpoints: Path, cache: Cache) -> tuple[dict[str, Judges], list[Path]]:
    """The judge pairs whose checkpoints are all present, checked against `cache`'s split, and
    the paths of the missing ones (a pair with any missing is left out). A present checkpoint of
    another split or label still fails (styleclf.load_classifier): that is not a missing judge."""
    found, missing = {}, []
    for pair, paths in judge_paths(checkpoints).items():
        absent = [path for path in paths.values() if not path.exists()]
        if absent:
            missing += absent
            continue
        style, _ = load_classifier(paths["style"], cache, "style")
        content, _ = load_classifier(paths["content"], cache, "content")
        found[pair] = Judges(style, content)
    return found, missing


# --------------------------------------------------------------------------- classifier calls


def judged(classifier: StyleClassifier, windows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One pass of the classifier over windows [N, W, D]: its penultimate features (the LSTM
    states averaged over time) [N, H] float64 and its labels [N] (the argmax of its head on
    them, as StyleClassifier.forward and styleclf.classify)."""

    def run(x: torch.Tensor) -> list[torch.Tensor]:
        h = run_stack(classifier.layers, classifier.norm.normalize(x)).mean(dim=1)  # [B, W, H] -> [B, H]
        return [h, classifier.head(h).argmax(-1)]  # [B, H], [B, S] -> [B]

    classifier.eval()
    h, label = batched(run, torch.as_tensor(windows, dtype=torch.float32))
    return h.double().numpy(), label.numpy()


def features(classifier: StyleClassifier, windows: np.ndarray) -> np.ndarray:
    """Penultimate features [N, H] of windows [N, W, D] (what the FID compares)."""
    return judged(classifier, windows)[0]


def labels(classifier: StyleClassifier, windows: np.ndarray) -> np.ndarray:
    """Predicted class index [N] of windows [N, W, D]."""
    return judged(classifier, windows)[1]


def reference_features(judges: dict[str, Judges], real: np.ndarray) -> dict[str, np.ndarray]:
    """Each pair's content features [M, H] of real test windows [M, W, D]: the FID's reference."""
    return {pair: features(j.content, real) for pair, j in judges.items()}


# --------------------------------------------------------------------------- geodesic distance


def rotation_angles(spec: PoseSpec, inputs: np.ndarray, outputs: np.ndarray) -> np.ndarray:
    """Exact angle (radians, [0, π]) between the joint rotations of inputs and outputs
    [N, W, D] → [N, W, J]: 2·atan2(‖v‖, |w|) of q_in⁻¹ ⊗ q_out, which is 2·acos(|⟨q_in, q_out⟩|)
    without acos's loss of precision near 0 (a window against itself is exactly 0)."""
    if inputs.shape != outputs.shape:
        raise ValueError(f"inputs of shape {inputs.shape}, outputs {outputs.shape}: expected one output per input")
    a = joint_rotations(spec, inputs)  # [N, W, D] -> [N, W, J, 4]
    b = joint_rotations(spec, outputs)  # [N, W, J, 4]
    return quat_angle(quat_mul(quat_inv(a), b))  # [N, W, J, 4] -> [N, W, J]


def geodesic_distance(spec: PoseSpec, inputs: np.ndarray, outputs: np.ndarray) -> np.ndarray:
    """Per window, the mean over frames × joints of the rotation angle (radians) between input
    and output [N, W, D] → [N]; BATCH_SIZE windows at a time to bound memory."""
    parts = [
        rotation_angles(spec, inputs[i : i + BATCH_SIZE], outputs[i : i + BATCH_SIZE]).mean(axis=(1, 2))  # [B]
        for i in range(0, len(inputs), BATCH_SIZE)
    ]
    return np.concatenate(parts) if parts else np.zeros(0)


# --------------------------------------------------------------------------- measures


def judge_measures(
    judges: Judges,
    outputs: np.ndarray,
    target_style: np.ndarray,
    source_content: np.ndarray,
    clips: np.ndarray,
    real_features: np.ndarray,
) -> dict:
    """What one judge pair says of output windows [N, W, D]: style and content accuracy (by
    clip: `clips` [N] the source windows' clip labels) and content FID against `real_features`
    [M, H] (reference_features)."""
    style_hit = (labels(judges.style, outputs) == target_style).astype(np.float64)  # [N]
    content_features, content_label = judged(judges.content, outputs)  # [N, H], [N]
    content_hit = (content_label == source_content).astype(np.float64)  # [N]
    return {
        "style_accuracy": M.clip_bootstrap_mean(style_hit, clips).to_dict(),
        "content_accuracy": M.clip_bootstrap_mean(content_hit, clips).to_dict(),
        "content_fid": M.frechet_distance(content_features, real_features),
    }


def by_judges(
    judges: dict[str, Judges],
    real_features: dict[str, np.ndarray],
    spec: PoseSpec,
    inputs: np.ndarray,
    outputs: np.ndarray,
    target_style: np.ndarray,
    source_content: np.ndarray,
    clips: np.ndarray,
) -> dict[str, dict]:
    """The protocol's four measures of a transfer inputs [N, W, D] -> outputs [N, W, D] under
    every judge pair (`real_features`: reference_features's): pair -> style_accuracy,
    content_accuracy (by clip), content_fid, geodesic_rad (by clip; no judge enters it, so it is
    computed once) and the number of windows."""
    geodesic = M.clip_bootstrap_mean(geodesic_distance(spec, inputs, outputs), clips).to_dict()
    return {
        pair: judge_measures(j, outputs, target_style, source_content, clips, real_features[pair])
        | {"geodesic_rad": geodesic, "windows": len(outputs)}
        for pair, j in judges.items()
    }


# --------------------------------------------------------------------------- reference rows


def other_styles(styles: np.ndarray, num_styles: int) -> tuple[np.ndarray, np.ndarray]:
    """Each window paired with every style but its own, in suite.restyled's order (window i's
    S − 1 targets consecutive): (source window index [N·(S−1)], target style [N·(S−1)])."""
    every = np.broadcast_to(np.arange(num_styles), (len(styles), num_styles))  # [N, S]
    others = every != np.asarray(styles)[:, None]  # [N, S], S − 1 true per row
    return np.nonzero(others)[0], every[others]  # [N, S] -> [N·(S−1)] each, row-major


def identity_outputs(inputs: np.ndarray) -> np.ndarray:
    """The transfer that changes nothing: each output [N, W, D] is its input window."""
    return inputs


def replace_indices(pool_style: np.ndarray, target_style: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """For each target style [N], the index of a random pool window of that style (pool_style
    [M]), drawn uniformly with replacement → [N]."""
    chosen = np.empty(len(target_style), dtype=np.int64)
    for t in np.unique(target_style):
        pool = np.flatnonzero(pool_style == t)
        if len(pool) == 0:
            raise ValueError(f"no window of style {t} to replace with")
        wanted = np.flatnonzero(target_style == t)
        chosen[wanted] = pool[rng.integers(0, len(pool), len(wanted))]
    return chosen


def replace_outputs(
    test_windows: np.ndarray, test_style: np.ndarray, target_style: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The transfer that keeps nothing: each output is a random real test window (test_windows
    [M, W, D] of styles [M]) of its target style [N] → [N, W, D]."""
    return test_windows[replace_indices(test_style, target_style, rng)]


def reference_rows(
    judges: dict[str, Judges],
    real_features: dict[str, np.ndarray],
    spec: PoseSpec,
    windows: np.ndarray,
    style: np.ndarray,
    content: np.ndarray,
    clips: np.ndarray,
    num_styles: int,
    rng: np.random.Generator,
) -> dict[str, dict[str, dict]]:
    """The identity and replace rows under every judge pair: each window [N, W, D] (styles,
    contents, clips [N]) to each of the other styles, as a model's transfer is measured; the
    replacements are drawn from these same windows. row -> pair -> measures."""
    source, target = other_styles(style, num_styles)  # [N·(S−1)] each
    inputs = windows[source]  # [N, W, D] -> [N·(S−1), W, D]
    outputs = {"identity": identity_outputs(inputs), "replace": replace_outputs(windows, style, target, rng)}
    return {
        row: by_judges(judges, real_features, spec, inputs, out, target, content[source], clips[source])
        for row, out in outputs.items()
    }


# --------------------------------------------------------------------------- why content is lost


def probe_hits(train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray, test_y: np.ndarray) -> np.ndarray:
    """Whether a linear probe fitted on training codes [N, K] and labels [N] names each test
    code's label [M] → [M] floats 0/1: a multinomial logistic regression on standardised codes
    (scikit-learn, seeded, L2 at its default strength). How well a code's part predicts a label
    it should not carry (a content code's style, a style code's content) is how entangled it is."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    probe = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000, random_state=0))
    probe.fit(train_x, train_y)
    return (probe.predict(test_x) == test_y).astype(np.float64)
