"""Issue 13, part 2: retargeting other humanoid skeletons onto the dataset's and back.

The source clips are the project's own (training/retarget/fixtures.py): driven by the
synthetic motion (committed under tests/fixtures/retarget/) and, when the prepared cache is
there, by test-split clips of the real dataset decoded from it (never written to the tree).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import assert_same_bvh, assert_same_numbers
from training.__main__ import main
from training.data.bvh import parse_bvh, write_bvh
from training.data.pose import decode, forward_kinematics, local_to_bvh, read_pose_spec
from training.data.quat import quat_angle, quat_inv, quat_mul
from training.retarget.fixtures import (
    FIXTURE_NAMES,
    POSITION,
    ZERO,
    ZYX,
    blender_basic,
    build_skeleton,
    drive_from_standing,
    source_bvh,
    write_retarget_fixtures,
)
from training.retarget.measure import foot_drift, limb_angles, round_trip_degrees
from training.retarget.names import MappingError, auto_mapping, handless_sides, missing_limbs, normalise_name
from training.retarget.transfer import make_plan, plan_notes, retarget, unretarget

REPO = Path(__file__).resolve().parents[2]
FIXTURES = REPO / "tests/fixtures/retarget"
SPEC = read_pose_spec(REPO / "public/skeleton.json")
LIMB_MEDIAN_DEG, LIMB_P95_DEG, DRIFT_CM, ROUND_TRIP_DEG = 5.0, 12.0, 1.0, 0.5


def fixture(name):
    return parse_bvh((FIXTURES / f"{name}.bvh").read_text(), f"{name}.bvh")


def test_the_committed_fixtures_are_what_the_generator_writes(tmp_path):
    """Compared as numbers: a regenerated file's printed digits may differ from the committed
    one's in the last place on another CPU. The BVH files print 6 decimals, so a value rounded
    the other way differs by 1e-6 (2e-6 allows float noise on top). The golden is computed from
    those files, so their last-place flips (≤ 1e-6 cm or degrees) pass into it: into quaternions
    as ~2e-8, into the motion sent back (itself rounded to 1e-6) as ≤ 1e-6 more: 5e-6 covers both."""
    written = write_retarget_fixtures(tmp_path / "retarget", REPO / "public/skeleton.json")
    for path in written:
        committed = REPO / "tests/fixtures" / path.relative_to(tmp_path)
        stale = f"{committed} is stale: run python -m training fixtures"
        assert committed.exists(), stale
        if path.suffix == ".bvh":
            assert_same_bvh(
                parse_bvh(path.read_text(), path.name), parse_bvh(committed.read_text(), committed.name), 2e-6, stale
            )
        else:
            assert_same_numbers(json.loads(path.read_text()), json.loads(committed.read_text()), 0.0, 5e-6, stale)


@pytest.mark.parametrize(
    "name, expected",
    [
        (
            "mixamo-tpose",
            {
                "Hips": "mixamorig:Hips",
                "Chest": "mixamorig:Spine2",
                "Shoulder_L": "mixamorig:LeftShoulder",
                "UpperArm_L": "mixamorig:LeftArm",
                "LowerLeg_R": "mixamorig:RightLeg",
                "Toes_L": "mixamorig:LeftToeBase",
            },
        ),
        (
            "cmu-extra-joints",
            {"Spine": "Spine", "Chest": "Spine1", "Neck": "Neck", "UpperLeg_L": "LeftUpLeg", "Hand_R": "RightHand"},
        ),
        (
            "poser-apose-120fps",
            {
                "Hips": "hip",
                "Spine": "abdomen",
                "Chest": "chest",
                "Shoulder_L": "lCollar",
                "UpperArm_L": "lShldr",
                "UpperLeg_R": "rThigh",
                "LowerLeg_R": "rShin",
                "Toes_R": "rToe",
            },
        ),
        ("humanik-zup-metres", {"Chest": "Spine2", "LowerArm_L": "LeftForeArm", "Foot_R": "RightFoot"}),
        ("other-body-5pc", {"Chest": "Chest", "UpperArm_L": "UpperArm_L", "Toes_R": "Toes_R"}),
        (
            "cmu-zero-offsets-inches",
            {
                "Spine": "Spine",
                "Chest": "Spine1",
                "Neck": "Neck",
                "Shoulder_L": "LeftShoulder",
                "UpperLeg_R": "RightUpLeg",
                "Hand_L": "LeftHand",
            },
        ),
        (
            "cc-twist-bones-60fps",
            {
                "Hips": "CC_Base_Hip",
                "Spine": "CC_Base_Waist",
                "Chest": "CC_Base_Spine02",
                "Neck": "CC_Base_NeckTwist01",
                "Head": "CC_Base_Head",
                "Shoulder_L": "CC_Base_L_Clavicle",
                "UpperArm_L": "CC_Base_L_Upperarm",
                "LowerArm_R": "CC_Base_R_Forearm",
                "Hand_L": "CC_Base_L_Hand",
                "UpperLeg_L": "CC_Base_L_Thigh",
                "LowerLeg_R": "CC_Base_R_Calf",
                "Foot_L": "CC_Base_L_Foot",
                "Toes_R": "CC_Base_R_ToeBase",
            },
        ),
        (
            "rigify-rotation-root",
            {
                "Hips": "pelvis",
                "Spine": "spine",
                "Chest": "spine.001",
                "Head": "head",
                "Shoulder_R": "shoulder.R",
                "UpperArm_L": "upper_arm.L",
                "LowerArm_L": "forearm.L",
                "Hand_R": "hand.R",
                "UpperLeg_L": "thigh.L",
                "LowerLeg_L": "shin.L",
                "Toes_R": "toe.R",
            },
        ),
    ],
)
def test_joint_names_of_each_convention_map_automatically(name, expected):
    bvh = fixture(name)
    mapping = auto_mapping(list(bvh.names), bvh.parents.tolist())
    assert len(mapping) == 21 and missing_limbs(mapping) == []
    for joint, source in expected.items():
        assert mapping[joint] == source


def test_character_creator_twist_share_rib_and_breast_bones_are_never_mapped():
    bvh = fixture("cc-twist-bones-60fps")
    mapped = set(auto_mapping(list(bvh.names), bvh.parents.tolist()).values())
    extra = [n for n in bvh.names if any(w in n for w in ("Twist0", "ShareBone", "RibsTwist", "Breast", "Pelvis"))]
    assert len(extra) == 25 and mapped & set(extra) == {"CC_Base_NeckTwist01"}  # the neck: CC has no Neck
    assert normalise_name("CC_Base_L_Calf") == "lcalf" and normalise_name("CC_Base") == "ccbase"


def test_blender_names_map_without_hands_or_toes_and_the_pelvis_leaves_stay_out():
    bvh = fixture("blender-no-hands-zup")
    names, parents = list(bvh.names), bvh.parents.tolist()
    mapping = auto_mapping(names, parents)
    assert mapping == {
        "Hips": "pelvis",
        "Spine": "spine",
        "Chest": "spine.001",
        "Neck": "neck",
        "Head": "face",
        **{
            f"{joint}_{s}": f"{name}.{s}"
            for s in "LR"
            for joint, name in (
                ("Shoulder", "shoulder"),
                ("UpperArm", "upper_arm"),
                ("LowerArm", "forearm"),
                ("UpperLeg", "thigh"),
                ("LowerLeg", "shin"),
                ("Foot", "foot"),
            )
        },
    }
    assert handless_sides(mapping, names, parents) == ["L", "R"]
    assert missing_limbs(mapping) == ["left arm (Hand_L)", "right arm (Hand_R)"]
    assert missing_limbs(mapping, ["L", "R"]) == []


def test_a_rig_without_hand_joints_points_the_forearm_at_its_end_site_and_holds_the_hands(tmp_path, capsys):
    bvh = fixture("blender-no-hands-zup")
    plan, rotations, translations, angles, _, _ = measure("blender.bvh", bvh, contacts=False)
    assert plan.handless == ["L", "R"] and "Hand_L" not in plan.mapping
    forearm = SPEC.skeleton.index("LowerArm_L")
    assert (
        plan.bone_end[forearm] == bvh.names.index("forearm.L")
        and SPEC.skeleton.names[plan.bone_child[forearm]] == "Hand_L"
    )
    measured = [SPEC.skeleton.names[j] for j in np.flatnonzero(plan.bone_child >= 0)]
    assert "LowerArm_L" in measured and "Hand_L" not in measured and angles.shape[1] == len(measured)
    assert np.median(angles) <= LIMB_MEDIAN_DEG and np.percentile(angles, 95) <= LIMB_P95_DEG
    hand = SPEC.skeleton.index("Hand_L")  # held: its local rotation is the training mean's
    assert np.degrees(quat_angle(quat_mul(quat_inv(SPEC.reference[hand]), rotations[:, hand]))).max() < 1e-6
    back = unretarget(plan, SPEC, rotations, translations, bvh.frame_time)
    assert back.names == bvh.names and back.channels == bvh.channels  # the source's own joints, no hands added
    main(["retarget", str(FIXTURES / "blender-no-hands-zup.bvh"), "--out", str(tmp_path / "out.bvh")])
    assert "no hand joints (left and right): the forearm's end site is the wrist" in capsys.readouterr().out
    with_child = bvh.names + ["forearm.L.001"]  # a joint below the forearm: it has a hand, which must be mapped
    assert handless_sides(plan.mapping, with_child, bvh.parents.tolist() + [bvh.names.index("forearm.L")]) == ["R"]


def test_zero_length_bones_take_the_next_joint_elsewhere_without_dividing_by_zero():
    """The CMU conversion's Neck sits on its Spine1; a chain of zero-length links (Blender's
    pelvis, spine and spine.001 all at one point) folds on to the neck."""
    chain = [(n, p, ZERO if n == "spine.001" else o, *e) for n, p, o, *e in blender_basic()]
    skeleton = build_skeleton(chain, POSITION + ZYX)
    from training.export.fixtures import synthetic_motion

    motion = synthetic_motion(SPEC.skeleton, frames=24)
    zero_chain = parse_bvh(
        write_bvh(local_to_bvh(skeleton, *drive_from_standing(skeleton, SPEC, *motion), 1 / 30)), "z"
    )
    for name, bvh, folded in (
        ("cmu", fixture("cmu-zero-offsets-inches"), {"Chest": "Head"}),
        ("chain", zero_chain, {"Hips": "neck", "Spine": "neck"}),
    ):
        with np.errstate(divide="raise", invalid="raise"):
            plan, rotations, translations, angles, _, _ = measure(name, bvh)
            back = parse_bvh(write_bvh(unretarget(plan, SPEC, rotations, translations, bvh.frame_time)), "back.bvh")
        rest = forward_kinematics(
            plan.source.parents, np.tile([1.0, 0, 0, 0], (len(bvh.names), 1)), plan.source_offsets
        )[1]
        for joint, towards in folded.items():
            j, s = SPEC.skeleton.index(joint), bvh.names.index(plan.mapping[joint])
            assert plan.bone_end[j] == s and not plan.swung[j]  # fixed in the joint's own frame
            assert np.allclose(plan.bone_tip[j], rest[bvh.names.index(towards)] - rest[s])
        assert np.isfinite(rotations).all() and np.isfinite(translations).all() and np.isfinite(back.motion).all()
        assert np.median(angles) <= LIMB_MEDIAN_DEG and np.percentile(angles, 95) <= LIMB_P95_DEG
        assert round_trip_degrees(plan, bvh, back).max() <= ROUND_TRIP_DEG
        assert any("bones of no length" in note for note in plan_notes(plan, SPEC.skeleton))


def test_a_rest_pose_that_does_not_stand_is_aligned_in_the_first_frame_that_does():
    """Character Creator's rest pose has every bone along +y: the twist of a bone swung half a
    turn onto the dataset's is arbitrary, so the rig is aligned in a standing frame instead, and
    a stance comes out near the dataset's mean rotations."""
    bvh = fixture("cc-twist-bones-60fps")
    plan, rotations, *_ = measure("cc.bvh", bvh, contacts=False)
    assert plan.reference_frame == 0 and plan.reference.shape == (len(bvh.names), 4)
    assert plan_notes(plan, SPEC.skeleton)[0].startswith("the rest pose does not stand")
    off_mean = np.degrees(quat_angle(quat_mul(quat_inv(SPEC.reference[None]), rotations)))  # [F, Jt]
    assert np.median(off_mean[:, 2:], axis=0).max() < 15.0
    assert make_plan(fixture("mixamo-tpose"), SPEC, "m.bvh").reference is None  # a T-pose stands


