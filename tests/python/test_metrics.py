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


# --------------------------------------------------------------------------- intervals by clip


def clustered(clips=40, per_clip=12, spread=1.0, noise=0.1, seed=0):
    """Per-window values whose clips differ by `spread` and whose windows differ within a clip
    by `noise`, with the clip labels (strings, in no particular order)."""
    r = rng(seed)
    level = r.normal(scale=spread, size=clips)
    labels = np.repeat([f"clip-{(7 * c) % clips:03d}" for c in range(clips)], per_clip)
    values = np.repeat(level, per_clip) + r.normal(scale=noise, size=clips * per_clip)
    return values, labels


def test_with_identical_windows_within_clips_the_clip_interval_is_that_of_the_clip_means():
    means = rng(3).normal(size=25)
    labels = np.repeat(np.arange(25), 8)
    values = np.repeat(means, 8)
    by_clip = M.clip_bootstrap_mean(values, labels, resamples=500, seed=4)
    of_means = M.bootstrap_mean(means, resamples=500, seed=4)
    assert by_clip.value == pytest.approx(of_means.value)
    assert by_clip.low == pytest.approx(of_means.low) and by_clip.high == pytest.approx(of_means.high)
    # the windows shuffled: the same clips, the same interval
    order = rng(5).permutation(len(values))
    shuffled = M.clip_bootstrap_mean(values[order], labels[order], resamples=500, seed=4)
    assert shuffled.low == pytest.approx(by_clip.low) and shuffled.high == pytest.approx(by_clip.high)


def test_clip_intervals_are_wider_than_window_intervals_on_clustered_data():
    values, labels = clustered()
    by_clip, by_window = M.clip_bootstrap_mean(values, labels), M.bootstrap_mean(values)
    assert by_clip.value == pytest.approx(values.mean()) and by_clip.low < by_clip.value < by_clip.high
    assert by_clip.high - by_clip.low > 2.5 * (by_window.high - by_window.low)
    # the clip interval is about the clip means' standard error: ~1 / √40 each side of the mean
    assert 0.5 < (by_clip.high - by_clip.low) / (2 * 1.96 * np.std(values) / math.sqrt(40)) < 1.5


def test_clip_bootstrap_weights_clips_by_their_windows():
    """A clip drawn counts all its windows: the value is the mean over windows, not of clip means."""
    values = np.array([0.0, 0.0, 0.0, 3.0])
    labels = np.array(["a", "a", "a", "b"])
    est = M.clip_bootstrap_mean(values, labels, resamples=2000)
    assert est.value == pytest.approx(0.75) and est.low == 0.0 and est.high == 3.0


def test_clip_difference_is_paired_by_window_and_resampled_by_clip():
    values, labels = clustered(seed=1)
    shift = values + 0.05  # a small, constant improvement per window: paired, it holds
    diff = M.clip_difference_interval(shift, values, labels)
    assert diff.value == pytest.approx(0.05) and diff.low == pytest.approx(0.05) and diff.high == pytest.approx(0.05)
    assert M.verdict(diff) == "higher"
    # unpaired, the clips' spread would hide it
    assert M.verdict(M.difference_interval(shift, values)) == "no difference"
    # a difference that is one clip's alone does not hold when resampled by clip
    one_clip = values + np.where(labels == labels[0], 5.0, 0.0)
    assert M.verdict(M.clip_difference_interval(one_clip, values, labels)) == "no difference"
    with pytest.raises(ValueError, match="paired"):
        M.clip_difference_interval(values, values[:-1], labels)


def test_clip_intervals_are_seeded():
    values, labels = clustered(seed=2)
    assert M.clip_bootstrap_mean(values, labels, seed=7) == M.clip_bootstrap_mean(values, labels, seed=7)
    assert M.clip_bootstrap_mean(values, labels, seed=7) != M.clip_bootstrap_mean(values, labels, seed=8)
    other = values[::-1]
    assert M.clip_difference_interval(values, other, labels, seed=3) == M.clip_difference_interval(
        values, other, labels, seed=3
    )
    first = M.one_window_per_clip(labels, rng(11))
    assert np.array_equal(first, M.one_window_per_clip(labels, rng(11)))
    assert not np.array_equal(first, M.one_window_per_clip(labels, rng(12)))


