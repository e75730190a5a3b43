"""Data for training and evaluation: datasets, the LightningDataModule, the embedded default data."""

from .datamodule import SPLITS, PairDataModule
from .dataset import PairDataset
from .embedded import ensure_generated
from .sampler import ChunkShuffleSampler

__all__ = ["SPLITS", "ChunkShuffleSampler", "PairDataModule", "PairDataset", "ensure_generated"]
