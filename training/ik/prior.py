"""Learned pose prior for inverse kinematics (thesis ch. 5, §5.3.1–5.3.2; docs/architecture.md,
"Where the thesis lives"; the method in full: web/src/ik/README.md).

Offline (this module, `python -m training ikprior`):

  θ [N, 60]  = pose[:, 7:67] of every training-split frame (root excluded, §5.3.1)
  k-means    → M clusters (M = 10 and 100), Gaussian N(μʲ, Σʲ) per cluster
  eʲ [M, 15] = origins of Head, Hand_L, Hand_R, Foot_L, Foot_R of the centroid pose μʲ, in
               the Hips frame (FK with the Hips at the origin, world rotation identity)
  GP         : RBF kernel on e (any subset of the 5 effectors), hyperparameters by
               marginal likelihood, one set per subset of pinned effectors

Online (web/src/ik/prior.ts; `predict` below is the reference it is tested against):

  w(e*) = (K_S + σ²I)⁻¹ k*_S                 the GP's smoother weights [M] for the pinned subset S
  μ*    = Mᵀ w = k*ᵀ (K + σ²I)⁻¹ M            eq. 5.9 exactly (zero-mean GP, eq. 5.7)
  w̃     = max(w, 0) / Σ max(w, 0)            (entries below 3 % of the largest dropped, renormalised)
  Σ*    = Σⱼ w̃ⱼ Σʲ                           eq. 5.9 with the same weights, clipped

Eq. 5.9's elementwise Σ*_ab = k*ᵀ(K + σ²I)⁻¹ S_ab is Σⱼ wⱼ Σʲ: a weighted sum of the
cluster covariances with the smoother weights w. Those can be negative, so that sum need
not be positive definite. Clipping them at 0 and renormalising makes Σ* a convex
combination of SPD matrices, each ⪰ εI, so Σ* ⪰ εI for every target — SPD by
construction, with no eigen-decomposition online. Where w has no negative entries and sums
to 1 this is eq. 5.9 unchanged. θ = 0 is the reference (training-mean) rotation of every
joint, so the zero-mean GP falls back to the mean pose far from the data.

(An alternative kept out: a shared eigenbasis U with GP-interpolated log-variances,
Σ* = U diag(s*) Uᵀ. It is cheaper per iteration but loses each cluster's own correlations:
on 3,000 test frames its mean log-likelihood log N(θ | μ*(e), Σ*(e)) was 147 / 161 nats
for M = 10 / 100 against 160 / 170 for the clipped mixture.)

Covariance regulariser (documented in the header of every exported prior):
  Σʲ = (nʲ Sʲ + κ S_pool) / (nʲ + κ) + ε I
with Sʲ the cluster's sample covariance, S_pool the pooled within-cluster covariance,
κ = 61 (one pseudo-observation per dimension + 1: small clusters borrow shape from the
pool) and ε = 1e-4 rad² (a 0.01 rad standard-deviation floor: several coordinates, e.g.
the knees' twist, have sample variances near 1e-10 and would otherwise make Σʲ singular).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..data.dataset import Cache
from ..data.pose import ROOT_FEATURES, PoseSpec, forward_kinematics
from ..data.quat import quat_exp, quat_mul
from ..data.skeleton import EFFECTOR_NAMES, HIPS_NAME
from ..errors import MotionLabError
from ..jsonio import write_json

PRIOR_FORMAT = "motion-lab-ik-prior"
PRIOR_VERSION = 1
NUM_EFFECTORS = len(EFFECTOR_NAMES)
NUM_MASKS = 1 << NUM_EFFECTORS  # bit i set ⇔ EFFECTOR_NAMES[i] pinned
FULL_MASK = NUM_MASKS - 1
# Mixture weights below this fraction of the largest are dropped (then renormalised): on
# 2,000 validation frames the mean log N(θ | μ*, Σ*) moved by < 0.5 nats (M = 10: −0.4,
# M = 100: +0.3) against a 1e-3 absolute floor, while the clusters summed per frame fell
# from 5.3 to 3.2 (M = 10) and from 46 to 27 (M = 100): Σ* is MGIK's per-frame cost.
WEIGHT_FLOOR = 0.03


class PriorError(MotionLabError):
    pass


@dataclass
class IKPriorConfig:
    clusters: tuple[int, ...] = (10, 100)  # thesis §5.4: MGIK10 and MGIK100
    seed: int = 2018
    kappa: float = 61.0  # shrinkage pseudo-count towards the pooled covariance
    epsilon: float = 1e-4  # rad², added to every covariance's diagonal
    kmeans_iter: int = 100
    min_noise_ratio: float = 1e-3  # σ_n ≥ 1e-3 σ_f keeps K + σ²I's condition number ≤ ~M·1e6


@dataclass
class IKPrior:
    """Everything the online part needs, in the exported tables' shapes."""

    clusters: int
    counts: np.ndarray  # [M] training frames per cluster
    centroid_effectors: np.ndarray  # [M, 15] eʲ, cm, Hips frame
    means: np.ndarray  # [M, 60] μʲ, rad
    covariances: np.ndarray  # [M, 60, 60] Σʲ, rad² (exported as the packed upper triangle)
    hyper: np.ndarray  # [32, 3] (length cm, amplitude rad, noise rad) per pinned-effector mask
    alpha_full: np.ndarray  # [M, 60 + M] (K + σ²I)⁻¹ [M | I] with all 5 effectors pinned
    stats: dict = field(default_factory=dict)

    @property
    def dim(self) -> int:
        return self.means.shape[1]

    @property
    def outputs(self) -> np.ndarray:
        """[M, 60 + M] GP targets: the cluster means, and the identity whose solve is the
        smoother matrix (K + σ²I)⁻¹ (the weights w = (K + σ²I)⁻¹ k* for Σ*)."""
        return np.concatenate([self.means, np.eye(self.clusters)], axis=1)


