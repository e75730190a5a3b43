"""The error budget: which pairs and which texture sources an RMSE comes from."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posenet_lab.metrics.epe import epe_summary, mean_axis_rmse
from posenet_lab.metrics.error_budget import describe, error_budget


def errors_with_one_outlier(n: int = 200, outlier: int = 17):
    rng = np.random.default_rng(0)
    epe = 0.01 * rng.standard_normal((n, 3))
    epe[outlier] = [0.3, -0.4, 0.2]
    return epe


def test_the_mean_axis_rmse_is_val_epe():
    epe = np.array([[3.0, 0.0, 1.0], [-4.0, 0.0, -1.0]])  # per-axis RMSEs sqrt(12.5), 0, 1
    expected = (np.sqrt(12.5) + 0.0 + 1.0) / 3
    assert mean_axis_rmse(epe) == pytest.approx(expected, rel=1e-12)
    assert epe_summary(torch.tensor(epe))["epe"] == pytest.approx(expected, rel=1e-12)
    assert mean_axis_rmse(np.zeros((0, 3))) == 0.0


def test_one_large_error_is_named_with_its_share_and_the_rest_without_it():
    epe = errors_with_one_outlier(n=200, outlier=17)
    index = np.arange(200) + 1000  # the evaluated pairs' indices in their data set
    budget = error_budget(epe, index=index, worst_fraction=0.005)  # 0.5 % of 200: one pair
    squared = (epe**2).sum(axis=1)
    assert budget["worst_pairs"] == 1
    assert budget["worst_share"] == pytest.approx(squared[17] / squared.sum())
    assert budget["epe_without_worst"] == pytest.approx(mean_axis_rmse(np.delete(epe, 17, axis=0)))
    assert budget["worst"][0] == {"index": 1017, "source": None, "error_norm": pytest.approx(np.sqrt(0.29))}
    assert len(budget["worst"]) == 10 and "by_source" not in budget
    # The worst listed are in falling order of error.
    norms = [w["error_norm"] for w in budget["worst"]]
    assert norms == sorted(norms, reverse=True)


def test_the_fraction_counts_at_least_one_pair_and_rounds_up():
    epe = errors_with_one_outlier(n=250)
    assert error_budget(epe, worst_fraction=0.01)["worst_pairs"] == 3  # 2.5 pairs
    assert error_budget(epe[:10], worst_fraction=0.01)["worst_pairs"] == 1


def test_shares_by_source_add_up_and_the_smallest_are_summed():
    epe = errors_with_one_outlier(n=200, outlier=3)
    sources = ["procedural:gratings" if i % 4 == 3 else f"folder:{i % 3}.png" for i in range(200)]
    budget = error_budget(epe, sources)
    by_source = budget["by_source"]
    assert list(by_source)[0] == "procedural:gratings"  # the outlier's source holds the largest share
    assert sum(v["share"] for v in by_source.values()) == pytest.approx(1.0)
    assert sum(v["pairs"] for v in by_source.values()) == 200
    rows = np.array([s == "procedural:gratings" for s in sources])
    assert by_source["procedural:gratings"]["epe"] == pytest.approx(mean_axis_rmse(epe[rows]))
    assert budget["worst"][0]["source"] == "procedural:gratings"

    few = error_budget(epe, sources, sources_listed=2)["by_source"]
    assert len(few) == 3 and list(few)[-1] == "(others)" and few["(others)"]["pairs"] == 200 - sum(
        v["pairs"] for k, v in few.items() if k != "(others)")
    assert sum(v["share"] for v in few.values()) == pytest.approx(1.0)
    line = describe(error_budget(epe, sources, worst_fraction=0.005))
    assert "worst 0.5 % of pairs (1) hold" in line and "procedural:gratings" in line


@pytest.mark.parametrize("kwargs, message", [
    ({"epe": np.zeros((4, 2))}, r"must be \(N, 3\) error vectors, got shape \(4, 2\)"),
    ({"epe": np.zeros((4, 3)), "sources": ["a"] * 3}, "4 error rows but 4 indices and 3 sources"),
    ({"epe": np.zeros((4, 3)), "index": np.arange(5)}, "4 error rows but 5 indices and no sources"),
    ({"epe": np.zeros((4, 3)), "worst_fraction": 1.0}, "worst_fraction=1.0 must lie between 0 and 1"),
])
def test_inputs_that_do_not_fit_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        error_budget(**kwargs)


def test_an_error_free_set_has_no_share():
    budget = error_budget(np.zeros((5, 3)), ["a"] * 5)
    assert budget["worst_share"] == 0.0 and budget["epe_without_worst"] == 0.0
    assert budget["by_source"]["a"]["share"] == 0
