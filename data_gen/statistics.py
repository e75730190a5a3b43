"""Statistics of a data set: motion flow within exposures and how well the ground truth explains the images."""

from __future__ import annotations

import numpy as np
import torch

from posenet_lab.geometry import (
    Intrinsics,
    exposure_poses,
    homography_from_rtn,
    motion_flow,
    pixel_homography,
    relative_pose,
    warp_by_homography,
)


def exposure_flow(poses: torch.Tensor, K: torch.Tensor, height: int, width: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-image motion flow between exposure start and end, for both images of each pair.

    Args:
        poses: ``(B, 4, 6)`` recorded poses.

    Returns:
        ``mean_abs (2B, 2)`` and ``max_abs (2B, 2)``: per image, the mean and the maximum over pixels of
        ``|du|`` and ``|dv|`` in pixels (the statistic of the paper's section II-C).
    """
    start = torch.cat([poses[:, 0], poses[:, 2]])
    end = torch.cat([poses[:, 1], poses[:, 3]])
    end_Hpix_start = pixel_homography(homography_from_rtn(*relative_pose(start, end)), K)
    flow = motion_flow(end_Hpix_start, height, width).abs()
    return flow.mean(dim=(1, 2)), flow.amax(dim=(1, 2))


def photometric_errors(
    img1: torch.Tensor, img2: torch.Tensor, poses: torch.Tensor, K: torch.Tensor, target: str
) -> dict[str, torch.Tensor]:
    """Mean absolute error over valid pixels between image 1 and image 2 warped into it.

    Args:
        img1, img2: ``(B, 1, H, W)`` floats in [0, 1]; ``poses (B, 4, 6)``.

    Returns:
        ``derotated`` (warp by the relative rotation only) and ``gt`` (by the full homography of ``target``),
        each ``(B,)``, plus the warped images and masks for previews.
    """
    pose1, pose2 = exposure_poses(poses, target)
    cam2_R_cam1, t_cam2, n_cam1 = relative_pose(pose1, pose2)
    out = {}
    for name, H in (("derotated", cam2_R_cam1), ("gt", homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1))):
        warped, valid = warp_by_homography(img2, pixel_homography(H, K).to(img2.dtype))
        error = ((warped - img1).abs() * valid).sum(dim=(1, 2, 3)) / valid.sum(dim=(1, 2, 3)).clamp(min=1)
        out[name] = error
        out[f"{name}_warped"] = warped
        out[f"{name}_valid"] = valid
    return out


def dataset_statistics(pairs, intrinsics: Intrinsics, max_pairs: int | None = None, batch_size: int = 64) -> dict:
    """Flow and photometric statistics of ``pairs`` (any :mod:`posenet_lab.data.formats` reader)."""
    count = len(pairs) if max_pairs is None else min(len(pairs), int(max_pairs))
    if count == 0:
        raise ValueError("the data set holds no pair")
    K = intrinsics.matrix()
    mean_flow, max_flow, sums = [], [], {"derotated": [], "gt_mid": [], "gt_start": []}
    for start in range(0, count, batch_size):
        img1, img2, poses = pairs.batch(start, min(start + batch_size, count))
        if img1.shape[1:] != (intrinsics.height, intrinsics.width):
            raise ValueError(
                f"images are {img1.shape[2]}x{img1.shape[1]} but the intrinsics are for "
                f"{intrinsics.width}x{intrinsics.height}"
            )
        poses = torch.as_tensor(poses, dtype=torch.float64)
        mean_abs, max_abs = exposure_flow(poses, K, intrinsics.height, intrinsics.width)
        mean_flow.append(mean_abs)
        max_flow.append(max_abs)
        i1 = torch.as_tensor(img1, dtype=torch.float32)[:, None] / 255.0
        i2 = torch.as_tensor(img2, dtype=torch.float32)[:, None] / 255.0
        for target in ("mid", "start"):
            errors = photometric_errors(i1, i2, poses, K, target)
            sums[f"gt_{target}"].append(errors["gt"])
            if target == "mid":
                sums["derotated"].append(errors["derotated"])
    errors = {k: torch.cat(v).double().mean().item() for k, v in sums.items()}
    return {
        "num_pairs": count,
        "mean_flow_px": [round(v, 4) for v in torch.cat(mean_flow).mean(0).tolist()],
        "max_flow_px": [round(v, 4) for v in torch.cat(max_flow).mean(0).tolist()],
        "photometric_error_derotated": errors["derotated"],
        "photometric_error_gt": errors["gt_mid"],
        "photometric_error_gt_start": errors["gt_start"],
        "photometric_error_gt_target": "mid",
    }


def preview(pairs, intrinsics: Intrinsics, count: int = 4) -> np.ndarray:
    """Rows of ``image 1 | image 2 | |image 1 - derotated image 2| | |image 1 - image 2 warped by the ground
    truth|`` (the paper's Fig. 2 layout); differences are scaled by 4 for visibility. ``(rows H, 4 W)`` uint8."""
    count = min(count, len(pairs))
    img1, img2, poses = pairs.batch(0, count)
    i1 = torch.as_tensor(img1, dtype=torch.float32)[:, None] / 255.0
    i2 = torch.as_tensor(img2, dtype=torch.float32)[:, None] / 255.0
    errors = photometric_errors(i1, i2, torch.as_tensor(poses, dtype=torch.float64), intrinsics.matrix(), "mid")
    rows = []
    for k in range(count):
        diffs = [
            ((errors[f"{n}_warped"][k, 0] - i1[k, 0]).abs() * errors[f"{n}_valid"][k, 0] * 4).clamp(0, 1)
            for n in ("derotated", "gt")
        ]
        row = torch.cat([i1[k, 0], i2[k, 0], *diffs], dim=1)
        rows.append((row * 255).round().to(torch.uint8).numpy())
    return np.concatenate(rows, axis=0)
