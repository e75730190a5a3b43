"""Networks along flights: attitude sources, the pair-after-pair runner, its metrics (paper Tables V and VI)."""

from .attitude import ATTITUDE_SOURCES, AttitudeEstimate, build_attitude, tilt_error_deg
from .replay import flight_metrics, pair_truth, run_flight

__all__ = ["ATTITUDE_SOURCES", "AttitudeEstimate", "build_attitude", "flight_metrics", "pair_truth",
           "run_flight", "tilt_error_deg"]
