"""``trainer.precision: ${bf16_where_native:${.accelerator}}``: bf16 autocast where the hardware computes in bf16.

bf16 autocast pays only on hardware with bf16 arithmetic: CUDA devices of compute capability 8.0 and newer, and
CPUs with AMX or AVX512-BF16 (Intel Sapphire Rapids and newer, AMD Zen 4 and newer), where it made the training
step 1.2-2.5x faster. Elsewhere bf16 is emulated and a step is 3-8x *slower* than in float32 (measured on an AVX2
CPU, ``python -m benchmarks.models``). A recipe that may run on either kind (``gpu_paper``) therefore names this
resolver rather than ``bf16-mixed``; the run's ``config.yaml`` records what it resolved to and ``machine.json`` why.
A faster step is not yet a faster result: ``experiment=cpu_fast`` runs float32 (its config says why).
"""

from __future__ import annotations

import torch
from omegaconf import OmegaConf

NATIVE, FALLBACK = "bf16-mixed", "32-true"


def cpu_has_bf16() -> bool:
    """AMX tiles or AVX512-BF16 on this CPU (torch's own probes; ``False`` where this torch has none)."""
    probes = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
    return any(bool(getattr(torch.cpu, probe, lambda: False)()) for probe in probes)


def cuda_has_bf16() -> bool:
    return torch.cuda.is_available() and torch.cuda.get_device_capability() >= (8, 0)


def native_bf16(accelerator: str = "auto") -> bool:
    """Whether the device Lightning picks for ``trainer.accelerator`` computes bf16 natively."""
    accelerator = str(accelerator).lower()
    if accelerator in ("gpu", "cuda") or (accelerator == "auto" and torch.cuda.is_available()):
        return cuda_has_bf16()
    if accelerator in ("cpu", "auto"):
        return cpu_has_bf16()
    return False


def precision_where_native(accelerator: str = "auto") -> str:
    """``bf16-mixed`` where bf16 is native to the run's device, ``32-true`` elsewhere."""
    return NATIVE if native_bf16(accelerator) else FALLBACK


OmegaConf.register_new_resolver("bf16_where_native", precision_where_native, replace=True)
