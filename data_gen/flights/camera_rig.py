"""The flight's camera: its mount on the body, the floor it sees and how a blurry frame is rendered.

Mounts (``camera=down|tilted45``). The body frame is front-right-down; the camera frame has z along the optical
axis, x to the right of the image and y down it. ``down``: the optical axis is the body's down axis, the image's
right is the body's right and its top the body's front (``cam_R_body = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]``).
``tilted45``: the same camera turned 45° about its x axis (the body's right) towards the front, looking forward
and down like UZH-FPV's indoor-45° camera. The camera centre sits at ``mount.lever_arm_m`` in the body frame.

Floor. The plane ``z = 0`` carries one large texture: tiles of ``floor.tile_px`` drawn from data_gen's texture
sources (``textures=embedded``: scikit-image photographs and procedural textures) laid side by side, with
data_gen's mapping texture pixel ``(a, b) = density * (X - X0, Y - Y0)`` (``texture_H_plane``). It covers the
union of every frame's footprint plus ``floor.margin_m``. A Gaussian pyramid of it gives prefiltered copies for
views that see it from far away.

Frames. A frame is the mean of ``render.renders_per_exposure`` renders at the midpoints of equal slices of the
exposure (which is centred on the frame's timestamp). Pinhole cameras (``format=euroc``) render with data_gen's
own renderer (:func:`data_gen.render.render_cv2` or ``render_torch`` of ``texture_H_plane @ plane_H_image``), from
the pyramid level that matches the frame's scale at the image centre. Fisheye cameras (``format=uzh_fpv``) trace
every output pixel: its ray through the equidistant model (``cv2.fisheye.undistortPoints`` on the pixel grid, once)
meets the floor where the pose's plane-to-camera homography sends it, ``cv2.remap`` samples the texture there,
blending the two pyramid levels that match each pixel's own scale (near the horizon a pixel covers many texture
pixels). Rays more than ``render.max_ray_angle_deg`` from the nadir (walls, the horizon) read a constant grey.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from posenet_lab.geometry import camera_H_plane, euler_to_rotation, inverse_3x3, rotation_to_euler
from posenet_lab.sequences.sequence import CameraModel

from .. import render

CAMERA_TILTS_DEG = {"down": 0.0, "tilted45": 45.0}


# ---------------------------------------------------------------------------------------------------- mounts
def cam_R_body(camera: str) -> np.ndarray:
    """Rotation from the FRD body frame to the camera frame of a mount (see the module's docstring)."""
    alpha = np.radians(CAMERA_TILTS_DEG[camera])
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[0.0, 1.0, 0.0], [-c, 0.0, s], [s, 0.0, c]])


def cam_T_body(camera: str, lever_arm_m) -> np.ndarray:
    """``(4, 4)`` from the body (IMU) frame to the camera frame; the camera centre is ``lever_arm_m`` in the body."""
    R = cam_R_body(camera)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.asarray(lever_arm_m, dtype=np.float64)
    return T


def camera_poses(position: np.ndarray, world_R_body: np.ndarray, cam_T_imu: np.ndarray) -> np.ndarray:
    """``(N, 6)`` camera pose rows ``[roll, pitch, yaw, x, y, z]`` (``docs/conventions.md``) of body states."""
    cam_R_imu = cam_T_imu[:3, :3]
    imu_p_cam = -cam_R_imu.T @ cam_T_imu[:3, 3]
    cam_R_world = cam_R_imu @ world_R_body.transpose(0, 2, 1)
    centres = position + world_R_body @ imu_p_cam
    euler = rotation_to_euler(torch.as_tensor(cam_R_world)).numpy()
    return np.concatenate([euler, centres], axis=1)


def plane_H_camera(poses: np.ndarray) -> np.ndarray:
    """``(M, 3, 3)`` from the camera's normalized coordinates (rays ``[x, y, 1]``) to plane points ``[X, Y, 1]``."""
    return inverse_3x3(camera_H_plane(torch.as_tensor(poses))).numpy()


