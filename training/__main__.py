"""Command line: `python -m training <command> [options]`."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import MotionLabError
from .jsonio import json_text, write_json

DEFAULT_DATA = "../shared/datasets/bandai-namco-motion-2.tar.xz"
OTHER_PERFORMERS = "../shared/datasets/other-performers.tar.xz"
FOLD_NAMES = ("fold-a-wave", "fold-b-raise-up", "fold-c-run")  # data.dataset.FOLDS' keys (tested)
SELECTION_FOLD_NAMES = ("fold-d-walk-turn",)  # data.dataset.SELECTION_FOLDS' keys (tested)
FOLD_MODELS = ("asae-delta", "dasae-d8-delta")  # models.shipped.FOLD_MODEL_IDS (tested)


def cmd_prepare(args: argparse.Namespace) -> None:
    from .data.dataset import SplitConfig, format_report, prepare, report_document
    data, out = Path(args.data), Path(args.out)
    from .data.dataset import FOLDS, SELECTION_FOLDS
    held_out = (FOLDS | SELECTION_FOLDS)[args.fold] if args.fold else ()
    report = prepare(data, out, SplitConfig(seed=args.seed, held_out_contents=held_out), up=args.up, units=args.units)
    doc = report_document(report, data.name)
    print(format_report(doc))
    report_path = args.report if args.report is not None else "" if args.fold else "docs/results/dataset.json"
    if report_path:
        path = Path(report_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, doc, indent=1)
        print(f"wrote {path}")
    print(f"wrote {out} in {report.seconds:.1f} s (split hash {report.split_hash})")


def cmd_publish_skeleton(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .export.publish import publish_skeleton
    written = publish_skeleton(load_cache(Path(args.data)), Path(args.public))
    for path in written:
        print(f"wrote {path}")


def cmd_fixtures(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .export.fixtures import write_fk_golden, write_synthetic_bvh
    cache = load_cache(Path(args.data))
    out = Path(args.out)
    print(f"wrote {write_fk_golden(cache, out / 'fk_golden.json')}")
    print(f"wrote {write_synthetic_bvh(cache.spec.skeleton, out / 'synthetic.bvh')}")
    from .retarget.fixtures import write_retarget_fixtures
    for path in write_retarget_fixtures(out / "retarget"):
        print(f"wrote {path}")


def cmd_model_fixtures(args: argparse.Namespace) -> None:
    from .export.model_fixtures import write_model_fixture, write_random_golden
    from .models.checkpoint import load_checkpoint, model_from_checkpoint
    from .models.shipped import exported_ids
    out = Path(args.out)
    for model_id in exported_ids(args.dasae):
        saved = load_checkpoint(Path(args.checkpoints) / model_id / "weights.pt")
        path = write_model_fixture(model_from_checkpoint(saved).ae, saved["config"].kind, model_id, out / "models")
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KB)")
    print(f"wrote {write_random_golden(out / 'random_golden.json')}")


def _config_from_args(args: argparse.Namespace):
    from .models.config import TrainConfig
    overrides = {"kind": args.model, "style_code_dim": args.style_dim, "epochs": args.epochs,
                 "time_budget_minutes": args.minutes, "threads": args.threads, "seed": args.seed,
                 "name": args.name, "loss_weights": args.loss_weights, "delta": args.delta,
                 "standardize_code": args.standardize_code}
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if args.config:
        return TrainConfig.from_file(Path(args.config), **overrides)
    return TrainConfig(**overrides)


def cmd_train(args: argparse.Namespace) -> None:
    from .models.train import train
    run = train(_config_from_args(args), Path(args.data), Path(args.runs))
    print(f"run folder: {run}")


def cmd_train_all(args: argparse.Namespace) -> None:
    from dataclasses import replace
    from .models.shipped import TRAINED_BY_TRAIN_ALL
    from .models.train import train
    for config in TRAINED_BY_TRAIN_ALL:
        overrides = {k: v for k, v in {"time_budget_minutes": args.minutes, "threads": args.threads}.items() if v}
        train(replace(config, **overrides), Path(args.data), Path(args.runs))


def _train_listed(listed, what: str, args: argparse.Namespace, warm_start: str | None = None) -> None:
    """Trains (or resumes, or skips when finished) `listed` configs, or those of `--only`, with
    the command line's budget and threads, each from warm_start/<id>/weights.pt when given;
    prints each run's summary."""
    from dataclasses import replace
    from .models.config import ConfigError
    from .models.train import train_queue
    ids = [c.name for c in listed]
    unknown = sorted(set(args.only or []) - set(ids))
    if unknown:
        raise ConfigError(f"unknown {what} {unknown}; expected some of {', '.join(ids)}")
    configs = [replace(c, time_budget_minutes=args.minutes, threads=args.threads) for c in listed
               if not args.only or c.name in args.only]
    if warm_start:
        configs = [replace(c, warm_start=str(Path(warm_start) / c.name / "weights.pt")) for c in configs]
    for s in train_queue(configs, Path(args.data), Path(args.runs)):
        print(f"{s['name']:16s} {s['kind']:8s} {s['epochs']:4d} epochs {s['steps']:6d} steps {s['minutes']:5.1f} min  "
              f"best val {s['best_val']:.4f}")


