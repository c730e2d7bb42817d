"""The CHMM subcommands: chmm, chmm-export, chmm-fixtures, chmm-missing, chmm-score, chmm-performers."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..commandline import CACHE, OTHER_PERFORMERS, PUBLIC, add_command, arg
from ..jsonio import json_text, write_json

APP_MODEL = arg("--model", default="public/chmm/chmm-d2.json")
FIXTURE = arg("--fixture", default="tests/fixtures/chmm_golden.json")


def cmd_chmm(args: argparse.Namespace) -> None:
    from .run import run_chmm_command

    for path in run_chmm_command(Path(args.data), args.runs and Path(args.runs), Path(args.out), args.quick):
        print(f"wrote {path}")


def cmd_chmm_export(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .export import export_app_models
    from .train import EmConfig

    for path in export_app_models(
        load_cache(Path(args.data)), Path(args.public), Path(args.fixture), EmConfig(), print
    ):
        print(f"wrote {path}")


def cmd_chmm_fixtures(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .export import write_fixtures

    print(f"wrote {write_fixtures(Path(args.model), load_cache(Path(args.data)), Path(args.fixture))}")


def cmd_chmm_missing(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.publish import current_commit
    from .diagnose import diagnose_missing_pairs
    from .experiment import ExperimentConfig

    results = json.loads(Path(args.results).read_text())
    doc = diagnose_missing_pairs(
        load_cache(Path(args.data)), results["confusable_pair"]["contents"], ExperimentConfig(), print
    )
    doc["commit"] = current_commit()
    out = Path(args.out)
    write_json(out, doc, indent=1)
    print(f"wrote {out}")


def cmd_chmm_score(args: argparse.Namespace) -> None:
    from ..data.pose import read_pose_spec
    from .export import score_file

    spec = read_pose_spec(Path(args.skeleton))
    print(json_text([score_file(Path(args.model), spec, Path(f)) for f in args.clips], "the scores"))


def cmd_chmm_performers(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.publish import current_commit
    from .performers import chmm_performers

    doc = chmm_performers(load_cache(Path(args.data)), [Path(m) for m in args.models], Path(args.performers), print)
    doc["commit"] = current_commit()
    out = Path(args.out)
    write_json(out, doc, indent=1)
    print(f"wrote {out}")


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "chmm",
        cmd_chmm,
        "contextual HMMs (thesis §4.4): docs/results/chmm.json and its figures",
        CACHE,
        arg("--runs", help="stage folder (resumed when it exists; default runs/chmm or runs/chmm-quick)"),
        arg("--out", default="docs/results", help="writes chmm.json and chmm-*.png here"),
        arg("--quick", action="store_true", help="a tiny subset, small models: a smoke test of the pipeline"),
    )
    add_command(
        subparsers,
        "chmm-export",
        cmd_chmm_export,
        "the app's CHMMs (2-D and 3-D θ) → public/chmm, manifest entry, tests/fixtures/chmm_golden.json",
        CACHE,
        PUBLIC,
        FIXTURE,
    )
    add_command(
        subparsers,
        "chmm-fixtures",
        cmd_chmm_fixtures,
        "tests/fixtures/chmm_golden.json from an exported CHMM (clips drawn from it, the name of a real test clip)",
        CACHE,
        APP_MODEL,
        FIXTURE,
    )
    add_command(
        subparsers,
        "chmm-missing",
        cmd_chmm_missing,
        "where the confusable pair's missing-pair test clips go "
        "(split 0, full training set): docs/results/chmm-missing-pairs.json",
        CACHE,
        arg("--results", default="docs/results/chmm.json", help="the experiment's results (its confusable pair)"),
        arg("--out", default="docs/results/chmm-missing-pairs.json"),
    )
    add_command(
        subparsers,
        "chmm-score",
        cmd_chmm_score,
        "score clips as the Analyse panel does (JSON on stdout): what the browser test compares the page with",
        arg(
            "clips",
            nargs="+",
            help='BVH files of the dataset skeleton, or JSON files of pose vectors ({"frames", "pose_dim", "poses"})',
        ),
        APP_MODEL,
        arg("--skeleton", default="public/skeleton.json"),
    )
    add_command(
        subparsers,
        "chmm-performers",
        cmd_chmm_performers,
        "the Analyse panel's CHMMs on other people (the other-performers archive's validation and test parts): "
        "docs/results/chmm-performers.json",
        CACHE,
        arg("--models", nargs="+", default=["public/chmm/chmm-d2.json", "public/chmm/chmm-d3.json"]),
        arg("--performers", default=OTHER_PERFORMERS, help="the other-performers archive"),
        arg("--out", default="docs/results/chmm-performers.json"),
    )