# ---------------------------------------------------------------------------------------------------- floor
@dataclass
class Floor:
    """The floor texture, its pyramid and ``texture_H_plane`` (plane metres -> level-0 texture pixels)."""

    pyramid: list[np.ndarray]  # float32 grey levels, level l halves level l - 1 (cv2.pyrDown)
    texture_H_plane: np.ndarray
    density: float              # texture pixels per metre at level 0
    box: np.ndarray             # [X_min, Y_min, X_max, Y_max] covered, metres
    tiles: list[str]            # texture source of each tile, row-major

    @property
    def image(self) -> np.ndarray:
        return self.pyramid[0]

    def level_H_plane(self, level: int) -> np.ndarray:
        """``texture_H_plane`` of pyramid level ``level`` (pyrDown keeps pixel ``i`` of level l at ``2 i`` of l-1)."""
        return np.diag([0.5 ** level, 0.5 ** level, 1.0]) @ self.texture_H_plane


def _square_tile(image: np.ndarray, tile_px: int, rng: np.random.Generator) -> np.ndarray:
    """A random square crop of ``image``, resized to ``tile_px`` (area-averaged when shrinking)."""
    h, w = image.shape
    side = min(h, w)
    top, left = int(rng.integers(0, h - side + 1)), int(rng.integers(0, w - side + 1))
    crop = np.ascontiguousarray(image[top:top + side, left:left + side], dtype=np.float32)
    if side == tile_px:
        return crop
    interpolation = cv2.INTER_AREA if side > tile_px else cv2.INTER_CUBIC
    return np.clip(cv2.resize(crop, (tile_px, tile_px), interpolation=interpolation), 0, 255)


