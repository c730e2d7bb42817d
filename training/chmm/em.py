"""One EM iteration of (C)HMMs: the E-step's sufficient statistics per (model, style) group, and
the M-steps. Every M-step maximises the EM auxiliary function Q (eq. 4.8–4.9) over the
parameters it touches with the others fixed, so the data log-likelihood never decreases
(generalised EM) — except where a dead state is re-initialised, which is reported."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .forward_backward import forward, forward_backward, sequence_log_likelihood
from .gaussian import floor_covariance, log_gaussian_projected, precision_factors, project
from .params import ChmmParams
from .sequences import Sequences

DEAD_STATE_FRAMES = 1.0  # a state expected to emit less than one frame is re-initialised
CHUNK = 128  # sequences per forward–backward batch (similar lengths, little padding)
SCORE_ROWS = 1024  # (sequence, model, style) rows per forward pass when scoring against every model


@dataclass(frozen=True)
class Stats:
    log_likelihood: np.ndarray  # [K] per packed sequence
    start: np.ndarray  # [C, M] Σ_k γ_1^k(j)
    trans: np.ndarray  # [C, M, M] Σ_k Σ_t ξ_t^k(i, j)
    occupancy: np.ndarray  # [C, S, M] Σ γ_t^k(j) over the sequences of model c and style s
    sum_x: np.ndarray  # [C, S, M, d] Σ γ x
    sum_xx: np.ndarray  # [C, S, M, d, d] Σ γ x xᵀ

    @property
    def total(self) -> float:
        return float(self.log_likelihood.sum())


def log_emissions(params: ChmmParams, seqs: Sequences) -> np.ndarray:
    """log b_j(x_t) [N + 1, M] of every frame under its sequence's model and style; the extra
    last row (0) is what padding reads."""
    chol_inv, log_det = precision_factors(params.cov)  # [C, M, d, d], [C, M]
    means = params.means()  # [C, S, M, d]
    frame_model, frame_context = seqs.frame_labels()
    flat = np.zeros((len(seqs.frames) + 1, params.states))
    for c in np.unique(seqs.model):
        of_model = frame_model == c
        projected = project(seqs.frames[of_model], chol_inv[c])  # [n_c, M, d], shared by the styles
        context = frame_context[of_model]
        rows = np.flatnonzero(of_model)
        for s in np.unique(context):
            flat[rows[context == s]] = log_gaussian_projected(
                projected[context == s], means[c, s], chol_inv[c], log_det[c]
            )
    return flat


def _log_start(params: ChmmParams, model: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.log(params.start)[model]


def log_likelihoods(params: ChmmParams, seqs: Sequences) -> np.ndarray:
    """log p(x_k | model_k, θ_{style_k}) [K] in the caller's order (forward pass only)."""
    return seqs.unpack(_forward_log_likelihoods(params, seqs, log_emissions(params, seqs)))


