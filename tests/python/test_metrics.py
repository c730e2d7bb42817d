"""The chapter-8 measures (eval/metrics, models/prior_fit) on data whose answer is known."""

import math

import numpy as np
import pytest
from scipy import stats

from training.eval import metrics as M
from training.models import prior_fit


def rng(seed=0):
    return np.random.default_rng(seed)


def test_identical_sets_are_at_zero_distance():
    w = rng().normal(size=(40, 6, 3))
    assert np.allclose(M.generated_to_true(w, w), 0.0, atol=1e-9)
    assert np.allclose(M.true_to_generated(w, w), 0.0, atol=1e-9)


def test_nearest_distance_is_per_frame_and_finds_the_nearest():
    true = np.zeros((3, 4, 2))
    true[1] += 10.0
    true[2] -= 5.0
    generated = np.full((1, 4, 2), 9.0)  # nearest: the window at 10, 1 per coordinate away
    assert M.generated_to_true(generated, true)[0] == pytest.approx(4 * 2 * 1.0 / 4)
    # exclude_self: each window's nearest other window
    d = M.per_frame_nearest(true, true, exclude_self=True)
    assert d[0] == pytest.approx(4 * 2 * 25 / 4)


def test_nearest_distance_is_chunked_correctly(monkeypatch):
    monkeypatch.setattr(M, "CHUNK", 7)
    a, b = rng(1).normal(size=(30, 5)), rng(2).normal(size=(11, 5))
    brute = ((a[:, None] - b[None]) ** 2).sum(-1).min(1)
    assert np.allclose(M.nearest_distances(a, b), brute)


def test_delta_features_of_a_constant_window_are_zero():
    w = np.broadcast_to(rng().normal(size=(5, 1, 3)), (5, 8, 3))
    assert np.allclose(M.first_differences(w), 0.0)
    assert M.first_differences(w).shape == (5, 7, 3)


def test_parzen_with_one_centre_is_the_gaussian_density():
    centre = rng().normal(size=(1, 4))
    x = rng(1).normal(size=(6, 4))
    sigma = 0.7
    expected = stats.multivariate_normal(centre[0], sigma**2 * np.eye(4)).logpdf(x)
    assert np.allclose(M.parzen_log_likelihood(centre, x, sigma), expected)


def test_parzen_is_the_mean_of_the_component_densities():
    centres, x, sigma = rng(2).normal(size=(5, 3)), rng(3).normal(size=(4, 3)), 1.3
    dens = np.mean([stats.multivariate_normal(c, sigma**2 * np.eye(3)).pdf(x) for c in centres], axis=0)
    assert np.allclose(M.parzen_log_likelihood(centres, x, sigma), np.log(dens))


def test_parzen_bandwidth_choice_prefers_a_sensible_width():
    centres, val = rng(4).normal(size=(400, 2)), rng(5).normal(size=(200, 2))
    grid = np.array([0.01, 0.3, 20.0])
    sigma, scores = M.choose_parzen_sigma(centres, val, grid)
    assert sigma == 0.3 and scores.argmax() == 1


def test_an_exact_forecast_has_zero_error_and_errors_are_per_horizon():
    truth = rng().normal(size=(5, 30, 4))
    assert np.allclose(M.forecast_errors(truth, truth, (2, 7, 30)), 0.0)
    off = truth.copy()
    off[:, 6] += 2.0  # frame 7 after the prefix
    errors = M.forecast_errors(off, truth, (2, 7, 30))
    assert np.allclose(errors[:, 0], 0) and np.allclose(errors[:, 1], 4.0) and np.allclose(errors[:, 2], 0)


def test_gaussian_kl_matches_the_closed_form():
    # KL(N(μ, σ²) ‖ N(0, 1)) = ½(σ² + μ² − 1 − ln σ²), per dimension
    mu, var = np.array([0.5, -1.0]), np.array([2.0, 0.25])
    expected = 0.5 * np.sum(var + mu**2 - 1 - np.log(var))
    assert prior_fit.gaussian_kl(mu, np.diag(var), np.zeros(2), np.eye(2)) == pytest.approx(expected)
    assert prior_fit.gaussian_kl(mu, np.diag(var), mu, np.diag(var)) == pytest.approx(0.0, abs=1e-12)


