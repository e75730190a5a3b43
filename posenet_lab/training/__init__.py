"""Training: the LightningModule, the objectives, dashboard figures."""

from .losses import LOSSES, LossConfig
from .module import NonFiniteLossError, PoseNetModule

__all__ = ["LOSSES", "LossConfig", "NonFiniteLossError", "PoseNetModule"]
