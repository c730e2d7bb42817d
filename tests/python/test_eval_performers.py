"""Other performers as a second test set (training/eval/performers.py): a part of the archive
through the retargeter, its windows, the reconstruction error and mean-pose floor in cm, the
rows by folder and for the walks, and the familiarity readout's verdicts. The archive is a small
one each test session writes itself from the project's synthetic rigs (retarget/fixtures.py);
one test reads the real archive's validation part when it is beside the repository."""

import io
import os
import tarfile
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import REPO
from training.data.bvh import write_bvh
from training.data.performers import split_members
from training.data.pose import read_pose_spec
from training.eval import performers as P
from training.export import familiarity
from training.export.fixtures import synthetic_motion
from training.models import drive
from training.models.config import TrainConfig
from training.models.model import Autoencoder
from training.retarget.fixtures import source_bvh, stand_motion

SPEC = read_pose_spec(REPO / "public/skeleton.json")
FPS, WINDOW, STRIDE = 30.0, 8, 4
REAL_ARCHIVE = Path(
    os.environ.get("MOTION_LAB_OTHER_PERFORMERS", REPO.parent / "shared/datasets/other-performers.tar.xz")
)
TOP = "other-performers"
CC, IDLE, DANCE = (f"{TOP}/{f}" for f in P.FOLDERS)


def _bvh(rig: str, motion: str, frames: int) -> str:
    """A clip of `frames` frames at 30 fps on fixture rig `rig`, written at the rig's own rate
    (Character Creator 60 fps, Blender 24, Poser 120). Character Creator's rest pose does not
    stand, so it gets the standing motion (retarget/fixtures.py's FIXTURE_FILES says why)."""
    rotations, translations = (
        stand_motion(SPEC, frames) if motion == "stand" else synthetic_motion(SPEC.skeleton, frames=frames)
    )
    return write_bvh(source_bvh(rig, SPEC, rotations, translations, 1.0 / 30.0))


@pytest.fixture(scope="module")
def archive(tmp_path_factory) -> Path:
    """other-performers/… as the real archive lays it out: validation has two Character Creator
    clips (one a walk by the rule), the same Character Creator file under reactidle/ (the
    folder, not the rig, decides whether the first frame goes), a Poser clip shorter than a
    window and a file that is no BVH; test and train-allowed one or two clips; a rest pose, a
    README and a licence in no part."""
    cc = _bvh("cc-twist-bones-60fps", "stand", 40)  # 79 frames at 60 fps
    files = {
        f"{CC}/001_01.bvh": cc,
        f"{CC}/002_01.bvh": cc,
        f"{IDLE}/genuine_004_genuine.bvh": cc,
        f"{IDLE}/acted_008_acted.bvh": "HIERARCHY\nROOT pelvis\n{\n",
        f"{DANCE}/salsa_02.bvh": _bvh("poser-apose-120fps", "walk", 6),
        f"{CC}/007_01.bvh": cc,
        f"{IDLE}/acted_001_acted.bvh": _bvh("blender-no-hands-zup", "walk", 30),
        f"{CC}/005_01.bvh": cc,
        f"{DANCE}/standard.bvh": _bvh("poser-apose-120fps", "walk", 2),
        f"{TOP}/README.md": "# other-performers (synthetic)\n",
        f"{IDLE}/LICENSE.txt": "MIT\n",
    }
    path = tmp_path_factory.mktemp("performers") / "other-performers.tar.xz"
    with tarfile.open(path, "w:xz") as tar:
        for name, text in files.items():
            data = text.encode()
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return path


@pytest.fixture(scope="module")
def validation(archive):
    return P.performer_clips(archive, SPEC, "validation", FPS, WINDOW)


def resampled(frames: int, fps_from: float) -> int:
    """Frames of a clip of `frames` frames at `fps_from` resampled to FPS (pose.resample_local)."""
    return int(np.floor((frames - 1) * FPS / fps_from + 1e-3)) + 1


