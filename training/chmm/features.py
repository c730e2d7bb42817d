"""Per-frame features of thesis §4.4.1: joint angles only (translation dropped), reduced by PCA.
Here: the Hips tilt and the 20 other joints' exp-maps of the pose vector (pose[4:67], no root
height or travel), projected on the principal axes fitted on training clips and whitened so
that every feature has unit variance on the training frames (the covariance floor is then in
those units)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.pose import ROOT_FEATURES

ANGLE_COLUMNS = slice(ROOT_FEATURES - 3, None)  # Hips tilt [4:7] + joints [7:67]


@dataclass(frozen=True)
class Pca:
    mean: np.ndarray  # [D_angles]
    components: np.ndarray  # [d, D_angles] principal axes, rows
    scale: np.ndarray  # [d] standard deviation along each axis

    def transform(self, poses: np.ndarray) -> np.ndarray:
        """Pose vectors [F, 67] → whitened PCA features [F, d]."""
        return ((poses[:, ANGLE_COLUMNS] - self.mean) @ self.components.T) / self.scale

    def explained(self, total_variance: float) -> float:
        return float((self.scale**2).sum() / total_variance)

    def to_json(self) -> dict:
        return {"mean": self.mean.tolist(), "components": self.components.tolist(), "scale": self.scale.tolist()}


def fit_pca(poses: np.ndarray, dim: int) -> tuple[Pca, float]:
    """PCA of the angle columns of training frames [N, 67]: the fitted map and the fraction of
    variance it keeps."""
    angles = np.asarray(poses[:, ANGLE_COLUMNS], dtype=np.float64)
    mean = angles.mean(0)
    cov = np.cov(angles - mean, rowvar=False)
    values, vectors = np.linalg.eigh(cov)
    top = np.argsort(values)[::-1][:dim]
    pca = Pca(mean, vectors[:, top].T, np.sqrt(values[top]))
    return pca, pca.explained(float(values.sum()))
