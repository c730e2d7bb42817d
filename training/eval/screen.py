"""Screening transfer losses on the validation split (issue: style transfer that keeps what the
person did): run folders trained at an equal budget, each measured as the evaluation measures
the test split — reconstruction in cm, the transfer protocol under every judge pair (plain and
residual), the codes' linear probes — but on validation windows, so a choice made here leaves
the test split for reporting.

    python -m training screen-transfer --runs runs/screen --ids dasae-ds-0.0005 dasae-ds-0.005
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from ..data.dataset import Cache
from ..models.drive import reconstruct
from . import space as S
from . import transfer as T
from .suite import Context, EvalError, Sizes, by_clip, candidate, codes_row, load_data, style_row


def transfer_screen(
    cache: Cache, checkpoints: Path, runs: Path, ids: list[str], sizes: Sizes, log: Callable[[str], None]
) -> dict:
    """Each run's validation rows: reconstruction (cm per joint, by clip), style_row's transfer
    measures and codes_row's probes, with the suite's own functions on the validation windows."""
    data = load_data(cache, sizes)
    validation = replace(data, test=data.validation)  # the suite's "test" windows are the validation ones here
    judges, missing = T.load_judges(checkpoints, cache)
    if missing:
        raise EvalError(f"judges missing: {', '.join(map(str, missing))} (python -m training train-judges)")
    out: dict = {"split": "val", "windows": len(validation.test), "judges": sorted(judges), "runs": {}}
    with tempfile.TemporaryDirectory() as work:
        ctx = Context(cache, validation, [], judges, sizes, Path(work), None)
        for run_id in ids:
            m = candidate(run_id, runs / run_id / "best.pt", cache)
            val = validation.test
            error = S.cm_per_joint(cache.spec, val.poses, reconstruct(m.ae, val.poses, val.style))
            reconstruction, transfer = by_clip(error, val), style_row(ctx, m)
            a = transfer["a"] if transfer else None
            log(
                f"{run_id}: {reconstruction['value']:.2f} cm"
                + (
                    f"; style {a['style_accuracy']['value']:.3f}, content {a['content_accuracy']['value']:.3f}"
                    if a
                    else ""
                )
            )
            row = {
                "loss_weights": list(m.config.loss_weights or ()),
                "style_code_dim": m.config.style_code_dim,
                "minutes": m.minutes,
                "epochs": m.epochs,
                "reconstruction_cm": reconstruction,
                "transfer": transfer,
                "codes": codes_row(ctx, m),
            }
            out["runs"][run_id] = row
    return out
