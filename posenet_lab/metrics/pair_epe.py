"""The paper's pair statistics as metric objects in the shape of ``evo``'s: each is fed data (``process_data``)
and gives named statistics (``get_all_statistics``). :class:`PairEPE` scores one method's translations on stored
pairs (EPE in the heading-free world frame, the paper's moving-window inliers, failures, the error budget);
:class:`Throughput` its timing. ``evaluate`` writes both, per method, into ``metrics.json``.
"""

from __future__ import annotations

import numpy as np
import torch

from .epe import epe_world
from .error_budget import error_budget
from .inliers import inlier_mask


class PairEPE:
    """End-point error statistics of ``(P, 3)`` predicted translations against the pairs' true homographies.

    Args:
        window: the moving window (pairs) of the paper's outlier rule (:func:`~.inliers.inlier_mask`).

    Statistics: ``epe_std`` (on the inliers), ``epe_median_abs`` and ``rmse`` (on all pairs) as ``[x, y, z]``,
    ``epe_norm_mean``, ``inlier_rate``, ``failure_rate`` and ``error_budget`` (the worst pairs' and each texture
    source's share of the squared error, :func:`~.error_budget.error_budget`).

    Example:
        >>> from posenet_lab.geometry import make_homo8
        >>> t_true = torch.tensor([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]], dtype=torch.float64)
        >>> homo8 = make_homo8(torch.zeros(2, 2, dtype=torch.float64), torch.zeros(2, 3, dtype=torch.float64), t_true)
        >>> metric = PairEPE(window=1000)
        >>> metric.process_data(np.zeros((2, 3)), homo8.numpy())
        >>> stats = metric.get_all_statistics()
        >>> [round(r, 4) for r in stats["rmse"]], stats["inlier_rate"], stats["failure_rate"]
        ([0.0707, 0.0707, 0.0], 1.0, 0.0)
    """

    def __init__(self, window: int) -> None:
        self.window = window
        self.epe: np.ndarray | None = None

    def process_data(self, t_pred: np.ndarray, homo8_true: np.ndarray, failed: np.ndarray | None = None,
                     sources: list[str] | None = None, index: np.ndarray | None = None) -> None:
        """Feed one method's predictions.

        Args:
            t_pred: ``(P, 3)`` predicted translations (camera frame, scaled by the height).
            homo8_true: ``(P, 8)`` the pairs' true homographies.
            failed: ``(P,)`` bool, where the method gave no estimate (its ``t`` is then its fallback).
            sources: per pair, what it shows (its texture's name), for the error budget.
            index: ``(P,)`` each pair's index in its data set, for the error budget.
        """
        if len(t_pred) != len(homo8_true):
            raise ValueError(f"{len(t_pred)} predictions for {len(homo8_true)} pairs")
        homo8 = torch.as_tensor(homo8_true)
        self.epe = epe_world(torch.as_tensor(t_pred, dtype=torch.float64), homo8).numpy()
        truth_world = epe_world(torch.zeros(len(t_pred), 3, dtype=torch.float64), homo8).numpy()
        self.inliers = inlier_mask(self.epe, -truth_world, self.window)
        self.failed, self.sources, self.index = failed, sources, index

    def get_all_statistics(self) -> dict:
        if self.epe is None:
            raise ValueError("PairEPE: no data (call process_data first)")
        epe, inliers, failed = self.epe, self.inliers, self.failed
        kept = epe[inliers] if inliers.any() else epe
        return {
            "epe_std": kept.std(axis=0, ddof=1).tolist() if len(kept) > 1 else [0.0] * 3,
            "epe_median_abs": np.median(np.abs(epe), axis=0).tolist(),
            "rmse": np.sqrt(np.mean(epe**2, axis=0)).tolist(),
            "epe_norm_mean": float(np.linalg.norm(epe, axis=1).mean()),
            "inlier_rate": float(inliers.mean()),
            "failure_rate": float(failed.mean()) if failed is not None and len(failed) else 0.0,
            "error_budget": error_budget(epe, self.sources, self.index),
        }


class Throughput:
    """Pairs per second and latency per call of a method, from its ``(seconds, pairs)`` per call; the first call
    (the warm-up) is left out.

    Example:
        >>> metric = Throughput()
        >>> metric.process_data([(9.0, 1), (0.5, 10), (0.5, 10)])
        >>> metric.get_all_statistics()
        {'pairs_per_s': 20.0, 'latency_ms': 500.0}
    """

    def __init__(self) -> None:
        self.timing: list[tuple[float, int]] = []

    def process_data(self, timing: list[tuple[float, int]] | None) -> None:
        self.timing = list(timing or [])

    def get_all_statistics(self) -> dict:
        measured = self.timing[1:]
        seconds, pairs = sum(t for t, _ in measured), sum(n for _, n in measured)
        if not measured or seconds <= 0:
            return {"pairs_per_s": None, "latency_ms": None}
        return {"pairs_per_s": pairs / seconds, "latency_ms": 1000 * seconds / len(measured)}


def method_metrics(t_pred: np.ndarray, homo8_true: np.ndarray, failed: np.ndarray | None,
                   timing: list[tuple[float, int]] | None, window: int, sources: list[str] | None = None,
                   index: np.ndarray | None = None) -> dict:
    """One method's entry of ``evaluate``'s ``metrics.json``: :class:`PairEPE`'s and :class:`Throughput`'s
    statistics together (arguments as their ``process_data``)."""
    pairs, throughput = PairEPE(window), Throughput()
    pairs.process_data(t_pred, homo8_true, failed, sources, index)
    throughput.process_data(timing)
    return {**pairs.get_all_statistics(), **throughput.get_all_statistics()}


__all__ = ["PairEPE", "Throughput", "method_metrics"]
