"""The paper's local outlier rejection: MATLAB ``isoutlier(x, 'movmedian', k)`` along the ground truth.

For each axis the errors are sorted by their ground truth; an error is an outlier when it lies more than three
scaled MADs (``1.4826 * median(|w - median(w)|)`` over its window ``w``) from its window's median. Windows are
centred (for even ``k``: ``k/2`` elements before and ``k/2 - 1`` after) and truncated at the ends, as MATLAB's
moving statistics. A prediction is an outlier when any axis rejects it.
"""

from __future__ import annotations

import numpy as np

MAD_SCALE = 1.482602218505602  # -1 / (sqrt(2) * erfcinv(3 / 2)): the MAD of a normal distribution -> its std
THRESHOLD = 3.0


def window_bounds(n: int, window: int) -> tuple[np.ndarray, np.ndarray]:
    """``start, stop`` (exclusive) of the centred, truncated window of every index of ``range(n)``."""
    if window < 1:
        raise ValueError(f"the moving window must hold at least one element, got {window}")
    before = window // 2 if window % 2 == 0 else (window - 1) // 2
    after = window - 1 - before
    index = np.arange(n)
    return np.maximum(index - before, 0), np.minimum(index + after + 1, n)


def moving_median_and_mad(x: np.ndarray, window: int, block: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Moving median and moving (unscaled) median absolute deviation of a 1-d array, windows as MATLAB's."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    starts, stops = window_bounds(n, window)
    median, mad = np.empty(n), np.empty(n)
    width = int(min(window, n))
    padded = np.concatenate([np.full(width, np.nan), x, np.full(width, np.nan)])
    for first in range(0, n, block):
        rows = np.arange(first, min(first + block, n))
        # A window never holds more than `width` elements; NaN pads what lies outside [start, stop).
        offsets = starts[rows][:, None] + np.arange(width)[None, :]
        values = padded[offsets + width]
        values[offsets >= stops[rows][:, None]] = np.nan
        med = np.nanmedian(values, axis=1)
        median[rows] = med
        mad[rows] = np.nanmedian(np.abs(values - med[:, None]), axis=1)
    return median, mad


def isoutlier_movmedian(x: np.ndarray, window: int, threshold: float = THRESHOLD) -> np.ndarray:
    """``isoutlier(x, 'movmedian', window)``: boolean mask of the outliers of the 1-d array ``x``."""
    median, mad = moving_median_and_mad(x, window)
    return np.abs(np.asarray(x, dtype=np.float64) - median) > threshold * MAD_SCALE * mad


def inlier_mask(errors: np.ndarray, truth: np.ndarray, window: int = 1000) -> np.ndarray:
    """``(N, D)`` errors and ground truths -> ``(N,)`` True where no axis rejects the prediction.

    Per axis the errors are ordered by that axis's ground truth before the moving window is applied.
    """
    errors, truth = np.asarray(errors, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    if errors.shape != truth.shape or errors.ndim != 2:
        raise ValueError(f"errors {errors.shape} and truth {truth.shape} must both be (N, D)")
    outlier = np.zeros(len(errors), dtype=bool)
    for axis in range(errors.shape[1]):
        order = np.argsort(truth[:, axis], kind="stable")
        outlier[order] |= isoutlier_movmedian(errors[order, axis], window)
    return ~outlier
