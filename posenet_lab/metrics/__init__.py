"""Metrics shared by training validation, ``evaluate`` (pairs: :mod:`.epe`, :mod:`.evaluation`), ``fly`` and the VIO
(flights and tracks: :mod:`.velocity`, the one ground-truth ``v/d`` and its per-axis RMSE)."""

from .epe import AXES, epe_summary, epe_world, heading_free_world_R_cam2, mean_axis_rmse
from .velocity import AxisRMSE, velocity_over_distance_truth

__all__ = ["AXES", "AxisRMSE", "epe_summary", "epe_world", "heading_free_world_R_cam2", "mean_axis_rmse",
           "velocity_over_distance_truth"]
