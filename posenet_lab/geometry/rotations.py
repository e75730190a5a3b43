"""Euler angles and rotation matrices in the project's Z-Y-X convention.

Frames (see ``docs/conventions.md``): world x north, y east, z down; the camera's z axis is its optical
axis. An attitude ``(roll, pitch, yaw)`` gives the rotation from world to camera

    cam_R_world = R_x(roll) @ R_y(pitch) @ R_z(yaw)

with the *passive* elementary matrices ``R_z(psi) = [[c, s, 0], [-s, c, 0], [0, 0, 1]]`` and so on. All functions
are batched over any leading dimensions and differentiable.
"""

from __future__ import annotations

import torch
from torch import Tensor


def _check_last_dim(x: Tensor, size: int, name: str) -> None:
    if x.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}), got {tuple(x.shape)}")


def _check_matrix(x: Tensor, name: str) -> None:
    if x.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3), got {tuple(x.shape)}")


def euler_to_rotation(euler_rpy: Tensor) -> Tensor:
    """Rotation from world to camera for Z-Y-X Euler angles.

    Args:
        euler_rpy: ``(..., 3)`` roll, pitch, yaw in radians.

    Returns:
        ``(..., 3, 3)`` matrix ``cam_R_world``; ``x_cam = cam_R_world @ x_world`` for a direction vector.

    Example:
        >>> cam_R_world = euler_to_rotation(torch.tensor([0.0, 0.0, torch.pi / 2], dtype=torch.float64))
        >>> north = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
        >>> (cam_R_world @ north).round(decimals=4).tolist()  # yawed a quarter turn east: north is camera -y
        [0.0, -1.0, 0.0]
    """
    _check_last_dim(euler_rpy, 3, "euler_rpy")
    c = torch.cos(euler_rpy)
    s = torch.sin(euler_rpy)
    cr, cp, cy = c.unbind(-1)
    sr, sp, sy = s.unbind(-1)
    rows = [
        cp * cy, cp * sy, -sp,
        sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, sr * cp,
        cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp,
    ]
    return torch.stack(rows, dim=-1).reshape(*euler_rpy.shape[:-1], 3, 3)


def rotation_to_euler(cam_R_world: Tensor) -> Tensor:
    """Inverse of :func:`euler_to_rotation`: the Z-Y-X Euler angles of a rotation from world to camera.

    Pitch is returned in [-pi/2, pi/2], roll and yaw in (-pi, pi].

    Args:
        cam_R_world: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(..., 3)`` roll, pitch, yaw in radians.

    Example:
        >>> euler_rpy = torch.tensor([0.1, -0.2, 3.0], dtype=torch.float64)
        >>> rotation_to_euler(euler_to_rotation(euler_rpy)).round(decimals=4).tolist()
        [0.1, -0.2, 3.0]
    """
    _check_matrix(cam_R_world, "cam_R_world")
    r = cam_R_world
    pitch = -torch.asin(r[..., 0, 2].clamp(-1.0, 1.0))
    yaw = torch.atan2(r[..., 0, 1], r[..., 0, 0])
    roll = torch.atan2(r[..., 1, 2], r[..., 2, 2])
    return torch.stack([roll, pitch, yaw], dim=-1)


def euler_rates_from_body_rates(euler_rpy: Tensor, body_rates: Tensor) -> Tensor:
    """Z-Y-X Euler angle rates from body (camera-frame) angular rates.

    Args:
        euler_rpy: ``(..., 3)`` current roll, pitch, yaw.
        body_rates: ``(..., 3)`` angular velocity of the camera in its own frame, rad/s.

    Returns:
        ``(..., 3)`` time derivatives of roll, pitch, yaw (the standard kinematic matrix; singular at pitch ±90°).

    Example:
        >>> rolled_90 = torch.tensor([torch.pi / 2, 0.0, 0.0], dtype=torch.float64)
        >>> body_rates = torch.tensor([0.1, 0.2, 0.3], dtype=torch.float64)
        >>> euler_rates_from_body_rates(rolled_90, body_rates).round(decimals=4).tolist()
        [0.1, -0.3, 0.2]
    """
    _check_last_dim(euler_rpy, 3, "euler_rpy")
    _check_last_dim(body_rates, 3, "body_rates")
    roll, pitch = euler_rpy[..., 0], euler_rpy[..., 1]
    rates = euler_rates_from_trig(torch.sin(roll), torch.cos(roll), torch.tan(pitch), torch.cos(pitch),
                                  *body_rates.unbind(-1))
    return torch.stack(rates, dim=-1)


