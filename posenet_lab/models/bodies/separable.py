"""Block kind ``separable``: a MobileNet style stack of depthwise-separable convolutions (not in the paper).

Each layer is a depthwise ``k x k`` convolution with stride ``s`` (one filter per input channel) then a
pointwise ``1 x 1`` convolution to the layer's width, each followed by the activation (MobileNet v1 without
batch normalisation, like the other bodies). Same settings as ``conv``, so a config swaps kinds in one line.
"""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from ..errors import ModelConfigError
from ..layers import activation, conv2d
from ..receptive_field import Path
from .base import BODIES, Body
from .parts import same_length


def depthwise_conv2d(channels: int, kernel: int, stride: int) -> nn.Conv2d:
    """``kernel x kernel`` convolution of each channel on its own, 'same' padding (odd kernels only)."""
    if kernel < 1 or kernel % 2 == 0:
        raise ModelConfigError(f"kernel sizes must be odd and positive, got {kernel}")
    if stride < 1:
        raise ModelConfigError(f"strides must be positive, got {stride}")
    return nn.Conv2d(channels, channels, kernel, stride=stride, padding=(kernel - 1) // 2, groups=channels)


@BODIES.register("separable")
class SeparableStack(Body):
    """Per layer ``depthwise(k, s) -> activation -> pointwise(1x1) -> activation``; settings ``channels`` (the
    pointwise widths), ``kernels``, ``strides``. Both convolutions of a layer count in ``num_convs`` and
    ``path`` (the pointwise one as ``(1, 1)``, which widens no receptive field)."""

    def __init__(
        self,
        in_channels: int,
        channels: Sequence[int],
        kernels: Sequence[int],
        strides: Sequence[int],
        activation_name: str = "relu",
    ) -> None:
        super().__init__()
        same_length("separable block", channels=channels, kernels=kernels, strides=strides)
        layers: list[nn.Module] = []
        path: Path = []
        width = in_channels
        for out, kernel, stride in zip(channels, kernels, strides):
            layers += [depthwise_conv2d(width, int(kernel), int(stride)), activation(activation_name)]
            layers += [conv2d(width, int(out), 1, 1), activation(activation_name)]
            path += [(int(kernel), int(stride)), (1, 1)]
            width = int(out)
        self.layers = nn.Sequential(*layers)
        self.in_channels, self.out_channels, self.path = in_channels, width, path
        self.num_convs = len(path)

    def forward(self, x: Tensor) -> Tensor:
        return self.layers(x)
