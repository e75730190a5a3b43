"""Feature-based baselines (OpenCV) with the paper's IMU-aided 2-point motion model."""

from .baseline import Estimate, FeatureBaseline
from .features import available

__all__ = ["Estimate", "FeatureBaseline", "available"]
