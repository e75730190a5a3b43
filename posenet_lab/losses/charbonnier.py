"""The Charbonnier penalty (Sun et al. 2014), the paper's robust loss on translations and intensities."""

from __future__ import annotations

import torch
from torch import Tensor

# The published code's values: alpha = 0.5 (a smooth L1), epsilon = 1e-9.
ALPHA = 0.5
EPSILON = 1e-9


def charbonnier(x: Tensor, alpha: float = ALPHA, epsilon: float = EPSILON) -> Tensor:
    """Elementwise ``(x² + ε²)^α``."""
    if alpha == 0.5:
        return torch.hypot(x, x.new_tensor(epsilon))  # one pass forward, two backward
    return (x * x + epsilon * epsilon).pow(alpha)
