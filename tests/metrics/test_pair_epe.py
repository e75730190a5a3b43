"""The pair metric objects: PairEPE's statistics on known errors, Throughput's warm-up rule, and evaluate's entry
as the two together."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posenet_lab.geometry import make_homo8
from posenet_lab.metrics.pair_epe import PairEPE, Throughput, method_metrics


def _level_pairs(t_true: np.ndarray) -> np.ndarray:
    """Homo8 of pairs with no tilt or rotation: the heading-free world frame is the camera's."""
    n = len(t_true)
    zeros = torch.zeros(n, 2, dtype=torch.float64)
    return make_homo8(zeros, torch.zeros(n, 3, dtype=torch.float64), torch.as_tensor(t_true)).numpy()


def test_statistics_of_known_errors_and_an_outlier_left_out_of_the_std():
    rng = np.random.default_rng(0)
    t_true = rng.normal(0, 0.1, (200, 3))
    error = rng.normal(0, 0.01, (200, 3))
    error[17] = [1.0, 0.0, 0.0]  # one gross error
    metric = PairEPE(window=1000)
    failed = np.zeros(200, bool)
    failed[:10] = True
    metric.process_data(t_true + error, _level_pairs(t_true), failed)
    stats = metric.get_all_statistics()
    assert stats["inlier_rate"] < 1.0 and stats["failure_rate"] == pytest.approx(0.05)
    inliers = np.delete(error, 17, axis=0)
    assert stats["epe_std"][0] <= inliers[:, 0].std(ddof=1) + 1e-12  # the gross error is not in the std
    assert stats["rmse"] == pytest.approx(np.sqrt((error**2).mean(axis=0)).tolist())
    assert stats["epe_median_abs"] == pytest.approx(np.median(np.abs(error), axis=0).tolist())


def test_a_prediction_count_that_is_not_the_pair_count_is_refused_and_no_data_is_an_error():
    metric = PairEPE(window=10)
    with pytest.raises(ValueError, match="3 predictions for 2 pairs"):
        metric.process_data(np.zeros((3, 3)), _level_pairs(np.zeros((2, 3))))
    with pytest.raises(ValueError, match="no data"):
        metric.get_all_statistics()


def test_throughput_leaves_out_the_warm_up_and_gives_none_without_timing():
    metric = Throughput()
    metric.process_data([(100.0, 1), (1.0, 4), (3.0, 4)])
    assert metric.get_all_statistics() == {"pairs_per_s": 2.0, "latency_ms": 2000.0}
    metric.process_data(None)
    assert metric.get_all_statistics() == {"pairs_per_s": None, "latency_ms": None}


def test_evaluate_entry_is_both_metrics_together():
    t_true = np.random.default_rng(1).normal(0, 0.1, (50, 3))
    entry = method_metrics(np.zeros((50, 3)), _level_pairs(t_true), None, [(1.0, 5), (1.0, 25)], 1000)
    assert entry["pairs_per_s"] == 25.0 and entry["failure_rate"] == 0.0
    assert entry["rmse"] == pytest.approx(np.sqrt((t_true**2).mean(axis=0)).tolist())
