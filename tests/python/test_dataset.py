import json
import tarfile

import numpy as np
import pytest

from training.__main__ import main
from training.data.bvh import write_bvh
from training.data.dataset import (
    CacheError,
    Clip,
    DatasetError,
    SplitConfig,
    format_report,
    load_cache,
    prepare,
    report_document,
    split_clips,
    split_hash,
)
from training.data.pose import decode, forward_kinematics, local_to_bvh
from training.export.fixtures import synthetic_motion

CONTENTS = ["walk", "run"]
STYLES = ["normal", "elderly"]


def write_clip(folder, skeleton, content, style, index, seed):
    rotations, translations = synthetic_motion(skeleton, frames=30 + index, seed=seed)
    text = write_bvh(local_to_bvh(skeleton, rotations, translations, 1 / 30))
    name = f"dataset-2_{content}_{style}_{index:03d}"
    (folder / f"{name}.bvh").write_text(text)
    (folder / f"{name}.json").write_text(json.dumps({"content": CONTENTS.index(content), "style": STYLES.index(style)}))
    return name, rotations, translations


@pytest.fixture()
def small_dataset(tmp_path, dataset_skeleton, synthetic_text):
    data = tmp_path / "set" / "data"
    data.mkdir(parents=True)
    cfg = tmp_path / "set" / "cfg"
    cfg.mkdir()
    (cfg / "content_label.txt").write_text("\n".join(f"dataset-2_{c}" for c in CONTENTS))
    (cfg / "style_label.txt").write_text("\n".join(f"dataset-2_{s}" for s in STYLES))
    clips = {}
    seed = 0
    for content in CONTENTS:
        for style in STYLES:
            for index in range(1, 11):
                seed += 1
                name, rot, trans = write_clip(data, dataset_skeleton, content, style, index, seed)
                clips[name] = (rot, trans)
    lines = synthetic_text.splitlines()
    (data / "dataset-2_walk_normal_900.bvh").write_text("\n".join(lines[:-5]))  # truncated
    (data / "dataset-2_walk_normal_901.bvh").write_text(synthetic_text.replace("JOINT Head", "JOINT Skull"))
    bad_value = lines[:]
    bad_value[-3] = bad_value[-3].replace(bad_value[-3].split()[4], "x1", 1)
    (data / "dataset-2_run_elderly_902.bvh").write_text("\n".join(bad_value))
    return tmp_path / "set", clips


def test_prepare_reports_and_skips_bad_files(small_dataset, tmp_path):
    data, _clips = small_dataset
    report = prepare(data, tmp_path / "cache", SplitConfig(seed=3), quiet=True)
    assert len(report.clips) == 40
    reasons = {s.name: s.reason for s in report.skipped}
    assert set(reasons) == {
        "dataset-2_walk_normal_900.bvh",
        "dataset-2_walk_normal_901.bvh",
        "dataset-2_run_elderly_902.bvh",
    }
    assert "truncated" in reasons["dataset-2_walk_normal_900.bvh"]
    assert reasons["dataset-2_walk_normal_901.bvh"].startswith("line 22: other skeleton: unknown joints ['Skull']")
    assert "not a number: 'x1'" in reasons["dataset-2_run_elderly_902.bvh"]
    text = format_report(report_document(report, data.name))
    assert "skipped 3 file(s)" in text and "dataset-2_walk_normal_901.bvh" in text


def test_prepare_writes_its_report_as_json(small_dataset, tmp_path, capsys):
    data, _ = small_dataset
    report_path = tmp_path / "results/dataset.json"
    main(
        ["prepare", "--data", str(data), "--out", str(tmp_path / "cache"), "--seed", "3", "--report", str(report_path)]
    )
    doc = json.loads(report_path.read_text())
    assert list(doc) == [
        "source",
        "contents",
        "styles",
        "counts",
        "splits",
        "largest_rotation_deg",
        "skipped",
        "seconds",
        "clips",
        "split_hash",
    ]
    assert doc["source"] == "set" and doc["contents"] == CONTENTS and doc["styles"] == STYLES
    assert doc["counts"] == {c: dict.fromkeys(STYLES, 10) for c in CONTENTS} and doc["clips"] == 40
    assert {name: split["clips"] for name, split in doc["splits"].items()} == {"train": 28, "val": 4, "test": 8}
    assert doc["splits"]["train"]["share"] == 0.7
    assert sum(split["frames"] for split in doc["splits"].values()) == len(np.load(tmp_path / "cache/poses.npy"))
    assert {s["file"] for s in doc["skipped"]} >= {"dataset-2_walk_normal_900.bvh"} and len(doc["skipped"]) == 3
    assert doc["split_hash"] == split_hash(tmp_path / "cache") and 0 < doc["largest_rotation_deg"] < 180
    assert "skipped 3 file(s)" in capsys.readouterr().out
    main(["prepare", "--data", str(data), "--out", str(tmp_path / "again"), "--seed", "3", "--report", ""])
    assert split_hash(tmp_path / "again") == doc["split_hash"]  # same seed, same split, same hash