def test_extra_joints_are_folded_and_missing_ones_held_at_the_mean():
    cmu = make_plan(fixture("cmu-extra-joints"), SPEC, "cmu.bvh")
    assert {"LHipJoint", "LowerBack", "Neck1", "LThumb", "LeftFingerBase"} <= set(cmu.source.names) - set(
        cmu.mapping.values()
    )
    bvh = fixture("mixamo-tpose")
    mapping = {
        k: v for k, v in auto_mapping(list(bvh.names), bvh.parents.tolist()).items() if k not in ("Toes_L", "Neck")
    }
    plan = make_plan(bvh, SPEC, "mixamo.bvh", mapping)
    rotations, _ = retarget(plan, SPEC, bvh, contacts=False)
    for joint in ("Toes_L", "Neck"):
        j = SPEC.skeleton.index(joint)
        assert np.degrees(quat_angle(quat_mul(quat_inv(SPEC.reference[j]), rotations[:, j]))).max() < 1e-6


def test_unmappable_skeletons_name_the_limbs_not_found(tmp_path, capsys):
    quadruped = (
        "\n".join(
            [
                "HIERARCHY",
                "ROOT Body",
                "{",
                "OFFSET 0 60 0",
                "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                *[
                    f"JOINT {leg}\n{{\nOFFSET 20 -10 30\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{{\nOFFSET 0 -50 0\n}}\n}}"
                    for leg in ("FrontLegL", "FrontLegR", "BackLegL", "BackLegR")
                ],
                "JOINT Head",
                "{",
                "OFFSET 0 10 50",
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "End Site",
                "{",
                "OFFSET 0 0 20",
                "}",
                "}",
                "}",
                "MOTION",
                "Frames: 2",
                "Frame Time: 0.0333333",
                *[" ".join(["0"] * 21)] * 2,
            ]
        )
        + "\n"
    )
    path = tmp_path / "dog.bvh"
    path.write_text(quadruped)
    with pytest.raises(
        MappingError,
        match=r"dog.bvh: not a humanoid .*could not find the hips \(Hips\); spine \(Spine or "
        r"Chest\); left arm \(UpperArm_L, LowerArm_L, Hand_L\)",
    ):
        make_plan(parse_bvh(quadruped, "dog.bvh"), SPEC, "dog.bvh")
    with pytest.raises(SystemExit) as exit_info:
        main(["retarget", str(path), "--out", str(tmp_path / "out.bvh")])
    assert exit_info.value.code == 2 and "left leg (UpperLeg_L, LowerLeg_L, Foot_L)" in capsys.readouterr().err


