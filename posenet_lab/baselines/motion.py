"""The paper's motion model for feature-based baselines: rotation and tilt known from the IMU, the
distance-scaled translation (3 DoF) from a minimal 2-point RANSAC and least squares on its inliers.

With ``y = cam2_R_cam1ᵀ K⁻¹ p2`` (image 2's point derotated) and ``x = K⁻¹ p1``, the plane induces
``y ~ x + (nᵀx) t'`` with ``t' = cam2_R_cam1ᵀ t_cam2``; the cross product with ``y`` makes it linear in ``t'``:
``(nᵀx) [y]× t' = x × y`` (two independent rows per match, so two matches fix ``t'``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """``(N, 3)`` -> ``(N, 3, 3)`` cross-product matrices."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def linear_system(x1: np.ndarray, y2: np.ndarray, n_cam1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``A t' = b`` for ``(N, 3)`` homogeneous ``x1`` and derotated ``y2``: ``A (3N, 3)``, ``b (3N,)``."""
    s = x1 @ n_cam1
    a = s[:, None, None] * skew(y2)
    b = np.cross(x1, y2)
    return a.reshape(-1, 3), b.reshape(-1)


def solve(x1: np.ndarray, y2: np.ndarray, n_cam1: np.ndarray) -> np.ndarray:
    a, b = linear_system(x1, y2, n_cam1)
    return np.linalg.lstsq(a, b, rcond=None)[0]


@dataclass
class RansacResult:
    t_cam2: np.ndarray | None  # (3,) or None when it failed
    inliers: int
    matches: int


def estimate_translation(
    p1: np.ndarray,
    p2: np.ndarray,
    K: np.ndarray,
    cam2_R_cam1: np.ndarray,
    n_cam1: np.ndarray,
    threshold_px: float = 2.0,
    iterations: int = 200,
    rng: np.random.Generator | None = None,
) -> RansacResult:
    """Distance-scaled ``t_cam2`` from matched pixels ``p1, p2 (N, 2)``; fewer than 2 inliers is a failure."""
    n = len(p1)
    if n < 2:
        return RansacResult(None, 0, n)
    rng = rng or np.random.default_rng(0)
    K_inv = np.linalg.inv(K)
    x1 = np.c_[p1, np.ones(n)] @ K_inv.T
    y2 = (np.c_[p2, np.ones(n)] @ K_inv.T) @ cam2_R_cam1  # rows: (R^T K^-1 p2)^T
    P = K @ cam2_R_cam1

    def residuals(t_prime: np.ndarray) -> np.ndarray:
        predicted = (x1 + (x1 @ n_cam1)[:, None] * t_prime[None, :]) @ P.T
        w = predicted[:, 2:]
        with np.errstate(divide="ignore", invalid="ignore"):
            pixels = predicted[:, :2] / w
        error = np.linalg.norm(pixels - p2, axis=1)
        return np.where(w[:, 0] > 1e-9, error, np.inf)

    best = np.zeros(n, dtype=bool)
    for _ in range(iterations if n > 2 else 1):
        pick = rng.choice(n, 2, replace=False)
        t_prime = solve(x1[pick], y2[pick], n_cam1)
        inliers = residuals(t_prime) < threshold_px
        if inliers.sum() > best.sum():
            best = inliers
    if best.sum() < 2:
        return RansacResult(None, int(best.sum()), n)
    t_prime = solve(x1[best], y2[best], n_cam1)
    inliers = residuals(t_prime) < threshold_px
    if inliers.sum() >= 2:
        t_prime, best = solve(x1[inliers], y2[inliers], n_cam1), inliers
    return RansacResult(cam2_R_cam1 @ t_prime, int(best.sum()), n)
