"""Is a predicted uncertainty honest? Scores of ``sigma (N, 3)`` against the translation errors
(``posenet_lab.evaluate``).

Errors are taken in the frame ``sigma`` is predicted in, camera 2's (the axes of ``t``). For a calibrated Gaussian,
68.3 % / 95.4 % of the errors lie within 1 / 2 sigma per axis; the calibration curve generalises it to every
coverage. Rejection compares two ways of dropping the least trustworthy predictions at the same rate: by the
predicted sigma (available in flight) and by the paper's moving-MAD score (which needs the ground truth).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy import stats

from .inliers import MAD_SCALE, moving_median_and_mad

AXES = ("x", "y", "z")
COVERAGES = np.linspace(0.05, 0.95, 19)


def interval_halfwidth(coverage: np.ndarray, sigma: np.ndarray, distribution: str) -> np.ndarray:
    """Half-width of the central interval holding ``coverage`` of a zero-mean variable of standard deviation sigma."""
    if distribution == "laplace":
        return -(sigma / math.sqrt(2.0)) * np.log1p(-coverage)
    return stats.norm.ppf(0.5 + coverage / 2) * sigma


def nll(residual: np.ndarray, sigma: np.ndarray, distribution: str) -> np.ndarray:
    """Per-element negative log-likelihood (the constant included)."""
    if distribution == "laplace":
        b = sigma / math.sqrt(2.0)
        return np.log(2 * b) + np.abs(residual) / b
    return np.log(sigma) + 0.5 * (residual / sigma) ** 2 + 0.5 * math.log(2 * math.pi)


def coverage(error: np.ndarray, sigma: np.ndarray, distribution: str) -> dict:
    """The NLL, the share of ``(N, 3)`` errors within 1 and 2 sigma per axis, and the calibration curve."""
    observed = [(np.abs(error) <= interval_halfwidth(p, sigma, distribution)).mean(axis=0).tolist() for p in COVERAGES]
    return {"nll": float(nll(error, sigma, distribution).sum(axis=1).mean()),
            "coverage_1sigma": (np.abs(error) <= sigma).mean(axis=0).tolist(),
            "coverage_2sigma": (np.abs(error) <= 2 * sigma).mean(axis=0).tolist(),
            "calibration": {"expected": COVERAGES.tolist(), "observed": observed}}


def mad_scores(epe: np.ndarray, truth: np.ndarray, window: int) -> np.ndarray:
    """Per pair, the largest over the axes of ``|e - moving median| / (1.4826 moving MAD)``: the paper's outlier test
    as a score (it rejects a pair when the score exceeds 3), each axis ordered by its ground truth."""
    score = np.zeros(len(epe))
    for k in range(epe.shape[1]):
        order = np.argsort(truth[:, k], kind="stable")
        median, mad = moving_median_and_mad(epe[order, k], window)
        axis_score = np.abs(epe[order, k] - median) / np.maximum(MAD_SCALE * mad, 1e-30)
        score[order] = np.maximum(score[order], axis_score)
    return score


def correlation(a: np.ndarray, b: np.ndarray, method: str) -> float | None:
    """Pearson's or Spearman's correlation; ``None`` when either side is constant (it is not defined)."""
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    return float((stats.pearsonr if method == "pearson" else stats.spearmanr)(a, b)[0])


def std_kept(epe: np.ndarray, keep: np.ndarray) -> list[float]:
    return epe[keep].std(axis=0, ddof=1).tolist() if keep.sum() > 1 else [0.0] * 3


def uncertainty_metrics(t_pred: np.ndarray, sigma: np.ndarray, t_true: np.ndarray, epe: np.ndarray,
                        truth_world: np.ndarray, distribution: str, window: int, mad_inliers: np.ndarray,
                        reject: float = 0.1) -> dict:
    """The scores of ``sigma`` (see the module's docstring).

    Args:
        t_pred, sigma, t_true: ``(N, 3)`` in camera 2's frame.
        epe, truth_world: ``(N, 3)`` the heading-free world errors and truths (the paper's EPE, for rejection).
        mad_inliers: ``(N,)`` the moving-MAD inlier mask of the evaluation (``window`` its window).
        reject: the share of the least confident predictions rejected.
    """
    error = t_pred - t_true
    speed = np.linalg.norm(t_true, axis=1)  # ‖t‖ = ‖v‖ Δt / d: the distance-scaled speed times the frame interval
    out: dict = {"distribution": distribution, "frame": "camera 2 (the axes of t)",
                 "sigma_mean": sigma.mean(axis=0).tolist(), "error_rms": np.sqrt(np.mean(error**2, axis=0)).tolist(),
                 **coverage(error, sigma, distribution)}
    out["coverage_expected_gaussian"] = [0.6827, 0.9545]
    out["corr_sigma_abs_error"] = {m: [correlation(sigma[:, k], np.abs(error[:, k]), m) for k in range(3)]
                                   for m in ("pearson", "spearman")}
    norm = np.linalg.norm(sigma, axis=1)
    out["corr_sigma_speed"] = {m: correlation(norm, speed, m) for m in ("pearson", "spearman")}
    n_reject = int(round(reject * len(epe)))
    by_sigma = np.ones(len(epe), bool)
    by_sigma[np.argsort(-norm, kind="stable")[:n_reject]] = False
    by_mad = np.ones(len(epe), bool)
    by_mad[np.argsort(-mad_scores(epe, truth_world, window), kind="stable")[:n_reject]] = False
    mad_rate = 1.0 - float(mad_inliers.mean())
    by_sigma_at_mad_rate = np.ones(len(epe), bool)
    by_sigma_at_mad_rate[np.argsort(-norm, kind="stable")[:int(round(mad_rate * len(epe)))]] = False
    out["rejection"] = {
        "rate": reject, "epe_std_all": std_kept(epe, np.ones(len(epe), bool)),
        "epe_std_sigma": std_kept(epe, by_sigma), "epe_std_moving_mad": std_kept(epe, by_mad),
        "epe_rmse_sigma": np.sqrt(np.mean(epe[by_sigma] ** 2, axis=0)).tolist(),
        "moving_mad_own_rate": mad_rate, "epe_std_moving_mad_own": std_kept(epe, mad_inliers),
        "epe_std_sigma_at_moving_mad_rate": std_kept(epe, by_sigma_at_mad_rate)}
    return out


def plot_calibration(path: Path, metrics: dict, title: str) -> Path:
    """Expected against observed coverage per axis (the diagonal is a calibrated sigma)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    expected = np.array(metrics["calibration"]["expected"])
    observed = np.array(metrics["calibration"]["observed"])
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot([0, 1], [0, 1], color="black", lw=1, label="calibrated")
    for k, axis in enumerate(AXES):
        ax.plot(expected, observed[:, k], marker="o", ms=3, label=f"t{axis}")
    ax.set_xlabel("expected coverage")
    ax.set_ylabel("observed coverage")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["coverage", "interval_halfwidth", "mad_scores", "nll", "plot_calibration", "uncertainty_metrics"]
