"""Relative pose, plane-induced homographies and the ``homo8`` vector.

For camera 1 (``cam1_R_world``, ``P1_world``) and camera 2 above the plane ``z = 0`` (world z down), normalized
image coordinates satisfy ``x2 ~ cam2_H_cam1 @ x1`` with

    cam2_R_cam1 = cam2_R_world @ cam1_R_worldᵀ
    t_cam2      = cam2_R_world @ (P1 - P2) / d1,   d1 = |z1|   (camera 2 -> camera 1, scaled by d1)
    n_cam1      = cam1_R_world @ [0, 0, 1]
    cam2_H_cam1 = cam2_R_cam1 + t_cam2 @ n_cam1ᵀ

``homo8 = [roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]``: camera 1's tilt, the Z-Y-X Euler angles
of ``cam2_R_cam1`` and ``t_cam2``. A pose row is ``[roll, pitch, yaw, x, y, z]`` (radians, world metres).
"""

from __future__ import annotations

import torch
from torch import Tensor

from .homo8 import homo8_rotation, homo8_tilt, homo8_translation, make_homo8
from .rotations import (
    _check_last_dim,
    _check_matrix,
    euler_to_rotation,
    plane_normal_in_camera,
    rotation_to_euler,
    tilt_from_plane_normal,
)


def inverse_3x3(matrix: Tensor) -> Tensor:
    """Closed-form inverse of ``(..., 3, 3)`` matrices (adjugate / determinant; export-friendly, no LAPACK)."""
    _check_matrix(matrix, "matrix")
    m = matrix
    a, b, c = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    d, e, f = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    g, h, i = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co_a + b * co_b + c * co_c
    adj = torch.stack(
        [
            co_a, c * h - b * i, b * f - c * e,
            co_b, a * i - c * g, c * d - a * f,
            co_c, b * g - a * h, a * e - b * d,
        ],
        dim=-1,
    ).reshape(m.shape)
    return adj / det[..., None, None]


