"""The parameters of a set of C contextual HMMs sharing one table of context vectors, and their
initialisation. A plain HMM is the case |θ| = 0 (Wⱼ has no columns, μⱼ = μ̄ⱼ)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.cluster.vq import kmeans2

from .sequences import ChmmError, Sequences


@dataclass(frozen=True)
class ChmmParams:
    start: np.ndarray  # [C, M] initial state probabilities π
    trans: np.ndarray  # [C, M, M] transition probabilities a_ij (ergodic: all allowed)
    offset: np.ndarray  # [C, M, d] context-independent means μ̄ⱼ
    weights: np.ndarray  # [C, M, d, c] Wⱼ: how θ moves the means (eq. 4.1)
    cov: np.ndarray  # [C, M, d, d] full covariances Σⱼ, eigenvalues ≥ the floor
    theta: np.ndarray  # [S, c] one context vector per style, shared by the C models

    @property
    def models(self) -> int:
        return self.start.shape[0]

    @property
    def states(self) -> int:
        return self.start.shape[1]

    @property
    def dim(self) -> int:
        return self.offset.shape[2]

    @property
    def context_dim(self) -> int:
        return self.theta.shape[1]

    def means(self) -> np.ndarray:
        """μⱼ = μ̄ⱼ + Wⱼθ_s (eq. 4.1) for every model and style, [C, S, M, d]."""
        return self.offset[:, None] + np.einsum("cmdk,sk->csmd", self.weights, self.theta)

    def check(self) -> None:
        """Raise a ChmmError when any parameter is not finite (never score with NaN)."""
        for name in ("start", "trans", "offset", "weights", "cov", "theta"):
            if not np.isfinite(getattr(self, name)).all():
                raise ChmmError(f"CHMM parameter {name} is not finite")


def ergodic_transitions(states: int, stay: float) -> np.ndarray:
    """[M, M] with `stay` on the diagonal and the rest spread evenly: every transition allowed."""
    trans = np.full((states, states), (1.0 - stay) / (states - 1))
    np.fill_diagonal(trans, stay)
    return trans


def init_hmms(
    seqs: Sequences, models: int, states: int, floor: float, seed: int, stay: float = 0.8, kmeans_frames: int = 4000
) -> ChmmParams:
    """Plain HMMs (|θ| = 0), one per model index in `seqs`: means by k-means on (a seeded sample
    of) the model's frames, every covariance the model's pooled covariance, floored."""
    rng = np.random.default_rng(seed)
    d = seqs.frames.shape[1]
    frame_model, _ = seqs.frame_labels()
    offset = np.empty((models, states, d))
    cov = np.empty((models, states, d, d))
    for c in range(models):
        x = seqs.frames[frame_model == c]
        if len(x) < states:
            raise ChmmError(f"model {c}: {len(x)} training frames for {states} states")
        sample = x[rng.choice(len(x), min(len(x), kmeans_frames), replace=False)]
        offset[c], _ = kmeans2(sample, states, minit="++", seed=rng)
        cov[c] = np.cov(x, rowvar=False) + floor * np.eye(d)
    return ChmmParams(
        start=np.full((models, states), 1.0 / states),
        trans=np.broadcast_to(ergodic_transitions(states, stay), (models, states, states)).copy(),
        offset=offset,
        weights=np.zeros((models, states, d, 0)),
        cov=cov,
        theta=np.zeros((int(seqs.context.max()) + 1, 0)),
    )


def with_context(hmms: ChmmParams, theta: np.ndarray, weight_scale: float, seed: int) -> ChmmParams:
    """CHMMs initialised from HMMs (thesis §4.4.2): HMM parameters copied, W small and random,
    θ [S, c] given (random for learned θ, one-hot for eq. 4.3)."""
    rng = np.random.default_rng(seed)
    c, m, d = hmms.offset.shape
    weights = weight_scale * rng.standard_normal((c, m, d, theta.shape[1]))
    return replace(hmms, weights=weights, theta=np.asarray(theta, dtype=np.float64))