def test_unreadable_datasets_raise_a_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match="no such folder or archive"):
        prepare(tmp_path / "missing", tmp_path / "cache", quiet=True)
    (tmp_path / "notes.txt").write_text("not an archive")
    with pytest.raises(DatasetError, match="neither a folder nor a tar archive"):
        prepare(tmp_path / "notes.txt", tmp_path / "cache", quiet=True)
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="no readable BVH clips"):
        prepare(tmp_path / "empty", tmp_path / "cache", quiet=True)


def test_cache_reconstructs_clips_where_they_were(small_dataset, tmp_path):
    data, clips = small_dataset
    prepare(data, tmp_path / "cache", quiet=True)
    cache = load_cache(tmp_path / "cache")
    spec = cache.spec
    assert all(isinstance(clip, Clip) for clip in cache.clips)
    for clip in cache.clips[:8]:
        rot, trans = clips[clip.name.removesuffix(".bvh")]
        back = decode(spec, np.asarray(cache.clip_poses(clip), dtype=np.float64), np.array(clip.root0))
        _, got = forward_kinematics(spec.skeleton.parents, *back)
        _, expected = forward_kinematics(spec.skeleton.parents, rot, trans)
        assert np.abs(got - expected).max() < 0.05  # float32 cache; float64 round trip is tested elsewhere


def test_tar_archive_gives_the_same_cache(small_dataset, tmp_path):
    data, _ = small_dataset
    archive = tmp_path / "set.tar.xz"
    with tarfile.open(archive, "w:xz") as tar:
        tar.add(data, arcname="set")
    a = prepare(data, tmp_path / "a", quiet=True)
    b = prepare(archive, tmp_path / "b", quiet=True)
    assert [c.name for c in a.clips] == [c.name for c in b.clips]
    assert np.array_equal(np.load(tmp_path / "a/poses.npy"), np.load(tmp_path / "b/poses.npy"))


def test_split_is_stratified_seeded_and_clip_level():
    keys = [(c, s) for c in "abc" for s in "xyz" for _ in range(20)]
    first = split_clips(keys, SplitConfig(seed=5))
    assert first == split_clips(keys, SplitConfig(seed=5))
    assert first != split_clips(keys, SplitConfig(seed=6))
    for key in set(keys):
        members = [s for k, s in zip(keys, first) if k == key]
        assert members.count("test") == 4 and members.count("val") == 2


def test_a_fold_holds_out_a_whole_family_and_keeps_the_other_clips_split():
    keys = [(c, s) for c in "abc" for s in "xyz" for _ in range(20)]
    plain, fold = (
        split_clips(keys, SplitConfig(seed=5)),
        split_clips(keys, SplitConfig(seed=5, held_out_contents=("b",))),
    )
    assert all(s == "test" for k, s in zip(keys, fold) if k[0] == "b")
    assert [s for k, s in zip(keys, fold) if k[0] != "b"] == [s for k, s in zip(keys, plain) if k[0] != "b"]


def test_a_fold_cache_fits_its_normalisation_without_the_family(small_dataset, tmp_path):
    data, _ = small_dataset
    plain = prepare(data, tmp_path / "plain", SplitConfig(seed=3), quiet=True)
    fold = prepare(data, tmp_path / "fold", SplitConfig(seed=3, held_out_contents=("run",)), quiet=True)
    assert {c.split for c in fold.clips if c.content == "run"} == {"test"}
    assert fold.split_hash != plain.split_hash
    plain_meta, fold_meta = load_cache(tmp_path / "plain").meta, load_cache(tmp_path / "fold").meta
    assert plain_meta["mean_pose"] != fold_meta["mean_pose"]
    assert json.loads((tmp_path / "fold" / "split.json").read_text())["held_out_contents"] == ["run"]
    with pytest.raises(DatasetError, match="held-out content"):
        prepare(data, tmp_path / "bad", SplitConfig(held_out_contents=("swim",)), quiet=True)


def test_cache_of_another_representation_is_refused(small_dataset, tmp_path):
    data, _ = small_dataset
    prepare(data, tmp_path / "cache", quiet=True)
    meta_path = tmp_path / "cache/meta.json"
    meta = json.loads(meta_path.read_text())
    meta["representation"] = "euler-degrees-v0"
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CacheError, match=r"meta.json: pose representation 'euler-degrees-v0'"):
        load_cache(tmp_path / "cache")
    with pytest.raises(CacheError, match="not a prepared cache"):
        load_cache(tmp_path / "nothing")


def test_the_cli_offers_every_fold():
    from training.commandline import FOLD_NAMES, SELECTION_FOLD_NAMES
    from training.models.cli import FOLD_MODELS
    from training.models.shipped import FOLD_MODEL_IDS

    assert FOLD_MODELS == FOLD_MODEL_IDS
    from training.data.dataset import FOLDS, SELECTION_FOLDS

    assert tuple(FOLDS) == FOLD_NAMES
    assert tuple(SELECTION_FOLDS) == SELECTION_FOLD_NAMES
    assert not set(FOLDS) & set(SELECTION_FOLDS)
    held_out = [c for contents in (FOLDS | SELECTION_FOLDS).values() for c in contents]
    assert len(held_out) == len(set(held_out)), "the recipe's selection fold shares a content with a test fold"
