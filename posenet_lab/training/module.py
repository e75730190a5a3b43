"""The LightningModule: bidirectional training of a pose or tilt network with multi-stage losses."""

from __future__ import annotations

import logging
from pathlib import Path

import lightning as L
import torch
from torch import Tensor, nn

from posenet_lab.geometry import both_directions
from posenet_lab.metrics import epe_summary, epe_world
from posenet_lab.models import PoseNet, TiltNet

from .figures import error_panel, save_panel
from .losses import LossConfig, photometric_losses, tilt_loss, total, translation_losses

log = logging.getLogger(__name__)


class NonFiniteLossError(FloatingPointError):
    """Raised when the training loss is NaN or infinite (the last good checkpoint is kept)."""


class PoseNetModule(L.LightningModule):
    """Trains ``net`` (a :class:`PoseNet` or :class:`TiltNet`).

    Args:
        net: the network.
        loss: a :class:`LossConfig` mapping (``name``, ``weights``, ``alpha``, ``epsilon``).
        optimizer: ``lr``, ``betas``, ``weight_decay``, ``milestones`` (epochs where the rate is multiplied by
            ``gamma``).
        bidirectional: train on every pair in both directions (the paper's augmentation).
        figure_every_n_epochs: save (and log) a pair with its errors before and after warping every n epochs.
        figure_dir: where the figures go (``RUN_DIR/figures``).
    """

    def __init__(
        self,
        net: nn.Module,
        loss: dict,
        optimizer: dict,
        bidirectional: bool = True,
        figure_every_n_epochs: int = 5,
        figure_dir: str | None = None,
    ) -> None:
        super().__init__()
        self.net = net
        self.loss_cfg = LossConfig(**loss)
        if isinstance(net, TiltNet) != (self.loss_cfg.name == "tilt"):
            raise ValueError(
                f"loss.name={self.loss_cfg.name!r} does not fit model {getattr(net, 'name', type(net).__name__)!r}: "
                "tilt networks (table4_*) train with loss=tilt, translation networks with supervised or photometric"
            )
        if isinstance(net, PoseNet):
            self.loss_cfg.block_weights(len(net.blocks))  # a wrong weight list fails here, before any work
        self.optimizer_cfg = dict(optimizer)
        self.bidirectional = bidirectional
        self.figure_every_n_epochs = int(figure_every_n_epochs)
        self.figure_dir = Path(figure_dir) if figure_dir else None
        self._val_epe: list[Tensor] = []
        self._val_zero: list[Tensor] = []
        self._val_photometric: list[Tensor] = []

    # ----------------------------------------------------------------------------------------------------------

    def forward(self, img1: Tensor, img2: Tensor, pose: Tensor) -> Tensor:
        return self.net(img1, img2, pose)

    @staticmethod
    def input_pose(homo8_true: Tensor) -> Tensor:
        """The network's input pose: the IMU's tilt and relative rotation, zero initial translation."""
        pose = homo8_true.clone()
        pose[:, 5:] = 0
        return pose

    def stage_losses(self, img1: Tensor, img2: Tensor, homo8_true: Tensor) -> list[Tensor]:
        pose = self.input_pose(homo8_true)
        cfg = self.loss_cfg
        if cfg.name == "tilt":
            return [tilt_loss(self.net(img1, img2, pose), homo8_true[:, :2], cfg)]
        if cfg.name == "photometric":
            out = self.net.cascade(img1, img2, pose, return_warps=True)
            return photometric_losses(img1, out.img2_warped, out.valid, cfg)
        out = self.net.cascade(img1, img2, pose, return_warps=False)
        return translation_losses(out.t_cam2, homo8_true[:, 5:], cfg)

    def training_step(self, batch: dict, batch_idx: int) -> Tensor:
        img1, img2, homo8 = batch["img1"], batch["img2"], batch["homo8"]
        if self.bidirectional:
            img1, img2, homo8 = both_directions(img1, img2, homo8)
        stages = self.stage_losses(img1, img2, homo8)
        loss = total(stages, self.loss_cfg) if len(stages) > 1 else stages[0]
        if not torch.isfinite(loss):
            raise NonFiniteLossError(
                f"the training loss is {loss.item()} at epoch {self.current_epoch}, step {self.global_step}: "
                "training stopped; the checkpoints written so far are kept (try a lower optimizer.lr)"
            )
        self.log("train/loss", loss, prog_bar=True, batch_size=len(img1))
        for k, stage in enumerate(stages):
            self.log(f"train/loss_block{k + 1}", stage, batch_size=len(img1))
        return loss

    # ----------------------------------------------------------------------------------------------------------

    def _evaluate(self, batch: dict, batch_idx: int, stage: str) -> None:
        img1, img2, homo8 = batch["img1"], batch["img2"], batch["homo8"]
        pose = self.input_pose(homo8)
        if isinstance(self.net, TiltNet):
            error = self.net(img1, img2, pose) - homo8[:, :2]
            self._val_epe.append(error.detach().cpu())
            self._val_zero.append(-homo8[:, :2].detach().cpu())
            return
        out = self.net.cascade(img1, img2, pose, return_warps=True)
        self._val_epe.append(epe_world(out.t_cam2[-1], homo8).detach().cpu())
        self._val_zero.append(epe_world(torch.zeros_like(homo8[:, 5:]), homo8).detach().cpu())
        # Mean |error| over valid pixels per pair: derotated (before the cascade) and after the prediction.
        errors = [((w - img1).abs() * v).flatten(1).sum(1) / v.flatten(1).sum(1).clamp_min(1)
                  for w, v in ((out.img2_warped[0], out.valid[0]), (out.img2_warped[-1], out.valid[-1]))]
        self._val_photometric.append(torch.stack(errors, dim=1).detach().cpu())
        if stage == "val" and batch_idx == 0 and self._figure_due():
            self._figure(img1[0], out.img2_warped[0][0], out.img2_warped[-1][0], out.valid[0][0], out.valid[-1][0])

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "val")

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "test")

    def _gathered(self, parts: list[Tensor]) -> Tensor:
        """The epoch's rows from every process (DDP shards the validation set)."""
        rows = torch.cat(parts)
        if self.trainer is not None and self.trainer.world_size > 1:
            rows = self.all_gather(rows.to(self.device)).flatten(0, 1).cpu()
        return rows

    def _epoch_metrics(self, stage: str) -> dict[str, float]:
        if not self._val_epe:
            return {}
        errors = self._gathered(self._val_epe)
        metrics = {}
        if isinstance(self.net, TiltNet):
            for k, axis in enumerate(("roll", "pitch")):
                metrics[f"{stage}/tilt_std_{axis}"] = float(errors[:, k].std()) if len(errors) > 1 else 0.0
                metrics[f"{stage}/tilt_median_abs_{axis}"] = float(errors[:, k].abs().median())
            metrics[f"{stage}/epe"] = float(errors.square().mean(0).sqrt().mean())
            metrics[f"{stage}/zero_epe"] = float(self._gathered(self._val_zero).square().mean(0).sqrt().mean())
        else:
            metrics.update({f"{stage}/{k}": v for k, v in epe_summary(errors).items()})
            metrics[f"{stage}/zero_epe"] = epe_summary(self._gathered(self._val_zero))["epe"]
            before, after = self._gathered(self._val_photometric).mean(dim=0).tolist()
            metrics[f"{stage}/photometric_derotated"] = before
            metrics[f"{stage}/photometric"] = after
        self._val_epe.clear()
        self._val_zero.clear()
        self._val_photometric.clear()
        return metrics

    def on_validation_epoch_end(self) -> None:
        metrics = self._epoch_metrics("val")
        if metrics:
            # Every process holds the same gathered values; sync_dist only keeps Lightning's bookkeeping honest.
            epe = metrics.pop("val/epe")
            self.log_dict(metrics, sync_dist=True)
            self.log("val/epe", epe, prog_bar=True, sync_dist=True)

    def on_test_epoch_end(self) -> None:
        self.log_dict(self._epoch_metrics("test"), sync_dist=True)

    # ----------------------------------------------------------------------------------------------------------

    def _figure_due(self) -> bool:
        if self.trainer is None or self.trainer.sanity_checking or self.figure_every_n_epochs <= 0:
            return False
        return self.current_epoch % self.figure_every_n_epochs == 0 or self.current_epoch == self.trainer.max_epochs - 1

    def _figure(self, img1: Tensor, derotated: Tensor, warped: Tensor, valid_derotated: Tensor,
                valid_warped: Tensor) -> None:
        panel = error_panel(img1.float(), derotated.float(), warped.float(), valid_derotated.float(),
                            valid_warped.float())
        if self.figure_dir is not None and self.global_rank == 0:
            save_panel(panel, self.figure_dir / f"epoch_{self.current_epoch:04d}.png")
        for logger in self.loggers:
            experiment = getattr(logger, "experiment", None)
            if hasattr(experiment, "add_image"):  # TensorBoard
                experiment.add_image("val/pair_errors", panel, self.global_step, dataformats="HW")
            elif type(logger).__name__ == "WandbLogger":
                logger.log_image("val/pair_errors", [panel], step=self.global_step,
                                 caption=["image 1 | image 2 warped | error derotated | error after"])

    def configure_optimizers(self):
        cfg = self.optimizer_cfg
        optimizer = torch.optim.Adam(
            self.parameters(),
            lr=float(cfg.get("lr", 2e-4)),
            betas=tuple(cfg.get("betas", (0.9, 0.999))),
            weight_decay=float(cfg.get("weight_decay", 0.0)),
        )
        scheduler = torch.optim.lr_scheduler.MultiStepLR(
            optimizer, milestones=list(cfg.get("milestones", [5, 10, 15, 20])), gamma=float(cfg.get("gamma", 0.5))
        )
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "epoch"}}
