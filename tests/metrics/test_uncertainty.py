"""Predicted uncertainty: the head, its likelihoods against closed forms, exports with two outputs, the losses, the
evaluation's scores, and the VIO's use of sigma."""

from __future__ import annotations

import json
import math

import numpy as np
import onnx
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from scipy import stats

from posenet_lab.configs import compose
from posenet_lab.losses import SupervisedNLLLoss, TrainingBatch
from posenet_lab.metrics.uncertainty import interval_halfwidth, uncertainty_metrics
from posenet_lab.models import ModelConfigError
from posenet_lab.models.deploy import example_inputs, export_onnx
from posenet_lab.models.uncertainty import LOG_SCALE_MAX, LOG_SCALE_MIN, GaussianScale, LaplaceScale
from posenet_lab.runs import export_network, write_config


def build(model: str = "table1_row8", uncertainty: str | None = "gaussian"):
    overrides = [f"model={model}"] + ([f"model.uncertainty={uncertainty}"] if uncertainty else [])
    return instantiate(compose("train", overrides).model).eval()


def test_likelihoods_match_the_closed_forms():
    rng = np.random.default_rng(0)
    residual = torch.as_tensor(rng.normal(size=(50, 3)) * 0.01)
    log_scale = torch.as_tensor(rng.uniform(-7, -3, size=(50, 3)))
    gaussian = GaussianScale(4, (1, 1)).nll(residual, log_scale).numpy()
    expected = -stats.norm.logpdf(residual.numpy(), scale=np.exp(log_scale.numpy()))
    np.testing.assert_allclose(gaussian, expected, rtol=1e-10)
    laplace = LaplaceScale(4, (1, 1)).nll(residual, log_scale).numpy()
    np.testing.assert_allclose(laplace, -stats.laplace.logpdf(residual.numpy(), scale=np.exp(log_scale.numpy())),
                               rtol=1e-10)
    # sigma is the standard deviation under either distribution.
    assert LaplaceScale(4, (1, 1)).sigma(torch.zeros(1)).item() == pytest.approx(stats.laplace.std())


def test_head_starts_at_its_initial_scale_and_stays_in_bounds():
    net = build()
    t, sigma = net(*example_inputs(net))
    np.testing.assert_allclose(sigma.detach().numpy(), 0.01, rtol=1e-5)
    head = net.scale_head
    features = torch.zeros(1, head.fc.in_features, 1, 1)
    with torch.no_grad():
        head.fc.bias.fill_(1e6)
        assert float(head(features).max()) == LOG_SCALE_MAX
        head.fc.bias.fill_(-1e6)
        assert float(head(features).min()) >= LOG_SCALE_MIN and torch.isfinite(head.sigma(head(features))).all()
    assert net.output_names == ("t", "sigma") and build(uncertainty="none").output_names == ("t",)
    container = OmegaConf.to_container(compose("train", ["model=table1_row8"]).model)
    container.update(uncertainty="student")
    container.pop("_target_"), container.pop("_convert_", None)
    from posenet_lab.models import PoseNet

    with pytest.raises(ModelConfigError, match=r"model.uncertainty='student' is unknown; expected one of "
                                               r"\['gaussian', 'laplace'\] \(or none\)"):
        PoseNet(**container)


def test_exports_carry_sigma_as_a_second_output_equal_to_eager(tmp_path):
    net = build()
    io = export_network(net, tmp_path)
    assert list(io["outputs"]) == ["t", "sigma"]
    assert max(io["max_abs_difference_to_eager"].values()) < 1e-4
    graph = onnx.load(str(tmp_path / "model.onnx")).graph
    assert [o.name for o in graph.output] == ["t", "sigma"]
    traced = torch.jit.load(str(tmp_path / "model.torchscript.pt"))
    inputs = example_inputs(net, batch=3, seed=5)
    with torch.no_grad():
        for exported, eager in zip(traced(*inputs), net(*inputs)):
            torch.testing.assert_close(exported, eager)
    assert json.loads((tmp_path / "io.json").read_text())["outputs"]["sigma"].startswith("(B, 3)")


