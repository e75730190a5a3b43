"""Self-supervised SSIM + L1 photometric loss (the Monodepth2 form), with ``kornia.losses.ssim_loss``.

Per pixel ``alpha_ssim * (1 - SSIM) / 2 + (1 - alpha_ssim) * |img2_warped - img1|`` (Godard et al., "Digging
Into Self-Supervised Monocular Depth Estimation", ICCV 2019: alpha 0.85, 3 x 3 windows). SSIM compares local
structure, so it is less sensitive than the paper's Charbonnier to brightness and contrast differences between
the two frames (real cameras).

Pixels that a stage's warp samples outside image 2 must not make the loss smaller: otherwise a translation that
pushes the whole image out of view scores zero (a degenerate minimum a masked mean has, and that a quickstart
run with this loss found within one epoch). Such a pixel keeps the error it had before the cascade (image 2
derotated, ``img2_warped[0]``), and every stage's mean is over the same pixels: those valid before the cascade
or after the stage. A pixel's error counts where its whole SSIM window is valid (an eroded mask).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .photometric import keep_error_before


def ssim_l1_map(img1: Tensor, img2_warped: Tensor, valid: Tensor, alpha_ssim: float = 0.85,
                window_size: int = 3) -> tuple[Tensor, Tensor]:
    """Per-pixel SSIM + L1 error and the mask of pixels whose SSIM window is wholly valid.

    Args:
        img1, img2_warped: ``(B, 1, H, W)`` in [0, 1]: image 1 and image 2 warped into camera 1.
        valid: ``(B, 1, H, W)``, 1 where the warp sampled inside image 2.
        alpha_ssim: the weight of the SSIM term ``(1 - SSIM) / 2``; the rest is L1.
        window_size: SSIM's Gaussian window (odd).

    Returns:
        ``error (B, 1, H, W)`` and ``inside (B, 1, H, W)`` (``valid`` eroded by the window).

    Example:
        >>> img = torch.rand(1, 1, 6, 8, dtype=torch.float64)
        >>> valid = torch.ones_like(img)
        >>> valid[..., -1] = 0  # the last column is out of view
        >>> error, inside = ssim_l1_map(img, img, valid)
        >>> error.abs().max().item() < 1e-6, inside[0, 0, 0].tolist()
        (True, [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    """
    from kornia.losses import ssim_loss  # imported here: only runs that use this loss pay for it

    dssim = ssim_loss(img1, img2_warped, window_size, max_val=1.0, reduction="none")
    error = alpha_ssim * dssim + (1 - alpha_ssim) * (img2_warped - img1).abs()
    inside = -F.max_pool2d(-valid.to(error.dtype), window_size, stride=1, padding=window_size // 2)
    return error, inside


def ssim_l1(img1: Tensor, img2_warped: Tensor, valid: Tensor, alpha_ssim: float = 0.85,
            window_size: int = 3, fallback: tuple[Tensor, Tensor] | None = None) -> Tensor:
    """Mean SSIM + L1 error of the batch.

    ``fallback``: ``(error, inside)`` of a reference warp (:func:`ssim_l1_map` before the cascade). Where this warp
    is invalid a pixel keeps the reference's error, and the mean runs over the pixels valid in either; without
    it the mean runs over this warp's valid pixels alone.

    Args:
        img1, img2_warped, valid: ``(B, 1, H, W)``, as :func:`ssim_l1_map`.
        alpha_ssim, window_size: as :func:`ssim_l1_map`.
        fallback: ``(error, inside)``, both ``(B, 1, H, W)``, or ``None``.

    Returns:
        the loss, a scalar tensor.

    Example:
        >>> _ = torch.manual_seed(0)
        >>> img1, img2 = torch.rand(2, 1, 1, 6, 8, dtype=torch.float64)
        >>> ones = torch.ones_like(img1)
        >>> round(ssim_l1(img1, img1, ones).item(), 4), round(ssim_l1(img1, img2, ones).item(), 4) > 0
        (0.0, True)
    """
    error, inside = ssim_l1_map(img1, img2_warped, valid, alpha_ssim, window_size)
    if fallback is None:
        return torch.dot(error.flatten(), inside.flatten()) / inside.sum().clamp_min(1.0)
    combined, counted = keep_error_before(error, inside, *fallback)
    return combined.sum() / counted.sum().clamp_min(1.0)


class PhotometricSSIMLoss(Loss):
    """Self-supervised: :func:`ssim_l1` of each stage's warped image 2 against image 1, weighted over the blocks.

    Args:
        alpha_ssim: weight of the SSIM term (Monodepth2: 0.85); the rest is L1.
        window_size: SSIM's Gaussian window (odd).
        weights: as :class:`~posenet_lab.losses.Loss`.
        ssim_warmup_pairs: the SSIM share rises linearly from 0 (the L1 error alone, the paper's loss but for the
            masks) to ``alpha_ssim`` over this many training pairs; 0: ``alpha_ssim`` from the first step. SSIM of
            frames tens of pixels apart is nearly flat, so from the zero prediction Adam's steps on it are noise
            and carry the cascade out of view; the L1 error's slope there points to the truth
            (``docs/self_supervised.md``).

    Example:
        >>> from posenet_lab.losses import TrainingBatch
        >>> _ = torch.manual_seed(0)
        >>> img1, img2 = torch.rand(2, 2, 1, 8, 8)
        >>> ones = torch.ones_like(img1)
        >>> out = CascadeOutput(img2_warped=[img2, img1], valid=[ones, ones])  # derotated, then one block: aligned
        >>> batch = TrainingBatch(img1, img2, torch.zeros(2, 8), torch.zeros(2, 8))
        >>> [round(stage.item(), 4) for stage in PhotometricSSIMLoss().stage_losses(batch, out)]
        [0.0]
    """

    name = "photometric_ssim"
    trains = "t"
    needs_warps = True

    def __init__(self, alpha_ssim: float = 0.85, window_size: int = 3, weights="multistage",
                 ssim_warmup_pairs: int = 0) -> None:
        super().__init__(weights=weights)
        if not 0.0 <= float(alpha_ssim) <= 1.0:
            raise ValueError(f"loss.alpha_ssim={alpha_ssim} must lie in [0, 1]")
        if int(window_size) < 1 or int(window_size) % 2 == 0:
            raise ValueError(f"loss.window_size={window_size} must be a positive odd number")
        if int(ssim_warmup_pairs) < 0:
            raise ValueError(f"loss.ssim_warmup_pairs={ssim_warmup_pairs} must be 0 (no warm-up) or more")
        self.alpha_ssim, self.window_size = float(alpha_ssim), int(window_size)
        self.ssim_warmup_pairs = int(ssim_warmup_pairs)
        self.ssim_share = self.alpha_ssim  # the SSIM share of the current step (set_progress)

    @property
    def follows_progress(self) -> bool:
        return self.ssim_warmup_pairs > 0

    def set_progress(self, pairs_seen: int) -> None:
        """The SSIM share after ``pairs_seen`` training pairs: ``alpha_ssim * min(1, pairs_seen /
        ssim_warmup_pairs)``.

        Example:
            >>> loss = PhotometricSSIMLoss(ssim_warmup_pairs=1000)
            >>> [(loss.set_progress(n), round(loss.ssim_share, 3))[1] for n in (0, 500, 1000, 5000)]
            [0.0, 0.425, 0.85, 0.85]
        """
        if self.ssim_warmup_pairs:
            self.ssim_share = self.alpha_ssim * min(1.0, pairs_seen / self.ssim_warmup_pairs)

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        """:func:`ssim_l1` of each block's warp (``out.img2_warped[1:]``), falling back to the error before the
        cascade (``out.img2_warped[0]``) where a warp is out of view: one scalar tensor per block."""
        with torch.no_grad():
            before = ssim_l1_map(batch.img1, out.img2_warped[0], out.valid[0], self.ssim_share, self.window_size)
        return [ssim_l1(batch.img1, w, v, self.ssim_share, self.window_size, fallback=before)
                for w, v in zip(out.img2_warped[1:], out.valid[1:])]
