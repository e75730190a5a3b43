import math

import cv2
import numpy as np
import pytest
import torch

from posenet_lab import geometry as G

torch.manual_seed(0)


def random_poses(n: int, dtype=torch.float64) -> torch.Tensor:
    euler = (torch.rand(n, 3, dtype=dtype) * 2 - 1) * torch.tensor([0.5, 0.5, math.pi], dtype=dtype)
    xy = torch.randn(n, 2, dtype=dtype) * 0.3
    z = -(0.5 + torch.rand(n, 1, dtype=dtype))
    return torch.cat([euler, xy, z], dim=-1)


def test_euler_matches_elementary_product():
    roll, pitch, yaw = 0.3, -0.2, 2.5
    c, s = math.cos, math.sin
    Rz = torch.tensor([[c(yaw), s(yaw), 0], [-s(yaw), c(yaw), 0], [0, 0, 1]], dtype=torch.float64)
    Ry = torch.tensor([[c(pitch), 0, -s(pitch)], [0, 1, 0], [s(pitch), 0, c(pitch)]], dtype=torch.float64)
    Rx = torch.tensor([[1, 0, 0], [0, c(roll), s(roll)], [0, -s(roll), c(roll)]], dtype=torch.float64)
    R = G.euler_to_rotation(torch.tensor([roll, pitch, yaw], dtype=torch.float64))
    torch.testing.assert_close(R, Rx @ Ry @ Rz)


@pytest.mark.parametrize("shape", [(5,), (2, 3), ()])
def test_euler_round_trip_and_orthonormal(shape):
    euler = (torch.rand(*shape, 3, dtype=torch.float64) * 2 - 1) * torch.tensor([3.0, 1.5, 3.1])
    R = G.euler_to_rotation(euler)
    torch.testing.assert_close(R @ R.transpose(-1, -2), torch.eye(3, dtype=torch.float64).expand_as(R))
    torch.testing.assert_close(G.rotation_to_euler(R), euler)


def test_plane_normal_is_third_column_and_inverts():
    euler = random_poses(10)[:, :3]
    n = G.plane_normal_in_camera(euler[:, :2])
    torch.testing.assert_close(n, G.euler_to_rotation(euler)[:, :, 2])
    torch.testing.assert_close(G.tilt_from_plane_normal(n), euler[:, :2])


def test_euler_rates_follow_body_rates():
    """d(cam_R_world)/dt = -[w]x cam_R_world for body rates w."""
    euler = torch.tensor([0.3, -0.4, 1.0], dtype=torch.float64)
    w = torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64)
    h = 1e-6
    R0 = G.euler_to_rotation(euler)
    R1 = G.euler_to_rotation(euler + h * G.euler_rates_from_body_rates(euler, w))
    skew = torch.tensor([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]], dtype=torch.float64)
    torch.testing.assert_close((R1 - R0) / h, -skew @ R0, atol=1e-5, rtol=0)


def test_pair_homography_maps_plane_points():
    """x2 ~ H x1 for points of the plane z = 0 seen by both cameras."""
    pose1, pose2 = random_poses(4), random_poses(4)
    H = G.homography_from_rtn(*G.relative_pose(pose1, pose2))
    XY1 = torch.cat([torch.randn(4, 2, dtype=torch.float64), torch.ones(4, 1, dtype=torch.float64)], -1)
    x1 = (G.camera_H_plane(pose1) @ XY1[..., None])[..., 0]
    x2 = (G.camera_H_plane(pose2) @ XY1[..., None])[..., 0]
    x2_pred = (H @ x1[..., None])[..., 0]
    torch.testing.assert_close(x2_pred[:, :2] / x2_pred[:, 2:], x2[:, :2] / x2[:, 2:])


def test_homo8_round_trip_and_inverse():
    pose1, pose2 = random_poses(6), random_poses(6)
    homo8 = G.homo8_from_poses(pose1, pose2)
    R, t, n = G.rtn_from_homo8(homo8)
    R_ref, t_ref, n_ref = G.relative_pose(pose1, pose2)
    torch.testing.assert_close(R, R_ref)
    torch.testing.assert_close(t, t_ref)
    torch.testing.assert_close(n, n_ref)
    torch.testing.assert_close(G.invert_homo8(homo8), G.homo8_from_poses(pose2, pose1))
    H12 = G.homography_from_homo8(homo8)
    H21 = G.homography_from_homo8(G.invert_homo8(homo8))
    product = H21 @ H12
    product = product / product[:, 2:3, 2:3]
    torch.testing.assert_close(product, torch.eye(3, dtype=torch.float64).expand(6, 3, 3))


