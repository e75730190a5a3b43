"""Recalibration of the predicted sigma: the head's map against np.interp, the identity and old checkpoints, the fit on
heavy-tailed synthetic errors, and ``posenet_lab.calibrate`` on a run (checkpoint, exports, evaluation)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import onnxruntime as ort
import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf

from posenet_lab import calibrate as calibration
from posenet_lab.configs import compose
from posenet_lab.models.deploy import example_inputs
from posenet_lab.models.uncertainty import CALIBRATION_KNOTS, LOG_SCALE_MAX, LOG_SCALE_MIN, GaussianScale
from posenet_lab.runs import RunError, check_checkpoint_fits, find_checkpoint, load_network, write_config


def random_map(rng) -> tuple[np.ndarray, np.ndarray]:
    inner = np.sort(rng.uniform(-9, 0, size=(3, CALIBRATION_KNOTS - 2)), axis=1)
    knots = np.concatenate([np.full((3, 1), LOG_SCALE_MIN), inner, np.full((3, 1), LOG_SCALE_MAX)], axis=1)
    values = np.sort(rng.uniform(-10, 1, size=(3, CALIBRATION_KNOTS)), axis=1)
    return knots, values


def test_the_map_is_np_interp_per_axis_and_the_identity_is_skipped():
    rng = np.random.default_rng(0)
    head = GaussianScale(4, (1, 1))
    log_scale = torch.as_tensor(rng.uniform(LOG_SCALE_MIN, LOG_SCALE_MAX, size=(200, 3)), dtype=torch.float32)
    assert not head.calibrated and torch.equal(head.sigma(log_scale), torch.exp(log_scale))  # bit for bit
    knots, values = random_map(rng)
    head.set_calibration(torch.as_tensor(knots), torch.as_tensor(values))
    assert head.calibrated
    mapped = head.recalibrate(log_scale).double().numpy()
    knots32, values32 = head.calibration_knots.double().numpy(), head.calibration_values.double().numpy()
    for k in range(3):
        np.testing.assert_allclose(mapped[:, k], np.interp(log_scale[:, k].double().numpy(), knots32[k], values32[k]),
                                   atol=1e-4)  # float32 sums of the segments
    head.set_calibration(None, None)
    assert not head.calibrated
    with pytest.raises(ValueError, match="increasing knots"):
        head.set_calibration(torch.as_tensor(knots[:, ::-1].copy()), torch.as_tensor(values))


def test_a_checkpoint_from_before_the_map_loads_as_uncalibrated():
    net = instantiate(compose("train", ["model=table1_row8", "model.uncertainty=gaussian"]).model).eval()
    old = {k: v for k, v in net.state_dict().items() if "calibration_" not in k}
    fresh = instantiate(compose("train", ["model=table1_row8", "model.uncertainty=gaussian"]).model).eval()
    check_checkpoint_fits(fresh, {"state_dict": {f"net.{k}": v for k, v in old.items()}}, "old.ckpt", "table1_row8")
    fresh.load_state_dict(old)  # strict
    assert not fresh.scale_head.calibrated
    knots, values = random_map(np.random.default_rng(1))
    net.scale_head.set_calibration(torch.as_tensor(knots), torch.as_tensor(values))
    fresh.load_state_dict(net.state_dict())
    assert fresh.scale_head.calibrated and torch.equal(fresh.scale_head.calibration_values,
                                                       net.scale_head.calibration_values)


def test_the_fit_calibrates_heavy_tailed_errors_that_sigma_only_ranks():
    """Student-t errors (3 dof) whose scale varies 10x between pairs; the predicted sigma ranks them but is
    compressed and too large, as a likelihood fit to outliers leaves it. The fit is judged on fresh pairs."""
    rng = np.random.default_rng(2)

    def draw(n):
        scale = np.exp(rng.uniform(np.log(1e-3), np.log(1e-2), size=(n, 3)))
        error = scale * rng.standard_t(3, size=(n, 3))
        log_scale = np.log(6 * scale**0.4 * 1e-3**0.6)  # monotone in the truth, compressed, 1.5-6x too large
        return log_scale, error

    log_scale, error = draw(4000)
    knots, values = calibration.fit_map(log_scale, np.abs(error), 0.6827, 1.0)
    head = GaussianScale(4, (1, 1))
    head.set_calibration(torch.as_tensor(knots), torch.as_tensor(values))
    held_log_scale, held_error = draw(4000)
    before = (np.abs(held_error) <= np.exp(held_log_scale)).mean(axis=0)
    after_sigma = head.sigma(torch.as_tensor(held_log_scale, dtype=torch.float32)).double().numpy()
    after = (np.abs(held_error) <= after_sigma).mean(axis=0)
    assert (before > 0.85).all()
    np.testing.assert_allclose(after, 0.6827, atol=0.03)
    # Within each third of the predicted sigma the coverage holds too (a single scale factor would not do this).
    for part in np.array_split(np.argsort(held_log_scale[:, 0]), 3):
        assert abs((np.abs(held_error[part, 0]) <= after_sigma[part, 0]).mean() - 0.6827) < 0.06


def _run_with_a_head(tmp_path, uncertainty="gaussian"):
    cfg = OmegaConf.create({"model": compose("train", ["model=table1_row8", f"model.uncertainty={uncertainty}"]).model,
                            "data": {"root": "unused", "target": "mid"}})
    net = instantiate(cfg.model)
    if net.scale_head is not None:
        with torch.no_grad():  # a head that varies from pair to pair
            net.scale_head.fc.weight.normal_(0, 0.02, generator=torch.Generator().manual_seed(0))
    run = tmp_path / "run"
    write_config(run, cfg)
    (run / "checkpoints").mkdir()
    torch.save({"state_dict": {f"net.{k}": v for k, v in net.state_dict().items()}},
               run / "checkpoints" / "epoch_000.ckpt")
    return run


def test_calibrate_writes_a_calibrated_checkpoint_and_export_and_keeps_the_source(tiny_data, tmp_path, monkeypatch):
    from posenet_lab.evaluate import evaluate

    monkeypatch.setattr(calibration, "MIN_PAIRS_PER_BIN", 2)  # the tiny train split has 24 pairs
    run = _run_with_a_head(tmp_path)
    source = run / "checkpoints" / "epoch_000.ckpt"
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    with pytest.raises(RunError, match="ckpt=calibrated.*posenet_lab.calibrate"):
        find_checkpoint(run, "calibrated")
    args = [f"run={run}", f"data.root={tiny_data / 'train'}"]
    result = calibration.calibrate(compose("calibrate", args))
    assert hashlib.sha256(source.read_bytes()).hexdigest() == digest
    assert find_checkpoint(run, "best") == source  # calibrated.ckpt is not taken for the best checkpoint
    calibrated, _ = load_network(run, "calibrated")
    assert calibrated.scale_head.calibrated
    assert result["pairs"] == 24 and result["data"] == str(tiny_data / "train")
    after = np.array(result["after"]["coverage_1sigma"])
    before = np.array(result["before"]["coverage_1sigma"])
    assert (np.abs(after - 0.6827) < np.abs(before - 0.6827)).all()  # (24 pairs in 10 bins: not more than that)

    # The export carries the map: ONNX Runtime gives the calibrated sigma, not the raw one.
    io = json.loads((run / "calibration" / "export" / "io.json").read_text())
    assert io["sigma_calibrated"] is True
    inputs = example_inputs(calibrated, batch=3)
    with torch.no_grad():
        t, sigma = calibrated(*inputs)
        raw, _ = load_network(run, "best")
        _, sigma_raw = raw(*inputs)
    session = ort.InferenceSession(str(run / "calibration" / "export" / "model.onnx"))
    onnx_t, onnx_sigma = session.run(None, dict(zip(("img1", "img2", "pose"), (x.numpy() for x in inputs))))
    np.testing.assert_allclose(onnx_sigma, sigma.numpy(), rtol=1e-3)  # exp of a log-scale from features
    np.testing.assert_allclose(onnx_t, t.numpy(), atol=1e-5)
    assert not np.allclose(sigma.numpy(), sigma_raw.numpy(), rtol=1e-2)

    # Evaluating ckpt=calibrated on the fitting pairs reproduces calibrate's own coverage.
    evaluated = evaluate(compose("evaluate", [f"run={run}", "ckpt=calibrated", f"data.root={tiny_data / 'train'}",
                                              f"out={tmp_path / 'e'}", "plots=false"]))
    np.testing.assert_allclose(evaluated["network"]["uncertainty"]["coverage_1sigma"], after)

    # Training from a calibrated checkpoint starts without the map (it was fitted to the old errors).
    from posenet_lab.train import initialise_from

    fresh = instantiate(compose("train", ["model=table1_row8", "model.uncertainty=gaussian"]).model)
    initialise_from(fresh, str(run / "checkpoints" / "calibrated.ckpt"), None)
    assert not fresh.scale_head.calibrated

    with pytest.raises(calibration.CalibrationError, match="exists already: pass overwrite=true"):
        calibration.calibrate(compose("calibrate", args))
    with pytest.raises(calibration.CalibrationError, match="calibrate the checkpoint the calibrated one came from"):
        calibration.calibrate(compose("calibrate", args + ["ckpt=calibrated", "overwrite=true"]))
    calibration.calibrate(compose("calibrate", args + ["overwrite=true", "export=false"]))


def test_calibrate_refuses_a_model_without_a_head_and_too_few_pairs(tiny_data, tmp_path):
    run = _run_with_a_head(tmp_path, uncertainty="none")
    with pytest.raises(calibration.CalibrationError, match="no uncertainty head"):
        calibration.calibrate(compose("calibrate", [f"run={run}", f"data.root={tiny_data / 'val'}"]))
    run = _run_with_a_head(tmp_path / "b")
    with pytest.raises(calibration.CalibrationError, match=r"8 pair\(s\) are too few to calibrate sigma in 10 bins"):
        calibration.calibrate(compose("calibrate", [f"run={run}", f"data.root={tiny_data / 'val'}"]))
