"""A feature-based baseline: detect, match, spread, then the IMU-aided 2-point motion model."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from posenet_lab.geometry import rtn_from_homo8

from .features import matcher, spread
from .motion import estimate_translation


@dataclass
class Estimate:
    """One pair's result: ``t_cam2 (3,)`` (distance-scaled, camera 2 -> camera 1 in camera 2's frame; zeros when
    ``ok`` is false: fewer than 2 RANSAC inliers), the number of ``inliers`` and of spread ``matches``."""

    t_cam2: np.ndarray
    ok: bool
    inliers: int
    matches: int


class FeatureBaseline:
    """``estimate(img1, img2, pose, K)``: distance-scaled ``t_cam2`` of one pair.

    Args:
        name: a registered baseline (:func:`~posenet_lab.baselines.available`): ``sift``, ``orb``, ``akaze`` (where
            OpenCV has it), ``fast`` (FAST + ORB descriptors), ``fast_klt`` (FAST + KLT), or one added in
            :mod:`posenet_lab.baselines.matchers`; an unknown or unusable name raises ``UnknownEntryError``.
        equalize: histogram-equalise both images first.
        max_matches: keep at most this many matches, spread uniformly over image 1 (the paper: 50).
        threshold_px, iterations: RANSAC's inlier threshold (pixels of image 2) and number of 2-point samples.
    """

    def __init__(self, name: str, equalize: bool = False, max_matches: int = 50, threshold_px: float = 2.0,
                 iterations: int = 200, seed: int = 0) -> None:
        self.name, self.equalize, self.max_matches = name, equalize, int(max_matches)
        self.threshold_px, self.iterations = float(threshold_px), int(iterations)
        self.match = matcher(name)
        self.rng = np.random.default_rng(seed)

    def estimate(self, img1: np.ndarray, img2: np.ndarray, pose: np.ndarray, K: np.ndarray) -> Estimate:
        """``img1, img2 (H, W) uint8``, ``pose (8,)`` homo8 (tilt and rotation used), ``K (3, 3)``."""
        if self.equalize:
            img1, img2 = cv2.equalizeHist(img1), cv2.equalizeHist(img2)
        p1, p2, response = self.match(img1, img2)
        p1, p2 = spread(p1, p2, response, self.max_matches, img1.shape)
        cam2_R_cam1, _, n_cam1 = (x.numpy() for x in rtn_from_homo8(torch.as_tensor(pose, dtype=torch.float64)))
        result = estimate_translation(p1, p2, K, cam2_R_cam1, n_cam1, self.threshold_px, self.iterations, self.rng)
        if result.t_cam2 is None:
            return Estimate(np.zeros(3), False, result.inliers, result.matches)
        return Estimate(result.t_cam2, True, result.inliers, result.matches)
