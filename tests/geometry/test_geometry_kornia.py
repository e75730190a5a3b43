"""posenet_lab.geometry against kornia, an independent implementation of the same geometry.

Conventions matched here (read from both docstrings):

- Warping: ``warp_by_homography(src, src_H_dst)`` takes the *destination -> source* pixel homography (output pixel
  ``p`` samples ``src`` at ``src_H_dst @ p``); kornia's ``warp_perspective(src, M, dsize)`` takes the *source ->
  destination* pixel homography and samples at ``M⁻¹ p``. So ``M = src_H_dst⁻¹``. Both put pixel centres at
  integer coordinates, sample bilinearly with ``align_corners=True`` and read zeros outside.
- Rotations: our ``euler_to_rotation(roll, pitch, yaw)`` is the *passive* ``cam_R_world = R_x R_y R_z``
  (docs/conventions.md); kornia's ``quaternion_from_euler(roll, pitch, yaw)`` is the *active* ``R_z(yaw) R_y(pitch)
  R_x(roll)`` (w-first Hamilton quaternions). Each passive elementary matrix is the transpose of the active one, so
  ``cam_R_world = kornia_R.T`` for the same three angles (kornia's matrix is ``world_R_cam``).

One deliberate difference is pinned below: a destination pixel whose ray meets the plane behind the source camera
(``w <= 0`` after ``src_H_dst``) reads 0 and is marked invalid by ours, while kornia, for which ``H`` and ``-H`` are
the same warp, samples the projectively mirrored point.
"""

from __future__ import annotations

import math

import pytest
import torch

kornia = pytest.importorskip("kornia")

from kornia.geometry.camera.perspective import project_points  # noqa: E402
from kornia.geometry.conversions import (  # noqa: E402
    euler_from_quaternion,
    quaternion_from_euler,
    quaternion_to_rotation_matrix,
    rotation_matrix_to_quaternion,
)
from kornia.geometry.homography import find_homography_dlt  # noqa: E402
from kornia.geometry.linalg import transform_points  # noqa: E402
from kornia.geometry.transform import warp_perspective  # noqa: E402

from posenet_lab.geometry import (  # noqa: E402
    Intrinsics,
    euler_to_rotation,
    homo8_from_poses,
    homography_from_homo8,
    homography_from_rtn,
    inverse_3x3,
    pixel_homography,
    relative_pose,
    rotation_to_euler,
    transform_pixels,
    warp_by_homography,
    wrap_angle,
)

DEG = math.pi / 180
# Half-widths of a homo8 in the paper's envelope: tilt ±25°, relative rotation and translation of one pair.
ENVELOPE = torch.tensor([25 * DEG, 25 * DEG, 5 * DEG, 5 * DEG, 10 * DEG, 0.3, 0.3, 0.15], dtype=torch.float64)


def random_homo8(count: int, generator: torch.Generator, scale: float = 1.0) -> torch.Tensor:
    """``(count, 8)`` homo8 uniform in ``scale`` times the envelope."""
    return (torch.rand(count, 8, generator=generator, dtype=torch.float64) * 2 - 1) * ENVELOPE * scale


def smooth_images(count: int, channels: int, height: int, width: int, generator: torch.Generator) -> torch.Tensor:
    """``(count, channels, H, W)`` float64 in [0, 1], noise averaged over 5 x 5 (bilinear sampling of white noise
    would be dominated by its own aliasing)."""
    noise = torch.rand(count, channels, height + 4, width + 4, generator=generator, dtype=torch.float64)
    return torch.nn.functional.avg_pool2d(noise, 5, stride=1)


def kornia_warp(src: torch.Tensor, src_H_dst: torch.Tensor, out_hw: tuple[int, int]) -> torch.Tensor:
    """kornia's warp of ``src`` into the destination, from our destination -> source homography."""
    return warp_perspective(src, inverse_3x3(src_H_dst), out_hw, mode="bilinear", padding_mode="zeros",
                            align_corners=True)


def interior(src_H_dst: torch.Tensor, src_hw: tuple[int, int], out_hw: tuple[int, int]) -> torch.Tensor:
    """``(B, 1, H, W)`` bool: the destination pixels that sample in front of the camera and at least one pixel
    inside the source (so that no zero padding enters the bilinear blend)."""
    xyw = transform_pixels(src_H_dst, *out_hw)
    w = xyw[..., 2]
    xy = xyw[..., :2] / w.unsqueeze(-1)
    height, width = src_hw
    inside = (xy[..., 0] >= 1) & (xy[..., 0] <= width - 2) & (xy[..., 1] >= 1) & (xy[..., 1] <= height - 2)
    return (inside & (w > 0)).unsqueeze(1)


