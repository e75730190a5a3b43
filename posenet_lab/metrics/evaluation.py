"""Per-method summary of an evaluation: the paper's statistics, inlier and failure rates, throughput."""

from __future__ import annotations

import numpy as np
import torch

from .epe import epe_world
from .error_budget import error_budget
from .inliers import inlier_mask


def method_metrics(t_pred: np.ndarray, homo8_true: np.ndarray, failed: np.ndarray | None,
                   timing: list[tuple[float, int]] | None, window: int, sources: list[str] | None = None,
                   index: np.ndarray | None = None) -> dict:
    """``epe_std`` (on inliers), ``epe_median_abs`` and ``rmse`` (on all) as ``[x, y, z]``, ``inlier_rate``,
    ``failure_rate``, ``pairs_per_s`` (the first timing, the warm-up, left out), ``latency_ms`` and
    ``error_budget`` (the worst pairs' and each texture source's share of the squared error,
    :func:`~posenet_lab.metrics.error_budget.error_budget`; ``sources`` and ``index`` per row)."""
    epe = epe_world(torch.as_tensor(t_pred, dtype=torch.float64), torch.as_tensor(homo8_true)).numpy()
    truth_world = epe_world(torch.zeros(len(t_pred), 3, dtype=torch.float64), torch.as_tensor(homo8_true)).numpy()
    inliers = inlier_mask(epe, -truth_world, window)
    kept = epe[inliers] if inliers.any() else epe
    out = {
        "epe_std": kept.std(axis=0, ddof=1).tolist() if len(kept) > 1 else [0.0] * 3,
        "epe_median_abs": np.median(np.abs(epe), axis=0).tolist(),
        "rmse": np.sqrt(np.mean(epe**2, axis=0)).tolist(),
        "epe_norm_mean": float(np.linalg.norm(epe, axis=1).mean()),
        "inlier_rate": float(inliers.mean()),
        "failure_rate": float(failed.mean()) if failed is not None and len(failed) else 0.0,
        "pairs_per_s": None,
        "latency_ms": None,
        "error_budget": error_budget(epe, sources, index),
    }
    if timing and len(timing) > 1:
        seconds = sum(t for t, _ in timing[1:])
        pairs = sum(n for _, n in timing[1:])
        out["pairs_per_s"] = pairs / seconds if seconds > 0 else None
        out["latency_ms"] = 1000 * seconds / len(timing[1:])
    return out