def test_a_part_holds_its_clips_sorted_by_name_and_nothing_of_the_other_parts(archive, validation):
    clips, left_out = validation
    assert [c.name for c in clips] == [f"{CC}/001_01.bvh", f"{CC}/002_01.bvh", f"{IDLE}/genuine_004_genuine.bvh"]
    assert [lo.name for lo in left_out] == [f"{DANCE}/salsa_02.bvh", f"{IDLE}/acted_008_acted.bvh"]
    assert [(c.folder, c.performer) for c in clips] == [
        ("cmu-on-cc-rig", "cmu-subject-1"),
        ("cmu-on-cc-rig", "cmu-subject-2"),
        ("reactidle", "reactidle-person-4"),
    ]
    test_clips, test_left = P.performer_clips(archive, SPEC, "test", FPS, WINDOW)
    assert [c.name for c in test_clips] == [f"{CC}/007_01.bvh", f"{IDLE}/acted_001_acted.bvh"] and test_left == []
    assert test_clips[1].source_fps == pytest.approx(24.0, abs=1e-3)
    assert test_clips[1].frames == resampled(test_clips[1].source_frames, 24.0)
    with pytest.raises(ValueError, match="part 'val'"):
        P.performer_clips(archive, SPEC, "val", FPS, WINDOW)


def test_the_character_creator_clips_lose_their_first_frame(validation):
    clips, _ = validation
    cc, same_file_elsewhere = clips[0], clips[2]
    assert cc.source_frames == same_file_elsewhere.source_frames == 79 and cc.source_fps == pytest.approx(60.0, 1e-4)
    assert same_file_elsewhere.frames == resampled(79, 60.0) == 40
    assert cc.frames == resampled(78, 60.0) == 39
    assert cc.poses.shape == (39, SPEC.dim) and np.isfinite(cc.poses).all()


def test_a_clip_shorter_than_a_window_or_refused_is_left_out_with_why(validation):
    _, (short, broken) = validation
    assert short.frames == 6 < WINDOW and "shorter than one window of 8" in short.reason
    assert broken.frames is None and "acted_008_acted.bvh" in broken.reason and "MOTION" in broken.reason
    assert short.to_dict() == {"name": short.name, "frames": 6, "reason": short.reason}


def clip(name: str, poses: np.ndarray) -> P.PerformerClip:
    return P.PerformerClip(f"{TOP}/{name}", name.split("/")[0], None, len(poses), 30.0, poses)


def test_windows_are_the_clips_frames_and_the_index_says_whose():
    lengths = (20, 5, 8, 11)  # the 5-frame clip is shorter than a window
    clips = [clip(f"reactidle/c{k}.bvh", 1000.0 * k + np.arange(n * 2.0).reshape(n, 2)) for k, n in enumerate(lengths)]
    windows, index = P.clip_windows(clips, WINDOW, STRIDE)
    assert windows.shape == (len(index), WINDOW, 2)
    starts = {0: [0, 4, 8, 12], 2: [0], 3: [0]}  # full windows only: 20 frames hold 4, 11 hold 1
    assert index.tolist() == [k for k, s in starts.items() for _ in s]
    n = 0
    for k, first in starts.items():
        for s in first:
            assert np.array_equal(windows[n], clips[k].poses[s : s + WINDOW])
            n += 1
    empty, none = P.clip_windows(clips[1:2], WINDOW, STRIDE)
    assert empty.shape == (0, WINDOW, 2) and none.shape == (0,)


def moving_windows(count: int, seed: int = 0, scale: float = 0.2) -> np.ndarray:
    """[count, W, D] pose vectors about the reference pose, root height and travel varying."""
    rng = np.random.default_rng(seed)
    poses = rng.normal(scale=scale, size=(count, WINDOW, SPEC.dim))
    poses[..., 0] = 90.0 + rng.normal(size=(count, WINDOW))
    return poses


