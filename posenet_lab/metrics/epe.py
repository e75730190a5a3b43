"""End-point errors of distance-scaled translations, in the heading-free world frame (as the paper reports them)."""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from posenet_lab.geometry import euler_to_rotation, homo8_rotation, homo8_tilt, homo8_translation

AXES = ("x", "y", "z")


def heading_free_world_R_cam2(homo8: Tensor) -> Tensor:
    """``(B, 8)`` homo8 -> ``(B, 3, 3)`` rotation from camera 2 to the world frame turned to camera 1's heading.

    The homo8 holds camera 1's tilt and the relative rotation but no absolute yaw, so errors are reported in the
    world frame rotated about gravity by camera 1's yaw: x, y horizontal, z along gravity.
    """
    tilt = homo8_tilt(homo8)
    cam1_R_world = euler_to_rotation(torch.cat([tilt, torch.zeros_like(tilt[:, :1])], dim=-1))
    cam2_R_world = euler_to_rotation(homo8_rotation(homo8)) @ cam1_R_world
    return cam2_R_world.transpose(-1, -2)


def epe_world(t_pred_cam2: Tensor, homo8_true: Tensor) -> Tensor:
    """``(B, 3)`` predicted minus true ``t_cam2``, rotated into the heading-free world frame."""
    error_cam2 = t_pred_cam2 - homo8_translation(homo8_true)
    return (heading_free_world_R_cam2(homo8_true) @ error_cam2.unsqueeze(-1)).squeeze(-1)


def mean_axis_rmse(epe: Tensor | np.ndarray) -> float:
    """``val/epe``'s number: the mean over x, y, z of the per-axis RMSE of ``(N, 3)`` EPE vectors (0 for none)."""
    epe = torch.as_tensor(epe).double()
    return float(epe.square().mean(dim=0).sqrt().mean()) if len(epe) else 0.0


def epe_summary(epe: Tensor, prefix: str = "") -> dict[str, float]:
    """Per-axis standard deviation, median of absolute values and RMSE of ``(N, 3)`` EPE vectors, the mean norm,
    and ``epe``: the mean of the per-axis RMSEs (the number the best checkpoint is chosen by)."""
    epe = epe.double()
    out = {}
    for k, axis in enumerate(AXES):
        column = epe[:, k]
        out[f"{prefix}epe_std_{axis}"] = float(column.std(unbiased=True)) if len(column) > 1 else 0.0
        out[f"{prefix}epe_median_abs_{axis}"] = float(column.abs().median())
        out[f"{prefix}epe_rmse_{axis}"] = float(column.square().mean().sqrt())
    out[f"{prefix}epe_norm"] = float(epe.norm(dim=-1).mean())
    out[f"{prefix}epe"] = mean_axis_rmse(epe)
    return out
