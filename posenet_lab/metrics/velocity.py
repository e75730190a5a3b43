"""The paper's flight quantity, the distance-scaled velocity ``v/d`` (Table V), and the per-axis RMSE that scores it,
shared by the flight evaluation (a network pair after pair) and the VIO (the filter's estimate).

:func:`velocity_over_distance_truth` is the one place the ground truth ``v/d`` is computed. :class:`AxisRMSE` is a
metric object in the shape of ``evo``'s: it is fed estimates and references (``process_data``) and gives named
statistics (``get_all_statistics``).
"""

from __future__ import annotations

import numpy as np

AXES = ("x", "y", "z")


def velocity_over_distance_truth(centres_from: np.ndarray, centres_to: np.ndarray, dt: np.ndarray,
                                 height_from: np.ndarray) -> np.ndarray:
    """The camera's mean world velocity over each interval over its height at the start (1/s).

    Args:
        centres_from, centres_to: ``(P, 3)`` camera centres (world, metres) at the start and end of each interval.
        dt: ``(P,)`` the intervals (seconds).
        height_from: ``(P,)`` the camera's height above the floor at the start (metres).

    Returns:
        ``(P, 3)`` ``(C_to - C_from) / (dt d_from)``.

    Example:
        >>> velocity_over_distance_truth(np.zeros((1, 3)), np.array([[0.1, 0.0, 0.0]]), np.array([0.05]),
        ...                              np.array([2.0])).tolist()
        [[1.0, 0.0, 0.0]]
    """
    return (centres_to - centres_from) / (dt * height_from)[:, None]


class AxisRMSE:
    """Root mean square error per axis of ``(N, 3)`` estimates against references, and its mean over the axes.

    Args:
        name: the statistic's name in :meth:`get_all_statistics` (``rmse_<name>_x``, ..., ``rmse_<name>``).

    Example:
        >>> metric = AxisRMSE("v_over_d")
        >>> metric.process_data(np.array([[1.0, 0.0, 2.0]]), np.array([[0.0, 0.0, 0.0]]))
        >>> metric.get_all_statistics()
        {'rmse_v_over_d_x': 1.0, 'rmse_v_over_d_y': 0.0, 'rmse_v_over_d_z': 2.0, 'rmse_v_over_d': 1.0}
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.error: np.ndarray | None = None

    def process_data(self, estimate: np.ndarray, reference: np.ndarray) -> None:
        """Feed ``(N, 3)`` estimates and their references."""
        if estimate.shape != reference.shape:
            raise ValueError(f"{self.name}: estimates {estimate.shape} and references {reference.shape} differ")
        self.error = estimate - reference

    def per_axis(self) -> np.ndarray:
        """``(3,)`` the RMSE of each axis."""
        if self.error is None:
            raise ValueError(f"{self.name}: no data (call process_data first)")
        return np.sqrt(np.mean(self.error**2, axis=0))

    def get_all_statistics(self) -> dict[str, float]:
        rmse = self.per_axis()
        out = {f"rmse_{self.name}_{axis}": float(r) for axis, r in zip(AXES, rmse)}
        out[f"rmse_{self.name}"] = float(rmse.mean())
        return out


__all__ = ["AXES", "AxisRMSE", "velocity_over_distance_truth"]