def test_a_model_without_the_head_exports_exactly_as_before(tmp_path):
    """``uncertainty: none`` (now in every config) and a config without the key (as every run before it) give the same
    weights and the same ONNX graph inputs and outputs, byte for byte."""
    with_key, without_key = build(uncertainty="none"), None
    cfg = compose("train", ["model=table1_row8"]).model
    container = OmegaConf.to_container(cfg)
    container.pop("uncertainty")
    torch.manual_seed(0)
    without_key = instantiate(OmegaConf.create(container)).eval()
    assert list(with_key.state_dict()) == list(without_key.state_dict())
    graphs = [onnx.load(str(export_onnx(net, tmp_path / f"{name}.onnx"))).graph
              for name, net in (("a", with_key), ("b", without_key))]
    for part in ("input", "output"):
        assert [v.SerializeToString() for v in getattr(graphs[0], part)] == \
            [v.SerializeToString() for v in getattr(graphs[1], part)]
    assert [o.name for o in graphs[0].output] == ["t"] and [i.name for i in graphs[0].input] == ["img1", "img2", "pose"]


def test_supervised_nll_adds_the_likelihood_and_needs_a_head():
    net = build()
    img1, img2, pose = example_inputs(net, batch=4)
    truth = pose.clone()
    truth[:, 5:] = 0.02
    batch = TrainingBatch(img1, img2, truth, pose)
    loss = SupervisedNLLLoss(nll_weight=0.5)
    loss.bind(net)
    out = net.cascade(img1, img2, pose, return_warps=False)
    result = loss(batch, out)
    residual = out.final("t").detach() - truth[:, 5:]
    expected_nll = (out.log_scale + 0.5 * residual.square() * torch.exp(-2 * out.log_scale)
                    + 0.5 * math.log(2 * math.pi)).mean()
    torch.testing.assert_close(result.logs["nll"], expected_nll.detach())
    plain = sum(w * s for w, s in zip(loss._stage_weights, loss.stage_losses(batch, out)))
    torch.testing.assert_close(result.total, plain + 0.5 * expected_nll)
    # The likelihood trains the scale head alone: no gradient reaches t or the shared features.
    net.zero_grad(set_to_none=True)
    loss.nll(out, truth[:, 5:]).backward()
    head = {id(p) for p in net.scale_head.parameters()}
    assert net.scale_head.fc.weight.grad.abs().sum() > 0
    assert all(p.grad is None for p in net.parameters() if id(p) not in head)
    with pytest.raises(ValueError, match="set model.uncertainty=gaussian"):
        SupervisedNLLLoss().bind(build(uncertainty="none"))
    from posenet_lab.losses import PhotometricNLLLoss

    with pytest.raises(ValueError, match="needs loss.teacher=RUN_DIR"):
        PhotometricNLLLoss(teacher=None)


def test_self_teaching_trains_the_scale_against_a_frozen_teacher(tmp_path):
    from posenet_lab.losses import PhotometricNLLLoss

    teacher_cfg = OmegaConf.create({"model": compose("train", ["model=table1_row8"]).model})
    teacher = instantiate(teacher_cfg.model)
    run = tmp_path / "teacher"
    write_config(run, teacher_cfg)
    (run / "checkpoints").mkdir()
    torch.save({"state_dict": {f"net.{k}": v for k, v in teacher.state_dict().items()}}, run / "checkpoints" / "e.ckpt")
    net = build()
    loss = PhotometricNLLLoss(teacher=str(run), nll_weight=1.0)
    loss.bind(net)
    img1, img2, pose = example_inputs(net, batch=2)
    out = net.cascade(img1, img2, pose, return_warps=True)
    result = loss(TrainingBatch(img1, img2, pose, pose), out)
    with torch.no_grad():
        target = teacher.eval()(img1, img2, pose)
    expected = GaussianScale(1, (1, 1)).nll(out.final("t").detach() - target, out.log_scale).mean()
    torch.testing.assert_close(result.logs["nll"], expected.detach())
    result.total.backward()
    assert all(p.grad is None for p in loss._teacher.parameters())


