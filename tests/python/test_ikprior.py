"""The IK pose prior (training/ik/prior.py): math, export, and the committed tables/fixture."""

import json
from pathlib import Path

import numpy as np
import pytest

from training.data.pose import PoseSpec, decode, forward_kinematics
from training.data.quat import quat_inv, quat_rotate
from training.data.skeleton import EFFECTOR_NAMES
from training.ik import prior as ik

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def spec(dataset_skeleton):
    reference = np.zeros((len(dataset_skeleton.names), 4))
    reference[:, 0] = 1.0
    reference[1] = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]  # any unit quaternions will do
    return PoseSpec(dataset_skeleton, reference)


def synthetic_thetas(n=3000, seed=0):
    """Three well-separated Gaussian blobs of poses [n, 60]."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(scale=0.4, size=(3, 60))
    labels = rng.integers(0, 3, size=n)
    scales = rng.uniform(0.02, 0.1, size=60)
    return centres[labels] + rng.normal(size=(n, 60)) * scales


@pytest.fixture(scope="module")
def tiny_prior(spec):
    config = ik.IKPriorConfig(clusters=(3,), kmeans_iter=50)
    return ik.fit_prior(synthetic_thetas(), spec, 3, config, log=lambda *_: None)


def test_effector_positions_are_the_hips_frame_of_full_fk(spec):
    rng = np.random.default_rng(1)
    poses = rng.normal(scale=0.3, size=(4, spec.dim))
    poses[:, 0] = 90.0
    rotations, translations = decode(spec, poses, np.array([10.0, -5.0, 0.7]))
    _, positions = forward_kinematics(spec.skeleton.parents, rotations, translations)
    hips = spec.hips
    effectors = [spec.skeleton.index(n) for n in EFFECTOR_NAMES]
    local = quat_rotate(quat_inv(rotations[:, hips])[:, None], positions[:, effectors] - positions[:, hips, None])
    assert np.allclose(ik.effector_positions(spec, poses[:, 7:]), local.reshape(4, 15), atol=1e-9)


def test_mask_rows():
    assert ik.mask_rows(0).tolist() == []
    assert ik.mask_rows(0b00001).tolist() == [0, 1, 2]
    assert ik.mask_rows(0b10010).tolist() == [3, 4, 5, 12, 13, 14]
    assert len(ik.mask_rows(ik.FULL_MASK)) == 15


def test_cluster_covariances_are_regularised_spd():
    theta = synthetic_thetas(600)
    theta[:, 5] = 0.0  # a coordinate that never moves: its sample variance is 0
    labels = np.arange(len(theta)) % 4
    _means, cov, counts = ik.cluster_gaussians(theta, labels, 4, kappa=61.0, epsilon=1e-4)
    assert cov.shape == (4, 60, 60) and counts.sum() == 600
    assert np.allclose(cov, cov.transpose(0, 2, 1))
    assert np.linalg.eigvalsh(cov).min() >= 1e-4 - 1e-12  # ε floor, even for the frozen coordinate


def test_tiny_run_interpolates_and_stays_spd(tiny_prior):
    prior = tiny_prior
    assert prior.means.shape == (3, 60) and prior.centroid_effectors.shape == (3, 15)
    assert prior.alpha_full.shape == (3, 63) and prior.hyper.shape == (32, 3)
    assert (prior.hyper[1:] > 0).all()
    rng = np.random.default_rng(2)
    for mask in (ik.FULL_MASK, 0b00110, 0b10000, 0):
        alpha = ik.alpha_for_mask(prior, mask)
        for _ in range(50):
            target = prior.centroid_effectors[rng.integers(3)] + rng.normal(scale=rng.choice([0.1, 10.0, 1e4]), size=15)
            mean, weights = ik.predict(prior, target, mask, alpha)
            assert np.isfinite(mean).all()
            assert (weights >= 0).all() and abs(weights.sum() - 1) < 1e-12
            cov = ik.covariance(prior, weights)
            assert np.allclose(cov, cov.T)
            assert np.linalg.eigvalsh(cov).min() > 0.99e-4
            assert np.isfinite(ik.log_density(mean, mean, cov))
    # at a centroid, μ* is close to that cluster's mean (the GP nearly interpolates)
    mean, weights = ik.predict(prior, prior.centroid_effectors[0], ik.FULL_MASK)
    assert np.abs(mean - prior.means[0]).max() < 0.5 * np.abs(prior.means[0]).max()
    assert weights.argmax() == 0


def test_far_targets_fall_back_to_the_cluster_shares(tiny_prior):
    mean, weights = ik.predict(tiny_prior, np.full(15, 1e6), ik.FULL_MASK)
    assert np.allclose(mean, 0.0)  # zero-mean GP: the reference (training-mean) rotations
    assert np.allclose(weights, tiny_prior.counts / tiny_prior.counts.sum())


def test_mixture_weights_clip_floor_and_renormalise():
    counts = np.array([1.0, 1.0, 1.0, 1.0])
    w = ik.mixture_weights(np.array([0.6, -0.2, 0.4, 0.01]), counts)  # 0.01 < 3 % of 0.6: dropped
    assert np.allclose(w, [0.6, 0.0, 0.4, 0.0])
    assert np.allclose(ik.mixture_weights(np.array([-1.0, -2.0, 0.0, 0.0]), counts), 0.25)


def test_export_round_trip_and_manifest(tiny_prior, tmp_path):
    public = tmp_path / "public"
    header_path, bin_path, entry = ik.write_prior(tiny_prior, public / "ik", ik.IKPriorConfig(), "synthetic")
    manifest_path = ik.register_priors(public, [entry])
    manifest = json.loads(manifest_path.read_text())
    [registered] = manifest["ik_priors"]
    assert registered["id"] == "gp-3" and registered["clusters"] == 3
    from training.export.publish import sha256_of

    for f in registered["files"]:
        assert sha256_of((public / "models" / f["file"]).resolve()) == f["sha256"]
    header = json.loads(header_path.read_text())
    assert header["bytes"] == bin_path.stat().st_size
    assert all(t["offset"] % 8 == 0 for t in header["tables"])
    back = ik.read_prior(header_path)
    for name in ("counts", "centroid_effectors", "means", "hyper", "alpha_full"):
        assert np.array_equal(getattr(back, name), getattr(tiny_prior, name)), name
    assert np.abs(back.covariances - tiny_prior.covariances).max() < 1e-6  # stored as float32
    assert np.linalg.eigvalsh(back.covariances).min() > 0.99e-4
    ik.register_priors(public, [entry])  # re-registering replaces, not duplicates
    assert len(json.loads(manifest_path.read_text())["ik_priors"]) == 1


def posterior_mean_and_weights(
    header: dict, prior: ik.IKPrior, target: np.ndarray, mask: int
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 5.9 written out from the kernel formula, independently of ik.predict: μ* = k*ᵀ (K + σ²I)⁻¹ M,
    and the mixture weights the header documents (smoother weights (K + σ²I)⁻¹ k* clipped at 0,
    normalised, those below weight_floor × the largest dropped, renormalised; training shares
    when none is positive)."""
    rows = [3 * i + k for i, _ in enumerate(header["effectors"]) if mask >> i & 1 for k in range(3)]
    length, amplitude, noise = prior.hyper[mask]
    e = prior.centroid_effectors[:, rows]  # [M, |S|]

    def kernel(a, b):
        return amplitude**2 * np.exp(-((a[:, None] - b[None]) ** 2).sum(-1) / (2 * length**2))

    gram = kernel(e, e) + noise**2 * np.eye(prior.clusters)  # K + σ²I
    k_star = kernel(e, target[None, rows])[:, 0]  # [M]
    smoother = np.linalg.solve(gram, k_star)  # (K + σ²I)⁻¹ k*, K symmetric
    w = np.clip(smoother, 0.0, None)
    w = w / w.sum() if w.sum() > 0 else prior.counts / prior.counts.sum()
    w[w < header["weight_floor"] * w.max()] = 0.0
    return smoother @ prior.means, w / w.sum()


