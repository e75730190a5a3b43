"""The ``compile`` setting: a training step's network and loss through ``torch.compile`` (``conf/train.yaml``).

What is compiled is :func:`network_and_loss`: the cascade (every block, its warps and masks) and the loss of one
training batch, forward and, through AOTAutograd, backward. The optimizer step, the finite-loss check and the
logging stay in Python. The backend turns the captured graphs into code: ``inductor`` fuses the elementwise
geometry around the convolutions (C++/OpenMP on a CPU, which needs a C++ compiler; Triton on a GPU), and its
``mode: reduce-overhead`` replays each step as CUDA graphs. ``eager`` and ``aot_eager`` capture the same graphs
and run them as they are (what the tests and the CPU dry run of ``make gpu-check`` use: no code generation).

Measured on a 2-core CPU (README, "Compiled training step"): it does not pay there; ``make gpu-check`` prints what
it gives on a GPU, with this same function (``benchmarks/models.py`` ``make_step``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from posenet_lab.losses import Loss, TrainingBatch

# torch.compile's modes (inductor only); null is inductor's default.
MODES = ("default", "reduce-overhead", "max-autotune", "max-autotune-no-cudagraphs")


def network_and_loss(net: nn.Module, loss: Loss, batch: TrainingBatch) -> tuple[Tensor, dict[str, Tensor]]:
    """The differentiable part of a training step: ``(total, logs)`` of ``loss`` on ``net``'s cascade."""
    result = loss(batch, net.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=loss.needs_warps))
    return result.total, result.logs


@dataclass(frozen=True)
class CompileSettings:
    """``compile.enabled``, ``compile.backend`` and ``compile.mode``, checked (:meth:`from_config`; the backend's
    name only when enabled)."""

    enabled: bool = False
    backend: str = "inductor"
    mode: str | None = None

    @classmethod
    def from_config(cls, node: Mapping | None) -> CompileSettings:
        """The settings of a ``compile`` node (``None``: off). Raises ``ValueError`` naming the bad setting."""
        if node is None:
            return cls()
        unknown = sorted(set(node) - {"enabled", "backend", "mode"})
        if unknown:
            raise ValueError(f"compile.{unknown[0]} is not a setting of compile (enabled, backend, mode)")
        enabled = node.get("enabled", False)
        if not isinstance(enabled, bool):
            raise ValueError(f"compile.enabled={enabled!r} must be true or false")
        backend, mode = node.get("backend", "inductor"), node.get("mode")
        if enabled:  # listing the backends takes about half a second: only when they are used
            available = torch._dynamo.list_backends(exclude_tags=())
            if backend not in available:
                raise ValueError(f"compile.backend={backend!r} is not a torch.compile backend; one of {available}")
        if mode is not None and mode not in MODES:
            raise ValueError(f"compile.mode={mode!r} must be null or one of {list(MODES)}")
        if mode is not None and backend != "inductor":
            raise ValueError(f"compile.mode={mode!r} is a mode of the inductor backend, not of "
                             f"compile.backend={backend!r}: set compile.mode=null")
        return cls(enabled, str(backend), mode)

    def step_loss(self, net: nn.Module, loss: Loss) -> Callable[[TrainingBatch], tuple[Tensor, dict[str, Tensor]]]:
        """``batch -> (total, logs)``: :func:`network_and_loss` of ``net`` and ``loss``, compiled if enabled."""
        step = functools.partial(network_and_loss, net, loss)
        if not self.enabled:
            return step
        return torch.compile(step, backend=self.backend, mode=self.mode)
