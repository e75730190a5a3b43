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
    """A setting or input a method cannot use (the message names it).

    Example:
        >>> issubclass(MethodError, ValueError)
        True
    """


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
        """A pair batch from uint8 frames; the float images are ``u8 / 255``.

        Args:
            img1_u8, img2_u8: ``(H, W)`` (one pair) or ``(B, H, W)`` uint8 frames.
            K: ``(3, 3)`` intrinsics of both images.
            t_true: ``(B, 3)`` (or ``(3,)`` for one pair) ground-truth translation, or ``None``.

        Returns:
            the :class:`Pair`, with ``img1``, ``img2`` ``(B, 1, H, W)`` float32 and ``t_true`` ``(B, 3)`` float64.

        Example:
            >>> pair = Pair.from_u8(np.full((4, 6), 51, np.uint8), np.zeros((4, 6), np.uint8), np.eye(3), [0.1, 0, 0])
            >>> round(pair.img1[0, 0, 0, 0].item(), 4), pair.t_true.shape
            (0.2, (1, 3))
        """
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
        """``(B, H, W)`` uint8 image 1 (``round(255 x)`` of ``img1`` unless the pair was made :meth:`from_u8`).

        Example:
            >>> Pair(torch.full((1, 1, 2, 2), 0.2), torch.zeros(1, 1, 2, 2), np.eye(3)).img1_u8.tolist()
            [[[51, 51], [51, 51]]]
        """
        return self._uint8()[0]

    @property
    def img2_u8(self) -> np.ndarray:
        """``(B, H, W)`` uint8 image 2 (``round(255 x)`` of ``img2`` unless the pair was made :meth:`from_u8`)."""
        return self._uint8()[1]


@dataclass
class Estimate:
    """What a method returns for a batch of ``B`` pairs.

    Attributes:
        t: ``(B, 3)`` distance-scaled translation, camera 2 -> camera 1 in camera 2's frame (zeros where not ``ok``).
        sigma: ``(B, 3)`` the predicted standard deviation of ``t``, or ``None`` for a method without one.
        ok: ``(B,)`` bool: whether the method gave an estimate (a feature method with too few inliers did not).

    Example:
        >>> estimate = Estimate(np.zeros((2, 3)), None, np.array([True, False]))
        >>> estimate.t.shape, estimate.ok.tolist()
        ((2, 3), [True, False])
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

    Example:
        >>> from posenet_lab.methods import ZeroMethod
        >>> isinstance(ZeroMethod(), Method)  # a structural protocol: no base class needed
        True
    """

    name: str
    camera: Intrinsics | None
    provenance: dict

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        """The translation of each pair of the batch.

        Args:
            pair: ``B`` pairs of frames.
            pose: ``(B, 8)`` the homo8 input (tilt, rotation, translation prior), float32 or float64 (a network
                runs in float32; a feature method's geometry in float64).

        Returns:
            the :class:`Estimate`: ``t (B, 3)``, ``sigma (B, 3)`` or ``None``, ``ok (B,)``.
        """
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

    Example:
        >>> settings = MethodSettings()  # the defaults of conf/methods/default.yaml
        >>> settings.backend, settings.max_matches, settings.ransac_threshold_px
        ('torch', 50, 2.0)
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
        ``seed``), each checked; the message names the setting.

        Args:
            cfg: the app's config, with the keys of ``conf/methods/default.yaml``.
            run: the training run for ``network``, or ``None``.
            workdir: where a network exported for this use is written.

        Returns:
            the :class:`MethodSettings` (``MethodError`` for a value that does not fit).

        Example:
            >>> cfg = OmegaConf.create({"ckpt": "last", "backend": "onnx", "equalize": False, "max_matches": 30,
            ...                         "ransac": {"threshold_px": 1.5, "iterations": 100}, "seed": 1})
            >>> settings = MethodSettings.from_config(cfg, None, Path("outputs/work"))
            >>> settings.backend, settings.max_matches, settings.ransac_iterations
            ('onnx', 30, 100)
            >>> MethodSettings.from_config(OmegaConf.merge(cfg, {"max_matches": 0}), None, Path("outputs/work"))
            Traceback (most recent call last):
                ...
            posenet_lab.methods.base.MethodError: max_matches=0 must be a whole number >= 1
        """
        values = {"max_matches": cfg.max_matches, "ransac.iterations": cfg.ransac.iterations}
        for key, value in values.items():
            if not is_whole(value):
                raise MethodError(f"{key}={value!r} must be a whole number >= 1")
        threshold = cfg.ransac.threshold_px
        if not is_number(threshold) or threshold <= 0:
            raise MethodError(f"ransac.threshold_px={threshold!r} must be a positive number of pixels")
        if not isinstance(cfg.equalize, bool):
            raise MethodError(f"equalize={cfg.equalize!r} must be true or false")
        from .network import BACKENDS  # imported here: the backends import this module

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
    against :data:`METHODS`; duplicates are dropped, the order kept.

    Args:
        value: one name, a list of names, a list config or ``None``.
        setting: the setting named in the error.

    Returns:
        the names (``MethodError`` for one not usable here).

    Example:
        >>> method_names("zero"), method_names(["zero", "oracle", "zero"])
        (['zero'], ['zero', 'oracle'])
        >>> method_names("nope", setting="fly.baselines")
        Traceback (most recent call last):
            ...
        posenet_lab.methods.base.MethodError: fly.baselines='nope' is unknown; expected one of [...]
    """
    names = [value] if isinstance(value, str) else list(OmegaConf.to_container(value) if OmegaConf.is_config(value)
                                                            else value or [])
    for name in names:
        try:
            METHODS.get(str(name), where=setting)
        except UnknownEntryError as error:
            raise MethodError(str(error)) from None
    return list(dict.fromkeys(map(str, names)))


def build_method(name: str, settings: MethodSettings, setting: str = "baselines") -> Method:
    """The method ``name`` built from ``settings`` (an unknown name fails, naming ``setting``).

    Args:
        name: a registered method (:data:`METHODS`).
        settings: what it is built from.
        setting: the setting named in the error.

    Returns:
        the :class:`Method`.

    Example:
        >>> build_method("zero", MethodSettings()).name
        'zero'
    """
    try:
        factory = METHODS.get(name, where=setting)
    except UnknownEntryError as error:
        raise MethodError(str(error)) from None
    return factory(settings)


def camera_of(methods: dict[str, Method], default: Intrinsics) -> Intrinsics:
    """The one camera the frames must be in: the network's where one runs, else ``default``; methods that need
    different cameras cannot share the frames and fail, naming both.

    Args:
        methods: the methods by name.
        default: the camera when no method needs one (the data's).

    Returns:
        the :class:`~posenet_lab.geometry.Intrinsics` (``MethodError`` for methods that disagree).

    Example:
        >>> from posenet_lab.methods import ZeroMethod
        >>> camera_of({"zero": ZeroMethod()}, Intrinsics()) == Intrinsics()
        True
    """
    cameras = {name: m.camera for name, m in methods.items() if m.camera is not None}
    if len(set(cameras.values())) > 1:
        raise MethodError(f"the methods need different cameras: {cameras}")
    return next(iter(cameras.values()), default)


__all__ = ["METHODS", "Estimate", "Method", "MethodError", "MethodSettings", "Pair", "build_method", "camera_of",
           "method_names"]
