"""The LightningModule: bidirectional training of any network with any loss, both built from config.

It names no loss and no model type. The loss (``conf/loss``, a :class:`~posenet_lab.losses.Loss`) says which
network output it trains and whether it needs the warped images; the network says which outputs it has
(``output_names``), and validation measures each of them (:mod:`posenet_lab.training.validation`).
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Callable
from pathlib import Path

import lightning as L
import torch
from torch import Tensor, nn

from posenet_lab.geometry import both_directions, without_prior
from posenet_lab.losses import Loss, TrainingBatch
from posenet_lab.models import CascadeOutput
from posenet_lab.models.cascade_io import full_precision

from .compiled import CompileSettings
from .figures import save_panel
from .validation import metrics_for

log = logging.getLogger(__name__)

OptimizerFactory = Callable[..., torch.optim.Optimizer]
SchedulerFactory = Callable[[torch.optim.Optimizer], object]
# optimizer.lr_scaling: the learning rate's factor for a global batch `ratio` times the reference batch.
LR_SCALING: dict[str, Callable[[float], float]] = {"none": lambda ratio: 1.0, "linear": lambda ratio: ratio,
                                                   "sqrt": math.sqrt}


class NonFiniteLossError(FloatingPointError):
    """Raised when the training loss is NaN or infinite (the last good checkpoint is kept)."""


def _leftover_hint(group: str, error: Exception) -> str:
    """For ``unexpected keyword argument 'x'``: the setting is most likely another class's, kept by an experiment
    that set it (e.g. ``scheduler.milestones`` after ``scheduler=cosine``): say how to drop it."""
    match = re.search(r"unexpected keyword argument '(\w+)'", str(error))
    return (f" (a setting of another {group} left over, e.g. by the experiment: drop it with "
            f"'~{group}.{match.group(1)}')") if match else ""


class PoseNetModule(L.LightningModule):
    """Trains ``net`` with ``loss``.

    Args:
        net: the network (any module with ``output_names``, ``blocks`` and ``cascade(img1, img2, pose,
            return_warps)``).
        loss: the training objective (``hydra.utils.instantiate(cfg.loss)``).
        optimizer: ``params -> Optimizer`` (``conf/optimizer``, ``_partial_: true``).
        scheduler: ``optimizer -> LR scheduler`` (``conf/scheduler``, ``_partial_: true``) or ``None``.
        scheduler_interval: ``epoch`` or ``step``: when the scheduler steps.
        scheduler_run_length: the name of the scheduler's length argument (``T_max``, ``total_iters``, ...) to fill
            with the run's length in scheduler intervals (optimizer steps, or epochs), once the trainer knows it;
            ``None``: the config gives the length. So a schedule spans the run at any batch size or data size.
        warmup_steps: linear warm-up of the learning rate over the first optimizer steps.
        warmup_pairs: the same warm-up given in training pairs instead (``warmup_steps`` must then be 0): it lasts
            ``ceil(warmup_pairs / global batch)`` steps, so a recipe's ramp covers the same data at any batch size.
        lr_scaling: ``(rule, reference_batch_size)``: the optimizer's ``lr`` is for a global batch (batch size x
            processes x accumulated batches) of ``reference_batch_size``; at another global batch it is scaled by
            the ratio (``linear``, Goyal et al. 2017), its square root (``sqrt``, Krizhevsky 2014) or not (``none``).
        bidirectional: train on every pair in both directions (the paper's augmentation).
        figure_every_n_epochs: save (and log) a pair with its errors before and after warping every n epochs.
        figure_dir: where the figures go (``RUN_DIR/figures``).
        compile_settings: whether the training step's network and loss go through ``torch.compile``
            (:mod:`posenet_lab.training.compiled`; off by default). Validation and test run eagerly.
    """

    def __init__(
        self,
        net: nn.Module,
        loss: Loss,
        optimizer: OptimizerFactory,
        scheduler: SchedulerFactory | None = None,
        scheduler_interval: str = "epoch",
        scheduler_run_length: str | None = None,
        warmup_steps: int = 0,
        warmup_pairs: int = 0,
        lr_scaling: tuple[str, int] = ("none", 16),
        bidirectional: bool = True,
        figure_every_n_epochs: int = 5,
        figure_dir: str | None = None,
        compile_settings: CompileSettings | None = None,
    ) -> None:
        super().__init__()
        self.net = net
        self.loss = loss
        self.loss.bind(net)  # a loss that does not fit the network, or a wrong weight list, fails here
        if scheduler_interval not in ("epoch", "step"):
            raise ValueError(f"scheduler.interval={scheduler_interval!r} must be epoch or step")
        self.optimizer_factory, self.scheduler_factory = optimizer, scheduler
        self.scheduler_interval = scheduler_interval
        self.scheduler_run_length = scheduler_run_length
        self.warmup_steps = int(warmup_steps)  # optimizer.warmup_steps and warmup_pairs, checked by train.build_module
        self.warmup_pairs = int(warmup_pairs)
        if self.warmup_steps and self.warmup_pairs:
            raise ValueError(f"optimizer.warmup_steps={self.warmup_steps} and "
                             f"optimizer.warmup_pairs={self.warmup_pairs}: give the warm-up's length one way and set "
                             "the other to 0")
        self.lr_scaling = (str(lr_scaling[0]), int(lr_scaling[1]))
        if self.lr_scaling[0] not in LR_SCALING or self.lr_scaling[1] < 1:
            raise ValueError(f"optimizer.lr_scaling={self.lr_scaling[0]!r} must be one of {sorted(LR_SCALING)} and "
                             f"optimizer.reference_batch_size={self.lr_scaling[1]!r} at least 1")
        if self.lr_scaling[0] != "none" and getattr(optimizer, "keywords", {}).get("lr") is None:
            raise ValueError(f"optimizer.lr_scaling={self.lr_scaling[0]!r} needs optimizer.lr to scale")
        self._check_optimizer()
        self.bidirectional = bidirectional
        self.figure_every_n_epochs = int(figure_every_n_epochs)
        self.figure_dir = Path(figure_dir) if figure_dir else None
        self.compile_settings = compile_settings or CompileSettings()
        self._step_loss = self.compile_settings.step_loss(net, loss)
        self.output_metrics = metrics_for(net)
        self._validation_warps = any(m.needs_warps for m in self.output_metrics.values())

    def _check_optimizer(self) -> None:
        """Build the optimizer and scheduler once on a copy of the parameters: a bad setting fails now."""
        probe = [nn.Parameter(p.detach().clone()) for p in list(self.net.parameters())[:1]]
        try:
            optimizer = self.optimizer_factory(probe)
        except (TypeError, ValueError) as error:
            raise ValueError(f"optimizer: {error}{_leftover_hint('optimizer', error)}") from None
        if self.scheduler_factory is not None:
            try:
                self.scheduler_factory(optimizer, **self._run_length(probe_length=1))
            except TypeError as error:
                if self.scheduler_run_length is not None and f"'{self.scheduler_run_length}'" in str(error):
                    raise ValueError(f"scheduler.run_length={self.scheduler_run_length!r} is not an argument of the "
                                     f"scheduler ({error}); name its length argument (e.g. T_max, total_iters)"
                                     ) from None
                raise ValueError(f"scheduler: {error}{_leftover_hint('scheduler', error)}") from None
            except ValueError as error:
                raise ValueError(f"scheduler: {error}{_leftover_hint('scheduler', error)}") from None

    # ----------------------------------------------------------------------------------------------------------

    def forward(self, img1: Tensor, img2: Tensor, pose: Tensor) -> Tensor:
        return self.net(img1, img2, pose)

    @staticmethod
    def training_batch(batch: dict, bidirectional: bool = False) -> TrainingBatch:
        """A loader batch as the losses see it: the network's input pose is the IMU's attitude with zero
        translation (no prior pose); ``bidirectional`` adds every pair reversed."""
        img1, img2, homo8 = batch["img1"], batch["img2"], batch["homo8"]
        if bidirectional:
            img1, img2, homo8 = both_directions(img1, img2, homo8)
        return TrainingBatch(img1, img2, homo8, without_prior(homo8))

    def run_net(self, batch: TrainingBatch, return_warps: bool) -> CascadeOutput:
        return self.net.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=return_warps)

    def training_step(self, batch: dict, batch_idx: int) -> Tensor:
        data = self.training_batch(batch, self.bidirectional)
        if self.loss.follows_progress:
            self.loss.set_progress(self.trainer.global_step * self.global_batch())
        loss, logs = self._step_loss(data)
        logs = {**logs, "loss": loss}
        if self.compile_settings.enabled:  # CUDA-graph replays (compile.mode=reduce-overhead) reuse output memory
            logs = {name: value.detach().clone() for name, value in logs.items()}
        if not torch.isfinite(loss):
            raise NonFiniteLossError(
                f"the training loss is {loss.item()} at epoch {self.current_epoch}, step {self.global_step}: "
                "training stopped; the checkpoints written so far are kept (try a lower optimizer.lr)"
            )
        for name, value in logs.items():
            self.log(f"train/{name}", value, prog_bar=name == "loss", batch_size=len(data))
        return loss

    # ----------------------------------------------------------------------------------------------------------

    def _evaluate(self, batch: dict, batch_idx: int, stage: str) -> None:
        data = self.training_batch(batch)
        out = self.run_net(data, self._validation_warps)
        with full_precision(data.img1):  # under bf16 autocast the metrics' matmuls would round errors to ~1e-3
            for metric in self.output_metrics.values():
                metric.update(data, out)
        if stage == "val" and batch_idx == 0 and self._figure_due():
            for metric in self.output_metrics.values():
                panel = metric.figure(data, out)
                if panel is not None:
                    self._log_figure(panel)

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "val")

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "test")

    def _gathered(self, parts: list[Tensor]) -> Tensor:
        """The epoch's rows from every process (DDP shards the validation set)."""
        rows = torch.cat(parts)
        if self._trainer is not None and self.trainer.world_size > 1:  # Lightning's property raises without one
            rows = self.all_gather(rows.to(self.device)).flatten(0, 1).cpu()
        return rows

    def _epoch_metrics(self, stage: str) -> dict[str, float]:
        metrics: dict[str, float] = {}
        for metric in self.output_metrics.values():
            if metric.rows:
                computed = metric.compute(stage, self._gathered)
                metrics.update(computed)
                if not self._sanity_checking() and self.global_rank == 0:
                    for message in metric.diagnose(stage, computed):
                        log.warning(message)
            metric.reset()
        return metrics

    def _sanity_checking(self) -> bool:
        """Lightning's few validation batches before training: their numbers are the initial weights'."""
        return self._trainer is not None and self.trainer.sanity_checking

    def on_validation_epoch_end(self) -> None:
        metrics = self._epoch_metrics("val")
        if metrics:
            # Every process holds the same gathered values; sync_dist only keeps Lightning's bookkeeping honest.
            epe = metrics.pop("val/epe", None)
            self.log_dict(metrics, sync_dist=True)
            if epe is not None:
                self.log("val/epe", epe, prog_bar=True, sync_dist=True)

    def on_test_epoch_end(self) -> None:
        self.log_dict(self._epoch_metrics("test"), sync_dist=True)

    # ----------------------------------------------------------------------------------------------------------

    def _figure_due(self) -> bool:
        if self._trainer is None or self._sanity_checking() or self.figure_every_n_epochs <= 0:
            return False
        return self.current_epoch % self.figure_every_n_epochs == 0 or self.current_epoch == self.trainer.max_epochs - 1

    def _log_figure(self, panel) -> None:
        if self.figure_dir is not None and self.global_rank == 0:
            save_panel(panel, self.figure_dir / f"epoch_{self.current_epoch:04d}.png")
        for logger in self.loggers:
            experiment = getattr(logger, "experiment", None)
            if hasattr(experiment, "add_image"):  # TensorBoard
                experiment.add_image("val/pair_errors", panel, self.global_step, dataformats="HW")
            elif hasattr(logger, "log_image"):  # W&B
                logger.log_image("val/pair_errors", [panel], step=self.global_step,
                                 caption=["image 1 | image 2 warped | error derotated | error after"])

    def scaled_lr(self, global_batch: int) -> dict:
        """``{"lr": ...}`` for a global batch of ``global_batch`` under ``lr_scaling`` (``{}``: the configured lr)."""
        rule, reference = self.lr_scaling
        if rule == "none":
            return {}
        base = float(self.optimizer_factory.keywords["lr"])  # present: checked at construction
        return {"lr": base * LR_SCALING[rule](global_batch / reference)}

    def global_batch(self) -> int:
        """Pairs per optimizer step over all processes (before ``bidirectional`` doubles them)."""
        trainer = self.trainer
        batch_size = getattr(getattr(trainer, "datamodule", None), "batch_size", None)
        if batch_size is None:
            raise ValueError("optimizer.lr_scaling and optimizer.warmup_pairs count the pairs of a step from the data "
                             "module's batch_size: train with trainer.fit(module, datamodule=...), as "
                             "posenet_lab.train does, not with bare dataloaders")
        return batch_size * trainer.world_size * trainer.accumulate_grad_batches

    def configure_optimizers(self):
        lr = self.scaled_lr(self.global_batch()) if self.lr_scaling[0] != "none" else {}
        if lr:
            log.info("optimizer.lr_scaling=%s: lr %.3g for a global batch of %d (optimizer.lr %.3g is for %d)",
                     self.lr_scaling[0], lr["lr"], self.global_batch(), self.optimizer_factory.keywords["lr"],
                     self.lr_scaling[1])
        optimizer = self.optimizer_factory(self.parameters(), **lr)
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer, **self._run_length())
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}

    def _run_length(self, probe_length: int | None = None) -> dict:
        """``{scheduler_run_length: the run's length}`` in the scheduler's interval (``{}`` if not asked for)."""
        if self.scheduler_run_length is None:
            return {}
        if probe_length is not None:
            length = probe_length
        elif self.scheduler_interval == "step":
            length = self.trainer.estimated_stepping_batches  # max_steps, or the epochs' optimizer steps
        else:
            length = self.trainer.max_epochs
        if length is None or length == float("inf") or length < 1:
            raise ValueError(f"scheduler.run_length={self.scheduler_run_length!r} needs a run of known length "
                             f"(trainer.max_epochs or trainer.max_steps), got {length!r}")
        return {self.scheduler_run_length: int(length)}

    def warmup_length(self) -> int:
        """The warm-up's length in optimizer steps: ``optimizer.warmup_steps``, or ``optimizer.warmup_pairs`` over
        the global batch, rounded up (16 pairs per step: 4,000 pairs are 250 steps; at 128, 32)."""
        if self.warmup_pairs:
            return math.ceil(self.warmup_pairs / self.global_batch())
        return self.warmup_steps

    def warmup_factor(self, step: int) -> float:
        """The share of the scheduled learning rate that optimizer step ``step`` (from 0) uses: a linear ramp
        ``(step + 1) / length`` over the first :meth:`warmup_length` steps, then 1."""
        length = self.warmup_length()  # 0 without a warm-up: every step then has the full rate
        return 1.0 if step >= length else (step + 1) / length

    def optimizer_step(self, epoch, batch_idx, optimizer, optimizer_closure=None) -> None:
        # Warm-up scales the step, not the schedule: the scheduler keeps its own learning rate, restored after.
        factor = self.warmup_factor(self.trainer.global_step)
        if factor == 1.0:
            optimizer.step(closure=optimizer_closure)
            return
        scheduled = [group["lr"] for group in optimizer.param_groups]
        for group in optimizer.param_groups:
            group["lr"] = group["lr"] * factor
        try:
            optimizer.step(closure=optimizer_closure)
        finally:
            for group, lr in zip(optimizer.param_groups, scheduled):
                group["lr"] = lr