@pytest.mark.parametrize("scale", [1.0, 3.0])
def test_warp_matches_kornia_on_plane_homographies(scale):
    generator = torch.Generator().manual_seed(int(10 * scale))
    intrinsics = Intrinsics()
    height, width = intrinsics.height, intrinsics.width
    src_H_dst = pixel_homography(homography_from_homo8(random_homo8(6, generator, scale)), intrinsics.matrix())
    src = smooth_images(6, 2, height, width, generator)
    ours, valid = warp_by_homography(src, src_H_dst)
    theirs = kornia_warp(src, src_H_dst, (height, width))
    mask = interior(src_H_dst, (height, width), (height, width))
    assert mask.float().mean() > 0.3
    assert bool(valid.bool()[mask].all())
    torch.testing.assert_close(ours * mask, theirs * mask, rtol=0, atol=1e-10)
    # At the border both blend in the same zero padding: all pixels agree wherever the sample is in front of the
    # camera (behind it they differ by design, see the last warp test).
    front = (transform_pixels(src_H_dst, height, width)[..., 2] > 0).unsqueeze(1)
    torch.testing.assert_close(ours * front, theirs * front, rtol=0, atol=1e-10)


def test_warp_matches_kornia_on_generic_homographies_and_other_sizes():
    """Random homographies near the identity (shear, scale, perspective), a source and a destination of
    different sizes, float32 as in training (tolerance: float32 sampling coordinates)."""
    generator = torch.Generator().manual_seed(1)
    src_hw, out_hw = (48, 72), (40, 56)
    perturbation = torch.randn(8, 3, 3, generator=generator, dtype=torch.float64)
    perturbation *= torch.tensor([[0.1, 0.1, 4.0], [0.1, 0.1, 4.0], [1e-3, 1e-3, 0.05]], dtype=torch.float64)
    src_H_dst = torch.eye(3, dtype=torch.float64) + perturbation
    src = smooth_images(8, 1, *src_hw, generator)
    mask = interior(src_H_dst, src_hw, out_hw)
    assert mask.float().mean() > 0.5
    ours64, _ = warp_by_homography(src, src_H_dst, out_hw=out_hw)
    torch.testing.assert_close(ours64 * mask, kornia_warp(src, src_H_dst, out_hw) * mask, rtol=0, atol=1e-10)
    ours32, _ = warp_by_homography(src.float(), src_H_dst.float(), out_hw=out_hw)
    theirs32 = kornia_warp(src.float(), src_H_dst.float(), out_hw)
    torch.testing.assert_close(ours32 * mask, theirs32 * mask, rtol=0, atol=2e-4)


def test_warp_gradients_match_kornia():
    """Our hand-written backward of the perspective division against kornia's autograd, for the homography and
    the image (float64)."""
    generator = torch.Generator().manual_seed(2)
    intrinsics = Intrinsics(fx=39.5, fy=39.5, cx=39.5, cy=27.5, width=80, height=56)
    src_H_dst = pixel_homography(homography_from_homo8(random_homo8(3, generator)), intrinsics.matrix())
    src = smooth_images(3, 1, 56, 80, generator)
    weights = torch.rand(3, 1, 56, 80, generator=generator, dtype=torch.float64)
    grads = []
    for warp in (lambda s, h: warp_by_homography(s, h, with_valid=False)[0], lambda s, h: kornia_warp(s, h, (56, 80))):
        s, h = src.clone().requires_grad_(), src_H_dst.clone().requires_grad_()
        (warp(s, h) * weights).sum().backward()
        grads.append((s.grad, h.grad))
    (ours_src, ours_h), (theirs_src, theirs_h) = grads
    torch.testing.assert_close(ours_src, theirs_src, rtol=0, atol=1e-10)
    torch.testing.assert_close(ours_h, theirs_h, rtol=1e-7, atol=1e-9)


