"""The training objectives from the ``loss`` config group: supervised, photometric (self-supervised), tilt."""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor

from posenet_lab.losses import (
    charbonnier,
    photometric_loss,
    stage_weights,
    weighted_sum,
)

LOSSES = ("supervised", "photometric", "tilt")


@dataclass
class LossConfig:
    """``name``: supervised | photometric | tilt; ``weights``: ``multistage`` (the paper's per-block weights),
    ``endpoint`` (last block only) or a list, one weight per block; ``alpha``, ``epsilon``: the Charbonnier's."""

    name: str = "photometric"
    weights: str | list[float] = "multistage"
    alpha: float = 0.5
    epsilon: float = 1e-9

    def __post_init__(self) -> None:
        if self.name not in LOSSES:
            raise ValueError(f"loss.name={self.name!r} is unknown; expected one of {LOSSES}")
        if isinstance(self.weights, str) and self.weights not in ("multistage", "endpoint"):
            raise ValueError(f"loss.weights={self.weights!r}: use multistage, endpoint or a list of numbers")

    def block_weights(self, num_blocks: int) -> list[float]:
        try:
            return stage_weights(num_blocks, self.weights)
        except ValueError as error:
            raise ValueError(f"loss.weights: {error}") from None


def translation_losses(t_stages: list[Tensor], t_true: Tensor, cfg: LossConfig) -> list[Tensor]:
    """Mean Charbonnier of each stage's translation error (supervised)."""
    return [charbonnier(t - t_true, cfg.alpha, cfg.epsilon).mean() for t in t_stages]


def photometric_losses(img1: Tensor, warped: list[Tensor], valid: list[Tensor], cfg: LossConfig) -> list[Tensor]:
    """Mean Charbonnier of each stage's photometric error over valid pixels (``warped[0]`` is pre-cascade)."""
    return [photometric_loss(img1, w, v, cfg.alpha, cfg.epsilon) for w, v in zip(warped[1:], valid[1:])]


def tilt_loss(tilt_pred: Tensor, tilt_true: Tensor, cfg: LossConfig) -> Tensor:
    return charbonnier(tilt_pred - tilt_true, cfg.alpha, cfg.epsilon).mean()


def total(stage_losses: list[Tensor], cfg: LossConfig) -> Tensor:
    return weighted_sum(stage_losses, cfg.block_weights(len(stage_losses)))


__all__ = ["LOSSES", "LossConfig", "photometric_losses", "tilt_loss", "total", "translation_losses"]
