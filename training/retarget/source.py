"""A user's clip in the dataset's frame: y up, centimetres (web/src/retarget/source.ts).

A Z-up file in metres (Blender's default) or a Y-up one in inches is told apart by the
clip itself: "up" is the axis from the feet to the head, averaged over the frames (not the
rest pose: the dataset's own rest pose lies along x), and the unit is the one that makes
the leg (hip → knee → ankle at rest) closest to an adult's. Both can be overridden.

Changing the basis by a rotation c and a scale s keeps every joint's motion: offsets and
translations become s c·t, local rotations c q c⁻¹, so world positions become s c·p.

The rest pose a rig is aligned in is its file's zero frame when that stands (the feet below
the hips: a T- or A-pose); Character Creator's has every bone along +y, the legs pointing up,
and the twist of a bone swung half a turn onto the dataset's is anyone's. Such a rig is
aligned in its clip's first frame that stands instead (`reference_pose`), read as the rest
pose of a skeleton whose joint frames are turned by that frame's world rotations (`rerest`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.bvh import Bvh
from ..data.pose import bvh_to_local, forward_kinematics
from ..data.quat import quat_between, quat_inv, quat_mul, quat_rotate
from ..errors import MotionLabError
from .names import SIDES, dataset_joints

UNITS = {"cm": 1.0, "m": 100.0, "mm": 0.1, "in": 2.54}  # centimetres per file unit
UP_AXES = {"y": (0, 1, 0), "z": (0, 0, 1), "x": (1, 0, 0), "-y": (0, -1, 0), "-z": (0, 0, -1), "-x": (-1, 0, 0)}
ADULT_LEG_CM = 80.0  # hip → ankle of the dataset's performers (80.1 cm)


class SourceError(MotionLabError):
    """A source clip whose units or up axis cannot be read (an unknown override)."""


@dataclass
class Motion:
    """Local transforms of a skeleton over frames, as pose.py's bvh_to_local lays them out."""

    names: list[str]
    parents: np.ndarray  # [J]
    offsets: np.ndarray  # [J, 3]
    rotations: np.ndarray  # [F, J, 4]
    translations: np.ndarray  # [F, J, 3]
    frame_time: float

    @classmethod
    def from_bvh(cls, bvh: Bvh) -> Motion:
        rotations, translations = bvh_to_local(bvh)
        return cls(list(bvh.names), bvh.parents.copy(), bvh.offsets.copy(), rotations, translations, bvh.frame_time)

    def world(self) -> tuple[np.ndarray, np.ndarray]:
        """World rotations [F, J, 4] and positions [F, J, 3]."""
        return forward_kinematics(self.parents, self.rotations, self.translations)

    def rest_positions(self) -> np.ndarray:
        """World positions [J, 3] of the rest pose (every rotation identity, the offsets)."""
        identity = np.zeros((len(self.names), 4))
        identity[:, 0] = 1.0
        return forward_kinematics(self.parents, identity, self.offsets)[1]


@dataclass(frozen=True)
class Frame:
    """How a file's space maps to the dataset's: y_dataset = scale · c · x_file."""

    up: str  # a key of UP_AXES
    units: str  # a key of UNITS

    @property
    def scale(self) -> float:
        return UNITS[self.units]

    @property
    def rotation(self) -> np.ndarray:
        """[4] the rotation taking the file's up axis onto +y."""
        return quat_between(np.array(UP_AXES[self.up], dtype=np.float64), np.array([0.0, 1.0, 0.0]))


def leg_length(motion: Motion, mapping: dict[str, str]) -> float:
    """Hip → knee → ankle at rest (file units), the mean of both legs, through any extra joints."""
    rest = motion.rest_positions()
    index = {n: i for i, n in enumerate(motion.names)}
    lengths = []
    for side in SIDES:
        chain = [index[mapping[f"{part}_{side}"]] for part in ("UpperLeg", "LowerLeg", "Foot")]
        lengths.append(_path_length(motion, rest, chain[0], chain[2]))
    return float(np.mean(lengths))


def _path_length(motion: Motion, rest: np.ndarray, top: int, end: int) -> float:
    length, j = 0.0, end
    while j != top and j > 0:
        length += float(np.linalg.norm(rest[j] - rest[motion.parents[j]]))
        j = int(motion.parents[j])
    return length


def detect_units(motion: Motion, mapping: dict[str, str]) -> str:
    leg = leg_length(motion, mapping)
    return min(UNITS, key=lambda u: abs(np.log(leg * UNITS[u] / ADULT_LEG_CM)))


