"""Receptive field and output size of a chain of padded convolutions.

A *path* is the list of ``(kernel, stride)`` of the convolutions on the longest route from input to output.
"""

from __future__ import annotations

Path = list[tuple[int, int]]


def receptive_field(path: Path) -> int:
    """Receptive field in input pixels: ``1 + sum_i (k_i - 1) * prod_{j<i} s_j``."""
    field, jump = 1, 1
    for kernel, stride in path:
        field += (kernel - 1) * jump
        jump *= stride
    return field


def total_stride(path: Path) -> int:
    """Product of the strides along a path."""
    jump = 1
    for _, stride in path:
        jump *= stride
    return jump


def conv_output_size(size: int, kernel: int, stride: int) -> int:
    """Output length of a convolution with padding ``(kernel - 1) // 2`` over ``size`` input pixels."""
    padding = (kernel - 1) // 2
    return (size + 2 * padding - kernel) // stride + 1


def path_output_hw(path: Path, height: int, width: int) -> tuple[int, int]:
    """Feature-map size after every convolution of ``path``."""
    for kernel, stride in path:
        height, width = conv_output_size(height, kernel, stride), conv_output_size(width, kernel, stride)
    return height, width
