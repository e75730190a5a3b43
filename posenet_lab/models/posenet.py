"""The cascaded ICSTN pose network (paper section III): plain, image-pyramid and feature-pyramid variants.

Input ``img1, img2 (B, 1, H, W)`` in [0, 1] and ``pose (B, 8)`` homo8 (``docs/conventions.md``): camera 1's tilt, the
relative rotation ``cam2_R_cam1`` and the initial translation ``t_cam2`` (zeros, or a prior). Block ``k`` sees
image 1 beside image 2 warped into camera 1 by ``cam2_R_cam1 + t nᵀ`` with the translation so far (for
``k = 1`` that is the derotation, plus the prior), at its pyramid scale, and predicts an increment in camera 1's
(derotated) frame that :func:`~posenet_lab.geometry.compose_translation` adds to ``t``.

Image 2 is always warped from the original image with the whole homography (one bilinear interpolation, the
validity mask exact); a pyramid block downsamples the warped pair. With a feature pyramid extractor the features
of the derotated image 2 are warped at their own resolution instead, by the homography that remains after the
derotation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from torch import Tensor, nn

from posenet_lab.geometry import (
    compose_translation,
    homography_from_rtn,
    intrinsics_at_stride,
    pixel_homography,
    residual_homography,
    rtn_from_homo8,
    warp_by_homography,
)
from posenet_lab.registry import UnknownEntryError

from .block import PoseBlock, build_block
from .cascade_io import CascadeOutput, check_pair, default_intrinsics, full_precision
from .errors import ModelConfigError
from .layers import init_paper_weights
from .pyramid import DOWNSAMPLING, FeaturePyramid, check_scale, downsample
from .receptive_field import path_output_hw, receptive_field
from .uncertainty import build_uncertainty

SHARING = ("none", "conv", "fc", "all")


def expand_blocks(blocks: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Block configs with ``repeat: n`` written out ``n`` times."""
    if not blocks:
        raise ModelConfigError("model.blocks must list at least one block")
    expanded = []
    for i, spec in enumerate(blocks):
        spec = dict(spec)
        repeat = spec.pop("repeat", 1)
        if int(repeat) < 1:
            raise ModelConfigError(f"model.blocks[{i}].repeat={repeat} must be at least 1")
        expanded += [dict(spec) for _ in range(int(repeat))]
    return expanded


def _signature(module: nn.Module) -> list:
    path = getattr(module, "path", None)
    return [type(module).__name__, path, [(n, tuple(p.shape)) for n, p in module.named_parameters()]]


def share_weights(blocks: nn.ModuleList, share: str) -> None:
    """Let every block use block 1's convolutions (``conv``), fully connected layer (``fc``) or both (``all``)."""
    if share not in SHARING:
        raise ModelConfigError(f"model.share={share!r} is unknown; expected one of {SHARING}")
    parts = {"none": (), "conv": ("body",), "fc": ("head",), "all": ("body", "head")}[share]
    for part in parts:
        first = getattr(blocks[0], part)
        for k, block in enumerate(blocks[1:], start=2):
            if _signature(getattr(block, part)) != _signature(first):
                what = "convolution layers" if part == "body" else "fully connected layer"
                raise ModelConfigError(
                    f"model.share={share}: block {k}'s {what} {_signature(getattr(block, part))[1:]} do not match "
                    f"block 1's {_signature(first)[1:]}; shared weights need identical shapes"
                )
            setattr(block, part, first)


