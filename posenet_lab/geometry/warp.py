"""Pixel grids and homography warping with ``grid_sample(align_corners=True)``.

Pixel ``(u, v)`` has its centre at integer coordinates, ``u`` to the right (columns), ``v`` down (rows). With
``align_corners=True`` the normalized sampling coordinate of column ``u`` in an image of width ``W`` is
``2 u / (W - 1) - 1``. The grids are built by hand (no ``affine_grid``) so that the warp exports to ONNX.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def pixel_grid(height: int, width: int, dtype: torch.dtype = torch.float32, device=None) -> Tensor:
    """``(H * W, 3)`` homogeneous pixel coordinates ``[u, v, 1]`` in row-major order (row ``v``, column ``u``)."""
    v, u = torch.meshgrid(
        torch.arange(height, dtype=dtype, device=device),
        torch.arange(width, dtype=dtype, device=device),
        indexing="ij",
    )
    return torch.stack([u, v, torch.ones_like(u)], dim=-1).reshape(-1, 3)


def transform_pixels(src_H_dst: Tensor, height: int, width: int) -> Tensor:
    """Map every pixel of a ``height x width`` destination image through a pixel homography.

    Args:
        src_H_dst: ``(B, 3, 3)`` pixel homography from destination to source pixels.

    Returns:
        ``(B, H, W, 3)`` homogeneous source coordinates ``(x, y, w)`` before the perspective division.
    """
    grid = pixel_grid(height, width, dtype=src_H_dst.dtype, device=src_H_dst.device)
    points = grid @ src_H_dst.transpose(-1, -2)
    return points.reshape(src_H_dst.shape[0], height, width, 3)


def _grid_points(grid_H_dst: Tensor, dst_pixels: Tensor, eps: float) -> tuple[Tensor, Tensor, Tensor]:
    points = dst_pixels @ grid_H_dst.transpose(-1, -2)  # (B, HW, 3)
    w = points[..., 2:]
    # Behind the camera (w <= eps) the division by eps throws the sample far outside, where it reads zeros.
    inv_w = w.clamp_min(eps).reciprocal()
    return points[..., :2] * inv_w, w, inv_w


class _SamplingGrid(torch.autograd.Function):
    """The perspective division of :func:`_grid_points` with a hand-written backward.

    Autograd's own backward of the division makes about a dozen passes over ``(B, HW)`` tensors; this one
    makes four and one matrix product: for ``g = (x, y) / w``, ``dL/dG_row0 = sum_p (dL/dg_x / w) p``,
    ``dL/dG_row1 = sum_p (dL/dg_y / w) p`` and ``dL/dG_row2 = -sum_p ((dL/dg) . g / w) p``.
    """

    @staticmethod
    def forward(grid_H_dst: Tensor, dst_pixels: Tensor, eps: float) -> tuple[Tensor, Tensor]:
        grid, w, _ = _grid_points(grid_H_dst, dst_pixels, eps)
        return grid, w

    @staticmethod
    def setup_context(ctx, inputs, output) -> None:
        _, dst_pixels, eps = inputs
        grid, w = output
        ctx.save_for_backward(dst_pixels, grid, w)
        ctx.eps = eps

    @staticmethod
    def backward(ctx, grad_grid: Tensor, grad_w: Tensor | None):
        dst_pixels, grid, w = ctx.saved_tensors
        scaled = grad_grid / w.clamp_min(ctx.eps)  # (B, HW, 2)
        along_w = -(scaled * grid).sum(dim=-1, keepdim=True)  # (B, HW, 1)
        if grad_w is not None:
            along_w = along_w + grad_w
        grad_xy_rows = scaled.transpose(-1, -2) @ dst_pixels  # (B, 2, 3)
        grad_w_row = along_w.transpose(-1, -2) @ dst_pixels  # (B, 1, 3)
        return torch.cat([grad_xy_rows, grad_w_row], dim=-2), None, None


def _sampling_grid(grid_H_dst: Tensor, dst_pixels: Tensor, eps: float) -> tuple[Tensor, Tensor]:
    """``(B, 3, 3)`` homography to normalized sampling coordinates -> ``grid (B, HW, 2)``, ``w (B, HW, 1)``."""
    exporting = torch.jit.is_tracing() or torch.compiler.is_compiling()
    if torch.is_grad_enabled() and grid_H_dst.requires_grad and not exporting:
        return _SamplingGrid.apply(grid_H_dst, dst_pixels, eps)
    grid, w, _ = _grid_points(grid_H_dst, dst_pixels, eps)
    return grid, w


def warp_by_homography(
    src: Tensor,
    src_H_dst: Tensor,
    out_hw: tuple[int, int] | None = None,
    eps: float = 1e-8,
    dst_pixels: Tensor | None = None,
    with_valid: bool = True,
) -> tuple[Tensor, Tensor | None]:
    """Resample ``src`` into the destination frame: output pixel ``p`` takes ``src`` at ``src_H_dst @ p``.

    Bilinear, ``align_corners=True``, zeros outside. For an image pair, ``src`` is image 2 and ``src_H_dst``
    is ``cam2_Hpix_cam1``: the result is image 2 seen from camera 1.

    Args:
        src: ``(B, C, H_src, W_src)`` images or feature maps (``src.expand(B, ...)`` one image for many warps).
        src_H_dst: ``(B, 3, 3)`` pixel homography from destination pixels to source pixels.
        out_hw: destination size ``(H, W)``; defaults to the source size.
        dst_pixels: ``pixel_grid(H, W)`` of the destination, when the caller keeps one (saves rebuilding it).
        with_valid: compute the validity mask (``None`` is returned in its place otherwise).

    Returns:
        ``warped (B, C, H, W)`` and ``valid (B, 1, H, W)``: 1 where the sample point lies in front of the camera
        and inside the source image, 0 elsewhere (mask these pixels out of photometric losses).
    """
    if src.dim() != 4:
        raise ValueError(f"src must have shape (B, C, H, W), got {tuple(src.shape)}")
    if src_H_dst.dim() != 3 or src_H_dst.shape[-2:] != (3, 3):
        raise ValueError(f"src_H_dst must have shape (B, 3, 3), got {tuple(src_H_dst.shape)}")
    height_src, width_src = src.shape[-2:]
    height, width = out_hw if out_hw is not None else (height_src, width_src)
    if not torch.jit.is_tracing():  # sizes are tensors in a TorchScript trace
        torch._check(src.shape[0] == src_H_dst.shape[0], lambda: "src and src_H_dst must have the same batch size")
    if dst_pixels is None:
        dst_pixels = pixel_grid(height, width, dtype=src.dtype, device=src.device)
    # Fold grid_sample's normalisation (column u -> 2 u / (W - 1) - 1) into the homography: one batched product
    # gives the sampling grid up to the perspective division.
    to_grid = torch.tensor(
        [[2.0 / (width_src - 1), 0.0, -1.0], [0.0, 2.0 / (height_src - 1), -1.0], [0.0, 0.0, 1.0]],
        dtype=src.dtype,
        device=src.device,
    )
    grid_H_dst = to_grid @ src_H_dst.to(src.dtype)
    grid, w = _sampling_grid(grid_H_dst, dst_pixels.to(src.dtype), eps)
    grid = grid.reshape(src.shape[0], height, width, 2)
    warped = F.grid_sample(src, grid, mode="bilinear", padding_mode="zeros", align_corners=True)
    if not with_valid:
        return warped, None
    with torch.no_grad():
        inside = (grid.abs().amax(dim=-1) <= 1.0) & (w.reshape(src.shape[0], height, width) > eps)
    return warped, inside.unsqueeze(1).to(src.dtype)


def motion_flow(dst_H_src: Tensor, height: int, width: int) -> Tensor:
    """Displacement of every pixel of a ``height x width`` image under a pixel homography.

    Args:
        dst_H_src: ``(B, 3, 3)`` pixel homography, e.g. from an image's exposure start to its exposure end.

    Returns:
        ``(B, H, W, 2)`` flow ``(du, dv)`` in pixels.
    """
    xyw = transform_pixels(dst_H_src, height, width)
    grid = pixel_grid(height, width, dtype=dst_H_src.dtype, device=dst_H_src.device).reshape(height, width, 3)
    return xyw[..., :2] / xyw[..., 2:3] - grid[..., :2]
