"""The paper's Fig. "blurError": error norm against exposure or against ‖v‖/d, per method, with linear fits,
local standard deviations and inlier rates; plus error distributions and predictions against ground truth."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import torch

from posenet_lab.metrics import epe_world
from posenet_lab.metrics.inliers import inlier_mask


def _local_std(x: np.ndarray, y: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(x)
    xs, ys = x[order], y[order]
    half = max(1, window // 2)
    std = np.array([ys[max(0, i - half): i + half + 1].std() for i in range(len(ys))])
    return xs, std


def _sweep_axis(root: Path, index: np.ndarray) -> tuple[str, np.ndarray] | None:
    import zarr

    group = zarr.open_group(str(root), mode="r")
    name = str(group.attrs.get("config", {}).get("data_gen", {}).get("name", ""))
    if name == "blur_sweep":
        return "exposure (ms)", 1000 * np.asarray(group["exposure_s"][:])[index]
    if name == "disparity_sweep":
        return "‖v‖/d (1/s)", np.linalg.norm(np.asarray(group["velocity_heading"][:])[index], axis=1)
    return None


def sweep_plots(root: Path, arrays: dict, methods: dict, out: Path, window: int) -> list[Path]:
    """Write the PNG files into ``out``; returns their paths."""
    truth = torch.as_tensor(arrays["homo8_true"])
    errors = {m: epe_world(torch.as_tensor(t, dtype=torch.float64), truth).numpy() for m, (t, _, _) in methods.items()}
    truth_world = -epe_world(torch.zeros(len(truth), 3, dtype=torch.float64), truth).numpy()
    written = []
    axis = _sweep_axis(Path(root), arrays["index"])
    if axis is not None:
        label, x = axis
        fig, ax = plt.subplots(figsize=(8, 5))
        for method, error in errors.items():
            inliers = inlier_mask(error, truth_world, window)
            norm = np.linalg.norm(error, axis=1)
            xi, yi = x[inliers], norm[inliers]
            ax.scatter(xi, yi, s=2, alpha=0.2)
            if len(xi) > 1:
                slope, intercept = np.polyfit(xi, yi, 1)
                grid = np.linspace(xi.min(), xi.max(), 50)
                line = ax.plot(grid, slope * grid + intercept,
                               label=f"{method}: inliers {inliers.mean():.1%}, fit {slope:.2e}·x + {intercept:.2e}")
                xs, std = _local_std(xi, yi, max(2, int(0.1 * len(xi))))
                fit = slope * xs + intercept
                ax.fill_between(xs, fit - std, fit + std, alpha=0.15, color=line[0].get_color())
        ax.set_xlabel(label)
        ax.set_ylabel("‖EPE‖ (distance-scaled)")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
        ax.set_title("error norm on inliers, linear fits ± local std (window 10 % of inliers)")
        path = out / ("error_vs_exposure.png" if label.startswith("exposure") else "error_vs_speed.png")
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    for method, error in errors.items():
        if method == "zero":
            continue
        fig, axes = plt.subplots(2, 3, figsize=(12, 7))
        inliers = inlier_mask(error, truth_world, window)
        for k, name in enumerate("xyz"):
            e = error[inliers, k]
            ax = axes[0, k]
            ax.hist(e, bins=80, density=True, alpha=0.6)
            mu, sigma = e.mean(), e.std()
            grid = np.linspace(e.min(), e.max(), 200)
            ax.plot(grid, np.exp(-0.5 * ((grid - mu) / max(sigma, 1e-12)) ** 2)
                    / (max(sigma, 1e-12) * np.sqrt(2 * np.pi)))
            ax.set_title(f"EPE {name} on inliers ({inliers.mean():.0%}): normal fit μ={mu:.1e}, σ={sigma:.1e}",
                         fontsize=8)
            ax = axes[1, k]
            ax.scatter(truth_world[:, k], truth_world[:, k] + error[:, k], s=2, alpha=0.3)
            ax.set_xlabel(f"true t_{name} (world)")
            ax.set_ylabel(f"predicted t_{name}")
        fig.suptitle(method)
        fig.tight_layout()
        path = out / f"errors_{method}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