def test_code_kl_is_near_zero_for_standard_normal_codes_and_large_for_collapsed_ones():
    assert prior_fit.code_gaussian_kl(rng().normal(size=(20000, 5))) < 0.01
    collapsed = rng().normal(size=(20000, 5)) * np.array([1, 1, 1, 1, 0.05])
    assert prior_fit.code_gaussian_kl(collapsed) > 2.0


def test_mmd_does_not_separate_one_distribution_and_separates_two():
    same = prior_fit.mmd_test(rng(1).normal(size=(150, 3)), rng(2).normal(size=(150, 3)), permutations=200)
    shifted = prior_fit.mmd_test(rng(1).normal(size=(150, 3)), rng(2).normal(size=(150, 3)) + 0.6, permutations=200)
    assert same.p_value > 0.01
    assert shifted.p_value < 0.01 and shifted.mmd2 > same.mmd2


def test_frechet_distance_of_a_shift_is_its_squared_length():
    a = rng().normal(size=(5000, 3))
    assert M.frechet_distance(a, a) == pytest.approx(0.0, abs=1e-8)
    assert M.frechet_distance(a, a + np.array([1.0, 2.0, 0.0])) == pytest.approx(5.0, rel=1e-6)


def test_a_planted_foot_does_not_skate_and_a_sliding_one_does():
    t = np.arange(30, dtype=float)
    planted = np.zeros((30, 1, 3))
    sliding = np.stack([t * 0.5, np.zeros(30), np.zeros(30)], axis=-1)[:, None]  # 0.5 cm per frame
    lifted = planted + np.array([0.0, 50.0, 0.0])
    assert M.foot_skating(planted, fps=30) == 0.0
    assert M.foot_skating(sliding, fps=30) == pytest.approx(15.0)
    # a foot in the air is not in contact: only the planted foot counts
    both = np.concatenate([sliding, lifted + t[:, None, None] * np.array([1.0, 0, 0])], axis=1)
    both[:, 1, 1] = 50.0
    assert M.foot_skating(both, fps=30) == pytest.approx(15.0)


def test_bootstrap_interval_covers_the_mean_and_the_verdict_follows_the_interval():
    values = rng().normal(loc=3.0, size=500)
    est = M.bootstrap_mean(values)
    assert est.low < 3.0 < est.high and est.low < est.value < est.high
    higher = M.difference_interval(values + 1.0, values)
    assert M.verdict(higher) == "higher"
    assert M.verdict(M.difference_interval(values, values + 1.0)) == "lower"
    assert M.verdict(M.difference_interval(values, rng(9).normal(loc=3.0, size=500))) == "no difference"


def test_seed_interval_is_a_t_interval():
    est = M.seed_interval(np.array([1.0, 2.0, 3.0]))
    half = stats.t.ppf(0.975, 2) * 1.0 / math.sqrt(3)
    assert est.value == 2.0 and est.low == pytest.approx(2.0 - half) and est.high == pytest.approx(2.0 + half)


def test_mmd_statistic_is_the_unbiased_estimate_written_out():
    x, y = rng(5).normal(size=(7, 2)), rng(6).normal(size=(5, 2)) + 0.3
    test = prior_fit.mmd_test(x, y, permutations=10, bandwidth=0.8)

    def k(a, b):
        return np.exp(-((a[:, None] - b[None]) ** 2).sum(-1) / (2 * 0.8**2))

    kxx, kyy, kxy = k(x, x), k(y, y), k(x, y)
    expected = (kxx.sum() - 7) / (7 * 6) + (kyy.sum() - 5) / (5 * 4) - 2 * kxy.mean()
    assert test.mmd2 == pytest.approx(expected)
