"""The tilt head (paper Table IV): one deep block predicting camera 1's roll and pitch from the derotated pair."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import torch
from torch import Tensor, nn

from posenet_lab.geometry import euler_to_rotation, homo8_rotation, pixel_homography, warp_by_homography

from .block import build_block
from .cascade_io import CascadeOutput, check_pair, default_intrinsics, full_precision
from .errors import ModelConfigError
from .layers import init_paper_weights
from .receptive_field import receptive_field


class TiltNet(nn.Module):
    """``img1, img2 (B, 1, H, W), pose (B, 8) -> tilt (B, 2)``: camera 1's roll and pitch in radians.

    Only the relative rotation (``homo8_rotation(pose)``) is used (to derotate image 2); the tilt and translation
    entries of ``pose`` are ignored, since the tilt is what the network predicts.

    Args:
        block: one block config (see :mod:`posenet_lab.models.block`), usually a deep ``dense`` or ``residual``.
        image_size, intrinsics, name: as :class:`~posenet_lab.models.PoseNet`.
    """

    output_names = ("tilt",)

    def __init__(
        self,
        block: Mapping[str, Any],
        image_size: Sequence[int] = (224, 320),
        intrinsics: Mapping[str, float] | None = None,
        name: str = "tiltnet",
    ) -> None:
        super().__init__()
        spec = dict(block)
        for key in ("repeat", "scale", "level"):
            if key in spec and spec[key] != 1:
                raise ModelConfigError(f"model.block.{key} is not supported by the tilt head (one block, full size)")
        self.name = name
        self.image_hw = (int(image_size[0]), int(image_size[1]))
        camera = default_intrinsics(self.image_hw, dict(intrinsics) if intrinsics else None)
        self.register_buffer("K", camera.matrix(torch.float32), persistent=False)
        self.block = build_block(spec, 2, self.image_hw, 2, "model.block")
        self.blocks = nn.ModuleList([self.block])
        init_paper_weights(self)

    def receptive_fields(self) -> list[list[int]]:
        return [[receptive_field(self.block.path), 1]]

    def block_convs(self) -> list[int]:
        return [self.block.num_convs]

    def block_output_shapes(self) -> list[tuple[int, int, int]]:
        return [self.block.feature_shape]

    def derotate(self, img2: Tensor, pose: Tensor) -> tuple[Tensor, Tensor]:
        """Image 2 warped into camera 1 by the relative rotation alone, and its validity mask."""
        with full_precision(img2):
            cam2_R_cam1 = euler_to_rotation(homo8_rotation(pose).float())
            return warp_by_homography(img2, pixel_homography(cam2_R_cam1, self.K))

    def forward(self, img1: Tensor, img2: Tensor, pose: Tensor) -> Tensor:
        return self.cascade(img1, img2, pose, return_warps=False).tilt

    def cascade(self, img1: Tensor, img2: Tensor, pose: Tensor, return_warps: bool = False) -> CascadeOutput:
        """The tilt, and with ``return_warps`` the derotated image 2 and its validity mask (one stage)."""
        check_pair(img1, img2, pose, self.image_hw, self.name)
        derotated, valid = self.derotate(img2, pose)
        out = CascadeOutput(tilt=self.block(torch.cat([img1, derotated], dim=1)).float())
        if return_warps:
            out.add_warp(derotated, valid)
        return out
