"""The rig corpus check (`npm run check:rigs`; `python -m training check-rigs`): every clip of
other-performers.tar.xz — people the training data never saw, on three rigs users really
have — retargeted onto the dataset skeleton and judged (tests/web/rig_corpus.ts is the page's
side of it).

The judge does not use the retargeter's arithmetic: joint positions of the source file and of
the result (written as BVH and parsed again) come from scipy's Euler-angle rotations composed as
matrices, channel by channel as the files declare them, not from data/quat.py's quaternions.
Per clip it asserts finite pose vectors and the limb-direction goals (median ≤ 5°, p95 ≤ 12°
over frames × bones; a bone runs from a mapped joint to the next mapped joint down its chain
that lies elsewhere at rest, a handless forearm to its End Site), and reports the contacts
found and their drift. The corpus's README says every Character Creator clip starts with a
T-pose frame; the check measures it (arms from level, thighs from straight down) and reports
how many do rather than assuming it (in this corpus only some do: `first_frame_t_poses`).
"""

from __future__ import annotations

import platform
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

from ..data.bvh import Bvh, parse_bvh, write_bvh
from ..data.pose import PoseSpec, encode, local_to_bvh
from ..errors import MotionLabError
from ..export.fixture_random import uniform
from .command import contacts_and_drift
from .names import SIDES
from .transfer import Plan, make_plan, retarget

LIMB_MEDIAN_DEG, LIMB_P95_DEG = 5.0, 12.0
T_POSE_DEG = 15.0  # arms within this of level and legs of straight down in a T-pose frame
# Folder of the archive → the rig family it holds (what the README's list says).
FAMILIES = {
    "cmu-on-cc-rig": "Reallusion Character Creator / iClone (`CC_Base_` names; twist, share, finger and facial bones)",
    "reactidle": "Blender (`.L`/`.R` names, zero-length `spine`, no hand joints, metres)",
    "cmu-dance-on-daz-rig": "Daz / Poser (`hip`, `abdomen`, `lShldr`, `rThigh`…; 120 fps)",
}
SAMPLE_SEED = 21
# The measured chains, root end first (tests/web/rig_corpus.ts has the same).
CHAINS = [
    ("Hips", "Spine", "Chest", "Neck", "Head"),
    *(
        tuple(f"{j}_{s}" for j in chain)
        for s in SIDES
        for chain in (("Shoulder", "UpperArm", "LowerArm", "Hand"), ("UpperLeg", "LowerLeg", "Foot", "Toes"))
    ),
]


def corpus_members(archive: tarfile.TarFile) -> list[str]:
    """The archive's BVH clips, sorted: `other-performers/<folder>/<clip>.bvh`."""
    return sorted(m.name for m in archive.getmembers() if m.isfile() and m.name.endswith(".bvh"))


def sample(names: list[str], count: int, seed: int = SAMPLE_SEED) -> list[str]:
    """`count` names drawn without replacement by the project's seeded generator (mulberry32,
    export/fixture_random.py), so the page's test (tests/web/rig_corpus.ts) draws the same ones."""
    pool, draw, out = list(names), uniform(seed), []
    for _ in range(min(count, len(pool))):
        out.append(pool.pop(int(next(draw) * len(pool))))
    return sorted(out)


def euler_fk(bvh: Bvh) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """World joint positions [F, J, 3] (file units) from the channels as written: each joint's
    rotation channels compose left to right (intrinsic), position channels replace the offset;
    and each End Site's world positions [F, 3] by its joint (a wrist where a rig has no hands)."""
    from scipy.spatial.transform import Rotation

    frames, joints = bvh.num_frames, len(bvh.names)
    first = bvh.channel_offsets()
    world_rot = np.zeros((frames, joints, 3, 3))
    world_pos = np.zeros((frames, joints, 3))
    for j, channels in enumerate(bvh.channels):
        local_pos = np.broadcast_to(bvh.offsets[j], (frames, 3)).copy()
        local_rot = np.broadcast_to(np.eye(3), (frames, 3, 3)).copy()
        axes = "".join(c[0] for c in channels if c.endswith("rotation"))
        if axes:
            columns = [first[j] + k for k, c in enumerate(channels) if c.endswith("rotation")]
            local_rot = Rotation.from_euler(axes.upper(), bvh.motion[:, columns], degrees=True).as_matrix()
        for k, c in enumerate(channels):
            if c.endswith("position"):
                local_pos[:, "XYZ".index(c[0])] = bvh.motion[:, first[j] + k]
        p = bvh.parents[j]
        if p < 0:
            world_rot[:, j], world_pos[:, j] = local_rot, local_pos
        else:
            world_rot[:, j] = world_rot[:, p] @ local_rot
            world_pos[:, j] = world_pos[:, p] + np.einsum("fab,fb->fa", world_rot[:, p], local_pos)
    sites = {j: world_pos[:, j] + world_rot[:, j] @ site for j, site in bvh.end_sites.items()}
    return world_pos, sites


