"""What every block body is, and the registry of block kinds (``model.blocks[k].kind``).

A body maps ``(B, in_channels, H, W)`` to ``(B, out_channels, h, w)`` and exposes ``path`` (the
``(kernel, stride)`` of the convolutions on its longest route: receptive field and output size, see
:mod:`posenet_lab.models.receptive_field`) and ``num_convs`` (its convolution layers).

Its block settings are its constructor's parameters after ``in_channels``; ``activation_name`` is the setting
``activation`` and its default is the kind's default activation. A parameter without a default is required.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Mapping
from typing import Any, ClassVar

from torch import nn

from posenet_lab.registry import Registry

from ..errors import ModelConfigError
from ..receptive_field import Path

BODIES: Registry[type[Body]] = Registry("block kind", setting="model.blocks[k].kind")

_ACTIVATION_PARAMETER = "activation_name"


class Body(nn.Module):
    """Base class of block bodies: settings derived from ``__init__``, built from a block config by
    :meth:`from_spec`. Subclasses set ``in_channels``, ``out_channels``, ``path`` and ``num_convs``."""

    in_channels: int
    out_channels: int
    path: Path
    num_convs: int
    #: Constructor parameters that are not block settings (given by the cascade).
    given: ClassVar[tuple[str, ...]] = ("self", "in_channels")

    @classmethod
    def settings(cls) -> dict[str, inspect.Parameter]:
        """Block setting name -> constructor parameter (``activation_name`` listed as ``activation``)."""
        parameters = inspect.signature(cls.__init__).parameters
        return {
            ("activation" if name == _ACTIVATION_PARAMETER else name): parameter
            for name, parameter in parameters.items()
            if name not in cls.given and parameter.kind not in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD)
        }

    @classmethod
    def required_settings(cls) -> list[str]:
        """The settings without a default."""
        return [name for name, p in cls.settings().items() if p.default is inspect.Parameter.empty]

    @classmethod
    def default_activation(cls) -> str | None:
        """The activation used when a block sets none (``None`` for a body without an activation setting)."""
        parameter = cls.settings().get("activation")
        return None if parameter is None or parameter.default is inspect.Parameter.empty else parameter.default

    @classmethod
    def from_spec(cls, in_channels: int, spec: Mapping[str, Any], kind: str) -> Body:
        """Build from a block config's body settings (``kind``, ``head`` and cascade keys already removed);
        raises :class:`ModelConfigError` naming unknown or missing settings and listing the allowed ones."""
        allowed = cls.settings()
        unknown = sorted(set(spec) - set(allowed))
        if unknown:
            hints = [
                f"{match[0]!r} instead of {name!r}"
                for name in unknown
                if (match := difflib.get_close_matches(name, list(allowed), n=1))
            ]
            hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
            raise ModelConfigError(f"unknown settings {unknown} for kind {kind!r}{hint}; allowed {list(allowed)}")
        missing = [name for name in cls.required_settings() if name not in spec]
        if missing:
            raise ModelConfigError(f"missing settings {missing} for kind {kind!r}; required {cls.required_settings()}")
        kwargs = {(_ACTIVATION_PARAMETER if name == "activation" else name): value for name, value in spec.items()}
        return cls(in_channels, **kwargs)


__all__ = ["BODIES", "Body"]
