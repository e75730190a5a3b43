"""Ground-truth targets of a pair from its four recorded poses.

``poses (..., 4, 6)`` holds image 1 exposure start, image 1 end, image 2 start, image 2 end. The ``start``
target uses the start poses (the paper's default); ``mid`` uses the mean of start and end (the paper's "*"
rows), with angles averaged across the ±pi wrap.
"""

from __future__ import annotations

import torch
from torch import Tensor

from .homography import homo8_from_poses, invert_homo8
from .rotations import wrap_angle

TARGETS = ("start", "mid")
DIRECTIONS = ("12", "21")


def exposure_poses(poses: Tensor, target: str) -> tuple[Tensor, Tensor]:
    """The two poses that represent image 1 and image 2 of a pair, for a ground-truth ``target``.

    Args:
        poses: ``(..., 4, 6)`` recorded pose rows: image 1 exposure start, image 1 end, image 2 start, image 2 end.
        target: ``start`` (the start poses) or ``mid`` (the mean of start and end, angles across the ±pi wrap).

    Returns:
        ``pose1 (..., 6)`` and ``pose2 (..., 6)``.

    Example:
        >>> poses = torch.tensor([[0.0, 0.0, 3.1, 0.0, 0.0, -2.0], [0.0, 0.0, -3.1, 0.1, 0.0, -2.0],
        ...                       [0.0, 0.0, 3.1, 0.2, 0.0, -2.0], [0.0, 0.0, -3.1, 0.3, 0.0, -2.0]],
        ...                      dtype=torch.float64)
        >>> pose1, pose2 = exposure_poses(poses, "mid")  # the yaw of the mean is pi, not 0
        >>> pose1.round(decimals=4).tolist()
        [0.0, 0.0, 3.1416, 0.05, 0.0, -2.0]
    """
    if target not in TARGETS:
        raise ValueError(f"target={target!r} is unknown; use one of {TARGETS}")
    if poses.shape[-2:] != (4, 6):
        raise ValueError(f"poses must have shape (..., 4, 6), got {tuple(poses.shape)}")
    if target == "start":
        return poses[..., 0, :], poses[..., 2, :]

    def mean(start: Tensor, end: Tensor) -> Tensor:
        angles = start[..., :3] + 0.5 * wrap_angle(end[..., :3] - start[..., :3])
        return torch.cat([angles, 0.5 * (start[..., 3:] + end[..., 3:])], dim=-1)

    return mean(poses[..., 0, :], poses[..., 1, :]), mean(poses[..., 2, :], poses[..., 3, :])


def pair_homo8(poses: Tensor, target: str = "start", direction: str = "12") -> Tensor:
    """Ground-truth homo8 of a pair: ``12`` maps image 1 to image 2 (warp image 2 into image 1), ``21`` the other
    way (the second half of the paper's bidirectional training).

    Args:
        poses: ``(..., 4, 6)`` recorded pose rows (see :func:`exposure_poses`).
        target: ``start`` or ``mid``.
        direction: ``12`` or ``21``.

    Returns:
        ``(..., 8)`` homo8 of the pair in that direction.

    Example:
        >>> poses = torch.tensor([[0.1, -0.05, 0.3, 0.0, 0.0, -2.0], [0.1, -0.05, 0.3, 0.1, 0.0, -2.0],
        ...                       [0.15, 0.0, 0.2, 0.2, 0.1, -2.5], [0.15, 0.0, 0.2, 0.3, 0.1, -2.5]],
        ...                      dtype=torch.float64)
        >>> pair_homo8(poses, "start", "12").round(decimals=4).tolist()
        [0.1, -0.05, 0.0454, 0.0395, -0.1046, -0.1079, 0.0086, 0.2515]
        >>> torch.allclose(pair_homo8(poses, "start", "21"), invert_homo8(pair_homo8(poses, "start", "12")))
        True
    """
    if direction not in DIRECTIONS:
        raise ValueError(f"direction={direction!r} is unknown; use one of {DIRECTIONS}")
    pose1, pose2 = exposure_poses(poses, target)
    return homo8_from_poses(pose1, pose2) if direction == "12" else homo8_from_poses(pose2, pose1)


def both_directions(img1: Tensor, img2: Tensor, homo8_12: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """The paper's bidirectional batch: every pair once as given and once reversed.

    Args:
        img1, img2: ``(B, C, H, W)`` images of camera 1 and camera 2.
        homo8_12: ``(B, 8)`` homo8 of each pair (camera 1 -> camera 2).

    Returns:
        ``(2B, C, H, W)`` first and second images and ``(2B, 8)`` homo8: rows ``B..2B`` are the pairs seen from
        camera 2 (their homo8 from :func:`~posenet_lab.geometry.invert_homo8`).

    Example:
        >>> img1, img2 = torch.zeros(3, 1, 4, 6), torch.ones(3, 1, 4, 6)
        >>> first, second, homo8 = both_directions(img1, img2, torch.zeros(3, 8))
        >>> first.shape, homo8.shape, second[:, 0, 0, 0].tolist()
        (torch.Size([6, 1, 4, 6]), torch.Size([6, 8]), [1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    """
    return (
        torch.cat([img1, img2]),
        torch.cat([img2, img1]),
        torch.cat([homo8_12, invert_homo8(homo8_12)]),
    )
