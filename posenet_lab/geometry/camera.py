"""Pinhole intrinsics and the pixel <-> normalized coordinate change of a homography."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from .homography import inverse_3x3

IMAGE_HEIGHT = 224
IMAGE_WIDTH = 320


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an undistorted ``width x height`` camera (pixel centres at integer coordinates).

    The default is the paper's camera: 320 x 224, 90° horizontal field of view,
    ``fx = fy = cx = (W - 1) / 2 = 159.5``, ``cy = (H - 1) / 2 = 111.5``.

    Args:
        fx, fy: focal lengths in pixels (positive).
        cx, cy: principal point in pixels, within 5 % of the image centre ``((W - 1) / 2, (H - 1) / 2)`` (a point
            further off is refused as intrinsics written for another image size: ``ValueError``).
        width, height: image size in pixels (at least 2).

    Example:
        >>> camera = Intrinsics()
        >>> camera.fx, camera.cx, camera.cy, camera.width, camera.height
        (159.5, 159.5, 111.5, 320, 224)
        >>> Intrinsics(width=64, height=48)
        Traceback (most recent call last):
            ...
        ValueError: intrinsics.cx=159.5 does not match the image size 64x48: expected within 5% ...
    """

    fx: float = (IMAGE_WIDTH - 1) / 2
    fy: float = (IMAGE_WIDTH - 1) / 2
    cx: float = (IMAGE_WIDTH - 1) / 2
    cy: float = (IMAGE_HEIGHT - 1) / 2
    width: int = IMAGE_WIDTH
    height: int = IMAGE_HEIGHT

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            if int(getattr(self, name)) < 2:
                raise ValueError(f"intrinsics.{name} must be at least 2 pixels, got {getattr(self, name)}")
        for name in ("fx", "fy"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"intrinsics.{name} must be positive, got {getattr(self, name)}")
        # The networks need identical intrinsics in training and use: a principal point far from the centre
        # almost always means intrinsics written for another image size.
        for name, size in (("cx", self.width), ("cy", self.height)):
            centre = (size - 1) / 2
            value = float(getattr(self, name))
            if abs(value - centre) > 0.05 * size:
                raise ValueError(
                    f"intrinsics.{name}={value} does not match the image size {self.width}x{self.height}: "
                    f"expected within 5% of the image centre {centre}"
                )

    def matrix(self, dtype: torch.dtype = torch.float64, device: torch.device | str | None = None) -> Tensor:
        """The camera matrix ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``.

        Args:
            dtype: dtype of the matrix.
            device: device of the matrix.

        Returns:
            ``(3, 3)`` camera matrix ``K``.

        Example:
            >>> Intrinsics(fx=31.5, fy=31.5, cx=31.5, cy=23.5, width=64, height=48).matrix().tolist()
            [[31.5, 0.0, 31.5], [0.0, 31.5, 23.5], [0.0, 0.0, 1.0]]
        """
        return torch.tensor(
            [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]], dtype=dtype, device=device
        )


def pixel_homography(norm_H: Tensor, K_dst: Tensor, K_src: Tensor | None = None) -> Tensor:
    """Express a normalized-coordinate homography in pixels: ``K_dst @ norm_H @ K_src⁻¹``.

    Args:
        norm_H: ``(..., 3, 3)`` homography between normalized coordinates, e.g. ``cam2_H_cam1``.
        K_dst: ``(3, 3)`` or ``(..., 3, 3)`` intrinsics of the frame ``norm_H`` maps to.
        K_src: intrinsics of the frame it maps from (defaults to ``K_dst``).

    Returns:
        ``(..., 3, 3)`` pixel homography, e.g. ``cam2_Hpix_cam1``: pixel ``[u, v, 1]`` of image 1 -> image 2.

    Example:
        >>> K = Intrinsics().matrix()
        >>> norm_H = torch.eye(3, dtype=torch.float64)
        >>> norm_H[0, 2] = 0.1  # a shift of 0.1 in normalized x: 0.1 fx = 15.95 pixels
        >>> pixel_homography(norm_H, K).round(decimals=4).tolist()
        [[1.0, 0.0, 15.95], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    K_src = K_dst if K_src is None else K_src
    return K_dst.to(norm_H) @ norm_H @ inverse_3x3(K_src.to(norm_H))


def intrinsics_at_stride(K: Tensor, stride: int) -> Tensor:
    """Intrinsics of a feature map made by padded convolutions with a total ``stride``.

    A convolution with odd kernel ``k``, padding ``(k - 1) // 2`` and stride ``s`` centres output pixel ``j`` on
    input pixel ``s * j``, so the feature map's camera matrix is ``diag(1/s, 1/s, 1) @ K``.

    Args:
        K: ``(..., 3, 3)`` intrinsics of the full-resolution image.
        stride: total stride of the feature map (a positive integer).

    Returns:
        ``(..., 3, 3)`` intrinsics of the feature map.

    Example:
        >>> intrinsics_at_stride(Intrinsics().matrix(), 4).tolist()  # the 80 x 56 map of a 320 x 224 image
        [[39.875, 0.0, 39.875], [0.0, 39.875, 27.875], [0.0, 0.0, 1.0]]
    """
    if int(stride) != stride or stride < 1:
        raise ValueError(f"stride must be a positive integer, got {stride}")
    scale = torch.tensor([1.0 / stride, 1.0 / stride, 1.0], dtype=K.dtype, device=K.device)
    return scale[:, None] * K
