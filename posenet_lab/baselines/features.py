"""OpenCV detectors and matchers for the feature-based baselines."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np


def _detector(factory: str) -> Callable[[], object] | None:
    return getattr(cv2, factory, None)


def _matches_by_descriptor(detector, norm: int, img1: np.ndarray, img2: np.ndarray, ratio: float = 0.8):
    k1, d1 = detector.detectAndCompute(img1, None)
    k2, d2 = detector.detectAndCompute(img2, None)
    if d1 is None or d2 is None or len(k1) < 2 or len(k2) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    pairs = cv2.BFMatcher(norm).knnMatch(d1, d2, k=2)
    good = [m[0] for m in pairs if len(m) == 2 and m[0].distance < ratio * m[1].distance]
    p1 = np.array([k1[m.queryIdx].pt for m in good]).reshape(-1, 2)
    p2 = np.array([k2[m.trainIdx].pt for m in good]).reshape(-1, 2)
    response = np.array([k1[m.queryIdx].response for m in good])
    return p1, p2, response


def _fast_orb(img1, img2):
    """FAST corners described by ORB's rotated BRIEF (BRIEF alone lives in opencv-contrib)."""
    fast = cv2.FastFeatureDetector_create(threshold=20)
    orb = cv2.ORB_create()
    k1 = fast.detect(img1, None)
    k2 = fast.detect(img2, None)
    k1, d1 = orb.compute(img1, k1)
    k2, d2 = orb.compute(img2, k2)
    if d1 is None or d2 is None or len(k1) < 2 or len(k2) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(d1, d2, k=2)
    good = [m[0] for m in pairs if len(m) == 2 and m[0].distance < 0.8 * m[1].distance]
    p1 = np.array([k1[m.queryIdx].pt for m in good]).reshape(-1, 2)
    p2 = np.array([k2[m.trainIdx].pt for m in good]).reshape(-1, 2)
    return p1, p2, np.array([k1[m.queryIdx].response for m in good])


def _fast_klt(img1, img2):
    """FAST corners of image 1 tracked into image 2 by pyramidal Lucas-Kanade."""
    keypoints = cv2.FastFeatureDetector_create(threshold=20).detect(img1, None)
    if len(keypoints) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    keypoints = sorted(keypoints, key=lambda k: -k.response)[:1000]
    p1 = np.array([k.pt for k in keypoints], dtype=np.float32).reshape(-1, 1, 2)
    p2, status, _ = cv2.calcOpticalFlowPyrLK(img1, img2, p1, None, winSize=(21, 21), maxLevel=3)
    ok = status.reshape(-1) == 1
    return p1.reshape(-1, 2)[ok].astype(np.float64), p2.reshape(-1, 2)[ok].astype(np.float64), \
        np.array([k.response for k in keypoints])[ok]


def matcher(name: str) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(img1, img2) uint8 -> p1 (N, 2), p2 (N, 2), response (N,)`` for a baseline name."""
    if name == "sift":
        detector = cv2.SIFT_create()
        return lambda a, b: _matches_by_descriptor(detector, cv2.NORM_L2, a, b)
    if name == "orb":
        detector = cv2.ORB_create(nfeatures=2000)
        return lambda a, b: _matches_by_descriptor(detector, cv2.NORM_HAMMING, a, b)
    if name == "akaze":
        if _detector("AKAZE_create") is None:
            raise ValueError(f"baseline 'akaze' is not in this OpenCV build ({cv2.__version__}); "
                             f"available: {', '.join(available())}")
        detector = cv2.AKAZE_create()
        return lambda a, b: _matches_by_descriptor(detector, cv2.NORM_HAMMING, a, b)
    if name == "fast":
        return _fast_orb
    if name == "fast_klt":
        return _fast_klt
    if name == "surf":
        raise ValueError("baseline 'surf' is non-free: no pip wheel of OpenCV ships it (use sift, orb, akaze, fast)")
    raise ValueError(f"baseline {name!r} is unknown; available: {', '.join(available())}")


def available() -> list[str]:
    names = ["sift", "orb", "fast", "fast_klt"]
    if _detector("AKAZE_create") is not None:
        names.insert(2, "akaze")
    return names


def spread(p1: np.ndarray, p2: np.ndarray, response: np.ndarray, count: int, image_hw: tuple[int, int]):
    """At most ``count`` matches spread uniformly over image 1: the strongest match of each grid cell, cells
    visited in random order, until ``count`` are chosen."""
    if len(p1) <= count:
        return p1, p2
    height, width = image_hw
    side = max(1, int(np.ceil(np.sqrt(count))))
    cells = (np.clip(p1[:, 1] * side // height, 0, side - 1) * side + np.clip(p1[:, 0] * side // width, 0, side - 1))
    order = np.lexsort((-response, cells))
    first_of_cell = np.r_[True, cells[order][1:] != cells[order][:-1]]
    chosen = list(order[first_of_cell])
    if len(chosen) < count:
        rest = [i for i in order if i not in set(chosen)]
        chosen += rest[: count - len(chosen)]
    chosen = np.array(chosen[:count])
    return p1[chosen], p2[chosen]
