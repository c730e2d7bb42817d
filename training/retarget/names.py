"""Joint mapping: which joint of a user's skeleton plays which joint of the dataset's.

The common conventions are recognised from the names alone (web/src/retarget/names.ts reads
the same table):

  dataset      Hips    Spine    Chest      Neck         Head     Shoulder_L    UpperArm_L   LowerArm_L   Hand_L    UpperLeg_L  LowerLeg_L  Foot_L    Toes_L
  Mixamo       mixamorig: and Hips, Spine, Spine2, Neck, Head, LeftShoulder, LeftArm, LeftForeArm, LeftHand, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase
  CMU / MotionBuilder / HumanIK: as Mixamo without the prefix (Spine1 as the chest when there is no Spine2)
  Poser        hip     abdomen  chest      neck         head     lCollar       lShldr       lForeArm     lHand     lThigh      lShin       lFoot     lToe
  Character Creator / iClone, CC_Base_ stripped:
               Hip     Waist    Spine02    NeckTwist01  Head     L_Clavicle    L_Upperarm   L_Forearm    L_Hand    L_Thigh     L_Calf      L_Foot    L_ToeBase
  Blender / Rigify
               pelvis  spine    spine.001  neck         head     shoulder.L    upper_arm.L  forearm.L    hand.L    thigh.L     shin.L      foot.L    toe.L
                                                        or face

Names are compared without a namespace (`mixamorig:`, `Armature|`), Character Creator's
`CC_Base_` prefix, case, `_`, `-`, `.` or spaces, and only whole: Character Creator's twist
and share bones (`L_UpperarmTwist01`, `L_KneeShareBone`, `R_RibsTwist`, `L_Breast`) and
Blender's `pelvis.L` leaves match no entry, and Character Creator's `Pelvis` (the legs'
parent) loses the Hips to its `Hip`, the earlier word. A mapping is a plain
dict {dataset joint: source joint}; joints of the source it does not name (fingers, twist
bones, extra spine links) are folded into their mapped ancestors by the world-space
transfer, dataset joints it leaves out are held at the training mean. A rig without hand
joints (a forearm with no child joint, its End Site at the wrist) needs no hands.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from ..errors import MotionLabError


class MappingError(MotionLabError):
    """A skeleton whose limbs cannot all be found; the message names them."""


# Per dataset joint: the body-part words that name it, in order of preference. Sided joints
# add a side as a prefix or suffix ("left"/"l", "right"/"r").
CENTRE_WORDS = {
    "Hips": ("hips", "hip", "pelvis"),
    "Spine": ("spine", "abdomen", "spine0", "spinelower", "waist"),
    "Chest": ("chest", "spine2", "spine1", "upperchest", "chest1", "spineupper", "spine02", "spine001"),
    "Neck": ("neck", "neck1", "necktwist01"),  # Character Creator's neck is its first twist link
    "Head": ("head", "face"),
}
SIDED_WORDS = {
    "Shoulder": ("shoulder", "collar", "clavicle"),
    "UpperArm": ("arm", "shldr", "upperarm"),
    "LowerArm": ("forearm", "lowerarm", "elbow"),
    "Hand": ("hand", "wrist"),
    "UpperLeg": ("upleg", "thigh", "upperleg"),
    "LowerLeg": ("leg", "shin", "lowerleg", "calf", "knee"),
    "Foot": ("foot", "ankle"),
    "Toes": ("toebase", "toes", "toe", "ball"),
}
SIDES = {"L": ("left", "l"), "R": ("right", "r")}
PREFIXES = ("ccbase",)  # Character Creator's, normalised

# What must be found for a humanoid, by limb; the rest (toes, shoulders, neck, one of the
# two spine joints, the hands of a rig without hand joints) may be missing and is held at
# the training mean.
LIMBS = {
    "hips": ("Hips",),
    "spine": (("Spine", "Chest"),),
    "head": ("Head",),
    "left arm": ("UpperArm_L", "LowerArm_L", "Hand_L"),
    "right arm": ("UpperArm_R", "LowerArm_R", "Hand_R"),
    "left leg": ("UpperLeg_L", "LowerLeg_L", "Foot_L"),
    "right leg": ("UpperLeg_R", "LowerLeg_R", "Foot_R"),
}


def normalise_name(name: str) -> str:
    """'mixamorig:LeftUpLeg' → 'leftupleg', 'Armature|Upper_Arm.L' → 'upperarml', 'CC_Base_L_Calf' → 'lcalf'."""
    bare = re.sub(r"[\s_.\-]", "", re.split(r"[:|]", name)[-1]).lower()
    prefix = next((p for p in PREFIXES if bare.startswith(p) and len(bare) > len(p)), "")
    return bare[len(prefix) :]


def candidates(joint: str) -> list[str]:
    """Normalised names that may stand for dataset joint `joint`, most likely first."""
    if joint in CENTRE_WORDS:
        return list(CENTRE_WORDS[joint])
    part, side = joint.rsplit("_", 1)
    long, short = SIDES[side]
    words = SIDED_WORDS[part]
    return (
        [f"{long}{w}" for w in words]
        + [f"{w}{long}" for w in words]
        + [f"{short}{w}" for w in words]
        + [f"{w}{short}" for w in words]
    )


def dataset_joints() -> list[str]:
    sided = [f"{part}_{side}" for side in SIDES for part in SIDED_WORDS]
    return list(CENTRE_WORDS) + sided


def auto_mapping(names: list[str], parents: list[int]) -> dict[str, str]:
    """{dataset joint: source joint} from the names: each source joint is taken once, and only
    where it lies below the source joint of its mapped dataset ancestor."""
    by_name = {normalise_name(n): n for n in names}
    taken: set[str] = set()
    mapping: dict[str, str] = {}
    for joint in dataset_joints():
        for candidate in candidates(joint):
            source = by_name.get(candidate)
            if source is not None and source not in taken:
                mapping[joint] = source
                taken.add(source)
                break
    return _drop_out_of_order(mapping, names, parents)


# Dataset parent of each mappable joint (Shoulder hangs from the Chest, the legs from the Hips).
DATASET_PARENT = {
    "Spine": "Hips",
    "Chest": "Spine",
    "Neck": "Chest",
    "Head": "Neck",
    **{f"Shoulder_{s}": "Chest" for s in SIDES},
    **{f"UpperArm_{s}": f"Shoulder_{s}" for s in SIDES},
    **{f"LowerArm_{s}": f"UpperArm_{s}" for s in SIDES},
    **{f"Hand_{s}": f"LowerArm_{s}" for s in SIDES},
    **{f"UpperLeg_{s}": "Hips" for s in SIDES},
    **{f"LowerLeg_{s}": f"UpperLeg_{s}" for s in SIDES},
    **{f"Foot_{s}": f"LowerLeg_{s}" for s in SIDES},
    **{f"Toes_{s}": f"Foot_{s}" for s in SIDES},
}


def mapped_ancestor(joint: str, mapping: dict[str, str]) -> str | None:
    """The nearest dataset ancestor of `joint` that the mapping names."""
    parent = DATASET_PARENT.get(joint)
    while parent is not None and parent not in mapping:
        parent = DATASET_PARENT.get(parent)
    return parent


def _drop_out_of_order(mapping: dict[str, str], names: list[str], parents: list[int]) -> dict[str, str]:
    """Leaves out joints whose source joint is not below the source of their mapped dataset
    ancestor (e.g. a 'LeftLeg' that is really an arm chain's joint in some rig)."""
    index = {n: i for i, n in enumerate(names)}

    def below(child: int, ancestor: int) -> bool:
        j = parents[child]
        while j >= 0 and j != ancestor:
            j = parents[j]
        return j == ancestor

    kept = dict(mapping)
    for joint in dataset_joints():
        if joint not in kept or joint == "Hips":
            continue
        ancestor = mapped_ancestor(joint, kept)
        if ancestor is not None and not below(index[kept[joint]], index[kept[ancestor]]):
            del kept[joint]
    return kept


def handless_sides(mapping: dict[str, str], names: list[str], parents: list[int]) -> list[str]:
    """The sides whose mapped forearm has no child joint and no hand mapped: a rig without hand
    joints (Blender's basic ones), whose forearm's End Site is the wrist."""
    with_children = {names[p] for p in parents if p >= 0}
    return [
        s
        for s in SIDES
        if f"Hand_{s}" not in mapping and f"LowerArm_{s}" in mapping and mapping[f"LowerArm_{s}"] not in with_children
    ]


def missing_limbs(mapping: dict[str, str], handless: Sequence[str] = ()) -> list[str]:
    """Limbs of LIMBS the mapping cannot drive, e.g. ['left arm (UpperArm_L, Hand_L)']; the
    hands of the `handless` sides are not asked for."""
    excused = {f"Hand_{s}" for s in handless}
    missing = []
    for limb, joints in LIMBS.items():
        absent = [
            j
            for j in joints
            if j not in excused and (all(a not in mapping for a in j) if isinstance(j, tuple) else j not in mapping)
        ]
        if absent:
            names = [j if isinstance(j, str) else " or ".join(j) for j in absent]
            missing.append(f"{limb} ({', '.join(names)})")
    return missing


def require_humanoid(mapping: dict[str, str], source: str, handless: Sequence[str] = ()) -> None:
    missing = missing_limbs(mapping, handless)
    if missing:
        raise MappingError(f"{source}: not a humanoid this app can retarget: could not find the {'; '.join(missing)}")


def check_mapping(mapping: dict[str, str], names: list[str], source: str) -> None:
    """A mapping read from a file or edited by hand: known dataset joints, existing source joints, each used once."""
    known = set(dataset_joints())
    for joint, source_joint in mapping.items():
        if joint not in known:
            raise MappingError(f"{source}: {joint!r} is not a dataset joint ({', '.join(sorted(known))})")
        if source_joint not in names:
            raise MappingError(f"{source}: {joint} maps to {source_joint!r}, which is no joint of the skeleton")
    used = list(mapping.values())
    repeated = sorted({s for s in used if used.count(s) > 1})
    if repeated:
        raise MappingError(f"{source}: source joint(s) {repeated} mapped twice")


def skeleton_signature(names: list[str], parents: list[int]) -> str:
    """A short key for a hierarchy (names and parents), under which the app saves a mapping:
    FNV-1a (32 bits, hex) of lines `name<parent`, as web/src/retarget/names.ts computes it."""
    text = "\n".join(f"{n}<{parents[i]}" for i, n in enumerate(names))
    value = 0x811C9DC5
    for byte in text.encode():
        value = ((value ^ byte) * 0x01000193) & 0xFFFFFFFF
    return f"{value:08x}"
