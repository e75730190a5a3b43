"""Inputs and outputs shared by the networks: input checks, precision guard, the cascade's output record."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import torch
from torch import Tensor

from posenet_lab.geometry import Intrinsics


@dataclass
class CascadeOutput:
    """What a cascade returns for losses and dashboards.

    Every network returns one (``net.cascade(img1, img2, pose, return_warps)``); which fields it fills follows
    from its ``output_names``: ``t`` (translation networks) fills ``t_cam2``, ``tilt`` (tilt heads) ``tilt``.

    Attributes:
        t_cam2: per block, ``(B, 3)`` distance-scaled translation after that block (camera 2 -> camera 1, in
            camera 2's frame): the multi-stage losses use them all, the last is the prediction.
        tilt: ``(B, 2)`` camera 1's roll and pitch (rad), for a tilt head.
        img2_warped: ``(B, 1, H, W)`` image 2 warped into camera 1 by the translation before the first block
            (index 0: derotated, with the prior) and after every block (index ``k``); empty unless asked for.
        valid: ``(B, 1, H, W)`` masks of the pixels that sampled inside image 2, one per entry of
            ``img2_warped``.
        sigma: ``(B, 3)`` the standard deviation of each axis of the final ``t`` (networks with an uncertainty
            head, output ``sigma``); ``log_scale`` the head's log-scale of its distribution (for likelihoods).
    """

    t_cam2: list[Tensor] = field(default_factory=list)
    tilt: Tensor | None = None
    sigma: Tensor | None = None
    log_scale: Tensor | None = None
    img2_warped: list[Tensor] = field(default_factory=list)
    valid: list[Tensor] = field(default_factory=list)

    def final(self, name: str) -> Tensor:
        """The network's final value of the output ``name`` (one of its ``output_names``)."""
        value = self.t_cam2[-1] if name == "t" and self.t_cam2 else getattr(self, name, None)
        if value is None:
            raise KeyError(f"the network returned no output {name!r}")
        return value

    def add_warp(self, warped: Tensor, valid: Tensor) -> None:
        self.img2_warped.append(warped)
        self.valid.append(valid)


def default_intrinsics(image_hw: tuple[int, int], settings: dict | None) -> Intrinsics:
    """The intrinsics a model is built for: the settings given, else the 90° camera of that image size."""
    height, width = image_hw
    values = {"fx": (width - 1) / 2, "fy": (width - 1) / 2, "cx": (width - 1) / 2, "cy": (height - 1) / 2}
    values.update(dict(settings or {}))
    values.update(width=width, height=height)
    return Intrinsics(**values)


def check_pair(img1: Tensor, img2: Tensor, pose: Tensor, image_hw: tuple[int, int], model: str) -> None:
    """Shapes ``img1, img2 (B, 1, H, W)`` and ``pose (B, 8)``; errors name the tensor and the model."""
    height, width = image_hw
    for name, image in (("img1", img1), ("img2", img2)):
        if image.dim() != 4 or image.shape[1] != 1 or image.shape[2] != height or image.shape[3] != width:
            raise ValueError(
                f"{name} must have shape (B, 1, {height}, {width}) for model {model!r} "
                f"(grayscale images of the size it was built for), got {tuple(image.shape)}"
            )
        if not image.is_floating_point():
            raise ValueError(f"{name} must be a float tensor with values in [0, 1], got dtype {image.dtype}")
    if pose.dim() != 2 or pose.shape[1] != 8:
        raise ValueError(f"pose must have shape (B, 8) (homo8, see docs/conventions.md), got {tuple(pose.shape)}")
    if not torch.jit.is_tracing():  # sizes are tensors in a TorchScript trace
        torch._check(img1.shape[0] == img2.shape[0], lambda: "img1 and img2 must have the same batch size")
        torch._check(img1.shape[0] == pose.shape[0], lambda: "img1 and pose must have the same batch size")


def full_precision(x: Tensor):
    """A context that turns autocast off (geometry stays in float32 under bf16 autocast); a no-op otherwise."""
    device_type = x.device.type
    if torch.is_autocast_enabled(device_type):
        return torch.autocast(device_type=device_type, enabled=False)
    return contextlib.nullcontext()
