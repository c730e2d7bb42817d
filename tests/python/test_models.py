"""Generative models: a short real-data training smoke test, ONNX parity, DDP, bad inputs."""
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch

from conftest import REPO, dataset_path
from training.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from training.config import ConfigError, TrainConfig
from training.dataset import iter_sources, load_cache, prepare
from training.export import decoder_example, export_model, io_names
from training.fixtures import synthetic_motion
from training.bvh import write_bvh
from training.pose import local_to_bvh
from training.train import build_model, make_optimizers, train, train_step, train_step_two_passes
from training.windows import WindowSet

TINY = dict(latent_dim=8, encoder_sizes=(16, 16, 8), decoder_sizes=(16, 16), discriminator_sizes=(16, 8),
            window=31, stride=10, batch_size=32, epochs=1, threads=1)


@pytest.fixture(scope="module")
def tiny_cache(tmp_path_factory, dataset_skeleton):
    """40 real clips of one content when the dataset is present (the archive's first), else synthetic
    clips; one content keeps (content, style) strata big enough for a validation slice."""
    folder = tmp_path_factory.mktemp("tiny") / "data"
    folder.mkdir()
    data = dataset_path()
    if data is not None:
        kept = []
        for source in iter_sources(data):
            content = source.name.removeprefix("dataset-2_").rsplit("_", 2)[0]
            if kept and content != kept[0]:
                continue
            kept.append(content)
            (folder / source.name).write_text(source.text)
            if len(kept) == 40:
                break
    else:
        for k in range(40):
            style = ["normal", "elderly", "active"][k % 3]
            rot, trans = synthetic_motion(dataset_skeleton, frames=60, seed=k)
            (folder / f"dataset-2_walk_{style}_{k:03d}.bvh").write_text(write_bvh(local_to_bvh(dataset_skeleton, rot, trans, 1 / 30)))
    out = folder.parent / "cache"
    prepare(folder, out, quiet=True)
    return out


@pytest.mark.parametrize("kind", ["sae", "asae", "casae", "asfsae", "dasae"])
def test_loss_decreases_on_a_tiny_real_subset(tiny_cache, kind):
    torch.manual_seed(0)
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind=kind, **TINY)
    model = build_model(config, cache.meta)
    optimizers = make_optimizers(model, config)
    windows = WindowSet.from_cache(cache, "train")
    ids, offsets = windows.starts(config.window, config.stride)
    pose, mask, style, _ = windows.gather(ids[:32], offsets[:32], config.window)
    first = train_step(model, model, optimizers, config, pose, mask, style)["rec"]
    for _ in range(40):
        last = train_step(model, model, optimizers, config, pose, mask, style)["rec"]
    assert last < 0.8 * first, (first, last)


@pytest.mark.parametrize("kind", ["asae", "asfsae", "dasae"])
def test_shared_encoder_pass_trains_like_two_passes(tiny_cache, kind):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind=kind, **TINY)
    windows = WindowSet.from_cache(cache, "train")
    ids, offsets = windows.starts(config.window, config.stride)
    pose, mask, style, _ = windows.gather(ids[:32], offsets[:32], config.window)
    trained = []
    for step in (train_step, train_step_two_passes):
        torch.manual_seed(0)
        model = build_model(config, cache.meta)
        optimizers = make_optimizers(model, config)
        for k in range(3):
            torch.manual_seed(100 + k)  # the same N(0, I) draws for D_a in both
            step(model, model, optimizers, config, pose, mask, style)
        trained.append(dict(model.named_parameters()))
    shared, two = trained
    for name in shared:
        assert torch.allclose(shared[name], two[name], atol=1e-6), name


def test_training_resumes_from_its_checkpoint(tiny_cache, tmp_path):
    config = TrainConfig(kind="asae", **TINY)
    run = train(config, tiny_cache, tmp_path, quiet=True)
    first = load_checkpoint(run / "last.pt")
    assert first["epoch"] == 1 and (run / "best.pt").exists() and "epoch   1" in (run / "train.log").read_text()
    train(replace(config, epochs=2), tiny_cache, tmp_path, quiet=True)
    second = load_checkpoint(run / "last.pt")
    assert second["epoch"] == 2 and second["step"] == 2 * first["step"]
    assert "resumed asae-delta at epoch 1" in (run / "train.log").read_text()


