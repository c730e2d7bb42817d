"""BVH reading and writing.

A `Bvh` keeps the file's own data: hierarchy (root-first parent order), offsets,
per-joint channel names, end sites, frame time and the raw channel matrix. It knows
nothing about pose vectors; `pose.py` converts between the two.

Errors are `BvhError`s that name the file and the line, because a user dropping a
broken file into the pipeline needs to find the problem in a text editor.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import MotionLabError
from .finite import refuse_non_finite

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
VALID_CHANNELS = POSITION_CHANNELS + ROTATION_CHANNELS


class BvhError(MotionLabError):
    """A malformed BVH file; the message names the source and the line."""

    def __init__(self, source: str, line: int | None, message: str):
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {message}")
        self.source = source
        self.line = line
        self.reason = message


@dataclass
class Bvh:
    names: list[str]
    parents: np.ndarray  # [J] int, -1 for the root, parents[j] < j
    offsets: np.ndarray  # [J, 3] float64, centimetres in this dataset
    channels: list[list[str]]  # per joint, e.g. ["Xposition", ..., "Zrotation", "Xrotation", "Yrotation"]
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)  # joint index -> [3] offset
    frame_time: float = 1.0 / 30.0
    motion: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # [F, C] float64
    joint_lines: list[int] = field(default_factory=list)  # 1-based line of each joint's ROOT/JOINT name, when parsed

    @property
    def num_frames(self) -> int:
        return int(self.motion.shape[0])

    @property
    def num_channels(self) -> int:
        return sum(len(c) for c in self.channels)

    def channel_offsets(self) -> np.ndarray:
        """[J] index of each joint's first channel in a motion row."""
        counts = np.array([len(c) for c in self.channels], dtype=np.int64)
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)


class _Tokens:
    """Whitespace tokens of the hierarchy with their 1-based line numbers."""

    def __init__(self, lines: list[str], source: str):
        self.items: list[tuple[str, int]] = []
        for number, line in enumerate(lines, start=1):
            if line.lstrip().startswith("#"):
                continue  # comment lines (e.g. a licence header) are not part of the grammar
            for token in line.split():
                self.items.append((token, number))
        self.pos = 0
        self.source = source

    def line(self) -> int | None:
        if self.pos < len(self.items):
            return self.items[self.pos][1]
        return self.items[-1][1] if self.items else None

    def next(self, what: str) -> str:
        if self.pos >= len(self.items):
            raise BvhError(self.source, self.line(), f"file ends early, expected {what}")
        token = self.items[self.pos][0]
        self.pos += 1
        return token

    def expect(self, word: str) -> None:
        line = self.line()
        token = self.next(repr(word))
        if token != word:
            raise BvhError(self.source, line, f"expected {word!r}, found {token!r}")

    def number(self, what: str) -> float:
        line = self.line()
        token = self.next(what)
        try:
            value = float(token)
        except ValueError:
            raise BvhError(self.source, line, f"{what} is not a number: {token!r}") from None
        if not math.isfinite(value):
            raise BvhError(self.source, line, f"{what} is not finite: {token!r}")
        return value


