"""Model parity, PyTorch vs onnxruntime: the shipped ONNX graphs reproduce the fixtures that
`python -m training model-fixtures` computes from checkpoints/<id>/weights.pt, on inputs both
languages regenerate from a seed (training/export/fixture_random.py)."""

import json

import numpy as np
import onnxruntime as ort
import pytest
import torch

from conftest import REPO
from training.export.fixture_random import GENERATOR, fill, normal, uniform
from training.export.model_fixtures import SAMPLE_BATCH_EVERY, draw_inputs, model_fixture
from training.models.checkpoint import load_checkpoint, model_from_checkpoint
from training.models.config import RECIPE_FIELDS
from training.models.model import StyleClassifier
from training.models.shipped import EXPORTED_MODEL_IDS, PAGE_CLASSIFIER_IDS

MANIFEST = json.loads((REPO / "public/models/manifest.json").read_text())
ENTRIES = {entry["id"]: entry for entry in MANIFEST["models"]}


def session(path):
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    return ort.InferenceSession(str(path), options)


def fixture_of(model_id):
    return json.loads((REPO / "tests/fixtures/models" / f"{model_id}.json").read_text())


def test_generator_is_mulberry32_with_box_muller_and_pinned():
    u, n = uniform(1), normal(1)
    # The same numbers are pinned by the TypeScript tests (web/src/math/random.ts's rng(1)).
    assert [next(u) for _ in range(3)] == [0.6270739405881613, 0.002735721180215478, 0.5274470399599522]
    assert [next(n) for _ in range(3)] == pytest.approx(
        [1.4043387784152637, 1.2157546192705377, -0.5103768768108126], abs=1e-15
    )
    golden = json.loads((REPO / "tests/fixtures/random_golden.json").read_text())
    assert golden["uniform"]["seed"] == golden["normal"]["seed"] == 1
    u, n = uniform(1), normal(1)
    assert golden["uniform"]["values"] == [next(u) for _ in range(8)]
    assert golden["normal"]["values"] == pytest.approx([next(n) for _ in range(8)], abs=1e-15)
    assert all(0.0 <= next(u) < 1.0 for _ in range(10000))
    assert next(uniform(2**32 + 5)) == next(uniform(5))  # seeds are taken as uint32


def test_fill_draws_tensors_in_c_order():
    values = fill("normal", [2, 3, 4], seed=7)
    draw = normal(7)
    assert values.dtype == np.float32 and np.array_equal(values.ravel(), np.float32([next(draw) for _ in range(24)]))
    styles = fill("one_hot", [6, 5, 7], seed=8)
    draw = uniform(8)
    for b in range(6):
        assert (styles[b] == np.eye(7, dtype=np.float32)[int(next(draw) * 7)]).all()  # one style for all frames
    mean, std = [1.0, -2.0, 0.5], [0.1, 2.0, 3.0]
    pose = fill("pose", [2, 2, 3], seed=9, mean=mean, std=std)
    assert np.allclose(pose, np.array(mean) + np.array(std) * fill("normal", [2, 2, 3], seed=9), atol=1e-6)


def test_every_exported_model_is_in_the_manifest_with_its_weights_and_fixture():
    assert list(ENTRIES) == list(EXPORTED_MODEL_IDS)
    for model_id in list(EXPORTED_MODEL_IDS) + list(PAGE_CLASSIFIER_IDS.values()):
        weights = load_checkpoint(REPO / "checkpoints" / model_id / "weights.pt")
        assert {"config", "model", "split_hash", "data"} <= set(weights), model_id
        if model_id in ENTRIES:  # the manifest states the recipe the weights were trained with
            recipe = json.loads(json.dumps({field: getattr(weights["config"], field) for field in RECIPE_FIELDS}))
            assert ENTRIES[model_id]["recipe"] == recipe, model_id
    for model_id in EXPORTED_MODEL_IDS:
        fixture = fixture_of(model_id)
        assert fixture["model"] == model_id and fixture["generator"] == GENERATOR
        assert list(fixture["decoder"][0]["inputs"]) == ENTRIES[model_id]["decoder"]["inputs"]
        assert list(fixture["encoder"]["inputs"]) == ENTRIES[model_id]["encoder"]["inputs"]
        assert list(fixture["encoder"]["outputs"]) == ENTRIES[model_id]["encoder"]["outputs"]


