"""Rendering a textured plane: where the texture goes and how a blurry image is integrated.

The texture lies on the plane ``z = 0`` with its columns along world x and its rows along world y:
texture pixel ``(a, b) = density * (X - X0, Y - Y0)``. A blurry image is the mean of the renders at its
integration steps; each render samples the texture at ``texture_H_plane @ plane_H_image @ [u, v, 1]``.
"""

from __future__ import annotations

import cv2
import numpy as np
import torch

from posenet_lab.geometry import camera_H_plane, inverse_3x3, transform_pixels, warp_by_homography

MARGIN_PX = 2.0  # texture pixels kept free around the footprint, for bilinear sampling


def plane_H_image(poses: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``(M, 6)`` pose rows -> ``(M, 3, 3)`` homographies from image pixels to plane coordinates ``[X, Y, 1]``."""
    image_H_plane = torch.as_tensor(K) @ camera_H_plane(torch.as_tensor(poses))
    return inverse_3x3(image_H_plane).numpy()


class HorizonInView(ValueError):
    """Some ray of some render meets the plane farther than the allowed angle from the nadir (or never)."""


def footprint(
    poses: np.ndarray, plane_H_img: np.ndarray, height: int, width: int, max_ray_angle_deg: float
) -> np.ndarray:
    """Bounding box ``[X_min, Y_min, X_max, Y_max]`` on the plane of every pixel seen from any of ``poses``.

    A homography maps the image rectangle onto a convex quadrilateral, so the corners bound the footprint.
    ``plane_H_img (M, 3, 3)`` are the poses' :func:`plane_H_image`.

    Raises:
        HorizonInView: a corner ray meets the plane more than ``max_ray_angle_deg`` from the nadir, or not at all.
    """
    corners = np.array([[0, 0, 1], [width - 1, 0, 1], [0, height - 1, 1], [width - 1, height - 1, 1]], float)
    points = np.einsum("mij,cj->mci", plane_H_img, corners)
    w = points[..., 2]
    if np.any(w <= 1e-9):
        raise HorizonInView("the horizon is in view")
    xy = points[..., :2] / w[..., None]
    ground_range = np.linalg.norm(xy - poses[:, None, 3:5], axis=-1)
    angle = np.degrees(np.arctan2(ground_range, np.abs(poses[:, None, 5])))
    if angle.max() > max_ray_angle_deg:
        raise HorizonInView(f"a ray meets the plane {angle.max():.1f} deg from the nadir")
    return np.concatenate([xy.reshape(-1, 2).min(0), xy.reshape(-1, 2).max(0)])


def required_texture_size(box: np.ndarray, density: float) -> tuple[int, int]:
    """``(height, width)`` in texture pixels that a footprint ``box`` needs at ``density`` px per metre."""
    width = int(np.ceil((box[2] - box[0]) * density + 2 * MARGIN_PX)) + 1
    height = int(np.ceil((box[3] - box[1]) * density + 2 * MARGIN_PX)) + 1
    return height, width


def fit_density(box: np.ndarray, density: float, max_texture_px: int) -> float:
    """Lower ``density`` so that the footprint needs at most ``max_texture_px`` texture pixels on a side."""
    extent = max(box[2] - box[0], box[3] - box[1])
    return min(density, (max_texture_px - 2 * MARGIN_PX - 2) / extent)


def place_texture(
    rng: np.random.Generator, texture: np.ndarray, box: np.ndarray, density: float, min_density: float
) -> tuple[np.ndarray, np.ndarray]:
    """Place ``texture`` under the footprint so that every sample falls on it (never a black border).

    The density (texture pixels per metre of plane) is lowered towards ``min_density`` when the texture is too
    small, and below that the texture is tiled by mirroring. The free margin is split at random.

    Returns:
        The (possibly tiled) texture and ``texture_H_plane (3, 3)``.
    """
    height, width = texture.shape
    need_h, need_w = required_texture_size(box, density)
    if need_h > height or need_w > width:
        fit = density * min((width - 1) / need_w, (height - 1) / need_h)
        density = max(fit, min_density)
        need_h, need_w = required_texture_size(box, density)
        if need_h > height or need_w > width:
            pad_h, pad_w = max(0, need_h - height), max(0, need_w - width)
            texture = cv2.copyMakeBorder(texture, 0, pad_h, 0, pad_w, cv2.BORDER_REFLECT_101)
            height, width = texture.shape
    slack_a = width - need_w
    slack_b = height - need_h
    a0 = MARGIN_PX + rng.uniform(0, slack_a)
    b0 = MARGIN_PX + rng.uniform(0, slack_b)
    texture_H_plane = np.array(
        [[density, 0.0, a0 - density * box[0]], [0.0, density, b0 - density * box[1]], [0.0, 0.0, 1.0]]
    )
    return texture, texture_H_plane


def render_cv2(texture: np.ndarray, tex_H_img: np.ndarray, height: int, width: int) -> np.ndarray:
    """Mean of the renders ``cv2.warpPerspective(texture, tex_H_img[m])``: ``(H, W)`` float32 grey levels."""
    acc = np.zeros((height, width), np.float32)
    render = np.empty((height, width), np.float32)
    for matrix in tex_H_img:
        cv2.warpPerspective(
            texture, matrix, (width, height), dst=render, flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        cv2.accumulate(render, acc)
    return acc / len(tex_H_img)


def render_torch(
    texture: np.ndarray, tex_H_img: np.ndarray, height: int, width: int, device: str = "cpu", batch: int = 100
) -> np.ndarray:
    """The same mean of renders with batched ``grid_sample`` (CPU or CUDA): ``(H, W)`` float32."""
    src = torch.as_tensor(texture, device=device)[None, None]
    H = torch.as_tensor(tex_H_img, dtype=torch.float32, device=device)
    acc = torch.zeros(height, width, device=device)
    for start in range(0, len(H), batch):
        H_batch = H[start : start + batch]
        warped, _ = warp_by_homography(src.expand(len(H_batch), -1, -1, -1), H_batch, (height, width))
        acc += warped.sum(dim=(0, 1))
    return (acc / len(H)).cpu().numpy()


def max_displacement_px(tex_H_img_start: np.ndarray, tex_H_img_end: np.ndarray, height: int, width: int) -> float:
    """Largest image-plane displacement (px) of the plane points seen at an exposure's start, by its end.

    Evaluated on a 9 x 9 grid of image points (the flow of a homography is smooth; its extremes lie near the
    border, which the grid contains).
    """
    end_H_start = np.linalg.inv(tex_H_img_end) @ tex_H_img_start
    step_h, step_w = (height - 1) / 8, (width - 1) / 8
    u, v = np.meshgrid(np.arange(9) * step_w, np.arange(9) * step_h)
    # transform_pixels works on the integer grid 0..8: rescale the homography instead of the points.
    scale = np.diag([step_w, step_h, 1.0])
    xyw = transform_pixels(torch.as_tensor(end_H_start @ scale)[None], 9, 9)[0].numpy()
    du = xyw[..., 0] / xyw[..., 2] - u
    dv = xyw[..., 1] / xyw[..., 2] - v
    return float(np.sqrt(du**2 + dv**2).max())


def to_uint8(image: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)
