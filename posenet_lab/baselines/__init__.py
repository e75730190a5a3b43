"""Feature-based baselines (OpenCV) with the paper's IMU-aided 2-point motion model.

The baselines are the entries of :data:`~posenet_lab.baselines.features.MATCHERS`, registered by the modules of
:mod:`posenet_lab.baselines.matchers` (all imported here); :func:`available` lists those usable on this machine.
"""

from posenet_lab.registry import import_submodules

from .baseline import Estimate, FeatureBaseline
from .features import MATCHERS, Matcher, Matches, available

import_submodules(f"{__name__}.matchers")

__all__ = ["MATCHERS", "Estimate", "FeatureBaseline", "Matcher", "Matches", "available"]
