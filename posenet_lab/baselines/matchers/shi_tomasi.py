"""The classic KLT tracker: Shi-Tomasi corners (``cv2.goodFeaturesToTrack``) of image 1 tracked into image 2 by
pyramidal Lucas-Kanade (Shi & Tomasi 1994, "Good features to track")."""

from __future__ import annotations

import cv2
import numpy as np

from posenet_lab.baselines.features import MATCHERS, Matcher, Matches, no_matches

MAX_CORNERS = 1000
QUALITY = 0.01      # a corner's minimum eigenvalue, relative to the strongest corner's
MIN_DISTANCE_PX = 5


@MATCHERS.register("shi_tomasi_klt")
def shi_tomasi_klt() -> Matcher:
    """Up to 1,000 Shi-Tomasi corners 5 px apart, tracked by Lucas-Kanade (21 x 21 window, 4 levels); the response
    of a match is its corner's rank (the strongest first), as ``goodFeaturesToTrack`` returns them sorted."""

    def match(img1: np.ndarray, img2: np.ndarray) -> Matches:
        p1 = cv2.goodFeaturesToTrack(img1, MAX_CORNERS, QUALITY, MIN_DISTANCE_PX)
        if p1 is None or len(p1) < 2:
            return no_matches()
        p1 = p1.astype(np.float32).reshape(-1, 1, 2)
        p2, status, _ = cv2.calcOpticalFlowPyrLK(img1, img2, p1, None, winSize=(21, 21), maxLevel=3)
        ok = status.reshape(-1) == 1
        response = -np.arange(len(p1), dtype=np.float64)
        return p1.reshape(-1, 2)[ok].astype(np.float64), p2.reshape(-1, 2)[ok].astype(np.float64), response[ok]

    return match
