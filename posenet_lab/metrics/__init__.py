"""Evaluation metrics shared by training validation and ``posenet_lab.evaluate``."""

from .epe import AXES, epe_summary, epe_world, heading_free_world_R_cam2, mean_axis_rmse

__all__ = ["AXES", "epe_summary", "epe_world", "heading_free_world_R_cam2", "mean_axis_rmse"]
