"""Recalibrate a network's predicted sigma on held-out pairs: ``python -m posenet_lab.calibrate run=RUN_DIR``.

A likelihood-trained sigma ranks the pairs (it grows with the error) but is not calibrated when the errors are
heavy-tailed: the Gaussian NLL sets it near each region's RMS, which a few outliers dominate, so the bulk of the
errors lies well inside one sigma. Recalibration (Kuleshov et al., "Accurate uncertainties for deep learning using
calibrated regression", ICML 2018; Levi et al., "Evaluating and calibrating uncertainty prediction in regression
tasks", Sensors 2022) keeps the ranking and fixes the size: per axis, the pairs are cut into equal-count bins of
the predicted log-scale, each bin's new sigma is the quantile of its ``|error|`` that one standard deviation of the
head's distribution covers (68.3 % for a Gaussian), the bins are made monotone (isotonic regression) and joined by
a piecewise-linear map of the log-scale, with slope 1 beyond the outer bins. The map lives in the head's buffers
(:mod:`posenet_lab.models.uncertainty`), so every export carries it.

Writes ``RUN_DIR/checkpoints/calibrated.ckpt`` (``ckpt=calibrated`` in evaluate, fly, vio and export), and
``RUN_DIR/calibration/``: ``metrics.json`` (the map, the coverage before and after on the fitting pairs, provenance),
``before.png`` / ``after.png`` (calibration curves) and ``export/`` (the calibrated network's ONNX, torch.export and
TorchScript). The source checkpoint is not changed. Fit on the validation split (the default), never on the pairs
the calibration is judged on.
"""

from __future__ import annotations

import json
import logging
import math
import os
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig
from scipy.optimize import isotonic_regression
from torch.utils.data import DataLoader, Subset

from posenet_lab.cli import reports_errors
from posenet_lab.data import PairDataset
from posenet_lab.geometry import homo8_translation, without_prior
from posenet_lab.metrics.uncertainty import coverage, plot_calibration
from posenet_lab.models.deploy import as_arrays
from posenet_lab.models.uncertainty import CALIBRATION_KNOTS, LOG_SCALE_MAX, LOG_SCALE_MIN
from posenet_lab.runs import (
    CALIBRATED_CHECKPOINT,
    export_network,
    find_checkpoint,
    load_checkpoint,
    load_network,
    resolve_run,
    run_config,
)

log = logging.getLogger(__name__)

BINS = CALIBRATION_KNOTS - 2  # the two outer knots are the ends of the head's range
MIN_PAIRS_PER_BIN = 20
KNOT_GAP = 1e-3  # the smallest step between knots (log-scale): equal bin medians are pulled apart by it


class CalibrationError(ValueError):
    """A run or data set that cannot be calibrated (no uncertainty head, too few pairs, an existing output)."""


