"""The paper's network family (section III), built from configs: ``hydra.utils.instantiate(cfg.model)``.

- :class:`PoseNet`: cascaded ICSTN blocks (plain, image pyramid, feature pyramid extractor, shared weights,
  prior pose) predicting the distance-scaled translation.
- :class:`TiltNet`: one deep block predicting camera 1's roll and pitch (paper Table IV).
"""

from .cascade_io import CascadeOutput
from .errors import ModelConfigError
from .posenet import PoseNet
from .receptive_field import receptive_field
from .tiltnet import TiltNet

__all__ = ["CascadeOutput", "ModelConfigError", "PoseNet", "TiltNet", "receptive_field"]
