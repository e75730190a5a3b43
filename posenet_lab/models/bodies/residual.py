"""Block kind ``residual``: a pre-activation ResNet style body (He et al., 2016; paper Table I row 3)."""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from ..errors import ModelConfigError
from ..layers import activation
from .base import BODIES, Body
from .parts import PreActConv, preact_stem, same_length


class ResidualUnit(nn.Module):
    """Pre-activation residual unit: ``x + conv(act(conv(act(x))))`` at constant width."""

    def __init__(self, width: int, act: str) -> None:
        super().__init__()
        self.branch = nn.Sequential(PreActConv(width, width, 3, 1, act), PreActConv(width, width, 3, 1, act))

    def forward(self, x: Tensor) -> Tensor:
        return x + self.branch(x)


@BODIES.register("residual")
class ResidualStack(Body):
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
        same_length("residual block", widths=widths, units=units)
        self.stem, width, path = preact_stem(in_channels, stem_channels, stem_strides, stem_kernels, activation_name)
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
            layers.append(PreActConv(int(stage_width), next_width, 3, int(transition_stride), activation_name))
            path.append((3, int(transition_stride)))
        self.stages = nn.Sequential(*layers)
        self.act = activation(activation_name)
        self.in_channels, self.out_channels, self.path = in_channels, int(out_channels), path
        self.num_convs = len(path)

    def forward(self, x: Tensor) -> Tensor:
        return self.act(self.stages(self.stem(x)))
