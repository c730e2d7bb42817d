"""Choosing the training recipe on the selection fold (data.dataset.SELECTION_FOLDS: the
walk-turn family held out, none of the evaluation's test folds), written by
`python -m training compare-recipes`.

Every finished run under the recipes' run folder was trained on that fold's cache with the
same budget (CPU minutes on one thread, loop.py); each is measured on the fold's clips:
  held_out      the held-out family (every clip: contents it never saw), beside the floor
  seen_test     the test clips of the contents it saw, beside the floor
  perturbation  the generalisation benchmark (perturb.py) on those seen-content test clips
  prior_fit     Gaussian KL and the MMD test of seen-content test codes against N(0, I)
Rows are saved per run as they are computed (a killed comparison resumes).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from ..data.dataset import SELECTION_FOLDS, Cache
from ..data.windows import WindowSet
from ..models.checkpoint import load_checkpoint
from ..models.config import RECIPE_FIELDS
from ..models.loop import run_finished
from ..models.prior_fit import code_gaussian_kl, mmd_test
from .suite import (
    TEST_STRIDE,
    Sizes,
    candidate,
    encode,
    full_windows,
    perturbation_errors,
    perturbation_sets,
    reconstruction_vs_floor,
    saved_result,
)

PRIOR_CODES = 2000
PERMUTATIONS = 1000


def held_out_contents(cache: Cache) -> tuple[str, ...]:
    held = tuple(json.loads(cache.split_file.read_text()).get("held_out_contents", ()))
    if held not in SELECTION_FOLDS.values():
        raise ValueError(
            f"{cache.path}: not a selection fold's cache (it holds out {list(held) or 'nothing'}; "
            f"prepare --fold {next(iter(SELECTION_FOLDS))})"
        )
    return held


def prior_fit(m, cache: Cache, clips, seed: int = 1) -> dict:
    windows = full_windows(WindowSet.from_clips(cache, clips), TEST_STRIDE)
    pick = np.random.default_rng(seed).choice(len(windows), min(PRIOR_CODES, len(windows)), replace=False)
    codes = encode(m.module, windows.poses[pick], windows.style[pick])[0]
    prior = np.random.default_rng(seed + 1).normal(size=codes.shape)
    return {
        "codes": len(codes),
        "gaussian_kl_nats": code_gaussian_kl(codes),
        "mmd": mmd_test(codes, prior, permutations=PERMUTATIONS).to_dict(),
    }


def recipe_row(m, cache: Cache, held: tuple[str, ...], perturbed: Callable[[], dict]) -> dict:
    seen_test = [c for c in cache.split("test") if c.content not in held]
    return {
        "held_out": reconstruction_vs_floor(m, cache, [c for c in cache.clips if c.content in held], Sizes()),
        "seen_test": reconstruction_vs_floor(m, cache, seen_test, Sizes()),
        "perturbation": perturbation_errors(m, cache, perturbed()),
        "prior_fit": prior_fit(m, cache, seen_test) if m.config.kind != "sae" else None,
    }


def compare_recipes(cache: Cache, runs: Path, work: Path, log: Callable[[str], None] = print) -> dict:
    held = held_out_contents(cache)
    memo: dict = {}

    def perturbed() -> dict:  # the seen contents' test clips under each perturbation, once for every run
        if not memo:
            memo.update(perturbation_sets(cache, [c for c in cache.split("test") if c.content not in held], None))
        return memo

    rows = {}
    for run in sorted(p for p in runs.iterdir() if p.is_dir()):
        if not run_finished(run):
            log(f"{run}: not finished, left out")
            continue
        m = candidate(run.name, run / "best.pt", cache)
        key = {"split_hash": cache.split_hash, "model": m.digest}
        row, _ = saved_result(work / f"{run.name}.json", key, partial(recipe_row, m, cache, held, perturbed), log)
        last = load_checkpoint(run / "last.pt")  # the run's length; best.pt is the epoch it kept
        rows[run.name] = {
            "recipe": {k: getattr(m.config, k) for k in RECIPE_FIELDS},
            "kind": m.config.kind,
            "budget_minutes": m.config.time_budget_minutes,
            "steps": last["step"],
            "epochs": last["epoch"],
            "minutes": round(last["elapsed"] / 60, 1),
            "best_epoch": m.epochs,
        } | row
    return {
        "format": "motion-lab-recipes",
        "version": 1,
        "fold": next(k for k, v in SELECTION_FOLDS.items() if v == held),
        "held_out_contents": list(held),
        "split_hash": cache.split_hash,
        "runs": rows,
    }
