"""Photometric augmentation on the training device (``data.augment=camera``), with ``kornia.augmentation``.

Off by default (``data.augment: null``), so the paper's rows train as published. ``camera`` makes the synthetic
pairs look more like a real downward camera's: brightness, contrast and gamma (one draw per *pair*: consecutive
frames of a camera share its exposure and response curve), vignetting (the lens's, the same for both images)
and sensor noise (independent per image and pixel). Only intensities change, never geometry, so the labels and
the photometric loss's warps stay exact. Settings: ``data.augment_settings: {gamma: [0.8, 1.25], ...}``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from omegaconf import ListConfig
from torch import Tensor, nn

from posenet_lab.configs import is_number
from posenet_lab.registry import Registry

AUGMENTATIONS: Registry = Registry("augmentation", setting="data.augment")


class Vignetting(nn.Module):
    """Multiply by ``1 - s r²`` (``r`` the distance from the centre, 1 at the corners), ``s ~ U(strength)`` per
    sample with probability ``p``: the radial fall-off of a small lens."""

    def __init__(self, strength: Sequence[float] = (0.0, 0.3), p: float = 0.5) -> None:
        super().__init__()
        self.low, self.high = float(strength[0]), float(strength[1])
        self.p = float(p)

    def forward(self, images: Tensor) -> Tensor:
        batch, _, height, width = images.shape
        y = torch.linspace(-1, 1, height, device=images.device, dtype=images.dtype)
        x = torch.linspace(-1, 1, width, device=images.device, dtype=images.dtype)
        r2 = (y[:, None] ** 2 + x[None, :] ** 2) / 2
        s = torch.empty(batch, 1, 1, 1, device=images.device, dtype=images.dtype).uniform_(self.low, self.high)
        s = s * (torch.rand(batch, 1, 1, 1, device=images.device) < self.p).to(images.dtype)
        return images * (1 - s * r2)


class PairAugmentation(nn.Module):
    """``(img1, img2) -> (img1', img2')``: ``shared`` transforms drawn once per pair (the images are stacked as
    two channels), ``independent`` ones drawn per image."""

    def __init__(self, shared: Sequence[nn.Module], independent: Sequence[nn.Module]) -> None:
        super().__init__()
        self.shared = nn.Sequential(*shared)
        self.independent = nn.Sequential(*independent)

    @torch.no_grad()
    def forward(self, img1: Tensor, img2: Tensor) -> tuple[Tensor, Tensor]:
        pair = self.shared(torch.cat([img1, img2], dim=1))
        img1, img2 = pair[:, :1], pair[:, 1:]
        return self.independent(img1).clamp(0, 1), self.independent(img2).clamp(0, 1)


def _number(name: str, value, low: float, high: float | None = None) -> float:
    """``value`` of ``data.augment_settings.<name>`` as a float within ``[low, high]``; else refused naming it."""
    bounds = f">= {low:g}" if high is None else f"within [{low:g}, {high:g}]"
    if not is_number(value) or value < low or (high is not None and value > high):
        raise ValueError(f"data.augment_settings.{name}={value!r} must be a number {bounds}")
    return float(value)


def _range(name: str, value, low: float, high: float | None = None, low_open: bool = False) -> tuple[float, float]:
    """``value`` of ``data.augment_settings.<name>`` as a ``(low, high)`` range inside the bounds (``low_open``:
    above ``low``), not inverted; else refused naming it."""
    values = list(value) if isinstance(value, (list, tuple, ListConfig)) else None
    valid = values is not None and len(values) == 2 and all(is_number(v) for v in values)
    if valid:
        first, last = values
        valid = first <= last and (first > low if low_open else first >= low) and (high is None or last <= high)
    if not valid:
        bounds = f"{'above' if low_open else '>='} {low:g}" + ("" if high is None else f" and <= {high:g}")
        raise ValueError(f"data.augment_settings.{name}={values if values is not None else value!r} must be "
                         f"[low, high] with low <= high, both {bounds}")
    return float(values[0]), float(values[1])


@AUGMENTATIONS.register("camera")
def camera(brightness: Sequence[float] = (0.9, 1.1), contrast: Sequence[float] = (0.8, 1.2),
           gamma: Sequence[float] = (0.8, 1.25), vignetting: Sequence[float] = (0.0, 0.3),
           noise_std: float = 0.01, p: float = 0.5) -> PairAugmentation:
    """Brightness (an additive offset ``factor - 1``), contrast and gamma per pair, each with probability ``p``;
    vignetting per pair; Gaussian sensor noise of ``noise_std`` (grey levels / 255) per image. A bad setting is
    refused here, before any work, naming it (``data.augment_settings.gamma=[2.0, 1.0] must be ...``)."""
    import kornia.augmentation as KA  # imported here: only runs that augment pay for it

    brightness = _range("brightness", brightness, 0.0, 2.0)  # kornia's factor: 1 leaves the image as it is
    contrast = _range("contrast", contrast, 0.0)
    gamma = _range("gamma", gamma, 0.0, low_open=True)
    vignetting = _range("vignetting", vignetting, 0.0, 1.0)
    noise_std = _number("noise_std", noise_std, 0.0)
    p = _number("p", p, 0.0, 1.0)

    shared = [
        KA.RandomBrightness(tuple(brightness), p=p),
        KA.RandomContrast(tuple(contrast), p=p),
        KA.RandomGamma(tuple(gamma), p=p),
        Vignetting(vignetting, p=p),
    ]
    independent = [KA.RandomGaussianNoise(std=float(noise_std), p=p)] if noise_std > 0 else []
    return PairAugmentation(shared, independent)


def build_augmentation(name: str | None, settings: dict | None = None) -> PairAugmentation | None:
    """The augmentation called ``name`` (``None``: no augmentation); a bad setting names ``data.augment_settings``."""
    if name is None:
        if settings:
            raise ValueError(f"data.augment_settings={dict(settings)} given but data.augment is null")
        return None
    factory = AUGMENTATIONS.get(name)
    try:
        return factory(**dict(settings or {}))
    except TypeError as error:
        raise ValueError(f"data.augment_settings for data.augment={name!r}: {error}") from None


__all__ = ["AUGMENTATIONS", "PairAugmentation", "Vignetting", "build_augmentation", "camera"]
