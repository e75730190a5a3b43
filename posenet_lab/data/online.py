"""Training pairs rendered when the loader asks for them (``data=online``): no stored training set, new pairs every
step, while validation and test stay the stored sets.

Online sample ``k`` is sample ``k`` of the generator's ``train`` stream, the very pair that ``data_gen.generate
split=train`` stores at index ``k`` (a pair depends only on its seed key, see :mod:`data_gen.pairs`). Epoch ``e``
of ``pairs_per_epoch`` pairs takes samples ``e * pairs_per_epoch ...`` in order, so the first epoch is the stored
training set of that size and every later one is new; a run is deterministic for its seed and step.

Rendering runs in the loader workers with the cv2 renderer, or in the training process with the batched torch
renderer on the training device (``renderer: torch``, ``device: cuda``; ``num_workers`` must then be 0).
``data_gen.blur.adaptive`` picks the adaptive render counts (see ``python -m benchmarks.data_gen``).
"""

from __future__ import annotations

from collections.abc import Iterator

import cv2
from torch.utils.data import Dataset, Sampler

from posenet_lab.geometry import TARGETS

from .dataset import pair_item

RENDERERS = ("cv2", "torch")


class OnlinePairs(Dataset):
    """Item ``k``: generator sample ``k`` as :class:`~posenet_lab.data.PairDataset` gives a stored pair
    (``img1, img2 (1, H, W)`` float32 in [0, 1], ``homo8``, ``poses``, ``index``).

    Args:
        preset: the ``data_gen`` preset (e.g. ``paper``).
        pairs_per_epoch: the length of an epoch (what Lightning counts steps and schedules by); ``None``: the
            preset's train split size.
        seed: the generator's seed (``data.seed``).
        target: supervised labels at the exposure ``start`` or ``mid``.
        renderer, device: ``cv2`` on the CPU, or ``torch`` on ``device``.
        overrides: more ``generate`` settings, e.g. ``["data_gen.blur.adaptive=true"]``.
    """

    def __init__(self, preset: str, pairs_per_epoch: int | None = None, seed: int = 0, target: str = "mid",
                 renderer: str = "cv2", device: str = "cpu", overrides: list[str] | None = None) -> None:
        from data_gen.config import intrinsics_of, validate
        from posenet_lab.configs import compose

        if target not in TARGETS:
            raise ValueError(f"data.target={target!r} is unknown; expected one of {TARGETS}")
        if renderer not in RENDERERS:
            raise ValueError(f"data.online.renderer={renderer!r} is unknown; expected one of {RENDERERS}")
        if pairs_per_epoch is not None and int(pairs_per_epoch) < 1:
            raise ValueError(f"data.online.pairs_per_epoch must be at least 1, got {pairs_per_epoch}")
        self.cfg = compose("generate", [f"data_gen={preset}", "split=train", f"seed={int(seed)}",
                                        f"renderer={renderer}", f"device={device}", "workers=1", *(overrides or [])])
        preset_size = validate(self.cfg)  # a bad preset or override fails here, before any work
        self.pairs_per_epoch = int(pairs_per_epoch) if pairs_per_epoch is not None else preset_size
        self.target = target
        intrinsics = intrinsics_of(self.cfg.data_gen)
        self.image_hw = (intrinsics.height, intrinsics.width)
        self._generator = None  # built in the process that renders (each loader worker its own)

    @classmethod
    def from_settings(cls, online: dict, generate: str | None, cache: str, num_workers: int, seed: int,
                      target: str, train_pairs: int | None) -> OnlinePairs:
        """From ``data.online`` and the data module's other settings, each conflict named."""
        unknown = sorted(set(online) - {"pairs_per_epoch", "renderer", "device", "overrides"})
        if unknown:
            raise ValueError(f"data.online has unknown setting(s) {unknown}; expected pairs_per_epoch, renderer, "
                             "device, overrides")
        if generate is None:
            raise ValueError("data.online renders the training pairs from a data_gen preset: set data.generate")
        if cache != "none":
            raise ValueError(f"data.online renders the training pairs, there is no stored set to hold: "
                             f"data.cache={cache!r} must be none")
        renderer, device = online.get("renderer", "cv2"), str(online.get("device", "cpu"))
        if renderer == "torch" and device.startswith("cuda") and num_workers > 0:
            raise ValueError(f"data.online.renderer=torch on {device} renders in the training process: "
                             f"data.num_workers={num_workers} must be 0")
        size = online.get("pairs_per_epoch")
        return cls(generate, train_pairs if size is None else size, seed, target, renderer, device,
                   online.get("overrides"))

    def __len__(self) -> int:
        return self.pairs_per_epoch

    def __getitem__(self, index: int) -> dict:
        if self._generator is None:
            from data_gen.pairs import PairGenerator

            cv2.setNumThreads(1)  # one render per worker process: the workers are the parallelism
            self._generator = PairGenerator(self.cfg)
        record = self._generator.generate([int(index)]).records[0]
        return pair_item(record.img1, record.img2, record.poses, self.target, int(index))


class EpochSampler(Sampler[int]):
    """Samples ``epoch * n ... epoch * n + n - 1`` in order (Lightning calls :meth:`set_epoch`): every epoch new
    pairs. No shuffle is needed: generated samples are independent draws."""

    def __init__(self, num_samples: int) -> None:
        self.num_samples, self.epoch = int(num_samples), 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return self.num_samples

    def __iter__(self) -> Iterator[int]:
        return iter(range(self.epoch * self.num_samples, (self.epoch + 1) * self.num_samples))