def test_behind_the_camera_ours_masks_where_kornia_samples_the_mirrored_point():
    """The one difference: with the horizon in view, pixels past it have ``w <= 0``. Ours reads 0 there (valid 0);
    kornia samples ``(x / w, y / w)``, a point in front of the image mirrored through the centre of projection."""
    height, width = 60, 80
    src = smooth_images(1, 1, height, width, torch.Generator().manual_seed(3)) + 0.5  # no zeros of its own
    centre = torch.tensor([[1.0, 0, 39.5], [0, 1.0, 29.5], [0, 0, 1.0]], dtype=torch.float64)
    tilt = torch.tensor([[1.0, 0, 0], [0, 1.0, 0], [0, -0.2, 1.0]], dtype=torch.float64)  # w = 1 - (v - 29.5) / 5
    src_H_dst = (centre @ tilt @ inverse_3x3(centre))[None]
    behind = (transform_pixels(src_H_dst, height, width)[..., 2] <= 0).unsqueeze(1)
    ours, valid = warp_by_homography(src, src_H_dst)
    theirs = kornia_warp(src, src_H_dst, (height, width))
    assert 0.3 < behind.float().mean() < 0.5
    assert bool((ours[behind] == 0).all()) and bool((valid[behind] == 0).all())
    assert (theirs[behind] > 0).float().mean() > 0.8  # kornia: mirrored samples
    front = interior(src_H_dst, (height, width), (height, width))
    torch.testing.assert_close(ours * front, theirs * front, rtol=0, atol=1e-10)
    # For kornia -H is the same warp; for ours the sign says which side of the camera is in front.
    torch.testing.assert_close(kornia_warp(src, -src_H_dst, (height, width)), theirs, rtol=0, atol=1e-12)
    flipped, flipped_valid = warp_by_homography(src, -src_H_dst)
    assert bool((flipped[front] == 0).all()) and bool((flipped_valid[behind] == 1).any())


