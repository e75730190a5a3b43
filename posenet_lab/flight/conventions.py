"""A conventions check that can fail: does the ground truth explain the frames?

Each pair's image 2 is warped into camera 1 twice, with the plane homography of the ground-truth pose (rotation,
translation, the floor's normal) and with its rotation alone (derotated), and compared with image 1. Where the
reader's frames, extrinsics, clock, undistortion and the project's homography all agree, the ground-truth warp
leaves only blur, noise and resampling (a fifth of the derotated error or less on every simulated flight); any
convention error (a flipped axis, a wrong ``T_cam_imu``, a clock offset) leaves motion in it, unlike the
``oracle``, whose prediction and score come from the same ground truth and cancel every such error.

Both frames are first smoothed by a Gaussian of :data:`SMOOTH_PX` pixels: sensor noise, which no warp explains,
would otherwise set a floor under the ground-truth warp's error that a texture-poor, dim floor (``world=arena``)
lifts above the pass line; the motion the check looks for lives at scales the smoothing keeps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
import torch

from posenet_lab.geometry import homography_from_rtn, pixel_homography, warp_by_homography

# A pair moves when its ground-truth translation is at least this (distance-scaled; about 1.6 px at f = 159.5).
MOVING_T = 0.01
# The check passes when the ground-truth warp leaves at most this share of the derotated error.
PASS_RATIO = 0.2
# Both frames are smoothed by a Gaussian of this standard deviation (pixels) before they are compared.
SMOOTH_PX = 2.0


def warp_errors(image1: np.ndarray, image2: np.ndarray, cam2_R_cam1: np.ndarray, t_cam2: np.ndarray,
                n_cam1: np.ndarray, K: np.ndarray, valid: np.ndarray | None = None) -> tuple[float, float]:
    """Mean absolute grey-level error (0..1) of image 1 against image 2 warped into camera 1, with the full
    homography and with the rotation alone, over the pixels both warps sample inside image 2 (and ``valid``).

    Args:
        image1, image2: ``(H, W)`` frames in the camera ``K``, grey levels 0..255 (uint8, or float when smoothed).
        cam2_R_cam1: ``(3, 3)``; t_cam2: ``(3,)`` distance-scaled; n_cam1: ``(3,)`` the floor's normal (world
            down) in camera 1: as :func:`~posenet_lab.geometry.homography_from_rtn`.
        K: ``(3, 3)`` pixel intrinsics.
        valid: ``(H, W)`` bool, pixels of the camera that see the scene (an undistorted fisheye's), or ``None``.

    Returns:
        ``(full, derotated)``.

    Example:
        >>> image = (np.indices((32, 48)).sum(axis=0) * 7 % 255).astype(np.uint8)
        >>> K = np.array([[40.0, 0, 23.5], [0, 40.0, 15.5], [0, 0, 1]])
        >>> shifted = np.roll(image, -2, axis=1)  # image 2: the floor moved 2 px left
        >>> t = np.array([-2 / 40.0, 0, 0])       # camera 2 is 2 px (at unit height) along camera 1's x
        >>> full, derotated = warp_errors(image, shifted, np.eye(3), t, np.array([0, 0, 1.0]), K)
        >>> full < 0.2 * derotated
        True
    """
    def as_tensor(array) -> torch.Tensor:
        return torch.as_tensor(np.asarray(array, dtype=np.float64))

    img1, img2 = (as_tensor(image)[None, None] / 255.0 for image in (image1, image2))
    R, n, K_t = as_tensor(cam2_R_cam1), as_tensor(n_cam1), as_tensor(K)
    src = img2 if valid is None else torch.cat([img2, as_tensor(valid)[None, None]], dim=1)
    warped, seen = [], None
    for translation in (as_tensor(t_cam2), torch.zeros(3, dtype=torch.float64)):
        out, inside = warp_by_homography(src, pixel_homography(homography_from_rtn(R, translation, n), K_t)[None])
        if valid is not None:
            inside = inside * (out[:, 1:] > 0.999)
        warped.append(out[:, :1])
        seen = inside if seen is None else seen * inside
    if valid is not None:
        seen = seen * as_tensor(valid)[None, None]
    count = float(seen.sum())
    if count == 0:
        return float("nan"), float("nan")
    full, derotated = (float(((img1 - w).abs() * seen).sum()) / count for w in warped)
    return full, derotated


@dataclass
class ConventionCheck:
    """The photometric conventions check of a flight, fed pair by pair (:meth:`add`), read with :meth:`result`."""

    K: np.ndarray
    valid: np.ndarray | None = None
    smooth_px: float = SMOOTH_PX
    full: list[float] = field(default_factory=list)
    derotated: list[float] = field(default_factory=list)
    still: int = 0

    def __post_init__(self) -> None:
        # the pixels whose smoothed value mixes in nothing from outside the view: computed once for the flight
        self._valid_smoothed = self.valid
        if self.valid is not None and self.smooth_px > 0:
            size = 2 * int(np.ceil(3 * self.smooth_px)) + 1
            self._valid_smoothed = cv2.erode(np.asarray(self.valid, np.uint8),
                                             np.ones((size, size), np.uint8)).astype(bool)

    def add(self, image1: np.ndarray, image2: np.ndarray, cam_R_world1: np.ndarray, cam_R_world2: np.ndarray,
            t_cam2: np.ndarray) -> None:
        """One pair: its frames and the ground truth's camera orientations and translation (camera 1 -> 2)."""
        if np.linalg.norm(t_cam2) < MOVING_T:  # a still pair says nothing about the conventions
            self.still += 1
            return
        n_cam1 = cam_R_world1 @ np.array([0.0, 0.0, 1.0])
        full, derotated = warp_errors(self.smoothed(image1), self.smoothed(image2), cam_R_world2 @ cam_R_world1.T,
                                      t_cam2, n_cam1, self.K, self._valid_smoothed)
        if np.isfinite(full):
            self.full.append(full)
            self.derotated.append(derotated)

    def smoothed(self, image: np.ndarray) -> np.ndarray:
        """``image`` (``(H, W)`` uint8) smoothed by :attr:`smooth_px`, as float32 grey levels."""
        image = np.asarray(image, np.float32)
        return cv2.GaussianBlur(image, (0, 0), self.smooth_px) if self.smooth_px > 0 else image

    def result(self) -> dict:
        """``pairs`` (moving pairs checked), ``still_pairs``, the mean errors, ``ratio`` (ground-truth warp over
        derotated, of the means) and ``passed`` (``ratio`` at most :data:`PASS_RATIO`); ``None`` values where no
        pair moved."""
        if not self.full:
            return {"pairs": 0, "still_pairs": self.still, "truth_warp_error": None, "derotated_error": None,
                    "ratio": None, "passed": None}
        full, derotated = float(np.mean(self.full)), float(np.mean(self.derotated))
        ratio = full / derotated if derotated > 0 else float("inf")
        return {"pairs": len(self.full), "still_pairs": self.still, "truth_warp_error": full,
                "derotated_error": derotated, "ratio": ratio, "worst_pair_ratio": float(np.max(
                    np.asarray(self.full) / np.maximum(np.asarray(self.derotated), 1e-12))),
                "passed": bool(ratio <= PASS_RATIO)}


__all__ = ["MOVING_T", "PASS_RATIO", "SMOOTH_PX", "ConventionCheck", "warp_errors"]