@pytest.mark.parametrize("model_id", EXPORTED_MODEL_IDS)
def test_shipped_onnx_matches_the_pytorch_fixture(model_id):
    fixture, entry = fixture_of(model_id), ENTRIES[model_id]
    decoder = session(REPO / "public/models" / entry["decoder"]["file"])
    for case in fixture["decoder"]:
        out = decoder.run(["pose"], draw_inputs(case["inputs"], case["seed"]))[0].astype(np.float64)  # [B, T, D]
        expected = case["output"]
        assert list(out.shape) == expected["dims"] == [case["batch"], case["frames"], entry["pose_dim"]]
        every = expected["sample_every"]
        sampled = out[::SAMPLE_BATCH_EVERY, ::every].ravel()
        assert np.abs(sampled - expected["sampled"]).max() <= 1e-4, model_id
        dim = out.shape[-1]
        assert np.abs(out.sum(-1).ravel() - expected["frame_sums"]).max() <= 1e-4 * dim
        assert np.abs(np.abs(out).sum(-1).ravel() - expected["frame_abs_sums"]).max() <= 1e-4 * dim
    case = fixture["encoder"]
    encoder = session(REPO / "public/models" / entry["encoder"]["file"])
    codes = encoder.run(list(case["outputs"]), draw_inputs(case["inputs"], case["seed"], case["mean"], case["std"]))
    for code, (name, expected) in zip(codes, case["outputs"].items()):
        assert list(code.shape) == expected["dims"]
        assert np.abs(code.ravel() - expected["data"]).max() <= 1e-4, (model_id, name)


@pytest.mark.parametrize("model_id", EXPORTED_MODEL_IDS)
def test_fixtures_are_what_the_committed_weights_compute(model_id):
    saved = load_checkpoint(REPO / "checkpoints" / model_id / "weights.pt")
    torch.set_num_threads(1)
    again = model_fixture(model_from_checkpoint(saved).ae, saved["config"].kind, model_id)
    committed = fixture_of(model_id)
    assert again["encoder"]["inputs"] == committed["encoder"]["inputs"]
    assert (
        again["encoder"]["mean"] == committed["encoder"]["mean"]
        and again["encoder"]["std"] == committed["encoder"]["std"]
    )
    for mine, theirs in zip(again["decoder"], committed["decoder"]):
        assert mine["inputs"] == theirs["inputs"]
        for key in ("sampled", "frame_sums", "frame_abs_sums"):
            assert np.allclose(mine["output"][key], theirs["output"][key], rtol=1e-5, atol=1e-5), (model_id, key)
    for name, code in again["encoder"]["outputs"].items():
        assert np.allclose(code["data"], committed["encoder"]["outputs"][name]["data"], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("label", sorted(PAGE_CLASSIFIER_IDS))
def test_shipped_classifiers_match_their_weights(label):
    saved = load_checkpoint(REPO / "checkpoints" / PAGE_CLASSIFIER_IDS[label] / "weights.pt")
    dim, classes = saved["data"]["dim"], len(saved["data"][f"{label}s"])
    classifier = StyleClassifier(dim, classes, torch.zeros(dim), torch.ones(dim))
    classifier.load_state_dict(saved["model"])
    classifier.eval()
    mean, std = classifier.norm.mean.tolist(), classifier.norm.std.tolist()
    pose = fill("pose", [3, 51, dim], seed=21, mean=mean, std=std)
    with torch.no_grad():
        expected = torch.softmax(classifier(torch.from_numpy(pose)), dim=-1).numpy()
    entry = MANIFEST[f"{label}_classifier"]
    assert entry[f"{label}s"] == saved["data"][f"{label}s"] and entry["outputs"] == [f"{label}_probabilities"]
    got = session(REPO / "public/models" / entry["file"]).run(None, {"pose": pose})[0]
    assert got.shape == (3, classes) and np.abs(got - expected).max() <= 1e-5


@pytest.mark.parametrize("model_id", EXPORTED_MODEL_IDS)
def test_committed_atlas_holds_what_the_shipped_encoder_computes(model_id, real_cache):
    """The atlas's central codes (the explorer's "start from a clip") are the shipped ONNX
    encoder's codes of those windows, in inference mode: atlases exported while the encoder's
    BatchNorm was left in training mode held batch-statistics codes instead."""
    from training.data.dataset import load_cache
    from training.data.windows import WindowSet

    entry = ENTRIES[model_id]
    models = REPO / "public/models"
    header = json.loads((models / entry["atlas"]["file"]).read_text())
    rows, width = header["binary"]["blocks"][0]["rows"], header["code_dim"]
    atlas = np.fromfile(models / header["binary"]["file"], dtype="<f2")[: rows * width].reshape(rows, width)
    windows = WindowSet.from_cache(load_cache(real_cache), ("train", "val"))
    pick = np.arange(0, rows, 97)  # a spread of clips keeps the test quick
    ids, offsets = windows.central(header["window"])
    pose, _, style, _ = windows.gather(ids[pick], offsets[pick], header["window"])
    feed = {"pose": pose.numpy()}
    if "style" in entry["encoder"]["inputs"]:
        feed["style"] = (
            torch.nn.functional.one_hot(style, len(entry["styles"]))
            .float()[:, None]
            .expand(-1, header["window"], -1)
            .numpy()
        )
    central = np.concatenate(session(models / entry["encoder"]["file"]).run(None, feed), axis=-1)  # [clips, code_dim]
    assert np.allclose(atlas[pick], central, rtol=2e-3, atol=2e-3)  # float16 in the atlas
