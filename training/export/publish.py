"""Writes what the web app reads from public/: skeleton.json and the manifest.

The manifest (public/models/manifest.json) is the one contract between training and
the web app. File paths in it are relative to the manifest's own URL; every file
carries its sha256 so the app can tell a corrupt or stale download from a good one.
Later steps (model export, IK priors) add entries through `update_manifest`.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

import numpy as np

from ..data.dataset import Cache
from ..data.pose import POSE_REPRESENTATION, QUATERNION_ORDER, ROOT_FEATURES
from ..data.skeleton import ACROSS_JOINTS, EFFECTOR_NAMES, HIPS_NAME, ROOT_NAME
from ..jsonio import json_text, write_json

MANIFEST_FORMAT = "motion-lab-manifest"
MANIFEST_VERSION = 1
SKELETON_FORMAT = "motion-lab-skeleton"
SKELETON_VERSION = 1

ATTRIBUTION = {
    "dataset": "Bandai-Namco-Research-Motiondataset-2",
    "license": "CC BY-NC 4.0",
    "terms": "Attribution, non-commercial use only. Trained models and priors derived from it carry the same terms.",
    "citation": 'Kobayashi et al., "Motion Capture Dataset for Practical Use of AI-based Motion Editing and '
    'Stylization", 2023, arXiv:2306.08861',
    "url": "https://github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset",
}


def sha256_of(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def current_commit() -> str:
    """The checkout's commit, recorded with what is published from it."""
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def skeleton_document(cache: Cache) -> dict:
    spec = cache.spec
    meta = cache.meta
    skeleton = spec.skeleton
    return {
        "format": SKELETON_FORMAT,
        "version": SKELETON_VERSION,
        "representation": POSE_REPRESENTATION,
        "quaternion_order": QUATERNION_ORDER,
        "units": {"length": "cm", "angle": "rad"},
        "fps": meta["fps"],
        **skeleton.to_json(),
        "root": ROOT_NAME,
        "hips": HIPS_NAME,
        "rotating_joints": [skeleton.names[j] for j in spec.rotating],
        "across_joints": list(ACROSS_JOINTS),
        "effectors": list(EFFECTOR_NAMES),
        "reference_rotations": np.asarray(spec.reference).tolist(),
        "pose_layout": {
            "dim": spec.dim,
            "root_height": 0,
            "root_velocity_xz": [1, 2],
            "heading_rate": 3,
            "hips_rotation": [4, ROOT_FEATURES],
            "joint_rotations": [ROOT_FEATURES, spec.dim],
        },
        "mean_pose": meta["mean_pose"],
        "std_pose": meta["std_pose"],
    }


def read_manifest(public: Path) -> dict:
    path = public / "models" / "manifest.json"
    if path.exists():
        manifest = json.loads(path.read_text())
        if manifest.get("format") == MANIFEST_FORMAT and manifest.get("version") == MANIFEST_VERSION:
            return manifest
    return {"format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "models": [], "ik_priors": []}


def write_manifest(public: Path, manifest: dict) -> Path:
    path = public / "models" / "manifest.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json_text(manifest, str(path), indent=1) + "\n")
    tmp.replace(path)
    return path


def publish_skeleton(cache: Cache, public: Path) -> list[Path]:
    skeleton_path = public / "skeleton.json"
    skeleton_path.parent.mkdir(parents=True, exist_ok=True)
    write_json(skeleton_path, skeleton_document(cache), indent=1)
    manifest = read_manifest(public)
    manifest.update(
        {
            "pose_representation": POSE_REPRESENTATION,
            "quaternion_order": QUATERNION_ORDER,
            "fps": cache.meta["fps"],
            "pose_dim": cache.spec.dim,
            "skeleton": {"file": "../skeleton.json", "sha256": sha256_of(skeleton_path)},
            "attribution": ATTRIBUTION,
        }
    )
    manifest.setdefault("models", [])
    manifest.setdefault("ik_priors", [])
    return [skeleton_path, write_manifest(public, manifest)]