def test_one_window_per_clip_takes_exactly_one_of_each_at_random():
    _, labels = clustered(clips=30, per_clip=5, seed=3)
    sizes = np.array([1, 2, 3, 50])
    uneven = np.repeat(["d", "c", "b", "a"], sizes)
    picks = M.one_window_per_clip(uneven, rng(0))
    assert len(picks) == 4 and np.all(np.diff(picks) > 0)
    assert sorted(uneven[picks]) == ["a", "b", "c", "d"]
    seen = {int(i) for s in range(200) for i in M.one_window_per_clip(labels, rng(s))}
    assert seen == set(range(len(labels)))  # every window of every clip can be drawn
    counts = np.bincount([M.one_window_per_clip(uneven, rng(s))[3] for s in range(3000)], minlength=56)[6:]
    assert counts.min() > 20  # the 50-window clip's windows come about evenly (60 expected each)


# --------------------------------------------------------------------------- skating (GMD-style)


def foot(frames=31, x_per_frame=0.0, height=0.0):
    """One foot point [T, 1, 3]: at `height` cm, moving `x_per_frame` cm along x each frame."""
    t = np.arange(frames, dtype=float)
    return np.stack([t * x_per_frame, np.full(frames, height), np.zeros(frames)], axis=-1)[:, None]


def test_a_planted_foot_skates_zero():
    planted = foot() + np.array([12.0, 3.0, -4.0])
    out = M.skating(planted, fps=30)
    assert out == M.Skating(contact_steps=30, skating_steps=0, ratio=0.0, mean_speed_cm_s=0.0)


def test_a_foot_sliding_on_the_floor_at_30_cm_s_skates_every_contact_step():
    sliding = foot(x_per_frame=1.0)  # 1 cm per frame at 30 fps
    out = M.skating(sliding, fps=30)
    assert out.contact_steps == 30 and out.skating_steps == 30
    assert out.ratio == 1.0 and out.mean_speed_cm_s == pytest.approx(30.0)
    slow = M.skating(foot(x_per_frame=0.4), fps=30)  # 12 cm/s: under 15 cm/s, in contact but not skating
    assert slow.contact_steps == 30 and slow.ratio == 0.0
    # the speed is horizontal only: sinking 1 cm a frame within the contact band is no skate
    vertical = foot(frames=3) + np.array([0.0, 1.0, 0.0]) * np.arange(3)[:, None, None] * -0.5
    assert M.skating(vertical, fps=30).skating_steps == 0


def test_a_foot_in_the_air_has_no_contact():
    t = np.arange(31)
    step = foot()
    air = (t >= 5) & (t <= 25)
    step[air, 0, 1] = 20.0  # lifted for frames 5-25 …
    step[:, 0, 0] = 3.0 * np.clip(t - 4, 0, 21)  # … and moved 63 cm forward while up, at 90 cm/s
    out = M.skating(step, fps=30)
    assert out.contact_steps == 8 and out.skating_steps == 0  # frames 0-4 and 26-30 on the floor, standing
    # a window cut within the swing has no floor in it: its lowest point is taken as one (what per-window floors cost)
    assert M.skating(step[6:25], fps=30).contact_steps == 18
    # contact needs two consecutive frames: a foot that touches down on single frames never is
    tapping = foot(frames=10)
    tapping[1::2, 0, 1] = 5.0
    assert M.skating(tapping, fps=30).contact_steps == 0


def test_each_point_has_its_own_floor():
    ankle = foot(height=8.0)  # planted, 8 cm up
    toe = foot(x_per_frame=1.0, height=0.0)  # sliding on the floor
    lifted_toe = foot(x_per_frame=1.0, height=20.0)  # sliding, its lowest height 20 cm: its own floor
    both = M.skating(np.concatenate([ankle, toe], axis=1), fps=30)
    assert both.contact_steps == 60 and both.skating_steps == 30 and both.ratio == 0.5
    assert both.mean_speed_cm_s == pytest.approx(30.0)
    assert M.skating(np.concatenate([ankle, lifted_toe], axis=1), fps=30).skating_steps == 30
    # thresholds are arguments: 10 cm of contact band, 40 cm/s before a slide counts
    assert M.skating(toe, fps=30, skate_speed_cm_s=40.0).skating_steps == 0
    assert (
        M.skating(np.concatenate([ankle + [0, 5.0, 0], toe], axis=1), fps=30, contact_height_cm=10.0).contact_steps
        == 60
    )


def test_pooled_skating_counts_all_steps():
    parts = [
        M.skating(foot(x_per_frame=1.0), fps=30),
        M.skating(foot(), fps=30),
        M.skating(foot(x_per_frame=2.0), fps=30),
    ]
    pooled = M.pooled_skating(parts)
    assert pooled.contact_steps == 90 and pooled.skating_steps == 60
    assert pooled.ratio == pytest.approx(2 / 3) and pooled.mean_speed_cm_s == pytest.approx(45.0)
    assert M.pooled_skating([]) == M.Skating(0, 0, 0.0, 0.0)
    assert pooled.to_dict()["ratio"] == pooled.ratio
