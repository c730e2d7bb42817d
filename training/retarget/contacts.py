"""Foot contacts kept through a retarget (web/src/retarget/contacts.ts).

The source's contacts are found by the rule IK's foot lock uses (web/src/skeleton/foot_contacts.ts):
the ankle within 5 cm of its foot's floor and moving at most 1 cm per frame horizontally
(central difference), for at least 3 frames, speeds and durations stated at 30 fps. Each foot's
floor is the FLOOR_PERCENTILE-th percentile of its own ankle heights, not the lowest ankle of
both feet: on real captures one foot's brief dip (a marker glitch, a toe through the floor)
would otherwise lift the other foot, and the rest of its own clip, out of contact (CMU salsa_01
on its Daz rig found none). Only horizontal speed counts: a planted ankle still rises and sinks
as the heel rolls, and that is no slide to hold against. On the retargeted body the foot is
then held, for each contact, at its mean horizontal position over the contact by an analytic
two-bone IK of the thigh and shin (the foot keeps its world rotation), faded in and out over a
few frames outside the contact with a raised cosine.
"""

from __future__ import annotations

import numpy as np

from ..data.quat import quat_between, quat_exp, quat_inv, quat_mul, quat_rotate
from ..data.skeleton import Skeleton

HEIGHT_CM, SPEED_CM, MIN_FRAMES, BLEND_FRAMES = 5.0, 1.0, 3, 4  # at 30 fps, as CONTACT_DEFAULTS
CONTACT_FPS = 30.0
# Low enough to sit inside the stance phases' heights (each foot of a walk stands for a third
# of the frames or more, a dancer's standing foot longer), high enough that a dip shorter than
# 5 % of the clip does not lower the floor.
FLOOR_PERCENTILE = 5.0


def _round(x: float) -> int:
    """Halves up, as JavaScript's Math.round (Python's round takes them to even)."""
    return int(np.floor(x + 0.5))


def percentile(values: np.ndarray, q: float) -> float:
    """The q-th percentile (0-100), linear between the two nearest ranks (numpy's default);
    spelled out here and in foot_contacts.ts so both languages round alike."""
    ordered = np.sort(values)
    at = (len(ordered) - 1) * (q / 100)
    below = int(np.floor(at))
    above = min(below + 1, len(ordered) - 1)
    return float(ordered[below] + (ordered[above] - ordered[below]) * (at - below))


def contact_runs(foot: np.ndarray, frame_time: float) -> list[tuple[int, int]]:
    """(first, last) frame of each ground contact of one foot; foot [F, 3] world, y up, cm."""
    frames = foot.shape[0]
    if frames == 0:
        return []
    floor = percentile(foot[:, 1], FLOOR_PERCENTILE)
    speed_limit = SPEED_CM * CONTACT_FPS * frame_time
    shortest = max(1, _round(MIN_FRAMES / (CONTACT_FPS * frame_time)))
    before = np.maximum(np.arange(frames) - 1, 0)
    after = np.minimum(np.arange(frames) + 1, frames - 1)
    span = np.maximum(after - before, 1)
    speed = np.hypot(*(foot[after][:, [0, 2]] - foot[before][:, [0, 2]]).T) / span
    down = (foot[:, 1] - floor <= HEIGHT_CM) & (speed <= speed_limit)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], down.astype(np.int8), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2]) if b - a >= shortest]


def detect_contacts(feet: np.ndarray, frame_time: float) -> list[tuple[int, int, int]]:
    """(foot, first, last) frame of each ground contact; feet [F, 2, 3] world, y up, cm."""
    contacts = [(k, first, last) for k in range(feet.shape[1]) for first, last in contact_runs(feet[:, k], frame_time)]
    return sorted(contacts, key=lambda c: (c[1], c[0]))


def world_positions(target: Skeleton, world_rot: np.ndarray, hips_pos: np.ndarray, hips: int) -> np.ndarray:
    """Joint positions [F, J, 3] from world rotations [F, J, 4] and the Hips' positions."""
    positions = np.zeros(world_rot.shape[:2] + (3,))
    positions[:, hips] = hips_pos
    for j in range(hips + 1, len(target.names)):
        p = target.parents[j]
        positions[:, j] = positions[:, p] + quat_rotate(world_rot[:, p], target.offsets[j])
    return positions