def bone_pairs(mapping: dict[str, str], source: Bvh, shortest: float) -> list[tuple[str, str | None]]:
    """(dataset joint, dataset joint its bone runs to) for every bone the judge measures: along
    each chain, to the next mapped joint that lies `shortest` or more away at rest; None for a
    handless forearm, whose bone runs to its End Site."""
    rest = np.zeros((len(source.names), 3))  # every rotation zero: each joint at its parent's plus its offset
    for j, p in enumerate(source.parents):
        rest[j] = source.offsets[j] + (rest[p] if p >= 0 else 0.0)
    at = {joint: rest[source.names.index(s)] for joint, s in mapping.items()}
    pairs: list[tuple[str, str | None]] = []
    for chain in CHAINS:
        mapped = [j for j in chain if j in mapping]
        for i, joint in enumerate(mapped):
            along = next((n for n in mapped[i + 1 :] if np.linalg.norm(at[n] - at[joint]) >= shortest), None)
            if along is not None:
                pairs.append((joint, along))
            elif (
                joint.startswith("LowerArm")
                and f"Hand_{joint[-1]}" not in mapping
                and source.names.index(mapping[joint]) in source.end_sites
            ):
                pairs.append((joint, None))
    return pairs


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-300)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def t_pose_degrees(pos: np.ndarray, names: list[str], mapping: dict[str, str], up: np.ndarray) -> float:
    """The largest angle (degrees) of one frame's upper arms from level and thighs from straight
    down (`pos` [J, 3] joint positions, `up` the file's up axis)."""
    index = {n: i for i, n in enumerate(names)}
    worst = 0.0
    for s in SIDES:
        arm = pos[index[mapping[f"LowerArm_{s}"]]] - pos[index[mapping[f"UpperArm_{s}"]]]
        leg = pos[index[mapping[f"LowerLeg_{s}"]]] - pos[index[mapping[f"UpperLeg_{s}"]]]
        worst = max(worst, abs(90.0 - float(_angles(arm, up))), float(_angles(leg, -up)))
    return worst


def limb_angles(
    source: Bvh,
    plan: Plan,
    spec: PoseSpec,
    rotations: np.ndarray,
    translations: np.ndarray,
    src_fk: tuple[np.ndarray, dict[int, np.ndarray]] | None = None,
) -> tuple[np.ndarray, list[tuple[str, str | None]]]:
    """Angles (degrees) [F, B] between each measured bone of the result (local rotations
    [F, Jt, 4] and translations [F, Jt, 3] on the dataset skeleton, written as BVH and parsed
    again) and the source's (`src_fk`: euler_fk(source), when the caller has it), and the bones."""
    from scipy.spatial.transform import Rotation

    result = parse_bvh(write_bvh(local_to_bvh(spec.skeleton, rotations, translations, source.frame_time)), "result")
    src, sites = euler_fk(source) if src_fk is None else src_fk  # [F, Js, 3] file axes
    out, _ = euler_fk(result)  # [F, Jt, 3] y up, cm
    c = Rotation.from_quat(plan.frame.rotation[[1, 2, 3, 0]]).as_matrix()  # file axes → y up (scipy's x, y, z, w)
    index = {n: i for i, n in enumerate(source.names)}
    pairs = bone_pairs(plan.mapping, source, plan.shortest / plan.frame.scale)
    angles = []
    for joint, child in pairs:
        s = index[plan.mapping[joint]]
        far = sites[s] if child is None else src[:, index[plan.mapping[child]]]
        child_t = spec.skeleton.index(child if child is not None else f"Hand_{joint[-1]}")
        angles.append(_angles(out[:, child_t] - out[:, spec.skeleton.index(joint)], (far - src[:, s]) @ c.T))
    return np.stack(angles, axis=1), pairs


def _kept(value: float) -> float:
    """A measured angle (degrees) or drift (cm) as the results file keeps it: 1e-4 is far below
    any goal, and the file stays small (the page's rows are rounded alike)."""
    return round(float(value), 4)


