"""Layers shared by several bodies: list checks, the pre-activation convolution and the pre-activation stem."""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from ..errors import ModelConfigError
from ..layers import activation, conv2d
from ..receptive_field import Path


def same_length(name: str, **lists: Sequence) -> int:
    """The common length of ``lists`` (non-empty, all one length), else a :class:`ModelConfigError` naming them."""
    lengths = {key: len(value) for key, value in lists.items()}
    if len(set(lengths.values())) != 1 or not next(iter(lengths.values())):
        raise ModelConfigError(f"{name}: {', '.join(lengths)} must be non-empty lists of one length, got {lengths}")
    return next(iter(lengths.values()))


class PreActConv(nn.Module):
    """``activation -> conv`` (the first convolution of a pre-activation body sees the raw input)."""

    def __init__(self, in_channels: int, out_channels: int, kernel: int, stride: int, act: str) -> None:
        super().__init__()
        self.act = activation(act)
        self.conv = conv2d(in_channels, out_channels, kernel, stride)

    def forward(self, x: Tensor) -> Tensor:
        return self.conv(self.act(x))


def preact_stem(
    in_channels: int, channels: Sequence[int], strides: Sequence[int], kernels: Sequence[int] | None, act: str
) -> tuple[nn.Sequential, int, Path]:
    """Pre-activation convolutions (3x3 unless ``kernels``): the module, its output width and its path."""
    kernels = [3] * len(channels) if kernels is None else kernels
    same_length("stem", stem_channels=channels, stem_strides=strides, stem_kernels=kernels)
    layers, width = [], in_channels
    for i, (out, kernel, stride) in enumerate(zip(channels, kernels, strides)):
        layers.append(PreActConv(width, int(out), int(kernel), int(stride), "none" if i == 0 else act))
        width = int(out)
    return nn.Sequential(*layers), width, [(int(k), int(s)) for k, s in zip(kernels, strides)]
