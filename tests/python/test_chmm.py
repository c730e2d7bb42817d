"""Contextual HMMs (thesis chapter 4): EM never lowers the likelihood, a known CHMM's context
vectors are recovered, bad input is refused with a clear error."""

import numpy as np
import pytest

from training.chmm.em import log_likelihoods, score_all
from training.chmm.forward_backward import forward_backward
from training.chmm.params import ergodic_transitions
from training.chmm.sequences import ChmmError, pack
from training.chmm.train import EmConfig, fit_chmms, fit_hmms, random_theta

MODELS, STATES, DIM, CONTEXT, STYLES = 2, 4, 5, 2, 5


def sample_chmm(seed: int, per_pair: int = 6):
    """Sequences drawn from a known CHMM: MODELS contents × STYLES styles, θ known."""
    rng = np.random.default_rng(seed)
    theta = rng.standard_normal((STYLES, CONTEXT))
    offset = 3.0 * rng.standard_normal((MODELS, STATES, DIM))
    weights = 0.5 * rng.standard_normal((MODELS, STATES, DIM, CONTEXT))
    trans = ergodic_transitions(STATES, 0.85)
    sequences, model, context = [], [], []
    for c in range(MODELS):
        for s in range(STYLES):
            for _ in range(per_pair):
                q, frames = rng.integers(STATES), []
                for _ in range(int(rng.integers(30, 80))):
                    frames.append(offset[c, q] + weights[c, q] @ theta[s] + 0.3 * rng.standard_normal(DIM))
                    q = rng.choice(STATES, p=trans[q])
                sequences.append(np.array(frames))
                model.append(c)
                context.append(s)
    return sequences, np.array(model), np.array(context), theta


@pytest.fixture(scope="module")
def trained():
    sequences, model, context, true_theta = sample_chmm(0)
    seqs = pack(sequences, model, context)
    config = EmConfig(states=STATES, hmm_iterations=20, chmm_rounds=60, covariance_floor=1e-4, tolerance=0.0)
    hmms, hmm_history = fit_hmms(seqs, MODELS, config)
    chmms, chmm_history = fit_chmms(hmms, seqs, random_theta(STYLES, CONTEXT, 1), True, config)
    return seqs, hmm_history, chmms, chmm_history, true_theta


def decreases(history) -> tuple[list[int], int]:
    """Steps that lowered the log-likelihood by more than 1e-8 relative, and how many steps were
    excluded because they re-initialised a state."""
    ll = np.array(history.log_likelihood)
    revived = set(history.revived_steps)
    bad = [i for i in range(len(ll) - 1) if i not in revived and ll[i + 1] < ll[i] - 1e-8 * abs(ll[i])]
    return bad, len(revived)


def test_em_never_lowers_the_log_likelihood(trained):
    _, hmm_history, _, chmm_history, _ = trained
    for history in (hmm_history, chmm_history):
        bad, revived = decreases(history)
        assert bad == [], f"steps {bad} lowered the log-likelihood ({revived} re-initialising steps excluded)"
    # the first CHMM step starts from random W, so compare the W/θ refinement with its own start
    assert chmm_history.log_likelihood[-1] > chmm_history.log_likelihood[0]


def test_a_dead_state_is_reinitialised_and_logged():
    sequences, model, context, _ = sample_chmm(1, per_pair=2)
    seqs = pack(sequences, model, context)
    messages = []
    # many more states than the data has clusters: some lose all responsibility
    hmms, history = fit_hmms(seqs, MODELS, EmConfig(states=40, hmm_iterations=15, tolerance=0.0), messages.append)
    assert np.isfinite(hmms.offset).all() and np.isfinite(hmms.cov).all()
    assert len(history.revived_steps) > 0 and any("re-initialised" in m for m in messages)
    bad, _ = decreases(history)
    assert bad == []


def test_learned_theta_recovers_the_true_one_up_to_an_affine_map(trained):
    _, _, chmms, _, true_theta = trained
    design = np.c_[chmms.theta, np.ones(STYLES)]  # [S, c + 1]
    coef, *_ = np.linalg.lstsq(design, true_theta, rcond=None)
    residual = true_theta - design @ coef
    r2 = 1 - (residual**2).sum() / ((true_theta - true_theta.mean(0)) ** 2).sum()
    assert r2 >= 0.95