def test_a_model_that_returns_its_input_reconstructs_at_zero_cm(monkeypatch):
    seen = {}

    def identity(ae, poses, styles):
        seen["styles"] = styles
        return poses.copy()

    monkeypatch.setattr(drive, "reconstruct", identity)
    windows = moving_windows(5)
    assert P.reconstruction_cm(object(), SPEC, windows).tolist() == [0.0] * 5
    assert seen["styles"].tolist() == [P.DEFAULT_STYLE] * 5
    off = windows.copy()
    off[..., 1:4] += 3.0  # root travel and turning: not counted with the body in place
    monkeypatch.setattr(drive, "reconstruct", lambda ae, poses, styles: off)
    assert P.reconstruction_cm(object(), SPEC, windows).tolist() == [0.0] * 5
    off[..., 20] += 0.3  # a joint turned 0.3 rad: counted
    assert (P.reconstruction_cm(object(), SPEC, windows) > 0.1).all()


@pytest.mark.parametrize("kind", ["sae", "casae", "asfsae", "dasae"])
def test_every_kind_reconstructs_unlabelled_windows(kind):
    """An untrained small model of each style input kind (none, one-hot into the encoder too,
    one-hot into the decoder, its own code): finite errors, one per window."""
    torch.manual_seed(0)
    config = TrainConfig(kind=kind, latent_dim=4, encoder_sizes=(8, 8, 4), decoder_sizes=(8, 8), window=WINDOW)
    ae = Autoencoder(config, SPEC.dim, 3, torch.zeros(SPEC.dim), torch.ones(SPEC.dim)).eval()
    errors = P.reconstruction_cm(ae, SPEC, moving_windows(3))
    assert errors.shape == (3,) and np.isfinite(errors).all() and (errors > 0).all()


def test_the_floor_is_zero_for_a_clip_that_is_the_mean_pose_throughout():
    mean_pose = moving_windows(1, seed=4)[0, 0]
    still = np.broadcast_to(mean_pose, (3, WINDOW, SPEC.dim)).copy()
    still[..., :4] = moving_windows(3, seed=5)[..., :4]  # root height and travel are the clip's: not counted
    assert P.mean_pose_floor_cm(SPEC, mean_pose, still).tolist() == [0.0] * 3
    assert (P.mean_pose_floor_cm(SPEC, mean_pose, moving_windows(3, seed=6)) > 1.0).all()


def test_the_rows_group_by_folder_and_walk_and_list_every_clip(monkeypatch, validation):
    clips, left_out = validation
    monkeypatch.setattr(drive, "reconstruct", lambda ae, poses, styles: poses.copy())
    mean_pose = np.zeros(SPEC.dim)
    rows = P.performer_rows(object(), SPEC, clips, left_out, mean_pose, WINDOW, STRIDE)
    windows = [len(familiarity.window_starts(c.frames, WINDOW, STRIDE)) for c in clips]  # 39, 39, 40 frames
    assert windows == [8, 8, 9]
    assert rows["overall"]["clips"] == 3 and rows["overall"]["windows"] == sum(windows)
    assert rows["overall"]["error_cm"] == {"value": 0.0, "low": 0.0, "high": 0.0}
    assert rows["overall"]["mean_pose_cm"]["value"] > 0 and rows["overall"]["ratio_to_mean_pose"]["value"] == 0.0
    assert {f: r["clips"] for f, r in rows["folders"].items()} == {
        "cmu-on-cc-rig": 2,
        "reactidle": 1,
        "cmu-dance-on-daz-rig": 0,
    }
    assert rows["walks"]["clips"] == 1 and rows["walks"]["windows"] == 8  # 002_01
    assert rows["clip_error_cm"] == {c.name: 0.0 for c in clips}
    index = P.clip_windows(clips, WINDOW, STRIDE)[1]
    listed = P.clip_list(clips, index, np.arange(len(index), dtype=float))
    assert [(c["name"], c["frames"], c["windows"], c["walk"]) for c in listed] == [
        (c.name, c.frames, w, c.name.endswith("002_01.bvh")) for c, w in zip(clips, windows)
    ]
    assert [c["mean_pose_cm"] for c in listed] == [3.5, 11.5, 20.0]  # the mean of each clip's window numbers
    assert rows["left_out"] == [lo.to_dict() for lo in left_out]
    again = P.performer_rows(object(), SPEC, clips, left_out, mean_pose, WINDOW, STRIDE, floor_cm=np.ones(25))
    assert again["overall"]["mean_pose_cm"] == {"value": 1.0, "low": 1.0, "high": 1.0}  # the caller's floor