def test_committed_fixture_matches_the_gp_posterior_of_the_committed_tables():
    golden = json.loads((REPO / "tests/fixtures/ik_gp_golden.json").read_text())
    manifest = json.loads((REPO / "public/models/manifest.json").read_text())
    from training.export.publish import sha256_of

    assert {p["id"] for p in manifest["ik_priors"]} == {"gp-10", "gp-100"}
    for entry in manifest["ik_priors"]:
        for f in entry["files"]:
            assert sha256_of((REPO / "public/models" / f["file"]).resolve()) == f["sha256"], f["file"]
    ids = {c["prior"] for c in golden["cases"]}
    headers = {p: json.loads((REPO / f"public/ik/{p}.json").read_text()) for p in ids}
    priors = {p: ik.read_prior(REPO / f"public/ik/{p}.json") for p in ids}
    assert len(golden["cases"]) == len(ids) * len(golden["masks"]) * 5
    for case in golden["cases"]:
        prior, header = priors[case["prior"]], headers[case["prior"]]
        mean, weights = posterior_mean_and_weights(header, prior, np.array(case["target"]), case["mask"])
        assert np.abs(mean - case["mean"]).max() < 1e-10, (case["prior"], case["mask"])
        assert np.abs(weights - case["weights"]).max() < 1e-10, (case["prior"], case["mask"])
        if "covariance" in case:
            covariance = np.einsum("m,mab->ab", weights, prior.covariances)  # Σ* = Σⱼ w̃ⱼ Σʲ
            assert np.abs(covariance - case["covariance"]).max() < 1e-10
            theta = np.array(case["theta"]) - mean
            _, logdet = np.linalg.slogdet(covariance)
            expected = -0.5 * (theta @ np.linalg.solve(covariance, theta) + logdet + len(theta) * np.log(2 * np.pi))
            assert abs(expected - case["log_density"]) < 1e-6


def test_refit_reproduces_what_the_committed_gp10_tables_do(real_cache, tmp_path):
    """Refit through k-means and L-BFGS-B, whose last bits differ from one CPU's BLAS kernels to
    another's: μ*, Σ* and log N(θ | μ*, Σ*) at the golden targets agree within 10 × the spread
    measured across thread counts and OPENBLAS_CORETYPE settings (docs/results/gp-refit-spread.json,
    written by tests/python/gp_refit.py), and the clusters by an adjusted Rand index ≥ 0.99."""
    from gp_refit import QUANTITIES, SPREAD_FILE, compare, refit
    from training.data.dataset import load_cache

    measured = json.loads(SPREAD_FILE.read_text())["spread"]
    golden = json.loads((REPO / "tests/fixtures/ik_gp_golden.json").read_text())
    differences = compare(
        ik.read_prior(REPO / "public/ik/gp-10.json"),
        refit(real_cache, tmp_path),
        golden,
        ik.training_thetas(load_cache(real_cache)),
    )
    for quantity in QUANTITIES:
        # The floor keeps a tolerance when every setting happened to agree to the last bit here.
        tolerance = 10 * max(measured[quantity], SPREAD_FLOOR[quantity])
        assert differences[quantity] <= tolerance, (quantity, differences[quantity], tolerance)
    assert differences["adjusted_rand_index"] >= 0.99


# Float64 rounding of each quantity's size (rad, rad², nats ~1e2) times a few hundred operations.
SPREAD_FLOOR = {"mean": 1e-12, "covariance": 1e-14, "log_density": 1e-10}
