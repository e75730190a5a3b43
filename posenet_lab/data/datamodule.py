"""The LightningDataModule over native data sets and PoseNet_Planar folders."""

from __future__ import annotations

from pathlib import Path

import lightning as L
from omegaconf import DictConfig
from torch.utils.data import DataLoader

from posenet_lab.machine import usable_cores

from .augment import build_augmentation
from .dataset import PairDataset
from .device_cache import CACHES, CachedBatches, DeviceCache
from .embedded import generate_config, generate_pending, pending_generation
from .online import EpochSampler, OnlinePairs
from .sampler import ChunkShuffleSampler

SPLITS = ("train", "val", "test")
STAGE_SPLITS = {"fit": ("train", "val"), "validate": ("val",), "test": ("test",), "predict": ("test",)}


class PairDataModule(L.LightningDataModule):
    """Train / val / test pairs from ``root/<split>``.

    Args:
        root: folder holding one data set per split (``train``, ``val``, ``test``).
        format: ``native`` (zarr, as ``data_gen.generate`` writes) or ``posenet_planar`` (the published folders).
        generate: a ``data_gen`` preset (e.g. ``quick``): missing splits are generated into ``root`` first (and
            reused by later runs with the same config). ``None`` for real data: a missing folder is an error.
        target: supervised labels at the exposure ``start`` or ``mid`` (the paper's "*" rows).
        batch_size: pairs per batch (each pair is used in both directions by the training step).
        num_workers: loader processes; ``None``: every core but one.
        seed, generate_workers, num_pairs: the generated data's seed, processes and split sizes
            (``{train: N, ...}``; ``None`` keeps the preset's sizes).
        generate_overrides: more generator settings per split, e.g. ``{train: [data_gen.blur.adaptive=true]}``
            (adaptive render counts for the training pairs only, so that validation stays comparable).
        augment, augment_settings: photometric augmentation of the training batches on the training device
            (:mod:`posenet_lab.data.augment`; ``None``: off, as the paper).
        skip_incomplete: PoseNet_Planar pairs missing a file are left out instead of refusing the folder.
        cache: ``none`` (read from storage by loader workers) or ``device``: every split held as uint8 tensors on
            the training device and batched there (:mod:`posenet_lab.data.device_cache`; the same batches).
        online: ``None``, or ``{pairs_per_epoch, renderer, device, overrides}``: the training pairs are rendered
            on the fly from the ``generate`` preset (:mod:`posenet_lab.data.online`), new every epoch; only
            ``val`` and ``test`` are generated into ``root`` (the first epoch's pairs are the stored train split's).
    """

    def __init__(
        self,
        root: str,
        format: str = "native",
        generate: str | None = None,
        target: str = "mid",
        batch_size: int = 16,
        num_workers: int | None = None,
        pin_memory: bool = False,
        seed: int = 0,
        generate_workers: int | None = None,
        num_pairs: dict | None = None,
        augment: str | None = None,
        augment_settings: dict | None = None,
        skip_incomplete: bool = False,
        cache: str = "none",
        online: dict | None = None,
        generate_overrides: dict | None = None,
    ) -> None:
        super().__init__()
        if cache not in CACHES:
            raise ValueError(f"data.cache={cache!r} is unknown; expected one of {list(CACHES)}")
        if generate is not None and format != "native":
            raise ValueError(f"data.generate={generate!r} writes native data sets; data.format must be 'native'")
        if int(batch_size) < 1:
            raise ValueError(f"data.batch_size must be at least 1, got {batch_size}")
        self.root, self.format, self.generate, self.target = Path(root), format, generate, target
        self.batch_size, self.pin_memory, self.seed = int(batch_size), pin_memory, int(seed)
        self.num_workers = max(0, usable_cores() - 1) if num_workers is None else int(num_workers)
        self.generate_workers, self.num_pairs = generate_workers, dict(num_pairs or {})
        self.generate_overrides = {k: list(v) for k, v in dict(generate_overrides or {}).items()}
        unknown = sorted(set(self.generate_overrides) - set(SPLITS))
        if unknown:
            raise ValueError(f"data.generate_overrides has unknown splits {unknown}; expected some of {list(SPLITS)}")
        if self.generate_overrides and generate is None:
            raise ValueError("data.generate_overrides needs data.generate (a data_gen preset to override)")
        for split, overrides in self.generate_overrides.items():  # a bad override fails here, before any work
            generate_config(generate, self.split_root(split), split, self.seed, generate_workers,
                            self.num_pairs.get(split), overrides)
        self.augment = build_augmentation(augment, augment_settings)  # a bad name fails here, before any work
        self.datasets: dict[str, PairDataset] = {}
        self._to_generate: dict[str, DictConfig] | None = None  # after the first check: the splits left to generate
        self.skip_incomplete = bool(skip_incomplete)
        self.cache = cache
        self.caches: dict[str, DeviceCache] = {}
        self.online_pairs = None if not online else OnlinePairs.from_settings(
            dict(online), generate, cache, self.num_workers, self.seed, target, self.num_pairs.get("train"))

    def split_root(self, split: str) -> Path:
        return self.root / split

    def prepare_data(self, stage: str | None = None) -> None:
        """Check every split, then generate (or find) the splits ``stage`` reads.

        ``stage`` is ``fit``, ``validate``, ``test`` or ``predict``; ``None`` asks the attached trainer which
        stage it is running (Lightning calls this hook before each), or means every split without one. The first
        call checks every split before any is generated (a bad generator setting, a folder made with other
        settings or a missing real-data folder fails before training starts); a generated split is then written
        when a stage first reads it, so the test split is generated when the test stage begins, after training,
        and does not delay the first validated network.
        """
        if stage is None and self.trainer is not None and self.trainer.state.fn is not None:
            stage = self.trainer.state.fn.value
        if stage is not None and stage not in STAGE_SPLITS:
            raise ValueError(f"stage {stage!r} is unknown; expected one of {list(STAGE_SPLITS)} or None")
        if self._to_generate is None:
            checked = {split: self._check_split(split) for split in SPLITS}
            self._to_generate = {split: cfg for split, cfg in checked.items() if cfg is not None}
        for split in STAGE_SPLITS[stage] if stage else SPLITS:
            if split in self._to_generate:
                generate_pending(self._to_generate[split])
                del self._to_generate[split]  # only once it is complete: a failed split is tried again

    def _check_split(self, split: str) -> DictConfig | None:
        """The generator config of a split still to generate, else ``None``; raises for a bad or missing one."""
        path = self.split_root(split)
        if split == "train" and self.online_pairs is not None:
            return None  # rendered on the fly
        if self.generate is not None:
            return pending_generation(self.generate, path, split, self.seed, self.generate_workers,
                                      self.num_pairs.get(split), self.generate_overrides.get(split, ()))
        if not path.exists():
            raise FileNotFoundError(
                f"data set folder {str(path)!r} does not exist (data.root={str(self.root)!r}, split {split!r}); "
                "generate it with python -m data_gen.generate or point data.root at your data"
            )
        return None

    def setup(self, stage: str | None = None) -> None:
        for split in STAGE_SPLITS.get(stage, SPLITS) if stage else SPLITS:
            if split == "train" and self.online_pairs is not None:
                self.datasets[split] = self.online_pairs
            elif split not in self.datasets:
                self.datasets[split] = PairDataset(self.split_root(split), self.format, self.target,
                                                   self.skip_incomplete)

    def image_hw(self) -> tuple[int, int]:
        self.setup("fit")
        return self.datasets["train"].image_hw

    def _loader(self, split: str, shuffle: bool) -> DataLoader | CachedBatches:
        dataset = self.datasets[split]
        if split == "train" and self.online_pairs is not None:
            return DataLoader(dataset, batch_size=self.batch_size, sampler=EpochSampler(len(dataset)),
                              num_workers=self.num_workers, pin_memory=self.pin_memory,
                              persistent_workers=self.num_workers > 0, drop_last=len(dataset) >= self.batch_size)
        if self.cache == "device":
            trainer = self.trainer
            device = trainer.strategy.root_device if trainer is not None else "cpu"
            if split not in self.caches:
                self.caches[split] = DeviceCache(dataset, device)
            rank, world = (trainer.global_rank, trainer.world_size) if trainer is not None else (0, 1)
            return CachedBatches(self.caches[split], self.batch_size, shuffle, self.seed, rank, world)
        sampler = ChunkShuffleSampler(len(dataset), dataset.chunk_size, self.seed) if shuffle else None
        return DataLoader(
            dataset,
            batch_size=self.batch_size,
            sampler=sampler,
            num_workers=self.num_workers,
            pin_memory=self.pin_memory,
            persistent_workers=self.num_workers > 0,
            drop_last=shuffle and len(dataset) >= self.batch_size,
        )

    def on_after_batch_transfer(self, batch: dict, dataloader_idx: int) -> dict:
        """Augment training batches once they are on the training device (validation and test stay as stored)."""
        if self.augment is not None and self.trainer is not None and self.trainer.training:
            batch = dict(batch)
            batch["img1"], batch["img2"] = self.augment(batch["img1"], batch["img2"])
        return batch

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", shuffle=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", shuffle=False)