def test_up_axis_and_units_are_detected_and_can_be_overridden():
    humanik = fixture("humanik-zup-metres")
    plan = make_plan(humanik, SPEC, "humanik.bvh")
    assert (plan.frame.up, plan.frame.units) == ("z", "m")
    assert plan.scale == pytest.approx(make_plan(fixture("mixamo-tpose"), SPEC, "m.bvh").scale)
    forced = make_plan(humanik, SPEC, "humanik.bvh", up="y", units="cm")
    assert (forced.frame.up, forced.frame.units) == ("y", "cm") and forced.scale > 50
    assert make_plan(fixture("poser-apose-120fps"), SPEC, "p.bvh").frame.units == "cm"


def measure(name, bvh, contacts=True):
    plan = make_plan(bvh, SPEC, name)
    rotations, translations = retarget(plan, SPEC, bvh, contacts=contacts)
    angles = limb_angles(plan, SPEC, bvh, rotations, translations)
    drift, count = foot_drift(plan, SPEC, bvh, rotations, translations)
    return plan, rotations, translations, angles, drift, count


@pytest.mark.parametrize("name", FIXTURE_NAMES)
def test_synthetic_motion_keeps_limb_directions_and_returns_on_a_round_trip(name):
    bvh = fixture(name)
    plan, rotations, translations, angles, _, _ = measure(name, bvh, contacts=False)
    assert np.median(angles) <= LIMB_MEDIAN_DEG and np.percentile(angles, 95) <= LIMB_P95_DEG
    back = parse_bvh(write_bvh(unretarget(plan, SPEC, rotations, translations, bvh.frame_time)), "back.bvh")
    assert back.names == bvh.names and back.channels == bvh.channels and back.num_frames == bvh.num_frames
    assert back.frame_time == pytest.approx(bvh.frame_time)
    assert round_trip_degrees(plan, bvh, back).max() <= ROUND_TRIP_DEG


