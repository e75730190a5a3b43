"""The two reference methods: ``zero`` (no motion: the paper's floor every method must beat) and ``oracle`` (the
ground-truth translation as the prediction: its error checks the conventions of a whole chain and must be zero)."""

from __future__ import annotations

import numpy as np
import torch

from .base import METHODS, Estimate, MethodError, MethodSettings, Pair


class ZeroMethod:
    """``t = 0`` for every pair.

    Args:
        settings: not used (every method is built from the same settings).

    Example:
        >>> import numpy as np, torch
        >>> from posenet_lab.methods import Pair
        >>> frame = np.zeros((4, 6), np.uint8)
        >>> ZeroMethod().estimate(Pair.from_u8(frame, frame, np.eye(3)), torch.zeros(1, 8)).t
        array([[0., 0., 0.]])
    """

    name, camera = "zero", None

    def __init__(self, settings: MethodSettings | None = None) -> None:
        self.provenance = {}

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        """``t (B, 3)`` zeros, ``ok (B,)`` true, no ``sigma`` (``pose (B, 8)`` is not read)."""
        return Estimate(np.zeros((len(pair), 3)), None, np.ones(len(pair), dtype=bool))


class OracleMethod:
    """``t = pair.t_true``: the caller's ground truth (a :class:`MethodError` where the caller has none).

    Args:
        settings: not used (every method is built from the same settings).

    Example:
        >>> import numpy as np, torch
        >>> from posenet_lab.methods import Pair
        >>> frame = np.zeros((4, 6), np.uint8)
        >>> OracleMethod().estimate(Pair.from_u8(frame, frame, np.eye(3), [0.1, 0, 0]), torch.zeros(1, 8)).t
        array([[0.1, 0. , 0. ]])
    """

    name, camera = "oracle", None

    def __init__(self, settings: MethodSettings | None = None) -> None:
        self.provenance = {}

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        """``t (B, 3)`` ``pair.t_true``, ``ok (B,)`` true, no ``sigma`` (``pose (B, 8)`` is not read)."""
        if pair.t_true is None:
            raise MethodError("the method oracle needs ground truth, and these frames have none")
        return Estimate(np.array(pair.t_true, dtype=np.float64), None, np.ones(len(pair), dtype=bool))


METHODS.add("zero", ZeroMethod)
METHODS.add("oracle", OracleMethod)

__all__ = ["OracleMethod", "ZeroMethod"]
