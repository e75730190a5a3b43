"""Conversions from the conventions real datasets use into the project's (``docs/conventions.md``).

The project: world x north, y east, z down (gravity); rotations named ``a_R_b`` map coordinates in frame ``b``
to frame ``a``; quaternions are w-first (Hamilton) and ``quaternion_to_rotation(q)`` is the ``parent_R_child``
of the pose it describes. Real datasets differ, and each reader converts once, with these functions:

- z-up worlds (UZH-FPV, EuRoC, most motion capture): ``NED_R_ZUP`` (a half turn about x: z up -> z down;
  the heading of a dataset's world is arbitrary, so no north is implied);
- front-left-up IMU and body frames (ROS REP 103, UZH-FPV's IMU): ``FLU_R_FRD`` (the same half turn);
- w-last quaternions (ROS, UZH-FPV's ``groundtruth.txt``): :func:`quaternion_xyzw_to_wxyz`;
- rotations to the homo8 input of a pair: :func:`homo8_from_rotations`.

Functions take and return numpy arrays or torch tensors of shape ``(..., 4)``, ``(..., 3, 3)``; numpy in, numpy
out (readers work in numpy; the networks' geometry stays torch).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from .homo8 import make_homo8
from .rotations import rotation_to_euler

# A half turn about x: maps a z-up frame's coordinates to a z-down one (x kept, y and z negated), and back.
HALF_TURN_X = np.diag([1.0, -1.0, -1.0])
NED_R_ZUP = HALF_TURN_X  # world z up -> the project's world z down
FLU_R_FRD = HALF_TURN_X  # front-right-down body -> front-left-up body (its own inverse)
FRD_R_FLU = HALF_TURN_X


def _as_tensor(x) -> tuple[Tensor, bool]:
    if isinstance(x, Tensor):
        return x, False
    return torch.as_tensor(np.asarray(x, dtype=np.float64)), True


def _back(x: Tensor, was_numpy: bool):
    return x.numpy() if was_numpy else x


def quaternion_xyzw_to_wxyz(q_xyzw):
    """Reorder w-last quaternions (ROS, Eigen's coeffs, UZH-FPV) into the project's w-first ones.

    Args:
        q_xyzw: ``(..., 4)`` ``[qx, qy, qz, qw]``, a numpy array or a tensor.

    Returns:
        ``(..., 4)`` ``[qw, qx, qy, qz]``, of the input's kind (numpy in, numpy out).

    Example:
        >>> quaternion_xyzw_to_wxyz(np.array([0.0, 0.0, 0.6, 0.8])).tolist()
        [0.8, 0.0, 0.0, 0.6]
    """
    q, was_numpy = _as_tensor(q_xyzw)
    if q.shape[-1] != 4:
        raise ValueError(f"quaternions must have shape (..., 4), got {tuple(q.shape)}")
    return _back(torch.cat([q[..., 3:], q[..., :3]], dim=-1), was_numpy)


def quaternion_to_rotation(q_wxyz):
    """Rotation matrix ``parent_R_child`` of the pose a w-first quaternion describes (Hamilton convention: EuRoC's
    ``q_RS``, ROS's ``orientation``).

    Args:
        q_wxyz: ``(..., 4)`` quaternion ``[w, x, y, z]`` (normalised here; zero length raises ``ValueError``), a
            numpy array or a tensor.

    Returns:
        ``(..., 3, 3)`` rotation ``parent_R_child``, of the input's kind (numpy in, numpy out).

    Example:
        >>> quaternion_to_rotation(np.array([0.0, 0.0, 0.0, 2.0])).tolist()  # a half turn about z
        [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    q, was_numpy = _as_tensor(q_wxyz)
    if q.shape[-1] != 4:
        raise ValueError(f"quaternions must have shape (..., 4), got {tuple(q.shape)}")
    norm = q.norm(dim=-1, keepdim=True)
    if bool((norm < 1e-9).any()):
        raise ValueError("a quaternion of zero length has no rotation")
    w, x, y, z = (q / norm).unbind(-1)
    rows = [
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ]
    return _back(torch.stack(rows, dim=-1).reshape(*q.shape[:-1], 3, 3), was_numpy)


def rotation_to_quaternion(R):
    """Inverse of :func:`quaternion_to_rotation`: the unit quaternion of a rotation matrix (Shepperd's method).

    Args:
        R: ``(..., 3, 3)`` rotation, a numpy array or a tensor.

    Returns:
        ``(..., 4)`` unit quaternion ``[w, x, y, z]`` with ``w >= 0``, of the input's kind (numpy in, numpy out).

    Example:
        >>> rotation_to_quaternion(HALF_TURN_X).tolist()
        [0.0, 1.0, 0.0, 0.0]
    """
    m, was_numpy = _as_tensor(R)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"rotations must have shape (..., 3, 3), got {tuple(m.shape)}")
    # Shepperd's method: pick the largest of 4w², 4x², 4y², 4z² to divide by, for numerical safety.
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    candidates = torch.stack([
        torch.stack([1 + m00 + m11 + m22, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                     m[..., 1, 0] - m[..., 0, 1]], dim=-1),
        torch.stack([m[..., 2, 1] - m[..., 1, 2], 1 + m00 - m11 - m22, m[..., 0, 1] + m[..., 1, 0],
                     m[..., 0, 2] + m[..., 2, 0]], dim=-1),
        torch.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0], 1 - m00 + m11 - m22,
                     m[..., 1, 2] + m[..., 2, 1]], dim=-1),
        torch.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1],
                     1 - m00 - m11 + m22], dim=-1),
    ], dim=-2)  # (..., 4, 4): row k is 4 q_k q
    best = torch.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
                       dim=-1).argmax(dim=-1)
    q = torch.gather(candidates, -2, best[..., None, None].expand(*best.shape, 1, 4)).squeeze(-2)
    q = q / q.norm(dim=-1, keepdim=True)
    q = torch.where(q[..., :1] < 0, -q, q)
    return _back(q, was_numpy)


