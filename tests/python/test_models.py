"""Generative models: a short real-data training smoke test, checkpoints and promote, ONNX
parity, DDP, bad inputs."""

import json
import os
import shutil
import socket
import subprocess
import sys
from dataclasses import replace

import numpy as np
import onnxruntime as ort
import pytest
import torch

from conftest import REPO, dataset_path
from training.__main__ import main
from training.data.bvh import write_bvh
from training.data.dataset import iter_sources, load_cache, prepare
from training.data.pose import local_to_bvh
from training.data.windows import WindowSet
from training.export.fixtures import synthetic_motion
from training.export.graphs import io_names
from training.export.onnx import decoder_example, export_model, register_models
from training.export.promote import promote
from training.export.publish import ATTRIBUTION, OTHER_PEOPLE_ATTRIBUTION, manifest_attribution, model_attribution
from training.models.checkpoint import (
    CheckpointError,
    data_signature,
    load_checkpoint,
    model_from_checkpoint,
    save_checkpoint,
)
from training.models.config import ConfigError, TrainConfig
from training.models.train import build_model, make_optimizers, train, train_step, train_step_two_passes

TINY = dict(
    latent_dim=8,
    encoder_sizes=(16, 16, 8),
    decoder_sizes=(16, 16),
    discriminator_sizes=(16, 8),
    window=31,
    stride=10,
    batch_size=32,
    epochs=1,
    threads=1,
)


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
            (folder / f"dataset-2_walk_{style}_{k:03d}.bvh").write_text(
                write_bvh(local_to_bvh(dataset_skeleton, rot, trans, 1 / 30))
            )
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
    pose, mask, style, content = windows.gather(ids[:32], offsets[:32], config.window)
    first = train_step(model, model, optimizers, config, pose, mask, style, content)["rec"]
    for _ in range(40):
        last = train_step(model, model, optimizers, config, pose, mask, style, content)["rec"]
    assert last < 0.8 * first, (first, last)


@pytest.mark.parametrize("kind", ["asae", "asfsae", "dasae"])
def test_shared_encoder_pass_trains_like_two_passes(tiny_cache, kind):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind=kind, **TINY)
    windows = WindowSet.from_cache(cache, "train")
    ids, offsets = windows.starts(config.window, config.stride)
    pose, mask, style, content = windows.gather(ids[:32], offsets[:32], config.window)
    trained = []
    for step in (train_step, train_step_two_passes):
        torch.manual_seed(0)
        model = build_model(config, cache.meta)
        optimizers = make_optimizers(model, config)
        for k in range(3):
            torch.manual_seed(100 + k)  # the same N(0, I) draws for D_a in both
            step(model, model, optimizers, config, pose, mask, style, content)
        trained.append(dict(model.named_parameters()))
    shared, two = trained
    for name in shared:
        assert torch.allclose(shared[name], two[name], atol=1e-6), name


def optim_keys(tree, path=""):
    """Every key starting with 'optim' at any depth of nested dicts."""
    if not isinstance(tree, dict):
        return []
    found = [f"{path}/{k}" for k in tree if str(k).startswith("optim")]
    return found + [p for k, v in tree.items() for p in optim_keys(v, f"{path}/{k}")]


