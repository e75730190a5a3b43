"""Shuffling that keeps batches inside storage chunks (one decompression per chunk and epoch)."""

from __future__ import annotations

from collections.abc import Iterator

import torch
from torch.utils.data import Sampler


class ChunkShuffleSampler(Sampler[int]):
    """A random order of ``range(num_samples)`` that visits the chunks in random order and each chunk's samples
    in random order. Generated samples are independent draws, so this mixes as well as a global shuffle.

    Call :meth:`set_epoch` (Lightning does) for a new order every epoch.
    """

    def __init__(self, num_samples: int, chunk_size: int, seed: int = 0) -> None:
        self.num_samples, self.chunk_size, self.seed, self.epoch = num_samples, max(1, chunk_size), seed, 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return self.num_samples

    def __iter__(self) -> Iterator[int]:
        generator = torch.Generator().manual_seed(self.seed * 100_003 + self.epoch)
        chunks = (self.num_samples + self.chunk_size - 1) // self.chunk_size
        for chunk in torch.randperm(chunks, generator=generator).tolist():
            start = chunk * self.chunk_size
            size = min(self.chunk_size, self.num_samples - start)
            yield from (start + torch.randperm(size, generator=generator)).tolist()
