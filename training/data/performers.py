"""The fixed three-part split of the other-performers archive (`other-performers.tar.xz`, people
the training data never saw, on three rigs), by person where the names tell, from member names
alone:

- **test** (reported only, never used to choose anything): CMU subjects 3, 6 and 7
  (`cmu-on-cc-rig/`), the ReActIdle persons with odd ids, the odd-numbered dance clips
  (`cmu-dance-on-daz-rig/`: salsa, martial arts and Indian dance alike);
- **validation** (recipe, epoch and remedy choices may look at it): CMU subjects 1 and 2,
  the ReActIdle ids divisible by 4, the even-numbered salsa and martial-arts clips;
- **train-allowed** (the only part any model may train on, as unlabelled motion): CMU
  subject 5, the remaining ReActIdle ids (2 mod 4), the even-numbered Indian-dance clips.

Member names look like `other-performers/cmu-on-cc-rig/006_14.bvh` (CMU subject 6, trial 14),
`other-performers/reactidle/genuine_012_genuine.bvh` (person 12; the acted and the genuine clip
of one person share a part) and `other-performers/cmu-dance-on-daz-rig/salsa_07.bvh`.
`cmu-dance-on-daz-rig/standard.bvh` (a 3-frame rest pose, no performance), the READMEs and
licences are in no part. A BVH whose name matches no rule (a subject, folder or family the
rules do not name) raises PerformerSplitError naming it, so a changed archive is noticed
rather than silently split.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from ..errors import MotionLabError

PARTS = ("test", "validation", "train-allowed")
LEFT_OUT = ("standard.bvh",)  # BVH files of the archive that are no performance
CMU_SUBJECTS = {3: "test", 6: "test", 7: "test", 1: "validation", 2: "validation", 5: "train-allowed"}
# Dance family → the part of its even-numbered clips (every odd-numbered clip is test).
DANCE_EVEN = {"salsa": "validation", "martial": "validation", "indian": "train-allowed"}

_CMU = re.compile(r"(\d{3})_(\d{2})\.bvh")
_REACTIDLE = re.compile(r"(acted|genuine)_(\d{3})_(acted|genuine)\.bvh")
_DANCE = re.compile(r"([a-z]+)_(\d{2})\.bvh")


class PerformerSplitError(MotionLabError):
    """A BVH member of the other-performers archive that no rule of the split places."""


def _folder_and_file(member: str) -> tuple[str, str]:
    parts = member.strip("/").split("/")
    return (parts[-2] if len(parts) >= 2 else ""), parts[-1]


def performer_of(member: str) -> str | None:
    """The person a member's motion is of, where its name tells: `cmu-subject-6`,
    `reactidle-person-12`; None for the dance clips (the names do not say who danced) and for
    files in no part. Raises PerformerSplitError as part_of does."""
    if part_of(member) is None:
        return None
    folder, name = _folder_and_file(member)
    if folder == "cmu-on-cc-rig":
        match = _CMU.fullmatch(name)
        assert match is not None  # part_of placed it
        return f"cmu-subject-{int(match[1])}"
    if folder == "reactidle":
        match = _REACTIDLE.fullmatch(name)
        assert match is not None
        return f"reactidle-person-{int(match[2])}"
    return None


def part_of(member: str) -> str | None:
    """ "test", "validation" or "train-allowed" for a BVH member of the archive (a path inside
    it, or just `<folder>/<file>.bvh`); None for a file in no part (`standard.bvh`, READMEs,
    licences, anything not a BVH). Raises PerformerSplitError for a BVH no rule places."""
    folder, name = _folder_and_file(member)
    if not name.lower().endswith(".bvh") or name in LEFT_OUT:
        return None
    if folder == "cmu-on-cc-rig" and (match := _CMU.fullmatch(name)):
        subject = int(match[1])
        if subject in CMU_SUBJECTS:
            return CMU_SUBJECTS[subject]
        raise PerformerSplitError(
            f"{member}: CMU subject {subject} is in no part of the split "
            f"(the rules name subjects {', '.join(map(str, sorted(CMU_SUBJECTS)))})"
        )
    if folder == "reactidle" and (match := _REACTIDLE.fullmatch(name)) and match[1] == match[3]:
        person = int(match[2])
        return "test" if person % 2 else "validation" if person % 4 == 0 else "train-allowed"
    if folder == "cmu-dance-on-daz-rig" and (match := _DANCE.fullmatch(name)):
        family, number = match[1], int(match[2])
        if family not in DANCE_EVEN:
            raise PerformerSplitError(
                f"{member}: dance family {family!r} is in no part of the split "
                f"(the rules name {', '.join(sorted(DANCE_EVEN))})"
            )
        return "test" if number % 2 else DANCE_EVEN[family]
    raise PerformerSplitError(
        f"{member}: a BVH that no rule of the other-performers split places (expected "
        "cmu-on-cc-rig/SSS_TT.bvh, reactidle/acted_NNN_acted.bvh or genuine_NNN_genuine.bvh, "
        "cmu-dance-on-daz-rig/<salsa|martial|indian>_NN.bvh)"
    )


def split_members(names: Iterable[str]) -> dict[str, list[str]]:
    """The members of each part, sorted: {"test": […], "validation": […], "train-allowed": […]};
    names in no part are left out. Raises PerformerSplitError for a BVH no rule places."""
    out: dict[str, list[str]] = {part: [] for part in PARTS}
    for name in names:
        part = part_of(name)
        if part is not None:
            out[part].append(name)
    return {part: sorted(members) for part, members in out.items()}
