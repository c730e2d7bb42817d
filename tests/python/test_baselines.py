"""The baselines and missing variants of thesis §8.1.2 (SVAE, ERD, LSTM3LR): they train,
forecast autoregressively, checkpoint and load through load_trained; the discriminators'
accuracies reach the training history; train-baselines trains, resumes and skips."""

from dataclasses import replace

import pytest
import torch

from conftest import write_synthetic_cache
from training.__main__ import main
from training.data.dataset import load_cache
from training.data.windows import WindowSet
from training.models.checkpoint import CheckpointError, load_checkpoint, load_trained, save_checkpoint
from training.models.config import ConfigError, TrainConfig
from training.models.model import Autoencoder, kl_to_standard_normal
from training.models.predictor import FramePredictor
from training.models.predictor_train import build_predictor, make_predictor_optimizers, noise_std_at, predictor_step
from training.models.train import build_model, make_optimizers, train, train_queue, train_step

TINY = dict(window=31, stride=6, batch_size=32, epochs=1, threads=1)
TINY_AE = dict(latent_dim=8, encoder_sizes=(16, 16, 8), decoder_sizes=(16, 16), discriminator_sizes=(16, 8), **TINY)
TINY_SIZES = {
    "erd": dict(frame_encoder_sizes=(16, 16), frame_lstm_sizes=(16, 16), frame_decoder_sizes=(16,)),
    "lstm3lr": dict(frame_lstm_sizes=(16, 16, 16)),
}