# ----------------------------------------------------------------------------- data


def training_thetas(cache: Cache) -> np.ndarray:
    """θ [N, 60] float64 of every training-split frame."""
    parts = [np.asarray(cache.clip_poses(c), dtype=np.float64)[:, ROOT_FEATURES:] for c in cache.split("train")]
    return np.concatenate(parts, axis=0)


def effector_positions(spec: PoseSpec, theta: np.ndarray) -> np.ndarray:
    """θ [N, 60] → effector origins [N, 15] in the Hips frame (cm): FK with the Hips at the
    origin and world rotation identity. The same math as web/src/ik/chain.ts."""
    skeleton = spec.skeleton
    n, joints = theta.shape[0], len(skeleton.names)
    rotations = np.zeros((n, joints, 4))
    rotations[..., 0] = 1.0
    rot = spec.rotating
    rotations[:, rot] = quat_mul(spec.reference[rot], quat_exp(theta.reshape(n, len(rot), 3)))  # [N, 20, 4]
    translations = np.broadcast_to(skeleton.offsets, (n, joints, 3)).copy()
    translations[:, : spec.hips + 1] = 0.0  # joint_Root and Hips at the origin
    _, positions = forward_kinematics(skeleton.parents, rotations, translations)
    effectors = [skeleton.index(name) for name in EFFECTOR_NAMES]
    return positions[:, effectors].reshape(n, 3 * NUM_EFFECTORS)


def mask_rows(mask: int) -> np.ndarray:
    """Rows of the 15-vector e that a pinned-effector mask selects."""
    return np.array([3 * i + k for i in range(NUM_EFFECTORS) if mask >> i & 1 for k in range(3)], dtype=np.int64)


# ----------------------------------------------------------------------------- clusters


def fit_clusters(theta: np.ndarray, clusters: int, seed: int, max_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """k-means (k-means++ init, seeded) → labels [N], centroids [M, 60]."""
    from sklearn.cluster import KMeans
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):  # modest CPU: one core, deterministic
        km = KMeans(n_clusters=clusters, n_init=1, max_iter=max_iter, random_state=seed, algorithm="lloyd")
        labels = km.fit_predict(theta)
    return labels, km.cluster_centers_


