"""Predicted uncertainty (``model.uncertainty=none|gaussian|laplace``): a per-axis scale of the final translation.

A head on the last block's feature map (the same features its translation head reads, with their gradient stopped,
so that the head cannot change what ``t`` learns) predicts a log-scale per axis of ``t``; it is kept in ``[LOG_SCALE_MIN, LOG_SCALE_MAX]`` by a soft floor and a hard ceiling, so that the
likelihood never divides by zero nor overflows. The network then has a second output ``sigma (B, 3)``: the
*standard deviation* of each axis of ``t`` under the chosen distribution (Gaussian: the scale; Laplace: ``√2`` times
it), which is what a filter uses as the measurement variance (``sigma²``). ``CascadeOutput.log_scale`` keeps the raw
log-scale for the likelihood losses. One entry per distribution in :data:`UNCERTAINTIES`.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from posenet_lab.registry import Registry

UNCERTAINTIES: Registry[type] = Registry("uncertainty", setting="model.uncertainty")

LOG_SCALE_MIN = -12.0  # scale >= 6e-6 (distance-scaled t is ~1e-2; its errors ~1e-3)
LOG_SCALE_MAX = 3.0
INITIAL_SCALE = 1e-2   # the head starts uninformed: every axis at this scale


class ScaleHead(nn.Module):
    """``features (B, C, h, w) -> log-scale (B, 3)``: one fully connected layer, initialised to predict
    ``INITIAL_SCALE`` everywhere (zero weights), so that training starts from a flat, finite likelihood."""

    distribution = "gaussian"
    std_per_scale = 1.0  # the standard deviation of a unit-scale variable of the distribution

    def __init__(self, in_channels: int, in_hw: tuple[int, int]) -> None:
        super().__init__()
        self.fc = nn.Linear(in_channels * in_hw[0] * in_hw[1], 3)
        nn.init.zeros_(self.fc.weight)
        # softplus(b - MIN) + MIN = log(INITIAL_SCALE)
        target = math.log(INITIAL_SCALE) - LOG_SCALE_MIN
        nn.init.constant_(self.fc.bias, target + math.log(-math.expm1(-target)) + LOG_SCALE_MIN)

    def forward(self, features: Tensor) -> Tensor:
        raw = self.fc(features.flatten(1).float())
        return (F.softplus(raw - LOG_SCALE_MIN) + LOG_SCALE_MIN).clamp(max=LOG_SCALE_MAX)

    def sigma(self, log_scale: Tensor) -> Tensor:
        """The standard deviation per axis."""
        return torch.exp(log_scale) * self.std_per_scale

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        """Per-element negative log-likelihood of ``residual`` (the constant term included)."""
        raise NotImplementedError


@UNCERTAINTIES.register("gaussian")
class GaussianScale(ScaleHead):
    """Normal with standard deviation ``exp(s)``: ``NLL = s + r² / (2 exp(2s)) + log(2π) / 2``."""

    distribution = "gaussian"
    std_per_scale = 1.0

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        return log_scale + 0.5 * residual.square() * torch.exp(-2 * log_scale) + 0.5 * math.log(2 * math.pi)


@UNCERTAINTIES.register("laplace")
class LaplaceScale(ScaleHead):
    """Laplace with scale ``b = exp(s)`` (standard deviation ``√2 b``): ``NLL = s + |r| / b + log 2``."""

    distribution = "laplace"
    std_per_scale = math.sqrt(2.0)

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        return log_scale + residual.abs() * torch.exp(-log_scale) + math.log(2.0)


def build_uncertainty(name: str | None, in_channels: int, in_hw: tuple[int, int]) -> ScaleHead | None:
    """The head for ``model.uncertainty`` (``none`` or ``None``: no head)."""
    if name in (None, "none"):
        return None
    return UNCERTAINTIES.get(str(name))(in_channels, in_hw)


__all__ = ["GaussianScale", "LaplaceScale", "ScaleHead", "UNCERTAINTIES", "build_uncertainty"]
