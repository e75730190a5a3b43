"""Regression heads (``model.blocks[k].head``): the block's last layer, mapping its feature map to the prediction.

A head is built as ``Head(in_channels, in_hw, out_features)`` and exposes ``path`` and ``num_convs`` as bodies
do; each registers itself in :data:`HEADS`.
"""

from __future__ import annotations

from torch import Tensor, nn

from posenet_lab.registry import Registry

from .receptive_field import Path

HEADS: Registry[type[nn.Module]] = Registry("block head", setting="model.blocks[k].head")


@HEADS.register("fc")
class FCHead(nn.Module):
    """Flatten ``(B, C, h, w)`` and regress ``(B, out)`` with one fully connected layer (the paper's blocks)."""

    def __init__(self, in_channels: int, in_hw: tuple[int, int], out_features: int) -> None:
        super().__init__()
        self.fc = nn.Linear(in_channels * in_hw[0] * in_hw[1], out_features)
        self.path: Path = []
        self.num_convs = 0

    def forward(self, x: Tensor) -> Tensor:
        return self.fc(x.flatten(1))


@HEADS.register("mean")
class MeanHead(nn.Module):
    """SfMLearner's pose head: a 1x1 convolution to ``out`` channels averaged over the feature map.

    Equal to a fully connected layer on the spatially averaged features; it counts as a convolution layer.
    """

    def __init__(self, in_channels: int, in_hw: tuple[int, int], out_features: int) -> None:
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_features, 1)
        self.path: Path = [(1, 1)]
        self.num_convs = 1

    def forward(self, x: Tensor) -> Tensor:
        return self.conv(x).mean(dim=(2, 3))
