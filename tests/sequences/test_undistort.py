"""Undistortion into the network camera (``posenet_lab.sequences.undistort``): verified, not assumed.

The cameras are the published UZH-FPV indoor-45° cam0 (Kalibr equidistant) and a EuRoC-like radtan cam0.
Pixel centres are at integer coordinates throughout (OpenCV's convention).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from posenet_lab.geometry.camera import Intrinsics
from posenet_lab.sequences.sequence import CameraModel, SequenceError
from posenet_lab.sequences.undistort import Resampler

UZH_INDOOR_45_CAM0 = CameraModel(
    640, 480, 275.46015578667294, 274.9948095922592, 315.958384100568, 242.7123497822731, "equidistant",
    (-6.545154718304953e-06, -0.010379525898159981, 0.014935312423953146, -0.005639061406567785))
EUROC_CAM0 = CameraModel(752, 480, 458.654, 457.296, 367.215, 248.375, "radtan",
                         (-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05))
CAMERAS = {"equidistant": UZH_INDOOR_45_CAM0, "radtan": EUROC_CAM0}
ROTATIONS = {"identity": None, "rotated": cv2.Rodrigues(np.deg2rad(9.0) * np.array([0.6, -0.48, 0.64]))[0]}


def kalibr_projection(camera: CameraModel, points: np.ndarray) -> np.ndarray:
    """The published models' equations (Kalibr / OpenCV), written out independently of OpenCV."""
    x, y = points[:, 0] / points[:, 2], points[:, 1] / points[:, 2]
    k = camera.coefficients
    if camera.distortion == "equidistant":
        r = np.hypot(x, y)
        theta = np.arctan(r)
        t2 = theta ** 2
        theta_d = theta * (1 + k[0] * t2 + k[1] * t2 ** 2 + k[2] * t2 ** 3 + k[3] * t2 ** 4)
        scale = np.where(r > 0, theta_d / np.maximum(r, 1e-300), 1.0)
        xd, yd = x * scale, y * scale
    else:
        r2 = x ** 2 + y ** 2
        k3 = k[4] if len(k) > 4 else 0.0
        radial = 1 + k[0] * r2 + k[1] * r2 ** 2 + k3 * r2 ** 3
        xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x ** 2)
        yd = y * radial + k[2] * (r2 + 2 * y ** 2) + 2 * k[3] * x * y
    return np.stack([camera.fx * xd + camera.cx, camera.fy * yd + camera.cy], axis=-1)