def relative_pose(pose1: Tensor, pose2: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Relative rotation, distance-scaled translation and plane normal between two pose rows.

    Args:
        pose1, pose2: ``(..., 6)`` pose rows ``[roll, pitch, yaw, x, y, z]`` of camera 1 and camera 2.

    Returns:
        ``cam2_R_cam1 (..., 3, 3)``, ``t_cam2 (..., 3)`` (from camera 2 to camera 1, in camera 2's frame, divided
        by camera 1's distance to the plane) and ``n_cam1 (..., 3)``.
    """
    _check_last_dim(pose1, 6, "pose1")
    _check_last_dim(pose2, 6, "pose2")
    cam1_R_world = euler_to_rotation(pose1[..., :3])
    cam2_R_world = euler_to_rotation(pose2[..., :3])
    cam2_R_cam1 = cam2_R_world @ cam1_R_world.transpose(-1, -2)
    d1 = pose1[..., 5:6].abs()
    t_cam2 = (cam2_R_world @ (pose1[..., 3:] - pose2[..., 3:]).unsqueeze(-1)).squeeze(-1) / d1
    n_cam1 = cam1_R_world[..., :, 2]
    return cam2_R_cam1, t_cam2, n_cam1


def homography_from_rtn(cam2_R_cam1: Tensor, t_cam2: Tensor, n_cam1: Tensor) -> Tensor:
    """``cam2_H_cam1 = R + t nᵀ`` in normalized coordinates: ``(..., 3, 3)``."""
    return cam2_R_cam1 + t_cam2.unsqueeze(-1) * n_cam1.unsqueeze(-2)


def homo8_from_poses(pose1: Tensor, pose2: Tensor) -> Tensor:
    """``(..., 6)`` pose rows of camera 1 and camera 2 -> ``(..., 8)`` ground-truth homo8 (camera 1 -> 2)."""
    cam2_R_cam1, t_cam2, _ = relative_pose(pose1, pose2)
    return make_homo8(pose1[..., :2], rotation_to_euler(cam2_R_cam1), t_cam2)


def rtn_from_homo8(homo8: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """``(..., 8)`` homo8 -> ``cam2_R_cam1 (..., 3, 3)``, ``t_cam2 (..., 3)``, ``n_cam1 (..., 3)``."""
    _check_last_dim(homo8, 8, "homo8")
    return (euler_to_rotation(homo8_rotation(homo8)), homo8_translation(homo8),
            plane_normal_in_camera(homo8_tilt(homo8)))


def homography_from_homo8(homo8: Tensor) -> Tensor:
    """``(..., 8)`` homo8 -> ``(..., 3, 3)`` normalized homography ``cam2_H_cam1``."""
    return homography_from_rtn(*rtn_from_homo8(homo8))


def invert_rtn(cam2_R_cam1: Tensor, t_cam2: Tensor, n_cam1: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """The same camera pair seen the other way round: ``(cam1_R_cam2, t_cam1, n_cam2)``.

    ``t_cam1`` is scaled by camera 2's distance ``d2 = d1 * (1 + n_cam2ᵀ t_cam2)``, so that
    ``homography_from_rtn`` of the result is ``cam2_H_cam1⁻¹`` up to scale.
    """
    cam1_R_cam2 = cam2_R_cam1.transpose(-1, -2)
    n_cam2 = (cam2_R_cam1 @ n_cam1.unsqueeze(-1)).squeeze(-1)
    d2_over_d1 = 1.0 + (n_cam2 * t_cam2).sum(-1, keepdim=True)
    t_cam1 = -(cam1_R_cam2 @ t_cam2.unsqueeze(-1)).squeeze(-1) / d2_over_d1
    return cam1_R_cam2, t_cam1, n_cam2


def invert_homo8(homo8: Tensor) -> Tensor:
    """homo8 of the pair camera 1 -> camera 2 -> homo8 of camera 2 -> camera 1 (``(..., 8)``)."""
    cam1_R_cam2, t_cam1, n_cam2 = invert_rtn(*rtn_from_homo8(homo8))
    return make_homo8(tilt_from_plane_normal(n_cam2), rotation_to_euler(cam1_R_cam2), t_cam1)


def compose_translation(t_cam2: Tensor, cam2_R_cam1: Tensor, delta_t_cam1: Tensor) -> Tensor:
    """The cascade's update rule: a translation increment predicted in camera 1's (derotated) frame is rotated
    into camera 2's frame and added, ``t_cam2 + cam2_R_cam1 @ delta_t_cam1``. Shapes ``(..., 3)``."""
    return t_cam2 + (cam2_R_cam1 @ delta_t_cam1.unsqueeze(-1)).squeeze(-1)


def propagate_translation(t_b: Tensor, c_R_b: Tensor, n_b: Tensor, dt_ratio: Tensor | float = 1.0) -> Tensor:
    """The prior pose of the next pair along a flight, at constant world velocity.

    The previous pair (camera ``a`` -> ``b``) gave ``t_b`` (in ``b``'s frame, scaled by ``a``'s distance ``d_a``); the
    next pair is ``b`` -> ``c`` with relative rotation ``c_R_b``.
    Then ``t_c = c_R_b t_b (Δt_bc / Δt_ab) / (1 + n_bᵀ t_b)``:
    rotated into ``c``'s frame, rescaled to the new time step (``dt_ratio``) and to ``b``'s distance
    (``d_b / d_a = 1 + n_bᵀ t_b``, as in :func:`invert_rtn`). Shapes ``(..., 3)``, ``(..., 3, 3)``, ``(..., 3)``.
    """
    d_b_over_d_a = 1.0 + (n_b * t_b).sum(-1, keepdim=True)
    rotated = (c_R_b @ t_b.unsqueeze(-1)).squeeze(-1)
    ratio = torch.as_tensor(dt_ratio, dtype=t_b.dtype, device=t_b.device)
    if ratio.dim() > 0:
        ratio = ratio.unsqueeze(-1)
    return rotated * ratio / d_b_over_d_a


def residual_homography(cam2_H_first: Tensor, cam2_H_cam1: Tensor) -> Tensor:
    """What is left of ``cam2_H_cam1`` once image 2 has been warped by ``cam2_H_first`` (e.g. derotated):
    ``cam2_H_first⁻¹ @ cam2_H_cam1``, mapping camera 1 into the already warped image. ``(..., 3, 3)``."""
    return inverse_3x3(cam2_H_first) @ cam2_H_cam1


def camera_H_plane(pose: Tensor) -> Tensor:
    """Homography from plane coordinates ``[X, Y, 1]`` (world metres on ``z = 0``) to the camera's normalized
    image coordinates: ``cam_R_world @ [e_x, e_y, -P_world]``. ``(..., 6)`` pose rows -> ``(..., 3, 3)``."""
    _check_last_dim(pose, 6, "pose")
    cam_R_world = euler_to_rotation(pose[..., :3])
    basis = torch.zeros(*pose.shape[:-1], 3, 3, dtype=pose.dtype, device=pose.device)
    basis[..., 0, 0] = 1.0
    basis[..., 1, 1] = 1.0
    basis[..., :, 2] = -pose[..., 3:]
    return cam_R_world @ basis
