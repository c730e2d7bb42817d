"""Command line: `python -m training <command> [options]`."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

DEFAULT_DATA = "../shared/datasets/bandai-namco-motion-2.tar.xz"


def cmd_prepare(args: argparse.Namespace) -> None:
    from .dataset import SplitConfig, format_report, prepare
    start = time.time()
    report = prepare(Path(args.data), Path(args.out), SplitConfig(seed=args.seed))
    import json
    meta = json.loads((Path(args.out) / "meta.json").read_text())
    print(format_report(report, meta["contents"], meta["styles"]))
    print(f"wrote {args.out} in {time.time() - start:.1f} s")


def cmd_publish_skeleton(args: argparse.Namespace) -> None:
    from .dataset import load_cache
    from .publish import publish_skeleton
    written = publish_skeleton(load_cache(Path(args.data)), Path(args.public))
    for path in written:
        print(f"wrote {path}")


def cmd_fixtures(args: argparse.Namespace) -> None:
    from .dataset import load_cache
    from .fixtures import write_fk_golden, write_synthetic_bvh
    cache = load_cache(Path(args.data))
    out = Path(args.out)
    print(f"wrote {write_fk_golden(cache, out / 'fk_golden.json')}")
    print(f"wrote {write_synthetic_bvh(cache.spec.skeleton, out / 'synthetic.bvh')}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m training", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    p = commands.add_parser("prepare", help="BVH clips → pose-vector cache + split file")
    p.add_argument("--data", default=DEFAULT_DATA, help="folder of BVH clips or a .tar/.tar.xz of one")
    p.add_argument("--out", required=True, help="cache folder to write")
    p.add_argument("--seed", type=int, default=2018)
    p.set_defaults(run=cmd_prepare)

    p = commands.add_parser("publish-skeleton", help="write public/skeleton.json and the manifest's skeleton entry")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--public", default="public")
    p.set_defaults(run=cmd_publish_skeleton)

    p = commands.add_parser("fixtures", help="golden fixtures for the TypeScript tests")
    p.add_argument("--data", required=True, help="prepared cache folder")
    p.add_argument("--out", default="tests/fixtures")
    p.set_defaults(run=cmd_fixtures)

    args = parser.parse_args(argv)
    try:
        args.run(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
