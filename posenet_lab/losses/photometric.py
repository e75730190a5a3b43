"""Self-supervised photometric loss: image 2 warped by the predicted translation against image 1."""

from __future__ import annotations

import torch
from torch import Tensor

from .charbonnier import ALPHA, EPSILON, charbonnier


def photometric_loss(
    img1: Tensor, img2_warped: Tensor, valid: Tensor, alpha: float = ALPHA, epsilon: float = EPSILON
) -> Tensor:
    """Mean Charbonnier of ``img2_warped - img1`` over the valid pixels of the batch (a scalar).

    Args:
        img1, img2_warped: ``(B, 1, H, W)`` in [0, 1].
        valid: ``(B, 1, H, W)``, 1 where the warp sampled inside image 2.
    """
    penalty = charbonnier(img2_warped - img1, alpha, epsilon)
    # A dot product sums the masked penalty in one pass, without materialising penalty * valid.
    return torch.dot(penalty.flatten(), valid.flatten().to(penalty.dtype)) / valid.sum().clamp_min(1.0)