def build_floor(source, rng: np.random.Generator, box: np.ndarray, density: float, tile_px: int) -> Floor:
    """Tile the floor ``box`` (metres) at ``density`` px/m with textures drawn from ``source``."""
    width = int(np.ceil((box[2] - box[0]) * density)) + 1
    height = int(np.ceil((box[3] - box[1]) * density)) + 1
    n_a, n_b = -(-width // tile_px), -(-height // tile_px)
    image = np.empty((n_b * tile_px, n_a * tile_px), np.float32)
    names = []
    for index in range(n_a * n_b):
        row, col = divmod(index, n_a)
        texture = source.draw(rng, index, 0, (tile_px, tile_px))
        names.append(texture.name)
        image[row * tile_px:(row + 1) * tile_px, col * tile_px:(col + 1) * tile_px] = \
            _square_tile(texture.image, tile_px, rng)
    image = np.ascontiguousarray(image[:height, :width])
    pyramid = [image]
    while min(pyramid[-1].shape) >= 16:
        pyramid.append(cv2.pyrDown(pyramid[-1], borderType=cv2.BORDER_REFLECT_101))
    texture_H_plane = np.array([[density, 0.0, -density * box[0]], [0.0, density, -density * box[1]],
                                [0.0, 0.0, 1.0]])
    return Floor(pyramid, texture_H_plane, float(density), np.asarray(box, dtype=np.float64), names)


def _scale_at(tex_H: np.ndarray, u: float, v: float) -> float:
    """Texture pixels per image pixel at image point ``(u, v)`` (geometric mean of the map's Jacobian)."""
    points = np.array([[u, v, 1.0], [u + 1, v, 1.0], [u, v + 1, 1.0]]) @ tex_H.T
    xy = points[:, :2] / points[:, 2:]
    jac = np.stack([xy[1] - xy[0], xy[2] - xy[0]], axis=1)
    return float(np.sqrt(abs(np.linalg.det(jac))))


# ---------------------------------------------------------------------------------------------------- pinhole
class PinholeRenderer:
    """Frames of an undistorted pinhole camera by data_gen's renderer (``renderer``: ``cv2`` or ``torch``)."""

    def __init__(self, K: np.ndarray, width: int, height: int, renderer: str = "cv2", device: str = "cpu",
                 floor: Floor | None = None) -> None:
        self.floor, self.K, self.width, self.height = floor, np.asarray(K, dtype=np.float64), width, height
        self.renderer, self.device = renderer, device

    def footprint(self, poses: np.ndarray, max_ray_angle_deg: float) -> np.ndarray:
        """Bounding box on the floor of everything seen from ``poses`` (raises ``render.HorizonInView``)."""
        plane_H_img = render.plane_H_image(poses, self.K)
        return render.footprint(poses, plane_H_img, self.height, self.width, max_ray_angle_deg)

    def level(self, pose: np.ndarray) -> int:
        tex_H_img = self.floor.texture_H_plane @ render.plane_H_image(pose[None], self.K)[0]
        scale = _scale_at(tex_H_img, (self.width - 1) / 2, (self.height - 1) / 2)
        return int(np.clip(np.floor(np.log2(max(scale, 1e-9)) + 0.5), 0, len(self.floor.pyramid) - 1))

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        """Mean of the renders at ``poses (M, 6)``: ``(H, W)`` float32 grey levels."""
        level = self.level(poses[len(poses) // 2])
        tex_H_img = self.floor.level_H_plane(level) @ render.plane_H_image(poses, self.K)
        texture = self.floor.pyramid[level]
        if self.renderer == "torch":
            return render.render_torch(texture, tex_H_img, self.height, self.width, self.device)
        return render.render_cv2(texture, tex_H_img, self.height, self.width)


# ---------------------------------------------------------------------------------------------------- fisheye
def fisheye_rays(camera: CameraModel) -> np.ndarray:
    """``(H, W, 2)`` normalized coordinates ``(x, y)`` (ray ``[x, y, 1]``) of every pixel of an equidistant camera,
    by ``cv2.fisheye.undistortPoints`` (to 1e-12 px when projected back)."""
    u, v = np.meshgrid(np.arange(camera.width, dtype=np.float64), np.arange(camera.height, dtype=np.float64))
    pixels = np.stack([u, v], axis=-1).reshape(-1, 1, 2)
    D = np.asarray(camera.coefficients, dtype=np.float64).reshape(4, 1)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-14)
    normalized = cv2.fisheye.undistortPoints(pixels, camera.matrix(), D, criteria=criteria)
    return normalized.reshape(camera.height, camera.width, 2)


class FisheyeRenderer:
    """Frames of an equidistant fisheye camera, every pixel's ray intersected with the floor."""

    def __init__(self, camera: CameraModel, max_ray_angle_deg: float, background: float | None = None,
                 floor: Floor | None = None) -> None:
        """``floor`` may be set later (:meth:`footprint` needs none); ``background``: the grey of rays beyond
        ``max_ray_angle_deg`` (``None``: the floor's mean)."""
        self.floor, self.camera = floor, camera
        rays = fisheye_rays(camera)
        self.x = np.ascontiguousarray(rays[..., 0], dtype=np.float64)
        self.y = np.ascontiguousarray(rays[..., 1], dtype=np.float64)
        self.norm = np.sqrt(self.x ** 2 + self.y ** 2 + 1.0)
        self._xy = np.ascontiguousarray(rays.reshape(-1, 1, 2), dtype=np.float32)
        self.cos_max = float(np.cos(np.radians(max_ray_angle_deg)))
        self._background = background
        # A sparse grid of rays (every 8th pixel and the border) for footprints.
        rows = np.unique(np.r_[np.arange(0, camera.height, 8), camera.height - 1])
        cols = np.unique(np.r_[np.arange(0, camera.width, 8), camera.width - 1])
        self._sparse = (rows, cols)

    def _down_cosine(self, pose: np.ndarray, x: np.ndarray, y: np.ndarray, norm: np.ndarray) -> np.ndarray:
        """Cosine of each ray's angle from the nadir (world +z) for camera pose ``pose``."""
        cam_R_world = euler_to_rotation(torch.as_tensor(pose[:3])).numpy()
        down = cam_R_world[:, 2]  # the world's down axis in the camera frame
        return (down[0] * x + down[1] * y + down[2]) / norm

    def footprint(self, poses: np.ndarray) -> np.ndarray:
        """Bounding box ``[X_min, Y_min, X_max, Y_max]`` of the floor points of every ray within the ray-angle
        limit, over ``poses`` (sparse pixel grid; the caller adds a margin)."""
        rows, cols = self._sparse
        x, y, norm = (a[np.ix_(rows, cols)] for a in (self.x, self.y, self.norm))
        rays = np.stack([x, y, np.ones_like(x)], axis=-1).reshape(-1, 3)
        boxes = []
        for pose, H in zip(poses, plane_H_camera(poses)):
            keep = self._down_cosine(pose, x, y, norm).reshape(-1) >= self.cos_max
            points = rays[keep] @ H.T
            xy = np.concatenate([points[:, :2] / points[:, 2:], pose[None, 3:5]])
            boxes.append(np.r_[xy.min(0), xy.max(0)])
        boxes = np.asarray(boxes)
        return np.r_[boxes[:, :2].min(0), boxes[:, 2:].max(0)]

    def _texture_map(self, H: np.ndarray) -> np.ndarray:
        """``(H, W, 2)`` float32 level-0 texture coordinates ``(a, b)`` of every pixel for ``texture_H_camera``
        ``H`` (pixels whose ray misses the floor get meaningless values: they are masked)."""
        return cv2.perspectiveTransform(self._xy, np.asarray(H, dtype=np.float64)).reshape(
            self.camera.height, self.camera.width, 2)

    def _level_weights(self, H: np.ndarray, valid: np.ndarray) -> list[tuple[int, slice, np.ndarray]]:
        """Per pyramid level: the rows it is needed on and its per-pixel weight there (trilinear blending)."""
        a, b = (np.asarray(c, dtype=np.float64) for c in np.moveaxis(self._texture_map(H), -1, 0))
        da_du, da_dv = np.gradient(a, axis=1), np.gradient(a, axis=0)
        db_du, db_dv = np.gradient(b, axis=1), np.gradient(b, axis=0)
        scale = np.maximum(np.hypot(da_du, db_du), np.hypot(da_dv, db_dv))
        top = len(self.floor.pyramid) - 1
        level = np.clip(np.log2(np.maximum(scale, 1e-9)), 0, top)
        level[~valid] = 0
        base = np.minimum(np.floor(level).astype(int), top)
        frac = (level - base).astype(np.float32)
        out = []
        for lv in range(top + 1):
            weight = np.where(base == lv, 1.0 - frac, 0.0) + np.where(base == lv - 1, frac, 0.0)
            weight = np.where(valid, weight, 0.0).astype(np.float32)
            used = np.flatnonzero(weight.max(axis=1) > 0)
            if len(used):
                rows = slice(int(used[0]), int(used[-1]) + 1)
                out.append((lv, rows, np.ascontiguousarray(weight[rows])))
        return out

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        """Mean of the renders at ``poses (M, 6)``: ``(H, W)`` float32 grey levels."""
        plane_H_cam = plane_H_camera(poses)
        tex_H_cam = self.floor.texture_H_plane @ plane_H_cam
        mid = len(poses) // 2
        valid = self._down_cosine(poses[mid], self.x, self.y, self.norm) >= self.cos_max
        levels = self._level_weights(tex_H_cam[mid], valid)
        acc = np.zeros((self.camera.height, self.camera.width), np.float32)
        for H in tex_H_cam:
            ab = self._texture_map(H)
            for lv, rows, weight in levels:
                grid = ab[rows] if lv == 0 else ab[rows] * np.float32(0.5 ** lv)
                sample = cv2.remap(self.floor.pyramid[lv], grid, None, cv2.INTER_LINEAR,
                                   borderMode=cv2.BORDER_REFLECT_101)
                cv2.accumulateProduct(sample, weight, acc[rows])
        acc /= len(poses)
        acc[~valid] = self.background
        return acc

    @property
    def background(self) -> float:
        if self._background is None:
            self._background = float(self.floor.image.mean())
        return float(self._background)
