"""Chapter-8 measures as pure functions on arrays (no I/O, no models); the prior fit (Gaussian
KL, MMD test), which training logs too, is models/prior_fit.py.

Windows are `[N, T, D]` float arrays of z-scored pose vectors unless a function says
otherwise. Every function here has a unit test on data whose answer is known
(tests/python/test_metrics.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg
from scipy.special import logsumexp

from ..models.prior_fit import squared_distances

CHUNK = 1024  # rows per block in the pairwise computations: bounds memory to CHUNK × N floats


# --------------------------------------------------------------------------- intervals


@dataclass(frozen=True)
class Estimate:
    """A value with its 95 % interval."""

    value: float
    low: float
    high: float

    def to_dict(self) -> dict:
        return {"value": self.value, "low": self.low, "high": self.high}


def bootstrap_mean(values: np.ndarray, resamples: int = 1000, seed: int = 0) -> Estimate:
    """Mean of `values` [N] with a percentile-bootstrap 95 % interval."""
    values = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)  # [R]
    return Estimate(float(values.mean()), float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975)))


def seed_interval(values: np.ndarray) -> Estimate:
    """Mean over repeated runs (seeds) with a Student-t 95 % interval."""
    from scipy import stats

    values = np.asarray(values, dtype=np.float64)
    mean = float(values.mean())
    if len(values) < 2:
        return Estimate(mean, mean, mean)
    half = float(stats.t.ppf(0.975, len(values) - 1) * values.std(ddof=1) / math.sqrt(len(values)))
    return Estimate(mean, mean - half, mean + half)


def difference_interval(a: np.ndarray, b: np.ndarray, resamples: int = 1000, seed: int = 0) -> Estimate:
    """mean(a) − mean(b) with a bootstrap 95 % interval, a and b resampled independently."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    rng = np.random.default_rng(seed)
    da = a[rng.integers(0, len(a), size=(resamples, len(a)))].mean(axis=1)
    db = b[rng.integers(0, len(b), size=(resamples, len(b)))].mean(axis=1)
    diff = da - db
    return Estimate(float(a.mean() - b.mean()), float(np.quantile(diff, 0.025)), float(np.quantile(diff, 0.975)))


def _clip_index(clips: np.ndarray, n: int) -> tuple[np.ndarray, int]:
    """Each window's clip as 0 … C − 1 (the clips' sorted order) and C, from labels [N] of any kind."""
    clips = np.asarray(clips)
    if clips.shape != (n,):
        raise ValueError(f"clip labels of shape {clips.shape} for {n} windows: expected one label per window")
    if n == 0:
        raise ValueError("no windows: an interval needs at least one clip")
    labels, index = np.unique(clips, return_inverse=True)
    return index.reshape(-1), len(labels)


def clip_bootstrap_mean(values: np.ndarray, clips: np.ndarray, resamples: int = 1000, seed: int = 0) -> Estimate:
    """Mean of per-window `values` [N] with a 95 % interval by clip: a block bootstrap that
    resamples the clips (labels [N], one per window) with replacement and takes the mean of all
    the drawn clips' windows, a clip drawn twice counting twice (percentile interval).

    Windows cut from one clip overlap and share its performer, so they are not independent
    draws: resampling windows makes intervals several times too narrow; resampling clips
    keeps what a clip's windows share inside each draw. The value is the mean over all
    windows. With one window per clip (or windows identical within a clip and the same
    number per clip) this is bootstrap_mean of the clip means, draw for draw."""
    values = np.asarray(values, dtype=np.float64)
    index, count = _clip_index(clips, len(values))
    sums = np.bincount(index, weights=values, minlength=count)  # [C]
    sizes = np.bincount(index, minlength=count).astype(np.float64)  # [C]
    rng = np.random.default_rng(seed)
    drawn = rng.integers(0, count, size=(resamples, count))  # [R, C] clips drawn
    means = sums[drawn].sum(axis=1) / sizes[drawn].sum(axis=1)  # [R]
    return Estimate(float(values.mean()), float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975)))


def clip_difference_interval(
    a: np.ndarray, b: np.ndarray, clips: np.ndarray, resamples: int = 1000, seed: int = 0
) -> Estimate:
    """mean(a) − mean(b) of two measures of the same windows (a, b [N], paired by window:
    two models on the same test windows) with a 95 % interval resampled by clip
    (clip_bootstrap_mean of the per-window differences)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"paired measures of shapes {a.shape} and {b.shape}: expected one value per window in each")
    return clip_bootstrap_mean(a - b, clips, resamples, seed)


def one_window_per_clip(clips: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices (ascending) of one window drawn at random from each clip (labels [N]) → [C]:
    a set of windows with no two from one clip, for tests that assume independent samples
    (the MMD test, a permutation test) when windows overlap within clips."""
    index, count = _clip_index(clips, len(np.asarray(clips)))
    order = np.argsort(index, kind="stable")  # windows grouped by clip
    sizes = np.bincount(index, minlength=count)  # [C]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    picked = starts + np.minimum((rng.random(count) * sizes).astype(np.int64), sizes - 1)
    return np.sort(order[picked])


