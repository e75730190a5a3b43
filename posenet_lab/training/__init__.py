"""Training: the LightningModule, per-output validation metrics, dashboard figures and logging."""

from .module import NonFiniteLossError, PoseNetModule

__all__ = ["NonFiniteLossError", "PoseNetModule"]