def random_poses(count: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Pose rows ``(count, 6)`` of camera 1 (tilt ±25°, any yaw, 1 to 3 above the plane) and a nearby camera 2."""
    u = lambda *shape: torch.rand(*shape, generator=generator, dtype=torch.float64) * 2 - 1  # noqa: E731
    pose1 = torch.cat([u(count, 2) * 25 * DEG, u(count, 1) * math.pi, u(count, 2) * 0.5, -2 + u(count, 1)], -1)
    delta = torch.cat([u(count, 2) * 5 * DEG, u(count, 1) * 10 * DEG, u(count, 3) * 0.2], -1)
    return pose1, pose1 + delta


def kornia_project(pose: torch.Tensor, points_world: torch.Tensor, K: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """Pixels ``(B, N, 2)`` and depths ``(B, N)`` of world points ``(B, N, 3)`` seen from pose rows ``(B, 6)``, with
    kornia's rotation (``world_R_cam`` of the Euler angles), rigid transform and pinhole projection only."""
    quaternion = torch.stack(quaternion_from_euler(*pose[:, :3].unbind(-1)), dim=-1)
    cam_R_world = quaternion_to_rotation_matrix(quaternion).transpose(-1, -2)
    cam_T_world = torch.zeros(len(pose), 4, 4, dtype=pose.dtype)
    cam_T_world[:, :3, :3] = cam_R_world
    cam_T_world[:, :3, 3] = -(cam_R_world @ pose[:, 3:, None])[..., 0]
    cam_T_world[:, 3, 3] = 1
    points_cam = transform_points(cam_T_world, points_world)
    return project_points(points_cam, K.expand(len(pose), 1, 3, 3)), points_cam[..., 2]


def test_plane_homography_maps_points_as_kornia_projects_them():
    """relative_pose -> homography_from_rtn -> pixel_homography (and the homo8 path) against points of the plane
    z = 0 projected into both cameras by kornia."""
    generator = torch.Generator().manual_seed(4)
    K = Intrinsics().matrix()
    pose1, pose2 = random_poses(16, generator)
    below = pose1[:, None, 3:5] + (torch.rand(16, 200, 2, generator=generator, dtype=torch.float64) * 2 - 1) * 1.5
    points_world = torch.cat([below, torch.zeros(16, 200, 1, dtype=torch.float64)], dim=-1)
    p1, depth1 = kornia_project(pose1, points_world, K)
    p2, depth2 = kornia_project(pose2, points_world, K)
    assert bool((depth1 > 0).all() and (depth2 > 0).all())
    for cam2_H_cam1 in (homography_from_rtn(*relative_pose(pose1, pose2)),
                        homography_from_homo8(homo8_from_poses(pose1, pose2))):
        cam2_Hpix_cam1 = pixel_homography(cam2_H_cam1, K)
        mapped = torch.cat([p1, torch.ones_like(p1[..., :1])], dim=-1) @ cam2_Hpix_cam1.transpose(-1, -2)
        assert bool((mapped[..., 2] > 0).all())  # in front of camera 2: the sign our warp relies on
        torch.testing.assert_close(mapped[..., :2] / mapped[..., 2:], p2, rtol=0, atol=1e-8)
        fitted = find_homography_dlt(p1, p2)
        torch.testing.assert_close(fitted / fitted[:, 2:, 2:], cam2_Hpix_cam1 / cam2_Hpix_cam1[:, 2:, 2:],
                                   rtol=1e-6, atol=1e-8)


def random_euler(count: int, generator: torch.Generator, pitch_limit: float) -> torch.Tensor:
    """``(count, 3)`` roll, yaw in (-pi, pi), pitch in ±``pitch_limit``."""
    u = torch.rand(count, 3, generator=generator, dtype=torch.float64) * 2 - 1
    return u * torch.tensor([math.pi, pitch_limit, math.pi], dtype=torch.float64)


def kornia_world_R_cam(euler: torch.Tensor) -> torch.Tensor:
    return quaternion_to_rotation_matrix(torch.stack(quaternion_from_euler(*euler.unbind(-1)), dim=-1))


def kornia_euler(world_R_cam: torch.Tensor) -> torch.Tensor:
    return torch.stack(euler_from_quaternion(*rotation_matrix_to_quaternion(world_R_cam).unbind(-1)), dim=-1)


def test_euler_to_rotation_is_the_transpose_of_kornias_zyx_rotation():
    generator = torch.Generator().manual_seed(5)
    euler = random_euler(500, generator, pitch_limit=math.pi)  # any angles, also outside the canonical ranges
    torch.testing.assert_close(euler_to_rotation(euler), kornia_world_R_cam(euler).transpose(-1, -2),
                               rtol=0, atol=1e-14)
    # The elementary matrices of docs/conventions.md, one angle at a time.
    angle = torch.tensor(0.3, dtype=torch.float64)
    c, s = torch.cos(angle), torch.sin(angle)
    elementary = {
        0: [[1, 0, 0], [0, c, s], [0, -s, c]],
        1: [[c, 0, -s], [0, 1, 0], [s, 0, c]],
        2: [[c, s, 0], [-s, c, 0], [0, 0, 1]],
    }
    for axis, rows in elementary.items():
        matrix = torch.stack([torch.stack([torch.as_tensor(x, dtype=torch.float64) for x in row]) for row in rows])
        single = torch.zeros(3, dtype=torch.float64)
        single[axis] = angle
        torch.testing.assert_close(euler_to_rotation(single), matrix, rtol=0, atol=1e-15)
        torch.testing.assert_close(kornia_world_R_cam(single[None])[0].T, matrix, rtol=0, atol=1e-15)


def test_rotation_to_euler_agrees_with_kornia_and_round_trips():
    generator = torch.Generator().manual_seed(6)
    euler = random_euler(500, generator, pitch_limit=math.pi / 2 - 1e-3)  # canonical, away from gimbal lock
    # ours -> kornia: our matrix, read back by kornia, gives the same angles
    torch.testing.assert_close(kornia_euler(euler_to_rotation(euler).transpose(-1, -2)), euler, rtol=0, atol=1e-9)
    # kornia -> ours
    torch.testing.assert_close(rotation_to_euler(kornia_world_R_cam(euler).transpose(-1, -2)), euler,
                               rtol=0, atol=1e-9)
    # Outside the canonical ranges both return the same canonical triple of the same rotation.
    wide = random_euler(500, generator, pitch_limit=math.pi)
    ours = rotation_to_euler(euler_to_rotation(wide))
    theirs = kornia_euler(kornia_world_R_cam(wide))
    assert bool((ours[:, 1].abs() <= math.pi / 2).all())
    torch.testing.assert_close(wrap_angle(ours - theirs), torch.zeros_like(ours), rtol=0, atol=1e-7)
    torch.testing.assert_close(euler_to_rotation(ours), euler_to_rotation(wide), rtol=0, atol=1e-12)