@pytest.mark.parametrize("name", [n for n in FIXTURE_NAMES if n != "other-body-5pc"])
def test_dataset_motion_sent_to_a_source_skeleton_comes_back(name):
    """The other direction: the dataset's motion → the user's skeleton → the dataset's."""
    plan = make_plan(fixture(name), SPEC, name)
    from training.export.fixtures import synthetic_motion

    rotations, translations = synthetic_motion(SPEC.skeleton, frames=24)
    there = parse_bvh(write_bvh(unretarget(plan, SPEC, rotations, translations, 1 / 30)), "there.bvh")
    again, _ = retarget(plan, SPEC, there, contacts=False)
    at_30 = (
        np.arange(len(again)) * plan.frame_time * 30
    )  # the frames of `again` that fall on frames of the 30 fps motion
    on_frame = np.flatnonzero(np.abs(at_30 - np.round(at_30)) < 1e-6)
    joints = [SPEC.skeleton.index(j) for j in plan.mapping]
    original, returned = rotations[np.round(at_30[on_frame]).astype(int)][:, joints], again[on_frame][:, joints]
    assert np.degrees(quat_angle(quat_mul(quat_inv(original), returned))).max() <= ROUND_TRIP_DEG


def test_cli_retargets_and_writes_back(tmp_path, capsys):
    source = FIXTURES / "mixamo-tpose.bvh"
    out, mapping, back = tmp_path / "on-dataset.bvh", tmp_path / "mapping.json", tmp_path / "back.bvh"
    main(["retarget", str(source), "--out", str(out), "--write-mapping", str(mapping), "--fps", "60"])
    text = capsys.readouterr().out
    assert "21 joints mapped" in text and "mixamorig:Spine1" in text and "limb directions" in text
    on_dataset = parse_bvh(out.read_text(), "on-dataset.bvh")
    assert on_dataset.names == SPEC.skeleton.names and on_dataset.frame_time == pytest.approx(1 / 60, abs=1e-6)
    assert json.loads(mapping.read_text())["mapping"]["Chest"] == "mixamorig:Spine2"
    main(["retarget", str(source), "--out", str(back), "--back", str(out), "--mapping", str(mapping)])
    returned, original = parse_bvh(back.read_text(), "back.bvh"), parse_bvh(source.read_text(), "mixamo.bvh")
    assert returned.names == original.names and returned.num_frames == original.num_frames
    plan = make_plan(original, SPEC, "mixamo.bvh")
    assert round_trip_degrees(plan, original, returned).max() < 1.0  # through a 60 fps file and back


