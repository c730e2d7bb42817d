"""Full-covariance Gaussian emissions in log space."""

from __future__ import annotations

import numpy as np

LOG_2PI = float(np.log(2 * np.pi))


def floor_covariance(cov: np.ndarray, floor: float) -> np.ndarray:
    """Covariances [..., d, d] with eigenvalues raised to at least `floor`. This is the maximiser
    of the Gaussian's expected log-likelihood over {Σ ⪰ floor·I}, so an EM step that floors stays
    monotone (a ridge Σ + εI would not be)."""
    sym = 0.5 * (cov + np.swapaxes(cov, -1, -2))
    values, vectors = np.linalg.eigh(sym)
    values = np.maximum(values, floor)
    return (vectors * values[..., None, :]) @ np.swapaxes(vectors, -1, -2)


def precision_factors(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For covariances [..., d, d]: L⁻¹ (so that Σ⁻¹ = L⁻ᵀL⁻¹) [..., d, d] and log|Σ| [...]."""
    chol = np.linalg.cholesky(cov)
    eye = np.broadcast_to(np.eye(cov.shape[-1]), cov.shape)
    chol_inv = np.linalg.solve(chol, eye)
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=-2, axis2=-1)).sum(-1)
    return chol_inv, log_det


def project(x: np.ndarray, chol_inv: np.ndarray) -> np.ndarray:
    """L_j⁻¹ x_n for frames x [N, d] and every state's L⁻¹ [M, d, d]: one BLAS product,
    [N, d] @ [d, M·d] → [N, M, d]. Shared by all the styles that a model scores."""
    m, d, _ = chol_inv.shape
    return (x @ chol_inv.transpose(2, 0, 1).reshape(d, m * d)).reshape(len(x), m, d)


def log_gaussian_projected(
    projected: np.ndarray, means: np.ndarray, chol_inv: np.ndarray, log_det: np.ndarray
) -> np.ndarray:
    """log N(x_n; μ_j, Σ_j) [N, M] from L⁻¹x [N, M, d] (see `project`) and means [M, d]."""
    z = projected - np.einsum("mij,mj->mi", chol_inv, means)[None]  # L_j⁻¹(x_n − μ_j)
    return -0.5 * ((z * z).sum(-1) + log_det[None] + means.shape[1] * LOG_2PI)
