"""A seeded sample of 10 clips of other-performers.tar.xz (people the training data never saw, on
Character Creator, Blender and Daz rigs) through the retargeter, judged by an FK that is not its
own (training/retarget/corpus.py). `npm run check:rigs` runs every clip, in both languages."""

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO
from training.data.bvh import parse_bvh
from training.data.pose import forward_kinematics, read_pose_spec
from training.retarget.corpus import check_corpus, euler_fk, limb_angles, sample
from training.retarget.transfer import make_plan, retarget

ARCHIVE = Path(os.environ.get("MOTION_LAB_OTHER_PERFORMERS", REPO.parent / "shared/datasets/other-performers.tar.xz"))
SPEC = read_pose_spec(REPO / "public/skeleton.json")


@pytest.mark.skipif(
    not ARCHIVE.exists(),
    reason=f"{ARCHIVE} not present (set MOTION_LAB_OTHER_PERFORMERS); its clips are never committed",
)
def test_a_seeded_sample_retargets_finite_within_the_limb_goals():
    doc = check_corpus(ARCHIVE, SPEC, 10, log=lambda *_: None)
    assert doc["clips"] == 10 and len(doc["families"]) > 1
    assert doc["failures"] == []


# What sample() draws from 127 names, asserted in tests/web/rig_corpus.test.ts too: both languages check the same clips.
SAMPLE_OF_127 = [35, 42, 48, 54, 56, 57, 62, 98, 110, 113]


def test_the_sample_is_the_pages():
    assert sample([f"clip-{n:03d}.bvh" for n in range(127)], 10) == [f"clip-{n:03d}.bvh" for n in SAMPLE_OF_127]


def test_the_judges_fk_agrees_with_the_retargeters_and_would_catch_a_bad_bone():
    """The judge's FK (scipy's Euler rotations as matrices) gives the joint positions of
    data/pose.py's FK on a clip of mixed rotation orders; a retarget of it is within the goals,
    and the same result with the left elbow bent 30° more is measured 30° off on the forearm."""
    from training.data.pose import bvh_to_local
    from training.data.quat import quat_exp, quat_mul

    bvh = parse_bvh((REPO / "tests/fixtures/retarget/poser-apose-120fps.bvh").read_text(), "poser.bvh")
    _, positions = forward_kinematics(bvh.parents, *bvh_to_local(bvh))
    assert np.abs(euler_fk(bvh)[0] - positions).max() < 1e-9
    plan = make_plan(bvh, SPEC, "poser.bvh")
    rotations, translations = retarget(plan, SPEC, bvh)
    angles, pairs = limb_angles(bvh, plan, SPEC, rotations, translations)
    assert np.median(angles) <= 5.0 and np.percentile(angles, 95) <= 12.0
    elbow = SPEC.skeleton.index("LowerArm_L")
    bent = rotations.copy()
    bent[:, elbow] = quat_mul(rotations[:, elbow], quat_exp(np.array([0.0, 0.0, np.radians(30.0)])))
    worse, _ = limb_angles(bvh, plan, SPEC, bent, translations)
    forearm = pairs.index(("LowerArm_L", "Hand_L"))
    assert np.abs(worse[:, forearm] - angles[:, forearm] - 30.0).max() < 12.0
    assert np.median(worse[:, forearm]) > 20.0