def test_training_resumes_from_its_checkpoint_and_promotes_to_weights_only(tiny_cache, tmp_path):
    config = TrainConfig(kind="asae", **TINY)
    run = train(config, tiny_cache, tmp_path / "runs", quiet=True)
    first = load_checkpoint(run / "last.pt")
    assert first["epoch"] == 1 and (run / "best.pt").exists() and "epoch   1" in (run / "train.log").read_text()
    assert first["split_hash"] == load_cache(tiny_cache).split_hash and set(first["rng"]) == {
        "torch",
        "windows",
        "numpy",
        "python",
    }
    best = load_checkpoint(run / "best.pt")
    assert not optim_keys(best) and "rng" not in best and best["split_hash"] == first["split_hash"]
    train(replace(config, epochs=2), tiny_cache, tmp_path / "runs", quiet=True)
    second = load_checkpoint(run / "last.pt")
    assert second["epoch"] == 2 and second["step"] == 2 * first["step"]
    assert "resumed asae-delta at epoch 1" in (run / "train.log").read_text()

    weights_path = promote(run, tmp_path / "checkpoints")
    assert weights_path == tmp_path / "checkpoints/asae-delta/weights.pt"
    assert (weights_path.parent / "train.log").read_text() == (run / "train.log").read_text()
    weights = load_checkpoint(weights_path)
    assert set(weights) == {
        "format",
        "version",
        "kind",
        "config",
        "data",
        "model",
        "epoch",
        "elapsed",
        "best_val",
        "split_hash",
        "promoted_from",
    }
    assert not optim_keys(torch.load(weights_path, weights_only=False))
    assert weights["promoted_from"] == "asae-delta/best.pt" and weights["split_hash"] == first["split_hash"]
    best = load_checkpoint(run / "best.pt")
    for name, tensor in best["model"].items():
        assert torch.equal(weights["model"][name], tensor), name
    latent = torch.randn(3, 20, 8)
    with torch.no_grad():
        assert torch.equal(
            model_from_checkpoint(weights).ae.decode(latent), model_from_checkpoint(best).ae.decode(latent)
        )


def test_a_judge_of_its_own_width_and_name_trains_promotes_and_loads_at_that_width(tiny_cache, tmp_path):
    from training.models.styleclf import StyleClassifierConfig, load_classifier, train_style_classifier

    config = StyleClassifierConfig(
        label="content", seed=1, sizes=(12, 6), name="judge-x-content", window=31, stride=20, epochs=1, threads=1
    )
    run = train_style_classifier(config, tiny_cache, tmp_path / "runs")
    assert run == tmp_path / "runs/judge-x-content"
    weights = promote(run, tmp_path / "checkpoints")
    assert weights == tmp_path / "checkpoints" / config.run_name / "weights.pt" and config.run_name == "judge-x-content"
    cache = load_cache(tiny_cache)
    model, saved = load_classifier(weights, cache, "content")
    assert [layer.hidden_size for layer in model.layers] == [12, 6] and saved["config"]["seed"] == 1
    with pytest.raises(CheckpointError, match="a content classifier, not a style one"):
        load_classifier(weights, cache, "style")


def test_another_split_is_refused_naming_both_hashes_and_files(tiny_cache, tmp_path):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind="sae", **TINY)
    model = build_model(config, cache.meta)
    state = {
        "config": config.to_dict(),
        "data": data_signature(cache.meta),
        "model": model.state_dict(),
        "epoch": 1,
        "elapsed": 1.0,
        "best_val": 0.5,
    }
    save_checkpoint(tmp_path / "legacy/sae/best.pt", state)  # as written before split hashes
    with pytest.raises(CheckpointError, match="records no split hash"):
        promote(tmp_path / "legacy/sae", tmp_path / "checkpoints")
    weights = promote(tmp_path / "legacy/sae", tmp_path / "checkpoints", cache)
    assert load_checkpoint(weights)["split_hash"] == cache.split_hash

    other = tmp_path / "other-cache"
    shutil.copytree(tiny_cache, other)
    split = json.loads((other / "split.json").read_text())
    split["train"], split["val"] = split["train"][1:], split["val"] + split["train"][:1]
    (other / "split.json").write_text(json.dumps(split))
    other_cache = load_cache(other)
    with pytest.raises(CheckpointError) as error:
        export_model(weights, other_cache, tmp_path / "public", tmp_path / "fixtures")
    message = str(error.value)
    assert all(
        part in message for part in (str(weights), cache.split_hash, str(other / "split.json"), other_cache.split_hash)
    )
    meta = json.loads((other / "meta.json").read_text())
    meta["mean_pose"] = [m + 0.01 for m in meta["mean_pose"]]  # what another training split does to the statistics
    (other / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="pose normalisation differs"):
        promote(tmp_path / "legacy/sae", tmp_path / "elsewhere", load_cache(other))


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
        assert torch.equal(lstm.bias_ih_l0[h : 2 * h], torch.ones(h)) and not lstm.bias_hh_l0.any()
        recurrent = lstm.weight_hh_l0[:h]  # [H, H]: one gate's recurrent matrix, orthogonal
        assert torch.allclose(recurrent @ recurrent.T, torch.eye(h), atol=1e-5)
    torch_init = build_model(TrainConfig(kind="dasae", init="torch", **TINY), cache.meta).ae
    assert torch_init.decoder.layers[0].bias_hh_l0.any()
    with pytest.raises(ConfigError, match="unknown init 'xavier'"):
        TrainConfig(kind="asae", init="xavier")


