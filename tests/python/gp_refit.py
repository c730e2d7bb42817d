"""What an IK prior's tables *do*, for comparing a refit with the committed public/ik/gp-10.

A refit passes through k-means and L-BFGS-B (training/ik/prior.py), whose last bits depend on
the BLAS kernels a CPU picks and on thread counts, so the tables are compared by their
behaviour, not their bytes: μ*, Σ* and log N(θ | μ*, Σ*) at the golden fixture's targets
(tests/fixtures/ik_gp_golden.json), and the clusters by the adjusted Rand index of the
training frames' nearest-mean labels (invariant to the clusters' order).

Run as a script, it measures the spread of those quantities across thread counts and
OPENBLAS_CORETYPE settings and writes docs/results/gp-refit-spread.json, whose numbers set
test_ikprior.py's tolerances:

    .venv/bin/python tests/python/gp_refit.py --data .cache/bn2
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from training.ik import prior as ik  # noqa: E402
from training.retarget.corpus import cpu_model  # noqa: E402

SPREAD_FILE = REPO / "docs/results/gp-refit-spread.json"
QUANTITIES = ("mean", "covariance", "log_density")
# Thread counts × BLAS kernels a CPU may select (this wheel's OpenBLAS is DYNAMIC_ARCH: it
# picks one per CPU at start-up; OPENBLAS_CORETYPE forces one, OPENBLAS_L2_SIZE its blocking).
SETTINGS = (
    {"OMP_NUM_THREADS": "1"},
    {"OMP_NUM_THREADS": "2"},
    {"OMP_NUM_THREADS": "1", "OPENBLAS_CORETYPE": "Haswell", "OPENBLAS_L2_SIZE": "524288"},
    {"OMP_NUM_THREADS": "2", "OPENBLAS_CORETYPE": "Zen"},
    {"OMP_NUM_THREADS": "1", "OPENBLAS_CORETYPE": "Sandybridge", "OPENBLAS_L2_SIZE": "262144"},
)  # (Prescott, the SSE3 kernels, took over 25 CPU-minutes in k-means++ here and was left out)


def refit(cache_dir: Path, out: Path) -> ik.IKPrior:
    """gp-10 fitted again from the cache, as `python -m training ikprior` fits it."""
    from training.data.dataset import load_cache

    ik.build(load_cache(cache_dir), out, None, ik.IKPriorConfig(clusters=(10,)), log=lambda *_: None)
    return ik.read_prior(out / "ik/gp-10.json")


def behaviour(prior: ik.IKPrior, golden: dict) -> dict[str, np.ndarray]:
    """μ* [C, 60], Σ* [C, 60, 60] and log N(θ | μ*, Σ*) [C] at every golden case of this prior
    (θ: the fixture's pose near a cluster mean)."""
    cases = [c for c in golden["cases"] if c["prior"] == ik.prior_id(prior.clusters)]
    theta = np.array(next(c["theta"] for c in cases if "theta" in c))
    means, covariances, densities = [], [], []
    for case in cases:
        mean, weights = ik.predict(prior, np.array(case["target"]), case["mask"])
        cov = ik.covariance(prior, weights)
        means.append(mean)
        covariances.append(cov)
        densities.append(ik.log_density(theta, mean, cov))
    return {"mean": np.stack(means), "covariance": np.stack(covariances), "log_density": np.array(densities)}


def nearest_mean_labels(prior: ik.IKPrior, thetas: np.ndarray) -> np.ndarray:
    """[N] the index of each frame's nearest cluster mean."""
    d2 = (thetas**2).sum(1)[:, None] - 2 * thetas @ prior.means.T + (prior.means**2).sum(1)[None]  # [N, M]
    return d2.argmin(1)


def compare(a: ik.IKPrior, b: ik.IKPrior, golden: dict, thetas: np.ndarray) -> dict[str, float]:
    """Largest absolute difference of each quantity, and the clusters' adjusted Rand index."""
    from sklearn.metrics import adjusted_rand_score

    x, y = behaviour(a, golden), behaviour(b, golden)
    out = {q: float(np.abs(x[q] - y[q]).max()) for q in QUANTITIES}
    out["adjusted_rand_index"] = float(
        adjusted_rand_score(nearest_mean_labels(a, thetas), nearest_mean_labels(b, thetas))
    )
    return out


def _one(cache_dir: Path, result: Path) -> None:
    """One refit under the current environment, compared with the committed tables."""
    from training.data.dataset import load_cache

    golden = json.loads((REPO / "tests/fixtures/ik_gp_golden.json").read_text())
    committed = ik.read_prior(REPO / "public/ik/gp-10.json")
    with tempfile.TemporaryDirectory() as tmp:
        fitted = refit(cache_dir, Path(tmp))
    result.write_text(json.dumps(compare(committed, fitted, golden, ik.training_thetas(load_cache(cache_dir)))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=REPO / ".cache/bn2", help="a prepared cache of the real dataset")
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)  # internal: one setting's result file
    args = parser.parse_args()
    if args.one:
        _one(args.data, args.one)
        return
    runs = []
    base = {k: v for k, v in os.environ.items() if not k.startswith("OPENBLAS_") and k != "OMP_NUM_THREADS"}
    with tempfile.TemporaryDirectory() as tmp:
        for n, setting in enumerate(SETTINGS):
            result = Path(tmp) / f"{n}.json"
            subprocess.run(
                [sys.executable, __file__, "--data", str(args.data), "--one", str(result)],
                env=base | setting,
                check=True,
            )
            runs.append({"setting": setting, **json.loads(result.read_text())})
            print(json.dumps(runs[-1]))
    spread = {q: max(r[q] for r in runs) for q in QUANTITIES}
    spread["adjusted_rand_index"] = min(r["adjusted_rand_index"] for r in runs)
    doc = {
        "what": "largest difference of the refit gp-10 from public/ik/gp-10 over the settings (adjusted Rand index: smallest)",
        "command": "tests/python/gp_refit.py",
        "cpu": cpu_model(),
        "spread": spread,
        "runs": runs,
    }
    SPREAD_FILE.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {SPREAD_FILE.relative_to(REPO)}: {json.dumps(spread)}")


if __name__ == "__main__":
    main()