def test_the_walk_rule():
    walks = ["002_01", "002_02", "007_01", "007_12"]
    others = ["002_03", "002_10", "001_01", "003_01", "005_01", "006_01"]
    assert all(P.is_walk(f"{CC}/{n}.bvh") for n in walks)
    assert not any(P.is_walk(f"{CC}/{n}.bvh") for n in others)
    assert not P.is_walk(f"{DANCE}/salsa_02.bvh") and not P.is_walk(f"{IDLE}/genuine_002_genuine.bvh")


def test_the_familiarity_shares_are_of_clips_placed_as_the_app_places_them(monkeypatch):
    """The stand-in model decodes every window as the mean pose, so a clip's error is its
    distance from it: the clip that is the mean pose reads typical, one a little off unusual,
    one further off far outside, against a scale set between them."""
    mean_pose = np.zeros(SPEC.dim)
    mean_pose[0] = 90.0
    clips = [clip(f"reactidle/c{k}.bvh", np.tile(mean_pose, (30, 1))) for k in range(3)]
    for k, c in enumerate(clips):
        c.poses[:, 20] += 0.1 * k
    monkeypatch.setattr(familiarity, "reconstruct", lambda ae, poses, styles: np.broadcast_to(mean_pose, poses.shape))
    errors = P.mean_pose_floor_cm(SPEC, mean_pose, np.stack([c.poses[:WINDOW] for c in clips]))
    assert errors[0] == 0.0 < errors[1] < errors[2]
    between = [(errors[0] + errors[1]) / 2, (errors[1] + errors[2]) / 2]
    percentiles = {"p50": 0.0, "p90": between[0], "p99": between[1]}
    scale = {"window": WINDOW, "stride": familiarity.FAMILIARITY_STRIDE} | {
        "median_window_cm": percentiles,
        "worst_window_cm": percentiles,
    }
    out = P.familiarity_distribution(object(), SPEC, clips, scale)
    assert [c["verdict"] for c in out["clips"].values()] == ["typical", "unusual", "far-outside"]
    assert out["unit"] == "clips" and out["overall"]["shares"] == dict.fromkeys(P.VERDICTS, 1 / 3)
    assert out["folders"]["reactidle"]["clips"] == 3 and out["folders"]["cmu-on-cc-rig"]["clips"] == 0
    # the further out of median and worst window: a typical median with a far worst window is far outside
    assert P.familiarity_verdict(0.0, 99.0, scale) == "far-outside"
    assert P.familiarity_verdict(between[1], between[0], scale) == "unusual"


@pytest.mark.skipif(not REAL_ARCHIVE.exists(), reason=f"{REAL_ARCHIVE} not present; its clips are never committed")
def test_the_real_archives_validation_part(capsys):
    """37 clips by the split; at 30 fps with 51-frame windows one is left out: CMU 02_03 (a run
    of 86 frames at 60 fps, 43 after the T-pose frame at 30)."""
    with tarfile.open(REAL_ARCHIVE) as tar:
        members = split_members(m.name for m in tar.getmembers() if m.isfile())["validation"]
    started = time.time()
    clips, left_out = P.performer_clips(REAL_ARCHIVE, SPEC, "validation", FPS, 51)
    seconds = time.time() - started
    assert len(members) == 37
    assert sorted([c.name for c in clips] + [lo.name for lo in left_out]) == members
    assert [(lo.name, lo.frames) for lo in left_out] == [(f"{CC}/002_03.bvh", 43)]
    assert {f: sum(c.folder == f for c in clips) for f in P.FOLDERS} == {
        "cmu-on-cc-rig": 12,
        "reactidle": 6,
        "cmu-dance-on-daz-rig": 18,
    }
    assert all(np.isfinite(c.poses).all() for c in clips)
    windows, _ = P.clip_windows(clips, 51, P.PERFORMER_STRIDE)
    with capsys.disabled():
        print(f"\nvalidation: {len(clips)} clips, {len(left_out)} left out, {len(windows)} windows, {seconds:.1f} s")
