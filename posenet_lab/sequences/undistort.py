"""Undistort and resample a flight's images into the network's pinhole camera, once per frame.

A :class:`Resampler` is built once per sequence from its calibrated :class:`~.sequence.CameraModel` and the
network's :class:`~posenet_lab.geometry.camera.Intrinsics` (default 320 x 224, ``fx = fy = cx = 159.5``,
``cy = 111.5``). It precomputes OpenCV's remap tables — ``cv2.fisheye.initUndistortRectifyMap`` for
``equidistant`` cameras, ``cv2.initUndistortRectifyMap`` for ``radtan`` and ``none`` — straight into the target
camera, as the paper did for its UZH-FPV flights (``rotation=None``: no rectifying rotation, the camera's tilt
stays in the image). Each frame is then one ``cv2.remap``: distortion removal and resampling happen in a single
bilinear interpolation, never twice.

Conventions (those of OpenCV and of ``docs/conventions.md``):

- pixel centres lie at integer coordinates: pixel ``(u, v)`` (column, row) is the point ``u, v`` and an image
  ``W`` wide spans ``-0.5 .. W - 0.5``; the target's principal point ``cx = (W - 1) / 2`` is its centre;
- the camera frame has z along the optical axis, x to the right of the image, y down it; the target camera
  shares the source camera's centre and is rotated by ``rotation = target_R_camera`` (maps camera-frame
  coordinates into the target's frame: a point ``X`` of the camera frame is ``target_R_camera @ X`` in the
  target's);
- target pixel ``p`` samples the source image at ``distort(camera_R_target @ K_t⁻¹ [p, 1])`` (the source
  camera's projection of the pixel's ray, :meth:`Resampler.project_to_source`), bilinearly, with zeros
  (``BORDER_CONSTANT``) outside.

Maps: ``cv2.remap`` is given OpenCV's float32 tables (:attr:`Resampler.map_x` / :attr:`Resampler.map_y`), not
``cv2.convertMaps``' fixed-point form. With the OpenCV installed here (5.1.0) float maps are as fast (about
0.15 ms per 640 x 480 -> 320 x 224 frame for either, median of 50, on a loaded 2-core machine) and exact: they
interpolate at the float position (within 0.5 grey levels of a float64 bilinear reference), whereas fixed-point
maps quantise positions to 1/32 px (up to 6.5 grey levels off on a noise image). Older OpenCV releases may
quantise float maps internally to the same 1/32 px; the maps themselves are exact to float32.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..geometry.camera import Intrinsics
from .sequence import CameraModel, SequenceError

# Map value given to target pixels without a valid source: far enough outside that bilinear sampling with
# BORDER_CONSTANT reads only the border (zeros), whatever the image size.
OUTSIDE = -16.0
# Tolerance (pixels) of the in-image test on the float maps (an identity map computes W - 1 + 1e-13).
_EDGE_TOLERANCE = 1e-3


def _smallest_positive_root(derivative: list[float]) -> float:
    """Smallest positive real ``s`` with ``sum(c_i * s**i) == 0`` (``inf`` when there is none)."""
    coefficients = np.trim_zeros(np.asarray(derivative, dtype=np.float64)[::-1], "f")  # highest power first
    if len(coefficients) < 2:
        return np.inf
    roots = np.roots(coefficients)
    real = roots[(np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))) & (roots.real > 0)].real
    return float(real.min()) if len(real) else np.inf


class Resampler:
    """Undistort a calibrated camera's images into a pinhole target camera (built once per sequence).

    Args:
        camera: the calibrated camera of the flight's images (``none``, ``radtan`` or ``equidistant``).
        target: the network's pinhole camera (the default is the paper's 320 x 224, 90° horizontal FOV).
        rotation: optional ``(3, 3)`` ``target_R_camera``, a virtual rotation of the target camera about the
            camera's centre (maps camera-frame coordinates into the target's frame); ``None`` is the identity,
            as in the paper.

    Attributes:
        map_x, map_y: ``(target.height, target.width)`` float32 source coordinates (pixels, centres at integers)
            of each target pixel; :data:`OUTSIDE` where :meth:`valid_mask` is False.

    A target pixel is *valid* when its ray lies in front of the camera, within the radius up to which the
    distortion model is monotonic (beyond it a model folds back over the image: ``radtan``'s radial polynomial
    in ``r`` or ``equidistant``'s in ``θ``; tangential terms are ignored in this test), and its source point
    lies inside the calibrated image, ``0 <= x <= W - 1`` and ``0 <= y <= H - 1`` (so that all four bilinear
    neighbours are real pixels). Invalid pixels are exactly 0 in the resampled image.
    """

    def __init__(self, camera: CameraModel, target: Intrinsics = Intrinsics(),
                 rotation: np.ndarray | None = None) -> None:
        self.camera = camera
        self.target = target
        if rotation is None:
            rotation = np.eye(3)
        rotation = np.asarray(rotation, dtype=np.float64)
        if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)):
            raise SequenceError(f"rotation (target_R_camera) must be a finite 3 x 3 matrix, got shape "
                                f"{rotation.shape}")
        if (np.abs(rotation @ rotation.T - np.eye(3)).max() > 1e-6 or abs(np.linalg.det(rotation) - 1) > 1e-6):
            raise SequenceError("rotation (target_R_camera) must be a proper rotation matrix (orthonormal, "
                                f"determinant +1), got determinant {np.linalg.det(rotation):.6f}")
        self.rotation = rotation
        self._K = camera.matrix()
        self._D = np.asarray(camera.coefficients, dtype=np.float64)
        self._K_target = np.array([[target.fx, 0.0, target.cx], [0.0, target.fy, target.cy], [0.0, 0.0, 1.0]])
        size = (int(target.width), int(target.height))
        if camera.distortion == "equidistant":
            map_x, map_y = cv2.fisheye.initUndistortRectifyMap(self._K, self._D.reshape(4, 1), rotation,
                                                               self._K_target, size, cv2.CV_32FC1)
        else:
            distortion = self._D if camera.distortion == "radtan" else np.zeros(4)
            map_x, map_y = cv2.initUndistortRectifyMap(self._K, distortion, rotation, self._K_target, size,
                                                       cv2.CV_32FC1)
        valid = self._valid(map_x, map_y)
        map_x[~valid] = OUTSIDE
        map_y[~valid] = OUTSIDE
        map_x.setflags(write=False)
        map_y.setflags(write=False)
        valid.setflags(write=False)
        self.map_x, self.map_y = map_x, map_y
        self._valid_mask = valid

    # ---------------------------------------------------------------------------------------------- maps
    def _target_rays(self) -> np.ndarray:
        """``(h, w, 3)`` ray of every target pixel in the camera frame (``camera_R_target @ K_t⁻¹ [u, v, 1]``)."""
        t = self.target
        u, v = np.meshgrid(np.arange(t.width, dtype=np.float64), np.arange(t.height, dtype=np.float64))
        rays = np.stack([(u - t.cx) / t.fx, (v - t.cy) / t.fy, np.ones_like(u)], axis=-1)
        return rays @ self.rotation  # row-vector form of rotation.T @ ray

    def monotonic_limit(self) -> float:
        """The distortion model's fold-over limit: the radius ``r = |(x, y)| / z`` (``radtan``, ``none``) or
        the angle ``θ`` (radians, ``equidistant``) beyond which the radial distortion stops increasing
        (``inf`` when it never does; ``π/2`` bounds ``θ`` anyway for a pinhole target)."""
        k = self._D
        if self.camera.distortion == "equidistant":
            # d/dθ θ(1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) in s = θ²
            s_max = _smallest_positive_root([1.0, 3 * k[0], 5 * k[1], 7 * k[2], 9 * k[3]])
        elif self.camera.distortion == "radtan":
            k3 = k[4] if len(k) > 4 else 0.0
            # d/dr r(1 + k1 r² + k2 r⁴ + k3 r⁶) in s = r²
            s_max = _smallest_positive_root([1.0, 3 * k[0], 5 * k[1], 7 * k3])
        else:
            s_max = np.inf
        return float(np.sqrt(s_max))

    def _valid(self, map_x: np.ndarray, map_y: np.ndarray) -> np.ndarray:
        rays = self._target_rays()
        z = rays[..., 2]
        in_front = z > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.hypot(rays[..., 0], rays[..., 1]) / np.where(in_front, z, np.nan)
        radius = np.arctan(r) if self.camera.distortion == "equidistant" else r
        limit = self.monotonic_limit()
        unfolded = np.isfinite(radius) & (radius < limit)
        w, h = self.camera.width, self.camera.height
        tol = _EDGE_TOLERANCE
        with np.errstate(invalid="ignore"):
            inside = ((map_x >= -tol) & (map_x <= w - 1 + tol) & (map_y >= -tol) & (map_y <= h - 1 + tol))
        return in_front & unfolded & inside & np.isfinite(map_x) & np.isfinite(map_y)

    def valid_mask(self) -> np.ndarray:
        """``(target.height, target.width)`` bool: target pixels whose source point lies inside the calibrated
        image (and in front of the camera, within the distortion model's monotonic range). A copy."""
        return self._valid_mask.copy()

    # ---------------------------------------------------------------------------------------------- images
    def __call__(self, image: np.ndarray) -> np.ndarray:
        """Undistort and resample one grey frame.

        Args:
            image: ``(camera.height, camera.width)`` uint8.

        Returns:
            ``(target.height, target.width)`` uint8: bilinear samples, 0 where
            :meth:`valid_mask` is False.
        """
        image = np.asarray(image)
        if image.ndim != 2 or image.shape != (self.camera.height, self.camera.width):
            got = (f"{image.shape[1]}x{image.shape[0]}" if image.ndim == 2
                   else f"of shape {tuple(image.shape)} (expected a 2-d grey image)")
            raise SequenceError(f"image is {got} (width x height) but the camera was calibrated at "
                                f"{self.camera.width}x{self.camera.height}")
        if image.dtype != np.uint8:
            raise SequenceError(f"image must be uint8 (8-bit grey), got {image.dtype}")
        return cv2.remap(np.ascontiguousarray(image), self.map_x, self.map_y, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    # ---------------------------------------------------------------------------------------------- points
    @staticmethod
    def _points(points_camera: np.ndarray) -> np.ndarray:
        points = np.asarray(points_camera, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points_camera must be (N, 3), got shape {points.shape}")
        return points

    def project_to_target(self, points_camera: np.ndarray) -> np.ndarray:
        """``(N, 2)`` target pixel coordinates ``(u, v)`` (pinhole, centres at integers) of 3-D points
        ``(N, 3)`` in the camera frame; NaN for points not in front of the target camera."""
        points = self._points(points_camera) @ self.rotation.T
        out = np.full((len(points), 2), np.nan)
        front = points[:, 2] > 0
        p = points[front]
        out[front, 0] = self.target.fx * p[:, 0] / p[:, 2] + self.target.cx
        out[front, 1] = self.target.fy * p[:, 1] / p[:, 2] + self.target.cy
        return out

    def project_to_source(self, points_camera: np.ndarray) -> np.ndarray:
        """``(N, 2)`` distorted pixel coordinates ``(u, v)`` in the original image (centres at integers) of
        3-D points ``(N, 3)`` in the camera frame, by ``cv2.fisheye.projectPoints`` (``equidistant``) or
        ``cv2.projectPoints``; NaN for points not in front of the camera (OpenCV would mirror them into the
        image). Points beyond :meth:`monotonic_limit` are projected by the model as it stands."""
        points = self._points(points_camera)
        out = np.full((len(points), 2), np.nan)
        front = points[:, 2] > 0
        if not front.any():
            return out
        p = np.ascontiguousarray(points[front].reshape(-1, 1, 3))
        zero = np.zeros((3, 1))
        if self.camera.distortion == "equidistant":
            projected, _ = cv2.fisheye.projectPoints(p, zero, zero, self._K, self._D.reshape(4, 1))
        else:
            distortion = self._D if self.camera.distortion == "radtan" else np.zeros(4)
            projected, _ = cv2.projectPoints(p, zero, zero, self._K, distortion)
        out[front] = projected.reshape(-1, 2)
        return out


__all__ = ["OUTSIDE", "Resampler"]
