"""The tilt head's objective (paper Table IV): the Charbonnier of the roll and pitch errors."""

from __future__ import annotations

from torch import Tensor

from posenet_lab.geometry import homo8_tilt
from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .charbonnier import charbonnier


class TiltLoss(Loss):
    """Mean Charbonnier of the predicted minus the true roll and pitch of camera 1 (one stage)."""

    name = "tilt"
    trains = "tilt"

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        return [charbonnier(out.tilt - homo8_tilt(batch.homo8_true), self.alpha, self.epsilon).mean()]
