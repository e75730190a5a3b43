"""Vision measurements the VIO can fuse (``measurement=`` and ``baselines=``), one registry entry each.

A measurement is built once per run, ``build(context) -> measure``, where ``measure(img1, img2, pose) -> (t (3,),
sigma (3,) or None, ok)`` takes the current frame as image 1, the previous as image 2 (float ``(1, 1, H, W)`` in
[0, 1] and uint8 ``(H, W)``, see :class:`Pair`) and the network input pose ``(1, 8)`` whose translation is the
filter's prior. ``none`` fuses no vision (IMU and range finder alone). Adding one is one function here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from posenet_lab.registry import Registry

MEASUREMENTS: Registry = Registry("vio measurement", setting="measurement")


class VioError(ValueError):
    """A setting or input the VIO cannot use (the message names it)."""


@dataclass
class Pair:
    """Two frames undistorted into the network camera: current (image 1) and previous (image 2)."""

    img1: torch.Tensor
    img2: torch.Tensor
    img1_u8: np.ndarray
    img2_u8: np.ndarray


@dataclass
class Context:
    """What a measurement may need: the run (for networks), the settings node ``cfg`` and a work folder."""

    run: Path | None
    cfg: object
    workdir: Path
    K: np.ndarray | None = None  # the network camera the frames are resampled into (the network's, if one runs)
    image_hw: tuple[int, int] = (224, 320)
    provenance: dict = field(default_factory=dict)


@MEASUREMENTS.register("none")
def no_vision(context: Context):
    return None


def load_translation_network(run: Path | None, ckpt: str):
    """The run's network, checked to be one that refines a translation prior (output ``t``)."""
    from posenet_lab.runs import load_network

    if run is None:
        raise VioError("measurement=network needs run=RUN_DIR (a trained network); use measurement=none or sift "
                       "without one")
    net, checkpoint = load_network(run, ckpt)
    outputs = tuple(getattr(net, "output_names", ()))
    if "t" not in outputs:
        raise VioError(f"run={str(run)!r}: its model {getattr(net, 'name', type(net).__name__)!r} predicts "
                       f"{list(outputs)}, not a translation t refined from a prior pose; the VIO needs a translation "
                       "network (the PoseNet family, e.g. model=table2_row6)")
    return net, checkpoint


EXPORTED_FILES = {"torchscript": "model.torchscript.pt", "onnx": "model.onnx"}


def exported_runner(net, checkpoint: Path, run: Path, backend: str, workdir: Path):
    """``(img1, img2, pose) -> [t (1, 3), sigma (1, 3)?]`` numpy from the network's exported form, as a flight computer
    runs it
    (LibTorch's TorchScript, or ONNX Runtime), not from the training code; and the file it runs. The run's own
    ``export/`` file is used when ``io.json`` says it was made from ``checkpoint``; otherwise the network is exported
    into ``workdir`` first."""
    from posenet_lab.models import export as exporting

    if backend not in EXPORTED_FILES:
        raise VioError(f"vio.backend={backend!r} is unknown; expected one of {list(EXPORTED_FILES)}")
    path = run / "export" / EXPORTED_FILES[backend]
    io_file = run / "export" / "io.json"
    exported_from = json.loads(io_file.read_text()).get("checkpoint") if io_file.is_file() else None
    if not (path.is_file() and exported_from and Path(exported_from).resolve() == Path(checkpoint).resolve()):
        workdir.mkdir(parents=True, exist_ok=True)
        path = workdir / EXPORTED_FILES[backend]
        (exporting.export_torchscript if backend == "torchscript" else exporting.export_onnx)(net, path)
    if backend == "onnx":
        session = exporting.onnx_session(path)
        return (lambda img1, img2, pose: exporting.run_onnx_all(session, img1, img2, pose)), path
    module = torch.jit.load(str(path)).eval()

    def run_torchscript(img1, img2, pose):
        with torch.inference_mode():
            return exporting.as_arrays(module(img1, img2, pose))

    return run_torchscript, path


@MEASUREMENTS.register("network")
def network(context: Context):
    cfg = context.cfg
    net, checkpoint = load_translation_network(context.run, str(cfg.ckpt))
    context.K = net.K.double().numpy()
    context.image_hw = tuple(net.image_hw)
    runner, path = exported_runner(net, checkpoint, context.run, str(cfg.vio.backend), context.workdir)
    context.provenance["network"] = {"run": str(context.run), "checkpoint": str(checkpoint), "runs_from": str(path),
                                     "backend": str(cfg.vio.backend)}

    use_sigma = str(cfg.vio.get("network_sigma", "predicted")) == "predicted"
    context.provenance["network"]["measurement_noise"] = (
        "predicted sigma" if use_sigma and "sigma" in net.output_names else "vio.noise.translation")

    def measure(pair: Pair, pose: torch.Tensor):
        outputs = runner(pair.img1, pair.img2, pose.float())
        t = np.asarray(outputs[0], dtype=np.float64).reshape(-1)[:3]
        sigma = np.asarray(outputs[1], dtype=np.float64).reshape(-1)[:3] if use_sigma and len(outputs) > 1 else None
        return t, sigma, bool(np.isfinite(t).all())

    return measure


@MEASUREMENTS.register("sift")
def sift(context: Context):
    """SIFT matches, RANSAC on the plane-induced homography given the attitude (the project's feature baseline)."""
    from posenet_lab.baselines import FeatureBaseline

    cfg = context.cfg
    baseline = FeatureBaseline("sift", bool(cfg.equalize), int(cfg.max_matches), float(cfg.ransac.threshold_px),
                               int(cfg.ransac.iterations), int(cfg.seed))

    def measure(pair: Pair, pose: torch.Tensor):
        estimate = baseline.estimate(pair.img1_u8, pair.img2_u8, pose[0].double().numpy(), context.K)
        return np.asarray(estimate.t_cam2, dtype=np.float64), None, bool(estimate.ok)

    return measure


__all__ = ["MEASUREMENTS", "Context", "Pair", "VioError", "load_translation_network"]
