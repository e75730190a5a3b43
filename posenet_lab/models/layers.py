"""Convolution layers, activations and the paper's weight initialisation."""

from __future__ import annotations

from torch import nn

from .errors import ModelConfigError

ACTIVATIONS = ("relu", "leaky_relu", "none")


def activation(name: str) -> nn.Module:
    """``relu``, ``leaky_relu`` (slope 0.1, as the paper's deep blocks) or ``none``."""
    if name == "relu":
        return nn.ReLU(inplace=True)
    if name == "leaky_relu":
        return nn.LeakyReLU(0.1, inplace=True)
    if name == "none":
        return nn.Identity()
    raise ModelConfigError(f"unknown activation {name!r}; expected one of {ACTIVATIONS}")


def conv2d(in_channels: int, out_channels: int, kernel: int, stride: int) -> nn.Conv2d:
    """Convolution with 'same' padding ``(kernel - 1) // 2`` (odd kernels only)."""
    if kernel < 1 or kernel % 2 == 0:
        raise ModelConfigError(f"kernel sizes must be odd and positive, got {kernel}")
    if stride < 1:
        raise ModelConfigError(f"strides must be positive, got {stride}")
    if in_channels < 1 or out_channels < 1:
        raise ModelConfigError(f"channel widths must be positive, got {in_channels} -> {out_channels}")
    return nn.Conv2d(in_channels, out_channels, kernel, stride=stride, padding=(kernel - 1) // 2)


def init_paper_weights(module: nn.Module) -> None:
    """The paper's initialisation: Glorot uniform (gain 1) for convolution weights, zero biases; fully connected
    weights keep PyTorch's default ``U(-1/sqrt(fan_in), 1/sqrt(fan_in))``, their biases are zeroed as in the
    published code."""
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.xavier_uniform_(m.weight, gain=1.0)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, nn.Linear) and m.bias is not None:
            nn.init.zeros_(m.bias)