def verdict(difference: Estimate) -> str:
    """The rule every rendered finding follows: it holds when the 95 % interval of the
    difference excludes 0."""
    if difference.low > 0:
        return "higher"
    if difference.high < 0:
        return "lower"
    return "no difference"


# --------------------------------------------------------------------------- distances


def nearest_distances(queries: np.ndarray, pool: np.ndarray, exclude_self: bool = False) -> np.ndarray:
    """Squared distance of each query [N, F] to its nearest row of pool [M, F] → [N];
    `exclude_self` skips the pairing of row i with row i (queries and pool the same set)."""
    out = np.empty(len(queries))
    for start in range(0, len(queries), CHUNK):
        d = squared_distances(queries[start : start + CHUNK], pool)  # [chunk, M]
        if exclude_self:
            rows = np.arange(d.shape[0])
            d[rows, start + rows] = np.inf
        out[start : start + CHUNK] = d.min(axis=1)
    return out


def flatten_windows(windows: np.ndarray) -> np.ndarray:
    """[N, T, D] → [N, T·D]."""
    return windows.reshape(len(windows), -1)


def first_differences(windows: np.ndarray) -> np.ndarray:
    """[N, T, D] → [N, T − 1, D]: the Δ features of table 8.2's "-Δ" criteria."""
    return windows[:, 1:] - windows[:, :-1]


def per_frame_nearest(queries: np.ndarray, pool: np.ndarray, exclude_self: bool = False) -> np.ndarray:
    """Each query window's squared distance to its nearest pool window, divided by the
    number of frames (table 8.2: "normalised by the number of frames"); [N, T, D] → [N]."""
    frames = queries.shape[1]
    return nearest_distances(flatten_windows(queries), flatten_windows(pool), exclude_self) / frames


def generated_to_true(generated: np.ndarray, true: np.ndarray) -> np.ndarray:
    """G2T (table 8.2): per generated window, its per-frame distance to the nearest true one."""
    return per_frame_nearest(generated, true)


def true_to_generated(generated: np.ndarray, true: np.ndarray) -> np.ndarray:
    """T2G (table 8.2): per true window, its per-frame distance to the nearest generated one."""
    return per_frame_nearest(true, generated)


# --------------------------------------------------------------------------- Parzen (table 8.1)


def _parzen_from_distances(d: np.ndarray, n: int, f: int, sigma: float) -> np.ndarray:
    """Parzen log-densities from squared distances d [M, N] to the N centres in F dimensions."""
    norm = -math.log(n) - 0.5 * f * math.log(2 * math.pi * sigma * sigma)
    return logsumexp(-d / (2 * sigma * sigma), axis=1) + norm


def parzen_log_likelihood(centres: np.ndarray, queries: np.ndarray, sigma: float) -> np.ndarray:
    """Log-density of each query [M, F] under an isotropic Gaussian Parzen window of width
    `sigma` on `centres` [N, F] (Goodfellow et al. 2014, the thesis's [36]) → [M] nats.
    log p(x) = logsumexp_i(−‖x − cᵢ‖² / 2σ²) − log N − F/2 · log(2πσ²)."""
    n, f = centres.shape
    out = np.empty(len(queries))
    for start in range(0, len(queries), CHUNK):
        d = squared_distances(queries[start : start + CHUNK], centres, np.float32)  # [chunk, N]
        out[start : start + CHUNK] = _parzen_from_distances(d, n, f, sigma)
    return out


def choose_parzen_sigma(centres: np.ndarray, validation: np.ndarray, grid: np.ndarray) -> tuple[float, np.ndarray]:
    """The bandwidth of `grid` that gives validation windows the highest mean log-likelihood;
    returns it with the mean log-likelihood at every grid value. The distances are computed
    once for the whole grid."""
    n, f = centres.shape
    totals = np.zeros(len(grid))
    for start in range(0, len(validation), CHUNK):
        d = squared_distances(validation[start : start + CHUNK], centres, np.float32)  # [chunk, N]
        totals += [_parzen_from_distances(d, n, f, float(s)).sum() for s in grid]
    scores = totals / len(validation)
    return float(grid[int(np.argmax(scores))]), scores


# --------------------------------------------------------------------------- forecasting (table 8.3)


def forecast_errors(predicted: np.ndarray, truth: np.ndarray, horizons: tuple[int, ...]) -> np.ndarray:
    """Mean squared error per frame at each horizon: predicted, truth [N, H, D] hold the
    frames after the prefix (index 0 = the first frame after it); horizons count frames
    after the prefix from 1 → [N, len(horizons)]."""
    idx = np.asarray(horizons) - 1
    return ((predicted[:, idx] - truth[:, idx]) ** 2).mean(axis=2)


# --------------------------------------------------------------------------- beyond the thesis


