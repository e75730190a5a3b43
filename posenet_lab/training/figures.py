"""The paper's Fig. 1 for dashboards: a pair with its photometric errors before and after the warp."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch import Tensor


def error_panel(img1: Tensor, img2_derotated: Tensor, img2_warped: Tensor, valid_derotated: Tensor,
                valid_warped: Tensor) -> np.ndarray:
    """``(H, 4 W)`` uint8: image 1 | image 2 warped | |error| after derotation | |error| after the prediction.

    Inputs ``(1, H, W)`` in [0, 1]; errors are shown on a ×4 scale, invalid pixels black.
    """
    before = (img2_derotated - img1).abs() * 4 * valid_derotated
    after = (img2_warped - img1).abs() * 4 * valid_warped
    row = torch.cat([img1, img2_warped, before, after], dim=-1)[0]
    return (row.clamp(0, 1) * 255).round().to(torch.uint8).cpu().numpy()


def save_panel(panel: np.ndarray, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(panel).save(path)
    return path