def cluster_gaussians(
    theta: np.ndarray, labels: np.ndarray, clusters: int, kappa: float, epsilon: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Means [M, 60], regularised covariances [M, 60, 60] and counts [M] (the regulariser
    is in the module docstring)."""
    dim = theta.shape[1]
    means = np.zeros((clusters, dim))
    scatter = np.zeros((clusters, dim, dim))
    counts = np.bincount(labels, minlength=clusters)
    for j in range(clusters):
        x = theta[labels == j]
        means[j] = x.mean(axis=0)
        d = x - means[j]
        scatter[j] = d.T @ d
    pooled = scatter.sum(axis=0) / counts.sum()  # [60, 60] within-cluster covariance
    sample = scatter / np.maximum(counts - 1, 1)[:, None, None]
    covariances = (counts[:, None, None] * sample + kappa * pooled) / (counts + kappa)[:, None, None]
    covariances += epsilon * np.eye(dim)
    return means, covariances, counts


# ----------------------------------------------------------------------------- GP


def rbf_kernel(a: np.ndarray, b: np.ndarray, length: float, amplitude: float) -> np.ndarray:
    """k(a, b) = amplitude² exp(−|a − b|² / (2 length²)) for a [P, d], b [Q, d] → [P, Q]."""
    d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=-1)
    return amplitude * amplitude * np.exp(-0.5 * d2 / (length * length))


def negative_log_marginal(log_params: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    """−log p(Y | X) of independent zero-mean GPs with one shared kernel, summed over the
    columns of y [M, P] (eq. 5.7's f for every coordinate of μ)."""
    length, amplitude, noise = np.exp(log_params)
    m = x.shape[0]
    k = rbf_kernel(x, x, length, amplitude) + noise * noise * np.eye(m)
    try:
        chol = np.linalg.cholesky(k)
    except np.linalg.LinAlgError:
        return 1e30
    z = np.linalg.solve(chol, y)  # [M, P]
    p = y.shape[1]
    return float(0.5 * (z * z).sum() + p * np.log(np.diag(chol)).sum() + 0.5 * m * p * np.log(2 * np.pi))


def fit_hyperparameters(x: np.ndarray, y: np.ndarray, min_noise_ratio: float) -> np.ndarray:
    """(length, amplitude, noise) maximising the marginal likelihood of targets y [M, P]
    at inputs x [M, d] (L-BFGS-B on log parameters from three starting lengths; the best
    optimum wins; noise is held ≥ min_noise_ratio · amplitude)."""
    from scipy.optimize import minimize

    scale = float(np.sqrt((y * y).mean()))
    dist = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1))
    median = float(np.median(dist[dist > 0]))
    floor = np.log(min_noise_ratio)

    def objective(p: np.ndarray) -> float:
        return negative_log_marginal(np.array([p[0], p[1], max(p[2], p[1] + floor)]), x, y)

    bounds = [
        (np.log(median * 1e-2), np.log(median * 1e2)),
        (np.log(scale * 1e-2), np.log(scale * 1e2)),
        (np.log(scale * 1e-4), np.log(scale * 1e1)),
    ]
    starts = (np.log([median * factor, scale, 0.1 * scale]) for factor in (0.5, 1.0, 2.0))
    best = min((minimize(objective, x0, method="L-BFGS-B", bounds=bounds) for x0 in starts), key=lambda r: r.fun)
    length, amplitude, noise = np.exp(best.x)
    return np.array([length, amplitude, max(noise, amplitude * min_noise_ratio)])


def gp_alpha(x: np.ndarray, y: np.ndarray, hyper: np.ndarray) -> np.ndarray:
    """(K + σ²I)⁻¹ y for inputs x [M, d], targets y [M, P] (Cholesky, as the TS side)."""
    length, amplitude, noise = hyper
    k = rbf_kernel(x, x, length, amplitude) + noise * noise * np.eye(x.shape[0])
    chol = np.linalg.cholesky(k)
    return np.linalg.solve(chol.T, np.linalg.solve(chol, y))


def fit_prior(theta: np.ndarray, spec: PoseSpec, clusters: int, config: IKPriorConfig, log=print) -> IKPrior:
    start = time.time()
    labels, _ = fit_clusters(theta, clusters, config.seed, config.kmeans_iter)
    means, covariances, counts = cluster_gaussians(theta, labels, clusters, config.kappa, config.epsilon)
    effectors = effector_positions(spec, means)  # [M, 15] eʲ of the centroid poses
    log(f"  M={clusters}: k-means {time.time() - start:.1f} s, cluster sizes {counts.min()}…{counts.max()}")
    hyper = np.zeros((NUM_MASKS, 3))
    for mask in range(1, NUM_MASKS):
        hyper[mask] = fit_hyperparameters(effectors[:, mask_rows(mask)], means, config.min_noise_ratio)
    hyper[0] = hyper[FULL_MASK]  # nothing pinned: the kernel is a constant and its length unused
    prior = IKPrior(
        clusters,
        counts.astype(np.float64),
        effectors,
        means,
        covariances,
        hyper,
        np.zeros((clusters, means.shape[1] + clusters)),
    )
    prior.alpha_full = gp_alpha(effectors, prior.outputs, hyper[FULL_MASK])
    prior.stats = {
        "fit_seconds": round(time.time() - start, 1),
        "training_frames": int(theta.shape[0]),
        "min_covariance_eigenvalue": float(np.linalg.eigvalsh(covariances).min()),
    }
    length, amplitude, noise = hyper[FULL_MASK]
    log(f"  M={clusters}: GP (5 effectors) length {length:.1f} cm, amplitude {amplitude:.3f}, noise {noise:.4f}")
    return prior


