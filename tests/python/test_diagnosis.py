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