def parse_bvh(text: str, source: str = "<bvh>") -> Bvh:
    """Parses BVH text. Raises BvhError naming `source` and the line on any problem."""
    lines = text.removeprefix("\ufeff").splitlines()  # a UTF-8 byte-order mark, as browsers strip it
    motion_line = next((i for i, l in enumerate(lines) if l.strip().upper().startswith("MOTION")), None)
    if motion_line is None:
        raise BvhError(source, len(lines) or None, "no MOTION section (file truncated?)")
    tokens = _Tokens(lines[:motion_line], source)
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_sites: dict[int, np.ndarray] = {}
    joint_lines: list[int] = []

    tokens.expect("HIERARCHY")
    tokens.expect("ROOT")

    def read_joint(parent: int) -> None:
        name_line = tokens.line()
        name = tokens.next("joint name")
        if name in names:
            raise BvhError(source, name_line, f"joint name {name!r} appears twice")
        index = len(names)
        names.append(name)
        joint_lines.append(name_line or 0)
        parents.append(parent)
        tokens.expect("{")
        tokens.expect("OFFSET")
        offsets.append([tokens.number(f"OFFSET of {name}") for _ in range(3)])
        channel_line = tokens.line()
        tokens.expect("CHANNELS")
        count_token = tokens.next("channel count")
        if not count_token.isdigit():
            raise BvhError(source, channel_line, f"channel count of {name} is not an integer: {count_token!r}")
        joint_channels = [tokens.next(f"channel of {name}") for _ in range(int(count_token))]
        for ch in joint_channels:
            if ch not in VALID_CHANNELS:
                raise BvhError(source, channel_line, f"unknown channel {ch!r} on joint {name}")
        if len(set(joint_channels)) != len(joint_channels):
            raise BvhError(source, channel_line, f"repeated channel on joint {name}")
        channels.append(joint_channels)
        while True:
            line = tokens.line()
            word = tokens.next("JOINT, End Site or '}'")
            if word == "}":
                return
            if word == "JOINT":
                read_joint(index)
            elif word == "End":
                tokens.expect("Site")
                tokens.expect("{")
                tokens.expect("OFFSET")
                end_sites[index] = np.array([tokens.number(f"End Site OFFSET of {name}") for _ in range(3)])
                tokens.expect("}")
            else:
                raise BvhError(source, line, f"expected JOINT, End Site or '}}' in {name}, found {word!r}")

    read_joint(-1)
    if tokens.pos != len(tokens.items):
        raise BvhError(source, tokens.line(), f"unexpected {tokens.items[tokens.pos][0]!r} after the hierarchy")

    num_channels = sum(len(c) for c in channels)
    frames, frame_time, first_data = _read_motion_header(lines, motion_line, source)
    data_lines = [(i, l) for i, l in enumerate(lines[first_data:], start=first_data) if l.strip()]
    if frames == 0:
        raise BvhError(source, motion_line + 2, "the clip has zero frames")
    if len(data_lines) < frames:
        raise BvhError(source, len(lines), f"file truncated: header says {frames} frames, found {len(data_lines)}")
    if len(data_lines) > frames:
        raise BvhError(source, data_lines[frames][0] + 1, f"header says {frames} frames but more lines follow")
    motion = _read_motion_rows(data_lines, num_channels, source)
    return Bvh(
        names,
        np.array(parents, dtype=np.int64),
        np.array(offsets, dtype=np.float64),
        channels,
        end_sites,
        frame_time,
        motion,
        joint_lines,
    )


def _read_motion_header(lines: list[str], motion_line: int, source: str) -> tuple[int, float, int]:
    def field_value(index: int, label: str) -> str:
        if index >= len(lines):
            raise BvhError(source, index, f"file ends before '{label}'")
        match = re.match(rf"\s*{label}\s*(.*)$", lines[index])
        if not match:
            raise BvhError(source, index + 1, f"expected '{label}', found {lines[index].strip()!r}")
        return match.group(1).strip()

    frames_text = field_value(motion_line + 1, "Frames:")
    if not frames_text.isdigit():
        raise BvhError(source, motion_line + 2, f"frame count is not an integer: {frames_text!r}")
    time_text = field_value(motion_line + 2, "Frame Time:")
    try:
        frame_time = float(time_text)
    except ValueError:
        raise BvhError(source, motion_line + 3, f"frame time is not a number: {time_text!r}") from None
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise BvhError(source, motion_line + 3, f"frame time must be positive, found {time_text!r}")
    return int(frames_text), frame_time, motion_line + 3


