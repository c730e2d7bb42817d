"""From the scores of the experiment's stages to the counts that docs/results/chmm.json holds:
content classification with the style unknown (eq. 4.5), style classification (§4.4.5), the
confusable pair, out-of-set rejection. Counts, not rates: the renderer draws its intervals."""

from __future__ import annotations

import numpy as np


def predictions(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Content (eq. 4.5: argmax_c max_s log p(x | c, θ_s)) and style (the style of the best
    (content, style) model, §4.4.5) of each clip, from scores [K, C, S]."""
    k, c, s = scores.shape
    best = scores.reshape(k, c * s).argmax(1)
    return scores.max(2).argmax(1), best % s


def counts(hit: np.ndarray) -> dict:
    return {"correct": int(hit.sum()), "total": int(hit.size)}


def evaluate(
    scored: dict,
    contents: list[str],
    styles: list[str],
    missing: set[tuple[str, str]],
    clip_labels: dict[str, tuple[str, str]],
) -> dict:
    """Accuracies of one stage: content and style, on validation, on the test clips of seen pairs
    ("test") and on those of missing pairs ("missing")."""
    out = {}
    for name in ("val", "test"):
        names = scored[name]["clips"]
        truth_c = np.array([contents.index(clip_labels[n][0]) for n in names])
        truth_s = np.array([styles.index(clip_labels[n][1]) for n in names])
        is_missing = np.array([clip_labels[n] in missing for n in names], dtype=bool)
        content, style = predictions(np.asarray(scored[name]["scores"]))
        groups = {"val": ~is_missing} if name == "val" else {"test": ~is_missing, "missing": is_missing}
        for group, mask in groups.items():
            out[group] = counts(content[mask] == truth_c[mask])
            out[f"style_{group}"] = counts(style[mask] == truth_s[mask])
    return out


def style_confusion(scored: dict, styles: list[str], clip_labels: dict[str, tuple[str, str]]) -> list[list[int]]:
    """Counts [true style, predicted style] over the test clips (fig. 4.8)."""
    _, style = predictions(np.asarray(scored["test"]["scores"]))
    matrix = np.zeros((len(styles), len(styles)), dtype=int)
    for name, predicted in zip(scored["test"]["clips"], style):
        matrix[styles.index(clip_labels[name][1]), predicted] += 1
    return matrix.tolist()


def most_confused_pair(scored: dict, contents: list[str], clip_labels: dict[str, tuple[str, str]]) -> dict:
    """The two contents mistaken for each other most often on validation, as a share of their clips."""
    content, _ = predictions(np.asarray(scored["val"]["scores"]))
    truth = np.array([contents.index(clip_labels[n][0]) for n in scored["val"]["clips"]])
    confusion = np.zeros((len(contents), len(contents)))
    np.add.at(confusion, (truth, content), 1)
    rate = confusion / np.maximum(confusion.sum(1, keepdims=True), 1)
    mutual = rate + rate.T
    np.fill_diagonal(mutual, -1)
    a, b = sorted(int(i) for i in np.unravel_index(np.argmax(mutual), mutual.shape))
    return {
        "contents": [contents[a], contents[b]],
        "val_confusion_rate": float(mutual[a, b]),
        "val_confused_clips": int(confusion[a, b] + confusion[b, a]),
        "val_clips": int(confusion[a].sum() + confusion[b].sum()),
    }


def best_per_frame(scored_set: dict) -> np.ndarray:
    """The best log-likelihood per frame of each clip over all (content, style) models [K]."""
    scores = np.asarray(scored_set["scores"])
    return scores.reshape(len(scores), -1).max(1) / np.asarray(scored_set["frames"])


def roc(in_set: np.ndarray, out_of_set: np.ndarray) -> dict:
    """ROC of rejecting clips whose best log-likelihood per frame is below a threshold:
    positives are the out-of-set clips. Points (false, true positive rate) and the AUC."""
    thresholds = np.unique(np.concatenate([in_set, out_of_set]))
    fpr = [float((in_set < t).mean()) for t in thresholds] + [1.0]
    tpr = [float((out_of_set < t).mean()) for t in thresholds] + [1.0]
    fpr, tpr = [0.0] + fpr, [0.0] + tpr
    # AUC = P(an out-of-set clip scores below an in-set clip), ties counted half
    below = (out_of_set[:, None] < in_set[None, :]).mean() + 0.5 * (out_of_set[:, None] == in_set[None, :]).mean()
    step = max(1, len(fpr) // 200)  # keep the curve small in the JSON
    return {
        "auc": float(below),
        "fpr": fpr[::step] + [1.0],
        "tpr": tpr[::step] + [1.0],
        "in_set": len(in_set),
        "out_of_set": len(out_of_set),
    }