def target_rays(target: Intrinsics, rotation: np.ndarray | None, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Back-projected rays (camera frame) of target pixels ``(u, v)``: ``camera_R_target @ K_t⁻¹ [u, v, 1]``."""
    rays = np.stack([(u - target.cx) / target.fx, (v - target.cy) / target.fy, np.ones_like(u)], axis=-1)
    return rays if rotation is None else rays @ rotation  # row form of rotation.T @ ray


def render_dots(shape: tuple[int, int], centres: np.ndarray, sigma: float) -> np.ndarray:
    """uint8 image with Gaussian dots (peak 250) at sub-pixel ``centres (N, 2)`` (u, v)."""
    h, w = shape
    image = np.zeros(shape)
    radius = int(np.ceil(4 * sigma))
    for cu, cv_ in centres:
        u0, v0 = int(round(cu)), int(round(cv_))
        us = np.arange(u0 - radius, u0 + radius + 1)
        vs = np.arange(v0 - radius, v0 + radius + 1)
        du, dv = np.meshgrid(us - cu, vs - cv_)
        image[vs[0]:vs[-1] + 1, us[0]:us[-1] + 1] += 250 * np.exp(-(du ** 2 + dv ** 2) / (2 * sigma ** 2))
    return np.clip(np.round(image), 0, 255).astype(np.uint8)


def centroid(image: np.ndarray, centre: np.ndarray, radius: int) -> np.ndarray:
    u0, v0 = int(round(centre[0])), int(round(centre[1]))
    patch = image[v0 - radius:v0 + radius + 1, u0 - radius:u0 + radius + 1].astype(np.float64)
    vs, us = np.mgrid[v0 - radius:v0 + radius + 1, u0 - radius:u0 + radius + 1]
    return np.array([(patch * us).sum(), (patch * vs).sum()]) / patch.sum()


@pytest.mark.parametrize("rotation", list(ROTATIONS))
@pytest.mark.parametrize("model", list(CAMERAS))
def test_dots_land_where_the_target_projects_them(model, rotation):
    camera, R = CAMERAS[model], ROTATIONS[rotation]
    target = Intrinsics()
    resampler = Resampler(camera, target, R)
    # 3-D points in front of the camera on a grid over the target view, at varied depths.
    u, v = (g.ravel() for g in np.meshgrid(np.linspace(22, 297, 8), np.linspace(20, 203, 6)))
    depth = np.random.default_rng(0).uniform(0.5, 8.0, len(u))
    points = target_rays(target, R, u, v) * depth[:, None]
    expected = resampler.project_to_target(points)
    np.testing.assert_allclose(expected, np.stack([u, v], -1), atol=1e-9)  # pinhole target, rotation applied
    source = resampler.project_to_source(points)
    sigma, radius = 2.0, 12
    keep = ((source[:, 0] > 5 * sigma) & (source[:, 0] < camera.width - 1 - 5 * sigma)
            & (source[:, 1] > 5 * sigma) & (source[:, 1] < camera.height - 1 - 5 * sigma))
    assert keep.sum() >= 30, "too few dots inside the source image to test"
    out = resampler(render_dots((camera.height, camera.width), source[keep], sigma))
    found = np.array([centroid(out, p, radius) for p in expected[keep]])
    error = np.linalg.norm(found - expected[keep], axis=1)
    assert error.max() < 0.5, f"dot centroids off by up to {error.max():.3f} px"
    assert np.median(error) < 0.1


@pytest.mark.parametrize("rotation", list(ROTATIONS))
@pytest.mark.parametrize("model", list(CAMERAS))
def test_map_is_the_source_projection_of_each_target_ray(model, rotation):
    camera, R = CAMERAS[model], ROTATIONS[rotation]
    target = Intrinsics()
    resampler = Resampler(camera, target, R)
    v, u = np.mgrid[0:target.height, 0:target.width].astype(np.float64)
    valid = resampler.valid_mask()
    assert valid.mean() > 0.8
    points = target_rays(target, R, u[valid], v[valid])
    source = resampler.project_to_source(points)
    np.testing.assert_allclose(source, kalibr_projection(camera, points), atol=1e-6)  # OpenCV = the model
    mapped = np.stack([resampler.map_x[valid], resampler.map_y[valid]], -1)
    assert np.abs(mapped - source).max() < 0.01


def test_resampling_is_bilinear_at_the_map():
    resampler = Resampler(UZH_INDOOR_45_CAM0)
    rng = np.random.default_rng(1)
    image = cv2.GaussianBlur(rng.integers(0, 256, (480, 640), dtype=np.uint8), (0, 0), 1.5)
    out = resampler(image).astype(np.float64)
    x, y = resampler.map_x.astype(np.float64), resampler.map_y.astype(np.float64)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    x1, y1 = np.minimum(x0 + 1, 639), np.minimum(y0 + 1, 479)  # weight 0 there when x0 is the last column
    img = image.astype(np.float64)
    ref = (img[y0, x0] * (1 - fx) * (1 - fy) + img[y0, x1] * fx * (1 - fy)
           + img[y1, x0] * (1 - fx) * fy + img[y1, x1] * fx * fy)
    assert resampler.valid_mask().all()
    assert np.abs(out - ref).max() <= 1.0


def test_identical_pinhole_reproduces_the_image():
    target = Intrinsics()
    camera = CameraModel(target.width, target.height, target.fx, target.fy, target.cx, target.cy)
    resampler = Resampler(camera, target)
    image = np.random.default_rng(2).integers(0, 256, (target.height, target.width), dtype=np.uint8)
    out = resampler(image)
    assert out.shape == image.shape and out.dtype == np.uint8
    np.testing.assert_array_equal(out[1:-1, 1:-1], image[1:-1, 1:-1])
    assert resampler.valid_mask().all()


def test_valid_mask_of_a_target_wider_than_the_source():
    camera = CameraModel(640, 480, 400.0, 400.0, 319.5, 239.5)  # ±38.6° horizontally
    target = Intrinsics(fx=100.0, fy=100.0)  # ±58° horizontally
    resampler = Resampler(camera, target)
    mask = resampler.valid_mask()
    assert mask.shape == (224, 320) and mask.dtype == bool
    # source u = 4 (u_t - 159.5) + 319.5 in [0, 639] <=> u_t in 80..239; v = 4 (v_t - 111.5) + 239.5 <=> 52..171
    expected = np.zeros_like(mask)
    expected[52:172, 80:240] = True
    np.testing.assert_array_equal(mask, expected)
    out = resampler(np.full((480, 640), 255, np.uint8))
    assert (out[mask] == 255).all() and (out[~mask] == 0).all()


def test_rays_behind_the_camera_and_beyond_the_fold_are_invalid():
    # A target turned 80° away from the optical axis: its upper rows look behind the camera.
    R = cv2.Rodrigues(np.array([np.deg2rad(80.0), 0.0, 0.0]))[0]
    resampler = Resampler(EUROC_CAM0, Intrinsics(), R)
    v, u = np.mgrid[0:224, 0:320].astype(np.float64)
    behind = target_rays(Intrinsics(), R, u, v)[..., 2] <= 0
    assert behind.any() and not resampler.valid_mask()[behind].any()
    assert np.isnan(resampler.project_to_source(np.array([[0.1, 0.2, -1.0]]))).all()  # OpenCV would mirror it
    # radtan with k1 = -0.4 folds over at r = 1/sqrt(1.2): wider rays map back into the image.
    folding = CameraModel(640, 480, 300.0, 300.0, 319.5, 239.5, "radtan", (-0.4, 0.0, 0.0, 0.0))
    wide = Intrinsics(fx=70.0, fy=70.0)
    resampler = Resampler(folding, wide)
    assert resampler.monotonic_limit() == pytest.approx(1 / np.sqrt(1.2))
    r = np.hypot(*target_rays(wide, None, u, v)[..., :2].transpose(2, 0, 1))
    inside = (resampler.map_x >= 0) & (resampler.map_y >= 0)
    mask = resampler.valid_mask()
    assert not mask[r >= resampler.monotonic_limit()].any()
    assert mask[r < 0.85].all()
    assert (resampler(np.full((480, 640), 255, np.uint8))[~mask] == 0).all()
    # Without the fold test, OpenCV's map would put these rays inside the image.
    raw_x, raw_y = cv2.initUndistortRectifyMap(folding.matrix(), np.array(folding.coefficients), None,
                                               np.array([[70.0, 0, 159.5], [0, 70.0, 111.5], [0, 0, 1]]),
                                               (320, 224), cv2.CV_32FC1)
    folded = (r > 1.2) & (raw_x >= 0) & (raw_x <= 639) & (raw_y >= 0) & (raw_y <= 479)
    assert folded.any() and not inside[folded].any()


def test_wrong_image_size_names_both_sizes():
    resampler = Resampler(UZH_INDOOR_45_CAM0)
    with pytest.raises(SequenceError, match=r"752x480.*640x480"):
        resampler(np.zeros((480, 752), np.uint8))
    with pytest.raises(SequenceError, match="640x480"):
        resampler(np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(SequenceError, match="uint8"):
        resampler(np.zeros((480, 640), np.float32))
    with pytest.raises(SequenceError, match="rotation"):
        Resampler(UZH_INDOOR_45_CAM0, rotation=2 * np.eye(3))
