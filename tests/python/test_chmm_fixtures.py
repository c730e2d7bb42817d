"""Fixtures without dataset frames, and the scorer the browser test runs: clips drawn from the
shipped CHMM are classified as the content they were drawn from, `chmm-score` scores a BVH file
exactly as the pose vectors it encodes to, and the GP prior fixture is what the exported tables give."""

import json
import subprocess
import sys

import numpy as np

from conftest import REPO, assert_same_numbers
from training.chmm.em import score_all
from training.chmm.export import FRAME_STEP, clip_features, load_params, sample_clip
from training.chmm.sequences import pack
from training.data.bvh import parse_bvh
from training.data.pose import bvh_to_local, encode, read_pose_spec

MODEL = REPO / "public/chmm/chmm-d2.json"
SKELETON = REPO / "public/skeleton.json"


def test_a_clip_drawn_from_a_content_is_classified_as_that_content():
    doc = json.loads(MODEL.read_text())
    params, pca = load_params(doc)
    spec = read_pose_spec(SKELETON)
    for content, style, seed in (("walk", "normal", 11), ("raise-up-left-hand", "elderly", 12)):
        poses = sample_clip(params, pca, spec, doc["contents"].index(content), doc["styles"].index(style), 41, seed)
        assert poses.shape == (41, spec.dim) and np.isfinite(poses).all()
        scores = score_all(params, pack([clip_features(poses, pca, FRAME_STEP)]))[0]  # [C, S]
        assert doc["contents"][int(scores.max(1).argmax())] == content


def test_chmm_score_scores_a_bvh_file_and_its_pose_vectors_alike(tmp_path):
    bvh = REPO / "tests/fixtures/synthetic.bvh"
    poses, _ = encode(read_pose_spec(SKELETON), *bvh_to_local(parse_bvh(bvh.read_text(), bvh.name)))
    as_json = tmp_path / "poses.json"
    as_json.write_text(json.dumps({"frames": len(poses), "pose_dim": poses.shape[1], "poses": poses.ravel().tolist()}))
    done = subprocess.run(
        [sys.executable, "-m", "training", "chmm-score", str(bvh), str(as_json)],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    )
    from_bvh, from_json = json.loads(done.stdout)
    params, pca = load_params(json.loads(MODEL.read_text()))
    want = score_all(params, pack([clip_features(poses, pca, FRAME_STEP)]))[0]
    for out in (from_bvh, from_json):
        np.testing.assert_allclose(out["log_likelihood"], want.ravel(), rtol=1e-12)
        assert abs(sum(out["posterior"]) - 1) < 1e-12 and len(out["theta"]) == params.context_dim


def test_the_gp_prior_fixture_is_what_the_exported_tables_give(tmp_path):
    """tests/fixtures/ik_gp_golden.json is `ikprior --fixture-only` of public/ik: regenerated, it
    holds the same numbers (and so no dataset frame: its poses come from the tables). No optimiser
    runs here, only BLAS: the GP solves (K + σ²I)⁻¹ with a condition number up to ~M·1e6 = 1e8
    (IKPriorConfig.min_noise_ratio), so another CPU's kernels may move results by ~1e8 · 1e-16
    relative; rtol 1e-7 leaves 10× of that, and atol 1e-9 covers weights that come out as ~0."""
    from training.ik.prior import prior_id, read_prior, write_golden

    priors = [read_prior(REPO / "public/ik" / f"{prior_id(m)}.json") for m in (10, 100)]
    path = write_golden(priors, read_pose_spec(SKELETON), tmp_path / "ik_gp_golden.json")
    assert_same_numbers(
        json.loads(path.read_text()),
        json.loads((REPO / "tests/fixtures/ik_gp_golden.json").read_text()),
        1e-7,
        1e-9,
        "ik_gp_golden.json",
    )
