"""The subcommands that read BVH clips through the retargeter: prepare, retarget, check-rigs,
fixtures. `prepare` is a data command, but its --up and --units offer the retargeter's frames
(source.py), and `fixtures` writes this package's rigs beside export/'s fixtures: data/ and
export/ may not import retarget/, so both register here."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..commandline import (
    BVH_DATA,
    CACHE_REQUIRED,
    FOLD_NAMES,
    OTHER_PERFORMERS,
    SELECTION_FOLD_NAMES,
    add_command,
    arg,
)
from ..jsonio import write_json
from .source import UNITS, UP_AXES

SKELETON = arg("--skeleton", default="public/skeleton.json", help="the dataset skeleton and its mean rotations")


def cmd_prepare(args: argparse.Namespace) -> None:
    from ..data.dataset import FOLDS, SELECTION_FOLDS, SplitConfig, format_report, prepare, report_document

    data, out = Path(args.data), Path(args.out)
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


def cmd_retarget(args: argparse.Namespace) -> None:
    from ..data.pose import read_pose_spec
    from .command import run_retarget

    lines = run_retarget(
        Path(args.source),
        Path(args.out),
        read_pose_spec(Path(args.skeleton)),
        args.mapping and Path(args.mapping),
        args.up,
        args.units,
        args.fps,
        args.back and Path(args.back),
        args.write_mapping and Path(args.write_mapping),
    )
    print("\n".join(lines))


def cmd_check_rigs(args: argparse.Namespace) -> None:
    from ..data.pose import read_pose_spec
    from .corpus import check_corpus

    archive = Path(args.archive)
    if not archive.exists():
        raise FileNotFoundError(
            f"{archive}: no such archive (other-performers.tar.xz, see ../shared/datasets/README.md)"
        )
    doc = check_corpus(archive, read_pose_spec(Path(args.skeleton)), args.sample)
    if args.out:
        write_json(Path(args.out), doc, separators=(",", ":"))  # one line: the repository keeps to its size budget
        print(f"wrote {args.out}")
    print(f"{doc['clips']} clips in {doc['seconds']:.0f} s: {len(doc['failures'])} failed the goals")
    if doc["failures"]:
        sys.exit(1)


def cmd_fixtures(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from ..export.fixtures import write_fk_golden, write_synthetic_bvh
    from .fixtures import write_retarget_fixtures

    cache = load_cache(Path(args.data))
    out = Path(args.out)
    print(f"wrote {write_fk_golden(cache, out / 'fk_golden.json')}")
    print(f"wrote {write_synthetic_bvh(cache.spec.skeleton, out / 'synthetic.bvh')}")
    for path in write_retarget_fixtures(out / "retarget"):
        print(f"wrote {path}")


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "prepare",
        cmd_prepare,
        "BVH clips → pose-vector cache + split file",
        BVH_DATA,
        arg("--out", required=True, help="cache folder to write"),
        arg("--seed", type=int, default=2018),
        arg(
            "--up", choices=tuple(UP_AXES), help="every clip's up axis (default: detected per clip from head over feet)"
        ),
        arg(
            "--units",
            choices=tuple(UNITS),
            help="every clip's length unit (default: detected per clip from the leg length)",
        ),
        arg(
            "--fold",
            choices=FOLD_NAMES + SELECTION_FOLD_NAMES,
            help="a leave-family-out fold (of the evaluation, or fold-d for choosing a recipe): that family's "
            "clips all go to test",
        ),
        arg(
            "--report",
            help="write the report (counts, split, skipped files, split hash) as JSON here; '' for "
            "none (default: docs/results/dataset.json, none for a fold)",
        ),
    )
    add_command(
        subparsers,
        "retarget",
        cmd_retarget,
        "a humanoid BVH of another skeleton (Mixamo, CMU, Poser, "
        "HumanIK, …) onto the dataset skeleton, or with --back a dataset-skeleton BVH onto that skeleton",
        arg("source", help="the BVH whose skeleton is retargeted"),
        arg("--out", required=True, help="BVH to write"),
        SKELETON,
        arg("--mapping", help="a mapping JSON (as the app downloads it) instead of the automatic one"),
        arg("--write-mapping", help="write the mapping used as JSON here"),
        arg("--up", help="the source's up axis (y, z, x, -y, -z, -x; default: detected)"),
        arg("--units", help="the source's length unit (cm, m, mm, in; default: detected)"),
        arg("--fps", type=float, help="resample the result to this rate (default: the source's)"),
        arg("--back", help="a dataset-skeleton BVH to write on the source's skeleton instead"),
    )
    add_command(
        subparsers,
        "check-rigs",
        cmd_check_rigs,
        "retarget every clip of other-performers.tar.xz (or a "
        "seeded sample) and judge each by an independent FK: finite pose vectors, limb directions, contacts",
        arg("--archive", default=OTHER_PERFORMERS, help="other-performers.tar.xz"),
        SKELETON,
        arg("--sample", type=int, help="a seeded sample of this many clips instead of all"),
        arg("--out", help="results JSON to write (npm run check:rigs: docs/results/rigs-python.json)"),
    )
    add_command(
        subparsers,
        "fixtures",
        cmd_fixtures,
        "golden fixtures for the TypeScript tests",
        CACHE_REQUIRED,
        arg("--out", default="tests/fixtures"),
    )
