"""The training subcommands: train, train-all, train-shipped, train-release, train-baselines,
train-folds, train-style-classifier, train-judges."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..commandline import BVH_DATA, CACHE_REQUIRED, DATA_REQUIRED, FOLD_NAMES, RUNS, THREADS, add_command, arg

FOLD_MODELS = ("asae-delta", "dasae-d8-delta")  # shipped.FOLD_MODEL_IDS spelled out: shipped loads torch (tested)
ONE_THREAD = arg("--threads", type=int, default=1)


def _config_from_args(args: argparse.Namespace):
    from .config import TrainConfig

    overrides = {
        "kind": args.model,
        "style_code_dim": args.style_dim,
        "epochs": args.epochs,
        "time_budget_minutes": args.minutes,
        "threads": args.threads,
        "seed": args.seed,
        "name": args.name,
        "loss_weights": args.loss_weights,
        "delta": args.delta,
        "standardize_code": args.standardize_code,
    }
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if args.config:
        return TrainConfig.from_file(Path(args.config), **overrides)
    return TrainConfig(**overrides)


def cmd_train(args: argparse.Namespace) -> None:
    from .train import train

    run = train(_config_from_args(args), Path(args.data), Path(args.runs))
    print(f"run folder: {run}")


def cmd_train_all(args: argparse.Namespace) -> None:
    from dataclasses import replace

    from .shipped import TRAINED_BY_TRAIN_ALL
    from .train import train

    for config in TRAINED_BY_TRAIN_ALL:
        overrides = {k: v for k, v in {"time_budget_minutes": args.minutes, "threads": args.threads}.items() if v}
        train(replace(config, **overrides), Path(args.data), Path(args.runs))


def _train_listed(listed, what: str, args: argparse.Namespace, warm_start: str | None = None) -> None:
    """Trains (or resumes, or skips when finished) `listed` configs, or those of `--only`, with
    the command line's budget and threads, each from warm_start/<id>/weights.pt when given;
    prints each run's summary."""
    from dataclasses import replace

    from .config import ConfigError
    from .train import train_queue

    ids = [c.name for c in listed]
    unknown = sorted(set(args.only or []) - set(ids))
    if unknown:
        raise ConfigError(f"unknown {what} {unknown}; expected some of {', '.join(ids)}")
    configs = [
        replace(c, time_budget_minutes=args.minutes, threads=args.threads)
        for c in listed
        if not args.only or c.name in args.only
    ]
    if warm_start:
        configs = [replace(c, warm_start=str(Path(warm_start) / c.name / "weights.pt")) for c in configs]
    for s in train_queue(configs, Path(args.data), Path(args.runs)):
        print(
            f"{s['name']:16s} {s['kind']:8s} {s['epochs']:4d} epochs {s['steps']:6d} steps {s['minutes']:5.1f} min  "
            f"best val {s['best_val']:.4f}"
        )


def cmd_train_shipped(args: argparse.Namespace) -> None:
    from .shipped import TRAINED_BY_TRAIN_SHIPPED

    _train_listed(TRAINED_BY_TRAIN_SHIPPED, "shipped model(s)", args, args.warm_start)


def cmd_train_release(args: argparse.Namespace) -> None:
    from .shipped import TRAINED_BY_TRAIN_RELEASE

    _train_listed(TRAINED_BY_TRAIN_RELEASE, "release model(s)", args)


def cmd_train_baselines(args: argparse.Namespace) -> None:
    from .shipped import TRAINED_BY_TRAIN_BASELINES

    _train_listed(TRAINED_BY_TRAIN_BASELINES, "baseline(s)", args)


