"""A training run killed mid-epoch resumes from its last checkpoint as if it had never stopped."""

import json
import os
import signal
import subprocess
import sys

import pytest
import torch

from conftest import REPO, write_synthetic_cache
from training.models.checkpoint import load_checkpoint
from training.models.config import TrainConfig

# One thread and a model small enough for ~2 s epochs.
CONFIG = TrainConfig(
    kind="dasae",
    latent_dim=8,
    encoder_sizes=(16, 16, 8),
    decoder_sizes=(16, 16),
    discriminator_sizes=(16, 8),
    window=31,
    stride=4,
    batch_size=32,
    epochs=2,
    threads=1,
    seed=3,
)


@pytest.fixture(scope="module")
def synthetic_cache(tmp_path_factory, dataset_skeleton):
    return write_synthetic_cache(tmp_path_factory.mktemp("resume") / "data", 30, 160, dataset_skeleton)


def train_command(config, cache, runs):
    return [
        sys.executable,
        "-m",
        "training",
        "train",
        "--config",
        str(config),
        "--data",
        str(cache),
        "--runs",
        str(runs),
    ]


def test_a_run_killed_mid_epoch_resumes_with_the_same_losses_and_weights(synthetic_cache, tmp_path):
    config = tmp_path / "config.json"
    config.write_text(json.dumps(CONFIG.to_dict()))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    quiet = {"cwd": REPO, "env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}

    # Subprocess timeouts only guard against a hang: a stalled run fails instead of blocking CI.
    subprocess.run(train_command(config, synthetic_cache, tmp_path / "straight"), check=True, timeout=900, **quiet)
    straight = load_checkpoint(tmp_path / "straight" / CONFIG.name / "last.pt")
    per_epoch = straight["step"] // CONFIG.epochs
    assert per_epoch >= 2, "the kill needs an epoch of several steps"

    # The trainer kills itself halfway through epoch 2 (MOTION_LAB_KILL_AT_STEP): the same step on any machine.
    runs = tmp_path / "killed"
    log = runs / CONFIG.name / "train.log"
    killed = subprocess.run(
        train_command(config, synthetic_cache, runs),
        timeout=900,
        **quiet | {"env": env | {"MOTION_LAB_KILL_AT_STEP": str(per_epoch + per_epoch // 2)}},
    )
    assert killed.returncode == -signal.SIGKILL
    assert load_checkpoint(runs / CONFIG.name / "last.pt")["epoch"] == 1
    assert "epoch   1" in log.read_text() and "epoch   2" not in log.read_text()

    subprocess.run(train_command(config, synthetic_cache, runs), check=True, timeout=900, **quiet)
    assert "resumed dasae-d3-delta at epoch 1" in log.read_text()

    resumed = load_checkpoint(runs / CONFIG.name / "last.pt")
    assert straight["epoch"] == resumed["epoch"] == 2 and straight["step"] == resumed["step"]
    for a, b in zip(straight["history"], resumed["history"]):
        for part in ("train", "val"):
            assert a[part].keys() == b[part].keys()
            for key in a[part]:
                assert abs(a[part][key] - b[part][key]) <= 1e-5, (a["epoch"], part, key, a[part][key], b[part][key])
    for name, value in straight["model"].items():
        assert torch.allclose(value, resumed["model"][name], atol=1e-5, rtol=0), name
