"""Convolution layers, activations and the paper's weight initialisation."""

from __future__ import annotations

import contextlib
import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn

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


# A strided convolution of at most this many input channels times stride² trains through space-to-depth (below).
SPACE_TO_DEPTH_MAX_CHANNELS = 32
_space_to_depth = {"enabled": True}


@contextlib.contextmanager
def space_to_depth_training(enabled: bool):
    """Turn the space-to-depth training pass of :class:`Conv2d` on or off (benchmarks compare the two)."""
    before = _space_to_depth["enabled"]
    _space_to_depth["enabled"] = bool(enabled)
    try:
        yield
    finally:
        _space_to_depth["enabled"] = before


def space_to_depth_conv2d(x: Tensor, weight: Tensor, bias: Tensor | None, stride: int, padding: int) -> Tensor:
    """``F.conv2d(x, weight, bias, stride, padding)`` computed as a stride-1 convolution of the space-to-depth
    rearranged input.

    With ``k' = stride * ceil(k / stride)``, the kernel zero-padded to ``k' x k'`` and the padded input cut into
    ``stride x stride`` cells (``pixel_unshuffle``), output pixel ``(i, j)`` is a ``k'/stride`` square convolution of
    ``C * stride²`` channels at ``(i, j)``: the same sums, in another order. Its backward passes are ordinary
    convolutions of many channels, which oneDNN runs faster than the weight gradient of a strided convolution of
    one or two channels, the first layer on full-resolution images (7x7, stride 4, batch 32 of 224x320 on an AVX2
    CPU, forward and backward: one channel 78 -> 34 ms, two channels with the input's gradient 94 -> 69 ms).
    """
    out_ch, in_ch, k, _ = weight.shape
    cells = math.ceil(k / stride)
    height, width = x.shape[-2:]
    out_h = (height + 2 * padding - k) // stride + 1
    out_w = (width + 2 * padding - k) // stride + 1
    rows, cols = (out_h - 1 + cells) * stride, (out_w - 1 + cells) * stride  # the padded input's cells
    x = F.pad(x, (padding, cols - width - padding, padding, rows - height - padding))
    padded = F.pad(weight, (0, cells * stride - k, 0, cells * stride - k))
    # weight[o, c, a * stride + di, b * stride + dj] -> cell weight[o, (c, di, dj), a, b], pixel_unshuffle's order
    cell_weight = padded.view(out_ch, in_ch, cells, stride, cells, stride).permute(0, 1, 3, 5, 2, 4)
    cell_weight = cell_weight.reshape(out_ch, in_ch * stride * stride, cells, cells)
    return F.conv2d(F.pixel_unshuffle(x, stride), cell_weight, bias)


def _exporting() -> bool:
    return torch.jit.is_tracing() or torch.jit.is_scripting() or torch.onnx.is_in_onnx_export()


class Conv2d(nn.Conv2d):
    """``nn.Conv2d`` (same parameters, same function) whose training pass, for a strided convolution of few input
    channels, runs as :func:`space_to_depth_conv2d`; inference and export run the plain convolution."""

    def forward(self, x: Tensor) -> Tensor:
        stride = self.stride[0]
        if (
            _space_to_depth["enabled"]
            and self.training
            and torch.is_grad_enabled()
            and stride > 1
            and self.in_channels * stride * stride <= SPACE_TO_DEPTH_MAX_CHANNELS
            and self._square_and_plain()
            and not _exporting()
        ):
            return space_to_depth_conv2d(x, self.weight, self.bias, stride, self.padding[0])
        return super().forward(x)

    def _square_and_plain(self) -> bool:
        """Square kernel, stride and integer padding, no dilation or groups, zero padding: what
        :func:`space_to_depth_conv2d` computes."""
        return (
            self.kernel_size[0] == self.kernel_size[1]
            and self.stride[0] == self.stride[1]
            and isinstance(self.padding, tuple)
            and self.padding[0] == self.padding[1]
            and self.dilation == (1, 1)
            and self.groups == 1
            and self.padding_mode == "zeros"
        )


def conv2d(in_channels: int, out_channels: int, kernel: int, stride: int) -> nn.Conv2d:
    """Convolution with 'same' padding ``(kernel - 1) // 2`` (odd kernels only)."""
    if kernel < 1 or kernel % 2 == 0:
        raise ModelConfigError(f"kernel sizes must be odd and positive, got {kernel}")
    if stride < 1:
        raise ModelConfigError(f"strides must be positive, got {stride}")
    if in_channels < 1 or out_channels < 1:
        raise ModelConfigError(f"channel widths must be positive, got {in_channels} -> {out_channels}")
    return Conv2d(in_channels, out_channels, kernel, stride=stride, padding=(kernel - 1) // 2)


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
