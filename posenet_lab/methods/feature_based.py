"""Every feature baseline of :mod:`posenet_lab.baselines` as a method: detect, match, spread, then the IMU-aided
2-point RANSAC on the plane-induced homography (the paper's baselines).

Each matcher registered in :data:`~posenet_lab.baselines.MATCHERS` (one module in
``posenet_lab/baselines/matchers/``) becomes a method of the same name here, with the shared feature settings of
:class:`~posenet_lab.methods.base.MethodSettings`; nothing else names the baselines.
"""

from __future__ import annotations

import numpy as np
import torch

from posenet_lab.baselines import MATCHERS, FeatureBaseline

from .base import METHODS, Estimate, MethodSettings, Pair


def feature_baseline(name: str, settings: MethodSettings) -> FeatureBaseline:
    """The one place a feature baseline is built from the settings.

    Args:
        name: a registered matcher (:data:`~posenet_lab.baselines.MATCHERS`): ``sift``, ``orb``...
        settings: ``equalize``, ``max_matches``, ``ransac_*`` and ``seed`` are used.

    Returns:
        the :class:`~posenet_lab.baselines.FeatureBaseline`.

    Example:
        >>> baseline = feature_baseline("orb", MethodSettings(max_matches=30))
        >>> baseline.name, baseline.max_matches
        ('orb', 30)
    """
    return FeatureBaseline(name, settings.equalize, settings.max_matches, settings.ransac_threshold_px,
                           settings.ransac_iterations, settings.seed)


class FeatureMethod:
    """A feature baseline, pair after pair of the batch (``ok`` false, ``t`` zero, with fewer than 2 inliers).

    Args:
        name: a registered matcher (:data:`~posenet_lab.baselines.MATCHERS`), also the method's name.
        settings: the shared feature settings (:func:`feature_baseline`).

    Example:
        >>> import numpy as np, torch
        >>> from posenet_lab.methods import MethodSettings, Pair
        >>> method = FeatureMethod("orb", MethodSettings())
        >>> flat = np.full((224, 320), 100, np.uint8)   # no texture: no features
        >>> method.estimate(Pair.from_u8(flat, flat, np.eye(3)), torch.zeros(1, 8)).ok
        array([False])
    """

    camera = None

    def __init__(self, name: str, settings: MethodSettings) -> None:
        self.name = name
        self.baseline = feature_baseline(name, settings)
        self.provenance = {}

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        """The baseline on each pair of the batch (the uint8 frames; tilt and rotation of ``pose (B, 8)``).

        Returns:
            the :class:`~posenet_lab.methods.Estimate`: ``t (B, 3)``, ``sigma`` ``None``, ``ok (B,)``.
        """
        img1, img2 = pair.img1_u8, pair.img2_u8
        poses = pose.double().numpy()
        results = [self.baseline.estimate(img1[i], img2[i], poses[i], pair.K) for i in range(len(pair))]
        t = np.stack([r.t_cam2 for r in results]).astype(np.float64)
        return Estimate(t, None, np.array([r.ok for r in results], dtype=bool))


def _register(name: str) -> None:
    METHODS.add(name, lambda settings: FeatureMethod(name, settings),
                available=lambda: name in MATCHERS,
                absent_reason=MATCHERS.absent_reason(name))


for _name in MATCHERS.names():
    _register(_name)

__all__ = ["FeatureMethod", "feature_baseline"]
