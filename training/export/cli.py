"""The subcommands that write what the app reads: publish-skeleton, model-fixtures, promote,
export, familiarity."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from ..commandline import CACHE, CACHE_REQUIRED, DATA_REQUIRED, PUBLIC, add_command, arg

if TYPE_CHECKING:
    from ..data.dataset import Cache

MODEL_FIXTURES = arg("--fixtures", default="tests/fixtures/models")
SANITY_METRICS = (
    "rad_per_joint",
    "cm_per_joint",
    "root_velocity_cm_per_frame",
    "restyle_accuracy",
    "sample_speed_ratio_min",
    "sample_speed_ratio_max",
)


def cmd_publish_skeleton(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .publish import publish_skeleton

    written = publish_skeleton(load_cache(Path(args.data)), Path(args.public))
    for path in written:
        print(f"wrote {path}")


def cmd_model_fixtures(args: argparse.Namespace) -> None:
    from ..models.checkpoint import load_checkpoint, model_from_checkpoint
    from ..models.shipped import exported_ids
    from .model_fixtures import write_model_fixture, write_random_golden

    out = Path(args.out)
    for model_id in exported_ids(args.dasae):
        saved = load_checkpoint(Path(args.checkpoints) / model_id / "weights.pt")
        path = write_model_fixture(model_from_checkpoint(saved).ae, saved["config"].kind, model_id, out / "models")
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KB)")
    print(f"wrote {write_random_golden(out / 'random_golden.json')}")


def cmd_promote(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .promote import promote

    cache = load_cache(Path(args.data)) if args.data else None
    for source in args.source:
        target = promote(Path(source), Path(args.out), cache, args.log)
        print(f"wrote {target} ({target.stat().st_size / 1e6:.2f} MB)")


def cmd_export(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..models.shipped import PAGE_CLASSIFIER_IDS
    from .onnx import export_classifier
    from .publish import read_manifest, write_manifest

    cache = load_cache(Path(args.data))
    checkpoints, public = Path(args.checkpoints), Path(args.public)
    if not args.classifiers_only:
        _export_models(args, cache, checkpoints, public)
    manifest = read_manifest(public)
    for label, classifier_id in PAGE_CLASSIFIER_IDS.items():
        weights = checkpoints / classifier_id / "weights.pt"
        if not weights.exists():
            print(f"skipping {classifier_id}: no weights at {weights}")
            continue
        manifest[f"{label}_classifier"] = export_classifier(weights, cache, public, label)
        print(f"exported {classifier_id}")
    write_manifest(public, manifest)


def _export_models(args: argparse.Namespace, cache: Cache, checkpoints: Path, public: Path) -> None:
    from ..models.shipped import exported_ids
    from .onnx import export_model, register_models

    sanity_path = Path(args.sanity)
    sanity = json.loads(sanity_path.read_text()) if sanity_path.exists() else {"models": {}}
    entries = []
    for model_id in exported_ids(args.dasae):
        weights = checkpoints / model_id / "weights.pt"
        if not weights.exists():
            print(f"skipping {model_id}: no weights at {weights} (python -m training promote runs/{model_id})")
            continue
        metrics = {k: v for k, v in sanity["models"].get(model_id, {}).items() if k in SANITY_METRICS}
        entries.append(export_model(weights, cache, public, Path(args.fixtures), metrics))
        print(f"exported {model_id}")
    register_models(public, entries)


def cmd_familiarity(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .onnx import refresh_familiarity

    fixtures = Path(args.fixtures)
    print(
        f"wrote {refresh_familiarity(Path(args.checkpoints), load_cache(Path(args.data)), Path(args.public), fixtures, print)}"
    )
    print(f"wrote {fixtures / 'familiarity.json'}")


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "publish-skeleton",
        cmd_publish_skeleton,
        "write public/skeleton.json and the manifest's skeleton entry",
        CACHE_REQUIRED,
        PUBLIC,
    )
    add_command(
        subparsers,
        "model-fixtures",
        cmd_model_fixtures,
        "parity fixtures of the exported models (PyTorch outputs for seeded inputs) and the generator's golden values",
        arg("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt"),
        arg("--out", default="tests/fixtures", help="writes models/<id>.json and random_golden.json here"),
        arg("--dasae", help="DASAE to write instead of the shipped one"),
    )
    add_command(
        subparsers,
        "promote",
        cmd_promote,
        "weights-only checkpoint of a trained model → checkpoints/<id>/weights.pt",
        arg("source", nargs="+", help="run folder (its best.pt is taken) or checkpoint file"),
        arg("--out", default="checkpoints"),
        arg(
            "--data",
            help="prepared cache the model was trained on (needed for checkpoints without a split "
            "hash; checked against the others)",
        ),
        arg(
            "--log",
            help="the name the run's train.log is kept as (default: finetune.log for a warm start, else train.log)",
        ),
    )
    add_command(
        subparsers,
        "export",
        cmd_export,
        "ONNX decoders/encoders, atlases, fixtures and manifest entries",
        DATA_REQUIRED,
        arg("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt (see promote)"),
        PUBLIC,
        MODEL_FIXTURES,
        arg(
            "--sanity",
            default="docs/results/generative-sanity.json",
            help="sanity report whose metrics go into the manifest",
        ),
        arg("--dasae", help="DASAE to ship instead of the shipped one (models/shipped.py)"),
        arg(
            "--classifiers-only",
            action="store_true",
            help="only the page's style and content classifiers, into the manifest as it is",
        ),
    )
    add_command(
        subparsers,
        "familiarity",
        cmd_familiarity,
        "the manifest's familiarity scales (the test split's "
        "reconstruction error per clip, as the explorer's readout places a clip) and their fixture, recomputed "
        "for the exported models without re-exporting them (export computes them too)",
        CACHE,
        arg("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt the models were exported from"),
        PUBLIC,
        MODEL_FIXTURES,
    )
