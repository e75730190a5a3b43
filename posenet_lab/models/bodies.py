"""Convolutional bodies of a network block: plain stacks, DenseNet style and pre-activation ResNet style.

Every body maps ``(B, C_in, H, W)`` to ``(B, out_channels, h, w)`` and exposes ``path`` (the ``(kernel, stride)``
of the convolutions on its longest route, for receptive fields) and ``num_convs`` (its convolution layers).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from .errors import ModelConfigError
from .layers import activation, conv2d
from .receptive_field import Path


def _same_length(name: str, **lists: Sequence) -> int:
    lengths = {key: len(value) for key, value in lists.items()}
    if len(set(lengths.values())) != 1 or not next(iter(lengths.values())):
        raise ModelConfigError(f"{name}: {', '.join(lengths)} must be non-empty lists of one length, got {lengths}")
    return next(iter(lengths.values()))


class ConvStack(nn.Module):
    """Plain stack ``conv -> activation`` per layer (the paper's ICSTN blocks and SfMLearner's pose net)."""

    def __init__(
        self,
        in_channels: int,
        channels: Sequence[int],
        kernels: Sequence[int],
        strides: Sequence[int],
        activation_name: str = "relu",
    ) -> None:
        super().__init__()
        _same_length("conv block", channels=channels, kernels=kernels, strides=strides)
        layers: list[nn.Module] = []
        width = in_channels
        for out, kernel, stride in zip(channels, kernels, strides):
            layers += [conv2d(width, int(out), int(kernel), int(stride)), activation(activation_name)]
            width = int(out)
        self.layers = nn.Sequential(*layers)
        self.in_channels, self.out_channels = in_channels, width
        self.path: Path = [(int(k), int(s)) for k, s in zip(kernels, strides)]
        self.num_convs = len(self.path)

    def forward(self, x: Tensor) -> Tensor:
        return self.layers(x)


class _PreActConv(nn.Module):
    """``activation -> conv`` (the first convolution of a pre-activation body sees the raw input)."""

    def __init__(self, in_channels: int, out_channels: int, kernel: int, stride: int, act: str) -> None:
        super().__init__()
        self.act = activation(act)
        self.conv = conv2d(in_channels, out_channels, kernel, stride)

    def forward(self, x: Tensor) -> Tensor:
        return self.conv(self.act(x))


def _stem(in_channels: int, channels: Sequence[int], strides: Sequence[int], kernels: Sequence[int] | None, act: str):
    kernels = [3] * len(channels) if kernels is None else kernels
    _same_length("stem", stem_channels=channels, stem_strides=strides, stem_kernels=kernels)
    layers, width = [], in_channels
    for i, (out, kernel, stride) in enumerate(zip(channels, kernels, strides)):
        layers.append(_PreActConv(width, int(out), int(kernel), int(stride), "none" if i == 0 else act))
        width = int(out)
    return nn.Sequential(*layers), width, [(int(k), int(s)) for k, s in zip(kernels, strides)]


class DenseStage(nn.Module):
    """Densely connected convolutions: each sees the concatenation of the stage input and all earlier outputs.

    The ``num_convs - 1`` inner convolutions keep the input width; the last one maps to ``out_channels`` with
    ``stride`` (the published DenseNet block: 3 convolutions, stride 2 at the end).
    """

    def __init__(self, in_channels: int, out_channels: int, num_convs: int, stride: int, act: str) -> None:
        super().__init__()
        if num_convs < 1:
            raise ModelConfigError(f"dense stage_convs must be at least 1, got {num_convs}")
        self.inner = nn.ModuleList(
            _PreActConv(in_channels * (i + 1), in_channels, 3, 1, act) for i in range(num_convs - 1)
        )
        self.last = _PreActConv(in_channels * num_convs, out_channels, 3, stride, act)

    def forward(self, x: Tensor) -> Tensor:
        features = [x]
        for conv in self.inner:
            features.append(conv(torch.cat(features, dim=1)))
        return self.last(torch.cat(features, dim=1))


class DenseStack(nn.Module):
    """DenseNet style body: a stem, dense stages that each end by downsampling, a final activation."""

    def __init__(
        self,
        in_channels: int,
        stem_channels: Sequence[int],
        stem_strides: Sequence[int],
        stage_channels: Sequence[int],
        stage_convs: int = 3,
        stage_stride: int = 2,
        stem_kernels: Sequence[int] | None = None,
        activation_name: str = "leaky_relu",
    ) -> None:
        super().__init__()
        self.stem, width, path = _stem(in_channels, stem_channels, stem_strides, stem_kernels, activation_name)
        stages = []
        for out in stage_channels:
            stages.append(DenseStage(width, int(out), int(stage_convs), int(stage_stride), activation_name))
            path += [(3, 1)] * (int(stage_convs) - 1) + [(3, int(stage_stride))]
            width = int(out)
        self.stages = nn.Sequential(*stages)
        self.act = activation(activation_name)
        self.in_channels, self.out_channels, self.path = in_channels, width, path
        self.num_convs = len(path)

    def forward(self, x: Tensor) -> Tensor:
        return self.act(self.stages(self.stem(x)))


class ResidualUnit(nn.Module):
    """Pre-activation residual unit (He et al., 2016): ``x + conv(act(conv(act(x))))`` at constant width."""

    def __init__(self, width: int, act: str) -> None:
        super().__init__()
        self.branch = nn.Sequential(_PreActConv(width, width, 3, 1, act), _PreActConv(width, width, 3, 1, act))

    def forward(self, x: Tensor) -> Tensor:
        return x + self.branch(x)


class ResidualStack(nn.Module):
    """Pre-activation ResNet style body.

    A stem, then per stage ``units[i]`` residual units at ``widths[i]`` followed by a strided transition
    convolution to the next stage's width (``out_channels`` after the last stage), then a final activation.
    """

    def __init__(
        self,
        in_channels: int,
        stem_channels: Sequence[int],
        stem_strides: Sequence[int],
        widths: Sequence[int],
        units: Sequence[int],
        out_channels: int,
        transition_stride: int = 2,
        stem_kernels: Sequence[int] | None = None,
        activation_name: str = "leaky_relu",
    ) -> None:
        super().__init__()
        _same_length("residual block", widths=widths, units=units)
        self.stem, width, path = _stem(in_channels, stem_channels, stem_strides, stem_kernels, activation_name)
        if width != int(widths[0]):
            raise ModelConfigError(
                f"residual block: the stem ends with {width} channels but widths[0] is {widths[0]}; they must match"
            )
        next_widths = [int(w) for w in widths[1:]] + [int(out_channels)]
        layers: list[nn.Module] = []
        for stage_width, count, next_width in zip(widths, units, next_widths):
            if int(count) < 0:
                raise ModelConfigError(f"residual block: units must be >= 0, got {list(units)}")
            layers += [ResidualUnit(int(stage_width), activation_name) for _ in range(int(count))]
            path += [(3, 1), (3, 1)] * int(count)
            layers.append(_PreActConv(int(stage_width), next_width, 3, int(transition_stride), activation_name))
            path.append((3, int(transition_stride)))
        self.stages = nn.Sequential(*layers)
        self.act = activation(activation_name)
        self.in_channels, self.out_channels, self.path = in_channels, int(out_channels), path
        self.num_convs = len(path)

    def forward(self, x: Tensor) -> Tensor:
        return self.act(self.stages(self.stem(x)))