def frechet_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Fréchet distance between Gaussians fitted to features a [N, F] and b [M, F]
    (the FID formula, Heusel et al. 2017): ‖μa − μb‖² + tr(Σa + Σb − 2 (Σa Σb)^½)."""
    mean_a, mean_b = a.mean(0), b.mean(0)
    cov_a, cov_b = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    root = linalg.sqrtm(cov_a @ cov_b)
    if np.iscomplexobj(root):
        root = root.real  # rounding leaves tiny imaginary parts
    return float(((mean_a - mean_b) ** 2).sum() + np.trace(cov_a + cov_b - 2 * root))


def foot_contacts(feet: np.ndarray, height_cm: float) -> np.ndarray:
    """Ground contact of each frame-to-frame step and foot: feet [T, F, 3] world positions
    (cm, y up); a step is in contact when the foot is within `height_cm` of the clip's lowest
    foot height at both its ends → [T − 1, F] bool. Height alone decides, so a sliding foot
    still counts as planted and its slide is measured."""
    above = feet[..., 1] - feet[..., 1].min()  # [T, F]
    return (above[1:] < height_cm) & (above[:-1] < height_cm)


def foot_skating(feet: np.ndarray, fps: float, height_cm: float = 4.0) -> float:
    """Mean horizontal foot speed (cm/s) during detected ground contact (0 when there is none):
    a foot planted on the ground should not slide."""
    contact = foot_contacts(feet, height_cm)  # [T-1, F]
    if not contact.any():
        return 0.0
    horizontal = np.linalg.norm((feet[1:] - feet[:-1])[..., [0, 2]], axis=-1)  # [T-1, F]
    return float(horizontal[contact].mean() * fps)


# --------------------------------------------------------------------------- foot skating, as the field measures it


SKATE_CONTACT_HEIGHT_CM = 2.0
SKATE_SPEED_CM_S = 15.0


@dataclass(frozen=True)
class Skating:
    """Foot skating over a set of frame-to-frame steps × foot points (skating())."""

    contact_steps: int  # steps (one point, one frame to the next) in ground contact
    skating_steps: int  # of those, the steps whose horizontal speed exceeds the threshold
    ratio: float  # skating_steps / contact_steps; 0 without contact
    mean_speed_cm_s: float  # mean horizontal speed over the skating steps; 0 without any

    def to_dict(self) -> dict:
        return {
            "contact_steps": self.contact_steps,
            "skating_steps": self.skating_steps,
            "ratio": self.ratio,
            "mean_speed_cm_s": self.mean_speed_cm_s,
        }


def _skating_of(contact_steps: int, skating_steps: int, speed_sum: float) -> Skating:
    return Skating(
        contact_steps,
        skating_steps,
        skating_steps / contact_steps if contact_steps else 0.0,
        speed_sum / skating_steps if skating_steps else 0.0,
    )


def skating(
    feet: np.ndarray,
    fps: float,
    contact_height_cm: float = SKATE_CONTACT_HEIGHT_CM,
    skate_speed_cm_s: float = SKATE_SPEED_CM_S,
) -> Skating:
    """Foot skating as the motion-generation literature measures it (GMD-style): feet [T, F, 3]
    are world positions (cm, y up) of F foot points over T frames (the ankles and the toes:
    a rolling foot moves its ankle forward while the toe is planted, so the ankle alone
    counts heel strike and toe-off as skating).

    Each point's floor is its own lowest height in the window. A point is in contact on a
    frame-to-frame step when it is within `contact_height_cm` of its floor on both frames
    (two consecutive frames), and skates on that step when its horizontal (x, z) speed then
    exceeds `skate_speed_cm_s`. The defaults, 2 cm and 15 cm/s, are for 30 fps windows in
    centimetres (the dataset's rate and unit): the two-frame rule spans 1/15 s there, so
    other rates change what counts as contact. A point that never comes down within the
    window still has a floor (its lowest height) and so still counts contact there."""
    feet = np.asarray(feet, dtype=np.float64)
    if feet.ndim != 3 or feet.shape[2] != 3:
        raise ValueError(f"feet of shape {feet.shape}: expected [T, F, 3] world positions")
    above = feet[..., 1] - feet[..., 1].min(axis=0)  # [T, F] each point over its own floor
    contact = (above[1:] < contact_height_cm) & (above[:-1] < contact_height_cm)  # [T-1, F]
    speed = np.linalg.norm((feet[1:] - feet[:-1])[..., [0, 2]], axis=-1) * fps  # [T-1, F] cm/s
    skates = contact & (speed > skate_speed_cm_s)
    return _skating_of(int(contact.sum()), int(skates.sum()), float(speed[skates].sum()))


def pooled_skating(parts: list[Skating]) -> Skating:
    """One Skating over several windows' steps (their counts summed, the mean speed weighted by
    skating steps): the ratio of all contact steps, not a mean of per-window ratios."""
    contact = sum(p.contact_steps for p in parts)
    skated = sum(p.skating_steps for p in parts)
    return _skating_of(contact, skated, sum(p.mean_speed_cm_s * p.skating_steps for p in parts))
