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
    """The likelihood term; the class it is mixed into gives the translation's objective.

    Attributes:
        nll_weight: the weight of the likelihood in the total.
        detach_t: stop the gradient of the residual ``t - target`` (the likelihood then trains the head alone).

    Example:
        >>> from posenet_lab.losses import SupervisedNLLLoss
        >>> issubclass(SupervisedNLLLoss, LikelihoodMixin)
        True
    """

    nll_weight: float
    detach_t: bool

    def check_head(self, net: nn.Module) -> None:
        """Keep ``net.scale_head`` for :meth:`nll`; ``ValueError`` naming ``model.uncertainty`` when it has none.

        Args:
            net: the network being trained.
        """
        if getattr(net, "scale_head", None) is None:
            raise ValueError(f"loss={self.name} trains the predicted uncertainty, but model "
                             f"{getattr(net, 'name', type(net).__name__)!r} has none: set model.uncertainty=gaussian "
                             "or laplace")
        self._head = net.scale_head

    def nll(self, out: CascadeOutput, target: Tensor) -> Tensor:
        """Mean negative log-likelihood of the final translation's residual under the predicted scale.

        Args:
            out: what the network returned: the final ``t (B, 3)`` and ``log_scale (B, 3)``.
            target: ``(B, 3)`` the translation the residual is taken against (the label, or a teacher's ``t``).

        Returns:
            a scalar tensor.
        """
        t = out.final("t")
        residual = (t.detach() if self.detach_t else t) - target
        return self._head.nll(residual, out.log_scale).mean()

    def with_nll(self, result: LossOutput, nll: Tensor) -> LossOutput:
        """``result`` with ``nll_weight * nll`` added to its total and ``nll`` logged.

        Args:
            result: the translation objective's output.
            nll: the scalar from :meth:`nll`.

        Returns:
            the combined :class:`~posenet_lab.losses.LossOutput`.
        """
        result.logs["nll"] = nll.detach()
        return LossOutput(result.total + self.nll_weight * nll, result.logs)


class SupervisedNLLLoss(LikelihoodMixin, SupervisedLoss):
    """Supervised Charbonnier for ``t`` plus ``nll_weight`` times the NLL of the label under the predicted scale.

    Args:
        nll_weight: the weight of the likelihood (positive).
        detach_t: stop the gradient of the residual (default: the likelihood trains the scale head alone).
        kwargs: ``weights``, ``alpha``, ``epsilon`` as :class:`~posenet_lab.losses.SupervisedLoss`.

    Example:
        >>> from types import SimpleNamespace
        >>> from posenet_lab.models.uncertainty import GaussianScale
        >>> loss = SupervisedNLLLoss(nll_weight=0.01)
        >>> loss.bind(SimpleNamespace(name="posenet", output_names=("t", "sigma"), blocks=[None],
        ...                           scale_head=GaussianScale(1, (1, 1))))
        >>> images, homo8_true = torch.zeros(2, 1, 4, 6), torch.zeros(2, 8)
        >>> batch = TrainingBatch(images, images, homo8_true, homo8_true)
        >>> out = CascadeOutput(t_cam2=[torch.zeros(2, 3)], log_scale=torch.zeros(2, 3))  # exact t, unit scale
        >>> result = loss(batch, out)
        >>> round(result.logs["nll"].item(), 4), round(result.total.item(), 4)  # log(2 pi) / 2, times 0.01
        (0.9189, 0.0092)
    """

    name = "supervised_nll"

    def __init__(self, nll_weight: float = 0.01, detach_t: bool = True, **kwargs) -> None:
        super().__init__(**kwargs)
        if not float(nll_weight) > 0:
            raise ValueError(f"loss.nll_weight={nll_weight} must be positive")
        self.nll_weight, self.detach_t = float(nll_weight), bool(detach_t)

    def bind(self, net: nn.Module) -> None:
        """:meth:`~posenet_lab.losses.Loss.bind`, and check that ``net`` has a scale head."""
        super().bind(net)
        self.check_head(net)

    def __call__(self, batch: TrainingBatch, out: CascadeOutput) -> LossOutput:
        """The supervised loss's output plus the weighted NLL of the label (logged as ``nll``)."""
        return self.with_nll(super().__call__(batch, out), self.nll(out, homo8_translation(batch.homo8_true)))


class PhotometricNLLLoss(LikelihoodMixin, PhotometricLoss):
    """Photometric loss for ``t`` plus ``nll_weight`` times the NLL of a frozen teacher's ``t`` (self-teaching).

    Args:
        teacher: the trained run (``RUN_DIR``) whose translation is the likelihood's target; loaded by :meth:`bind`.
        teacher_ckpt: which checkpoint of it (``best``, ``last`` or a path).
        nll_weight: the weight of the likelihood (positive).
        detach_t: stop the gradient of the residual (default: the likelihood trains the scale head alone).
        kwargs: the settings of :class:`~posenet_lab.losses.PhotometricLoss`.

    Example:
        >>> PhotometricNLLLoss(teacher="outputs/runs/teacher").teacher_dir  # nothing is read before bind
        'outputs/runs/teacher'
        >>> PhotometricNLLLoss()
        Traceback (most recent call last):
            ...
        ValueError: loss=photometric_nll needs loss.teacher=RUN_DIR: ...
    """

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
        """:meth:`~posenet_lab.losses.Loss.bind`, check that ``net`` has a scale head, and load the teacher (frozen,
        in eval mode; an unusable run fails here, naming it)."""
        from posenet_lab.runs import load_network

        super().bind(net)
        self.check_head(net)
        teacher, _ = load_network(self.teacher_dir, self.teacher_ckpt)  # fails here, naming the run, if unusable
        self._teacher = teacher.requires_grad_(False).eval()

    def __call__(self, batch: TrainingBatch, out: CascadeOutput) -> LossOutput:
        """The photometric loss's output plus the weighted NLL of the teacher's final ``t`` (logged as ``nll``)."""
        teacher = self._teacher.to(batch.img1.device)
        with torch.no_grad():
            target = teacher.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=False).final("t")
        return self.with_nll(super().__call__(batch, out), self.nll(out, target.float()))