def test_checkpoints_from_before_code_standardization_load_as_plain(tiny_cache, tmp_path):
    cache = load_cache(tiny_cache)
    config = TrainConfig(kind="asae", standardize_code=False, init="torch", **TINY)
    saved = {
        "config": {k: v for k, v in config.to_dict().items() if k not in ("standardize_code", "init")},
        "model": build_model(config, cache.meta).state_dict(),
    }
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
    save_checkpoint(
        tmp_path / "runs" / config.name / "best.pt",
        {
            "config": config.to_dict(),
            "data": data_signature(cache.meta),
            "split_hash": cache.split_hash,
            "model": model.state_dict(),
            "epoch": 0,
            "elapsed": 0.0,
            "best_val": 0.0,
        },
    )
    weights = promote(tmp_path / "runs" / config.name, tmp_path / "checkpoints")
    entry = export_model(weights, cache, tmp_path / "public", tmp_path / "fixtures")
    fixture = json.loads((tmp_path / "fixtures" / f"{config.name}.json").read_text())
    assert fixture["model"] == config.name and list(fixture["decoder"][0]["inputs"]) == io_names(kind)["decoder_inputs"]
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
    # The atlas holds what the exported encoder computes (inference mode: BatchNorm's running statistics).
    header = json.loads((tmp_path / "public/models" / entry["atlas"]["file"]).read_text())
    rows, width = header["binary"]["blocks"][0]["rows"], header["code_dim"]
    atlas = np.fromfile(tmp_path / "public/models" / header["binary"]["file"], dtype="<f2")[: rows * width]
    windows = WindowSet.from_cache(cache, ("train", "val"))
    pose, _, style, _ = windows.gather(*windows.central(config.window), config.window)
    feed = {"pose": pose.numpy()}
    if kind == "casae":
        feed["style"] = torch.nn.functional.one_hot(style, 7).float()[:, None].expand(-1, config.window, -1).numpy()
    central = np.concatenate(encoder.run(None, feed), axis=-1)  # [clips, code_dim]
    assert np.allclose(atlas.reshape(rows, width), central, rtol=2e-3, atol=2e-3)  # float16 in the atlas


def test_other_peoples_sources_are_credited_once_a_model_trained_on_them(tmp_path):
    """Issue 24 item 4: the train-allowed part's sources join the training data's attribution,
    in the model's line and the manifest's, only when a model trained on them."""
    assert model_attribution(0.0) == f"{ATTRIBUTION['dataset']}, {ATTRIBUTION['license']}"
    line = model_attribution(0.1)
    assert line.startswith(model_attribution(0.0)) and all(s["short"] in line for s in OTHER_PEOPLE_ATTRIBUTION)
    public = tmp_path / "public"
    manifest = json.loads(register_models(public, [{"id": "a", "recipe": {"unlabelled_fraction": 0.0}}]).read_text())
    assert manifest["attribution"] == ATTRIBUTION
    entries = [{"id": "b", "recipe": {"unlabelled_fraction": 0.1}}]
    manifest = json.loads(register_models(public, entries).read_text())
    assert manifest["attribution"]["also_trained_on"] == OTHER_PEOPLE_ATTRIBUTION
    assert manifest["attribution"]["license"] == ATTRIBUTION["license"]
    # publish-skeleton after export keeps the credit; b retrained without other people drops it
    assert manifest_attribution(manifest["models"])["also_trained_on"] == OTHER_PEOPLE_ATTRIBUTION
    manifest = json.loads(register_models(public, [{"id": "b", "recipe": {"unlabelled_fraction": 0.0}}]).read_text())
    assert manifest["attribution"] == ATTRIBUTION


