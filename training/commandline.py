"""What each package's cli.py declares its subcommands with (`register(subparsers)`, which
`__main__` calls), and the arguments and names several packages' commands share, spelled once
so that their defaults and help texts agree."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

Argument = tuple[tuple[str, ...], dict[str, Any]]

DEFAULT_DATA = "../shared/datasets/bandai-namco-motion-2.tar.xz"
OTHER_PERFORMERS = "../shared/datasets/other-performers.tar.xz"  # people outside the training data
# Literals rather than imports, so that `--help` does not load data/dataset.py (tests/python/test_dataset.py
# checks them against it)
FOLD_NAMES = ("fold-a-wave", "fold-b-raise-up", "fold-c-run")  # data.dataset.FOLDS' keys
SELECTION_FOLD_NAMES = ("fold-d-walk-turn",)  # data.dataset.SELECTION_FOLDS' keys


def arg(*flags: str, **options: Any) -> Argument:
    """One argument of add_command: what argparse's add_argument takes."""
    return flags, options


def add_command(
    subparsers: argparse._SubParsersAction,
    name: str,
    run: Callable[[argparse.Namespace], None],
    help: str,
    *arguments: Argument,
) -> None:
    """The subcommand `name` with `arguments` in their help order; `__main__` calls `run` with the parsed ones."""
    parser = subparsers.add_parser(name, help=help)
    for flags, options in arguments:
        parser.add_argument(*flags, **options)
    parser.set_defaults(run=run)


BVH_DATA = arg("--data", default=DEFAULT_DATA, help="folder of BVH clips or a .tar/.tar.xz of one")
CACHE = arg("--data", default=".cache/bn2", help="prepared cache folder")
CACHE_REQUIRED = arg("--data", required=True, help="prepared cache folder")
DATA_REQUIRED = arg("--data", required=True)  # a prepared cache folder as well, without a help line
PUBLIC = arg("--public", default="public")
RUNS = arg("--runs", default="runs")
THREADS = arg("--threads", type=int)
