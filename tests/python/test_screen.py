"""training/eval/screen.py: a run folder measured on the validation split with the evaluation's
own functions (quick sizes): its reconstruction, transfer under every judge pair and code probes."""

import shutil

from conftest import REPO
from training.data.dataset import load_cache
from training.eval.screen import transfer_screen
from training.eval.suite import Sizes


def test_a_dasae_run_is_screened_on_validation_windows(real_cache, tmp_path):
    run = tmp_path / "runs" / "dasae-d8-delta"
    run.mkdir(parents=True)
    shutil.copy(REPO / "checkpoints/dasae-d8-delta/weights.pt", run / "best.pt")
    lines: list[str] = []
    report = transfer_screen(
        load_cache(real_cache), REPO / "checkpoints", tmp_path / "runs", ["dasae-d8-delta"], Sizes.quick(), lines.append
    )
    assert report["split"] == "val" and report["windows"] > 0 and set(report["judges"]) >= {"a"}
    row = report["runs"]["dasae-d8-delta"]
    rec = row["reconstruction_cm"]
    assert 0 < rec["low"] <= rec["value"] <= rec["high"]
    for pair in report["judges"]:
        for part in (row["transfer"][pair], row["transfer"]["residual"][pair]):
            assert 0 <= part["style_accuracy"]["value"] <= 1 and 0 <= part["content_accuracy"]["value"] <= 1
    assert set(row["codes"]) == {"content_code", "style_code"}
    assert lines and lines[0].startswith("dasae-d8-delta: ")