def pose_zup_to_ned(position_zup, world_R_body_zup, body_R_project_body=None):
    """A pose in a z-up world -> the project's z-down world.

    Args:
        position_zup: ``(..., 3)`` body origin in the z-up world (metres).
        world_R_body_zup: ``(..., 3, 3)`` body orientation in the z-up world.
        body_R_project_body: ``(3, 3)`` from the body frame the project uses to the dataset's (e.g.
            ``FLU_R_FRD`` for a front-left-up body read as front-right-down); ``None``: the body frame is kept.

    Returns:
        ``position_ned (..., 3)`` and ``world_R_body_ned (..., 3, 3)``, numpy arrays.

    Example:
        >>> position, rotation = pose_zup_to_ned(np.array([1.0, 2.0, 3.0]), np.eye(3))
        >>> position.tolist(), rotation.tolist()
        ([1.0, -2.0, -3.0], [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    """
    position = np.asarray(position_zup, dtype=np.float64) @ NED_R_ZUP.T
    rotation = NED_R_ZUP @ np.asarray(world_R_body_zup, dtype=np.float64)
    if body_R_project_body is not None:
        rotation = rotation @ np.asarray(body_R_project_body, dtype=np.float64)
    return position, rotation


def interpolate_rotations(t_samples: np.ndarray, rotations: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Rotations at times ``t`` from timed samples: the linear blend of the two neighbours projected back onto the
    rotations (exact at the samples; fine at IMU and mocap rates).

    Args:
        t_samples: ``(M,)`` increasing sample times (at least 2).
        rotations: ``(M, 3, 3)`` rotation at each sample time.
        t: ``(N,)`` (or a scalar) times inside ``t_samples``.

    Returns:
        ``(N, 3, 3)`` rotations at ``t`` (numpy).

    Example:
        >>> quarter_turn = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # R_z(90°)
        >>> R = interpolate_rotations(np.array([0.0, 1.0]), np.stack([np.eye(3), quarter_turn]), 0.5)
        >>> R.shape, float(np.degrees(np.arctan2(R[0, 0, 1], R[0, 0, 0])).round(6))  # half-way: R_z(45°)
        ((1, 3, 3), 45.0)
    """
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    hi = np.clip(np.searchsorted(t_samples, t, side="right"), 1, len(t_samples) - 1)
    lo = hi - 1
    w = ((t - t_samples[lo]) / np.maximum(t_samples[hi] - t_samples[lo], 1e-12))[:, None, None]
    u, _, vt = np.linalg.svd((1 - w) * rotations[lo] + w * rotations[hi])
    return u @ vt


def homo8_from_rotations(cam1_R_world: Tensor, cam2_R_world: Tensor, t_cam2: Tensor | None = None) -> Tensor:
    """The network input of a pair from two camera attitudes (e.g. from an attitude filter):

    camera 1's tilt (roll and pitch of ``cam1_R_world``; yaw is not observable and not needed), the Z-Y-X
    Euler angles of ``cam2_R_cam1 = cam2_R_world @ cam1_R_worldᵀ`` and ``t_cam2`` (zeros when ``None``: no
    prior).

    Args:
        cam1_R_world: ``(..., 3, 3)`` attitude of camera 1 (world -> camera 1).
        cam2_R_world: ``(..., 3, 3)`` attitude of camera 2 (world -> camera 2).
        t_cam2: ``(..., 3)`` translation prior, or ``None`` for zeros.

    Returns:
        ``(..., 8)`` homo8 ``[roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]``.

    Example:
        >>> from posenet_lab.geometry import euler_to_rotation
        >>> cam1_R_world = euler_to_rotation(torch.tensor([0.2, -0.1, 0.5], dtype=torch.float64))
        >>> cam2_R_cam1 = euler_to_rotation(torch.tensor([0.01, 0.02, 0.03], dtype=torch.float64))
        >>> homo8_from_rotations(cam1_R_world, cam2_R_cam1 @ cam1_R_world).round(decimals=4).tolist()
        [0.2, -0.1, 0.01, 0.02, 0.03, 0.0, 0.0, 0.0]
    """
    cam2_R_cam1 = cam2_R_world @ cam1_R_world.transpose(-1, -2)
    tilt = rotation_to_euler(cam1_R_world)[..., :2]
    return make_homo8(tilt, rotation_to_euler(cam2_R_cam1), t_cam2)


__all__ = [
    "FLU_R_FRD",
    "FRD_R_FLU",
    "HALF_TURN_X",
    "NED_R_ZUP",
    "homo8_from_rotations",
    "interpolate_rotations",
    "pose_zup_to_ned",
    "quaternion_to_rotation",
    "quaternion_xyzw_to_wxyz",
    "rotation_to_quaternion",
]
