"""Detect-and-describe matchers: SIFT, ORB, AKAZE (where this OpenCV build has it) and SURF (non-free builds only).

Each factory builds its OpenCV detector once; matching is brute force with Lowe's ratio test.
"""

from __future__ import annotations

import functools

import cv2

from posenet_lab.baselines.features import MATCHERS, Matcher, matches_by_descriptor


def _descriptor_matcher(detector, norm: int) -> Matcher:
    return lambda img1, img2: matches_by_descriptor(detector, norm, img1, img2)


@MATCHERS.register("sift")
def sift() -> Matcher:
    """SIFT keypoints and float descriptors (L2)."""
    return _descriptor_matcher(cv2.SIFT_create(), cv2.NORM_L2)


@MATCHERS.register("orb")
def orb() -> Matcher:
    """ORB (oriented FAST, rotated BRIEF), up to 2000 keypoints, binary descriptors (Hamming)."""
    return _descriptor_matcher(cv2.ORB_create(nfeatures=2000), cv2.NORM_HAMMING)


@MATCHERS.register("akaze", available=lambda: hasattr(cv2, "AKAZE_create"),
                   absent_reason=f"AKAZE is not in this OpenCV build ({cv2.__version__})")
def akaze() -> Matcher:
    """AKAZE keypoints and binary MLDB descriptors (Hamming)."""
    return _descriptor_matcher(cv2.AKAZE_create(), cv2.NORM_HAMMING)


@functools.cache
def _has_surf() -> bool:
    """SURF lives in opencv-contrib's ``xfeatures2d`` and only in builds with ``OPENCV_ENABLE_NONFREE``."""
    try:
        cv2.xfeatures2d.SURF_create()
    except (AttributeError, cv2.error):
        return False
    return True


@MATCHERS.register("surf", available=_has_surf,
                   absent_reason="SURF is non-free: no pip wheel of OpenCV ships it")
def surf() -> Matcher:
    """SURF keypoints and float descriptors (L2), in OpenCV builds made with the non-free modules."""
    return _descriptor_matcher(cv2.xfeatures2d.SURF_create(), cv2.NORM_L2)
