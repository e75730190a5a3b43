"""Wall-clock medians for the benchmarks, one function at a time or several in turn."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import torch


def sync(device: torch.device | str) -> None:
    """Wait for the device's queued work (CUDA), so that a timing covers it."""
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize(device)


def median_ms(fn: Callable[[], None], repeats: int, warmup: int = 2) -> float:
    """Median wall time (ms) of ``repeats`` calls of ``fn`` after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def interleaved_median_ms(fns: dict[str, Callable[[], None]], repeats: int, device: torch.device | str = "cpu",
                          warmup: int = 3, block: int = 1) -> dict[str, float]:
    """Median wall time (ms) of each function, the functions run in turn within every repeat, ``block`` calls each.

    These machines drift by tens of percent within a minute: timed one after the other, two implementations
    would each carry their own minute's speed into the ratio; in turn, the drift reaches both alike. For calls of
    a few milliseconds take ``block`` > 1: a runtime's worker threads keep spinning for a moment after its call
    (ONNX Runtime's, OpenMP's) and would slow the next function's first call down.
    """
    for fn in fns.values():
        for _ in range(warmup):
            fn()
    sync(device)
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            for _ in range(block):
                start = time.perf_counter()
                fn()
                sync(device)
                times[name].append(time.perf_counter() - start)
    return {name: 1000 * statistics.median(t) for name, t in times.items()}
