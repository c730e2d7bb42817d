"""What git holds stays small: no big files outside public/ and docs/images/, no optimiser state
in any checkpoint, a bounded total. Checks the files a commit of the working tree would hold
(tracked, plus untracked ones that .gitignore lets through)."""

import subprocess

import pytest
import torch

from conftest import REPO

MAX_FILE_BYTES = 2 * 1024 * 1024
# 8.5 MiB of it are the shipped models' weights-only checkpoints and 1.1 MiB the style-transfer
# judges (shipped.JUDGES); fixtures, results and docs the rest. Raised from 12 MiB when the rig
# corpus's results and fixture rigs left 3 KB for the next results files, from 13 MiB for the
# judges that eval/transfer.py reads, and from 14 MiB for the screens of the other-people and
# style-transfer issues (docs/results/people-screen.json, transfer-screen.json) and the next
# release's DASAE+ weights (~1.4 MiB) beside the shipped DASAE, and from 16 MiB for the release's
# comparison with the last (docs/results/last-release/eval.json, 0.5 MiB) and its sanity report,
# and from 18 MiB for the classifiers a transfer loss reads (shipped.LOSS_CLASSIFIERS, 1.2 MiB)
# and latent-space IK's golden fixture and benchmark set.
MAX_TOTAL_BYTES = 20 * 1024 * 1024
EXEMPT = ("public/", "docs/images/")  # the shipped app's assets and the README's pictures


@pytest.fixture(scope="module")
def committed_files():
    try:
        listing = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=REPO,
            capture_output=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        pytest.skip(f"not a git checkout ({error})")
    paths = sorted({p for p in listing.decode().split("\0") if p})
    return [p for p in paths if (REPO / p).is_file()]  # deleted but not yet staged: not committed


def optim_keys(tree, path=""):
    if not isinstance(tree, dict):
        return []
    found = [f"{path}/{k}" for k in tree if str(k).startswith("optim")]
    return found + [p for k, v in tree.items() for p in optim_keys(v, f"{path}/{k}")]


def test_no_big_file_outside_public_and_docs_images(committed_files):
    sizes = {p: (REPO / p).stat().st_size for p in committed_files if not p.startswith(EXEMPT)}
    big = {p: s for p, s in sizes.items() if s > MAX_FILE_BYTES}
    assert not big, f"files over {MAX_FILE_BYTES / 2**20:.0f} MiB: {big}"
    total = sum(sizes.values())
    largest = sorted(sizes.items(), key=lambda item: -item[1])[:5]
    assert total <= MAX_TOTAL_BYTES, f"{total / 2**20:.1f} MiB outside {EXEMPT}; largest: {largest}"


def test_no_checkpoint_holds_optimiser_state(committed_files):
    checkpoints = [p for p in committed_files if p.endswith(".pt")]
    assert checkpoints, "no tracked checkpoint: checkpoints/<id>/weights.pt are expected"
    for path in checkpoints:
        state = torch.load(REPO / path, map_location="cpu", weights_only=False)
        assert not optim_keys(state), f"{path} holds optimiser state: {optim_keys(state)}"
