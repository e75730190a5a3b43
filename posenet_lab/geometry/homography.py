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
    """Closed-form inverse of 3 x 3 matrices (adjugate / determinant; export-friendly, no LAPACK).

    Args:
        matrix: ``(..., 3, 3)`` invertible matrices (a singular one gives ``inf`` or ``nan``, no error).

    Returns:
        ``(..., 3, 3)`` their inverses.

    Example:
        >>> matrix = torch.tensor([[2.0, 0.0, 1.0], [0.0, 4.0, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
        >>> inverse_3x3(matrix).tolist()
        [[0.5, 0.0, -0.5], [0.0, 0.25, 0.0], [0.0, 0.0, 1.0]]
    """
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

    Example:
        >>> level_at_2m = torch.tensor([0.0, 0.0, 0.0, 0.0, 0.0, -2.0], dtype=torch.float64)
        >>> north_and_up = torch.tensor([0.0, 0.0, 0.0, 0.2, 0.0, -3.0], dtype=torch.float64)
        >>> cam2_R_cam1, t_cam2, n_cam1 = relative_pose(level_at_2m, north_and_up)
        >>> t_cam2.tolist()  # camera 2 -> camera 1: 0.2 m back and 1 m down, over camera 1's 2 m
        [-0.1, 0.0, 0.5]
        >>> cam2_R_cam1.shape, n_cam1.shape
        (torch.Size([3, 3]), torch.Size([3]))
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
    """The plane-induced homography ``cam2_H_cam1 = R + t nᵀ`` in normalized coordinates.

    Args:
        cam2_R_cam1: ``(..., 3, 3)`` relative rotation, camera 1 -> camera 2.
        t_cam2: ``(..., 3)`` distance-scaled translation, camera 2 -> camera 1 in camera 2's frame.
        n_cam1: ``(..., 3)`` the plane's normal (world down) in camera 1's frame.

    Returns:
        ``(..., 3, 3)`` ``cam2_H_cam1``: ``x2 ~ cam2_H_cam1 @ x1``.

    Example:
        >>> cam2_R_cam1 = torch.eye(3, dtype=torch.float64)
        >>> t_cam2 = torch.tensor([-0.1, 0.0, 0.0], dtype=torch.float64)
        >>> n_cam1 = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
        >>> homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1).tolist()
        [[1.0, 0.0, -0.1], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    return cam2_R_cam1 + t_cam2.unsqueeze(-1) * n_cam1.unsqueeze(-2)


def homo8_from_poses(pose1: Tensor, pose2: Tensor) -> Tensor:
    """The ground-truth homo8 of a pair (camera 1 -> camera 2) from the two pose rows.

    Args:
        pose1: ``(..., 6)`` pose row ``[roll, pitch, yaw, x, y, z]`` of camera 1.
        pose2: ``(..., 6)`` pose row of camera 2.

    Returns:
        ``(..., 8)`` homo8: camera 1's roll and pitch, the Euler angles of ``cam2_R_cam1`` and ``t_cam2``
        (:func:`relative_pose`).

    Example:
        >>> pose1 = torch.tensor([0.1, -0.05, 0.3, 0.0, 0.0, -2.0], dtype=torch.float64)
        >>> pose2 = torch.tensor([0.15, 0.0, 0.2, 0.2, 0.1, -2.5], dtype=torch.float64)
        >>> homo8_from_poses(pose1, pose2).round(decimals=4).tolist()
        [0.1, -0.05, 0.0454, 0.0395, -0.1046, -0.1079, 0.0086, 0.2515]
    """
    cam2_R_cam1, t_cam2, _ = relative_pose(pose1, pose2)
    return make_homo8(pose1[..., :2], rotation_to_euler(cam2_R_cam1), t_cam2)


def rtn_from_homo8(homo8: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """The rotation, translation and plane normal a homo8 vector describes.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``cam2_R_cam1 (..., 3, 3)``, ``t_cam2 (..., 3)`` and ``n_cam1 (..., 3)`` (from camera 1's tilt, by
        :func:`~posenet_lab.geometry.plane_normal_in_camera`).

    Example:
        >>> homo8 = torch.tensor([0.1, -0.2, 0.01, 0.02, 0.03, -0.1, 0.05, 0.2], dtype=torch.float64)
        >>> cam2_R_cam1, t_cam2, n_cam1 = rtn_from_homo8(homo8)
        >>> cam2_R_cam1.shape, t_cam2.tolist(), n_cam1.round(decimals=4).tolist()
        (torch.Size([3, 3]), [-0.1, 0.05, 0.2], [0.1987, 0.0978, 0.9752])
    """
    _check_last_dim(homo8, 8, "homo8")
    return (euler_to_rotation(homo8_rotation(homo8)), homo8_translation(homo8),
            plane_normal_in_camera(homo8_tilt(homo8)))


def homography_from_homo8(homo8: Tensor) -> Tensor:
    """The normalized homography ``cam2_H_cam1`` a homo8 vector describes: :func:`homography_from_rtn` of
    :func:`rtn_from_homo8`.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``(..., 3, 3)`` ``cam2_H_cam1`` in normalized coordinates (in pixels:
        :func:`~posenet_lab.geometry.pixel_homography`).

    Example:
        >>> pose1 = torch.tensor([0.1, -0.05, 0.3, 0.0, 0.0, -2.0], dtype=torch.float64)
        >>> pose2 = torch.tensor([0.15, 0.0, 0.2, 0.2, 0.1, -2.5], dtype=torch.float64)
        >>> H = homography_from_homo8(homo8_from_poses(pose1, pose2))
        >>> torch.allclose(H, homography_from_rtn(*relative_pose(pose1, pose2)))
        True
    """
    return homography_from_rtn(*rtn_from_homo8(homo8))


def invert_rtn(cam2_R_cam1: Tensor, t_cam2: Tensor, n_cam1: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """The same camera pair seen the other way round: ``(cam1_R_cam2, t_cam1, n_cam2)``.

    ``t_cam1`` is scaled by camera 2's distance ``d2 = d1 * (1 + n_cam2ᵀ t_cam2)``, so that
    ``homography_from_rtn`` of the result is ``cam2_H_cam1⁻¹`` up to scale.

    Args:
        cam2_R_cam1: ``(..., 3, 3)`` relative rotation, camera 1 -> camera 2.
        t_cam2: ``(..., 3)`` distance-scaled translation, camera 2 -> camera 1 in camera 2's frame (over ``d1``).
        n_cam1: ``(..., 3)`` the plane's normal in camera 1's frame.

    Returns:
        ``cam1_R_cam2 (..., 3, 3)``, ``t_cam1 (..., 3)`` (camera 1 -> camera 2 in camera 1's frame, over ``d2``)
        and ``n_cam2 (..., 3)``.

    Example:
        >>> level = torch.eye(3, dtype=torch.float64)
        >>> t_cam2 = torch.tensor([0.3, -0.15, 0.5], dtype=torch.float64)  # camera 2 is d1 / 2 higher: d2 = 1.5 d1
        >>> cam1_R_cam2, t_cam1, n_cam2 = invert_rtn(level, t_cam2, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))
        >>> t_cam1.round(decimals=4).tolist()
        [-0.2, 0.1, -0.3333]
    """
    cam1_R_cam2 = cam2_R_cam1.transpose(-1, -2)
    n_cam2 = (cam2_R_cam1 @ n_cam1.unsqueeze(-1)).squeeze(-1)
    d2_over_d1 = 1.0 + (n_cam2 * t_cam2).sum(-1, keepdim=True)
    t_cam1 = -(cam1_R_cam2 @ t_cam2.unsqueeze(-1)).squeeze(-1) / d2_over_d1
    return cam1_R_cam2, t_cam1, n_cam2


def invert_homo8(homo8: Tensor) -> Tensor:
    """The homo8 of the same pair the other way round (camera 2 -> camera 1), by :func:`invert_rtn`.

    Args:
        homo8: ``(..., 8)`` homo8 of pairs camera 1 -> camera 2.

    Returns:
        ``(..., 8)`` homo8 of the pairs camera 2 -> camera 1: camera 2's tilt, the Euler angles of ``cam1_R_cam2``
        and ``t_cam1``.

    Example:
        >>> homo8 = torch.tensor([0.1, -0.2, 0.01, 0.02, 0.03, -0.1, 0.05, 0.2], dtype=torch.float64)
        >>> torch.allclose(invert_homo8(invert_homo8(homo8)), homo8)
        True
    """
    cam1_R_cam2, t_cam1, n_cam2 = invert_rtn(*rtn_from_homo8(homo8))
    return make_homo8(tilt_from_plane_normal(n_cam2), rotation_to_euler(cam1_R_cam2), t_cam1)


def compose_translation(t_cam2: Tensor, cam2_R_cam1: Tensor, delta_t_cam1: Tensor) -> Tensor:
    """The cascade's update rule: a translation increment predicted in camera 1's (derotated) frame is rotated
    into camera 2's frame and added, ``t_cam2 + cam2_R_cam1 @ delta_t_cam1``.

    Args:
        t_cam2: ``(..., 3)`` current translation (camera 2's frame).
        cam2_R_cam1: ``(..., 3, 3)`` relative rotation, camera 1 -> camera 2.
        delta_t_cam1: ``(..., 3)`` increment in camera 1's frame.

    Returns:
        ``(..., 3)`` the updated ``t_cam2``.

    Example:
        >>> from posenet_lab.geometry import euler_to_rotation
        >>> yaw_90 = euler_to_rotation(torch.tensor([0.0, 0.0, torch.pi / 2], dtype=torch.float64))
        >>> delta = torch.tensor([0.1, 0.0, 0.0], dtype=torch.float64)
        >>> compose_translation(torch.zeros(3, dtype=torch.float64), yaw_90, delta).round(decimals=4).tolist()
        [0.0, -0.1, 0.0]
    """
    return t_cam2 + (cam2_R_cam1 @ delta_t_cam1.unsqueeze(-1)).squeeze(-1)


def propagate_translation(t_b: Tensor, c_R_b: Tensor, n_b: Tensor, dt_ratio: Tensor | float = 1.0) -> Tensor:
    """The prior pose of the next pair along a flight, at constant world velocity.

    The previous pair (camera ``a`` -> ``b``) gave ``t_b`` (in ``b``'s frame, scaled by ``a``'s distance ``d_a``); the
    next pair is ``b`` -> ``c`` with relative rotation ``c_R_b``.
    Then ``t_c = c_R_b t_b (Δt_bc / Δt_ab) / (1 + n_bᵀ t_b)``:
    rotated into ``c``'s frame, rescaled to the new time step (``dt_ratio``) and to ``b``'s distance
    (``d_b / d_a = 1 + n_bᵀ t_b``, as in :func:`invert_rtn`).

    Args:
        t_b: ``(..., 3)`` the previous pair's translation (``b``'s frame, over ``d_a``).
        c_R_b: ``(..., 3, 3)`` relative rotation of the next pair, ``b`` -> ``c``.
        n_b: ``(..., 3)`` the plane's normal in ``b``'s frame.
        dt_ratio: ``Δt_bc / Δt_ab``, a number or a ``(...)`` tensor.

    Returns:
        ``(..., 3)`` the prior ``t_c`` of the next pair (``c``'s frame, over ``d_b``).

    Example:
        >>> t_b = torch.tensor([-0.1, 0.0, 0.5], dtype=torch.float64)  # forward and climbing by d_a / 2
        >>> level = torch.eye(3, dtype=torch.float64)
        >>> n_b = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
        >>> propagate_translation(t_b, level, n_b, dt_ratio=2.0).round(decimals=4).tolist()
        [-0.1333, 0.0, 0.6667]
    """
    d_b_over_d_a = 1.0 + (n_b * t_b).sum(-1, keepdim=True)
    rotated = (c_R_b @ t_b.unsqueeze(-1)).squeeze(-1)
    ratio = torch.as_tensor(dt_ratio, dtype=t_b.dtype, device=t_b.device)
    if ratio.dim() > 0:
        ratio = ratio.unsqueeze(-1)
    return rotated * ratio / d_b_over_d_a


def residual_homography(cam2_H_first: Tensor, cam2_H_cam1: Tensor) -> Tensor:
    """What is left of ``cam2_H_cam1`` once image 2 has been warped by ``cam2_H_first`` (e.g. derotated):
    ``cam2_H_first⁻¹ @ cam2_H_cam1``, mapping camera 1 into the already warped image.

    Args:
        cam2_H_first: ``(..., 3, 3)`` the homography image 2 was warped by.
        cam2_H_cam1: ``(..., 3, 3)`` the full homography, camera 1 -> camera 2.

    Returns:
        ``(..., 3, 3)`` the residual homography.

    Example:
        >>> homo8 = torch.tensor([0.1, -0.2, 0.01, 0.02, 0.03, -0.1, 0.05, 0.2], dtype=torch.float64)
        >>> cam2_R_cam1, t_cam2, n_cam1 = rtn_from_homo8(homo8)
        >>> left = residual_homography(cam2_R_cam1, homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1))
        >>> torch.allclose(left, homography_from_rtn(torch.eye(3, dtype=torch.float64), cam2_R_cam1.T @ t_cam2, n_cam1))
        True
    """
    return inverse_3x3(cam2_H_first) @ cam2_H_cam1


def camera_H_plane(pose: Tensor) -> Tensor:
    """Homography from plane coordinates ``[X, Y, 1]`` (world metres on ``z = 0``) to the camera's normalized
    image coordinates: ``cam_R_world @ [e_x, e_y, -P_world]``.

    Args:
        pose: ``(..., 6)`` pose rows ``[roll, pitch, yaw, x, y, z]`` of the camera.

    Returns:
        ``(..., 3, 3)`` ``cam_H_plane``.

    Example:
        >>> level_at_2m = torch.tensor([0.0, 0.0, 0.0, 0.0, 0.0, -2.0], dtype=torch.float64)
        >>> x = camera_H_plane(level_at_2m) @ torch.tensor([1.0, 0.0, 1.0], dtype=torch.float64)  # 1 m north
        >>> (x[:2] / x[2]).tolist()
        [0.5, 0.0]
    """
    _check_last_dim(pose, 6, "pose")
    cam_R_world = euler_to_rotation(pose[..., :3])
    basis = torch.zeros(*pose.shape[:-1], 3, 3, dtype=pose.dtype, device=pose.device)
    basis[..., 0, 0] = 1.0
    basis[..., 1, 1] = 1.0
    basis[..., :, 2] = -pose[..., 3:]
    return cam_R_world @ basis
