"""Supervised, with a quadratic tail: the Charbonnier of each stage's translation error plus a squared term that
takes over from it for large errors.

The paper's Charbonnier (alpha 0.5) is a smooth L1: it fits the median of what the pair allows and refines small
errors well. On pairs whose motion is ambiguous (periodic textures: gratings, bricks) an L1 fit picks one mode and
is far off when it is the wrong one; those 1 % of pairs make most of an RMSE (``val/epe``). A squared error fits the
mean there instead, which is what a metric of squares scores, but alone it also weighs small errors by their size
and leaves them unrefined (4x the median error after the same training, measured). This loss keeps the L1 below
``crossover`` and the square beyond: ``charbonnier(e) + e^2 / (2 crossover)``, whose two gradients are equal at
``|e| = crossover``.
"""

from __future__ import annotations

from torch import Tensor

from .supervised import SupervisedLoss


class SupervisedTailsLoss(SupervisedLoss):
    """:class:`SupervisedLoss` plus ``e^2 / (2 crossover)`` per component of each stage's translation error.

    Args:
        crossover: the error (distance-scaled) where the square's gradient equals the Charbonnier's (positive).
        settings: ``weights``, ``alpha``, ``epsilon`` as :class:`~posenet_lab.losses.Loss`.

    Example:
        >>> import torch
        >>> loss = SupervisedTailsLoss(crossover=0.05)
        >>> errors = torch.tensor([0.01, 0.1], dtype=torch.float64)
        >>> loss.penalty(errors).round(decimals=4).tolist()  # 0.01 + 0.001, 0.1 + 0.1
        [0.011, 0.2]
    """

    name = "supervised_tails"

    def __init__(self, crossover: float = 0.05, **settings) -> None:
        super().__init__(**settings)
        if not float(crossover) > 0:
            raise ValueError(f"loss.crossover must be > 0 (distance-scaled translation), got {crossover}")
        self.crossover = float(crossover)

    def penalty(self, error: Tensor) -> Tensor:
        """``charbonnier(error) + error² / (2 crossover)``, elementwise: ``(B, 3) -> (B, 3)``."""
        return super().penalty(error) + error.square() / (2 * self.crossover)
