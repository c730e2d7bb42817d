"""The dataset's skeleton, and the check that a BVH file uses it.

"Same skeleton" means the same joint names and hierarchy. Bone lengths may differ (another
performer, another calibration: pose vectors are rotations, so every model applies) and so
may the channels (another rotation order per joint, a root without position channels):
bvh_to_local reads any of them. `offset_difference` states how far the bone offsets are
from the dataset's, so a caller can say so instead of refusing. The OFFSET of Hips differs
from clip to clip in Bandai-Namco data (its position channels override it), so offsets of
`joint_Root` and `Hips` are not compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bvh import ROTATION_CHANNELS, Bvh, BvhError

ROOT_NAME = "joint_Root"  # dummy root, zero offset, channels always zero
HIPS_NAME = "Hips"  # the root of the pose: its world position and rotation carry the trajectory
EFFECTOR_NAMES = ("Head", "Hand_L", "Hand_R", "Foot_L", "Foot_R")  # IK's 5 constrained joints
ACROSS_JOINTS = ("UpperLeg_L", "UpperLeg_R")  # the pelvis's left-right axis defines heading
OFFSET_TOLERANCE_CM = 1e-3


@dataclass
class Skeleton:
    names: list[str]
    parents: np.ndarray  # [J], root-first: parents[0] == -1 and parents[j] < j
    offsets: np.ndarray  # [J, 3] cm
    channels: list[list[str]]
    end_sites: dict[int, np.ndarray]

    def __post_init__(self) -> None:
        assert self.parents[0] == -1 and all(0 <= p < j for j, p in enumerate(self.parents[1:], 1)), (
            "skeleton joints must be ordered root first (parents[j] < j)"
        )

    @classmethod
    def from_bvh(cls, bvh: Bvh) -> Skeleton:
        return cls(
            list(bvh.names),
            bvh.parents.copy(),
            bvh.offsets.copy(),
            [list(c) for c in bvh.channels],
            {k: v.copy() for k, v in bvh.end_sites.items()},
        )

    def index(self, name: str) -> int:
        return self.names.index(name)

    def to_json(self) -> dict:
        return {
            "names": self.names,
            "parents": self.parents.tolist(),
            "offsets": self.offsets.tolist(),
            "channels": self.channels,
            "end_sites": {self.names[k]: v.tolist() for k, v in sorted(self.end_sites.items())},
        }

    @classmethod
    def from_json(cls, data: dict) -> Skeleton:
        names = list(data["names"])
        return cls(
            names,
            np.array(data["parents"], dtype=np.int64),
            np.array(data["offsets"], dtype=np.float64),
            [list(c) for c in data["channels"]],
            {names.index(k): np.array(v, dtype=np.float64) for k, v in data["end_sites"].items()},
        )


def skeleton_mismatch(expected: Skeleton, bvh: Bvh) -> str | None:
    """Why `bvh` does not use `expected`'s skeleton ("line N: ..." when the file's lines are
    known), or None when it does (whatever its bone lengths and channel orders)."""
    found = _mismatch(expected, bvh)
    if found is None:
        return None
    joint, reason = found
    line = bvh.joint_lines[joint] if joint is not None and joint < len(bvh.joint_lines) else None
    return f"line {line}: {reason}" if line else reason


def _mismatch(expected: Skeleton, bvh: Bvh) -> tuple[int | None, str] | None:
    """(index of the joint in `bvh` where it differs, reason) or None."""
    if bvh.names != expected.names:
        missing = [n for n in expected.names if n not in bvh.names]
        extra = [n for n in bvh.names if n not in expected.names]
        if missing or extra:
            first = bvh.names.index(extra[0]) if extra else None
            return first, f"other skeleton: unknown joints {extra[:5]}, missing joints {missing[:5]}"
        first = next(j for j, (a, b) in enumerate(zip(bvh.names, expected.names)) if a != b)
        return first, "other skeleton: joints in another order"
    if not np.array_equal(bvh.parents, expected.parents):
        j = int(np.flatnonzero(bvh.parents != expected.parents)[0])
        return j, f"other skeleton: joint {bvh.names[j]} has another parent"
    for j, name in enumerate(expected.names):
        rotations = sum(c in ROTATION_CHANNELS for c in bvh.channels[j])
        if rotations not in (0, 3):
            return j, f"joint {name} has {rotations} rotation channels; a rotation needs 0 or 3"
    return None


def offset_difference(expected: Skeleton, bvh: Bvh | Skeleton) -> tuple[str, float] | None:
    """(joint, cm) of the bone offset farthest from `expected`'s, or None when every offset is
    within OFFSET_TOLERANCE_CM; for skeletons that pass skeleton_mismatch."""
    compared = [j for j, n in enumerate(expected.names) if n not in (ROOT_NAME, HIPS_NAME)]
    deviation = np.linalg.norm(bvh.offsets[compared] - expected.offsets[compared], axis=1)
    if deviation.max() <= OFFSET_TOLERANCE_CM:
        return None
    worst = int(deviation.argmax())
    return expected.names[compared[worst]], float(deviation[worst])


def require_skeleton(expected: Skeleton, bvh: Bvh, source: str) -> None:
    found = _mismatch(expected, bvh)
    if found is not None:
        joint, reason = found
        line = bvh.joint_lines[joint] if joint is not None and joint < len(bvh.joint_lines) else None
        raise BvhError(source, line or None, reason)