def test_standardized_content_code_has_the_priors_first_two_moments(tiny_cache):
    cache = load_cache(tiny_cache)
    windows = WindowSet.from_cache(cache, "train")
    ids, offsets = windows.starts(31, 10)
    pose, _, style, _ = windows.gather(ids[:64], offsets[:64], 31)
    one_hot = torch.nn.functional.one_hot(style, len(cache.meta["styles"])).float()
    for kind in ("asae", "dasae"):
        ae = build_model(TrainConfig(kind=kind, **TINY), cache.meta).ae
        with torch.no_grad():  # an untrained encoder's codes barely vary, and BatchNorm's eps would show
            ae.encoder.heads[0].weight.mul_(100.0)
        content = ae.encode(pose, one_hot)[0]  # train mode: batch statistics
        assert torch.allclose(content.mean(0), torch.zeros(8), atol=1e-4)
        assert torch.allclose(content.var(0, unbiased=False), torch.ones(8), atol=1e-3)
    assert build_model(TrainConfig(kind="sae", **TINY), cache.meta).ae.encoder.content_norm is None
    plain = build_model(TrainConfig(kind="asae", standardize_code=False, **TINY), cache.meta).ae
    assert plain.encoder.content_norm is None


def test_keras_initialisation_opens_the_forget_gates(tiny_cache):
    cache = load_cache(tiny_cache)
    ae = build_model(TrainConfig(kind="dasae", **TINY), cache.meta).ae
    for lstm in list(ae.encoder.layers) + list(ae.decoder.layers):
        h = lstm.hidden_size
        assert torch.equal(lstm.bias_ih_l0[h:2 * h], torch.ones(h)) and not lstm.bias_hh_l0.any()
        recurrent = lstm.weight_hh_l0[:h]  # [H, H]: one gate's recurrent matrix, orthogonal
        assert torch.allclose(recurrent @ recurrent.T, torch.eye(h), atol=1e-5)
    torch_init = build_model(TrainConfig(kind="dasae", init="torch", **TINY), cache.meta).ae
    assert torch_init.decoder.layers[0].bias_hh_l0.any()
    with pytest.raises(ConfigError, match="unknown init 'xavier'"):
        TrainConfig(kind="asae", init="xavier")


def test_checkpoints_from_before_code_standardization_load_as_plain(tiny_cache, tmp_path):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind="asae", standardize_code=False, init="torch", **TINY)
    saved = {"config": {k: v for k, v in config.to_dict().items() if k not in ("standardize_code", "init")},
             "model": build_model(config, cache.meta).state_dict()}
    save_checkpoint(tmp_path / "old-field.pt", saved)
    loaded = load_checkpoint(tmp_path / "old-field.pt")
    assert loaded["config"].standardize_code is False and loaded["config"].init == "torch"
    build_model(loaded["config"], cache.meta).load_state_dict(loaded["model"])


@pytest.mark.parametrize("kind", ["sae", "asae", "casae", "asfsae", "dasae"])
def test_onnx_matches_torch(tiny_cache, tmp_path, kind):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind=kind, **TINY)
    model = build_model(config, cache.meta)
    norm = model.ae.encoder.content_norm
    if norm is not None:  # running statistics other than the identity, as after training
        generator = torch.Generator().manual_seed(1)
        norm.running_mean.copy_(torch.randn(8, generator=generator))
        norm.running_var.copy_(torch.rand(8, generator=generator) + 0.5)
    model.eval()
    save_checkpoint(tmp_path / "best.pt", {"config": config.to_dict(), "model": model.state_dict(), "epoch": 0,
                                           "elapsed": 0.0, "best_val": 0.0})
    entry = export_model(tmp_path / "best.pt", cache, tmp_path / "public", tmp_path / "fixtures")
    decoder = ort.InferenceSession(str(tmp_path / "public/models" / entry["decoder"]["file"]))
    encoder = ort.InferenceSession(str(tmp_path / "public/models" / entry["encoder"]["file"]))
    names = io_names(kind)
    for batch in (1, 25):
        for frames in (30, 60, 240):
            inputs = decoder_example(model.ae, kind, batch, frames, seed=batch + frames)
            with torch.no_grad():
                expected = model.ae.decode(*inputs).numpy()
            got = decoder.run(["pose"], {n: t.numpy() for n, t in zip(names["decoder_inputs"], inputs)})[0]
            assert got.shape == (batch, frames, cache.meta["dim"])
            assert np.abs(got - expected).max() <= 1e-4
            pose = torch.from_numpy(expected)
            style = torch.nn.functional.one_hot(torch.arange(batch) % 7, 7).float()
            with torch.no_grad():
                codes = model.ae.encode(pose, style)
            feed = {"pose": expected}
            if kind == "casae":
                feed["style"] = style[:, None].expand(-1, frames, -1).numpy()
            for got_code, code in zip(encoder.run(None, feed), codes):
                assert np.abs(got_code - code.numpy()).max() <= 1e-4


