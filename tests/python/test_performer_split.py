"""The fixed three-part split of other-performers.tar.xz by person (training/data/performers.py):
the rules on made-up names, and on the real archive (skipped when it is absent) that the parts
are disjoint, cover every BVH but standard.bvh, and keep each person in one part."""

import os
import tarfile
from pathlib import Path

import pytest

from conftest import REPO
from training.data.performers import PARTS, PerformerSplitError, part_of, performer_of, split_members

ARCHIVE = Path(os.environ.get("MOTION_LAB_OTHER_PERFORMERS", REPO.parent / "shared/datasets/other-performers.tar.xz"))
ROOT = "other-performers"


@pytest.mark.parametrize(
    ("member", "part"),
    [
        ("cmu-on-cc-rig/003_02.bvh", "test"),
        ("cmu-on-cc-rig/006_14.bvh", "test"),
        ("cmu-on-cc-rig/007_01.bvh", "test"),
        ("cmu-on-cc-rig/001_08.bvh", "validation"),
        ("cmu-on-cc-rig/002_10.bvh", "validation"),
        ("cmu-on-cc-rig/005_20.bvh", "train-allowed"),
        ("reactidle/acted_001_acted.bvh", "test"),
        ("reactidle/genuine_015_genuine.bvh", "test"),
        ("reactidle/genuine_000_genuine.bvh", "validation"),
        ("reactidle/acted_012_acted.bvh", "validation"),
        ("reactidle/acted_002_acted.bvh", "train-allowed"),
        ("reactidle/genuine_014_genuine.bvh", "train-allowed"),
        ("cmu-dance-on-daz-rig/salsa_07.bvh", "test"),
        ("cmu-dance-on-daz-rig/martial_03.bvh", "test"),
        ("cmu-dance-on-daz-rig/indian_13.bvh", "test"),
        ("cmu-dance-on-daz-rig/salsa_30.bvh", "validation"),
        ("cmu-dance-on-daz-rig/martial_10.bvh", "validation"),
        ("cmu-dance-on-daz-rig/indian_04.bvh", "train-allowed"),
    ],
)
def test_each_rule_places_its_members(member, part):
    assert part_of(f"{ROOT}/{member}") == part
    assert part_of(member) == part  # the archive's top folder is not needed


def test_files_of_no_part():
    for name in (
        "cmu-dance-on-daz-rig/standard.bvh",
        "README.md",
        "reactidle/LICENSE.txt",
        "cmu-on-cc-rig/README-source.md",
        "cmu-dance-on-daz-rig/readme-source.txt",
    ):
        assert part_of(f"{ROOT}/{name}") is None
        assert performer_of(f"{ROOT}/{name}") is None


@pytest.mark.parametrize(
    "member",
    [
        "cmu-on-cc-rig/004_01.bvh",
        "cmu-on-cc-rig/walk.bvh",
        "reactidle/acted_003_genuine.bvh",
        "cmu-dance-on-daz-rig/tango_02.bvh",
        "new-folder/clip.bvh",
    ],
)
def test_a_name_no_rule_places_is_refused_by_name(member):
    with pytest.raises(PerformerSplitError, match=member.replace(".", r"\.")):
        part_of(f"{ROOT}/{member}")


def test_performers_and_split_members():
    assert performer_of("other-performers/cmu-on-cc-rig/006_14.bvh") == "cmu-subject-6"
    assert (
        performer_of("reactidle/acted_012_acted.bvh")
        == performer_of("reactidle/genuine_012_genuine.bvh")
        == "reactidle-person-12"
    )
    assert performer_of("cmu-dance-on-daz-rig/salsa_07.bvh") is None
    names = [
        "b/reactidle/acted_004_acted.bvh",
        "b/cmu-on-cc-rig/005_01.bvh",
        "b/README.md",
        "b/cmu-on-cc-rig/003_01.bvh",
        "b/cmu-on-cc-rig/001_01.bvh",
    ]
    assert split_members(names) == {
        "test": ["b/cmu-on-cc-rig/003_01.bvh"],
        "validation": ["b/cmu-on-cc-rig/001_01.bvh", "b/reactidle/acted_004_acted.bvh"],
        "train-allowed": ["b/cmu-on-cc-rig/005_01.bvh"],
    }
    assert list(split_members([])) == list(PARTS)


@pytest.mark.skipif(
    not ARCHIVE.exists(),
    reason=f"{ARCHIVE} not present (set MOTION_LAB_OTHER_PERFORMERS); its clips are never committed",
)
def test_the_real_archive_splits_into_three_disjoint_parts_by_person():
    with tarfile.open(ARCHIVE) as tar:
        bvh = sorted(m.name for m in tar.getmembers() if m.isfile() and m.name.endswith(".bvh"))
    parts = split_members(bvh)
    counts = {part: len(members) for part, members in parts.items()}
    assert counts == {"test": 59, "validation": 37, "train-allowed": 30}, counts
    placed = [m for members in parts.values() for m in members]
    assert len(placed) == len(set(placed))  # disjoint
    assert sorted(set(bvh) - set(placed)) == [f"{ROOT}/cmu-dance-on-daz-rig/standard.bvh"]
    owner: dict[str, str] = {}
    for part, members in parts.items():
        for m in members:
            person = performer_of(m)
            if person is not None:
                assert owner.setdefault(person, part) == part, f"{person} is in {owner[person]} and {part}"
    # CMU subjects 1, 2, 3, 5, 6, 7 and 14 ReActIdle persons (the README's 16 less the clips over 4 MiB it lacks)
    assert len(owner) == 6 + 14
