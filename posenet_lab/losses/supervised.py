"""Supervised: the Charbonnier of each stage's translation error against the data's labels."""

from __future__ import annotations

from torch import Tensor

from posenet_lab.geometry import homo8_translation
from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .charbonnier import charbonnier


class SupervisedLoss(Loss):
    """Mean Charbonnier of ``t_stage - t_true`` per stage (labels at ``data.target``: start or mid exposure)."""

    name = "supervised"
    trains = "t"

    def penalty(self, error: Tensor) -> Tensor:
        """The per-component penalty of a translation error (a subclass changes only this)."""
        return charbonnier(error, self.alpha, self.epsilon)

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        t_true = homo8_translation(batch.homo8_true)
        return [self.penalty(t - t_true).mean() for t in out.t_cam2]
