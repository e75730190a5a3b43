"""Weighting the losses of a cascade's stages: multi-stage (every block) or end-point (the last block)."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

# The paper's multi-stage weights for cascades of 2, 3 and 4 blocks.
PAPER_WEIGHTS = {1: [1.0], 2: [0.3, 0.7], 3: [0.2, 0.3, 0.5], 4: [0.1, 0.2, 0.3, 0.4]}


def stage_weights(num_blocks: int, weights: Sequence[float] | str = "multistage") -> list[float]:
    """The weight of each stage: ``multistage`` (the paper's, above), ``endpoint`` (last block only) or a list.

    Args:
        num_blocks: the cascade's number of blocks (1 to 4 for ``multistage``).
        weights: ``multistage``, ``endpoint`` or one number per block.

    Returns:
        ``num_blocks`` weights, first block first (``ValueError`` for a list of another length).

    Example:
        >>> stage_weights(3), stage_weights(3, "endpoint"), stage_weights(2, [0.5, 0.5])
        ([0.2, 0.3, 0.5], [0.0, 0.0, 1.0], [0.5, 0.5])
    """
    if weights == "endpoint":
        return [0.0] * (num_blocks - 1) + [1.0]
    if weights == "multistage":
        if num_blocks not in PAPER_WEIGHTS:
            raise ValueError(f"the paper gives multi-stage weights for 1 to 4 blocks, not {num_blocks}; list them")
        return list(PAPER_WEIGHTS[num_blocks])
    weights = [float(w) for w in weights]
    if len(weights) != num_blocks:
        raise ValueError(f"loss weights {weights} must have one entry per block ({num_blocks})")
    return weights


def weighted_sum(stage_losses: Sequence[Tensor], weights: Sequence[float]) -> Tensor:
    """``sum_k w_k * loss_k`` (stages with weight 0 are skipped).

    Args:
        stage_losses: one scalar tensor per stage.
        weights: one weight per stage (:func:`stage_weights`).

    Returns:
        the weighted sum, a scalar tensor of the losses' dtype and device.

    Example:
        >>> weighted_sum([torch.tensor(1.0), torch.tensor(2.0)], [0.25, 0.75]).item()
        1.75
    """
    total = torch.zeros((), dtype=stage_losses[0].dtype, device=stage_losses[0].device)
    for loss, weight in zip(stage_losses, weights):
        if weight:
            total = total + weight * loss
    return total