def euler_rates_from_trig(sin_roll, cos_roll, tan_pitch, cos_pitch, p, q, r):
    """The arithmetic of :func:`euler_rates_from_body_rates`, given the roll's sine and cosine, the pitch's tangent
    and cosine and the body rates ``p, q, r``: ``(roll_rate, pitch_rate, yaw_rate)``.

    Tensors or numpy arrays alike: the same IEEE operations give the same bits in both. A loop of many small steps
    (``data_gen.kinematics``) runs them in numpy, whose calls on a few numbers cost a fraction of torch's.

    Args:
        sin_roll, cos_roll: sine and cosine of the roll, ``(...)`` tensors, arrays or numbers.
        tan_pitch, cos_pitch: tangent and cosine of the pitch, the same shape.
        p, q, r: body rates about the camera's x, y and z axes (rad/s), the same shape.

    Returns:
        ``(roll_rate, pitch_rate, yaw_rate)``, a tuple of three of the inputs' kind and shape.

    Example:
        >>> euler_rates_from_trig(0.0, 1.0, 0.0, 1.0, 0.1, 0.2, 0.3)  # level: the body rates themselves
        (0.1, 0.2, 0.3)
    """
    along = q * sin_roll + r * cos_roll
    return p + along * tan_pitch, q * cos_roll - r * sin_roll, along / cos_pitch


def plane_normal_in_camera(roll_pitch: Tensor) -> Tensor:
    """Normal of the ground plane (world +z, pointing down) in the camera frame.

    Args:
        roll_pitch: ``(..., 2)`` the camera's roll and pitch (yaw does not change the normal).

    Returns:
        ``(..., 3)`` ``n_cam = cam_R_world @ [0, 0, 1]``.

    Example:
        >>> plane_normal_in_camera(torch.tensor([0.3, -0.2], dtype=torch.float64)).round(decimals=4).tolist()
        [0.1987, 0.2896, 0.9363]
    """
    _check_last_dim(roll_pitch, 2, "roll_pitch")
    roll, pitch = roll_pitch.unbind(-1)
    return torch.stack(
        [-torch.sin(pitch), torch.sin(roll) * torch.cos(pitch), torch.cos(roll) * torch.cos(pitch)], dim=-1
    )


def tilt_from_plane_normal(n_cam: Tensor) -> Tensor:
    """Inverse of :func:`plane_normal_in_camera`: the camera's roll and pitch from the ground plane's normal.

    Args:
        n_cam: ``(..., 3)`` unit normal of the ground plane (world +z) in the camera frame.

    Returns:
        ``(..., 2)`` roll and pitch in radians.

    Example:
        >>> n_cam = plane_normal_in_camera(torch.tensor([0.3, -0.2], dtype=torch.float64))
        >>> tilt_from_plane_normal(n_cam).round(decimals=4).tolist()
        [0.3, -0.2]
    """
    _check_last_dim(n_cam, 3, "n_cam")
    pitch = -torch.asin(n_cam[..., 0].clamp(-1.0, 1.0))
    roll = torch.atan2(n_cam[..., 1], n_cam[..., 2])
    return torch.stack([roll, pitch], dim=-1)


def wrap_angle(angle: Tensor) -> Tensor:
    """Wrap angles to [-pi, pi).

    Args:
        angle: ``(...)`` angles in radians.

    Returns:
        ``(...)`` the same angles in [-pi, pi) (``pi`` becomes ``-pi``).

    Example:
        >>> angles = torch.tensor([1.5 * torch.pi, torch.pi, -torch.pi, 0.5], dtype=torch.float64)
        >>> wrap_angle(angles).round(decimals=4).tolist()
        [-1.5708, -3.1416, -3.1416, 0.5]
    """
    return torch.remainder(angle + torch.pi, 2 * torch.pi) - torch.pi
