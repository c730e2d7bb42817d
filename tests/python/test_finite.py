"""NaN and infinity are refused, with the place named, wherever motion or results leave the
package: BVH writing, pose encoding, the retargeter's output both ways and every JSON document
(the TypeScript side: tests/web/finite.test.ts)."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from training.data.bvh import parse_bvh, write_bvh
from training.data.pose import bvh_to_local, encode, fold_root, read_pose_spec
from training.errors import MotionLabError, NonFiniteError
from training.jsonio import json_text, write_json
from training.retarget.transfer import make_plan, retarget, unretarget

REPO = Path(__file__).resolve().parents[2]
SPEC = read_pose_spec(REPO / "public/skeleton.json")


def mixamo():
    path = REPO / "tests/fixtures/retarget/mixamo-tpose.bvh"
    return parse_bvh(path.read_text(), path.name)


def channel(bvh, joint: str, name: str) -> int:
    j = bvh.names.index(joint)
    return int(bvh.channel_offsets()[j]) + bvh.channels[j].index(name)


def test_write_bvh_names_the_frame_joint_and_channel(synthetic_text):
    bvh = parse_bvh(synthetic_text, "walk.bvh")
    bvh.motion[11, channel(bvh, "Neck", "Zrotation")] = np.nan
    with pytest.raises(NonFiniteError, match=r"^walk\.bvh: frame 12, joint Neck \(Zrotation\) is NaN$"):
        write_bvh(bvh, source="walk.bvh")
    bvh.motion[11, channel(bvh, "Neck", "Zrotation")] = 0.0
    bvh.offsets[bvh.names.index("Head"), 1] = -np.inf
    with pytest.raises(NonFiniteError, match=r"^<bvh>: joint Head \(OFFSET y\) is -Infinity$"):
        write_bvh(bvh)
    assert issubclass(NonFiniteError, MotionLabError)  # `python -m training` prints it as one line


def test_encode_names_the_frame_and_pose_feature(synthetic_text):
    bvh = parse_bvh(synthetic_text, "walk.bvh")
    rotations, translations = fold_root(SPEC.skeleton.parents, *bvh_to_local(bvh))
    rotations[4, SPEC.skeleton.index("Neck"), 2] = np.nan
    with pytest.raises(NonFiniteError, match=r"^pose vectors: frame 5, joint Neck \(rotation x\) is NaN$"):
        encode(SPEC, rotations, translations)
    rotations[4, SPEC.skeleton.index("Neck"), 2] = 0.0
    translations[7, SPEC.hips, 1] = np.inf
    with pytest.raises(NonFiniteError, match=r"^pose vectors: frame 8, root height is Infinity$"):
        encode(SPEC, rotations, translations)


def test_the_retargeter_refuses_a_non_finite_result_both_ways():
    bvh = mixamo()
    plan = make_plan(bvh, SPEC, "mixamo-tpose.bvh")
    rotations, translations = retarget(plan, SPEC, bvh)
    bvh.motion[5, channel(bvh, "mixamorig:LeftForeArm", "Xrotation")] = np.nan
    with pytest.raises(
        NonFiniteError, match=r"^retargeted clip: frame 6, joint LowerArm_L \(rotation [wxyz]\) is NaN$"
    ):
        retarget(plan, SPEC, bvh)
    rotations[2, SPEC.skeleton.index("Head")] = np.nan
    with pytest.raises(
        NonFiniteError,
        match=r"^clip back on the source skeleton: frame 3, joint mixamorig:Head "
        r"\([XYZ]rotation\) is NaN$",
    ):
        unretarget(plan, SPEC, rotations, translations, bvh.frame_time)


def test_json_names_the_file_and_key_path(tmp_path):
    doc = {"models": [{"id": "a"}, {"id": "b"}, {"id": "c", "metrics": {"mse": 0.5, "rad": [0.1, float("nan")]}}]}
    path = tmp_path / "manifest.json"
    with pytest.raises(NonFiniteError, match=re.escape(f"{path}: models[2].metrics.rad[1] is NaN")):
        write_json(path, doc, indent=1)
    assert not path.exists()
    doc["models"][2]["metrics"]["rad"][1] = np.float64(-np.inf)  # numpy's floats too
    with pytest.raises(NonFiniteError, match=re.escape("out.json: models[2].metrics.rad[1] is -Infinity")):
        json_text(doc, "out.json")
    with pytest.raises(NonFiniteError, match=re.escape("x.json: the document is NaN")):
        json_text(float("nan"), "x.json")


def test_finite_json_is_written_as_json_dumps_writes_it(tmp_path):
    doc = {"a": [1, 2.5, None, "x"], "b": {"c": True}}
    write_json(tmp_path / "a.json", doc, indent=1)
    assert (tmp_path / "a.json").read_text() == json.dumps(doc, indent=1) + "\n"
    write_json(tmp_path / "b.json", doc, end="", separators=(",", ":"))
    assert (tmp_path / "b.json").read_text() == json.dumps(doc, separators=(",", ":"))
