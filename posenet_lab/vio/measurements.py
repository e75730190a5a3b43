"""The vision measurements the VIO fuses (``measurement=`` and ``baselines=``): any method of
:mod:`posenet_lab.methods` (the network in its exported form, every feature baseline, ``zero``, the ``oracle``), or
``none`` (IMU and range finder alone).

:func:`measure_with` turns a method into ``measure(img1_u8, img2_u8, pose, t_true) -> (t (3,), sigma (3,) or
None, ok)``: the current frame as image 1, the previous as image 2 (uint8 ``(H, W)`` in the network camera), the
network input pose ``(1, 8)`` whose translation is the filter's prior, and the pair's ground truth where the
sequence has it (for the ``oracle``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from posenet_lab.methods import Method, MethodError, MethodSettings, OracleMethod, Pair, build_method, method_names

NO_VISION = "none"

Measure = Callable[[np.ndarray, np.ndarray, torch.Tensor, "np.ndarray | None"], tuple]


class VioError(ValueError):
    """A setting or input the VIO cannot use (the message names it)."""


def measurement_names(measurement: str, baselines) -> list[str]:
    """``measurement`` then ``baselines``, each ``none`` or a method (checked; the message names the setting)."""
    names = [str(measurement)] + ([baselines] if isinstance(baselines, str) else [str(b) for b in baselines or []])
    try:
        for setting, name in [("measurement", names[0])] + [("baselines", n) for n in names[1:]]:
            if name != NO_VISION:
                method_names([name], setting)
    except MethodError as error:
        raise VioError(f"{error} (or {NO_VISION}: IMU and range finder alone)") from None
    return list(dict.fromkeys(names))


def build_vision(name: str, settings: MethodSettings) -> Method | None:
    """The method ``name`` (``None`` for ``none``)."""
    if name == NO_VISION:
        return None
    try:
        return build_method(name, settings, setting="measurement")
    except MethodError as error:
        raise VioError(str(error)) from None


def measure_with(method: Method, K: np.ndarray, use_sigma: bool = True) -> Measure:
    """``measure(img1_u8, img2_u8, pose, t_true=None) -> (t, sigma or None, ok)`` of one pair through ``method``,
    the frames in the camera ``K`` (3, 3). ``use_sigma``: return the method's predicted sigma where it has one (else
    ``None``: the filter uses ``vio.noise.translation``)."""

    def measure(img1_u8: np.ndarray, img2_u8: np.ndarray, pose: torch.Tensor, t_true: np.ndarray | None = None):
        estimate = method.estimate(Pair.from_u8(img1_u8, img2_u8, K, t_true), pose)
        t = np.asarray(estimate.t, dtype=np.float64).reshape(-1)[:3]
        sigma = (np.asarray(estimate.sigma, dtype=np.float64).reshape(-1)[:3]
                 if use_sigma and estimate.sigma is not None else None)
        return t, sigma, bool(estimate.ok[0])

    return measure


def needs_truth(method: Method | None) -> bool:
    """Whether the method reads the pair's ground truth (the ``oracle``)."""
    return isinstance(method, OracleMethod)


__all__ = ["NO_VISION", "VioError", "build_vision", "measure_with", "measurement_names", "needs_truth"]
