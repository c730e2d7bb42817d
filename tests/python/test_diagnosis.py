"""training/eval/diagnosis.py on known answers: a frame in the training poses' span comes back
from its principal components, and optimising codes with the decoder frozen never makes the
decoder's own loss worse."""

import numpy as np
import torch

from conftest import REPO
from training.data.dataset import load_cache
from training.data.windows import WindowSet
from training.eval import diagnosis as DG
from training.eval.suite import TEST_STRIDE, candidate, full_windows
from training.models.drive import condition, encode
from training.models.model import hold


def test_the_span_of_every_component_rebuilds_a_window_and_fewer_components_do_worse(real_cache, monkeypatch):
    cache = load_cache(real_cache)
    test = full_windows(WindowSet.from_clips(cache, cache.split("test")), TEST_STRIDE, limit=6).poses
    every = cache.spec.dim - DG.ROTATION_START
    monkeypatch.setattr(DG, "PCA_COMPONENTS", (5, 20, every))
    span = DG.pose_span(cache, {"test": test}, DG.DiagnosisSizes(pca_frames=3000))["test"]
    assert span[str(every)] < 1e-6  # every direction: the frame itself
    assert span["5"] > span["20"] > span[str(every)]


def test_optimised_codes_decode_no_worse_under_the_decoders_loss(real_cache):
    cache = load_cache(real_cache)
    ae = candidate("sae", REPO / "checkpoints/sae/weights.pt", cache).ae
    windows = full_windows(WindowSet.from_clips(cache, cache.split("test")), TEST_STRIDE, limit=4).poses
    styles = np.zeros(len(windows), dtype=np.int64)
    codes, *style_code = encode(ae, windows, styles)
    cond = condition(ae, styles, *style_code)
    ae.requires_grad_(False)
    better = DG.optimise_codes(ae, windows, codes, cond, steps=20, lr=0.01)
    target = ae.norm.normalize(torch.from_numpy(windows).float())

    def loss(z: np.ndarray) -> float:
        with torch.no_grad():
            return float(((ae.decode_normalized(hold(torch.from_numpy(z), windows.shape[1])) - target) ** 2).mean())

    assert better.shape == codes.shape and loss(better) < loss(codes)


class _Reads:
    """A stand-in content judge: calls every window content `label`."""

    def __init__(self, label: int):
        self.label = label


def test_the_judges_on_walks_count_every_walk_window_by_label_and_leave_other_clips_out(monkeypatch):
    """judges_on_walks on known labels: the walks (performers.is_walk) alone, each calibration's
    windows counted by label, the walk share 1 for a judge that calls everything a walk."""
    from types import SimpleNamespace

    from training.eval import performers as P
    from training.eval import transfer as T

    rng = np.random.default_rng(0)
    dim = 67

    def poses(n: int) -> np.ndarray:  # [n, D]: root height 90 cm, small rotations
        return np.concatenate([np.full((n, 1), 90.0), rng.normal(scale=0.1, size=(n, dim - 1))], axis=1)

    top = "other-performers"
    clips = [
        P.PerformerClip(f"{top}/cmu-on-cc-rig/007_01.bvh", "cmu-on-cc-rig", "007", 80, 30.0, poses(80)),  # a walk
        P.PerformerClip(f"{top}/cmu-on-cc-rig/007_02.bvh", "cmu-on-cc-rig", "007", 60, 30.0, poses(60)),  # a walk
        P.PerformerClip(f"{top}/reactidle/acted_001_acted.bvh", "reactidle", "001", 90, 30.0, poses(90)),  # not
    ]
    contents = ["walk", "run", "wave-left-hand"]
    monkeypatch.setattr(T, "labels", lambda judge, windows: np.full(len(windows), judge.label))
    judges = {"a": SimpleNamespace(content=_Reads(0)), "b": SimpleNamespace(content=_Reads(2))}
    out = DG.judges_on_walks(judges, contents, clips, window=51, stride=10)
    assert out["clips"] == [c.name for c in clips[:2]]
    assert set(out["calibrations"]) == {str(s) for s in DG.CALIBRATIONS}
    expected = len(P.clip_windows(clips[:2], 51, 10)[1])
    for row in out["calibrations"].values():
        assert row["windows"] == expected
        assert row["judges"]["a"] == {
            "walk_share": {"value": 1.0, "low": 1.0, "high": 1.0},
            "read_as": {"walk": expected},
        }
        assert row["judges"]["b"]["walk_share"]["value"] == 0.0 and row["judges"]["b"]["read_as"] == {
            "wave-left-hand": expected
        }