def cmd_train_folds(args: argparse.Namespace) -> None:
    from dataclasses import replace

    from ..data.dataset import FOLDS, SplitConfig, prepare
    from .checkpoint import load_checkpoint
    from .config import ConfigError
    from .shipped import FOLD_MODEL_IDS
    from .train import train_queue

    folds = args.only or FOLD_NAMES
    for fold in folds:
        cache = Path(args.caches) / fold
        if not (cache / "meta.json").exists():
            print(f"preparing {cache}: {', '.join(FOLDS[fold])} held out")
            prepare(Path(args.data), cache, SplitConfig(held_out_contents=FOLDS[fold]))
    # One model across every fold before the next, so a run cut short has complete rows.
    for model_id in args.models or FOLD_MODEL_IDS:
        config = replace(
            load_checkpoint(Path(args.checkpoints) / model_id / "weights.pt")["config"],
            epochs=200,
            time_budget_minutes=args.minutes,
            threads=args.threads,
        )
        if config.warm_start and not args.warm_start:
            raise ConfigError(
                f"{model_id} was fine-tuned from {config.warm_start}, which saw every family: its fold "
                f"runs need --warm-start DIR, the fold runs of the recipe it started from (DIR/<fold>/<id>)"
            )
        for fold in folds:
            if args.warm_start:
                config = replace(config, warm_start=str(Path(args.warm_start) / fold / model_id / "best.pt"))
            for s in train_queue([config], Path(args.caches) / fold, Path(args.runs) / fold):
                print(
                    f"{fold:16s} {s['name']:16s} {s['epochs']:4d} epochs {s['steps']:6d} steps {s['minutes']:5.1f} min  "
                    f"best val {s['best_val']:.4f}"
                )


def cmd_train_style_classifier(args: argparse.Namespace) -> None:
    from .styleclf import StyleClassifierConfig, train_style_classifier

    config = StyleClassifierConfig(time_budget_minutes=args.minutes, threads=args.threads or 0, label=args.label)
    print(f"run folder: {train_style_classifier(config, Path(args.data), Path(args.runs))}")


