"""``data.cache=device``: a stored split held as uint8 tensors on the training device, batches drawn there.

On a GPU this takes the loader workers, the decompression and the host-to-device copies out of every step (the
paper's 82,172 training pairs are 11.8 GB as uint8 at 224 x 320, which fits one GPU's memory). The batches are
the ones the disk loader gives: the same :class:`~posenet_lab.data.ChunkShuffleSampler` order (new each epoch),
the same ``uint8 / 255`` images, the same labels, the same dropped last batch; so a run trains the same weights
with either (tested on the CPU). Under DDP each process takes every ``world_size``-th pair of the order, as
``DistributedSampler`` would.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import torch
from torch.utils.data import SequentialSampler

from .formats import open_pairs
from posenet_lab.geometry import pair_homo8

from .dataset import PairDataset
from .sampler import ChunkShuffleSampler


class DeviceCache:
    """Every pair of ``dataset`` on ``device``; ``batches(...)`` iterates dict batches as the disk loader does."""

    def __init__(self, dataset: PairDataset, device: torch.device | str) -> None:
        pairs = open_pairs(dataset.root, dataset.format, skip_incomplete=dataset.skip_incomplete)
        n, step = len(dataset), max(1, dataset.chunk_size)
        img1, img2, poses = [], [], []
        for start in range(0, n, step):  # chunk by chunk: one decompression each, host memory of one chunk
            a, b, p = pairs.batch(start, min(start + step, n))
            img1.append(torch.from_numpy(np.ascontiguousarray(a)).to(device))
            img2.append(torch.from_numpy(np.ascontiguousarray(b)).to(device))
            poses.append(torch.from_numpy(np.asarray(p, dtype=np.float64)))
        self.img1, self.img2 = torch.cat(img1).unsqueeze(1), torch.cat(img2).unsqueeze(1)  # (N, 1, H, W) uint8
        self.poses = torch.cat(poses)
        self.homo8 = pair_homo8(self.poses, dataset.target, "12").float().to(device)
        self.poses = self.poses.to(device)
        self.num_pairs, self.chunk_size, self.device = n, step, torch.device(device)

    @property
    def nbytes(self) -> int:
        return sum(t.numel() * t.element_size() for t in (self.img1, self.img2, self.homo8, self.poses))

    def batch(self, indices: torch.Tensor) -> dict:
        indices = indices.to(self.device)
        return {"img1": self.img1[indices].float().div_(255.0), "img2": self.img2[indices].float().div_(255.0),
                "homo8": self.homo8[indices], "poses": self.poses[indices], "index": indices}


class CachedBatches:
    """The training (``shuffle=True``) or evaluation batches of a :class:`DeviceCache`: an iterable Lightning takes
    as a dataloader. Lightning calls ``.sampler.set_epoch`` before every epoch, as for a ``DataLoader``."""

    def __init__(self, cache: DeviceCache, batch_size: int, shuffle: bool, seed: int, rank: int = 0,
                 world_size: int = 1) -> None:
        self.cache, self.batch_size, self.shuffle = cache, int(batch_size), shuffle
        self.sampler = (ChunkShuffleSampler(cache.num_pairs, cache.chunk_size, seed) if shuffle
                        else SequentialSampler(range(cache.num_pairs)))
        self.batch_sampler = None  # what Lightning looks for beside .sampler (it reads .sampler to tell a shuffle)
        self.rank, self.world_size = rank, world_size

    def _order(self) -> list[int]:
        return list(self.sampler)[self.rank::self.world_size]

    def __len__(self) -> int:
        n = len(range(self.rank, self.cache.num_pairs, self.world_size))
        drop_last = self.shuffle and n >= self.batch_size
        return n // self.batch_size if drop_last else -(-n // self.batch_size)

    def __iter__(self) -> Iterator[dict]:
        order = torch.tensor(self._order(), dtype=torch.long)
        for k in range(len(self)):
            yield self.cache.batch(order[k * self.batch_size:(k + 1) * self.batch_size])


CACHES = ("none", "device")

__all__ = ["CACHES", "CachedBatches", "DeviceCache"]