def pin_feet(
    target: Skeleton,
    world_rot: np.ndarray,
    hips_pos: np.ndarray,
    legs: list[tuple[int, int, int]],
    contacts: list[tuple[int, int, int]],
    frame_time: float,
    mean_rot: np.ndarray,
) -> None:
    """Holds each contact's foot still on `world_rot` [F, J, 4] (in place), legs = (thigh,
    shin, foot) joints per foot; `mean_rot` [J, 4] gives a bend direction for straight legs."""
    frames = world_rot.shape[0]
    hips = int(target.parents[legs[0][0]])
    positions = world_positions(target, world_rot, hips_pos, hips)
    blend = max(1, _round(BLEND_FRAMES / (CONTACT_FPS * frame_time)))
    for foot, (thigh, shin, ankle) in enumerate(legs):
        weight = np.zeros(frames)
        goal = positions[:, ankle].copy()  # [F, 3]
        for f, first, last in contacts:
            if f != foot:
                continue
            held = positions[first : last + 1, ankle, [0, 2]].mean(axis=0)
            for t in range(max(0, first - blend), min(frames, last + blend + 1)):
                gap = first - t if t < first else t - last if t > last else 0
                w = 0.5 + 0.5 * np.cos(np.pi * gap / (blend + 1))
                if w > weight[t]:
                    weight[t] = w
                    goal[t, [0, 2]] = held
        moving = weight > 0
        if not moving.any():
            continue
        goal[moving] = positions[moving, ankle] + weight[moving, None] * (goal[moving] - positions[moving, ankle])
        _two_bone(target, world_rot, positions, (thigh, shin, ankle), goal, moving, mean_rot)


def _two_bone(
    target: Skeleton,
    world_rot: np.ndarray,
    positions: np.ndarray,
    leg: tuple[int, int, int],
    goal: np.ndarray,
    frames: np.ndarray,
    mean_rot: np.ndarray,
) -> None:
    """Turns thigh and shin (world rotations, in place) of the selected frames so the ankle reaches `goal`."""
    thigh, shin, ankle = leg
    hip, knee, foot = positions[frames, thigh], positions[frames, shin], positions[frames, ankle]
    upper, lower = knee - hip, foot - knee  # [N, 3]
    l1, l2 = np.linalg.norm(upper, axis=-1), np.linalg.norm(lower, axis=-1)
    reach = np.clip(np.linalg.norm(goal[frames] - hip, axis=-1), np.abs(l1 - l2) + 1e-6, (l1 + l2) * (1 - 1e-9))
    bend_now = np.arccos(np.clip((upper * lower).sum(-1) / (l1 * l2), -1.0, 1.0))
    bend_goal = np.pi - np.arccos(np.clip((l1**2 + l2**2 - reach**2) / (2 * l1 * l2), -1.0, 1.0))
    axis = np.cross(upper, lower)
    # A straight leg has no bend plane: take the mean pose's, carried by the thigh.
    mean_axis = _mean_bend_axis(target, mean_rot, leg)
    fallback = quat_rotate(world_rot[frames, thigh], mean_axis)
    straight = np.linalg.norm(axis, axis=-1) < 1e-6 * l1 * l2
    axis = np.where(straight[:, None], fallback, axis)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    knee_turn = quat_exp(axis * (bend_goal - bend_now)[:, None])
    world_rot[frames, shin] = quat_mul(knee_turn, world_rot[frames, shin])
    reached = knee + quat_rotate(knee_turn, lower)
    hip_turn = quat_between(reached - hip, goal[frames] - hip)
    world_rot[frames, thigh] = quat_mul(hip_turn, world_rot[frames, thigh])
    world_rot[frames, shin] = quat_mul(hip_turn, world_rot[frames, shin])


def _mean_bend_axis(target: Skeleton, mean_rot: np.ndarray, leg: tuple[int, int, int]) -> np.ndarray:
    """The knee's bend axis in the mean pose, in the thigh's frame."""
    thigh, shin, ankle = leg
    upper = quat_rotate(mean_rot[thigh], target.offsets[shin])
    lower = quat_rotate(mean_rot[shin], target.offsets[ankle])
    return quat_rotate(quat_inv(mean_rot[thigh]), np.cross(upper, lower))


def contact_drift(feet: np.ndarray, contacts: list[tuple[int, int, int]]) -> np.ndarray:
    """Per contact: the largest horizontal distance (cm) of the foot from where the contact began."""
    return np.array(
        [
            np.linalg.norm(feet[first : last + 1, foot, [0, 2]] - feet[first, foot, [0, 2]], axis=-1).max()
            for foot, first, last in contacts
        ]
    )
