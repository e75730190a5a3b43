"""FAST corners, described by ORB's rotated BRIEF (``fast``) or tracked by pyramidal Lucas-Kanade (``fast_klt``)."""

from __future__ import annotations

import cv2
import numpy as np

from posenet_lab.baselines.features import MATCHERS, Matcher, Matches, no_matches, ratio_test_matches

FAST_THRESHOLD = 20
"""FAST's intensity threshold (grey levels of the uint8 images)."""

KLT_MAX_CORNERS = 1000
"""``fast_klt`` tracks at most this many of image 1's strongest corners."""


@MATCHERS.register("fast")
def fast() -> Matcher:
    """FAST corners described by ORB's rotated BRIEF (BRIEF alone lives in opencv-contrib), Hamming matching."""
    detector = cv2.FastFeatureDetector_create(threshold=FAST_THRESHOLD)
    describer = cv2.ORB_create()

    def match(img1: np.ndarray, img2: np.ndarray) -> Matches:
        k1, d1 = describer.compute(img1, detector.detect(img1, None))
        k2, d2 = describer.compute(img2, detector.detect(img2, None))
        return ratio_test_matches(k1, d1, k2, d2, cv2.NORM_HAMMING)

    return match


@MATCHERS.register("fast_klt")
def fast_klt() -> Matcher:
    """FAST corners of image 1 tracked into image 2 by pyramidal Lucas-Kanade (21 x 21 window, 4 levels)."""
    detector = cv2.FastFeatureDetector_create(threshold=FAST_THRESHOLD)

    def match(img1: np.ndarray, img2: np.ndarray) -> Matches:
        keypoints = detector.detect(img1, None)
        if len(keypoints) < 2:
            return no_matches()
        keypoints = sorted(keypoints, key=lambda k: -k.response)[:KLT_MAX_CORNERS]
        p1 = np.array([k.pt for k in keypoints], dtype=np.float32).reshape(-1, 1, 2)
        p2, status, _ = cv2.calcOpticalFlowPyrLK(img1, img2, p1, None, winSize=(21, 21), maxLevel=3)
        ok = status.reshape(-1) == 1
        response = np.array([k.response for k in keypoints], dtype=np.float64)
        return p1.reshape(-1, 2)[ok].astype(np.float64), p2.reshape(-1, 2)[ok].astype(np.float64), response[ok]

    return match
