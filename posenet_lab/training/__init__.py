"""Training: the LightningModule, per-output validation metrics, dashboard figures and logging."""

from . import precision  # registers ${bf16_where_native:}
from .module import NonFiniteLossError, PoseNetModule

__all__ = ["NonFiniteLossError", "PoseNetModule"]
