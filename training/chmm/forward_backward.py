"""Log-space forward–backward (thesis §2.1, eq. 2.2–2.6) for a packed batch of sequences,
vectorised across sequences and states: the only Python loop runs over time.

Each step is a log-sum-exp written as  m + log(exp(a − m) @ A)  with m the per-sequence
maximum, so the sum over predecessor states is one batched matrix product and nothing
underflows (the largest term is exp(0) = 1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Posteriors:
    log_likelihood: np.ndarray  # [K] log p(x_k)
    gamma: np.ndarray  # [K, T, M] state posteriors γ_t(j), 0 on padding
    transitions: np.ndarray  # [K, M, M] Σ_t ξ_t(i, j), expected transition counts


def _active(lengths: np.ndarray, steps: int) -> np.ndarray:
    """Number of sequences still running at each time step [T] (lengths non-increasing)."""
    return (lengths[None, :] > np.arange(steps)[:, None]).sum(1)


def _step(log_values: np.ndarray, matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For log vectors [n, M] and matrices [n, M, M]: log(exp(v) @ A) as (shift [n, 1], scaled log [n, M])."""
    shift = log_values.max(axis=1, keepdims=True)
    return shift, np.log(np.matmul(np.exp(log_values - shift)[:, None, :], matrix)[:, 0])


def forward(log_b: np.ndarray, lengths: np.ndarray, log_start: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """log α [K, T, M] (−inf on padding) for log emissions [K, T, M], log π [K, M], A [K, M, M]."""
    k, steps, m = log_b.shape
    active = _active(lengths, steps)
    alpha = np.full((k, steps, m), -np.inf)
    alpha[:, 0] = log_start + log_b[:, 0]
    with np.errstate(divide="ignore"):  # log 0 = −inf is a valid log-probability here
        for t in range(1, steps):
            n = active[t]
            shift, scaled = _step(alpha[:n, t - 1], trans[:n])
            alpha[:n, t] = shift + scaled + log_b[:n, t]
    return alpha


def sequence_log_likelihood(alpha: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """log p(x_k) [K] = log Σ_j α_{T_k}(j)."""
    last = alpha[np.arange(len(lengths)), lengths - 1]  # [K, M]
    shift = last.max(1)
    return shift + np.log(np.exp(last - shift[:, None]).sum(1))


def forward_backward(log_b: np.ndarray, lengths: np.ndarray, log_start: np.ndarray, trans: np.ndarray) -> Posteriors:
    """Posteriors of a packed batch: log emissions [K, T, M] (any value on padding), sequence
    lengths [K] (non-increasing), log initial probabilities [K, M], transition matrices [K, M, M]."""
    k, steps, m = log_b.shape
    alpha = forward(log_b, lengths, log_start, trans)
    log_lik = sequence_log_likelihood(alpha, lengths)
    active = _active(lengths, steps)
    beta = np.zeros((k, steps, m))  # β_{T_k}(j) = 1 and padding stays 0 (masked below)
    trans_t = np.swapaxes(trans, 1, 2)
    with np.errstate(divide="ignore"):
        for t in range(steps - 2, -1, -1):
            n = active[t + 1]  # sequences that have a frame t + 1
            shift, scaled = _step(log_b[:n, t + 1] + beta[:n, t + 1], trans_t[:n])
            beta[:n, t] = shift + scaled
    valid = np.arange(steps)[None, :] < lengths[:, None]  # [K, T]
    log_gamma = alpha + beta - log_lik[:, None, None]
    gamma = np.where(valid[..., None], np.exp(np.where(valid[..., None], log_gamma, 0.0)), 0.0)
    # ξ summed over t: Σ_t α_t(i) A_ij b_j(x_{t+1}) β_{t+1}(j) / p(x), as one product over time.
    # Both factors are shifted by their per-(k, t) maxima, the shifts re-enter as one weight.
    left = np.where(valid[:, 1:, None], alpha[:, :-1], -np.inf)  # [K, T-1, M]
    right = np.where(valid[:, 1:, None], log_b[:, 1:] + beta[:, 1:], -np.inf)
    left_shift = np.where(valid[:, 1:], left.max(-1), 0.0)  # [K, T-1]
    right_shift = np.where(valid[:, 1:], right.max(-1), 0.0)
    weight = np.exp(np.where(valid[:, 1:], left_shift + right_shift - log_lik[:, None], -np.inf))
    left_scaled = np.exp(left - left_shift[..., None]) * weight[..., None]  # [K, T-1, M]
    right_scaled = np.exp(right - right_shift[..., None])
    transitions = trans * np.einsum("kti,ktj->kij", left_scaled, right_scaled)
    return Posteriors(log_lik, gamma, transitions)
