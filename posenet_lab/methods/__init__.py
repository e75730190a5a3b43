"""Every estimator of a pair's translation behind one interface: ``METHODS.get(name)(settings).estimate(pair, pose)``.

- :mod:`.base`: :class:`Pair`, :class:`Estimate`, the :class:`Method` protocol, :class:`MethodSettings` and the
  :data:`METHODS` registry;
- :mod:`.network`: the trained network in each backend (:data:`BACKENDS`);
- :mod:`.features`: every feature baseline of :mod:`posenet_lab.baselines` (one method per registered matcher);
- :mod:`.reference`: ``zero`` and the ground-truth ``oracle``;
- :mod:`.prior`: the translation prior of the input pose (:class:`Prior`).

``evaluate``, ``fly`` and ``vio`` take their methods from here, so a method added here (or a matcher added to
``posenet_lab/baselines/matchers/``) appears in all three.
"""

from .base import METHODS, Estimate, Method, MethodError, MethodSettings, Pair, build_method, camera_of, method_names
from .network import BACKENDS, NetworkMethod, load_translation_network, network_camera  # isort: split
from .reference import OracleMethod, ZeroMethod  # isort: split
from .feature_based import FeatureMethod, feature_baseline  # the registry's order: network, zero, oracle, features
from .prior import Prior


def available() -> list[str]:
    """The methods usable on this machine.

    Returns:
        their names, in the registry's order (network, zero, oracle, then the feature baselines OpenCV has here).

    Example:
        >>> available()[:3]
        ['network', 'zero', 'oracle']
    """
    return METHODS.available()


__all__ = ["BACKENDS", "METHODS", "Estimate", "FeatureMethod", "Method", "MethodError", "MethodSettings",
           "NetworkMethod", "OracleMethod", "Pair", "Prior", "ZeroMethod", "available", "build_method", "camera_of",
           "feature_baseline", "load_translation_network", "method_names", "network_camera"]