def test_inverse_3x3_matches_linalg():
    M = torch.randn(7, 3, 3, dtype=torch.float64) + 3 * torch.eye(3, dtype=torch.float64)
    torch.testing.assert_close(G.inverse_3x3(M), torch.linalg.inv(M))


def test_compose_translation_reaches_ground_truth():
    """Adding the ground-truth increment, expressed in camera 1's frame, to a zero guess gives t."""
    homo8 = G.homo8_from_poses(random_poses(5), random_poses(5))
    R, t, _ = G.rtn_from_homo8(homo8)
    delta_cam1 = (R.transpose(-1, -2) @ t[..., None])[..., 0]
    torch.testing.assert_close(G.compose_translation(torch.zeros_like(t), R, delta_cam1), t)
    torch.testing.assert_close(G.compose_translation(t, R, torch.zeros_like(t)), t)


def test_mid_target_wraps_yaw():
    poses = torch.zeros(4, 6, dtype=torch.float64)
    poses[:, 5] = -1
    poses[0, 2], poses[1, 2] = math.pi - 0.01, -math.pi + 0.01
    pose1, _ = G.exposure_poses(poses, "mid")
    assert abs(abs(pose1[2].item()) - math.pi) < 1e-9


def test_warp_round_trip_and_mask():
    v, u = torch.meshgrid(torch.arange(40.0), torch.arange(60.0), indexing="ij")
    img = (0.5 + 0.25 * torch.sin(u / 6) * torch.cos(v / 5)).double().expand(2, 1, 40, 60)
    H = torch.eye(3, dtype=torch.float64).repeat(2, 1, 1)
    H[:, 0, 2] = torch.tensor([3.5, -2.0])
    H[:, 2, 0] = 1e-4
    warped, valid = G.warp_by_homography(img, H)
    back, valid_back = G.warp_by_homography(warped, G.inverse_3x3(H))
    interior = (valid_back > 0) & (G.warp_by_homography(valid, G.inverse_3x3(H))[0] > 0.999)
    assert interior.float().mean() > 0.7
    assert (back - img).abs()[interior].max() < 0.01
    assert valid[0, 0, :, -1].sum() == 0  # shifted 3.5 px right: the last columns sample outside
    same, all_valid = G.warp_by_homography(img, torch.eye(3, dtype=torch.float64).repeat(2, 1, 1))
    torch.testing.assert_close(same, img)
    assert bool(all_valid.all())