DDP_WORKER = """
import json, sys
from pathlib import Path
import torch
from torch.nn.parallel import DistributedDataParallel
from training.data.dataset import load_cache
from training.data.windows import WindowSet
from training.models.config import TrainConfig
from training.models.loop import setup_distributed
from training.models.train import build_model, make_optimizers, train, train_step

config = TrainConfig.from_file(Path(sys.argv[1]))
out = Path(sys.argv[3])
env = setup_distributed()
torch.set_num_threads(1)
torch.manual_seed(env.rank)  # different initial weights per rank: DDP must start every rank from rank 0's
cache = load_cache(Path(sys.argv[2]))
model = build_model(config, cache.meta)
initial = {n: p.detach().clone() for n, p in model.named_parameters()}
net = DistributedDataParallel(model, find_unused_parameters=True)
optimizers = make_optimizers(model, config)
windows = WindowSet.from_cache(cache, "train")
ids, offsets = windows.starts(config.window, config.stride)
for step in range(3):
    batch = torch.arange(step * 2 * 16 + env.rank * 16, step * 2 * 16 + env.rank * 16 + 16) % len(ids)  # own shard
    pose, mask, style, content = windows.gather(ids[batch.numpy()], offsets[batch.numpy()], config.window)
    train_step(net, model, optimizers, config, pose, mask, style, content)
torch.save({"world": env.world, "rank": env.rank, "initial": initial,
            "parameters": {n: p.detach() for n, p in model.named_parameters()}}, out / f"rank{env.rank}.pt")
train(config, Path(sys.argv[2]), out / "runs", quiet=True)  # the training loop itself, in the same process group
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_ddp_two_process_gloo_keeps_the_ranks_identical(tiny_cache, tmp_path):
    config = tmp_path / "tiny.json"
    config.write_text(json.dumps(TrainConfig(kind="dasae", **TINY).to_dict()))
    worker = tmp_path / "worker.py"
    worker.write_text(DDP_WORKER)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--nproc_per_node",
            "2",
            "--master_addr",
            "127.0.0.1",
            "--master_port",
            str(free_port()),
            str(worker),
            str(config),
            str(tiny_cache),
            str(tmp_path),
        ],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )  # a hang guard: a slow or busy machine only takes longer
    assert result.returncode == 0, result.stderr[-2000:]
    ranks = [torch.load(tmp_path / f"rank{r}.pt", weights_only=False) for r in (0, 1)]
    assert [r["world"] for r in ranks] == [2, 2] and [r["rank"] for r in ranks] == [0, 1]
    assert any(not torch.equal(ranks[0]["initial"][n], ranks[1]["initial"][n]) for n in ranks[0]["initial"])
    for name, value in ranks[0]["parameters"].items():
        assert torch.equal(value, ranks[1]["parameters"][name]), name  # all-reduced gradients, the same steps
        assert not torch.equal(value, ranks[0]["initial"][name]), name  # and it trained
    last = load_checkpoint(tmp_path / "runs/dasae-d3-delta/last.pt")
    assert last["epoch"] == 1 and len(last["rng"]["torch"]) == 2  # each rank's torch RNG state
    assert "on 2 process(es)" in (tmp_path / "runs/dasae-d3-delta/train.log").read_text()


def test_bad_checkpoints_and_configs_fail_with_a_reason(tiny_cache, tmp_path):
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match=r"corrupt\.pt: not a readable checkpoint"):
        load_checkpoint(bad)
    old = tmp_path / "old.pt"
    torch.save({"format": "motion-lab-checkpoint", "version": 0}, old)
    with pytest.raises(CheckpointError, match=r"old\.pt: checkpoint version 0"):
        load_checkpoint(old)
    with pytest.raises(ConfigError, match="unknown model 'vae'"):
        TrainConfig(kind="vae")
    config = tmp_path / "c.json"
    config.write_text(json.dumps({"kind": "asae", "lerning_rate": 1}))
    with pytest.raises(ConfigError, match=r"c.json: unknown config field\(s\) \['lerning_rate'\]"):
        TrainConfig.from_file(config)
    result = subprocess.run(
        [sys.executable, "-m", "training", "train", "--model", "vae", "--data", str(tiny_cache)],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "unknown model 'vae'" in result.stderr
    with pytest.raises(SystemExit) as exit_code:
        main(["promote", str(tmp_path / "no-run")])
    assert exit_code.value.code == 2


def test_train_command_line_overrides_reach_the_recorded_config():
    from training.__main__ import build_parser
    from training.models.cli import _config_from_args

    args = build_parser().parse_args(
        [
            "train",
            "--model",
            "asae",
            "--data",
            "cache",
            "--loss-weights",
            "1",
            "5e-4",
            "0",
            "0",
            "--name",
            "asae-weak",
            "--minutes",
            "3",
        ]
    )
    config = _config_from_args(args)
    assert config.loss_weights == (1.0, 5e-4, 0.0, 0.0) and config.name == "asae-weak"
    assert config.time_budget_minutes == 3.0 and config.delta and config.standardize_code
    plain = _config_from_args(
        build_parser().parse_args(["train", "--model", "asae", "--data", "cache", "--no-standardize-code"])
    )
    assert plain.standardize_code is False
    default = _config_from_args(build_parser().parse_args(["train", "--model", "dasae", "--data", "cache"]))
    assert default.loss_weights == (1.0, 1e-3, 5e-4, 1e-2) and default.name == "dasae-d3-delta"


def test_the_pages_transfer_keeps_the_clip_at_strength_0_and_a_saved_classifier_reads_without_its_cache(
    tiny_cache, tmp_path
):
    """eval/page_transfer.py, the e2e test's reference: at strength 0 the change is none, so the
    residual transfer is the clip from its encoded window on; at 1 the target's style code is
    decoded; and a content classifier saved as train-style-classifier saves it loads from its
    weights alone (styleclf.classifier_from_weights) and reads as the original."""
    from training.eval.page_transfer import central_window, read_classifier, residual_transfer
    from training.models.checkpoint import STYLE_CLASSIFIER, CheckpointError, data_signature, save_checkpoint
    from training.models.styleclf import build_classifier, classifier_from_weights

    cache = load_cache(tiny_cache)
    config = TrainConfig(kind="dasae", style_code_dim=3, **TINY)
    ae = build_model(config, cache.meta).eval().ae
    poses = np.asarray(cache.clip_poses(cache.split("train")[0]), dtype=np.float64)[:70]  # [F, D]
    target = np.array([1.0, -0.5, 0.25], dtype=np.float32)
    start, _ = central_window(len(poses), config.window)
    still = residual_transfer(ae, config.window, poses, target, 0.0, frames=20)
    assert still.start == start and still.poses.shape == (min(20, len(poses) - start), poses.shape[1])
    assert np.allclose(still.poses, poses[start : start + len(still.poses)], atol=1e-5)
    assert np.array_equal(still.style_code, still.own_style_code)
    moved = residual_transfer(ae, config.window, poses, target, 1.0, frames=20)
    assert np.allclose(moved.style_code, target) and not np.allclose(moved.poses, still.poses)

    classifier = build_classifier(cache.meta, "content", (8,)).eval()
    path = tmp_path / "content" / "weights.pt"
    save_checkpoint(
        path,
        {
            "kind": STYLE_CLASSIFIER,
            "config": {"label": "content", "sizes": [8]},
            "data": data_signature(cache.meta),
            "model": classifier.state_dict(),
        },
    )
    loaded, labels = classifier_from_weights(path, "content")
    assert labels == list(cache.meta["contents"])
    read = read_classifier(loaded, 51, poses, labels)
    assert read == pytest.approx(read_classifier(classifier, 51, poses, labels)) and sum(
        read.values()
    ) == pytest.approx(1.0)
    with pytest.raises(CheckpointError, match="not a style-classifier checkpoint"):
        classifier_from_weights(path, "style")
