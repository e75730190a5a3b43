"""The tilt head's objective (paper Table IV): the Charbonnier of the roll and pitch errors."""

from __future__ import annotations

from torch import Tensor

from posenet_lab.geometry import homo8_tilt
from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .charbonnier import charbonnier


class TiltLoss(Loss):
    """Mean Charbonnier of the predicted minus the true roll and pitch of camera 1 (one stage).

    Args:
        weights, alpha, epsilon: as :class:`~posenet_lab.losses.Loss`.

    Example:
        >>> import torch
        >>> images = torch.zeros(2, 1, 4, 6)
        >>> batch = TrainingBatch(images, images, torch.zeros(2, 8), torch.zeros(2, 8))  # level cameras
        >>> round(TiltLoss()(batch, CascadeOutput(tilt=torch.full((2, 2), 0.02))).total.item(), 4)
        0.02
    """

    name = "tilt"
    trains = "tilt"

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        """The mean Charbonnier of ``out.tilt (B, 2)`` against the tilt of ``batch.homo8_true``: one scalar."""
        return [charbonnier(out.tilt - homo8_tilt(batch.homo8_true), self.alpha, self.epsilon).mean()]