def test_sequences_are_classified_by_their_true_model(trained):
    seqs, _, chmms, _, _ = trained
    scores = score_all(chmms, seqs)  # [K, C, S]
    truth = seqs.unpack(seqs.model)
    assert (scores.max(2).argmax(1) == truth).mean() == 1.0


def test_scoring_every_model_matches_scoring_each_sequence_by_its_own(trained):
    seqs, _, chmms, _, _ = trained
    scores = score_all(chmms, seqs)
    own = log_likelihoods(chmms, seqs)  # each sequence under its own model and style
    model, context = seqs.unpack(seqs.model), seqs.unpack(seqs.context)
    np.testing.assert_allclose(scores[np.arange(seqs.count), model, context], own, rtol=1e-12)


def test_forward_backward_matches_brute_force_enumeration():
    rng = np.random.default_rng(3)
    states, steps = 3, 4
    log_b = rng.standard_normal((2, steps, states))
    lengths = np.array([4, 3])
    start = rng.dirichlet(np.ones(states), size=2)
    trans = rng.dirichlet(np.ones(states), size=(2, states))
    post = forward_backward(log_b, lengths, np.log(start), trans)
    for k, length in enumerate(lengths):
        paths = np.array(np.meshgrid(*[range(states)] * length, indexing="ij")).reshape(length, -1).T
        p = start[k, paths[:, 0]] * np.exp(log_b[k, np.arange(length), paths].sum(1))
        p *= np.prod(trans[k, paths[:, :-1], paths[:, 1:]], axis=1)
        assert post.log_likelihood[k] == pytest.approx(np.log(p.sum()), rel=1e-12)
        gamma = np.array([[p[paths[:, t] == j].sum() for j in range(states)] for t in range(length)]) / p.sum()
        np.testing.assert_allclose(post.gamma[k, :length], gamma, atol=1e-12)
        assert np.all(post.gamma[k, length:] == 0)
        xi = np.zeros((states, states))
        np.add.at(xi, (paths[:, :-1].ravel(), paths[:, 1:].ravel()), np.repeat(p, length - 1))
        np.testing.assert_allclose(post.transitions[k], xi / p.sum(), atol=1e-12)


def test_a_sequence_too_short_to_score_is_refused():
    with pytest.raises(ChmmError, match="sequence 1: 1 frame"):
        pack([np.zeros((10, DIM)), np.zeros((1, DIM))])


def test_nan_frames_are_refused_naming_the_frame():
    x = np.zeros((10, DIM))
    x[7, 2] = np.nan
    with pytest.raises(ChmmError, match="sequence 0: frame 7 is not finite"):
        pack([x])


def test_frames_of_the_wrong_width_are_refused():
    with pytest.raises(ChmmError, match=r"sequence 1: shape \(10, 3\)"):
        pack([np.zeros((10, DIM)), np.zeros((10, 3))])


def test_scores_are_finite_for_far_away_frames(trained):
    _seqs, _, chmms, _, _ = trained
    far = pack([np.full((20, DIM), 1e3)], 0, 0)
    assert np.isfinite(log_likelihoods(chmms, far)).all()


def test_app_features_refuse_short_clips_and_nan_in_skipped_frames():
    from training.chmm.export import clip_features
    from training.chmm.features import Pca

    pca = Pca(np.zeros(63), np.eye(DIM, 63), np.ones(DIM))
    poses = np.zeros((9, 67))
    assert clip_features(poses, pca, 2).shape == (5, DIM)
    with pytest.raises(ChmmError, match="the clip has 2 frame"):
        clip_features(poses[:2], pca, 2)
    poses[3, 20] = np.nan  # a frame the step of 2 skips
    with pytest.raises(ChmmError, match="frame 3 of the clip is not finite"):
        clip_features(poses, pca, 2)


def test_a_clip_theta_fit_moves_towards_the_clip_style(trained):
    from training.chmm.train import fit_clip_theta

    seqs, _, chmms, _, _ = trained
    features = seqs.frames[seqs.starts[0] : seqs.starts[0] + seqs.lengths[0]]
    model, style = int(seqs.model[0]), int(seqs.context[0])
    other = (style + 1) % STYLES
    fitted = fit_clip_theta(chmms, model, features, chmms.theta[other], steps=10)
    # started from another style's θ, the fit lands nearer the clip's own style than where it began
    assert np.linalg.norm(fitted - chmms.theta[style]) < np.linalg.norm(chmms.theta[other] - chmms.theta[style])
