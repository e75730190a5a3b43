"""Block kind ``dense``: a DenseNet style body (paper Table I row 2)."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from ..errors import ModelConfigError
from ..layers import activation
from .base import BODIES, Body
from .parts import PreActConv, preact_stem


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
            PreActConv(in_channels * (i + 1), in_channels, 3, 1, act) for i in range(num_convs - 1)
        )
        self.last = PreActConv(in_channels * num_convs, out_channels, 3, stride, act)

    def forward(self, x: Tensor) -> Tensor:
        features = [x]
        for conv in self.inner:
            features.append(conv(torch.cat(features, dim=1)))
        return self.last(torch.cat(features, dim=1))


@BODIES.register("dense")
class DenseStack(Body):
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
        self.stem, width, path = preact_stem(in_channels, stem_channels, stem_strides, stem_kernels, activation_name)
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
