"""Feature baselines: the MATCHERS registry behind ``available()``/``FeatureBaseline``, and each baseline's
translation on a synthetic textured pair of known motion."""

from __future__ import annotations

import re

import cv2
import numpy as np
import pytest
import torch

from posenet_lab.baselines import MATCHERS, FeatureBaseline, available
from posenet_lab.baselines.features import Matcher
from posenet_lab.geometry import Intrinsics, homography_from_homo8, inverse_3x3, pixel_homography, warp_by_homography
from posenet_lab.registry import UnknownEntryError

# Camera 1's tilt (roll, pitch), the relative rotation (roll, pitch, yaw) and t_cam2: about 13 px of motion.
HOMO8 = np.array([0.10, -0.15, 0.03, -0.02, 0.05, 0.08, -0.05, 0.04])
MARGIN = 48  # texture pixels around image 1's view, so that image 2 has no empty border


def cam2_Hpix_cam1(homo8: np.ndarray, K: torch.Tensor) -> torch.Tensor:
    """``(3, 3)`` float64 pixel homography of a homo8: pixel of image 1 -> pixel of image 2."""
    return pixel_homography(homography_from_homo8(torch.as_tensor(homo8, dtype=torch.float64)), K)


def smooth_texture(height: int, width: int, seed: int) -> np.ndarray:
    """``(H, W)`` float64 in [0, 1]: white noise blurred at three scales (corners at every scale)."""
    rng = np.random.default_rng(seed)
    texture = sum(weight * cv2.GaussianBlur(rng.random((height, width)), (0, 0), sigma)
                  for sigma, weight in ((1.5, 1.0), (4.0, 2.0), (12.0, 4.0)))
    return (texture - texture.min()) / (texture.max() - texture.min())


@pytest.fixture(scope="module")
def textured_pair() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``img1, img2 (224, 320) uint8`` of the plane seen with the motion ``HOMO8`` and ``K (3, 3)``: image 1 is a
    window of a texture, image 2 the same texture through ``cam1_Hpix_cam2``."""
    intrinsics = Intrinsics()
    K = intrinsics.matrix()
    height, width = intrinsics.height, intrinsics.width
    texture = torch.from_numpy(smooth_texture(height + 2 * MARGIN, width + 2 * MARGIN, seed=3))[None, None]
    texture_H_cam1 = torch.tensor([[1.0, 0, MARGIN], [0, 1.0, MARGIN], [0, 0, 1.0]], dtype=torch.float64)
    texture_H_cam2 = texture_H_cam1 @ inverse_3x3(cam2_Hpix_cam1(HOMO8, K))
    views = torch.cat([texture, texture])
    warped, valid = warp_by_homography(views, torch.stack([texture_H_cam1, texture_H_cam2]), out_hw=(height, width))
    assert bool(valid.all()), "the texture must cover both views"
    img1, img2 = (warped[:, 0] * 255).round().to(torch.uint8).numpy()
    return img1, img2, K.numpy()


@pytest.fixture
def oracle_baseline(textured_pair):
    """A baseline registered for one test (then removed): exact matches on a grid of image 1, from the true
    homography of ``textured_pair``."""
    name = "test_oracle"
    H = cam2_Hpix_cam1(HOMO8, torch.from_numpy(textured_pair[2])).numpy()

    def factory() -> Matcher:
        def match(img1: np.ndarray, img2: np.ndarray):
            v, u = np.mgrid[8:img1.shape[0] - 8:16, 8:img1.shape[1] - 8:16]
            p1 = np.c_[u.ravel(), v.ravel()].astype(np.float64)
            q = np.c_[p1, np.ones(len(p1))] @ H.T
            return p1, q[:, :2] / q[:, 2:], np.ones(len(p1))

        return match

    MATCHERS.register(name)(factory)
    try:
        yield name
    finally:  # the registry has no public removal; a test entry must not leak into other tests
        MATCHERS.remove(name)


def test_available_is_derived_from_the_registry():
    assert available() == MATCHERS.available()
    assert set(available()) <= set(MATCHERS.names())
    assert {"sift", "orb", "fast", "fast_klt"} <= set(available())
    assert ("akaze" in available()) == hasattr(cv2, "AKAZE_create")
    assert "surf" in MATCHERS.names()  # registered, usable only in OpenCV builds with the non-free modules


def test_unknown_baseline_error_names_the_setting_and_lists_the_available_ones():
    with pytest.raises(UnknownEntryError, match=re.escape(f"baselines='brisk' is unknown; expected one of "
                                                          f"{available()}")):
        FeatureBaseline("brisk")
    assert issubclass(UnknownEntryError, ValueError)


def test_surf_and_absent_detectors_say_why():
    if "surf" not in available():
        with pytest.raises(UnknownEntryError, match=r"baselines='surf': SURF is non-free: no pip wheel .*"
                                                    + re.escape(f"available: {available()}")):
            FeatureBaseline("surf")
    if "akaze" not in available():
        with pytest.raises(UnknownEntryError, match="AKAZE is not in this OpenCV build"):
            FeatureBaseline("akaze")


def test_a_registered_baseline_is_usable_through_feature_baseline(oracle_baseline, textured_pair):
    assert oracle_baseline in available()
    img1, img2, K = textured_pair
    estimate = FeatureBaseline(oracle_baseline, max_matches=50).estimate(img1, img2, HOMO8, K)
    assert estimate.ok and estimate.matches == 50 and estimate.inliers == 50
    np.testing.assert_allclose(estimate.t_cam2, HOMO8[5:], atol=1e-9)


def test_the_test_baseline_is_gone_afterwards():  # runs after the test above
    assert "test_oracle" not in MATCHERS.names() and "test_oracle" not in available()


@pytest.mark.parametrize("name", available())
def test_each_baseline_recovers_the_translation_of_a_textured_pair(name, textured_pair):
    img1, img2, K = textured_pair
    estimate = FeatureBaseline(name).estimate(img1, img2, HOMO8, K)
    truth = HOMO8[5:]
    assert estimate.ok and estimate.inliers >= 20, estimate
    error = np.linalg.norm(estimate.t_cam2 - truth)
    assert error < 0.05 * np.linalg.norm(truth), (name, estimate.t_cam2, truth)