# ----------------------------------------------------------------------------- online reference


def alpha_for_mask(prior: IKPrior, mask: int) -> np.ndarray:
    """(K_S + σ_S²I)⁻¹ [M | I] for the pinned subset S (the web side rebuilds the same)."""
    if mask == FULL_MASK:
        return prior.alpha_full
    return gp_alpha(prior.centroid_effectors[:, mask_rows(mask)], prior.outputs, prior.hyper[mask])


def mixture_weights(raw: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Smoother weights w [M] → w̃: negatives clipped, normalised, entries below
    WEIGHT_FLOOR × the largest dropped, renormalised. With no positive weight left (a target so far from every
    centroid that k* underflows) the clusters' share of the training frames is used."""
    w = np.maximum(raw, 0.0)
    total = w.sum()
    if not total > 0.0:
        w, total = counts.astype(np.float64), float(counts.sum())
    w = w / total
    w = np.where(w < WEIGHT_FLOOR * w.max(), 0.0, w)
    return w / w.sum()


def predict(
    prior: IKPrior, target: np.ndarray, mask: int, alpha: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """μ* [60] and mixture weights w̃ [M] (Σ* = Σⱼ w̃ⱼ Σʲ) for effector targets [15] in the
    Hips frame; only the rows of pinned effectors are read."""
    alpha = alpha_for_mask(prior, mask) if alpha is None else alpha
    rows = mask_rows(mask)
    length, amplitude, _ = prior.hyper[mask]
    d2 = ((prior.centroid_effectors[:, rows] - target[rows]) ** 2).sum(axis=1)
    k = amplitude * amplitude * np.exp(-0.5 * d2 / (length * length))  # [M] k*
    out = k @ alpha  # [60 + M]
    return out[: prior.dim], mixture_weights(out[prior.dim :], prior.counts)


def covariance(prior: IKPrior, weights: np.ndarray) -> np.ndarray:
    """Σ* = Σⱼ w̃ⱼ Σʲ [60, 60]."""
    return np.einsum("m,mab->ab", weights, prior.covariances)


def log_density(theta: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> float:
    """log N(θ | μ*, Σ*)."""
    chol = np.linalg.cholesky(cov)
    z = np.linalg.solve(chol, theta - mean)
    return float(-0.5 * z @ z - np.log(np.diag(chol)).sum() - 0.5 * len(theta) * np.log(2 * np.pi))


# ----------------------------------------------------------------------------- export

# name → dtype of each table in the .bin, in file order. Float32 for the bulky
# covariances (their smallest eigenvalue, ε = 1e-4, is ~1e3 times the rounding error, so
# they stay SPD); float64 for the GP tables, whose accuracy the prediction relies on.
# Both languages compute from the stored values in float64, so they agree to ~1e-12.
TABLES = {
    "counts": "<f8",
    "centroid_effectors": "<f8",
    "means": "<f8",
    "covariances_packed": "<f4",
    "hyper": "<f8",
    "alpha_full": "<f8",
}


def pack_upper(covariances: np.ndarray) -> np.ndarray:
    """[M, n, n] → [M, n(n+1)/2], the upper triangle row by row (a00 a01 … a0n a11 …)."""
    rows, cols = np.triu_indices(covariances.shape[-1])
    return covariances[:, rows, cols]


def unpack_upper(packed: np.ndarray, dim: int) -> np.ndarray:
    rows, cols = np.triu_indices(dim)
    out = np.zeros((packed.shape[0], dim, dim))
    out[:, rows, cols] = packed
    out[:, cols, rows] = packed
    return out


def prior_id(clusters: int) -> str:
    return f"gp-{clusters}"


def write_prior(prior: IKPrior, out_dir: Path, config: IKPriorConfig, source: str) -> tuple[Path, Path, dict]:
    """public/ik/gp-<M>.bin (the tables back to back, little-endian) and gp-<M>.json (their
    layout and meaning); returns the paths and the manifest entry."""
    from ..export.publish import ATTRIBUTION, sha256_of

    out_dir.mkdir(parents=True, exist_ok=True)
    name = prior_id(prior.clusters)
    values = {
        "counts": prior.counts,
        "centroid_effectors": prior.centroid_effectors,
        "means": prior.means,
        "covariances_packed": pack_upper(prior.covariances),
        "hyper": prior.hyper,
        "alpha_full": prior.alpha_full,
    }
    layout, blob = [], bytearray()
    for table, dtype in TABLES.items():
        array = np.ascontiguousarray(values[table], dtype=dtype)
        layout.append(
            {
                "name": table,
                "dtype": "float32" if dtype == "<f4" else "float64",
                "shape": list(array.shape),
                "offset": len(blob),
            }
        )
        blob += array.tobytes()
        blob += b"\0" * ((-len(blob)) % 8)  # 8-byte alignment: a typed-array view can start at every table
    bin_path = out_dir / f"{name}.bin"
    bin_path.write_bytes(bytes(blob))
    length, amplitude, noise = (float(v) for v in prior.hyper[FULL_MASK])
    header = {
        "format": PRIOR_FORMAT,
        "version": PRIOR_VERSION,
        "id": name,
        "clusters": prior.clusters,
        "dim": prior.dim,
        "theta": "pose[7:67]: exp-maps of the 20 joints below Hips, relative to their references",
        "effectors": list(EFFECTOR_NAMES),
        "effector_frame": f"{HIPS_NAME}: origin at the Hips, the Hips' world rotation removed",
        "units": {"length": "cm", "angle": "rad"},
        "mask": "bit i set <=> effectors[i] pinned; hyper[mask] holds that subset's kernel parameters",
        "kernel": {
            "type": "rbf",
            "formula": "amplitude^2 exp(-|e_S - e'_S|^2 / (2 length^2)), plus noise^2 on K's diagonal",
            "full": {"length": length, "amplitude": amplitude, "noise": noise},
            "fitted": "per mask, maximising the GP marginal likelihood of the cluster means",
        },
        "prediction": {
            "alpha": "(K_S + noise^2 I)^-1 [means | I]; alpha_full is the 5-effector case, other masks rebuild it",
            "mean": "mu* = alpha[:, :dim]^T k*  (thesis eq. 5.9)",
            "weights": f"w = alpha[:, dim:]^T k*; clip at 0, normalise, drop those < {WEIGHT_FLOOR} x the largest, "
            "renormalise "
            "(no positive weight: counts / sum(counts))",
            "covariance": "Sigma* = sum_j w_j Sigma_j, a convex combination of SPD matrices",
        },
        "regulariser": {
            "formula": "Sigma_j = (n_j S_j + kappa S_pool) / (n_j + kappa) + epsilon I",
            "kappa": config.kappa,
            "epsilon": config.epsilon,
        },
        "kmeans": {"seed": config.seed, "init": "k-means++", "max_iter": config.kmeans_iter},
        "weight_floor": WEIGHT_FLOOR,
        "weight_floor_relative_to": "the largest weight",
        "byte_order": "little",
        "file": bin_path.name,
        "bytes": bin_path.stat().st_size,
        "tables": layout,
        "stats": prior.stats,
        "source": source,
        "attribution": ATTRIBUTION,
    }
    header_path = out_dir / f"{name}.json"
    write_json(header_path, header, indent=1)
    entry = {
        "id": name,
        "clusters": prior.clusters,
        "header": f"../ik/{header_path.name}",
        "files": [
            {"file": f"../ik/{header_path.name}", "sha256": sha256_of(header_path)},
            {"file": f"../ik/{bin_path.name}", "sha256": sha256_of(bin_path)},
        ],
        "effectors": list(EFFECTOR_NAMES),
        "kernel": {"type": "rbf", "length": length, "amplitude": amplitude, "noise": noise},
        "attribution": f"Fitted on the training split of {ATTRIBUTION['dataset']} ({ATTRIBUTION['license']}); "
        "the same terms apply.",
    }
    return header_path, bin_path, entry


def read_prior(header_path: Path) -> IKPrior:
    """The exported tables back as an IKPrior, with the rounding the web app sees."""
    header = json.loads(header_path.read_text())
    if header.get("format") != PRIOR_FORMAT or header.get("version") != PRIOR_VERSION:
        raise PriorError(f"{header_path}: not a {PRIOR_FORMAT} v{PRIOR_VERSION} header")
    data = (header_path.parent / header["file"]).read_bytes()
    tables = {}
    for t in header["tables"]:
        dtype = "<f4" if t["dtype"] == "float32" else "<f8"
        count = int(np.prod(t["shape"]))
        tables[t["name"]] = (
            np.frombuffer(data, dtype=dtype, count=count, offset=t["offset"]).astype(np.float64).reshape(t["shape"])
        )
    covariances = unpack_upper(tables.pop("covariances_packed"), header["dim"])
    return IKPrior(header["clusters"], covariances=covariances, stats=header.get("stats", {}), **tables)


def register_priors(public: Path, entries: list[dict]) -> Path:
    from ..export.publish import read_manifest, write_manifest

    manifest = read_manifest(public)
    ids = {e["id"] for e in entries}
    priors = [e for e in manifest.get("ik_priors", []) if e["id"] not in ids] + entries
    manifest["ik_priors"] = sorted(priors, key=lambda e: e["clusters"])
    return write_manifest(public, manifest)


# ----------------------------------------------------------------------------- golden fixture

GOLDEN_MASKS = (FULL_MASK, 0b00001, 0b00110, 0b11000, 0b10111, 0)


def write_golden(priors: list[IKPrior], spec: PoseSpec, path: Path, seed: int = 5) -> Path:
    """Targets (FK of three poses near the first prior's cluster means, a perturbed one, one
    far outside the data) × masks → μ*, w̃ (and Σ*, log N for the first case of every prior) per
    prior; the TypeScript GP (web/src/ik/prior.ts) must match to ≤ 1e-6. The poses come from
    the exported tables, never from the dataset (CC BY-NC: no frame of it is committed)."""
    rng = np.random.default_rng(seed)
    centres = priors[0].means[rng.choice(priors[0].clusters, 3, replace=False)]  # [3, 60]
    theta = centres + rng.normal(scale=0.05, size=centres.shape)  # rad: off the centroids, still training-like
    targets = effector_positions(spec, theta)
    targets = np.concatenate(
        [targets, targets[:1] + rng.normal(scale=8.0, size=(1, 15)), np.full((1, 15), 3000.0)]
    )  # [5, 15]
    cases = []
    for prior in priors:
        for mask in GOLDEN_MASKS:
            alpha = alpha_for_mask(prior, mask)
            for n, t in enumerate(targets):
                mean, weights = predict(prior, t, mask, alpha)
                case = {
                    "prior": prior_id(prior.clusters),
                    "mask": mask,
                    "target": t.tolist(),
                    "mean": mean.tolist(),
                    "weights": weights.tolist(),
                }
                if mask == FULL_MASK and n == 0:
                    cov = covariance(prior, weights)
                    case |= {
                        "covariance": cov.tolist(),
                        "theta": theta[0].tolist(),
                        "log_density": log_density(theta[0], mean, cov),
                    }
                cases.append(case)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, {"effectors": list(EFFECTOR_NAMES), "masks": list(GOLDEN_MASKS), "cases": cases}, end="")
    return path


def build(cache: Cache, public: Path | None, fixture: Path | None, config: IKPriorConfig, log=print) -> list[Path]:
    """The `ikprior` command: fit every M, export to public/ik, register them in the
    manifest, write the golden fixture (from the exported tables, as the web reads them)."""
    theta = training_thetas(cache)
    log(f"ikprior: {theta.shape[0]} training frames, θ dim {theta.shape[1]}")
    priors = [fit_prior(theta, cache.spec, m, config, log) for m in config.clusters]
    written = []
    if public is not None:
        entries, headers = [], []
        for prior in priors:
            header_path, bin_path, entry = write_prior(prior, public / "ik", config, cache.meta.get("source", ""))
            written += [header_path, bin_path]
            headers.append(header_path)
            entries.append(entry)
        written.append(register_priors(public, entries))
        priors = [read_prior(p) for p in headers]
    if fixture is not None:
        written.append(write_golden(priors, cache.spec, fixture))
    return written
