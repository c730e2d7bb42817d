"""Training: Baum–Welch for HMMs, algorithm 2 (coordinate ascent on W and θ) for CHMMs, and
scoring every sequence against every (model, style)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .em import expectations, log_likelihoods, theta_step, w_step
from .params import ChmmParams, init_hmms, with_context
from .sequences import Sequences, pack


@dataclass(frozen=True)
class EmConfig:
    states: int = 12  # thesis §4.4.2: ergodic, 12 states, one Gaussian each
    covariance_floor: float = 1e-3  # smallest eigenvalue of Σⱼ, in units of the (whitened) features' variance
    hmm_iterations: int = 12  # thesis fig. 4.5 runs ~25 HMM iterations; here the 30-minute budget allows 12
    chmm_rounds: int = 6  # algorithm 2's repeat loop: one W step and one θ step per round
    tolerance: float = 1e-5  # stop when a step changes the log-likelihood by less than this, relative
    weight_scale: float = 1e-2  # W's random initialisation, "small random values" (§4.4.2)
    seed: int = 2018


@dataclass
class History:
    """The training log-likelihood before each EM step (fig. 4.5), which steps re-initialised a state,
    and θ after every step (fig. 4.6)."""

    log_likelihood: list[float] = field(default_factory=list)
    steps: list[str] = field(default_factory=list)  # "hmm", "w" or "theta"
    revived_steps: list[int] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    theta: list[list[list[float]]] = field(default_factory=list)
    frames: int = 0

    def to_json(self) -> dict:
        return {
            "log_likelihood": self.log_likelihood,
            "steps": self.steps,
            "revived_steps": self.revived_steps,
            "messages": self.messages,
            "theta": self.theta,
            "frames": self.frames,
        }


Log = Callable[[str], None]


def _converged(history: History, tolerance: float) -> bool:
    ll = history.log_likelihood
    return len(ll) >= 2 and abs(ll[-1] - ll[-2]) <= tolerance * abs(ll[-2])


def _w_iteration(
    params: ChmmParams, seqs: Sequences, config: EmConfig, history: History, kind: str, log: Log
) -> ChmmParams:
    stats = expectations(params, seqs)
    history.log_likelihood.append(stats.total)
    history.steps.append(kind)
    params, messages = w_step(params, stats, config.covariance_floor)
    if messages:
        history.revived_steps.append(len(history.steps) - 1)
        history.messages.extend(messages)
        for message in messages:
            log(message)
    params.check()
    return params


def fit_hmms(
    seqs: Sequences, models: int, config: EmConfig, log: Log = lambda _: None, history: History | None = None
) -> tuple[ChmmParams, History]:
    """Baum–Welch for one HMM per model index (contexts ignored): k-means start, EM to convergence."""
    history = history or History(frames=len(seqs.frames))
    hmm_seqs = replace(seqs, context=np.zeros_like(seqs.context))  # one context: no θ
    params = init_hmms(hmm_seqs, models, config.states, config.covariance_floor, config.seed)
    for _ in range(config.hmm_iterations):
        params = _w_iteration(params, hmm_seqs, config, history, "hmm", log)
        if _converged(history, config.tolerance):
            break
    return params, history


def fit_chmms(
    hmms: ChmmParams,
    seqs: Sequences,
    theta: np.ndarray,
    learn_theta: bool,
    config: EmConfig,
    log: Log = lambda _: None,
    history: History | None = None,
) -> tuple[ChmmParams, History]:
    """Algorithm 2: CHMMs copied from trained HMMs with small random W and the given θ [S, c], then
    rounds of a W step (θ fixed, eq. 4.2) and, when θ is learned, a θ step (W fixed, eq. 4.7)."""
    history = history or History(frames=len(seqs.frames))
    params = with_context(hmms, theta, config.weight_scale, config.seed)
    history.theta.append(params.theta.tolist())
    for _ in range(config.chmm_rounds):
        params = _w_iteration(params, seqs, config, history, "w", log)
        if learn_theta:
            stats = expectations(params, seqs)
            history.log_likelihood.append(stats.total)
            history.steps.append("theta")
            params = theta_step(params, stats)
            params.check()
            history.theta.append(params.theta.tolist())
        if _converged(history, config.tolerance):
            break
    history.log_likelihood.append(float(log_likelihoods(params, seqs).sum()))
    history.steps.append("end")
    return params, history


def fit_clip_theta(params: ChmmParams, model: int, features: np.ndarray, theta: np.ndarray, steps: int) -> np.ndarray:
    """The θ [c] that best explains one clip under one content's CHMM: `steps` EM steps of
    eq. 4.7 on that clip alone, from `theta` (the Analyse panel starts from the best style's θ)."""
    clip = pack([features], model, 0)
    for _ in range(steps):
        single = replace(params, theta=np.asarray(theta, dtype=np.float64)[None])
        theta = theta_step(single, expectations(single, clip)).theta[0]
    return theta


def random_theta(styles: int, dim: int, seed: int) -> np.ndarray:
    """Algorithm 2 line 4: θ drawn from N(0, I), [S, c]."""
    return np.random.default_rng(seed).standard_normal((styles, dim))
