"""Checks over every clip of the real dataset; skipped when it is not present."""
import numpy as np

from training.data.bvh import parse_bvh, write_bvh
from training.data.dataset import iter_sources
from training.data.pose import PoseSpec, bvh_to_local, decode, encode, fit_reference, forward_kinematics, local_to_bvh
from training.data.skeleton import Skeleton, skeleton_mismatch


def test_every_clip_round_trips_below_0_01_cm(real_dataset):
    clips = [(s.name, parse_bvh(s.text, s.name)) for s in iter_sources(real_dataset)]
    assert len(clips) == 2902
    skeleton = Skeleton.from_bvh(clips[0][1])
    local = [bvh_to_local(b) for _, b in clips]
    spec = PoseSpec(skeleton, fit_reference(skeleton, [r for r, _ in local[::3]]))
    worst = 0.0
    for (name, bvh), (rot, trans) in zip(clips, local):
        assert skeleton_mismatch(skeleton, bvh) is None, name
        poses, root0 = encode(spec, rot, trans)
        assert np.linalg.norm(poses[:, 4:].reshape(len(poses), -1, 3), axis=-1).max() < np.pi - 0.5, name
        text = write_bvh(local_to_bvh(skeleton, *decode(spec, poses, root0), bvh.frame_time))
        _, expected = forward_kinematics(skeleton.parents, rot, trans)
        _, got = forward_kinematics(skeleton.parents, *bvh_to_local(parse_bvh(text, name)))
        worst = max(worst, float(np.abs(got - expected).max()))
    assert worst < 0.01, worst
