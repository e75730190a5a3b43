"""Read access to image pairs in any on-disk format, behind one small interface.

A format is one reader class registered in :data:`DATA_FORMATS` under the name that ``data.format`` (training,
evaluation) or ``format`` (``data_gen.inspect``) selects. A reader is built from the data set's root folder and
offers ``len()``, ``pair(i) -> (img1, img2 (H, W) uint8, poses (4, 6))``, ``batch(start, stop)`` (the same,
stacked), ``name(i)`` (a file-name-safe label of pair ``i``), ``sources()`` (what each pair shows, e.g. its
texture's name, or None where the format does not record it) and ``chunk_size`` (consecutive pairs that are
cheapest read together; 1 when reading pairs one by one costs nothing more).
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np

from posenet_lab.geometry import Intrinsics
from posenet_lab.registry import Registry, RegistryNames

from . import planar, store

DATA_FORMATS: Registry[type] = Registry("data set format", setting="data.format")


@DATA_FORMATS.register("native")
class NativePairs:
    """A native (zarr) data set; ``pair(i)`` returns ``img1, img2 (H, W) uint8`` and ``poses (4, 6)``.

    ``skip_incomplete`` is accepted for a uniform interface: a native set is complete or refused whole.
    """

    def __init__(self, root: str | Path, skip_incomplete: bool = False):
        self.root = Path(root)
        self.group = store.open_native(root)
        self.num_pairs = int(self.group.attrs["num_pairs"])
        self.chunk_size = int(self.group.attrs["chunk_size"])
        self._local, self._checked = self.root.is_dir(), set()
        self.done = self.group["done"][:] if self.num_pairs else np.zeros(0, bool)
        if not self.done.all():
            raise store.DatasetError(
                f"data set {str(root)!r} is incomplete ({int(self.done.sum())} of {self.num_pairs} pairs): "
                "run the same generate command again to finish it"
            )

    def __len__(self) -> int:
        return self.num_pairs

    def _check(self, start: int, stop: int) -> None:
        """Check the chunk files a read of pairs ``start:stop`` touches, once each (see :func:`store.check_chunk`)."""
        if not self._local:
            return
        for chunk in range(start // self.chunk_size, (max(stop, start + 1) - 1) // self.chunk_size + 1):
            if chunk not in self._checked:
                for array in ("img1", "img2", "poses"):
                    store.check_chunk(self.root, array, chunk)
                self._checked.add(chunk)

    def pair(self, index: int):
        self._check(index, index + 1)
        g = self.group
        return g["img1"][index], g["img2"][index], g["poses"][index]

    def batch(self, start: int, stop: int):
        self._check(start, min(stop, self.num_pairs))
        g = self.group
        return g["img1"][start:stop], g["img2"][start:stop], g["poses"][start:stop]

    def intrinsics(self) -> Intrinsics:
        """The camera the data set was rendered with (stored in its attributes)."""
        height, width = self.group.attrs["image_size"]
        return Intrinsics(width=width, height=height, **self.group.attrs["intrinsics"])

    def name(self, index: int) -> str:
        return f"{index:07d}_{planar.safe_name(Path(str(self.group['texture'][index])).name)}"

    def sources(self) -> list[str]:
        """Each pair's texture source, as the generator recorded it (e.g. ``procedural:gratings``)."""
        return [str(t) for t in self.group["texture"][:]]


@DATA_FORMATS.register("posenet_planar")
class PlanarPairs:
    """PoseNet_Planar folders below ``root`` (recursively), in sorted order; a pair missing a file is an error
    naming it, unless ``skip_incomplete`` (then it is left out)."""

    chunk_size = 1  # one set of files per pair

    def __init__(self, root: str | Path, skip_incomplete: bool = False):
        self.root = Path(root)
        self.bases = planar.find_pairs(root, skip_incomplete)
        self._image_hw: tuple[int, int] | None = None  # the first pair's: every pair must match it

    def __len__(self) -> int:
        return len(self.bases)

    def pair(self, index: int):
        img1, img2, poses = planar.read_pair(self.bases[index])
        if self._image_hw is None:
            self._image_hw = planar.read_pair(self.bases[0])[0].shape if index else img1.shape
        if img1.shape != self._image_hw:
            raise ValueError(f"{self.bases[index]}-img_1/2.png are {img1.shape[0]}x{img1.shape[1]} but the first "
                             f"pair ({self.bases[0].name}) is {self._image_hw[0]}x{self._image_hw[1]}: every pair of "
                             "a data set must have the same image size")
        return img1, img2, poses

    def batch(self, start: int, stop: int):
        pairs = [self.pair(i) for i in range(start, min(stop, len(self)))]
        return tuple(np.stack(column) for column in zip(*pairs))

    def name(self, index: int) -> str:
        return self.bases[index].name

    def sources(self) -> None:
        """PoseNet_Planar folders do not record what a pair shows."""
        return None


# The format names, derived from the registry (never listed by hand).
FORMATS = RegistryNames(DATA_FORMATS)


def open_pairs(root: str | Path, format: str = "native", where: str | None = None, skip_incomplete: bool = False):
    """Open the data set at ``root`` with the reader of ``format`` (a name in :data:`FORMATS`).

    Args:
        where: the setting named in the error for an unknown ``format`` (default ``data.format``).
        skip_incomplete: leave out pairs that miss a file instead of refusing the set (readers take it).

    Raises:
        posenet_lab.registry.UnknownEntryError: ``format`` is not registered (the message lists the formats).
    """
    reader = DATA_FORMATS.get(format, where)
    if not skip_incomplete:
        return reader(root)
    if "skip_incomplete" not in inspect.signature(reader).parameters:
        raise ValueError(f"data.format={format!r} has no skip_incomplete setting (its reader takes root alone)")
    return reader(root, skip_incomplete=True)
