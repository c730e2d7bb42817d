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
# The sources of the other-performers archive's train-allowed part (eval/performers.py
# write_train_allowed), whose clips models with config.unlabelled_fraction > 0 trained on as
# unlabelled motion: each source's licence as the archive's README states it.
OTHER_PEOPLE_ATTRIBUTION = [
    {
        "dataset": "ReActIdle (Atxa Landa et al. 2025, arXiv:2509.05023): idle standing of 16 people",
        "license": "MIT",
        "url": "https://github.com/Enekoassets/ReActIdle",
        "short": "ReActIdle (MIT)",
    },
    {
        "dataset": "CMU Graphics Lab Motion Capture Database, subjects 1-7, as converted by IClone-CMU-Mocap",
        "license": "CMU's terms: free for research and commercial use, not to be resold as data",
        "url": "https://github.com/DragonForgedTheArtist/IClone-CMU-Mocap",
        "short": "CMU mocap (CMU's terms)",
    },
    {
        "dataset": "CMU salsa, martial arts and Indian dance, from Auto_Conditioned_RNN_motion's data",
        "license": "MIT (the repository); the motion is CMU's, under CMU's terms",
        "url": "https://github.com/papagina/Auto_Conditioned_RNN_motion",
        "short": "CMU dance via Auto_Conditioned_RNN_motion (MIT, CMU's terms)",
    },
]


def manifest_attribution(models: list[dict]) -> dict:
    """The manifest's `attribution`: the training data's, and the other people's sources once a
    model entry's recipe trained on them (publish_skeleton and export both write it, so neither
    drops what the other added)."""
    if any(m.get("recipe", {}).get("unlabelled_fraction", 0) > 0 for m in models):
        return {**ATTRIBUTION, "also_trained_on": OTHER_PEOPLE_ATTRIBUTION}
    return dict(ATTRIBUTION)


def model_attribution(unlabelled_fraction: float) -> str:
    """A model entry's one-line attribution: the training data's, and the other people's
    sources when the model trained on them."""
    line = ATTRIBUTION["dataset"] + ", " + ATTRIBUTION["license"]
    if unlabelled_fraction > 0:
        line += "; other people's motion: " + ", ".join(source["short"] for source in OTHER_PEOPLE_ATTRIBUTION)
    return line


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
            "attribution": manifest_attribution(manifest.get("models", [])),
        }
    )
    manifest.setdefault("models", [])
    manifest.setdefault("ik_priors", [])
    return [skeleton_path, write_manifest(public, manifest)]
