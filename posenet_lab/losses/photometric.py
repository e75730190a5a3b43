"""Self-supervised photometric loss: image 2 warped by the predicted translation against image 1."""

from __future__ import annotations

import torch
from torch import Tensor

from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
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


class PhotometricLoss(Loss):
    """Self-supervised: mean Charbonnier of image 2 warped by each stage's translation against image 1, over the
    valid pixels (the paper's photometric loss; no labels are read)."""

    name = "photometric"
    trains = "t"
    needs_warps = True

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        # out.img2_warped[0] is image 2 before the first block (derotated): no block's prediction is in it.
        return [photometric_loss(batch.img1, w, v, self.alpha, self.epsilon)
                for w, v in zip(out.img2_warped[1:], out.valid[1:])]
