"""How far a model's codes are from the prior they are sampled from: the Gaussian KL and the
MMD two-sample test (thesis chapter 8's prior fit), as pure functions on arrays. Training logs
them every epoch (models/train.prior_fit); the evaluation reports them (eval/suite.prior_fit_row,
eval/recipes). Unit tests: tests/python/test_metrics.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg


def squared_distances(a: np.ndarray, b: np.ndarray, dtype=np.float64) -> np.ndarray:
    """‖aᵢ − bⱼ‖² for a [N, F], b [M, F] → [N, M] float64, clipped at 0 against rounding (the
    MMD's kernel here, eval/metrics' nearest windows and Parzen densities); the products in `dtype` (float32 halves the time of the Parzen stage, whose ~1e-3
    absolute error on distances of hundreds is far below its printed digits)."""
    a, b = np.asarray(a, dtype=dtype), np.asarray(b, dtype=dtype)
    d = (a * a).sum(1, dtype=np.float64)[:, None] + (b * b).sum(1, dtype=np.float64)[None, :] - 2.0 * (a @ b.T)
    return np.maximum(d, 0.0)


def gaussian_kl(mean0: np.ndarray, cov0: np.ndarray, mean1: np.ndarray, cov1: np.ndarray) -> float:
    """KL(N(mean0, cov0) ‖ N(mean1, cov1)) in nats."""
    k = len(mean0)
    chol1 = linalg.cho_factor(cov1)
    diff = mean1 - mean0
    trace = np.trace(linalg.cho_solve(chol1, cov0))
    maha = diff @ linalg.cho_solve(chol1, diff)
    logdet1 = 2 * np.log(np.diag(chol1[0])).sum()
    sign, logdet0 = np.linalg.slogdet(cov0)
    if sign <= 0:
        return math.inf
    return float(0.5 * (trace + maha - k + logdet1 - logdet0))


def code_gaussian_kl(codes: np.ndarray, mean: np.ndarray | None = None, cov: np.ndarray | None = None) -> float:
    """KL of the Gaussian fitted to `codes` [N, Z] to the sampling distribution (default
    N(0, I)): the diagnostic of whether the codes' second moments match the prior."""
    z = codes.shape[1]
    mean = np.zeros(z) if mean is None else mean
    cov = np.eye(z) if cov is None else cov
    return gaussian_kl(codes.mean(0), np.cov(codes, rowvar=False), mean, cov)


def median_bandwidth(a: np.ndarray, b: np.ndarray, max_rows: int = 1000, seed: int = 0) -> float:
    """The median heuristic: the median pairwise distance of the pooled sample."""
    pooled = np.concatenate([a, b])
    rng = np.random.default_rng(seed)
    rows = pooled[rng.choice(len(pooled), size=min(max_rows, len(pooled)), replace=False)]
    d = squared_distances(rows, rows)[np.triu_indices(len(rows), 1)]
    return float(math.sqrt(np.median(d)))


@dataclass(frozen=True)
class MMDTest:
    mmd2: float  # unbiased estimate of MMD² (Gretton et al. 2012)
    p_value: float  # permutation test, (1 + #{perm ≥ observed}) / (1 + permutations)
    bandwidth: float
    permutations: int

    def to_dict(self) -> dict:
        return {
            "mmd2": self.mmd2,
            "p_value": self.p_value,
            "bandwidth": self.bandwidth,
            "permutations": self.permutations,
        }


def _mmd2_from_kernel(kernel: np.ndarray, in_x: np.ndarray) -> float:
    """Unbiased MMD² from the pooled kernel matrix [N+M, N+M] (ones on its diagonal, as a
    Gaussian kernel has) and a 0/1 indicator of the rows that belong to sample x. With s the
    indicator, Σᵢⱼ Kxx = sᵀKs, Σ Kyy = (1−s)ᵀK(1−s), Σ Kxy = sᵀK(1−s): one matrix-vector product
    per permutation instead of re-indexing the matrix."""
    s = in_x.astype(np.float64)
    n = s.sum()
    m = len(s) - n
    ks = kernel @ s  # [N+M]
    total = ks.sum()  # 1ᵀKs
    sum_xx = s @ ks
    sum_xy = total - sum_xx  # (1−s)ᵀKs
    sum_yy = kernel.sum() - 2 * sum_xy - sum_xx
    return float((sum_xx - n) / (n * (n - 1)) + (sum_yy - m) / (m * (m - 1)) - 2 * sum_xy / (n * m))


def mmd_test(
    x: np.ndarray, y: np.ndarray, permutations: int = 1000, seed: int = 0, bandwidth: float | None = None
) -> MMDTest:
    """Two-sample test of x [N, F] against y [M, F] with a Gaussian kernel (median-heuristic
    bandwidth unless given) and a permutation p-value."""
    bandwidth = median_bandwidth(x, y, seed=seed) if bandwidth is None else bandwidth
    pooled = np.concatenate([x, y])
    kernel = np.exp(-squared_distances(pooled, pooled) / (2 * bandwidth * bandwidth))  # [N+M, N+M]
    np.fill_diagonal(kernel, 1.0)  # exactly, against rounding in the distances
    in_x = np.arange(len(pooled)) < len(x)
    observed = _mmd2_from_kernel(kernel, in_x)
    rng = np.random.default_rng(seed)
    exceed = sum(_mmd2_from_kernel(kernel, rng.permutation(in_x)) >= observed for _ in range(permutations))
    return MMDTest(observed, (1 + exceed) / (1 + permutations), bandwidth, permutations)