def test_shipped_models_match_their_fixtures():
    manifest = json.loads((REPO / "public/models/manifest.json").read_text())
    for entry in manifest["models"]:
        fixture = json.loads((REPO / "tests/fixtures/models" / f"{entry['id']}.json").read_text())
        session = ort.InferenceSession(str(REPO / "public/models" / entry["decoder"]["file"]))
        feed = {n: np.array(v["data"], dtype=np.float32).reshape(v["dims"]) for n, v in fixture["inputs"].items()}
        expected = np.array(fixture["output"]["data"], dtype=np.float32).reshape(fixture["output"]["dims"])
        assert np.abs(session.run(["pose"], feed)[0] - expected).max() <= 1e-4, entry["id"]


def test_ddp_two_process_gloo_smoke(tiny_cache, tmp_path):
    config = tmp_path / "tiny.json"
    config.write_text(json.dumps(TrainConfig(kind="dasae", **TINY).to_dict()))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_port", "29533",
                             "-m", "training", "train", "--config", str(config), "--data", str(tiny_cache),
                             "--runs", str(tmp_path / "runs")], cwd=REPO, env=env, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr[-2000:]
    assert load_checkpoint(tmp_path / "runs/dasae-d3-delta/last.pt")["epoch"] == 1


def test_bad_checkpoints_and_configs_fail_with_a_reason(tiny_cache, tmp_path):
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="corrupt.pt: not a readable checkpoint"):
        load_checkpoint(bad)
    old = tmp_path / "old.pt"
    torch.save({"format": "motion-lab-checkpoint", "version": 0}, old)
    with pytest.raises(CheckpointError, match="old.pt: checkpoint version 0"):
        load_checkpoint(old)
    with pytest.raises(ConfigError, match="unknown model 'vae'"):
        TrainConfig(kind="vae")
    config = tmp_path / "c.json"
    config.write_text(json.dumps({"kind": "asae", "lerning_rate": 1}))
    with pytest.raises(ConfigError, match=r"c.json: unknown config field\(s\) \['lerning_rate'\]"):
        TrainConfig.from_file(config)
    result = subprocess.run([sys.executable, "-m", "training", "train", "--model", "vae", "--data", str(tiny_cache)],
                            cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 2 and "unknown model 'vae'" in result.stderr


def test_train_command_line_overrides_reach_the_recorded_config():
    from training.__main__ import _config_from_args, build_parser
    args = build_parser().parse_args(["train", "--model", "asae", "--data", "cache", "--loss-weights", "1", "5e-4", "0", "0",
                                      "--name", "asae-weak", "--minutes", "3"])
    config = _config_from_args(args)
    assert config.loss_weights == (1.0, 5e-4, 0.0, 0.0) and config.name == "asae-weak"
    assert config.time_budget_minutes == 3.0 and config.delta and config.standardize_code
    plain = _config_from_args(build_parser().parse_args(["train", "--model", "asae", "--data", "cache",
                                                         "--no-standardize-code"]))
    assert plain.standardize_code is False
    default = _config_from_args(build_parser().parse_args(["train", "--model", "dasae", "--data", "cache"]))
    assert default.loss_weights == (1.0, 1e-3, 5e-4, 1e-2) and default.name == "dasae-d3-delta"