def check_clip(path: Path, name: str, spec: PoseSpec) -> dict:
    """One clip retargeted and judged: a row of the results file."""
    from .source import UP_AXES

    started = time.process_time()
    source = parse_bvh(path.read_text(errors="replace"), name)
    plan = make_plan(source, spec, name)
    rotations, translations = retarget(plan, spec, source)
    poses, _ = encode(spec, rotations, translations)
    src_fk = euler_fk(source)
    angles, _ = limb_angles(source, plan, spec, rotations, translations, src_fk)
    contacts, drift = contacts_and_drift(plan, spec, source, rotations, translations)
    folder = name.split("/")[-2]
    row = {
        "clip": name,
        "family": folder,
        "frames": source.num_frames,
        "fps": round(1.0 / source.frame_time, 3),
        "joints": len(source.names),
        "mapped": len(plan.mapping),
        "up": plan.frame.up,
        "units": plan.frame.units,
        "handless": list(plan.handless),
        "finite": bool(np.isfinite(poses).all()),
        "limb_median_deg": _kept(np.median(angles)),
        "limb_p95_deg": _kept(np.percentile(angles, 95)),
        "bones": int(angles.shape[1]),
        "contacts": contacts,
        "drift_cm": _kept(drift),
        "cpu_seconds": round(time.process_time() - started, 2),
    }
    if folder == "cmu-on-cc-rig":
        row["first_frame_t_pose_deg"] = t_pose_degrees(
            src_fk[0][0], source.names, plan.mapping, np.array(UP_AXES[plan.frame.up], float)
        )
    return row


def row_problems(row: dict) -> list[str]:
    """What a row fails of the goals, in words (empty when it passes)."""
    problems = []
    if not row["finite"]:
        problems.append("non-finite pose vectors")
    if row["limb_median_deg"] > LIMB_MEDIAN_DEG or row["limb_p95_deg"] > LIMB_P95_DEG:
        problems.append(
            f"limb directions {row['limb_median_deg']:.2f}° median, {row['limb_p95_deg']:.2f}° p95 "
            f"(goals ≤ {LIMB_MEDIAN_DEG}°, ≤ {LIMB_P95_DEG}°)"
        )
    return problems


def check_corpus(
    archive: Path, spec: PoseSpec, count: int | None = None, log=lambda line: print(line, flush=True)
) -> dict:
    """Every clip of the archive (or a seeded sample of `count`), unpacked to a temporary folder
    for the run: the results document (rows, families, failures)."""
    started = time.time()
    with tarfile.open(archive) as tar, tempfile.TemporaryDirectory() as tmp:
        members = corpus_members(tar)
        chosen = members if count is None else sample(members, count)
        tar.extractall(tmp, members=[tar.getmember(m) for m in chosen], filter="data")
        rows, failures = [], []
        for n, name in enumerate(chosen, 1):
            try:
                row = check_clip(Path(tmp) / name, name, spec)
            except MotionLabError as error:  # refused with a named reason: a failure of this check all the same
                failures.append({"clip": name, "problems": [str(error)]})
                log(f"[{n}/{len(chosen)}] {name}: {error}")
                continue
            rows.append(row)
            problems = row_problems(row)
            if problems:
                failures.append({"clip": name, "problems": problems})
            log(
                f"[{n}/{len(chosen)}] {name}: {row['limb_median_deg']:.2f}° / {row['limb_p95_deg']:.2f}°, "
                f"{row['contacts']} contacts, drift {row['drift_cm']:.2f} cm"
                + (f"  FAILS: {'; '.join(problems)}" if problems else "")
            )
    return {
        "what": "other-performers clips retargeted onto the dataset skeleton (Python, training/retarget)",
        "command": "npm run check:rigs" if count is None else f"python -m training check-rigs --sample {count}",
        "archive": archive.name,
        "clips": len(chosen),
        "of": len(members),
        "goals": {"limb_median_deg": LIMB_MEDIAN_DEG, "limb_p95_deg": LIMB_P95_DEG, "t_pose_deg": T_POSE_DEG},
        "families": summarise(rows),
        "failures": failures,
        "seconds": round(time.time() - started, 1),
        "cpu": cpu_model(),
        "rows": rows,
    }


def summarise(rows: list[dict]) -> dict:
    """Per rig family: clips, the worst median and p95, contacts found and the largest drift."""
    out = {}
    for family, description in FAMILIES.items():
        mine = [r for r in rows if r["family"] == family]
        if not mine:
            continue
        out[family] = {
            "rig": description,
            "clips": len(mine),
            "worst_limb_median_deg": max(r["limb_median_deg"] for r in mine),
            "worst_limb_p95_deg": max(r["limb_p95_deg"] for r in mine),
            "contacts": sum(r["contacts"] for r in mine),
            "max_drift_cm": max(r["drift_cm"] for r in mine),
            "joints": sorted({r["joints"] for r in mine}),
            "fps": sorted({r["fps"] for r in mine}),
            "units": sorted({r["units"] for r in mine}),
            "handless": any(r["handless"] for r in mine),
        }
        if "first_frame_t_pose_deg" in mine[0]:
            out[family]["first_frame_t_poses"] = sum(r["first_frame_t_pose_deg"] <= T_POSE_DEG for r in mine)
    return out


def cpu_model() -> str:
    """The CPU a results file was measured on."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.machine()
