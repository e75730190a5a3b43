"""Losses: Charbonnier penalties on translations and on photometric errors, multi-stage weighting."""

from .charbonnier import charbonnier
from .multistage import PAPER_WEIGHTS, stage_weights, weighted_sum
from .photometric import photometric_loss

__all__ = ["PAPER_WEIGHTS", "charbonnier", "photometric_loss", "stage_weights", "weighted_sum"]
