"""Latent-space IK's reference (training/ik/latent.py): its tensor FK against the numpy pose
decode, its Jacobians against each other, its solver on a target a code is known to reach, and
the golden fixture the page is tested against (tests/web/latent_ik.test.ts) kept in step with
the solver's defaults."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from training.data import quat, quat_torch
from training.data.pose import decode, forward_kinematics, read_pose_spec
from training.data.skeleton import EFFECTOR_NAMES
from training.ik.latent import (
    LatentIKParams,
    LatentObjective,
    LatentProblem,
    Pin,
    TorchSkeleton,
    autograd_jacobian,
    decoded_effectors,
    effector_positions,
    finite_jacobian,
    solve,
)
from training.models.config import TrainConfig
from training.models.model import Autoencoder

REPO = Path(__file__).resolve().parents[2]
SPEC = read_pose_spec(REPO / "public/skeleton.json")
MEAN_POSE = torch.tensor(json.loads((REPO / "public/skeleton.json").read_text())["mean_pose"])


def tiny_decoder(kind: str = "dasae") -> Autoencoder:
    torch.manual_seed(3)
    config = TrainConfig(kind=kind, latent_dim=6, style_code_dim=2, encoder_sizes=(16, 16, 8), decoder_sizes=(16,))
    return Autoencoder(config, SPEC.dim, 3, MEAN_POSE, torch.full_like(MEAN_POSE, 0.3)).eval()


def problem_for(ae: Autoencoder, pins: list[Pin], in_place: bool = False) -> LatentProblem:
    z = 6
    return LatentProblem(ae, np.array([0.4, -0.2]), pins, np.full(z, 0.1), np.zeros(z), np.eye(z), SPEC, in_place)


def test_the_tensor_quaternions_are_the_numpy_ones():
    rng = np.random.default_rng(0)
    a, b = quat.quat_exp(rng.normal(size=(5, 3))), quat.quat_exp(rng.normal(size=(5, 3)))
    v, yaw = rng.normal(size=(5, 3)), rng.normal(size=5)
    t = torch.tensor
    np.testing.assert_allclose(quat_torch.quat_mul(t(a), t(b)).numpy(), quat.quat_mul(a, b), atol=1e-12)
    np.testing.assert_allclose(quat_torch.quat_rotate(t(a), t(v)).numpy(), quat.quat_rotate(a, v), atol=1e-12)
    np.testing.assert_allclose(quat_torch.quat_from_yaw(t(yaw)).numpy(), quat.quat_from_yaw(yaw), atol=1e-12)
    r = np.vstack([rng.normal(size=(4, 3)), np.zeros((1, 3)), [[1e-9, 0.0, 0.0]]])
    np.testing.assert_allclose(quat_torch.quat_exp(t(r)).numpy(), quat.quat_exp(r), atol=1e-12)
    zero = torch.zeros(1, 3, dtype=torch.float64, requires_grad=True)
    quat_torch.quat_exp(zero).sum().backward()
    assert torch.isfinite(zero.grad).all()  # no √0 in the graph


@pytest.mark.parametrize("in_place", [False, True])
def test_tensor_fk_of_pinned_frames_is_the_pose_decode_s(in_place):
    rng = np.random.default_rng(1)
    poses = MEAN_POSE.double().numpy() + rng.normal(scale=0.2, size=(2, 12, SPEC.dim))  # [B, T, D]
    poses[..., 1:3] += 3.0  # travelling
    frames, effectors = [11, 0, 5, 11], [0, 2, 3, 4]
    got = effector_positions(TorchSkeleton(SPEC, torch.float64), torch.tensor(poses), frames, effectors, in_place)
    joints = [SPEC.skeleton.index(EFFECTOR_NAMES[e]) for e in effectors]
    for b in range(2):
        shown = poses[b].copy()
        if in_place:
            shown[:, 1:4] = 0.0
        _, positions = forward_kinematics(SPEC.skeleton.parents, *decode(SPEC, shown, np.zeros(3)))
        np.testing.assert_allclose(got[b].numpy(), positions[frames, joints], atol=1e-9)


def test_central_differences_agree_with_autograd_and_forward_ones_less():
    ae = tiny_decoder()
    problem = problem_for(ae, [Pin(7, 2, (10.0, 100.0, 5.0)), Pin(3, 3, (0.0, 5.0, 0.0), contact=True)])
    z = problem.z_start
    r, exact = autograd_jacobian(LatentObjective(problem, LatentIKParams()), z)
    r2, central = finite_jacobian(LatentObjective(problem, LatentIKParams(finite_step=1e-4)), z)
    _, forward = finite_jacobian(LatentObjective(problem, LatentIKParams(differences="forward")), z)
    np.testing.assert_allclose(r2, r)
    scale = np.abs(exact).max()
    assert np.abs(central - exact).max() < 1e-6 * scale
    assert np.abs(forward - exact).max() < 0.05 * scale


def test_the_solver_reaches_a_target_another_code_reaches_and_never_raises_the_objective():
    ae = tiny_decoder("casae")
    problem = problem_for(ae, [Pin(9, 1, (0.0, 0.0, 0.0))])
    problem.cond = np.eye(3)[1]
    reached = decoded_effectors(problem, problem.z_start + 0.4, 10)[9, 1]  # [3]
    start = decoded_effectors(problem, problem.z_start, 10)[9, 1]
    problem.pins = [Pin(9, 1, tuple(reached))]
    result = solve(problem, 25, LatentIKParams(prior_weight=1e-6, stay_weight=0.0))
    objectives = [step.objective for step in result.steps]
    assert all(b <= a for a, b in itertools.pairwise(objectives))
    assert np.linalg.norm(reached - start) > 1.0  # the target was away from the start
    assert result.steps[-1].max_residual_cm < 0.05, [s.max_residual_cm for s in result.steps]
    np.testing.assert_allclose(decoded_effectors(problem, result.z, 10)[9, 1], reached, atol=0.05)


def test_a_contact_pin_weighs_less_and_is_not_counted_as_a_drag():
    problem = problem_for(tiny_decoder(), [Pin(2, 0, (0.0, 0.0, 0.0)), Pin(2, 3, (0.0, 0.0, 0.0), contact=True)])
    objective = LatentObjective(problem, LatentIKParams(contact_weight=0.25))
    assert objective.weights.tolist() == [1.0] * 3 + [0.25] * 3
    residual = np.array([3.0, 4.0, 0.0, 30.0, 40.0, 0.0])
    assert objective.max_residual_cm(residual) == 5.0


def test_the_golden_fixture_is_of_the_solver_s_defaults():
    golden = json.loads((REPO / "tests/fixtures/latent_ik_golden.json").read_text())
    assert golden["params"] == LatentIKParams().to_dict(), "python -m training latent-ik-fixture"
    for case in golden["cases"]:
        assert len(case["first_step"]) == len(case["code"]) and len(case["objective"]) == golden["steps"]
        assert case["objective"][-1] < case["objective"][0]
