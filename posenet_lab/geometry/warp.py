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
    """Homogeneous coordinates ``[u, v, 1]`` of every pixel of a ``height x width`` image.

    Args:
        height, width: image size in pixels.
        dtype, device: of the result.

    Returns:
        ``(H * W, 3)`` ``[u, v, 1]`` in row-major order (row ``v``, column ``u``).

    Example:
        >>> pixel_grid(2, 3).tolist()
        [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0], [2.0, 1.0, 1.0]]
    """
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
        height, width: destination image size in pixels.

    Returns:
        ``(B, H, W, 3)`` homogeneous source coordinates ``(x, y, w)`` before the perspective division.

    Example:
        >>> zoom_and_shift = torch.tensor([[[2.0, 0.0, 1.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]])
        >>> transform_pixels(zoom_and_shift, 2, 3)[0, 1].tolist()  # row v = 1
        [[1.0, 2.0, 1.0], [3.0, 2.0, 1.0], [5.0, 2.0, 1.0]]
    """
    grid = pixel_grid(height, width, dtype=src_H_dst.dtype, device=src_H_dst.device)
    points = grid @ src_H_dst.transpose(-1, -2)
    return points.reshape(src_H_dst.shape[0], height, width, 3)


def _grid_points(grid_H_dst: Tensor, height: int, width: int, eps: float) -> tuple[Tensor, Tensor]:
    """``grid (B, 2, H, W)`` = ``(x, y) / w`` and ``inv_w (B, H, W)`` for ``(x, y, w) = grid_H_dst @ [u, v, 1]``.

    A homography's rows are affine in ``u`` and ``v``, so every pixel's ``(x, y, w)`` is a column term plus a row
    term: one broadcast addition into planes (a ``(B, HW, 3) @ (3, 3)`` batched product is about 7x slower on a
    CPU, and interleaved ``(..., 3)`` layouts about 4x). Behind the camera (``w <= eps``) the division by ``eps``
    throws the sample far outside, where it reads zeros.
    """
    u = torch.arange(width, dtype=grid_H_dst.dtype, device=grid_H_dst.device)
    v = torch.arange(height, dtype=grid_H_dst.dtype, device=grid_H_dst.device)
    column_terms = grid_H_dst[:, :, 0:1] * u  # (B, 3, W)
    row_terms = grid_H_dst[:, :, 1:2] * v + grid_H_dst[:, :, 2:3]  # (B, 3, H)
    points = row_terms[:, :, :, None] + column_terms[:, :, None, :]  # (B, 3, H, W)
    inv_w = points[:, 2].clamp_min(eps).reciprocal()
    return points[:, :2] * inv_w[:, None], inv_w


class _SamplingGrid(torch.autograd.Function):
    """:func:`_grid_points` with a hand-written backward.

    Autograd's own backward of the division makes about a dozen passes over ``(B, H, W)`` tensors; this one makes
    three passes and four sums: for ``g = (x, y) / w`` and ``D = (dL/dg_x / w, dL/dg_y / w, -(dL/dg) . g / w)``,
    ``dL/dG_row_r = sum_p D_r(p) [u, v, 1]``, whose ``u`` and ``v`` sums are a column sum and a row sum of ``D_r``.
    Where ``w <= eps`` the sample reads zeros and no gradient flows (``1/w`` is clamped).
    """

    @staticmethod
    def forward(grid_H_dst: Tensor, height: int, width: int, eps: float) -> tuple[Tensor, Tensor]:
        return _grid_points(grid_H_dst, height, width, eps)

    @staticmethod
    def setup_context(ctx, inputs, output) -> None:
        grid, inv_w = output
        ctx.save_for_backward(grid, inv_w)
        ctx.mark_non_differentiable(inv_w)
        ctx.set_materialize_grads(False)

    @staticmethod
    def backward(ctx, grad_grid: Tensor | None, _grad_inv_w: None):
        if grad_grid is None:
            return None, None, None, None
        grid, inv_w = ctx.saved_tensors
        # grid_sample's backward gives the gradient interleaved, (B, H, W, 2), which reaches here as a permuted view
        # of planes: elementwise passes over that layout are strided (about 1.6x slower); one copy makes planes.
        scaled = grad_grid.contiguous() * inv_w[:, None]  # (B, 2, H, W): D of the first two rows
        minus_along_w = torch.addcmul(scaled[:, 0] * grid[:, 0], scaled[:, 1], grid[:, 1])  # (B, H, W): -D_2
        height, width = grid.shape[-2:]
        u = torch.arange(width, dtype=grid.dtype, device=grid.device)
        v = torch.arange(height, dtype=grid.dtype, device=grid.device)
        xy_by_column, xy_by_row = scaled.sum(dim=2), scaled.sum(dim=3)  # (B, 2, W), (B, 2, H)
        w_by_column, w_by_row = minus_along_w.sum(dim=1), minus_along_w.sum(dim=2)  # (B, W), (B, H)
        grad_xy = torch.stack([xy_by_column @ u, xy_by_row @ v, xy_by_column.sum(dim=-1)], dim=-1)  # (B, 2, 3)
        grad_w = -torch.stack([w_by_column @ u, w_by_row @ v, w_by_column.sum(dim=-1)], dim=-1)  # (B, 3)
        return torch.cat([grad_xy, grad_w.unsqueeze(1)], dim=1), None, None, None


def _sampling_grid(grid_H_dst: Tensor, height: int, width: int, eps: float) -> tuple[Tensor, Tensor]:
    """``(B, 3, 3)`` homography to normalized sampling coordinates -> ``grid (B, 2, H, W)``, ``inv_w (B, H, W)``."""
    exporting = torch.jit.is_tracing() or torch.compiler.is_compiling()
    if torch.is_grad_enabled() and grid_H_dst.requires_grad and not exporting:
        return _SamplingGrid.apply(grid_H_dst, height, width, eps)
    return _grid_points(grid_H_dst, height, width, eps)


def warp_by_homography(
    src: Tensor,
    src_H_dst: Tensor,
    out_hw: tuple[int, int] | None = None,
    eps: float = 1e-8,
    with_valid: bool = True,
) -> tuple[Tensor, Tensor | None]:
    """Resample ``src`` into the destination frame: output pixel ``p`` takes ``src`` at ``src_H_dst @ p``.

    Bilinear, ``align_corners=True``, zeros outside. For an image pair, ``src`` is image 2 and ``src_H_dst``
    is ``cam2_Hpix_cam1``: the result is image 2 seen from camera 1.

    Args:
        src: ``(B, C, H_src, W_src)`` images or feature maps (``src.expand(B, ...)`` one image for many warps).
        src_H_dst: ``(B, 3, 3)`` pixel homography from destination pixels to source pixels.
        out_hw: destination size ``(H, W)``; defaults to the source size.
        eps: smallest homogeneous ``w`` of a sample in front of the camera.
        with_valid: compute the validity mask (``None`` is returned in its place otherwise).

    Returns:
        ``warped (B, C, H, W)`` and ``valid (B, 1, H, W)``: 1 where the sample point lies in front of the camera
        and inside the source image, 0 elsewhere (mask these pixels out of photometric losses).

    Example:
        >>> src = torch.arange(8.0, dtype=torch.float64).reshape(1, 1, 2, 4)
        >>> one_right = torch.tensor([[[1.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]], dtype=torch.float64)
        >>> warped, valid = warp_by_homography(src, one_right)  # pixel u samples src at u + 1
        >>> warped.round(decimals=4).tolist(), valid.tolist()
        ([[[[1.0, 2.0, 3.0, 0.0], [5.0, 6.0, 7.0, 0.0]]]], [[[[1.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 0.0]]]])
    """
    if src.dim() != 4:
        raise ValueError(f"src must have shape (B, C, H, W), got {tuple(src.shape)}")
    if src_H_dst.dim() != 3 or src_H_dst.shape[-2:] != (3, 3):
        raise ValueError(f"src_H_dst must have shape (B, 3, 3), got {tuple(src_H_dst.shape)}")
    height_src, width_src = src.shape[-2:]
    height, width = out_hw if out_hw is not None else (height_src, width_src)
    if not torch.jit.is_tracing():  # sizes are tensors in a TorchScript trace
        torch._check(src.shape[0] == src_H_dst.shape[0], lambda: "src and src_H_dst must have the same batch size")
    # Fold grid_sample's normalisation (column u -> 2 u / (W - 1) - 1) into the homography: one batched product
    # gives the sampling grid up to the perspective division.
    # The geometry is at least float32: a bf16 feature map (bf16 autocast) is sampled at float32 points, in float32,
    # and comes back in bf16. A bf16 grid puts samples up to 0.15 px off on an 80-pixel-wide map (8-bit mantissa);
    # torch's CPU grid_sample also misreads bf16 channels-last input (NaN with two threads; test_geometry.py).
    geometry_dtype = torch.promote_types(src.dtype, torch.float32)
    to_grid = torch.tensor(
        [[2.0 / (width_src - 1), 0.0, -1.0], [0.0, 2.0 / (height_src - 1), -1.0], [0.0, 0.0, 1.0]],
        dtype=geometry_dtype,
        device=src.device,
    )
    grid_H_dst = to_grid @ src_H_dst.to(geometry_dtype)
    grid, inv_w = _sampling_grid(grid_H_dst, height, width, eps)  # planes (B, 2, H, W): grid_sample reads any strides
    warped = F.grid_sample(src.to(geometry_dtype), grid.permute(0, 2, 3, 1), mode="bilinear", padding_mode="zeros",
                           align_corners=True).to(src.dtype)
    if not with_valid:
        return warped, None
    with torch.no_grad():
        # in front of the camera (w > eps, i.e. 1/w < 1/eps) and inside the source image
        behind = torch.tensor(eps, dtype=inv_w.dtype, device=inv_w.device).reciprocal()  # 1/w where w <= eps
        inside = (grid.abs().amax(dim=1) <= 1.0) & (inv_w < behind)
    return warped, inside.unsqueeze(1).to(src.dtype)


def motion_flow(dst_H_src: Tensor, height: int, width: int) -> Tensor:
    """Displacement of every pixel of a ``height x width`` image under a pixel homography.

    Args:
        dst_H_src: ``(B, 3, 3)`` pixel homography, e.g. from an image's exposure start to its exposure end.
        height, width: image size in pixels.

    Returns:
        ``(B, H, W, 2)`` flow ``(du, dv)`` in pixels.

    Example:
        >>> zoom_2x = torch.tensor([[[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]])
        >>> motion_flow(zoom_2x, 2, 3)[0, 1].tolist()  # row v = 1: each pixel moves by (u, v)
        [[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]]
    """
    xyw = transform_pixels(dst_H_src, height, width)
    grid = pixel_grid(height, width, dtype=dst_H_src.dtype, device=dst_H_src.device).reshape(height, width, 3)
    return xyw[..., :2] / xyw[..., 2:3] - grid[..., :2]
