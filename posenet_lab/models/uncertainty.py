"""Predicted uncertainty (``model.uncertainty=none|gaussian|laplace``): a per-axis scale of the final translation.

A head on the last block's feature map (the same features its translation head reads, with their gradient stopped,
so that the head cannot change what ``t`` learns) predicts a log-scale per axis of ``t``; it is kept in
``[LOG_SCALE_MIN, LOG_SCALE_MAX]`` by a soft floor and a hard ceiling, so that the
likelihood never divides by zero nor overflows. The network then has a second output ``sigma (B, 3)``: the
*standard deviation* of each axis of ``t`` under the chosen distribution (Gaussian: the scale; Laplace: ``√2`` times
it), which is what a filter uses as the measurement variance (``sigma²``). ``CascadeOutput.log_scale`` keeps the raw
log-scale for the likelihood losses. One entry per distribution in :data:`UNCERTAINTIES`.

A likelihood-trained sigma is rarely calibrated when the errors are heavy-tailed (the Gaussian NLL puts it near the
outlier-dominated RMS). :mod:`posenet_lab.calibrate` fits a monotone map of the log-scale on held-out pairs
(recalibration, Kuleshov et al., ICML 2018; Levi et al., Sensors 2022) and stores it in the head's
``calibration_knots`` / ``calibration_values`` buffers: a piecewise-linear function of the log-scale, per axis, that
``sigma`` applies (the likelihood losses see the raw log-scale). Untouched, the map is the identity and is skipped, so
an uncalibrated head computes exactly what it did before the map existed, and checkpoints from then still load.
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
CALIBRATION_KNOTS = 12  # fixed, so that a calibrated checkpoint loads into a freshly built model


class ScaleHead(nn.Module):
    """``features (B, C, h, w) -> log-scale (B, 3)``: one fully connected layer, initialised to predict
    ``INITIAL_SCALE`` everywhere (zero weights), so that training starts from a flat, finite likelihood."""

    distribution = "gaussian"
    std_per_scale = 1.0  # the standard deviation of a unit-scale variable of the distribution
    coverage_1std = math.erf(1 / math.sqrt(2.0))  # 0.683: the share of a zero-mean variable of the distribution
                                                  # within one standard deviation
    optional_state = ("calibration_knots", "calibration_values")  # checkpoints without them load as the identity

    def __init__(self, in_channels: int, in_hw: tuple[int, int]) -> None:
        super().__init__()
        self.fc = nn.Linear(in_channels * in_hw[0] * in_hw[1], 3)
        nn.init.zeros_(self.fc.weight)
        # softplus(b - MIN) + MIN = log(INITIAL_SCALE)
        target = math.log(INITIAL_SCALE) - LOG_SCALE_MIN
        nn.init.constant_(self.fc.bias, target + math.log(-math.expm1(-target)) + LOG_SCALE_MIN)
        identity = self.identity_knots()
        self.register_buffer("calibration_knots", identity.clone())   # (3, K) log-scale in, increasing
        self.register_buffer("calibration_values", identity.clone())  # (3, K) log-scale out, non-decreasing
        self.calibrated = False

    @staticmethod
    def identity_knots() -> Tensor:
        return torch.linspace(LOG_SCALE_MIN, LOG_SCALE_MAX, CALIBRATION_KNOTS).repeat(3, 1)

    def forward(self, features: Tensor) -> Tensor:
        raw = self.fc(features.flatten(1).float())
        return (F.softplus(raw - LOG_SCALE_MIN) + LOG_SCALE_MIN).clamp(max=LOG_SCALE_MAX)

    def sigma(self, log_scale: Tensor) -> Tensor:
        """The standard deviation per axis (recalibrated when the head has a map)."""
        if self.calibrated:
            log_scale = self.recalibrate(log_scale)
        return torch.exp(log_scale) * self.std_per_scale

    def recalibrate(self, log_scale: Tensor) -> Tensor:
        """``(B, 3) -> (B, 3)``: the piecewise-linear map through the knots (constant outside them; the knots span
        the head's whole range). Written with ``relu`` only, so that every export form carries it."""
        knots, values = self.calibration_knots, self.calibration_values
        width = knots[:, 1:] - knots[:, :-1]
        slope = (values[:, 1:] - values[:, :-1]) / width
        offset = log_scale.unsqueeze(-1) - knots[:, :-1]  # (B, 3, K - 1)
        covered = F.relu(offset) - F.relu(offset - width)  # the part of each segment left of log_scale
        return values[:, 0] + (slope * covered).sum(-1)

    def set_calibration(self, knots: Tensor | None, values: Tensor | None) -> None:
        """Store a map ``(3, CALIBRATION_KNOTS)`` each, or the identity with ``None``."""
        if knots is None or values is None:
            knots = values = self.identity_knots()
        knots = torch.as_tensor(knots, dtype=torch.float32)
        values = torch.as_tensor(values, dtype=torch.float32)
        if knots.shape != (3, CALIBRATION_KNOTS) or values.shape != knots.shape:
            raise ValueError(f"a calibration map is (3, {CALIBRATION_KNOTS}) knots and values, not "
                             f"{tuple(knots.shape)} and {tuple(values.shape)}")
        if not bool((knots[:, 1:] > knots[:, :-1]).all()) or not bool((values[:, 1:] >= values[:, :-1]).all()):
            raise ValueError("a calibration map needs increasing knots and non-decreasing values")
        self.calibration_knots.copy_(knots)
        self.calibration_values.copy_(values)
        self._update_calibrated()

    def _update_calibrated(self) -> None:
        self.calibrated = not torch.equal(self.calibration_knots, self.calibration_values)

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):  # noqa: ANN001 - torch's signature
        for name in self.optional_state:  # a head saved before recalibration existed: the identity
            state_dict.setdefault(prefix + name, self.identity_knots())
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)
        self._update_calibrated()

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        """Per-element negative log-likelihood of ``residual`` (the constant term included)."""
        raise NotImplementedError


@UNCERTAINTIES.register("gaussian")
class GaussianScale(ScaleHead):
    """Normal with standard deviation ``exp(s)``: ``NLL = s + r² / (2 exp(2s)) + log(2π) / 2``."""

    distribution = "gaussian"
    std_per_scale = 1.0
    coverage_1std = math.erf(1 / math.sqrt(2.0))

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        return log_scale + 0.5 * residual.square() * torch.exp(-2 * log_scale) + 0.5 * math.log(2 * math.pi)


@UNCERTAINTIES.register("laplace")
class LaplaceScale(ScaleHead):
    """Laplace with scale ``b = exp(s)`` (standard deviation ``√2 b``): ``NLL = s + |r| / b + log 2``."""

    distribution = "laplace"
    std_per_scale = math.sqrt(2.0)
    coverage_1std = 1.0 - math.exp(-math.sqrt(2.0))  # 0.757

    def nll(self, residual: Tensor, log_scale: Tensor) -> Tensor:
        return log_scale + residual.abs() * torch.exp(-log_scale) + math.log(2.0)


def build_uncertainty(name: str | None, in_channels: int, in_hw: tuple[int, int]) -> ScaleHead | None:
    """The head for ``model.uncertainty`` (``none`` or ``None``: no head)."""
    if name in (None, "none"):
        return None
    return UNCERTAINTIES.get(str(name))(in_channels, in_hw)


__all__ = ["CALIBRATION_KNOTS", "GaussianScale", "LaplaceScale", "ScaleHead", "UNCERTAINTIES", "build_uncertainty"]
