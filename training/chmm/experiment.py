"""`python -m training chmm`: thesis §4.4 on the prepared dataset.

Content plays the thesis's activity, style its emotion. Per content, 2 of the 7 styles are
"missing pairs": their clips are dropped from training and validation and appear only in the
test set. Two settings: "all" (the 10 contents) and "pair" (the two contents that the per-pair
HMM baseline confuses most on validation, the thesis's two confusable walks); 3 splits with
different missing pairs; the full and a ¼-size training set. Models, per setting, split and size:

  hmm-pairs     one HMM per (content, style) seen in training (the baseline, 70 at most)
  hmm-content   one HMM per content (algorithm 2 line 2; also the CHMMs' initialisation)
  chmm-onehot   CHMMs with one-hot θ (eq. 4.3): the missing style's column of W is 0
  chmm-d<k>     CHMMs with learned k-dimensional θ (eq. 4.7, algorithm 2)

Every stage (one model set on one training set) is saved to its own file in the run folder and
skipped when it exists, so a killed run resumes where it stopped. All randomness is seeded.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..data.dataset import Cache, Clip
from ..jsonio import write_json
from .em import score_all
from .features import Pca, fit_pca
from .params import ChmmParams
from .sequences import ChmmError, pack
from .summary import best_per_frame, evaluate, most_confused_pair, roc, style_confusion
from .train import EmConfig, History, fit_chmms, fit_hmms, random_theta

SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class ExperimentConfig:
    theta_dims: tuple[int, ...] = (1, 2, 3, 5, 8)  # thesis fig. 4.4's range of |θ|, swept on split 0
    splits: int = 3  # cross-validation splits with different missing pairs; 1.. run the |θ| chosen on split 0
    frame_step: int = 2  # model 15 of the 30 frames per second: halves the cost, keeps the motion's shape
    sizes: tuple[float, ...] = (1.0, 0.25)  # full and ¼ training sets (CHMM+ / CHMM−)
    missing_per_content: int = 2
    pca_dim: int = 20  # thesis §4.4.1
    clips_per_pair: int | None = None  # cap per (content, style) and split, for --quick
    contents: tuple[str, ...] | None = None  # restrict the "all" setting, for --quick
    em: EmConfig = field(default_factory=EmConfig)
    seed: int = 2018

    def to_json(self) -> dict:
        return asdict(self)


QUICK = ExperimentConfig(
    theta_dims=(1, 2),
    splits=2,
    clips_per_pair=3,
    frame_step=2,
    contents=("walk", "run", "wave-both-hands"),
    em=EmConfig(states=4, hmm_iterations=3, chmm_rounds=2),
)


@dataclass(frozen=True)
class Task:
    """One setting × split × size: which contents, which pairs are missing, which clips train."""

    setting: str
    split: int
    size: float
    contents: list[str]
    styles: list[str]
    missing: set[tuple[str, str]]
    clips: dict[str, list[Clip]]  # "train" (missing pairs dropped, subsampled), "val" (missing dropped), "test"

    @property
    def key(self) -> str:
        return f"{self.setting}-split{self.split}-size{self.size:g}"


def missing_pairs(
    contents: list[str], styles: list[str], split: int, per_content: int, seed: int
) -> set[tuple[str, str]]:
    """Content i misses styles π(per_content·i + j) mod S, π a seeded permutation per split: two
    consecutive contents never miss the same style, so every style keeps training data."""
    perm = np.random.default_rng([seed, split]).permutation(len(styles))
    return {
        (content, styles[perm[(per_content * i + j) % len(styles)]])
        for i, content in enumerate(contents)
        for j in range(per_content)
    }


def make_task(
    cache: Cache,
    setting: str,
    contents: list[str],
    styles: list[str],
    split: int,
    size: float,
    config: ExperimentConfig,
) -> Task:
    missing = missing_pairs(contents, styles, split, config.missing_per_content, config.seed)
    rng = np.random.default_rng([config.seed, split, int(size * 1000)])
    clips: dict[str, list[Clip]] = {name: [] for name in SPLITS}
    for content in contents:
        for style in styles:
            for name in SPLITS:
                pool = [c for c in cache.split(name) if c.content == content and c.style == style]
                if config.clips_per_pair is not None:
                    pool = pool[: config.clips_per_pair]
                if name != "test" and (content, style) in missing:
                    continue
                if name == "train" and size < 1.0:
                    keep = max(1, round(size * len(pool)))
                    pool = [pool[i] for i in sorted(rng.choice(len(pool), keep, replace=False))]
                clips[name].extend(pool)
    return Task(setting, split, size, contents, styles, missing, clips)


def _features(cache: Cache, pca: Pca, clips: list[Clip], frame_step: int) -> list[np.ndarray]:
    return [pca.transform(cache.clip_poses(c)[::frame_step]) for c in clips]


def _labels(task: Task, clips: list[Clip]) -> tuple[np.ndarray, np.ndarray]:
    return (
        np.array([task.contents.index(c.content) for c in clips]),
        np.array([task.styles.index(c.style) for c in clips]),
    )


def _pair_scores(params: ChmmParams, pairs: list[tuple[int, int]], task: Task, seqs) -> np.ndarray:
    """Scores of the per-pair HMMs arranged [K, C, S]; −inf where no HMM exists (missing pairs)."""
    flat = score_all(params, seqs)[:, :, 0]  # [K, pairs]
    out = np.full((seqs.count, len(task.contents), len(task.styles)), -np.inf)
    for index, (c, s) in enumerate(pairs):
        out[:, c, s] = flat[:, index]
    return out


def run_stage(
    cache: Cache,
    pca: Pca,
    task: Task,
    model: str,
    config: ExperimentConfig,
    log: Callable[[str], None],
    init: ChmmParams | None,
) -> tuple[dict, ChmmParams]:
    """Train one model set on the task's training clips and score its validation and test clips
    (and, in the pair setting, every test clip of the other contents, for out-of-set rejection)."""
    train = task.clips["train"]
    content, style = _labels(task, train)
    features = _features(cache, pca, train, config.frame_step)
    history: History
    if model == "hmm-pairs":
        pairs = sorted({(int(c), int(s)) for c, s in zip(content, style)})
        index = {p: i for i, p in enumerate(pairs)}
        seqs = pack(features, np.array([index[(c, s)] for c, s in zip(content, style)]), 0)
        params, history = fit_hmms(seqs, len(pairs), config.em, log)
    elif model == "hmm-content":
        params, history = fit_hmms(pack(features, content, 0), len(task.contents), config.em, log)
    else:
        assert init is not None, "CHMMs start from the content HMMs"
        onehot = model == "chmm-onehot"
        theta = (
            np.eye(len(task.styles))
            if onehot
            else random_theta(len(task.styles), int(model.removeprefix("chmm-d")), config.seed + task.split)
        )
        params, history = fit_chmms(init, pack(features, content, style), theta, not onehot, config.em, log)
    scored = {}
    eval_sets = {"val": task.clips["val"], "test": task.clips["test"]}
    if task.setting == "pair":
        eval_sets["other"] = [c for c in cache.split("test") if c.content not in task.contents]
        if config.clips_per_pair is not None:
            eval_sets["other"] = eval_sets["other"][::20]
    for name, clips in eval_sets.items():
        features = _features(cache, pca, clips, config.frame_step)
        seqs = pack(features)
        scores = _pair_scores(params, pairs, task, seqs) if model == "hmm-pairs" else score_all(params, seqs)
        if model == "hmm-content":  # one score per content, the same for every style: [K, C, 1] → [K, C, S]
            scores = np.broadcast_to(scores, (len(clips), len(task.contents), len(task.styles)))
        scored[name] = {
            "clips": [c.name for c in clips],
            "scores": scores.tolist(),
            "frames": [len(f) for f in features],
        }
    result = {"model": model, "task": task.key, "history": history.to_json(), "scored": scored}
    if model.startswith("chmm-"):
        result["theta"] = params.theta.tolist()
    return result, params


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def run_task(
    cache: Cache,
    pca: Pca,
    task: Task,
    dims: list[int],
    config: ExperimentConfig,
    stages: Path,
    log: Callable[[str], None],
    bar: tqdm,
) -> dict[str, dict]:
    """The model sets of one task (CHMMs of the given |θ|), each loaded from its stage file when it exists."""
    models = ["hmm-pairs", "hmm-content", "chmm-onehot"] + [f"chmm-d{k}" for k in dims]
    out, init = {}, None
    for model in models:
        path = stages / f"{task.key}-{model}.json"
        bar.set_postfix_str(f"{task.key} {model}")
        if path.exists() and not (model == "hmm-content" and not (stages / f"{task.key}-hmm-content.npz").exists()):
            out[model] = json.loads(path.read_text())
            if model == "hmm-content":
                init = _load_params(stages / f"{task.key}-hmm-content.npz")
        else:
            started = time.time()
            out[model], params = run_stage(cache, pca, task, model, config, log, init)
            out[model]["seconds"] = time.time() - started
            if model == "hmm-content":
                init = params
                _save_params(stages / f"{task.key}-hmm-content.npz", params)
            # A stage cache read back only by this module, not a results file: a log-likelihood of −∞ (a
            # clip some pair's HMM cannot produce) is a value here, which Python's json round-trips.
            _atomic_write(path, json.dumps(out[model]))
            log(f"{task.key} {model}: {out[model]['seconds']:.0f} s")
        bar.update(1)
    return out


def _save_params(path: Path, params: ChmmParams) -> None:
    tmp = path.with_name(path.stem + ".tmp.npz")
    np.savez(tmp, **asdict(params))
    tmp.replace(path)


def _load_params(path: Path) -> ChmmParams:
    with np.load(path) as data:
        return ChmmParams(**{k: data[k] for k in data.files})


def _tasks(
    cache: Cache, setting: str, contents: list[str], styles: list[str], splits: range, config: ExperimentConfig
) -> list[Task]:
    return [
        make_task(cache, setting, contents, styles, split, size, config) for split in splits for size in config.sizes
    ]


def _setting_results(tasks: list[Task], results: dict[str, dict[str, dict]], clip_labels) -> list[dict]:
    """Per model and size, the counts of every split."""
    rows: dict[tuple[str, float], dict] = {}
    for task in tasks:
        for model, result in results[task.key].items():
            row = rows.setdefault((model, task.size), {"model": model, "size": task.size, "splits": []})
            row["splits"].append(
                {
                    "split": task.split,
                    "missing_pairs": sorted(map(list, task.missing)),
                    "train_clips": len(task.clips["train"]),
                    **evaluate(result["scored"], task.contents, task.styles, task.missing, clip_labels),
                }
            )
    return list(rows.values())


def _chosen_dim(rows: list[dict], size: float) -> int:
    """|θ| with the best validation content accuracy (selection uses validation only)."""

    def val(row):
        return sum(s["val"]["correct"] for s in row["splits"]) / max(1, sum(s["val"]["total"] for s in row["splits"]))

    learned = [r for r in rows if r["model"].startswith("chmm-d") and r["size"] == size]
    return int(max(learned, key=val)["model"].removeprefix("chmm-d"))


def run_experiment(cache: Cache, runs: Path, config: ExperimentConfig, log: Callable[[str], None]) -> tuple[dict, dict]:
    """All stages (resuming from `runs`), then the document for docs/results/chmm.json and the
    data of its figures."""
    stages = runs / "stages"
    stages.mkdir(parents=True, exist_ok=True)
    config_path = runs / "config.json"
    if config_path.exists() and json.loads(config_path.read_text()) != json.loads(json.dumps(config.to_json())):
        raise ChmmError(
            f"{config_path}: the stages there were run with another configuration; remove {runs} or pass another --runs"
        )
    write_json(config_path, config.to_json(), end="", indent=1)
    all_contents = sorted({c.content for c in cache.clips})
    contents = list(config.contents or all_contents)
    styles = sorted({c.style for c in cache.clips})
    clip_labels = {c.name: (c.content, c.style) for c in cache.clips}
    train_poses = np.concatenate([cache.clip_poses(c) for c in cache.split("train") if c.content in contents])
    pca, explained = fit_pca(train_poses, config.pca_dim)
    first, rest = range(1), range(1, config.splits)
    stage_count = 2 * len(config.sizes) * ((3 + len(config.theta_dims)) + len(rest) * 4)
    bar = tqdm(total=stage_count, desc="chmm stages", unit="stage")
    # Split 0: every |θ|; it picks the confusable pair and, per setting and size, the |θ| that
    # the other splits run (by validation accuracy).
    tasks = {"all": _tasks(cache, "all", contents, styles, first, config)}
    results = {t.key: run_task(cache, pca, t, list(config.theta_dims), config, stages, log, bar) for t in tasks["all"]}
    first_full = next(t for t in tasks["all"] if t.size == 1.0)
    pair = most_confused_pair(results[first_full.key]["hmm-pairs"]["scored"], contents, clip_labels)
    log(f"confusable pair: {pair['contents']} (validation confusion rate {pair['val_confusion_rate']:.3f})")
    tasks["pair"] = _tasks(cache, "pair", pair["contents"], styles, first, config)
    results.update(
        {t.key: run_task(cache, pca, t, list(config.theta_dims), config, stages, log, bar) for t in tasks["pair"]}
    )
    chosen = {
        name: {size: _chosen_dim(_setting_results(ts, results, clip_labels), size) for size in config.sizes}
        for name, ts in tasks.items()
    }
    for name, setting_contents in (("all", contents), ("pair", pair["contents"])):
        for task in _tasks(cache, name, setting_contents, styles, rest, config):
            results[task.key] = run_task(cache, pca, task, [chosen[name][task.size]], config, stages, log, bar)
            tasks[name].append(task)
    bar.close()
    tasks_all, tasks_pair = tasks["all"], tasks["pair"]

    settings = {}
    for name, setting_tasks in (("all", tasks_all), ("pair", tasks_pair)):
        rows = _setting_results(setting_tasks, results, clip_labels)
        settings[name] = {
            "contents": setting_tasks[0].contents,
            "results": rows,
            "chosen_theta_dim": {f"{size:g}": chosen[name][size] for size in config.sizes},
        }
    pair_full = next(t for t in tasks_pair if t.split == 0 and t.size == 1.0)
    rejection = {}
    for model in ("hmm-pairs", f"chmm-d{chosen['pair'][1.0]}"):
        scored = results[pair_full.key][model]["scored"]
        rejection[model] = roc(best_per_frame(scored["test"]), best_per_frame(scored["other"]))
    quarter = next(t for t in tasks_all if t.split == 0 and t.size == min(config.sizes))
    quarter_dim = chosen["all"][min(config.sizes)]
    confusion_model = f"chmm-d{quarter_dim}"
    two_d = "chmm-d2" if 2 in config.theta_dims else f"chmm-d{config.theta_dims[0]}"
    figures = {
        "loglik": {
            "hmm": results[pair_full.key]["hmm-content"]["history"],
            "chmm": results[pair_full.key][two_d]["history"],
            "model": two_d,
            "task": pair_full.key,
        },
        "theta": {
            "trajectory": results[first_full.key][two_d]["history"]["theta"],
            "styles": styles,
            "task": first_full.key,
        },
    }
    doc = {
        "format": "motion-lab-chmm-results",
        "version": 1,
        "command": "python -m training chmm" + (" --quick" if config.clips_per_pair is not None else ""),
        "quick": config.clips_per_pair is not None,
        "split_hash": cache.split_hash,
        "config": config.to_json(),
        "styles": styles,
        "features": {
            "columns": "pose[4:67] (Hips tilt + 20 joint exp-maps)",
            "pca_dim": config.pca_dim,
            "explained_variance": explained,
            "train_frames": len(train_poses),
        },
        "confusable_pair": pair,
        "settings": settings,
        "rejection": {"task": pair_full.key, "models": rejection},
        "style_confusion": {
            "task": quarter.key,
            "model": confusion_model,
            "setting": "all",
            "counts": style_confusion(results[quarter.key][confusion_model]["scored"], styles, clip_labels),
        },
        "stage_seconds": {
            f"{k}/{m}": round(r.get("seconds", 0.0), 1) for k, v in results.items() for m, r in v.items()
        },
        "seconds": sum(
            r.get("seconds", 0.0) for v in results.values() for r in v.values()
        ),  # stage compute, kept across resumes
    }
    return doc, figures
