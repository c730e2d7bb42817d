"""The quaternion helpers of data/quat.py that differentiable code needs, on torch tensors:
the same names, the same w, x, y, z layout and Hamilton product, so a reader can hold both side
by side (tests/python/test_latent_ik.py checks them against the numpy ones)."""

from __future__ import annotations

import torch


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        dim=-1,
    )


def quat_rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotates vectors v [..., 3] by unit quaternions q [..., 4]."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v, dim=-1)
    return v + w * t + torch.linalg.cross(u, t, dim=-1)


def quat_from_yaw(yaw: torch.Tensor) -> torch.Tensor:
    """Rotation about +Y (up) by `yaw` [...] → [..., 4]; yaw 0 faces +Z, yaw π/2 faces +X."""
    half = 0.5 * yaw
    zero = torch.zeros_like(half)
    return torch.stack([half.cos(), zero, half.sin(), zero], dim=-1)


def quat_exp(r: torch.Tensor) -> torch.Tensor:
    """Unit quaternion of rotation vectors r [..., 3]; smooth through r = 0 (its gradient too)."""
    angle2 = (r * r).sum(-1, keepdim=True)
    small = angle2 < 1e-12
    angle = torch.where(small, torch.ones_like(angle2), angle2).sqrt()  # no √0 in the graph: its gradient is inf
    # sin(θ/2)/θ → 1/2 − θ²/48 and cos(θ/2) → 1 − θ²/8 as θ → 0
    scale = torch.where(small, 0.5 - angle2 / 48.0, (0.5 * angle).sin() / angle)
    w = torch.where(small, 1.0 - angle2 / 8.0, (0.5 * angle).cos())
    return torch.cat([w, r * scale], dim=-1)
