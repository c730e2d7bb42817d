"""Command line: `python -m training <command> [options]`."""

from __future__ import annotations

import argparse
import sys

from .chmm import cli as chmm_cli
from .errors import MotionLabError
from .eval import cli as eval_cli
from .export import cli as export_cli
from .ik import cli as ik_cli
from .models import cli as models_cli
from .retarget import cli as retarget_cli

# Each package's cli.py registers its subcommands; --help lists them in this order (`prepare` first)
PACKAGES = (retarget_cli, export_cli, models_cli, ik_cli, eval_cli, chmm_cli)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m training", description=__doc__)
    subparsers = parser.add_subparsers(dest="command", required=True)
    for package in PACKAGES:
        package.register(subparsers)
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
