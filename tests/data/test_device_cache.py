"""``data.cache=device``: the same batches as the disk loader, so the same weights; bad values are refused."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from posenet_lab.data import PairDataModule
from posenet_lab.data.device_cache import CachedBatches, DeviceCache
from posenet_lab.train import train

from ..helpers import make_cfg


def test_cached_batches_are_the_disk_loaders_batches(tiny_data):
    module = PairDataModule(str(tiny_data), batch_size=5, num_workers=0, seed=3)
    module.setup("fit")
    disk = module.train_dataloader()
    cache = DeviceCache(module.datasets["train"], "cpu")
    assert cache.nbytes >= 2 * 24 * 224 * 320  # uint8 images
    cached = CachedBatches(cache, 5, shuffle=True, seed=3)
    assert len(cached) == len(disk) == 4  # 24 pairs, batch 5, the last one dropped
    for epoch in (0, 1):
        disk.sampler.set_epoch(epoch)
        cached.sampler.set_epoch(epoch)
        for a, b in zip(disk, cached, strict=True):
            for key in ("img1", "img2", "homo8", "poses"):
                assert torch.equal(a[key], b[key]), (epoch, key)
            assert a["index"].tolist() == b["index"].tolist()
    # Evaluation batches keep every pair in order; two DDP ranks split an epoch between them.
    assert [b["index"].tolist() for b in CachedBatches(cache, 10, shuffle=False, seed=0)] == \
        [list(range(10)), list(range(10, 20)), list(range(20, 24))]
    ranks = [torch.cat([b["index"] for b in CachedBatches(cache, 2, True, 3, rank=r, world_size=2)]) for r in (0, 1)]
    assert sorted(torch.cat(ranks).tolist()) == list(range(24)) and not set(ranks[0].tolist()) & set(ranks[1].tolist())


def test_training_from_the_device_cache_gives_the_same_weights(tmp_path, tiny_data):
    weights = {}
    for cache in ("none", "device"):
        cfg = make_cfg(tmp_path / cache, tiny_data, "model=table1_row8", f"data.cache={cache}", "trainer.max_epochs=2",
                       "trainer.limit_val_batches=1", "trainer.deterministic=true", "seed=5", "test=false",
                       "export=false")
        run = Path(train(cfg)["run_dir"])
        weights[cache] = torch.load(run / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    for key, value in weights["none"].items():
        assert torch.equal(value, weights["device"][key]), key


def test_an_unknown_cache_is_refused():
    with pytest.raises(ValueError, match=r"data.cache='gpu' is unknown; expected one of \['none', 'device'\]"):
        PairDataModule("unused", cache="gpu")
