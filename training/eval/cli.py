"""The evaluation subcommands: sanity, compare-recipes, eval, diagnose-performers, diagnose-judges,
prepare-performers, screen-people, screen-transfer, transfer-clip."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..commandline import CACHE, DATA_REQUIRED, OTHER_PERFORMERS, RUNS, THREADS, add_command, arg
from ..jsonio import write_json


def _use_threads(args: argparse.Namespace) -> None:
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)


def _write_report(out: Path, report: dict) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    write_json(out, report, indent=1)
    print(f"wrote {out}")


def cmd_sanity(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.publish import current_commit
    from .sanity import sanity_report

    _use_threads(args)
    results = sanity_report(load_cache(Path(args.data)), Path(args.runs), Path(args.out), current_commit())
    print((Path(args.out) / "generative-sanity.md").read_text())
    print(f"best DASAE: {results['best_dasae']}")


def cmd_compare_recipes(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .recipes import compare_recipes

    _use_threads(args)
    _write_report(Path(args.out), compare_recipes(load_cache(Path(args.data)), Path(args.runs), Path(args.work)))


def cmd_eval(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.publish import current_commit
    from .plots import draw_eval_plots
    from .suite import Sizes, run_suite

    _use_threads(args)
    sizes = Sizes.quick() if args.quick else Sizes()
    work = Path(args.work or ("runs/eval-quick" if args.quick else "runs/eval"))
    out = Path(args.out)
    previous = json.loads(out.read_text()) if out.exists() and not args.quick else None
    performers = Path(args.performers)
    if not performers.exists():
        print(f"{performers}: no such archive; the other-performers stage is left empty")
    report = run_suite(
        load_cache(Path(args.data)),
        Path(args.checkpoints),
        Path(args.runs),
        work,
        sizes,
        current_commit(),
        caches=Path(args.caches) if args.caches else None,
        previous=previous,
        only=set(args.models) if args.models else None,
        fold_runs=Path(args.folds) if args.folds else None,
        thesis_tables=args.thesis_tables,
        performers=performers if performers.exists() else None,
    )
    _write_report(out, report)
    for path in draw_eval_plots(report, out.parent, out.stem):
        print(f"wrote {path}")


def cmd_diagnose_performers(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..data.windows import WindowSet
    from ..export.publish import current_commit
    from . import performers as OP
    from .diagnosis import DiagnosisSizes, diagnose
    from .suite import TEST_STRIDE, WINDOW, candidate, full_windows

    _use_threads(args)
    cache = load_cache(Path(args.data))
    models = {m: candidate(m, Path(args.checkpoints) / m / "weights.pt", cache).ae for m in args.models}
    test = full_windows(WindowSet.from_clips(cache, cache.split("test")), TEST_STRIDE).poses
    clips, _ = OP.performer_clips(Path(args.performers), cache.spec, "validation", float(cache.meta["fps"]), WINDOW)
    performer_windows, _ = OP.clip_windows(clips, WINDOW, TEST_STRIDE)
    sizes = DiagnosisSizes.quick() if args.quick else DiagnosisSizes()
    report = diagnose(cache, models, test, performer_windows, sizes, print)
    _write_report(Path(args.out), {"commit": current_commit(), "quick": args.quick, "models": list(models), **report})


def cmd_diagnose_judges(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.publish import current_commit
    from . import performers as OP
    from .diagnosis import judges_on_walks
    from .suite import TEST_STRIDE, WINDOW
    from .transfer import load_judges

    _use_threads(args)
    cache = load_cache(Path(args.data))
    judges, missing = load_judges(Path(args.checkpoints), cache)
    if missing:
        print(f"judges not promoted, left out: {', '.join(map(str, missing))}")
    parts = {}
    for part in ("validation", "test"):
        clips, _ = OP.performer_clips(Path(args.performers), cache.spec, part, float(cache.meta["fps"]), WINDOW)
        parts[part] = judges_on_walks(judges, cache.meta["contents"], clips, WINDOW, TEST_STRIDE)
        print(part, json.dumps(parts[part]["calibrations"]))
    _write_report(Path(args.out), {"commit": current_commit(), "window": WINDOW, "stride": TEST_STRIDE, "parts": parts})


def cmd_prepare_performers(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .performers import write_train_allowed

    written = write_train_allowed(Path(args.performers), load_cache(Path(args.data)), Path(args.data))
    print(json.dumps(written, indent=1))


def cmd_screen_people(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .screen import people_screen

    _use_threads(args)
    models = {i: Path(args.runs) / i / "best.pt" for i in args.ids}
    models |= {f"{i} (shipped)": Path(args.checkpoints) / i / "weights.pt" for i in args.shipped}
    limit = 6 if args.quick else None
    report = {"quick": args.quick} | people_screen(
        load_cache(Path(args.data)), Path(args.performers), models, print, limit
    )
    _write_report(Path(args.out), _merged(Path(args.out), report, "models", ("clips", "windows", "calibrations")))


def _merged(out: Path, report: dict, rows: str, same: tuple[str, ...]) -> dict:
    """A screen's report with each of its `rows` stamped with the commit, beside the rows of
    the report at `out` screened before on the same windows (the `same` keys, and quick, equal):
    a screen can be run a few runs at a time."""
    from ..export.publish import current_commit

    commit = current_commit()
    for row in report[rows].values():
        row["commit"] = commit
    before = json.loads(out.read_text()) if out.exists() else None
    keys = ("quick",) + same
    if before is not None and all(before.get(k) == report.get(k) for k in keys):
        report[rows] = {k: v for k, v in before[rows].items() if k not in report[rows]} | report[rows]
    return {"commit": commit, **report}


def cmd_screen_transfer(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .screen import transfer_screen
    from .suite import Sizes

    _use_threads(args)
    sizes = Sizes.quick() if args.quick else Sizes()
    report = transfer_screen(
        load_cache(Path(args.data)), Path(args.checkpoints), Path(args.runs), args.ids, sizes, print
    )
    _write_report(
        Path(args.out), _merged(Path(args.out), {"quick": args.quick, **report}, "runs", ("split", "windows"))
    )


def cmd_transfer_clip(args: argparse.Namespace) -> None:
    """The page's residual transfer of the clip in --clip (JSON: {"poses": [[D numbers] × F],
    "target_style_code": [K], "strength": s, "frames": T}), in PyTorch, as JSON on stdout."""
    import numpy as np

    from ..export.promote import WEIGHTS_FILE
    from ..export.publish import read_manifest
    from ..models.checkpoint import load_checkpoint, model_from_checkpoint
    from ..models.shipped import PAGE_CLASSIFIER_IDS
    from ..models.styleclf import classifier_from_weights
    from .page_transfer import read_classifier, residual_transfer

    checkpoints = Path(args.checkpoints)
    request = json.loads(Path(args.clip).read_text())
    saved = load_checkpoint(checkpoints / args.model / WEIGHTS_FILE)
    ae = model_from_checkpoint(saved).ae
    transfer = residual_transfer(
        ae,
        saved["config"].window,
        np.asarray(request["poses"], dtype=np.float64),
        np.asarray(request["target_style_code"], dtype=np.float32),
        float(request["strength"]),
        int(request["frames"]),
    )
    manifest = read_manifest(Path(args.public))
    readings = {}
    for label, classifier_id in PAGE_CLASSIFIER_IDS.items():
        classifier, labels = classifier_from_weights(checkpoints / classifier_id / WEIGHTS_FILE, label)
        window = manifest[f"{label}_classifier"]["window"]
        readings[label] = read_classifier(classifier, window, transfer.poses, labels)
    print(json.dumps({"model": args.model, **transfer.to_dict(), "probabilities": readings}))


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "sanity",
        cmd_sanity,
        "docs/results/generative-sanity.md: reconstruction, samples, restyling",
        DATA_REQUIRED,
        RUNS,
        arg("--out", default="docs/results"),
        THREADS,
    )
    add_command(
        subparsers,
        "compare-recipes",
        cmd_compare_recipes,
        "the training recipes trained on the selection fold (fold-d), measured on it → docs/results/recipes.json",
        arg("--data", default=".cache/fold-d-walk-turn", help="the selection fold's prepared cache"),
        arg("--runs", default="runs/recipes", help="one run folder per recipe, trained on that cache"),
        arg("--work", default="runs/recipes-eval", help="rows saved as they are computed"),
        arg("--out", default="docs/results/recipes.json"),
        THREADS,
    )
    add_command(
        subparsers,
        "eval",
        cmd_eval,
        "the chapter-8 evaluation on the test split → docs/results/eval.json + figures",
        CACHE,
        arg("--checkpoints", default="checkpoints", help="weights-only checkpoints of the shipped models"),
        arg(
            "--runs",
            default="runs",
            help="run folders of the baselines (train-baselines), the content "
            "classifier and the folds (<runs>/folds, train-folds)",
        ),
        arg("--caches", help="where the fold caches are (default: beside --data)"),
        arg(
            "--folds",
            help="the fold runs (<folds>/<fold>/<id>; default <runs>/folds), e.g. "
            "runs/folds-finetune for a fine-tuned recipe's",
        ),
        arg(
            "--models",
            nargs="+",
            metavar="ID",
            help="compute only these models' rows (fold runs as "
            "<fold>/<id>), e.g. in a second process on the same "
            "--work; a run without it gathers them all",
        ),
        arg("--work", help="stage folder (resumed; default runs/eval or runs/eval-quick)"),
        arg("--out", default="docs/results/eval.json"),
        THREADS,
        arg("--quick", action="store_true", help="a tiny subset: checks the pipeline, not the numbers"),
        arg("--thesis-tables", action="store_true", help="Parzen's table 8.1 too (the costliest stage)"),
        arg(
            "--performers", default=OTHER_PERFORMERS, help="other-performers.tar.xz (people outside the training data)"
        ),
    )
    add_command(
        subparsers,
        "diagnose-performers",
        cmd_diagnose_performers,
        "why other people reconstruct badly: codes optimised with the decoder frozen, and the training poses' "
        "linear span, on other performers' validation part beside the test split → docs/results/performer-diagnosis.json",
        CACHE,
        arg("--checkpoints", default="checkpoints"),
        arg("--models", nargs="+", default=["sae", "asae-delta"]),
        arg("--performers", default=OTHER_PERFORMERS, help="the other-performers archive"),
        arg("--out", default="docs/results/performer-diagnosis.json"),
        arg("--quick", action="store_true", help="a few windows and steps: a smoke test"),
        THREADS,
    )
    add_command(
        subparsers,
        "diagnose-judges",
        cmd_diagnose_judges,
        "what the content judges call other people's walks (the other-performers validation and test parts), "
        "as they are and with each clip's mean rotations removed → docs/results/judge-diagnosis.json",
        CACHE,
        arg("--checkpoints", default="checkpoints", help="where the judges' weights are"),
        arg("--performers", default=OTHER_PERFORMERS, help="the other-performers archive"),
        arg("--out", default="docs/results/judge-diagnosis.json"),
        THREADS,
    )
    add_command(
        subparsers,
        "prepare-performers",
        cmd_prepare_performers,
        "the other-performers archive's train-allowed part, retargeted, beside the cache "
        "(<data>/train-allowed.npz) for training's unlabelled_fraction",
        CACHE,
        arg("--performers", default=OTHER_PERFORMERS, help="the other-performers archive"),
    )
    add_command(
        subparsers,
        "screen-people",
        cmd_screen_people,
        "remedies for other people screened on the other-performers validation part (runs trained at an "
        "equal budget, per-clip calibration) → docs/results/people-screen.json",
        CACHE,
        arg("--checkpoints", default="checkpoints", help="where the shipped models' weights are"),
        arg("--runs", default="runs/people", help="the screened run folders"),
        arg("--ids", nargs="*", default=[], help="run ids under --runs"),
        arg("--shipped", nargs="*", default=[], help="shipped model ids under --checkpoints, as they are"),
        arg("--performers", default=OTHER_PERFORMERS, help="the other-performers archive"),
        arg("--out", default="docs/results/people-screen.json"),
        arg("--quick", action="store_true", help="a few clips: a smoke test"),
        THREADS,
    )
    add_command(
        subparsers,
        "screen-transfer",
        cmd_screen_transfer,
        "transfer losses screened on the validation split (runs trained at an equal budget) → docs/results/transfer-screen.json",
        CACHE,
        arg("--checkpoints", default="checkpoints", help="where the judges' weights are"),
        arg("--runs", default="runs/screen", help="the screened run folders"),
        arg("--ids", nargs="+", required=True, help="run ids under --runs"),
        arg("--out", default="docs/results/transfer-screen.json"),
        arg("--quick", action="store_true", help="the evaluation's quick sizes: a smoke test"),
        THREADS,
    )
    add_command(
        subparsers,
        "transfer-clip",
        cmd_transfer_clip,
        "the explorer's residual transfer of a clip (the page's pose vectors, JSON) in PyTorch, with both "
        "classifiers' readings, as JSON on stdout: the reference of the other-people e2e test",
        arg("clip", help='JSON {"poses": [[D] × F], "target_style_code": [K], "strength": s, "frames": T}'),
        arg("--model", required=True, help="a shipped DASAE's id (checkpoints/<id>/weights.pt)"),
        arg("--checkpoints", default="checkpoints"),
        arg("--public", default="public", help="the classifiers' windows are its manifest's"),
    )
