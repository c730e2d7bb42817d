"""The experiment's figures (thesis figs. 4.4–4.8) as PNGs, from chmm.json and the stage data."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def _split0(row: dict, group: str) -> float:
    """Accuracy on split 0, the split every |θ| ran on (the others run only the chosen |θ|)."""
    split = next(s for s in row["splits"] if s["split"] == 0)
    return split[group]["correct"] / max(1, split[group]["total"])


def _dims(rows: list[dict]) -> list[int]:
    return sorted({int(r["model"].removeprefix("chmm-d")) for r in rows if r["model"].startswith("chmm-d")})


def accuracy_vs_theta(doc: dict, setting: str, prefix: str, path: Path, title: str) -> Path:
    """Figs. 4.4 / 4.7: accuracy vs |θ| on split 0 for CHMMs, the per-pair HMMs as constants, full (+) and ¼ (−)."""
    rows = doc["settings"][setting]["results"]
    dims = _dims(rows)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for size, mark in zip(sorted({r["size"] for r in rows}, reverse=True), ("+", "−")):
        for group, style in ((f"{prefix}test", "-"), (f"{prefix}missing", ":")):
            label = "test" if group.endswith("test") else "missing pairs"
            chmm = [
                _split0(next(r for r in rows if r["model"] == f"chmm-d{d}" and r["size"] == size), group) for d in dims
            ]
            (line,) = ax.plot(dims, chmm, style, marker="o", label=f"CHMM{mark} {label}")
            hmm = next(r for r in rows if r["model"] == "hmm-pairs" and r["size"] == size)
            ax.axhline(
                _split0(hmm, group), color=line.get_color(), linestyle=style, alpha=0.45, label=f"HMM{mark} {label}"
            )
    ax.set_xlabel("|θ|")
    ax.set_ylabel("accuracy")
    ax.set_title(f"{title} (split 0)")
    ax.legend(fontsize=7, ncol=2, loc="center right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def loglik_curve(figure: dict, path: Path) -> Path:
    """Fig. 4.5: training log-likelihood per frame, HMM iterations then the CHMM's W/θ steps."""
    hmm = np.array(figure["hmm"]["log_likelihood"]) / figure["hmm"]["frames"]
    chmm = np.array(figure["chmm"]["log_likelihood"]) / figure["chmm"]["frames"]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.plot(np.arange(len(hmm)), hmm, marker=".", label="content HMMs (Baum–Welch)")
    ax.plot(len(hmm) + np.arange(len(chmm)), chmm, marker=".", label=f"{figure['model']}: W and θ steps")
    ax.set_xlabel("EM step")
    ax.set_ylabel("log-likelihood per frame")
    ax.set_title(f"Training log-likelihood ({figure['task']})")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def theta_trajectories(figure: dict, path: Path) -> Path:
    """Fig. 4.6: the 2-D style vectors θ along training, from their random start (○) to the end (●)."""
    trajectory = np.array(figure["trajectory"])  # [steps, S, 2]
    fig, ax = plt.subplots(figsize=(5, 4.5))
    for s, style in enumerate(figure["styles"]):
        path_s = (
            trajectory[:, s, :2] if trajectory.shape[2] >= 2 else np.c_[trajectory[:, s, 0], np.zeros(len(trajectory))]
        )
        (line,) = ax.plot(path_s[:, 0], path_s[:, 1], "-", alpha=0.6)
        ax.plot(*path_s[0], "o", mfc="none", color=line.get_color())
        ax.plot(*path_s[-1], "o", color=line.get_color(), label=style)
    ax.set_xlabel("θ₁")
    ax.set_ylabel("θ₂")
    ax.set_title(f"Style vectors during training ({figure['task']})")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def confusion_matrix(doc: dict, path: Path) -> Path:
    """Fig. 4.8: style confusion of a CHMM on the test set, rows as shares of each true style."""
    counts = np.array(doc["style_confusion"]["counts"], dtype=float)
    rates = counts / np.maximum(counts.sum(1, keepdims=True), 1)
    styles = doc["styles"]
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.imshow(rates, cmap="Blues", vmin=0, vmax=1)
    for i in range(len(styles)):
        for j in range(len(styles)):
            ax.text(
                j,
                i,
                f"{100 * rates[i, j]:.0f}",
                ha="center",
                va="center",
                fontsize=7,
                color="white" if rates[i, j] > 0.5 else "black",
            )
    ax.set_xticks(range(len(styles)), styles, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(styles)), styles, fontsize=8)
    ax.set_xlabel("predicted style")
    ax.set_ylabel("true style")
    info = doc["style_confusion"]
    ax.set_title(f"Style confusion, % ({info['model']}, {info['task']})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_figures(doc: dict, figures: dict, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    return [
        accuracy_vs_theta(
            doc,
            "pair",
            "",
            out / "chmm-accuracy-pair.png",
            f"Content accuracy, {' vs '.join(doc['settings']['pair']['contents'])}",
        ),
        accuracy_vs_theta(doc, "all", "", out / "chmm-accuracy-all.png", "Content accuracy, all contents"),
        loglik_curve(figures["loglik"], out / "chmm-loglik.png"),
        theta_trajectories(figures["theta"], out / "chmm-theta.png"),
        accuracy_vs_theta(doc, "all", "style_", out / "chmm-style-accuracy.png", "Style accuracy, all contents"),
        confusion_matrix(doc, out / "chmm-style-confusion.png"),
    ]
