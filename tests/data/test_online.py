"""data=online: training pairs rendered on the fly (posenet_lab/data/online.py)."""

from __future__ import annotations

import pytest
import torch

from posenet_lab.data import PairDataModule, PairDataset
from posenet_lab.data.online import EpochSampler, OnlinePairs
from posenet_lab.train import train

from ..helpers import SIZES, make_cfg, short


def test_the_first_online_epoch_is_the_stored_train_split_and_later_ones_are_new(tiny_data):
    stored = PairDataset(tiny_data / "train")
    online = OnlinePairs("quick", pairs_per_epoch=len(stored), seed=0, target="mid")
    assert online.image_hw == stored.image_hw and len(online) == len(stored)
    for index in (0, 5, len(stored) - 1):  # the same seed key gives the same pair, bit for bit
        a, b = online[index], stored[index]
        for key in ("img1", "img2", "homo8", "poses"):
            assert torch.equal(a[key], b[key]), (index, key)
    sampler = EpochSampler(len(online))
    sampler.set_epoch(1)
    second = list(sampler)
    assert second == list(range(len(stored), 2 * len(stored)))
    assert not torch.equal(online[second[0]]["img1"], stored[0]["img1"])  # epoch 1 renders new pairs
    assert torch.equal(online[second[0]]["img1"], OnlinePairs("quick", 4, seed=0)[second[0]]["img1"])  # deterministic


def test_online_training_renders_its_pairs_and_stores_only_val_and_test(tmp_path, tiny_data):
    root = tmp_path / "data"
    root.mkdir()
    for split in ("val", "test"):  # the stored sets it validates and tests on
        (root / split).symlink_to(tiny_data / split, target_is_directory=True)
    cfg = make_cfg(tmp_path, root, "data=online", "data.generate=quick", "data.online.pairs_per_epoch=6",
                   "data.num_workers=0", "model=table1_row8", *short())
    result = train(cfg)
    assert result["global_step"] == 2 and result["metrics"]["val/epe"] > 0  # 6 pairs, batch 2: limited to 2 steps
    assert not (root / "train").exists()


@pytest.mark.parametrize("settings,message", [
    ({"online": {"pairs_per_epoch": 8, "colour": 1}}, "data.online has unknown setting"),
    ({"online": {"pairs_per_epoch": 8}, "cache": "device"}, "data.cache='device' must be none"),
    ({"online": {"pairs_per_epoch": 8}, "generate": None}, "set data.generate"),
    ({"online": {"pairs_per_epoch": 8, "renderer": "opengl"}}, "data.online.renderer='opengl' is unknown"),
    ({"online": {"pairs_per_epoch": 0}}, "data.online.pairs_per_epoch must be at least 1"),
])
def test_bad_online_settings_fail_naming_them(tmp_path, settings, message):
    kwargs = {"root": str(tmp_path), "generate": "quick", "num_workers": 0, "num_pairs": dict(SIZES), **settings}
    with pytest.raises(ValueError, match=message):
        PairDataModule(**kwargs)
