"""Metrics shared by training validation, ``evaluate``, ``fly`` and the VIO, as metric objects in the shape of
``evo``'s (fed with ``process_data``, read with ``get_all_statistics``): pairs (:mod:`.pair_epe`: :class:`PairEPE`,
:class:`Throughput`, over :mod:`.epe`, :mod:`.inliers` and :mod:`.error_budget`), flights and tracks
(:mod:`.velocity`: the one ground-truth ``v/d`` and :class:`AxisRMSE`)."""

from .epe import AXES, epe_summary, epe_world, heading_free_world_R_cam2, mean_axis_rmse
from .pair_epe import PairEPE, Throughput
from .velocity import AxisRMSE, velocity_over_distance_truth

__all__ = ["AXES", "AxisRMSE", "PairEPE", "Throughput", "epe_summary", "epe_world", "heading_free_world_R_cam2",
           "mean_axis_rmse", "velocity_over_distance_truth"]
