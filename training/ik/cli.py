"""The `ikprior` subcommand (the pose prior's tables for the app and its golden fixture) and
`latent-ik-fixture` (latent-space IK's)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..commandline import CACHE_REQUIRED, PUBLIC, add_command, arg


def cmd_ikprior(args: argparse.Namespace) -> None:
    from ..data.dataset import load_cache
    from .prior import IKPriorConfig, build, prior_id, read_prior, write_golden

    if args.fixture_only:  # from the exported tables, as the web app reads them
        priors = [read_prior(Path(args.public) / "ik" / f"{prior_id(m)}.json") for m in args.clusters]
        print(f"wrote {write_golden(priors, load_cache(Path(args.data)).spec, Path(args.fixture))}")
        return
    config = IKPriorConfig(clusters=tuple(args.clusters), seed=args.seed)
    public = None if args.no_public else Path(args.public)
    fixture = None if args.no_fixture else Path(args.fixture)
    for path in build(load_cache(Path(args.data)), public, fixture, config):
        print(f"wrote {path}")


def cmd_latent_ik_fixture(args: argparse.Namespace) -> None:
    from .latent_fixture import write_golden

    print(f"wrote {write_golden(Path(args.public), Path(args.checkpoints), Path(args.fixture))}")


def register(subparsers: argparse._SubParsersAction) -> None:
    add_command(
        subparsers,
        "latent-ik-fixture",
        cmd_latent_ik_fixture,
        "latent-space IK's golden fixture: PyTorch's solves (autograd Jacobian) on shipped models, for the page's solver",
        PUBLIC,
        arg("--checkpoints", default="checkpoints", help="folder of <id>/weights.pt"),
        arg("--fixture", default="tests/fixtures/latent_ik_golden.json"),
    )
    add_command(
        subparsers,
        "ikprior",
        cmd_ikprior,
        "IK pose prior: k-means Gaussians + GP tables → public/ik (thesis ch. 5)",
        CACHE_REQUIRED,
        arg("--clusters", type=int, nargs="+", default=[10, 100]),
        PUBLIC,
        arg("--fixture", default="tests/fixtures/ik_gp_golden.json"),
        arg("--no-public", action="store_true", help="fit only; write no tables"),
        arg("--no-fixture", action="store_true"),
        arg("--fixture-only", action="store_true", help="only the golden fixture, from the tables in --public"),
        arg("--seed", type=int, default=2018),
    )
