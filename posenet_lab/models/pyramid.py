"""Image pyramids and the feature pyramid extractor.

An image at pyramid scale ``s`` (1, 2, 4, ...) has ``1/s`` of the width and height of the input. The paper
compares two ways down: bilinear interpolation (``align_corners=True``, as its code) and average pooling.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch.nn.functional as F
from torch import Tensor, nn

from .bodies import ConvStack
from .errors import ModelConfigError
from .receptive_field import Path

DOWNSAMPLING = ("bilinear", "avgpool")


def check_scale(scale: int, image_hw: tuple[int, int], where: str) -> None:
    """A pyramid scale must be a power of two that divides the image size."""
    if scale < 1 or scale & (scale - 1):
        raise ModelConfigError(f"{where}.scale={scale} must be a power of two (1, 2, 4, 8, ...)")
    height, width = image_hw
    if height % scale or width % scale:
        raise ModelConfigError(
            f"{where}.scale={scale} is deeper than the image allows: {height}x{width} is not divisible by {scale}"
        )


def downsample(x: Tensor, scale: int, mode: str) -> Tensor:
    """``(B, C, H, W)`` -> ``(B, C, H / scale, W / scale)`` by bilinear interpolation or average pooling."""
    if scale == 1:
        return x
    if mode == "avgpool":
        return F.avg_pool2d(x, scale)
    height, width = x.shape[-2:]
    return F.interpolate(x, size=(height // scale, width // scale), mode="bilinear", align_corners=True)


class FeaturePyramid(nn.Module):
    """One convolutional extractor applied to each image; returns the feature map after every layer.

    Level ``l`` (1-based) is the output of the first ``l`` layers: ``(B, channels[l-1], H / s_l, W / s_l)``
    with ``s_l`` the product of the first ``l`` strides.
    """

    def __init__(
        self, channels: Sequence[int], kernels: Sequence[int], strides: Sequence[int], activation: str = "relu"
    ) -> None:
        super().__init__()
        self.stack = ConvStack(1, channels, kernels, strides, activation)
        self.channels = [int(c) for c in channels]
        self.path: Path = self.stack.path
        self.num_convs = self.stack.num_convs

    @property
    def num_levels(self) -> int:
        return len(self.channels)

    def strides_to(self, level: int) -> int:
        stride = 1
        for _, s in self.path[:level]:
            stride *= s
        return stride

    def forward(self, x: Tensor) -> list[Tensor]:
        levels = []
        for layer in self.stack.layers:
            x = layer(x)
            if not isinstance(layer, nn.Conv2d):
                levels.append(x)
        return levels
