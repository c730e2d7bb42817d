"""Clips of the real dataset through the Python pipeline; skipped when it is not present.

By default a seeded 10 % sample of the clips (the archive is still read whole, so the clip
count is checked); every clip with MOTION_LAB_FULL_DATASET=1 (about 5 minutes on two cores):

    MOTION_LAB_FULL_DATASET=1 .venv/bin/python -m pytest -q tests/python/test_real_dataset.py
"""

import os
import zlib

import numpy as np

from training.data.bvh import parse_bvh, write_bvh
from training.data.dataset import iter_sources
from training.data.pose import PoseSpec, bvh_to_local, decode, encode, fit_reference, forward_kinematics, local_to_bvh
from training.data.skeleton import Skeleton, skeleton_mismatch

DATASET_CLIPS = 2902
SAMPLE_ONE_IN = 10
SEED = 2902


def in_sample(name: str) -> bool:
    """A seeded choice of one clip in SAMPLE_ONE_IN that needs no list of all names first,
    so the archive can be streamed without holding every clip in memory."""
    return (
        os.environ.get("MOTION_LAB_FULL_DATASET") == "1" or zlib.crc32(f"{SEED}:{name}".encode()) % SAMPLE_ONE_IN == 0
    )


def test_clips_round_trip_below_0_01_cm(real_dataset):
    seen, clips = 0, []
    for source in iter_sources(real_dataset):
        seen += 1
        if in_sample(source.name):
            clips.append((source.name, parse_bvh(source.text, source.name)))
    assert seen == DATASET_CLIPS
    assert len(clips) > DATASET_CLIPS // SAMPLE_ONE_IN // 2
    skeleton = Skeleton.from_bvh(clips[0][1])
    local = [bvh_to_local(b) for _, b in clips]
    spec = PoseSpec(skeleton, fit_reference(skeleton, [r for r, _ in local]))
    worst = 0.0
    for (name, bvh), (rot, trans) in zip(clips, local):
        assert skeleton_mismatch(skeleton, bvh) is None, name
        poses, root0 = encode(spec, rot, trans)
        assert np.linalg.norm(poses[:, 4:].reshape(len(poses), -1, 3), axis=-1).max() < np.pi - 0.5, name
        text = write_bvh(local_to_bvh(skeleton, *decode(spec, poses, root0), bvh.frame_time))
        _, expected = forward_kinematics(skeleton.parents, rot, trans)
        _, got = forward_kinematics(skeleton.parents, *bvh_to_local(parse_bvh(text, name)))
        worst = max(worst, float(np.abs(got - expected).max()))
    print(f"round trip of {len(clips)} of {seen} clips: worst joint error {worst:.1e} cm")
    assert worst < 0.01, worst
