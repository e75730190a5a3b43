"""A torch ``Dataset`` over generated (native zarr) or PoseNet_Planar pairs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from .formats import DATA_FORMATS, open_pairs
from posenet_lab.geometry import TARGETS, pair_homo8


class PairDataset(Dataset):
    """Item ``i``: ``img1, img2 (1, H, W)`` float32 in [0, 1], ``homo8 (8,)`` ground truth camera 1 -> 2 at the
    ``target`` exposure (``start`` or ``mid``), ``poses (4, 6)`` and ``index``.

    The data set is opened lazily in each worker process; consecutive items of a storage chunk are read once
    (use :class:`~posenet_lab.data.ChunkShuffleSampler` to keep batches inside chunks).
    """

    def __init__(self, root: str | Path, format: str = "native", target: str = "mid",
                 skip_incomplete: bool = False) -> None:
        DATA_FORMATS.get(format)  # an unknown format fails here, naming data.format and listing the formats
        if target not in TARGETS:
            raise ValueError(f"data.target={target!r} is unknown; expected one of {TARGETS}")
        self.root, self.format, self.target = Path(root), format, target
        self.skip_incomplete = bool(skip_incomplete)
        if not self.root.exists():
            raise FileNotFoundError(f"data set folder {str(self.root)!r} does not exist")
        # opened once here to fail early and learn the size
        pairs = open_pairs(self.root, format, skip_incomplete=self.skip_incomplete)
        self.num_pairs = len(pairs)
        if self.num_pairs == 0:
            raise ValueError(f"data set {str(self.root)!r} holds no pairs")
        self.image_hw = tuple(pairs.pair(0)[0].shape)
        self.chunk_size = int(pairs.chunk_size)
        self._pairs = None
        self._chunk: tuple[int, tuple] | None = None

    def __len__(self) -> int:
        return self.num_pairs

    def _read(self, index: int):
        if self._pairs is None:
            self._pairs = open_pairs(self.root, self.format, skip_incomplete=self.skip_incomplete)
        if self.chunk_size == 1:
            return self._pairs.pair(index)
        chunk = index // self.chunk_size
        if self._chunk is None or self._chunk[0] != chunk:
            start = chunk * self.chunk_size
            self._chunk = (chunk, self._pairs.batch(start, min(start + self.chunk_size, self.num_pairs)))
        offset = index - chunk * self.chunk_size
        return tuple(column[offset] for column in self._chunk[1])

    def sources(self) -> list[str] | None:
        """What each pair shows (its texture source), or None where the format does not record it."""
        if self._pairs is None:
            self._pairs = open_pairs(self.root, self.format, skip_incomplete=self.skip_incomplete)
        return self._pairs.sources()

    def __getitem__(self, index: int) -> dict:
        return pair_item(*self._read(int(index)), self.target, int(index))


def pair_item(img1: np.ndarray, img2: np.ndarray, poses: np.ndarray, target: str, index: int) -> dict:
    """One pair as the loaders give it: ``img1, img2 (1, H, W)`` float32 in [0, 1] from uint8, ``homo8 (8,)`` camera 1
    -> 2 at the ``target`` exposure, ``poses (4, 6)`` float64 and ``index``."""
    poses = torch.from_numpy(np.asarray(poses, dtype=np.float64))
    return {
        "img1": torch.from_numpy(np.ascontiguousarray(img1)).float().div_(255.0).unsqueeze(0),
        "img2": torch.from_numpy(np.ascontiguousarray(img2)).float().div_(255.0).unsqueeze(0),
        "homo8": pair_homo8(poses, target, "12").float(),
        "poses": poses,
        "index": index,
    }
