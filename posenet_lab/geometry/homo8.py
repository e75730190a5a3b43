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
    """``(..., 2)`` camera 1's roll and pitch."""
    _check(homo8)
    return homo8[..., TILT]


def homo8_rotation(homo8: Tensor) -> Tensor:
    """``(..., 3)`` Z-Y-X Euler angles ``[roll, pitch, yaw]`` of ``cam2_R_cam1``."""
    _check(homo8)
    return homo8[..., ROTATION]


def homo8_attitude(homo8: Tensor) -> Tensor:
    """``(..., 5)`` tilt and relative rotation (the IMU's part of a network input)."""
    _check(homo8)
    return homo8[..., ATTITUDE]


def homo8_translation(homo8: Tensor) -> Tensor:
    """``(..., 3)`` distance-scaled ``t_cam2``."""
    _check(homo8)
    return homo8[..., TRANSLATION]


def make_homo8(tilt: Tensor, rotation: Tensor, translation: Tensor | None = None) -> Tensor:
    """``(..., 8)`` from its parts; ``translation`` ``None`` gives zeros (no prior)."""
    if translation is None:
        translation = torch.zeros(*rotation.shape[:-1], 3, dtype=rotation.dtype, device=rotation.device)
    return torch.cat([tilt, rotation, translation], dim=-1)


def with_translation(homo8: Tensor, translation: Tensor) -> Tensor:
    """A copy of ``homo8`` whose translation is ``translation`` (``(..., 3)``; e.g. a prior pose)."""
    _check(homo8)
    return torch.cat([homo8[..., ATTITUDE], translation.to(homo8.dtype).expand_as(homo8[..., TRANSLATION])], dim=-1)


def without_prior(homo8: Tensor) -> Tensor:
    """The network input of a pair when no prior pose is given: the attitude, zero translation (a copy)."""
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
