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
            write_bvh(local_to_bvh(skeleton, rotations, translations, 1 / 30))
        )
    out = folder.parent / "cache"
    prepare(folder, out, quiet=True)
    return out


def assert_same_numbers(got, want, rtol: float, atol: float, where: str = "") -> None:
    """Two parsed JSON documents: the same structure (keys, lengths, strings, booleans) exactly,
    numbers within atol + rtol·|want|: regenerated floats differ from committed ones in the
    last bits from one CPU's BLAS kernels to another's, so files are never compared as bytes."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and got.keys() == want.keys(), f"{where}: keys {sorted(got)} != {sorted(want)}"
        for key in want:
            assert_same_numbers(got[key], want[key], rtol, atol, f"{where}.{key}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{where}: length {len(got)} != {len(want)}"
        for n, (a, b) in enumerate(zip(got, want)):
            assert_same_numbers(a, b, rtol, atol, f"{where}[{n}]")
    elif isinstance(want, (int, float)) and not isinstance(want, bool):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), f"{where}: {got!r} is not a number"
        assert abs(got - want) <= atol + rtol * abs(want), f"{where}: {got} != {want} (atol {atol}, rtol {rtol})"
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


def assert_same_bvh(got, want, tolerance: float, where: str) -> None:
    """Two parsed BVH files: hierarchy, channel names and frame count exactly; offsets, end sites,
    frame time and motion within `tolerance` (file units and degrees; an angle a turn apart is
    the same angle)."""
    import numpy as np

    assert got.names == want.names and got.channels == want.channels, f"{where}: another hierarchy"
    assert np.array_equal(got.parents, want.parents) and got.end_sites.keys() == want.end_sites.keys(), where
    assert got.motion.shape == want.motion.shape, f"{where}: {got.motion.shape} != {want.motion.shape}"
    assert abs(got.frame_time - want.frame_time) <= 1e-9, where
    assert np.abs(got.offsets - want.offsets).max(initial=0.0) <= tolerance, f"{where}: offsets"
    for j, site in want.end_sites.items():
        assert np.abs(got.end_sites[j] - site).max() <= tolerance, f"{where}: end site of {want.names[j]}"
    rotation = np.array([c.endswith("rotation") for joint in want.channels for c in joint])  # [C]
    difference = np.abs(got.motion - want.motion)
    difference[:, rotation] = np.minimum(difference[:, rotation] % 360.0, 360.0 - difference[:, rotation] % 360.0)
    frame, channel = np.unravel_index(difference.argmax(), difference.shape) if difference.size else (0, 0)
    assert difference.max(initial=0.0) <= tolerance, (
        f"{where}: frame {frame}, channel {channel} differs by {difference[frame, channel]:.3g} (> {tolerance})"
    )
