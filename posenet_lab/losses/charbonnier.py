"""The Charbonnier penalty (Sun et al. 2014), the paper's robust loss on translations and intensities."""

from __future__ import annotations

import torch
from torch import Tensor

# The published code's values: alpha = 0.5 (a smooth L1), epsilon = 1e-9.
ALPHA = 0.5
EPSILON = 1e-9


def charbonnier(x: Tensor, alpha: float = ALPHA, epsilon: float = EPSILON) -> Tensor:
    """The Charbonnier penalty, elementwise ``(x² + ε²)^α`` (``α = 0.5``: a smooth ``|x|``).

    Args:
        x: ``(...)`` residuals of any shape (translation errors, grey-level differences).
        alpha: the exponent ``α`` (the published 0.5).
        epsilon: the smoothing ``ε`` (the published 1e-9).

    Returns:
        ``(...)`` the penalty, of ``x``'s shape.

    Example:
        >>> charbonnier(torch.tensor([-2.0, 3.0])).tolist()
        [2.0, 3.0]
        >>> charbonnier(torch.tensor([3.0]), alpha=1.0).tolist()
        [9.0]
    """
    if alpha == 0.5:
        return torch.hypot(x, x.new_tensor(epsilon))  # one pass forward, two backward
    return (x * x + epsilon * epsilon).pow(alpha)
