"""`python -m training chmm --quick` on the real prepared data: the whole pipeline (stages,
chmm.json, figures) runs, resumes from its stage files, and reports bad stage folders clearly."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def run_chmm(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "training", "chmm", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )


@pytest.fixture(scope="module")
def quick_run(real_cache, tmp_path_factory):
    folder = tmp_path_factory.mktemp("chmm")
    done = run_chmm("--quick", "--data", str(real_cache), "--runs", str(folder / "runs"), "--out", str(folder / "out"))
    assert done.returncode == 0, done.stderr[-2000:]
    return folder


def test_quick_run_writes_results_and_figures(quick_run):
    doc = json.loads((quick_run / "out/chmm.json").read_text())
    assert doc["quick"] is True
    assert set(doc["settings"]) == {"all", "pair"}
    assert len(doc["confusable_pair"]["contents"]) == 2
    for setting in doc["settings"].values():
        models = {r["model"] for r in setting["results"]}
        assert {"hmm-pairs", "chmm-onehot", "chmm-d2"} <= models
        for row in setting["results"]:
            for split in row["splits"]:
                assert split["test"]["total"] > 0 and split["missing"]["total"] > 0
    assert 0.0 <= doc["rejection"]["models"]["hmm-pairs"]["auc"] <= 1.0
    for name in ("accuracy-pair", "accuracy-all", "loglik", "theta", "style-accuracy", "style-confusion"):
        assert (quick_run / f"out/chmm-{name}.png").stat().st_size > 1000


def test_a_second_run_resumes_from_the_stage_files(quick_run, real_cache):
    from training.chmm.experiment import QUICK, run_experiment
    from training.data.dataset import load_cache

    stages = sorted((quick_run / "runs/stages").glob("*.json"))
    stamps = {p: p.stat().st_mtime_ns for p in stages}
    logged = []
    again, _ = run_experiment(load_cache(real_cache), quick_run / "runs", QUICK, logged.append)
    assert {p: p.stat().st_mtime_ns for p in stages} == stamps  # nothing retrained, nothing rewritten
    assert [m for m in logged if not m.startswith("confusable pair")] == []  # no stage ran
    first = json.loads((quick_run / "out/chmm.json").read_text())
    assert json.loads(json.dumps(again["settings"])) == first["settings"]


def test_stages_of_another_configuration_are_refused(tmp_path, real_cache):
    (tmp_path / "config.json").write_text(json.dumps({"theta_dims": [7]}))
    done = run_chmm("--quick", "--data", str(real_cache), "--runs", str(tmp_path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert "another configuration" in done.stderr and "Traceback" not in done.stderr
