import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))


def dataset_path() -> Path | None:
    """The real dataset: $MOTION_LAB_DATA, else the shared archive beside the repository."""
    candidate = Path(os.environ.get("MOTION_LAB_DATA", REPO.parent / "shared/datasets/bandai-namco-motion-2.tar.xz"))
    return candidate if candidate.exists() else None


@pytest.fixture(scope="session")
def real_dataset() -> Path:
    path = dataset_path()
    if path is None:
        pytest.skip("real dataset not present (set MOTION_LAB_DATA)")
    return path


@pytest.fixture(scope="session")
def real_cache(real_dataset, tmp_path_factory) -> Path:
    """A prepared cache of the real dataset: $MOTION_LAB_CACHE, else .cache/bn2, else prepared
    now (default seed) into a temporary folder."""
    from training.data.dataset import prepare
    for candidate in (os.environ.get("MOTION_LAB_CACHE"), REPO / ".cache/bn2"):
        if candidate and (Path(candidate) / "meta.json").exists():
            return Path(candidate)
    out = tmp_path_factory.mktemp("real") / "cache"
    prepare(real_dataset, out, quiet=True)
    return out


@pytest.fixture(scope="session")
def dataset_skeleton():
    from training.data.bvh import parse_bvh
    from training.data.skeleton import Skeleton
    return Skeleton.from_bvh(parse_bvh((REPO / "tests/fixtures/synthetic.bvh").read_text(), "synthetic.bvh"))


@pytest.fixture(scope="session")
def synthetic_text() -> str:
    return (REPO / "tests/fixtures/synthetic.bvh").read_text()


def write_synthetic_cache(folder: Path, clips: int, frames: int, skeleton) -> Path:
    """A prepared cache of `clips` synthetic walks (three styles) of the dataset skeleton,
    written as BVH into `folder` and prepared beside it; returns the cache folder."""
    from training.data.bvh import write_bvh
    from training.data.dataset import prepare
    from training.data.pose import local_to_bvh
    from training.export.fixtures import synthetic_motion
    folder.mkdir(parents=True)
    for k in range(clips):
        style = ["normal", "elderly", "active"][k % 3]
        rotations, translations = synthetic_motion(skeleton, frames=frames, seed=k)
        (folder / f"dataset-2_walk_{style}_{k:03d}.bvh").write_text(
            write_bvh(local_to_bvh(skeleton, rotations, translations, 1 / 30)))
    out = folder.parent / "cache"
    prepare(folder, out, quiet=True)
    return out
