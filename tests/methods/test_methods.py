"""The methods interface: one registry of estimators, one Pair, one Prior, and the errors that name the setting."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from posenet_lab.baselines import MATCHERS
from posenet_lab.geometry import Intrinsics
from posenet_lab.methods import (
    METHODS,
    MethodError,
    MethodSettings,
    OracleMethod,
    Pair,
    Prior,
    ZeroMethod,
    available,
    build_method,
    camera_of,
    method_names,
)


def test_every_feature_matcher_is_a_method_and_the_references_are_there():
    assert set(MATCHERS.available()) <= set(available())
    assert {"network", "zero", "oracle"} <= set(METHODS.names())
    assert available() == METHODS.available()


def test_a_pair_from_uint8_frames_keeps_them_exactly():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (2, 6, 8), dtype=np.uint8)
    pair = Pair.from_u8(frames, frames[::-1], np.eye(3))
    assert pair.img1.shape == (2, 1, 6, 8) and pair.img1.dtype == torch.float32 and len(pair) == 2
    np.testing.assert_array_equal(pair.img1_u8, frames)
    # From float images the uint8 form is round(255 x): the same bytes back.
    again = Pair(pair.img1, pair.img2, np.eye(3))
    np.testing.assert_array_equal(again.img2_u8, frames[::-1])


def test_zero_and_oracle():
    frame = np.zeros((4, 6), np.uint8)
    pose = torch.zeros(1, 8)
    assert not ZeroMethod().estimate(Pair.from_u8(frame, frame, np.eye(3)), pose).t.any()
    truth = np.array([0.1, -0.2, 0.05])
    np.testing.assert_array_equal(OracleMethod().estimate(Pair.from_u8(frame, frame, np.eye(3), truth), pose).t[0],
                                  truth)
    with pytest.raises(MethodError, match="oracle needs ground truth"):
        OracleMethod().estimate(Pair.from_u8(frame, frame, np.eye(3)), pose)


def test_a_feature_method_fails_cleanly_on_a_flat_pair():
    flat = np.full((224, 320), 90, np.uint8)
    estimate = build_method("sift", MethodSettings()).estimate(Pair.from_u8(flat, flat, Intrinsics().matrix()),
                                                               torch.zeros(1, 8))
    assert estimate.t.shape == (1, 3) and not estimate.ok[0] and not estimate.t.any()


def test_bad_names_and_settings_name_the_setting():
    with pytest.raises(MethodError, match=r"baselines='harris' is unknown; expected one of \['network'"):
        method_names(["sift", "harris"])
    assert method_names("sift") == ["sift"] and method_names(["orb", "orb", "zero"]) == ["orb", "zero"]
    with pytest.raises(MethodError, match="needs run=RUN_DIR"):
        build_method("network", MethodSettings())
    with pytest.raises(MethodError, match="prior='ahead' is unknown"):
        Prior.parse("ahead")
    with pytest.raises(MethodError, match="prior=previous does not apply here; expected one of \\['zero', 'truth'\\]"):
        Prior.parse("previous", (Prior.ZERO, Prior.TRUTH))


def test_methods_that_need_different_cameras_are_refused():
    class WithCamera(ZeroMethod):
        def __init__(self, camera):
            super().__init__()
            self.camera = camera

    small = Intrinsics(fx=79.5, fy=79.5, cx=79.5, cy=55.5, width=160, height=112)
    assert camera_of({"zero": ZeroMethod()}, Intrinsics()) == Intrinsics()
    assert camera_of({"a": WithCamera(small), "zero": ZeroMethod()}, Intrinsics()) == small
    with pytest.raises(MethodError, match="different cameras"):
        camera_of({"a": WithCamera(small), "b": WithCamera(Intrinsics())}, Intrinsics())


def test_a_run_export_is_used_only_when_its_hash_is_the_one_io_json_records(tmp_path, caplog):
    from hydra.utils import instantiate

    from posenet_lab.configs import compose
    from posenet_lab.methods.network import exported_file
    from posenet_lab.runs import export_network

    net = instantiate(compose("train", ["model=table1_row8"]).model).eval()
    checkpoint = tmp_path / "run" / "checkpoints" / "epoch_000.ckpt"
    export_network(net, tmp_path / "run" / "export", checkpoint)
    own = exported_file(net, checkpoint, tmp_path / "run", "torchscript", tmp_path / "work")
    assert own == tmp_path / "run" / "export" / "model.torchscript.pt"  # the run's own file, as exported
    own.write_bytes(own.read_bytes() + b"another network")  # replaced behind io.json's back
    fresh = exported_file(net, checkpoint, tmp_path / "run", "torchscript", tmp_path / "work")
    assert fresh == tmp_path / "work" / "model.torchscript.pt" and fresh.is_file()
    assert "its SHA-256 differs" in caplog.text
