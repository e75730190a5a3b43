"""What validation and test measure for each network output (``net.output_names``), chosen by name.

A network declares its outputs; every output with an entry in :data:`OUTPUT_METRICS` is measured. A new output
(e.g. a predicted uncertainty) adds one class here, registered under its name; the LightningModule does not
change. Every metric accumulates per batch and returns its epoch's numbers as ``{stage}/<name>``; one of them
gives ``{stage}/epe``, the number the best checkpoint is chosen by.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import Tensor

from posenet_lab.geometry import homo8_tilt, homo8_translation
from posenet_lab.losses import TrainingBatch
from posenet_lab.metrics import epe_summary, epe_world
from posenet_lab.metrics.error_budget import error_budget
from posenet_lab.models import CascadeOutput
from posenet_lab.registry import Registry

from .figures import error_panel

Gather = Callable[[list[Tensor]], Tensor]

OUTPUT_METRICS: Registry[type[OutputMetrics]] = Registry("validation metric", setting="net.output_names")

# {stage}/t_spread below this: the network gives nearly one translation for every pair. Measured on cpu_fast's
# network and validation set (docs/measurements.md, 2026-12-23): 0.0005-0.0017 after it collapsed at batch 64 with
# lr 2e-3 ramped over 63 steps, 0.03-0.04 at initialisation, 0.8-0.96 trained.
COLLAPSED_SPREAD = 0.005


class OutputMetrics:
    """Accumulates one output's errors over an epoch.

    Class attribute ``needs_warps``: the metric reads the warped images (``net.cascade(..., return_warps=True)``).
    """

    needs_warps = False

    def __init__(self) -> None:
        self.rows: dict[str, list[Tensor]] = {}

    def add(self, key: str, value: Tensor) -> None:
        self.rows.setdefault(key, []).append(value.detach().float().cpu())

    def update(self, batch: TrainingBatch, out: CascadeOutput) -> None:
        raise NotImplementedError

    def compute(self, stage: str, gather: Gather) -> dict[str, float]:
        raise NotImplementedError

    def figure(self, batch: TrainingBatch, out: CascadeOutput) -> np.ndarray | None:
        """A picture of the first pair for dashboards, or ``None``."""
        return None

    def diagnose(self, stage: str, metrics: dict[str, float]) -> list[str]:
        """Warnings a researcher should see in the log about this epoch's numbers (``metrics``: :meth:`compute`'s)."""
        return []

    def reset(self) -> None:
        self.rows.clear()


@OUTPUT_METRICS.register("t")
class TranslationMetrics(OutputMetrics):
    """World-frame end-point errors (the paper's), the same for predicting zero, the mean photometric error over
    valid pixels before the cascade (derotated) and after the prediction, and ``t_spread``: the predicted
    translations' standard deviation over the pairs divided by the labels', averaged over x, y, z (about 1 for a
    good network, near 0 for one that has collapsed to a single answer, whose val/epe then sits at zero's)."""

    needs_warps = True

    def update(self, batch: TrainingBatch, out: CascadeOutput) -> None:
        t, t_true = out.final("t"), homo8_translation(batch.homo8_true)
        self.add("t", t)
        self.add("t_true", t_true)
        self.add("epe", epe_world(t, batch.homo8_true))
        self.add("zero", epe_world(torch.zeros_like(t_true), batch.homo8_true))
        errors = [((w - batch.img1).abs() * v).flatten(1).sum(1) / v.flatten(1).sum(1).clamp_min(1)
                  for w, v in ((out.img2_warped[0], out.valid[0]), (out.img2_warped[-1], out.valid[-1]))]
        self.add("photometric", torch.stack(errors, dim=1))

    def compute(self, stage: str, gather: Gather) -> dict[str, float]:
        epe = gather(self.rows["epe"])
        metrics = {f"{stage}/{k}": v for k, v in epe_summary(epe).items()}
        # val/epe is a mean of RMSEs, which a few pairs can make (posenet_lab/metrics/error_budget.py): beside it,
        # the worst 1 % of pairs' share of the squared error and the same number without them.
        budget = error_budget(epe.numpy())
        metrics[f"{stage}/epe_worst_share"] = budget["worst_share"]
        metrics[f"{stage}/epe_without_worst"] = budget["epe_without_worst"]
        metrics[f"{stage}/zero_epe"] = epe_summary(gather(self.rows["zero"]))["epe"]
        before, after = gather(self.rows["photometric"]).mean(dim=0).tolist()
        metrics[f"{stage}/photometric_derotated"] = before
        metrics[f"{stage}/photometric"] = after
        t, t_true = gather(self.rows["t"]), gather(self.rows["t_true"])
        if len(t) > 1 and bool((t_true.std(dim=0) > 0).all()):
            metrics[f"{stage}/t_spread"] = float((t.std(dim=0) / t_true.std(dim=0)).mean())
        return metrics

    def diagnose(self, stage: str, metrics: dict[str, float]) -> list[str]:
        spread = metrics.get(f"{stage}/t_spread")
        if spread is None or spread >= COLLAPSED_SPREAD:
            return []
        return [f"{stage}/t_spread is {spread:.2g}: the network predicts nearly the same translation for every pair "
                f"({stage}/epe {metrics[f'{stage}/epe']:.4g} against {metrics[f'{stage}/zero_epe']:.4g} for "
                "predicting zero). It has most likely collapsed, as too high a learning rate at the start of a run "
                "makes it do (the collapsed runs measured did not recover): lower optimizer.lr or lengthen "
                "optimizer.warmup_pairs (docs/measurements.md, 2026-12-23)"]

    def figure(self, batch: TrainingBatch, out: CascadeOutput) -> np.ndarray | None:
        return error_panel(batch.img1[0].float(), out.img2_warped[0][0].float(), out.img2_warped[-1][0].float(),
                           out.valid[0][0].float(), out.valid[-1][0].float())


@OUTPUT_METRICS.register("tilt")
class TiltMetrics(OutputMetrics):
    """Roll and pitch errors (paper Table IV): standard deviation and median of |error| per angle."""

    def update(self, batch: TrainingBatch, out: CascadeOutput) -> None:
        tilt_true = homo8_tilt(batch.homo8_true)
        self.add("error", out.final("tilt") - tilt_true)
        self.add("zero", -tilt_true)

    def compute(self, stage: str, gather: Gather) -> dict[str, float]:
        errors = gather(self.rows["error"])
        metrics = {}
        for k, axis in enumerate(("roll", "pitch")):
            metrics[f"{stage}/tilt_std_{axis}"] = float(errors[:, k].std()) if len(errors) > 1 else 0.0
            metrics[f"{stage}/tilt_median_abs_{axis}"] = float(errors[:, k].abs().median())
        metrics[f"{stage}/epe"] = float(errors.square().mean(0).sqrt().mean())
        metrics[f"{stage}/zero_epe"] = float(gather(self.rows["zero"]).square().mean(0).sqrt().mean())
        return metrics


@OUTPUT_METRICS.register("sigma")
class UncertaintyMetrics(OutputMetrics):
    """How honest the predicted standard deviation is: the share of translation errors inside 1 and 2 sigmas per axis
    (68.3 % / 95.4 % for a calibrated Gaussian), the mean sigma, and the correlation of sigma with |error|."""

    def update(self, batch: TrainingBatch, out: CascadeOutput) -> None:
        self.add("error", out.final("t") - homo8_translation(batch.homo8_true))
        self.add("sigma", out.final("sigma"))

    def compute(self, stage: str, gather: Gather) -> dict[str, float]:
        error, sigma = gather(self.rows["error"]).abs(), gather(self.rows["sigma"])
        metrics = {}
        for k, axis in enumerate("xyz"):
            metrics[f"{stage}/coverage_1sigma_{axis}"] = float((error[:, k] <= sigma[:, k]).float().mean())
            metrics[f"{stage}/coverage_2sigma_{axis}"] = float((error[:, k] <= 2 * sigma[:, k]).float().mean())
            metrics[f"{stage}/sigma_mean_{axis}"] = float(sigma[:, k].mean())
        if len(error) > 2:
            pairs = torch.stack([sigma.flatten(), error.flatten()])
            metrics[f"{stage}/sigma_error_correlation"] = float(torch.corrcoef(pairs)[0, 1])
        return metrics


def metrics_for(net) -> dict[str, OutputMetrics]:
    """One accumulator per declared output of ``net`` that has metrics (others are not measured)."""
    return {name: OUTPUT_METRICS.get(name)() for name in net.output_names if name in OUTPUT_METRICS}


__all__ = ["OUTPUT_METRICS", "OutputMetrics", "TiltMetrics", "TranslationMetrics", "metrics_for"]