def score_all(params: ChmmParams, seqs: Sequences) -> np.ndarray:
    """log p(x_k | model c, θ_s) for every sequence, model and style, [K, C, S] in the caller's
    order. A few sequences at a time, each repeated once per (model, style) next to itself (so
    lengths stay sorted), go through one forward pass; each model projects their frames once."""
    chol_inv, log_det = precision_factors(params.cov)
    means = params.means()  # [C, S, M, d]
    c_models, styles, m = params.models, params.theta.shape[0], params.states
    with np.errstate(divide="ignore"):
        log_start = np.log(params.start)  # [C, M]
    out = np.empty((seqs.count, c_models, styles))
    for lo, hi in seqs.chunks(max(1, SCORE_ROWS // (c_models * styles))):
        first, frames = seqs.starts[lo], seqs.lengths[lo:hi].sum()
        x = seqs.frames[first : first + frames]
        log_b = np.zeros((c_models, styles, frames + 1, m))  # the extra row is the padding
        for c in range(c_models):
            projected = project(x, chol_inv[c])  # [n, M, d]
            for s in range(styles):
                log_b[c, s, :-1] = log_gaussian_projected(projected, means[c, s], chol_inv[c], log_det[c])
        pad = np.minimum(seqs.pad_index(lo, hi) - first, frames)  # padding → the extra row
        k, steps = pad.shape
        rows = k * c_models * styles
        batch = log_b[:, :, pad].transpose(2, 0, 1, 3, 4).reshape(rows, steps, m)  # row = (sequence, model, style)
        starts = np.broadcast_to(log_start[None, :, None], (k, c_models, styles, m)).reshape(rows, m)
        trans = np.broadcast_to(params.trans[None, :, None], (k, c_models, styles, m, m)).reshape(rows, m, m)
        lengths = np.repeat(seqs.lengths[lo:hi], c_models * styles)
        out[lo:hi] = sequence_log_likelihood(forward(batch, lengths, starts, trans), lengths).reshape(
            k, c_models, styles
        )
    return seqs.unpack(out)


def _forward_log_likelihoods(params: ChmmParams, seqs: Sequences, log_b: np.ndarray) -> np.ndarray:
    """log p(x_k) [K] in packed order from the frames' log emissions [N + 1, M]."""
    out = np.empty(seqs.count)
    for lo, hi in seqs.chunks(CHUNK):
        model = seqs.model[lo:hi]
        alpha = forward(
            log_b[seqs.pad_index(lo, hi)], seqs.lengths[lo:hi], _log_start(params, model), params.trans[model]
        )
        out[lo:hi] = sequence_log_likelihood(alpha, seqs.lengths[lo:hi])
    return out


def expectations(params: ChmmParams, seqs: Sequences) -> Stats:
    """E-step: forward–backward on every sequence, statistics summed per (model, style)."""
    c_models, m, d, s_styles = params.models, params.states, params.dim, params.theta.shape[0]
    log_b = log_emissions(params, seqs)
    log_lik = np.empty(seqs.count)
    gamma = np.empty((len(seqs.frames), m))  # [N, M]
    start = np.zeros((c_models, m))
    trans = np.zeros((c_models, m, m))
    for lo, hi in seqs.chunks(CHUNK):
        model, lengths = seqs.model[lo:hi], seqs.lengths[lo:hi]
        post = forward_backward(log_b[seqs.pad_index(lo, hi)], lengths, _log_start(params, model), params.trans[model])
        log_lik[lo:hi] = post.log_likelihood
        valid = np.arange(post.gamma.shape[1])[None, :] < lengths[:, None]
        first = seqs.starts[lo]
        gamma[first : first + lengths.sum()] = post.gamma[valid]  # row-major (k, t) is the packed frame order
        np.add.at(start, model, post.gamma[:, 0])
        np.add.at(trans, model, post.transitions)
    occupancy = np.zeros((c_models, s_styles, m))
    sum_x = np.zeros((c_models, s_styles, m, d))
    sum_xx = np.zeros((c_models, s_styles, m, d, d))
    frame_model, frame_context = seqs.frame_labels()
    for c, s in {(int(c), int(s)) for c, s in zip(seqs.model, seqs.context)}:
        rows = (frame_model == c) & (frame_context == s)
        g, x = gamma[rows], seqs.frames[rows]  # [n, M], [n, d]
        occupancy[c, s] = g.sum(0)
        sum_x[c, s] = g.T @ x
        # Σ_n γ_nj x_n x_nᵀ for all j in one product: [n, M·d]ᵀ @ [n, d] → [M, d, d]
        sum_xx[c, s] = ((g[:, :, None] * x[:, None, :]).reshape(len(x), m * d).T @ x).reshape(m, d, d)
    return Stats(log_lik, start, trans, occupancy, sum_x, sum_xx)


def _covariances(params: ChmmParams, stats: Stats, floor: float) -> np.ndarray:
    """Σⱼ = Σ γ (x − μ_sj)(x − μ_sj)ᵀ / Σ γ around the current means, floored [C, M, d, d]."""
    means = params.means()  # [C, S, M, d]
    n = stats.occupancy[..., None, None]
    cross = stats.sum_x[..., :, None] * means[..., None, :]  # Σγ x μᵀ, [C, S, M, d, d]
    scatter = stats.sum_xx - cross - np.swapaxes(cross, -1, -2) + n * means[..., :, None] * means[..., None, :]
    total = np.maximum(stats.occupancy.sum(1), 1e-300)[..., None, None]
    return floor_covariance(scatter.sum(1) / total, floor)


def _revive(params: ChmmParams, occupancy: np.ndarray, floor: float) -> tuple[ChmmParams, list[str]]:
    """Re-initialise every state with less than DEAD_STATE_FRAMES of responsibility by splitting
    the busiest state of its model along that state's main axis (so it cannot produce NaN)."""
    dead = np.argwhere(occupancy < DEAD_STATE_FRAMES)
    if dead.size == 0:
        return params, []
    offset, weights, cov = params.offset.copy(), params.weights.copy(), params.cov.copy()
    start, trans = params.start.copy(), params.trans.copy()
    messages = []
    for c, j in dead:
        busiest = int(np.argmax(occupancy[c]))
        values, vectors = np.linalg.eigh(cov[c, busiest])
        offset[c, j] = offset[c, busiest] + 0.5 * np.sqrt(values[-1]) * vectors[:, -1]
        weights[c, j] = weights[c, busiest]
        cov[c, j] = floor_covariance(cov[c, busiest], floor)
        trans[c, j] = 1.0 / params.states
        start[c, j] = max(start[c, j], 1.0 / params.states)
        messages.append(
            f"model {c} state {j}: re-initialised (responsibility {occupancy[c, j]:.3g} frames) from state {busiest}"
        )
    start /= start.sum(1, keepdims=True)
    trans /= trans.sum(2, keepdims=True)
    return replace(params, start=start, trans=trans, offset=offset, weights=weights, cov=cov), messages


def w_step(params: ChmmParams, stats: Stats, floor: float) -> tuple[ChmmParams, list[str]]:
    """The CHMM-parameter M-step with θ fixed: π and A (Baum–Welch), Wⱼ by eq. 4.2, then μ̄ⱼ given
    Wⱼ, then Σⱼ given the means. With |θ| = 0 this is the plain HMM's M-step. Eq. 4.2's
    Σγθθᵀ is inverted as a pseudo-inverse: it is singular for one-hot θ when a style is missing
    from a model's training data (that style's column of Wⱼ is then 0, its mean μ̄ⱼ) and for
    learned θ when |θ| ≥ the styles seen; the minimum-norm solution still maximises Q."""
    start = stats.start / stats.start.sum(1, keepdims=True)
    trans = stats.trans / np.maximum(stats.trans.sum(2, keepdims=True), 1e-300)
    theta = params.theta  # [S, c]
    n = stats.occupancy  # [C, S, M]
    weights = params.weights
    if params.context_dim:
        residual = stats.sum_x - n[..., None] * params.offset[:, None]  # Σγ(x − μ̄ⱼ) per style, [C, S, M, d]
        numerator = np.einsum("csmd,sk->cmdk", residual, theta)  # Σγ(x − μ̄ⱼ)θᵀ, [C, M, d, c]
        gram = np.einsum("csm,sk,sl->cmkl", n, theta, theta)  # Σγθθᵀ, [C, M, c, c]
        weights = np.einsum("cmdk,cmkl->cmdl", numerator, np.linalg.pinv(gram, hermitian=True))  # eq. 4.2
    shift = np.einsum("cmdk,sk->csmd", weights, theta)  # Wⱼθ_s, [C, S, M, d]
    total = n.sum(1)  # [C, M]
    offset = (stats.sum_x - n[..., None] * shift).sum(1) / np.maximum(total, 1e-300)[..., None]
    updated = replace(params, start=start, trans=trans, offset=offset, weights=weights)
    updated = replace(updated, cov=_covariances(updated, stats, floor))
    return _revive(updated, total, floor)


def theta_step(params: ChmmParams, stats: Stats) -> ChmmParams:
    """θ_s by eq. 4.7 with every other parameter fixed; the sums run over all models, states and
    frames of the sequences of style s. A style with no training frames keeps its θ."""
    chol_inv, _ = precision_factors(params.cov)  # Σ⁻¹ = L⁻ᵀL⁻¹
    scaled = chol_inv @ params.weights  # L⁻¹Wⱼ, [C, M, d, c]
    precision_w = np.swapaxes(chol_inv, -1, -2) @ scaled  # Σⱼ⁻¹Wⱼ, [C, M, d, c]
    n = stats.occupancy  # [C, S, M]
    lhs = np.einsum("csm,cmdk,cmdl->skl", n, scaled, scaled)  # Σγ WⱼᵀΣⱼ⁻¹Wⱼ, [S, c, c]
    residual = stats.sum_x - n[..., None] * params.offset[:, None]  # [C, S, M, d]
    rhs = np.einsum("csmd,cmdk->sk", residual, precision_w)  # Σγ WⱼᵀΣⱼ⁻¹(x − μ̄ⱼ), [S, c]
    solved = np.einsum("skl,sl->sk", np.linalg.pinv(lhs, hermitian=True), rhs)  # eq. 4.7
    seen = n.sum((0, 2)) > 0
    return replace(params, theta=np.where(seen[:, None], solved, params.theta))
