"""The CNN-based VIO (the paper's "CNN-based VIO for Real-Time Feedback Control"): an EKF over the body velocity and
height with the quadrotor's linear drag model, updated by the accelerometer, a range finder and a network's
distance-scaled translation whose prior comes from the filter's own state.

- :mod:`.model`: process and measurement models with analytic Jacobians;
- :mod:`.filter`: the EKF (``filterpy``) with gated updates;
- :mod:`.measurements`: the vision measurements: any method of :mod:`posenet_lab.methods`, or ``none``;
- :mod:`.estimator`: the filter along a recorded sequence; :mod:`.metrics`: its scores (``evo``) and files;
- :mod:`.drag`: identifying the drag coefficient; :mod:`.closed_loop`: flying a simulated quadrotor on the VIO.

``python -m posenet_lab.vio`` runs :mod:`.run`.
"""

from .estimator import VioSettings, VioTrack, run_estimator
from .filter import DragVIO, NoiseSettings
from .measurements import VioError
from .model import DragModel, PairGeometry

__all__ = ["DragModel", "DragVIO", "NoiseSettings", "PairGeometry", "VioError", "VioSettings",
           "VioTrack", "run_estimator"]