def cmd_train_judges(args: argparse.Namespace) -> None:
    from .shipped import JUDGES, LOSS_CLASSIFIERS
    from .styleclf import StyleClassifierConfig, train_style_classifier

    for group in (*JUDGES.values(), LOSS_CLASSIFIERS):
        for fields in group.values():
            config = StyleClassifierConfig(time_budget_minutes=args.minutes, threads=args.threads or 0, **fields)
            if (Path(args.checkpoints) / config.run_name / "weights.pt").exists():
                print(f"{config.run_name}: {args.checkpoints}/{config.run_name}/weights.pt is there")
                continue
            print(f"{config.run_name}: run folder {train_style_classifier(config, Path(args.data), Path(args.runs))}")


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "train",
        cmd_train,
        "train or resume one model",
        arg("--model", help="sae, svae, asae, casae, asfsae, dasae, or the frame predictors erd, lstm3lr"),
        arg("--config", help="JSON file of TrainConfig fields"),
        CACHE_REQUIRED,
        arg("--runs", default="runs", help="folder of run folders (training checkpoints, logs)"),
        arg("--style-dim", type=int, help="DASAE style code size k"),
        arg("--delta", dest="delta", action="store_true", default=None, help="-Δ variant (default)"),
        arg("--no-delta", dest="delta", action="store_false"),
        arg("--epochs", type=int),
        arg("--minutes", type=float, help="training time budget (default 30)"),
        THREADS,
        arg("--seed", type=int),
        arg(
            "--loss-weights",
            type=float,
            nargs=4,
            metavar=("REC", "D_A", "D_S", "D_C"),
            help="loss weights in table 8.7's order (default: table 8.7's for the model)",
        ),
        arg(
            "--standardize-code",
            dest="standardize_code",
            action="store_true",
            default=None,
            help="BatchNorm on the content code (default for the adversarial models)",
        ),
        arg(
            "--no-standardize-code",
            dest="standardize_code",
            action="store_false",
            help="the content code as table 8.5 has it (default for SAE)",
        ),
        arg("--name", help="run folder name (default: derived from the model)"),
    )
    add_command(
        subparsers,
        "train-all",
        cmd_train_all,
        "train (or resume) the shipped models and the DASAE style-size sweep",
        DATA_REQUIRED,
        RUNS,
        arg("--minutes", type=float),
        THREADS,
    )
    add_command(
        subparsers,
        "train-shipped",
        cmd_train_shipped,
        "train (or resume, or skip when finished) the shipped "
        "models with the generalisation recipe (models/shipped.py), then promote them",
        DATA_REQUIRED,
        arg("--runs", default="runs/shipped"),
        arg("--minutes", type=float, default=30.0, help="each run's time budget (CPU minutes on a CPU)"),
        ONE_THREAD,
        arg("--only", nargs="+", metavar="ID", help="these models only (e.g. asae-delta)"),
        arg(
            "--warm-start",
            metavar="DIR",
            help="start each model from DIR/<id>/weights.pt (e.g. checkpoints: "
            "fine-tune the shipped models) instead of fresh weights",
        ),
    )
    add_command(
        subparsers,
        "train-release",
        cmd_train_release,
        "train (or resume, or skip when finished) the next release: the shipped models fine-tuned with "
        "other people's motion, and DASAE+ (models/shipped.py TRAINED_BY_TRAIN_RELEASE); needs prepare-performers",
        DATA_REQUIRED,
        arg("--runs", default="runs/release"),
        arg("--minutes", type=float, default=30.0, help="each run's time budget (CPU minutes on a CPU)"),
        ONE_THREAD,
        arg("--only", nargs="+", metavar="ID", help="these models only (e.g. dasae-plus-d8-delta)"),
    )
    add_command(
        subparsers,
        "train-baselines",
        cmd_train_baselines,
        "train (or resume, or skip when finished) the "
        "baselines and missing variants: SVAE, ERD, LSTM3LR, ASAE, CASAE, DASAE-d3/d5-Δ",
        DATA_REQUIRED,
        RUNS,
        arg("--minutes", type=float, default=30.0, help="each run's time budget"),
        ONE_THREAD,
        arg("--only", nargs="+", metavar="ID", help="these runs only (run ids, e.g. svae erd)"),
    )
    add_command(
        subparsers,
        "train-folds",
        cmd_train_folds,
        "the evaluation's leave-family-out folds: a cache per fold "
        "(that family's clips held out, normalisation refit) and ASAE-Δ and DASAE-d8-Δ trained on it with the "
        "shipped settings (resumable)",
        BVH_DATA,
        arg("--caches", default=".cache", help="where the fold caches are prepared (<caches>/<fold>)"),
        arg("--checkpoints", default="checkpoints", help="the shipped models' weights-only checkpoints"),
        arg("--runs", default="runs/folds", help="run folders (<runs>/<fold>/<id>)"),
        arg("--minutes", type=float, default=15.0, help="budget per run (the issue's 15 minutes)"),
        ONE_THREAD,
        arg("--only", nargs="+", choices=FOLD_NAMES, metavar="FOLD", help="these folds only"),
        arg("--models", nargs="+", choices=FOLD_MODELS, metavar="ID", help="these models only"),
        arg(
            "--warm-start",
            metavar="DIR",
            help="fine-tuned models: start each fold run from DIR/<fold>/<id>/"
            "best.pt, a run of the recipe they were fine-tuned from on the "
            "same fold (never from the shipped weights, which saw the "
            "family)",
        ),
    )
    add_command(
        subparsers,
        "train-style-classifier",
        cmd_train_style_classifier,
        "the LSTM style classifier of thesis §8.2.4 (or, with --label content, the evaluation's content classifier)",
        DATA_REQUIRED,
        RUNS,
        arg("--minutes", type=float, default=10.0),
        THREADS,
        arg("--label", choices=("style", "content"), default="style", help="the labels it learns"),
    )
    add_command(
        subparsers,
        "train-judges",
        cmd_train_judges,
        "the classifiers that judge style transfer (shipped.JUDGES: two style/content pairs) and the "
        "separate pair a loss may read (shipped.LOSS_CLASSIFIERS) not yet promoted into --checkpoints; "
        "then promote them",
        DATA_REQUIRED,
        RUNS,
        arg("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt"),
        arg("--minutes", type=float, default=10.0, help="each classifier's training time budget"),
        THREADS,
    )
