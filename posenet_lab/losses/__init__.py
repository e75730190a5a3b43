"""Losses: the :class:`Loss` interface, the paper's objectives (supervised, photometric, tilt) and their parts
(Charbonnier penalty, multi-stage weights). ``conf/loss/<name>.yaml`` names the class with ``_target_``."""

from .base import Loss, LossOutput, TrainingBatch
from .charbonnier import charbonnier
from .multistage import PAPER_WEIGHTS, stage_weights, weighted_sum
from .nll import PhotometricNLLLoss, SupervisedNLLLoss
from .photometric import PhotometricLoss, photometric_loss
from .supervised import SupervisedLoss
from .tilt import TiltLoss

__all__ = [
    "PAPER_WEIGHTS",
    "Loss",
    "LossOutput",
    "PhotometricLoss",
    "PhotometricNLLLoss",
    "SupervisedLoss",
    "SupervisedNLLLoss",
    "TiltLoss",
    "TrainingBatch",
    "charbonnier",
    "photometric_loss",
    "stage_weights",
    "weighted_sum",
]
