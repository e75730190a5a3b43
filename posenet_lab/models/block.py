"""A network block: a convolutional body and a regression head, built from a config mapping.

Block config keys (``conf/model/*.yaml``, one entry of ``blocks``):

- ``kind``: a registered block kind (:data:`~posenet_lab.models.bodies.BODIES`, one module per kind in
  :mod:`posenet_lab.models.bodies`, e.g. ``conv``, ``dense``, ``residual``); default ``conv``.
  The kind's body declares its settings (its constructor's parameters, e.g. ``channels``, ``kernels``,
  ``strides`` for ``conv``) and its default ``activation``.
- ``head``: a registered head (:data:`~posenet_lab.models.heads.HEADS`): ``fc`` (flatten + fully connected,
  default) or ``mean`` (1x1 convolution, spatial mean).

The cascade reads ``repeat``, ``scale`` and ``level`` itself (see :class:`posenet_lab.models.PoseNet`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from torch import Tensor, nn

from posenet_lab.registry import UnknownEntryError

from .bodies import BODIES
from .errors import ModelConfigError
from .heads import HEADS
from .receptive_field import Path, path_output_hw

CASCADE_KEYS = ("repeat", "scale", "level")


class PoseBlock(nn.Module):
    """``(B, C_in, H, W)`` -> ``(B, out_features)``: body, then head."""

    def __init__(self, body: nn.Module, head: nn.Module, feature_shape: tuple[int, int, int]) -> None:
        super().__init__()
        self.body, self.head = body, head
        self.feature_shape = feature_shape

    @property
    def path(self) -> Path:
        return list(self.body.path) + list(self.head.path)

    @property
    def num_convs(self) -> int:
        return self.body.num_convs + self.head.num_convs

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.body(x))


def build_block(
    spec: Mapping[str, Any], in_channels: int, in_hw: tuple[int, int], out_features: int, where: str = "block"
) -> PoseBlock:
    """Build one block from its config for an input of ``in_channels x in_hw``; ``where`` names it in errors."""
    spec = dict(spec)
    kind = spec.pop("kind", "conv")
    head_name = spec.pop("head", "fc")
    try:
        body_class = BODIES.get(kind, where=f"{where}.kind")
        head_class = HEADS.get(head_name, where=f"{where}.head")
    except UnknownEntryError as error:
        raise ModelConfigError(str(error)) from None
    for key in CASCADE_KEYS:
        spec.pop(key, None)
    try:
        body = body_class.from_spec(in_channels, spec, kind)
    except (ModelConfigError, TypeError) as error:
        raise ModelConfigError(f"{where}: {error}") from None
    height, width = path_output_hw(body.path, *in_hw)
    head = head_class(body.out_channels, (height, width), out_features)
    return PoseBlock(body, head, (body.out_channels, height, width))