def tiny(kind: str, **fields) -> TrainConfig:
    if kind in TINY_SIZES:
        return TrainConfig(kind=kind, lr_predictor=3e-3, **TINY_SIZES[kind], **TINY, **fields)
    return TrainConfig(kind=kind, **TINY_AE, **fields)


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """Two threads on a shared two-core machine spin against each other: 10x slower steps."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def synthetic_cache(tmp_path_factory, dataset_skeleton):
    return write_synthetic_cache(tmp_path_factory.mktemp("baselines") / "data", 24, 90, dataset_skeleton)


def batch(cache_dir, n=32, window=31):
    windows = WindowSet.from_cache(load_cache(cache_dir), "train")
    ids, offsets = windows.starts(window, 6)
    return windows.gather(ids[:n], offsets[:n], window)


@pytest.mark.parametrize("kind", ["svae", "erd", "lstm3lr"])
def test_each_new_kind_trains_and_its_loss_falls(synthetic_cache, kind):
    torch.manual_seed(0)
    meta = load_cache(synthetic_cache).meta
    config = tiny(kind)
    pose, mask, style, content = batch(synthetic_cache)
    if config.predictor:
        model = build_predictor(config, meta)
        optimizers = make_predictor_optimizers(model, config)
        losses = [
            predictor_step(model, model, optimizers, config, pose, mask, style, content, step)["next"]
            for step in range(40)
        ]
    else:
        model = build_model(config, meta)
        optimizers = make_optimizers(model, config)
        losses = [train_step(model, model, optimizers, config, pose, mask, style, content)["rec"] for _ in range(40)]
    assert losses[-1] < 0.8 * losses[0], (losses[0], losses[-1])


@pytest.mark.parametrize("kind", ["erd", "lstm3lr"])
def test_forecast_feeds_its_own_predictions_back(synthetic_cache, kind):
    torch.manual_seed(1)
    model = build_predictor(tiny(kind), load_cache(synthetic_cache).meta).eval()
    prefix = batch(synthetic_cache, n=4)[0][:, :15]  # [4, 15, D]
    with torch.no_grad():
        forecast = model.forecast(prefix, 10)
        sequence = prefix
        for _ in range(10):  # forward on the whole sequence so far, its last prediction appended
            sequence = torch.cat([sequence, model(sequence)[:, -1:]], dim=1)
        assert forecast.shape == (4, 10, prefix.shape[-1])
        assert torch.allclose(forecast, sequence[:, 15:], atol=1e-5, rtol=0)
        assert torch.allclose(model.forecast(prefix, 1), model(prefix)[:, -1:], atol=1e-6, rtol=0)


def test_noise_curriculum_follows_table_8_8_scaled():
    config = TrainConfig(kind="erd", schedule_scale=0.2)
    assert noise_std_at(config, 0) == noise_std_at(config, 49) == 0.0
    assert (
        noise_std_at(config, 50) == 5e-4
        and noise_std_at(config, 659) == 2.5e-2
        and noise_std_at(config, 10**6) == 3.5e-2
    )
    with pytest.raises(ConfigError, match="the Δ loss is for the autoencoders"):
        TrainConfig(kind="lstm3lr", delta=True)
    assert TrainConfig(kind="lstm3lr").name == "lstm3lr" and TrainConfig(kind="svae").name == "svae-delta"


def test_svae_encodes_its_mean_at_eval_and_samples_in_training(synthetic_cache):
    torch.manual_seed(2)
    model = build_model(tiny("svae"), load_cache(synthetic_cache).meta)
    pose, _, style, _ = batch(synthetic_cache, n=8)
    assert model.disc.prior is None and model.ae.encoder.content_norm is None
    sampled = [model.encode(pose, style)[0][0] for _ in range(2)]  # train mode: z = μ + σ·ε
    assert not torch.allclose(sampled[0], sampled[1])
    model.eval()
    with torch.no_grad():
        mu = model.ae.posterior(pose)[0]
        assert torch.equal(model.ae.encode(pose)[0], mu) and torch.equal(model.ae.encode(pose)[0], mu)
        assert len(model.ae.encode(pose)) == 1 and torch.equal(model.encode(pose, style)[0][0], mu)


def test_kl_is_zero_at_the_prior_and_known_elsewhere():
    zero = torch.zeros(3, 50)
    assert torch.equal(kl_to_standard_normal(zero, zero), torch.zeros(3))
    assert torch.allclose(kl_to_standard_normal(torch.ones(3, 50), zero), torch.full((3,), 25.0))  # ½ Σ μ²
    variance = torch.full((1, 4), 2.0)
    assert torch.allclose(
        kl_to_standard_normal(torch.zeros(1, 4), variance.log()),
        torch.tensor([0.5 * 4 * (2.0 - 1.0 - torch.log(torch.tensor(2.0)))]),
    )


def test_predictor_resumes_exactly_and_loads_through_load_trained(synthetic_cache, tmp_path):
    config = tiny("lstm3lr", seed=4)
    straight = train(replace(config, epochs=2), synthetic_cache, tmp_path / "straight", quiet=True)
    train(config, synthetic_cache, tmp_path / "resumed", quiet=True)
    resumed = train(replace(config, epochs=2), synthetic_cache, tmp_path / "resumed", quiet=True)
    a, b = load_checkpoint(straight / "last.pt"), load_checkpoint(resumed / "last.pt")
    assert a["kind"] == "predictor" and a["split_hash"] == load_cache(synthetic_cache).split_hash
    assert a["step"] == b["step"] and len(a["history"]) == len(b["history"]) == 2
    for x, y in zip(a["history"], b["history"]):
        assert x["val"]["next"] == pytest.approx(y["val"]["next"], abs=1e-6)
        assert x["train"]["next"] == pytest.approx(y["train"]["next"], abs=1e-6)
    for name, value in a["model"].items():
        assert torch.allclose(value, b["model"][name], atol=1e-6, rtol=0), name
    assert "resumed lstm3lr at epoch 1" in (resumed / "train.log").read_text()

    cache = load_cache(synthetic_cache)
    loaded_config, model = load_trained(straight / "best.pt", cache)
    assert isinstance(model, FramePredictor) and not model.training and loaded_config.kind == "lstm3lr"
    pose = batch(synthetic_cache, n=2)[0]
    reference = build_predictor(config, cache.meta)
    reference.load_state_dict(load_checkpoint(straight / "best.pt")["model"])
    with torch.no_grad():
        assert torch.equal(model(pose), reference.eval()(pose))

    saved = load_checkpoint(straight / "best.pt") | {"config": config.to_dict()}
    dim = cache.meta["dim"]
    save_checkpoint(tmp_path / "other-dim.pt", saved | {"data": saved["data"] | {"dim": dim + 3}})
    with pytest.raises(CheckpointError) as error:
        load_trained(tmp_path / "other-dim.pt", cache)
    assert all(part in str(error.value) for part in ("other-dim.pt", f"dim {dim + 3}", f"dim {dim}", str(cache.path)))
    save_checkpoint(tmp_path / "other-split.pt", saved | {"split_hash": "0" * 64})
    with pytest.raises(CheckpointError) as error:
        load_trained(tmp_path / "other-split.pt", cache)
    assert all(part in str(error.value) for part in ("other-split.pt", "0" * 64, cache.split_hash))
    save_checkpoint(tmp_path / "odd-kind.pt", saved | {"kind": "markov-chain"})
    with pytest.raises(CheckpointError, match=r"odd-kind\.pt: unknown checkpoint kind 'markov-chain'"):
        load_trained(tmp_path / "odd-kind.pt")


def test_discriminator_accuracies_reach_the_history_and_the_queue_resumes_and_skips(synthetic_cache, tmp_path, capsys):
    configs = [tiny("dasae"), tiny("svae", delta=False)]
    summaries = train_queue(configs, synthetic_cache, tmp_path)
    assert [(s["name"], s["epochs"]) for s in summaries] == [("dasae-d3-delta", 1), ("svae", 1)]
    assert all(s["steps"] > 0 for s in summaries)
    dasae = load_checkpoint(tmp_path / "dasae-d3-delta/last.pt")
    for key in ("d_a_acc", "d_s_acc", "d_c_acc"):
        assert 0.0 <= dasae["history"][0]["train"][key] <= 1.0, key
        assert f" {key} " in (tmp_path / "dasae-d3-delta/train.log").read_text()
    assert "kl" in load_checkpoint(tmp_path / "svae/last.pt")["history"][0]["train"]
    _, ae = load_trained(tmp_path / "svae/best.pt")
    assert isinstance(ae, Autoencoder)

    again = train_queue(configs, synthetic_cache, tmp_path)  # finished: skipped, nothing trained
    assert [s["steps"] for s in again] == [s["steps"] for s in summaries]
    assert "svae has finished" in (tmp_path / "svae/train.log").read_text()
    with pytest.raises(
        ConfigError, match=r"svae/last.pt is a run of another config \(kl_weight 0.4, not kl_weight 1.0\)"
    ):
        train_queue([replace(configs[1], kl_weight=1.0)], synthetic_cache, tmp_path)
    with pytest.raises(SystemExit):
        main(["train-baselines", "--data", str(synthetic_cache), "--runs", str(tmp_path), "--only", "vae"])
    assert "unknown baseline(s) ['vae']" in capsys.readouterr().err
