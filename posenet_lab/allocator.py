"""CPU memory for training: glibc's malloc keeps freed memory in the process (``keep_freed_memory: true``).

By default glibc maps every allocation above a threshold (128 kB, adapting up to 32 MB) fresh from the kernel and
unmaps it when freed. A training step on full-resolution batches allocates and frees hundreds of MB of
activations, so every step paid for them again in page faults: 45,000 minor faults per step of Table II row 6 at
batch 16 in both directions, 10-20 % of its time on a 2-core AMD EPYC (416-469 ms against 480-565 ms, measured in
alternating processes). With mmap off for allocations and the heap never trimmed, each step reuses the memory of
the one before; the process keeps its peak. ``python -m benchmarks.models --default-malloc`` times without it.

Linux with glibc only; elsewhere (macOS, musl) nothing changes and :func:`keep_freed_memory` returns False.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

# mallopt(3) parameters (malloc.h)
M_TRIM_THRESHOLD = -1
M_TOP_PAD = -2
M_MMAP_MAX = -4

TOP_PAD_BYTES = 64 << 20  # grow the heap in steps of 64 MB: fewer brk calls while the first steps reach the peak
NEVER_TRIM_BYTES = 2**31 - 1  # mallopt takes an int: trim only above 2 GB of free heap top, i.e. never here


@functools.cache
def _glibc():
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name or "libc.so.6")
        libc.gnu_get_libc_version  # noqa: B018 (only glibc has it)
        return libc
    except (OSError, AttributeError):
        return None


def keep_freed_memory() -> bool:
    """Serve every allocation of this process from malloc's heap and never return freed memory to the kernel.

    Returns whether the setting took effect (False without glibc). Processes started afterwards (data loader
    and generator workers are spawned) keep the default.
    """
    libc = _glibc()
    if libc is None:
        return False
    settings = ((M_MMAP_MAX, 0), (M_TRIM_THRESHOLD, NEVER_TRIM_BYTES), (M_TOP_PAD, TOP_PAD_BYTES))
    accepted = [libc.mallopt(ctypes.c_int(param), ctypes.c_int(value)) == 1 for param, value in settings]
    return all(accepted)  # each setting is applied even when one before it is refused
