"""The `chmm` command: run (or resume) the experiment, write chmm.json and the figures."""

from __future__ import annotations

import time
from pathlib import Path

from ..data.dataset import load_cache
from ..export.publish import current_commit
from ..jsonio import write_json
from .experiment import QUICK, ExperimentConfig, run_experiment
from .plots import write_figures


def run_chmm_command(data: Path, runs: Path | None, out: Path, quick: bool) -> list[Path]:
    config = QUICK if quick else ExperimentConfig()
    runs = runs or Path("runs") / ("chmm-quick" if quick else "chmm")
    runs.mkdir(parents=True, exist_ok=True)
    log_path = runs / "chmm.log"

    def log(message: str) -> None:
        with log_path.open("a") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {message}\n")

    doc, figures = run_experiment(load_cache(data), runs, config, log)
    doc["commit"] = current_commit()
    out.mkdir(parents=True, exist_ok=True)
    result = out / "chmm.json"
    write_json(result, doc, indent=1)
    return [result, *write_figures(doc, figures, out)]