class PoseNet(nn.Module):
    """Cascade of network blocks predicting the distance-scaled translation ``t_cam2``.

    Args:
        blocks: block configs (see :mod:`posenet_lab.models.block`), each optionally with ``repeat``, ``scale``
            (image pyramid: the block sees the pair at ``1/scale`` resolution) or ``level`` (feature pyramid:
            the block sees the extractor's features after that many layers).
        image_size: ``[H, W]`` the model is built for.
        downsample: ``bilinear`` or ``avgpool`` (image pyramids).
        share: ``none``, ``conv``, ``fc`` or ``all``: weights shared between blocks.
        extractor: ``{channels, kernels, strides}`` of a feature pyramid extractor, or ``None``.
        intrinsics: ``{fx, fy, cx, cy}``; default the 90° camera of ``image_size``.
        uncertainty: ``none``, ``gaussian`` or ``laplace`` (:mod:`posenet_lab.models.uncertainty`): a second output
            ``sigma (B, 3)``, the standard deviation of each axis of the final ``t``, from the last block's features;
            ``forward`` then returns ``(t, sigma)``.
        name: the config's name, for messages and summaries.
    """

    output_names: tuple[str, ...] = ("t",)

    def __init__(
        self,
        blocks: Sequence[Mapping[str, Any]],
        image_size: Sequence[int] = (224, 320),
        downsample: str = "bilinear",
        share: str = "none",
        extractor: Mapping[str, Any] | None = None,
        intrinsics: Mapping[str, float] | None = None,
        uncertainty: str | None = "none",
        name: str = "posenet",
    ) -> None:
        super().__init__()
        if len(image_size) != 2 or min(int(s) for s in image_size) < 8:
            raise ModelConfigError(f"model.image_size must be [H, W] of at least 8 pixels, got {list(image_size)}")
        if downsample not in DOWNSAMPLING:
            raise ModelConfigError(f"model.downsample={downsample!r} is unknown; expected one of {DOWNSAMPLING}")
        self.name = name
        self.image_hw = (int(image_size[0]), int(image_size[1]))
        self.downsample_mode = downsample
        self.share = share
        camera = default_intrinsics(self.image_hw, dict(intrinsics) if intrinsics else None)
        self.register_buffer("K", camera.matrix(torch.float32), persistent=False)

        specs = expand_blocks(blocks)
        self.extractor = None
        if extractor is not None:
            extractor = dict(extractor)
            try:
                self.extractor = FeaturePyramid(**extractor)
            except TypeError as error:
                raise ModelConfigError(f"model.extractor: {error}") from None
        self.scales: list[int] = []
        self.levels: list[int] = []
        built = []
        for k, spec in enumerate(specs):
            where = f"model.blocks[{k}]"
            if self.extractor is None:
                if "level" in spec:
                    raise ModelConfigError(f"{where}.level needs model.extractor (a feature pyramid)")
                scale = int(spec.get("scale", 1))
                check_scale(scale, self.image_hw, where)
                in_channels, in_hw = 2, (self.image_hw[0] // scale, self.image_hw[1] // scale)
                self.scales.append(scale)
            else:
                if "scale" in spec:
                    raise ModelConfigError(f"{where}.scale is for image pyramids; with an extractor use level")
                level = int(spec.get("level", self.extractor.num_levels))
                if not 1 <= level <= self.extractor.num_levels:
                    raise ModelConfigError(
                        f"{where}.level={level} must be between 1 and the extractor's {self.extractor.num_levels}"
                    )
                in_channels = 2 * self.extractor.channels[level - 1]
                in_hw = path_output_hw(self.extractor.path[:level], *self.image_hw)
                self.levels.append(level)
            built.append(build_block(spec, in_channels, in_hw, 3, where))
        self.blocks = nn.ModuleList(built)
        init_paper_weights(self)
        share_weights(self.blocks, share)
        channels, height, width = built[-1].feature_shape
        try:
            self.scale_head = build_uncertainty(uncertainty, channels, (height, width))  # after the paper's init
        except UnknownEntryError as error:
            raise ModelConfigError(f"{error} (or none)") from None
        self.uncertainty = "none" if self.scale_head is None else str(uncertainty)
        if self.scale_head is not None:
            self.output_names = ("t", "sigma")

    # ----------------------------------------------------------------------------------------------------------
    # Description (summaries, tests)

    def receptive_fields(self) -> list[list[int]]:
        """Per block ``[rf, scale]``: receptive field in pixels of the block's input and its pyramid scale (the
        paper's ``rf x scale``); feature-pyramid blocks count from the full-resolution image (scale 1)."""
        if self.extractor is None:
            return [[receptive_field(b.path), s] for b, s in zip(self.blocks, self.scales)]
        return [[receptive_field(self.extractor.path[:lv] + b.path), 1] for b, lv in zip(self.blocks, self.levels)]

    def block_convs(self) -> list[int]:
        """Convolution layers per block (the extractor's are not included)."""
        return [b.num_convs for b in self.blocks]

    def block_output_shapes(self) -> list[tuple[int, int, int]]:
        """``(C, h, w)`` of each block's last feature map, before its head."""
        return [b.feature_shape for b in self.blocks]

    # ----------------------------------------------------------------------------------------------------------
    # Forward

    def forward(self, img1: Tensor, img2: Tensor, pose: Tensor) -> Tensor | tuple[Tensor, Tensor]:
        """``img1, img2 (B, 1, H, W), pose (B, 8) -> t (B, 3)``: the refined distance-scaled translation; with an
        uncertainty head ``(t, sigma)``, ``sigma (B, 3)`` the standard deviation of each axis of ``t``."""
        out = self.cascade(img1, img2, pose, return_warps=False)
        if self.scale_head is None:
            return out.t_cam2[-1]
        return out.t_cam2[-1], out.sigma

    def cascade(self, img1: Tensor, img2: Tensor, pose: Tensor, return_warps: bool = True) -> CascadeOutput:
        """Run every block; with ``return_warps`` also give image 2 warped by each stage's translation."""
        check_pair(img1, img2, pose, self.image_hw, self.name)
        with full_precision(img1):
            cam2_R_cam1, t_cam2, n_cam1 = rtn_from_homo8(pose.float())
        if self.extractor is None:
            return self._image_cascade(img1, img2, cam2_R_cam1, t_cam2, n_cam1, return_warps)
        return self._feature_cascade(img1, img2, cam2_R_cam1, t_cam2, n_cam1, return_warps)

    def _warp_image2(self, img2, cam2_R_cam1, t_cam2, n_cam1, with_valid: bool = True):
        with full_precision(img2):
            cam2_Hpix_cam1 = pixel_homography(homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1), self.K)
            return warp_by_homography(img2, cam2_Hpix_cam1, with_valid=with_valid)

    def _block_outputs(self, block: PoseBlock, x: Tensor) -> tuple[Tensor, Tensor]:
        """``block``'s translation increment (camera 1's frame) and its feature map (the uncertainty head reads the
        last block's)."""
        features = block.body(x)
        return block.head(features).float(), features

    def _refine(self, block: PoseBlock, x: Tensor, t_cam2: Tensor, cam2_R_cam1: Tensor) -> tuple[Tensor, Tensor]:
        """Run ``block`` on its input and compose its increment into ``t_cam2``; returns the new translation and the
        block's feature map."""
        increment_cam1, features = self._block_outputs(block, x)
        with full_precision(x):
            return compose_translation(t_cam2, cam2_R_cam1, increment_cam1), features

    def _add_uncertainty(self, out: CascadeOutput, features: Tensor) -> None:
        """The scale head reads the last block's features with their gradient stopped: it learns the size of the
        errors from what the translation learned, and cannot change it (a likelihood's gradients, large for the
        heavy-tailed errors of these networks, made the shared features worse when they flowed back)."""
        if self.scale_head is not None:
            out.log_scale = self.scale_head(features.detach())
            out.sigma = self.scale_head.sigma(out.log_scale)

    def _image_cascade(self, img1, img2, cam2_R_cam1, t_cam2, n_cam1, return_warps) -> CascadeOutput:
        out = CascadeOutput(t_cam2=[])
        img1_levels: dict[int, Tensor] = {}
        for k, (block, scale) in enumerate(zip(self.blocks, self.scales)):
            warped, valid = self._warp_image2(img2, cam2_R_cam1, t_cam2, n_cam1, with_valid=return_warps)
            if return_warps:
                out.add_warp(warped, valid)
            if scale not in img1_levels:
                img1_levels[scale] = downsample(img1, scale, self.downsample_mode)
            x = torch.cat([img1_levels[scale], downsample(warped, scale, self.downsample_mode)], dim=1)
            t_cam2, features = self._refine(block, x, t_cam2, cam2_R_cam1)
            out.t_cam2.append(t_cam2)
        self._add_uncertainty(out, features)
        if return_warps:
            out.add_warp(*self._warp_image2(img2, cam2_R_cam1, t_cam2, n_cam1))
        return out

    def _feature_cascade(self, img1, img2, cam2_R_cam1, t_cam2, n_cam1, return_warps) -> CascadeOutput:
        out = CascadeOutput(t_cam2=[])
        derotated, valid = self._warp_image2(img2, cam2_R_cam1, t_cam2, n_cam1, with_valid=return_warps)
        if return_warps:
            out.add_warp(derotated, valid)
        features1 = self.extractor(img1)
        features2 = self.extractor(derotated)
        with full_precision(img1):
            cam2_H_derotated = homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1)
        for k, (block, level) in enumerate(zip(self.blocks, self.levels)):
            f2 = features2[level - 1]
            if k > 0:
                with full_precision(f2):
                    cam2_H_cam1 = homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1)
                    remaining = residual_homography(cam2_H_derotated, cam2_H_cam1)
                    K_level = intrinsics_at_stride(self.K, self.extractor.strides_to(level))
                    f2, _ = warp_by_homography(f2, pixel_homography(remaining, K_level), with_valid=False)
            t_cam2, features = self._refine(block, torch.cat([features1[level - 1], f2], dim=1), t_cam2, cam2_R_cam1)
            out.t_cam2.append(t_cam2)
            if return_warps:
                out.add_warp(*self._warp_image2(img2, cam2_R_cam1, t_cam2, n_cam1))
        self._add_uncertainty(out, features)
        return out
