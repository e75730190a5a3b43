"""Likelihood losses for networks with an uncertainty head (``model.uncertainty=gaussian|laplace``).

Both keep the translation's own objective and add the negative log-likelihood of the final translation's residual
under the predicted per-axis scale, with the residual's gradient stopped (``detach_t``, default). The scale head reads
the features with their gradient stopped too (:mod:`posenet_lab.models.uncertainty`), so the likelihood trains the
head alone: the head cannot cost accuracy. ``nll_weight`` scales the likelihood (with Adam it matters little).

- :class:`SupervisedNLLLoss` (``loss=supervised_nll``): the supervised loss for ``t``, the NLL of the label.
- :class:`PhotometricNLLLoss` (``loss=photometric_nll``): the photometric loss for ``t`` and, for the scale, the NLL
  of a frozen *teacher* network's translation (``loss.teacher=RUN_DIR``): the "self-teaching" of Poggi et al., "On the
  uncertainty of self-supervised monocular depth estimation", CVPR 2020, which needs no label either.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from posenet_lab.geometry import homo8_translation
from posenet_lab.models import CascadeOutput

from .base import LossOutput, TrainingBatch
from .photometric import PhotometricLoss
from .supervised import SupervisedLoss


class LikelihoodMixin:
    """The likelihood term; the class it is mixed into gives the translation's objective."""

    nll_weight: float
    detach_t: bool

    def check_head(self, net: nn.Module) -> None:
        if getattr(net, "scale_head", None) is None:
            raise ValueError(f"loss={self.name} trains the predicted uncertainty, but model "
                             f"{getattr(net, 'name', type(net).__name__)!r} has none: set model.uncertainty=gaussian "
                             "or laplace")
        self._head = net.scale_head

    def nll(self, out: CascadeOutput, target: Tensor) -> Tensor:
        t = out.final("t")
        residual = (t.detach() if self.detach_t else t) - target
        return self._head.nll(residual, out.log_scale).mean()

    def with_nll(self, result: LossOutput, nll: Tensor) -> LossOutput:
        result.logs["nll"] = nll.detach()
        return LossOutput(result.total + self.nll_weight * nll, result.logs)


class SupervisedNLLLoss(LikelihoodMixin, SupervisedLoss):
    """Supervised Charbonnier for ``t`` plus ``nll_weight`` times the NLL of the label under the predicted scale."""

    name = "supervised_nll"

    def __init__(self, nll_weight: float = 0.01, detach_t: bool = True, **kwargs) -> None:
        super().__init__(**kwargs)
        if not float(nll_weight) > 0:
            raise ValueError(f"loss.nll_weight={nll_weight} must be positive")
        self.nll_weight, self.detach_t = float(nll_weight), bool(detach_t)

    def bind(self, net: nn.Module) -> None:
        super().bind(net)
        self.check_head(net)

    def __call__(self, batch: TrainingBatch, out: CascadeOutput) -> LossOutput:
        return self.with_nll(super().__call__(batch, out), self.nll(out, homo8_translation(batch.homo8_true)))


class PhotometricNLLLoss(LikelihoodMixin, PhotometricLoss):
    """Photometric loss for ``t`` plus ``nll_weight`` times the NLL of a frozen teacher's ``t`` (self-teaching)."""

    name = "photometric_nll"

    def __init__(self, teacher: str | None = None, teacher_ckpt: str = "best", nll_weight: float = 0.01,
                 detach_t: bool = True, **kwargs) -> None:
        super().__init__(**kwargs)
        if not teacher:
            raise ValueError("loss=photometric_nll needs loss.teacher=RUN_DIR: a trained network whose predictions "
                             "are the stop-gradient target of the uncertainty (self-teaching)")
        if not float(nll_weight) > 0:
            raise ValueError(f"loss.nll_weight={nll_weight} must be positive")
        self.nll_weight, self.detach_t = float(nll_weight), bool(detach_t)
        self.teacher_dir, self.teacher_ckpt = str(teacher), str(teacher_ckpt)
        self._teacher: nn.Module | None = None

    def bind(self, net: nn.Module) -> None:
        from posenet_lab.runs import load_network

        super().bind(net)
        self.check_head(net)
        teacher, _ = load_network(self.teacher_dir, self.teacher_ckpt)  # fails here, naming the run, if unusable
        self._teacher = teacher.requires_grad_(False).eval()

    def __call__(self, batch: TrainingBatch, out: CascadeOutput) -> LossOutput:
        teacher = self._teacher.to(batch.img1.device)
        with torch.no_grad():
            target = teacher.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=False).final("t")
        return self.with_nll(super().__call__(batch, out), self.nll(out, target.float()))
