"""Self-supervised photometric losses: image 2 warped by the predicted translation against image 1.

Two forms share one class, :class:`PhotometricLoss`:

* the paper's (``loss=photometric_paper``, the loss of every ``experiment=paper/*`` row): the mean Charbonnier of
  ``img2_warped - img1`` over the valid pixels, at full resolution;
* coarse to fine (``loss=photometric``): the same error on every level of an image pyramid of both images (2 x 2
  means, or kornia's ``build_pyramid`` with ``pyramid=gaussian``), summed over the levels. A level ``l`` is halved
  ``l`` times, so its error keeps falling when the warp is ``2**l`` times further off, the way unsupervised optical
  flow trains (UnFlow, ARFlow, SMURF). Measured on 1,000 pairs (``python -m benchmarks.photometric_landscape``,
  ``docs/self_supervised.md``), four levels change the paper's landscape little. Optionally the data term is a
  soft census transform (SMURF's), which compares the order of a pixel's neighbours rather than their grey levels.

Every level is computed from image 2 warped once at full resolution (the network's own warp): for the nearly
translational warps of a downward camera, blurring after the warp is blurring before it. A pixel of a coarse level
counts where every full-resolution pixel under its kernel sampled inside image 2.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from posenet_lab.models import CascadeOutput

from .base import Loss, TrainingBatch
from .charbonnier import ALPHA, EPSILON, charbonnier

DATA_TERMS = ("charbonnier", "census", "ssim")
NORMALIZE = ("none", "zero")
PYRAMIDS = ("mean", "gaussian")
OUT_OF_VIEW = ("ignore", "before")
# A coarse pixel counts where its pooled validity is 1 up to rounding: every pixel under its kernels was valid.
_VALID_LEVEL = 1.0 - 1e-4


def photometric_loss(
    img1: Tensor, img2_warped: Tensor, valid: Tensor, alpha: float = ALPHA, epsilon: float = EPSILON
) -> Tensor:
    """Mean Charbonnier of ``img2_warped - img1`` over the valid pixels of the batch (a scalar; the paper's loss).

    Args:
        img1, img2_warped: ``(B, 1, H, W)`` in [0, 1].
        valid: ``(B, 1, H, W)``, 1 where the warp sampled inside image 2.
        alpha, epsilon: the Charbonnier penalty's.

    Returns:
        the loss, a scalar tensor (0 when no pixel is valid).

    Example:
        >>> img = torch.rand(2, 1, 8, 8)
        >>> float(photometric_loss(img, img, torch.ones_like(img))) < 1e-8
        True
    """
    penalty = charbonnier(img2_warped - img1, alpha, epsilon)
    # A dot product sums the masked penalty in one pass, without materialising penalty * valid.
    return torch.dot(penalty.flatten(), valid.flatten().to(penalty.dtype)) / valid.sum().clamp_min(1.0)


def image_pyramid(image: Tensor, levels: int, kind: str = "mean") -> list[Tensor]:
    """``levels`` images, the first ``image (B, C, H, W)`` itself, each next one halved: by the mean of each 2 x 2
    block (``mean``), or blurred with the 5 x 5 binomial kernel first (``gaussian``,
    ``kornia.geometry.transform.build_pyramid``: 25x the time, 235 against 9 ms forward and backward for 32 images
    of 224 x 320 on 2 CPU cores).

    Args:
        image: ``(B, C, H, W)`` images.
        levels: the number of levels (1: ``[image]``).
        kind: ``mean`` or ``gaussian``.

    Returns:
        ``levels`` tensors, level ``l`` of shape ``(B, C, H // 2**l, W // 2**l)``.

    Example:
        >>> [tuple(level.shape[-2:]) for level in image_pyramid(torch.rand(1, 1, 32, 48), 3)]
        [(32, 48), (16, 24), (8, 12)]
    """
    if kind not in PYRAMIDS:
        raise ValueError(f"loss.pyramid={kind!r} is unknown; expected one of {PYRAMIDS}")
    if kind == "gaussian":
        from kornia.geometry.transform import build_pyramid

        return build_pyramid(image, levels)
    out = [image]
    for _ in range(levels - 1):
        out.append(F.avg_pool2d(out[-1], 2))
    return out


def valid_pyramid(valid: Tensor, levels: int, kind: str = "mean") -> list[Tensor]:
    """The validity mask at each pyramid level: 1 where every full-resolution pixel under the level's kernels was
    valid, else 0.

    Args:
        valid: ``(B, 1, H, W)`` mask of the full-resolution pixels.
        levels, kind: as :func:`image_pyramid`.

    Returns:
        ``levels`` masks of ``valid``'s dtype, level ``l`` of shape ``(B, 1, H // 2**l, W // 2**l)``.

    Example:
        >>> valid = torch.ones(1, 1, 4, 4)
        >>> valid[..., 0] = 0  # the first column is out of view
        >>> valid_pyramid(valid, 2)[1][0, 0].tolist()
        [[0.0, 1.0], [0.0, 1.0]]
    """
    return [(level >= _VALID_LEVEL).to(valid.dtype) for level in image_pyramid(valid.float(), levels, kind)]


def soft_census(image: Tensor, patch: int = 7) -> Tensor:
    """SMURF's soft census transform ``(B, patch**2, H, W)`` of ``image (B, 1, H, W)`` in [0, 1]: for each
    neighbour ``d = (neighbour - centre) * 255``, ``d / sqrt(0.81 + d**2)`` (about the sign of ``d``, smooth).

    Args:
        image: ``(B, 1, H, W)`` grey images in [0, 1] (replicated at the border).
        patch: the odd window size.

    Returns:
        ``(B, patch**2, H, W)`` one soft sign per neighbour (the centre's own is 0).

    Example:
        >>> soft_census(torch.rand(1, 1, 10, 12), patch=3).shape
        torch.Size([1, 9, 10, 12])
    """
    neighbours = F.unfold(F.pad(image, [patch // 2] * 4, mode="replicate"), patch)
    neighbours = neighbours.view(image.shape[0], patch * patch, *image.shape[-2:])
    d = (neighbours - image) * 255.0
    return d * torch.rsqrt(0.81 + d * d)


def census_distance(census1: Tensor, census2: Tensor) -> Tensor:
    """The soft Hamming distance of two census transforms: ``sum d**2 / (0.1 + d**2)`` over the neighbours, divided
    by their number (so it lies in [0, 1)).

    Args:
        census1, census2: ``(B, N, H, W)`` :func:`soft_census` of two images.

    Returns:
        ``(B, 1, H, W)`` the distance per pixel.

    Example:
        >>> census = soft_census(torch.rand(1, 1, 5, 5), patch=3)
        >>> distance = census_distance(census, census)
        >>> distance.shape, distance.max().item()
        (torch.Size([1, 1, 5, 5]), 0.0)
    """
    d2 = (census1 - census2).square()
    return (d2 / (0.1 + d2)).mean(dim=1, keepdim=True)


def masked_mean(error: Tensor, valid: Tensor, per_pair: bool = False) -> Tensor:
    """Mean of ``error`` over the ``valid`` pixels: over the batch's (a scalar), or, with ``per_pair``, over each
    pair's own.

    Args:
        error: ``(B, 1, h, w)`` per-pixel error.
        valid: ``(B, 1, h, w)`` 1 where a pixel counts, 0 elsewhere.
        per_pair: one mean per pair instead of one for the batch.

    Returns:
        a scalar tensor, or ``(B,)`` with ``per_pair`` (0 where no pixel counts).

    Example:
        >>> error = torch.tensor([[[[1.0, 3.0]]], [[[5.0, 7.0]]]])
        >>> valid = torch.tensor([[[[1.0, 1.0]]], [[[1.0, 0.0]]]])
        >>> masked_mean(error, valid).item(), masked_mean(error, valid, per_pair=True).tolist()
        (3.0, [2.0, 5.0])
    """
    if per_pair:
        return (error * valid).flatten(1).sum(1) / valid.flatten(1).sum(1).clamp_min(1.0)
    return torch.dot(error.flatten(), valid.flatten().to(error.dtype)) / valid.sum().clamp_min(1.0)


def level_errors(
    img1_levels: Sequence[Tensor], img2_warped: Tensor, valid: Tensor, data_term: str = "charbonnier",
    alpha: float = ALPHA, epsilon: float = EPSILON, census_patch: int = 7, pyramid: str = "mean",
) -> list[tuple[Tensor, Tensor]]:
    """Per pyramid level, the per-pixel error ``(B, 1, h, w)`` of image 2 warped against image 1, and its validity.

    Args:
        img1_levels: :func:`image_pyramid` of image 1 (of the kind ``pyramid``): as many levels as wanted.
        img2_warped, valid: ``(B, 1, H, W)`` image 2 warped into camera 1 and its validity.
        data_term: ``charbonnier`` (of the grey-level difference), ``census`` (soft census distance) or ``ssim``
            (Monodepth2's SSIM + L1, :func:`~posenet_lab.losses.photometric_ssim.ssim_l1_map`).
        alpha, epsilon: the Charbonnier penalty's.
        census_patch: the census transform's odd window.
        pyramid: ``mean`` or ``gaussian`` (:func:`image_pyramid`).

    Returns:
        one ``(error, valid)`` per level, both ``(B, 1, h, w)`` at that level's size.

    Example:
        >>> img1 = torch.rand(2, 1, 8, 8)
        >>> errors = level_errors(image_pyramid(img1, 2), img1, torch.ones_like(img1))
        >>> [tuple(error.shape) for error, valid in errors]
        [(2, 1, 8, 8), (2, 1, 4, 4)]
    """
    if data_term not in DATA_TERMS:
        raise ValueError(f"loss.data_term={data_term!r} is unknown; expected one of {DATA_TERMS}")
    count = len(img1_levels)
    warped_levels = image_pyramid(img2_warped, count, pyramid) if count > 1 else [img2_warped]
    valid_levels = valid_pyramid(valid, count, pyramid) if count > 1 else [valid]
    out = []
    for a, b, v in zip(img1_levels, warped_levels, valid_levels):
        if data_term == "census":
            error = census_distance(soft_census(a, census_patch), soft_census(b, census_patch))
        elif data_term == "ssim":  # Monodepth2's SSIM + L1; a pixel counts where its whole 3 x 3 window is valid
            from .photometric_ssim import ssim_l1_map

            error, v = ssim_l1_map(a, b, v)
        else:
            error = charbonnier(b - a, alpha, epsilon)
        out.append((error, v))
    return out


def keep_error_before(error: Tensor, valid: Tensor, error_before: Tensor,
                      valid_before: Tensor) -> tuple[Tensor, Tensor]:
    """Pixels a warp sampled outside image 2 keep their error from before the cascade (not differentiated).

    So a warp that pushes the image out of view can never score below the unaligned error.

    Args:
        error, valid: ``(B, 1, h, w)`` this warp's per-pixel error and validity.
        error_before, valid_before: ``(B, 1, h, w)`` the same before the cascade (image 2 derotated).

    Returns:
        ``(error, counted)``, both ``(B, 1, h, w)``: the combined error, and the pixels that count, those valid
        before or now.

    Example:
        >>> error, valid = torch.tensor([[[[0.25, 0.0]]]]), torch.tensor([[[[1.0, 0.0]]]])  # pixel 2 out of view
        >>> combined, counted = keep_error_before(error, valid, torch.full((1, 1, 1, 2), 0.5), torch.ones(1, 1, 1, 2))
        >>> combined.tolist(), counted.tolist()
        ([[[[0.25, 0.5]]]], [[[[1.0, 1.0]]]])
    """
    combined = error * valid + error_before.detach() * valid_before * (1 - valid)
    return combined, torch.maximum(valid, valid_before)


def reduce_levels(errors: Sequence[tuple[Tensor, Tensor]], level_weights: Sequence[float], per_pair: bool = False,
                  before: Sequence[tuple[Tensor, Tensor]] | None = None) -> Tensor:
    """``sum_l w_l * mean_l`` of :func:`level_errors`.

    ``before``: the same levels' errors before the cascade (image 2 derotated). A pixel this warp sampled outside
    image 2 then keeps its error from before, and each mean runs over the pixels valid before or now; without it a
    pixel out of view leaves the mean, so that a warp which pushes a high-error pair out of view lowers the loss
    (and a warp with nothing in view scores 0).

    Args:
        errors: :func:`level_errors`, one ``(error, valid)`` per level, both ``(B, 1, h, w)``.
        level_weights: one weight per level (levels of weight 0 are skipped; at least one must be positive).
        per_pair: each pair's loss instead of the batch's.
        before: :func:`level_errors` before the cascade, or ``None``.

    Returns:
        a scalar tensor, or ``(B,)`` with ``per_pair``.

    Example:
        >>> error = torch.tensor([[[[1.0, 3.0]]], [[[5.0, 7.0]]]])
        >>> valid = torch.tensor([[[[1.0, 1.0]]], [[[1.0, 0.0]]]])
        >>> reduce_levels([(error, valid), (error, torch.ones_like(valid))], [1.0, 0.5]).item()  # 3 + 0.5 * 4
        5.0
    """
    total = None
    for level, (weight, (error, valid)) in enumerate(zip(level_weights, errors)):
        if not weight:
            continue
        if before is None:
            term = masked_mean(error, valid, per_pair)
        else:
            term = masked_mean(*keep_error_before(error, valid, *before[level]), per_pair)
        total = float(weight) * term if total is None else total + float(weight) * term
    if total is None:
        raise ValueError(f"level_weights={list(level_weights)} weighs none of the {len(errors)} levels; at least one "
                         "weight must be positive")
    return total


def pyramid_photometric_loss(
    img1_levels: Sequence[Tensor], img2_warped: Tensor, valid: Tensor, level_weights: Sequence[float],
    data_term: str = "charbonnier", alpha: float = ALPHA, epsilon: float = EPSILON, census_patch: int = 7,
    per_pair: bool = False, pyramid: str = "mean", before: Sequence[tuple[Tensor, Tensor]] | None = None,
) -> Tensor:
    """The photometric error summed over the levels of an image pyramid, ``sum_l w_l * mean_l``: :func:`level_errors`
    reduced by :func:`reduce_levels`; ``per_pair``: ``(B,)`` each pair's loss instead of the batch's (diagnostics).

    Args:
        img1_levels: :func:`image_pyramid` of image 1 ``(B, 1, H, W)``, at least ``len(level_weights)`` levels.
        img2_warped, valid: ``(B, 1, H, W)`` image 2 warped into camera 1 and its validity.
        level_weights: one weight per level, full resolution first.
        data_term, alpha, epsilon, census_patch, pyramid: as :func:`level_errors`.
        per_pair, before: as :func:`reduce_levels`.

    Returns:
        a scalar tensor, or ``(B,)`` with ``per_pair``.

    Example:
        >>> img1, img2 = torch.rand(2, 1, 1, 32, 32)
        >>> levels = image_pyramid(img1, 3)
        >>> same = pyramid_photometric_loss(levels, img1, torch.ones_like(img1), [1, 1, 1])
        >>> other = pyramid_photometric_loss(levels, img2, torch.ones_like(img1), [1, 1, 1])
        >>> bool(same < 1e-6 < other)
        True
    """
    errors = level_errors(img1_levels[:len(level_weights)], img2_warped, valid, data_term, alpha, epsilon,
                          census_patch, pyramid)
    return reduce_levels(errors, level_weights, per_pair, before)


class PhotometricLoss(Loss):
    """Self-supervised: the photometric error of image 2 warped by each stage's translation against image 1, over
    the valid pixels, weighted over the blocks (no labels are read).

    Args:
        weights, alpha, epsilon: as :class:`~posenet_lab.losses.Loss`.
        levels: Gaussian pyramid levels the error is measured on (1: full resolution only, the paper's loss).
        level_weights: one weight per level, full resolution first (``null``: 1 for every level).
        data_term: ``charbonnier`` (the paper's, of grey levels), ``census`` (SMURF's soft census) or ``ssim``
            (Monodepth2's SSIM + L1 with 3 x 3 windows: ``loss=photometric_ssim``).
        census_patch: the census transform's odd window.
        normalize: ``none`` (the paper's mean over the batch's pixels) or ``zero``: each pair's loss divided by its
            loss before the cascade (image 2 derotated, no translation; not differentiated), then averaged over the
            pairs, so that a low-contrast floor pulls the network as hard as a high-contrast one. The minimum stays
            at the truth; the value is the share of the unaligned error left.
        pyramid: ``mean`` (2 x 2 means) or ``gaussian`` (kornia's 5 x 5 binomial pyramid, slower): see
            :func:`image_pyramid`.
        out_of_view: ``ignore`` (the paper's: a pixel sampled outside image 2 leaves the mean, so that pushing a
            pair's image out of view lowers the loss, to 0 with nothing in view) or ``before``: such a pixel keeps
            its error from before the cascade, so leaving the view never pays (as ``loss=photometric_ssim`` does).
        fine_warmup_pairs: a curriculum over the levels, in training pairs: at first only the coarsest level
            counts, and the finer ones join one after the other, coarse to fine, each ramped linearly, all at their
            ``level_weights`` after this many pairs (0: all from the first step). The coarse levels' basin is as
            wide as the motion; the full-resolution level's is sharper but flat far from the truth.

    Example:
        >>> loss = PhotometricLoss(levels=5, fine_warmup_pairs=3072)      # conf/loss/photometric.yaml
        >>> loss.level_weights
        [1.0, 1.0, 1.0, 1.0, 1.0]
        >>> from posenet_lab.losses import TrainingBatch
        >>> _ = torch.manual_seed(0)
        >>> img1, img2 = torch.rand(2, 2, 1, 8, 8)
        >>> ones = torch.ones_like(img1)
        >>> out = CascadeOutput(img2_warped=[img2, img1], valid=[ones, ones])  # derotated, then one block: aligned
        >>> batch = TrainingBatch(img1, img2, torch.zeros(2, 8), torch.zeros(2, 8))
        >>> [round(stage.item(), 4) for stage in PhotometricLoss().stage_losses(batch, out)]
        [0.0]
    """

    name = "photometric"
    trains = "t"
    needs_warps = True

    def __init__(self, weights: str | Sequence[float] = "multistage", alpha: float = ALPHA,
                 epsilon: float = EPSILON, levels: int = 1, level_weights: Sequence[float] | None = None,
                 data_term: str = "charbonnier", census_patch: int = 7, normalize: str = "none",
                 pyramid: str = "mean", out_of_view: str = "ignore", fine_warmup_pairs: int = 0) -> None:
        super().__init__(weights=weights, alpha=alpha, epsilon=epsilon)
        if int(levels) < 1 or int(levels) > 6:
            raise ValueError(f"loss.levels={levels} must be between 1 (full resolution) and 6")
        self.levels = int(levels)
        self.level_weights = [1.0] * self.levels if level_weights is None else [float(w) for w in level_weights]
        if len(self.level_weights) != self.levels or min(self.level_weights) < 0 or not any(self.level_weights):
            raise ValueError(f"loss.level_weights={list(self.level_weights)} must give {self.levels} non-negative "
                             "weights (one per loss.levels), not all 0")
        for setting, value, allowed in (("data_term", data_term, DATA_TERMS), ("normalize", normalize, NORMALIZE),
                                        ("pyramid", pyramid, PYRAMIDS), ("out_of_view", out_of_view, OUT_OF_VIEW)):
            if value not in allowed:
                raise ValueError(f"loss.{setting}={value!r} is unknown; expected one of {allowed}")
        self.data_term, self.normalize, self.pyramid, self.out_of_view = data_term, normalize, pyramid, out_of_view
        if int(census_patch) < 3 or int(census_patch) % 2 == 0:
            raise ValueError(f"loss.census_patch={census_patch} must be an odd number of at least 3")
        self.census_patch = int(census_patch)
        if int(fine_warmup_pairs) < 0:
            raise ValueError(f"loss.fine_warmup_pairs={fine_warmup_pairs} must be 0 (no curriculum) or more")
        self.fine_warmup_pairs = int(fine_warmup_pairs)
        self.step_level_weights = list(self.level_weights)  # the weights of the current step (set_progress)

    @property
    def follows_progress(self) -> bool:
        return self.fine_warmup_pairs > 0 and self.levels > 1

    def set_progress(self, pairs_seen: int) -> None:
        """The level weights after ``pairs_seen`` training pairs (``fine_warmup_pairs``): level ``l`` (0: full
        resolution, ``levels - 1``: the coarsest) counts ``clip(u (L - 1) - (L - 2 - l), 0, 1)`` of its weight, with
        ``u = pairs_seen / fine_warmup_pairs`` and ``L`` levels.

        Example:
            >>> loss = PhotometricLoss(levels=3, fine_warmup_pairs=1000)
            >>> for pairs in (0, 250, 500, 750, 1000):
            ...     loss.set_progress(pairs)
            ...     print(pairs, loss.step_level_weights)
            0 [0.0, 0.0, 1.0]
            250 [0.0, 0.5, 1.0]
            500 [0.0, 1.0, 1.0]
            750 [0.5, 1.0, 1.0]
            1000 [1.0, 1.0, 1.0]
        """
        if not self.follows_progress:
            return
        u, last = min(1.0, pairs_seen / self.fine_warmup_pairs), self.levels - 1
        self.step_level_weights = [weight * min(1.0, max(0.0, u * last - (last - 1 - level)))
                                   for level, weight in enumerate(self.level_weights)]

    @staticmethod
    def name_of(cfg) -> str:
        """``photometric_paper`` for a config of the paper's form (runs from before the pyramid included: they have
        no ``levels``), else ``photometric``.

        Args:
            cfg: a ``loss`` config (a mapping of this class's settings; ``_target_`` is ignored).

        Returns:
            the loss's name for reports.

        Example:
            >>> PhotometricLoss.name_of({"_target_": "posenet_lab.losses.PhotometricLoss", "weights": "multistage"})
            'photometric_paper'
            >>> PhotometricLoss.name_of({"levels": 4})
            'photometric'
        """
        try:
            form = PhotometricLoss(**{k: v for k, v in dict(cfg).items() if k != "_target_"})
        except (TypeError, ValueError):
            return "photometric"
        return "photometric_paper" if form.is_paper_form else "photometric"

    @property
    def is_paper_form(self) -> bool:
        """The paper's exact loss: full resolution only, Charbonnier of grey levels, out-of-view pixels ignored.

        Example:
            >>> PhotometricLoss().is_paper_form, PhotometricLoss(data_term="census").is_paper_form
            (True, False)
        """
        return (self.levels == 1 and self.data_term == "charbonnier" and self.level_weights == [1.0]
                and self.normalize == "none" and self.out_of_view == "ignore")

    def image1_levels(self, img1: Tensor) -> list[Tensor]:
        """:func:`image_pyramid` of image 1 ``(B, 1, H, W)`` with this loss's ``levels`` and ``pyramid``.

        Example:
            >>> [tuple(level.shape) for level in PhotometricLoss(levels=2).image1_levels(torch.rand(2, 1, 8, 8))]
            [(2, 1, 8, 8), (2, 1, 4, 4)]
        """
        return image_pyramid(img1, self.levels, self.pyramid) if self.levels > 1 else [img1]

    def errors(self, img1_levels: Sequence[Tensor], img2_warped: Tensor, valid: Tensor) -> list[tuple[Tensor, Tensor]]:
        """:func:`level_errors` of one warp of image 2, with this loss's settings.

        Args:
            img1_levels: :meth:`image1_levels` of image 1.
            img2_warped, valid: ``(B, 1, H, W)`` image 2 warped into camera 1 and its validity.

        Returns:
            one ``(error, valid)`` per level, both ``(B, 1, h, w)``.
        """
        return level_errors(img1_levels, img2_warped, valid, self.data_term, self.alpha, self.epsilon,
                            self.census_patch, self.pyramid)

    def pair_losses(self, img1: Tensor, img2_warped: Tensor, valid: Tensor, per_pair: bool = False,
                    img1_levels: Sequence[Tensor] | None = None,
                    before: Sequence[tuple[Tensor, Tensor]] | None = None) -> Tensor:
        """The loss of one warp of image 2 (a scalar, or ``(B,)`` with ``per_pair``); ``before``: the errors before
        the cascade (:meth:`errors` of image 2 derotated), which ``out_of_view=before`` keeps for pixels out of view
        (see :func:`reduce_levels`).

        Args:
            img1: ``(B, 1, H, W)`` image 1.
            img2_warped, valid: ``(B, 1, H, W)`` image 2 warped into camera 1 and its validity.
            per_pair: each pair's loss instead of the batch's.
            img1_levels: :meth:`image1_levels` of ``img1``, if already computed.
            before: the errors before the cascade, or ``None``.

        Returns:
            a scalar tensor, or ``(B,)`` with ``per_pair``.

        Example:
            >>> img1 = torch.rand(2, 1, 8, 8)
            >>> PhotometricLoss(levels=2).pair_losses(img1, img1, torch.ones_like(img1), per_pair=True).shape
            torch.Size([2])
        """
        if self.is_paper_form and not per_pair:
            return photometric_loss(img1, img2_warped, valid, self.alpha, self.epsilon)
        levels = img1_levels if img1_levels is not None else self.image1_levels(img1)
        return reduce_levels(self.errors(levels, img2_warped, valid), self.step_level_weights, per_pair,
                             before if self.out_of_view == "before" else None)

    def stage_losses(self, batch: TrainingBatch, out: CascadeOutput) -> list[Tensor]:
        """The loss of image 2 warped by each block (``out.img2_warped[1:]``) against ``batch.img1``.

        Returns:
            one scalar tensor per block.
        """
        # out.img2_warped[0] is image 2 before the first block (derotated): no block's prediction is in it.
        if self.is_paper_form:
            return [photometric_loss(batch.img1, w, v, self.alpha, self.epsilon)
                    for w, v in zip(out.img2_warped[1:], out.valid[1:])]
        img1_levels = self.image1_levels(batch.img1)
        before, scale = None, None
        if self.out_of_view == "before" or self.normalize == "zero":
            with torch.no_grad():
                before = self.errors(img1_levels, out.img2_warped[0], out.valid[0])
                if self.normalize == "zero":
                    scale = reduce_levels(before, self.step_level_weights, per_pair=True).clamp_min(1e-6).reciprocal()
        per_pair = scale is not None
        stages = [self.pair_losses(batch.img1, w, v, per_pair, img1_levels, before)
                  for w, v in zip(out.img2_warped[1:], out.valid[1:])]
        return [(stage * scale).mean() for stage in stages] if per_pair else stages

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(weights={self.weights!r}, levels={self.levels}, "
                f"level_weights={self.level_weights}, data_term={self.data_term!r}, normalize={self.normalize!r}, "
                f"out_of_view={self.out_of_view!r})")