def cmd_train_shipped(args: argparse.Namespace) -> None:
    from .models.shipped import TRAINED_BY_TRAIN_SHIPPED
    _train_listed(TRAINED_BY_TRAIN_SHIPPED, "shipped model(s)", args, args.warm_start)


def cmd_train_baselines(args: argparse.Namespace) -> None:
    from .models.shipped import TRAINED_BY_TRAIN_BASELINES
    _train_listed(TRAINED_BY_TRAIN_BASELINES, "baseline(s)", args)


def cmd_train_folds(args: argparse.Namespace) -> None:
    from dataclasses import replace
    from .data.dataset import FOLDS, SplitConfig, prepare
    from .models.checkpoint import load_checkpoint
    from .models.config import ConfigError
    from .models.shipped import FOLD_MODEL_IDS
    from .models.train import train_queue
    folds = args.only or FOLD_NAMES
    for fold in folds:
        cache = Path(args.caches) / fold
        if not (cache / "meta.json").exists():
            print(f"preparing {cache}: {', '.join(FOLDS[fold])} held out")
            prepare(Path(args.data), cache, SplitConfig(held_out_contents=FOLDS[fold]))
    # One model across every fold before the next, so a run cut short has complete rows.
    for model_id in args.models or FOLD_MODEL_IDS:
        config = replace(load_checkpoint(Path(args.checkpoints) / model_id / "weights.pt")["config"], epochs=200,
                         time_budget_minutes=args.minutes, threads=args.threads)
        if config.warm_start and not args.warm_start:
            raise ConfigError(f"{model_id} was fine-tuned from {config.warm_start}, which saw every family: its fold "
                              f"runs need --warm-start DIR, the fold runs of the recipe it started from (DIR/<fold>/<id>)")
        for fold in folds:
            if args.warm_start:
                config = replace(config, warm_start=str(Path(args.warm_start) / fold / model_id / "best.pt"))
            for s in train_queue([config], Path(args.caches) / fold, Path(args.runs) / fold):
                print(f"{fold:16s} {s['name']:16s} {s['epochs']:4d} epochs {s['steps']:6d} steps {s['minutes']:5.1f} min  "
                      f"best val {s['best_val']:.4f}")


def cmd_train_style_classifier(args: argparse.Namespace) -> None:
    from .models.styleclf import StyleClassifierConfig, train_style_classifier
    config = StyleClassifierConfig(time_budget_minutes=args.minutes, threads=args.threads or 0, label=args.label)
    print(f"run folder: {train_style_classifier(config, Path(args.data), Path(args.runs))}")