def detect_up(motion: Motion, mapping: dict[str, str]) -> str:
    """The signed axis closest to feet → head, averaged over the frames."""
    _, positions = motion.world()
    index = {n: i for i, n in enumerate(motion.names)}
    feet = positions[:, [index[mapping["Foot_L"]], index[mapping["Foot_R"]]]].mean(axis=1)  # [F, 3]
    rise = (positions[:, index[mapping["Head"]]] - feet).mean(axis=0)
    return max(UP_AXES, key=lambda k: float(np.dot(UP_AXES[k], rise)))


def detect_frame(motion: Motion, mapping: dict[str, str], up: str | None = None, units: str | None = None) -> Frame:
    if up is not None and up not in UP_AXES:
        raise SourceError(f"up axis {up!r}: expected one of {', '.join(UP_AXES)}")
    if units is not None and units not in UNITS:
        raise SourceError(f"units {units!r}: expected one of {', '.join(UNITS)}")
    return Frame(up or detect_up(motion, mapping), units or detect_units(motion, mapping))


def upright_dataset_clip(bvh: Bvh, up: str | None = None, units: str | None = None) -> tuple[Motion, Frame]:
    """A clip of the dataset's joints (any body) turned y up and in centimetres, with the
    frame it was found in: detected as for any source (`up`, `units` override), so that
    `prepare` reads a z-up file in metres as make_plan and the page do."""
    motion = Motion.from_bvh(bvh)
    frame = detect_frame(motion, {n: n for n in dataset_joints() if n in motion.names}, up, units)
    return to_dataset_frame(motion, frame), frame


def to_dataset_frame(motion: Motion, frame: Frame) -> Motion:
    """The same motion with y up, in centimetres."""
    return _change_basis(motion, frame.rotation, frame.scale)


def from_dataset_frame(motion: Motion, frame: Frame) -> Motion:
    """Inverse of to_dataset_frame: back to the file's up axis and units."""
    return _change_basis(motion, quat_inv(frame.rotation), 1.0 / frame.scale)


def stands(positions: np.ndarray, index: dict[str, int], mapping: dict[str, str]) -> np.ndarray:
    """Whether poses (joint positions [..., J, 3], y up) stand: each ankle lies below its hip
    by at least half the leg's length (hip → knee → ankle) → [...] bool."""
    ok = np.ones(positions.shape[:-2], dtype=bool)
    for side in SIDES:
        hip, knee, ankle = (
            positions[..., index[mapping[f"{part}_{side}"]], :] for part in ("UpperLeg", "LowerLeg", "Foot")
        )
        leg = np.linalg.norm(knee - hip, axis=-1) + np.linalg.norm(ankle - knee, axis=-1)
        ok &= hip[..., 1] - ankle[..., 1] >= 0.5 * leg
    return ok


def reference_pose(motion: Motion, mapping: dict[str, str]) -> tuple[int, np.ndarray] | None:
    """The frame (its index and world rotations [J, 4]) to align a rig in (y up): None while the
    rest pose stands, else the clip's first frame that does (None when none does)."""
    index = {n: i for i, n in enumerate(motion.names)}
    if stands(motion.rest_positions(), index, mapping):
        return None
    world_rot, world_pos = motion.world()
    standing = np.flatnonzero(stands(world_pos, index, mapping))
    return (int(standing[0]), world_rot[standing[0]]) if standing.size else None


def rerest(motion: Motion, reference: np.ndarray) -> Motion:
    """The same motion on a skeleton whose rest pose is `reference` (world rotations [J, 4]):
    each joint's frame turned by its R, so offsets and translations become R_parent·t and local
    rotations R_parent q R⁻¹, world positions staying put. rerest by the inverse rotations undoes it."""
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    parent = np.array([reference[p] if p >= 0 else identity for p in motion.parents])  # [J, 4]
    turned = np.broadcast_to(parent, motion.rotations.shape)
    rotations = quat_mul(
        quat_mul(turned, motion.rotations), quat_inv(np.broadcast_to(reference, motion.rotations.shape))
    )
    return Motion(
        list(motion.names),
        motion.parents.copy(),
        quat_rotate(parent, motion.offsets),
        rotations,
        quat_rotate(turned, motion.translations),
        motion.frame_time,
    )


def _change_basis(motion: Motion, c: np.ndarray, scale: float) -> Motion:
    c_inv = quat_inv(c)
    rotations = quat_mul(quat_mul(np.broadcast_to(c, motion.rotations.shape), motion.rotations), c_inv)
    return Motion(
        list(motion.names),
        motion.parents.copy(),
        scale * quat_rotate(c, motion.offsets),
        rotations,
        scale * quat_rotate(c, motion.translations),
        motion.frame_time,
    )
