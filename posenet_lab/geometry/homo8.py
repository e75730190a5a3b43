"""Named parts of the ``homo8`` vector (``docs/conventions.md``), so that no module slices it by position.

``homo8 (..., 8) = [roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]``:

- ``tilt``: camera 1's roll and pitch (rad), from the attitude filter (IMU);
- ``rotation``: the Z-Y-X Euler angles of ``cam2_R_cam1`` (rad), from the gyroscope;
- ``translation``: ``t_cam2``, camera 2 -> camera 1 in camera 2's frame divided by camera 1's height: the
  network's target, and in its *input* the initial guess (zeros, or a prior pose).
"""

from __future__ import annotations

import torch
from torch import Tensor

TILT = slice(0, 2)
ROTATION = slice(2, 5)
ATTITUDE = slice(0, 5)  # tilt and relative rotation: what the IMU gives
TRANSLATION = slice(5, 8)


def _check(homo8: Tensor) -> None:
    if homo8.shape[-1] != 8:
        raise ValueError(f"homo8 must have shape (..., 8), got {tuple(homo8.shape)}")


def homo8_tilt(homo8: Tensor) -> Tensor:
    """Camera 1's roll and pitch: the tilt part of a homo8 vector.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``(..., 2)`` roll and pitch of camera 1 (rad), a view of ``homo8``.

    Example:
        >>> homo8_tilt(torch.arange(8.0)).tolist()
        [0.0, 1.0]
    """
    _check(homo8)
    return homo8[..., TILT]


def homo8_rotation(homo8: Tensor) -> Tensor:
    """The relative rotation part of a homo8 vector.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``(..., 3)`` Z-Y-X Euler angles ``[roll, pitch, yaw]`` of ``cam2_R_cam1`` (rad), a view of ``homo8``.

    Example:
        >>> homo8_rotation(torch.arange(8.0)).tolist()
        [2.0, 3.0, 4.0]
    """
    _check(homo8)
    return homo8[..., ROTATION]


def homo8_attitude(homo8: Tensor) -> Tensor:
    """Tilt and relative rotation: the IMU's part of a network input.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``(..., 5)`` ``[roll1, pitch1, roll_rel, pitch_rel, yaw_rel]``, a view of ``homo8``.

    Example:
        >>> homo8_attitude(torch.arange(8.0)).tolist()
        [0.0, 1.0, 2.0, 3.0, 4.0]
    """
    _check(homo8)
    return homo8[..., ATTITUDE]


def homo8_translation(homo8: Tensor) -> Tensor:
    """The translation part of a homo8 vector: the network's target, or in its input the prior.

    Args:
        homo8: ``(..., 8)`` homo8 vectors.

    Returns:
        ``(..., 3)`` distance-scaled ``t_cam2``, a view of ``homo8``.

    Example:
        >>> homo8_translation(torch.arange(8.0)).tolist()
        [5.0, 6.0, 7.0]
    """
    _check(homo8)
    return homo8[..., TRANSLATION]


def make_homo8(tilt: Tensor, rotation: Tensor, translation: Tensor | None = None) -> Tensor:
    """A homo8 vector from its parts.

    Args:
        tilt: ``(..., 2)`` camera 1's roll and pitch.
        rotation: ``(..., 3)`` Z-Y-X Euler angles of ``cam2_R_cam1``.
        translation: ``(..., 3)`` ``t_cam2``; ``None`` gives zeros (no prior).

    Returns:
        ``(..., 8)`` ``[roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]``.

    Example:
        >>> make_homo8(torch.tensor([0.5, -0.25]), torch.tensor([0.0, 0.0, 1.5])).tolist()
        [0.5, -0.25, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0]
    """
    if translation is None:
        translation = torch.zeros(*rotation.shape[:-1], 3, dtype=rotation.dtype, device=rotation.device)
    return torch.cat([tilt, rotation, translation], dim=-1)


def with_translation(homo8: Tensor, translation: Tensor) -> Tensor:
    """A copy of ``homo8`` whose translation is ``translation`` (e.g. a prior pose).

    Args:
        homo8: ``(..., 8)`` homo8 vectors.
        translation: ``(..., 3)`` or ``(3,)`` (broadcast) the new translation, cast to ``homo8``'s dtype.

    Returns:
        ``(..., 8)`` the attitude of ``homo8`` and ``translation``.

    Example:
        >>> with_translation(torch.zeros(2, 8), torch.tensor([0.5, 0.0, -0.25])).tolist()
        [[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, -0.25], [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, -0.25]]
    """
    _check(homo8)
    return torch.cat([homo8[..., ATTITUDE], translation.to(homo8.dtype).expand_as(homo8[..., TRANSLATION])], dim=-1)


def without_prior(homo8: Tensor) -> Tensor:
    """The network input of a pair when no prior pose is given: the attitude, zero translation (a copy).

    Args:
        homo8: ``(..., 8)`` homo8 vectors (e.g. the ground truth).

    Returns:
        ``(..., 8)`` the attitude of ``homo8`` and a zero translation.

    Example:
        >>> without_prior(torch.arange(8.0)).tolist()
        [0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0]
    """
    _check(homo8)
    return with_translation(homo8, torch.zeros_like(homo8[..., TRANSLATION]))


__all__ = [
    "ATTITUDE",
    "ROTATION",
    "TILT",
    "TRANSLATION",
    "homo8_attitude",
    "homo8_rotation",
    "homo8_tilt",
    "homo8_translation",
    "make_homo8",
    "with_translation",
    "without_prior",
]