def cmd_ikprior(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .ik.prior import IKPriorConfig, build, prior_id, read_prior, write_golden
    if args.fixture_only:  # from the exported tables, as the web app reads them
        priors = [read_prior(Path(args.public) / "ik" / f"{prior_id(m)}.json") for m in args.clusters]
        print(f"wrote {write_golden(priors, load_cache(Path(args.data)).spec, Path(args.fixture))}")
        return
    config = IKPriorConfig(clusters=tuple(args.clusters), seed=args.seed)
    public = None if args.no_public else Path(args.public)
    fixture = None if args.no_fixture else Path(args.fixture)
    for path in build(load_cache(Path(args.data)), public, fixture, config):
        print(f"wrote {path}")


def cmd_sanity(args: argparse.Namespace) -> None:
    import torch
    from .data.dataset import load_cache
    from .eval.sanity import sanity_report
    from .export.publish import current_commit
    if args.threads:
        torch.set_num_threads(args.threads)
    results = sanity_report(load_cache(Path(args.data)), Path(args.runs), Path(args.out), current_commit())
    print((Path(args.out) / "generative-sanity.md").read_text())
    print(f"best DASAE: {results['best_dasae']}")


def cmd_promote(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .export.promote import promote
    cache = load_cache(Path(args.data)) if args.data else None
    for source in args.source:
        target = promote(Path(source), Path(args.out), cache)
        print(f"wrote {target} ({target.stat().st_size / 1e6:.2f} MB)")


def cmd_export(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .export.onnx import export_model, export_style_classifier, register_models
    from .export.publish import read_manifest, write_manifest
    from .models.shipped import STYLE_CLASSIFIER_ID, exported_ids
    cache = load_cache(Path(args.data))
    checkpoints, public = Path(args.checkpoints), Path(args.public)
    sanity_path = Path(args.sanity)
    sanity = json.loads(sanity_path.read_text()) if sanity_path.exists() else {"models": {}}
    entries = []
    for model_id in exported_ids(args.dasae):
        weights = checkpoints / model_id / "weights.pt"
        if not weights.exists():
            print(f"skipping {model_id}: no weights at {weights} (python -m training promote runs/{model_id})")
            continue
        metrics = {k: v for k, v in sanity["models"].get(model_id, {}).items()
                   if k in ("rad_per_joint", "cm_per_joint", "root_velocity_cm_per_frame", "restyle_accuracy",
                            "sample_speed_ratio_min", "sample_speed_ratio_max")}
        entries.append(export_model(weights, cache, public, Path(args.fixtures), metrics))
        print(f"exported {model_id}")
    register_models(public, entries)
    classifier = checkpoints / STYLE_CLASSIFIER_ID / "weights.pt"
    if classifier.exists():
        manifest = read_manifest(public)
        manifest["style_classifier"] = export_style_classifier(classifier, cache, public)
        write_manifest(public, manifest)
        print("exported style-classifier")


def cmd_familiarity(args: argparse.Namespace) -> None:
    from .data.dataset import load_cache
    from .export.onnx import refresh_familiarity
    fixtures = Path(args.fixtures)
    print(f"wrote {refresh_familiarity(Path(args.checkpoints), load_cache(Path(args.data)), Path(args.public), fixtures, print)}")
    print(f"wrote {fixtures / 'familiarity.json'}")


def cmd_chmm(args: argparse.Namespace) -> None:
    from .chmm.run import run_chmm_command
    for path in run_chmm_command(Path(args.data), args.runs and Path(args.runs), Path(args.out), args.quick):
        print(f"wrote {path}")


def cmd_eval(args: argparse.Namespace) -> None:
    import json
    import torch
    from .data.dataset import load_cache
    from .eval.plots import draw_eval_plots
    from .eval.suite import Sizes, run_suite
    from .export.publish import current_commit
    if args.threads:
        torch.set_num_threads(args.threads)
    sizes = Sizes.quick() if args.quick else Sizes()
    work = Path(args.work or ("runs/eval-quick" if args.quick else "runs/eval"))
    out = Path(args.out)
    previous = json.loads(out.read_text()) if out.exists() and not args.quick else None
    report = run_suite(load_cache(Path(args.data)), Path(args.checkpoints), Path(args.runs), work, sizes,
                       current_commit(), caches=Path(args.caches) if args.caches else None, previous=previous,
                       only=set(args.models) if args.models else None,
                       fold_runs=Path(args.folds) if args.folds else None)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, report, indent=1)
    print(f"wrote {out}")
    for path in draw_eval_plots(report, out.parent, out.stem):
        print(f"wrote {path}")


def cmd_compare_recipes(args: argparse.Namespace) -> None:
    import torch
    from .data.dataset import load_cache
    from .eval.recipes import compare_recipes
    if args.threads:
        torch.set_num_threads(args.threads)
    report = compare_recipes(load_cache(Path(args.data)), Path(args.runs), Path(args.work))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, report, indent=1)
    print(f"wrote {out}")


def cmd_chmm_export(args: argparse.Namespace) -> None:
    from .chmm.export import export_app_models
    from .chmm.train import EmConfig
    from .data.dataset import load_cache
    for path in export_app_models(load_cache(Path(args.data)), Path(args.public), Path(args.fixture), EmConfig(), print):
        print(f"wrote {path}")


def cmd_chmm_fixtures(args: argparse.Namespace) -> None:
    from .chmm.export import write_fixtures
    from .data.dataset import load_cache
    print(f"wrote {write_fixtures(Path(args.model), load_cache(Path(args.data)), Path(args.fixture))}")


def cmd_chmm_missing(args: argparse.Namespace) -> None:
    from .chmm.diagnose import diagnose_missing_pairs
    from .chmm.experiment import ExperimentConfig
    from .data.dataset import load_cache
    from .export.publish import current_commit
    results = json.loads(Path(args.results).read_text())
    doc = diagnose_missing_pairs(load_cache(Path(args.data)), results["confusable_pair"]["contents"], ExperimentConfig(),
                                 print)
    doc["commit"] = current_commit()
    out = Path(args.out)
    write_json(out, doc, indent=1)
    print(f"wrote {out}")


def cmd_chmm_score(args: argparse.Namespace) -> None:
    from .chmm.export import read_spec, score_file
    spec = read_spec(Path(args.skeleton))
    print(json_text([score_file(Path(args.model), spec, Path(f)) for f in args.clips], "the scores"))


def cmd_retarget(args: argparse.Namespace) -> None:
    from .retarget.command import read_target, run_retarget
    lines = run_retarget(Path(args.source), Path(args.out), read_target(Path(args.skeleton)),
                         args.mapping and Path(args.mapping), args.up, args.units, args.fps, args.back and Path(args.back),
                         args.write_mapping and Path(args.write_mapping))
    print("\n".join(lines))


def cmd_check_rigs(args: argparse.Namespace) -> None:
    from .retarget.command import read_target
    from .retarget.corpus import check_corpus
    archive = Path(args.archive)
    if not archive.exists():
        raise FileNotFoundError(f"{archive}: no such archive (other-performers.tar.xz, see ../shared/datasets/README.md)")
    doc = check_corpus(archive, read_target(Path(args.skeleton)), args.sample)
    if args.out:
        write_json(Path(args.out), doc, separators=(",", ":"))  # one line: the repository keeps to its size budget
        print(f"wrote {args.out}")
    print(f"{doc['clips']} clips in {doc['seconds']:.0f} s: {len(doc['failures'])} failed the goals")
    if doc["failures"]:
        sys.exit(1)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m training", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    p = commands.add_parser("prepare", help="BVH clips → pose-vector cache + split file")
    p.add_argument("--data", default=DEFAULT_DATA, help="folder of BVH clips or a .tar/.tar.xz of one")
    p.add_argument("--out", required=True, help="cache folder to write")
    p.add_argument("--seed", type=int, default=2018)
    from .retarget.source import UNITS, UP_AXES
    p.add_argument("--up", choices=tuple(UP_AXES),
                   help="every clip's up axis (default: detected per clip from head over feet)")
    p.add_argument("--units", choices=tuple(UNITS),
                   help="every clip's length unit (default: detected per clip from the leg length)")
    p.add_argument("--fold", choices=FOLD_NAMES + SELECTION_FOLD_NAMES,
                   help="a leave-family-out fold (of the evaluation, or fold-d for choosing a recipe): that "
                        "family's clips all go to test")
    p.add_argument("--report", help="write the report (counts, split, skipped files, split hash) as JSON here; "
                   "'' for none (default: docs/results/dataset.json, none for a fold)")
    p.set_defaults(run=cmd_prepare)

    p = commands.add_parser("retarget", help="a humanoid BVH of another skeleton (Mixamo, CMU, Poser, HumanIK, …) onto "
                            "the dataset skeleton, or with --back a dataset-skeleton BVH onto that skeleton")
    p.add_argument("source", help="the BVH whose skeleton is retargeted")
    p.add_argument("--out", required=True, help="BVH to write")
    p.add_argument("--skeleton", default="public/skeleton.json", help="the dataset skeleton and its mean rotations")
    p.add_argument("--mapping", help="a mapping JSON (as the app downloads it) instead of the automatic one")
    p.add_argument("--write-mapping", help="write the mapping used as JSON here")
    p.add_argument("--up", help="the source's up axis (y, z, x, -y, -z, -x; default: detected)")
    p.add_argument("--units", help="the source's length unit (cm, m, mm, in; default: detected)")
    p.add_argument("--fps", type=float, help="resample the result to this rate (default: the source's)")
    p.add_argument("--back", help="a dataset-skeleton BVH to write on the source's skeleton instead")
    p.set_defaults(run=cmd_retarget)

    p = commands.add_parser("check-rigs", help="retarget every clip of other-performers.tar.xz (or a seeded sample) "
                            "and judge each by an independent FK: finite pose vectors, limb directions, contacts")
    p.add_argument("--archive", default=OTHER_PERFORMERS, help="other-performers.tar.xz")
    p.add_argument("--skeleton", default="public/skeleton.json", help="the dataset skeleton and its mean rotations")
    p.add_argument("--sample", type=int, help="a seeded sample of this many clips instead of all")
    p.add_argument("--out", help="results JSON to write (npm run check:rigs: docs/results/rigs-python.json)")
    p.set_defaults(run=cmd_check_rigs)

    p = commands.add_parser("publish-skeleton", help="write public/skeleton.json and the manifest's skeleton entry")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--public", default="public")
    p.set_defaults(run=cmd_publish_skeleton)

    p = commands.add_parser("fixtures", help="golden fixtures for the TypeScript tests")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--out", default="tests/fixtures")
    p.set_defaults(run=cmd_fixtures)

    p = commands.add_parser("model-fixtures", help="parity fixtures of the exported models (PyTorch outputs for "
                                                   "seeded inputs) and the generator's golden values")
    p.add_argument("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt")
    p.add_argument("--out", default="tests/fixtures", help="writes models/<id>.json and random_golden.json here")
    p.add_argument("--dasae", help="DASAE to write instead of the shipped one")
    p.set_defaults(run=cmd_model_fixtures)

    p = commands.add_parser("train", help="train or resume one model")
    p.add_argument("--model", help="sae, svae, asae, casae, asfsae, dasae, or the frame predictors erd, lstm3lr")
    p.add_argument("--config", help="JSON file of TrainConfig fields")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--runs", default="runs", help="folder of run folders (training checkpoints, logs)")
    p.add_argument("--style-dim", type=int, help="DASAE style code size k")
    p.add_argument("--delta", dest="delta", action="store_true", default=None, help="-Δ variant (default)")
    p.add_argument("--no-delta", dest="delta", action="store_false")
    p.add_argument("--epochs", type=int)
    p.add_argument("--minutes", type=float, help="training time budget (default 30)")
    p.add_argument("--threads", type=int)
    p.add_argument("--seed", type=int)
    p.add_argument("--loss-weights", type=float, nargs=4, metavar=("REC", "D_A", "D_S", "D_C"),
                   help="loss weights in table 8.7's order (default: table 8.7's for the model)")
    p.add_argument("--standardize-code", dest="standardize_code", action="store_true", default=None,
                   help="BatchNorm on the content code (default for the adversarial models)")
    p.add_argument("--no-standardize-code", dest="standardize_code", action="store_false",
                   help="the content code as table 8.5 has it (default for SAE)")
    p.add_argument("--name", help="run folder name (default: derived from the model)")
    p.set_defaults(run=cmd_train)

    p = commands.add_parser("train-all", help="train (or resume) the shipped models and the DASAE style-size sweep")
    p.add_argument("--data", required=True)
    p.add_argument("--runs", default="runs")
    p.add_argument("--minutes", type=float)
    p.add_argument("--threads", type=int)
    p.set_defaults(run=cmd_train_all)

    p = commands.add_parser("train-shipped", help="train (or resume, or skip when finished) the shipped models with "
                                                   "the generalisation recipe (models/shipped.py), then promote them")
    p.add_argument("--data", required=True)
    p.add_argument("--runs", default="runs/shipped")
    p.add_argument("--minutes", type=float, default=30.0, help="each run's time budget (CPU minutes on a CPU)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--only", nargs="+", metavar="ID", help="these models only (e.g. asae-delta)")
    p.add_argument("--warm-start", metavar="DIR", help="start each model from DIR/<id>/weights.pt (e.g. checkpoints: "
                                                       "fine-tune the shipped models) instead of fresh weights")
    p.set_defaults(run=cmd_train_shipped)

    p = commands.add_parser("train-baselines", help="train (or resume, or skip when finished) the baselines and "
                                                     "missing variants: SVAE, ERD, LSTM3LR, ASAE, CASAE, DASAE-d3/d5-Δ")
    p.add_argument("--data", required=True)
    p.add_argument("--runs", default="runs")
    p.add_argument("--minutes", type=float, default=30.0, help="each run's time budget")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--only", nargs="+", metavar="ID", help="these runs only (run ids, e.g. svae erd)")
    p.set_defaults(run=cmd_train_baselines)

    p = commands.add_parser("train-folds", help="the evaluation's leave-family-out folds: a cache per fold (that "
                            "family's clips held out, normalisation refit) and ASAE-Δ and DASAE-d8-Δ trained on it "
                            "with the shipped settings (resumable)")
    p.add_argument("--data", default=DEFAULT_DATA, help="folder of BVH clips or a .tar/.tar.xz of one")
    p.add_argument("--caches", default=".cache", help="where the fold caches are prepared (<caches>/<fold>)")
    p.add_argument("--checkpoints", default="checkpoints", help="the shipped models' weights-only checkpoints")
    p.add_argument("--runs", default="runs/folds", help="run folders (<runs>/<fold>/<id>)")
    p.add_argument("--minutes", type=float, default=15.0, help="budget per run (the issue's 15 minutes)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--only", nargs="+", choices=FOLD_NAMES, metavar="FOLD", help="these folds only")
    p.add_argument("--models", nargs="+", choices=FOLD_MODELS, metavar="ID", help="these models only")
    p.add_argument("--warm-start", metavar="DIR", help="fine-tuned models: start each fold run from DIR/<fold>/<id>/"
                                                       "best.pt, a run of the recipe they were fine-tuned from on the "
                                                       "same fold (never from the shipped weights, which saw the family)")
    p.set_defaults(run=cmd_train_folds)

    p = commands.add_parser("train-style-classifier", help="the LSTM style classifier of thesis §8.2.4 (or, with "
                            "--label content, the evaluation's content classifier)")
    p.add_argument("--data", required=True)
    p.add_argument("--runs", default="runs")
    p.add_argument("--minutes", type=float, default=10.0)
    p.add_argument("--threads", type=int)
    p.add_argument("--label", choices=("style", "content"), default="style", help="the labels it learns")
    p.set_defaults(run=cmd_train_style_classifier)

    p = commands.add_parser("ikprior", help="IK pose prior: k-means Gaussians + GP tables → public/ik (thesis ch. 5)")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--clusters", type=int, nargs="+", default=[10, 100])
    p.add_argument("--public", default="public")
    p.add_argument("--fixture", default="tests/fixtures/ik_gp_golden.json")
    p.add_argument("--no-public", action="store_true", help="fit only; write no tables")
    p.add_argument("--no-fixture", action="store_true")
    p.add_argument("--fixture-only", action="store_true", help="only the golden fixture, from the tables in --public")
    p.add_argument("--seed", type=int, default=2018)
    p.set_defaults(run=cmd_ikprior)

    p = commands.add_parser("sanity", help="docs/results/generative-sanity.md: reconstruction, samples, restyling")
    p.add_argument("--data", required=True)
    p.add_argument("--runs", default="runs")
    p.add_argument("--out", default="docs/results")
    p.add_argument("--threads", type=int)
    p.set_defaults(run=cmd_sanity)

    p = commands.add_parser("compare-recipes", help="the training recipes trained on the selection fold (fold-d), "
                                                     "measured on it → docs/results/recipes.json")
    p.add_argument("--data", default=".cache/fold-d-walk-turn", help="the selection fold's prepared cache")
    p.add_argument("--runs", default="runs/recipes", help="one run folder per recipe, trained on that cache")
    p.add_argument("--work", default="runs/recipes-eval", help="rows saved as they are computed")
    p.add_argument("--out", default="docs/results/recipes.json")
    p.add_argument("--threads", type=int)
    p.set_defaults(run=cmd_compare_recipes)

    p = commands.add_parser("promote", help="weights-only checkpoint of a trained model → checkpoints/<id>/weights.pt")
    p.add_argument("source", nargs="+", help="run folder (its best.pt is taken) or checkpoint file")
    p.add_argument("--out", default="checkpoints")
    p.add_argument("--data", help="prepared cache the model was trained on (needed for checkpoints without a split "
                                  "hash; checked against the others)")
    p.set_defaults(run=cmd_promote)

    p = commands.add_parser("export", help="ONNX decoders/encoders, atlases, fixtures and manifest entries")
    p.add_argument("--data", required=True)
    p.add_argument("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt (see promote)")
    p.add_argument("--public", default="public")
    p.add_argument("--fixtures", default="tests/fixtures/models")
    p.add_argument("--sanity", default="docs/results/generative-sanity.json", help="sanity report whose metrics go into the manifest")
    p.add_argument("--dasae", help="DASAE to ship instead of the shipped one (models/shipped.py)")
    p.set_defaults(run=cmd_export)

    p = commands.add_parser("familiarity", help="the manifest's familiarity scales (the test split's reconstruction "
                            "error per clip, as the explorer's readout places a clip) and their fixture, recomputed for "
                            "the exported models without re-exporting them (export computes them too)")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt the models were exported from")
    p.add_argument("--public", default="public")
    p.add_argument("--fixtures", default="tests/fixtures/models")
    p.set_defaults(run=cmd_familiarity)

    p = commands.add_parser("chmm", help="contextual HMMs (thesis §4.4): docs/results/chmm.json and its figures")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--runs", help="stage folder (resumed when it exists; default runs/chmm or runs/chmm-quick)")
    p.add_argument("--out", default="docs/results", help="writes chmm.json and chmm-*.png here")
    p.add_argument("--quick", action="store_true", help="a tiny subset, small models: a smoke test of the pipeline")
    p.set_defaults(run=cmd_chmm)

    p = commands.add_parser("chmm-export", help="the app's CHMMs (2-D and 3-D θ) → public/chmm, manifest entry, "
                                                "tests/fixtures/chmm_golden.json")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--public", default="public")
    p.add_argument("--fixture", default="tests/fixtures/chmm_golden.json")
    p.set_defaults(run=cmd_chmm_export)

    p = commands.add_parser("chmm-fixtures", help="tests/fixtures/chmm_golden.json from an exported CHMM "
                                                   "(clips drawn from it, the name of a real test clip)")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--model", default="public/chmm/chmm-d2.json")
    p.add_argument("--fixture", default="tests/fixtures/chmm_golden.json")
    p.set_defaults(run=cmd_chmm_fixtures)

    p = commands.add_parser("chmm-missing", help="where the confusable pair's missing-pair test clips go (split 0, full "
                                                 "training set): docs/results/chmm-missing-pairs.json")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--results", default="docs/results/chmm.json", help="the experiment's results (its confusable pair)")
    p.add_argument("--out", default="docs/results/chmm-missing-pairs.json")
    p.set_defaults(run=cmd_chmm_missing)

    p = commands.add_parser("chmm-score", help="score clips as the Analyse panel does (JSON on stdout): what the "
                                               "browser test compares the page with")
    p.add_argument("clips", nargs="+", help="BVH files of the dataset skeleton, or JSON files of pose vectors "
                                            '({"frames", "pose_dim", "poses"})')
    p.add_argument("--model", default="public/chmm/chmm-d2.json")
    p.add_argument("--skeleton", default="public/skeleton.json")
    p.set_defaults(run=cmd_chmm_score)

    p = commands.add_parser("eval", help="the chapter-8 evaluation on the test split → docs/results/eval.json + figures")
    p.add_argument("--data", default=".cache/bn2", help="prepared cache folder")
    p.add_argument("--checkpoints", default="checkpoints", help="weights-only checkpoints of the shipped models")
    p.add_argument("--runs", default="runs", help="run folders of the baselines (train-baselines), the content "
                   "classifier and the folds (<runs>/folds, train-folds)")
    p.add_argument("--caches", help="where the fold caches are (default: beside --data)")
    p.add_argument("--folds", help="the fold runs (<folds>/<fold>/<id>; default <runs>/folds), e.g. runs/folds-finetune "
                                   "for a fine-tuned recipe's")
    p.add_argument("--models", nargs="+", metavar="ID", help="compute only these models' rows (fold runs as "
                   "<fold>/<id>), e.g. in a second process on the same --work; a run without it gathers them all")
    p.add_argument("--work", help="stage folder (resumed; default runs/eval or runs/eval-quick)")
    p.add_argument("--out", default="docs/results/eval.json")
    p.add_argument("--threads", type=int)
    p.add_argument("--quick", action="store_true", help="a tiny subset: checks the pipeline, not the numbers")
    p.set_defaults(run=cmd_eval)
    return parser


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except (MotionLabError, FileNotFoundError) as error:  # BvhError, DatasetError, CacheError, ConfigError, ...
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
