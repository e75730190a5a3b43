"""What every estimator of a pair's translation shares: the :class:`Pair` it is given, the :class:`Estimate` it
returns, the :class:`Method` protocol, the settings it is built from and the :data:`METHODS` registry.

A method predicts, for a batch of pairs of grey frames and the network input pose of each (``homo8``: the IMU's
camera-1 tilt, the relative rotation and a translation prior), the distance-scaled translation ``t`` of camera 2 ->
camera 1 in camera 2's frame, divided by camera 1's height (``docs/conventions.md``). The network in each backend,
every feature baseline, ``zero`` and the ground-truth ``oracle`` are methods; ``evaluate``, ``fly`` and ``vio``
call them through this one interface, so a method registered here appears in all three.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from posenet_lab.configs import is_number, is_whole
from posenet_lab.geometry import Intrinsics
from posenet_lab.registry import Registry, UnknownEntryError


class MethodError(ValueError):
    """A setting or input a method cannot use (the message names it)."""


@dataclass
class Pair:
    """A batch of ``B`` pairs of grey frames in one pinhole camera, as every method takes them.

    Attributes:
        img1, img2: ``(B, 1, H, W)`` float32 in [0, 1]: image 1 and image 2 of each pair.
        K: ``(3, 3)`` the intrinsics of both images (the network's camera, or the data's).
        t_true: ``(B, 3)`` the ground-truth translation where the caller knows it (only the ``oracle`` reads it).

    The uint8 forms ``img1_u8``, ``img2_u8`` ``(B, H, W)`` (what OpenCV's feature methods take) are exact when the
    pair was made :meth:`from_u8`, and ``round(255 x)`` otherwise.

    Example:
        >>> import numpy as np
        >>> frame = np.full((4, 6), 128, np.uint8)
        >>> pair = Pair.from_u8(frame, frame, np.eye(3))
        >>> tuple(pair.img1.shape), pair.img1_u8.shape, len(pair)
        ((1, 1, 4, 6), (1, 4, 6), 1)
    """

    img1: torch.Tensor
    img2: torch.Tensor
    K: np.ndarray
    t_true: np.ndarray | None = None
    _u8: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @classmethod
    def from_u8(cls, img1_u8: np.ndarray, img2_u8: np.ndarray, K: np.ndarray,
                t_true: np.ndarray | None = None) -> Pair:
        """From uint8 frames ``(H, W)`` (one pair) or ``(B, H, W)``; the float images are ``u8 / 255``."""
        u8 = tuple(np.ascontiguousarray(x if x.ndim == 3 else x[None]) for x in (img1_u8, img2_u8))
        img1, img2 = (torch.from_numpy(x).float().div_(255.0)[:, None] for x in u8)
        truth = None if t_true is None else np.asarray(t_true, dtype=np.float64).reshape(-1, 3)
        return cls(img1, img2, np.asarray(K, dtype=np.float64), truth, u8)

    def __len__(self) -> int:
        return int(self.img1.shape[0])

    def _uint8(self) -> tuple[np.ndarray, np.ndarray]:
        if self._u8 is None:
            self._u8 = tuple((x[:, 0] * 255).round().to(torch.uint8).numpy() for x in (self.img1, self.img2))
        return self._u8

    @property
    def img1_u8(self) -> np.ndarray:
        return self._uint8()[0]

    @property
    def img2_u8(self) -> np.ndarray:
        return self._uint8()[1]


@dataclass
class Estimate:
    """What a method returns for a batch of ``B`` pairs.

    Attributes:
        t: ``(B, 3)`` distance-scaled translation, camera 2 -> camera 1 in camera 2's frame (zeros where not ``ok``).
        sigma: ``(B, 3)`` the predicted standard deviation of ``t``, or ``None`` for a method without one.
        ok: ``(B,)`` bool: whether the method gave an estimate (a feature method with too few inliers did not).
    """

    t: np.ndarray
    sigma: np.ndarray | None
    ok: np.ndarray


@runtime_checkable
class Method(Protocol):
    """An estimator of the translation of a batch of pairs.

    Attributes:
        name: its registry name.
        camera: the camera it needs its frames in (the network's), or ``None`` for any pinhole camera.
        provenance: what produced its numbers (run, checkpoint, file it runs from), for ``metrics.json``.
    """

    name: str
    camera: Intrinsics | None
    provenance: dict

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        """``pair`` (``B`` pairs) and ``pose (B, 8)`` the homo8 input (tilt, rotation, translation prior), float32 or
        float64 (a network runs in float32; a feature method's geometry in float64)."""
        ...


@dataclass(frozen=True)
class MethodSettings:
    """The settings methods are built from, the same keys in every app (``conf/methods/default.yaml``).

    Attributes:
        run: a training run folder, for ``network``.
        ckpt: which checkpoint of it: ``best``, ``last``, ``calibrated`` or a path.
        backend: how the network runs (:data:`posenet_lab.methods.network.BACKENDS`).
        workdir: where a network exported for this use is written.
        equalize: histogram-equalise the frames for the feature methods.
        max_matches: matches kept per pair, spread over image 1 (the paper: 50).
        ransac_threshold_px, ransac_iterations: the 2-point RANSAC's inlier threshold and samples.
        seed: the feature methods' RANSAC seed.
    """

    run: Path | None = None
    ckpt: str = "best"
    backend: str = "torch"
    workdir: Path = Path("outputs/work")
    equalize: bool = False
    max_matches: int = 50
    ransac_threshold_px: float = 2.0
    ransac_iterations: int = 200
    seed: int = 0

    @classmethod
    def from_config(cls, cfg: DictConfig, run: Path | None, workdir: Path) -> MethodSettings:
        """The settings of an app's config (``ckpt``, ``backend``, ``equalize``, ``max_matches``, ``ransac.*``,
        ``seed``), each checked; the message names the setting."""
        values = {"max_matches": cfg.max_matches, "ransac.iterations": cfg.ransac.iterations}
        for key, value in values.items():
            if not is_whole(value):
                raise MethodError(f"{key}={value!r} must be a whole number >= 1")
        threshold = cfg.ransac.threshold_px
        if not is_number(threshold) or threshold <= 0:
            raise MethodError(f"ransac.threshold_px={threshold!r} must be a positive number of pixels")
        if not isinstance(cfg.equalize, bool):
            raise MethodError(f"equalize={cfg.equalize!r} must be true or false")
        from .network import BACKENDS  # noqa: PLC0415 - the backends import this module

        try:
            BACKENDS.get(str(cfg.backend))
        except UnknownEntryError as error:
            raise MethodError(str(error)) from None
        return cls(run, str(cfg.ckpt), str(cfg.backend), Path(workdir), bool(cfg.equalize), int(cfg.max_matches),
                   float(threshold), int(cfg.ransac.iterations), int(cfg.seed))


METHODS: Registry = Registry("method", setting="baselines")
"""Name -> factory ``(MethodSettings) -> Method``. ``available()`` lists those usable on this machine."""


def method_names(value, setting: str = "baselines") -> list[str]:
    """A list setting of method names (``baselines=sift`` is taken as ``[sift]``, not as its letters), each checked
    against :data:`METHODS`; duplicates are dropped, the order kept."""
    names = [value] if isinstance(value, str) else list(OmegaConf.to_container(value) if OmegaConf.is_config(value)
                                                            else value or [])
    for name in names:
        try:
            METHODS.get(str(name), where=setting)
        except UnknownEntryError as error:
            raise MethodError(str(error)) from None
    return list(dict.fromkeys(map(str, names)))


def build_method(name: str, settings: MethodSettings, setting: str = "baselines") -> Method:
    """The method ``name`` built from ``settings`` (an unknown name fails, naming ``setting``)."""
    try:
        factory = METHODS.get(name, where=setting)
    except UnknownEntryError as error:
        raise MethodError(str(error)) from None
    return factory(settings)


def camera_of(methods: dict[str, Method], default: Intrinsics) -> Intrinsics:
    """The one camera the frames must be in: the network's where one runs, else ``default``; methods that need
    different cameras cannot share the frames and fail, naming both."""
    cameras = {name: m.camera for name, m in methods.items() if m.camera is not None}
    if len(set(cameras.values())) > 1:
        raise MethodError(f"the methods need different cameras: {cameras}")
    return next(iter(cameras.values()), default)


__all__ = ["METHODS", "Estimate", "Method", "MethodError", "MethodSettings", "Pair", "build_method", "camera_of",
           "method_names"]