def test_scores_of_a_calibrated_sigma_and_of_sigma_based_rejection():
    rng = np.random.default_rng(1)
    n = 20000
    t_true = rng.normal(size=(n, 3)) * 0.03
    sigma = np.exp(rng.uniform(np.log(1e-4), np.log(3e-3), size=(n, 3)))
    error = rng.normal(size=(n, 3)) * sigma
    t_pred = t_true + error
    mad_inliers = np.ones(n, bool)
    mad_inliers[:200] = False
    metrics = uncertainty_metrics(t_pred, sigma, t_true, error, t_true, "gaussian", 1000, mad_inliers)
    np.testing.assert_allclose(metrics["coverage_1sigma"], 0.6827, atol=0.015)
    np.testing.assert_allclose(metrics["coverage_2sigma"], 0.9545, atol=0.01)
    observed = np.array(metrics["calibration"]["observed"])
    expected = np.repeat(np.array(metrics["calibration"]["expected"])[:, None], 3, axis=1)
    np.testing.assert_allclose(observed, expected, atol=0.02)
    assert min(metrics["corr_sigma_abs_error"]["spearman"]) > 0.3
    rejection = metrics["rejection"]
    assert all(s < a for s, a in zip(rejection["epe_std_sigma"], rejection["epe_std_all"]))
    # A sigma too small by half covers less: the calibration curve says so.
    half = uncertainty_metrics(t_pred, sigma / 2, t_true, error, t_true, "gaussian", 1000, mad_inliers)
    assert max(half["coverage_1sigma"]) < 0.45
    assert interval_halfwidth(np.array([0.5]), np.array([math.sqrt(2.0)]), "laplace")[0] == pytest.approx(math.log(2))


def test_evaluate_reports_the_uncertainty_of_a_network_with_a_head(tiny_data, tmp_path):
    from posenet_lab.evaluate import evaluate

    cfg = OmegaConf.create({"model": compose("train", ["model=table1_row8", "model.uncertainty=laplace"]).model})
    net = instantiate(cfg.model)
    run = tmp_path / "run"
    write_config(run, cfg)
    (run / "checkpoints").mkdir()
    torch.save({"state_dict": {f"net.{k}": v for k, v in net.state_dict().items()}}, run / "checkpoints" / "e.ckpt")
    result = evaluate(compose("evaluate", [f"run={run}", f"data.root={tiny_data / 'test'}", f"out={tmp_path / 'e'}",
                                           "plots=false", "backend=onnx"]))
    u = result["network"]["uncertainty"]
    assert u["distribution"] == "laplace" and len(u["coverage_1sigma"]) == 3
    assert (tmp_path / "e" / "calibration.png").stat().st_size > 0
    saved = np.load(tmp_path / "e" / "predictions.npz")
    np.testing.assert_allclose(saved["sigma_network"], 0.01 * math.sqrt(2), rtol=1e-4)  # the untrained head
    from posenet_lab.report import uncertainty_table

    table = uncertainty_table([({}, "tiny", result)])
    assert table[-1].startswith("| tiny | laplace |") and "–" in table[-1]  # constant sigma: no correlation


def test_the_vio_weighs_a_measurement_by_its_sigma():
    from posenet_lab.vio import DragModel, DragVIO, NoiseSettings, PairGeometry

    pair = PairGeometry(1 / 30, np.eye(3), np.eye(3), np.zeros(3), np.eye(3), np.zeros(3), -9.81)
    moved = {}
    for label, sigma in (("confident", np.full(3, 1e-4)), ("unsure", np.full(3, 1e-1))):
        ekf = DragVIO(DragModel(0.3), NoiseSettings(), np.array([0, 0, 0, 1.0]), np.eye(4))
        assert ekf.update_translation("network", np.array([0.03, 0.0, 0.0]), pair, sigma)
        moved[label] = ekf.state[0]
    assert moved["confident"] == pytest.approx(0.9, rel=0.01)  # t_x = dt u / h -> u = 0.9 m/s
    assert abs(moved["unsure"]) < 0.1
