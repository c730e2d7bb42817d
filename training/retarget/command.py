"""`python -m training retarget`: a user's BVH onto the dataset skeleton (to train on it, or
to check what the app will do with it), or a dataset-skeleton BVH back onto the user's."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..data.bvh import Bvh, parse_bvh, write_bvh
from ..data.pose import PoseSpec, bvh_to_local, fold_root, local_to_bvh, resample_local
from ..jsonio import write_json
from .measure import foot_drift, limb_angles
from .names import MappingError, skeleton_signature
from .transfer import Plan, make_plan, plan_notes, retarget, unretarget


def read_mapping(path: Path) -> dict[str, str]:
    """A mapping file as the app downloads it: {"signature": …, "mapping": {dataset joint: source joint}}."""
    data = json.loads(path.read_text())
    mapping = data.get("mapping") if isinstance(data, dict) else None
    if not isinstance(mapping, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in mapping.items()):
        raise MappingError(f'{path}: expected {{"mapping": {{dataset joint: source joint, …}}}}')
    return mapping


def mapping_document(bvh: Bvh, mapping: dict[str, str]) -> dict:
    return {
        "format": "motion-lab-mapping",
        "version": 1,
        "signature": skeleton_signature(list(bvh.names), bvh.parents.tolist()),
        "mapping": mapping,
    }


def contacts_and_drift(
    plan: Plan, target: PoseSpec, source: Bvh, rotations: np.ndarray, translations: np.ndarray
) -> tuple[int, float]:
    """The ground contacts found in the source and the retargeted clip's largest horizontal
    ankle drift during them (cm; 0 without contacts): the report's numbers, and a corpus
    check's per clip."""
    drift, contacts = foot_drift(plan, target, source, rotations, translations)
    return contacts, float(drift.max()) if contacts else 0.0


def run_retarget(
    source: Path,
    out: Path,
    target: PoseSpec,
    mapping_path: Path | None,
    up: str | None,
    units: str | None,
    fps: float | None,
    back: Path | None,
    mapping_out: Path | None,
) -> list[str]:
    """Writes `out` and returns the report's lines. With `back`, `out` is `back`'s motion (a
    dataset-skeleton BVH) on `source`'s skeleton, in its units, up axis and frame rate."""
    bvh = parse_bvh(source.read_text(errors="replace"), source.name)
    mapping = read_mapping(mapping_path) if mapping_path else None
    plan = make_plan(bvh, target, source.name, mapping, up, units)
    unmapped = [n for n in bvh.names if n not in plan.mapping.values()]
    held = [n for n in target.skeleton.names[target.hips + 1 :] if n not in plan.mapping]
    lines = [
        f"{source}: {len(plan.mapping)} joints mapped"
        + (" (the dataset skeleton: rotations copied)" if plan.same_skeleton else ""),
        f"  up {plan.frame.up}, units {plan.frame.units}, legs ×{plan.scale:.3f} to the dataset's",
        f"  folded into mapped ancestors: {', '.join(unmapped) or 'none'}",
        f"  held at the training mean: {', '.join(held) or 'none'}",
        *(f"  {note}" for note in plan_notes(plan, target.skeleton)),
    ]
    if mapping_out:
        write_json(mapping_out, mapping_document(bvh, plan.mapping), indent=1)
        lines.append(f"wrote {mapping_out}")
    if back is not None:
        motion = parse_bvh(back.read_text(errors="replace"), back.name)
        rotations, translations = fold_root(target.skeleton.parents, *bvh_to_local(motion))
        out.write_text(write_bvh(unretarget(plan, target, rotations, translations, motion.frame_time), source=str(out)))
        return lines + [f"wrote {out} ({back.name} on {source.name}'s skeleton)"]
    rotations, translations = retarget(plan, target, bvh)
    angles = limb_angles(plan, target, bvh, rotations, translations)
    contacts, drift = contacts_and_drift(plan, target, bvh, rotations, translations)
    lines.append(
        f"  limb directions off the source's by {np.median(angles):.2f}° median, "
        f"{np.percentile(angles, 95):.2f}° p95{' (no hand joints: the hands not measured)' if plan.handless else ''}; "
        f"{contacts} foot contacts found, drift ≤ {drift:.2f} cm"
    )
    frame_time = bvh.frame_time
    if fps is not None:
        rotations, translations = resample_local(rotations, translations, frame_time, fps)
        frame_time = 1.0 / fps
    out.write_text(write_bvh(local_to_bvh(target.skeleton, rotations, translations, frame_time), source=str(out)))
    return lines + [f"wrote {out}"]