def _read_motion_rows(data_lines: list[tuple[int, str]], num_channels: int, source: str) -> np.ndarray:
    rows = [l.split() for _, l in data_lines]
    try:
        fast = all(len(r) == num_channels for r in rows)  # per row: a wrapped line must not pass
        flat = np.array([v for r in rows for v in r], dtype=np.float64) if fast else None
    except ValueError:
        flat = None
    if flat is not None and np.all(np.isfinite(flat)):
        return flat.reshape(len(data_lines), num_channels)  # [F, C]
    # Slow path only to find and name the bad line.
    for index, line in data_lines:
        values = line.split()
        if len(values) != num_channels:
            raise BvhError(
                source, index + 1, f"frame has {len(values)} values, the hierarchy declares {num_channels} channels"
            )
        for column, value in enumerate(values):
            try:
                number = float(value)
            except ValueError:
                raise BvhError(source, index + 1, f"value {column + 1} is not a number: {value!r}") from None
            if not math.isfinite(number):
                raise BvhError(source, index + 1, f"value {column + 1} is not finite: {value!r}")
    raise BvhError(source, None, "could not read the MOTION data")


def format_number(value: float) -> str:
    """Fixed 6 decimals, as the dataset prints; '-0.000000' normalised to '0.000000'."""
    text = f"{value:.6f}"
    return "0.000000" if text == "-0.000000" else text


def finite_bvh(bvh: Bvh, source: str = "<bvh>") -> Bvh:
    """`bvh`, unchanged when every number it would print is finite; else a NonFiniteError naming
    the joint and frame (counted from 1), e.g. `walk.bvh: frame 12, joint Neck (Zrotation) is NaN`:
    a NaN printed into a file is read back by no importer, and the message points at the cause."""
    refuse_non_finite(source, np.array([bvh.frame_time]), lambda _: "Frame Time")
    refuse_non_finite(source, bvh.offsets, lambda j, k: f"joint {bvh.names[j]} (OFFSET {'xyz'[k]})")
    for j, site in bvh.end_sites.items():
        refuse_non_finite(source, site, lambda k, j=j: f"joint {bvh.names[j]} (End Site OFFSET {'xyz'[k]})")
    joint_of = np.repeat(np.arange(len(bvh.names)), [len(c) for c in bvh.channels])
    channel_of = [c for channels in bvh.channels for c in channels]
    refuse_non_finite(
        source, bvh.motion, lambda f, c: f"frame {f + 1}, joint {bvh.names[joint_of[c]]} ({channel_of[c]})"
    )
    return bvh


def write_bvh(bvh: Bvh, header_comment: str | None = None, source: str = "<bvh>") -> str:
    """BVH text for `bvh` (finite_bvh's check first; `source` names the file in its message).
    Blender and three.js ignore nothing here; comments go before HIERARCHY only when asked,
    since not every importer accepts them."""
    finite_bvh(bvh, source)
    out: list[str] = []
    children: dict[int, list[int]] = {}
    for j, p in enumerate(bvh.parents.tolist()):
        children.setdefault(int(p), []).append(j)

    def emit(j: int, depth: int) -> None:
        pad = "\t" * depth
        out.append(f"{pad}{'ROOT' if bvh.parents[j] < 0 else 'JOINT'} {bvh.names[j]}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {' '.join(format_number(v) for v in bvh.offsets[j])}")
        out.append(f"{pad}\tCHANNELS {len(bvh.channels[j])} {' '.join(bvh.channels[j])}")
        for child in children.get(j, []):
            emit(child, depth + 1)
        if j in bvh.end_sites:
            out.append(f"{pad}\tEnd Site")
            out.append(f"{pad}\t{{")
            out.append(f"{pad}\t\tOFFSET {' '.join(format_number(v) for v in bvh.end_sites[j])}")
            out.append(f"{pad}\t}}")
        out.append(f"{pad}}}")

    if header_comment:
        out.extend(f"# {line}" for line in header_comment.splitlines())
    out.append("HIERARCHY")
    emit(0, 0)
    out.append("MOTION")
    out.append(f"Frames: {bvh.num_frames}")
    out.append(f"Frame Time: {bvh.frame_time:.7f}")
    for row in bvh.motion:
        out.append(" ".join(format_number(v) for v in row))
    return "\n".join(out) + "\n"