def test_warp_matches_cv2_warp_perspective():
    rng = np.random.default_rng(0)
    src = cv2.GaussianBlur(rng.random((50, 70)).astype(np.float32), (0, 0), 2)
    H = np.array([[0.9, 0.05, 3.0], [-0.04, 1.1, 2.0], [1e-4, -2e-4, 1.0]])
    ref = cv2.warpPerspective(src, H, (64, 48), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    out, valid = G.warp_by_homography(torch.tensor(src)[None, None], torch.tensor(H)[None], (48, 64))
    inside = valid[0, 0].bool().numpy()
    assert np.abs(out[0, 0].numpy() - ref)[inside].max() < 2e-3


def test_warp_gradcheck():
    img = torch.rand(1, 1, 6, 7, dtype=torch.float64, requires_grad=True)
    homo8 = torch.tensor([[0.1, -0.1, 0.02, 0.01, 0.03, 0.02, -0.01, 0.01]], dtype=torch.float64, requires_grad=True)
    K = G.Intrinsics(fx=3.0, fy=3.0, cx=3.0, cy=2.5, width=7, height=6).matrix()

    def f(image, h8):
        warped, _ = G.warp_by_homography(image, G.pixel_homography(G.homography_from_homo8(h8), K))
        return warped

    assert torch.autograd.gradcheck(f, (img, homo8), eps=1e-6, atol=1e-4)


def test_motion_flow_of_identity_and_shift():
    H = torch.eye(3, dtype=torch.float64)[None]
    assert G.motion_flow(H, 4, 5).abs().max() == 0
    H[0, 0, 2] = 2.0
    torch.testing.assert_close(G.motion_flow(H, 4, 5)[..., 0], torch.full((1, 4, 5), 2.0, dtype=torch.float64))


def test_bad_shapes_name_the_tensor():
    with pytest.raises(ValueError, match="euler_rpy"):
        G.euler_to_rotation(torch.zeros(4, 2))
    with pytest.raises(ValueError, match="homo8"):
        G.rtn_from_homo8(torch.zeros(3, 7))
    with pytest.raises(ValueError, match="src_H_dst"):
        G.warp_by_homography(torch.zeros(1, 1, 4, 4), torch.zeros(3, 3))


def test_intrinsics_default_and_mismatch():
    K = G.Intrinsics().matrix()
    assert K[0, 0] == 159.5 and K[0, 2] == 159.5 and K[1, 2] == 111.5
    with pytest.raises(ValueError, match="cx"):
        G.Intrinsics(width=640, height=480)


class _Warp(torch.nn.Module):
    def forward(self, image, src_H_dst):
        return G.warp_by_homography(image, src_H_dst)


def test_warp_exports_with_dynamic_batch():
    img, H = torch.rand(2, 1, 8, 10), torch.eye(3).repeat(2, 1, 1)
    batch = torch.export.Dim("batch", min=1)
    program = torch.export.export(_Warp(), (img, H), dynamic_shapes=({0: batch}, {0: batch}))
    img5, H5 = torch.rand(5, 1, 8, 10), torch.eye(3).repeat(5, 1, 1)
    H5[:, 0, 2] = 1.5
    for got, want in zip(program.module()(img5, H5), _Warp()(img5, H5)):
        torch.testing.assert_close(got, want)


def test_fixture_ground_truth_warp_explains_pairs(planar_fixture_root):
    """Warping image 2 by the ground truth cuts the photometric error >= 10x against derotation alone."""
    from posenet_lab.data.formats import PlanarPairs
    from data_gen.statistics import photometric_errors

    pairs = PlanarPairs(planar_fixture_root)
    assert len(pairs) == 3
    img1, img2, poses = pairs.batch(0, 3)
    i1 = torch.tensor(img1, dtype=torch.float32)[:, None] / 255
    i2 = torch.tensor(img2, dtype=torch.float32)[:, None] / 255
    for target in ("start", "mid"):
        errors = photometric_errors(i1, i2, torch.tensor(poses), G.Intrinsics().matrix(), target)
        assert errors["derotated"].mean() > 10 * errors["gt"].mean(), target
        assert errors["derotated"].mean() > 0.1
    assert errors["gt"].mean() < 0.005  # mid-exposure target, as the conventions file reports


@pytest.mark.parametrize("threads", [1, 2])
def test_warp_of_a_bf16_feature_map_samples_at_float32_points(threads):
    """Under bf16 autocast the feature maps are bf16: the warp samples them where a float32 warp samples the same
    values (a bf16 sampling grid was off by up to 0.75 here), to bf16's rounding of the result. Channels-last bf16
    maps (``channels_last: true``), which torch's own CPU grid_sample misreads (NaN with two threads), warp alike."""
    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        torch.manual_seed(0)
        features = torch.rand(8, 32, 28, 40).to(torch.bfloat16)
        src_H_dst = torch.eye(3).repeat(8, 1, 1)
        src_H_dst[:, 0, 2], src_H_dst[:, 1, 2] = 1.7, -0.6
        src_H_dst[:, 0, 1], src_H_dst[:, 2, 0] = 0.013, 2e-4
        plain, _ = G.warp_by_homography(features, src_H_dst)
        assert plain.dtype == torch.bfloat16
        reference, _ = G.warp_by_homography(features.float(), src_H_dst)
        assert (plain.float() - reference).abs().max() <= 2**-8  # bf16's rounding of values below 1
        channels_last, _ = G.warp_by_homography(features.to(memory_format=torch.channels_last), src_H_dst)
        assert torch.isfinite(plain).all() and torch.equal(channels_last, plain)
    finally:
        torch.set_num_threads(previous)
