"""Where an RMSE comes from: the share of the squared error held by the worst pairs and by each texture source.

An RMSE can be made by a few pairs. On the 2,000 validation pairs of ``cpu_reference`` the worst 20 (1 %: periodic
textures moved by about half their period or more, whose motion is ambiguous) hold 77-90 % of every network's squared
error, so ``val/epe`` differs between training runs by how those pairs fall. The budget says so for each evaluation
(``metrics.json``, entry ``error_budget`` of each method) and, as ``val/epe_worst_share`` and
``val/epe_without_worst``, for each validation in training.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from posenet_lab.metrics.epe import mean_axis_rmse


def error_budget(epe: np.ndarray, sources: Sequence[str] | None = None, index: np.ndarray | None = None,
                 worst_fraction: float = 0.01, worst_listed: int = 10, sources_listed: int = 8) -> dict:
    """Split the squared error of ``(N, 3)`` EPE vectors by pair and by texture source.

    Args:
        epe: the errors, one row per pair.
        sources: what each pair shows (the generator's ``texture`` array), or None where the format does not say.
        index: each row's pair index in the data set (default ``0..N-1``), reported for the worst pairs.
        worst_fraction: the share of pairs counted as the worst (at least one pair).
        worst_listed: how many of the worst pairs are listed by index.
        sources_listed: the sources with the largest shares listed by name; the others are summed as ``(others)``.

    Returns:
        ``worst_pairs`` (how many the fraction is), ``worst_share`` (their share of the summed squared error norm),
        ``epe_without_worst`` (the mean per-axis RMSE of the rest), ``worst`` (index, source, error norm of the
        largest errors) and, with sources, ``by_source``: name -> pairs, share, mean per-axis RMSE.
    """
    epe = np.asarray(epe, dtype=np.float64)
    if epe.ndim != 2 or epe.shape[1] != 3:
        raise ValueError(f"epe must be (N, 3) error vectors, got shape {epe.shape}")
    n = len(epe)
    if not 0 < worst_fraction < 1:
        raise ValueError(f"worst_fraction={worst_fraction!r} must lie between 0 and 1")
    index = np.arange(n) if index is None else np.asarray(index)
    if len(index) != n or (sources is not None and len(sources) != n):
        raise ValueError(f"{n} error rows but {len(index)} indices and "
                         f"{'no' if sources is None else len(sources)} sources: they must match")
    squared = np.square(epe).sum(axis=1)
    total = float(squared.sum())
    order = np.argsort(-squared, kind="stable")
    k = min(n, max(1, math.ceil(worst_fraction * n)))
    rest = np.ones(n, dtype=bool)
    rest[order[:k]] = False
    out: dict = {
        "worst_fraction": worst_fraction,
        "worst_pairs": k,
        "worst_share": float(squared[order[:k]].sum() / total) if total > 0 else 0.0,
        "epe_without_worst": mean_axis_rmse(epe[rest]),
        "worst": [{"index": int(index[i]), "source": None if sources is None else str(sources[i]),
                   "error_norm": float(math.sqrt(squared[i]))} for i in order[:worst_listed]],
    }
    if sources is not None:
        names = np.asarray([str(s) for s in sources])
        groups = []
        for name in np.unique(names):
            rows = names == name
            groups.append((float(squared[rows].sum()), name, rows))
        groups.sort(key=lambda g: (-g[0], g[1]))
        by_source = {}
        listed, other = groups[:sources_listed], groups[sources_listed:]
        if other:
            listed.append((sum(g[0] for g in other), "(others)", np.any([g[2] for g in other], axis=0)))
        for part, name, rows in listed:
            by_source[name] = {"pairs": int(rows.sum()), "share": part / total if total > 0 else 0.0,
                               "epe": mean_axis_rmse(epe[rows])}
        out["by_source"] = by_source
    return out


def describe(budget: dict, sources_shown: int = 3) -> str:
    """One line for the log: the worst pairs' share and the largest sources' shares."""
    line = (f"worst {100 * budget['worst_fraction']:g} % of pairs ({budget['worst_pairs']}) hold "
            f"{100 * budget['worst_share']:.0f} % of the squared error; epe without them "
            f"{budget['epe_without_worst']:.5f}")
    if "by_source" in budget:
        parts = [f"{name} {100 * v['share']:.0f} % ({v['pairs']} pairs)"
                 for name, v in list(budget["by_source"].items())[:sources_shown]]
        line += "; by source: " + ", ".join(parts)
    return line
