"""Sanity evidence for the generative models, written by `python -m training sanity`:
validation reconstruction error (radians per joint, cm of joint position), velocity
statistics of samples from the prior against the data's, a contact sheet of samples, the
DASAE style-code scatter (thesis fig. 8.9) and style-classifier accuracy on real and
restyled validation windows (thesis table 8.4)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ..data.dataset import Cache
from ..data.pose import PoseSpec, body_positions, decode, forward_kinematics, joint_rotations
from ..data.quat import quat_angle, quat_inv, quat_mul
from ..data.windows import WindowSet
from ..jsonio import write_json
from ..models import drive
from ..models.checkpoint import check_data, load_checkpoint, model_from_checkpoint
from ..models.config import TrainConfig, style_input
from ..models.model import Autoencoder
from ..models.shipped import STYLE_CLASSIFIER_ID
from ..models.styleclf import classify, load_classifier

SAMPLE_FRAMES = 120  # 4 s: longer than the 1.7 s training window, as generation length is free
SAMPLES = 1000
RECONSTRUCTION_TOLERANCE = 1.15  # the bar for an adversarial model: within 15 % of SAE's rad/joint


@dataclass
class LoadedModel:
    config: TrainConfig
    ae: Autoencoder
    epochs: int
    minutes: float


def load_model(run: Path, cache: Cache) -> LoadedModel:
    """The best checkpoint of a run folder; epochs and minutes from its last checkpoint."""
    saved = load_checkpoint(run / "best.pt")
    check_data(saved, run / "best.pt", cache)
    model = model_from_checkpoint(saved)
    last = load_checkpoint(run / "last.pt") if (run / "last.pt").exists() else saved
    return LoadedModel(saved["config"], model.ae, int(last["epoch"]), float(last["elapsed"]) / 60)


class TorchDraws:
    """drive.sample_prior's draws from a torch generator, the stream the committed report's
    samples come from (the evaluation draws from numpy's)."""

    def __init__(self, seed: int):
        self.generator = torch.Generator().manual_seed(seed)

    def standard_normal(self, shape: tuple[int, ...]) -> np.ndarray:
        return torch.randn(shape, generator=self.generator).double().numpy()

    def integers(self, low: int, high: int, size: int) -> np.ndarray:
        return torch.randint(low, high, (size,), generator=self.generator).numpy()


def world_positions(spec: PoseSpec, poses: np.ndarray) -> np.ndarray:
    _, positions = forward_kinematics(spec.skeleton.parents, *decode(spec, poses, np.zeros(3)))
    return positions


def reconstruction_metrics(m: LoadedModel, spec: PoseSpec, windows: WindowSet) -> dict:
    window = m.config.window
    ids, offsets = windows.starts(window, window // 2)
    pose, mask, style, _ = windows.gather(ids, offsets, window)
    truth, guess = pose.double().numpy(), drive.reconstruct(m.ae, pose.numpy(), style.numpy())
    real = mask.numpy()
    angle = quat_angle(quat_mul(quat_inv(joint_rotations(spec, truth)), joint_rotations(spec, guess)))  # [N, W, 21]
    guess_body = guess.copy()
    guess_body[..., :4] = truth[..., :4]  # the root trajectory and height from the data
    cm = [
        np.linalg.norm(body_positions(spec, g) - body_positions(spec, t), axis=-1)[r].mean()
        for g, t, r in zip(guess_body[::4], truth[::4], real[::4])
    ]
    root = np.abs(guess[..., 1:3] - truth[..., 1:3])[real].mean()
    return {
        "rad_per_joint": float(angle[real].mean()),
        "cm_per_joint": float(np.mean(cm)),
        "root_velocity_cm_per_frame": float(root),
        "windows": len(ids),
    }


def joint_speeds(spec: PoseSpec, sequences: list[np.ndarray]) -> np.ndarray:
    """Mean world speed per joint (cm / frame) over all frames of the given pose sequences."""
    speeds = [np.linalg.norm(np.diff(world_positions(spec, s), axis=0), axis=-1) for s in sequences]
    return np.concatenate(speeds, axis=0).mean(axis=0)  # [J]


def restyle_accuracy(m: LoadedModel, classifier, windows: WindowSet, seed: int = 0) -> float | None:
    """Share of restyled validation windows whose target style the classifier recognises:
    DASAE takes the style code of another window of another style; CASAE and ASFSAE decode
    their code with another style label."""
    if style_input(m.config.kind) == "none":
        return None
    rng = np.random.default_rng(seed)
    window = m.config.window
    ids, offsets = windows.starts(window, window // 2)
    codes = drive.encode_windows(m.ae, windows, ids, offsets, window)
    styles = windows.style[ids]
    if style_input(m.config.kind) == "code":
        source = np.array([rng.choice(np.flatnonzero(styles != s)) for s in styles])
        target, style_codes = styles[source], codes[1][source]
    else:
        target, style_codes = (styles + rng.integers(1, m.ae.num_styles, len(styles))) % m.ae.num_styles, None
    restyled = drive.decode(m.ae, codes[0], drive.condition(m.ae, target, style_codes), window)
    return float((classify(classifier, torch.from_numpy(restyled).float()).numpy() == target).mean())


def draw_contact_sheet(spec: PoseSpec, samples: dict[str, np.ndarray], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(samples)
    columns = 4
    fig, axes = plt.subplots(len(names), columns, figsize=(3.2 * columns, 2.2 * len(names)), squeeze=False)
    parents = spec.skeleton.parents
    for row, name in enumerate(names):
        for col in range(columns):
            ax = axes[row][col]
            positions = body_positions(spec, samples[name][col])
            for k, frame in enumerate(np.linspace(0, len(positions) - 1, 6).astype(int)):
                p = positions[frame]
                shift = 60.0 * k
                for j in range(2, len(parents)):
                    q = parents[j]
                    ax.plot([p[q, 0] + shift, p[j, 0] + shift], [p[q, 1], p[j, 1]], color=f"C{row}", lw=1.2)
            ax.set_aspect("equal")
            ax.axis("off")
            if col == 0:
                ax.set_title(name, fontsize=9, loc="left")
    fig.suptitle(
        f"Samples from each model's prior ({SAMPLE_FRAMES} frames, 6 frames per sample, front view, root motion removed)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def draw_style_scatter(codes: np.ndarray, styles: np.ndarray, labels: list[str], title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = codes if codes.shape[1] == 2 else (codes - codes.mean(0)) @ np.linalg.svd(codes - codes.mean(0))[2][:2].T
    fig, ax = plt.subplots(figsize=(6, 5))
    for s, label in enumerate(labels):
        pick = styles == s
        ax.scatter(points[pick, 0], points[pick, 1], s=6, label=label, alpha=0.7)
    ax.legend(fontsize=8, markerscale=2)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def sanity_report(cache: Cache, runs: Path, out: Path, commit: str) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    spec = cache.spec
    train = WindowSet.from_cache(cache, "train")
    val = WindowSet.from_cache(cache, "val")
    classifier_path = runs / STYLE_CLASSIFIER_ID / "best.pt"
    classifier = load_classifier(classifier_path, cache)[0] if classifier_path.exists() else None
    real_accuracy = None
    if classifier is not None:
        ids, offsets = val.starts(51, 25)
        pose, _, style, _ = val.gather(ids, offsets, 51)
        real_accuracy = float((classify(classifier, pose) == style).float().mean())
    data_speed = joint_speeds(spec, [np.asarray(cache.clip_poses(c), dtype=np.float64) for c in cache.split("val")])
    results: dict = {
        "commit": commit,
        "data": cache.meta["source"],
        "split_seed": None,
        "models": {},
        "style_classifier_val_accuracy": real_accuracy,
    }
    split = json.loads((cache.path / "split.json").read_text())
    results["split_seed"] = split["seed"]
    samples = {}
    for run in sorted(p for p in runs.iterdir() if (p / "best.pt").exists() and p.name != STYLE_CLASSIFIER_ID):
        m = load_model(run, cache)
        name = m.config.name
        recon = reconstruction_metrics(m, spec, val)
        ids, offsets = train.starts(m.config.window, m.config.window)
        codes = drive.encode_windows(m.ae, train, ids, offsets, m.config.window)
        drawn = drive.decode(m.ae, *drive.sample_prior(m.ae, codes, SAMPLES, TorchDraws(0)), SAMPLE_FRAMES)
        samples[name] = drawn[:4]
        ratio = joint_speeds(spec, list(drawn[:SAMPLES])) / np.maximum(data_speed, 1e-6)
        ratio = ratio[1:]  # joint_Root never moves
        results["models"][name] = {
            "kind": m.config.kind,
            "epochs": m.epochs,
            "minutes": round(m.minutes, 1),
            **recon,
            "sample_speed_ratio_min": float(ratio.min()),
            "sample_speed_ratio_max": float(ratio.max()),
            "sample_speed_ok": bool(ratio.min() >= 0.5 and ratio.max() <= 2.0),
            "restyle_accuracy": restyle_accuracy(m, classifier, val) if classifier is not None else None,
        }
        if m.config.kind == "dasae":
            vids, voffsets = val.central(m.config.window)
            style_codes = drive.encode_windows(m.ae, val, vids, voffsets, m.config.window)[1]
            draw_style_scatter(
                style_codes,
                val.style[vids],
                cache.meta["styles"],
                f"{name}: style codes of validation clips (cf. thesis fig. 8.9)",
                out / f"{name}-style-codes.png",
            )
    draw_contact_sheet(spec, samples, out / "samples-contact-sheet.png")
    sae = results["models"].get("sae")
    for r in results["models"].values():
        r["rad_vs_sae"] = r["rad_per_joint"] / sae["rad_per_joint"] if sae else None
    dasae = {n: r for n, r in results["models"].items() if r["kind"] == "dasae" and r["restyle_accuracy"] is not None}
    faithful = {
        n: r for n, r in dasae.items() if r["rad_vs_sae"] is not None and r["rad_vs_sae"] <= RECONSTRUCTION_TOLERANCE
    }
    candidates = faithful or dasae  # transfer best among those that also reconstruct well, if any do
    results["best_dasae"] = max(candidates, key=lambda n: candidates[n]["restyle_accuracy"]) if candidates else None
    write_json(out / "generative-sanity.json", results, end="", indent=1)
    (out / "generative-sanity.md").write_text(render_markdown(results))
    return results


def render_markdown(r: dict) -> str:
    lines = [
        "# Generative models: sanity evidence",
        "",
        f"Written by `python -m training sanity` at commit `{r['commit']}` from the prepared cache of "
        f"`{r['data']}` (clip-level split, seed {r['split_seed']}). Validation windows: 51 frames every 25.",
        "",
        "| model | epochs | train min | val rad/joint | val cm/joint | rad vs SAE | root vel. err (cm/frame) | sample speed ratio (min–max) | restyle acc. |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, m in r["models"].items():
        acc = "—" if m["restyle_accuracy"] is None else f"{100 * m['restyle_accuracy']:.1f} %"
        vs = "—" if m["rad_vs_sae"] is None else f"{m['rad_vs_sae']:.3f}"
        lines.append(
            f"| {name} | {m['epochs']} | {m['minutes']} | {m['rad_per_joint']:.4f} | {m['cm_per_joint']:.2f} | {vs} | "
            f"{m['root_velocity_cm_per_frame']:.3f} | {m['sample_speed_ratio_min']:.2f}–{m['sample_speed_ratio_max']:.2f}"
            f"{'' if m['sample_speed_ok'] else ' ✗'} | {acc} |"
        )
    acc = r["style_classifier_val_accuracy"]
    lines += [
        "",
        "- *rad/joint*: mean geodesic angle between reconstructed and true local rotations (Hips tilt + 20 joints).",
        "- *cm/joint*: mean joint-position error with the root trajectory taken from the data.",
        f"- *sample speed ratio*: per-joint mean world speed of {SAMPLES} samples of {SAMPLE_FRAMES} frames from the "
        "prior, divided by the validation clips' (within 0.5–2 means neither frozen nor exploding).",
        "- *restyle acc.*: the style classifier's recognition of the target style in restyled validation windows "
        "(DASAE: style code of a window of another style; CASAE/ASFSAE: another style label).",
        f"- style classifier on real validation windows: {'—' if acc is None else f'{100 * acc:.1f} %'}; "
        f"best DASAE by restyle accuracy (among those within {RECONSTRUCTION_TOLERANCE:.2f}× SAE's "
        f"reconstruction error, if any): {r['best_dasae']}.",
        "",
        "![samples](samples-contact-sheet.png)",
        "",
    ]
    for name, m in r["models"].items():
        if m["kind"] == "dasae":
            lines.append(f"![{name} style codes]({name}-style-codes.png)")
    return "\n".join(lines) + "\n"
