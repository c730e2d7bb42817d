"""Latent-space IK (issue 27): the code whose decoded motion meets positional constraints.

Chapter 5's IK moves one frame's joint angles θ by eq. 5.15 under a Gaussian pose prior. Here
the unknown is the decoder's code z (chapters 6-7) and every frame follows from it, so the
edited motion stays a decode of the model, coherent over time and in its style (Holden, Saito
& Komura 2016: constraints met by descent in a motion autoencoder's latent space). With pins
c = (frame t_c, effector e_c, target g_c in cm, weight w_c), the model's code prior N(μ, Σ)
(N(0, I) for the adversarially trained models, the Gaussian fitted to codes for SAE) and the
style input held, the objective is

    E(z) = Σ_c w_c ‖FK(D(z))[t_c, e_c] − g_c‖² + λ_p · ½ (z − μ)ᵀ Σ⁻¹ (z − μ) + λ_s ‖z − z₀‖²

and each Levenberg–Marquardt step is eq. 5.15's with z for θ and the stay term added:

    Δz = (2JᵀWJ + 2λ₁I + λ_p Σ⁻¹ + 2λ_s I)⁻¹ (−2JᵀWr − λ_p Σ⁻¹ (z − μ) − 2λ_s (z − z₀)),

r the pins' residuals [3C], J = ∂r/∂z [3C, Z], W their weights; λ₁ (eq. 5.13's damping)
follows Nielsen's rule from the gain ratio (next_damping), a step that does not lower E undone. Foot contacts of the starting motion are pins too (targets: where the foot was), weighted
by LatentIKParams.contact_weight.

The reference of the page's solver (web/src/ik/latent.ts): J here is autograd's in float64, or
differences as the page takes them (one batched decode of 2Z + 1 codes, or Z + 1). No I/O.
Shapes: Z code size, T frames, D pose dim, C pins, J joints.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from ..data.pose import ROOT_FEATURES, PoseSpec
from ..data.quat_torch import quat_exp, quat_from_yaw, quat_mul, quat_rotate
from ..data.skeleton import EFFECTOR_NAMES, ROOT_NAME
from ..models.model import Autoencoder, hold


@dataclass(frozen=True)
class LatentIKParams:
    """The objective's weights and the solver's settings (the page's LATENT_IK_DEFAULTS)."""

    # λ_p, λ_s and w_c chosen on validation drags (bench:latent-ik --split val --quick): against
    # 1.0 / 0.1, 0.3 / 0.03 met the 2 cm goal within 500 ms on 63-88 % of drags instead of
    # 13-63 %, at no worse jerk; a contact pin at 0.05 rather than 0.25 met more with the feet kept
    prior_weight: float = 0.3  # λ_p
    stay_weight: float = 0.03  # λ_s, per unit² of code moved
    contact_weight: float = 0.05  # w_c of a foot-contact pin (a dragged pin's is 1)
    damping: float = 10.0  # λ₁ at the first step
    min_damping: float = 1e-4
    max_damping: float = 1e6
    # The difference step h in code units (codes are ~N(0, 1)): float32 decodes are too noisy below.
    finite_step: float = 1e-2
    # "central": 2Z + 1 codes per linearisation, (r(z + h·eᵢ) − r(z − h·eᵢ)) / 2h; "forward": Z + 1, half the
    # decode, but its O(h) error moves the first step ~1-9 % from autograd's on the shipped
    # decoders (their Jacobian's weak directions amplify it), where central's moves it < 0.1 %
    differences: str = "central"
    # Those of the linearisations after the first, which follow a refused secant step: forward
    # differences there met as many validation drags in 500 ms as forward ones throughout and
    # more than central ones throughout, while the first step keeps central's accuracy
    refresh_differences: str = "forward"
    # After the first linearisation each try decodes its one code and updates J by Broyden's
    # rank-one secant, J += (r(z + Δz) − r(z) − JΔz) Δzᵀ / ΔzᵀΔz, and a refused try with a secant
    # J linearises afresh: a try then costs the page one decode instead of 2Z + 1.
    broyden: bool = True

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Pin:
    frame: int
    effector: int  # index into EFFECTOR_NAMES
    target: tuple[float, float, float]  # cm, world
    contact: bool = False  # a foot contact of the starting motion (weight params.contact_weight), not a drag


@dataclass
class LatentProblem:
    """What stays fixed while the code moves: the decoder and its style input, the pins, the
    prior and the start. `cond` [S or K] is the decoder's style input (one-hot or style code)
    or None; the decoded motion starts at the origin facing +Z (root0 = 0, the explorer's), or
    without its travel when `in_place`."""

    ae: Autoencoder
    cond: np.ndarray | None
    pins: list[Pin]
    z_start: np.ndarray  # [Z] z₀
    prior_mean: np.ndarray  # [Z] μ
    prior_precision: np.ndarray  # [Z, Z] Σ⁻¹
    spec: PoseSpec
    in_place: bool = False


@dataclass
class Step:
    objective: float
    max_residual_cm: float  # the largest pin distance after the step (dragged pins only)
    damping: float
    accepted: bool


@dataclass
class LatentSolve:
    z: np.ndarray  # [Z]
    objective: float
    first_step: np.ndarray  # [Z] the first Δz tried
    steps: list[Step] = field(default_factory=list)


class TorchSkeleton:
    """The pose layout's FK on tensors: the pose spec's parents, offsets and reference rotations."""

    def __init__(self, spec: PoseSpec, dtype: torch.dtype):
        skeleton = spec.skeleton
        self.parents = [int(p) for p in skeleton.parents]
        self.offsets = torch.tensor(skeleton.offsets, dtype=dtype)  # [J, 3]
        self.reference = torch.tensor(spec.reference, dtype=dtype)  # [J, 4]
        self.hips = spec.hips
        self.rotating = spec.rotating
        self.effectors = [skeleton.index(name) for name in EFFECTOR_NAMES]
        assert skeleton.names.index(ROOT_NAME) == 0 and self.hips == 1, "joint_Root, then Hips (the pose layout)"


def effector_positions(
    skel: TorchSkeleton, poses: torch.Tensor, frames: list[int], effectors: list[int], in_place: bool = False
) -> torch.Tensor:
    """World positions [B, C, 3] of effector e_c at frame t_c of pose sequences [B, T, D] starting at
    the origin facing +Z (data/pose.py integrate_root and decode, then forward_kinematics, on
    tensors so the positions can be differentiated). Only the frames pinned are posed."""
    if in_place:  # data/pose.py without_travel: no planar velocity, no heading rate
        poses = torch.cat([poses[..., :1], torch.zeros_like(poses[..., 1:4]), poses[..., 4:]], dim=-1)
    batch = poses.shape[0]
    zero = poses.new_zeros(batch, 1)
    heading = torch.cat([zero, poses[:, :-1, 3].cumsum(1)], dim=1)  # [B, T]
    step = torch.stack([poses[..., 1], torch.zeros_like(poses[..., 1]), poses[..., 2]], dim=-1)  # [B, T, 3]
    world_step = quat_rotate(quat_from_yaw(heading), step)
    travel = torch.cat([poses.new_zeros(batch, 1, 3), world_step[:, :-1].cumsum(1)], dim=1)  # [B, T, 3]
    needed = sorted(set(frames))
    at = torch.tensor(needed)
    pose = poses[:, at]  # [B, F', D]
    hips_position = torch.stack([travel[:, at, 0], pose[..., 0], travel[:, at, 2]], dim=-1)  # [B, F', 3]
    hips_tilt = quat_mul(skel.reference[skel.hips], quat_exp(pose[..., 4:7]))
    local = quat_exp(pose[..., ROOT_FEATURES:].reshape(*pose.shape[:2], -1, 3))  # [B, F', 60] -> [B, F', 20, 3]
    rotations: dict[int, torch.Tensor] = {skel.hips: quat_mul(quat_from_yaw(heading[:, at]), hips_tilt)}
    for k, j in enumerate(skel.rotating):
        rotations[j] = quat_mul(skel.reference[j], local[:, :, k])
    identity = torch.zeros_like(hips_tilt)
    identity[..., 0] = 1.0
    world_rot: list[torch.Tensor] = [identity]
    world_pos: list[torch.Tensor] = [torch.zeros_like(hips_position)]
    for j in range(1, len(skel.parents)):
        p = skel.parents[j]
        offset = hips_position if j == skel.hips else skel.offsets[j].expand_as(hips_position)
        world_pos.append(world_pos[p] + quat_rotate(world_rot[p], offset))
        world_rot.append(quat_mul(world_rot[p], rotations.get(j, identity)))
    positions = torch.stack(world_pos, dim=2)  # [B, F', J, 3]
    slot = torch.tensor([needed.index(t) for t in frames])
    joint = torch.tensor([skel.effectors[e] for e in effectors])
    return positions[:, slot, joint]  # [B, C, 3]


class LatentObjective:
    """E(z) and the pins' residuals of one LatentProblem, in float64."""

    def __init__(self, problem: LatentProblem, params: LatentIKParams):
        self.problem = problem
        self.params = params
        self.ae = copy.deepcopy(problem.ae).double().eval()
        self.skel = TorchSkeleton(problem.spec, torch.float64)
        self.frames = max(pin.frame for pin in problem.pins) + 1
        self.targets = torch.tensor([pin.target for pin in problem.pins], dtype=torch.float64)  # [C, 3]
        self.weights = np.repeat([params.contact_weight if pin.contact else 1.0 for pin in problem.pins], 3)  # [3C]
        self.dragged = np.array([not pin.contact for pin in problem.pins])
        self.cond = None if problem.cond is None else torch.tensor(problem.cond, dtype=torch.float64)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        """Pose sequences [B, T, D] of codes [B, Z], as far as the last pinned frame."""
        cond = None if self.cond is None else hold(self.cond.expand(z.shape[0], -1), self.frames)
        return self.ae.decode(hold(z, self.frames), cond)

    def residuals(self, z: torch.Tensor) -> torch.Tensor:
        """FK − target [B, 3C] of codes [B, Z]."""
        pins = self.problem.pins
        positions = effector_positions(
            self.skel, self.decode(z), [p.frame for p in pins], [p.effector for p in pins], self.problem.in_place
        )
        return (positions - self.targets).reshape(z.shape[0], -1)  # [B, C, 3] -> [B, 3C]

    def residuals_at(self, z: np.ndarray) -> np.ndarray:
        """The residuals [3C] of one code [Z]."""
        with torch.no_grad():
            return self.residuals(torch.tensor(z, dtype=torch.float64)[None])[0].numpy()

    def objective(self, z: np.ndarray, r: np.ndarray) -> float:
        p, params = self.problem, self.params
        d = z - p.prior_mean
        return float(
            (self.weights * r * r).sum()
            + params.prior_weight * 0.5 * d @ p.prior_precision @ d
            + params.stay_weight * ((z - p.z_start) ** 2).sum()
        )

    def max_residual_cm(self, r: np.ndarray) -> float:
        distances = np.linalg.norm(r.reshape(-1, 3), axis=1)
        return float(distances[self.dragged].max()) if self.dragged.any() else 0.0


Jacobian = Callable[..., tuple[np.ndarray, np.ndarray]]  # (objective, z, differences=None) → r, J


def autograd_jacobian(
    objective: LatentObjective, z: np.ndarray, differences: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The residuals [3C] at z and their Jacobian [3C, Z], by autograd (`differences` unused)."""
    zt = torch.tensor(z, dtype=torch.float64)[None]  # [1, Z]
    with torch.no_grad():
        r = objective.residuals(zt)[0].numpy()
    jac = torch.autograd.functional.jacobian(lambda x: objective.residuals(x[None])[0], zt[0])  # [3C, Z]
    return r, jac.numpy()


def finite_jacobian(
    objective: LatentObjective, z: np.ndarray, differences: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The residuals [3C] at z and differences [3C, Z] from one batch of codes, as the page takes
    them: z, then z + h·eᵢ for each i, then (central) z − h·eᵢ for each i; `differences`
    overrides params.differences."""
    h, n = objective.params.finite_step, len(z)
    central = (differences or objective.params.differences) == "central"
    steps = np.vstack([h * np.eye(n), -h * np.eye(n)]) if central else h * np.eye(n)
    codes = np.vstack([z, z + steps])  # [2Z + 1 or Z + 1, Z]
    with torch.no_grad():
        r = objective.residuals(torch.tensor(codes, dtype=torch.float64)).numpy()  # [rows, 3C]
    ahead = r[1 : n + 1]
    if central:
        return r[0], ((ahead - r[n + 1 :]) / (2.0 * h)).T
    return r[0], ((ahead - r[0]) / h).T


def normal_equations(
    objective: LatentObjective, z: np.ndarray, r: np.ndarray, jac: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """E's Gauss–Newton Hessian [Z, Z] (without the damping) and gradient [Z] at z."""
    p, params = objective.problem, objective.params
    w = objective.weights
    hessian = (
        2.0 * jac.T @ (w[:, None] * jac)
        + 2.0 * params.stay_weight * np.eye(len(z))
        + params.prior_weight * p.prior_precision
    )
    gradient = (
        2.0 * jac.T @ (w * r)
        + params.prior_weight * p.prior_precision @ (z - p.prior_mean)
        + 2.0 * params.stay_weight * (z - p.z_start)
    )
    return hessian, gradient


def lm_step(hessian: np.ndarray, gradient: np.ndarray, damping: float) -> tuple[np.ndarray, float]:
    """Δz of the module docstring's step (eq. 5.15 with z for θ) and the fall in E the quadratic
    model predicts for it."""
    dz = np.linalg.solve(hessian + 2.0 * damping * np.eye(len(gradient)), -gradient)
    return dz, float(-(gradient @ dz + 0.5 * dz @ hessian @ dz))


def next_damping(damping: float, growth: float, gain: float, params: LatentIKParams) -> tuple[float, float]:
    """Nielsen's update of λ₁ and of its growth factor from the gain ratio ρ (the fall in E over
    the predicted fall): after a kept step λ₁ · max(1/3, 1 − (2ρ − 1)³), growth back to 2;
    after a refused one λ₁ · growth, the growth doubled. Smoother than ×10 / ×0.1, which
    refuses every other step on a decoder this curved."""
    if gain > 0.0:
        return max(damping * max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3), params.min_damping), 2.0
    return min(damping * growth, params.max_damping), growth * 2.0


def solve(
    problem: LatentProblem,
    iterations: int,
    params: LatentIKParams = LatentIKParams(),
    jacobian: Jacobian = autograd_jacobian,
) -> LatentSolve:
    """`iterations` LM steps from z₀, each tried and kept when it lowers E."""
    objective = LatentObjective(problem, params)
    z = np.asarray(problem.z_start, dtype=np.float64)
    r, jac = jacobian(objective, z)
    fresh = True  # jac is a linearisation at z, not a secant update of one
    energy = objective.objective(z, r)
    damping, growth = params.damping, 2.0
    result = LatentSolve(z, energy, np.zeros_like(z))
    for i in range(iterations):
        hessian, gradient = normal_equations(objective, z, r, jac)
        dz, predicted = lm_step(hessian, gradient, damping)
        if i == 0:
            result.first_step = dz
        if params.broyden:
            trial_r = objective.residuals_at(z + dz)
            trial_jac = jac + np.outer(trial_r - r - jac @ dz, dz) / (dz @ dz)  # the secant through the try
        else:
            trial_r, trial_jac = jacobian(objective, z + dz)
        trial = objective.objective(z + dz, trial_r)
        gain = (energy - trial) / predicted if predicted > 0.0 else -1.0
        damping, growth = next_damping(damping, growth, gain, params)
        if gain > 0.0:
            z, r, jac, energy, fresh = z + dz, trial_r, trial_jac, trial, not params.broyden
        elif params.broyden and fresh:
            jac, fresh = trial_jac, False
        elif params.broyden:  # a secant Jacobian that led astray: linearise afresh at the kept code
            r, jac = jacobian(objective, z, params.refresh_differences)
            energy, fresh = objective.objective(z, r), True
        result.steps.append(Step(energy, objective.max_residual_cm(r), damping, gain > 0.0))
    result.z, result.objective = z, energy
    return result


def decoded_effectors(problem: LatentProblem, z: np.ndarray, frames: int) -> np.ndarray:
    """Every effector's world positions [T, 5, 3] over `frames` frames of z's decode."""
    objective = LatentObjective(problem, LatentIKParams())
    objective.frames = frames
    count = len(EFFECTOR_NAMES)
    with torch.no_grad():
        poses = objective.decode(torch.tensor(z, dtype=torch.float64)[None])
        # one FK pass: every (frame, effector) pair, frame-major
        pairs = [(t, e) for t in range(frames) for e in range(count)]
        positions = effector_positions(
            objective.skel, poses, [t for t, _ in pairs], [e for _, e in pairs], problem.in_place
        )[0]  # [T·5, 3]
    return positions.reshape(frames, count, 3).numpy()  # [T·5, 3] -> [T, 5, 3]
