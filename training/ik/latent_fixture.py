"""The latent-space IK golden fixture (tests/fixtures/latent_ik_golden.json): for a shipped model
of each prior and style input (SAE: the fitted Gaussian, no style input; CASAE-Δ: a one-hot;
DASAE+: a style code), a start code from its atlas, a hand dragged ~27 cm and a foot kept where
it was, solved by training/ik/latent.py in float64. The page's solver (web/src/ik/latent.ts,
differences of its float32 ONNX decoder) is held against the first step of autograd's Jacobian
and against the objective after FIXTURE_STEPS steps of the page's own Jacobians taken in
float64 (tests/web/latent_ik.test.ts).

Reads only what the app ships (public/) and the models' weights-only checkpoints, so it runs
where the dataset is not prepared."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..data.pose import read_pose_spec
from ..data.skeleton import EFFECTOR_NAMES
from ..export.promote import WEIGHTS_FILE
from ..models.checkpoint import load_checkpoint, model_from_checkpoint
from ..models.config import style_input
from .latent import LatentIKParams, LatentProblem, Pin, decoded_effectors, finite_jacobian, solve

FIXTURE_MODELS = ("sae", "casae-delta", "dasae-plus-d8-delta")
FIXTURE_STEPS = 10
FIXTURE_FRAME = 30
HAND_DRAG_CM = (15.0, 10.0, -20.0)  # 26.9 cm
DRAGGED, KEPT = EFFECTOR_NAMES.index("Hand_R"), EFFECTOR_NAMES.index("Foot_L")


def atlas_start(public: Path, model_id: str) -> tuple[np.ndarray, dict]:
    """The atlas's first central code [code_dim] (float16 → float64) and the atlas header."""
    header = json.loads((public / "models" / f"{model_id}.atlas.json").read_text())
    codes = np.frombuffer((public / "models" / header["binary"]["file"]).read_bytes(), dtype="<f2")
    return codes[: header["code_dim"]].astype(np.float64), header


def code_prior(model: dict, header: dict) -> tuple[np.ndarray, np.ndarray]:
    """The prior's mean [Z] and precision [Z, Z] as the page forms them (web/src/ik/latent.ts code_prior)."""
    z = header["code_layout"]["content"][1]
    if model["prior"] == "standard_normal":
        return np.zeros(z), np.eye(z)
    cholesky = np.asarray(header["code_gaussian"]["cholesky"], dtype=np.float64)
    inverse = np.linalg.inv(cholesky)
    return np.asarray(header["code_gaussian"]["mean"], dtype=np.float64), inverse.T @ inverse


def golden_case(public: Path, checkpoints: Path, model: dict, params: LatentIKParams) -> dict:
    spec = read_pose_spec(public / "skeleton.json")
    saved = load_checkpoint(checkpoints / model["id"] / WEIGHTS_FILE)
    ae = model_from_checkpoint(saved).ae
    start, header = atlas_start(public, model["id"])
    z = header["code_layout"]["content"][1]
    kind = style_input(saved["config"].kind)
    cond = start[z:] if kind == "code" else np.eye(len(model["styles"]))[0] if kind == "one-hot" else None
    mean, precision = code_prior(model, header)
    problem = LatentProblem(ae, cond, [Pin(FIXTURE_FRAME, DRAGGED, (0.0, 0.0, 0.0))], start[:z], mean, precision, spec)
    effectors = decoded_effectors(problem, start[:z], FIXTURE_FRAME + 1)[FIXTURE_FRAME]  # [5, 3]
    problem.pins = [
        Pin(FIXTURE_FRAME, DRAGGED, tuple(effectors[DRAGGED] + np.array(HAND_DRAG_CM))),
        Pin(FIXTURE_FRAME, KEPT, tuple(effectors[KEPT]), contact=True),
    ]
    exact = solve(problem, 1, params)  # the first step with autograd's Jacobian
    # the path with the page's Jacobians (central differences, then Broyden and forward
    # differences) in float64: a path of secant steps parts from autograd's within a few steps,
    # and the page's is held against this one, whose steps differ from it by float32 alone
    result = solve(problem, FIXTURE_STEPS, params, finite_jacobian)
    return {
        "model": model["id"],
        "code": start[:z].tolist(),
        "cond": None if cond is None else cond.tolist(),
        "pins": [
            {"frame": p.frame, "effector": p.effector, "target": list(p.target), "contact": p.contact}
            for p in problem.pins
        ],
        "start_effectors": effectors.tolist(),
        "first_step": exact.first_step.tolist(),
        "objective": [s.objective for s in result.steps],
        "max_residual_cm": [s.max_residual_cm for s in result.steps],
    }


def write_golden(public: Path, checkpoints: Path, out: Path) -> Path:
    manifest = json.loads((public / "models" / "manifest.json").read_text())
    models = {m["id"]: m for m in manifest["models"]}
    params = LatentIKParams()
    document = {
        "format": "motion-lab-latent-ik-golden",
        "version": 1,
        "params": params.to_dict(),
        "steps": FIXTURE_STEPS,
        "cases": [golden_case(public, checkpoints, models[i], params) for i in FIXTURE_MODELS],
    }
    out.write_text(json.dumps(document, indent=1) + "\n")
    return out
