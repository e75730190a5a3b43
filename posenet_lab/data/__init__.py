"""Data sets: their on-disk formats (:mod:`.store`, :mod:`.planar`, the readers of :mod:`.formats`), the
torch ``Dataset``, the LightningDataModule and the embedded default data.

The names below are imported on first use (PEP 562), so that the data generator can write a data set through
:mod:`posenet_lab.data.store` without loading torch and Lightning.
"""

from importlib import import_module

_HOMES = {"SPLITS": "datamodule", "PairDataModule": "datamodule", "PairDataset": "dataset",
          "ensure_generated": "embedded", "ChunkShuffleSampler": "sampler"}

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(import_module(f".{_HOMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
