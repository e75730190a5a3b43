"""The table of feature matchers behind the baselines, the helpers they share, and the spreading of matches.

A matcher turns two ``(H, W) uint8`` grayscale images into matched pixels ``p1 (N, 2)``, ``p2 (N, 2)`` (``(u, v)``,
``u`` to the right, pixel centres at integers, as OpenCV's keypoints) and a strength ``response (N,)`` per match
(larger is stronger; :func:`spread` keeps the strongest of each cell). ``MATCHERS`` maps a baseline name to a
*factory*: a function without arguments that builds the matcher (its detectors) once per :class:`FeatureBaseline`.

Baselines register themselves in the modules of :mod:`posenet_lab.baselines.matchers` (imported as a whole by the
package), so that adding one is adding one file there::

    @MATCHERS.register("brisk", available=lambda: hasattr(cv2, "BRISK_create"),
                       absent_reason="BRISK is not in this OpenCV build")
    def brisk() -> Matcher:
        detector = cv2.BRISK_create()
        return lambda img1, img2: matches_by_descriptor(detector, cv2.NORM_HAMMING, img1, img2)
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from posenet_lab.registry import Registry

Matches = tuple[np.ndarray, np.ndarray, np.ndarray]
"""``p1 (N, 2)``, ``p2 (N, 2)`` float64 pixels and ``response (N,)``."""

Matcher = Callable[[np.ndarray, np.ndarray], Matches]
"""``(img1, img2) (H, W) uint8 -> Matches``."""

MATCHERS: Registry[Callable[[], Matcher]] = Registry("baseline", setting="baselines")


def no_matches() -> Matches:
    """The empty result (too few keypoints or descriptors)."""
    return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)


def ratio_test_matches(keypoints1, descriptors1, keypoints2, descriptors2, norm: int, ratio: float = 0.8) -> Matches:
    """Brute-force 2-nearest-neighbour matching with Lowe's ratio test (``norm``: ``cv2.NORM_L2`` for float
    descriptors, ``cv2.NORM_HAMMING`` for binary ones); the response is that of image 1's keypoint."""
    if descriptors1 is None or descriptors2 is None or len(keypoints1) < 2 or len(keypoints2) < 2:
        return no_matches()
    pairs = cv2.BFMatcher(norm).knnMatch(descriptors1, descriptors2, k=2)
    good = [m[0] for m in pairs if len(m) == 2 and m[0].distance < ratio * m[1].distance]
    p1 = np.array([keypoints1[m.queryIdx].pt for m in good], dtype=np.float64).reshape(-1, 2)
    p2 = np.array([keypoints2[m.trainIdx].pt for m in good], dtype=np.float64).reshape(-1, 2)
    response = np.array([keypoints1[m.queryIdx].response for m in good], dtype=np.float64)
    return p1, p2, response


def matches_by_descriptor(detector, norm: int, img1: np.ndarray, img2: np.ndarray, ratio: float = 0.8) -> Matches:
    """Matches of an OpenCV ``Feature2D`` that detects and describes (``detectAndCompute``) in both images."""
    k1, d1 = detector.detectAndCompute(img1, None)
    k2, d2 = detector.detectAndCompute(img2, None)
    return ratio_test_matches(k1, d1, k2, d2, norm, ratio)


def matcher(name: str) -> Matcher:
    """The matcher of the baseline called ``name`` (built now).

    Raises:
        UnknownEntryError: (a ``ValueError``) ``name`` is not registered, or not usable with this OpenCV build;
            the message names the setting ``baselines`` and lists :func:`available`.
    """
    return MATCHERS.get(name)()


def available() -> list[str]:
    """The baselines usable on this machine, in registration order (derived from :data:`MATCHERS`)."""
    return MATCHERS.available()


def spread(p1: np.ndarray, p2: np.ndarray, response: np.ndarray, count: int, image_hw: tuple[int, int]):
    """At most ``count`` matches spread over image 1: the strongest match of each cell of a ``ceil(sqrt(count))``
    square grid, cells taken row by row from the top until ``count`` are chosen (so with more occupied cells than
    ``count`` the bottom rows lose theirs), then the strongest of the rest if cells were too few."""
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
