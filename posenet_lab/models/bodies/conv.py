"""Block kind ``conv``: a plain ``conv -> activation`` stack (the paper's ICSTN blocks, SfMLearner's pose net)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from ..layers import activation, conv2d
from ..receptive_field import Path
from .base import BODIES, Body
from .parts import same_length


@BODIES.register("conv")
class ConvStack(Body):
    """Plain stack ``conv -> activation`` per layer; settings ``channels``, ``kernels``, ``strides``."""

    def __init__(
        self,
        in_channels: int,
        channels: Sequence[int],
        kernels: Sequence[int],
        strides: Sequence[int],
        activation_name: str = "relu",
    ) -> None:
        super().__init__()
        same_length("conv block", channels=channels, kernels=kernels, strides=strides)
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