@pytest.fixture(scope="module")
def test_clips(real_cache):
    """A walk, a turning walk and a run of the real test split, as dataset-skeleton motion."""
    from training.data.dataset import load_cache

    cache = load_cache(real_cache)
    test = cache.split("test")
    picked = [next(c for c in test if c.content == content) for content in ("walk", "walk-turn-left", "run")]
    clips = []
    for clip in picked:
        poses = np.asarray(cache.clip_poses(clip), dtype=np.float64)[:150]
        clips.append((clip.name, *decode(cache.spec, poses, np.array(clip.root0))))
    return clips


@pytest.mark.parametrize("name", FIXTURE_NAMES)
def test_test_split_clips_keep_limbs_and_planted_feet(name, test_clips):
    results = []
    for clip, rotations, translations in test_clips:
        bvh = parse_bvh(write_bvh(source_bvh(name, SPEC, rotations, translations, 1 / 30)), f"{name}.bvh")
        plan, _rot, _trans, angles, drift, contacts = measure(name, bvh)
        _, _, _, _, unpinned, _ = measure(name, bvh, contacts=False)
        back = parse_bvh(
            write_bvh(unretarget(plan, SPEC, *retarget(plan, SPEC, bvh, contacts=False), bvh.frame_time)), "b"
        )
        results.append(
            (
                clip,
                np.median(angles),
                np.percentile(angles, 95),
                contacts,
                drift.max() if contacts else 0.0,
                unpinned.max() if contacts else 0.0,
                round_trip_degrees(plan, bvh, back).max(),
            )
        )
    for clip, median, p95, contacts, drift, unpinned, trip in results:
        print(
            f"{name} {clip}: limbs {median:.2f}° median {p95:.2f}° p95, {contacts} contacts, drift {drift:.3f} cm "
            f"(unpinned {unpinned:.2f} cm), round trip {trip:.4f}°"
        )
        assert median <= LIMB_MEDIAN_DEG and p95 <= LIMB_P95_DEG and drift <= DRIFT_CM and trip <= ROUND_TRIP_DEG
    if any(c.endswith("position") for c in fixture(name).channels[0]):  # else the feet never stand still
        assert all(r[3] > 0 for r in results), "no contacts found in the walks"
        assert max(r[5] for r in results) > DRIFT_CM, "the feet would stay put without the pin: the test shows nothing"


def test_a_swaying_stance_keeps_both_feet_planted():
    bvh = fixture("mixamo-sway")
    *_, drift, contacts = measure("mixamo-sway", bvh)
    *_, unpinned, _ = measure("mixamo-sway", bvh, contacts=False)
    assert contacts == 2 and drift.max() <= DRIFT_CM < unpinned.min()


def test_the_skeleton_signature_is_the_apps():
    from training.retarget.names import skeleton_signature

    assert skeleton_signature(["Hips", "Spine"], [-1, 0]) == "5947b88e"  # tests/web/mapping.test.ts pins the same
