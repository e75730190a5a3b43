"""Supervised: the Charbonnier of each stage's translation error against the data's labels."""

from __future__ import annotations

from torch import Tensor

from posenet_lab.geometry import homo8_translation
from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .charbonnier import charbonnier


class SupervisedLoss(Loss):
    """Mean Charbonnier of ``t_stage - t_true`` per stage (labels at ``data.target``: start or mid exposure).

    Args:
        weights, alpha, epsilon: as :class:`~posenet_lab.losses.Loss`.

    Example:
        >>> import torch
        >>> homo8_true = torch.zeros(2, 8)
        >>> homo8_true[:, 5] = 0.1  # t_true = (0.1, 0, 0)
        >>> images = torch.zeros(2, 1, 4, 6)
        >>> batch = TrainingBatch(images, images, homo8_true, torch.zeros(2, 8))
        >>> out = CascadeOutput(t_cam2=[torch.zeros(2, 3), torch.tensor([[0.1, 0.0, 0.0]]).expand(2, 3)])
        >>> result = SupervisedLoss()(batch, out)  # two blocks: weights 0.3, 0.7
        >>> round(result.total.item(), 4), {name: round(value.item(), 4) for name, value in result.logs.items()}
        (0.01, {'loss_block1': 0.0333, 'loss_block2': 0.0})
    """

    name = "supervised"
    trains = "t"

    def penalty(self, error: Tensor) -> Tensor:
        """The per-component penalty of a translation error (a subclass changes only this).

        Args:
            error: ``(B, 3)`` ``t_stage - t_true``.

        Returns:
            ``(B, 3)`` the Charbonnier of each component.
        """
        return charbonnier(error, self.alpha, self.epsilon)

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        """The mean :meth:`penalty` of each block's ``t`` (``out.t_cam2``) against ``batch.homo8_true``'s.

        Returns:
            one scalar tensor per block.
        """
        t_true = homo8_translation(batch.homo8_true)
        return [self.penalty(t - t_true).mean() for t in out.t_cam2]