def fit_axis(log_scale: np.ndarray, abs_error: np.ndarray, coverage: float, std_per_scale: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """One axis's map: knots and values ``(CALIBRATION_KNOTS,)`` in log-scale, from ``(N,)`` raw log-scales and
    absolute errors. ``coverage``: the share of the errors that one standard deviation should hold."""
    order = np.argsort(log_scale, kind="stable")
    groups = np.array_split(order, BINS)
    x = np.array([np.median(log_scale[g]) for g in groups])
    tiny = math.exp(LOG_SCALE_MIN) * std_per_scale
    y = np.log(np.maximum([np.quantile(abs_error[g], coverage) for g in groups], tiny) / std_per_scale)
    y = isotonic_regression(y, weights=np.array([len(g) for g in groups], float)).x
    x = np.clip(x, LOG_SCALE_MIN + KNOT_GAP, LOG_SCALE_MAX - BINS * KNOT_GAP - KNOT_GAP)
    for i in range(1, BINS):
        x[i] = max(x[i], x[i - 1] + KNOT_GAP)
    knots = np.concatenate([[LOG_SCALE_MIN], x, [LOG_SCALE_MAX]])
    values = np.concatenate([[y[0] + LOG_SCALE_MIN - x[0]], y, [y[-1] + LOG_SCALE_MAX - x[-1]]])
    return knots, values


def fit_map(log_scale: np.ndarray, abs_error: np.ndarray, coverage: float, std_per_scale: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """``(N, 3)`` raw log-scales and absolute errors -> knots and values ``(3, CALIBRATION_KNOTS)``."""
    fitted = [fit_axis(log_scale[:, k], abs_error[:, k], coverage, std_per_scale) for k in range(3)]
    return np.stack([f[0] for f in fitted]), np.stack([f[1] for f in fitted])


def coverage_summary(error: np.ndarray, sigma: np.ndarray, distribution: str) -> dict:
    """The evaluation's coverage scores (:func:`posenet_lab.metrics.uncertainty.coverage`) and the median sigma."""
    return {**coverage(error, sigma, distribution), "sigma_median": np.median(sigma, axis=0).tolist()}


def predict(net, dataset, limit: int | None, batch_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, log_scale, t_true)`` ``(N, 3)`` each over the first ``limit`` pairs, with the head's raw log-scale; the
    network is given the attitude and no prior, as ``posenet_lab.evaluate`` does by default."""
    indices = list(range(min(limit or len(dataset), len(dataset))))
    head = net.scale_head
    captured = []
    hook = head.register_forward_hook(lambda module, inputs, output: captured.append(output.detach()))
    t, truth = [], []
    try:
        with torch.inference_mode():
            for batch in DataLoader(Subset(dataset, indices), batch_size=batch_size, shuffle=False):
                t.append(as_arrays(net(batch["img1"], batch["img2"], without_prior(batch["homo8"]).float()))[0])
                truth.append(homo8_translation(batch["homo8"].double()).numpy())
    finally:
        hook.remove()
    return np.concatenate(t).astype(np.float64), torch.cat(captured).double().numpy(), np.concatenate(truth)


def calibrate(cfg: DictConfig) -> dict:
    """Fit the map, write the calibrated checkpoint, its export and ``calibration/``; returns ``metrics.json``."""
    run_dir, source, out_ckpt, out_dir, net, dataset = checked_inputs(cfg)
    head = net.scale_head
    head.set_calibration(None, None)  # fit from the raw log-scale
    t, log_scale, t_true = predict(net, dataset, cfg.data.limit, int(cfg.batch_size))
    if len(t) < BINS * MIN_PAIRS_PER_BIN:
        raise CalibrationError(f"data.root={str(dataset.root)!r}: {len(t)} pair(s) are too few to calibrate sigma in "
                               f"{BINS} bins (at least {BINS * MIN_PAIRS_PER_BIN}; data.limit={cfg.data.limit})")
    error = t - t_true
    knots, values = fit_map(log_scale, np.abs(error), head.coverage_1std, head.std_per_scale)
    before = coverage_summary(error, np.exp(log_scale) * head.std_per_scale, head.distribution)
    head.set_calibration(torch.as_tensor(knots), torch.as_tensor(values))
    with torch.no_grad():
        sigma_after = head.sigma(torch.as_tensor(log_scale, dtype=torch.float32)).double().numpy()
    after = coverage_summary(error, sigma_after, head.distribution)

    root = Path(dataset.root)
    provenance = {"run": str(run_dir), "source_checkpoint": str(source), "data": str(root), "pairs": len(t),
                  "distribution": head.distribution, "coverage_of_one_sigma": head.coverage_1std, "bins": BINS,
                  "method": "per-axis isotonic quantile recalibration of the log-scale (posenet_lab.calibrate)"}
    out_dir.mkdir(parents=True, exist_ok=True)
    write_checkpoint(source, head, provenance, out_ckpt)
    results = dict(provenance, checkpoint=str(out_ckpt),
                   map={"sigma_in": (np.exp(knots) * head.std_per_scale).tolist(),
                        "sigma_out": (np.exp(values) * head.std_per_scale).tolist()},
                   before=before, after=after, note="coverage on the fitting pairs (in-sample); judge the "
                   "calibration on other pairs with python -m posenet_lab.evaluate ckpt=calibrated")
    for name, summary in (("before", before), ("after", after)):
        summary["plot"] = str(plot_calibration(out_dir / f"{name}.png", summary,
                                               f"{root.name}: sigma {name} recalibration"))
    if cfg.export:
        results["export"] = export_network(net, out_dir / "export", out_ckpt)
    (out_dir / "metrics.json").write_text(json.dumps(results, indent=2) + "\n")
    print_summary(out_ckpt, before, after, len(t), root)
    return results


def checked_inputs(cfg: DictConfig) -> tuple[Path, Path, Path, Path, torch.nn.Module, PairDataset]:
    """The run, its source checkpoint, where the calibrated checkpoint and ``calibration/`` go, the network (with
    an uncertainty head) and the fitting pairs, each checked before any prediction."""
    run_dir = resolve_run(cfg.run)
    run_cfg = run_config(run_dir)
    source = find_checkpoint(run_dir, str(cfg.ckpt))
    if source.name == CALIBRATED_CHECKPOINT:
        raise CalibrationError(f"ckpt={cfg.ckpt!r}: calibrate the checkpoint the calibrated one came from "
                               "(best, last or its path)")
    out_ckpt = run_dir / "checkpoints" / CALIBRATED_CHECKPOINT
    out_dir = run_dir / "calibration"
    if not cfg.overwrite and (out_ckpt.exists() or out_dir.exists()):
        raise CalibrationError(f"{str(out_ckpt)!r} or {str(out_dir)!r} exists already: pass overwrite=true to "
                               "replace them")
    net, _ = load_network(run_dir, str(source))
    if getattr(net, "scale_head", None) is None:
        raise CalibrationError(f"run={str(run_dir)!r}: model {run_cfg.model.get('name')!r} has no uncertainty head "
                               "(model.uncertainty=none): there is no sigma to calibrate")
    root = Path(cfg.data.root) if cfg.data.root else Path(run_cfg.data.root) / "val"
    target = cfg.data.target or run_cfg.data.get("target", "mid")
    dataset = PairDataset(root, cfg.data.format, target, bool(cfg.data.skip_incomplete))
    if tuple(dataset.image_hw) != tuple(net.image_hw):
        raise CalibrationError(f"data.root={str(root)!r} has images of {dataset.image_hw[0]}x{dataset.image_hw[1]} "
                               f"but the run's model takes {net.image_hw[0]}x{net.image_hw[1]}")
    return run_dir, source, out_ckpt, out_dir, net, dataset


def write_checkpoint(source: Path, head, provenance: dict, out_ckpt: Path) -> None:
    """The source checkpoint with the head's map and the provenance, written whole or not at all."""
    checkpoint = load_checkpoint(source)
    state = checkpoint["state_dict"]
    state["net.scale_head.calibration_knots"] = head.calibration_knots.clone()
    state["net.scale_head.calibration_values"] = head.calibration_values.clone()
    checkpoint["sigma_calibration"] = provenance
    partial = out_ckpt.with_name(f".{out_ckpt.name}.partial")
    torch.save(checkpoint, partial)
    os.replace(partial, out_ckpt)  # a reader never sees half a checkpoint


def print_summary(out_ckpt: Path, before: dict, after: dict, pairs: int, root: Path) -> None:
    """``CALIBRATED`` and the coverage before and after."""
    print(f"CALIBRATED {out_ckpt}")
    for name, summary in (("before", before), ("after", after)):
        print(f"  {name:6s} coverage 1 sigma {np.round(summary['coverage_1sigma'], 3).tolist()}, 2 sigma "
              f"{np.round(summary['coverage_2sigma'], 3).tolist()} on {pairs} pairs of {root}")


@hydra.main(version_base="1.3", config_path="../conf", config_name="calibrate")
@reports_errors
def main(cfg: DictConfig) -> None:
    calibrate(cfg)


if __name__ == "__main__":
    main()
