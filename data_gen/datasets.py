"""Read access to image pairs in either format, behind one small interface."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import planar, store

FORMATS = ("native", "posenet_planar")


class NativePairs:
    """A native (zarr) data set; ``pair(i)`` returns ``img1, img2 (H, W) uint8`` and ``poses (4, 6)``."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.group = store.open_native(root)
        self.num_pairs = int(self.group.attrs["num_pairs"])
        self.done = self.group["done"][:] if self.num_pairs else np.zeros(0, bool)
        if not self.done.all():
            raise store.DatasetError(
                f"data set {str(root)!r} is incomplete ({int(self.done.sum())} of {self.num_pairs} pairs): "
                "run the same generate command again to finish it"
            )

    def __len__(self) -> int:
        return self.num_pairs

    def pair(self, index: int):
        g = self.group
        return g["img1"][index], g["img2"][index], g["poses"][index]

    def batch(self, start: int, stop: int):
        g = self.group
        return g["img1"][start:stop], g["img2"][start:stop], g["poses"][start:stop]

    def name(self, index: int) -> str:
        return f"{index:07d}_{planar.safe_name(Path(str(self.group['texture'][index])).name)}"


class PlanarPairs:
    """PoseNet_Planar folders below ``root`` (recursively), in sorted order."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.bases = planar.find_pairs(root)

    def __len__(self) -> int:
        return len(self.bases)

    def pair(self, index: int):
        return planar.read_pair(self.bases[index])

    def batch(self, start: int, stop: int):
        pairs = [self.pair(i) for i in range(start, min(stop, len(self)))]
        return tuple(np.stack(column) for column in zip(*pairs))

    def name(self, index: int) -> str:
        return self.bases[index].name


def open_pairs(root: str | Path, format: str = "native"):
    """Open a data set of either format (``native`` or ``posenet_planar``)."""
    if format == "native":
        return NativePairs(root)
    if format == "posenet_planar":
        return PlanarPairs(root)
    raise ValueError(f"format={format!r} is unknown; use one of {FORMATS}")
