"""A network block: a convolutional body and a regression head, built from a config mapping.

Block config keys (``conf/model/*.yaml``, one entry of ``blocks``):

- ``kind``: ``conv`` (``channels``, ``kernels``, ``strides``), ``dense`` (``stem_channels``, ``stem_strides``,
  ``stage_channels``, ``stage_convs``) or ``residual`` (``stem_channels``, ``stem_strides``, ``widths``,
  ``units``, ``out_channels``); optional ``activation`` and ``stem_kernels``.
- ``head``: ``fc`` (flatten + fully connected, default) or ``mean`` (1x1 convolution, spatial mean).

The cascade reads ``repeat``, ``scale`` and ``level`` itself (see :class:`posenet_lab.models.PoseNet`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from torch import Tensor, nn

from .bodies import ConvStack, DenseStack, ResidualStack
from .errors import ModelConfigError
from .heads import HEADS
from .receptive_field import Path, path_output_hw

CASCADE_KEYS = ("repeat", "scale", "level")
BODY_KEYS = {
    "conv": ("channels", "kernels", "strides"),
    "dense": ("stem_channels", "stem_strides", "stage_channels", "stage_convs", "stage_stride", "stem_kernels"),
    "residual": (
        "stem_channels", "stem_strides", "widths", "units", "out_channels", "transition_stride", "stem_kernels",
    ),
}
DEFAULT_ACTIVATION = {"conv": "relu", "dense": "leaky_relu", "residual": "leaky_relu"}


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
    if kind not in BODY_KEYS:
        raise ModelConfigError(f"{where}.kind={kind!r} is unknown; expected one of {sorted(BODY_KEYS)}")
    head_name = spec.pop("head", "fc")
    if head_name not in HEADS:
        raise ModelConfigError(f"{where}.head={head_name!r} is unknown; expected one of {sorted(HEADS)}")
    act = spec.pop("activation", DEFAULT_ACTIVATION[kind])
    for key in CASCADE_KEYS:
        spec.pop(key, None)
    unknown = sorted(set(spec) - set(BODY_KEYS[kind]))
    if unknown:
        raise ModelConfigError(f"{where}: unknown settings {unknown} for kind {kind!r}; allowed {BODY_KEYS[kind]}")
    try:
        if kind == "conv":
            missing = [k for k in BODY_KEYS["conv"] if k not in spec]
            if missing:
                raise ModelConfigError(f"missing settings {missing}")
            body = ConvStack(in_channels, spec["channels"], spec["kernels"], spec["strides"], act)
        elif kind == "dense":
            body = DenseStack(in_channels, activation_name=act, **spec)
        else:
            body = ResidualStack(in_channels, activation_name=act, **spec)
    except ModelConfigError as error:
        raise ModelConfigError(f"{where}: {error}") from None
    except TypeError as error:
        raise ModelConfigError(f"{where}: {error}") from None
    height, width = path_output_hw(body.path, *in_hw)
    head = HEADS[head_name](body.out_channels, (height, width), out_features)
    return PoseBlock(body, head, (body.out_channels, height, width))
